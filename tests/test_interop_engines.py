"""ssp/ariane4.ssp under co-simulation engines we did not write, compared with our master.

Engines (each in its own Python process, ``tools.engines.run_isolated``): libcosim (Open
Simulation Platform, PyPI ``libcosimpy``), ecos (PyPI ``ecospy``), ``fmpy.ssp.simulate_ssp``,
and our ``orchestrator.master.Master`` with the Jacobi and the Gauss-Seidel scheme.  600 s at the
SSD's step h = 1 s (OSP ``FixedStepAlgorithm baseStepSize``), values compared after every step.

What each engine ignores of the SSP, and what the adapter does about it as a user would
(``tools/engines.py``): libcosim refuses connections that start at a ``calculatedParameter``
(the chaser's mass, inertia, coil axis, ampere-turns, loop radius): they are dropped and their
constant values set as initial values of the receiving inputs; ecos applies a parameter set only
when ``init()`` names it and each component binds its own set: the .ssv values are set
explicitly; fmpy.ssp ignores parameter bindings (the .ssv values go in its ``parameter_set``),
starts connections at 0 (set from the initial outputs instead) and labels each row with the
start time of its step (shifted).  Each adapter reads every .ssv parameter back from the engine
after the run (all 75 values of ariane4's .ssv files): equal to the files, or the run fails.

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

ecos's own command line (``ecos simulate``, a C++ host: the FMUs' shim loads libpython) runs a
copy of the SSP whose three parameter sets share one name, and agrees with our Jacobi master to
the 6 decimals of its CSV.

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

from tools.engines import SCHEME, EngineError, run_isolated  # noqa: E402

ARIANE4 = REPO / "ssp" / "ariane4.ssp"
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


@pytest.mark.parametrize("engine", ["libcosim", "ecos", "fmpy-ssp"])
def test_calculated_parameters_reach_their_inputs(runs, engine):
    """Connections from the chaser's calculated parameters (refused by libcosim, never re-read
    by fmpy.ssp: the adapters' workarounds) deliver the chaser's values: 1402 kg, and N I =
    500 turns x 115 A (chaser.ssv)."""
    res = _get(runs, engine)
    assert np.all(res.values["controller.chaser_mass_kg"] == 1402.0)
    assert np.all(res.values["target.coil_ampere_turns_A"] == 500.0 * 115.0)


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
    loads libpython; no ``LD_PRELOAD``) runs ariane4 and agrees with our Jacobi master to the
    precision of its CSV (6 decimals: |printed - true| <= 0.5e-6, plus one rounding of the
    double).  It applies one parameter set, named on the command line; as a user would, the
    copy given to it names the three .ssv sets alike (``name="ariane4"``, valid SSP 1.0 and 2.0)
    so that ``--parameterSet ariane4`` applies all of them."""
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
    ssp = tmp_path / "ariane4_one_set.ssp"
    with zipfile.ZipFile(ARIANE4) as src, zipfile.ZipFile(ssp, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename.endswith(".ssv"):
                text = data.decode()
                for comp in ("controller", "target", "chaser"):
                    text = text.replace(f'version="1.0" name="{comp}"', 'version="1.0" name="ariane4"')
                assert 'name="ariane4"' in text, item.filename
                data = text.encode()
            dst.writestr(item, data)
    stop = 60.0
    env = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "FMU_LIBPYTHON")}
    proc = subprocess.run([str(exe), "simulate", "--path", str(ssp), "--stopTime", repr(stop), "--stepSize", "1",
                           "--parameterSet", "ariane4", "-l", "warn"], capture_output=True, text=True,
                          cwd=tmp_path, env=env, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    import csv
    with open(tmp_path / "ariane4_one_set.csv") as f:
        rows = list(csv.reader(f))
    header = [h.strip().split("[")[0].replace("::", ".") for h in rows[0]]
    # the String variables (physics_core: "compiled"/"python") are recorded too: keep the numbers
    strings = [i for i, h in enumerate(header) if h.endswith(".physics_core")]
    assert {rows[1][i].strip() for i in strings} <= {"compiled", "python"}, [rows[1][i] for i in strings]
    header = [h for i, h in enumerate(header) if i not in strings]
    table = np.array([[float(x) for i, x in enumerate(row) if i not in strings] for row in rows[1:]])
    ours = run_isolated("ours-jacobi", ARIANE4, OUTPUTS, stop)
    times = table[:, header.index("time")]
    np.testing.assert_array_equal(times, np.arange(0.0, stop + 1.0))
    # every .ssv value is in ecos's record of the parameters (pointing_law = 2 is not the default)
    from tools.engines import read_ssp
    for comp in read_ssp(ARIANE4, tmp_path / "read").components.values():
        for var, value in comp.parameters.items():
            got = table[0, header.index(f"{comp.name}.{var}")]
            assert abs(got - value) <= 0.5e-6 + 4 * np.finfo(float).eps * abs(value), f"{comp.name}.{var}"
    assert table[-1, header.index("controller.pointing_law")] == 2
    for name in OUTPUTS:
        ecos = table[1:, header.index(name)]
        tol = 0.5e-6 + 4 * np.finfo(float).eps * np.abs(ours.values[name])
        assert np.all(np.abs(ecos - ours.values[name]) <= tol), name
