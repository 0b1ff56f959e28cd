/* Magnetic field of the chaser's coil for the compiled hot path: the C mirror of
 * src/eddybrake/coil.py, function for function, each written in the same operation order as its
 * Python twin so that (built with -ffp-contract=off, see tools/build_ccore.py) it gives the
 * Python reference's bits.  tests/test_compiled_coil.py checks the equality, through the
 * test-only module _ccoil.c.
 *
 *   coil.py                      here
 *   _cel_uv                      coil_cel_uv
 *   _kernel_all                  coil_kernel_all
 *   _loop_constants              coil_loop_init            (struct coil_loop)
 *   _pose                        coil_pose
 *   _loop_field_and_jacobian     coil_loop_field_and_jacobian
 *   loop_moment                  coil_loop_moment          (the coil's checks done at init)
 *   dipole_field_and_jacobian    coil_dipole_field_and_jacobian
 *
 * Status: 0 = ok; nonzero (COIL_E_*) exactly where the Python function raises ValueError.  The
 * caller then re-runs the step in Python, which raises its own message.  Outputs are written
 * only on status 0. */
#ifndef EDDYBRAKE_COIL_FIELD_H
#define EDDYBRAKE_COIL_FIELD_H

#include <math.h>
#include "vec3.h"

#define COIL_OK 0
#define COIL_E_COIL 1        /* turns, current or radius invalid (coil._check_coil) */
#define COIL_E_NONFINITE 2   /* non-finite (or overflowing) centre, axis, point, moment or r */
#define COIL_E_AXIS 3        /* zero axis */
#define COIL_E_WIRE 4        /* point on the wire */
#define COIL_E_ORIGIN 5      /* dipole field at r = 0 */

/* math.pi (3.141592653589793 is its repr: the same double); M_PI is not C99 */
#define COIL_PI 3.141592653589793
#define COIL_MU0 (4e-7 * COIL_PI)            /* coil.MU0 = 4e-7 * pi */
#define COIL_HALF_PI (0.5 * COIL_PI)         /* coil._HALF_PI */
#define COIL_CEL_TOL 1.5e-8                  /* coil._CEL_TOL */
#define COIL_WIRE_TOL 1e-13                  /* coil._WIRE_TOL */
#define COIL_AXIS_TOL 1e-100                 /* coil._AXIS_TOL */
#define COIL_FAR_R2 1e18                     /* coil._FAR_R2 */

/* The constants of one coil: coil._loop_constants, same order. */
typedef struct {
    double turns, current_A, radius_m, ia;
    double c, cg;            /* mu0 N I/(pi a), c/a */
    double wire2;            /* (1e-13 a)^2 */
    double rho_axis;         /* 1e-100 a */
    double far2;             /* 1e18 a^2 */
    double a2, bz_axis;      /* a^2, 0.5 mu0 N I a^2 */
} coil_loop;

/* coil._cel_uv */
static inline void coil_cel_uv(double kc, double *u_out, double *v_out)
{
    double p = 1.0 + kc;
    double em = p;
    double cu = 1.0, su = 0.0, cv = 0.0, sv = 1.0;
    double g = 1.0, qc = kc, kk = kc;
    while (fabs(g - qc) > g * COIL_CEL_TOL) {
        double cu1, su1, cv1, sv1;
        qc = 2.0 * sqrt(kk);
        kk = em * qc;
        g = kk / p;
        cu1 = cu + su / p;
        su1 = 2.0 * (su + cu * g);
        cv1 = cv + sv / p;
        sv1 = 2.0 * (sv + cv * g);
        cu = cu1; su = su1; cv = cv1; sv = sv1;
        p += g;
        g = em;
        em += qc;
    }
    {
        double f = COIL_HALF_PI / (em * (em + p));
        *u_out = f * (su + cu * em);
        *v_out = f * (sv + cv * em);
    }
}

/* coil._kernel_all: out = (q, bz, d, bzz, brho) */
static inline void coil_kernel_all(double r, double omr, double z, double out[5])
{
    double opr = 1.0 + r;
    double t = z * z;
    double a2 = omr * omr + t;
    double b2 = opr * opr + t;
    double al = sqrt(a2);
    double be = sqrt(b2);
    double u, v;
    double w, ww, ia2, ib2, ib3, ial, sz, q, bz, ib5, ia4b5, ia3b5, e_, o_, p_, q_, s_, d, bzz;
    coil_cel_uv(al / be, &u, &v);
    w = -omr * opr;
    ww = w * w;
    ia2 = 1.0 / a2;
    ib2 = 1.0 / b2;
    ib3 = ib2 / be;
    ial = 1.0 / al;
    /* field, (5)-(6) */
    if (r <= 1.0)
        sz = opr * al + omr * be;
    else
        sz = 4.0 * r * t / (opr * al - omr * be);
    q = 4.0 * z * ib3 * (u * ia2 + 2.0 * v * ial / (al + be));
    bz = 2.0 * ib3 * ((t - w) * u * ia2 + sz * v * ial);
    ib5 = ib3 * ib2;
    ia4b5 = ia2 * ia2 * ib5;
    ia3b5 = ia2 * ial * ib5;
    /* dB_rho/dz = dB_z/dr */
    e_ = -2.0 * (ww + t * (w + 2.0));
    o_ = 12.0 * r * t;
    p_ = e_ - o_;
    q_ = e_ + o_;
    if (p_ * q_ <= 0.0) {
        s_ = al * p_ - be * q_;
    } else {
        double g1 = -w * w * w * w + t * (ww * (4.0 * w + 8.0)
                    + t * ((11.0 * w - 16.0) * w - 16.0 + t * (6.0 * w + 12.0)));
        s_ = 16.0 * r * g1 / (al * p_ + be * q_);
    }
    d = (4.0 * r * (ww - t * (2.0 * w + 4.0 + 3.0 * t))) * ia4b5 * u + s_ * ia3b5 * v;
    /* dB_z/dz */
    e_ = 6.0 * z * (w - t);
    o_ = -2.0 * r * z * (w + t);
    p_ = e_ + o_;
    q_ = o_ - e_;
    if (p_ * q_ <= 0.0) {
        s_ = al * p_ - be * q_;
    } else {
        double g2 = t * (t * (t * (3.0 * t + 2.0 * w - 4.0) + (16.0 - 5.0 * w) * w)
                    - ww * (4.0 * w + 16.0));
        s_ = 16.0 * r * g2 / (al * p_ + be * q_);
    }
    bzz = (z * (w * (10.0 * w + 16.0) + t * (4.0 * w - 8.0 - 6.0 * t))) * ia4b5 * u + s_ * ia3b5 * v;
    out[0] = q;
    out[1] = bz;
    out[2] = d;
    out[3] = bzz;
    out[4] = r * q;
}

/* coil._check_coil's conditions: nonzero where it raises */
static inline int coil_check(double turns, double current_A, double radius_m)
{
    if (!(turns > 0.0 && isfinite(turns))) return COIL_E_COIL;
    if (!isfinite(current_A)) return COIL_E_COIL;
    if (!(radius_m > 0.0 && isfinite(radius_m))) return COIL_E_COIL;
    return COIL_OK;
}

/* coil._loop_constants */
static inline int coil_loop_init(double turns, double current_A, double radius_m, coil_loop *out)
{
    double nia, ia, c, wire, a2;
    int st = coil_check(turns, current_A, radius_m);
    if (st) return st;
    nia = turns * current_A;
    ia = 1.0 / radius_m;
    c = COIL_MU0 * nia * ia / COIL_PI;
    wire = COIL_WIRE_TOL * radius_m;
    a2 = radius_m * radius_m;
    out->turns = turns;
    out->current_A = current_A;
    out->radius_m = radius_m;
    out->ia = ia;
    out->c = c;
    out->cg = c * ia;
    out->wire2 = wire * wire;
    out->rho_axis = COIL_AXIS_TOL * radius_m;
    out->far2 = COIL_FAR_R2 * a2;
    out->a2 = a2;
    out->bz_axis = 0.5 * COIL_MU0 * nia * a2;
    return COIL_OK;
}

/* coil._pose: unit axis *n, z, e = x - c - z n (not normalised), rho = |e| */
static inline int coil_pose(double radius_m, double wire2, vec3 centre_N, vec3 axis_N, vec3 point_N,
                            vec3 *n_out, double *z_out, vec3 *e_out, double *rho_out)
{
    double nx = axis_N.x, ny = axis_N.y, nz = axis_N.z;
    double dx = point_N.x - centre_N.x;
    double dy = point_N.y - centre_N.y;
    double dz = point_N.z - centre_N.z;
    double nn = nx * nx + ny * ny + nz * nz;
    double z, ex, ey, ez, rho, dr;
    if (!isfinite(nn + dx + dy + dz)) return COIL_E_NONFINITE;
    if (nn == 0.0) return COIL_E_AXIS;
    if (nn != 1.0) {
        double inv = 1.0 / sqrt(nn);
        nx *= inv;
        ny *= inv;
        nz *= inv;
    }
    z = dx * nx + dy * ny + dz * nz;
    ex = dx - z * nx;
    ey = dy - z * ny;
    ez = dz - z * nz;
    rho = sqrt(ex * ex + ey * ey + ez * ez);
    dr = rho - radius_m;
    if (dr * dr + z * z < wire2) return COIL_E_WIRE;
    *n_out = v3(nx, ny, nz);
    *z_out = z;
    *e_out = v3(ex, ey, ez);
    *rho_out = rho;
    return COIL_OK;
}

/* coil.loop_moment of the coil k (its checks were done by coil_loop_init) */
static inline int coil_loop_moment(const coil_loop *k, vec3 axis_N, vec3 *m_N)
{
    double nx = axis_N.x, ny = axis_N.y, nz = axis_N.z;
    double nn = nx * nx + ny * ny + nz * nz;
    double f;
    if (!isfinite(nn)) return COIL_E_NONFINITE;
    if (nn == 0.0) return COIL_E_AXIS;
    f = k->turns * k->current_A * COIL_PI * k->radius_m * k->radius_m / sqrt(nn);
    *m_N = v3(f * nx, f * ny, f * nz);
    return COIL_OK;
}

/* coil.dipole_field_and_jacobian */
static inline int coil_dipole_field_and_jacobian(vec3 moment_N, vec3 r_N, vec3 *B_N, mat3 *L_N)
{
    double rx = r_N.x, ry = r_N.y, rz = r_N.z;
    double mx = moment_N.x, my = moment_N.y, mz = moment_N.z;
    double r2 = rx * rx + ry * ry + rz * rz;
    double ir2, k, mr, f, g, h, hx, hy, hz, lxx, lyy, lzz, lxy, lxz, lyz;
    if (!isfinite(r2 + mx + my + mz)) return COIL_E_NONFINITE;
    if (r2 == 0.0) return COIL_E_ORIGIN;
    ir2 = 1.0 / r2;
    k = 1e-7 * ir2 / sqrt(r2);
    mr = mx * rx + my * ry + mz * rz;
    f = 3.0 * mr * ir2;
    g = 3.0 * k * ir2;
    h = 5.0 * mr * ir2;
    hx = h * rx;
    hy = h * ry;
    hz = h * rz;
    lxx = g * (2.0 * mx * rx + mr - hx * rx);
    lyy = g * (2.0 * my * ry + mr - hy * ry);
    lzz = g * (2.0 * mz * rz + mr - hz * rz);
    lxy = g * (mx * ry + my * rx - hx * ry);
    lxz = g * (mx * rz + mz * rx - hx * rz);
    lyz = g * (my * rz + mz * ry - hy * rz);
    *B_N = v3(k * (f * rx - mx), k * (f * ry - my), k * (f * rz - mz));
    {
        mat3 L = {{{lxx, lxy, lxz}, {lxy, lyy, lyz}, {lxz, lyz, lzz}}};
        *L_N = L;
    }
    return COIL_OK;
}

/* coil._loop_field_and_jacobian */
static inline int coil_loop_field_and_jacobian(const coil_loop *k, vec3 centre_N, vec3 axis_N,
                                               vec3 r_N, vec3 *B_N, mat3 *L_N)
{
    vec3 n, e;
    double z, rho;
    double nx, ny, nz, ex, ey, ez;
    double kern[5], q, bz, d, bzz, brho, irho, am, cn;
    double aex, aey, aez, cnx, cny, cnz, dex, dey, dez, lxx, lyy, lzz, lxy, lxz, lyz;
    int st = coil_pose(k->radius_m, k->wire2, centre_N, axis_N, r_N, &n, &z, &e, &rho);
    if (st) return st;
    nx = n.x; ny = n.y; nz = n.z;
    ex = e.x; ey = e.y; ez = e.z;
    if (rho < k->rho_axis) {           /* on the axis: closed forms (3), no e_rho */
        double s = k->a2 + z * z;
        bz = k->bz_axis / (s * sqrt(s));
        bzz = -3.0 * z * bz / s;
        q = -0.5 * bzz;
        cn = bzz - q;
        lxy = cn * nx * ny;
        lxz = cn * nx * nz;
        lyz = cn * ny * nz;
        *B_N = v3(bz * nx, bz * ny, bz * nz);
        {
            mat3 L = {{{q + cn * nx * nx, lxy, lxz},
                       {lxy, q + cn * ny * ny, lyz},
                       {lxz, lyz, q + cn * nz * nz}}};
            *L_N = L;
        }
        return COIL_OK;
    }
    if (rho * rho + z * z > k->far2) { /* far away: the dipole (12)-(13) */
        vec3 m;
        st = coil_loop_moment(k, n, &m);
        if (st) return st;
        return coil_dipole_field_and_jacobian(m, v3(ex + z * nx, ey + z * ny, ez + z * nz), B_N, L_N);
    }
    coil_kernel_all(rho * k->ia, (k->radius_m - rho) * k->ia, z * k->ia, kern);
    q = kern[0]; bz = kern[1]; d = kern[2]; bzz = kern[3]; brho = kern[4];
    irho = 1.0 / rho;
    ex *= irho;
    ey *= irho;
    ez *= irho;
    brho *= k->c;
    bz *= k->c;
    q *= k->cg;
    d *= k->cg;
    bzz *= k->cg;
    am = -(q + q + bzz);
    cn = bzz - q;
    aex = am * ex; aey = am * ey; aez = am * ez;
    cnx = cn * nx; cny = cn * ny; cnz = cn * nz;
    dex = d * ex; dey = d * ey; dez = d * ez;
    lxx = q + aex * ex + cnx * nx + 2.0 * dex * nx;
    lyy = q + aey * ey + cny * ny + 2.0 * dey * ny;
    lzz = q + aez * ez + cnz * nz + 2.0 * dez * nz;
    lxy = aex * ey + cnx * ny + dex * ny + dey * nx;
    lxz = aex * ez + cnx * nz + dex * nz + dez * nx;
    lyz = aey * ez + cny * nz + dey * nz + dez * ny;
    *B_N = v3(brho * ex + bz * nx, brho * ey + bz * ny, brho * ez + bz * nz);
    {
        mat3 L = {{{lxx, lxy, lxz}, {lxy, lyy, lyz}, {lxz, lyz, lzz}}};
        *L_N = L;
    }
    return COIL_OK;
}

#endif
