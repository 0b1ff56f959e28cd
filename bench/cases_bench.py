#!/usr/bin/env python3
"""Microseconds per macro step and real-time factor of the cases, with a measured breakdown.

    python bench/cases_bench.py [--cases ariane4,ariane5,sphere2d,envisat] [--steps 400]
                                [--repeats 5] [--profile-steps 20000] [--no-profile] [--quick]

Each case (``ssp/<case>.ssp``) runs in its own process; in it, five contenders advance in lockstep
along the same trajectory, ``--steps`` macro steps per round, ``--repeats`` rounds.  A round is
cut into batches of 10 steps and the contenders alternate batch by batch (in a rotating order),
so that the load of a shared machine falls on all of them alike; a round's figure is its median
batch, the result the best round.  The contenders:

* ``co-sim``: ``orchestrator.master.Master`` (Gauss-Seidel, nothing recorded, no stop
  conditions) - the total, with the master's compiled step where built (docs/master.md);
* ``co-sim, Python loop``: the same master on its Python loop (``compiled_step=False``), the
  loop the next two contenders instrument and stub;
* ``instrumented``: another Master whose ctypes ``fmi2SetReal``/``fmi2DoStep``/``fmi2GetReal``
  of each FMU are wrapped in ``perf_counter`` pairs: the **FMI calls** of each FMU as the master
  sees them (everything behind the call: ctypes, shim, pythonfmu C++, the slave, the physics);
* ``stubbed``: a third Master, initialised with the FMUs, whose three FMI functions are then
  replaced by a Python stub returning OK: the **master overhead** (transfers, NaN/inf check,
  loop), measured alone; the stubs' own call cost (calibrated) is taken off;
* ``core``: ``orchestrator.monolithic.Monolithic`` stepped with clocks around each core call:
  ``Controller.step``, ``TargetModel.set_coil + step``, ``ChaserModel.set_inputs + step`` -
  **each FMU's physics**, fed with the very inputs the FMU receives (the monolithic loop
  reproduces the co-simulation bit for bit, ``tests/test_monolithic.py``; checked here again at
  the end of the run);
* ``monolithic``: the same loop without clocks (``Monolithic.step``).

Derived: **FMI layer** of an FMU = its FMI calls - its physics (the two measured separately, as
``bench/fmu_bench.py`` does); **residual** = total of the Python loop - (master overhead + all FMI
calls), what the separate measurements do not account for (interaction, caches, the
instrumentation).

``--profile-steps``: then a sampling profile of the bare master on ``ariane4``
(``bench/master_profile.py``: py-spy, else cProfile), in us per macro step.

Prints markdown to stdout.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
for p in (REPO, REPO / "src"):
    if str(p) not in sys.path:
        sys.path.insert(0, str(p))

from master_profile import run_profile  # noqa: E402  (bench/ is the script's folder)
from rows_table import md_table  # noqa: E402
from timing import BATCH, batch_of, clock, rotated_rounds  # noqa: E402

CASES = ("ariane4", "ariane5", "sphere2d", "envisat")


# ----------------------------------------------------------------------------- one case
def _clock_cost(n=200_000) -> float:
    """Seconds that one ``t0 = clock(); ...; acc += clock() - t0`` pair adds to a timed call."""
    best = math.inf
    for _ in range(3):
        acc = 0.0
        for _ in range(n):
            t0 = clock()
            acc += clock() - t0
        best = min(best, acc / n)
    return best


def _stub(*args):
    return 0


def _stub_cost(n=200_000) -> float:
    """Seconds of one call of :func:`_stub` with four arguments (as the master calls FMI)."""
    best = math.inf
    f = _stub
    for _ in range(3):
        t0 = clock()
        for _ in range(n):
            f(1, 2, 3, 4)
        t1 = clock()
        for _ in range(n):
            pass
        t2 = clock()
        best = min(best, ((t1 - t0) - (t2 - t1)) / n)
    return best


def _instrument(master, acc):
    """Wrap each slave's ctypes FMI functions with a clock pair adding to ``acc[(name, kind)]``."""
    for name, sl in master.slaves.items():
        for kind in ("_set", "_do", "_get"):
            fn = getattr(sl, kind)
            key = (name, kind[1:])
            acc[key] = 0.0

            def timed(*args, _fn=fn, _key=key):
                t0 = clock()
                r = _fn(*args)
                acc[_key] += clock() - t0
                return r
            setattr(sl, kind, timed)


def _calls_per_step(master) -> dict:
    """FMI calls each slave makes per Gauss-Seidel step: set (if inputs), do, get (if outputs)."""
    return {n: int(sl.n_in > 0) + 1 + int(sl.n_out > 0) for n, sl in master.slaves.items()}


def _timed_step(m, acc):
    """:meth:`Monolithic.step` with a clock pair around each core call (a copy of it: the end
    of the run checks that it went exactly where the untimed loop went)."""
    t, h = m.time, m.step_size
    target = m.target
    if m.kind == "target":
        args = m.coil_inputs
        t0 = clock()
        target.set_coil(*args)
        target.step(t, h)
        acc["target"] += clock() - t0
    else:
        chaser = m.chaser
        sensed = m.sensed()
        t0 = clock()
        out = m.controller.step(t, h, sensed)
        acc["controller"] += clock() - t0
        f1, f2 = out.F_mc1_N, out.F_mc2_N
        centre, velocity, axis, omega_CN_N, _ = chaser.coil_outputs()
        coil = (centre, velocity, axis, m.coil_ampere_turns_A, m.coil_loop_radius_m, omega_CN_N)
        t0 = clock()
        target.set_coil(*coil)
        target.step(t, h)
        acc["target"] += clock() - t0
        force = (f1[0] + f2[0], f1[1] + f2[1], f1[2] + f2[2])
        t0 = clock()
        chaser.set_inputs(force, out.T_mc1_C, target.F_tc_avg_N, target.T_tc_avg_N)
        chaser.step(t, h)
        acc["chaser"] += clock() - t0
    m.steps += 1
    m.time = m.start_time + m.steps * h


def measure_case(case: str, steps: int, repeats: int) -> dict:
    """All contenders of the module docstring on ``ssp/<case>.ssp``; us per macro step."""
    from orchestrator.master import Master
    from orchestrator.ssp import load
    structure = load(REPO / "ssp" / f"{case}.ssp")
    h = structure.step_size
    # the instrumented and stubbed masters wrap or replace the per-step FMI calls in Python, so they
    # run the master's Python loop (compiled_step=False); co-sim is the master as run.py builds it
    masters = {k: Master(structure, step_size=h, record=[], compiled_step="auto" if k == "cosim" else False)
               for k in ("cosim", "cosim_py", "instr", "stub")}
    for m in masters.values():
        m.initialize()
    # imported only now: the FMUs, instantiated first, have put the core they ship (in the SSP) on
    # sys.path, as in run.py, and the monolithic loop runs the very same modules
    from orchestrator.monolithic import Monolithic
    import eddybrake
    core_from = "the SSP's FMU resources" if "resources" in eddybrake.__file__ else eddybrake.__file__
    mono = {k: Monolithic(structure) for k in ("core", "plain")}
    calls = _calls_per_step(masters["cosim"])
    fmi_acc: dict = {}
    _instrument(masters["instr"], fmi_acc)
    for _ in range(20):                                   # warm-up, values in every buffer
        for m in masters.values():
            m.do_step()
        for m in mono.values():
            m.step()
    for sl in masters["stub"].slaves.values():
        sl._set = sl._get = sl._do = _stub
    c_clock, c_stub = _clock_cost(), _stub_cost()
    co, co_py = masters["cosim"].do_step, masters["cosim_py"].do_step
    stub, instr = masters["stub"].do_step, masters["instr"].do_step
    core_m, plain = mono["core"], mono["plain"].step

    def run_instr(out):
        for k in fmi_acc:
            fmi_acc[k] = 0.0
        t0 = clock()
        for _ in range(BATCH):
            instr()
        out["instrumented"].append(clock() - t0)
        for (name, kind), v in fmi_acc.items():
            out[f"fmi.{name}.{kind}"].append(v)

    def run_core(out):
        acc = dict.fromkeys(("controller", "target", "chaser") if core_m.kind == "three-body" else ("target",), 0.0)
        t0 = clock()
        for _ in range(BATCH):
            _timed_step(core_m, acc)
        out["core_loop"].append(clock() - t0)
        for name, v in acc.items():
            if v:
                out[f"core.{name}"].append(v)

    contenders = [batch_of(co, "total"), batch_of(co_py, "total_py"), batch_of(stub, "master"), run_instr,
                  run_core, batch_of(plain, "monolithic")]
    per_round, n_batches = rotated_rounds(contenders, steps, repeats)
    best = {key: min(v) for key, v in per_round.items()}
    steps = n_batches * BATCH
    us = {k: v * 1e6 for k, v in best.items()}
    # calibration: clock pairs inside the timed calls, stub calls in the stubbed master
    for name in masters["instr"].slaves:
        for kind in ("set", "do", "get"):
            if us.get(f"fmi.{name}.{kind}", 0.0) > 0.0:
                us[f"fmi.{name}.{kind}"] -= c_clock * 1e6
    for key in [k for k in us if k.startswith("core.")]:
        us[key] -= c_clock * 1e6
    us["master"] -= sum(calls.values()) * c_stub * 1e6
    # lockstep check: the timed and untimed monolithic loops and the co-simulation agree
    a, b = mono["core"], mono["plain"]
    same_mono = a.target.state == b.target.state and (a.chaser is None or a.chaser.state == b.chaser.state)
    names = ["target.r_TN_N.x", "target.omega_TN_T.x", "target.q_TN_w"]
    if a.chaser is not None:
        names += ["chaser.r_CN_N.x", "chaser.omega_CN_C.z"]
    co = masters["cosim"]
    cosim_vals = [co.value(n) for n in names]
    mono_vals = b.values()
    mono_vals = [mono_vals[b.record.index(n)] for n in names]
    order = list(co.order)
    from orchestrator.run import physics_cores
    cores = physics_cores(co)              # which path of the physics core the FMUs ran
    for m in masters.values():
        m.terminate()
    return {"case": case, "step_s": h, "steps": steps, "repeats": repeats, "us": us,
            "calls_per_step": calls, "clock_pair_us": c_clock * 1e6, "stub_call_us": c_stub * 1e6,
            "timed_equals_untimed": same_mono, "cosim_equals_monolithic": cosim_vals == mono_vals,
            "max_rel_difference": max(abs(x - y) / max(abs(x), 1e-300) for x, y in zip(cosim_vals, mono_vals)),
            "fmus": order, "core_from": core_from, "physics_core": cores,
            "compiled_step": masters["cosim"]._cstep is not None,
            "monolithic_core": {n: getattr(b, n).core for n in ("controller", "target", "chaser")
                                if getattr(b, n, None) is not None}}


def derive(r: dict) -> dict:
    """Per FMU: FMI calls, physics, FMI layer; totals, residual, real-time factor."""
    us = r["us"]
    per = {}
    for n in r["fmus"]:
        calls = sum(us.get(f"fmi.{n}.{k}", 0.0) for k in ("set", "do", "get"))
        core = us.get(f"core.{n}", 0.0)
        per[n] = {"set": us.get(f"fmi.{n}.set", 0.0), "do": us.get(f"fmi.{n}.do", 0.0),
                  "get": us.get(f"fmi.{n}.get", 0.0), "calls": calls, "core": core, "layer": calls - core}
    fmi = sum(p["calls"] for p in per.values())
    core = sum(p["core"] for p in per.values())
    total = us["total"]
    total_py = us.get("total_py", total)   # the master's Python loop, which the breakdown instruments
    return {"per": per, "total": total, "total_py": total_py, "rtf": r["step_s"] / (total * 1e-6),
            "master": us["master"], "fmi_calls": fmi, "core": core, "layer": fmi - core,
            "residual": total_py - us["master"] - fmi,
            "monolithic": us["monolithic"], "glue": us["monolithic"] - core,
            "ratio": total / us["monolithic"], "instrumented": us["instrumented"]}


def format_cases(results: list[dict]) -> str:
    derived = [(r, derive(r)) for r in results]
    L = md_table(["case", "h [s]", "co-sim us/step", "real-time factor", "co-sim, master's Python loop",
                  "master overhead (Python loop)", "FMI layer (all FMUs)", "physics (all FMUs)",
                  "residual (of the Python loop)", "monolithic us/step", "co-sim / monolithic"],
                 [[r["case"], f"{r['step_s']:g}", f"{d['total']:.1f}", f"{d['rtf']:,.0f}", f"{d['total_py']:.1f}",
                   f"{d['master']:.1f}", f"{d['layer']:.1f}", f"{d['core']:.1f}", f"{d['residual']:+.1f}",
                   f"{d['monolithic']:.1f}", f"{d['ratio']:.2f}"] for r, d in derived])
    L += ["", "Per FMU (us per macro step): the FMI calls as the master sees them (fmi2SetReal / fmi2DoStep / "
          "fmi2GetReal, clock pairs calibrated out), the physics core fed with the same inputs, and the FMI "
          "layer = calls - physics (ctypes, shim, pythonfmu C++, the slave's Python: input checks, marshalling, "
          "output publishing)."]
    L += md_table(["case", "FMU", "set / do / get", "FMI calls", "physics (core)", "FMI layer", "layer / physics"],
                  [[r["case"], n, f"{p['set']:.1f} / {p['do']:.1f} / {p['get']:.1f}", f"{p['calls']:.1f}",
                    f"{p['core']:.1f}", f"{p['layer']:.1f}", f"{p['layer'] / p['core']:.2f}"]
                   if p["core"] > 0 else [r["case"], n] + ["-"] * 5
                   for r, d in derived for n, p in d["per"].items()])
    L += ["", "Checks: "]
    for r in results:
        d = derive(r)
        L.append(f"- {r['case']}: {r['steps']} steps x best of {r['repeats']}; monolithic glue (building the "
                 f"core inputs) {d['glue']:.1f} us; the instrumented master ran at {d['instrumented']:.1f} us/step "
                 f"(clock pair {r['clock_pair_us']:.3f} us, stub call {r['stub_call_us']:.3f} us); "
                 f"timed core loop = untimed: {'yes' if r['timed_equals_untimed'] else 'NO'}; co-simulation = "
                 f"monolithic at the end: {'bit for bit' if r['cosim_equals_monolithic'] else 'NO, max rel %.1e' % r['max_rel_difference']}"
                 f"; core code (FMUs and monolithic loop alike) from {r['core_from']}")
    return "\n".join(L)


# ----------------------------------------------------------------------------- main
def child_main(measure, case: str, steps: int, repeats: int) -> int:
    """The child side of :func:`measure_in_children`: ``measure(case, steps, repeats)`` with every
    contender stepping under ``lean_gc()`` (as orchestrator/run.py steps), its JSON printed."""
    from orchestrator.master import lean_gc
    with lean_gc():
        result = measure(case, steps, repeats)
    print(json.dumps(result))
    return 0


def measure_in_children(script: Path, cases, steps: int, repeats: int) -> tuple[list, list[str]]:
    """Run ``script --_one CASE --steps N --repeats R`` in a child process per case (pythonfmu FMUs:
    one Python per process); ``(the JSON each printed last, one line per failed case)``."""
    results, failed = [], []
    for case in cases:
        out = subprocess.run([sys.executable, str(script), "--_one", case, "--steps", str(steps),
                              "--repeats", str(repeats)], capture_output=True, text=True, cwd=REPO)
        if out.returncode:
            failed.append(f"{case}: exit {out.returncode}: {out.stderr.strip().splitlines()[-1:]}")
            continue
        results.append(json.loads(out.stdout.strip().splitlines()[-1]))
    return results, failed


def case_parser(doc: str, steps: int, steps_help: str | None = None) -> argparse.ArgumentParser:
    """The options of a per-case bench (this script, bench/monolithic_bench.py): --cases, --steps,
    --repeats; the script adds its own, then calls :func:`measure_cases`."""
    p = argparse.ArgumentParser(description=doc.splitlines()[0])
    p.add_argument("--cases", default=",".join(CASES))
    p.add_argument("--steps", type=int, default=steps, help=steps_help)
    p.add_argument("--repeats", type=int, default=5)
    return p


def measure_cases(p: argparse.ArgumentParser, argv, measure, script: Path, quick_help: str, **quick):
    """Add ``--quick`` (it sets the options ``quick`` names) and the hidden ``--_one CASE`` to ``p``,
    parse ``argv``. In a child (``--_one``): :func:`child_main` of that case, then exit with its status.
    Otherwise ``(args, results, failed)`` of :func:`measure_in_children` over ``--cases``."""
    p.add_argument("--quick", action="store_true", help=quick_help)
    p.add_argument("--_one", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args._one:
        raise SystemExit(child_main(measure, args._one, args.steps, args.repeats))
    if args.quick:
        vars(args).update(quick)
    results, failed = measure_in_children(script, args.cases.split(","), args.steps, args.repeats)
    return args, results, failed


def print_header(title: str) -> None:
    """The first line of a per-case bench's output: title, CPython version, load average."""
    print(f"{title}; CPython {platform.python_version()}, load average {os.getloadavg()[0]:.2f} at the end\n")


def print_failed(failed: list[str]) -> None:
    for f in failed:
        print(f"\nFAILED {f}")


def main(argv=None) -> int:
    p = case_parser(__doc__, 400, "macro steps per round and contender")
    p.add_argument("--profile-steps", type=int, default=20000)
    p.add_argument("--no-profile", action="store_true")
    args, results, failed = measure_cases(p, argv, measure_case, Path(__file__).resolve(),
                                          "smoke run: 100 steps x 2, short profile",
                                          steps=100, repeats=2, profile_steps=2000)
    print_header("Cases, us per macro step (Gauss-Seidel, nothing recorded, no stop conditions)")
    print(format_cases(results))
    print_failed(failed)
    if not args.no_profile:
        print()
        a4 = [r for r in results if r["case"] == "ariane4"]
        print(run_profile("ariane4", args.profile_steps, derive(a4[0])["total"] if a4 else None))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
