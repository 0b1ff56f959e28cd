"""ssp/ariane4.ssp under co-simulation engines we did not write, compared with our master.

Engines (each in its own Python process, ``tools.engines.run_isolated``): libcosim (Open
Simulation Platform, PyPI ``libcosimpy``), ecos (PyPI ``ecospy``) and its ``ecos`` command line,
``fmpy.ssp.simulate_ssp``, and our ``orchestrator.master.Master`` with the Jacobi and the
Gauss-Seidel scheme.  600 s at the SSD's step h = 1 s (OSP ``FixedStepAlgorithm
baseStepSize``), values compared after every step.

The same archive, unchanged, through each engine's ordinary API (``tools/engines.py``).  Our SSPs
have a shape every engine runs (``ssp/make_cases.py``, checked by
``test_every_case_connects_outputs_to_inputs_and_names_its_sets_after_the_case``): every
connection goes from an output to an input (libcosim and FMU Manipulation Toolbox connect
nothing else), and every parameter set is named after the case, so ecos's
``init(parameter_set="ariane4")`` and ``ecos simulate --parameterSet ariane4`` apply the whole
case.  libcosim and ecos need no adapter; fmpy.ssp ignores parameter bindings (the .ssv values go
in its ``parameter_set``) and starts every connection at 0.0 at its first step (set from the
initial outputs instead: a zero quaternion is refused by our controller, fmi2Error), and labels
each row with the start time of its step (shifted).  Each engine's parameters are read back
after the run (all 75 values of ariane4's .ssv files): equal to the files, or the run fails.
The FMUs' start values are ariane4's (docs/fmu_interface.md), so the same read-back on
ariane4_paper, whose controller.ssv differs from them, shows that each engine applies the sets
(``test_engine_applies_the_parameter_sets_of_a_case_other_than_the_start_values``).

The FMUs take what engines give them at initialisation
(``test_fmus_initialise_with_zero_loop_inputs_and_refuse_them_at_the_first_step``): an input may
be unset or zero at fmi2ExitInitializationMode; it is checked at the fmi2DoStep that uses it.

Tolerances, derived from the coupling schemes:

* **Jacobi engines vs our Jacobi: bitwise equal (tolerance 0).**  libcosim's and ecos's
  fixed-step algorithms and fmpy.ssp are Jacobi schemes, like ``Master(algorithm="jacobi")``:
  every FMU gets the outputs at t of the others, then all step.  The FMUs are deterministic
  (the controller's inaccuracy draws come from its own seeded generator), every engine starts
  the inputs at the initial outputs and passes the same doubles (the .ssv decimal strings parsed
  by correctly rounded conversions, no unit conversion: our SSP needs none, ``read_ssp`` checks
  it).  Same calls with the same arguments give the same results; any difference at all means
  an engine applied a parameter, a connection or the initial values differently.
* **Our Gauss-Seidel vs a Jacobi engine: |y_GS - y_J| <= 2 max_k |y_J(t_k+1) - y_J(t_k)|.**
  Our Gauss-Seidel order is controller, target, chaser (the SSD's order, cycle broken at the
  first component).  Controller and target get the same inputs as in Jacobi (outputs at t); only
  the chaser gets its inputs (F_tc, T_tc, F_man, T_man) at t + h instead of t: its input signal
  is advanced by one step, u_GS(t) = u_J(t + h).  To first order in h the response to an input
  advanced by h is the response advanced by h less the free response to the initial-rate
  mismatch: delta y(t) ~ h (y'(t) - Phi(t) y'(0)), and every quantity downstream of the chaser
  inherits it through the loop.  With a loop that does not amplify free responses
  (|Phi y'(0)| <= max |y'|) this gives |delta y| <= 2 h max |y'|, and h max |y'| is the largest
  one-step change of the Jacobi trajectory.  It applies to what the chaser drives: the relative
  position r_CN_N - r_TN_N, distance_m, eps_r, eps_theta, pointing_angle_deg, F_man_N, T_man_C.
  The target's rate changes through the lag only via the eddy torque: omega_z (symmetry axis,
  I_xx = I_yy, so I_zz omega_z' = T_z exactly), |omega| and K (conserved in torque-free motion of
  an axisymmetric body) follow the same bound; omega_x, omega_y also drift in precession phase
  (proportional to the integral of delta omega_z), so they are compared bitwise only between
  Jacobi engines.  The absolute positions r_TN_N, r_CN_N (orbital rates 7.5 km/s) are compared
  through the relative position.

An FMU error (a negative target mass: fmi2Error from fmi2ExitInitializationMode) is reported
differently by each engine: ours and fmpy.ssp stop with the FMU's status and message, libcosim
aborts the process (it throws from a worker thread), ecos goes on stepping; the adapter then
finds our FMU's ``fmi_status`` = 3 after the run.

ecos's own command line (``ecos simulate``, a C++ host: the FMUs' shim loads libpython) runs the
archive itself with ``--parameterSet ariane4`` and agrees with our Jacobi master to the 6
decimals of its CSV (the CSV's precision; ecospy gives the doubles: bitwise).

ecospy needs Debian's ``libtbb12``: without it ``import ecospy`` raises OSError and the ecos
tests are skipped with that reason, unless the environment variable CI is set (then they fail).
"""
from __future__ import annotations

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from tools.engines import SCHEME, WORKAROUNDS, EngineError, run_isolated  # noqa: E402

ARIANE4 = REPO / "ssp" / "ariane4.ssp"
#: a case whose .ssv values differ from the FMUs' start values (which are ariane4's): shows
#: that an engine applies the parameter sets
ARIANE4_PAPER = REPO / "ssp" / "ariane4_paper.ssp"
STOP_TIME = 600.0
OUTPUTS = [
    "target.omega_TN_T.x", "target.omega_TN_T.y", "target.omega_TN_T.z", "target.omega_norm_deg_s",
    "target.K_J", "target.r_TN_N.x", "target.r_TN_N.y", "target.r_TN_N.z",
    "chaser.r_CN_N.x", "chaser.r_CN_N.y", "chaser.r_CN_N.z",
    "controller.distance_m", "controller.eps_r", "controller.eps_theta", "controller.pointing_angle_deg",
    "controller.F_man_N.x", "controller.F_man_N.y", "controller.F_man_N.z",
    "controller.T_man_C.x", "controller.T_man_C.y", "controller.T_man_C.z",
    "controller.chaser_mass_kg", "target.coil_ampere_turns_A",
]
LAGGED = ["target.omega_TN_T.z", "target.omega_norm_deg_s", "target.K_J",
          "controller.distance_m", "controller.eps_r", "controller.eps_theta", "controller.pointing_angle_deg",
          "controller.F_man_N.x", "controller.F_man_N.y", "controller.F_man_N.z",
          "controller.T_man_C.x", "controller.T_man_C.y", "controller.T_man_C.z"]

pytestmark = pytest.mark.skipif(not ARIANE4.is_file() and not os.environ.get("CI"),
                                reason="ssp/ariane4.ssp not built (make ssp)")


def _ecos_missing() -> str | None:
    """The reason ecospy cannot be imported (libtbb12 missing: OSError), or None."""
    proc = subprocess.run([sys.executable, "-c", "import ecospy"], capture_output=True, text=True)
    if proc.returncode == 0:
        return None
    return proc.stderr.strip().splitlines()[-1] if proc.stderr.strip() else f"status {proc.returncode}"


@pytest.fixture(scope="module")
def runs():
    """Every engine's trajectories (each engine in its own process), or the skip reason."""
    out = {}
    for engine in ("ours-jacobi", "ours-gauss-seidel", "libcosim", "fmpy-ssp"):
        out[engine] = run_isolated(engine, ARIANE4, OUTPUTS, STOP_TIME)
    missing = _ecos_missing()
    if missing is None:
        out["ecos"] = run_isolated("ecos", ARIANE4, OUTPUTS, STOP_TIME)
    elif os.environ.get("CI"):
        pytest.fail(f"ecospy cannot be imported in CI (.ci/run installs libtbb12): {missing}")
    else:
        out["ecos"] = missing
    return out


def _get(runs, engine):
    res = runs[engine]
    if isinstance(res, str):
        pytest.skip(f"ecospy cannot be imported (Debian libtbb12 missing?): {res}")
    return res


@pytest.mark.parametrize("engine", ["libcosim", "ecos", "fmpy-ssp"])
def test_jacobi_engine_equals_our_jacobi_bitwise(runs, engine):
    res, ours = _get(runs, engine), runs["ours-jacobi"]
    assert SCHEME[engine] == "Jacobi"
    assert len(res.time) == STOP_TIME
    np.testing.assert_array_equal(res.time, ours.time)
    # every .ssv parameter was read back from the engine and equals the file
    ssv_files = (REPO / "ssp" / "ariane4" / "resources").glob("*.ssv")
    in_files = sum(f.read_text().count("<ssv:Parameter ") for f in ssv_files)
    assert res.parameters_checked == ours.parameters_checked == in_files > 0
    for name in OUTPUTS:
        np.testing.assert_array_equal(res.values[name], ours.values[name], err_msg=f"{engine}: {name}")


def _differing_from_the_start_values(archive: Path) -> list[str]:
    import tempfile

    from fmpy import read_model_description

    from tools.engines import read_ssp
    differ = []
    with tempfile.TemporaryDirectory() as tmp:
        for comp in read_ssp(archive, tmp).components.values():
            start = {v.name: v.start for v in read_model_description(str(comp.fmu)).modelVariables}
            differ += [f"{comp.name}.{k}" for k, v in comp.parameters.items() if float(start[k]) != float(v)]
    return differ


@pytest.mark.parametrize("engine", ["ours-jacobi", "libcosim", "ecos", "fmpy-ssp"])
def test_engine_applies_the_parameter_sets_of_a_case_other_than_the_start_values(engine):
    """The FMUs' start values are ariane4's (docs/fmu_interface.md), so reading ariane4's
    parameters back cannot tell an applied .ssv from a default: on ariane4_paper, whose
    controller.ssv differs from them, every .ssv value read back from the engine after 5 s equals
    the file (tools/engines.py raises otherwise)."""
    missing = _ecos_missing() if engine == "ecos" else None
    if missing and os.environ.get("CI"):
        pytest.fail(f"ecospy cannot be imported in CI (.ci/run installs libtbb12): {missing}")
    if missing:
        pytest.skip(f"ecospy cannot be imported (Debian libtbb12 missing?): {missing}")
    differ = _differing_from_the_start_values(ARIANE4_PAPER)
    assert {"controller.pointing_law", "controller.tau_m2", "controller.tau_m4", "controller.tau_m5"} <= set(differ)
    res = run_isolated(engine, ARIANE4_PAPER, ["controller.distance_m"], 5.0)
    in_files = sum(f.read_text().count("<ssv:Parameter ")
                   for f in (REPO / "ssp" / "ariane4_paper" / "resources").glob("*.ssv"))
    assert res.parameters_checked == in_files == 75


@pytest.mark.parametrize("engine", ["libcosim", "ecos"])
def test_libcosim_and_ecos_run_the_archive_unchanged_without_adapter(runs, engine):
    """No workaround left in tools/engines.py for them: the archive as it is, the ordinary API."""
    _get(runs, engine)
    assert WORKAROUNDS[engine].startswith("none")


@pytest.mark.parametrize("engine", ["libcosim", "ecos", "fmpy-ssp"])
def test_chaser_outputs_reach_their_inputs(runs, engine):
    """The connections from the chaser's outputs coil_ampere_turns_A and mass_out_kg (once
    calculated parameters, which libcosim refused) deliver the chaser's values: 1402 kg, and
    N I = 500 turns x 115 A (chaser.ssv)."""
    res = _get(runs, engine)
    assert np.all(res.values["controller.chaser_mass_kg"] == 1402.0)
    assert np.all(res.values["target.coil_ampere_turns_A"] == 500.0 * 115.0)


def _ssd(folder: Path):
    from xml.etree import ElementTree as ET
    return ET.parse(folder / "SystemStructure.ssd").getroot()


sys.path.insert(0, str(REPO / "ssp"))
from make_cases import CASES  # noqa: E402  (the cases ssp/make_cases.py writes)

CASE_FOLDERS = sorted(CASES)


@pytest.mark.parametrize("case", CASE_FOLDERS)
def test_every_case_connects_outputs_to_inputs_and_names_its_sets_after_the_case(case):
    """The shape every engine runs: each connection starts at an ``output`` connector and ends
    at an ``input`` one; every parameter set bound by the case is named after the case."""
    from xml.etree import ElementTree as ET
    ns = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
          "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}
    folder = REPO / "ssp" / case
    root = _ssd(folder)
    assert root.get("name") == case
    kinds = {(el.get("name"), c.get("name")): c.get("kind")
             for el in root.iterfind("ssd:System/ssd:Elements/ssd:Component", ns)
             for c in el.iterfind("ssd:Connectors/ssd:Connector", ns)}
    assert set(kinds.values()) <= {"input", "output"}
    for c in root.iterfind("ssd:System/ssd:Connections/ssd:Connection", ns):
        assert kinds[c.get("startElement"), c.get("startConnector")] == "output", c.attrib
        assert kinds[c.get("endElement"), c.get("endConnector")] == "input", c.attrib
    sources = [b.get("source") for b in root.iter(f"{{{ns['ssd']}}}ParameterBinding")]
    assert sources and all(ET.parse(folder / src).getroot().get("name") == case for src in sources)


def test_connector_kinds_are_the_fmus_causalities():
    """In the archive, each connector's kind is the causality of the FMU variable it names."""
    from fmpy import read_model_description
    from tools.engines import read_ssp
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        ssp = read_ssp(ARIANE4, tmp)
        for comp in ssp.components.values():
            causality = {v.name: v.causality for v in read_model_description(str(comp.fmu)).modelVariables}
            for name, kind in comp.kinds.items():
                assert causality[name] == kind, f"{comp.name}.{name}: connector {kind}, FMU {causality[name]}"


def _instance(fmu_path: Path, name: str, messages: list):
    from fmpy import calloc, extract, free, read_model_description
    from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                           fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2StepFinishedTYPE)
    md = read_model_description(str(fmu_path))
    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(lambda env, inst, status, cat, msg: messages.append((status, msg.decode())))
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    cb.stepFinished = fmi2StepFinishedTYPE()
    f = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu_path)),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    f.instantiate(callbacks=cb, loggingOn=True)
    f._callbacks_kept = cb
    return f, md


FMUS = {"controller": "PdController.fmu", "target": "TargetBody.fmu", "chaser": "ChaserBody.fmu"}
ZERO_REFUSED = {   # the first check each FMU makes of all-zero inputs at its first doStep
    "controller": "input chaser_mass_kg must be > 0 kg, got 0.0",
    "target": "input coil_loop_radius_m must be > 0 m, got 0.0",
    "chaser": None,                      # zero forces and torques are valid inputs
}


@pytest.mark.parametrize("component", list(FMUS))
def test_fmus_initialise_with_zero_loop_inputs_and_refuse_them_at_the_first_step(component, tmp_path):
    """What engines give the FMUs: every input at 0.0 through initialisation (a container FMU
    does that for a loop): fmi2ExitInitializationMode is fine; the first fmi2DoStep uses the
    inputs and refuses a bad one with fmi2Error and a message naming the variable, its value and
    unit.  A fresh instance whose inputs keep their start values steps fine (each start value is
    valid on its own)."""
    from fmpy.fmi1 import FMICallException
    with zipfile.ZipFile(ARIANE4) as z:
        fmu = Path(z.extract(f"resources/{FMUS[component]}", tmp_path))
    messages = []
    f, md = _instance(fmu, "zero", messages)
    inputs = [v.valueReference for v in md.modelVariables if v.causality == "input" and v.type == "Real"]
    f.setupExperiment(startTime=0.0)
    f.setReal(inputs, [0.0] * len(inputs))
    f.enterInitializationMode()
    f.setReal(inputs, [0.0] * len(inputs))
    f.exitInitializationMode()                      # no exception: fmi2OK
    assert [m for s, m in messages if s >= 3] == []
    if ZERO_REFUSED[component] is None:
        f.doStep(0.0, 1.0)
    else:
        with pytest.raises(FMICallException) as err:
            f.doStep(0.0, 1.0)
        assert err.value.status == 3
        assert any(s == 3 and m == f"zero: {ZERO_REFUSED[component]}" for s, m in messages), messages
    f.terminate()
    f.freeInstance()
    messages.clear()
    f, md = _instance(fmu, "start", messages)
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.exitInitializationMode()
    for k in range(3):
        f.doStep(float(k), 1.0)
    assert [m for s, m in messages if s >= 2] == []
    f.terminate()
    f.freeInstance()


def test_fmpy_ssp_as_is_initialises_and_refuses_its_zero_inputs_at_the_first_step():
    """fmpy.ssp without the two user steps of tools/engines.py: the FMUs initialise (parameters
    valid, inputs not checked there), then fmpy feeds 0.0 on every connection at its first step
    and the controller refuses it (chaser mass 0 kg) with fmi2Error from fmi2DoStep: why a user
    of fmpy.ssp sets the connections from the initial outputs (docs/interop.md)."""
    code = ("from fmpy.ssp.simulation import simulate_ssp\n"
            f"simulate_ssp({str(ARIANE4)!r}, stop_time=3.0, step_size=1.0)\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode != 0
    assert "fmi2DoStep failed with status 3 (error)" in proc.stderr, proc.stderr[-2000:]
    assert "ExitInitializationMode" not in proc.stderr


def _relative_position(res):
    return np.stack([res.values[f"chaser.r_CN_N.{c}"] - res.values[f"target.r_TN_N.{c}"] for c in "xyz"])


@pytest.mark.parametrize("engine", ["libcosim", "ecos"])
def test_our_gauss_seidel_within_one_step_lag_of_a_jacobi_engine(runs, engine):
    jac, gs = _get(runs, engine), runs["ours-gauss-seidel"]
    np.testing.assert_array_equal(gs.time, jac.time)
    checked = {name: (gs.values[name], jac.values[name]) for name in LAGGED}
    rel_gs, rel_j = _relative_position(gs), _relative_position(jac)
    for i, c in enumerate("xyz"):
        checked[f"r_CN_N.{c} - r_TN_N.{c}"] = (rel_gs[i], rel_j[i])
    for name, (y_gs, y_j) in checked.items():
        lag_bound = 2.0 * np.max(np.abs(np.diff(y_j)))     # 2 h max|y'| (module docstring)
        diff = np.max(np.abs(y_gs - y_j))
        assert diff <= lag_bound, f"{name}: |GS - Jacobi| = {diff:.3g} > 2 h max|y'| = {lag_bound:.3g}"
    # and the schemes do differ (the chaser's inputs are one step ahead in Gauss-Seidel)
    assert np.max(np.abs(rel_gs - rel_j)) > 0.0


@pytest.fixture(scope="module")
def refused_ssp(tmp_path_factory):
    """ariane4.ssp with a target mass of -5 kg: TargetBody returns fmi2Error from
    fmi2ExitInitializationMode with the message ``parameter mass_kg must be > 0 kg``."""
    out = tmp_path_factory.mktemp("refused") / "ariane4_negative_mass.ssp"
    with zipfile.ZipFile(ARIANE4) as src, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "resources/target.ssv":
                text = data.decode()
                assert text.count('name="mass_kg"><ssv:Real value="2154.0"') == 1
                data = text.replace('name="mass_kg"><ssv:Real value="2154.0"',
                                    'name="mass_kg"><ssv:Real value="-5.0"').encode()
            dst.writestr(item, data)
    return out


@pytest.mark.parametrize("engine,expected", [
    # ours and fmpy.ssp stop with the FMU's status and message
    ("ours-jacobi", "fmi2ExitInitializationMode at t = 0 s returned error: target: parameter mass_kg must be > 0 kg"),
    ("fmpy-ssp", "fmi2ExitInitializationMode failed"),
    # libcosim throws from a worker thread: the process aborts (SIGABRT), message on stderr
    ("libcosim", "Model error: target: parameter mass_kg must be > 0 kg, got -5.0"),
    # ecos goes on stepping the failed FMU; the adapter finds fmi_status = 3 after the run
    ("ecos", "an FMU returned fmi2Error and the engine went on: target.fmi_status = 3"),
])
def test_how_each_engine_reports_an_fmu_error(refused_ssp, engine, expected):
    if engine == "ecos" and _ecos_missing() is not None and not os.environ.get("CI"):
        pytest.skip(f"ecospy cannot be imported (Debian libtbb12 missing?): {_ecos_missing()}")
    with pytest.raises(EngineError) as err:
        run_isolated(engine, refused_ssp, ["target.omega_TN_T.x"], 3.0)
    assert expected in str(err.value)
    if engine == "libcosim":
        assert "exited with status -6" in str(err.value)


def test_ecos_command_line_a_cpp_host_runs_the_ssp(tmp_path):
    """ecos's own command line (``ecos simulate``, C++: not a Python host, so our FMUs' shim
    loads libpython; no ``LD_PRELOAD``) runs the archive as it is, ``--parameterSet ariane4``
    applying the case's three parameter sets (all named after the case), over 600 s, and agrees
    with our Jacobi master at the precision of its CSV: every value it prints (``%f``, 6
    decimals) is our double printed the same way."""
    import csv
    import importlib.util
    import shutil as sh
    missing = _ecos_missing()
    if missing is not None:
        if os.environ.get("CI"):
            pytest.fail(f"ecospy cannot be imported in CI: {missing}")
        pytest.skip(f"ecospy cannot be imported (Debian libtbb12 missing?): {missing}")
    spec = importlib.util.find_spec("ecospy")               # (not imported into this process)
    exe = tmp_path / "ecos"
    sh.copy(Path(spec.submodule_search_locations[0]) / "binaries" / "ecos", exe)
    exe.chmod(0o755)                                        # the wheel does not keep the x bit
    env = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "FMU_LIBPYTHON")}
    proc = subprocess.run([str(exe), "simulate", "--path", str(ARIANE4), "--stopTime", repr(STOP_TIME),
                           "--stepSize", "1", "--parameterSet", "ariane4", "-l", "warn"], capture_output=True,
                          text=True, cwd=tmp_path, env=env, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    (result,) = tmp_path.glob("*.csv")
    with open(result) as f:
        rows = [[x.strip() for x in row] for row in csv.reader(f)]
    header = [h.split("[")[0].replace("::", ".") for h in rows[0]]
    table = rows[1:]                                        # strings, as printed ("%f")
    ours = run_isolated("ours-jacobi", ARIANE4, OUTPUTS, STOP_TIME)
    col = header.index
    assert [float(r[col("time")]) for r in table] == list(np.arange(0.0, STOP_TIME + 1.0))
    # every .ssv value is in ecos's record of the parameters, as the file gives it (printed
    # with 6 decimals); the FMUs' start values are this case's (docs/fmu_interface.md), so that
    # the command line applies a parameter set is shown on ariane4_paper below
    from tools.engines import read_ssp
    for comp in read_ssp(ARIANE4, tmp_path / "read").components.values():
        for var, value in comp.parameters.items():
            expected = str(value) if isinstance(value, int) else f"{value:.6f}"     # Integer: as is
            assert table[0][col(f"{comp.name}.{var}")] == expected, f"{comp.name}.{var}"
    assert table[-1][col("controller.pointing_law")] == "2"
    # --parameterSet applies a case whose values are not the FMUs' start values: ariane4_paper
    # (the cosine law, tau_m2 = 2000 s, tau_m4 = 2 s; start values: the vector law, 12 s, 10 s)
    paper = tmp_path / "paper"
    paper.mkdir()
    # (--stopTime 100: ecospy 0.7.2's ecos dies of SIGFPE at --stopTime 5, on ariane4 too; 50 and 100 run)
    proc = subprocess.run([str(exe), "simulate", "--path", str(ARIANE4_PAPER), "--stopTime", "100",
                           "--stepSize", "1", "--parameterSet", "ariane4_paper", "-l", "warn"], capture_output=True,
                          text=True, cwd=paper, env=env, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    (result,) = paper.glob("*.csv")
    with open(result) as f:
        rows = [[x.strip() for x in row] for row in csv.reader(f)]
    header = [h.split("[")[0].replace("::", ".") for h in rows[0]]
    last = dict(zip(header, rows[-1]))
    assert (last["controller.pointing_law"], last["controller.tau_m2"], last["controller.tau_m4"]) == (
        "0", "2000.000000", "2.000000")
    # the outputs after each step: our Jacobi doubles printed as ecos prints them, equal
    # character for character (glibc's and Python's conversions are both correctly rounded)
    for name in OUTPUTS:
        printed = [r[col(name)] for r in table[1:]]
        assert printed == [f"{v:.6f}" for v in ours.values[name]], name
