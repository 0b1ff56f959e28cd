#!/usr/bin/env python3
"""Sweep throughput: runs per minute with 1 and 2 Dask workers on the same batch, and the scaling
efficiency (rate_2 / rate_1) / 2.

    python bench/sweep_bench.py [--runs 8] [--stop-time 5000] [--repeats 2] [--ssp ssp/ariane4.ssp]

The batch is ``--runs`` distinct ariane4 runs (different inaccuracy seeds) of ``--stop-time``
simulated seconds, each one ``orchestrator/run.py`` subprocess in a worker process, exactly as
``orchestrator/sweep.py`` runs them (``orchestrator.sweep.execute``).  For each worker count an
embedded LocalCluster (processes, one thread each) is started first, then the batch is timed from
submission to the last result, in a fresh runs folder (nothing cached); best of ``--repeats``.  The
cluster start-up time is reported apart.  Prints a markdown table and the load average before and
after (the machine is shared: run it when ``uptime`` shows it quiet, repeat when noisy).
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from orchestrator import sweep  # noqa: E402


def batch(case: sweep.Case, n: int, stop: float, offset: int) -> list[sweep.RunSpec]:
    """n distinct runs (inaccuracy seeds offset+1 .. offset+n)."""
    return [case.spec(case.expand({"controller.seed": offset + i + 1}), stop, 60.0) for i in range(n)]


def measure(n_workers: int, case, args, repeat: int) -> tuple[float, float, float]:
    """(best batch wall time [s], mean per-run wall time inside the workers [s], cluster start [s])."""
    t0 = time.perf_counter()
    with sweep.DaskExecutor(None, n_workers) as ex:
        start = time.perf_counter() - t0
        best, per_run = float("inf"), 0.0
        for r in range(repeat):
            with tempfile.TemporaryDirectory(prefix="sweep_bench_") as runs:
                specs = batch(case, args.runs, args.stop_time, offset=1000 * (r + 1) + 100 * n_workers)
                t = time.perf_counter()
                rows = sweep.execute(specs, ex, Path(runs), quiet=True)
                wall = time.perf_counter() - t
            bad = [x for x in rows if x.get("status") != "ok"]
            if bad:
                raise SystemExit(f"error: a benchmark run failed: {bad[0].get('stop_reason')}")
            if wall < best:
                best, per_run = wall, sum(x["wall_time_s"] for x in rows) / len(rows)
    return best, per_run, start


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--ssp", default=str(REPO / "ssp" / "ariane4.ssp"))
    p.add_argument("--runs", type=int, default=8)
    p.add_argument("--stop-time", type=float, default=5000.0)
    p.add_argument("--repeats", type=int, default=2)
    args = p.parse_args(argv)
    case = sweep.Case(args.ssp, [])
    load0 = os.getloadavg()
    res = {n: measure(n, case, args, args.repeats) for n in (1, 2)}
    load1 = os.getloadavg()
    rate = {n: 60.0 * args.runs / res[n][0] for n in res}
    eff = rate[2] / rate[1] / 2
    print(f"batch: {args.runs} runs of {Path(args.ssp).name}, {args.stop_time:g} s simulated each, "
          f"best of {args.repeats}; {os.cpu_count()} cores")
    print()
    print("| workers | batch wall time [s] | runs per minute | mean run wall time in the worker [s] | "
          "cluster start [s] |")
    print("|---:|---:|---:|---:|---:|")
    for n, (wall, per_run, start) in res.items():
        print(f"| {n} | {wall:.2f} | {rate[n]:.1f} | {per_run:.2f} | {start:.2f} |")
    print()
    print(f"scaling efficiency (rate_2 / rate_1) / 2 = {eff:.3f}")
    print(f"load average before {load0[0]:.2f} {load0[1]:.2f} {load0[2]:.2f}, "
          f"after {load1[0]:.2f} {load1[1]:.2f} {load1[2]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
