#!/usr/bin/env python3
"""Co-simulation benchmark: microseconds per macro step of an SSP under our master and under
``fmpy.ssp.simulate_ssp``, measured in the same process, as a ratio.

    python bench/master_bench.py [ssp/ariane4.ssp] [--steps 3000]

Both run the same FMUs at the same step for the same number of steps.  fmpy's SSP runner ignores
parameter bindings and starts every connection at 0.0, which our FMUs reject as an input (a chaser
mass of 0 kg): as a user would, the benchmark hands it the resolved parameters of the SSP
(``parameter_set``, names ``component.variable``) and, through the wrapper of ``tools.engines``, starts its
connections at the components' initial outputs.  fmpy's runner is a Jacobi loop that reads and
writes every connector by name each step and records them all; ours (Gauss-Seidel) transfers by
value reference in one batched call per component, checks every transferred value for NaN/inf
and evaluates the case's stop conditions.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from orchestrator.master import Master, lean_gc  # noqa: E402
from orchestrator.ssp import load  # noqa: E402


def ours(ssp: str, steps: int, algorithm: str = "gauss-seidel") -> float:
    """Best us per step of three stretches."""
    m = Master(load(ssp), step_size=1.0, algorithm=algorithm, record=[],
               watch=["target.omega_norm_deg_s", "controller.eps_r", "controller.pointing_angle_deg"])
    m.initialize()
    for _ in range(50):
        m.do_step()
    best = float("inf")
    step = m.do_step
    with lean_gc():                    # as orchestrator/run.py steps
        for _ in range(3):
            t0 = time.perf_counter()
            for _ in range(steps):
                step()
            best = min(best, (time.perf_counter() - t0) / steps)
    m.terminate()
    return best * 1e6


def fmpy_ssp(ssp: str, steps: int) -> float:
    """``fmpy.ssp.simulate_ssp`` on the same SSP, us per step from its first step
    (``tools.engines``: the .ssv values as its parameter_set, connections started at the
    components' initial outputs)."""
    from tools.engines import bench
    return bench("fmpy-ssp", ssp, steps=steps, repeats=1)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("ssp", nargs="?", default=str(REPO / "ssp" / "ariane4.ssp"))
    p.add_argument("--steps", type=int, default=3000)
    args = p.parse_args(argv)
    gs = ours(args.ssp, args.steps)
    jac = ours(args.ssp, args.steps, "jacobi")
    print(f"{'master':56s} {'us/step':>9s} {'RTF at 1 s':>11s}")
    print(f"{'ours, Gauss-Seidel (no recording)':56s} {gs:9.1f} {1e6 / gs:11.0f}")
    print(f"{'ours, Jacobi (no recording)':56s} {jac:9.1f} {1e6 / jac:11.0f}")
    try:
        fp = fmpy_ssp(args.ssp, args.steps)
        print(f"{'fmpy.ssp.simulate_ssp (Jacobi, records all)':56s} {fp:9.1f} {1e6 / fp:11.0f}")
        print(f"ratio fmpy.ssp / ours (Gauss-Seidel): {fp / gs:.2f}")
    except Exception as exc:  # report, do not hide
        print(f"fmpy.ssp.simulate_ssp failed: {type(exc).__name__}: {exc}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
