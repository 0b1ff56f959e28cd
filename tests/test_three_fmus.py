"""The three project FMUs together in one process, and two instances of each alive at once.

The FMUs are loaded with fmpy's ``FMU2Slave`` and connected by hand (the connection table of
``docs/fmu_interface.md``, no orchestrator, no SSP) in the Gauss-Seidel order controller ->
target -> chaser, for a short run of the Ariane-4 case (seed 000 sec. V.A): the H10 stage on a
700 km circular equatorial orbit tumbling at (5.8, 5.8, 5.8) deg/s, the Agora chaser 10 m
behind it with the coil axis on the line of sight (initial geometry of ``ssp/make_cases.py``).

Truths (none is a number copied from our output):

* the controller's job: the distance stays within 1 % of the desired 10 m for 600 s;
* eddy braking dissipates: the target's |omega| and its rotational energy decrease;
* Delta-V bookkeeping: the controller's ``dv_sum_m_s`` / ``dv_combined_m_s`` equal a hand
  integration of its executed-force outputs, sum_k h (|F1_k| + |F2_k|) / m_c (and |F_man_k|)
  plus the torque term h |T_k| / (d_th m_c) of seed 000 eq (42), to 1e-9 relative (the
  maneuvers are piecewise constant over the 1 s steps because the 2 s delay is a whole number
  of steps, so the sum is the exact integral);
* independence: two complete systems (six instances) stepped interleaved give, each, bit for
  bit the results of the same system run alone, and the two results differ.
"""
from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

REPO = Path(__file__).resolve().parents[1]
H = 1.0
N_STEPS = 600
ORDER = ("controller", "target", "chaser")


def _vec(name):
    return [f"{name}.{c}" for c in "xyz"]


def _quat(name):
    return [f"{name}_{c}" for c in "wxyz"]


_INERTIA = ("xx", "yy", "zz", "xy", "xz", "yz")

#: (from, variable, to, variable): the table of docs/fmu_interface.md, written out by hand.
CONNECTIONS = (
    [("chaser", v, "target", v) for base in ("coil_centre_N", "coil_velocity_N", "coil_axis_N")
     for v in _vec(base)]
    + [("chaser", "coil_ampere_turns_A", "target", "coil_ampere_turns_A"),
       ("chaser", "coil_loop_radius_m", "target", "coil_loop_radius_m")]
    + [("chaser", v, "target", v) for v in _vec("omega_CN_N")]
    + [("target", v, "chaser", v) for base in ("F_tc_N", "T_tc_N") for v in _vec(base)]
    + [("target", v, "controller", v) for base in ("r_TN_N", "v_TN_N", "omega_TN_T")
       for v in _vec(base)]
    + [("target", v, "controller", v) for v in _quat("q_TN")]
    + [("chaser", v, "controller", v) for base in ("r_CN_N", "v_CN_N", "omega_CN_C")
       for v in _vec(base)]
    + [("chaser", v, "controller", v) for v in _quat("q_CN")]
    + [("chaser", "mass_out_kg", "controller", "chaser_mass_kg")]
    + [("chaser", f"inertia_out_C_{c}", "controller", f"chaser_inertia_C_{c}") for c in _INERTIA]
    + [("chaser", f"coil_axis_out_C.{c}", "controller", f"coil_axis_C.{c}") for c in "xyz"]
    + [("controller", v, "chaser", v) for base in ("F_man_N", "T_man_C") for v in _vec(base)]
)

#: outputs read every step besides the connected ones
WATCHED = {"target": ["omega_norm_deg_s", "K_J"] + _vec("T_eddy_T"),
           "chaser": [],
           "controller": ["distance_m", "dv_sum_m_s", "dv_combined_m_s"] + _vec("F1_N")
           + _vec("F2_N")}


def _make_cases():
    spec = importlib.util.spec_from_file_location("eddybrake_make_cases", REPO / "ssp" / "make_cases.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module", autouse=True)
def _restore_sys_path():
    """pythonfmu prepends each instance's resources/ to sys.path; undo it for later files."""
    saved = list(sys.path)
    yield
    sys.path[:] = saved


def ariane4_parameters(omega0_deg_s=(5.8, 5.8, 5.8)):
    """Start values of the Ariane-4 case, computed as ssp/make_cases.py does."""
    mc = _make_cases()
    case = mc.resolve("ariane4")
    tg = case["target"]
    r_t, v_t = mc.target_state(case["orbit"])
    r_c, v_c = mc.chaser_behind(r_t, v_t, case["distance_m"])
    q_c, w_c = mc.chaser_attitude(r_t, r_c, v_c)
    target = {"mass_kg": tg["mass_kg"], "mu_eff": tg["mu_eff"], "mu_m3_s2": mc.MU}
    for c, v in zip(("xx", "yy", "zz"), tg["inertia"]):
        target[f"inertia_T_{c}"] = v
    for c, v in zip(("xx", "yy", "zz"), tg["tensor"]):
        target[f"tensor_T_{c}"] = v
    target.update(zip(_vec("r0_TN_N"), r_t))
    target.update(zip(_vec("v0_TN_N"), v_t))
    target.update(zip(_vec("omega0_TN_T"), (w * math.pi / 180.0 for w in omega0_deg_s)))
    chaser = {"mass_kg": mc.AGORA["mass_kg"], "mu_m3_s2": mc.MU,
              "coil_radius_m": mc.COIL["radius_m"], "coil_turns": mc.COIL["turns"],
              "coil_current_A": mc.COIL["current_A"]}
    chaser.update(zip(("inertia_C_xx", "inertia_C_yy", "inertia_C_zz"), mc.AGORA["inertia"]))
    chaser.update(zip(_vec("coil_axis_C"), (1.0, 0.0, 0.0)))
    chaser.update(zip(_vec("r0_CN_N"), r_c))
    chaser.update(zip(_vec("v0_CN_N"), v_c))
    chaser.update(zip(_quat("q0_CN"), q_c))
    chaser.update(zip(_vec("omega0_CN_C"), w_c))
    controller = {f"tau_m{i + 1}": t for i, t in enumerate(case["tau_m"])}
    controller.update({"desired_distance_m": case["distance_m"], "desired_angle_rad": 0.0,
                       "delay_s": case["delay_s"], "chi_cm": case["chi_cm"], "d_th_m": case["d_th_m"]})
    integers = {"controller": {"pointing_law": mc.LAWS[case["law"]], "seed": 1}}
    return {"target": target, "chaser": chaser, "controller": controller}, integers


class System:
    """The three FMUs of one Eddy Brake system, connected by hand, stepped Gauss-Seidel."""

    def __init__(self, fmus, tag, real_params, int_params):
        self.slaves, self.vr, self.inputs, self.outputs = {}, {}, {}, {}
        for name in ORDER:
            md = read_model_description(str(fmus[name]["path"]))
            self.vr[name] = {v.name: v.valueReference for v in md.modelVariables}
            fmu = FMU2Slave(guid=md.guid, unzipDirectory=fmus[name]["dir"],
                            modelIdentifier=md.coSimulation.modelIdentifier,
                            instanceName=f"{name}_{tag}")
            fmu.instantiate()
            fmu.setupExperiment(startTime=0.0)
            params = real_params[name]
            fmu.setReal([self.vr[name][k] for k in params], [float(v) for v in params.values()])
            ints = int_params.get(name, {})
            if ints:
                fmu.setInteger([self.vr[name][k] for k in ints], [int(v) for v in ints.values()])
            self.slaves[name] = fmu
        # per destination: its input names and where each comes from
        self.routes = {n: [(src, sv, dv) for src, sv, dst, dv in CONNECTIONS if dst == n] for n in ORDER}
        self.read = {n: sorted({sv for src, sv, _, _ in CONNECTIONS if src == n} | set(WATCHED[n]))
                     for n in ORDER}
        self.values = {n: {} for n in ORDER}
        self.in_vrs = {n: [self.vr[n][dv] for _, _, dv in self.routes[n]] for n in ORDER}
        self.out_vrs = {n: [self.vr[n][v] for v in self.read[n]] for n in ORDER}
        self.time = 0.0
        for fmu in self.slaves.values():
            fmu.enterInitializationMode()
        for _ in range(len(ORDER)):                  # propagate the initial outputs
            for n in ORDER:
                self._get(n)
            for n in ORDER:
                self._set(n)
        for fmu in self.slaves.values():
            fmu.exitInitializationMode()
        for n in ORDER:
            self._get(n)
        self.history = [self.snapshot()]

    def _get(self, n):
        self.values[n] = dict(zip(self.read[n], self.slaves[n].getReal(self.out_vrs[n])))

    def _set(self, n):
        v = self.values
        self.slaves[n].setReal(self.in_vrs[n], [v[src][sv] for src, sv, _ in self.routes[n]])

    def step(self):
        for n in ORDER:                              # Gauss-Seidel: controller, target, chaser
            self._set(n)
            self.slaves[n].doStep(self.time, H)
            self._get(n)
        self.time += H
        self.history.append(self.snapshot())

    def snapshot(self):
        return {f"{n}.{k}": x for n in ORDER for k, x in self.values[n].items()}

    def close(self):
        for fmu in self.slaves.values():
            fmu.terminate()
            fmu.freeInstance()

    def table(self, name):
        return np.array([row[name] for row in self.history])

    def vector(self, comp, name):
        return np.column_stack([self.table(f"{comp}.{v}") for v in _vec(name)])


@pytest.fixture(scope="module")
def fmus(project_fmus):
    missing = [n for n in ORDER if n not in project_fmus]
    if missing:
        pytest.skip(f"FMU scripts missing: {missing}")
    return {n: {"path": project_fmus[n], "dir": extract(str(project_fmus[n]))} for n in ORDER}


def run_alone(fmus, tag, params, n=N_STEPS):
    s = System(fmus, tag, *params)
    try:
        for _ in range(n):
            s.step()
    finally:
        s.close()
    return s


@pytest.fixture(scope="module")
def ariane4_run(fmus):
    return run_alone(fmus, "a4", ariane4_parameters())


def test_connections_match_the_ssp_cases():
    """The hand-written table (docs/fmu_interface.md) is the one ssp/make_cases.py writes."""
    ssp = {(sc, sv, ec, ev) for sc, sv, ec, ev, _ in _make_cases().connections()}
    assert set(CONNECTIONS) == ssp
    assert len(CONNECTIONS) == len(set(CONNECTIONS))


def test_distance_stays_within_one_percent_of_10_m(ariane4_run):
    s = ariane4_run
    r = s.vector("target", "r_TN_N") - s.vector("chaser", "r_CN_N")
    distance = np.linalg.norm(r, axis=1)            # from the bodies' own outputs
    assert len(distance) == N_STEPS + 1
    assert abs(distance[0] - 10.0) < 1e-6            # the initial geometry of make_cases
    assert np.max(np.abs(distance - 10.0)) < 0.01 * 10.0
    # the controller senses the same distance (its output is that of the state at t)
    assert np.allclose(s.table("controller.distance_m")[1:], distance[:-1], rtol=1e-12, atol=0)


def test_target_rate_decreases_under_eddy_braking(ariane4_run):
    s = ariane4_run
    w = s.table("target.omega_norm_deg_s")
    K = s.table("target.K_J")
    assert abs(w[0] - math.sqrt(3.0) * 5.8) < 1e-9
    assert w[-1] < w[0]
    assert K[-1] < K[0]


def test_energy_lost_equals_the_work_of_the_eddy_torque(fmus):
    """Gravity gradient off: the only torque on the target is the eddy torque, so (Euler's
    equations) dK/dt = omega . T_eddy and K(600 s) - K(0) = int omega . T_eddy dt < 0.

    The integral is the trapezoid rule over the step-sampled omega with the step-averaged
    T_eddy_T output.  Its relative error is about (lambda h)^2 / 12 ~ 7e-4, where lambda =
    (I_z - I_x) / I_x omega_z ~ 0.09 rad/s is the rate at which omega turns in the target axes
    of the axisymmetric H10 stage; the tolerance is 2e-3."""
    params, integers = ariane4_parameters()
    integers["target"] = {"gravity_gradient_on": 0}
    s = run_alone(fmus, "no_gg", (params, integers))
    K = s.table("target.K_J")
    w = s.vector("target", "omega_TN_T")
    T_eddy = s.vector("target", "T_eddy_T")[1:]      # averages over [t_k, t_k + h]
    work = H * np.sum(np.einsum("ij,ij->i", 0.5 * (w[:-1] + w[1:]), T_eddy))
    assert work < 0.0 and K[-1] - K[0] < 0.0
    assert abs((K[-1] - K[0]) / work - 1.0) < 2e-3


def test_delta_v_matches_hand_integration_of_the_force_outputs(ariane4_run):
    s = ariane4_run
    p, _ = ariane4_parameters()
    m = p["chaser"]["mass_kg"]
    d_th = p["controller"]["d_th_m"]
    F1 = s.vector("controller", "F1_N")[1:]          # executed over [t_k, t_k + h]
    F2 = s.vector("controller", "F2_N")[1:]
    F = s.vector("controller", "F_man_N")[1:]
    T = s.vector("controller", "T_man_C")[1:]
    assert np.array_equal(F, F1 + F2) or np.allclose(F, F1 + F2, rtol=1e-15, atol=1e-18)
    torque = H * np.linalg.norm(T, axis=1) / (d_th * m)
    dv_sum = np.cumsum(H * (np.linalg.norm(F1, axis=1) + np.linalg.norm(F2, axis=1)) / m + torque)
    dv_comb = np.cumsum(H * np.linalg.norm(F1 + F2, axis=1) / m + torque)
    out_sum = s.table("controller.dv_sum_m_s")[1:]
    out_comb = s.table("controller.dv_combined_m_s")[1:]
    assert out_sum[-1] > 0.0 and out_comb[-1] > 0.0
    assert np.all(np.diff(out_sum) >= 0.0)
    np.testing.assert_allclose(out_sum, dv_sum, rtol=1e-9, atol=0)
    np.testing.assert_allclose(out_comb, dv_comb, rtol=1e-9, atol=0)


def test_two_instances_of_each_fmu_are_independent(fmus, ariane4_run):
    """Systems A (the Ariane-4 run) and B (other initial rate) stepped interleaved, six
    instances alive at once: each equals its own run alone, bit for bit."""
    params_b = ariane4_parameters(omega0_deg_s=(2.0, -7.0, 4.0))
    a = System(fmus, "A", *ariane4_parameters())
    b = System(fmus, "B", *params_b)
    try:
        for _ in range(N_STEPS):
            a.step()
            b.step()
    finally:
        a.close()
        b.close()
    alone_b = run_alone(fmus, "b_alone", params_b)
    assert a.history == ariane4_run.history
    assert b.history == alone_b.history
    assert a.history[-1]["target.omega_TN_T.x"] != b.history[-1]["target.omega_TN_T.x"]
    assert a.history[-1]["controller.dv_sum_m_s"] != b.history[-1]["controller.dv_sum_m_s"]


def test_fmus_one_after_the_other_in_one_process_with_simulate_fmu(project_fmus):
    """fmpy.simulate_fmu deletes each FMU's extraction after its run, while the process keeps the
    first FMU's eddybrake / fmu_common: the next FMU must still find the modules that were not
    imported yet (it used to fail with "Failed to instantiate model"), and give the results of a
    process of its own."""
    import subprocess
    import sys
    code = """
import sys
from fmpy import simulate_fmu
out = []
for path in sys.argv[1:]:
    res = simulate_fmu(path, stop_time=3.0, step_size=1.0)
    out.append(repr([tuple(float(x) for x in row) for row in res]))
print("\\n".join(out))
"""
    order = [str(project_fmus[n]) for n in ("chaser", "target", "controller")]
    together = subprocess.run([sys.executable, "-c", code, *order], capture_output=True, text=True,
                              timeout=300)
    assert together.returncode == 0, together.stderr[-3000:]
    alone = [subprocess.run([sys.executable, "-c", code, p], capture_output=True, text=True,
                            timeout=300) for p in order]
    assert all(a.returncode == 0 for a in alone), [a.stderr[-2000:] for a in alone]
    assert together.stdout.splitlines() == [a.stdout.strip() for a in alone]
