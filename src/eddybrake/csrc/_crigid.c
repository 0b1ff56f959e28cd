/* eddybrake._crigid: rigid_body.h exposed to Python, for tests/test_compiled_rigid.py only (the
 * models include rigid_body.h in their own modules).
 *
 * rk4_step(state, t, h, mass, I, Iinv, conserve, mu, F0_N, T0_B, T1_B, damping, fail_stage)
 *     -> (status, state_or_None, acc)
 * One rb_rk4_step under the test loads model (the same expressions as the test's Python loads):
 *     F_N = k r + F0_N,  k = -mu mass / (r2 sqrt(r2)), r2 = r.r     (point-mass gravity + constant)
 *     T_B = T0_B + t T1_B - damping w                                 (constant + ramp + damping)
 * and the loads return RB_LOADS_FAILED at stage index fail_stage (0..3; -1: never).
 * acc = (sum w_i F_i (3), sum w_i T_i (3), number of loads calls) with w_i the weight the step
 * handed to the loads.  state_or_None is None unless status == 0.
 *
 * derivative(state, mass, I, Iinv, F_N, T_B) -> 13-tuple (rb_derivative)
 * project_rotational_invariants(q, H_N, K, Iinv) -> (q, w)  (rb_project_rotational_invariants)
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include "vec3.h"
#include "rigid_body.h"

typedef struct {
    double mu, mass, damping;
    vec3 F0, T0, T1;
    int fail_stage, calls;
    vec3 accF, accT;
} test_loads;

static int test_loads_fn(void *ctx, double t, const rb_state *s, double weight, vec3 *F_N,
                         vec3 *T_B)
{
    test_loads *c = (test_loads *)ctx;
    if (c->calls == c->fail_stage) return RB_LOADS_FAILED;
    c->calls++;
    double r2 = s->r.x * s->r.x + s->r.y * s->r.y + s->r.z * s->r.z;
    double k = -c->mu * c->mass / (r2 * sqrt(r2));
    *F_N = v3(k * s->r.x + c->F0.x, k * s->r.y + c->F0.y, k * s->r.z + c->F0.z);
    *T_B = v3(c->T0.x + t * c->T1.x - c->damping * s->w.x,
              c->T0.y + t * c->T1.y - c->damping * s->w.y,
              c->T0.z + t * c->T1.z - c->damping * s->w.z);
    c->accF = v3_axpy(weight, *F_N, c->accF);
    c->accT = v3_axpy(weight, *T_B, c->accT);
    return 0;
}

static PyObject *py_rk4_step(PyObject *self, PyObject *args)
{
    PyObject *os, *oI, *oJ, *oF0, *oT0, *oT1, *res_state, *acc;
    double t, h, mass;
    int conserve, status;
    rb_state s, out;
    mat3 I, J;
    test_loads c;
    (void)self;
    memset(&c, 0, sizeof c);
    if (!PyArg_ParseTuple(args, "OdddOOpdOOOdi:rk4_step", &os, &t, &h, &mass, &oI, &oJ,
                          &conserve, &c.mu, &oF0, &oT0, &oT1, &c.damping, &c.fail_stage))
        return NULL;
    if (!rb_from_py(os, &s) || !ebk_mat3(oI, &I, "inertia_B") || !ebk_mat3(oJ, &J, "inertia_inv_B")
        || !ebk_vec3(oF0, &c.F0, "F0_N") || !ebk_vec3(oT0, &c.T0, "T0_B")
        || !ebk_vec3(oT1, &c.T1, "T1_B"))
        return NULL;
    c.mass = mass;
    c.accF = V3_ZERO;
    c.accT = V3_ZERO;
    status = rb_rk4_step(&s, t, h, mass, &I, &J, test_loads_fn, &c, conserve, &out);
    if (status == RB_OK) {
        res_state = rb_to_py(&out);
        if (res_state == NULL) return NULL;
    } else {
        res_state = Py_None;
        Py_INCREF(res_state);
    }
    acc = Py_BuildValue("(dddddd)i", c.accF.x, c.accF.y, c.accF.z, c.accT.x, c.accT.y, c.accT.z,
                        c.calls);
    if (acc == NULL) { Py_DECREF(res_state); return NULL; }
    return Py_BuildValue("iNN", status, res_state, acc);
}

static PyObject *py_derivative(PyObject *self, PyObject *args)
{
    PyObject *os, *oI, *oJ, *oF, *oT;
    double mass;
    rb_state s, d;
    mat3 I, J;
    vec3 F, T;
    (void)self;
    if (!PyArg_ParseTuple(args, "OdOOOO:derivative", &os, &mass, &oI, &oJ, &oF, &oT)) return NULL;
    if (!rb_from_py(os, &s) || !ebk_mat3(oI, &I, "inertia_B") || !ebk_mat3(oJ, &J, "inertia_inv_B")
        || !ebk_vec3(oF, &F, "force_N") || !ebk_vec3(oT, &T, "torque_B"))
        return NULL;
    d = rb_derivative(&s, mass, &I, &J, F, T);
    return rb_to_py(&d);
}

static PyObject *py_project(PyObject *self, PyObject *args)
{
    PyObject *oq, *oH, *oJ;
    double qd[4], K;
    vec3 H, w;
    quat q;
    mat3 J;
    (void)self;
    if (!PyArg_ParseTuple(args, "OOdO:project_rotational_invariants", &oq, &oH, &K, &oJ))
        return NULL;
    if (!ebk_doubles(oq, qd, 4, "q_BN") || !ebk_vec3(oH, &H, "H_target_N")
        || !ebk_mat3(oJ, &J, "inertia_inv_B"))
        return NULL;
    q = q4(qd[0], qd[1], qd[2], qd[3]);
    rb_project_rotational_invariants(q, H, K, &J, &q, &w);
    return Py_BuildValue("(dddd)(ddd)", q.w, q.x, q.y, q.z, w.x, w.y, w.z);
}

static PyMethodDef methods[] = {
    {"rk4_step", py_rk4_step, METH_VARARGS,
     "rk4_step(state, t, h, mass, I, Iinv, conserve, mu, F0_N, T0_B, T1_B, damping, fail_stage)"
     " -> (status, state or None, ((sum w F, sum w T), calls)): rb_rk4_step under the test loads"},
    {"derivative", py_derivative, METH_VARARGS,
     "derivative(state, mass, I, Iinv, F_N, T_B) -> 13-tuple (rb_derivative)"},
    {"project_rotational_invariants", py_project, METH_VARARGS,
     "project_rotational_invariants(q, H_N, K, Iinv) -> (q, w)"},
    {NULL, NULL, 0, NULL}
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_crigid",
    "rigid_body.h (the C mirror of eddybrake.rigid_body), exposed for the agreement tests only.",
    -1, methods, NULL, NULL, NULL, NULL
};

PyMODINIT_FUNC PyInit__crigid(void)
{
    PyObject *m = PyModule_Create(&module);
    if (m == NULL) return NULL;
    if (PyModule_AddIntConstant(m, "RB_BAD_ARG", RB_BAD_ARG)
        || PyModule_AddIntConstant(m, "RB_BAD_QUAT", RB_BAD_QUAT)
        || PyModule_AddIntConstant(m, "RB_NONFINITE", RB_NONFINITE)
        || PyModule_AddIntConstant(m, "RB_LOADS_FAILED", RB_LOADS_FAILED)) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
