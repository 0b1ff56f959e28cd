"""The derived geometry parameters of the sensitivity sweeps (docs/sensitivity.md):
fmu_common.cases (formations, orbital elements, target attitude, Fibonacci sphere) against
independent computations (numpy perifocal rotation, scipy Rotation, two-body invariants), the
sweep's expansion of a choice into --set assignments, and a 2-run end-to-end sweep."""
from __future__ import annotations

import csv
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from fmu_common import cases as C
from orchestrator.sweep.base import UsageError
from orchestrator.sweep.designs import Case, direction, grid_design, parse_param, sphere_angles

REPO = Path(__file__).resolve().parents[1]
MU = C.MU


def _rtn(r, v):
    r, v = np.asarray(r), np.asarray(v)
    R = r / np.linalg.norm(r)
    N = np.cross(r, v) / np.linalg.norm(np.cross(r, v))
    return R, np.cross(N, R), N


def _coe2rv(a, e, i, raan, argp, nu):
    """Independent perifocal -> ECI: r = R3(-raan) R1(-i) R3(-argp) r_pf."""
    p = a * (1 - e * e)
    r_pf = p / (1 + e * math.cos(nu)) * np.array([math.cos(nu), math.sin(nu), 0.0])
    v_pf = math.sqrt(MU / p) * np.array([-math.sin(nu), e + math.cos(nu), 0.0])
    rot = Rotation.from_euler("ZXZ", [raan, i, argp]).as_matrix()
    return rot @ r_pf, rot @ v_pf


GTO = dict(kind="perigee_apogee", perigee_altitude_m=250e3, apogee_altitude_m=35786e3, inclination_deg=6.0)


@pytest.mark.parametrize("formation", ["radial", "cross-track"])
def test_formation_at_distance_in_direction_at_rest_in_orbital_frame(formation):
    for orb in (dict(kind="circular", altitude_m=700e3, inclination_deg=0.0), GTO):
        r_t, v_t = C.target_state(orb)
        r_c, v_c = C.chaser_formation(r_t, v_t, 10.0, formation)
        R, T, N = _rtn(r_t, v_t)
        want = -R if formation == "radial" else N
        dr = np.asarray(r_c) - np.asarray(r_t)
        assert np.linalg.norm(dr) == pytest.approx(10.0, rel=1e-12)
        assert np.allclose(dr / 10.0, want, atol=1e-12)
        omega = np.cross(r_t, v_t) / np.dot(r_t, r_t)          # the orbital frame's rate
        rel = np.asarray(v_c) - np.asarray(v_t) - np.cross(omega, dr)
        assert np.linalg.norm(rel) < 1e-12
        h_c, h_t = np.cross(r_c, v_c), np.cross(r_t, v_t)
        if formation == "radial":                             # same orbital plane
            assert np.linalg.norm(np.cross(h_c, h_t)) / np.dot(h_t, h_t) < 1e-12


def test_along_track_is_on_the_target_orbit_behind():
    r_t, v_t = C.target_state(GTO)
    r_c, v_c = C.chaser_formation(r_t, v_t, 10.0, "along-track")
    assert (r_c, v_c) == C.chaser_behind(r_t, v_t, 10.0)
    energy = lambda r, v: 0.5 * np.dot(v, v) - MU / np.linalg.norm(r)  # noqa: E731
    assert energy(r_c, v_c) == pytest.approx(energy(r_t, v_t), rel=1e-9)
    assert np.allclose(np.cross(r_c, v_c), np.cross(r_t, v_t), rtol=1e-9)
    assert np.linalg.norm(np.subtract(r_c, r_t)) == pytest.approx(10.0, rel=1e-9)
    assert np.dot(np.subtract(r_c, r_t), v_t) < 0                # behind


def test_formation_direction_rtn_and_bad_input():
    r_t, v_t = C.target_state(GTO)
    a = C.chaser_formation(r_t, v_t, 10.0, (0.0, 0.0, 2.0))
    assert a == C.chaser_formation(r_t, v_t, 10.0, "cross-track")
    for bad in ("sideways", (0.0, 0.0, 0.0), (1.0, float("nan"), 0.0)):
        with pytest.raises(ValueError):
            C.chaser_formation(r_t, v_t, 10.0, bad)


def test_chaser_attitude_points_the_coil_in_a_cross_track_formation():
    r_t, v_t = C.target_state(GTO)
    r_c, v_c = C.chaser_formation(r_t, v_t, 10.0, "cross-track")
    q, _ = C.chaser_attitude(r_t, r_c, v_c)
    x_N = Rotation.from_quat([q[1], q[2], q[3], q[0]]).apply([1.0, 0.0, 0.0])
    los = (np.asarray(r_t) - np.asarray(r_c)) / 10.0
    assert np.allclose(x_N, los, atol=1e-9)
    assert abs(np.linalg.norm(q) - 1) < 1e-12


@pytest.mark.parametrize("raan,argp,nu", [(0.0, 90.0, 0.0), (90.0, 0.0, 0.0), (200.0, 315.0, 30.0)])
def test_target_state_elements_against_independent_rotation(raan, argp, nu):
    el = C.orbit.perigee_apogee_elements(250e3, 35786e3)
    r, v = C.target_state(dict(GTO, raan_deg=raan, argp_deg=argp, nu_deg=nu))
    r0, v0 = _coe2rv(el[0], el[1], math.radians(6.0), math.radians(raan), math.radians(argp), math.radians(nu))
    assert np.allclose(r, r0, rtol=0, atol=1e-6 * np.linalg.norm(r0))
    assert np.allclose(v, v0, rtol=0, atol=1e-9 * np.linalg.norm(v0))
    # with_elements on the default state gives the same orbit (a, e, i and true anomaly kept)
    if nu == 0.0:
        r1, v1 = C.with_elements(*C.target_state(GTO), raan_deg=raan, argp_deg=argp)
        assert np.allclose(r1, r0, rtol=0, atol=1e-6 * np.linalg.norm(r0))
        assert np.allclose(v1, v0, rtol=0, atol=1e-9 * np.linalg.norm(v0))


def test_defaults_keep_the_cases_bit_identical():
    assert C.target_state(dict(GTO, raan_deg=0.0, argp_deg=0.0, nu_deg=0.0)) == C.target_state(GTO)
    a = C.coupled_parameters(dict(C.ARIANE4))
    b = C.coupled_parameters(dict(C.ARIANE4, formation="along-track"))
    assert a == b
    q = [x for n, x, _, _ in a["target"] if n.startswith("q0_TN")]
    assert q == [1.0, 0.0, 0.0, 0.0]


def test_with_elements_refuses_undefined_elements():
    r, v = C.target_state(dict(kind="circular", altitude_m=700e3, inclination_deg=0.0))
    with pytest.raises(ValueError):
        C.with_elements(r, v, argp_deg=90.0)
    with pytest.raises(ValueError):
        C.with_elements(r, v, raan_deg=90.0)


@pytest.mark.parametrize("target", [(0.0, 0.0, 1.0), (-1.0, -1.0, -1.0), (0.3, -0.7, 0.2), (1.0, 0.0, 0.0)])
def test_target_attitude_turns_omega_to_the_direction(target):
    w_T = tuple(math.radians(x) for x in (6.0, 4.0, 7.0))
    q = C.target_attitude(w_T, target)
    w_N = Rotation.from_quat([q[1], q[2], q[3], q[0]]).apply(w_T)      # body -> ECI, independent
    t = np.asarray(target) / np.linalg.norm(target)
    assert np.allclose(w_N / np.linalg.norm(w_N), t, atol=1e-12)
    assert np.linalg.norm(w_N) == pytest.approx(np.linalg.norm(w_T), rel=1e-12)
    # the smallest rotation: its angle is the angle between the two directions
    ang = Rotation.from_quat([q[1], q[2], q[3], q[0]]).magnitude()
    w0 = np.asarray(w_T) / np.linalg.norm(w_T)
    assert ang == pytest.approx(math.acos(np.clip(np.dot(w0, t), -1, 1)), abs=1e-9)


def test_target_attitude_opposite_direction():
    w_T = (0.1, 0.0, 0.0)
    q = C.target_attitude(w_T, (-1.0, 0.0, 0.0))
    assert np.allclose(Rotation.from_quat([q[1], q[2], q[3], q[0]]).apply(w_T), (-0.1, 0.0, 0.0), atol=1e-15)


@pytest.mark.parametrize("n", [6, 10, 12, 50])
def test_fibonacci_sphere_unit_and_spread(n):
    v = np.array(C.fibonacci_sphere(n))
    assert v.shape == (n, 3)
    assert np.allclose(np.linalg.norm(v, axis=1), 1.0, atol=1e-14)
    assert np.linalg.norm(v.mean(axis=0)) < 0.05                       # no hemisphere favoured
    d = v @ v.T
    np.fill_diagonal(d, -1.0)
    min_angle = math.acos(min(1.0, d.max()))
    assert min_angle >= 0.85 * math.sqrt(4 * math.pi / n)               # evenly spread: no clusters
    # every direction of a dense random set is near one of the points
    u = np.random.default_rng(1).normal(size=(4000, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    cover = np.arccos(np.clip((u @ v.T).max(axis=1), -1, 1)).max()
    assert cover <= 1.0 * math.sqrt(4 * math.pi / n)
    with pytest.raises(ValueError):
        C.fibonacci_sphere(0)


def test_sphere_design_columns_round_trip():
    d = parse_param("@omega_dir=fib:12")
    assert d.cols == ("@omega_dir_ra_deg", "@omega_dir_dec_deg")
    pts = grid_design([d, parse_param("controller.seed=1,2")])
    assert len(pts) == 24 and set(pts[0]) == {"@omega_dir_ra_deg", "@omega_dir_dec_deg", "controller.seed"}
    for (ra, dec), v in zip(sphere_angles(12), C.fibonacci_sphere(12)):
        assert np.allclose(direction(ra, dec), v, atol=1e-10)
    for bad in ("@omega_dir=12", "@omega_dir=fib:0", "@omega_dir=lin:1:2:3"):
        with pytest.raises(UsageError):
            parse_param(bad)


def _ssp(name):
    p = REPO / "ssp" / f"{name}.ssp"
    if not p.exists():
        pytest.skip(f"{p} not built (make ssp)")
    return str(p)


def test_case_expansion_geometry():
    case = Case(_ssp("ariane5"), [])
    vals = lambda sets, name: np.array([float(dict(sets)[f"{name}.{c}"]) for c in "xyz"])  # noqa: E731
    dflt = lambda name: np.array([float(case.default(f"{name}.{c}")) for c in "xyz"])   # noqa: E731
    # argp = 0 (the case's) reproduces the case's states
    s = case.expand({"@argp_deg": 0.0})
    for n in ("target.r0_TN_N", "chaser.r0_CN_N"):
        assert np.allclose(vals(s, n), dflt(n), rtol=0, atol=1e-6)
    for n in ("target.v0_TN_N", "chaser.v0_CN_N"):
        assert np.allclose(vals(s, n), dflt(n), rtol=0, atol=1e-9)
    # argp = 90: the target at the rotated perigee, the chaser 10 m behind it on its orbit
    s = case.expand({"@argp_deg": 90.0})
    el = C.orbit.perigee_apogee_elements(250e3, 35786e3)
    r0, v0 = _coe2rv(el[0], el[1], math.radians(6.0), 0.0, math.pi / 2, 0.0)
    assert np.allclose(vals(s, "target.r0_TN_N"), r0, rtol=0, atol=1e-3)
    dr = vals(s, "chaser.r0_CN_N") - vals(s, "target.r0_TN_N")
    assert np.linalg.norm(dr) == pytest.approx(10.0, rel=1e-6)
    assert np.dot(dr, v0) < 0
    # radial formation: below the target, at d
    s = case.expand({"@formation": "radial"})
    dr = vals(s, "chaser.r0_CN_N") - dflt("target.r0_TN_N")
    assert np.allclose(dr, -10.0 * dflt("target.r0_TN_N") / np.linalg.norm(dflt("target.r0_TN_N")), atol=1e-9)
    # chaser rate factor scales the case's chaser rate
    s = case.expand({"@chaser_rate_factor": 3.0})
    assert np.allclose(vals(s, "chaser.omega0_CN_C"), 3 * dflt("chaser.omega0_CN_C"), rtol=1e-12, atol=1e-20)
    # omega direction: q0_TN turns the body rates to the direction
    s = dict(case.expand({"@omega_dir_ra_deg": 120.0, "@omega_dir_dec_deg": -30.0}))
    q = [float(s[f"target.q0_TN_{c}"]) for c in "wxyz"]
    w_N = Rotation.from_quat(q[1:] + q[:1]).apply(dflt("target.omega0_TN_T"))
    assert np.allclose(w_N / np.linalg.norm(w_N), direction(120.0, -30.0), atol=1e-12)
    case.check(list(s.items()))
    for bad in ({"@formation": "sideways"}, {"@omega_dir_ra_deg": 10.0}, {"@argp_deg": "x"}):
        with pytest.raises(UsageError):
            case.expand(bad)
    with pytest.raises(UsageError):
        Case(_ssp("ariane4"), []).expand({"@argp_deg": 90.0})       # circular: no perigee


def test_two_run_sweep_end_to_end(tmp_path):
    ssp = _ssp("ariane4")
    out = tmp_path / "out"
    cmd = [sys.executable, str(REPO / "orchestrator" / "sweep.py"), "grid", "--serial", "--quiet", "--no-plots",
           "--ssp", ssp, "--param", "@formation=along-track,radial", "--stop-time", "30",
           "--out", str(out), "--runs-dir", str(tmp_path / "runs")]
    proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    with open(out / "results.csv") as f:
        rows = list(csv.DictReader(f))
    assert [r["@formation"] for r in rows] == ["along-track", "radial"]
    assert all(r["status"] == "ok" for r in rows)
    assert rows[0]["run_id"] != rows[1]["run_id"]
    for r in rows:                       # both formations held at the desired 10 m
        assert float(r["distance_final_m"]) == pytest.approx(10.0, abs=0.05)
        assert float(r["sim_time_s"]) == pytest.approx(30.0)
    bad = [x if x != "@formation=along-track,radial" else "@formation=sideways" for x in cmd]
    proc = subprocess.run(bad, cwd=REPO, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "sideways" in proc.stderr and "Traceback" not in proc.stderr
