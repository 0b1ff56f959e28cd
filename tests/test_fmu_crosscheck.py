"""FMI cross-check folders of the three project FMUs (tools/build_fmus.py, tools/fmu_crosscheck.py).

Truths: fmpy's own cross-check code (``validate_vendor_repo.validate_test_fmu`` /
``validate_repo`` for the folders, ``fmpy.cross_check.validate_result`` and
``fmpy.util.validate_result`` for a re-simulation done the way ``python -m fmpy.cross_check
--simulate`` does it), and for each scenario an independent check of what the reference shows:
scipy's DOP853 for the chaser's orbit under its burns, the closed-form spin-up/spin-down of a
rigid body about a principal axis and scipy's DOP853 on Euler's equations for the pulse about
another axis (the references start from the FMUs' start values, the Ariane-4 case: the chaser
turns with the line of sight), numpy/scipy geometry for the controller's error outputs, and
the dissipative sign of the eddy torque (seed 000 eq 6) for the target.
"""
from __future__ import annotations

import math
import sys

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.util import read_csv, read_ref_opt_file
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from tools import build_fmus
from tools.fmu_crosscheck import CHASER_SEGMENTS, CrossCheckError, make_cross_check

pytestmark = pytest.mark.filterwarnings(
    "ignore::DeprecationWarning")   # fmpy.cross_check imports scipy.ndimage.filters

MODELS = ("TargetBody", "ChaserBody", "PdController")
MU = 398600.44e9                    # the FMUs' default mu_m3_s2 (seed 000 eq 22)


@pytest.fixture(scope="module", autouse=True)
def _restore_sys_path():
    """pythonfmu prepends each instance's resources/ to sys.path; undo it for later files."""
    saved = list(sys.path)
    yield
    sys.path[:] = saved


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """``python tools/build_fmus.py --out <tmp>``: the FMUs and their cross-check folders."""
    out = tmp_path_factory.mktemp("fmus_xc")
    assert build_fmus.main(["--out", str(out)]) == 0
    import pythonfmu
    base = out / "cross-check" / "fmus" / "2.0" / "cs" / "linux64" / "PythonFMU" / pythonfmu.__version__
    return {"out": out, "root": out / "cross-check", "folders": {m: base / m for m in MODELS}}


def _files(folder, model):
    ref = read_csv(str(folder / f"{model}_ref.csv"))
    inp = read_csv(str(folder / f"{model}_in.csv"))
    opts = read_ref_opt_file(str(folder / f"{model}_ref.opt"))
    return ref, inp, opts


# ------------------------------------------------------------------------------ the folders
def test_every_project_fmu_gets_a_folder_that_fmpy_validates(built):
    from fmpy.cross_check.validate_vendor_repo import validate_repo, validate_test_fmu
    for model, folder in built["folders"].items():
        for suffix in (".fmu", "_ref.csv", "_ref.opt", "_in.csv", "_cc.sh"):
            assert (folder / f"{model}{suffix}").is_file(), (model, suffix)
        assert (folder / "ReadMe.md").is_file()
        assert validate_test_fmu(str(folder)) == [], model
        assert (folder / f"{model}.fmu").read_bytes() == (built["out"] / f"{model}.fmu").read_bytes()
        md = read_model_description(str(folder / f"{model}.fmu"))
        ref, inp, opts = _files(folder, model)
        assert opts == {"StepSize": 1.0, "StartTime": 0.0, "StopTime": 600.0, "RelTol": 1e-4}
        inputs = {v.name for v in md.modelVariables if v.causality == "input"}
        outputs = {v.name for v in md.modelVariables if v.causality == "output"}
        assert set(inp.dtype.names[1:]) == inputs, model          # every input is driven
        assert set(ref.dtype.names[1:]) <= outputs, model
        assert 1 <= len(ref.dtype.names) - 1 <= 10, model        # rules: <= 10 variables
        assert ref["time"][0] == 0.0 and ref["time"][-1] == 600.0 and len(ref) == 601
    fmu_count, result_count, problems = validate_repo(str(built["root"]))
    assert (fmu_count, result_count, problems) == (4, 0, [])      # target, chaser, controller, sensor


def test_resimulation_as_fmpy_cross_check_does_reproduces_each_reference(built):
    """The importer side: fmpy.cross_check.__main__.simulate (no output interval, validate
    off), then both of fmpy's result checks; the run is deterministic, so also bit-equal."""
    from fmpy.cross_check import validate_result
    from fmpy.util import validate_result as util_validate_result
    for model, folder in built["folders"].items():
        ref, inp, opts = _files(folder, model)
        result = simulate_fmu(filename=str(folder / f"{model}.fmu"), validate=False,
                              step_size=opts["StepSize"], stop_time=opts["StopTime"],
                              input=inp, output=ref.dtype.names[1:])
        assert validate_result(result, ref, opts["StartTime"], opts["StopTime"]) is None, model
        assert util_validate_result(result, ref, opts["StopTime"]) == 0, model
        for name in ref.dtype.names:
            assert np.array_equal(result[name], ref[name]), (model, name)


def test_no_cross_check_option_and_other_step_refused(tmp_path, built):
    assert build_fmus.main(["--out", str(tmp_path), "--no-cross-check", "controller"]) == 0
    assert (tmp_path / "PdController.fmu").is_file()
    assert not (tmp_path / "cross-check").exists()
    # a reference at a step an fmpy importer would not take is not reproducible: refused
    with pytest.raises(CrossCheckError, match="importer running fmpy's cross-check steps at 1.0"):
        make_cross_check(tmp_path / "PdController.fmu", tmp_path / "xc", input_csv=None,
                         stop_time=600.0, step_size=0.5)


# ------------------------------------------------------------------------------ the physics
def test_target_reference_coil_flies_along_and_brakes(built):
    ref, inp, _ = _files(built["folders"]["TargetBody"], "TargetBody")
    # the coil centre stays 10 m behind the target (1 %): in-plane distance, equatorial orbit
    d = np.hypot(ref["r_TN_N.x"] - inp["coil_centre_N.x"], ref["r_TN_N.y"] - inp["coil_centre_N.y"])
    assert np.max(np.abs(d - 10.0)) < 0.1
    w = np.column_stack([ref[f"omega_TN_T.{c}"] for c in "xyz"])
    np.testing.assert_allclose(ref["omega_norm_deg_s"], np.degrees(np.linalg.norm(w, axis=1)),
                               rtol=1e-13)
    assert ref["omega_norm_deg_s"][-1] < ref["omega_norm_deg_s"][0]
    assert ref["K_J"][-1] < ref["K_J"][0]
    # the eddy torque is dissipative, omega . M (omega x B) x B = -|...|_M^2 <= 0: its power
    # with the rate at the middle of each step (trapezoid) is negative at every step
    T = np.column_stack([ref[f"T_eddy_T.{c}"] for c in "xyz"])[1:]
    power = np.einsum("ij,ij->i", 0.5 * (w[:-1] + w[1:]), T)
    assert np.all(power < 0.0)


def _chaser_start(built):
    """The chaser FMU's start values (the reference runs on them: a cross-check importer sets
    none): the Ariane-4 case (docs/fmu_interface.md)."""
    md = read_model_description(str(built["out"] / "ChaserBody.fmu"))
    sv = {v.name: float(v.start) for v in md.modelVariables if v.start is not None and v.type == "Real"}
    vec = lambda n: np.array([sv[f"{n}.{c}"] for c in "xyz"])   # noqa: E731
    q0 = np.array([sv[f"q0_CN_{c}"] for c in "wxyz"])
    return {"m": sv["mass_kg"], "r0": vec("r0_CN_N"), "v0": vec("v0_CN_N"), "q0": q0 / np.linalg.norm(q0),
            "w0": vec("omega0_CN_C"),
            "I": np.array([sv["inertia_C_xx"], sv["inertia_C_yy"], sv["inertia_C_zz"]]),
            "offdiag": [sv[f"inertia_C_{c}"] for c in ("xy", "xz", "yz")]}


def _quat_mul(p, q):
    w1, x1, y1, z1 = p
    w2, x2, y2, z2 = q
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def _chaser_attitude_by_scipy(start, t_eval):
    """Euler's equations with the principal inertia (I_xx, I_yy, I_zz) and q' = q (x) (0, w) / 2
    under the torques of CHASER_SEGMENTS, from the start values, by scipy's DOP853: (w, q) at
    ``t_eval``."""
    I = start["I"]
    y = np.concatenate([start["w0"], start["q0"]])
    out_t, out_y = [0.0], [y]
    for t0, t1, _, T, _ in CHASER_SEGMENTS:
        T = np.array(T)

        def rhs(t, s, T=T):
            w, q = s[:3], s[3:]
            dw = (T - np.cross(w, I * w)) / I
            return np.concatenate([dw, 0.5 * _quat_mul(q, np.concatenate([[0.0], w]))])

        grid = [t for t in t_eval if t0 < t <= t1]
        sol = solve_ivp(rhs, (t0, t1), y, method="DOP853", rtol=1e-13, atol=1e-16, t_eval=grid)
        out_t += list(sol.t)
        out_y += list(sol.y.T)
        y = sol.y[:, -1]
    assert np.array_equal(np.array(out_t), np.asarray(t_eval))
    arr = np.array(out_y)
    return arr[:, :3], arr[:, 3:]


def test_chaser_reference_orbit_under_the_burns_matches_scipy(built):
    ref, _, _ = _files(built["folders"]["ChaserBody"], "ChaserBody")
    start = _chaser_start(built)
    m = start["m"]
    y = np.concatenate([start["r0"], start["v0"]])                 # the FMU's start values
    t_all, r_all = [0.0], [y[:3]]
    for t0, t1, F, _, Ftc in CHASER_SEGMENTS:                      # force piecewise constant
        a = (np.array(F) + np.array(Ftc)) / m

        def rhs(t, s, a=a):
            r = s[:3]
            return np.concatenate([s[3:], -MU * r / np.dot(r, r) ** 1.5 + a])

        grid = np.arange(t0 + 1.0, t1 + 0.5, 1.0)
        sol = solve_ivp(rhs, (t0, t1), y, method="DOP853", rtol=1e-13, atol=1e-9, t_eval=grid)
        t_all += list(sol.t)
        r_all += list(sol.y[:3].T)
        y = sol.y[:, -1]
    r_all = np.array(r_all)
    assert np.array_equal(np.array(t_all), ref["time"])
    r_ref = np.column_stack([ref[f"r_CN_N.{c}"] for c in "xyz"])
    # RK4 at 1 s on a 98 min orbit: ~1e-8 m per step; 1 mm over 600 steps is generous
    assert np.max(np.linalg.norm(r_ref - r_all, axis=1)) < 1e-3
    v_ref = np.array([ref[f"v_CN_N.{c}"][-1] for c in "xyz"])
    assert np.linalg.norm(v_ref - y[3:]) < 1e-6


def test_chaser_reference_spin_up_and_stop_about_z(built):
    """0-360 s: the start rate (0, 0, w0) (the Ariane-4 case: the line of sight's orbital rate)
    and +-0.2 N m about the principal axis z only (240-360 s), so Euler's equation is linear,
    omega_z = w0 + int T_z dt / I_z, omega_x stays 0, and the attitude is
    q0 (x) (cos(theta/2), 0, 0, sin(theta/2)) with theta = int omega_z dt = w0 t + 0.2 * 60^2 / 1631
    at 360 s.

    omega is piecewise linear in t, which RK4 integrates exactly (1e-15).  The attitude carries
    the RK4 truncation error of q' = q (x) (0, omega)/2: about h^5 alpha omega^3 / 120 = 4e-13 per
    1 s step while spinning up (alpha = 1.2e-4 rad/s^2, omega <= 8.4e-3 rad/s), h^5 omega^5 / 1920
    otherwise: tolerance 1e-9."""
    ref, _, _ = _files(built["folders"]["ChaserBody"], "ChaserBody")
    start = _chaser_start(built)
    assert start["w0"][0] == start["w0"][1] == 0.0 and start["offdiag"] == [0.0, 0.0, 0.0]
    w0, I_z = start["w0"][2], start["I"][2]
    t = ref["time"]
    k = t <= 360.0
    spin = np.zeros_like(t)
    for t0, t1, _, T, _ in CHASER_SEGMENTS:
        spin += T[2] * (np.clip(t, t0, t1) - t0) / I_z
    np.testing.assert_allclose(ref["omega_CN_C.z"][k], (w0 + spin)[k], rtol=0, atol=1e-15)
    assert np.all(ref["omega_CN_C.x"][k] == 0.0)
    theta = w0 * 360.0 + 0.2 * 60.0 ** 2 / I_z
    q = _quat_mul(start["q0"], [math.cos(theta / 2), 0.0, 0.0, math.sin(theta / 2)])
    i360 = int(np.flatnonzero(t == 360.0)[0])
    assert abs(ref["q_CN_w"][i360] - q[0]) < 1e-9
    assert abs(ref["q_CN_z"][i360] - q[3]) < 1e-9


def test_chaser_reference_spin_up_and_stop_about_x_after_z(built):
    """360-420 s: +-0.1 N m about body x while the chaser turns about z at its start rate: the
    torque-free coupling of Euler's equations (I_xx = I_yy != I_zz) turns the transverse rate,
    so the truth is scipy's DOP853 on Euler's equations and the quaternion kinematics from the
    start values, over the whole 600 s.  The rates' RK4 error is negligible (their rates of
    change are at most 5e-5 rad/s^2); the attitude's is that of the z test: tolerance 1e-9 on
    the quaternion, 1e-13 rad/s on the rates."""
    ref, _, _ = _files(built["folders"]["ChaserBody"], "ChaserBody")
    start = _chaser_start(built)
    assert start["offdiag"] == [0.0, 0.0, 0.0]
    w, q = _chaser_attitude_by_scipy(start, ref["time"])
    np.testing.assert_allclose(ref["omega_CN_C.x"], w[:, 0], rtol=0, atol=1e-13)
    np.testing.assert_allclose(ref["omega_CN_C.z"], w[:, 2], rtol=0, atol=1e-13)
    assert np.max(np.abs(ref["omega_CN_C.x"])) > 1e-3            # the x pulse acted
    np.testing.assert_allclose(ref["q_CN_w"], q[:, 0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(ref["q_CN_z"], q[:, 3], rtol=0, atol=1e-9)


def test_controller_reference_errors_follow_the_geometry(built):
    """The error outputs after doStep(t, h) are those of the state sensed at t
    (docs/fmu_interface.md): row k+1 of the reference against the inputs of row k."""
    ref, inp, _ = _files(built["folders"]["PdController"], "PdController")
    assert np.array_equal(ref["time"], inp["time"])
    r_t = np.column_stack([inp[f"r_TN_N.{c}"] for c in "xyz"])
    r_c = np.column_stack([inp[f"r_CN_N.{c}"] for c in "xyz"])
    los = r_t - r_c
    dist = np.linalg.norm(los, axis=1)
    assert np.all(np.abs(dist - 10.0) <= 1.5 + 1e-6) and dist.max() > 11.4 and dist.min() < 8.6
    q_c = Rotation.from_quat(np.column_stack([inp[f"q_CN_{c}"] for c in "xyzw"]))
    q_t = Rotation.from_quat(np.column_stack([inp[f"q_TN_{c}"] for c in "xyzw"]))
    axis = q_c.apply(np.column_stack([inp[f"coil_axis_C.{c}"] for c in "xyz"]))
    u = los / dist[:, None]
    psi = np.arctan2(np.linalg.norm(np.cross(axis, u), axis=1), np.einsum("ij,ij->i", axis, u))
    assert abs(np.degrees(psi).max() - 8.0) < 0.01                  # the +-8 deg swing
    eps_a = (q_c.inv() * q_t).magnitude()
    np.testing.assert_allclose(ref["distance_m"][1:], dist[:-1], rtol=1e-13)
    np.testing.assert_allclose(ref["eps_r"][1:], (dist[:-1] - 10.0) / 10.0, rtol=0, atol=1e-13)
    # the start parameters' law (the Ariane-4 case: pointing_law 2, the vector law, theta_d = 0):
    # eps_theta = |m x u_r| = sin(psi)
    md = read_model_description(str(built["out"] / "PdController.fmu"))
    law = {v.name: v.start for v in md.modelVariables}["pointing_law"]
    assert law == "2"
    np.testing.assert_allclose(ref["eps_theta"][1:], np.sin(psi[:-1]), rtol=0, atol=1e-12)
    np.testing.assert_allclose(ref["pointing_angle_deg"][1:], np.degrees(psi[:-1]), rtol=0,
                               atol=1e-6)
    np.testing.assert_allclose(ref["eps_a_deg"][1:], np.degrees(eps_a[:-1]), rtol=0, atol=1e-6)
    # the distance-error rate of eq (37), derivative reading: r . r_dot / (|r| d)
    v = (np.column_stack([inp[f"v_TN_N.{c}"] for c in "xyz"])
         - np.column_stack([inp[f"v_CN_N.{c}"] for c in "xyz"]))
    np.testing.assert_allclose(ref["eps_r_dot"][1:],
                               (np.einsum("ij,ij->i", los, v) / (dist * 10.0))[:-1],
                               rtol=0, atol=1e-9)
    assert np.all(np.diff(ref["dv_sum_m_s"]) >= 0.0) and ref["dv_sum_m_s"][-1] > 0.0
