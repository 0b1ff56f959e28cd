#!/usr/bin/env python3
"""Co-simulation engines compared: microseconds per macro step of one SSP under fmpy.ssp,
libcosim, ecos and our master, as ratios to ours, measured in one run.

    python bench/engines_bench.py [ssp/ariane4.ssp] [--steps 3000] [--rounds 3]

Same SSP archive, same FMUs, same step (the SSD's), ``--steps`` macro steps.  Each measurement
runs in a fresh Python process (``tools.engines.bench_isolated``: pythonfmu FMUs share one
interpreter per process) and times the engine's stepping loop after 50 warm-up steps, without
recording (see ``tools.engines.bench``).  The engines are measured in rounds, one process per
engine per round, interleaved so that a change of the machine's load hits them all; the figure
is the best round.  Prints a markdown table (for docs/performance.md) on stdout.
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from tools.engines import SCHEME, bench_isolated  # noqa: E402

ROWS = [
    ("ours-gauss-seidel", "ours (`orchestrator.master`, Gauss-Seidel, the default)",
     "batched get/set of the connected values by value reference, NaN check"),
    ("ours-jacobi", "ours (`orchestrator.master`, Jacobi)", "same"),
    ("fmpy-ssp", "`fmpy.ssp.simulate_ssp` 0.3.32", "get/set of every connector by name, one call each, "
                                                 "records every connector"),
    ("libcosim", "libcosim (`libcosimpy` 0.0.6)", "C++ fixed-step loop (`step(n)`), no observer"),
    ("ecos", "ecos (`ecospy` 0.7.2)", "C++ fixed-step loop (`step(n)`), no listener"),
]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("ssp", nargs="?", default=str(REPO / "ssp" / "ariane4.ssp"))
    p.add_argument("--steps", type=int, default=3000)
    p.add_argument("--rounds", type=int, default=3)
    args = p.parse_args(argv)
    load_before = os.getloadavg()
    best: dict[str, float] = {}
    failed: dict[str, str] = {}
    for _ in range(args.rounds):
        for engine, _, _ in ROWS:
            if engine in failed:
                continue
            try:
                us = bench_isolated(engine, args.ssp, steps=args.steps, repeats=1)
            except Exception as exc:                 # report, do not hide
                failed[engine] = str(exc).strip().splitlines()[-1]
                continue
            best[engine] = min(best.get(engine, float("inf")), us)
    load_after = os.getloadavg()
    ours = best.get("ours-gauss-seidel")
    print(f"`{Path(args.ssp).name}`, {args.steps} macro steps per measurement, best of {args.rounds} "
          f"interleaved rounds (one process per engine and round); load average "
          f"{load_before[0]:.2f} before, {load_after[0]:.2f} after.")
    print()
    print("| engine | scheme | us / macro step | ratio to ours (GS) | per step |")
    print("| --- | --- | ---: | ---: | --- |")
    for engine, label, what in ROWS:
        if engine in failed:
            print(f"| {label} | {SCHEME[engine]} | failed: {failed[engine]} | | {what} |")
            continue
        ratio = f"{best[engine] / ours:.2f}" if ours else "n/a"
        print(f"| {label} | {SCHEME[engine]} | {best[engine]:.0f} | {ratio} | {what} |")
    if ours:
        print()
        verdicts = []
        for engine, goal, bound in (("fmpy-ssp", "faster than fmpy.ssp", 1.0),
                                    ("libcosim", "faster than libcosim", 1.0),
                                    ("ecos", "within 1.3x of ecos", 1.3)):
            if engine in best:
                ratio = ours / best[engine]
                verdicts.append(f"{goal}: ours / {engine} = {ratio:.2f} -> {'met' if ratio < bound else 'NOT met'}")
        print("Targets (issue #9): " + "; ".join(verdicts) + ".")
    return 0


if __name__ == "__main__":
    sys.exit(main())
