/* eddybrake._cbodies: the compiled step of bodies.TargetModel and bodies.ChaserModel.
 *
 * The C mirror of the Python reference, function for function and in the same operation order
 * (built with -ffp-contract=off, tools/build_ccore.py), so that a compiled step gives the
 * Python step's bits (tests/test_compiled_bodies.py):
 *
 *   Python                                   here
 *   orbit._gravity_coefficient                gravity_coefficient
 *   orbit.gravity_acceleration, gravity_force   gravity_acceleration, gravity_force
 *   gravity_gradient.gravity_gradient_torque    gravity_gradient_torque
 *   eddy.eddy_source                            eddy_source
 *   eddy.induced_moment_body                    induced_moment_body
 *   eddy.moment_torque, eddy.moment_force       moment_torque, moment_force
 *   eddy.chaser_reactions                       chaser_reactions
 *   bodies.gravity_rate, bodies.coil_pose       gravity_rate, coil_free_fall_pose
 *   bodies.substeps                             substeps
 *   TargetModel.coil_field_at                   target_coil_field
 *   TargetModel.stage_loads, _weighted_loads    target_stage_loads, target_weighted_loads
 *   TargetModel.step                            TargetCore.step
 *   ChaserModel.loads, step, coil_outputs       chaser_loads, ChaserCore.step, .coil_outputs
 *   rigid_body.rk4_step                         rb_rk4_step (rigid_body.h)
 *   coil.*                                      coil_field.h
 *
 * A type holds a model's constant parameters (made once by the model's constructor); its step
 * takes the state and the inputs of the step and returns the new state (and the target's step
 * averages), or None where the Python step raises ValueError (bad input, non-finite state): the
 * model then re-runs the step in Python, which raises its own message.  The IGRF synthesis
 * stays in Python (TargetModel._igrf_over_step): the step gets B_E0 and B_E_rate. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include "vec3.h"
#include "coil_field.h"
#include "rigid_body.h"

/* statuses of this module (rigid_body.h: first free status RB_LOADS_FAILED) */
enum { BODIES_E_GRAVITY = RB_LOADS_FAILED, BODIES_E_COIL, BODIES_E_ARG };

/* --- orbit ------------------------------------------------------------------------------- */

/* orbit._gravity_coefficient: -mu/|r|^3 for mu != 0; status where it raises */
static int gravity_coefficient(vec3 r, double mu, double *k)
{
    double r2;
    if (!(mu > 0.0)) return BODIES_E_GRAVITY;
    r2 = r.x * r.x + r.y * r.y + r.z * r.z;
    if (r2 == 0.0) return BODIES_E_GRAVITY;
    *k = -mu / (r2 * sqrt(r2));
    return 0;
}

/* orbit.gravity_acceleration: (-mu/|r|^3) r; zero for mu = 0 */
static int gravity_acceleration(vec3 r, double mu, vec3 *g)
{
    double k;
    int st;
    if (mu == 0.0) { *g = V3_ZERO; return 0; }
    if ((st = gravity_coefficient(r, mu, &k)) != 0) return st;
    *g = v3(k * r.x, k * r.y, k * r.z);
    return 0;
}

/* orbit.gravity_force: ((-mu/|r|^3) m) r; zero for mu = 0 */
static int gravity_force(vec3 r, double mass, double mu, vec3 *F)
{
    double k;
    int st;
    if (mu == 0.0) { *F = V3_ZERO; return 0; }
    if ((st = gravity_coefficient(r, mu, &k)) != 0) return st;
    k = k * mass;
    *F = v3(k * r.x, k * r.y, k * r.z);
    return 0;
}

/* --- gravity_gradient -------------------------------------------------------------------- */

/* gravity_gradient.gravity_gradient_torque: 3 mu/|R|^5 R x (I R), body axes */
static vec3 gravity_gradient_torque(double mu, vec3 r, const mat3 *I)
{
    vec3 i = m3_vec(I, r);
    double R2 = r.x * r.x + r.y * r.y + r.z * r.z;
    double k = 3.0 * mu / (R2 * R2 * sqrt(R2));
    return v3(k * (r.y * i.z - r.z * i.y), k * (r.z * i.x - r.x * i.z), k * (r.x * i.y - r.y * i.x));
}

/* --- eddy -------------------------------------------------------------------------------- */

/* eddy.eddy_source: omega x B - dB/dt, seed 000 eqs (2)-(3) */
static vec3 eddy_source(vec3 o, vec3 B, vec3 dB)
{
    return v3(o.y * B.z - o.z * B.y - dB.x, o.z * B.x - o.x * B.z - dB.y, o.x * B.y - o.y * B.x - dB.z);
}

/* eddy.induced_moment_body: C M_eff,B C^T Omega_N, seed 000 eqs (3), (5) */
static vec3 induced_moment_body(const mat3 *M, const mat3 *C, vec3 Omega_N)
{
    return m3_vec(C, m3_vec(M, m3_t_vec(C, Omega_N)));
}

/* eddy.moment_torque: m x B, seed 000 eq (6) */
static vec3 moment_torque(vec3 m, vec3 B) { return v3_cross(m, B); }

/* eddy.moment_force: Lambda m, seed 000 eq (7) */
static vec3 moment_force(const mat3 *L, vec3 m) { return m3_vec(L, m); }

/* eddy.chaser_reactions: F_tc = -F_ct, T_tc = -(T_ct + r x F_ct), seed 000 eqs (8)-(9) */
static void chaser_reactions(vec3 F, vec3 T, vec3 r, vec3 *F_tc, vec3 *T_tc)
{
    *F_tc = v3(-F.x, -F.y, -F.z);
    *T_tc = v3(-(T.x + r.y * F.z - r.z * F.y), -(T.y + r.z * F.x - r.x * F.z),
               -(T.z + r.x * F.y - r.y * F.x));
}

/* --- bodies ------------------------------------------------------------------------------ */

/* bodies.substeps: max(1, ceil(h/internal - 1e-9)); 0 where Python's math.ceil raises or the
 * count does not fit */
static long substeps(double h, double internal)
{
    double x = ceil(h / internal - 1e-9);
    if (!isfinite(x) || x > 1e9) return 0;
    return x < 1.0 ? 1 : (long)x;
}

/* bodies.gravity_rate: -mu/r^3 (v - 3 (r.v)/r^2 r) */
static vec3 gravity_rate(vec3 r, vec3 v, double mu)
{
    double r2;
    if (mu == 0.0) return V3_ZERO;
    r2 = v3_dot(r, r);
    return v3_scale(-mu / (r2 * sqrt(r2)), v3_axpy(-3.0 * v3_dot(r, v) / r2, r, v));
}

/* bodies.coil_pose: free-fall Taylor series of the centre, Rodrigues rotation of the axis */
static void coil_free_fall_pose(double tau, vec3 centre, vec3 velocity, vec3 g, vec3 g_rate,
                                vec3 axis, vec3 omega, vec3 *centre_out, vec3 *axis_out)
{
    vec3 w, c;
    double angle2, angle;
    *centre_out = v3_axpy(tau * tau * tau / 6.0, g_rate,
                          v3_axpy(0.5 * tau * tau, g, v3_axpy(tau, velocity, centre)));
    w = v3_scale(tau, omega);
    angle2 = v3_dot(w, w);
    if (angle2 == 0.0) { *axis_out = axis; return; }
    angle = sqrt(angle2);
    c = v3_cross(w, axis);
    *axis_out = v3_axpy((1.0 - cos(angle)) / angle2, v3_cross(w, c),
                        v3_axpy(sin(angle) / angle, c, axis));
}

/* ========================================================================================= */
/* TargetCore                                                                                */

typedef struct {
    PyObject_HEAD
    double mass, mu, internal;
    mat3 I, Iinv, M_eff;
    int gravity, gravity_gradient, coil_eddy, exact, earth, earth_rate;  /* earth: 0 off 1 dipole 2 igrf */
    vec3 m_earth;
    /* the coil of the last step: its constants (coil.loop_field_and_jacobian_fn, or the
     * turns = 1 coil of loop_moment) kept while N I and a stay */
    double NI, a;
    int coil_status;
    coil_loop loop;
} TargetCore;

/* inputs of one step, and the RK4-weighted sums (TargetModel._sums) */
typedef struct {
    const TargetCore *core;
    double t0;
    vec3 centre, velocity, axis, omega_C, g, g_rate, BE0, BE_rate;
    int coil;                       /* coil_eddy and N I != 0 */
    vec3 sum_F, sum_T, sum_B, sum_Tc;
} target_step;

/* TargetModel.coil_field_at */
static int target_coil_field(const target_step *st, vec3 r, vec3 c, vec3 n, vec3 *B, mat3 *L)
{
    const TargetCore *k = st->core;
    if (k->coil_status) return BODIES_E_COIL;
    if (!k->exact) {
        vec3 m;
        int s = coil_loop_moment(&k->loop, n, &m);
        if (s) return BODIES_E_COIL;
        return coil_dipole_field_and_jacobian(m, v3_sub(r, c), B, L) ? BODIES_E_COIL : 0;
    }
    return coil_loop_field_and_jacobian(&k->loop, c, n, r, B, L) ? BODIES_E_COIL : 0;
}

/* TargetModel.stage_loads: F_N, T_T and (when the coil acts) the reaction F_tc, T_tc, B_c, T_c_T */
static int target_stage_loads(const target_step *st, double t, const rb_state *s, vec3 *F_out,
                              vec3 *T_out, int *has_reaction, vec3 reaction[4])
{
    const TargetCore *k = st->core;
    vec3 r = s->r, v = s->v, F = V3_ZERO, T = V3_ZERO, w_N, Omega = V3_ZERO, T_N = V3_ZERO;
    vec3 c = V3_ZERO, n, B_c = V3_ZERO, B_E = V3_ZERO, m;
    mat3 C = quat_to_dcm(s->q), L_c, L_E;
    int earth = k->earth != 0, st_;
    *has_reaction = 0;
    if (k->gravity && (st_ = gravity_force(r, k->mass, k->mu, &F)) != 0) return st_;
    if (k->gravity_gradient) T = gravity_gradient_torque(k->mu, m3_t_vec(&C, r), &k->I);
    if (!(st->coil || earth)) { *F_out = F; *T_out = T; return 0; }
    w_N = m3_vec(&C, s->w);
    if (st->coil) {
        coil_free_fall_pose(t - st->t0, st->centre, st->velocity, st->g, st->g_rate, st->axis,
                            st->omega_C, &c, &n);
        if ((st_ = target_coil_field(st, r, c, n, &B_c, &L_c)) != 0) return st_;
        Omega = eddy_source(v3_sub(w_N, st->omega_C), B_c, V3_ZERO);
    }
    if (earth) {
        vec3 dB_E, Omega_E;
        if (k->earth == 1) {
            if (coil_dipole_field_and_jacobian(k->m_earth, r, &B_E, &L_E)) return BODIES_E_GRAVITY;
            dB_E = k->earth_rate ? m3_vec(&L_E, v) : V3_ZERO;
        } else {                    /* IGRF: linear in time over the step, no force */
            B_E = v3_axpy(t - st->t0, st->BE_rate, st->BE0);
            dB_E = k->earth_rate ? st->BE_rate : V3_ZERO;
        }
        Omega_E = eddy_source(w_N, B_E, dB_E);
        Omega = st->coil ? v3_add(Omega, Omega_E) : Omega_E;
    }
    m = induced_moment_body(&k->M_eff, &C, Omega);
    if (st->coil) {
        vec3 F_c = moment_force(&L_c, m);
        T_N = moment_torque(m, B_c);
        F = v3_add(F, F_c);
        chaser_reactions(F_c, T_N, v3_sub(r, c), &reaction[0], &reaction[1]);
        reaction[2] = B_c;
        reaction[3] = m3_t_vec(&C, T_N);
        *has_reaction = 1;
    }
    if (earth) {
        vec3 T_E = moment_torque(m, B_E);
        T_N = st->coil ? v3_add(T_N, T_E) : T_E;
        if (k->earth == 1) F = v3_add(F, moment_force(&L_E, m));
    }
    *F_out = F;
    *T_out = v3_add(T, m3_t_vec(&C, T_N));
    return 0;
}

/* TargetModel._weighted_loads: the rb_loads_fn of the target's RK4 */
static int target_weighted_loads(void *ctx, double t, const rb_state *s, double w, vec3 *F_N,
                                 vec3 *T_B)
{
    target_step *st = ctx;
    vec3 reaction[4];
    int has_reaction, status = target_stage_loads(st, t, s, F_N, T_B, &has_reaction, reaction);
    if (status) return status;
    if (has_reaction) {
        st->sum_F = v3_axpy(w, reaction[0], st->sum_F);
        st->sum_T = v3_axpy(w, reaction[1], st->sum_T);
        st->sum_B = v3_axpy(w, reaction[2], st->sum_B);
        st->sum_Tc = v3_axpy(w, reaction[3], st->sum_Tc);
    }
    return 0;
}

static int as_double(PyObject *o, double *x)
{
    *x = PyFloat_AsDouble(o);
    return !(*x == -1.0 && PyErr_Occurred());
}

/* the tuple (a, b) of two 3-tuples (loads: force, torque) */
static PyObject *vec3_pair(vec3 a, vec3 b)
{
    PyObject *pa = ebk_tuple_vec3(a), *pb = pa ? ebk_tuple_vec3(b) : NULL, *res;
    res = pb ? PyTuple_Pack(2, pa, pb) : NULL;
    Py_XDECREF(pa);
    Py_XDECREF(pb);
    return res;
}

static int TargetCore_init(TargetCore *self, PyObject *args, PyObject *kwds)
{
    PyObject *oI, *oIinv, *oM, *om;
    static char *kwlist[] = {"mass_kg", "inertia", "inertia_inv", "M_eff", "mu", "gravity",
                             "gravity_gradient", "coil_eddy", "exact", "earth_field",
                             "earth_field_rate", "m_earth_N", "internal_step_s", NULL};
    if (!PyArg_ParseTupleAndKeywords(args, kwds, "dOOOdppppipOd:TargetCore", kwlist, &self->mass,
                                     &oI, &oIinv, &oM, &self->mu, &self->gravity,
                                     &self->gravity_gradient, &self->coil_eddy, &self->exact,
                                     &self->earth, &self->earth_rate, &om, &self->internal))
        return -1;
    if (!ebk_mat3(oI, &self->I, "inertia") || !ebk_mat3(oIinv, &self->Iinv, "inertia_inv")
        || !ebk_mat3(oM, &self->M_eff, "M_eff") || !ebk_vec3(om, &self->m_earth, "m_earth_N"))
        return -1;
    if (self->earth < 0 || self->earth > 2) {
        PyErr_SetString(PyExc_ValueError, "earth_field must be 0 (off), 1 (dipole) or 2 (igrf)");
        return -1;
    }
    self->NI = NAN;                 /* no coil yet: made on the first step */
    self->a = NAN;
    self->coil_status = BODIES_E_COIL;
    return 0;
}

/* The inputs of a step from the Python arguments (centre, velocity, axis, NI, a, omega_C, B_E0,
 * B_E_rate), the coil's constants (kept while N I and a stay) and the Taylor terms of the coil's
 * free fall (TargetModel.coil_pose): 1 ok, 0 with a Python error (argument conversion), -1 where
 * the Python raises (ValueError: bad coil centre for gravity). */
static int target_inputs(TargetCore *self, PyObject *const *args, double t0, target_step *st)
{
    double NI, a;
    if (!ebk_vec3(args[0], &st->centre, "centre_N") || !ebk_vec3(args[1], &st->velocity, "velocity_N")
        || !ebk_vec3(args[2], &st->axis, "axis_N") || !as_double(args[3], &NI)
        || !as_double(args[4], &a) || !ebk_vec3(args[5], &st->omega_C, "omega_CN_N")
        || !ebk_vec3(args[6], &st->BE0, "B_E0") || !ebk_vec3(args[7], &st->BE_rate, "B_E_rate"))
        return 0;
    st->core = self;
    st->t0 = t0;
    st->sum_F = st->sum_T = st->sum_B = st->sum_Tc = V3_ZERO;
    st->coil = self->coil_eddy && NI != 0.0;
    if (!st->coil) return 1;
    if (!(NI == self->NI && a == self->a)) {
        self->coil_status = coil_loop_init(1.0, NI, a, &self->loop);
        self->NI = NI;
        self->a = a;
    }
    if (gravity_acceleration(st->centre, self->mu, &st->g)) return -1;
    st->g_rate = gravity_rate(st->centre, st->velocity, self->mu);
    return 1;
}

/* step(t, h, state, centre, velocity, axis, NI, a, omega_C, B_E0, B_E_rate)
 *   -> (state, F_tc_avg, T_tc_avg, B_coil, F_eddy, T_eddy_T), or None where Python raises */
static PyObject *TargetCore_step(TargetCore *self, PyObject *const *args, Py_ssize_t nargs)
{
    double t, h, dt, k;
    long n;
    int ok;
    rb_state s;
    target_step st;
    vec3 F_tc, out[5];
    PyObject *items[6], *res;
    if (nargs != 11) {
        PyErr_SetString(PyExc_TypeError, "TargetCore.step takes 11 arguments");
        return NULL;
    }
    if (!as_double(args[0], &t) || !as_double(args[1], &h) || !rb_from_py(args[2], &s)) return NULL;
    ok = target_inputs(self, args + 3, t, &st);
    if (ok == 0) return NULL;
    if (ok < 0) Py_RETURN_NONE;
    n = substeps(h, self->internal);
    if (n == 0) Py_RETURN_NONE;
    dt = h / (double)n;
    for (long i = 0; i < n; i++)
        if (rb_rk4_step(&s, t + (double)i * dt, dt, self->mass, &self->I, &self->Iinv,
                        target_weighted_loads, &st, 1, &s))
            Py_RETURN_NONE;
    k = 1.0 / (double)n;
    F_tc = v3_scale(k, st.sum_F);
    out[0] = F_tc;
    out[1] = v3_scale(k, st.sum_T);
    out[2] = v3_scale(k, st.sum_B);
    out[3] = v3_neg(F_tc);
    out[4] = v3_scale(k, st.sum_Tc);
    items[0] = rb_to_py(&s);
    for (int i = 0; i < 5; i++) items[i + 1] = items[0] ? ebk_tuple_vec3(out[i]) : NULL;
    res = NULL;
    if (items[0] && items[1] && items[2] && items[3] && items[4] && items[5])
        res = PyTuple_Pack(6, items[0], items[1], items[2], items[3], items[4], items[5]);
    for (int i = 0; i < 6; i++) Py_XDECREF(items[i]);
    return res;
}

/* loads(t, t0, state, centre, velocity, axis, NI, a, omega_C, B_E0, B_E_rate) -> (F_N, T_T) of
 * TargetModel.loads at a stage state of the step that started at t0, or None where Python raises */
static PyObject *TargetCore_loads(TargetCore *self, PyObject *const *args, Py_ssize_t nargs)
{
    double t, t0;
    int ok, has_reaction;
    rb_state s;
    target_step st;
    vec3 F, T, reaction[4];
    if (nargs != 11) {
        PyErr_SetString(PyExc_TypeError, "TargetCore.loads takes 11 arguments");
        return NULL;
    }
    if (!as_double(args[0], &t) || !as_double(args[1], &t0) || !rb_from_py(args[2], &s)) return NULL;
    ok = target_inputs(self, args + 3, t0, &st);
    if (ok == 0) return NULL;
    if (ok < 0 || target_stage_loads(&st, t, &s, &F, &T, &has_reaction, reaction)) Py_RETURN_NONE;
    return vec3_pair(F, T);
}

static PyMethodDef TargetCore_methods[] = {
    {"step", (PyCFunction)(void (*)(void))TargetCore_step, METH_FASTCALL,
     "step(t, h, state, centre_N, velocity_N, axis_N, ampere_turns_A, radius_m, omega_CN_N, "
     "B_E0, B_E_rate) -> (state, F_tc_avg_N, T_tc_avg_N, B_coil_N, F_eddy_N, T_eddy_T), or None "
     "where TargetModel.step raises"},
    {"loads", (PyCFunction)(void (*)(void))TargetCore_loads, METH_FASTCALL,
     "loads(t, t0, state, centre_N, velocity_N, axis_N, ampere_turns_A, radius_m, omega_CN_N, "
     "B_E0, B_E_rate) -> (F_N, T_T) of TargetModel.loads, or None where it raises"},
    {NULL, NULL, 0, NULL}
};

static PyTypeObject TargetCoreType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "eddybrake._cbodies.TargetCore",
    .tp_basicsize = sizeof(TargetCore),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "The constant parameters of a TargetModel and its compiled step.",
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)TargetCore_init,
    .tp_methods = TargetCore_methods,
};

/* ========================================================================================= */
/* ChaserCore                                                                                */

typedef struct {
    PyObject_HEAD
    double mass, mu, internal;
    mat3 I, Iinv;
    vec3 offset, axis;
    int conserve, coil_status;
    coil_loop coil;                 /* the coil of coil.loop_moment (turns, current, radius) */
} ChaserCore;

typedef struct {
    const ChaserCore *core;
    vec3 F_held, T_man, F_tc, T_tc;
} chaser_step;

/* ChaserModel.loads */
static int chaser_loads(void *ctx, double t, const rb_state *s, double w, vec3 *F_N, vec3 *T_B)
{
    const chaser_step *st = ctx;
    const ChaserCore *k = st->core;
    mat3 C = quat_to_dcm(s->q);
    vec3 Fg, T_N;
    int status = gravity_force(s->r, k->mass, k->mu, &Fg);
    (void)t;
    (void)w;
    if (status) return status;
    *F_N = v3_add(Fg, st->F_held);
    T_N = v3_add(st->T_tc, v3_cross(m3_vec(&C, k->offset), st->F_tc));
    *T_B = v3_add(m3_t_vec(&C, T_N), st->T_man);
    return 0;
}

static int ChaserCore_init(ChaserCore *self, PyObject *args, PyObject *kwds)
{
    PyObject *oI, *oIinv, *oo, *oa;
    double turns, current, radius;
    static char *kwlist[] = {"mass_kg", "inertia", "inertia_inv", "mu", "coil_offset_C",
                             "coil_axis_C", "coil_turns", "coil_current_A", "coil_radius_m",
                             "internal_step_s", "conserve", NULL};
    if (!PyArg_ParseTupleAndKeywords(args, kwds, "dOOdOOddddp:ChaserCore", kwlist, &self->mass,
                                     &oI, &oIinv, &self->mu, &oo, &oa, &turns, &current, &radius,
                                     &self->internal, &self->conserve))
        return -1;
    if (!ebk_mat3(oI, &self->I, "inertia") || !ebk_mat3(oIinv, &self->Iinv, "inertia_inv")
        || !ebk_vec3(oo, &self->offset, "coil_offset_C") || !ebk_vec3(oa, &self->axis, "coil_axis_C"))
        return -1;
    self->coil_status = coil_loop_init(turns, current, radius, &self->coil);
    return 0;
}

/* step(t, h, state, F_held_N, T_man_C, F_tc_N, T_tc_N) -> state, or None where Python raises */
static PyObject *ChaserCore_step(ChaserCore *self, PyObject *const *args, Py_ssize_t nargs)
{
    double t, h, dt;
    long n;
    rb_state s;
    chaser_step st;
    if (nargs != 7) {
        PyErr_SetString(PyExc_TypeError, "ChaserCore.step takes 7 arguments");
        return NULL;
    }
    if (!as_double(args[0], &t) || !as_double(args[1], &h) || !rb_from_py(args[2], &s)
        || !ebk_vec3(args[3], &st.F_held, "F_held_N") || !ebk_vec3(args[4], &st.T_man, "T_man_C")
        || !ebk_vec3(args[5], &st.F_tc, "F_tc_N") || !ebk_vec3(args[6], &st.T_tc, "T_tc_N"))
        return NULL;
    st.core = self;
    n = substeps(h, self->internal);
    if (n == 0) Py_RETURN_NONE;
    dt = h / (double)n;
    for (long i = 0; i < n; i++)
        if (rb_rk4_step(&s, t + (double)i * dt, dt, self->mass, &self->I, &self->Iinv,
                        chaser_loads, &st, self->conserve, &s))
            Py_RETURN_NONE;
    return rb_to_py(&s);
}

/* loads(t, state, F_held_N, T_man_C, F_tc_N, T_tc_N) -> (F_N, T_C) of ChaserModel.loads, or None
 * where it raises */
static PyObject *ChaserCore_loads(ChaserCore *self, PyObject *const *args, Py_ssize_t nargs)
{
    double t;
    rb_state s;
    chaser_step st;
    vec3 F, T;
    if (nargs != 6) {
        PyErr_SetString(PyExc_TypeError, "ChaserCore.loads takes 6 arguments");
        return NULL;
    }
    if (!as_double(args[0], &t) || !rb_from_py(args[1], &s)
        || !ebk_vec3(args[2], &st.F_held, "F_held_N") || !ebk_vec3(args[3], &st.T_man, "T_man_C")
        || !ebk_vec3(args[4], &st.F_tc, "F_tc_N") || !ebk_vec3(args[5], &st.T_tc, "T_tc_N"))
        return NULL;
    st.core = self;
    if (chaser_loads(&st, t, &s, 0.0, &F, &T)) Py_RETURN_NONE;
    return vec3_pair(F, T);
}

/* coil_outputs(state) -> (centre, velocity, axis, omega_N, moment), or None where Python raises */
static PyObject *ChaserCore_coil_outputs(ChaserCore *self, PyObject *arg)
{
    rb_state s;
    mat3 C;
    vec3 lever, omega_N, axis, out[5];
    PyObject *items[5], *res = NULL;
    if (!rb_from_py(arg, &s)) return NULL;
    C = quat_to_dcm(s.q);
    lever = m3_vec(&C, self->offset);
    omega_N = m3_vec(&C, s.w);
    axis = m3_vec(&C, self->axis);
    if (self->coil_status || coil_loop_moment(&self->coil, axis, &out[4])) Py_RETURN_NONE;
    out[0] = v3_add(s.r, lever);
    out[1] = v3_add(s.v, v3_cross(omega_N, lever));
    out[2] = axis;
    out[3] = omega_N;
    for (int i = 0; i < 5; i++) items[i] = ebk_tuple_vec3(out[i]);
    if (items[0] && items[1] && items[2] && items[3] && items[4])
        res = PyTuple_Pack(5, items[0], items[1], items[2], items[3], items[4]);
    for (int i = 0; i < 5; i++) Py_XDECREF(items[i]);
    return res;
}

static PyMethodDef ChaserCore_methods[] = {
    {"step", (PyCFunction)(void (*)(void))ChaserCore_step, METH_FASTCALL,
     "step(t, h, state, F_held_N, T_man_C, F_tc_N, T_tc_N) -> state, or None where "
     "ChaserModel.step raises"},
    {"loads", (PyCFunction)(void (*)(void))ChaserCore_loads, METH_FASTCALL,
     "loads(t, state, F_held_N, T_man_C, F_tc_N, T_tc_N) -> (F_N, T_C) of ChaserModel.loads, or "
     "None where it raises"},
    {"coil_outputs", (PyCFunction)ChaserCore_coil_outputs, METH_O,
     "coil_outputs(state) -> (coil_centre_N, coil_velocity_N, coil_axis_N, omega_CN_N, "
     "coil_moment_N), or None where ChaserModel.coil_outputs raises"},
    {NULL, NULL, 0, NULL}
};

static PyTypeObject ChaserCoreType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "eddybrake._cbodies.ChaserCore",
    .tp_basicsize = sizeof(ChaserCore),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "The constant parameters of a ChaserModel and its compiled step.",
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)ChaserCore_init,
    .tp_methods = ChaserCore_methods,
};

static struct PyModuleDef cbodies_module = {
    PyModuleDef_HEAD_INIT, "eddybrake._cbodies",
    "Compiled steps of eddybrake.bodies.TargetModel and ChaserModel (see bodies.py).", -1,
    NULL, NULL, NULL, NULL, NULL
};

PyMODINIT_FUNC PyInit__cbodies(void)
{
    PyObject *m;
    if (PyType_Ready(&TargetCoreType) < 0 || PyType_Ready(&ChaserCoreType) < 0) return NULL;
    m = PyModule_Create(&cbodies_module);
    if (m == NULL) return NULL;
    Py_INCREF(&TargetCoreType);
    if (PyModule_AddObject(m, "TargetCore", (PyObject *)&TargetCoreType) < 0) {
        Py_DECREF(&TargetCoreType);
        Py_DECREF(m);
        return NULL;
    }
    Py_INCREF(&ChaserCoreType);
    if (PyModule_AddObject(m, "ChaserCore", (PyObject *)&ChaserCoreType) < 0) {
        Py_DECREF(&ChaserCoreType);
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
