#!/usr/bin/env python3
"""The compiled physics core against the pure-Python reference and today's code (issue 17).

    python bench/ccore_bench.py [--case ariane4] [--steps 400] [--rounds 3] [--baseline DIR] [--quick]

Three paths of the same case, each measured by ``bench/cases_bench.py``'s contenders (co-sim
serial master, instrumented FMI calls, stubbed master, the physics timed per core call, the
monolithic loop; see its docstring) in a child process of its own:

* ``compiled``: this tree, the FMUs (and the monolithic loop) on the compiled core, the serial
  master on its compiled step (``orchestrator/_gs_step.so``) where built;
* ``python``: this tree with ``EDDYBRAKE_PURE_PYTHON=1``: the pure-Python reference, the
  fall-back path (the master as in ``compiled``: the variable concerns the FMUs' physics);
* ``today``: the tree ``--baseline`` (default ``/work/baseline``, commit a944a7d: the hand-inlined
  Python physics before issue 17) with its own ``bench/cases_bench.py``, FMUs and SSP (build them
  there first: ``tools/build_fmus.py --out fmus --no-cross-check; tools/pack_ssp.py ssp/<case>``).

The paths alternate round by round (``--rounds``, ``--steps`` macro steps each); each figure is
the best round.

The parallel worker mode (``orchestrator/remote.py``, the target stepped in a worker process)
was measured here until 2026-12-20: with the compiled physics it no longer paid on two CPUs and
was removed (bench/performance_notes.md has the last figures).

Targets of issue 17: physics of the three FMUs per macro step (compiled) <= 6 us; macro step of
``ariane4`` single process <= 20 us and <= 3x the compiled monolithic loop; the Python fall-back
<= 1.5x today's serial path.  Markdown on stdout.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
sys.path.insert(0, str(HERE))

from cases_bench import derive  # noqa: E402
from rows_table import md_table  # noqa: E402

PATHS = ("compiled", "python", "today")
TARGET_PHYSICS_US, TARGET_STEP_US, TARGET_RATIO, TARGET_FALLBACK = 6.0, 20.0, 3.0, 1.5


def _env(path: str, baseline: Path) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("EDDYBRAKE_PURE_PYTHON", "EDDYBRAKE_CCORE_DIR",
                                                             "EDDYBRAKE_FMI_FAST", "PYTHONPATH")}
    if path == "python":
        env["EDDYBRAKE_PURE_PYTHON"] = "1"
    if path == "today":        # its own src/ first (the venv's editable install points at this tree)
        env["PYTHONPATH"] = f"{baseline / 'src'}{os.pathsep}{baseline}"
    return env


def child(script: Path, cwd: Path, env: dict, case: str, steps: int, repeats: int) -> dict:
    out = subprocess.run([sys.executable, str(script), "--_one", case, "--steps", str(steps), "--repeats", str(repeats)],
                         capture_output=True, text=True, cwd=str(cwd), env=env)
    if out.returncode:
        raise RuntimeError(f"{script} --_one {case}: exit {out.returncode}: {out.stderr.strip()[-2000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def measure(case: str, steps: int, rounds: int, baseline: Path, paths=PATHS) -> dict:
    best: dict = {}
    for _ in range(rounds):
        for path in paths:
            root = baseline if path == "today" else REPO
            r = child(root / "bench" / "cases_bench.py", root, _env(path, baseline), case, steps, 1)
            d = derive(r)
            if path not in best or d["total"] < best[path]["d"]["total"]:
                best[path] = {"r": r, "d": d}
    return best


def _verdict(ok: bool) -> str:
    return "met" if ok else "**not met**"


def format_results(case: str, best: dict, steps: int, rounds: int) -> str:
    cells = []
    for path in PATHS:
        if path not in best:
            continue
        r, d = best[path]["r"], best[path]["d"]
        per = " / ".join(f"{d['per'][n]['core']:.1f}" for n in ("controller", "target", "chaser") if n in d["per"])
        cores = r.get("physics_core")
        cores_text = (", ".join(sorted(set(cores.values()))) if cores else "(no physics_core: today's FMUs)")
        mono = r.get("monolithic_core")
        if mono:
            cores_text += "; " + ", ".join(sorted(set(mono.values())))
        step = "compiled (gs_step)" if r.get("compiled_step") else "Python loop"
        cells.append([path, f"{d['core']:.1f}", per, f"{d['monolithic']:.1f}", f"{d['total']:.1f}",
                      f"{d['total'] - d['core']:.1f}", step, f"{d['ratio']:.2f}", cores_text])
    L = [f"`{case}`, us per macro step; {steps} steps per round, best of {rounds} rounds alternating the paths "
         f"(CPython {platform.python_version()}, load average {os.getloadavg()[0]:.2f} at the end).", ""]
    L += md_table(["path", "physics (3 FMUs)", "controller / target / chaser", "monolithic loop", "co-sim serial",
                   "FMI layer + master (co-sim - physics)", "master's step", "co-sim / monolithic",
                   "physics_core (FMUs; monolithic loop)"], cells)
    L.append("")
    c, p, t = (best.get(k, {}).get("d") for k in PATHS)
    if c:
        L.append(f"- Physics of the three FMUs, compiled: **{c['core']:.1f} us** (target <= {TARGET_PHYSICS_US:g}): "
                 f"{_verdict(c['core'] <= TARGET_PHYSICS_US)}.")
        L.append(f"- Macro step, single process, compiled: **{c['total']:.1f} us** (target <= {TARGET_STEP_US:g}): "
                 f"{_verdict(c['total'] <= TARGET_STEP_US)}; **{c['ratio']:.2f}x** the compiled monolithic loop "
                 f"(target <= {TARGET_RATIO:g}x): {_verdict(c['ratio'] <= TARGET_RATIO)}"
                 + (f"; {p['total'] / c['total']:.2f}x faster than our Python path" if p else "")
                 + (f", {t['total'] / c['total']:.2f}x faster than today's serial path ({t['total']:.1f} us)" if t else "")
                 + ".")
    if p and t:
        L.append(f"- Python fall-back against today's serial path: co-sim **{p['total'] / t['total']:.2f}x** "
                 f"({p['total']:.1f} / {t['total']:.1f} us; target <= {TARGET_FALLBACK:g}x): "
                 f"{_verdict(p['total'] / t['total'] <= TARGET_FALLBACK)}; physics alone {p['core'] / t['core']:.2f}x "
                 f"({p['core']:.1f} / {t['core']:.1f} us).")
    L += ["", "(The parallel worker mode is no longer measured: removed on 2026-12-20, it no longer paid "
          "with the compiled physics; bench/performance_notes.md.)"]
    return "\n".join(L)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--case", default="ariane4")
    p.add_argument("--steps", type=int, default=400)
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--baseline", type=Path, default=Path("/work/baseline"))
    p.add_argument("--quick", action="store_true", help="smoke run: 100 steps, 1 round")
    args = p.parse_args(argv)
    if args.quick:
        args.steps, args.rounds = 100, 1
    paths = PATHS if (args.baseline / "ssp" / f"{args.case}.ssp").is_file() else PATHS[:2]
    best = measure(args.case, args.steps, args.rounds, args.baseline, paths)
    print(format_results(args.case, best, args.steps, args.rounds))
    if "today" not in paths:
        print(f"\n(no {args.baseline}/ssp/{args.case}.ssp: today's path not measured)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
