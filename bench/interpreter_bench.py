#!/usr/bin/env python3
"""The same physics under each CPython 3.11 build on the machine: why the venv prefers one.

    python bench/interpreter_bench.py [--steps N] [--repeats K] [--python PATH ...]

The FMUs run their physics in the interpreter of the process that hosts them (the master,
docs/master.md), so the build of CPython the venv is made from sets the speed of a run.
Two builds of 3.11 are usually on these machines:

- Debian's ``/usr/bin/python3.11``: a statically linked interpreter, built with profile-guided
  optimisation and link-time optimisation (Debian's python3.11 changelog: "Enable LTO/PGO
  builds"; ``ldd`` shows no libpython);
- a plain build such as pyenv's default (``./configure --enable-shared``, ``-O3``, no PGO, no
  LTO): every call into the interpreter goes through libpython3.11.so's PLT.

Each interpreter runs, in a child process of its own and with only ``src/`` on its path (the
physics is pure Python and the standard library), the two heaviest steps of a macro step: the
target's ``TargetModel.step`` (an RK4 step with four exact-loop coil fields, eddy torque and
force, gravity gradient; Ariane-5 parameters, coil 10 m away) and the chaser's ``ChaserModel.step``, best of ``--repeats`` stretches of ``--steps`` steps, the
children alternated.  It prints microseconds per step and the ratio to the first interpreter
(the baseline, default ``sys.executable``), and checks that every interpreter ends on the same
state bit for bit.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

CHILD = r"""
import json, sys, time
from eddybrake import rigid_body
from eddybrake.bodies import ChaserModel, TargetModel
steps, repeats = int(sys.argv[1]), int(sys.argv[2])
# Ariane-5 EPS in GTO at perigee, coil 10 m away (the parameters of ssp/ariane5/resources)
target = TargetModel(
    3055.3, ((11148.0, 0.0, 0.0), (0.0, 8058.0, 0.0), (0.0, 0.0, 6479.0)),
    ((173000.0, 0.0, 0.0), (0.0, 173000.0, 0.0), (0.0, 0.0, 173000.0)), 0.95,
    rigid_body.make_state((6628137.0, 0.0, 0.0), (0.0, 10139.080559912894, 1065.6603085467316),
                          (1.0, 0.0, 0.0, 0.0), (0.10471975511965978, 0.06981317007977318, 0.12217304763960307)))
chaser = ChaserModel(
    1402.0, ((2128.0, 0.0, 0.0), (0.0, 2128.0, 0.0), (0.0, 0.0, 1631.0)),
    rigid_body.make_state((6628136.999995635, -9.945218953681785, -1.045284632676435),
                          (0.008899602227538377, 10139.080559906217, 1065.6603085460297),
                          (0.7061378700365111, 0.037007117636270306, -0.03700710148226395, 0.7061375617997079),
                          (0.0, 0.0, 0.0015381289569217007)),
    coil_axis_C=(1.0, 0.0, 0.0))
def run_target(k):
    c = chaser.coil_outputs()
    target.set_coil(c[0], c[1], c[2], 57500.0, 1.65, c[3])
    target.step(float(k), 1.0)
def run_chaser(k):
    chaser.set_inputs((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), target.F_tc_avg_N, target.T_tc_avg_N)
    chaser.step(float(k), 1.0)
out = {}
for name, fn in (("target", run_target), ("chaser", run_chaser)):
    best = float("inf")
    k = 0
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(steps):
            fn(k)
            k += 1
        best = min(best, (time.perf_counter() - t0) / steps)
    out[name] = best * 1e6
out["state"] = [repr(x) for x in target.state + chaser.state]
out["version"] = sys.version.split()[0]
print(json.dumps(out))
"""


def default_pythons() -> list[str]:
    """``sys.executable`` first, then the other CPython 3.11 builds found on this machine."""
    found = [sys.executable]
    candidates = ["/usr/bin/python3.11", "/usr/local/bin/python3.11"]
    candidates += sorted(str(p) for p in Path.home().glob(".pyenv/versions/3.11*/bin/python3.11"))
    seen = {os.path.realpath(sys.executable)}
    for c in candidates:
        if os.path.exists(c) and os.path.realpath(c) not in seen:
            seen.add(os.path.realpath(c))
            found.append(c)
    return found


def measure(python: str, steps: int, repeats: int) -> dict:
    env = dict(os.environ, PYTHONPATH=str(REPO / "src"), PYTHONDONTWRITEBYTECODE="1")
    out = subprocess.run([python, "-c", CHILD, str(steps), str(repeats)], env=env,
                         capture_output=True, text=True, timeout=600)
    if out.returncode != 0:
        raise SystemExit(f"{python}: the benchmark child failed:\n{out.stderr.strip()}")
    return json.loads(out.stdout)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--steps", type=int, default=5000, help="steps per stretch (default 5000)")
    p.add_argument("--repeats", type=int, default=5, help="stretches per child, best kept (default 5)")
    p.add_argument("--rounds", type=int, default=3, help="children per interpreter, alternated (default 3)")
    p.add_argument("--python", action="append", help="an interpreter to compare (repeatable; the first "
                   "is the baseline; default: this one, then the other 3.11 builds found)")
    a = p.parse_args(argv)
    pythons = a.python or default_pythons()
    best: dict[str, dict] = {}
    for _ in range(a.rounds):
        for py in pythons:
            r = measure(py, a.steps, a.repeats)
            b = best.setdefault(py, r)
            for k in ("target", "chaser"):
                b[k] = min(b[k], r[k])
    base = best[pythons[0]]
    print("| interpreter | version | target step [us] | chaser step [us] | target + chaser [us] | "
          "ratio to the first (time) |")
    print("|---|---|---|---|---|---|")
    for py in pythons:
        r = best[py]
        tot = r["target"] + r["chaser"]
        print(f"| `{py}` | {r['version']} | {r['target']:.1f} | {r['chaser']:.1f} | {tot:.1f} | "
              f"{tot / (base['target'] + base['chaser']):.3f} |")
    same = all(best[py]["state"] == base["state"] for py in pythons)
    print(f"\nSame final states bit for bit under every interpreter: {'yes' if same else 'NO'}; "
          f"{a.steps} steps x best of {a.repeats}, {a.rounds} alternated children each.")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
