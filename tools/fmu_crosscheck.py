"""Write FMI cross-check folders: for any FMU from an fmpy simulation, and for the project's three
FMUs from built-in scenarios (``python tools/build_fmus.py`` writes them to fmus/cross-check/).

Layout (the one fmpy.cross_check.validate_vendor_repo.validate_test_fmu checks)::

    <root>/fmus/2.0/cs/<platform>/<tool>/<tool version>/<Model>/
        <Model>.fmu        the FMU
        <Model>_ref.opt    StepSize, StartTime, StopTime, RelTol (one "name,value" a line)
        <Model>_ref.csv    reference result: time, then the outputs (default start values)
        <Model>_in.csv     input signals (only for an FMU with inputs)
        <Model>_cc.sh      the command that reproduces the reference with fmpy
        ReadMe.md          what the model is and how the reference was made

The version segment is ``2.0``, not ``fmi2``: the checker compares it with the FMU's
``fmiVersion`` attribute.  The checker requires every CSV column to be a variable of the FMU, a
monotonic time column, CSV files under 1 MB and the FMU under 10 MB.  The reference is
simulated with the FMU's default start values (importers of a cross-check do not set any) and
with the communication step an importer using fmpy's cross-check runner will take (it passes no
output interval, so fmpy steps at the DefaultExperiment step size, doubled until there are at
most 1000 steps): :func:`make_cross_check` refuses a step size that differs from it.

Project scenarios (:data:`PROJECT_SCENARIOS`, 600 s at the FMUs' 1 s default step, inputs that
exercise the physics, <= 10 reference variables as the cross-check rules recommend):

* ``TargetBody``: the coil flies with the target, 10 m behind it on the same Kepler orbit
  (propagated with scipy), its axis on the target, turning with the line of sight; the
  tumbling target (default 10 deg/s) is braked.
* ``ChaserBody``: maneuvers - a prograde and a radial burn, a torque pulse pair about body z
  and one about body x (each pair spins the chaser up and stops it again), then a magnetic
  reaction force; the inputs are piecewise constant with their jumps on communication points
  (repeated time rows, as the cross-check CSV rules have it).
* ``PdController``: a changing geometry - target and chaser on a circular orbit, the distance
  oscillating between 8.5 and 11.5 m, the coil axis swinging +-8 deg off the line of sight,
  the target tumbling at 10 deg/s about a fixed axis; analytic states and rates.
* ``PoseSensor``: the same analytic formation, the sensor's default (paper chi) parameters.

CLI::

    python tools/fmu_crosscheck.py fmus/TargetBody.fmu --input in.csv --root fmus/cross-check
    python tools/fmu_crosscheck.py fmus/TargetBody.fmu --scenario --root fmus/cross-check
"""
from __future__ import annotations

import argparse
import math
import shutil
import sys
from pathlib import Path
from typing import Callable, Optional, Sequence

MAX_CSV_BYTES = 1_000_000
MAX_FMU_BYTES = 10_000_000


class CrossCheckError(RuntimeError):
    """The cross-check folder could not be made or does not validate."""


def write_csv(path: Path, table, names: Sequence[str]) -> None:
    """Plain CSV (no quotes: the checker reads the header with numpy.genfromtxt), 17 digits."""
    with open(path, "w") as out:
        out.write(",".join(names) + "\n")
        for row in table:
            out.write(",".join(repr(float(row[n])) for n in names) + "\n")


def importer_step_size(model_description, start_time: float, stop_time: float) -> Optional[float]:
    """Communication step an importer running ``python -m fmpy.cross_check`` takes.

    Its ``simulate`` passes no output interval to ``fmpy.simulate_fmu``, which for a
    co-simulation FMU then uses ``fixedInternalStepSize`` or the DefaultExperiment
    ``stepSize``, doubled while there are more than 1000 steps (fmpy 0.3 ``simulate_fmu``).
    """
    cs = model_description.coSimulation
    experiment = model_description.defaultExperiment
    if cs is not None and cs.fixedInternalStepSize is not None:
        h = float(cs.fixedInternalStepSize)
    elif experiment is not None and experiment.stepSize is not None:
        h = float(experiment.stepSize)
    else:
        return None
    while (stop_time - start_time) / h > 1000:
        h *= 2
    return h


def make_cross_check(fmu: Path | str, root: Path | str, input_csv=None,
                     start_time: Optional[float] = None, stop_time: Optional[float] = None,
                     step_size: Optional[float] = None, rel_tol: Optional[float] = None,
                     outputs: Optional[Sequence[str]] = None, tool_name: str = "PythonFMU",
                     tool_version: Optional[str] = None, platform: str = "linux64",
                     notes: str = "") -> Path:
    """Simulate ``fmu`` with fmpy and write its cross-check folder; return the folder.

    Parameters
    ----------
    fmu : path
        The FMU (FMI 2.0 co-simulation).
    root : path
        Root of the cross-check tree (``fmus/2.0/cs/...`` is created under it).
    input_csv : path or numpy structured array, optional
        Input signals: first column ``time``, then input variable names.  Required when the
        FMU has inputs (cross-check rule); values are interpolated by fmpy as usual (a
        repeated time is a jump; fmpy applies the value after it).
    start_time, stop_time, step_size : float, optional
        Default: the FMU's DefaultExperiment.  The output interval equals the step size, which
        must be the step an importer using fmpy's cross-check runner takes
        (:func:`importer_step_size`).
    rel_tol : float, optional
        ``RelTol`` of ``_ref.opt`` (default: DefaultExperiment tolerance or 1e-4).
    outputs : sequence of str, optional
        Columns of ``_ref.csv`` (default: all outputs).
    tool_name, tool_version, platform : str
        Path segments (defaults ``PythonFMU``, pythonfmu's version, ``linux64``).
    notes : str
        Extra text for ReadMe.md.

    Raises
    ------
    CrossCheckError
        Missing input file for an FMU with inputs, an unknown input or output name, a step
        size an fmpy importer would not use, a CSV over 1 MB, or a validation problem.
    """
    import numpy as np
    from fmpy import read_model_description, simulate_fmu
    from fmpy.cross_check.validate_vendor_repo import validate_test_fmu
    from fmpy.util import read_csv

    fmu = Path(fmu)
    md = read_model_description(str(fmu))
    name = md.coSimulation.modelIdentifier
    if tool_version is None:
        import pythonfmu
        tool_version = pythonfmu.__version__
    experiment = md.defaultExperiment
    start_time = start_time if start_time is not None else float(experiment.startTime or 0.0)
    stop_time = stop_time if stop_time is not None else float(experiment.stopTime)
    step_size = step_size if step_size is not None else float(experiment.stepSize)
    if rel_tol is None:
        rel_tol = float(experiment.tolerance) if experiment and experiment.tolerance else 1e-4
    importer_h = importer_step_size(md, start_time, stop_time)
    if importer_h is None or not math.isclose(importer_h, step_size, rel_tol=1e-12):
        raise CrossCheckError(
            f"{fmu.name}: step size {step_size!r} s from {start_time!r} to {stop_time!r} s, but an "
            f"importer running fmpy's cross-check steps at {importer_h!r} s (DefaultExperiment "
            "stepSize, doubled while there are more than 1000 steps): the reference would not "
            "be reproducible; choose that step or a shorter run")
    variables = {v.name: v for v in md.modelVariables}
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    if outputs is None:
        outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    bad = [o for o in outputs if o not in variables]
    if bad:
        raise CrossCheckError(f"{fmu.name}: reference columns {bad} are not variables of the FMU")
    if inputs and input_csv is None:
        raise CrossCheckError(f"{fmu.name} has inputs {inputs}: an input CSV is required")

    signals = None
    if input_csv is not None:
        signals = input_csv if isinstance(input_csv, np.ndarray) else read_csv(str(input_csv))
        unknown = [n for n in signals.dtype.names[1:] if n not in inputs]
        if unknown:
            raise CrossCheckError(f"{input_csv if signals is not input_csv else 'input'}: columns "
                                  f"{unknown} are not inputs of {fmu.name} (inputs: {inputs})")
        if np.any(np.diff(signals[signals.dtype.names[0]]) < 0):
            raise CrossCheckError("input time is not monotonically increasing")

    result = simulate_fmu(str(fmu), start_time=start_time, stop_time=stop_time,
                          step_size=step_size, output_interval=step_size, input=signals,
                          output=list(outputs))

    folder = Path(root) / "fmus" / "2.0" / "cs" / platform / tool_name / tool_version / name
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(fmu, folder / f"{name}.fmu")
    write_csv(folder / f"{name}_ref.csv", result, ["time"] + list(outputs))
    if signals is not None:
        write_csv(folder / f"{name}_in.csv", signals, list(signals.dtype.names))
    (folder / f"{name}_ref.opt").write_text(
        f"StepSize,{step_size!r}\nStartTime,{start_time!r}\nStopTime,{stop_time!r}\n"
        f"RelTol,{rel_tol!r}\n")
    input_option = f" --input-file {name}_in.csv" if signals is not None else ""
    (folder / f"{name}_cc.sh").write_text(
        "#!/bin/sh\n# Reproduce the reference result with fmpy (default start values)\n"
        f"python -m fmpy simulate {name}.fmu --start-time {start_time!r} --stop-time {stop_time!r}"
        f" --step-size {step_size!r} --output-interval {step_size!r}{input_option}"
        f" --output-variables {' '.join(outputs)} --output-file {name}_cc.csv\n")
    (folder / f"{name}_cc.sh").chmod(0o755)
    (folder / "ReadMe.md").write_text(
        f"# {name}\n\n{md.description or ''}\n\n"
        f"FMI 2.0 co-simulation FMU exported with {tool_name} {tool_version} "
        f"(python tools/build_fmus.py).  It runs the Python slave in the host's CPython "
        f"{sys.version_info.major}.{sys.version_info.minor} (or loads libpython when the host "
        f"is not Python).\n\n"
        f"The reference `{name}_ref.csv` was computed with fmpy.simulate_fmu from "
        f"{start_time!r} s to {stop_time!r} s with communication step {step_size!r} s, the "
        f"default start values{' and the inputs of ' + name + '_in.csv' if signals is not None else ''}"
        f" (see `{name}_cc.sh`).\n\n{notes}\n")

    for path in folder.glob("*.csv"):
        if path.stat().st_size > MAX_CSV_BYTES:
            raise CrossCheckError(f"{path} is {path.stat().st_size} bytes, over the 1 MB limit: "
                                  "use a larger step size or fewer outputs")
    if (folder / f"{name}.fmu").stat().st_size > MAX_FMU_BYTES:
        raise CrossCheckError(f"{folder / (name + '.fmu')} is over the 10 MB limit")
    problems = validate_test_fmu(str(folder))
    if problems:
        raise CrossCheckError("cross-check folder does not validate:\n  " + "\n  ".join(problems))
    return folder


# ----------------------------------------------------------------------- project scenarios
#: stop time [s] of the project scenarios (at the FMUs' 1 s default step: 600 steps)
SCENARIO_STOP_S = 600.0
SCENARIO_DISTANCE_M = 10.0


def _start_values(md) -> dict:
    """name -> start value (float) of every Real/Integer variable with a start value."""
    return {v.name: float(v.start) for v in md.modelVariables
            if v.start is not None and v.type in ("Real", "Integer")}


def _vec(name: str) -> list[str]:
    return [f"{name}.{c}" for c in "xyz"]


def _table(columns: dict):
    """numpy structured array (time first) from {name: 1-D array}."""
    import numpy as np
    names = list(columns)
    n = len(columns[names[0]])
    out = np.zeros(n, dtype=[(k, np.float64) for k in names])
    for k in names:
        out[k] = columns[k]
    return out


def _kepler(r0, v0, times, mu):
    """Two-body positions and velocities at ``times`` (scipy DOP853, rtol 1e-13)."""
    import numpy as np
    from scipy.integrate import solve_ivp

    def rhs(t, y):
        r = y[:3]
        return np.concatenate([y[3:], -mu * r / np.dot(r, r) ** 1.5])

    sol = solve_ivp(rhs, (times[0], times[-1]), np.concatenate([r0, v0]), method="DOP853",
                    rtol=1e-13, atol=1e-9, t_eval=times)
    if not sol.success:
        raise CrossCheckError(f"Kepler propagation failed: {sol.message}")
    return sol.y[:3].T, sol.y[3:].T


def _rotate(v, axis, angle):
    """Rodrigues rotation of ``v`` by ``angle`` about the unit ``axis``."""
    import numpy as np
    return (v * math.cos(angle) + np.cross(axis, v) * math.sin(angle)
            + axis * np.dot(axis, v) * (1.0 - math.cos(angle)))


def target_scenario(md, stop_time: float = SCENARIO_STOP_S, step: float = 1.0) -> dict:
    """Inputs of the TargetBody cross-check: the coil flying with the target.

    The coil centre starts 10 m (chord) behind the target's default initial position on its
    orbit (the target state rotated back about the orbit normal) and flies a Kepler orbit
    (the chaser in free fall, as the target FMU's own in-step coil motion assumes); its axis
    points at the target's unperturbed Kepler position; ``omega_CN_N`` is the rate of the
    line of sight ``h / r^2``.  Ampere-turns and radius are the FMU's start values.
    """
    import numpy as np
    sv = _start_values(md)
    mu = sv["mu_m3_s2"]
    r0 = np.array([sv[k] for k in _vec("r0_TN_N")])
    v0 = np.array([sv[k] for k in _vec("v0_TN_N")])
    h_hat = np.cross(r0, v0) / np.linalg.norm(np.cross(r0, v0))
    delta = 2.0 * math.asin(SCENARIO_DISTANCE_M / (2.0 * np.linalg.norm(r0)))
    c0, u0 = _rotate(r0, h_hat, -delta), _rotate(v0, h_hat, -delta)
    t = np.arange(0.0, stop_time + 0.5 * step, step)
    r_t, _ = _kepler(r0, v0, t, mu)
    c, u = _kepler(c0, u0, t, mu)
    axis = (r_t - c) / np.linalg.norm(r_t - c, axis=1)[:, None]
    omega = np.cross(c, u) / np.einsum("ij,ij->i", c, c)[:, None]
    cols = {"time": t}
    for base, arr in (("coil_centre_N", c), ("coil_velocity_N", u), ("coil_axis_N", axis)):
        cols.update(zip(_vec(base), arr.T))
    cols["coil_ampere_turns_A"] = np.full_like(t, sv["coil_ampere_turns_A"])
    cols["coil_loop_radius_m"] = np.full_like(t, sv["coil_loop_radius_m"])
    cols.update(zip(_vec("omega_CN_N"), omega.T))
    return {"signals": _table(cols), "stop_time": stop_time, "step_size": step,
            "outputs": _vec("omega_TN_T") + ["omega_norm_deg_s", "K_J"] + _vec("T_eddy_T")
            + ["r_TN_N.x", "r_TN_N.y"],
            "notes": ("Scenario: the coil (57500 ampere-turns, radius 1.65 m) flies 10 m behind the "
                      "target on the same orbit (Kepler orbit, scipy), its axis on the target; the "
                      "target, tumbling at 10 deg/s, is braked by the eddy torque (seed 000 eq 6): "
                      "|omega| and K decrease.")}


#: ChaserBody scenario: (t0, t1, F_man_N, T_man_C, F_tc_N) piecewise constant [s, N, N m, N]
CHASER_SEGMENTS = (
    (0.0, 60.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)),
    (60.0, 120.0, (0.0, 20.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)),      # prograde burn
    (120.0, 180.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)),
    (180.0, 240.0, (-10.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)),    # radial burn
    (240.0, 300.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.2), (0.0, 0.0, 0.0)),      # spin up about z
    (300.0, 360.0, (0.0, 0.0, 0.0), (0.0, 0.0, -0.2), (0.0, 0.0, 0.0)),     # and stop
    (360.0, 390.0, (0.0, 0.0, 0.0), (0.1, 0.0, 0.0), (0.0, 0.0, 0.0)),      # spin up about x
    (390.0, 420.0, (0.0, 0.0, 0.0), (-0.1, 0.0, 0.0), (0.0, 0.0, 0.0)),     # and stop
    (420.0, 540.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, -0.005, 0.0)),   # magnetic pull
    (540.0, 600.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)),
)


def chaser_scenario(md, stop_time: float = SCENARIO_STOP_S, step: float = 1.0) -> dict:
    """Inputs of the ChaserBody cross-check: :data:`CHASER_SEGMENTS` (jumps as repeated rows)."""
    import numpy as np
    if stop_time != CHASER_SEGMENTS[-1][1]:
        raise CrossCheckError(f"the chaser scenario ends at {CHASER_SEGMENTS[-1][1]} s, got "
                              f"stop_time {stop_time}")
    for t0, t1, *_ in CHASER_SEGMENTS:
        if abs(t0 / step - round(t0 / step)) > 1e-12 or abs(t1 / step - round(t1 / step)) > 1e-12:
            raise CrossCheckError(f"segment [{t0}, {t1}] s does not start and end on a step of {step} s")
    rows = []
    for t0, t1, F, T, Ftc in CHASER_SEGMENTS:
        values = (*F, *T, *Ftc, 0.0, 0.0, 0.0)
        rows.append((t0, *values))
        rows.append((t1, *values))
    names = ["time"] + _vec("F_man_N") + _vec("T_man_C") + _vec("F_tc_N") + _vec("T_tc_N")
    arr = np.array(rows)
    return {"signals": _table({n: arr[:, i] for i, n in enumerate(names)}),
            "stop_time": stop_time, "step_size": step,
            "outputs": _vec("r_CN_N") + _vec("v_CN_N") + ["omega_CN_C.x", "omega_CN_C.z",
                                                          "q_CN_w", "q_CN_z"],
            "notes": ("Scenario (inputs piecewise constant, jumps as repeated time rows): 60 s of "
                      "free orbit, a 20 N prograde burn (60-120 s), a 10 N radial burn inwards "
                      "(180-240 s), +-0.2 N m about body z (240-360 s: spin up and stop), +-0.1 N m "
                      "about body x (360-420 s), a 5 mN magnetic reaction force along -y (420-540 s), "
                      "free flight to 600 s.")}


def controller_scenario(md, stop_time: float = SCENARIO_STOP_S, step: float = 1.0) -> dict:
    """Inputs of the PdController cross-check: a changing geometry, analytic.

    Target and chaser on the same circular equatorial orbit (radius of the FMU's start value
    ``r_TN_N``), the chaser behind the target at the chord distance
    d(t) = 10 + 1.5 sin(2 pi t / 300) m, the chaser's body x (the coil axis, start value
    ``coil_axis_C`` = +x) at alpha(t) = 8 deg sin(2 pi t / 200) from the line of sight about the
    orbit normal, the target tumbling about the fixed body axis (1, 1, 1)/sqrt(3) at 10 deg/s.
    Velocities and rates are the exact derivatives; mass and inertia are the start values.
    """
    import numpy as np
    sv = _start_values(md)
    if [sv[k] for k in _vec("coil_axis_C")] != [1.0, 0.0, 0.0]:
        raise CrossCheckError("the controller scenario assumes the coil axis start value (1, 0, 0)")
    R = math.hypot(*[sv[k] for k in _vec("r_TN_N")])
    t = np.arange(0.0, stop_time + 0.5 * step, step)
    cols = _formation(R, t)
    cols["measurement_valid"] = np.ones_like(t)        # every sample valid (no sensor FMU)
    for name in ["chaser_mass_kg"] + [f"chaser_inertia_C_{c}" for c in ("xx", "yy", "zz", "xy", "xz", "yz")] \
            + _vec("coil_axis_C"):
        cols[name] = np.full_like(t, sv[name])
    return {"signals": _table(cols), "stop_time": stop_time, "step_size": step,
            "outputs": ["F_man_N.x", "F_man_N.y", "T_man_C.z", "eps_r", "eps_r_dot", "eps_theta",
                        "distance_m", "pointing_angle_deg", "eps_a_deg", "dv_sum_m_s"],
            "notes": ("Scenario (analytic geometry): target and chaser on a circular equatorial "
                      "orbit, the distance oscillating as 10 + 1.5 sin(2 pi t / 300 s) m, the coil "
                      "axis swinging 8 deg sin(2 pi t / 200 s) off the line of sight, the target "
                      "tumbling at 10 deg/s about its (1, 1, 1) axis; default controller "
                      "parameters.  The error outputs at t + h are those of the state sensed at "
                      "t (docs/fmu_interface.md).")}


def _formation(R: float, t) -> dict:
    """The analytic formation of the controller and sensor scenarios at times ``t`` (array):
    ``time`` and the columns of the target's and the chaser's states (orbit radius ``R``)."""
    import numpy as np
    mu = 398600.44e9
    n = math.sqrt(mu / R ** 3)
    d = 10.0 + 1.5 * np.sin(2.0 * math.pi * t / 300.0)
    d_dot = 1.5 * (2.0 * math.pi / 300.0) * np.cos(2.0 * math.pi * t / 300.0)
    delta = 2.0 * np.arcsin(d / (2.0 * R))
    delta_dot = (d_dot / R) / np.sqrt(1.0 - (d / (2.0 * R)) ** 2)
    phi_t, phi_c = n * t, n * t - delta
    rate_t, rate_c = np.full_like(t, n), n - delta_dot
    alpha = math.radians(8.0) * np.sin(2.0 * math.pi * t / 200.0)
    alpha_dot = math.radians(8.0) * (2.0 * math.pi / 200.0) * np.cos(2.0 * math.pi * t / 200.0)
    psi = 0.5 * (phi_t + phi_c) + 0.5 * math.pi + alpha      # body x: line of sight + alpha
    psi_dot = 0.5 * (rate_t + rate_c) + alpha_dot
    w_t = math.radians(10.0)
    k = np.array([1.0, 1.0, 1.0]) / math.sqrt(3.0)
    zeros = np.zeros_like(t)
    cols = {"time": t,
            "r_TN_N.x": R * np.cos(phi_t), "r_TN_N.y": R * np.sin(phi_t), "r_TN_N.z": zeros,
            "v_TN_N.x": -R * rate_t * np.sin(phi_t), "v_TN_N.y": R * rate_t * np.cos(phi_t),
            "v_TN_N.z": zeros,
            "q_TN_w": np.cos(0.5 * w_t * t)}
    for c, kc in zip("xyz", k):
        cols[f"q_TN_{c}"] = kc * np.sin(0.5 * w_t * t)
    cols.update(zip(_vec("omega_TN_T"), (np.full_like(t, w_t * kc) for kc in k)))
    cols.update({"r_CN_N.x": R * np.cos(phi_c), "r_CN_N.y": R * np.sin(phi_c), "r_CN_N.z": zeros,
                 "v_CN_N.x": -R * rate_c * np.sin(phi_c), "v_CN_N.y": R * rate_c * np.cos(phi_c),
                 "v_CN_N.z": zeros,
                 "q_CN_w": np.cos(0.5 * psi), "q_CN_x": zeros, "q_CN_y": zeros,
                 "q_CN_z": np.sin(0.5 * psi),
                 "omega_CN_C.x": zeros, "omega_CN_C.y": zeros, "omega_CN_C.z": psi_dot})
    return cols


def sensor_scenario(md, stop_time: float = SCENARIO_STOP_S, step: float = 1.0) -> dict:
    """Inputs of the PoseSensor cross-check: the controller scenario's analytic formation
    (:func:`_formation`), default sensor parameters (the paper's chi reading: noise of 0.001 of
    the range and 1.08 deg, uniform draws, seed 1, a sample at every point)."""
    import numpy as np
    sv = _start_values(md)
    R = math.hypot(*[sv[k] for k in _vec("r_TN_N")])
    t = np.arange(0.0, stop_time + 0.5 * step, step)
    cols = _formation(R, t)
    for name in _vec("omega_CN_C"):
        del cols[name]
    return {"signals": _table(cols), "stop_time": stop_time, "step_size": step,
            "outputs": ["sensed_r_TN_N.x", "sensed_r_TN_N.y", "sensed_v_TN_N.x", "sensed_q_TN_w",
                        "sensed_omega_TN_T.x", "valid", "range_m", "off_boresight_deg", "samples"],
            "notes": ("Scenario (analytic geometry, as PdController's): target and chaser on a circular "
                      "equatorial orbit, the distance oscillating as 10 + 1.5 sin(2 pi t / 300 s) m, the "
                      "chaser's body x swinging 8 deg sin(2 pi t / 200 s) off the line of sight, the "
                      "target tumbling at 10 deg/s; default sensor parameters (seed 000 sec. IV.C.1 chi "
                      "reading, seed 1).  The outputs at t + h are the measurement of the state at t.")}


#: modelIdentifier -> scenario function (model description -> inputs, outputs, times, notes)
PROJECT_SCENARIOS: dict[str, Callable] = {
    "TargetBody": target_scenario,
    "ChaserBody": chaser_scenario,
    "PdController": controller_scenario,
    "PoseSensor": sensor_scenario,
}


def make_project_cross_check(fmu: Path | str, root: Path | str) -> Path:
    """Cross-check folder of a project FMU with its built-in scenario (:data:`PROJECT_SCENARIOS`).

    Raises
    ------
    CrossCheckError
        The FMU is not one of the project's, or its folder cannot be made (see
        :func:`make_cross_check`).
    """
    from fmpy import read_model_description
    md = read_model_description(str(fmu))
    name = md.coSimulation.modelIdentifier
    if name not in PROJECT_SCENARIOS:
        raise CrossCheckError(f"no cross-check scenario for {name}; known: {sorted(PROJECT_SCENARIOS)}")
    sc = PROJECT_SCENARIOS[name](md)
    return make_cross_check(fmu, root, input_csv=sc["signals"], start_time=0.0,
                            stop_time=sc["stop_time"], step_size=sc["step_size"],
                            outputs=sc["outputs"], notes=sc["notes"])


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(description="Write an FMI cross-check folder for an FMU.")
    parser.add_argument("fmu", type=Path)
    parser.add_argument("--root", type=Path, default=Path("fmus") / "cross-check")
    parser.add_argument("--input", type=Path, default=None, help="input CSV (time, inputs...)")
    parser.add_argument("--scenario", action="store_true",
                        help="use the built-in scenario of a project FMU (TargetBody, ChaserBody, "
                             "PdController) instead of --input and the times below")
    parser.add_argument("--start-time", type=float, default=None)
    parser.add_argument("--stop-time", type=float, default=None)
    parser.add_argument("--step-size", type=float, default=None)
    parser.add_argument("--rel-tol", type=float, default=None)
    args = parser.parse_args(argv)
    try:
        if args.scenario:
            folder = make_project_cross_check(args.fmu, args.root)
        else:
            folder = make_cross_check(args.fmu, args.root, args.input, args.start_time,
                                      args.stop_time, args.step_size, args.rel_tol)
    except CrossCheckError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    print(folder)
    return 0


if __name__ == "__main__":
    sys.exit(main())
