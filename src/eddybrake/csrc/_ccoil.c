/* eddybrake._ccoil: the coil field kernels of coil_field.h exposed to Python, for
 * tests/test_compiled_coil.py only (the models include coil_field.h in their own modules).
 * Each function returns what its coil.py twin returns, as tuples of floats, and raises
 * ValueError("coil_field status N") where the C returns a nonzero status. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include "vec3.h"
#include "coil_field.h"

static PyObject *status_error(int st)
{
    PyErr_Format(PyExc_ValueError, "coil_field status %d", st);
    return NULL;
}

static PyObject *field_tuple(vec3 B, const mat3 *L)
{
    PyObject *b = ebk_tuple_vec3(B), *l, *res;
    if (b == NULL) return NULL;
    l = ebk_tuple_mat3(L);
    if (l == NULL) { Py_DECREF(b); return NULL; }
    res = PyTuple_Pack(2, b, l);
    Py_DECREF(b);
    Py_DECREF(l);
    return res;
}

static PyObject *py_loop_field_and_jacobian(PyObject *self, PyObject *args)
{
    double turns, current, radius;
    PyObject *oc, *oa, *op;
    vec3 c, a, p, B;
    mat3 L;
    coil_loop k;
    int st;
    (void)self;
    if (!PyArg_ParseTuple(args, "dddOOO:loop_field_and_jacobian", &turns, &current, &radius,
                          &oc, &oa, &op))
        return NULL;
    if (!ebk_vec3(oc, &c, "centre_N") || !ebk_vec3(oa, &a, "axis_N") || !ebk_vec3(op, &p, "point_N"))
        return NULL;
    st = coil_loop_init(turns, current, radius, &k);
    if (st) return status_error(st);
    st = coil_loop_field_and_jacobian(&k, c, a, p, &B, &L);
    if (st) return status_error(st);
    return field_tuple(B, &L);
}

static PyObject *py_dipole_field_and_jacobian(PyObject *self, PyObject *args)
{
    PyObject *om, *orr;
    vec3 m, r, B;
    mat3 L;
    int st;
    (void)self;
    if (!PyArg_ParseTuple(args, "OO:dipole_field_and_jacobian", &om, &orr)) return NULL;
    if (!ebk_vec3(om, &m, "moment_N") || !ebk_vec3(orr, &r, "r_N")) return NULL;
    st = coil_dipole_field_and_jacobian(m, r, &B, &L);
    if (st) return status_error(st);
    return field_tuple(B, &L);
}

static PyObject *py_loop_moment(PyObject *self, PyObject *args)
{
    double turns, current, radius;
    PyObject *oa;
    vec3 a, m;
    coil_loop k;
    int st;
    (void)self;
    if (!PyArg_ParseTuple(args, "dddO:loop_moment", &turns, &current, &radius, &oa)) return NULL;
    if (!ebk_vec3(oa, &a, "axis_N")) return NULL;
    st = coil_loop_init(turns, current, radius, &k);
    if (st) return status_error(st);
    st = coil_loop_moment(&k, a, &m);
    if (st) return status_error(st);
    return ebk_tuple_vec3(m);
}

static PyObject *py_loop_constants(PyObject *self, PyObject *args)
{
    double turns, current, radius;
    coil_loop k;
    int st;
    (void)self;
    if (!PyArg_ParseTuple(args, "ddd:loop_constants", &turns, &current, &radius)) return NULL;
    st = coil_loop_init(turns, current, radius, &k);
    if (st) return status_error(st);
    {
        double d[11] = {k.turns, k.current_A, k.radius_m, k.ia, k.c, k.cg, k.wire2, k.rho_axis,
                        k.far2, k.a2, k.bz_axis};
        return ebk_tuple_doubles(d, 11);
    }
}

static PyObject *py_kernel_all(PyObject *self, PyObject *args)
{
    double r, omr, z, out[5];
    (void)self;
    if (!PyArg_ParseTuple(args, "ddd:kernel_all", &r, &omr, &z)) return NULL;
    coil_kernel_all(r, omr, z, out);
    return ebk_tuple_doubles(out, 5);
}

static PyMethodDef methods[] = {
    {"loop_field_and_jacobian", py_loop_field_and_jacobian, METH_VARARGS,
     "loop_field_and_jacobian(turns, current_A, radius_m, centre_N, axis_N, point_N) -> (B, L)"},
    {"dipole_field_and_jacobian", py_dipole_field_and_jacobian, METH_VARARGS,
     "dipole_field_and_jacobian(moment_N, r_N) -> (B, L)"},
    {"loop_moment", py_loop_moment, METH_VARARGS,
     "loop_moment(turns, current_A, radius_m, axis_N) -> m"},
    {"loop_constants", py_loop_constants, METH_VARARGS,
     "loop_constants(turns, current_A, radius_m) -> coil._loop_constants' tuple"},
    {"kernel_all", py_kernel_all, METH_VARARGS,
     "kernel_all(r, omr, z) -> coil._kernel_all's (q, bz, d, bzz, brho)"},
    {NULL, NULL, 0, NULL}
};

static struct PyModuleDef moduledef = {
    PyModuleDef_HEAD_INIT, "_ccoil",
    "Test-only exposure of csrc/coil_field.h, the C mirror of eddybrake.coil.", -1, methods,
    NULL, NULL, NULL, NULL
};

PyMODINIT_FUNC PyInit__ccoil(void) { return PyModule_Create(&moduledef); }
