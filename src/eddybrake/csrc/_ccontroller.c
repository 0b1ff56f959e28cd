/* eddybrake._ccontroller: the compiled step of the controller, the C mirror of
 * src/eddybrake/guidance.py (guidance_errors and its kernels, maneuvers, inaccurate_gains,
 * inaccurate_maneuvers, draw_chi, DelayLine, hold_average, delta_v, Controller._step_reference),
 * function for function and operation for operation, so that (built with -ffp-contract=off by
 * tools/build_ccore.py, the same libm) it gives the Python reference's bits.  Agreement:
 * tests/test_compiled_controller.py.
 *
 * One type, Controller(axis_C, d, theta_d, law, mode, mass, inertia_C, gains, chi_cm,
 * inaccuracy_mode, d_th, delay_s, StepOutput): the constant parameters, the delay line and the
 * step bookkeeping (t_next, n_steps, Delta-V sums).  step(t, h, sensed, random) returns a
 * StepOutput, or None on a nonzero status (self.status says which) with nothing changed: the
 * caller then re-runs the step with the Python reference, which raises its own error.  The
 * inaccuracy draws are the caller's random.Random: `random` is its bound method, called five
 * times where the reference draws (after the checks that can fail, so a rejected step leaves the
 * stream alone as the reference does).  get_state()/set_state() move the evolving state in the
 * Python reference's format (DelayLine.get_state for the line).  hold(t, h): a sample without a
 * valid measurement (Controller._hold_reference): the last command held, no draws. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <string.h>

#include "vec3.h"

#define WIDTH 9           /* guidance.COMMAND_WIDTH: F_mc1 (3), F_mc2 (3), T_mc1 (3) */
#define N_DRAWS 5

/* indices of guidance.POINTING_LAWS, EPS_R_DOT_MODES, INACCURACY_MODES */
enum { LAW_COSINE = 0, LAW_LINEAR2D = 1, LAW_VECTOR = 2 };
enum { MODE_DERIVATIVE = 0, MODE_LITERAL = 1 };
enum { INACCURACY_GAINS = 0, INACCURACY_MANEUVERS = 1 };

/* step statuses (nonzero: nothing changed, the Python reference re-runs the step) */
enum {
    ST_OK = 0,
    ST_TIME = 1,            /* t, h not finite, h <= 0, or t before the end of the last step */
    ST_INPUT = 2,           /* t, h, sensed not exact floats / tuples or lists of the sizes */
    ST_NOT_FINITE = 3,      /* a sensed component is NaN or inf */
    ST_R_ZERO = 4,          /* |r| = 0 */
    ST_LINEAR2D_AXIS = 5,   /* linear2d: line of sight or coil axis on z of N */
    ST_DIVISION = 6,        /* a zero divisor, where Python raises ZeroDivisionError */
    ST_SAMPLE_ORDER = 7,    /* DelayLine.push: t not after the last sample */
    ST_RELEASED = 8,        /* DelayLine.pieces: interval starts before the released horizon */
    ST_VECTOR_AXIS = 9,     /* vector law at theta_d != 0: line of sight on the chaser's orbit normal */
};

/* ------------------------------------------------------------------------------------------
 * Python's float semantics where C's differ
 * ------------------------------------------------------------------------------------------ */

/* math.atan2 (CPython Modules/mathmodule.c m_atan2): special values first, then libm */
static double py_atan2(double y, double x)
{
    if (isnan(x) || isnan(y)) return NAN;
    if (isinf(y)) {
        if (isinf(x)) return copysign(copysign(1.0, x) == 1.0 ? 0.25 * Py_MATH_PI : 0.75 * Py_MATH_PI, y);
        return copysign(0.5 * Py_MATH_PI, y);
    }
    if (isinf(x) || y == 0.0) {
        if (copysign(1.0, x) == 1.0) return copysign(0.0, y);
        return copysign(Py_MATH_PI, y);
    }
    return atan2(y, x);
}

/* x % y for floats (CPython Objects/floatobject.c float_rem), y != 0 */
static double py_mod(double x, double y)
{
    double mod = fmod(x, y);
    if (mod) {
        if ((y < 0) != (mod < 0)) mod += y;
    }
    else {
        mod = copysign(0.0, y);
    }
    return mod;
}

/* ------------------------------------------------------------------------------------------
 * kernels: guidance.py, one equation each
 * ------------------------------------------------------------------------------------------ */

/* distance_error, eq 35 */
static inline double distance_error(double r_norm, double d) { return (r_norm - d) / d; }

/* distance_error_rate, eq 37 (both readings) */
static inline double distance_error_rate(vec3 u_r, vec3 r_dot, double d, int mode)
{
    if (mode == MODE_DERIVATIVE) return v3_dot(u_r, r_dot) / d;
    return v3_norm(r_dot) / d;
}

/* pointing_error_cosine, eq 36 */
static inline double pointing_error_cosine(vec3 u_r, vec3 m_hat, double theta_d)
{
    return cos(theta_d) - v3_dot(u_r, m_hat);
}

/* pointing_error_rate_cosine, eq 38 */
static inline double pointing_error_rate_cosine(vec3 u_r, vec3 u_r_dot, vec3 m_hat, vec3 omega_c)
{
    return -v3_dot(v3_cross(omega_c, m_hat), u_r) - v3_dot(u_r_dot, m_hat);
}

/* _wrap_pi */
static inline double wrap_pi(double angle) { return py_mod(angle + Py_MATH_PI, 2.0 * Py_MATH_PI) - Py_MATH_PI; }

/* pointing_error_linear2d, eq 52: ST_LINEAR2D_AXIS where the reference raises */
static inline int pointing_error_linear2d(vec3 u_r, vec3 m_hat, double theta_d, double *out)
{
    if (u_r.x == 0.0 && u_r.y == 0.0) return ST_LINEAR2D_AXIS;
    if (m_hat.x == 0.0 && m_hat.y == 0.0) return ST_LINEAR2D_AXIS;
    *out = wrap_pi(py_atan2(u_r.y, u_r.x) - py_atan2(m_hat.y, m_hat.x) - theta_d);
    return ST_OK;
}

/* pointing_error_rate_linear2d: ST_DIVISION where the reference divides by zero */
static inline int pointing_error_rate_linear2d(vec3 r, vec3 r_dot, vec3 m_hat, vec3 m_hat_dot,
                                               double *out)
{
    double den_r = r.x * r.x + r.y * r.y;
    double den_m = m_hat.x * m_hat.x + m_hat.y * m_hat.y;
    if (den_r == 0.0 || den_m == 0.0) return ST_DIVISION;
    double theta_r_dot = (r.x * r_dot.y - r.y * r_dot.x) / den_r;
    double theta_c_dot = (m_hat.x * m_hat_dot.y - m_hat.y * m_hat_dot.x) / den_m;
    *out = theta_r_dot - theta_c_dot;
    return ST_OK;
}

/* pointing_error_vector */
static inline vec3 pointing_error_vector(vec3 u_r, vec3 m_hat) { return v3_cross(m_hat, u_r); }

/* pointing_error_rate_vector */
static inline vec3 pointing_error_rate_vector(vec3 u_r, vec3 u_r_dot, vec3 m_hat, vec3 omega_c)
{
    return v3_add(v3_cross(v3_cross(omega_c, m_hat), u_r), v3_cross(m_hat, u_r_dot));
}

/* desired_coil_axis (the vector law at theta_d != 0): ST_VECTOR_AXIS where the reference raises */
static inline int desired_coil_axis(vec3 u_r, vec3 u_r_dot, vec3 r_c, vec3 v_c, double theta_d,
                                    vec3 *m_d, vec3 *m_d_dot)
{
    vec3 h = v3_cross(r_c, v_c);
    vec3 q = v3_cross(h, u_r);
    double qn = v3_norm(q);
    if (qn == 0.0) return ST_VECTOR_AXIS;
    double inv_q = 1.0 / qn;
    vec3 p = v3_scale(inv_q, q);
    vec3 q_dot = v3_cross(h, u_r_dot);
    vec3 p_dot = v3_scale(inv_q, v3_sub(q_dot, v3_scale(v3_dot(p, q_dot), p)));
    double c = cos(theta_d), sd = sin(theta_d);
    *m_d = v3_add(v3_scale(c, u_r), v3_scale(sd, p));
    *m_d_dot = v3_add(v3_scale(c, u_r_dot), v3_scale(sd, p_dot));
    return ST_OK;
}

/* pointing_angle */
static inline double pointing_angle(vec3 u_r, vec3 m_hat)
{
    return py_atan2(v3_norm(v3_cross(m_hat, u_r)), v3_dot(m_hat, u_r));
}

/* relative_attitude_angle */
static inline double relative_attitude_angle(quat q_CN, quat q_TN)
{
    quat q = quat_mul(quat_conj(q_CN), q_TN);
    return 2.0 * py_atan2(sqrt(q.x * q.x + q.y * q.y + q.z * q.z), fabs(q.w));
}

/* force_mc1, eq 39 */
static inline vec3 force_mc1(double mass_kg, double d, double eps_r, double eps_r_dot,
                             double r_m1, double r_m2, vec3 u_r)
{
    return v3_scale(mass_kg * d * (r_m1 * eps_r + r_m2 * eps_r_dot), u_r);
}

/* force_mc2, eq 40 */
static inline vec3 force_mc2(double mass_kg, double d, double r_m3, vec3 omega_c, vec3 u_r)
{
    return v3_scale(mass_kg * d * r_m3, v3_cross(omega_c, u_r));
}

/* torque_mc1, eq 41 */
static inline vec3 torque_mc1(const mat3 *inertia_C, double r_m4, double r_m5, vec3 p_C, vec3 d_C)
{
    return m3_vec(inertia_C, v3(r_m4 * p_C.x + r_m5 * d_C.x, r_m4 * p_C.y + r_m5 * d_C.y,
                                r_m4 * p_C.z + r_m5 * d_C.z));
}

/* draw_chi, eq 46, from RND = rng.random() */
static inline double draw_chi(double rnd, double chi_cm)
{
    return sqrt(3.0) * chi_cm * (2.0 * rnd - 1.0);
}

/* GuidanceErrors */
typedef struct {
    double r_norm;
    vec3 u_r_N, omega_c_N;
    double eps_r, eps_r_dot, eps_theta, eps_theta_dot, pointing_angle, eps_a;
    vec3 eps_a_dot_N;
    double omega_c;
    vec3 p_C, d_C;
} guidance_errors_t;

/* Sensed */
typedef struct {
    vec3 r_TN_N, v_TN_N, r_CN_N, v_CN_N;
    quat q_CN;
    vec3 omega_CN_C;
    quat q_TN;
    vec3 omega_TN_T;
} sensed_t;

/* guidance_errors, eqs 16, 17, 34-38, 52 */
static int guidance_errors(const sensed_t *s, vec3 coil_axis_C, double d, double theta_d,
                           int pointing_law, int eps_r_dot_mode, guidance_errors_t *out)
{
    vec3 r = v3_sub(s->r_TN_N, s->r_CN_N);
    vec3 r_dot = v3_sub(s->v_TN_N, s->v_CN_N);
    double r_norm = v3_norm(r);
    if (r_norm == 0.0) return ST_R_ZERO;
    double inv_r = 1.0 / r_norm;
    vec3 u_r = v3_scale(inv_r, r);
    vec3 u_r_dot = v3_scale(inv_r, v3_sub(r_dot, v3_scale(v3_dot(u_r, r_dot), u_r)));
    quat q_CN = s->q_CN;
    vec3 m_hat = quat_rotate(q_CN, coil_axis_C);
    vec3 omega_c = quat_rotate(q_CN, s->omega_CN_C);
    vec3 omega_t = quat_rotate(s->q_TN, s->omega_TN_T);
    quat q_NC = quat_conj(q_CN);

    double eps_r = distance_error(r_norm, d);
    double eps_r_dot = distance_error_rate(u_r, r_dot, d, eps_r_dot_mode);
    double eps_theta, eps_theta_dot;
    vec3 p_C, d_C;
    int status;
    if (pointing_law == LAW_COSINE) {
        eps_theta = pointing_error_cosine(u_r, m_hat, theta_d);
        eps_theta_dot = pointing_error_rate_cosine(u_r, u_r_dot, m_hat, omega_c);
        vec3 axis_C = quat_rotate(q_NC, pointing_error_vector(u_r, m_hat));
        p_C = v3_scale(eps_theta, axis_C);
        d_C = v3_scale(eps_theta_dot, axis_C);
    }
    else if (pointing_law == LAW_LINEAR2D) {
        status = pointing_error_linear2d(u_r, m_hat, theta_d, &eps_theta);
        if (status) return status;
        status = pointing_error_rate_linear2d(r, r_dot, m_hat, v3_cross(omega_c, m_hat),
                                              &eps_theta_dot);
        if (status) return status;
        vec3 k_C = quat_rotate(q_NC, v3(0.0, 0.0, 1.0));
        p_C = v3_scale(eps_theta, k_C);
        d_C = v3_scale(eps_theta_dot, k_C);
    }
    else {   /* LAW_VECTOR toward the line of sight (theta_d = 0) or m_d (0 < theta_d <= pi/2 by the parameter check) */
        vec3 m_d = u_r, m_d_dot = u_r_dot;
        if (theta_d != 0.0) {
            status = desired_coil_axis(u_r, u_r_dot, s->r_CN_N, s->v_CN_N, theta_d, &m_d, &m_d_dot);
            if (status) return status;
        }
        vec3 e = pointing_error_vector(m_d, m_hat);
        vec3 e_dot = pointing_error_rate_vector(m_d, m_d_dot, m_hat, omega_c);
        eps_theta = v3_norm(e);
        eps_theta_dot = eps_theta > 0.0 ? v3_dot(e, e_dot) / eps_theta : 0.0;
        p_C = quat_rotate(q_NC, e);
        d_C = quat_rotate(q_NC, e_dot);
    }
    out->r_norm = r_norm;
    out->u_r_N = u_r;
    out->omega_c_N = omega_c;
    out->eps_r = eps_r;
    out->eps_r_dot = eps_r_dot;
    out->eps_theta = eps_theta;
    out->eps_theta_dot = eps_theta_dot;
    out->pointing_angle = pointing_angle(u_r, m_hat);
    out->eps_a = relative_attitude_angle(q_CN, s->q_TN);
    out->eps_a_dot_N = v3_sub(omega_t, omega_c);
    out->omega_c = v3_norm(omega_c);
    out->p_C = p_C;
    out->d_C = d_C;
    return ST_OK;
}

/* maneuvers, eqs 39-41: F_mc1, F_mc2, T_mc1 */
typedef struct { vec3 f1, f2, tq; } maneuvers_t;

static inline maneuvers_t maneuvers(const guidance_errors_t *err, const double gains[5],
                                    double mass_kg, double d, const mat3 *inertia_C)
{
    maneuvers_t m;
    m.f1 = force_mc1(mass_kg, d, err->eps_r, err->eps_r_dot, gains[0], gains[1], err->u_r_N);
    m.f2 = force_mc2(mass_kg, d, gains[2], err->omega_c_N, err->u_r_N);
    m.tq = torque_mc1(inertia_C, gains[3], gains[4], err->p_C, err->d_C);
    return m;
}

/* inaccurate_gains, eq 44 */
static inline void inaccurate_gains(const double gains[5], const double chi[5], double out[5])
{
    for (int i = 0; i < 5; i++) out[i] = gains[i] * (1.0 + chi[i]);
}

/* inaccurate_maneuvers, eq 47 */
static inline maneuvers_t inaccurate_maneuvers(const maneuvers_t *nominal, const double chi[5])
{
    maneuvers_t m;
    m.f1 = v3_scale(1.0 + chi[0], nominal->f1);
    m.f2 = v3_scale(1.0 + chi[1], nominal->f2);
    m.tq = v3_scale(1.0 + chi[2], nominal->tq);
    return m;
}

/* ------------------------------------------------------------------------------------------
 * DelayLine: zero-order hold plus pure delay (guidance.DelayLine, same semantics and state)
 * ------------------------------------------------------------------------------------------ */

typedef struct {
    double delay_s;
    Py_ssize_t n, cap;
    double *times;            /* n sample times, increasing */
    double *values;           /* n x WIDTH held values */
    int has_first, has_horizon;
    double t_first, horizon;
} delay_line;

/* room for n samples; 0 with MemoryError set */
static int delay_reserve(delay_line *dl, Py_ssize_t n)
{
    if (n <= dl->cap) return 1;
    Py_ssize_t cap = dl->cap ? dl->cap : 8;
    while (cap < n) cap *= 2;
    double *times = PyMem_Realloc(dl->times, (size_t)cap * sizeof(double));
    if (times == NULL) { PyErr_NoMemory(); return 0; }
    dl->times = times;
    double *values = PyMem_Realloc(dl->values, (size_t)cap * WIDTH * sizeof(double));
    if (values == NULL) { PyErr_NoMemory(); return 0; }
    dl->values = values;
    dl->cap = cap;
    return 1;
}

/* DelayLine.push's check: times must increase strictly */
static inline int delay_push_check(const delay_line *dl, double t)
{
    if (dl->n > 0 && !(t > dl->times[dl->n - 1])) return ST_SAMPLE_ORDER;
    return ST_OK;
}

/* DelayLine.push (after delay_reserve(n + 1) and delay_push_check) */
static inline void delay_push(delay_line *dl, double t, const double command[WIDTH])
{
    if (!dl->has_first) { dl->has_first = 1; dl->t_first = t; }
    dl->times[dl->n] = t;
    memcpy(dl->values + dl->n * WIDTH, command, WIDTH * sizeof(double));
    dl->n++;
}

/* DelayLine.pieces(t0, t1): durations dur[k] of the values of samples index[k]; *count pieces */
static int delay_pieces(const delay_line *dl, double t0, double t1, double *dur,
                        Py_ssize_t *index, Py_ssize_t *count)
{
    *count = 0;
    if (!(t1 >= t0)) return ST_TIME;
    if (dl->has_horizon && t0 < dl->horizon - 1e-9 * fmax(1.0, fabs(t0))) return ST_RELEASED;
    Py_ssize_t n = dl->n;
    if (n == 0) return ST_OK;
    double s0 = t0 - dl->delay_s;
    double s1 = t1 - dl->delay_s;
    for (Py_ssize_t k = 0; k < n; k++) {
        double a = dl->times[k];
        if (a >= s1) break;
        double b = k + 1 < n ? dl->times[k + 1] : s1;
        double lo = a > s0 ? a : s0;
        double hi = b < s1 ? b : s1;
        if (hi > lo) {
            dur[*count] = hi - lo;
            index[*count] = k;
            (*count)++;
        }
    }
    return ST_OK;
}

/* DelayLine.release(t) */
static void delay_release(delay_line *dl, double t)
{
    double s = t - dl->delay_s;
    Py_ssize_t drop = 0;
    while (drop + 1 < dl->n && dl->times[drop + 1] <= s) drop++;
    if (drop) {
        dl->n -= drop;
        memmove(dl->times, dl->times + drop, (size_t)dl->n * sizeof(double));
        memmove(dl->values, dl->values + drop * WIDTH, (size_t)dl->n * WIDTH * sizeof(double));
    }
    if (!dl->has_horizon || t > dl->horizon) { dl->has_horizon = 1; dl->horizon = t; }
}

/* hold_average over the pieces, out[WIDTH] */
static void hold_average(const delay_line *dl, const double *dur, const Py_ssize_t *index,
                         Py_ssize_t count, double duration, double out[WIDTH])
{
    double acc[WIDTH];
    for (int i = 0; i < WIDTH; i++) acc[i] = 0.0;
    for (Py_ssize_t k = 0; k < count; k++) {
        const double *v = dl->values + index[k] * WIDTH;
        for (int i = 0; i < WIDTH; i++) acc[i] = acc[i] + dur[k] * v[i];
    }
    double inv = 1.0 / duration;
    for (int i = 0; i < WIDTH; i++) out[i] = acc[i] * inv;
}

/* delta_v, eq 42, over the pieces: as printed and with the combined force */
static void delta_v(const delay_line *dl, const double *dur, const Py_ssize_t *index,
                    Py_ssize_t count, double mass_kg, double d_th_m, double *printed,
                    double *combined)
{
    double f1 = 0.0, f2 = 0.0, f12 = 0.0, tq = 0.0;
    for (Py_ssize_t k = 0; k < count; k++) {
        const double *v = dl->values + index[k] * WIDTH;
        f1 += dur[k] * v3_norm(v3(v[0], v[1], v[2]));
        f2 += dur[k] * v3_norm(v3(v[3], v[4], v[5]));
        f12 += dur[k] * v3_norm(v3(v[0] + v[3], v[1] + v[4], v[2] + v[5]));
        tq += dur[k] * v3_norm(v3(v[6], v[7], v[8]));
    }
    double inv_m = 1.0 / mass_kg;
    double dv_torque = tq * inv_m / d_th_m;
    *printed = (f1 + f2) * inv_m + dv_torque;
    *combined = f12 * inv_m + dv_torque;
}

/* ------------------------------------------------------------------------------------------
 * the Controller type
 * ------------------------------------------------------------------------------------------ */

typedef struct {
    PyObject_HEAD
    /* parameters (guidance.Controller: _axis_C, params, _gains, _inertia) */
    vec3 axis_C;
    double d, theta_d, mass_kg, chi_cm, d_th_m;
    int pointing_law, eps_r_dot_mode, inaccuracy_mode;
    double gains[5];
    mat3 inertia_C;
    PyTypeObject *out_type;   /* guidance.StepOutput */
    /* evolving state */
    delay_line line;
    int has_t_next;
    double t_next;
    long long n_steps;
    double dv_printed, dv_combined;
    /* scratch for the pieces (capacity line.cap) */
    double *dur;
    Py_ssize_t *index;
    Py_ssize_t scratch_cap;
    int status;               /* of the latest step */
} ControllerObject;

static int scratch_reserve(ControllerObject *self, Py_ssize_t n)
{
    if (n <= self->scratch_cap) return 1;
    Py_ssize_t cap = self->line.cap > n ? self->line.cap : n;
    double *dur = PyMem_Realloc(self->dur, (size_t)cap * sizeof(double));
    if (dur == NULL) { PyErr_NoMemory(); return 0; }
    self->dur = dur;
    Py_ssize_t *index = PyMem_Realloc(self->index, (size_t)cap * sizeof(Py_ssize_t));
    if (index == NULL) { PyErr_NoMemory(); return 0; }
    self->index = index;
    self->scratch_cap = cap;
    return 1;
}

/* a float of a tuple or list item; 0 if not an exact float */
static inline int exact_float(PyObject *o, double *x)
{
    if (!PyFloat_CheckExact(o)) return 0;
    *x = PyFloat_AS_DOUBLE(o);
    return 1;
}

/* n exact floats of a tuple or list of length n; ST_INPUT otherwise */
static int sensed_field(PyObject *o, double *out, Py_ssize_t n)
{
    PyObject **items;
    if (PyTuple_Check(o)) {
        if (PyTuple_GET_SIZE(o) != n) return ST_INPUT;
        items = &PyTuple_GET_ITEM(o, 0);
    }
    else if (PyList_Check(o)) {
        if (PyList_GET_SIZE(o) != n) return ST_INPUT;
        items = &PyList_GET_ITEM(o, 0);
    }
    else {
        return ST_INPUT;
    }
    for (Py_ssize_t i = 0; i < n; i++)
        if (!exact_float(items[i], out + i)) return ST_INPUT;
    return ST_OK;
}

/* Sensed from a tuple of 8 fields, with _check_sensed's finiteness */
static int sensed_from(PyObject *o, sensed_t *s)
{
    static const Py_ssize_t sizes[8] = {3, 3, 3, 3, 4, 3, 4, 3};
    double x[26];
    if (!PyTuple_Check(o) || PyTuple_GET_SIZE(o) != 8) return ST_INPUT;
    int k = 0;
    for (int f = 0; f < 8; f++) {
        int status = sensed_field(PyTuple_GET_ITEM(o, f), x + k, sizes[f]);
        if (status) return status;
        k += (int)sizes[f];
    }
    for (int i = 0; i < 26; i++)
        if (!isfinite(x[i])) return ST_NOT_FINITE;
    s->r_TN_N = v3(x[0], x[1], x[2]);
    s->v_TN_N = v3(x[3], x[4], x[5]);
    s->r_CN_N = v3(x[6], x[7], x[8]);
    s->v_CN_N = v3(x[9], x[10], x[11]);
    s->q_CN = q4(x[12], x[13], x[14], x[15]);
    s->omega_CN_C = v3(x[16], x[17], x[18]);
    s->q_TN = q4(x[19], x[20], x[21], x[22]);
    s->omega_TN_T = v3(x[23], x[24], x[25]);
    return ST_OK;
}

static PyObject *tuple3(vec3 v)
{
    double d[3] = {v.x, v.y, v.z};
    return ebk_tuple_doubles(d, 3);
}

/* item i of the output tuple; 0 with an error set on a failed allocation */
static inline int set_item(PyObject *out, Py_ssize_t i, PyObject *value)
{
    if (value == NULL) return 0;
    PyTuple_SET_ITEM(out, i, value);
    return 1;
}

/* Controller._check_time: a step [t, t + h] starts where the previous one ended (1e-9 slack). */
static int step_time_ok(const ControllerObject *self, double t, double h)
{
    if (!(isfinite(t) && isfinite(h) && h > 0.0)) return 0;
    /* (t < t_next first: t >= t_next passes the slack test too, without computing it) */
    if (self->has_t_next && t < self->t_next && t < self->t_next - 1e-9 * fmax(1.0, fabs(t))) return 0;
    return 1;
}

/* The end of Controller._execute: the executed commands released, the Delta-V sums and the
 * step committed (step and hold). */
static void commit_step(ControllerObject *self, double t1, double dv_printed, double dv_combined)
{
    delay_release(&self->line, t1);
    self->dv_printed = dv_printed;
    self->dv_combined = dv_combined;
    self->has_t_next = 1;
    self->t_next = t1;
    self->n_steps++;
    self->status = ST_OK;
}

/* Controller._step_reference.  Returns a new StepOutput, Py_None (status != 0, nothing
 * changed) or NULL (a Python error: argument types, the random callable, memory). */
static PyObject *Controller_step(ControllerObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 4) {
        PyErr_Format(PyExc_TypeError, "step(t, h, sensed, random) takes 4 arguments, got %zd", nargs);
        return NULL;
    }
    PyObject *t_obj = args[0], *h_obj = args[1], *random = args[3];
    double t, h;
    sensed_t s;
    guidance_errors_t err;
    int status = ST_OK;

    if (!exact_float(t_obj, &t) || !exact_float(h_obj, &h)) { status = ST_INPUT; goto rejected; }
    if (!step_time_ok(self, t, h)) { status = ST_TIME; goto rejected; }
    status = sensed_from(args[2], &s);
    if (status) goto rejected;

    /* 1. control variables and nominal maneuvers, eqs 34-41 */
    status = guidance_errors(&s, self->axis_C, self->d, self->theta_d, self->pointing_law,
                             self->eps_r_dot_mode, &err);
    if (status) goto rejected;
    maneuvers_t nominal = maneuvers(&err, self->gains, self->mass_kg, self->d, &self->inertia_C);

    /* the checks of DelayLine.push and .pieces, before the draws (the reference makes them
     * after its draws, and raises: the re-run in Python draws and raises as it always does) */
    delay_line *line = &self->line;
    double t1 = t + h;
    status = delay_push_check(line, t);
    if (status) goto rejected;
    if (!(t1 >= t)) { status = ST_TIME; goto rejected; }
    if (line->has_horizon && t < line->horizon - 1e-9 * fmax(1.0, fabs(t))) {
        status = ST_RELEASED;
        goto rejected;
    }
    if (!delay_reserve(line, line->n + 1) || !scratch_reserve(self, line->n + 1)) return NULL;

    /* 2. five draws every sample (eq 46) and the issued command (eq 44 or 47) */
    double chi[N_DRAWS];
    for (int i = 0; i < N_DRAWS; i++) {
        PyObject *rnd = PyObject_CallNoArgs(random);
        if (rnd == NULL) return NULL;
        double x = PyFloat_AsDouble(rnd);
        Py_DECREF(rnd);
        if (x == -1.0 && PyErr_Occurred()) return NULL;
        chi[i] = draw_chi(x, self->chi_cm);
    }
    maneuvers_t issued;
    if (self->chi_cm == 0.0) {
        issued = nominal;
    }
    else if (self->inaccuracy_mode == INACCURACY_GAINS) {
        double gains[5];
        inaccurate_gains(self->gains, chi, gains);
        issued = maneuvers(&err, gains, self->mass_kg, self->d, &self->inertia_C);
    }
    else {
        issued = inaccurate_maneuvers(&nominal, chi);
    }
    /* (room again: `random` is any callable, and may have run code that changed the line) */
    if (!delay_reserve(line, line->n + 1) || !scratch_reserve(self, line->n + 1)) return NULL;
    double command[WIDTH] = {issued.f1.x, issued.f1.y, issued.f1.z, issued.f2.x, issued.f2.y,
                             issued.f2.z, issued.tq.x, issued.tq.y, issued.tq.z};

    /* 3.-4. hold and delay (eq 47): the executed maneuvers over [t, t + h] and eq (42).  The
     * sample is pushed into the line's spare slot first; the line, the sums and the
     * bookkeeping change only once the output exists (commit below). */
    delay_line pushed = *line;          /* the line with the new sample, sharing the arrays */
    delay_push(&pushed, t, command);
    Py_ssize_t count;
    status = delay_pieces(&pushed, t, t1, self->dur, self->index, &count);
    if (status) goto rejected;          /* (checked above) */
    double executed[WIDTH], dv_printed, dv_combined;
    hold_average(&pushed, self->dur, self->index, count, h, executed);
    delta_v(&pushed, self->dur, self->index, count, self->mass_kg, self->d_th_m, &dv_printed,
            &dv_combined);
    dv_printed = self->dv_printed + dv_printed;
    dv_combined = self->dv_combined + dv_combined;

    PyObject *out = self->out_type->tp_alloc(self->out_type, 19);
    if (out == NULL) return NULL;
    Py_INCREF(t_obj);
    PyTuple_SET_ITEM(out, 0, t_obj);
    Py_INCREF(h_obj);
    PyTuple_SET_ITEM(out, 1, h_obj);
    if (!(set_item(out, 2, PyFloat_FromDouble(err.eps_r))
          && set_item(out, 3, PyFloat_FromDouble(err.eps_r_dot))
          && set_item(out, 4, PyFloat_FromDouble(err.eps_theta))
          && set_item(out, 5, PyFloat_FromDouble(err.eps_theta_dot))
          && set_item(out, 6, PyFloat_FromDouble(err.pointing_angle))
          && set_item(out, 7, PyFloat_FromDouble(err.eps_a))
          && set_item(out, 8, PyFloat_FromDouble(v3_norm(err.eps_a_dot_N)))
          && set_item(out, 9, PyFloat_FromDouble(err.omega_c))
          && set_item(out, 10, tuple3(nominal.f1))
          && set_item(out, 11, tuple3(nominal.f2))
          && set_item(out, 12, tuple3(nominal.tq))
          && set_item(out, 13, ebk_tuple_doubles(executed, 3))
          && set_item(out, 14, ebk_tuple_doubles(executed + 3, 3))
          && set_item(out, 15, ebk_tuple_doubles(executed + 6, 3))
          && set_item(out, 16, ebk_tuple_doubles(chi, N_DRAWS))
          && set_item(out, 17, PyFloat_FromDouble(dv_printed))
          && set_item(out, 18, PyFloat_FromDouble(dv_combined)))) {
        Py_DECREF(out);
        return NULL;
    }

    /* commit */
    *line = pushed;
    commit_step(self, t1, dv_printed, dv_combined);
    return out;

rejected:
    self->status = status;
    Py_RETURN_NONE;
}

/* Controller._hold_reference: a sample without a valid measurement (guidance.Controller.hold).
 * No sensed state, no draws, no new sample: the line's last sample holds on.  Returns a new
 * (executed 9-tuple, dv_printed, dv_combined) with the state advanced, Py_None (status != 0,
 * nothing changed) or NULL (a Python error: argument types, memory). */
static PyObject *Controller_hold(ControllerObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 2) {
        PyErr_Format(PyExc_TypeError, "hold(t, h) takes 2 arguments, got %zd", nargs);
        return NULL;
    }
    double t, h;
    int status = ST_OK;
    if (!exact_float(args[0], &t) || !exact_float(args[1], &h)) { status = ST_INPUT; goto rejected; }
    if (!step_time_ok(self, t, h)) { status = ST_TIME; goto rejected; }
    delay_line *line = &self->line;
    double t1 = t + h;
    if (!scratch_reserve(self, line->n + 1)) return NULL;
    Py_ssize_t count;
    status = delay_pieces(line, t, t1, self->dur, self->index, &count);
    if (status) goto rejected;
    double executed[WIDTH], dv_printed, dv_combined;
    hold_average(line, self->dur, self->index, count, h, executed);
    delta_v(line, self->dur, self->index, count, self->mass_kg, self->d_th_m, &dv_printed,
            &dv_combined);
    dv_printed = self->dv_printed + dv_printed;
    dv_combined = self->dv_combined + dv_combined;
    PyObject *exec_tuple = ebk_tuple_doubles(executed, WIDTH);
    if (exec_tuple == NULL) return NULL;
    PyObject *out = Py_BuildValue("(Ndd)", exec_tuple, dv_printed, dv_combined);
    if (out == NULL) return NULL;

    /* commit */
    commit_step(self, t1, dv_printed, dv_combined);
    return out;

rejected:
    self->status = status;
    Py_RETURN_NONE;
}

static PyObject *optional_float(int has, double x)
{
    if (has) return PyFloat_FromDouble(x);
    Py_RETURN_NONE;
}

/* (t_next, n_steps, dv_printed, dv_combined, DelayLine.get_state()) */
static PyObject *Controller_get_state(ControllerObject *self, PyObject *Py_UNUSED(ignored))
{
    const delay_line *dl = &self->line;
    PyObject *samples = PyTuple_New(dl->n);
    if (samples == NULL) return NULL;
    for (Py_ssize_t k = 0; k < dl->n; k++) {
        PyObject *sample = Py_BuildValue("(dN)", dl->times[k],
                                         ebk_tuple_doubles(dl->values + k * WIDTH, WIDTH));
        if (sample == NULL) { Py_DECREF(samples); return NULL; }
        PyTuple_SET_ITEM(samples, k, sample);
    }
    return Py_BuildValue("(NLddN)", optional_float(self->has_t_next, self->t_next), self->n_steps,
                         self->dv_printed, self->dv_combined,
                         Py_BuildValue("(diNNN)", dl->delay_s, WIDTH,
                                       optional_float(dl->has_first, dl->t_first),
                                       optional_float(dl->has_horizon, dl->horizon), samples));
}

/* None or a float */
static int parse_optional(PyObject *o, int *has, double *x)
{
    if (o == Py_None) { *has = 0; *x = 0.0; return 1; }
    *x = PyFloat_AsDouble(o);
    if (*x == -1.0 && PyErr_Occurred()) return 0;
    *has = 1;
    return 1;
}

/* set_state(t_next, n_steps, dv_printed, dv_combined, delay_state): the values of get_state
 * (checked by the Python reference's DelayLine.set_state before they come here) */
static PyObject *Controller_set_state(ControllerObject *self, PyObject *args)
{
    PyObject *t_next_obj, *delay_state;
    long long n_steps;
    double dv_printed, dv_combined;
    if (!PyArg_ParseTuple(args, "OLddO:set_state", &t_next_obj, &n_steps, &dv_printed,
                          &dv_combined, &delay_state))
        return NULL;
    int has_t_next;
    double t_next;
    if (!parse_optional(t_next_obj, &has_t_next, &t_next)) return NULL;
    PyObject *first_obj, *horizon_obj, *samples_obj;
    double delay_s;
    int width;
    if (!PyArg_ParseTuple(delay_state, "diOOO:delay_state", &delay_s, &width, &first_obj,
                          &horizon_obj, &samples_obj))
        return NULL;
    if (delay_s != self->line.delay_s || width != WIDTH) {
        PyErr_Format(PyExc_ValueError, "delay_state is for delay_s=%S, width=%d; this line has "
                     "width=%d and another delay_s", PyTuple_GET_ITEM(delay_state, 0), width,
                     WIDTH);
        return NULL;
    }
    int has_first, has_horizon;
    double t_first, horizon;
    if (!parse_optional(first_obj, &has_first, &t_first)
        || !parse_optional(horizon_obj, &has_horizon, &horizon))
        return NULL;
    PyObject *samples = PySequence_Fast(samples_obj, "delay_state samples must be a sequence");
    if (samples == NULL) return NULL;
    Py_ssize_t n = PySequence_Fast_GET_SIZE(samples);
    delay_line fresh = {self->line.delay_s, 0, 0, NULL, NULL, has_first, has_horizon, t_first,
                        horizon};
    if (!delay_reserve(&fresh, n > 0 ? n : 1)) { Py_DECREF(samples); return NULL; }
    for (Py_ssize_t k = 0; k < n; k++) {
        PyObject *sample = PySequence_Fast_GET_ITEM(samples, k), *values;
        if (!PyArg_ParseTuple(sample, "dO:delay_state sample", fresh.times + k, &values)
            || !ebk_doubles(values, fresh.values + k * WIDTH, WIDTH, "delay_state sample values")) {
            PyMem_Free(fresh.times);
            PyMem_Free(fresh.values);
            Py_DECREF(samples);
            return NULL;
        }
    }
    Py_DECREF(samples);
    fresh.n = n;
    if (!scratch_reserve(self, fresh.cap)) {
        PyMem_Free(fresh.times);
        PyMem_Free(fresh.values);
        return NULL;
    }
    PyMem_Free(self->line.times);
    PyMem_Free(self->line.values);
    self->line = fresh;
    self->has_t_next = has_t_next;
    self->t_next = t_next;
    self->n_steps = n_steps;
    self->dv_printed = dv_printed;
    self->dv_combined = dv_combined;
    Py_RETURN_NONE;
}

static PyObject *Controller_new(PyTypeObject *type, PyObject *args, PyObject *kwds)
{
    PyObject *axis_obj, *inertia_obj, *gains_obj, *out_type;
    double d, theta_d, mass_kg, chi_cm, d_th_m, delay_s;
    int law, mode, inaccuracy;
    static char *kwlist[] = {"axis_C", "d", "theta_d", "pointing_law", "eps_r_dot_mode",
                             "mass_kg", "inertia_C", "gains", "chi_cm", "inaccuracy_mode",
                             "d_th_m", "delay_s", "out_type", NULL};
    if (!PyArg_ParseTupleAndKeywords(args, kwds, "OddiidOOdiddO:Controller", kwlist, &axis_obj,
                                     &d, &theta_d, &law, &mode, &mass_kg, &inertia_obj,
                                     &gains_obj, &chi_cm, &inaccuracy, &d_th_m, &delay_s,
                                     &out_type))
        return NULL;
    if (law < LAW_COSINE || law > LAW_VECTOR || mode < MODE_DERIVATIVE || mode > MODE_LITERAL
        || inaccuracy < INACCURACY_GAINS || inaccuracy > INACCURACY_MANEUVERS) {
        PyErr_Format(PyExc_ValueError, "pointing_law %d, eps_r_dot_mode %d, inaccuracy_mode %d: "
                     "indices into guidance.POINTING_LAWS, EPS_R_DOT_MODES, INACCURACY_MODES",
                     law, mode, inaccuracy);
        return NULL;
    }
    if (!PyType_Check(out_type) || !PyType_IsSubtype((PyTypeObject *)out_type, &PyTuple_Type)) {
        PyErr_SetString(PyExc_TypeError, "out_type must be a tuple subclass (guidance.StepOutput)");
        return NULL;
    }
    ControllerObject *self = (ControllerObject *)type->tp_alloc(type, 0);
    if (self == NULL) return NULL;
    /* tp_alloc zeroed the struct: empty line, no t_next, zero sums */
    if (!ebk_vec3(axis_obj, &self->axis_C, "axis_C")
        || !ebk_mat3(inertia_obj, &self->inertia_C, "inertia_C")
        || !ebk_doubles(gains_obj, self->gains, 5, "gains")) {
        Py_DECREF(self);
        return NULL;
    }
    self->d = d;
    self->theta_d = theta_d;
    self->pointing_law = law;
    self->eps_r_dot_mode = mode;
    self->mass_kg = mass_kg;
    self->chi_cm = chi_cm;
    self->inaccuracy_mode = inaccuracy;
    self->d_th_m = d_th_m;
    self->line.delay_s = delay_s;
    Py_INCREF(out_type);
    self->out_type = (PyTypeObject *)out_type;
    if (!delay_reserve(&self->line, 8) || !scratch_reserve(self, 8)) {
        Py_DECREF(self);
        return NULL;
    }
    return (PyObject *)self;
}

static void Controller_dealloc(ControllerObject *self)
{
    PyMem_Free(self->line.times);
    PyMem_Free(self->line.values);
    PyMem_Free(self->dur);
    PyMem_Free(self->index);
    Py_XDECREF(self->out_type);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static PyObject *Controller_get_status(ControllerObject *self, void *Py_UNUSED(closure))
{
    return PyLong_FromLong(self->status);
}

static PyObject *Controller_get_len(ControllerObject *self, void *Py_UNUSED(closure))
{
    return PyLong_FromSsize_t(self->line.n);
}

static PyMethodDef Controller_methods[] = {
    {"step", (PyCFunction)(void (*)(void))Controller_step, METH_FASTCALL,
     "step(t, h, sensed, random) -> StepOutput, or None on a nonzero status (nothing changed)"},
    {"hold", (PyCFunction)(void (*)(void))Controller_hold, METH_FASTCALL,
     "hold(t, h) -> (executed 9-tuple, dv_printed, dv_combined), or None on a nonzero status: "
     "a sample without a valid measurement, the last command held"},
    {"get_state", (PyCFunction)Controller_get_state, METH_NOARGS,
     "get_state() -> (t_next, n_steps, dv_printed, dv_combined, DelayLine state)"},
    {"set_state", (PyCFunction)Controller_set_state, METH_VARARGS,
     "set_state(t_next, n_steps, dv_printed, dv_combined, delay_state)"},
    {NULL, NULL, 0, NULL},
};

static PyGetSetDef Controller_getset[] = {
    {"status", (getter)Controller_get_status, NULL,
     "status of the latest step: 0 ok, else why it was left to the Python reference", NULL},
    {"delay_samples", (getter)Controller_get_len, NULL, "samples held by the delay line", NULL},
    {NULL, NULL, NULL, NULL, NULL},
};

static PyTypeObject ControllerType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "eddybrake._ccontroller.Controller",
    .tp_doc = "The compiled controller step (mirror of eddybrake.guidance.Controller).",
    .tp_basicsize = sizeof(ControllerObject),
    .tp_itemsize = 0,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_new = Controller_new,
    .tp_dealloc = (destructor)Controller_dealloc,
    .tp_methods = Controller_methods,
    .tp_getset = Controller_getset,
};

static struct PyModuleDef ccontroller_module = {
    PyModuleDef_HEAD_INIT,
    .m_name = "eddybrake._ccontroller",
    .m_doc = "Compiled controller step of eddybrake.guidance (same operations, same bits).",
    .m_size = -1,
};

PyMODINIT_FUNC PyInit__ccontroller(void)
{
    if (PyType_Ready(&ControllerType) < 0) return NULL;
    PyObject *m = PyModule_Create(&ccontroller_module);
    if (m == NULL) return NULL;
    Py_INCREF(&ControllerType);
    if (PyModule_AddObject(m, "Controller", (PyObject *)&ControllerType) < 0) {
        Py_DECREF(&ControllerType);
        Py_DECREF(m);
        return NULL;
    }
    if (PyModule_AddIntConstant(m, "WIDTH", WIDTH) < 0) { Py_DECREF(m); return NULL; }
    return m;
}
