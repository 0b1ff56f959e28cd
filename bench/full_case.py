#!/usr/bin/env python3
"""Wall time of a full case run to its stop condition: ``run.py`` as a user runs it.

    python bench/full_case.py --case ariane4|ariane5 [--output-dir DIR] [--plots] [--quick]
                              [-- extra run.py options, e.g. --until 'target.omega_norm_deg_s <= 4']

Runs ``orchestrator/run.py ssp/<case>.ssp --quiet --no-plots --output-dir DIR`` in a child
process with the case's own stop conditions and output interval (Ariane-4: |omega| <= 3 deg/s,
about 1.63e6 steps, issue 17 target <= 45 s; Ariane-5: <= 6 deg/s, target <= 5 min), then prints
a markdown table: steps, simulated time, wall time (the child process, start-up included, and
run.py's own figure, which starts before the FMUs are instantiated), us per step, real-time
factor, stop reason, peak RSS and the case's summary values.  ``--quick`` adds
``--stop-time 2000`` (a smoke run of the same command).
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
RUN_PY = REPO / "orchestrator" / "run.py"
TARGET_S = {"ariane4": 45.0, "ariane5": 300.0}           # issue 17 (issue 9: 180 s and 900 s)


def run_case(case: str, out_dir: Path, extra: list[str], plots: bool) -> dict:
    cmd = [sys.executable, str(RUN_PY), str(REPO / "ssp" / f"{case}.ssp"), "--quiet", "--output-dir", str(out_dir),
           *([] if plots else ["--no-plots"]), *extra]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    stdout, stderr = proc.stdout.read().decode(errors="replace"), proc.stderr.read().decode(errors="replace")
    proc.stdout.close()
    proc.stderr.close()
    summary_path = out_dir / "summary.json"
    summary = json.loads(summary_path.read_text()) if summary_path.is_file() else {}
    return {"case": case, "command": " ".join(cmd[1:]), "exit": os.waitstatus_to_exitcode(status),
            "wall_s": wall, "maxrss_mib": usage.ru_maxrss / 1024.0, "summary": summary,
            "stdout": stdout.strip(), "stderr": stderr.strip()}


def format_result(r: dict) -> str:
    s = r["summary"]
    steps = s.get("steps") or 0
    sim = s.get("sim_time_s") or 0.0
    us = r["wall_s"] / steps * 1e6 if steps else float("nan")
    target = TARGET_S.get(r["case"])
    verdict = ""
    case_goal = s.get("stop_kind") == "goal" and not str(s.get("stop_reason", "")).startswith("--until")
    if target is not None and case_goal:
        verdict = f"{'met' if r['wall_s'] <= target else 'not met'} (target <= {target:g} s)"
    elif target is not None:
        verdict = f"not applicable: the case's goal was not what stopped the run (the target, <= {target:g} s, is for the run to it)"
    L = ["| case | steps | simulated [s] | wall [s] (child) | wall [s] (run.py) | us/step (child / run.py) | real-time factor | "
         "stop reason | peak RSS [MiB] | exit |",
         "|---|---|---|---|---|---|---|---|---|---|",
         f"| {r['case']} | {steps:,} | {sim:,.0f} | {r['wall_s']:.1f} | {s.get('wall_time_s', float('nan')):.1f} | "
         f"{us:.1f} / {s.get('us_per_step') or float('nan'):.1f} | {sim / r['wall_s'] if r['wall_s'] else float('nan'):,.0f} | {s.get('stop_reason')} | "
         f"{r['maxrss_mib']:.0f} | {r['exit']} |", ""]
    keys = [k for k in ("omega_target_final_deg_s", "delta_v_m_s", "delta_v_combined_m_s", "distance_final_m",
                        "time_to_threshold_s") if k in s]
    if keys:
        L.append("Summary: " + ", ".join(f"{k} = {s[k]:.6g}" if isinstance(s[k], (int, float)) else f"{k} = {s[k]}"
                                         for k in keys))
    if s.get("warnings"):
        L.append("Warnings: " + "; ".join(f"t = {w['time_s']:g} s: {w['reason']}" for w in s["warnings"]))
    if verdict:
        L.append(f"Issue 17 wall-time target: {verdict}.")
    L.append(f"Command: `python {r['command']}`")
    if r["exit"] not in (0,):
        L.append(f"stderr: {r['stderr'].splitlines()[-1:] if r['stderr'] else ''}")
    return "\n".join(L)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--case", choices=("ariane4", "ariane5"), required=True)
    p.add_argument("--output-dir", type=Path, help="results folder (default: a temporary folder, removed)")
    p.add_argument("--plots", action="store_true", help="let run.py draw its plots (not timed apart)")
    p.add_argument("--quick", action="store_true", help="smoke run: --stop-time 2000")
    p.add_argument("extra", nargs="*", help="further run.py options (after --)")
    args = p.parse_args(argv)
    extra = list(args.extra) + (["--stop-time", "2000"] if args.quick else [])
    print(f"Full case run; CPython {platform.python_version()}, {os.cpu_count()} cores, "
          f"load average before {os.getloadavg()[0]:.2f}\n")
    if args.output_dir is not None:
        args.output_dir.mkdir(parents=True, exist_ok=True)
        r = run_case(args.case, args.output_dir, extra, args.plots)
    else:
        with tempfile.TemporaryDirectory(prefix=f"full_{args.case}_") as tmp:
            r = run_case(args.case, Path(tmp), extra, args.plots)
    print(format_result(r))
    print(f"\n(load average after {os.getloadavg()[0]:.2f})")
    return 0 if r["exit"] in (0, 3) else 1


if __name__ == "__main__":
    sys.exit(main())
