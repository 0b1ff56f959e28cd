/* 3-vectors, 3x3 matrices and quaternions for the compiled hot path: the C mirror of
 * src/eddybrake/vec.py, function for function, each written in the same operation order as its
 * Python twin so that (built with -ffp-contract=off, see tools/build_ccore.py) the compiled models
 * give the Python reference's bits.  Values, not pointers: small structs returned by value.
 * Conventions as vec.py: quaternions scalar first (w, x, y, z), Hamilton product; q_BN's
 * quat_to_dcm is dcm_NB (B -> N components). */
#ifndef EDDYBRAKE_VEC3_H
#define EDDYBRAKE_VEC3_H

#include <math.h>

typedef struct { double x, y, z; } vec3;
typedef struct { double m[3][3]; } mat3;          /* m[row][column] */
typedef struct { double w, x, y, z; } quat;

static const vec3 V3_ZERO = {0.0, 0.0, 0.0};

static inline vec3 v3(double x, double y, double z) { vec3 r = {x, y, z}; return r; }
static inline vec3 v3_add(vec3 a, vec3 b) { return v3(a.x + b.x, a.y + b.y, a.z + b.z); }
static inline vec3 v3_sub(vec3 a, vec3 b) { return v3(a.x - b.x, a.y - b.y, a.z - b.z); }
static inline vec3 v3_scale(double k, vec3 a) { return v3(k * a.x, k * a.y, k * a.z); }
/* k*a + b */
static inline vec3 v3_axpy(double k, vec3 a, vec3 b) { return v3(k * a.x + b.x, k * a.y + b.y, k * a.z + b.z); }
static inline vec3 v3_neg(vec3 a) { return v3(-a.x, -a.y, -a.z); }
static inline double v3_dot(vec3 a, vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
static inline vec3 v3_cross(vec3 a, vec3 b)
{
    return v3(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}
static inline double v3_norm(vec3 a) { return sqrt(a.x * a.x + a.y * a.y + a.z * a.z); }
/* a/|a|; returns 0 (and leaves *out alone) for the zero vector, where vec.unit raises */
static inline int v3_unit(vec3 a, vec3 *out)
{
    double n = sqrt(a.x * a.x + a.y * a.y + a.z * a.z);
    if (n == 0.0) return 0;
    *out = v3(a.x / n, a.y / n, a.z / n);
    return 1;
}

static inline mat3 m3_outer(vec3 a, vec3 b)
{
    mat3 r = {{{a.x * b.x, a.x * b.y, a.x * b.z},
               {a.y * b.x, a.y * b.y, a.y * b.z},
               {a.z * b.x, a.z * b.y, a.z * b.z}}};
    return r;
}
static inline vec3 m3_vec(const mat3 *m, vec3 v)
{
    const double (*a)[3] = m->m;
    return v3(a[0][0] * v.x + a[0][1] * v.y + a[0][2] * v.z,
              a[1][0] * v.x + a[1][1] * v.y + a[1][2] * v.z,
              a[2][0] * v.x + a[2][1] * v.y + a[2][2] * v.z);
}
/* m^T v */
static inline vec3 m3_t_vec(const mat3 *m, vec3 v)
{
    const double (*a)[3] = m->m;
    return v3(a[0][0] * v.x + a[1][0] * v.y + a[2][0] * v.z,
              a[0][1] * v.x + a[1][1] * v.y + a[2][1] * v.z,
              a[0][2] * v.x + a[1][2] * v.y + a[2][2] * v.z);
}
static inline mat3 m3_transpose(const mat3 *m)
{
    mat3 r;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) r.m[i][j] = m->m[j][i];
    return r;
}
static inline mat3 m3_mul(const mat3 *a, const mat3 *b)
{
    mat3 r;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            r.m[i][j] = a->m[i][0] * b->m[0][j] + a->m[i][1] * b->m[1][j] + a->m[i][2] * b->m[2][j];
    return r;
}
static inline mat3 m3_add(const mat3 *a, const mat3 *b)
{
    mat3 r;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) r.m[i][j] = a->m[i][j] + b->m[i][j];
    return r;
}
static inline mat3 m3_scale(double k, const mat3 *a)
{
    mat3 r;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) r.m[i][j] = k * a->m[i][j];
    return r;
}
/* Cross-product matrix: skew(a) v == cross(a, v) */
static inline mat3 m3_skew(vec3 a)
{
    mat3 r = {{{0.0, -a.z, a.y}, {a.z, 0.0, -a.x}, {-a.y, a.x, 0.0}}};
    return r;
}

/* --- quaternions (scalar first) --- */
static inline quat q4(double w, double x, double y, double z) { quat r = {w, x, y, z}; return r; }
/* Hamilton product p (x) q */
static inline quat quat_mul(quat p, quat q)
{
    return q4(p.w * q.w - p.x * q.x - p.y * q.y - p.z * q.z,
              p.w * q.x + p.x * q.w + p.y * q.z - p.z * q.y,
              p.w * q.y - p.x * q.z + p.y * q.w + p.z * q.x,
              p.w * q.z + p.x * q.y - p.y * q.x + p.z * q.w);
}
static inline quat quat_conj(quat q) { return q4(q.w, -q.x, -q.y, -q.z); }
static inline double quat_norm(quat q) { return sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z); }
/* q/|q|; returns 0 for the zero quaternion, where vec.quat_normalize raises */
static inline int quat_normalize(quat q, quat *out)
{
    double n = quat_norm(q);
    if (n == 0.0) return 0;
    *out = q4(q.w / n, q.x / n, q.y / n, q.z / n);
    return 1;
}
/* dcm_NB of a unit quaternion q_BN (B -> N components) */
static inline mat3 quat_to_dcm(quat q)
{
    double w = q.w, x = q.x, y = q.y, z = q.z;
    mat3 r = {{{1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)},
               {2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)},
               {2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)}}};
    return r;
}
/* dcm_NB v_B for q = q_BN */
static inline vec3 quat_rotate(quat q, vec3 v)
{
    double w = q.w, x = q.x, y = q.y, z = q.z;
    double tx = 2.0 * (y * v.z - z * v.y);
    double ty = 2.0 * (z * v.x - x * v.z);
    double tz = 2.0 * (x * v.y - y * v.x);
    return v3(v.x + w * tx + y * tz - z * ty,
              v.y + w * ty + z * tx - x * tz,
              v.z + w * tz + x * ty - y * tx);
}
/* dcm_BN v_N for q = q_BN */
static inline vec3 quat_rotate_inv(quat q, vec3 v) { return quat_rotate(quat_conj(q), v); }
/* dq/dt = 1/2 q (x) (0, omega_B) */
static inline quat quat_derivative(quat q, vec3 o)
{
    return q4(0.5 * (-q.x * o.x - q.y * o.y - q.z * o.z),
              0.5 * (q.w * o.x + q.y * o.z - q.z * o.y),
              0.5 * (q.w * o.y - q.x * o.z + q.z * o.x),
              0.5 * (q.w * o.z + q.x * o.y - q.y * o.x));
}

/* --- to and from Python tuples (the modules' argument conversion) --- */
#ifdef Py_PYTHON_H
/* Fill out[0..n-1] from a sequence of n floats; 0 with a Python error set otherwise. */
static inline int ebk_doubles(PyObject *seq, double *out, Py_ssize_t n, const char *what)
{
    PyObject *fast = PySequence_Fast(seq, what);
    if (fast == NULL) return 0;
    if (PySequence_Fast_GET_SIZE(fast) != n) {
        PyErr_Format(PyExc_ValueError, "%s: expected %zd values, got %zd", what, n,
                     PySequence_Fast_GET_SIZE(fast));
        Py_DECREF(fast);
        return 0;
    }
    PyObject **items = PySequence_Fast_ITEMS(fast);
    for (Py_ssize_t i = 0; i < n; i++) {
        out[i] = PyFloat_AsDouble(items[i]);
        if (out[i] == -1.0 && PyErr_Occurred()) { Py_DECREF(fast); return 0; }
    }
    Py_DECREF(fast);
    return 1;
}
static inline int ebk_vec3(PyObject *o, vec3 *v, const char *what)
{
    double d[3];
    if (!ebk_doubles(o, d, 3, what)) return 0;
    *v = v3(d[0], d[1], d[2]);
    return 1;
}
static inline int ebk_mat3(PyObject *o, mat3 *m, const char *what)
{
    PyObject *fast = PySequence_Fast(o, what);
    if (fast == NULL) return 0;
    if (PySequence_Fast_GET_SIZE(fast) != 3) {
        PyErr_Format(PyExc_ValueError, "%s: expected 3 rows", what);
        Py_DECREF(fast);
        return 0;
    }
    for (int i = 0; i < 3; i++)
        if (!ebk_doubles(PySequence_Fast_GET_ITEM(fast, i), m->m[i], 3, what)) {
            Py_DECREF(fast);
            return 0;
        }
    Py_DECREF(fast);
    return 1;
}
static inline PyObject *ebk_tuple_vec3(vec3 v) { return Py_BuildValue("(ddd)", v.x, v.y, v.z); }
static inline PyObject *ebk_tuple_mat3(const mat3 *m)
{
    const double (*a)[3] = m->m;
    return Py_BuildValue("((ddd)(ddd)(ddd))", a[0][0], a[0][1], a[0][2], a[1][0], a[1][1],
                         a[1][2], a[2][0], a[2][1], a[2][2]);
}
static inline PyObject *ebk_tuple_doubles(const double *d, Py_ssize_t n)
{
    PyObject *t = PyTuple_New(n);
    if (t == NULL) return NULL;
    for (Py_ssize_t i = 0; i < n; i++) {
        PyObject *f = PyFloat_FromDouble(d[i]);
        if (f == NULL) { Py_DECREF(t); return NULL; }
        PyTuple_SET_ITEM(t, i, f);
    }
    return t;
}
#endif

#endif
