"""PD-controller FMU (src/controller_fmu/pd_controller.py) against the core it wraps.

The FMU only marshals variables, so its truth is the core ``eddybrake.guidance.Controller``
called directly with the same inputs (the core itself is tested against numpy/scipy truths in
tests/test_guidance.py).  Agreement is required bit for bit: the inputs travel as IEEE doubles
from a CSV written with ``repr`` through fmpy, ctypes and pythonfmu, and the communication
points are integers, so nothing may round.  Also checked: fmpy validate, FMU state
(get/set and serialisation with the delay line and the random generator in it), two instances
in one process, error statuses and messages, and the FMI overhead per step (printed).
"""
from __future__ import annotations

import dataclasses
import json
import math
import random
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from fmpy import calloc, extract, free, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2Real,
                       fmi2ValueReference)
from fmpy.util import read_csv
from fmpy.validation import validate_fmu

from eddybrake.guidance import Controller, ControllerParams, Sensed
from tools.fmu_build import build_fmu

REPO = Path(__file__).resolve().parents[1]
SCRIPT = REPO / "src" / "controller_fmu" / "pd_controller.py"
H = 1.0
N_STEPS = 60
DEG = 180.0 / math.pi



def _ssv_values(path):
    """{name: value} of an SSP 1.0 parameter set (Real as float, Integer as int)."""
    import xml.etree.ElementTree as ET
    ns = {"ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}
    values = {}
    for p in ET.parse(path).getroot().iterfind(".//ssv:Parameter", ns):
        real, integer = p.find("ssv:Real", ns), p.find("ssv:Integer", ns)
        values[p.get("name")] = float(real.get("value")) if real is not None else int(integer.get("value"))
    return values


#: the FMU's parameter start values: the Ariane-4 case, as ssp/ariane4's controller.ssv gives it
#: (docs/fmu_interface.md); the other parameters (eps_r_dot_mode, inaccuracy_mode) start at the
#: core's defaults
ARIANE4 = _ssv_values(REPO / "ssp" / "ariane4" / "resources" / "controller.ssv")
ARIANE4_CHASER = _ssv_values(REPO / "ssp" / "ariane4" / "resources" / "chaser.ssv")
#: the core's defaults (ControllerParams()) as FMU parameters: the paper's cosine law and times
_D = ControllerParams()
CORE_DEFAULTS = dict({n: getattr(_D, n) for n in ("tau_m1", "tau_m2", "tau_m3", "tau_m4", "tau_m5",
                                                  "desired_distance_m", "desired_angle_rad", "delay_s",
                                                  "chi_cm", "d_th_m", "seed")},
                     pointing_law=("cosine", "linear2d", "vector").index(_D.pointing_law))

# the chaser values fed as inputs in the geometry tests (not the FMU's start values)
MASS = 1500.0
INERTIA = {"xx": 2200.0, "yy": 2100.0, "zz": 1650.0, "xy": 35.0, "xz": -20.0, "yz": 12.0}
AXIS = (0.6, 0.0, 0.8)

VECTOR_INPUTS = ("r_TN_N", "v_TN_N", "omega_TN_T", "r_CN_N", "v_CN_N", "omega_CN_C", "coil_axis_C")
QUAT_INPUTS = ("q_TN", "q_CN")
REAL_OUTPUTS = ("eps_r", "eps_r_dot", "eps_theta", "eps_theta_dot", "pointing_angle_deg",
                "distance_m", "eps_a_deg", "eps_a_dot_deg_s", "omega_c_deg_s", "dv_sum_m_s",
                "dv_combined_m_s", "chi_1", "chi_2", "chi_3", "chi_4", "chi_5")
VECTOR_OUTPUTS = ("F_man_N", "T_man_C", "F1_N", "F2_N")
OUTPUTS = [f"{v}.{c}" for v in VECTOR_OUTPUTS for c in "xyz"] + list(REAL_OUTPUTS)


# ------------------------------------------------------------------------------ fixtures
@pytest.fixture(scope="module", autouse=True)
def _restore_sys_path():
    """pythonfmu prepends each instance's resources/ to sys.path; undo it for later files."""
    saved_path = list(sys.path)
    saved_modules = set(sys.modules)
    yield
    sys.path[:] = saved_path
    if "pd_controller" not in saved_modules:
        sys.modules.pop("pd_controller", None)


@pytest.fixture(scope="module")
def fmu(tmp_path_factory):
    out = tmp_path_factory.mktemp("controller_fmu")
    path = build_fmu(SCRIPT, out)
    return {"path": path, "dir": extract(str(path)), "md": read_model_description(str(path))}


class Slave:
    """An FMU2Slave with its own capturing logger (kept alive with the instance)."""

    def __init__(self, fmu, name="inst"):
        self.md = fmu["md"]
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.messages = []

        def logger(env, instance, status, category, message):
            self.messages.append((status, message.decode().replace("%%", "%")))

        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = fmi2CallbackLoggerTYPE(logger)
        self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=fmu["dir"],
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=name)
        self.fmu.instantiate(callbacks=self._callbacks, loggingOn=False)

    def set(self, values):
        reals = {k: v for k, v in values.items() if not isinstance(v, int) or isinstance(v, bool)}
        ints = {k: v for k, v in values.items() if isinstance(v, int) and not isinstance(v, bool)}
        if reals:
            self.fmu.setReal([self.vr[n] for n in reals], [float(v) for v in reals.values()])
        if ints:
            self.fmu.setInteger([self.vr[n] for n in ints], list(ints.values()))

    def get(self, names):
        return self.fmu.getReal([self.vr[n] for n in names])

    def init(self, values=None):
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        if values:
            self.set(values)
        self.fmu.exitInitializationMode()

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


# ------------------------------------------------------------------------------ geometry
def _unit_quat(w, x, y, z):
    n = math.sqrt(w * w + x * x + y * y + z * z)
    return (w / n, x / n, y / n, z / n)


def geometry(t):
    """FMI input values at time t [s]: a chaser-target geometry that changes over time.

    Target on a circular 800 km orbit; the chaser 8..12 m from it along a line of sight that
    turns out of the orbital plane; both attitudes and rates vary.  Velocities are the time
    derivatives of the positions (the controller does not check that, but it keeps eps_r_dot
    meaningful).
    """
    mu, R = 398600.44e9, 6378137.0 + 800e3
    n = math.sqrt(mu / R ** 3)
    r_t = (R * math.cos(n * t), R * math.sin(n * t), 50.0 * math.sin(0.01 * t))
    v_t = (-R * n * math.sin(n * t), R * n * math.cos(n * t), 0.5 * math.cos(0.01 * t))
    rho = 10.0 + 2.0 * math.sin(0.05 * t)
    rho_dot = 0.1 * math.cos(0.05 * t)
    a, b = 0.02 * t, 0.3 * math.sin(0.03 * t)
    a_dot, b_dot = 0.02, 0.009 * math.cos(0.03 * t)
    u = (math.cos(b) * math.cos(a), math.cos(b) * math.sin(a), math.sin(b))
    du = (-math.sin(b) * b_dot * math.cos(a) - math.cos(b) * math.sin(a) * a_dot,
          -math.sin(b) * b_dot * math.sin(a) + math.cos(b) * math.cos(a) * a_dot,
          math.cos(b) * b_dot)
    r_c = tuple(r_t[i] - rho * u[i] for i in range(3))
    v_c = tuple(v_t[i] - rho_dot * u[i] - rho * du[i] for i in range(3))
    q_c = _unit_quat(math.cos(0.01 * t), 0.1, 0.05 * math.sin(0.02 * t), 0.2 + 0.01 * t)
    q_t = _unit_quat(0.5, math.sin(0.04 * t), 0.3, math.cos(0.04 * t))
    w_c = (1e-3 * math.sin(0.1 * t), -2e-3, 5e-4 * math.cos(0.07 * t))
    w_t = (0.01, 0.05 * math.cos(0.01 * t), 0.02)
    values = {}
    for name, vec in (("r_TN_N", r_t), ("v_TN_N", v_t), ("omega_TN_T", w_t), ("r_CN_N", r_c),
                      ("v_CN_N", v_c), ("omega_CN_C", w_c), ("coil_axis_C", AXIS)):
        values.update({f"{name}.{c}": float(x) for c, x in zip("xyz", vec)})
    for name, q in (("q_TN", q_t), ("q_CN", q_c)):
        values.update({f"{name}_{c}": float(x) for c, x in zip("wxyz", q)})
    values["chaser_mass_kg"] = MASS
    values.update({f"chaser_inertia_C_{k}": v for k, v in INERTIA.items()})
    values["measurement_valid"] = 1.0          # the default: a valid measurement (no sensor FMU)
    return values


def sensed_from(values):
    vec = {n: tuple(values[f"{n}.{c}"] for c in "xyz") for n in VECTOR_INPUTS}
    quat = {n: tuple(values[f"{n}_{c}"] for c in "wxyz") for n in QUAT_INPUTS}
    return Sensed(vec["r_TN_N"], vec["v_TN_N"], vec["r_CN_N"], vec["v_CN_N"], quat["q_CN"],
                  vec["omega_CN_C"], quat["q_TN"], vec["omega_TN_T"])


def write_input_csv(path, n_steps=N_STEPS):
    """CSV with one row per communication point 0, 1, ..., n_steps (repr: exact round trip)."""
    rows = [geometry(float(k)) for k in range(n_steps + 1)]
    names = list(rows[0])
    lines = [",".join(["time"] + names)]
    lines += [",".join([repr(float(k))] + [repr(row[n]) for n in names])
              for k, row in enumerate(rows)]
    path.write_text("\n".join(lines) + "\n")
    return path, rows


FMI_PARAM_TO_CORE = {"pointing_law": ("cosine", "linear2d", "vector"),
                     "eps_r_dot_mode": ("derivative", "literal"),
                     "inaccuracy_mode": ("gains", "maneuvers")}


def core_params(fmi_params):
    """ControllerParams equal to the FMU's parameters (its start values, the Ariane-4 case,
    changed by ``fmi_params``) plus the chaser inputs of geometry()."""
    kwargs = {}
    for name, value in {**ARIANE4, **fmi_params}.items():
        kwargs[name] = FMI_PARAM_TO_CORE[name][value] if name in FMI_PARAM_TO_CORE else value
    i = INERTIA
    return ControllerParams(mass_kg=MASS, coil_axis_C=AXIS,
                            inertia_C=((i["xx"], i["xy"], i["xz"]), (i["xy"], i["yy"], i["yz"]),
                                       (i["xz"], i["yz"], i["zz"])), **kwargs)


def expected_outputs(out, values):
    """FMU output values implied by one core StepOutput and the inputs of its step."""
    f1, f2, tq = out.F_mc1_N, out.F_mc2_N, out.T_mc1_C
    r = [values[f"r_TN_N.{c}"] - values[f"r_CN_N.{c}"] for c in "xyz"]
    row = {}
    for name, vec in (("F_man_N", [f1[i] + f2[i] for i in range(3)]), ("T_man_C", tq),
                      ("F1_N", f1), ("F2_N", f2)):
        row.update({f"{name}.{c}": vec[i] for i, c in enumerate("xyz")})
    row.update(eps_r=out.eps_r, eps_r_dot=out.eps_r_dot, eps_theta=out.eps_theta,
               eps_theta_dot=out.eps_theta_dot, pointing_angle_deg=out.pointing_angle * DEG,
               distance_m=math.sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]),
               eps_a_deg=out.eps_a * DEG, eps_a_dot_deg_s=out.eps_a_dot_norm * DEG,
               omega_c_deg_s=out.omega_c * DEG, dv_sum_m_s=out.dv_printed,
               dv_combined_m_s=out.dv_combined)
    row.update({f"chi_{k + 1}": out.chi[k] for k in range(5)})
    return row


# ------------------------------------------------------------------------------ build + XML
def test_fmpy_validate_zero_problems_and_interface(fmu):
    assert validate_fmu(str(fmu["path"])) == []
    md = fmu["md"]
    assert md.coSimulation.modelIdentifier == "PdController"
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    by_name = {v.name: v for v in md.modelVariables}
    inputs = {v.name for v in md.modelVariables if v.causality == "input"}
    expected_inputs = ({f"{n}.{c}" for n in VECTOR_INPUTS for c in "xyz"}
                       | {f"{n}_{c}" for n in QUAT_INPUTS for c in "wxyz"}
                       | {"chaser_mass_kg"} | {f"chaser_inertia_C_{k}" for k in INERTIA}
                       | {"measurement_valid"})
    assert inputs == expected_inputs                      # docs/fmu_interface.md names
    assert float(by_name["measurement_valid"].start) == 1.0      # valid unless a sensor says not
    held_flags = {"measurement_held", "held_samples"}     # Integers: a master records Reals only
    assert {v.name for v in md.modelVariables if v.causality == "output"} == set(OUTPUTS) | held_flags
    assert {by_name[n].type for n in held_flags} == {"Integer"}
    params = {v.name: v for v in md.modelVariables if v.causality == "parameter"}
    assert set(params) == {"tau_m1", "tau_m2", "tau_m3", "tau_m4", "tau_m5",
                           "desired_distance_m", "desired_angle_rad", "delay_s", "chi_cm",
                           "seed", "pointing_law", "eps_r_dot_mode", "inaccuracy_mode",
                           "d_th_m"}
    units = {"F_man_N.x": "N", "T_man_C.z": "N.m", "F1_N.y": "N", "eps_r": "1",
             "pointing_angle_deg": "deg", "eps_a_dot_deg_s": "deg/s", "distance_m": "m",
             "dv_sum_m_s": "m/s", "r_TN_N.x": "m", "v_CN_N.z": "m/s", "omega_CN_C.y": "rad/s",
             "chaser_inertia_C_xy": "kg.m2", "chaser_mass_kg": "kg", "tau_m5": "s",
             "delay_s": "s", "q_TN_w": "1", "coil_axis_C.x": "1"}
    for name, unit in units.items():
        assert by_name[name].unit == unit, name
    for name in ("seed", "pointing_law", "eps_r_dot_mode", "inaccuracy_mode"):
        assert by_name[name].type == "Integer"
    assert (by_name["pointing_law"].min, by_name["pointing_law"].max) == ("0", "2")
    # the FMU's parameter start values are the Ariane-4 case (ssp/ariane4's controller.ssv),
    # which sets all but the two reading switches; those start at the core's defaults
    assert set(ARIANE4) == set(params) - {"eps_r_dot_mode", "inaccuracy_mode"}
    for name, value in ARIANE4.items():
        assert type(value)(params[name].start) == value, name
    d = ControllerParams()
    assert int(params["eps_r_dot_mode"].start) == ("derivative", "literal").index(d.eps_r_dot_mode)
    assert int(params["inaccuracy_mode"].start) == ("gains", "maneuvers").index(d.inaccuracy_mode)
    # the chaser inputs start at the case's chaser (what the chaser FMU publishes at t = 0)
    assert float(by_name["chaser_mass_kg"].start) == ARIANE4_CHASER["mass_kg"]
    for name in ("xx", "yy", "zz", "xy", "xz", "yz"):
        assert float(by_name[f"chaser_inertia_C_{name}"].start) == ARIANE4_CHASER[f"inertia_C_{name}"]
    for c in "xyz":
        assert float(by_name[f"coil_axis_C.{c}"].start) == ARIANE4_CHASER[f"coil_axis_C.{c}"]


def test_runs_alone_with_start_values(fmu):
    """Standalone: chaser 10 m radially below the target, coil on the line of sight, neither
    rotating.  The input start values are an equilibrium of the cosine law without inaccuracy:
    every maneuver and error output 0.  Under the start parameters (the Ariane-4 case: vector
    law, 2 s delay, chi_cm 0.01) the errors are 0 too, and the only maneuver is the torque about
    +z that turns the chaser with the line of sight (which turns at the orbital rate about +z of
    ECI = +z of C), executed after the delay."""
    result = simulate_fmu(str(fmu["path"]), stop_time=5.0, step_size=1.0, output=OUTPUTS,
                          start_values={"pointing_law": 0, "chi_cm": 0.0})
    assert len(result) == 6
    np.testing.assert_allclose(result["distance_m"], 10.0, rtol=1e-12)
    for name in OUTPUTS:
        if name != "distance_m":
            assert np.all(np.abs(result[name]) < 1e-9), name
    result = simulate_fmu(str(fmu["path"]), stop_time=5.0, step_size=1.0, output=OUTPUTS)
    np.testing.assert_allclose(result["distance_m"], 10.0, rtol=1e-12)
    torque_z = result["T_man_C.z"]
    delay = int(ARIANE4["delay_s"])
    assert np.all(torque_z[:delay + 1] == 0.0) and np.all(torque_z[delay + 1:] > 1e-3), torque_z
    for name in OUTPUTS:
        if name not in ("distance_m", "T_man_C.z", "dv_sum_m_s", "dv_combined_m_s") and not name.startswith("chi_"):
            assert np.all(np.abs(result[name]) < 1e-9), name


# ------------------------------------------------------------------------------ vs the core
CASES = {
    "ariane4": dict(),                  # the start values: the Ariane-4 case (vector law, delay 2 s)
    "cosine": dict(CORE_DEFAULTS),      # the core's defaults: the paper's cosine law, no delay
    "delay2": dict(delay_s=2.0),
    "delay1.5": dict(delay_s=1.5),
    "chi_seed_delay1.5": dict(delay_s=1.5, chi_cm=0.1, seed=7),
    "vector_literal_maneuvers_chi": dict(pointing_law=2, eps_r_dot_mode=1, inaccuracy_mode=1,
                                         chi_cm=0.2, seed=12345, delay_s=0.25,
                                         tau_m1=30.0, tau_m2=50.0, tau_m3=300.0, tau_m4=10.0,
                                         tau_m5=5.0),
    "linear2d_theta_d": dict(pointing_law=1, desired_angle_rad=0.2, desired_distance_m=9.0,
                             d_th_m=1.2, delay_s=3.0),
}


@pytest.mark.parametrize("case", list(CASES))
def test_simulate_fmu_with_input_csv_reproduces_core_bit_for_bit(fmu, tmp_path, case):
    params = CASES[case]
    csv, rows = write_input_csv(tmp_path / "in.csv")
    signals = read_csv(str(csv))
    result = simulate_fmu(str(fmu["path"]), start_values=params, input=signals, step_size=H,
                          output_interval=H, stop_time=N_STEPS * H, output=OUTPUTS)
    assert len(result) == N_STEPS + 1
    assert np.array_equal(result["time"], np.arange(N_STEPS + 1, dtype=float))

    controller = Controller(core_params(params))
    # t = 0: after initialization, maneuvers zero, errors from the initial inputs
    err, _ = controller.evaluate(sensed_from(rows[0]))
    assert all(result[f"{v}.{c}"][0] == 0.0 for v in VECTOR_OUTPUTS for c in "xyz")
    assert result["eps_r"][0] == err.eps_r and result["eps_theta_dot"][0] == err.eps_theta_dot
    assert result["pointing_angle_deg"][0] == err.pointing_angle * DEG
    assert result["distance_m"][0] == err.r_norm
    # after doStep(k, h): the maneuvers executed over [k, k+h] from the state sensed at k
    for k in range(N_STEPS):
        out = controller.step(k * H, H, sensed_from(rows[k]))
        expected = expected_outputs(out, rows[k])
        got = {name: result[name][k + 1] for name in OUTPUTS}
        assert got == expected, (case, k, {n: (got[n], expected[n]) for n in OUTPUTS
                                           if got[n] != expected[n]})
    merged = {**ARIANE4, **params}
    if merged["delay_s"] >= 1.5:              # the delay really delays: zero first, then not
        assert result["F_man_N.x"][1] == 0.0 and np.any(result["F_man_N.x"][-10:] != 0.0)
    if merged["chi_cm"] > 0.0:
        assert np.all(result["chi_1"][1:] != 0.0)


def test_gauss_seidel_same_step_feedthrough(fmu):
    """With delay 0 the maneuver after doStep(t, h) is the command of the inputs set at t."""
    exact = {"delay_s": 0.0, "chi_cm": 0.0}      # evaluate() gives the command without chi draws
    s = Slave(fmu)
    s.init(dict(geometry(0.0), **exact))
    controller = Controller(core_params(exact))
    for k in range(5):
        values = geometry(float(k))
        s.set(values)
        s.fmu.doStep(float(k), H)
        _, (f1, f2, tq) = controller.evaluate(sensed_from(values))
        assert s.get(["F_man_N.x", "F_man_N.y", "F_man_N.z"]) == [f1[i] + f2[i] for i in range(3)]
        assert s.get(["T_man_C.x", "T_man_C.y", "T_man_C.z"]) == list(tq)
    s.close()


def test_chaser_mass_inertia_axis_change_rebuilds_core_with_state(fmu):
    """A change of the chaser inputs acts on new commands; those in the delay line keep theirs."""
    new = {"chaser_mass_kg": 1300.0, "chaser_inertia_C_xx": 2400.0, "chaser_inertia_C_xy": -50.0,
           "coil_axis_C.x": 0.0, "coil_axis_C.y": 0.6, "coil_axis_C.z": 0.8}
    change_at = 6
    for delay in (0.0, 2.0):
        s = Slave(fmu, f"change_{delay}")
        params = {"delay_s": delay, "chi_cm": 0.0}   # evaluate() gives the command without chi draws
        s.init(params)
        old_ref = Controller(core_params(params))
        i = dict(INERTIA, xx=2400.0, xy=-50.0)
        new_params = dataclasses.replace(core_params(params), mass_kg=1300.0,
                                         coil_axis_C=(0.0, 0.6, 0.8),
                                         inertia_C=((i["xx"], i["xy"], i["xz"]),
                                                    (i["xy"], i["yy"], i["yz"]),
                                                    (i["xz"], i["yz"], i["zz"])))
        new_eval = Controller(new_params)
        names = [f"{v}.{c}" for v in ("F1_N", "F2_N", "T_man_C") for c in "xyz"]
        for k in range(change_at + 4):
            values = geometry(float(k))
            if k >= change_at:
                values.update(new)
            s.set(values)
            s.fmu.doStep(float(k), H)
            got = s.get(names)
            old_out = old_ref.step(float(k), H, sensed_from(values))
            old = list(old_out.F_mc1_N + old_out.F_mc2_N + old_out.T_mc1_C)
            if k < change_at + delay:          # computed (and delayed) with the old values
                assert got == old, (delay, k)
            else:                              # commanded after the change
                _, cmd = new_eval.evaluate(sensed_from(geometry(float(k - delay)) | new))
                assert got == list(cmd[0] + cmd[1] + cmd[2]), (delay, k)
                assert got != old
        s.close()


# ------------------------------------------------------------------------------ FMU state
STATE_PARAMS = {"delay_s": 1.5, "chi_cm": 0.2, "seed": 11, "tau_m2": 200.0}


def _drive(s, k0, n):
    log = []
    for k in range(k0, k0 + n):
        s.set(geometry(float(k)))
        s.fmu.doStep(float(k), H)
        log.append(tuple(s.get(OUTPUTS)))
    return log


def test_fmu_state_get_set_reproduces_delay_line_and_rng(fmu):
    s = Slave(fmu, "state")
    s.init(STATE_PARAMS | geometry(0.0))
    _drive(s, 0, 20)
    state = s.fmu.getFMUstate()
    first = _drive(s, 20, 20)
    s.fmu.setFMUstate(state)
    second = _drive(s, 20, 20)
    assert first == second
    s.fmu.setFMUstate(state)                 # a second restore of the same state
    assert _drive(s, 20, 5) == first[:5]
    s.fmu.freeFMUstate(state)
    s.close()
    # the same run through the core, to be sure the restored run is the right one
    controller = Controller(core_params(STATE_PARAMS))
    for k in range(40):
        out = controller.step(float(k), H, sensed_from(geometry(float(k))))
        if k >= 20:
            expected = expected_outputs(out, geometry(float(k)))
            assert first[k - 20] == tuple(expected[n] for n in OUTPUTS)


def test_fmu_state_serialization_into_fresh_instance(fmu):
    a = Slave(fmu, "a")
    a.init(STATE_PARAMS | geometry(0.0))
    _drive(a, 0, 17)
    state = a.fmu.getFMUstate()
    blob = a.fmu.serializeFMUstate(state)
    continuation = _drive(a, 17, 25)
    a.fmu.freeFMUstate(state)
    a.close()

    header, _, body = bytes(blob).partition(b"\n")   # the shim's header line "EBS1 ...", then
    assert header.startswith(b"EBS1 ")
    payload = json.loads(body.decode())               # pythonfmu's state as JSON
    model = payload["__fmu_common__"]["model"]
    # the next step [17, 18] needs the signal on [15.5, 16.5]: samples 15 and 16 only
    assert [t for t, _ in model["controller"][7][4]] == [15.0, 16.0]
    rng = random.Random(STATE_PARAMS["seed"])   # 5 draws (eq 46) per step, 17 steps
    for _ in range(5 * 17):
        rng.random()
    assert model["controller"][6][1] == list(rng.getstate()[1])

    b = Slave(fmu, "b")                       # default parameters: the state brings them
    b.init()
    restored = b.fmu.deSerializeFMUstate(blob)
    b.fmu.setFMUstate(restored)
    assert _drive(b, 17, 25) == continuation
    b.fmu.freeFMUstate(restored)
    b.close()

    other = Slave(fmu, "other_seed")          # the generator matters: another seed differs
    other.init(STATE_PARAMS | {"seed": 12} | geometry(0.0))
    _drive(other, 0, 17)
    assert _drive(other, 17, 25) != continuation
    other.close()


def test_two_instances_in_one_process_keep_their_parameters(fmu):
    p1 = {"delay_s": 2.0, "tau_m1": 15.0}
    p2 = {"delay_s": 0.5, "chi_cm": 0.3, "seed": 3, "pointing_law": 2}
    one, two = Slave(fmu, "one"), Slave(fmu, "two")
    one.init(p1 | geometry(0.0))
    two.init(p2 | geometry(0.0))
    c1, c2 = Controller(core_params(p1)), Controller(core_params(p2))
    for k in range(15):                       # interleaved
        values = geometry(float(k))
        for s, c in ((one, c1), (two, c2)):
            s.set(values)
            s.fmu.doStep(float(k), H)
            expected = expected_outputs(c.step(float(k), H, sensed_from(values)), values)
            assert s.get(OUTPUTS) == [expected[n] for n in OUTPUTS]
    assert one.get(["F_man_N.x"]) != two.get(["F_man_N.x"])
    one.close()
    two.close()


# ------------------------------------------------------------------------------ errors
BAD_AT_INIT = [
    ({"tau_m1": -1.0}, "parameter tau_m1 must be > 0 s, got -1.0"),
    ({"tau_m5": 0.0}, "parameter tau_m5 must be > 0 s, got 0.0"),
    ({"delay_s": -0.5}, "parameter delay_s must be >= 0 s, got -0.5"),
    ({"chi_cm": 0.7}, "parameter chi_cm must be in [0, 0.57735], got 0.7"),
    ({"desired_distance_m": math.nan}, "parameter desired_distance_m must be > 0 m, got nan"),
    ({"d_th_m": math.inf}, "parameter d_th_m must be > 0 m, got inf"),
    ({"pointing_law": 3}, "parameter pointing_law must be in [0, 2], got 3"),
    ({"eps_r_dot_mode": -1}, "parameter eps_r_dot_mode must be in [0, 1], got -1"),
    ({"pointing_law": 2, "desired_angle_rad": 2.0},
     "parameter desired_angle_rad must be in [0, pi/2] rad with pointing_law 'vector' (a cone "
     "half-angle), got 2.0"),
    ({"desired_angle_rad": 4.0}, "parameter desired_angle_rad must be in [-3.14159, 3.14159] rad"
                                 ", got 4.0"),
    ({"chaser_mass_kg": -1.0}, "input chaser_mass_kg must be > 0 kg, got -1.0"),
    ({"coil_axis_C.y": 1.0}, "input coil_axis_C must be a unit vector (|a| within 1e-06 of 1) "
                             "in chaser axes, got (1.0, 1.0, 0.0) with |a| = 1.4142135623730951"),
    ({"chaser_inertia_C_xy": 3000.0},
     "inputs chaser_inertia_C_xx, _yy, _zz, _xy, _xz, _yz must form a positive definite matrix "
     "[kg.m2], got xx=2128.0, yy=2128.0, zz=1631.0, xy=3000.0, xz=0.0, yz=0.0"),
    ({"q_CN_x": 0.1}, "inputs q_CN_w, q_CN_x, q_CN_y, q_CN_z must be a unit quaternion"),
    ({"r_TN_N.z": math.nan}, "input r_TN_N.z must be finite m, got nan"),
]


@pytest.mark.parametrize("values, message", BAD_AT_INIT, ids=[m[:40] for _, m in BAD_AT_INIT])
def test_bad_parameter_or_input_at_init_gives_fmi2error_with_message(fmu, values, message):
    """A bad parameter: fmi2Error from fmi2ExitInitializationMode.  A bad input given in
    Initialization Mode: from the first fmi2DoStep, where it is used (an engine may leave the
    inputs of a loop unset or zero at fmi2ExitInitializationMode)."""
    s = Slave(fmu, "bad")
    with pytest.raises(FMICallException) as info:
        if message.startswith("input"):
            s.init(values)
            s.fmu.doStep(0.0, H)
        else:
            s.init(values)
    assert info.value.status == 3                          # fmi2Error, not fmi2Fatal
    assert any(status == 3 and text.startswith(f"bad: {message}")
               for status, text in s.messages), s.messages
    assert s.fmu.getInteger([0]) == [3]                    # alive, in the error state
    with pytest.raises(FMICallException) as info:
        s.fmu.doStep(0.0, H)
    assert info.value.status == 3
    s.fmu.reset()                                          # a fresh slave runs
    s.init()
    s.fmu.doStep(0.0, H)
    s.close()


BAD_IN_RUN = [
    ({"r_CN_N.y": math.nan}, "input r_CN_N.y must be finite m, got nan"),
    ({"omega_TN_T.x": math.inf}, "input omega_TN_T.x must be finite rad/s, got inf"),
    ({"coil_axis_C.x": 0.9}, "input coil_axis_C must be a unit vector"),
    ({"chaser_inertia_C_zz": -5.0}, "input chaser_inertia_C_zz must be > 0 kg.m2, got -5.0"),
    ({"chaser_inertia_C_yz": 2000.0}, "inputs chaser_inertia_C_xx, _yy, _zz, _xy, _xz, _yz "
                                      "must form a positive definite matrix"),
    ({"q_TN_w": 2.0}, "inputs q_TN_w, q_TN_x, q_TN_y, q_TN_z must be a unit quaternion"),
    ({"r_CN_N.x": None}, "doStep at t=5.0 s: ValueError: sensed relative position r_TN_N - "
                         "r_CN_N must be non-zero, got 0 m"),
]


@pytest.mark.parametrize("values, message", BAD_IN_RUN, ids=[m[:40] for _, m in BAD_IN_RUN])
def test_bad_input_during_run_gives_fmi2error_and_state_restore_recovers(fmu, values, message):
    s = Slave(fmu, "run")
    s.init({"delay_s": 1.0} | geometry(0.0))
    for k in range(5):
        s.set(geometry(float(k)))
        s.fmu.doStep(float(k), H)
    good = s.fmu.getFMUstate()
    before = s.get(OUTPUTS)
    bad = geometry(5.0)
    if values == {"r_CN_N.x": None}:           # chaser on the target COG
        values = {f"r_CN_N.{c}": bad[f"r_TN_N.{c}"] for c in "xyz"}
    s.set(bad | values)
    with pytest.raises(FMICallException) as info:
        s.fmu.doStep(5.0, H)
    assert info.value.status == 3
    assert any(status == 3 and text.startswith(f"run: {message}")
               for status, text in s.messages), s.messages
    assert s.get(OUTPUTS) == before                     # outputs untouched, instance alive
    s.fmu.setFMUstate(good)                             # back to the last good state
    s.set(geometry(5.0))
    s.fmu.doStep(5.0, H)
    ref = Controller(core_params({"delay_s": 1.0}))
    for k in range(6):
        out = ref.step(float(k), H, sensed_from(geometry(float(k))))
    expected = expected_outputs(out, geometry(5.0))
    assert s.get(OUTPUTS) == [expected[n] for n in OUTPUTS]
    s.fmu.freeFMUstate(good)
    s.close()


def test_time_going_back_is_an_error_not_a_crash(fmu):
    s = Slave(fmu, "back")
    s.init(geometry(0.0))
    s.fmu.doStep(0.0, H)
    s.fmu.doStep(1.0, H)
    with pytest.raises(FMICallException) as info:
        s.fmu.doStep(0.5, H)
    assert info.value.status == 3
    assert any("t must be >= 2.0 s (end of the previous step), got 0.5" in text
               for _, text in s.messages)
    s.close()


# ------------------------------------------------------------------------------ performance
def _best_us(function, n, repeats=5):
    best = math.inf
    for r in range(repeats):
        t0 = time.perf_counter()
        function(r, n)
        best = min(best, time.perf_counter() - t0)
    return best / n * 1e6


def test_fmi_overhead_per_step(fmu):
    """us per step: fmpy FMU2Slave with batched setReal/getReal of all inputs/outputs vs the
    core's Controller.step alone (printed; see docs/controller_fmu.md for the breakdown)."""
    s = Slave(fmu, "bench")
    s.init(geometry(0.0))
    md = fmu["md"]
    vin = [v.valueReference for v in md.modelVariables if v.causality == "input"]
    vout = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    name_of = {v.valueReference: v.name for v in md.modelVariables}
    values = geometry(0.0)
    x_in = [values[name_of[vr]] for vr in vin]
    n = 2000
    clock = [0.0]

    def fmpy_loop(r, n):
        t = clock[0]
        for i in range(n):
            s.fmu.setReal(vin, x_in)
            s.fmu.doStep(t, H)
            s.fmu.getReal(vout)
            t += H
        clock[0] = t

    # the same with preallocated ctypes buffers (what the orchestrator's master does)
    component = s.fmu.component
    dll = s.fmu.dll                # ctypes functions, without fmpy's Python wrapper
    set_real, get_real, do_step = dll.fmi2SetReal, dll.fmi2GetReal, dll.fmi2DoStep
    vr_in = (fmi2ValueReference * len(vin))(*vin)
    vr_out = (fmi2ValueReference * len(vout))(*vout)
    buf_in = (fmi2Real * len(vin))(*x_in)
    buf_out = (fmi2Real * len(vout))()

    def raw_loop(r, n):
        t = clock[0]
        status = 0
        for i in range(n):
            status |= set_real(component, vr_in, len(vin), buf_in)
            status |= do_step(component, t, H, 1)
            status |= get_real(component, vr_out, len(vout), buf_out)
            t += H
        clock[0] = t
        assert status == 0

    fmpy_us = _best_us(fmpy_loop, n)
    raw_us = _best_us(raw_loop, n)
    s.close()

    controller = Controller(core_params({}))
    sensed = sensed_from(values)

    def core_loop(r, n):
        t = clock[0]
        for i in range(n):
            controller.step(t, H, sensed)
            t += H
        clock[0] = t

    core_us = _best_us(core_loop, n)
    print(f"\ncontroller FMU, {len(vin)} inputs / {len(vout)} outputs per step: "
          f"fmpy setReal+doStep+getReal {fmpy_us:.1f} us, preallocated ctypes {raw_us:.1f} us, "
          f"Controller.step alone {core_us:.1f} us; FMI layer adds {fmpy_us - core_us:.1f} us "
          f"(fmpy) / {raw_us - core_us:.1f} us (ctypes), ratio {fmpy_us / core_us:.2f} / "
          f"{raw_us / core_us:.2f}")
    assert raw_us < fmpy_us * 1.2 and fmpy_us < 2000.0   # loose guards against pathologies only
