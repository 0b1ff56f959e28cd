"""Orbit-averaged curves with a min-max band (orchestrator/orbit_bands.py), the run plots that draw
them (orchestrator/plots.py) and the pure parts of tools/figures.py.

Truths: analytic signals (a sine with one period per orbit has mean c, min c - A, max c + A on
every whole orbit; a ramp's orbit mean is its value at the orbit's mid-time), Kepler orbits from
``eddybrake.orbit.elements_to_state`` (circular and eccentric: the orbit numbering must change
exactly once per period, at the start phase), ``eddybrake.orbit.state_to_elements`` for the
elements drawn from a state, closed forms for the cumulative integral (∫ 2t dt = t², exact for
the trapezoid rule), and the PNG signature for the written figures.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from eddybrake import orbit
from orchestrator import plots
from orchestrator.orbit_bands import (MIN_ORBITS_FOR_BANDS, cumulative_integral, orbit_number, orbit_stats,
                                      run_orbits)

PNG = b"\x89PNG\r\n\x1a\n"


def kepler_track(a_m, e, n_orbits, samples_per_orbit, i_rad=0.3, raan=0.4, argp=0.5, nu0=0.2):
    """(t, r_N, v_N) of a Kepler orbit sampled uniformly in time (mean anomaly)."""
    period = orbit.orbital_period(a_m)
    n = orbit.mean_motion(a_m)
    t = np.arange(n_orbits * samples_per_orbit) * period / samples_per_orbit
    # nu0 -> M0 (closed forms), then M -> E by Newton, E -> nu
    E0 = 2 * math.atan(math.sqrt((1 - e) / (1 + e)) * math.tan(nu0 / 2))
    M = E0 - e * math.sin(E0) + n * t
    E = M.copy()
    for _ in range(50):
        E -= (E - e * np.sin(E) - M) / (1 - e * np.cos(E))
    nu = 2 * np.arctan2(np.sqrt(1 + e) * np.sin(E / 2), np.sqrt(1 - e) * np.cos(E / 2))
    rv = [orbit.elements_to_state(a_m, e, i_rad, raan, argp, float(x)) for x in nu]
    return t, np.array([s[0] for s in rv]), np.array([s[1] for s in rv]), period


@pytest.mark.parametrize("e", [0.0, 0.1, 0.73])
def test_orbit_number_changes_once_per_period(e):
    t, r, _, period = kepler_track(7.0e6 if e < 0.5 else 2.44e7, e, 6, 97)
    num = orbit_number(r)
    assert num[0] == 0 and num[-1] == 5 and np.all(np.diff(num) >= 0)
    # the k-th change is at the k-th sample of a new period (uniform time sampling)
    changes = np.flatnonzero(np.diff(num)) + 1
    np.testing.assert_array_equal(changes, 97 * np.arange(1, 6))
    np.testing.assert_allclose(t[changes], period * np.arange(1, 6), rtol=1e-12)


def test_orbit_number_counts_a_retrograde_sampling_forward():
    _, r, _, _ = kepler_track(7.0e6, 0.0, 3, 40, i_rad=math.pi - 0.2)
    num = orbit_number(r)
    assert num[-1] == 2 and np.all(np.diff(num) >= 0)


def test_orbit_stats_of_a_sine_and_a_ramp():
    per_orbit, n_orb, A, c = 200, 7, 2.5, 4.0
    t = np.arange(n_orb * per_orbit) * 10.0
    num = np.arange(t.size) // per_orbit
    y = c + A * np.sin(2 * np.pi * np.arange(t.size) / per_orbit + 0.3)
    s = orbit_stats(t, y, num)
    assert s.count.tolist() == [per_orbit] * n_orb
    np.testing.assert_allclose(s.mean, c, atol=1e-12)
    np.testing.assert_allclose(s.lo, c - A, atol=A * (1 - math.cos(math.pi / per_orbit)) + 1e-12)
    np.testing.assert_allclose(s.hi, c + A, atol=A * (1 - math.cos(math.pi / per_orbit)) + 1e-12)
    mid = t[:per_orbit].mean() + per_orbit * 10.0 * np.arange(n_orb)
    np.testing.assert_allclose(s.t, mid, rtol=1e-14)
    ramp = orbit_stats(t, 3.0 * t, num)                      # linear: the mean is the value at the mean time
    np.testing.assert_allclose(ramp.mean, 3.0 * mid, rtol=1e-14)
    np.testing.assert_allclose(ramp.lo, 3.0 * t[::per_orbit], rtol=1e-14)


def test_orbit_stats_ignores_nan_and_checks_its_input():
    s = orbit_stats([0, 1, 2, 3], [1.0, np.nan, 3.0, 5.0], [0, 0, 0, 1])
    assert s.mean.tolist() == [2.0, 5.0] and s.lo.tolist() == [1.0, 5.0] and s.count.tolist() == [2, 1]
    with pytest.raises(ValueError, match="non-decreasing"):
        orbit_stats([0, 1, 2], [1, 2, 3], [1, 0, 0])
    with pytest.raises(ValueError, match="one length"):
        orbit_stats([0, 1], [1, 2, 3], [0, 0, 0])
    with pytest.raises(ValueError, match="one line"):
        orbit_number(np.outer(np.arange(1, 5), [1.0, 2.0, 3.0]))


def test_cumulative_integral():
    t = np.linspace(0.0, 5.0, 11)
    np.testing.assert_allclose(cumulative_integral(t, 3.0 * np.ones_like(t)), 3.0 * t, rtol=1e-14)
    # trapezoid error of t^2 = int 2t: exact for a linear integrand
    np.testing.assert_allclose(cumulative_integral(t, 2.0 * t), t ** 2, rtol=1e-14, atol=1e-14)


def test_body_elements_from_state_equal_state_to_elements():
    t, r, v, _ = kepler_track(2.44e7, 0.73, 2, 30)
    d = {"time": t}
    for c, j in zip("xyz", range(3)):
        d[f"target.r_TN_N.{c}"], d[f"target.v_TN_N.{c}"] = r[:, j], v[:, j]
    a, e, i = plots.body_elements(d, "target")
    np.testing.assert_allclose(a, 2.44e7, rtol=1e-9)      # the analytic orbit
    np.testing.assert_allclose(e, 0.73, rtol=1e-9)
    np.testing.assert_allclose(i, math.degrees(0.3), rtol=1e-9)
    ref = [orbit.state_to_elements(tuple(r[k]), tuple(v[k])) for k in range(len(t))]
    np.testing.assert_array_equal(a, [x[0] for x in ref])
    assert plots.body_elements({"time": t}, "chaser") is None


def synthetic_run(n_orbits=MIN_ORBITS_FOR_BANDS + 2, per_orbit=60):
    """A results table with our column names: a circular orbit, a decaying spin, constant forces."""
    t, r, v, period = kepler_track(7.078e6, 0.0, n_orbits, per_orbit, i_rad=0.0, raan=0.0, argp=0.0, nu0=0.0)
    n = len(t)
    w = 0.1 * np.exp(-t / (3 * period))
    d = {"time": t, "chaser.mass_out_kg": np.full(n, 1402.0), "controller.distance_m": 10 + 0.01 * np.sin(t / 100),
         "controller.pointing_angle_deg": 1e-3 * (1.5 + np.sin(t / 50)), "target.omega_norm_deg_s": np.degrees(w),
         "chaser.omega_norm_deg_s": np.full(n, 0.06), "target.q_TN_w": np.ones(n)}
    for c, j in zip("xyz", range(3)):
        d[f"target.r_TN_N.{c}"], d[f"target.v_TN_N.{c}"] = r[:, j], v[:, j]
        d[f"chaser.r_CN_N.{c}"], d[f"chaser.v_CN_N.{c}"] = r[:, j] * 0.999999, v[:, j]
        d[f"target.omega_TN_T.{c}"] = w / math.sqrt(3)
        d[f"target.q_TN_{c}"] = np.zeros(n)
        d[f"controller.F1_N.{c}"] = np.full(n, 0.01 if c == "x" else 0.0)
        d[f"controller.F2_N.{c}"] = np.full(n, 0.02 if c == "y" else 0.0)
        d[f"controller.T_man_C.{c}"] = np.full(n, 0.002 if c == "z" else 0.0)
        d[f"controller.F_man_N.{c}"] = d[f"controller.F1_N.{c}"] + d[f"controller.F2_N.{c}"]
    d["controller.dv_sum_m_s"] = (0.03 + 0.002 / 1.65) * t / 1402.0
    d["controller.dv_combined_m_s"] = (math.hypot(0.01, 0.02) + 0.002 / 1.65) * t / 1402.0
    for body, k in (("target", "r_TN_N"), ("chaser", "r_CN_N")):
        d[f"{body}.a_m"], d[f"{body}.e"], d[f"{body}.i_deg"] = np.full(n, 7.078e6), np.zeros(n), np.zeros(n)
    return d


def test_maneuver_dv_terms_equal_the_constant_forces_integrals():
    d = synthetic_run()
    terms = plots.maneuver_dv_terms(d, 1.65)
    t = d["time"]
    np.testing.assert_allclose(terms["F_mc1"], 0.01 * t / 1402.0, rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(terms["F_mc2"], 0.02 * t / 1402.0, rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(terms["T_mc1"], 0.002 / 1.65 * t / 1402.0, rtol=1e-12, atol=1e-18)
    total = sum(c[-1] for c in terms.values())
    assert total == pytest.approx(d["controller.dv_sum_m_s"][-1], rel=1e-12)
    assert "T_mc1" not in plots.maneuver_dv_terms(d)       # no lever arm: no torque term


def test_run_orbits_chooses_bands_only_for_long_runs():
    assert run_orbits(synthetic_run(MIN_ORBITS_FOR_BANDS + 2)) is not None
    assert run_orbits(synthetic_run(MIN_ORBITS_FOR_BANDS - 2)) is None
    assert run_orbits({"time": np.arange(5.0)}) is None


def write_csv(d, path):
    cols = list(d)
    with open(path, "w") as f:
        f.write(",".join(cols) + "\n")
        for j in range(len(d["time"])):
            f.write(",".join(repr(float(d[c][j])) for c in cols) + "\n")


def test_run_plots_are_written(tmp_path):
    d = synthetic_run()
    write_csv(d, tmp_path / "results.csv")
    written = plots.plot_results(tmp_path / "results.csv", tmp_path, d_th_m=1.65)
    assert sorted(p.name for p in written) == ["kinematics.png", "maneuvers.png", "orbit_chaser.png",
                                               "orbit_target.png"]
    assert all(p.read_bytes()[:8] == PNG for p in written)


def test_draw_series_band_is_the_orbit_min_max():
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots()
    t = np.arange(400.0)
    num = np.arange(400) // 100
    y = 1.0 + np.sin(2 * np.pi * t / 100)
    assert plots.draw_series(ax, t, y, num, "banded")
    (line,) = ax.get_lines()
    np.testing.assert_allclose(line.get_ydata(), 1.0, atol=1e-12)          # the orbit means
    band = ax.collections[0].get_paths()[0].vertices[:, 1]
    assert band.min() == pytest.approx(0.0, abs=1e-3) and band.max() == pytest.approx(2.0, abs=1e-3)
    assert plots.draw_series(ax, t, y, None, "raw") and len(ax.get_lines()[1].get_ydata()) == 400
    assert not plots.draw_series(ax, t, None)
    plt.close(fig)


def test_figures_caption_values_of_a_synthetic_run():
    from tools import figures
    d = synthetic_run()
    v = figures.coupled_values("synthetic", d, {"delta_v_m_s": float(d["controller.dv_sum_m_s"][-1]),
                                                "delta_v_combined_m_s": float(d["controller.dv_combined_m_s"][-1])})
    assert v["orbits"] == MIN_ORBITS_FOR_BANDS + 1
    assert v["f1_mn_mean_after_transient"] == pytest.approx(10.0) and v["t_mnm_max_after_transient"] == pytest.approx(2.0)
    assert v["dv_terms_over_exact"] == pytest.approx(1.0, rel=1e-12)
    assert v["dv_term_f_mc2_pct"] == pytest.approx(100 * 0.02 / (0.03 + 0.002 / 1.65))
    assert v["omega_z_body_start_deg_s"] == pytest.approx(math.degrees(0.1) / math.sqrt(3))
    assert v["target_da_m"] == 0.0 and "f_near_perigee_over_rest" not in v      # circular: no perigee peak


def test_target_omega_in_eci_equals_scipy_rotation():
    from scipy.spatial.transform import Rotation
    rng = np.random.default_rng(3)
    q = rng.normal(size=(20, 4))
    q /= np.linalg.norm(q, axis=1)[:, None]
    w_T = rng.normal(size=(20, 3))
    d = {f"target.q_TN_{c}": q[:, j] for j, c in enumerate("wxyz")}
    d.update({f"target.omega_TN_T.{c}": w_T[:, j] for j, c in enumerate("xyz")})
    w_N, frame = plots.target_omega(d)
    # q_TN scalar first, dcm_NT = R(q): body -> inertial components (eddybrake.vec conventions)
    truth = Rotation.from_quat(q[:, [1, 2, 3, 0]]).apply(w_T)
    assert frame == "ECI"
    np.testing.assert_allclose(w_N, truth, rtol=0, atol=1e-13)
    del d["target.q_TN_w"]
    assert plots.target_omega(d)[1] == "body axes"
