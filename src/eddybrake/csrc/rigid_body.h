/* The 6-DOF rigid body and its RK4 step for the compiled hot path: the C mirror of
 * src/eddybrake/rigid_body.py (angular_acceleration, derivative, rk4_stage, rk4_combine,
 * with_unit_quaternion, rk4_step, project_rotational_invariants, angular_momentum_N,
 * rotational_kinetic_energy), function for function and in the same operation order, so that
 * (built with -ffp-contract=off, see tools/build_ccore.py) it gives the Python reference's bits.
 * tests/test_compiled_rigid.py holds the two together through the test-only module _crigid.c.
 *
 * State: r_N [m], v_N [m/s], q_BN (scalar first; quat_to_dcm(q_BN) = dcm_NB), omega_BN_B
 * [rad/s]; the same 13 floats as the Python tuple, in the same order (rb_to_doubles).
 *
 * Errors: rb_rk4_step returns a status (0 ok) where the Python raises ValueError, and never
 * writes *out on failure; the caller then re-runs the step with the Python reference, which
 * raises its own clear message. */
#ifndef EDDYBRAKE_RIGID_BODY_H
#define EDDYBRAKE_RIGID_BODY_H

#include <math.h>
#include "vec3.h"

typedef struct { vec3 r, v; quat q; vec3 w; } rb_state;

/* Loads at one RK4 stage: total force in N [N] and torque about the COG in body axes [N m] at
 * time t and the stage state s (unit quaternion); weight = the stage's RK4 quadrature weight
 * (RB_RK4_WEIGHTS: sum w_i Q_i over the four calls is the RK4 mean of Q over the step).
 * Called once per stage, in order.  Return 0, or a nonzero status (>= RB_LOADS_FAILED by
 * convention) that rb_rk4_step returns unchanged. */
typedef int (*rb_loads_fn)(void *ctx, double t, const rb_state *s, double weight, vec3 *F_N,
                           vec3 *T_B);

enum {
    RB_OK = 0,
    RB_BAD_ARG = 1,       /* h or mass not > 0     (Python: "h must be > 0 s"...) */
    RB_BAD_QUAT = 2,      /* zero or NaN input q   (Python: "non-zero finite quaternion") */
    RB_NONFINITE = 3,     /* NaN or inf in result  (Python: "became non-finite") */
    RB_LOADS_FAILED = 16  /* first status free for the loads callbacks */
};

/* rigid_body.RK4_STAGES: stage i at t + c h from y + c h k_{i-1}; integer weight b in
 * h/6 (k1 + 2 (k2 + k3) + k4); quadrature weight w = b/6. */
static const double RB_RK4_C[4] = {0.0, 0.5, 0.5, 1.0};
static const double RB_RK4_B[4] = {1.0, 2.0, 2.0, 1.0};
static const double RB_RK4_WEIGHTS[4] = {1.0 / 6.0, 2.0 / 6.0, 2.0 / 6.0, 1.0 / 6.0};

static inline rb_state rb_from_doubles(const double d[13])
{
    rb_state s = {{d[0], d[1], d[2]}, {d[3], d[4], d[5]}, {d[6], d[7], d[8], d[9]},
                  {d[10], d[11], d[12]}};
    return s;
}
static inline void rb_to_doubles(const rb_state *s, double d[13])
{
    d[0] = s->r.x; d[1] = s->r.y; d[2] = s->r.z;
    d[3] = s->v.x; d[4] = s->v.y; d[5] = s->v.z;
    d[6] = s->q.w; d[7] = s->q.x; d[8] = s->q.y; d[9] = s->q.z;
    d[10] = s->w.x; d[11] = s->w.y; d[12] = s->w.z;
}

/* rigid_body.angular_acceleration: Euler's equations, I^-1 (T - w x I w), seed 000 eqs (14)-(15) */
static inline vec3 rb_angular_acceleration(vec3 w, vec3 T, const mat3 *I, const mat3 *Iinv)
{
    vec3 L = m3_vec(I, w);
    return m3_vec(Iinv, v3(T.x - w.y * L.z + w.z * L.y,
                           T.y - w.z * L.x + w.x * L.z,
                           T.z - w.x * L.y + w.y * L.x));
}

/* rigid_body.derivative: (v, F/m, 1/2 q (x) (0, w), Euler), seed 000 eqs (12)-(15) */
static inline rb_state rb_derivative(const rb_state *s, double mass, const mat3 *I,
                                     const mat3 *Iinv, vec3 F_N, vec3 T_B)
{
    rb_state d;
    d.r = s->v;
    d.v = v3_scale(1.0 / mass, F_N);
    d.q = quat_derivative(s->q, s->w);
    d.w = rb_angular_acceleration(s->w, T_B, I, Iinv);
    return d;
}

/* rigid_body.rk4_stage: y + ch k */
static inline rb_state rb_rk4_stage(const rb_state *y, double ch, const rb_state *k)
{
    double a[13], b[13], r[13];
    rb_to_doubles(y, a);
    rb_to_doubles(k, b);
    for (int i = 0; i < 13; i++) r[i] = a[i] + ch * b[i];
    return rb_from_doubles(r);
}

/* rigid_body.rk4_combine: y + h/6 (k1 + 2 (k2 + k3) + k4) */
static inline rb_state rb_rk4_combine(const rb_state *y, double h, const rb_state k[4])
{
    double a[13], b1[13], b2[13], b3[13], b4[13], r[13];
    double h6 = h / 6.0;
    rb_to_doubles(y, a);
    rb_to_doubles(&k[0], b1);
    rb_to_doubles(&k[1], b2);
    rb_to_doubles(&k[2], b3);
    rb_to_doubles(&k[3], b4);
    for (int i = 0; i < 13; i++) r[i] = a[i] + h6 * (b1[i] + 2.0 * (b2[i] + b3[i]) + b4[i]);
    return rb_from_doubles(r);
}

/* rigid_body.with_unit_quaternion: q (1/|q|) (the caller excludes |q| = 0) */
static inline rb_state rb_with_unit_quaternion(rb_state s)
{
    double n = 1.0 / quat_norm(s.q);
    s.q = q4(s.q.w * n, s.q.x * n, s.q.y * n, s.q.z * n);
    return s;
}

/* rigid_body.angular_momentum_N: H_N = R(q) I w */
static inline vec3 rb_angular_momentum_N(quat q, vec3 w, const mat3 *I)
{
    return quat_rotate(q, m3_vec(I, w));
}

/* rigid_body.rotational_kinetic_energy: K = 1/2 w . I w */
static inline double rb_rotational_kinetic_energy(vec3 w, const mat3 *I)
{
    return 0.5 * v3_dot(w, m3_vec(I, w));
}

/* rigid_body.project_rotational_invariants: attitude and rate with angular momentum H_N and
 * rotational kinetic energy K (one Newton step along g = H_B x w_B, see the Python). */
static inline void rb_project_rotational_invariants(quat q, vec3 H_N, double K_target,
                                                    const mat3 *Iinv, quat *q_out, vec3 *w_out)
{
    vec3 H_B = quat_rotate_inv(q, H_N);
    vec3 w = m3_vec(Iinv, H_B);
    vec3 g = v3_cross(H_B, w);
    double g2 = v3_dot(g, g);
    double dK = 0.5 * v3_dot(H_B, w) - K_target;
    if (dK != 0.0 && dK * dK < 1e-12 * g2) {
        vec3 hd = v3_scale(0.5 * dK / g2, g);
        quat p = quat_mul(q, q4(1.0, hd.x, hd.y, hd.z));
        double n = 1.0 / quat_norm(p);
        q = q4(p.w * n, p.x * n, p.y * n, p.z * n);
        w = m3_vec(Iinv, quat_rotate_inv(q, H_N));
    }
    *q_out = q;
    *w_out = w;
}

/* rigid_body.rk4_step: one classic RK4 step with the loads at every stage, the stage and final
 * quaternions normalised, and (conserve != 0) the projection onto H_N(t) + impulse and
 * K(t) + work of the RK4 quadrature.  0 and *out, or a status (above) and *out untouched. */
static inline int rb_rk4_step(const rb_state *s, double t, double h, double mass, const mat3 *I,
                              const mat3 *Iinv, rb_loads_fn loads, void *ctx, int conserve,
                              rb_state *out)
{
    if (!(h > 0.0) || !(mass > 0.0)) return RB_BAD_ARG;
    rb_state x = *s;
    double n2 = x.q.w * x.q.w + x.q.x * x.q.x + x.q.y * x.q.y + x.q.z * x.q.z;
    if (!(n2 > 0.0)) return RB_BAD_QUAT;
    if (fabs(n2 - 1.0) > 1e-12) x = rb_with_unit_quaternion(x);
    rb_state k[4];
    vec3 impulse_N = V3_ZERO;
    double work = 0.0;
    rb_state y = x;
    for (int i = 0; i < 4; i++) {
        double c = RB_RK4_C[i], b = RB_RK4_B[i];
        if (i > 0) y = rb_with_unit_quaternion(rb_rk4_stage(&x, c * h, &k[i - 1]));
        vec3 F_N, T_B;
        int status = loads(ctx, t + c * h, &y, RB_RK4_WEIGHTS[i], &F_N, &T_B);
        if (status != 0) return status;
        k[i] = rb_derivative(&y, mass, I, Iinv, F_N, T_B);
        if (conserve) {
            impulse_N = v3_axpy(b, quat_rotate(y.q, T_B), impulse_N);
            work += b * v3_dot(T_B, y.w);
        }
    }
    y = rb_rk4_combine(&x, h, k);
    double d[13];
    rb_to_doubles(&y, d);
    for (int i = 0; i < 13; i++)
        if (!isfinite(d[i])) return RB_NONFINITE;
    if (quat_norm(y.q) == 0.0) return RB_NONFINITE;
    y = rb_with_unit_quaternion(y);
    if (conserve) {
        double h6 = h / 6.0;
        vec3 H_N = v3_axpy(h6, impulse_N, rb_angular_momentum_N(x.q, x.w, I));
        double K = rb_rotational_kinetic_energy(x.w, I) + h6 * work;
        rb_project_rotational_invariants(y.q, H_N, K, Iinv, &y.q, &y.w);
    }
    *out = y;
    return RB_OK;
}

/* --- to and from Python 13-tuples (the modules' argument conversion) --- */
#ifdef Py_PYTHON_H
/* *s from a sequence of 13 floats; 0 with a Python error set otherwise */
static inline int rb_from_py(PyObject *o, rb_state *s)
{
    double d[13];
    if (!ebk_doubles(o, d, 13, "state")) return 0;
    *s = rb_from_doubles(d);
    return 1;
}
/* the 13-tuple of *s (new reference, NULL with a Python error set) */
static inline PyObject *rb_to_py(const rb_state *s)
{
    double d[13];
    rb_to_doubles(s, d);
    return ebk_tuple_doubles(d, 13);
}
#endif

#endif
