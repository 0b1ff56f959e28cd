"""A host that is not Python runs our TargetBody.fmu and gets fmpy's numbers, bit for bit.

``tests/fixtures/c_host_fmu.c`` is compiled here with gcc against the FMI 2.0 headers that fmpy
ships (``fmpy/c-code``, as ``tests/fixtures/c_host.c``).  It ``dlopen``s the FMU's
``binaries/linux64/TargetBody.so`` from the extracted FMU, instantiates it, sets parameters
(Real and Integer, values different from the defaults) and input start values, changes an input
in the middle of the run, steps 30 times and prints outputs after every step.  The same
sequence of FMI calls from fmpy (in a clean Python process, so that the FMU imports its own
copy of ``eddybrake``, not the one of the test process) is the reference.

**Bitwise equality**, not a tolerance: both hosts run the same FMU Python code on the same
CPython version (the C host's interpreter is the libpython of this machine, the one fmpy runs
in), whose float arithmetic is IEEE double without extended precision, and hand over the same
doubles (the C host prints with %.17g and reads its arguments with strtod: exact round trips).
Identical operations on identical operands give identical bits.

pythonfmu's binary does not link libpython; it needs the Python C API in the process.  Our FMUs'
``TargetBody.so`` is a status shim (tools/fmi2_shim, docs/fmu_build.md) that loads libpython
itself when the process has none, so the FMU runs both with ``LD_PRELOAD`` of the machine's
libpython (``sysconfig``: ``LIBDIR/INSTSONAME``) and without it.  pythonfmu's own binary, which
the FMU also carries (``binaries/linux64/pythonfmu-export.so``), cannot even be loaded without
``LD_PRELOAD`` (``undefined symbol: _Py_NoneStruct``); with it, it gives the same numbers.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
FIXTURES = Path(__file__).resolve().parent / "fixtures"
LIBPYTHON = Path(sysconfig.get_config_var("LIBDIR") or "") / (sysconfig.get_config_var("INSTSONAME") or "")
STEPS, STEP_SIZE = 30, 1.0

# parameters (different from the FMU's defaults) and input start values: a coil 10 m behind
# the target along-track, its axis on the line of sight; the ampere-turns change at step 10
REALS = {"mass_kg": 2500.0, "inertia_T_zz": 3500.0, "omega0_TN_T.z": 0.2,
         "coil_centre_N.x": 7078137.0, "coil_centre_N.y": -10.0, "coil_centre_N.z": 0.0,
         "coil_velocity_N.x": 0.0, "coil_velocity_N.y": 7504.286473473065, "coil_velocity_N.z": 0.0,
         "coil_axis_N.x": 0.0, "coil_axis_N.y": 1.0, "coil_axis_N.z": 0.0,
         "coil_ampere_turns_A": 57500.0, "coil_loop_radius_m": 1.65}
INTEGERS = {"coil_field_model": 1}
AT = [(10, "coil_ampere_turns_A", 30000.0)]
OUTPUTS = ["omega_TN_T.x", "omega_TN_T.y", "omega_TN_T.z", "omega_norm_deg_s", "r_TN_N.x", "q_TN_w",
           "T_eddy_T.x", "T_eddy_T.y", "T_eddy_T.z", "F_tc_N.y", "B_coil_N.y", "K_J"]

FMPY_HOST = r"""
import json, sys
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave
a = json.loads(sys.argv[1])
md = read_model_description(a["dir"])
fmu = FMU2Slave(guid=md.guid, unzipDirectory=a["dir"], modelIdentifier=md.coSimulation.modelIdentifier,
                instanceName="c_host")
fmu.instantiate()
fmu.setReal([vr for vr, _ in a["reals"]], [v for _, v in a["reals"]])
fmu.setInteger([vr for vr, _ in a["ints"]], [v for _, v in a["ints"]])
fmu.setupExperiment(startTime=0.0)
fmu.enterInitializationMode()
fmu.exitInitializationMode()
for k in range(a["steps"]):
    for step, vr, v in a["at"]:
        if step == k:
            fmu.setReal([vr], [v])
    fmu.doStep(currentCommunicationPoint=k * a["h"], communicationStepSize=a["h"])
    print(json.dumps([(k + 1) * a["h"]] + fmu.getReal(a["out"])))
fmu.terminate()
fmu.freeInstance()
"""


@pytest.fixture(scope="module")
def fmu_dir(tmp_path_factory):
    """TargetBody.fmu (fmus/, else freshly built) extracted, with its model description."""
    from fmpy import read_model_description
    tmp = tmp_path_factory.mktemp("c_host_fmu")
    fmu = REPO / "fmus" / "TargetBody.fmu"
    if not fmu.is_file():
        from tools.fmu_build import build_fmu
        fmu = build_fmu(REPO / "src" / "target_fmu" / "target_body.py", tmp / "built")
    with zipfile.ZipFile(fmu) as z:
        z.extractall(tmp / "TargetBody")
    md = read_model_description(str(tmp / "TargetBody"))
    return tmp / "TargetBody", md


@pytest.fixture(scope="module")
def host(tmp_path_factory):
    gcc = shutil.which(os.environ.get("CC", "gcc"))
    if gcc is None:
        if os.environ.get("CI"):
            pytest.fail("no C compiler in CI")
        pytest.skip("no C compiler (gcc)")
    import fmpy
    exe = tmp_path_factory.mktemp("c_host_bin") / "c_host_fmu"
    subprocess.run([gcc, "-O1", "-Wall", "-Wextra", "-Werror", f"-I{Path(fmpy.__file__).parent / 'c-code'}",
                    str(FIXTURES / "c_host_fmu.c"), "-o", str(exe), "-ldl"], check=True)
    return exe


def _vrs(md):
    return {v.name: v.valueReference for v in md.modelVariables}


def _args(md, reals=REALS):
    vr = _vrs(md)
    args = []
    for name, value in reals.items():
        args += ["--real", str(vr[name]), repr(value)]
    for name, value in INTEGERS.items():
        args += ["--int", str(vr[name]), str(value)]
    for step, name, value in AT:
        args += ["--at", str(step), str(vr[name]), repr(value)]
    for name in OUTPUTS:
        args += ["--out", str(vr[name])]
    return args


def _run_c(host, fmu_dir, binary: str, preload: bool, reals=REALS):
    folder, md = fmu_dir
    env = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "FMU_LIBPYTHON", "PYTHONPATH")}
    if preload:
        if not LIBPYTHON.is_file():
            pytest.skip(f"this Python has no shared libpython ({LIBPYTHON}): nothing to LD_PRELOAD")
        env["LD_PRELOAD"] = str(LIBPYTHON)
    cmd = [str(host), str(folder / "binaries" / "linux64" / binary), (folder / "resources").as_uri(),
           md.guid, str(STEPS), repr(STEP_SIZE), *_args(md, reals)]
    return subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=folder.parent, timeout=120)


def _rows(stdout: str) -> list[list[float]]:
    rows = []
    for line in stdout.splitlines():
        if line.startswith("step "):
            fields = line.split()
            rows.append([float(x) for x in fields[3:4] + fields[4:]])
    return rows


@pytest.fixture(scope="module")
def fmpy_rows(fmu_dir):
    folder, md = fmu_dir
    vr = _vrs(md)
    spec = {"dir": str(folder), "steps": STEPS, "h": STEP_SIZE,
            "reals": [(vr[n], v) for n, v in REALS.items()], "ints": [(vr[n], v) for n, v in INTEGERS.items()],
            "at": [(s, vr[n], v) for s, n, v in AT], "out": [vr[n] for n in OUTPUTS]}
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    proc = subprocess.run([sys.executable, "-I", "-c", FMPY_HOST, json.dumps(spec)], capture_output=True,
                          text=True, env=env, cwd=folder.parent, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return [json.loads(line) for line in proc.stdout.splitlines()]


def _assert_same(c_stdout, fmpy_rows):
    rows = _rows(c_stdout)
    assert len(rows) == STEPS == len(fmpy_rows)
    for row, ref in zip(rows, fmpy_rows):
        assert row == ref, f"t = {ref[0]}: C host {row} != fmpy {ref}"   # bitwise (float ==)
    # the run is not trivial: the rate precesses, the coil torque is there and changes at step 10
    i_tz, i_norm = 1 + OUTPUTS.index("T_eddy_T.z"), 1 + OUTPUTS.index("omega_norm_deg_s")
    assert rows[0][1] != rows[-1][1] and rows[5][i_tz] != 0.0
    assert abs(rows[12][i_tz]) < abs(rows[8][i_tz])       # 30000 A-turns instead of 57500
    assert rows[0][i_norm] != 0.0


def test_c_host_with_ld_preload_equals_fmpy_bitwise(host, fmu_dir, fmpy_rows):
    proc = _run_c(host, fmu_dir, "TargetBody.so", preload=True)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "status" not in proc.stdout and "LOG" not in proc.stdout
    _assert_same(proc.stdout, fmpy_rows)


def test_c_host_without_ld_preload_equals_fmpy_bitwise(host, fmu_dir, fmpy_rows):
    """The status shim finds no Python in the process and loads libpython itself."""
    proc = _run_c(host, fmu_dir, "TargetBody.so", preload=False)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    _assert_same(proc.stdout, fmpy_rows)


def test_plain_pythonfmu_binary_needs_ld_preload(host, fmu_dir, fmpy_rows):
    bare = _run_c(host, fmu_dir, "pythonfmu-export.so", preload=False)
    assert bare.returncode == 2
    assert "dlopen failed" in bare.stdout and "undefined symbol: _Py" in bare.stdout
    preloaded = _run_c(host, fmu_dir, "pythonfmu-export.so", preload=True)
    # pythonfmu 0.7's own binary writes freed memory at process exit (docs/fmu_build.md: the shim
    # works around it): the numbers are printed and flushed before, so only they are checked
    assert preloaded.returncode in (0, -6), preloaded.stdout + preloaded.stderr
    _assert_same(preloaded.stdout, fmpy_rows)


def test_c_host_gets_fmi2error_and_the_message_for_a_bad_parameter(host, fmu_dir):
    proc = _run_c(host, fmu_dir, "TargetBody.so", preload=False, reals={**REALS, "mass_kg": -5.0})
    assert proc.returncode == 1
    assert "LOG 3 c_host: parameter mass_kg must be > 0 kg, got -5.0" in proc.stdout
    assert "status fmi2ExitInitializationMode 3" in proc.stdout
    assert "done 0" in proc.stdout
