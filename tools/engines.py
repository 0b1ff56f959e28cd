#!/usr/bin/env python3
"""Run an SSP under co-simulation engines we did not write, and under ours, with the same inputs.

    python tools/engines.py run ENGINE SSP --stop-time 600 [--step 1] --output target.omega_TN_T.x ...
                                [--npz out.npz]
    python tools/engines.py bench ENGINE SSP [--steps 3000] [--repeats 3] [--step 1]

ENGINE is one of ``libcosim`` (Open Simulation Platform, PyPI ``libcosimpy``), ``ecos`` (PyPI
``ecospy``), ``fmpy-ssp`` (``fmpy.ssp.simulate_ssp``), ``ours-jacobi``, ``ours-gauss-seidel``
(``orchestrator.master.Master``).  From Python::

    from tools.engines import run, run_isolated
    res = run_isolated("libcosim", "ssp/ariane4.ssp", ["target.omega_TN_T.x"], stop_time=600)
    res.time, res.values["target.omega_TN_T.x"]          # numpy arrays, t = h, 2h, ..., stop

``run_isolated`` runs the engine in a fresh Python process (recommended: every engine then has
its own copy of the FMUs' Python interpreter state, see below); ``run`` runs it in this one.

Every engine reads the same SSP archive, unchanged, through its ordinary API.  Our SSPs have a
shape every engine here runs (``ssp/make_cases.py``): every connection goes from an output to an
input, and every parameter set of a case is named after the case.

* **libcosim** (``CosimExecution.from_ssp_file``) loads the archive as it is and applies the
  component parameter bindings (.ssv) and connections.  Times are integer nanoseconds.  An FMU
  that returns fmi2Error in initialisation makes libcosim throw from a worker thread: the process
  aborts (``terminate called after throwing an instance of 'cosim::error'``).
* **ecos** (``EcosSimulation(ssp_path=...)``) applies the parameter sets named in
  ``init(parameter_set=NAME)``: the case's name (the SSD's ``name``) applies all of them.  ecos
  goes on after an FMU returned fmi2Error (in initialisation or a step): the adapter reads our
  FMUs' ``fmi_status`` after the run and raises.
* **fmpy.ssp.simulate_ssp** ignores parameter bindings: the adapter passes the .ssv values as
  its ``parameter_set`` argument (names ``component.variable``), as a user would.  It starts
  every connection at 0.0 and sets the inputs to those zeros at the first step (a zero
  quaternion, a chaser mass of 0 kg: our FMUs refuse them there, fmi2Error), and labels each
  result row with the time at the *start* of the step whose results it holds.  This is the one
  adapter left (:data:`WORKAROUNDS`): it wraps fmpy's ``do_step`` so that before the first step
  every connection takes the initial value of its start connector, and shifts the times by one
  step.

After the run each adapter reads back every parameter of the .ssv files from the engine and
compares it with the file (:attr:`Run.parameters_checked`): a parameter an engine did not apply
is an error, not a silent difference.  The adapters do not convert units: :func:`read_ssp`
refuses an SSP whose connections or parameter values would need a unit conversion, or whose
connections carry a transformation (our master does both).

pythonfmu FMUs run the FMU's Python code in the host process: in a Python host (all engines
here) the binary uses the host's interpreter, no ``LD_PRELOAD`` is needed.  All FMUs of a
process share that interpreter and its ``sys.modules``; that, and libcosim's abort on an FMU
error, is why ``run_isolated`` gives each engine a process of its own.

The SSP is read by :func:`read_ssp` (tools/engines_ssp.py, re-exported here).
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time as _time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

try:
    from tools.engines_ssp import Ssp, read_ssp
except ImportError:  # run as a script (python tools/engines.py, run_isolated's child)
    from engines_ssp import Ssp, read_ssp

__all__ = ["ENGINES", "SCHEME", "WORKAROUNDS", "EngineError", "Ssp", "read_ssp",
           "Run", "run", "bench", "run_isolated", "bench_isolated", "main"]

REPO = Path(__file__).resolve().parents[1]

ENGINES = ("libcosim", "ecos", "fmpy-ssp", "ours-jacobi", "ours-gauss-seidel")
SCHEME = {"libcosim": "Jacobi", "ecos": "Jacobi", "fmpy-ssp": "Jacobi",
          "ours-jacobi": "Jacobi", "ours-gauss-seidel": "Gauss-Seidel"}
WORKAROUNDS = {
    "libcosim": "none",
    "ecos": "none (init(parameter_set=<case>))",
    "fmpy-ssp": "parameter bindings ignored: .ssv values passed as parameter_set; connections "
                "start at 0: set from the initial outputs before the first step; row times "
                "shifted by one step",
    "ours-jacobi": "none",
    "ours-gauss-seidel": "none",
}


class EngineError(RuntimeError):
    """An engine refused the SSP, failed a step or did not apply a parameter."""


# --- one session per engine: step(n), read(names) --------------------------------------------

class _Libcosim:
    """One libcosim execution of the SSP ``path`` (archive or folder, as it is), fixed step
    ``ns`` nanoseconds; with ``observe`` a last-value observer to read values from."""

    def __init__(self, path: Path, ns: int, observe: bool = True):
        from libcosimpy._internal import get_last_error_message
        from libcosimpy.CosimExecution import CosimExecution
        from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
        from libcosimpy.CosimObserver import CosimObserver
        log_output_level(CosimLogLevel.ERROR)
        try:
            self.ex = CosimExecution.from_ssp_file(str(path), step_size=ns)
        except AssertionError:
            raise EngineError(f"libcosim refused the SSP: {get_last_error_message()}") from None
        self.index = {s.name.decode(): s.index for s in self.ex.slave_infos()}
        self.vars = {n: {v.name.decode(): v for v in self.ex.slave_variables(i)} for n, i in self.index.items()}
        self.obs = None
        if observe:
            self.obs = CosimObserver.create_last_value()
            self.ex.add_observer(self.obs)

    def step(self, n: int = 1) -> None:
        if not self.ex.step(n):
            from libcosimpy._internal import get_last_error_message
            raise EngineError(f"libcosim: step failed: {get_last_error_message()}")

    def read(self, names: list[str]) -> list:
        out = []
        for name in names:
            comp, _, var = name.partition(".")
            v = self.vars[comp][var]
            reader = (self.obs.last_real_values, self.obs.last_integer_values,
                      self.obs.last_string_values, self.obs.last_boolean_values)[v.type]
            out.append(reader(self.index[comp], [v.reference])[0])
        return out

    def close(self) -> None:
        del self.obs, self.ex


def _open_libcosim(ssp: Ssp, step_size: float, observe: bool = True) -> _Libcosim:
    ns = round(step_size * 1e9)                  # libcosim counts time in integer nanoseconds
    if abs(ns * 1e-9 - step_size) > 1e-12 * step_size:
        raise EngineError(f"libcosim: step {step_size} s is not a whole number of nanoseconds")
    return _Libcosim(ssp.archive, ns, observe)


class _Ecos:
    def __init__(self, ssp: Ssp, step_size: float):
        from ecospy import EcosLib, EcosSimulation
        EcosLib.set_log_level("warn")
        try:
            self.sim = EcosSimulation(ssp_path=str(ssp.archive), step_size=step_size)
        except Exception as exc:
            raise EngineError(f"ecos refused the SSP: {exc}") from None
        # the parameter sets are named after the case: naming it applies them all
        if not self.sim.init(start_time=ssp.start_time, parameter_set=ssp.name):
            raise EngineError(f"ecos: init failed: {EcosLib.get_last_error()}")
        self.types = {f"{c.name}.{v}": t for c in ssp.components.values() for v, t in c.types.items()}

    def step(self, n: int = 1) -> None:
        self.sim.step(n)

    def read(self, names: list[str]) -> list:
        getter = {"Real": self.sim.get_real, "Integer": self.sim.get_integer,
                  "Boolean": self.sim.get_bool, "String": self.sim.get_string}
        return [getter[self.types[name]](name.replace(".", "::", 1)) for name in names]

    def close(self) -> None:
        self.sim.terminate()
        self.sim.free()


class _Ours:
    def __init__(self, ssp: Ssp, step_size: float, algorithm: str, watch: list[str]):
        sys.path.insert(0, str(REPO))
        from orchestrator.master import Master
        from orchestrator.ssp import load
        self.m = Master(load(ssp.archive), step_size=step_size, start_time=ssp.start_time,
                        algorithm=algorithm, record=[], watch=watch)
        self.m.initialize()

    def step(self, n: int = 1) -> None:
        from orchestrator.master import lean_gc
        with lean_gc():                  # as orchestrator/run.py steps
            for _ in range(n):
                self.m.do_step()

    def read(self, names: list[str]) -> list:
        out = []
        for name in names:
            comp, _, var = name.partition(".")
            sl = self.m.slaves[comp]
            if var in sl.outputs:
                out.append(sl.out_buf[sl.outputs.index(var)])
                continue
            v = sl.vars[var]
            getter = {"Real": sl.fmu.getReal, "Integer": sl.fmu.getInteger,
                      "Boolean": sl.fmu.getBoolean, "String": sl.fmu.getString}[v.type]
            out.append(getter([v.valueReference])[0])
        return out

    def close(self) -> None:
        self.m.terminate()


def _open(engine: str, ssp: Ssp, step_size: float, watch: list[str], record: bool = True):
    if engine == "libcosim":
        return _open_libcosim(ssp, step_size, observe=record)
    if engine == "ecos":
        return _Ecos(ssp, step_size)
    if engine in ("ours-jacobi", "ours-gauss-seidel"):
        return _Ours(ssp, step_size, engine[len("ours-"):], watch)
    raise ValueError(f"engine must be one of {', '.join(ENGINES)}, got '{engine}'")


# --- fmpy.ssp: one call runs the whole simulation ---------------------------------------------

def _fmpy_ssp(ssp: Ssp, step_size: float, stop_time: float, on_first_step=None):
    """``fmpy.ssp.simulate_ssp`` with the .ssv values as ``parameter_set`` and connections that
    start at the initial outputs.  ``on_first_step(components)`` is called before the first step;
    returns (result array with corrected times, wall-clock seconds from the first step)."""
    from types import SimpleNamespace
    import fmpy.ssp.simulation as fs

    params = [SimpleNamespace(name=f"{c.name}.{k}", value=v)
              for c in ssp.components.values() for k, v in c.parameters.items()]
    seen = {}
    orig_get_connections, orig_do_step = fs.get_connections, fs.do_step

    def get_connections(system):
        seen["connections"] = orig_get_connections(system)
        return seen["connections"]

    def do_step(component, t, h):
        if "t0" not in seen:
            for a, b in seen["connections"]:      # both ends: fmpy sets the inputs from b
                a.value = b.value = fs.get_value(a.parent, a.name)
            if on_first_step is not None:
                on_first_step({c.name: c for c in fs.find_components(component.parent)})
            seen["t0"] = _time.perf_counter()
        orig_do_step(component, t, h)

    fs.get_connections, fs.do_step = get_connections, do_step
    try:
        result = fs.simulate_ssp(str(ssp.archive), start_time=ssp.start_time, stop_time=stop_time,
                                 step_size=step_size, parameter_set=SimpleNamespace(parameters=params))
        wall = _time.perf_counter() - seen["t0"]
    finally:
        fs.get_connections, fs.do_step = orig_get_connections, orig_do_step
    result["time"] += step_size             # a row holds the values at the end of its step
    return result, wall


# --- run and bench ------------------------------------------------------------------------------

@dataclass
class Run:
    engine: str
    time: np.ndarray                             # t = start + h, ..., stop
    values: dict[str, np.ndarray]
    step_wall_s: float                           # wall-clock time of the stepping loop
    parameters_checked: int                      # .ssv values read back from the engine
    workaround: str = ""


def _check_parameters(engine: str, ssp: Ssp, read) -> int:
    names = [f"{c.name}.{k}" for c in ssp.components.values() for k in c.parameters]
    wanted = [v for c in ssp.components.values() for v in c.parameters.values()]
    got = read(names)
    wrong = [f"{n} = {g!r}, the .ssv says {w!r}" for n, g, w in zip(names, got, wanted) if g != w]
    if wrong:
        raise EngineError(f"{engine} did not apply {len(wrong)} parameter(s): " + "; ".join(wrong[:5]))
    return len(names)


def _check_fmu_status(engine: str, ssp: Ssp, read) -> None:
    """Our FMUs set their Integer ``fmi_status`` to 3 when they returned fmi2Error, and keep it
    (the error state is sticky).  ecos carries on after fmi2Error: this is how it is noticed."""
    names = [f"{c.name}.fmi_status" for c in ssp.components.values() if c.types.get("fmi_status") == "Integer"]
    bad = [f"{n} = {v}" for n, v in zip(names, read(names)) if v != 0]
    if bad:
        raise EngineError(f"{engine}: an FMU returned fmi2Error and the engine went on: {', '.join(bad)}")


def run(engine: str, ssp_path, outputs: list[str], stop_time: float, step_size: float | None = None,
        work_dir=None) -> Run:
    """Run ``ssp_path`` with ``engine`` from its start time to ``stop_time`` [s] and return the
    values of ``outputs`` (``component.variable``) after every step."""
    with tempfile.TemporaryDirectory(prefix=f"engines-{engine}-", dir=work_dir) as tmp:
        ssp = read_ssp(ssp_path, tmp)
        h = step_size or ssp.step_size
        if not h:
            raise ValueError("no step size: give step_size or an OSP FixedStepAlgorithm annotation")
        n = round((stop_time - ssp.start_time) / h)
        if engine == "fmpy-ssp":
            checked = {}

            def on_first_step(components):
                import fmpy.ssp.simulation as fs
                checked["n"] = _check_parameters(engine, ssp, lambda names: [
                    fs.get_value(components[x.partition(".")[0]], x.partition(".")[2]) for x in names])
            result, wall = _fmpy_ssp(ssp, h, stop_time, on_first_step)
            return Run(engine, np.asarray(result["time"]), {o: np.asarray(result[o]) for o in outputs},
                       wall, checked["n"], WORKAROUNDS[engine])
        session = _open(engine, ssp, h, outputs)
        try:
            rows = np.empty((n, len(outputs)))
            t0 = _time.perf_counter()
            for k in range(n):
                session.step(1)
                rows[k] = session.read(outputs)
            wall = _time.perf_counter() - t0
            _check_fmu_status(engine, ssp, session.read)
            checked = _check_parameters(engine, ssp, session.read)
        finally:
            session.close()
    times = ssp.start_time + h * np.arange(1, n + 1)
    return Run(engine, times, {o: rows[:, i] for i, o in enumerate(outputs)}, wall, checked,
               WORKAROUNDS[engine])


def bench(engine: str, ssp_path, steps: int = 3000, repeats: int = 3, step_size: float | None = None,
          warmup: int = 50) -> float:
    """Best of ``repeats`` of microseconds per macro step over ``steps`` steps, after ``warmup``
    steps.  No recording: the engine's own stepping loop (libcosim without observer, ecos without
    listener; fmpy.ssp records every connector, it cannot be told not to; ours reads the
    connected outputs only).  The set-up (loading,
    instantiation, initialisation) is not timed."""
    best = float("inf")
    with tempfile.TemporaryDirectory(prefix=f"engines-bench-{engine}-") as tmp:
        ssp = read_ssp(ssp_path, tmp)
        h = step_size or ssp.step_size
        if engine == "fmpy-ssp":
            for _ in range(repeats):         # one whole simulate_ssp per repeat, timed from step 1
                _, wall = _fmpy_ssp(ssp, h, ssp.start_time + steps * h)
                best = min(best, wall / steps)
            return best * 1e6
        session = _open(engine, ssp, h, [], record=False)
        try:
            session.step(warmup)
            for _ in range(repeats):
                t0 = _time.perf_counter()
                session.step(steps)
                best = min(best, (_time.perf_counter() - t0) / steps)
            if engine != "libcosim":             # (no observer to read from)
                _check_fmu_status(engine, ssp, session.read)
        finally:
            session.close()
    return best * 1e6


# --- one process per engine -----------------------------------------------------------------

def _subprocess(args: list[str], timeout: float) -> subprocess.CompletedProcess:
    proc = subprocess.run([sys.executable, str(Path(__file__).resolve()), *args],
                          capture_output=True, text=True, timeout=timeout, cwd=tempfile.gettempdir())
    if proc.returncode != 0:
        tail = "\n".join((proc.stderr or proc.stdout).strip().splitlines()[-15:])
        raise EngineError(f"{args[0]} {args[1]} exited with status {proc.returncode}:\n{tail}")
    return proc


def run_isolated(engine: str, ssp_path, outputs: list[str], stop_time: float,
                 step_size: float | None = None, timeout: float = 300) -> Run:
    """:func:`run` in a fresh Python process (same interpreter, ``sys.executable``)."""
    with tempfile.TemporaryDirectory(prefix="engines-") as tmp:
        npz = Path(tmp) / "run.npz"
        args = ["run", engine, str(Path(ssp_path).resolve()), "--stop-time", repr(stop_time),
                "--npz", str(npz), "--output", *outputs]
        if step_size:
            args += ["--step", repr(step_size)]
        _subprocess(args, timeout)
        with np.load(npz) as data:
            meta = json.loads(str(data["meta"]))
            return Run(engine, data["time"], {o: data[f"v{i}"] for i, o in enumerate(outputs)},
                       meta["step_wall_s"], meta["parameters_checked"], meta["workaround"])


def bench_isolated(engine: str, ssp_path, steps: int = 3000, repeats: int = 3,
                   step_size: float | None = None, timeout: float = 900) -> float:
    """:func:`bench` in a fresh Python process; microseconds per step."""
    args = ["bench", engine, str(Path(ssp_path).resolve()), "--steps", str(steps), "--repeats", str(repeats)]
    if step_size:
        args += ["--step", repr(step_size)]
    return json.loads(_subprocess(args, timeout).stdout.strip().splitlines()[-1])["us_per_step"]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="run and print (or save) the outputs")
    b = sub.add_parser("bench", help="microseconds per macro step")
    for q in (r, b):
        q.add_argument("engine", choices=ENGINES)
        q.add_argument("ssp")
        q.add_argument("--step", type=float, default=None, help="step [s] (default: the SSD's)")
    r.add_argument("--stop-time", type=float, required=True)
    r.add_argument("--output", nargs="+", required=True, metavar="COMP.VAR")
    r.add_argument("--npz", help="save time and values here instead of printing them")
    b.add_argument("--steps", type=int, default=3000)
    b.add_argument("--repeats", type=int, default=3)
    args = p.parse_args(argv)
    if args.command == "bench":
        us = bench(args.engine, args.ssp, args.steps, args.repeats, args.step)
        print(json.dumps({"engine": args.engine, "us_per_step": us}))
        return 0
    res = run(args.engine, args.ssp, args.output, args.stop_time, args.step)
    if args.npz:
        meta = {"step_wall_s": res.step_wall_s, "parameters_checked": res.parameters_checked,
                "workaround": res.workaround}
        np.savez(args.npz, time=res.time, meta=json.dumps(meta),
                 **{f"v{i}": res.values[o] for i, o in enumerate(args.output)})
    else:
        print("time," + ",".join(args.output))
        for k, t in enumerate(res.time):
            print(f"{float(t)!r}," + ",".join(repr(float(res.values[o][k])) for o in args.output))
    return 0


if __name__ == "__main__":
    sys.exit(main())
