"""System FMUs (tools/system_fmus.py) and FMU Manipulation Toolbox's ``fmucontainer`` on our SSP.

1. ``tools/system_fmus.py`` builds the Ariane-4 system FMU from ``ssp/ariane4.ssp``: every .ssv
   value as a start value of its embedded FMU, the outputs of ``EXPOSED``; ``fmpy validate``
   reports no problem; fmpy simulates it 600 s; every exposed output equals our Jacobi master's
   after every step.
2. ``fmucontainer -container ariane4.ssp:1`` (the toolbox's command line, as a user types it)
   builds a container from a byte copy of the archive; fmpy simulates it, recording the
   container's link variables (the toolbox exposes every internal link as a local variable).

Tolerance: 0 (bitwise).  The container's default schedule is Jacobi (``container.txt`` flags
``0 0 0``: neither multi-thread nor sequential; ``container_do_step_parallel`` sets every FMU's
inputs from the link values, steps every FMU from t to t + h, then reads every output), at the
step we give it (1 s, the SSD's), with t = start + n h as ours.  Links pass the doubles
unchanged (the builder refuses a case that needs a unit conversion) and the start values are
the shortest decimal strings of the doubles our loader resolved, read back by strtod (correctly
rounded, as Python's float).  At ``fmi2ExitInitializationMode`` the container leaves the FMUs'
initialization modes in a topological order of the links with the loop cut before its first
FMU (the controller starts from its inputs' start values, where ours propagated the
connections in Initialization Mode); our FMUs' outputs read after initialisation do not depend
on their inputs (the target's forces and the controller's maneuvers are zero until the first
step), so the first step gets the same inputs as ours.  The FMUs are deterministic: same calls,
same arguments, same results; any difference means a parameter, a connection or an initial
value taken differently.

FMU Manipulation Toolbox 2.0's SSP reader ignores parameter bindings (its ``SSDParser`` reads
``System``, ``Component`` and ``Connection`` elements only): the container of the unchanged
archive runs the FMUs on their own start values.  While those differ from ariane4's .ssv
values, the reference for 2 is our master on the same SSD without its ``ParameterBindings``
(what the toolbox reads): bitwise equal up to the step where both fail, with the same FMU
message.  Once the FMUs' start values are the Ariane-4 case, 2 compares 600 s with ariane4.ssp.
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from tools.system_fmus import build, exposed_names, simulate_isolated  # noqa: E402

ARIANE4 = REPO / "ssp" / "ariane4.ssp"
STOP_TIME = 600.0

pytestmark = pytest.mark.skipif(not ARIANE4.is_file() and not os.environ.get("CI"),
                                reason="ssp/ariane4.ssp not built (make ssp)")


@pytest.fixture(scope="module")
def ours():
    """Our Jacobi master on ssp/ariane4.ssp, every exposed output, in its own process."""
    from tools.engines import run_isolated
    return run_isolated("ours-jacobi", ARIANE4, exposed_names(), STOP_TIME)


@pytest.fixture(scope="module")
def system_fmu(tmp_path_factory):
    return build(ARIANE4, tmp_path_factory.mktemp("systems") / "ariane4.fmu")


def _ssv_parameters():
    from orchestrator.ssp import load
    return {(c.name, p.name): p.value for c in load(ARIANE4).components.values() for p in c.parameters.values()}


def test_system_fmu_validates_and_exposes_the_outputs(system_fmu):
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu
    assert validate_fmu(str(system_fmu)) == []
    md = read_model_description(str(system_fmu))
    assert md.coSimulation.modelIdentifier == "ariane4"
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    assert outputs == exposed_names()
    unit = {v.name: v.unit for v in md.modelVariables}
    assert (unit["target.omega_norm_deg_s"], unit["target.omega_TN_T.x"], unit["controller.distance_m"],
            unit["controller.F_man_N.x"], unit["controller.T_man_C.x"]) == ("deg/s", "rad/s", "m", "N", "N.m")
    assert float(md.defaultExperiment.stepSize) == 1.0
    assert float(md.defaultExperiment.stopTime) == 3000000.0          # the SSD's
    # every .ssv value is a start value of its embedded FMU in container.txt
    with zipfile.ZipFile(system_fmu) as z:
        lines = z.read("resources/container.txt").decode().splitlines()
    n_start = sum(int(line.split()[0]) for prev, line in zip(lines, lines[1:])
                  if prev.startswith("# Start values of"))
    assert n_start == len(_ssv_parameters()) > 0


def _compare(times, values, ours, names):
    np.testing.assert_array_equal(times, ours.time)
    assert len(times) == STOP_TIME
    for name in names:
        np.testing.assert_array_equal(values[name], ours.values[name], err_msg=name)


def test_system_fmu_in_fmpy_equals_our_jacobi_master(system_fmu, ours):
    names = exposed_names()
    times, values, failure = simulate_isolated(system_fmu, names, STOP_TIME)
    assert failure is None
    _compare(times, values, ours, names)
    # and it is the real run: the target slows down, maneuvers act
    w = values["target.omega_norm_deg_s"]
    assert w[-1] < w[0]
    assert np.max(np.abs(values["controller.F_man_N.x"])) > 0.0


def test_sequential_system_fmu_equals_our_gauss_seidel_master(tmp_path):
    """The toolbox's sequential mode steps the FMUs one after the other in the SSD's order
    (controller, target, chaser), each with the outputs just computed: our Gauss-Seidel order."""
    from tools.engines import run_isolated
    fmu = build(ARIANE4, tmp_path / "ariane4.fmu", sequential=True)
    with zipfile.ZipFile(fmu) as z:
        assert z.read("resources/container.txt").decode().splitlines()[2] == "0 0 1"   # MT, profiling, sequential
    names = exposed_names()
    times, values, failure = simulate_isolated(fmu, names, STOP_TIME)
    assert failure is None
    _compare(times, values, run_isolated("ours-gauss-seidel", ARIANE4, names, STOP_TIME), names)


def _start_values_differing_from_the_ssv() -> list[str]:
    from fmpy import read_model_description
    from orchestrator.ssp import load
    differ = []
    for comp in load(ARIANE4).components.values():
        start = {v.name: v.start for v in read_model_description(str(comp.fmu_path)).modelVariables}
        for p in comp.parameters.values():
            if start[p.name] is None or float(start[p.name]) != float(p.value):
                differ.append(f"{comp.name}.{p.name}: .ssv {p.value!r}, FMU start {start[p.name]}")
    return differ


def _without_bindings(archive: Path, out: Path) -> Path:
    """A copy of ``archive`` whose SSD has no ParameterBindings: what the toolbox reads."""
    with zipfile.ZipFile(archive) as src, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "SystemStructure.ssd":
                text = data.decode()
                text, n = re.subn(r"\s*<ssd:ParameterBindings>.*?</ssd:ParameterBindings>", "", text, flags=re.S)
                assert n == 3
                data = text.encode()
            dst.writestr(item, data)
    return out


def _fmucontainer() -> str:
    exe = Path(sys.executable).with_name("fmucontainer")
    return str(exe) if exe.is_file() else shutil.which("fmucontainer")


def test_fmucontainer_cli_on_the_unchanged_archive(tmp_path, ours):
    shutil.copyfile(ARIANE4, tmp_path / "ariane4.ssp")
    proc = subprocess.run([_fmucontainer(), "-container", "ariane4.ssp:1"],
                          capture_output=True, text=True, cwd=tmp_path, timeout=300)
    container = tmp_path / "ariane4.fmu"
    assert proc.returncode == 0 and container.is_file(), proc.stdout + proc.stderr
    assert "is not OUTPUT" not in proc.stdout + proc.stderr
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu
    assert validate_fmu(str(container)) == []
    # the link variables, "<fmu file stem, lower case>.<output>", as component.output for ours
    component = {"pdcontroller": "controller", "targetbody": "target", "chaserbody": "chaser"}
    links = [v.name for v in read_model_description(str(container)).modelVariables if v.causality == "local"]
    ours_name = {n: f"{component[n.partition('.')[0]]}.{n.partition('.')[2]}" for n in links}
    assert len(links) == 62                  # every connection of the SSD (one per output)
    times, values, failure = simulate_isolated(container, links, STOP_TIME)
    from tools.engines import EngineError, run_isolated
    differ = _start_values_differing_from_the_ssv()
    if not differ:                           # the FMUs' start values are the Ariane-4 case
        assert failure is None
        reference = run_isolated("ours-jacobi", ARIANE4, list(ours_name.values()), STOP_TIME)
    else:
        # the container runs the FMUs' own start values (the toolbox ignores the .ssv): compare
        # with our master on the SSD without its bindings, up to the step where both fail
        unbound = _without_bindings(ARIANE4, tmp_path / "ariane4_unbound.ssp")
        with pytest.raises(EngineError) as ours_failure:
            run_isolated("ours-jacobi", unbound, list(ours_name.values())[:1], STOP_TIME)
        assert failure is not None and len(times) < STOP_TIME, f"{len(differ)} start values differ: {differ}"
        message = re.search(r"doStep at t=\S+ s: .*", str(ours_failure.value)).group(0)
        assert message in failure
        reference = run_isolated("ours-jacobi", unbound, list(ours_name.values()), float(times[-1]))
    np.testing.assert_array_equal(times, reference.time)
    for n in links:
        np.testing.assert_array_equal(values[n], reference.values[ours_name[n]], err_msg=n)
