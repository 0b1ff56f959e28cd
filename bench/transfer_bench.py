#!/usr/bin/env python3
"""Cost of moving values in and out of an FMU's Python slave: the three ways fmu_common could do it.

    python bench/transfer_bench.py [--calls N] [--repeats R]

For each project FMU's slave class (instantiated in this process at its start values, as
bench/fmu_bench.py does) and for the list of all its Real outputs (``fmi2GetReal``) and all its
Real inputs (``fmi2SetReal``), one call moves the whole list:

* ``generic``: pythonfmu's ``Fmi2Slave.get_real`` / ``set_real`` (per value: a lookup, an
  ``isinstance`` check and a getter or setter closure);
* ``table``: a loop over fmu_common's value-reference table (attribute, component index), the
  code ``FmuSlave.get_real`` / ``set_real`` fall back to for a list they have no compiled
  function for;
* ``compiled``: the function ``FmuSlave._compile_transfer`` generates once per list (what a
  host's repeated lists get), called directly.

Each figure is the best over R repeats of N calls, in ns per value; ``generic / compiled`` and
``table / compiled`` are the ratios the comments of src/fmu_common/slave.py refer to
(bench/performance_notes.md holds the figures of a run).
"""
from __future__ import annotations

import argparse
import importlib
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
for p in (REPO, REPO / "src"):
    if str(p) not in sys.path:
        sys.path.insert(0, str(p))

CLASSES = {"target": ("target_fmu.target_body", "TargetBody"),
           "chaser": ("chaser_fmu.chaser_body", "ChaserBody"),
           "controller": ("controller_fmu.pd_controller", "PdController")}


def _slave(name):
    module, cls = CLASSES[name]
    slave = getattr(importlib.import_module(module), cls)(instance_name=f"bench_{name}", resources=None)
    slave.setup_experiment(0.0)
    slave.enter_initialization_mode()
    slave.exit_initialization_mode()
    if slave.fmi_status:
        raise RuntimeError(f"{name}: the slave did not initialise at its start values")
    return slave


def _best(call, calls: int, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(calls):
            call()
        best = min(best, time.perf_counter() - t0)
    return best / calls


def measure(name: str, calls: int = 2000, repeats: int = 7) -> list[dict]:
    """Rows ``{fmu, direction, values, generic_ns, table_ns, compiled_ns}`` (ns per value)."""
    from pythonfmu import Fmi2Slave
    from pythonfmu.enums import Fmi2Causality
    from pythonfmu.variables import Real
    slave = _slave(name)
    slave.get_real([])                                  # builds the value-reference tables
    reals = [v for v in slave.vars.values() if isinstance(v, Real)]
    outs = tuple(v.value_reference for v in reals if v.causality == Fmi2Causality.output)
    ins = tuple(v.value_reference for v in reals if v.causality == Fmi2Causality.input)
    d = slave.__dict__
    rows = []

    get_table = slave._vr_get
    getter = slave._compile_transfer(outs, get_table, setter=False)

    def get_by_table():
        return [d[n] if i < 0 else d[n][i] for n, i in map(get_table.__getitem__, outs)]

    assert getter(d) == get_by_table() == Fmi2Slave.get_real(slave, list(outs))
    rows.append({"fmu": name, "direction": "get outputs", "values": len(outs),
                 "generic_ns": _best(lambda: Fmi2Slave.get_real(slave, outs), calls, repeats),
                 "table_ns": _best(get_by_table, calls, repeats),
                 "compiled_ns": _best(lambda: getter(d), calls, repeats)})

    set_table = slave._vr_set_input
    setter = slave._compile_transfer(ins, set_table, setter=True)
    values = [d[n] if i < 0 else d[n][i] for n, i in map(set_table.__getitem__, ins)]

    def set_by_table():
        for vr, value in zip(ins, values):
            n, i = set_table[vr]
            if i < 0:
                d[n] = float(value)
            else:
                d[n][i] = float(value)

    rows.append({"fmu": name, "direction": "set inputs", "values": len(ins),
                 "generic_ns": _best(lambda: Fmi2Slave.set_real(slave, ins, values), calls, repeats),
                 "table_ns": _best(set_by_table, calls, repeats),
                 "compiled_ns": _best(lambda: setter(d, values), calls, repeats)})
    for r in rows:
        n = max(1, r["values"])
        for k in ("generic_ns", "table_ns", "compiled_ns"):
            r[k] = r[k] / n * 1e9
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--calls", type=int, default=2000, help="calls per repeat (default 2000)")
    ap.add_argument("--repeats", type=int, default=7, help="repeats, the best is kept (default 7)")
    args = ap.parse_args(argv)
    if args.calls < 1 or args.repeats < 1:
        ap.error("--calls and --repeats must be >= 1")
    print("| FMU | call | values | generic [ns/value] | table [ns/value] | compiled [ns/value] "
          "| generic / compiled | table / compiled |")
    print("|---|---|---|---|---|---|---|---|")
    for name in CLASSES:
        for r in measure(name, args.calls, args.repeats):
            c = r["compiled_ns"]
            print(f"| {r['fmu']} | {r['direction']} | {r['values']} | {r['generic_ns']:.0f} | {r['table_ns']:.0f} "
                  f"| {c:.0f} | {r['generic_ns'] / c:.1f}x | {r['table_ns'] / c:.1f}x |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
