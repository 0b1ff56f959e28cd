"""Speed of eddybrake.coil (pure CPython) beside magpylib and a numpy/scipy implementation.

Each row times one call at one field point (the FMU's use: one target, one step) and the same
quantity from a baseline:

* magpylib 6 ``Circle.getB`` / ``Dipole.getB`` on a source built once (no Jacobian in
  magpylib: its "field + Jacobian" is one getB call on 7 points, the point and a central
  finite-difference stencil);
* numpy + ``scipy.special.ellipk/ellipe``: Simpson et al. (2001), cylindrical form, and its
  derivatives in Legendre form (accurate away from the axis, the wire and the far field only),
  and the dipole formula of seed 000 eq (72) with its gradient.

``run()`` returns the rows for bench/core_bench.py; ``python bench/bench_coil.py`` prints them.
``python bench/bench_coil.py --accuracy`` also measures the error of coil.py against
90-digit mpmath (needs mpmath, which is not in requirements.lock).
"""
from __future__ import annotations

import math
import sys
import timeit
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

import numpy as np  # noqa: E402

from eddybrake import coil  # noqa: E402

TURNS, CURRENT_A, RADIUS_M = 500.0, 115.0, 1.65        # seed 000 baseline coil
CENTRE_N = (0.3, -0.2, 0.1)
AXIS_N = (0.36, 0.48, 0.8)
POINT_N = (6.1, 4.2, 7.9)                            # ~ 10 m from the coil, 40 deg off axis


# --- numpy / scipy baseline ------------------------------------------------------------------

def _np_cyl(centre, axis, point):
    d = np.asarray(point, float) - np.asarray(centre, float)
    n = np.asarray(axis, float)
    n = n / np.linalg.norm(n)
    z = d @ n
    rvec = d - z * n
    rho = np.linalg.norm(rvec)
    return n, z, rvec / rho, rho


def np_loop_field(turns, current, a, centre, axis, point):
    """Simpson et al. (2001), cylindrical form, with scipy.special.ellipk/ellipe, numpy vectors."""
    from scipy.special import ellipe, ellipk
    n, z, e, rho = _np_cyl(centre, axis, point)
    r, zz = rho / a, z / a
    a2 = (1 - r) ** 2 + zz * zz
    b2 = (1 + r) ** 2 + zz * zz
    m = 1 - a2 / b2
    kk, ee = ellipk(m), ellipe(m)
    c = coil.MU0 * turns * current / (np.pi * a) / (2 * a2 * np.sqrt(b2))
    brho = c * zz / r * ((1 + r * r + zz * zz) * ee - a2 * kk)
    bz = c * ((1 - r * r - zz * zz) * ee + a2 * kk)
    return brho * e + bz * n


def np_loop_field_and_jacobian(turns, current, a, centre, axis, point):
    """Field and Jacobian from K, E (derivatives of Simpson et al.'s cylindrical form)."""
    from scipy.special import ellipe, ellipk
    n, z, e, rho = _np_cyl(centre, axis, point)
    r, zz = rho / a, z / a
    r2, z2 = r * r, zz * zz
    a2 = (1 - r) ** 2 + z2
    b2 = (1 + r) ** 2 + z2
    be = np.sqrt(b2)
    m = 1 - a2 / b2
    kk, ee = ellipk(m), ellipe(m)
    c = coil.MU0 * turns * current / (np.pi * a)
    cg = c / a
    brho = c * zz / (2 * a2 * be * r) * ((1 + r2 + z2) * ee - a2 * kk)
    bz = c / (2 * a2 * be) * ((1 - r2 - z2) * ee + a2 * kk)
    q = cg * (zz * (r2 + z2 + 1) / (2 * a2 * be * r2) * ee - zz / (2 * be * r2) * kk)
    d = cg * ((r2 ** 3 + 2 * r2 * r2 * z2 - r2 * r2 + r2 * z2 * z2 - 12 * r2 * z2 - r2 + z2 * z2
               + 2 * z2 + 1) / (2 * a2 * a2 * be * b2 * r) * ee
              - (r2 * r2 + r2 * z2 - 2 * r2 + z2 + 1) / (2 * a2 * be * b2 * r) * kk)
    bzz = cg * (zz * (r2 * r2 + 2 * r2 * z2 + 6 * r2 + z2 * z2 - 6 * z2 - 7)
                / (2 * a2 * a2 * be * b2) * ee - zz * (r2 + z2 - 1) / (2 * a2 * be * b2) * kk)
    am = -(2 * q + bzz)
    jac = (q * np.eye(3) + am * np.outer(e, e) + (bzz - q) * np.outer(n, n)
           + d * (np.outer(e, n) + np.outer(n, e)))
    return brho * e + bz * n, jac


def np_dipole_field_and_jacobian(m, r):
    """Seed 000 eq (72) and its gradient in numpy."""
    m = np.asarray(m, float)
    r = np.asarray(r, float)
    r2 = r @ r
    rn = np.sqrt(r2)
    mr = m @ r
    b = 1e-7 * (3 * mr * r / (r2 * r2 * rn) - m / (r2 * rn))
    jac = 3e-7 / (r2 * r2 * rn) * (np.outer(m, r) + np.outer(r, m) + mr * np.eye(3)
                                   - 5 * mr / r2 * np.outer(r, r))
    return b, jac


# --- timing ----------------------------------------------------------------------------------

def _us(fn, min_time=0.2):
    """Best-of-5 microseconds per call of ``fn()``."""
    number = 1
    while True:
        t = timeit.timeit(fn, number=number)
        if t >= min_time / 5:
            break
        number *= 4
    return 1e6 * min(timeit.repeat(fn, number=number, repeat=5)) / number


def run() -> list[dict]:
    """Rows ``{name, us_per_call, baseline, baseline_us}`` (one per ours/baseline pair)."""
    import magpylib as magpy
    from scipy.spatial.transform import Rotation

    args = (TURNS, CURRENT_A, RADIUS_M, CENTRE_N, AXIS_N, POINT_N)
    moment = coil.loop_moment(TURNS, CURRENT_A, RADIUS_M, AXIS_N)
    r_rel = tuple(p - c for p, c in zip(POINT_N, CENTRE_N))

    axis = np.asarray(AXIS_N) / np.linalg.norm(AXIS_N)
    rot, _ = Rotation.align_vectors([axis], [[0.0, 0.0, 1.0]])
    circle = magpy.current.Circle(current=TURNS * CURRENT_A, diameter=2 * RADIUS_M,
                                  position=CENTRE_N, orientation=rot)
    dipole = magpy.misc.Dipole(moment=moment, position=CENTRE_N)
    p = np.asarray(POINT_N)
    h = 1e-4
    stencil = np.vstack([p] + [p + s * h * e for e in np.eye(3) for s in (1, -1)])

    us_field = _us(lambda: coil.loop_field(*args))
    us_fj = _us(lambda: coil.loop_field_and_jacobian(*args))
    us_dip = _us(lambda: coil.dipole_field_and_jacobian(moment, r_rel))
    rows = [
        ("coil.loop_field", us_field, "magpylib Circle.getB (1 point)",
         _us(lambda: circle.getB(p))),
        ("coil.loop_field", us_field, "numpy + scipy ellipk/ellipe",
         _us(lambda: np_loop_field(*args))),
        ("coil.loop_field_and_jacobian", us_fj, "magpylib Circle.getB (7-point FD stencil)",
         _us(lambda: circle.getB(stencil))),
        ("coil.loop_field_and_jacobian", us_fj, "numpy + scipy ellipk/ellipe, analytic",
         _us(lambda: np_loop_field_and_jacobian(*args))),
        ("coil.dipole_field_and_jacobian", us_dip, "magpylib Dipole.getB (7-point FD stencil)",
         _us(lambda: dipole.getB(stencil))),
        ("coil.dipole_field_and_jacobian", us_dip, "numpy eq (72) + gradient",
         _us(lambda: np_dipole_field_and_jacobian(moment, r_rel))),
    ]
    return [dict(name=n, us_per_call=u, baseline=b, baseline_us=bu) for n, u, b, bu in rows]


def _check_baselines() -> str:
    """Sanity: the baselines compute the same numbers (else the timing compares nothing)."""
    b, jac = coil.loop_field_and_jacobian(TURNS, CURRENT_A, RADIUS_M, CENTRE_N, AXIS_N, POINT_N)
    bn, jn = np_loop_field_and_jacobian(TURNS, CURRENT_A, RADIUS_M, CENTRE_N, AXIS_N, POINT_N)
    moment = coil.loop_moment(TURNS, CURRENT_A, RADIUS_M, AXIS_N)
    r_rel = tuple(p - c for p, c in zip(POINT_N, CENTRE_N))
    bd, jd = coil.dipole_field_and_jacobian(moment, r_rel)
    bdn, jdn = np_dipole_field_and_jacobian(moment, r_rel)
    rel = lambda x, y: float(np.abs(np.asarray(x) - y).max() / np.abs(y).max())  # noqa: E731
    return (f"baselines agree: loop B {rel(b, bn):.1e}, loop Lambda {rel(jac, jn):.1e}, "
            f"dipole B {rel(bd, bdn):.1e}, dipole Lambda {rel(jd, jdn):.1e} (max rel. diff)")


def accuracy(n_points: int = 400) -> str:
    """Error of coil's cylindrical kernels against 90-digit mpmath (Simpson's K/E form)."""
    try:
        import mpmath as mp
    except ImportError:
        return "accuracy: mpmath not installed, skipped"
    mp.mp.dps = 90

    def ref(r, z):
        r, z = mp.mpf(r), mp.mpf(z)

        def br(r, z):
            a2, b2 = (1 - r) ** 2 + z * z, (1 + r) ** 2 + z * z
            mm = 1 - a2 / b2
            return z / (2 * a2 * mp.sqrt(b2) * r) * ((1 + r * r + z * z) * mp.ellipe(mm)
                                                      - a2 * mp.ellipk(mm))

        def bz(r, z):
            a2, b2 = (1 - r) ** 2 + z * z, (1 + r) ** 2 + z * z
            mm = 1 - a2 / b2
            return 1 / (2 * a2 * mp.sqrt(b2)) * ((1 - r * r - z * z) * mp.ellipe(mm)
                                                  + a2 * mp.ellipk(mm))
        bzz = mp.diff(lambda t: bz(r, t), z)
        if r == 0:
            return [0.0, float(bz(r, z)), float(-bzz / 2), 0.0, float(bzz)]
        return [float(br(r, z)), float(bz(r, z)), float(br(r, z) / r),
                float(mp.diff(lambda t: br(r, t), z)), float(bzz)]

    rng = np.random.default_rng(12345)
    regions = {
        "generic r<3a": [(rng.uniform(0, 3), rng.uniform(-3, 3)) for _ in range(n_points)],
        "near axis": [(10 ** rng.uniform(-14, -2), rng.uniform(-5, 5))
                      for _ in range(n_points // 4)],
        "far 3..1e7 a": [(R * abs(math.sin(t)), R * math.cos(t)) for R, t in
                         zip(10 ** rng.uniform(0.5, 7, n_points // 4),
                             rng.uniform(0, math.pi, n_points // 4))],
        "near wire 1e-12..0.1 a": [(1 + d * math.cos(t), d * math.sin(t)) for d, t in
                                   zip(10 ** rng.uniform(-12, -1, n_points // 4),
                                       rng.uniform(0, 2 * math.pi, n_points // 4))],
    }
    lines = ["accuracy vs mpmath (max |error| / max |component|, field and derivatives):"]
    for name, pts in regions.items():
        ef = eg = 0.0
        for r, z in pts:
            t = ref(r, z)
            got = coil.loop_field_cyl_derivatives(1.0, 1.0, 1.0, r, z)
            scale = math.pi / coil.MU0      # kernels are in units mu0 N I/(pi a)
            got = [g * scale for g in got]
            ef = max(ef, max(abs(got[i] - t[i]) for i in (0, 1)) / max(abs(t[0]), abs(t[1])))
            eg = max(eg, max(abs(got[i] - t[i]) for i in (2, 3, 4))
                     / max(abs(t[2]), abs(t[3]), abs(t[4])))
        lines.append(f"  {name:24s} field {ef:.1e}   derivatives {eg:.1e}")
    return "\n".join(lines)


def main() -> None:
    from rows_table import print_rows
    print_rows(run(), "ours")
    print(_check_baselines())
    if "--accuracy" in sys.argv:
        print(accuracy())


if __name__ == "__main__":
    main()
