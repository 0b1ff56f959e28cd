"""FMU build infrastructure: tools/fmu_build.py, tools/fmi2_shim, src/fmu_common, cross-check.

The example FMUs (tests/fixtures/example_oscillator.py, example_gain.py) are built once per
module into a temporary folder.  Truths used:
* the closed-form response of a damped oscillator to piecewise-constant forcing (the FMU
  integrates with RK4, so agreement to 1e-9 checks the whole FMI data path: inputs, delay,
  parameters, outputs, units of time);
* SI definitions of derived units (SI brochure) for the UnitDefinitions table;
* fmpy's own validators (validate_fmu, cross-check validate_test_fmu / validate_result).
"""
from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
import time
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE,
                       fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
from fmpy.validation import validate_fmu

from tools.fmu_build import FmuBuildError, build_fmu, postprocess_model_description
from tools.fmu_crosscheck import make_cross_check
from tools.fmu_units import UNITS

REPO = Path(__file__).resolve().parents[1]
FIXTURES = Path(__file__).parent / "fixtures"
H = 0.01  # communication step of the oscillator's DefaultExperiment [s]


# ------------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module", autouse=True)
def _restore_sys_path():
    """pythonfmu prepends each instance's resources/ to sys.path; undo it for later test files."""
    saved_path = list(sys.path)
    saved_modules = set(sys.modules)
    yield
    sys.path[:] = saved_path
    for name in ("example_oscillator", "example_gain"):
        if name not in saved_modules:
            sys.modules.pop(name, None)


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    out = tmp_path_factory.mktemp("fmus")
    t0 = time.perf_counter()
    oscillator = build_fmu(FIXTURES / "example_oscillator.py", out)
    build_seconds = time.perf_counter() - t0
    gain = build_fmu(FIXTURES / "example_gain.py", out)
    return {"osc": oscillator, "gain": gain, "build_seconds": build_seconds,
            "osc_dir": extract(str(oscillator)), "gain_dir": extract(str(gain))}


class Slave:
    """An FMU2Slave with its own capturing logger.

    The status shim hands the logger finished text (no varargs), so no fmpy.logging proxy is
    needed.  (fmpy's addLoggerProxy keeps ONE process-wide pointer to the last logger given to
    it; a test that lets that callback be garbage-collected corrupts the heap later.)
    """

    def __init__(self, fmu_path, unzipdir, instance_name="inst", logging_on=False):
        from fmpy import calloc, free

        self.md = read_model_description(str(fmu_path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.messages = []

        def logger(env, name, status, category, message):
            self.messages.append((status, message.decode().replace("%%", "%")))

        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = fmi2CallbackLoggerTYPE(logger)
        self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=unzipdir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=instance_name)
        self.fmu.instantiate(callbacks=self._callbacks, loggingOn=logging_on)

    def set(self, **values):
        names = [n.replace("__", ".") for n in values]
        self.fmu.setReal([self.vr[n] for n in names], [float(v) for v in values.values()])

    def set_int(self, **values):
        self.fmu.setInteger([self.vr[n] for n in values], [int(v) for v in values.values()])

    def get(self, *names):
        return self.fmu.getReal([self.vr[n] for n in names])

    def init(self, start_time=0.0):
        self.fmu.setupExperiment(startTime=start_time)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


# ------------------------------------------------------------------------------- truths
def damped_axis(m, k, c, x0, v0, segments, times):
    """Closed-form x(t), v(t) of m x'' + c x' + k x = F(t), F piecewise constant, underdamped.

    ``segments`` = [(t_start, F), ...] sorted, first t_start = 0.  On each segment
    y = x - F/k obeys y = e^{-s t}(y0 cos wd t + (v0 + s y0)/wd sin wd t), s = c/(2m),
    wd = sqrt(k/m - s^2); the state is carried across the segment boundaries.
    """
    s = c / (2.0 * m)
    w0sq = k / m
    wd = math.sqrt(w0sq - s * s)

    def advance(x, v, force, tau):
        y0 = x - force / k
        e = math.exp(-s * tau)
        cos, sin = math.cos(wd * tau), math.sin(wd * tau)
        y = e * (y0 * cos + (v + s * y0) / wd * sin)
        vel = e * (v * cos - (s * v + w0sq * y0) / wd * sin)
        return y + force / k, vel

    xs, vs = [], []
    for t in times:
        x, v, t_now = x0, v0, 0.0
        for i, (t_start, force) in enumerate(segments):
            t_end = segments[i + 1][0] if i + 1 < len(segments) else math.inf
            if t <= t_end:
                x, v = advance(x, v, force, t - t_now)
                break
            x, v = advance(x, v, force, t_end - t_now)
            t_now = t_end
        xs.append(x)
        vs.append(v)
    return np.array(xs), np.array(vs)


# SI brochure: derived units in base units (kg, m, s, A, rad) and the prefixes used
SI = {
    "1": ({}, 1.0), "kg": ({"kg": 1}, 1.0), "m": ({"m": 1}, 1.0), "s": ({"s": 1}, 1.0),
    "A": ({"A": 1}, 1.0), "K": ({"K": 1}, 1.0), "rad": ({"rad": 1}, 1.0),
    "deg": ({"rad": 1}, math.pi / 180.0), "km": ({"m": 1}, 1e3),
    "Hz": ({"s": -1}, 1.0), "N": ({"kg": 1, "m": 1, "s": -2}, 1.0),
}
SI["J"] = ({"kg": 1, "m": 2, "s": -2}, 1.0)                    # N m
SI["W"] = ({"kg": 1, "m": 2, "s": -3}, 1.0)                    # J / s
SI["V"] = ({"kg": 1, "m": 2, "s": -3, "A": -1}, 1.0)           # W / A
SI["Ohm"] = ({"kg": 1, "m": 2, "s": -3, "A": -2}, 1.0)         # V / A
SI["S"] = ({"kg": -1, "m": -2, "s": 3, "A": 2}, 1.0)           # 1 / Ohm
SI["Wb"] = ({"kg": 1, "m": 2, "s": -2, "A": -1}, 1.0)          # V s
SI["T"] = ({"kg": 1, "s": -2, "A": -1}, 1.0)                   # Wb / m^2
SI["nT"] = (SI["T"][0], 1e-9)
SI["H"] = ({"kg": 1, "m": 2, "s": -2, "A": -2}, 1.0)           # Wb / A


def parse_unit(name):
    """Exponents and factor of an FMI/Modelica unit string such as 'N.m.s/rad' or 'S.m4'."""
    exponents, factor = {}, 1.0
    if name == "1":
        return {}, 1.0
    numerator, *denominators = name.split("/")
    for sign, part in [(1, numerator)] + [(-1, d) for d in denominators]:
        for token in part.split("."):
            if token == "1":          # '1/s': a dimensionless numerator
                continue
            base = token.rstrip("0123456789")
            power = int(token[len(base):] or 1) * sign
            unit_exp, unit_factor = SI[base]
            factor *= unit_factor ** power
            for b, e in unit_exp.items():
                exponents[b] = exponents.get(b, 0) + e * power
    return {b: e for b, e in exponents.items() if e}, factor


def step_input_csv(path, t_step=1.005, fx=0.5, fz=-0.2):
    """F.x steps from 0 to fx between two communication points; F.z is constant."""
    path.write_text("time,F.x,F.y,F.z\n"
                    f"0,0,0,{fz}\n{t_step - 0.001},0,0,{fz}\n{t_step + 0.001},{fx},0,{fz}\n"
                    f"10,{fx},0,{fz}\n")
    return path


# ------------------------------------------------------------------------------- build + XML
def test_build_is_fast_and_fmpy_validate_reports_zero_problems(built):
    assert built["build_seconds"] < 5.0
    assert validate_fmu(str(built["osc"])) == []
    assert validate_fmu(str(built["gain"])) == []


def test_model_description_units_descriptions_structure(built):
    md = read_model_description(str(built["osc"]), validate=True)
    units = {u.name: u for u in md.unitDefinitions}
    for v in md.modelVariables:
        assert v.description and v.description.strip(), v.name
        if v.type == "Real":
            assert v.unit in units, v.name
    assert md.defaultExperiment.stopTime == "10.0" and md.defaultExperiment.stepSize == "0.01"
    outputs = {u.variable.name for u in md.outputs}
    assert outputs == {v.name for v in md.modelVariables if v.causality == "output"}
    initial = {u.variable.name for u in md.initialUnknowns}
    assert initial == outputs | {"omega_n", "zeta"}
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    mass = next(v for v in md.modelVariables if v.name == "mass")
    assert (mass.unit, mass.min, mass.start) == ("kg", "0", "2")
    substeps = next(v for v in md.modelVariables if v.name == "substeps")
    assert (substeps.type, substeps.min, substeps.max) == ("Integer", "1", "100000")
    with zipfile.ZipFile(built["osc"]) as z:
        names = z.namelist()
        doc = z.read("documentation/index.html").decode()
    for required in ("resources/eddybrake/vec.py", "resources/fmu_common/slave.py",
                     "resources/example_oscillator.py", "binaries/linux64/ExampleOscillator.so",
                     "binaries/linux64/pythonfmu-export.so"):
        assert required in names
    assert not any("__pycache__" in n for n in names)
    for v in md.modelVariables:
        assert f"<td>{v.name}</td>" in doc
        assert v.description.replace("'", "&#x27;") in doc
    assert "<td>N.s/m</td><td>kg^1 s^-1</td>" in doc


def test_unit_table_matches_si_definitions():
    for name, (exponents, factor, offset) in UNITS.items():
        expected_exponents, expected_factor = parse_unit(name)
        assert exponents == expected_exponents, name
        assert factor == pytest.approx(expected_factor, rel=1e-15), name
        assert offset == 0.0


def test_unit_definitions_written_with_base_unit_exponents(built):
    with zipfile.ZipFile(built["osc"]) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    written = {u.get("name"): {k: int(v) for k, v in u.find("BaseUnit").attrib.items()
                               if k not in ("factor", "offset")}
               for u in root.find("UnitDefinitions")}
    assert written["N.s/m"] == {"kg": 1, "s": -1}
    assert written["rad/s"] == {"rad": 1, "s": -1}
    assert written["1"] == {}
    for name, exponents in written.items():
        assert exponents == parse_unit(name)[0]


MINIMAL_XML = b"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="M" guid="g">
  <CoSimulation modelIdentifier="M"/>
  <DefaultExperiment startTime="0" stopTime="1"/>
  <ModelVariables>
    <ScalarVariable name="y" valueReference="0" causality="output" description="%s"><Real %s/></ScalarVariable>
  </ModelVariables>
  <ModelStructure/>
</fmiModelDescription>"""


@pytest.mark.parametrize("description, real_attributes, message", [
    (b"out", b"", "Real variable 'y' has no unit"),
    (b"", b'unit="m"', "variable 'y' has no description"),
    (b"out", b'unit="furlong"', "unit 'furlong' is not defined"),
])
def test_postprocess_rejects_missing_unit_description_or_unknown_unit(description, real_attributes,
                                                                     message):
    with pytest.raises(FmuBuildError, match=message):
        postprocess_model_description(MINIMAL_XML % (description, real_attributes))


PLAIN_SLAVE = """
from pythonfmu import Fmi2Slave, Fmi2Causality, Real
from pythonfmu.default_experiment import DefaultExperiment

class PlainSlave(Fmi2Slave):
    default_experiment = DefaultExperiment(0.0, 1.0, 0.1)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.y = 0.0
        self.register_variable(Real("y", causality=Fmi2Causality.output, description="output"))

    def do_step(self, t, h):
        return True
"""


def test_shim_refuses_a_slave_without_status_variable(tmp_path):
    script = tmp_path / "plain_slave_probe.py"
    script.write_text(PLAIN_SLAVE)
    with pytest.raises(FmuBuildError, match="needs a slave derived from fmu_common.FmuSlave"):
        build_fmu(script, tmp_path / "out")
    with pytest.raises(FmuBuildError, match="Real variable 'y' has no unit"):
        build_fmu(script, tmp_path / "out", shim=False)


def test_postprocess_adds_structure_and_orders_elements():
    xml = postprocess_model_description(MINIMAL_XML % (b"out", b'unit="m"'))
    root = ET.fromstring(xml)
    assert [e.tag for e in root] == ["CoSimulation", "UnitDefinitions", "DefaultExperiment",
                                     "ModelVariables", "ModelStructure"]
    structure = root.find("ModelStructure")
    assert [u.get("index") for u in structure.find("Outputs")] == ["1"]
    assert [u.get("index") for u in structure.find("InitialUnknowns")] == ["1"]


# ------------------------------------------------------------------------------- simulation
@pytest.mark.parametrize("delay_steps", [0, 7])
def test_simulation_with_input_csv_matches_closed_form(built, tmp_path, delay_steps):
    csv = step_input_csv(tmp_path / "in.csv")
    signals = np.genfromtxt(csv, delimiter=",", names=True, deletechars="")
    result = simulate_fmu(str(built["osc"]), input=signals,
                          start_values={"delay_steps": delay_steps},
                          output=["r.x", "r.y", "r.z", "v.x", "v.y", "v.z", "energy"])
    t = result["time"]
    assert t[0] == 0.0 and t[-1] == pytest.approx(10.0) and len(t) == 1001
    m, k, c, delay = 2.0, 8.0, 0.4, delay_steps * H
    # zero-order hold at the communication points: the F.x step is seen from t = 1.01 s,
    # the delay line shifts every applied force by delay_steps steps (zeros before)
    forcing = {"x": [(0.0, 0.0), (1.01 + delay, 0.5)], "y": [(0.0, 0.0)],
               "z": [(0.0, 0.0), (delay, -0.2)] if delay_steps else [(0.0, -0.2)]}
    initial = {"x": (0.1, 0.0), "y": (0.0, 0.2), "z": (-0.05, 0.0)}
    energy = np.zeros_like(t)
    for axis in "xyz":
        x, v = damped_axis(m, k, c, *initial[axis], forcing[axis], t)
        np.testing.assert_allclose(result[f"r.{axis}"], x, rtol=0, atol=1e-9)
        np.testing.assert_allclose(result[f"v.{axis}"], v, rtol=0, atol=1e-9)
        energy += 0.5 * m * v ** 2 + 0.5 * k * x ** 2
    np.testing.assert_allclose(result["energy"], energy, rtol=0, atol=1e-9)


def test_calculated_parameters_after_initialization(built):
    s = Slave(built["osc"], built["osc_dir"])
    s.set(mass=3.0, stiffness=12.0, damping=0.6)
    s.init()
    omega_n, zeta = s.get("omega_n", "zeta")
    assert omega_n == pytest.approx(2.0, rel=1e-15)
    assert zeta == pytest.approx(0.6 / (2 * math.sqrt(36.0)), rel=1e-15)
    s.close()


# ------------------------------------------------------------------------------- errors
@pytest.mark.parametrize("name, value, expected", [
    ("mass", -5.0, "parameter mass must be > 0 kg, got -5.0"),
    ("mass", 0.0, "parameter mass must be > 0 kg, got 0.0"),
    ("damping", float("nan"), "parameter damping must be >= 0 N.s/m, got nan"),
    ("r0.y", float("inf"), "parameter r0.y must be finite m, got inf"),
    ("damping_ratio_limit", 0.0, "parameter damping_ratio_limit must be in (0, 100], got 0.0"),
])
def test_bad_parameter_returns_fmi2error_with_message(built, name, value, expected):
    s = Slave(built["osc"], built["osc_dir"], logging_on=False)
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    s.set(**{name.replace(".", "__"): value})
    with pytest.raises(FMICallException) as info:
        s.fmu.exitInitializationMode()
    assert info.value.status == 3                       # fmi2Error, not fmi2Fatal
    assert (3, f"inst: {expected}") in s.messages       # reaches the host with loggingOn=false
    # the instance is still alive and answers
    assert s.fmu.getInteger([0]) == [3]
    got = s.get(name)[0]
    assert got == value or (math.isnan(got) and math.isnan(value))
    with pytest.raises(FMICallException) as info:
        s.fmu.doStep(0.0, H)
    assert info.value.status == 3
    s.fmu.reset()                                       # fmi2Reset: a fresh slave
    s.init()
    s.fmu.doStep(0.0, H)
    s.close()


def test_bad_integer_parameter_returns_fmi2error(built):
    s = Slave(built["osc"], built["osc_dir"])
    s.set_int(substeps=0)
    with pytest.raises(FMICallException) as info:
        s.init()
    assert info.value.status == 3
    assert (3, "inst: parameter substeps must be in [1, 100000], got 0") in s.messages
    s.close()


def test_cross_variable_check_reports_error(built):
    s = Slave(built["osc"], built["osc_dir"])
    s.set(damping=100.0, damping_ratio_limit=1.0)
    with pytest.raises(FMICallException) as info:
        s.init()
    assert info.value.status == 3
    assert any("damping ratio c/(2 sqrt(k m)) must be <= damping_ratio_limit 1" in m
               for _, m in s.messages)
    s.close()


def test_nan_input_returns_fmi2error_and_state_restore_recovers(built):
    s = Slave(built["osc"], built["osc_dir"])
    s.init()
    for i in range(5):
        s.fmu.doStep(i * H, H)
    good = s.fmu.getFMUstate()
    r_before = s.get("r.x", "r.y", "r.z")
    s.set(F__x=float("nan"))
    with pytest.raises(FMICallException) as info:
        s.fmu.doStep(5 * H, H)
    assert info.value.status == 3
    assert (3, "inst: input F.x must be finite N, got nan") in s.messages
    assert s.get("r.x", "r.y", "r.z") == r_before     # outputs untouched, instance alive
    s.fmu.setFMUstate(good)                            # back to the last good state
    s.fmu.doStep(5 * H, H)
    assert all(math.isfinite(x) for x in s.get("r.x", "r.y", "r.z"))
    s.fmu.freeFMUstate(good)
    s.close()


def test_percent_in_message_reaches_host_verbatim(built):
    s = Slave(built["gain"], built["gain_dir"], "pct")
    s.set(gain=2e6)
    with pytest.raises(FMICallException) as info:
        s.init()
    assert info.value.status == 3
    assert (3, "pct: gain must be within 100% of 1e6 in magnitude, got 2e+06") in s.messages
    s.close()


def test_percent_in_message_is_not_a_format_directive(built):
    # pythonfmu passes messages as printf formats; the base class escapes '%'
    sys.path.insert(0, str(FIXTURES))
    sys.path.insert(0, str(REPO / "src"))
    try:
        from fmu_common.slave import _escape_percent
    finally:
        sys.path.remove(str(FIXTURES))
        sys.path.remove(str(REPO / "src"))
    assert _escape_percent("50% of %s") == "50%% of %%s"


def _initialised_python_oscillator(tmp_path):
    """The example oscillator's slave as a plain Python object (no FMI), initialised."""
    sys.path.insert(0, str(FIXTURES))
    try:
        import example_oscillator
        slave = example_oscillator.ExampleOscillator(instance_name="py", resources=str(tmp_path))
    finally:
        sys.path.remove(str(FIXTURES))
        sys.modules.pop("example_oscillator", None)
    slave.setup_experiment(0.0)
    slave.enter_initialization_mode()
    slave.exit_initialization_mode()
    return slave


def test_exception_in_step_becomes_error_in_python(tmp_path):
    """Base class unit test without FMI: an exception in step() is caught and reported."""
    slave = _initialised_python_oscillator(tmp_path)
    assert slave.do_step(0.0, H) is True

    def broken(t, h):
        raise ValueError("core says no")
    slave.step = broken
    assert slave.do_step(H, H) is False
    assert slave.fmi_status == 3
    assert [m.msg for m in slave.log_queue][-1] == f"py: doStep at t={H!r} s: ValueError: core says no"


def test_compiled_value_transfer_matches_pythonfmu_generic_access(tmp_path):
    """fmu_common compiles one get/set function per value-reference list a host repeats.  Truth:
    pythonfmu's own generic access (one getter/setter closure per variable, the path the base
    class falls back to).  Random lists of scalars and vector components, every list twice
    (compiled, then cached), the 65th new list past the cache bound, and a list holding a
    parameter (served by the checked generic setter) all agree."""
    import random
    from pythonfmu import Fmi2Slave
    slave = _initialised_python_oscillator(tmp_path)
    slave.do_step(0.0, H)
    vrs = {v.name: v.value_reference for v in slave.vars.values()}
    outputs = [vr for n, vr in vrs.items() if n.split(".")[0] in ("r", "v", "energy")]
    inputs = [vrs[f"F.{c}"] for c in "xyz"]
    rng = random.Random(7)
    seen = set()
    for trial in range(80):                     # more lists than the cache holds (64)
        picks = rng.sample(outputs + inputs, rng.randint(1, len(outputs) + len(inputs)))
        seen.add(tuple(picks))
        for _ in range(2):
            assert slave.get_real(picks) == Fmi2Slave.get_real(slave, picks)
        ins = rng.sample(inputs, rng.randint(1, 3))
        values = [rng.uniform(-5, 5) for _ in ins]
        slave.set_real(ins, values)
        assert Fmi2Slave.get_real(slave, ins) == values
    assert len(seen) > slave._MAX_COMPILED and len(slave._getters) == slave._MAX_COMPILED
    mass = vrs["mass"]
    slave.set_real([inputs[0], mass], [1.5, 3.0])       # a parameter: the checked setter
    assert Fmi2Slave.get_real(slave, [inputs[0], mass]) == [1.5, 3.0]


def test_whole_vectors_in_component_order_move_as_one(tmp_path):
    """A whole vector listed in the order of its components (what hosts connect) is compiled
    as one ``*d[name]`` / ``d[name] = v[k:k + 3]``; partial, reversed and interleaved vectors
    value by value.  Truth: pythonfmu's generic per-variable access, for the getter, the
    checked setter (``set_real``) and the shim's fast setter (``_fast_setter``, values not
    cast), with the values landing as floats in lists of the vector's length."""
    from pythonfmu import Fmi2Slave
    slave = _initialised_python_oscillator(tmp_path)
    slave.do_step(0.0, H)
    vrs = {v.name: v.value_reference for v in slave.vars.values()}
    r, v, F = ([vrs[f"{n}.{c}"] for c in "xyz"] for n in ("r", "v", "F"))
    e = vrs["energy"]
    for picks in (r + v, [e] + v + r, r[:2] + v, r[::-1], [r[0], v[0], r[1], v[1], r[2], v[2]],
                  r + r, F + [e] + r, [e]):
        got = slave.get_real(picks)
        assert got == Fmi2Slave.get_real(slave, picks) and all(type(x) is float for x in got)
    for k, picks in enumerate((F, F[::-1], F[:2], [F[2]] + F[:2])):
        values = [0.25 * k + j for j in range(len(picks))]
        slave.set_real(picks, [int(x) if x == int(x) else x for x in values])    # cast to float
        assert Fmi2Slave.get_real(slave, picks) == values
        assert type(slave.F) is list and len(slave.F) == 3 and all(type(x) is float for x in slave.F)
        fast = slave._fast_setter(picks)
        fast([x + 1.0 for x in values])
        assert Fmi2Slave.get_real(slave, picks) == [x + 1.0 for x in values]
        assert type(slave.F) is list and len(slave.F) == 3
    getter = slave._compile_transfer(tuple(r + v), slave._vr_get, setter=False)
    assert "*d['r'], *d['v']" in getter.source
    assert "d['F'] = v[0:3]" in slave._compile_transfer(tuple(F), slave._vr_set_input, True, False).source


# ------------------------------------------------------------------------------- state
def _drive(s, t0, n, log):
    """n steps from t0 with time-varying inputs; append (r, v) after each step to log."""
    for i in range(n):
        t = t0 + i * H
        s.set(F__x=math.sin(3 * t), F__y=math.cos(2 * t), F__z=0.1 * t)
        s.fmu.doStep(t, H)
        log.append(tuple(s.get("r.x", "r.y", "r.z", "v.x", "v.y", "v.z")))


def _noisy(s):
    s.set(noise_std=0.3)
    s.set_int(delay_steps=3, substeps=2, seed=4242)


def test_fmu_state_get_set_is_exact_with_rng_and_delay_line(built):
    s = Slave(built["osc"], built["osc_dir"])
    _noisy(s)
    s.init()
    _drive(s, 0.0, 50, [])
    state = s.fmu.getFMUstate()
    first, second = [], []
    _drive(s, 0.5, 50, first)
    s.fmu.setFMUstate(state)
    _drive(s, 0.5, 50, second)
    assert first == second
    s.fmu.freeFMUstate(state)
    s.close()

    other = Slave(built["osc"], built["osc_dir"], "other_seed")
    _noisy(other)
    other.set_int(seed=1)
    other.init()
    _drive(other, 0.0, 50, [])
    diverged = []
    _drive(other, 0.5, 50, diverged)
    assert diverged != first        # the random force really acts
    other.close()


def test_fmu_state_serialization_continues_identically_in_fresh_instance(built):
    a = Slave(built["osc"], built["osc_dir"], "a")
    _noisy(a)
    a.init()
    _drive(a, 0.0, 40, [])
    state = a.fmu.getFMUstate()
    blob = a.fmu.serializeFMUstate(state)
    continuation = []
    _drive(a, 0.4, 60, continuation)
    a.fmu.freeFMUstate(state)
    a.close()

    header, _, body = blob.partition(b"\n")     # the shim's header line "EBS1 ...", then
    assert header.startswith(b"EBS1 ")
    payload = json.loads(body.decode())         # pythonfmu's state as JSON
    assert len(payload["__fmu_common__"]["model"]["delay_line"]) == 3
    b = Slave(built["osc"], built["osc_dir"], "b")   # default parameters: the state sets them
    b.init()
    restored = b.fmu.deSerializeFMUstate(blob)
    b.fmu.setFMUstate(restored)
    replay = []
    _drive(b, 0.4, 60, replay)
    assert replay == continuation
    b.fmu.freeFMUstate(restored)
    b.close()


# ------------------------------------------------------------------------------- processes
def test_two_instances_of_one_fmu_in_one_process(built):
    reference = {}
    for mass in (2.0, 3.5):
        single = Slave(built["osc"], built["osc_dir"], f"single_{mass}")
        single.set(mass=mass)
        single.init()
        log = []
        _drive(single, 0.0, 30, log)
        reference[mass] = log
        single.close()
    one = Slave(built["osc"], built["osc_dir"], "one")
    two = Slave(built["osc"], built["osc_dir"], "two")
    one.set(mass=2.0)
    two.set(mass=3.5)
    one.init()
    two.init()
    log_one, log_two = [], []
    for i in range(30):            # interleaved
        _drive(one, i * H, 1, log_one)
        _drive(two, i * H, 1, log_two)
    assert log_one == reference[2.0] and log_two == reference[3.5]
    one.close()
    two.close()


def test_two_different_fmus_in_one_process(built):
    osc = Slave(built["osc"], built["osc_dir"], "osc")
    gain = Slave(built["gain"], built["gain_dir"], "gain")
    osc.init()
    gain.set(gain=-1.5)
    gain.init()
    for i in range(20):
        r = osc.get("r.x", "r.y", "r.z")
        gain.set(u__x=r[0], u__y=r[1], u__z=r[2])
        gain.fmu.doStep(i * H, H)
        y = gain.get("y.x", "y.y", "y.z")
        assert y == [-1.5 * x for x in r]
        osc.set(F__x=y[0], F__y=y[1], F__z=y[2])
        osc.fmu.doStep(i * H, H)
    osc.close()
    gain.close()


SELF_CONTAINED_PROBE = r"""
import json, sys
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
fmu = sys.argv[1]
md = read_model_description(fmu)
d = extract(fmu)
s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
              instanceName="probe")
s.instantiate()
s.setupExperiment(startTime=0.0)
s.enterInitializationMode()
s.exitInitializationMode()
s.doStep(0.0, 0.01)
files = {m: sys.modules[m].__file__ for m in ("eddybrake", "eddybrake.vec", "fmu_common",
                                               "example_oscillator", "pythonfmu")}
print(json.dumps({"dir": str(d), "files": files}))
s.terminate()
s.freeInstance()
"""


def test_fmu_imports_eddybrake_from_its_own_resources(built, tmp_path):
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTHON")}
    result = subprocess.run([sys.executable, "-I", "-c", SELF_CONTAINED_PROBE, str(built["osc"])],
                            cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    info = json.loads(result.stdout.strip().splitlines()[-1])
    resources = str(Path(info["dir"]).resolve() / "resources")
    for module, path in info["files"].items():
        assert str(Path(path).resolve()).startswith(resources), (module, path)


def test_c_host_without_ld_preload(built, tmp_path):
    cc = shutil.which(os.environ.get("CC", "cc"))
    if cc is None:
        pytest.skip("no C compiler")
    import fmpy
    host = tmp_path / "c_host"
    subprocess.run([cc, "-O1", f"-I{Path(fmpy.__file__).parent / 'c-code'}",
                    str(FIXTURES / "c_host.c"), "-o", str(host), "-ldl"], check=True)
    md = read_model_description(str(built["osc"]))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipdir = Path(extract(str(built["osc"])))
    binary = unzipdir / "binaries" / "linux64" / "ExampleOscillator.so"
    env = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "PYTHONPATH")}

    def run(mass):
        out = subprocess.run([str(host), str(binary), (unzipdir / "resources").as_uri(), md.guid,
                              repr(mass), str(vr["r.x"]), str(vr["mass"])],
                             cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
        assert out.returncode == 0, out.stdout + out.stderr
        return out.stdout

    good = run(2.0)
    assert "exit_init_status 0" in good
    rx = float(good.split("r.x ")[1].split()[0])
    reference = simulate_fmu(str(built["osc"]), stop_time=1.0, output=["r.x"])
    # same FMU, same interpreter code: equal up to fmpy's rounding of the communication times
    assert rx == pytest.approx(reference["r.x"][-1], rel=1e-12, abs=1e-15)
    bad = run(-1.0)
    assert "LOG 3 c_host: parameter mass must be > 0 kg, got -1.0" in bad
    assert "exit_init_status 3" in bad


def test_fmi_overhead_per_step(built):
    """Measured cost of setReal(3) + doStep + getReal(3) per step through fmpy (printed)."""
    gain = Slave(built["gain"], built["gain_dir"], "bench")
    gain.init()
    vr_in = [gain.vr[f"u.{c}"] for c in "xyz"]
    vr_out = [gain.vr[f"y.{c}"] for c in "xyz"]
    n = 2000
    t0 = time.perf_counter()
    for i in range(n):
        gain.fmu.setReal(vr_in, [1.0, 2.0, float(i)])
        gain.fmu.doStep(i * 0.1, 0.1)
        y = gain.fmu.getReal(vr_out)
    per_step_us = (time.perf_counter() - t0) / n * 1e6
    assert y == [2.0, 4.0, 2.0 * (n - 1)]
    t0 = time.perf_counter()
    for i in range(n):
        gain.fmu.doStep(i * 0.1, 0.1)
    do_step_us = (time.perf_counter() - t0) / n * 1e6
    gain.close()
    print(f"\nFMI overhead (gain FMU): doStep {do_step_us:.1f} us, "
          f"setReal(3)+doStep+getReal(3) {per_step_us:.1f} us per step")
    assert per_step_us < 2000.0   # a loose guard against pathological regressions only


# ------------------------------------------------------------------------------- tools
@pytest.mark.filterwarnings("ignore::DeprecationWarning")   # fmpy.cross_check imports scipy.ndimage.filters
def test_cross_check_folder_validates_and_reproduces(built, tmp_path):
    from fmpy.cross_check import validate_result
    from fmpy.cross_check.validate_vendor_repo import read_csv, validate_test_fmu
    from fmpy.util import read_ref_opt_file

    csv = step_input_csv(tmp_path / "in.csv")
    folder = make_cross_check(built["osc"], tmp_path / "xc", input_csv=csv)
    name = "ExampleOscillator"
    assert folder == tmp_path / "xc/fmus/2.0/cs/linux64/PythonFMU/0.7.0" / name
    for suffix in (".fmu", "_ref.csv", "_ref.opt", "_in.csv", "_cc.sh"):
        assert (folder / f"{name}{suffix}").is_file()
    assert (folder / "ReadMe.md").is_file()
    assert validate_test_fmu(str(folder)) == []
    opts = read_ref_opt_file(str(folder / f"{name}_ref.opt"))
    assert opts == {"StepSize": 0.01, "StartTime": 0.0, "StopTime": 10.0, "RelTol": 1e-4}
    # an importer re-simulating from the folder's files passes fmpy's result check
    signals = read_csv(str(folder / f"{name}_in.csv"))
    result = simulate_fmu(str(folder / f"{name}.fmu"), input=signals, step_size=opts["StepSize"],
                          stop_time=opts["StopTime"])
    reference = read_csv(str(folder / f"{name}_ref.csv"))
    assert validate_result(result, reference, opts["StartTime"], opts["StopTime"]) is None


def test_build_cli_builds_scripts_and_rejects_unknown_names(tmp_path):
    cli = [sys.executable, str(REPO / "tools" / "build_fmus.py"), "--out", str(tmp_path)]
    ok = subprocess.run(cli + ["--script", str(FIXTURES / "example_gain.py")],
                        capture_output=True, text=True, timeout=120)
    assert ok.returncode == 0, ok.stderr
    assert "0 problems" in ok.stdout and (tmp_path / "ExampleGain.fmu").is_file()
    bad = subprocess.run(cli + ["nonsense"], capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "unknown FMU name" in bad.stderr


def test_build_after_an_fmu_was_loaded_in_this_process(project_fmus, tmp_path):
    """A process that ran one of our FMUs before importing pythonfmu holds the FMU's copy of
    pythonfmu (no binaries) in sys.modules; building then happens in a child process and the
    FMU is complete and runs (it used to come out without binaries)."""
    code = f"""
import sys, zipfile
sys.path[:0] = [{str(REPO)!r}, {str(REPO / 'src')!r}]
from fmpy import simulate_fmu
simulate_fmu({str(project_fmus['chaser'])!r}, stop_time=2.0, step_size=1.0)   # loads the FMU's copy
import pythonfmu
assert 'resources' in pythonfmu.__file__, pythonfmu.__file__
from tools.fmu_build import build_fmu
built = build_fmu({str(REPO / 'src' / 'target_fmu' / 'target_body.py')!r}, {str(tmp_path)!r})
names = zipfile.ZipFile(built).namelist()
assert 'binaries/linux64/TargetBody.so' in names and 'binaries/linux64/pythonfmu-export.so' in names, names
print(built)
"""
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    built = done.stdout.strip().splitlines()[-1]
    # run it here: the FMUs of one process share the first copy of eddybrake imported (here the
    # repository's src/); the child's was the chaser FMU's, deleted by simulate_fmu (docs/fmu_build.md)
    res = simulate_fmu(built, stop_time=2.0, step_size=1.0, output=["omega_norm_deg_s"])
    assert res["omega_norm_deg_s"][-1] > 0.0
