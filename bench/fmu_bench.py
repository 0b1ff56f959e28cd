#!/usr/bin/env python3
"""FMI cost per doStep of the three project FMUs, beside the same core calls without FMI.

    python bench/fmu_bench.py [--steps N] [--repeats R] [--case ariane4] [--no-shim-probe]

Each FMU is stepped at h = 1 s with the inputs it receives in the coupled run of the case
(recorded first from a Gauss-Seidel run of the three FMUs connected as ``ssp/make_cases.py``
connects them, parameters from ``ssp/<case>/resources/*.ssv``), replayed to five independent
copies of it, all stepped in the same loop iteration with the same inputs (so that the load of
a shared machine hits every path alike):

* ``core``: only the core calls the slave makes - ``TargetModel.set_coil`` + ``.step``,
  ``ChaserModel.set_inputs`` + ``.step``, ``Controller.step(t, h, sensed)`` (``Sensed`` built
  beforehand) - on the core object a slave built from the same parameters;
* ``slave``: the FMU's Python slave object in this process, ``set_real(all connected
  inputs)``, ``do_step``, ``get_real(all connected outputs)`` - no pythonfmu C++ layer, shim
  or ctypes; a second slave runs the script's ``step()`` alone (without ``FmuSlave.do_step``);
* ``raw``: the FMU through the ctypes functions ``fmi2SetReal/fmi2DoStep/fmi2GetReal`` with
  preallocated value-reference and value arrays, as ``orchestrator/master.py`` calls them,
  plus an ``fmi2SetReal`` of 0 values (the fixed cost of one FMI call).  The status shim serves
  these three calls by its fast path (tools/fmi2_shim, "Fast path");
* ``raw, pythonfmu path``: the same with the fast path off (``EDDYBRAKE_FMI_FAST=0`` at
  instantiation): every call through pythonfmu's C++ layer, the baseline of the fast path;
* ``fmpy``: the FMU through fmpy's wrapper methods ``FMU2Slave.setReal``, ``doStep``,
  ``getReal`` (new ctypes arrays and a Python status check on every call).

Timing (:func:`_measure`): each call is timed with ``perf_counter`` (the cost of one clock
read is included); the N steps are cut into batches of 25, each batch keeps its fastest time
over R repeats on fresh instances (instantiation not timed).  ``--no-shim-probe`` skips the
subprocess that builds the FMUs without the status shim (``build_fmu(shim=False)``) and times
their raw path, to isolate the shim's cost (a separate process: two copies of pythonfmu's
binary must not share one interpreter).

``run() -> list[dict]`` returns the rows; ``main`` prints them as tables.
"""
from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
for p in (REPO, REPO / "src"):
    if str(p) not in sys.path:
        sys.path.insert(0, str(p))

from rows_table import md_table  # noqa: E402  (bench/ is the script's folder)
from tools.fmu_build import PROJECT_SCRIPTS  # noqa: E402

H = 1.0
ORDER = ("controller", "target", "chaser")
TARGET_US = 15.0      # the goal: FMI layer <= 15 us per FMU per step
SCRIPTS = PROJECT_SCRIPTS
CLASSES = {"target": ("target_fmu.target_body", "TargetBody"),
           "chaser": ("chaser_fmu.chaser_body", "ChaserBody"),
           "controller": ("controller_fmu.pd_controller", "PdController")}


# ------------------------------------------------------------------------------ set-up
def build(out_dir: Path, shim: bool = True) -> dict[str, Path]:
    from tools.fmu_build import build_fmu
    return {n: build_fmu(s, out_dir, shim=shim) for n, s in SCRIPTS.items()}


def _make_cases():
    import importlib.util
    spec = importlib.util.spec_from_file_location("eddybrake_make_cases", REPO / "ssp" / "make_cases.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def case_parameters(case: str) -> dict[str, list[tuple[str, str, float]]]:
    """{component: [(name, type, value)]} from ssp/<case>/resources/<component>.ssv."""
    from orchestrator.ssp import load_ssv
    out = {}
    for n in ORDER:
        params, _ = load_ssv(REPO / "ssp" / case / "resources" / f"{n}.ssv")
        out[n] = [(p.name, p.type, p.value) for p in params]
    return out


def wiring() -> dict[str, dict]:
    """Per component: its connected inputs (and their sources) and its connected outputs."""
    conns = [(sc, sv, ec, ev) for sc, sv, ec, ev, _ in _make_cases().connections()]
    out = {}
    for n in ORDER:
        routes = [(sc, sv, ev) for sc, sv, ec, ev in conns if ec == n]
        outputs = list(dict.fromkeys(sv for sc, sv, _, _ in conns if sc == n))
        out[n] = {"routes": routes, "inputs": [ev for _, _, ev in routes], "outputs": outputs}
    return out


class Instance:
    """One FMU2Slave, parameterised and initialised, with raw ctypes handles."""

    def __init__(self, path: Path, unzip: str, name: str, params, inputs, outputs):
        from fmpy import read_model_description
        from fmpy.fmi2 import FMU2Slave, fmi2Real, fmi2ValueReference
        md = read_model_description(str(path))
        vr = {v.name: v.valueReference for v in md.modelVariables}
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        for pname, typ, value in params:
            if typ == "Integer":
                self.fmu.setInteger([vr[pname]], [int(value)])
            else:
                self.fmu.setReal([vr[pname]], [float(value)])
        self.vr_in = [vr[v] for v in inputs]
        self.vr_out = [vr[v] for v in outputs]
        self.n_in, self.n_out = len(inputs), len(outputs)
        f = self.fmu._functions
        self.c_set, self.c_get, self.c_do = f["fmi2SetReal"], f["fmi2GetReal"], f["fmi2DoStep"]
        self.a_in = (fmi2ValueReference * self.n_in)(*self.vr_in)
        self.b_in = (fmi2Real * self.n_in)()
        self.a_out = (fmi2ValueReference * self.n_out)(*self.vr_out)
        self.b_out = (fmi2Real * self.n_out)()
        self.component = self.fmu.component

    def init(self, first_inputs=None):
        self.fmu.enterInitializationMode()
        if first_inputs is not None:
            self.fmu.setReal(self.vr_in, first_inputs)
        self.fmu.exitInitializationMode()

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def record_inputs(fmus: dict[str, dict], params, wires, n_steps: int) -> dict[str, list[list[float]]]:
    """Inputs every FMU receives at each step of the coupled Gauss-Seidel run (fmpy)."""
    inst = {n: Instance(fmus[n]["path"], fmus[n]["dir"], f"rec_{n}", params[n],
                        wires[n]["inputs"], wires[n]["outputs"]) for n in ORDER}
    values = {n: {} for n in ORDER}

    def get(n):
        values[n] = dict(zip(wires[n]["outputs"], inst[n].fmu.getReal(inst[n].vr_out)))

    def inputs_of(n):
        return [values[src][sv] for src, sv, _ in wires[n]["routes"]]

    for s in inst.values():
        s.fmu.enterInitializationMode()
    for _ in ORDER:
        for n in ORDER:
            get(n)
        for n in ORDER:
            inst[n].fmu.setReal(inst[n].vr_in, inputs_of(n))
    for s in inst.values():
        s.fmu.exitInitializationMode()
    for n in ORDER:
        get(n)
    record = {n: [] for n in ORDER}
    t = 0.0
    for _ in range(n_steps):
        for n in ORDER:
            x = inputs_of(n)
            record[n].append(x)
            inst[n].fmu.setReal(inst[n].vr_in, x)
            inst[n].fmu.doStep(t, H)
            get(n)
        t += H
    for s in inst.values():
        s.close()
    return record


# ------------------------------------------------------------------------------ timing
BATCH = 25      # steps per timed batch


def _measure(make, run, n_steps: int, repeats: int, parts=("total",)) -> dict[str, float]:
    """us per step, robust to a loaded machine: the run is cut into batches of :data:`BATCH`
    steps; each batch keeps its fastest time over ``repeats`` fresh instances (``make()``, not
    timed); the per-step figure is the sum of those minima / n.  ``run(state, i0, i1, acc)``
    executes steps i0..i1-1 and may add per-call seconds to ``acc[part]`` (``"total"`` is the
    wall time of the batch)."""
    n_batches = -(-n_steps // BATCH)
    best = {p: [math.inf] * n_batches for p in parts}
    for _ in range(repeats):
        state = make()
        for k in range(n_batches):
            i0, i1 = k * BATCH, min(n_steps, (k + 1) * BATCH)
            acc = dict.fromkeys(parts, 0.0)
            t0 = time.perf_counter()
            run(state, i0, i1, acc)
            acc["total"] = time.perf_counter() - t0
            for p in parts:
                best[p][k] = min(best[p][k], acc[p])
        closer = getattr(state, "close", None)
        if closer is not None:
            closer()
    return {p: sum(v) / n_steps * 1e6 for p, v in best.items()}


def _python_slave(name, params, first_inputs, wires):
    """The FMU's slave class instantiated in this process, parameterised and initialised."""
    import importlib
    module, cls = CLASSES[name]
    slave = getattr(importlib.import_module(module), cls)(instance_name=f"py_{name}", resources=None)
    vr = {v.name: v.value_reference for v in slave.vars.values()}
    slave.setup_experiment(0.0)
    reals = [(vr[p], float(v)) for p, typ, v in params[name] if typ != "Integer"]
    ints = [(vr[p], int(v)) for p, typ, v in params[name] if typ == "Integer"]
    if reals:
        slave.set_real([a for a, _ in reals], [b for _, b in reals])
    if ints:
        slave.set_integer([a for a, _ in ints], [b for _, b in ints])
    slave.enter_initialization_mode()
    vr_in = [vr[v] for v in wires[name]["inputs"]]
    vr_out = [vr[v] for v in wires[name]["outputs"]]
    slave.set_real(vr_in, first_inputs)
    slave.exit_initialization_mode()
    if slave.fmi_status:
        raise RuntimeError(f"{name}: Python slave failed to initialise (fmi_status {slave.fmi_status})")
    return slave, vr_in, vr_out


def _core_arguments(name, wires, xs):
    """The core call's arguments for each step, built beforehand (tuples, as the slave passes)."""
    from eddybrake.guidance import Sensed
    idx = {v: i for i, v in enumerate(wires[name]["inputs"])}

    def g(x, base):
        return (x[idx[f"{base}.x"]], x[idx[f"{base}.y"]], x[idx[f"{base}.z"]])

    def q(x, base):
        return tuple(x[idx[f"{base}_{c}"]] for c in "wxyz")

    if name == "target":
        return [(g(x, "coil_centre_N"), g(x, "coil_velocity_N"), g(x, "coil_axis_N"),
                 x[idx["coil_ampere_turns_A"]], x[idx["coil_loop_radius_m"]], g(x, "omega_CN_N"))
                for x in xs]
    if name == "chaser":
        return [(g(x, "F_man_N"), g(x, "T_man_C"), g(x, "F_tc_N"), g(x, "T_tc_N")) for x in xs]
    return [Sensed(g(x, "r_TN_N"), g(x, "v_TN_N"), g(x, "r_CN_N"), g(x, "v_CN_N"),
                   q(x, "q_CN"), g(x, "omega_CN_C"), q(x, "q_TN"), g(x, "omega_TN_T")) for x in xs]


PARTS = ("total", "core", "s_set", "s_do", "s_get", "s_step", "r_set", "r_do", "r_get",
         "r_empty", "p_set", "p_do", "p_get", "fmpy")


def _instance_without_fast_path(*args) -> Instance:
    """An :class:`Instance` whose status shim does not use its fast path (pythonfmu's C++ path)."""
    import os
    previous = os.environ.get("EDDYBRAKE_FMI_FAST")
    os.environ["EDDYBRAKE_FMI_FAST"] = "0"
    try:
        return Instance(*args)
    finally:
        if previous is None:
            del os.environ["EDDYBRAKE_FMI_FAST"]
        else:
            os.environ["EDDYBRAKE_FMI_FAST"] = previous


class _Paired:
    """All paths of one FMU, stepped in the same loop iteration with the same inputs: the core
    object, a Python slave driven with do_step, a Python slave driven with the script's step()
    alone, an FMU through raw ctypes (fast path), the same through pythonfmu's path, and an FMU
    through fmpy's wrapper methods."""

    def __init__(self, fmus, params, wires, name, xs, tag, with_python=True):
        self.fmi_raw = Instance(fmus[name]["path"], fmus[name]["dir"], f"raw{tag}_{name}",
                                params[name], wires[name]["inputs"], wires[name]["outputs"])
        self.fmi_fmpy = Instance(fmus[name]["path"], fmus[name]["dir"], f"fmpy{tag}_{name}",
                                 params[name], wires[name]["inputs"], wires[name]["outputs"])
        self.fmi_slow = _instance_without_fast_path(
            fmus[name]["path"], fmus[name]["dir"], f"slow{tag}_{name}", params[name],
            wires[name]["inputs"], wires[name]["outputs"])
        self.fmi_raw.init(xs[0])
        self.fmi_fmpy.init(xs[0])
        self.fmi_slow.init(xs[0])
        self.with_python = with_python
        if with_python:
            self.slave_do = _python_slave(name, params, xs[0], wires)
            self.slave_step = _python_slave(name, params, xs[0], wires)
            core_slave, _, _ = _python_slave(name, params, xs[0], wires)
            self.core = core_slave._controller if name == "controller" else core_slave.model

    def close(self):
        self.fmi_raw.close()
        self.fmi_fmpy.close()
        self.fmi_slow.close()


def _accumulate(t: dict, prefix: str, durations) -> None:
    """``t[prefix + "_set" / "_do" / "_get"] +=`` the three durations of one set / step / get."""
    for part, d in zip(("set", "do", "get"), durations):
        t[f"{prefix}_{part}"] += d


def _slave_call_times(slave, ins, outs, x, step, ti, clock):
    """Durations of ``slave.set_real(ins, x)``, ``step(ti, H)``, ``slave.get_real(outs)``."""
    t0 = clock()
    slave.set_real(ins, x)
    t1 = clock()
    step(ti, H)
    t2 = clock()
    slave.get_real(outs)
    return t1 - t0, t2 - t1, clock() - t2


def _fmi_call_times(c, c_set, c_do, c_get, a_in, n_in, b_in, a_out, n_out, b_out, x, ti, clock):
    """One FMI step through raw ctypes with preallocated arrays: (status or-ed, durations of
    fmi2SetReal with the copy in, fmi2DoStep, fmi2GetReal with the copy out)."""
    t0 = clock()
    b_in[:] = x
    status = c_set(c, a_in, n_in, b_in)
    t1 = clock()
    status |= c_do(c, ti, H, 1)
    t2 = clock()
    status |= c_get(c, a_out, n_out, b_out)
    b_out[:]                    # copy out, as the master does
    return status, t1 - t0, t2 - t1, clock() - t2


def paired_loop(name, xs, args):
    """``run(state, i0, i1, acc)`` for :func:`_measure` over a :class:`_Paired` state."""
    clock = time.perf_counter

    def run(st, i0, i1, acc):
        r, f = st.fmi_raw, st.fmi_fmpy
        c, cs, cg, cd = r.component, r.c_set, r.c_get, r.c_do
        ai, bi, ni, ao, bo, no = r.a_in, r.b_in, r.n_in, r.a_out, r.b_out, r.n_out
        fmu, fvi, fvo = f.fmu, f.vr_in, f.vr_out
        w = st.fmi_slow
        pc, ps, pg, pd, pbi, pbo = w.component, w.c_set, w.c_get, w.c_do, w.b_in, w.b_out
        py = st.with_python
        if py:
            sd, sdi, sdo = st.slave_do
            ss, ssi, sso = st.slave_step
            core = st.core
            if name == "target":
                c_set, c_step = core.set_coil, core.step
            elif name == "chaser":
                c_set, c_step = core.set_inputs, core.step
            else:
                c_set, c_step = None, core.step
        t = dict.fromkeys(PARTS, 0.0)
        status = 0
        for i in range(i0, i1):
            x, ti = xs[i], i * H
            if py:
                # core alone
                t0 = clock()
                if c_set is None:
                    c_step(ti, H, args[i])
                else:
                    c_set(*args[i])
                    c_step(ti, H)
                t["core"] += clock() - t0
                # Python slave: set_real, do_step, get_real
                _accumulate(t, "s", _slave_call_times(sd, sdi, sdo, x, sd.do_step, ti, clock))
                # the script's step() alone (no FmuSlave.do_step around it)
                t["s_step"] += _slave_call_times(ss, ssi, sso, x, ss.step, ti, clock)[1]
            # FMU through raw ctypes with preallocated arrays
            code, *times = _fmi_call_times(c, cs, cd, cg, ai, ni, bi, ao, no, bo, x, ti, clock)
            status |= code
            _accumulate(t, "r", times)
            t3 = clock()
            cs(c, ai, 0, bi)            # the fixed cost of one FMI call
            t["r_empty"] += clock() - t3
            # the same FMU, fast path off: pythonfmu's C++ layer
            code, *times = _fmi_call_times(pc, ps, pd, pg, ai, ni, pbi, ao, no, pbo, x, ti, clock)
            status |= code
            _accumulate(t, "p", times)
            t4 = clock()
            # FMU through fmpy's wrapper methods
            fmu.setReal(fvi, x)
            fmu.doStep(ti, H)
            fmu.getReal(fvo)
            t["fmpy"] += clock() - t4
        if status:
            raise RuntimeError(f"{name}: FMI status {status} in the raw loop")
        for k, v in t.items():
            acc[k] += v
    return run


def measure_fmu(fmus, params, wires, record, n_steps, repeats, name, with_python=True) -> dict:
    xs = record[name][:n_steps]
    args = _core_arguments(name, wires, xs)
    counter = [0]

    def make():
        counter[0] += 1
        return _Paired(fmus, params, wires, name, xs, counter[0], with_python)

    m = _measure(make, paired_loop(name, xs, args), len(xs), repeats, PARTS)
    m["raw"] = m["r_set"] + m["r_do"] + m["r_get"]
    m["pyfmu"] = m["p_set"] + m["p_do"] + m["p_get"]
    m["slave"] = m["s_set"] + m["s_do"] + m["s_get"]
    return m


def _noshim_probe(n_steps: int, repeats: int, case: str) -> dict[str, dict]:
    """Raw loop of FMUs built without the shim, in a subprocess."""
    cmd = [sys.executable, str(Path(__file__).resolve()), "--_noshim-json", "--steps", str(n_steps),
           "--repeats", str(repeats), "--case", case]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    if done.returncode != 0:
        raise RuntimeError(f"no-shim probe failed:\n{done.stderr[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def _measure_all(shim: bool, n_steps: int, repeats: int, case: str, work: Path, with_python: bool):
    from fmpy import extract
    paths = build(work / ("fmus" if shim else "fmus_noshim"), shim=shim)
    fmus = {n: {"path": p, "dir": extract(str(p))} for n, p in paths.items()}
    params = case_parameters(case)
    wires = wiring()
    record = record_inputs(fmus, params, wires, n_steps)
    result = {}
    for n in ORDER:
        r = measure_fmu(fmus, params, wires, record, n_steps, repeats, n, with_python)
        r["n_in"], r["n_out"] = len(wires[n]["inputs"]), len(wires[n]["outputs"])
        result[n] = r
    return result


def run(n_steps: int = 600, repeats: int = 5, case: str = "ariane4",
        shim_probe: bool = True) -> list[dict]:
    """Measure; one row per FMU: us per step of each path, ratios, FMI layer cost, breakdown."""
    with tempfile.TemporaryDirectory(prefix="fmu_bench_") as tmp:
        m = _measure_all(True, n_steps, repeats, case, Path(tmp), with_python=True)
    noshim = _noshim_probe(n_steps, repeats, case) if shim_probe else None
    rows = []
    for n in ORDER:
        r = m[n]
        core = r["core"]
        row = {"fmu": n, "n_in": r["n_in"], "n_out": r["n_out"], "core_us": core,
               "slave_us": r["slave"], "raw_us": r["raw"], "fmpy_us": r["fmpy"],
               "raw_ratio": r["raw"] / core, "fmpy_ratio": r["fmpy"] / core,
               "raw_adds_us": r["raw"] - core, "fmpy_adds_us": r["fmpy"] - core,
               "meets_15us": (r["raw"] - core) <= TARGET_US,
               "slave_set_us": r["s_set"], "slave_get_us": r["s_get"], "slave_do_us": r["s_do"],
               "script_step_us": r["s_step"],
               "fmuslave_do_step_us": r["s_do"] - r["s_step"],     # FmuSlave.do_step wrapper
               "script_marshalling_us": r["s_step"] - core,        # the script around the core
               "raw_set_us": r["r_set"], "raw_get_us": r["r_get"], "raw_do_us": r["r_do"],
               "raw_empty_call_us": r["r_empty"],
               # the fast path off: the whole step, and pythonfmu's C++ layer + ctypes + shim
               # per call (that call - the slave method it ends in)
               "pyfmu_raw_us": r["pyfmu"], "pyfmu_adds_us": r["pyfmu"] - core,
               "fast_saves_us": r["pyfmu"] - r["raw"],
               "cpp_set_us": r["p_set"] - r["s_set"], "cpp_get_us": r["p_get"] - r["s_get"],
               "cpp_do_us": r["p_do"] - r["s_do"],
               "fmpy_wrapper_us": r["fmpy"] - r["raw"]}
        if noshim is not None:
            row["noshim_raw_us"] = noshim[n]["raw"]
            row["noshim_raw_empty_call_us"] = noshim[n]["r_empty"]
            row["shim_us"] = r["raw"] - noshim[n]["raw"]
            row["shim_empty_call_us"] = r["r_empty"] - noshim[n]["r_empty"]
        rows.append(row)
    return rows


def format_tables(rows: list[dict]) -> str:
    L = md_table(["FMU", "inputs / outputs", "core alone", "Python slave", "FMI raw ctypes (shim fast path)",
                  "FMI raw, pythonfmu path", "FMI fmpy wrapper", "raw / core", "FMI layer adds (raw)",
                  "... pythonfmu path", "... fmpy wrapper", "fast path saves"],
                 [[r["fmu"], f"{r['n_in']} / {r['n_out']}"]
                  + [f"{r[k]:.1f}" for k in ("core_us", "slave_us", "raw_us", "pyfmu_raw_us", "fmpy_us")]
                  + [f"{r['raw_ratio']:.2f}"]
                  + [f"{r[k]:.1f} us" for k in ("raw_adds_us", "pyfmu_adds_us", "fmpy_adds_us", "fast_saves_us")]
                  for r in rows])
    L += ["", "Where the FMI layer's time goes (us per step; the parts are timed inside one loop with "
          "perf_counter, so they add up only roughly to the totals above). Python side: the slave's "
          "set_real / get_real (what pythonfmu calls), FmuSlave.do_step around the script's step(), "
          "the script's marshalling around the core. C side: the three raw calls on the shim's fast "
          "path, and with the fast path off the pythonfmu C++ layer + ctypes + shim per call (that "
          "call minus the slave method it ends in):"]
    L += md_table(["FMU", "slave set_real / get_real", "FmuSlave.do_step wrapper (input checks)",
                   "script step marshalling (outputs, lists)", "fast path: setReal / doStep / getReal (whole calls)",
                   "pythonfmu path, C++ + ctypes + shim: setReal / getReal / doStep", "empty fmi2SetReal call",
                   "fmpy wrapper on top of raw", "shim: whole step / empty call"],
                  [[r["fmu"], f"{r['slave_set_us']:.1f} / {r['slave_get_us']:.1f}",
                    f"{r['fmuslave_do_step_us']:.1f}", f"{r['script_marshalling_us']:.1f}",
                    f"{r['raw_set_us']:.1f} / {r['raw_do_us']:.1f} / {r['raw_get_us']:.1f}",
                    f"{r['cpp_set_us']:.1f} / {r['cpp_get_us']:.1f} / {r['cpp_do_us']:.1f}",
                    f"{r['raw_empty_call_us']:.1f}", f"{r['fmpy_wrapper_us']:.1f}",
                    f"{r['shim_us']:+.1f} / {r['shim_empty_call_us']:+.2f}" if "shim_us" in r else "n/a"]
                   for r in rows])
    if any("shim_us" in r for r in rows):
        L += ["", "The shim column compares with FMUs built without the shim, timed in a separate "
              "process at another moment: on a shared machine only indicative (compare several runs "
              "of this benchmark before reading a difference of a few us into it)."]
    met = [r["fmu"] for r in rows if r["meets_15us"]]
    L += ["", f"Target: FMI layer <= {TARGET_US:g} us per FMU per step (raw path): "
          + ("met by all" if len(met) == len(rows) else f"met by {met or 'none'}")]
    return "\n".join(L)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=600)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--case", default="ariane4")
    p.add_argument("--no-shim-probe", action="store_true")
    p.add_argument("--_noshim-json", action="store_true", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args._noshim_json:
        with tempfile.TemporaryDirectory(prefix="fmu_bench_noshim_") as tmp:
            m = _measure_all(False, args.steps, args.repeats, args.case, Path(tmp), with_python=False)
        print(json.dumps(m))
        return 0
    import platform
    rows = run(args.steps, args.repeats, args.case, shim_probe=not args.no_shim_probe)
    print(f"FMU cost per doStep at h = {H:g} s, case {args.case}, best of {args.repeats} x {args.steps} "
          f"steps; CPython {platform.python_version()}, {platform.processor() or platform.machine()}\n")
    print(format_tables(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
