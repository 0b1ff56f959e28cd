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
2. **Cost of recording**: the body of ``run.py``'s stepping loop without stop conditions
   (``do_step``, and every ``every`` steps ``recorder.write(master.time, master.values())``) on
   masters set up as ``run.py`` sets them up, timed in this process, for output intervals of one
   step, 10 s, 100 s and none (only the last row) - us per macro step, the four alternating in
   batches (:func:`recording_cost`); recording a row reads the record-only outputs (a second
   ``fmi2GetReal`` per FMU, and the FMUs' lazy outputs: energies, osculating elements) and
   writes one CSV line.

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
REC_BATCH = 100     # steps per timed batch (a whole number of every interval below)


def recording_cost(case: str, steps: int, repeats: int, work: Path) -> list[dict]:
    """us per step of run.py's stepping loop at each output interval (see the module docstring).

    One master per interval, set up as ``run.py`` sets it up (``run.prepare``, every output
    recorded, a ``CsvRecorder``), all stepped in lockstep in batches of :data:`REC_BATCH` steps
    in a rotating order.  The timed body is ``run._loop``'s without stop conditions:
    ``master.do_step()`` and, every ``every`` steps, ``recorder.write(master.time,
    master.values())``.  A round's figure is its median batch, the result the best round."""
    import collections
    import statistics
    from orchestrator import run as run_py
    from orchestrator.master import Master
    from orchestrator.recorder import CsvRecorder
    from orchestrator.ssp import load
    h = load(REPO / "ssp" / f"{case}.ssp").step_size
    n_batches = max(1, steps // REC_BATCH)
    steps = n_batches * REC_BATCH * repeats + REC_BATCH            # all rounds and a warm-up batch
    stop = steps * h
    intervals = [("every step", h), ("10 s", 10.0), ("100 s", 100.0), ("none (last row only)", stop)]
    runs = []
    for i, (label, iv) in enumerate(intervals):
        argv = [str(REPO / "ssp" / f"{case}.ssp"), "--no-case-conditions", "--stop-time", repr(stop), "--quiet",
                "--no-plots", "--output-interval", repr(iv)]
        plan = run_py.prepare(run_py.parse_args(argv))
        master = Master(plan.structure, step_size=plan.step, start_time=plan.structure.start_time, watch=[])
        master.initialize(stop_time=plan.stop)
        rec = CsvRecorder(work / f"rec_{i}.csv", master.record)
        rec.write(master.time, master.values())
        runs.append({"label": label, "master": master, "rec": rec, "every": plan.every, "k": 0})

    def batch(r):
        m, rec, every = r["master"], r["rec"], r["every"]
        step, write, values = m.do_step, rec.write, m.values
        k = r["k"]
        t0 = time.perf_counter()
        for _ in range(REC_BATCH):
            step()
            k += 1
            if k % every == 0:
                write(m.time, values())
        dt = time.perf_counter() - t0
        r["k"] = k
        return dt

    for r in runs:                                   # warm-up
        batch(r)
    per_round = collections.defaultdict(list)
    for _ in range(repeats):
        out = collections.defaultdict(list)
        for b in range(n_batches):
            j = b % len(runs)
            for r in runs[j:] + runs[:j]:
                out[r["label"]].append(batch(r))
        for label, v in out.items():
            per_round[label].append(statistics.median(v) / REC_BATCH)
    rows = []
    none = min(per_round["none (last row only)"]) * 1e6
    for r in runs:
        us = min(per_round[r["label"]]) * 1e6
        r["rec"].close()
        size = (work / f"rec_{runs.index(r)}.csv").stat().st_size
        n_rows = r["rec"].rows
        rows_per_step = 0.0 if r["label"].startswith("none") else 1.0 / r["every"]
        rows.append({"interval": r["label"], "us_per_step": us, "extra_us_per_step": us - none,
                     "us_per_row": (us - none) / rows_per_step if rows_per_step else None,
                     "bytes_per_row": size / max(n_rows, 1), "columns": len(r["master"].record),
                     "rows_per_1000_steps": 1000.0 * rows_per_step})
        r["master"].terminate()
    return rows


def format_recording(case: str, steps: int, repeats: int, rows: list[dict]) -> str:
    L = [f"Cost of recording, `{case}`: run.py's stepping loop without stop conditions, {steps:,} steps per "
         f"round in batches of {REC_BATCH} (the four intervals alternating), best of {repeats} rounds, "
         f"{rows[0]['columns']} columns (every output of every FMU):", "",
         "| output interval | rows per 1000 steps | us/step | recording adds us/step | us per recorded row | "
         "bytes per row |", "|---|---|---|---|---|---|"]
    for r in rows:
        per_row = f"{r['us_per_row']:.0f}" if r["us_per_row"] is not None else "-"
        L.append(f"| {r['interval']} | {r['rows_per_1000_steps']:g} | {r['us_per_step']:.1f} | "
                 f"{r['extra_us_per_step']:+.1f} | {per_row} | {r['bytes_per_row']:.0f} |")
    return "\n".join(L)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--case", default="ariane4")
    p.add_argument("--lengths", default="1000,10000,100000", help="run lengths in steps")
    p.add_argument("--every-step-lengths", default="1000,10000,100000",
                   help="run lengths for the series recording every step")
    p.add_argument("--record-steps", type=int, default=3000)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--quick", action="store_true", help="smoke run: 200 and 2000 steps, 1 round")
    args = p.parse_args(argv)
    if args.quick:
        args.lengths = args.every_step_lengths = "200,2000"
        args.record_steps, args.repeats = 200, 1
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
