#!/usr/bin/env python3
"""Peak memory against run length, and the cost of recording at different output intervals.

    python bench/memory_bench.py [--case ariane4] [--lengths 1000,10000,100000]
                                 [--record-steps 3000] [--repeats 3] [--quick]

1. **Peak memory** (``ru_maxrss`` of the child process, from ``os.wait4``) of
   ``orchestrator/run.py ssp/<case>.ssp --no-case-conditions --stop-time N --quiet --no-plots``
   for each run length N (in steps), recording at the case's output interval and at every step
   (every output of every FMU, the run.py default columns).  Results are streamed to
   ``results.csv``, so the peak should not grow with N; the table gives the growth per 1000
   steps between the shortest and the longest run.  A run of one step gives the fixed footprint
   (interpreter, numpy/fmpy/lxml imports, three FMUs with their embedded Python).
2. **Cost of recording**: ``run.py``'s own stepping loop (``run._loop``: stop conditions off,
   no progress bar) on a master set up as ``run.py`` sets it up, timed in this process, for
   output intervals of one step, 10 s, 100 s and none (only the last row) - us per macro step,
   best of ``--repeats`` (the intervals alternate, in a rotating order); recording a row reads
   the record-only outputs (a second ``fmi2GetReal`` per FMU, and the FMUs' lazy outputs:
   energies, osculating elements) and writes one CSV line.

Markdown on stdout.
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
for p in (REPO, REPO / "src"):
    if str(p) not in sys.path:
        sys.path.insert(0, str(p))
RUN_PY = REPO / "orchestrator" / "run.py"


# ----------------------------------------------------------------------------- peak memory
def peak_rss(case: str, steps: int, interval: float | None, work: Path) -> dict:
    """Run run.py for ``steps`` steps in a child; its peak RSS [MiB], wall time, rows, CSV size."""
    from orchestrator.ssp import load
    h = load(REPO / "ssp" / f"{case}.ssp").step_size
    out_dir = work / f"{case}_{steps}_{interval}"
    cmd = [sys.executable, str(RUN_PY), str(REPO / "ssp" / f"{case}.ssp"), "--no-case-conditions",
           "--stop-time", repr(steps * h), "--quiet", "--no-plots", "--output-dir", str(out_dir)]
    if interval is not None:
        cmd += ["--output-interval", repr(interval)]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    err = proc.stderr.read().decode(errors="replace")
    proc.stderr.close()
    if proc.returncode:
        raise RuntimeError(f"run.py exit {proc.returncode}: {err.strip().splitlines()[-1:]}")
    csv = out_dir / "results.csv"
    rows = sum(1 for _ in csv.open()) - 1
    summary = json.loads((out_dir / "summary.json").read_text())
    result = {"steps": steps, "interval": interval, "maxrss_mib": usage.ru_maxrss / 1024.0, "wall_s": wall,
              "rows": rows, "csv_mib": csv.stat().st_size / 2 ** 20, "steps_run": summary["steps"]}
    csv.unlink()                                   # keep the temporary disk use small
    return result


def format_memory(case: str, series: dict[str, list[dict]], base: dict) -> str:
    L = [f"Peak RSS of `run.py ssp/{case}.ssp --no-case-conditions --stop-time ... --quiet --no-plots` "
         f"(one child process per row; fixed footprint, a run of one step: {base['maxrss_mib']:.1f} MiB):", "",
         "| recording | steps | rows in results.csv | results.csv [MiB] | peak RSS [MiB] | wall [s] |",
         "|---|---|---|---|---|---|"]
    for label, rows in series.items():
        for r in rows:
            L.append(f"| {label} | {r['steps']:,} | {r['rows']:,} | {r['csv_mib']:.1f} | {r['maxrss_mib']:.1f} | "
                     f"{r['wall_s']:.1f} |")
    L.append("")
    for label, rows in series.items():
        a, b = rows[0], rows[-1]
        growth = (b["maxrss_mib"] - a["maxrss_mib"]) / (b["steps"] - a["steps"]) * 1000 * 1024
        L.append(f"- {label}: {a['steps']:,} -> {b['steps']:,} steps: peak RSS {a['maxrss_mib']:.1f} -> "
                 f"{b['maxrss_mib']:.1f} MiB, {growth:+.2f} KiB per 1000 steps "
                 f"({'flat' if abs(b['maxrss_mib'] - a['maxrss_mib']) < 0.05 * a['maxrss_mib'] else 'NOT flat'}: "
                 f"the results are written as they come, results.csv grew to {b['csv_mib']:.1f} MiB)")
    return "\n".join(L)


# ----------------------------------------------------------------------------- recording cost
def _loop_once(case: str, steps: int, interval: float | None, out_dir: Path) -> dict:
    """run.py's set-up and stepping loop for ``steps`` steps at ``interval`` (None: last row only);
    the loop timed (initialisation not)."""
    from orchestrator import run as run_py
    from orchestrator.master import Master
    from orchestrator.recorder import CsvRecorder
    from orchestrator.ssp import load
    h = load(REPO / "ssp" / f"{case}.ssp").step_size
    stop = steps * h
    argv = [str(REPO / "ssp" / f"{case}.ssp"), "--no-case-conditions", "--stop-time", repr(stop), "--quiet",
            "--no-plots", "--output-interval", repr(stop if interval is None else interval)]
    plan = run_py.prepare(run_py.parse_args(argv))
    master = Master(plan.structure, step_size=plan.step, start_time=plan.structure.start_time, watch=[])
    master.initialize(stop_time=plan.stop)
    rec = CsvRecorder(out_dir / "results.csv", master.record)
    rec.write(master.time, master.values())
    t0 = time.perf_counter()
    run_py._loop(master, rec, plan.conditions, plan.n_steps, plan.every, plan.stop, True)
    wall = time.perf_counter() - t0
    rec.close()
    size = (out_dir / "results.csv").stat().st_size
    rows, columns = rec.rows, len(master.record)
    master.terminate()
    return {"us_per_step": wall / plan.n_steps * 1e6, "rows": rows, "columns": columns,
            "bytes_per_row": size / max(rows, 1)}


def recording_cost(case: str, steps: int, repeats: int, work: Path) -> list[dict]:
    intervals = [("every step", "step"), ("10 s", 10.0), ("100 s", 100.0), ("none (last row only)", None)]
    from orchestrator.ssp import load
    h = load(REPO / "ssp" / f"{case}.ssp").step_size
    best = {label: None for label, _ in intervals}
    for r in range(repeats):
        k = r % len(intervals)
        for label, iv in intervals[k:] + intervals[:k]:
            out = work / f"rec_{r}"
            out.mkdir(exist_ok=True)
            res = _loop_once(case, steps, h if iv == "step" else iv, out)
            if best[label] is None or res["us_per_step"] < best[label]["us_per_step"]:
                best[label] = res
    rows = []
    none = best["none (last row only)"]["us_per_step"]
    for label, iv in intervals:
        b = best[label]
        per_row = ((b["us_per_step"] - none) * steps / max(b["rows"] - 2, 1)) if iv is not None else None
        rows.append({"interval": label, **b, "extra_us_per_step": b["us_per_step"] - none, "us_per_row": per_row})
    return rows


def format_recording(case: str, steps: int, repeats: int, rows: list[dict]) -> str:
    L = [f"Cost of recording, `{case}`: run.py's stepping loop (`run._loop`, no stop conditions), {steps:,} steps, "
         f"best of {repeats}, {rows[0]['columns']} columns:", "",
         "| output interval | rows | us/step | recording adds us/step | us per recorded row | bytes per row |",
         "|---|---|---|---|---|---|"]
    for r in rows:
        per_row = f"{r['us_per_row']:.0f}" if r["us_per_row"] is not None else "-"
        L.append(f"| {r['interval']} | {r['rows']:,} | {r['us_per_step']:.1f} | {r['extra_us_per_step']:+.1f} | "
                 f"{per_row} | {r['bytes_per_row']:.0f} |")
    return "\n".join(L)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--case", default="ariane4")
    p.add_argument("--lengths", default="1000,10000,100000", help="run lengths in steps")
    p.add_argument("--every-step-lengths", default="1000,10000,100000",
                   help="run lengths for the series recording every step")
    p.add_argument("--record-steps", type=int, default=3000)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--quick", action="store_true", help="smoke run: 200 and 2000 steps, 1 repeat")
    args = p.parse_args(argv)
    if args.quick:
        args.lengths = args.every_step_lengths = "200,2000"
        args.record_steps, args.repeats = 300, 1
    lengths = [int(x) for x in args.lengths.split(",")]
    every = [int(x) for x in args.every_step_lengths.split(",")]
    from orchestrator.run import case_annotation
    from orchestrator.ssp import load
    structure = load(REPO / "ssp" / f"{args.case}.ssp")
    case_interval = case_annotation(structure)[2]
    with tempfile.TemporaryDirectory(prefix="memory_bench_") as tmp:
        work = Path(tmp)
        base = peak_rss(args.case, 1, None, work)
        label = f"case interval ({case_interval:g} s)" if case_interval else "every step (case default)"
        series = {label: [peak_rss(args.case, n, None, work) for n in lengths]}
        series["every step"] = [peak_rss(args.case, n, structure.step_size, work) for n in every]
        rec = recording_cost(args.case, args.record_steps, args.repeats, work)
    print(f"Memory and recording; CPython {platform.python_version()}, load average {os.getloadavg()[0]:.2f} "
          "at the end\n")
    print(format_memory(args.case, series, base))
    print()
    print(format_recording(args.case, args.record_steps, args.repeats, rec))
    return 0


if __name__ == "__main__":
    sys.exit(main())
