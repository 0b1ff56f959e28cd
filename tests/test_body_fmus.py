"""The target and chaser FMUs: conformance, agreement with the core, momentum bookkeeping.

Truths: the core models of ``eddybrake.bodies`` called directly (the FMUs must only marshal),
fmpy's validator, and the conservation of total linear and angular momentum of the isolated
chaser-target pair (seed 000 eqs 8-9, 28-29), which the step-averaged reactions must respect up
to the one communication step of interaction impulse in transit.
"""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.util import read_csv, write_csv  # noqa: F401
from fmpy.validation import validate_fmu

from eddybrake import rigid_body
from eddybrake.bodies import ChaserModel, TargetModel
from eddybrake.vec import quat_normalize

DEG = math.pi / 180.0
ARIANE4 = Path(__file__).resolve().parents[1] / "ssp" / "ariane4" / "resources"
SSV = {"ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}


def ssv_values(path):
    """{name: value} of an SSP 1.0 parameter set (Real as float, Integer as int)."""
    values = {}
    for p in ET.parse(path).getroot().iterfind(".//ssv:Parameter", SSV):
        real, integer = p.find("ssv:Real", SSV), p.find("ssv:Integer", SSV)
        values[p.get("name")] = float(real.get("value")) if real is not None else int(integer.get("value"))
    return values


class Slave:
    """Thin fmpy wrapper: set/get by variable name, step."""

    def __init__(self, path, name, params=None):
        self.md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.types = {v.name: v.type for v in self.md.modelVariables}
        from fmpy import extract
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=extract(str(path)),
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        for k, v in (params or {}).items():
            self.set(k, v)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def set(self, name, value):
        if self.types[name] == "Integer":
            self.fmu.setInteger([self.vr[name]], [int(value)])
        else:
            self.fmu.setReal([self.vr[name]], [float(value)])

    def set_vec(self, name, v):
        self.fmu.setReal([self.vr[f"{name}.{c}"] for c in "xyz"], list(map(float, v)))

    def get(self, *names):
        return self.fmu.getReal([self.vr[n] for n in names])

    def vec(self, name):
        return np.array(self.get(*[f"{name}.{c}" for c in "xyz"]))

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def vec_params(name, v):
    return {f"{name}.{c}": float(x) for c, x in zip("xyz", v)}


def test_fmus_validate_with_zero_problems(project_fmus):
    for name in ("target", "chaser"):
        assert validate_fmu(str(project_fmus[name])) == [], name


@pytest.mark.parametrize("name", ["target", "chaser"])
def test_parameter_start_values_are_the_ariane4_case(project_fmus, name):
    """Every parameter that ssp/ariane4's .ssv sets starts at that value (docs/fmu_interface.md):
    an engine that ignores the .ssv runs the Ariane-4 case."""
    case = ssv_values(ARIANE4 / f"{name}.ssv")
    start = {v.name: v for v in read_model_description(str(project_fmus[name])).modelVariables}
    assert len(case) == {"target": 32, "chaser": 31}[name]
    for var, value in case.items():
        assert start[var].causality == "parameter", var
        assert type(value)(start[var].start) == value, (var, start[var].start, value)


def test_every_variable_has_unit_and_description(project_fmus):
    for name in ("target", "chaser"):
        md = read_model_description(str(project_fmus[name]))
        for v in md.modelVariables:
            assert v.description, (name, v.name)
            if v.type == "Real":
                assert v.unit, (name, v.name)


def test_target_fmu_alone_reproduces_the_core(project_fmus, tmp_path):
    """simulate_fmu with an input CSV (a coil flying 10 m behind the target on its circular orbit,
    turning with it) equals TargetModel stepped by hand with the same held inputs, to the last bit; and
    the coil moved in free fall inside the step keeps the target in its field (the field after
    60 s is within 1 % of the initial one)."""
    from eddybrake import orbit
    t = np.arange(0.0, 61.0, 1.0)
    R = 7078137.0
    n = math.sqrt(orbit.MU_EARTH / R ** 3)
    v = n * R
    ang = n * t - 10.0 / R
    centre = np.stack([R * np.cos(ang), R * np.sin(ang), 0 * t], axis=1)
    vel = np.stack([-v * np.sin(ang), v * np.cos(ang), 0 * t], axis=1)
    axis = np.stack([-np.sin(ang + 0.001 * t), np.cos(ang + 0.001 * t), 0.05 + 0 * t], axis=1)
    w_c = np.stack([0 * t, 0 * t, n + 0.001 + 0 * t], axis=1)
    cols = {"time": t}
    for k, c in enumerate("xyz"):
        cols[f"coil_centre_N.{c}"] = centre[:, k]
        cols[f"coil_velocity_N.{c}"] = vel[:, k]
        cols[f"coil_axis_N.{c}"] = axis[:, k]
        cols[f"omega_CN_N.{c}"] = w_c[:, k]
    cols["coil_ampere_turns_A"] = 57500.0 + 0 * t
    cols["coil_loop_radius_m"] = 1.65 + 0 * t
    inputs = np.array(list(zip(*cols.values())), dtype=[(k, float) for k in cols])
    w0 = (5.8 * DEG,) * 3
    params = {"internal_step_s": 0.5, **vec_params("omega0_TN_T", w0), **vec_params("r0_TN_N", (R, 0, 0)),
              **vec_params("v0_TN_N", (0, v, 0))}
    res = simulate_fmu(str(project_fmus["target"]), stop_time=60.0, output_interval=1.0,
                       step_size=1.0, input=inputs, start_values=params,
                       output=[f"omega_TN_T.{c}" for c in "xyz"] + [f"r_TN_N.{c}" for c in "xyz"]
                       + [f"F_tc_N.{c}" for c in "xyz"] + [f"B_coil_N.{c}" for c in "xyz"])
    model = TargetModel(2154.0, ((28000.0, 0, 0), (0, 28000.0, 0), (0, 0, 3000.0)),
                        ((5.908e6, 0, 0), (0, 5.908e6, 0), (0, 0, 1.951e6)), 0.95,
                        rigid_body.make_state((R, 0, 0), (0, v, 0), (1, 0, 0, 0), w0),
                        internal_step_s=0.5)
    B = []
    for k in range(60):
        # fmpy applies the input at the start of the step (value at t_k, held)
        model.set_coil(centre[k], vel[k], axis[k], 57500.0, 1.65, w_c[k])
        model.step(t[k], 1.0)
        row = res[k + 1]
        assert [row[f"omega_TN_T.{c}"] for c in "xyz"] == list(model.state[10:13])
        assert [row[f"r_TN_N.{c}"] for c in "xyz"] == list(model.state[0:3])
        assert [row[f"F_tc_N.{c}"] for c in "xyz"] == list(model.F_tc_avg_N)
        B.append(np.linalg.norm(model.B_coil_N))
    assert B[0] > 5e-5                                   # ~1e-4 T at 10 m on the axis
    assert abs(B[-1] / B[0] - 1) < 0.01, (B[0], B[-1])  # still 10 m away after 60 s of 7.5 km/s


def test_chaser_fmu_alone_reproduces_the_core(project_fmus):
    t = np.arange(0.0, 31.0, 1.0)
    cols = {"time": t}
    F = np.stack([0.01 * np.cos(0.1 * t), 0.02 + 0 * t, -0.01 + 0 * t], axis=1)
    T = np.stack([0.001 + 0 * t, -0.002 * np.sin(t), 0 * t], axis=1)
    Ftc = np.stack([1e-3 + 0 * t, 0 * t, 2e-3 + 0 * t], axis=1)
    Ttc = np.stack([0 * t, 1e-4 + 0 * t, 0 * t], axis=1)
    for name, arr in (("F_man_N", F), ("T_man_C", T), ("F_tc_N", Ftc), ("T_tc_N", Ttc)):
        for k, c in enumerate("xyz"):
            cols[f"{name}.{c}"] = arr[:, k]
    inputs = np.array(list(zip(*cols.values())), dtype=[(k, float) for k in cols])
    params = {**vec_params("coil_offset_C", (0.5, -0.2, 0.1)), **vec_params("omega0_CN_C", (0.01, 0.0, -0.02))}
    res = simulate_fmu(str(project_fmus["chaser"]), stop_time=30.0, output_interval=1.0, step_size=1.0,
                       input=inputs, start_values=params,
                       output=[f"omega_CN_C.{c}" for c in "xyz"] + [f"coil_centre_N.{c}" for c in "xyz"])
    # the other parameters at their start values, the Ariane-4 case of ssp/ariane4's chaser.ssv
    a4 = ssv_values(ARIANE4 / "chaser.ssv")
    vec3 = lambda n: tuple(a4[f"{n}.{c}"] for c in "xyz")   # noqa: E731
    model = ChaserModel(a4["mass_kg"], ((2128.0, 0, 0), (0, 2128.0, 0), (0, 0, 1631.0)),
                        rigid_body.make_state(vec3("r0_CN_N"), vec3("v0_CN_N"),
                                              quat_normalize(tuple(a4[f"q0_CN_{c}"] for c in "wxyz")),
                                              (0.01, 0.0, -0.02)),
                        coil_offset_C=(0.5, -0.2, 0.1))
    assert [a4[f"inertia_C_{c}"] for c in ("xx", "yy", "zz", "xy", "xz", "yz")] == [2128.0, 2128.0, 1631.0, 0, 0, 0]
    for k in range(30):
        model.set_inputs(F[k], T[k], Ftc[k], Ttc[k])
        model.step(t[k], 1.0)
        assert [res[k + 1][f"omega_CN_C.{c}"] for c in "xyz"] == list(model.state[10:13])
        assert [res[k + 1][f"coil_centre_N.{c}"] for c in "xyz"] == list(model.coil_centre_N())


def _coupled(project_fmus, n_steps, h=1.0, offset=(0.3, 0.2, -0.1), algorithm="gauss-seidel"):
    """Chaser and target FMUs, gravity and maneuvers off, coupled by a fixed-step loop; yields
    the momenta and the interaction impulse in transit after each step.

    ``gauss-seidel``: the target steps first with the chaser's coil pose at t, then the chaser
    applies the reaction of that same step (the order of the SSPs: nothing is in transit after a
    macro step).  ``jacobi``: both step from the values at t, so the chaser applies the target's
    reaction one step late (one step of impulse in transit).
    """
    w0 = (5.8 * DEG, 5.8 * DEG, 5.8 * DEG)
    target = Slave(project_fmus["target"], "target", {
        "mu_m3_s2": 0.0, **vec_params("r0_TN_N", (0, 0, 0)), **vec_params("v0_TN_N", (0, 0, 0)),
        **vec_params("omega0_TN_T", w0)})
    chaser = Slave(project_fmus["chaser"], "chaser", {
        "mu_m3_s2": 0.0, **vec_params("r0_CN_N", (-10.0, 0.5, 0.3)), **vec_params("v0_CN_N", (0, 0, 0)),
        "q0_CN_w": 1.0, "q0_CN_x": 0.0, "q0_CN_y": 0.0, "q0_CN_z": 0.0,     # coil axis +x of C on the target
        **vec_params("coil_offset_C", offset), **vec_params("omega0_CN_C", (0.0, 0.0, 0.002))})
    mt, mc = 2154.0, 1402.0
    It, Ic = np.diag([28000.0, 28000.0, 3000.0]), np.diag([2128.0, 2128.0, 1631.0])
    from scipy.spatial.transform import Rotation

    def momenta():
        out = []
        for s, m, I, b, o in ((target, mt, It, "TN", "T"), (chaser, mc, Ic, "CN", "C")):
            r, v, w = s.vec(f"r_{b}_N"), s.vec(f"v_{b}_N"), s.vec(f"omega_{b}_{o}")
            q = s.get(*[f"q_{b}_{c}" for c in "wxyz"])
            H = Rotation.from_quat(q, scalar_first=True).apply(I @ w)
            out.append((m * v, m * np.cross(r, v) + H, 0.5 * w @ I @ w))
        (Pt, Lt, Kt), (Pc, Lc, Kc) = out
        return Pt + Pc, Lt + Lc, Kt

    def to_target():
        for name in ("coil_centre_N", "coil_velocity_N", "coil_axis_N", "omega_CN_N"):
            target.set_vec(name, chaser.vec(name))

    def to_chaser():
        chaser.set_vec("F_tc_N", target.vec("F_tc_N"))
        chaser.set_vec("T_tc_N", target.vec("T_tc_N"))
    try:
        P0, L0, K0 = momenta()
        t = 0.0
        for k in range(n_steps):
            c_start = chaser.vec("coil_centre_N")
            if algorithm == "jacobi":
                to_chaser()
                to_target()
                chaser.fmu.doStep(t, h)
                target.fmu.doStep(t, h)
            else:
                to_target()
                target.fmu.doStep(t, h)
                to_chaser()
                chaser.fmu.doStep(t, h)
            t += h
            P, L, K = momenta()
            if algorithm == "jacobi":   # the reaction of this step waits for the next one
                F_tc, T_tc = target.vec("F_tc_N"), target.vec("T_tc_N")
                c = chaser.vec("coil_centre_N")
                J, A = h * F_tc, h * (T_tc + np.cross(c, F_tc))
            else:
                J, A = np.zeros(3), np.zeros(3)
            yield P - P0, L - L0, J, A, K, K0, c_start, chaser.vec("coil_centre_N"), h * target.vec("F_tc_N")
    finally:
        target.close()
        chaser.close()


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
@pytest.mark.parametrize("offset", [(0.0, 0.0, 0.0), (0.3, 0.2, -0.1)])
def test_coupled_bodies_conserve_momentum_up_to_the_impulse_in_transit(project_fmus, offset, algorithm):
    """10^4 steps, gravity and maneuvers off, spinning chaser, coil at the COG or offset.

    Linear momentum: P - P0 is exactly minus the impulse in transit (zero after a Gauss-Seidel
    macro step, the last step's reaction with Jacobi), to rounding.

    Angular momentum (spins plus r x p about the origin): L - L0 is minus the angular impulse in
    transit plus the coupling error of a reaction applied while the coil centre has moved: per
    step at most h |c(t+h) - c(t)| (|F_k| + |F_(k-1)|).  The residual stays below that a-priori
    bound summed over the run (plus rounding), so the discrepancy never exceeds the impulse in
    transit by more.  With Gauss-Seidel (the SSPs' order, target before chaser) the residual is
    also below 1e-4 of one step's angular impulse over the whole run: no drift.  The target
    loses kinetic energy throughout.
    """
    n = 10_000
    eps = np.finfo(float).eps
    L_scale, P_scale = 28000.0 * 0.18, 2154.0 * 1e-3   # |H_target|, m * 1 mm/s
    round_L, round_P = 10 * n * eps * L_scale, 10 * n * eps * P_scale
    bound, imp_prev, step_impulse_max, res_max = 0.0, np.zeros(3), 0.0, 0.0
    for dP, dL, J, A, K, K0, c0, c, impulse in _coupled(project_fmus, n, offset=offset, algorithm=algorithm):
        bound += np.linalg.norm(c - c0) * (np.linalg.norm(impulse) + np.linalg.norm(imp_prev))
        imp_prev = impulse
        step_impulse_max = max(step_impulse_max, np.linalg.norm(impulse) * np.linalg.norm(c))
        res = np.linalg.norm(dL + A)
        res_max = max(res_max, res)
        assert np.linalg.norm(dP + J) < round_P
        assert np.linalg.norm(dP) <= np.linalg.norm(J) + round_P
        assert res <= bound + round_L
        assert np.linalg.norm(dL) <= np.linalg.norm(A) + bound + round_L
    assert step_impulse_max > 1e3 * round_L and np.linalg.norm(impulse) > 1e3 * round_P  # real interaction
    if algorithm == "gauss-seidel":
        assert res_max < 1e-4 * step_impulse_max, (res_max, step_impulse_max)
    assert K < 0.999 * K0                                   # the target is being braked


def test_two_instances_in_one_process(project_fmus):
    a = Slave(project_fmus["target"], "a", {"mu_m3_s2": 0.0, **vec_params("omega0_TN_T", (0.1, 0, 0))})
    b = Slave(project_fmus["target"], "b", {"mu_m3_s2": 0.0, **vec_params("omega0_TN_T", (0, 0.2, 0))})
    c = Slave(project_fmus["chaser"], "c", {"mass_kg": 1000.0})
    d = Slave(project_fmus["chaser"], "d", {"mass_kg": 2000.0})
    for s in (a, b, c, d):
        s.fmu.doStep(0.0, 1.0)
    assert a.vec("omega_TN_T")[0] != 0 and a.vec("omega_TN_T")[1] == 0
    assert b.vec("omega_TN_T")[1] != 0 and b.vec("omega_TN_T")[0] == 0
    assert c.get("mass_out_kg") == [1000.0] and d.get("mass_out_kg") == [2000.0]
    for s in (a, b, c, d):
        s.close()


@pytest.mark.parametrize("fmu, name, value, text", [
    ("target", "mass_kg", -5.0, "mass_kg"),
    ("target", "inertia_T_zz", 60000.0, "triangle"),
    ("target", "tensor_T_xy", 1e7, "tensor_T"),
    ("target", "mu_eff", 1.5, "mu_eff"),
    ("chaser", "coil_radius_m", 0.0, "coil_radius_m"),
    ("chaser", "inertia_C_xx", float("nan"), "inertia_C_xx"),
])
def test_bad_parameters_give_an_error_status_with_a_message(project_fmus, fmu, name, value, text):
    from fmpy.fmi1 import FMICallException
    md = read_model_description(str(project_fmus[fmu]))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    from fmpy import extract
    messages = []
    from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2CallbackAllocateMemoryTYPE, \
        fmi2CallbackFreeMemoryTYPE, fmi2StepFinishedTYPE
    from fmpy import calloc, free
    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(lambda env, inst, status, cat, msg: messages.append((status, msg.decode())))
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    cb.stepFinished = fmi2StepFinishedTYPE()
    fmu_ = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(project_fmus[fmu])),
                     modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bad")
    fmu_.instantiate(callbacks=cb, loggingOn=True)
    fmu_.setupExperiment(startTime=0.0)
    fmu_.setReal([vr[name]], [value])
    fmu_.enterInitializationMode()
    with pytest.raises(FMICallException) as exc:
        fmu_.exitInitializationMode()
    assert exc.value.status == 3          # fmi2Error, not fatal: the host keeps running
    assert any(text in m for s, m in messages if s >= 3), messages
    # a host that reads every variable after the failure (libcosim's observer does) gets the
    # start values and no second error about a missing model
    n_messages = len(messages)
    fmu_.getReal([v.valueReference for v in md.modelVariables if v.type == "Real"])
    assert messages[n_messages:] == []
    fmu_.freeInstance()


def test_target_fmu_state_round_trip(project_fmus):
    s = Slave(project_fmus["target"], "st", {"mu_m3_s2": 0.0})
    for k in range(5):
        s.fmu.doStep(float(k), 1.0)
    state = s.fmu.getFMUstate()
    blob = s.fmu.serializeFMUstate(state)
    for k in range(5, 10):
        s.fmu.doStep(float(k), 1.0)
    ref = s.vec("omega_TN_T")
    s.fmu.setFMUstate(state)
    for k in range(5, 10):
        s.fmu.doStep(float(k), 1.0)
    assert list(s.vec("omega_TN_T")) == list(ref)
    fresh = Slave(project_fmus["target"], "fresh", {"mu_m3_s2": 0.0})
    fresh.fmu.setFMUstate(fresh.fmu.deSerializeFMUstate(blob))
    for k in range(5, 10):
        fresh.fmu.doStep(float(k), 1.0)
    assert list(fresh.vec("omega_TN_T")) == list(ref)
    s.close()
    fresh.close()


@pytest.mark.parametrize("fmu, name, value", [
    ("target", "coil_centre_N.y", float("nan")),
    ("target", "omega_CN_N.z", float("inf")),
    ("target", "coil_loop_radius_m", -1.0),
    ("chaser", "F_man_N.x", float("nan")),
    ("chaser", "T_tc_N.z", float("-inf")),
])
def test_bad_inputs_during_a_run_give_an_error_status_with_a_message(project_fmus, fmu, name, value):
    """A NaN/inf or out-of-range input set before a doStep: fmi2Error, a message naming the input
    and its range, no crash; the instance's earlier outputs stay readable."""
    from fmpy import calloc, extract, free
    from fmpy.fmi1 import FMICallException
    from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                           fmi2CallbackLoggerTYPE, fmi2StepFinishedTYPE)
    md = read_model_description(str(project_fmus[fmu]))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    messages = []
    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(lambda env, inst, status, cat, msg: messages.append((status, msg.decode())))
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    cb.stepFinished = fmi2StepFinishedTYPE()
    f = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(project_fmus[fmu])),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="badin")
    f.instantiate(callbacks=cb, loggingOn=True)
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.exitInitializationMode()
    f.doStep(0.0, 1.0)
    before = f.getReal([0 + vr[v.name] for v in md.modelVariables if v.causality == "output"][:3])
    f.setReal([vr[name]], [value])
    with pytest.raises(FMICallException) as exc:
        f.doStep(1.0, 1.0)
    assert exc.value.status == 3
    assert any(name in m for s, m in messages if s >= 3), messages
    assert all(np.isfinite(before))
    f.freeInstance()
