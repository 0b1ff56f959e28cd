"""FMI 3.0 variants of the three FMUs (pythonfmu3, src/*_fmu/*_fmi3.py, fmu_common/fmi3.py):
built and validated, the same variables as their FMI 2.0 twins (vectors as Float64 arrays), and
bit-identical outputs over 200 steps driven with the same inputs (docs/interop.md "FMI 3.0")."""
from __future__ import annotations

import math
import shutil
import struct
from pathlib import Path

import pytest

from tools.fmu_build import PROJECT_SCRIPTS3 as FMI3_SCRIPTS

REPO = Path(__file__).resolve().parents[1]
N_STEPS = 200
STEP = 1.0
# inputs held at their start values (unit quaternions and axes, masses, inertias, coil data:
# checked or normalised by the FMUs; the controller's validity flag, in [0, 1]); every other input
# is perturbed at every step
_HELD = ("q_", "axis", "mass", "inertia", "radius", "ampere", "measurement_valid")


@pytest.fixture(scope="module")
def fmi3_fmus(tmp_path_factory) -> dict[str, Path]:
    pytest.importorskip("pythonfmu3")
    from tools.fmu_build import build_fmu3
    out = tmp_path_factory.mktemp("fmus3")
    return {name: build_fmu3(script, out) for name, script in FMI3_SCRIPTS.items()}


def _element_names(md) -> list[tuple[str, object]]:
    """``(FMI 2.0 name, variable)`` per scalar value of an FMI 3.0 model description: an array
    ``r_N`` of 3 is ``r_N.x``, ``r_N.y``, ``r_N.z`` in the FMI 2.0 twin."""
    names = []
    for v in md.modelVariables:
        if v.shape:
            assert v.shape == (3,), v.name
            names += [(f"{v.name}.{c}", v) for c in "xyz"]
        else:
            names.append((v.name, v))
    return names


def test_fmi3_fmus_validate_with_zero_problems(fmi3_fmus):
    from fmpy.validation import validate_fmu
    for name, fmu in fmi3_fmus.items():
        assert validate_fmu(str(fmu)) == [], name


@pytest.mark.parametrize("name", list(FMI3_SCRIPTS))
def test_same_variables_units_ranges_as_the_fmi2_twin(fmi3_fmus, project_fmus, name):
    """Every FMI 2.0 variable has its FMI 3.0 twin (Real -> Float64, Integer -> Int32, a vector
    ``v.x/y/z`` -> the array ``v``) with the same causality, variability, unit, min, max and start."""
    from fmpy import read_model_description
    md2 = read_model_description(str(project_fmus[name]))
    md3 = read_model_description(str(fmi3_fmus[name]))
    assert md3.fmiVersion == "3.0"
    assert md3.coSimulation.modelIdentifier == md2.coSimulation.modelIdentifier
    assert md3.coSimulation.canGetAndSetFMUstate and md3.coSimulation.canSerializeFMUstate
    assert md3.coSimulation.canHandleVariableCommunicationStepSize
    v2 = {v.name: v for v in md2.modelVariables}
    seen = set()
    type3 = {"Real": "Float64", "Integer": "Int32", "String": "String"}
    independent = [v.name for v in md3.modelVariables if v.causality == "independent"]
    assert independent == ["time"]          # FMI 3.0 wants one; FMI 2.0 has none
    for i, (n2, v) in enumerate(_element_names(md3)):
        if n2 == "time":
            continue
        assert n2 in v2, f"{name}: FMI 3.0 {v.name} has no FMI 2.0 twin {n2}"
        a = v2[n2]
        seen.add(n2)
        assert (type3[a.type], a.causality, a.variability) == (v.type, v.causality, v.variability), n2
        assert (a.unit, a.min, a.max) == (v.unit, v.min, v.max), n2
        if a.start is not None and v.shape:
            k = "xyz".index(n2[-1])
            assert float(str(v.start).split()[k]) == float(a.start), n2
        elif a.start is not None:
            assert str(v.start) == str(a.start) or float(v.start) == float(a.start), n2
    assert seen == set(v2), f"{name}: FMI 2.0 variables without an FMI 3.0 twin: {sorted(set(v2) - seen)}"
    arrays = [v.name for v in md3.modelVariables if v.shape]
    assert arrays and all(f"{a}.x" in v2 for a in arrays)


class _Twin:
    """One FMI 2.0 or FMI 3.0 instance driven by FMI 2.0 names (``r_N.x``)."""

    def __init__(self, fmu: Path, unzip: Path, instance: str):
        from fmpy import extract, read_model_description
        self.md = md = read_model_description(str(fmu))
        self.v3 = md.fmiVersion.startswith("3")
        d = extract(str(fmu), unzipdir=str(unzip))
        kw = dict(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName=instance)
        if self.v3:
            from fmpy.fmi3 import FMU3Slave
            self.fmu = FMU3Slave(**kw)
            self.fmu.instantiate()
            self.fmu.enterInitializationMode(startTime=0.0)
            names = _element_names(md)
        else:
            from fmpy.fmi2 import FMU2Slave
            self.fmu = FMU2Slave(**kw)
            self.fmu.instantiate()
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.enterInitializationMode()
            names = [(v.name, v) for v in md.modelVariables]
        real = "Float64" if self.v3 else "Real"
        self.outputs = [n for n, v in names if v.causality == "output" and v.type == real]
        self.inputs = [n for n, v in names if v.causality == "input" and v.type == real]
        # one value-reference list, each array once, in the order of the names
        def vrs(selected):
            out = []
            for n, v in names:
                if n in selected and v.valueReference not in out:
                    out.append(v.valueReference)
            return out
        self.out_vr, self.in_vr = vrs(set(self.outputs)), vrs(set(self.inputs))

    def exit_init(self):
        self.fmu.exitInitializationMode()

    def set_inputs(self, values):
        if self.v3:
            self.fmu.setFloat64(self.in_vr, values)
        else:
            self.fmu.setReal(self.in_vr, values)

    def outputs_now(self) -> list[float]:
        if self.v3:
            return self.fmu.getFloat64(self.out_vr, nValues=len(self.outputs))
        return self.fmu.getReal(self.out_vr)

    def step(self, t):
        if self.v3:
            self.fmu.doStep(t, STEP)
        else:
            self.fmu.doStep(t, STEP)

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def _bits(values):
    return [struct.pack("<d", v) for v in values]


@pytest.mark.parametrize("name", list(FMI3_SCRIPTS))
def test_fmi3_outputs_are_bit_identical_to_the_fmi2_twin(fmi3_fmus, project_fmus, name, tmp_path):
    """Both FMUs in one fmpy process, the same inputs set before each of 200 steps of 1 s: every
    output (lazy ones included) has the same 64 bits after initialisation and after each step."""
    two = _Twin(project_fmus[name], tmp_path / "fmi2", f"{name}2")
    three = _Twin(fmi3_fmus[name], tmp_path / "fmi3", f"{name}3")
    try:
        assert two.outputs == three.outputs and two.inputs == three.inputs
        starts = {v.name: float(v.start) for v in two.md.modelVariables if v.name in two.inputs}
        held = [any(h in n for h in _HELD) for n in two.inputs]
        two.exit_init()
        three.exit_init()
        assert _bits(two.outputs_now()) == _bits(three.outputs_now())
        compared = 0
        for k in range(N_STEPS):
            values = [starts[n] if keep else starts[n] + 1e-3 * (abs(starts[n]) + 1.0) * math.sin(0.1 * k + j)
                      for j, (n, keep) in enumerate(zip(two.inputs, held))]
            for twin in (two, three):
                twin.set_inputs(values)
                twin.step(k * STEP)
            a, b = two.outputs_now(), three.outputs_now()
            differ = [n for n, x, y in zip(two.outputs, _bits(a), _bits(b)) if x != y]
            assert not differ, f"{name} step {k}: outputs differ: {differ[:5]}"
            compared += len(a)
        assert compared == N_STEPS * len(two.outputs) > 0
    finally:
        two.close()
        three.close()


def test_bad_input_gives_fmi3_error_with_a_message(fmi3_fmus, tmp_path):
    """A NaN input is refused at the next fmi3DoStep with fmi3Error and a message naming the
    array element (the instance is then in the error state)."""
    from fmpy import extract, read_model_description
    from fmpy.fmi3 import FMU3Slave
    fmu = fmi3_fmus["target"]
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    messages = []

    def log(env, status, category, message):
        messages.append((status, message.decode()))
    slave = FMU3Slave(guid=md.guid, unzipDirectory=extract(str(fmu), unzipdir=str(tmp_path / "u")),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bad")
    slave.instantiate(loggingOn=True, logMessage=log)
    try:
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        slave.doStep(0.0, 1.0)
        slave.setFloat64([vr["coil_centre_N"]], [7078137.0, float("nan"), 0.0])
        with pytest.raises(Exception, match=r"status 3 \(error\)"):
            slave.doStep(1.0, 1.0)
        assert any("input coil_centre_N[2] must be finite" in m for _, m in messages), messages
    finally:
        slave.freeInstance()


def _instance3(fmu, unzip, name, log=None):
    from fmpy import extract, read_model_description
    from fmpy.fmi3 import FMU3Slave
    md = read_model_description(str(fmu))
    slave = FMU3Slave(guid=md.guid, unzipDirectory=extract(str(fmu), unzipdir=str(unzip)),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    slave.instantiate(loggingOn=log is not None, logMessage=log)
    return slave, md, {v.name: v.valueReference for v in md.modelVariables}


def test_bad_parameter_is_fmi3_fatal_with_the_message(fmi3_fmus, tmp_path):
    """mass_kg = -5: the message of the FMI 2.0 FMU, then fmi3Fatal (pythonfmu3, see below)."""
    messages = []
    slave, _, vr = _instance3(fmi3_fmus["target"], tmp_path / "u", "neg",
                              lambda env, status, category, message: messages.append((status, message.decode())))
    slave.setFloat64([vr["mass_kg"]], [-5.0])
    slave.enterInitializationMode()
    with pytest.raises(Exception, match=r"status 4 \(fatal\)"):
        slave.exitInitializationMode()
    assert (3, "neg: parameter mass_kg must be > 0 kg, got -5.0") in messages, messages


def test_fmi3_state_round_trip(fmi3_fmus, tmp_path):
    """fmi3GetFMUState / SerializeFMUState after 5 steps, 5 more steps, restore the deserialised
    state: the 5 steps again give the same bits (arrays and model state restored)."""
    slave, md, vr = _instance3(fmi3_fmus["target"], tmp_path / "u", "state")
    outs = [v for v in md.modelVariables if v.causality == "output" and v.type == "Float64"]
    n = sum(v.shape[0] if v.shape else 1 for v in outs)
    read = lambda: _bits(slave.getFloat64([v.valueReference for v in outs], nValues=n))  # noqa: E731
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    for k in range(5):
        slave.doStep(float(k), 1.0)
    blob = slave.serializeFMUState(slave.getFMUState())
    first = []
    for k in range(5, 10):
        slave.doStep(float(k), 1.0)
        first.append(read())
    slave.setFMUState(slave.deserializeFMUState(blob))
    again = []
    for k in range(5, 10):
        slave.doStep(float(k), 1.0)
        again.append(read())
    assert again == first
    slave.terminate()
    slave.freeInstance()


_ALONE = """
import sys
from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Slave
fmu = sys.argv[1]
md = read_model_description(fmu)
vr = {v.name: v.valueReference for v in md.modelVariables}
s = FMU3Slave(guid=md.guid, unzipDirectory=extract(fmu), modelIdentifier=md.coSimulation.modelIdentifier,
              instanceName="alone")
s.instantiate()
s.enterInitializationMode()
s.exitInitializationMode()
s.doStep(0.0, 1.0)
import eddybrake
print(s.getString([vr["physics_core"]])[0] if "physics_core" in vr else "none", eddybrake.__file__)
"""
#: FMUs without a compiled core (no ``physics_core`` variable): the pose sensor (pure Python)
_NO_CORE = ("sensor",)


@pytest.mark.parametrize("name", list(FMI3_SCRIPTS))
def test_fmi3_fmu_alone_runs_its_shipped_compiled_core(fmi3_fmus, name):
    """In a fresh process without the repository on sys.path, each FMI 3.0 FMU imports the
    packages of its resources/ and runs the compiled core modules shipped there."""
    import subprocess
    import sys
    done = subprocess.run([sys.executable, "-c", _ALONE, str(fmi3_fmus[name])], capture_output=True,
                          text=True, cwd="/", timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    core, package = done.stdout.split()
    assert core == ("none" if name in _NO_CORE else "compiled")
    assert "/resources/eddybrake/" in package and str(REPO) not in package


# --- the SSP 2.0 case ssp/ariane4_fmi3 ------------------------------------------------------
CASE3 = REPO / "ssp" / "ariane4_fmi3"
SSP_STEPS = 200


def test_ssp2_case_is_generated_from_ariane4(tmp_path):
    """ssp/ariane4_fmi3 is what tools/ssp_fmi3.py makes of ssp/ariane4 (one source of the values)."""
    from tools.ssp_fmi3 import convert
    written = convert(REPO / "ssp" / "ariane4", tmp_path / "ariane4_fmi3")
    for path in written:
        committed = CASE3 / path.relative_to(tmp_path / "ariane4_fmi3")
        assert committed.read_bytes() == path.read_bytes(), f"{committed} is stale: run tools/ssp_fmi3.py"


def _fmi3_name(name: str) -> str:
    """FMI 2.0 'target.r_TN_N.x' -> FMI 3.0 'target.r_TN_N[1]'."""
    comp, _, var = name.partition(".")
    base, dot, c = var.rpartition(".")
    return f"{comp}.{base}[{'xyz'.index(c) + 1}]" if dot and c in "xyz" else name


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
def test_ssp2_case_runs_in_our_master_bit_identical_to_the_fmi2_case(fmi3_fmus, project_fmus, tmp_path,
                                                                     algorithm):
    """Our master runs the SSP 2.0 archive of the FMI 3.0 FMUs (array connections, array
    parameters) and gives, over 200 steps, the same bits as the FMI 2.0 case ssp/ariane4 with the
    FMI 2.0 FMUs, for every recorded output."""
    from orchestrator import ssp
    from orchestrator.fmi3 import load_ssp2
    from orchestrator.master import Master
    from tools.pack_ssp import pack
    fmus2, fmus3 = tmp_path / "fmus2", Path(next(iter(fmi3_fmus.values()))).parent
    fmus2.mkdir()
    for f in project_fmus.values():
        shutil.copy(f, fmus2)
    archive2 = pack(REPO / "ssp" / "ariane4", fmus2, tmp_path / "ariane4.ssp")
    archive3 = pack(CASE3, fmus3, tmp_path / "ariane4_fmi3.ssp")
    s2 = ssp.load(archive2, extract_dir=tmp_path / "x2")
    s3 = load_ssp2(archive3, extract_dir=tmp_path / "x3")
    assert s3.step_size == s2.step_size and len(s3.connections) == len(s2.connections)
    m2 = Master(s2, s2.step_size or 1.0, algorithm=algorithm)
    m2.initialize()
    names3 = [_fmi3_name(n) for n in m2.record]
    m3 = Master(s3, s3.step_size or 1.0, algorithm=algorithm, record=names3)
    m3.initialize()
    try:
        assert _bits(m2.values()) == _bits(m3.values())
        for k in range(SSP_STEPS):
            m2.do_step()
            m3.do_step()
            a, b = m2.values(), m3.values()
            differ = [n for n, x, y in zip(names3, _bits(a), _bits(b)) if x != y]
            assert not differ, f"step {k}: {differ[:5]}"
        assert m3.time == SSP_STEPS * m3.step_size and len(names3) > 50
    finally:
        m2.terminate()
        m3.terminate()


# --- what pythonfmu3 0.3.4 cannot do (minimal example: tests/fixtures/pythonfmu3_limits.py) ---
@pytest.fixture(scope="module")
def limits_fmu(tmp_path_factory):
    pytest.importorskip("pythonfmu3")
    from pythonfmu3 import FmuBuilder
    return FmuBuilder.build_FMU(REPO / "tests" / "fixtures" / "pythonfmu3_limits.py",
                                dest=tmp_path_factory.mktemp("limits"))


def _limits_instance(fmu, tmp_path, gain):
    from fmpy import extract, read_model_description
    from fmpy.fmi3 import FMU3Slave
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave = FMU3Slave(guid=md.guid, unzipDirectory=extract(str(fmu), unzipdir=str(tmp_path / f"l{gain}")),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="limits")
    slave.instantiate()
    slave.setFloat64([vr["gain"]], [gain])
    slave.enterInitializationMode(startTime=5.0)
    return slave, vr


def test_pythonfmu3_limit_an_error_at_exit_initialization_is_fatal(limits_fmu, tmp_path):
    """pythonfmu3's ExitInitializationMode has no status to return: an error is an exception, and
    every exception is fmi3Fatal (so the FMI 3.0 FMUs report a bad parameter as fmi3Fatal)."""
    slave, _ = _limits_instance(limits_fmu, tmp_path, -1.0)
    with pytest.raises(Exception, match="fatal"):
        slave.exitInitializationMode()


def test_pythonfmu3_limit_the_start_time_does_not_reach_the_slave(limits_fmu, tmp_path):
    """fmi3EnterInitializationMode's startTime is dropped: setup_experiment is never called."""
    slave, vr = _limits_instance(limits_fmu, tmp_path, 1.0)
    slave.exitInitializationMode()
    assert slave.getFloat64([vr["seen_start_time"]]) == [-1.0]
    slave.terminate()
    slave.freeInstance()


def test_ssp2_loader_errors_name_the_document_and_the_problem(tmp_path):
    """An SSD of version 1.0, and a connection between arrays of different sizes, are refused
    with an SSPError naming the file and the connection."""
    from orchestrator.fmi3 import load_ssp2
    from orchestrator.ssp import SSPError
    text = (CASE3 / "SystemStructure.ssd").read_text()
    for name, edit, message in (
            ("v1", lambda t: t.replace('version="2.0"', 'version="1.0"', 1), "version must be 2.0"),
            ("idx", lambda t: t.replace('startConnector="coil_centre_N" endElement="target" endConnector="coil_centre_N"',
                                        'startConnector="coil_centre_N" endElement="target" endConnector="coil_centre_N" '
                                        'endIndices="1 2"', 1), "different sizes")):
        folder = tmp_path / name
        shutil.copytree(CASE3, folder)
        for fmu in ("TargetBody", "ChaserBody", "PdController"):
            (folder / "resources" / f"{fmu}.fmu").write_bytes(b"")   # found; not read by the loader
        (folder / "SystemStructure.ssd").write_text(edit(text))
        with pytest.raises(SSPError, match=message) as info:
            load_ssp2(folder)
        assert "SystemStructure.ssd" in str(info.value)
