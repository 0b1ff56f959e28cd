#!/usr/bin/env python3
"""Sampling profile of the bare master on one case: where a macro step's time goes.

    python bench/master_profile.py [CASE] [--steps 20000]

The master (``orchestrator.master.Master``, Gauss-Seidel, nothing recorded) steps ``ssp/<CASE>.ssp``
in a child process that py-spy samples (Python frames, if py-spy is installed in the venv, else
cProfile in this process): time in the physics core, in the FMU scripts and fmu_common, and in the
master (with the native FMI calls it makes); then the functions with the most self and inclusive
time, in us per macro step.  (py-spy's ``--native`` mode attributes Python frames less reliably
here and slows the process down, so it is not used.)  ``bench/cases_bench.py`` prints it after
its tables (``--profile-steps``), with the shares converted by the us per step it measured.

Prints markdown to stdout.
"""
from __future__ import annotations

import argparse
import collections
import json
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
for p in (REPO, REPO / "src"):
    if str(p) not in sys.path:
        sys.path.insert(0, str(p))

clock = time.perf_counter


def profile_child(case: str, steps: int) -> dict:
    """Run the bare master ``steps`` steps (the process a profiler samples); us per step."""
    from orchestrator.master import Master
    from orchestrator.ssp import load
    structure = load(REPO / "ssp" / f"{case}.ssp")
    m = Master(structure, step_size=structure.step_size, record=[])
    m.initialize()
    for _ in range(20):
        m.do_step()
    t0 = clock()
    for _ in range(steps):
        m.do_step()
    us = (clock() - t0) / steps * 1e6
    m.terminate()
    return {"us_per_step": us, "steps": steps}


_FRAME = re.compile(r"^(?P<func>.*) \((?P<file>[^()]*?)(?::(?P<line>\d+))?\)$")


def _frame(frame: str) -> str:
    """``function (folder/file)`` of one py-spy frame ``function (path/file.py:line)``."""
    m = _FRAME.match(frame)
    if not m:
        return frame
    return f"{m.group('func')} ({'/'.join(m.group('file').split('/')[-2:])})"


def _category(key: str) -> str:
    if "eddybrake/" in key:
        return "physics core (src/eddybrake)"
    if "orchestrator/master.py" in key:
        return ("master (orchestrator/master.py), with the native FMI calls under it: ctypes, shim, "
                "pythonfmu C++")
    return "FMU scripts (src/*_fmu) and fmu_common (slave wrapper, generated transfer code)"


def analyse_pyspy(raw: str) -> dict:
    """Samples inside ``Master.do_step`` of a py-spy ``raw`` (collapsed stacks) profile: by
    category of the innermost Python frame, self time and inclusive time per function."""
    cats, self_t, incl = collections.Counter(), collections.Counter(), collections.Counter()
    total = 0
    for line in raw.splitlines():
        stack, _, n = line.rpartition(" ")
        frames = stack.split(";")
        if not n.isdigit() or not any(f.startswith("Master.do_step ") for f in frames):
            continue
        n = int(n)
        total += n
        keys = [_frame(f) for f in frames[[i for i, f in enumerate(frames) if f.startswith("Master.do_step ")][0]:]]
        self_t[keys[-1]] += n
        cats[_category(keys[-1])] += n
        for k in set(keys[1:]):                       # below Master.do_step itself
            incl[k] += n
    return {"total": total, "cats": cats, "self": self_t, "incl": incl}


def run_profile(case: str, steps: int, us_per_step: float | None) -> str:
    """py-spy (sampling, in a child process) of the bare master on ``case``, else cProfile."""
    spy = shutil.which("py-spy") or str(Path(sys.executable).parent / "py-spy")
    child = [sys.executable, str(Path(__file__).resolve()), case, "--steps", str(steps), "--_child"]
    if not Path(spy).is_file():
        return ("(py-spy is not installed in the venv: cProfile instead, which inflates small functions)\n\n"
                + cprofile(case, steps))
    with tempfile.TemporaryDirectory(prefix="cases_bench_prof_") as tmp:
        raw = Path(tmp) / "raw.txt"
        out = subprocess.run([spy, "record", "-r", str(RATE), "-f", "raw", "-o", str(raw), "--", *child],
                             capture_output=True, text=True, cwd=REPO)
        if out.returncode or not raw.is_file():
            return (f"(py-spy failed: {out.stderr.strip().splitlines()[-1:]}; cProfile instead)\n\n"
                    + cprofile(case, steps))
        child_out = json.loads([x for x in out.stdout.splitlines() if x.startswith("{")][-1])
        return format_profile(analyse_pyspy(raw.read_text()), child_out, case, us_per_step)


RATE = 250          # py-spy samples per second


def format_profile(a: dict, child: dict, case: str, us_per_step: float | None) -> str:
    tot = a["total"] or 1
    us = us_per_step or child["us_per_step"]
    k = us / tot
    L = [f"Sampling profile of `{case}` (py-spy {RATE} Hz, Python frames; {child['steps']} macro steps of the bare "
         f"master, {child['us_per_step']:.1f} us/step while sampled; {a['total']} samples inside Master.do_step). "
         f"Shares are converted to us with the {us:.1f} us/step "
         f"{'of the co-simulation measured above' if us_per_step else 'of the sampled run'}. Time in native "
         "code counts for the Python function that called it.", "",
         "| where (innermost Python frame) | us/step | share |", "|---|---|---|"]
    for cat, n in a["cats"].most_common():
        L.append(f"| {cat} | {n * k:.1f} | {n / tot:.0%} |")
    L += ["", "Functions with the most self time:", "", "| function | self us/step | share |", "|---|---|---|"]
    for key, n in a["self"].most_common(25):
        L.append(f"| `{key}` | {n * k:.1f} | {n / tot:.1%} |")
    L += ["", "Inclusive time (the function and what it calls):", "",
          "| function | inclusive us/step | share |", "|---|---|---|"]
    for key, n in a["incl"].most_common(25):
        L.append(f"| `{key}` | {n * k:.1f} | {n / tot:.0%} |")
    return "\n".join(L)


def cprofile(case: str, steps: int) -> str:
    """Fallback: cProfile of the bare master loop (deterministic, inflates small functions)."""
    import cProfile
    import io
    import pstats
    from orchestrator.master import Master
    from orchestrator.ssp import load
    structure = load(REPO / "ssp" / f"{case}.ssp")
    m = Master(structure, step_size=structure.step_size, record=[])
    m.initialize()
    prof = cProfile.Profile()
    prof.enable()
    for _ in range(steps):
        m.do_step()
    prof.disable()
    m.terminate()
    s = io.StringIO()
    st = pstats.Stats(prof, stream=s).sort_stats("tottime")
    st.print_stats(25)
    return f"cProfile of `{case}`, {steps} steps (times are totals over the run):\n\n```\n{s.getvalue().strip()}\n```"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("case", nargs="?", default="ariane4", help="ssp/<CASE>.ssp (default ariane4)")
    p.add_argument("--steps", type=int, default=20000, help="macro steps sampled (default 20000)")
    p.add_argument("--_child", action="store_true", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if not (REPO / "ssp" / f"{args.case}.ssp").is_file():
        p.error(f"no ssp/{args.case}.ssp (make ssp builds the cases)")
    if args._child:
        print(json.dumps(profile_child(args.case, args.steps)))
        return 0
    print(run_profile(args.case, args.steps, None))
    return 0


if __name__ == "__main__":
    sys.exit(main())
