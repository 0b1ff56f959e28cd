#!/usr/bin/env python3
"""Benchmark of the physics core: microseconds per call, each beside the same computed with
numpy / scipy / magpylib in the same process, as a ratio (baseline time / our time).

    python bench/core_bench.py [--markdown]

Rows: coil field, field + Jacobian, dipole (bench_coil); eddy interaction and gravity gradient
(bench_eddy); RK4 steps of a free and an orbiting body (bench_rigid_body); and one full target
step (``eddybrake.bodies.TargetModel.step`` at h = 1 s: one RK4 step with gravity, gravity
gradient and the eddy torque and force in the exact coil field) against a numpy implementation
of the same RK4 step (numpy vectors, scipy.special elliptic integrals for the field).
Each figure is the best of several repetitions (the machine is shared: expect +-30 %).
"""
from __future__ import annotations

import argparse
import math
import platform
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "src"))

import numpy as np  # noqa: E402

import bench_coil  # noqa: E402
import bench_eddy  # noqa: E402
import bench_rigid_body  # noqa: E402
from eddybrake import orbit, rigid_body  # noqa: E402
from eddybrake.bodies import TargetModel  # noqa: E402
from rows_table import md_table  # noqa: E402

R = 7078137.0
V = math.sqrt(orbit.MU_EARTH / R)
W0 = (math.radians(5.8),) * 3
I_T = ((28000.0, 0.0, 0.0), (0.0, 28000.0, 0.0), (0.0, 0.0, 3000.0))
M_T = ((5.908e6, 0.0, 0.0), (0.0, 5.908e6, 0.0), (0.0, 0.0, 1.951e6))
COIL = dict(centre=(R - 0.3, -10.0, 0.2), velocity=(0.0, V, 0.0), axis=(0.0, 1.0, 0.0), NI=57500.0, a=1.65)


def best_us(fn, number: int, repeat: int = 5) -> float:
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t0) / number)
    return best * 1e6


def target_model() -> TargetModel:
    m = TargetModel(2154.0, I_T, M_T, 0.95, rigid_body.make_state((R, 0.0, 0.0), (0.0, V, 0.0), (1.0, 0.0, 0.0, 0.0), W0))
    m.set_coil(COIL["centre"], COIL["velocity"], COIL["axis"], COIL["NI"], COIL["a"], (0.0, 0.0, V / R))
    return m


def numpy_target_step():
    """The same physics as TargetModel.step (one RK4 step, coil pose held: the baseline's
    loads are evaluated at the start-of-step coil pose) written with numpy arrays."""
    from scipy.spatial.transform import Rotation
    I = np.diag([28000.0, 28000.0, 3000.0])
    Iinv = np.linalg.inv(I)
    M = 0.95 * np.diag([5.908e6, 5.908e6, 1.951e6])
    mu, m = orbit.MU_EARTH, 2154.0
    c, axis, w_c = np.array(COIL["centre"]), np.array(COIL["axis"]), np.array([0.0, 0.0, V / R])

    def f(y):
        r, v, q, w = y[0:3], y[3:6], y[6:10], y[10:13]
        C = Rotation.from_quat(q / np.linalg.norm(q), scalar_first=True).as_matrix()
        rn = np.linalg.norm(r)
        F = -mu * m * r / rn ** 3
        rT = C.T @ r
        T = 3 * mu / rn ** 5 * np.cross(rT, I @ rT)
        B, L = bench_coil.np_loop_field_and_jacobian(1.0, COIL["NI"], COIL["a"], c, axis, r)
        mom = C @ M @ C.T @ np.cross(C @ w - w_c, B)
        F = F + L @ mom
        T = T + C.T @ np.cross(mom, B)
        qd = 0.5 * np.array([-q[1:] @ w, *(q[0] * w + np.cross(q[1:], w))])
        return np.concatenate([v, F / m, qd, Iinv @ (T - np.cross(w, I @ w))])

    y0 = np.array([R, 0, 0, 0, V, 0, 1, 0, 0, 0, *W0], dtype=float)

    def step():
        h = 1.0
        k1 = f(y0)
        k2 = f(y0 + 0.5 * h * k1)
        k3 = f(y0 + 0.5 * h * k2)
        k4 = f(y0 + h * k3)
        return y0 + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return step


def run() -> list[dict]:
    rows = []
    rows += bench_coil.run()
    rows += bench_eddy.run()
    rows += bench_rigid_body.run()
    model = target_model()
    ours = best_us(lambda: model.step(0.0, 1.0), 2000)
    base = best_us(numpy_target_step(), 200)
    rows.append(dict(name="target step (RK4, gravity + GG + eddy, exact field)", us_per_call=ours,
                     baseline="numpy/scipy RK4 of the same", baseline_us=base))
    for r in rows:
        r["ratio"] = r["baseline_us"] / r["us_per_call"]
    return rows


def table(rows, markdown=False) -> str:
    head = ("function", "us/call", "baseline", "baseline us", "baseline/ours")
    lines = []
    if markdown:
        lines += md_table(list(head), [[r["name"], f"{r['us_per_call']:.2f}", r["baseline"], f"{r['baseline_us']:.1f}",
                                        f"{r['ratio']:.1f}"] for r in rows], align="lrlrr")
    else:
        lines.append(f"{head[0]:58s} {head[1]:>9s}  {head[2]:38s} {head[3]:>12s} {head[4]:>14s}")
        for r in rows:
            lines.append(f"{r['name'][:58]:58s} {r['us_per_call']:9.2f}  {r['baseline'][:38]:38s} "
                         f"{r['baseline_us']:12.1f} {r['ratio']:14.1f}")
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--markdown", action="store_true", help="print a Markdown table")
    args = p.parse_args(argv)
    print(f"# core benchmark, CPython {platform.python_version()}, {platform.machine()}, "
          f"{time.strftime('%Y-%m-%d')}")
    print(table(run(), args.markdown))
    return 0


if __name__ == "__main__":
    sys.exit(main())
