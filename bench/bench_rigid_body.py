"""Benchmark of the rigid-body RK4 step (eddybrake.rigid_body) beside a numpy implementation.

``run()`` returns one dict per case: ``name``, ``us_per_call`` (our plain-float code),
``baseline`` (what it is compared with), ``baseline_us`` and ``ratio`` (baseline_us /
us_per_call, > 1 means the core is faster).  As a script it prints a table::

    .venv/bin/python bench/bench_rigid_body.py
"""
from __future__ import annotations

import math
import sys
import timeit
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from eddybrake import orbit as ob          # noqa: E402
from eddybrake import rigid_body as rb     # noqa: E402

INERTIA = ((11148.0, 120.0, -35.0), (120.0, 8058.0, 60.0), (-35.0, 60.0, 6479.0))
INERTIA_INV = rb.inertia_inverse(INERTIA)
MASS = 8000.0
H = 1.0
DEG = math.pi / 180.0


def _state():
    r, v = ob.circular_orbit_state(800e3, 1.7, 0.3, 0.5)
    return rb.make_state(r, v, (0.9, 0.1, -0.3, 0.2), (5.8 * DEG, 5.8 * DEG, 5.8 * DEG))


ZERO = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


def loads_free(t, s):
    return ZERO


def loads_gravity(t, s):
    return ob.gravity_force(s[0:3], MASS), (0.0, 0.0, 0.0)


# --- numpy baseline: the same RK4 on a 13-array -------------------------------------------

I_NP = np.array(INERTIA)
I_INV_NP = np.array(INERTIA_INV)


def _np_rhs(t, y, gravity):
    r, v, q, w = y[0:3], y[3:6], y[6:10], y[10:13]
    if gravity:
        a = -ob.MU_EARTH * r / np.linalg.norm(r) ** 3
    else:
        a = np.zeros(3)
    q = q / np.linalg.norm(q)          # rk4_step normalises the stage quaternions
    qw, qx, qy, qz = q
    dq = 0.5 * np.array([-qx * w[0] - qy * w[1] - qz * w[2],
                         qw * w[0] + qy * w[2] - qz * w[1],
                         qw * w[1] - qx * w[2] + qz * w[0],
                         qw * w[2] + qx * w[1] - qy * w[0]])
    dw = I_INV_NP @ (-np.cross(w, I_NP @ w))
    return np.concatenate((v, a, dq, dw))


def np_rk4_step(y, t, h, gravity):
    """The algorithm of rk4_step (stage and final quaternion normalised) on numpy arrays."""
    y = y.copy()
    y[6:10] /= np.linalg.norm(y[6:10])
    k1 = _np_rhs(t, y, gravity)
    k2 = _np_rhs(t + 0.5 * h, y + 0.5 * h * k1, gravity)
    k3 = _np_rhs(t + 0.5 * h, y + 0.5 * h * k2, gravity)
    k4 = _np_rhs(t + h, y + h * k3, gravity)
    y = y + h / 6.0 * (k1 + 2.0 * (k2 + k3) + k4)
    y[6:10] /= np.linalg.norm(y[6:10])
    return y


def _time_us(fn, number):
    return min(timeit.repeat(fn, number=number, repeat=7)) / number * 1e6


def run(number: int = 20000) -> list[dict]:
    """Time the cases; ``number`` calls per repeat, best of 7 repeats."""
    s = _state()
    y = np.array(s)
    # the two implementations must agree before they are timed
    for loads, grav in ((loads_free, False), (loads_gravity, True)):
        ours = rb.rk4_step(s, 0.0, H, MASS, INERTIA, INERTIA_INV, loads, conserve=False)
        theirs = np_rk4_step(y, 0.0, H, grav)
        assert np.allclose(ours, theirs, rtol=1e-13, atol=1e-13), (ours, theirs)
    n_np = max(1, number // 10)
    rows = []
    cases = (
        ("rk4_step torque-free (plain RK4)", lambda: rb.rk4_step(s, 0.0, H, MASS, INERTIA, INERTIA_INV,
                                                                 loads_free, conserve=False),
         "numpy RK4 (13-array)", lambda: np_rk4_step(y, 0.0, H, False)),
        ("rk4_step torque-free (projected, default)", lambda: rb.rk4_step(s, 0.0, H, MASS, INERTIA,
                                                                          INERTIA_INV, loads_free),
         "numpy RK4 (13-array)", lambda: np_rk4_step(y, 0.0, H, False)),
        ("rk4_step point-mass gravity", lambda: rb.rk4_step(s, 0.0, H, MASS, INERTIA,
                                                            INERTIA_INV, loads_gravity),
         "numpy RK4 (13-array)", lambda: np_rk4_step(y, 0.0, H, True)),
        ("rk4 + derivative (generic), gravity",
         lambda: rb.rk4(lambda t, x: rb.derivative(x, MASS, INERTIA, INERTIA_INV,
                                                   *loads_gravity(t, x)), 0.0, s, H),
         "numpy RK4 (13-array)", lambda: np_rk4_step(y, 0.0, H, True)),
        ("rk4_step_euler_parameters gravity",
         lambda: rb.rk4_step_euler_parameters(s, 0.0, H, MASS, INERTIA, INERTIA_INV,
                                              loads_gravity),
         "numpy RK4 (13-array)", lambda: np_rk4_step(y, 0.0, H, True)),
    )
    for name, fn, base_name, base_fn in cases:
        n = number if "euler" not in name else max(1, number // 10)
        us = _time_us(fn, n)
        base = _time_us(base_fn, n_np)
        rows.append({"name": name, "us_per_call": us, "baseline": base_name,
                     "baseline_us": base, "ratio": base / us})
    return rows


def main() -> None:
    from rows_table import print_rows
    print_rows(run(), "case")


if __name__ == "__main__":
    main()
