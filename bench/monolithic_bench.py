#!/usr/bin/env python3
"""Co-simulation against the same scenario as one monolithic Python loop: us per step and ratio.

    python bench/monolithic_bench.py [--cases ariane4,ariane5,sphere2d,envisat] [--steps 1000]
                                     [--repeats 5] [--quick]

The monolithic loop is ``orchestrator.monolithic.Monolithic``: the core objects the FMUs wrap,
built from the SSP's parameters and stepped in the master's order with the same step, no FMI and
no master (it reproduces the co-simulation bit for bit: ``tests/test_monolithic.py``, and the
end of every run here compares a few states).  Contenders, in one process per case, stepping
in lockstep along the same trajectory, alternating every 10 steps in a rotating order (a
round's figure is its median batch, the result the best of ``--repeats`` rounds):

* ``monolithic``: ``Monolithic.step``;
* ``co-sim``: ``orchestrator.master.Master.do_step`` (Gauss-Seidel, nothing recorded, no
  conditions; its compiled step where built) - the ratio of issue 17 (target with the compiled
  physics core: co-sim <= 3x monolithic; issue 9's 1.5x was for the Python physics);
* ``co-sim + conditions``: the same with the case's stop and warning conditions evaluated
  after every step as ``run.py`` does (``conditions.FirstTrue`` on the master's buffers; still
  nothing recorded: ``bench/memory_bench.py`` measures recording): the master as ``run.py``
  runs it.

Both co-simulation contenders reproduce the monolithic trajectory bit for bit.  (The parallel
worker mode measured here before was removed on 2026-12-20: bench/performance_notes.md.)

Also printed: the wall time these figures project for the full Ariane-4 case (1.634e6 steps to
3 deg/s; issue 17 target: <= 45 s, i.e. <= 27.5 us per step).  Markdown on stdout.
"""
from __future__ import annotations

import collections
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
for p in (REPO, REPO / "src"):
    if str(p) not in sys.path:
        sys.path.insert(0, str(p))

from cases_bench import case_parser, measure_cases, print_failed, print_header  # noqa: E402  (bench/ is the script's folder)
from rows_table import md_table  # noqa: E402
from timing import BATCH, batch_of, clock, rotated_rounds  # noqa: E402

ARIANE4_STEPS = 1.634e6      # full Ariane-4 case to 3 deg/s (the lead's run of run.py)
TARGET_RATIO = 3.0           # issue 17, compiled physics core
TARGET_S = 45.0              # issue 17: full Ariane-4 case
TARGET_US = TARGET_S / ARIANE4_STEPS * 1e6


def _conditions(case: str):
    """The case's conditions as run.py builds them: (names to watch, stop chain, warning chain)."""
    from orchestrator import run as run_py
    args = run_py.parse_args([str(REPO / "ssp" / f"{case}.ssp"), "--quiet", "--no-plots"])
    plan = run_py.prepare(args)
    names = sorted({n for c, _, _ in plan.conditions for n in c.names})
    stops = [c for c, _, kind in plan.conditions if kind != "warning"]
    warnings = [c for c, _, kind in plan.conditions if kind == "warning"]
    return names, stops, warnings, len(plan.conditions)


def measure_case(case: str, steps: int, repeats: int) -> dict:
    from orchestrator.conditions import FirstTrue
    from orchestrator.master import Master
    from orchestrator.ssp import load
    structure = load(REPO / "ssp" / f"{case}.ssp")
    h = structure.step_size
    names, stops, warns, n_conditions = _conditions(case)
    bare = Master(structure, step_size=h, record=[])
    cond = Master(structure, step_size=h, record=[], watch=names)
    for m in (bare, cond):
        m.initialize()
    from orchestrator.monolithic import Monolithic   # after the FMUs: the core they ship, as in run.py
    mono = Monolithic(structure)
    sources = {n: cond.value_source(n) for n in names}
    first_stop, first_warning = FirstTrue(stops, sources), FirstTrue(warns, sources)
    hits = collections.Counter()

    run_mono = batch_of(mono.step, "monolithic")
    run_bare = batch_of(bare.do_step, "cosim")

    def run_cond(out):
        step = cond.do_step
        t0 = clock()
        for _ in range(BATCH):
            step()
            if first_warning() >= 0:       # run.py reports a warning once and drops it; here
                hits["warning"] += 1         # the chain stays, the worst case
            if first_stop() >= 0:
                hits["stop"] += 1
        out["cosim_conditions"].append(clock() - t0)

    for _ in range(2):                                 # warm-up
        for f in (run_mono, run_bare, run_cond):
            f(collections.defaultdict(list))
    per_round, n_batches = rotated_rounds([run_mono, run_bare, run_cond], steps, repeats)
    us = {k: min(v) * 1e6 for k, v in per_round.items()}
    check = ["target.r_TN_N.x", "target.omega_TN_T.x", "target.q_TN_w"]
    if mono.chaser is not None:
        check += ["chaser.r_CN_N.x", "chaser.omega_CN_C.z"]
    vals = mono.values()
    same = all(bare.value(n) == vals[mono.record.index(n)] == cond.value(n) for n in check)
    for m in (bare, cond):
        m.terminate()
    return {"case": case, "step_s": h, "steps": n_batches * BATCH, "repeats": repeats, "us": us,
            "conditions": n_conditions, "condition_hits": dict(hits), "same_trajectory": same}


def format_results(results: list[dict]) -> str:
    L = md_table(["case", "h [s]", "monolithic us/step", "co-sim us/step", "co-sim / monolithic",
                  "co-sim + conditions us/step", "(conditions)", "ratio with conditions", "same trajectory"],
                 [[r["case"], f"{r['step_s']:g}", f"{u['monolithic']:.1f}", f"{u['cosim']:.1f}",
                   f"**{u['cosim'] / u['monolithic']:.2f}**", f"{u['cosim_conditions']:.1f}", str(r["conditions"]),
                   f"{u['cosim_conditions'] / u['monolithic']:.2f}", "bit for bit" if r["same_trajectory"] else "NO"]
                  for r, u in ((r, r["us"]) for r in results)])
    L += ["", f"Target (issue 17): co-sim / monolithic <= {TARGET_RATIO}: "
          + ", ".join(f"{r['case']} {'met' if r['us']['cosim'] / r['us']['monolithic'] <= TARGET_RATIO else 'not met'}"
                      for r in results) + "."]
    a4 = [r for r in results if r["case"] == "ariane4"]
    if a4:
        u = a4[0]["us"]
        proj = lambda x: f"{x * ARIANE4_STEPS * 1e-6:.0f} s ({x * ARIANE4_STEPS * 1e-6 / 60:.1f} min)"  # noqa: E731
        L += ["", f"Projected full Ariane-4 case ({ARIANE4_STEPS:.4g} steps to 3 deg/s, without recording): "
              f"monolithic {proj(u['monolithic'])}, co-sim {proj(u['cosim'])}, co-sim + conditions "
              f"{proj(u['cosim_conditions'])}; the target <= {TARGET_S:.0f} s needs <= {TARGET_US:.1f} us/step "
              f"(the monolithic loop alone is at {u['monolithic'] / TARGET_US:.2f}x of it)."]
    for r in results:
        L.append(f"- {r['case']}: {r['steps']} steps per round, best of {r['repeats']}; condition hits over "
                 f"the timed steps: {r['condition_hits'] or 'none'}")
    return "\n".join(L)


def main(argv=None) -> int:
    p = case_parser(__doc__, 1000)
    _, results, failed = measure_cases(p, argv, measure_case, Path(__file__).resolve(),
                                       "smoke run: 100 steps x 2", steps=100, repeats=2)
    print_header("Monolithic loop vs co-simulation, us per macro step")
    print(format_results(results))
    print_failed(failed)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
