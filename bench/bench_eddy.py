"""Micro-benchmark of the eddy-current interaction and the gravity-gradient torque.

Each core function (plain floats) is timed beside a straightforward numpy implementation of the
same formula (inputs already numpy arrays, so the baseline pays no conversion).

    python bench/bench_eddy.py

``run()`` returns one dict per function: name, us_per_call, baseline, baseline_us, ratio
(baseline_us / us_per_call; > 1 means the core is faster).
"""
from __future__ import annotations

import os
import sys
import timeit

import numpy as np

try:
    from eddybrake.eddy import eddy_interaction
    from eddybrake.gravity_gradient import gravity_gradient_torque, gravity_gradient_torque_N
except ImportError:  # running from a checkout without `pip install -e .`
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "src"))
    from eddybrake.eddy import eddy_interaction
    from eddybrake.gravity_gradient import gravity_gradient_torque, gravity_gradient_torque_N

MU = 3.986004418e14


def _np_dcm(q):
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def np_eddy_interaction(M_T, q, w, B, L, r):
    """numpy baseline of eddy_interaction (tensor rotated to N)."""
    C = _np_dcm(q)
    m = C @ M_T @ C.T @ np.cross(w, B)
    T = np.cross(m, B)
    F = L @ m
    return F, T, -F, -T - np.cross(r, F)


def np_gravity_gradient(mu, r, I):
    """numpy baseline of gravity_gradient_torque."""
    R = np.linalg.norm(r)
    return 3.0 * mu / R**5 * np.cross(r, I @ r)


def np_gravity_gradient_N(mu, r_N, q, I):
    """numpy baseline of gravity_gradient_torque_N."""
    return np_gravity_gradient(mu, _np_dcm(q).T @ r_N, I)


def _time(fn, args, min_time=0.2):
    n = 1000
    while True:
        t = timeit.timeit(lambda: fn(*args), number=n)
        if t >= min_time:
            break
        n *= 4
    best = min(timeit.repeat(lambda: fn(*args), number=n, repeat=3))
    return best / n * 1e6


def run() -> list[dict]:
    """Time the hot-path functions and their numpy baselines; returns one dict per function."""
    q = (0.5, 0.5, -0.5, 0.5)
    M_T = ((1.0e6, 2.0e4, 3.0e3), (2.0e4, 1.1e6, 5.0e3), (3.0e3, 5.0e3, 9.0e5))
    w = (0.1, 0.2, -0.3)
    B = (1.0e-4, 2.0e-5, -3.0e-5)
    L = ((1.0e-5, 2.0e-6, 3.0e-6), (2.0e-6, -4.0e-6, 1.0e-6), (3.0e-6, 1.0e-6, -6.0e-6))
    r = (10.0, 1.0, 2.0)
    I = ((1000.0, 10.0, 0.0), (10.0, 1200.0, 5.0), (0.0, 5.0, 900.0))
    r_B = (3.0e6, -5.0e6, 4.0e6)
    a = np.asarray
    cases = [
        ("eddy_interaction", eddy_interaction, (M_T, q, w, B, L, r),
         "numpy C M C^T", np_eddy_interaction, (a(M_T), q, a(w), a(B), a(L), a(r))),
        ("gravity_gradient_torque", gravity_gradient_torque, (MU, r_B, I),
         "numpy", np_gravity_gradient, (MU, a(r_B), a(I))),
        ("gravity_gradient_torque_N", gravity_gradient_torque_N, (MU, r_B, q, I),
         "numpy", np_gravity_gradient_N, (MU, a(r_B), q, a(I))),
    ]
    rows = []
    for name, fn, args, bname, bfn, bargs in cases:
        ours = np.asarray(fn(*args), dtype=float)
        theirs = np.asarray(bfn(*bargs), dtype=float)
        assert np.allclose(ours, theirs, rtol=1e-12, atol=0.0), name  # same numbers
        us = _time(fn, args)
        bus = _time(bfn, bargs)
        rows.append({"name": name, "us_per_call": us, "baseline": bname, "baseline_us": bus,
                     "ratio": bus / us})
    return rows


def main() -> None:
    from rows_table import print_rows
    print_rows(run())


if __name__ == "__main__":
    main()
