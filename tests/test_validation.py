"""Validation tools: orchestrator/sampled.py (discrete-time loops), orchestrator/nonlinear2d.py
(2D nonlinear model vs the 3D co-simulation) and orchestrator/validate.py (the report's rows).

Truths: eddybrake.guidance.sampled_pd_loop_spectral_radius (hand-derived characteristic
polynomial, exact delayed ZOH), a brute-force simulation of each loop through the controller's
own eddybrake.guidance.DelayLine (the co-simulation's hold and delay), the python-control
transfer functions, and real co-simulation runs of the SSP cases (short).
"""
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "src"))

from orchestrator import sampled as S  # noqa: E402
from eddybrake.guidance import sampled_pd_loop_spectral_radius  # noqa: E402

# (k, c) of the loops: sphere distance/pointing, Ariane-4 paper distance/pointing, stable cases
GAINS = {
    "sphere distance (5, 1000)": (1 / 25, 1 / 1000),
    "sphere pointing (0.1, 0.1)": (100.0, 10.0),
    "ariane4 paper distance (20, 2000)": (1 / 400, 1 / 2000),
    "ariane4 paper pointing (2, 1e-4)": (1 / 4, 1e4),
    "ariane4 distance (20, 12)": (1 / 400, 1 / 12),
    "ariane5 distance (50, 30)": (1 / 2500, 1 / 30),
    "stable pointing (10, 6)": (1 / 100, 1 / 6),
}
GRID_H = (0.01, 0.1, 1.0)
GRID_DELAY_STEPS = (0.0, 1.0, 1.5, 2.0)


@pytest.mark.parametrize("h", GRID_H)
@pytest.mark.parametrize("m", GRID_DELAY_STEPS)
def test_exact_hold_matches_guidance_polynomial(h, m):
    for k, c in GAINS.values():
        rho = S.spectral_radius(k, c, h, m * h, hold="exact")
        ref = sampled_pd_loop_spectral_radius(k, c, h, m * h)
        assert rho == pytest.approx(ref, rel=1e-9, abs=1e-12)


def test_average_and_exact_hold_coincide_for_whole_delays():
    for k, c in GAINS.values():
        for h in GRID_H:
            for m in (0, 1, 2):
                assert S.spectral_radius(k, c, h, m * h, "average") == pytest.approx(
                    S.spectral_radius(k, c, h, m * h, "exact"), rel=1e-12)


def test_closed_loop_poles_from_python_control_feedback():
    import control
    for k, c in GAINS.values():
        for h, tau in ((1.0, 2.0), (0.1, 0.15), (0.01, 0.0)):
            cl = control.feedback(S.open_loop(k, c, h, tau, "average"), 1)
            rho_tf = np.max(np.abs(cl.poles()))
            assert rho_tf == pytest.approx(S.spectral_radius(k, c, h, tau), rel=1e-6)


def test_transition_matrix_reproduces_the_delay_line_simulation():
    """Step-by-step identity of the matrix model and the DelayLine proxy (1e-9 relative)."""
    k, c = GAINS["ariane4 distance (20, 12)"]
    for h, tau in ((1.0, 2.0), (1.0, 1.5), (0.5, 0.0)):
        sim = S.simulate_loop(k, c, h, tau, 200, x0=(1e-3, 0.0))
        F = S.closed_loop_matrix(k, c, h, tau)
        z = np.zeros(F.shape[0])
        z[0] = 1e-3
        for i in range(1, 201):
            z = F @ z
            assert math.hypot(z[0], z[1] * h) == pytest.approx(sim[i], rel=1e-9, abs=1e-15)


def test_verdict_matches_the_sampled_loop_simulation_on_a_grid():
    """Spectral-radius verdict vs what the held, delayed loop does when simulated (grid of
    h, tau, tau_m).  A point is conclusive when a run of <= 20000 steps separates growth from
    decay by a factor e^3; inconclusive points are counted, not judged."""
    tested = disagree = 0
    for name, (k, c) in GAINS.items():
        for h in GRID_H:
            for m in GRID_DELAY_STEPS:
                rho = S.spectral_radius(k, c, h, m * h)
                lr = math.log(rho)
                if abs(lr) < 3.0 / 20000:
                    continue
                n = int(min(20000, max(60, math.ceil(6.0 / abs(lr)))))
                amp = S.simulate_loop(k, c, h, m * h, n)
                w = max(1, n // 10)
                grows = np.nanmax(amp[-w:]) > np.nanmax(amp[:w]) or not np.isfinite(amp[-1])
                tested += 1
                if grows != (rho > 1.0):
                    disagree += 1
                    print("disagree", name, h, m, rho)
    assert tested >= 40 and disagree == 0


def test_paper_gains_unstable_stable_cases_stable():
    """SEED-NOTES fact 4 / docs/cases.md: with h = 1 s and a 2 s delay."""
    a4 = S.case_verdicts(ROOT / "ssp" / "ariane4_paper")
    a5 = S.case_verdicts(ROOT / "ssp" / "ariane5_paper")
    assert a4["distance"]["rho"] == pytest.approx(1.00285, abs=1e-5)
    assert a5["distance"]["rho"] == pytest.approx(1.00033, abs=1e-5)
    assert a4["pointing_linear"]["rho"] > 20
    assert a4["cosine_critical_angle_deg"] == pytest.approx(0.45, abs=0.01)
    assert a4["distance"]["continuous_stable"]          # the paper's continuous verdict
    # no delay, 1 s step: SEED-NOTES fact 4 quotes 1.00037
    assert S.spectral_radius(1 / 400, 1 / 2000, 1.0, 0.0) == pytest.approx(1.00037, abs=1e-5)
    for case in ("ariane4", "ariane5"):
        v = S.case_verdicts(ROOT / "ssp" / case)
        assert v["distance"]["stable"] and v["pointing_linear"]["stable"]


def test_margins_are_consistent_with_the_spectral_radius():
    """Gain margin g: the loop with (g k, g c) is marginal; delay margin: extra delay is marginal."""
    for k, c in (GAINS["ariane4 distance (20, 12)"], GAINS["stable pointing (10, 6)"]):
        m = S.margins(k, c, 1.0, 2.0)
        g = m["gain_margin"]
        assert S.spectral_radius(0.99 * g * k, 0.99 * g * c, 1.0, 2.0) < 1.0
        assert S.spectral_radius(1.01 * g * k, 1.01 * g * c, 1.0, 2.0) > 1.0
        dm = m["delay_margin_s"]
        # the average hold is not a pure delay: marginal within 10 % of the delay margin
        assert S.spectral_radius(k, c, 1.0, 2.0 + 0.9 * dm) < 1.0
        assert S.spectral_radius(k, c, 1.0, 2.0 + 1.1 * dm) > 1.0


def _run_case(case, stop, tmp_path):
    from orchestrator import run
    out = tmp_path / case
    rc = run.main([str(ROOT / "ssp" / f"{case}.ssp"), "--stop-time", str(stop), "--no-plots",
                   "--quiet", "--output-dir", str(out)])
    return rc, json.loads((out / "summary.json").read_text()), out


@pytest.mark.skipif(not (ROOT / "ssp" / "ariane4.ssp").is_file(), reason="make ssp not run")
def test_cosimulation_agrees_with_the_verdicts(tmp_path):
    """ariane4 (stable verdict) keeps control for 2000 s; ariane4_paper (unstable) loses it."""
    import csv
    rc, summ, out = _run_case("ariane4", 2000, tmp_path)
    assert rc == 0 and summ.get("stop_kind") != "failure"
    with open(out / "results.csv") as f:
        rows = list(csv.DictReader(f))
    eps = [abs(float(r["controller.eps_r"])) for r in rows]
    assert max(eps) < 0.01
    rc, summ, _ = _run_case("ariane4_paper", 4000, tmp_path)
    assert rc == 3 and summ["stop_kind"] == "failure"


@pytest.mark.skipif(not (ROOT / "ssp" / "sphere2d.ssp").is_file(), reason="make ssp not run")
def test_cosimulation_of_sphere2d_matches_the_2d_nonlinear_model(tmp_path):
    """3D co-simulation vs seed 000 eqs (54)-(57), bounds from nonlinear2d.compare_with_cosim."""
    from orchestrator.nonlinear2d import compare_with_cosim
    rc, _, out = _run_case("sphere2d", 40, tmp_path)
    assert rc == 0
    r = compare_with_cosim(ROOT / "ssp" / "sphere2d", out / "results.csv")
    for k in ("eps_r", "eps_theta", "theta_t_dot", "theta_c_dot"):
        assert r[k]["ok"], (k, r[k])
        assert r[k]["bound"] < 0.2 * r[k]["range"] or k == "eps_theta"   # the bound is informative


def test_nonlinear2d_linearises_to_the_linear_model():
    """Small-perturbation decay of the 2D nonlinear model's pointing mode vs the linear roots
    -5 +- 8.66i: eps_theta after the initial kick rings at 8.66 rad/s and decays as exp(-5 t)."""
    from orchestrator import nonlinear2d as N
    from orchestrator.linear2d import roots
    from scipy.integrate import solve_ivp
    from scipy.optimize import curve_fit
    p, y0 = N.initial_state(ROOT / "ssp" / "sphere2d")
    t = np.linspace(0, 1.2, 1201)

    def run(y):
        sol = solve_ivp(N.rhs, (0, 1.2), y, t_eval=t, args=(p,), rtol=1e-12, atol=1e-15,
                        method="DOP853")
        return N.outputs(p, sol.t, sol.y)["eps_theta"]
    y1 = y0.copy()
    y1[11] += 1e-6                       # chaser rate kick
    e = run(y1) - run(y0)                # the perturbation alone
    f = lambda t, A, s, w, ph: A * np.exp(s * t) * np.cos(w * t + ph)  # noqa: E731
    (A, s, w, ph), _ = curve_fit(f, t, e, p0=(1e-7, -5, 8.7, 1.5))
    lin = [z for z in roots(p) if z.imag > 1][0]
    assert w == pytest.approx(lin.imag, rel=0.01)
    assert s == pytest.approx(lin.real, rel=0.01)


# --- orchestrator/validate.py ------------------------------------------------------------------

#: Rows that do not reproduce like for like, each explained in the report (keywords of the quantity)
EXPECTED_FAIL = ("ariane4_paper", "ariane5_paper", "Envisat K_NI case 1", "Envisat K_NI case 2 (",
                 "Envisat K_NI case 3 (2013) (", "threshold ΔU_NI", "flat satellite", "Envisat τ_1",
                 "Envisat τ_3", "from the printed inputs R = 1 m", "⊥ configuration: characteristic",
                 "Ariane-4 tensor M_xx", "conductive share of the 2154", "conductive mass (seed 001", "Envisat tensor", "Envisat Ṫ_1 (seed",
                 "Envisat Ṫ_2 (seed", "Envisat Ṫ_3 (seed", "from the paper's own eq 60",
                 "orbital period τ_⊕", "I_x0y0 of seed 001 eq 69")
#: Statuses a row may have, and the ones that count as reproduced within the tolerance
STATUSES = {"pass", "fail", "trend", "consistent", "inconsistent", "info", "not run"}
WITHIN = {"pass", "consistent"}


def test_report_rows_reproduce_with_the_stated_tolerances():
    from orchestrator import validate as V
    rows, _ = V.rows_static()
    assert len(rows) > 60
    for r in rows:
        assert r["status"] in STATUSES, r
        expect_fail = any(k in r["quantity"] for k in EXPECTED_FAIL)
        if expect_fail:
            assert r["status"] == "fail" and len(r["explanation"]) > 40, r
        else:
            assert r["status"] in ("pass", "trend", "consistent", "info"), r
        if r["tol"] is not None and r["rel"] is not None and r["status"] != "info":
            assert (abs(r["rel"]) <= r["tol"]) == (r["status"] in WITHIN), r


def test_no_pass_without_a_like_for_like_number():
    """Issue 19 point 7: 'pass' only for a number reproduced like for like; rows whose like-for-like
    value is not a number (lost control, not computable, not run) never pass."""
    from orchestrator import validate as V
    rows, _ = V.rows_static()
    rows += V.rows_cases(None, run_short=False) + V.rows_envisat()
    for r in rows:
        if r["status"] == "pass" and r["kind"] == "paper" and r["tol"] is not None:
            assert isinstance(r["like"], (int, float)) and abs(r["rel"]) <= r["tol"], r
        if isinstance(r["like"], str) and ("lost" in r["like"] or "not computable" in r["like"]):
            assert r["status"] not in WITHIN, r
    dv = [r for r in rows if "ΔV to" in r["quantity"] or "|F_mc1 + F_mc2|" in r["quantity"]]
    assert len(dv) == 4 and all(r["status"] in ("fail", "not run") for r in dv)


def test_validation_md_is_the_rendering_of_its_data_file():
    """docs/validation.md is render_md(docs/data/validation.json): every number in it is in the data
    file (docs numbers contract), and the file follows the contract."""
    import json
    from orchestrator.validation.report import render_md
    data = ROOT / "docs" / "data" / "validation.json"
    doc = json.loads(data.read_text())
    assert doc["study"] == "validation" and doc["command"][0] == "orchestrator/validate.py"
    for k in ("description", "generated_at", "commit", "wall_s", "values"):
        assert k in doc
    assert all(isinstance(x, (int, float, str, bool)) or x is None for x in doc["values"].values())
    import re
    assert all(re.fullmatch(r"[a-z0-9_.-]+", k) for k in doc["values"])
    assert (ROOT / "docs" / "validation.md").read_text() == render_md(doc)


def test_distance_mode_fit_on_the_2d_models():
    """fit_damped_mode recovers the continuous root from the continuous 2D model and the sampled
    root (-4e-4 1/s, hold over 0.01 s) from the 2D model with held maneuvers, at the report's
    tolerances: the co-simulated damping row compares with the second."""
    from orchestrator import validate as V
    from orchestrator import nonlinear2d as N
    from orchestrator.linear2d import params_from_ssp, roots
    case = ROOT / "ssp" / "sphere2d"
    p = params_from_ssp(case)
    lin = [z for z in roots(p) if 0.1 < z.imag < 1][0]
    t = np.arange(0, 601, 1.0)
    fit = V.fit_damped_mode(t, N.simulate(case, 600, t_eval=t)["eps_r"], lin.imag)
    assert fit["w"] == pytest.approx(lin.imag, rel=V.FIT_TOL_W)
    assert fit["s"] == pytest.approx(lin.real, rel=V.FIT_TOL_S)
    held = N.simulate_held(case, 600, 0.01, every=100)
    fit = V.fit_damped_mode(held["t"], held["eps_r"], lin.imag)
    z = np.linalg.eigvals(S.closed_loop_matrix(1 / p.tau_m[0] ** 2, 1 / p.tau_m[1], 0.01, 0.0))
    s_sampled = math.log(np.max(np.abs(z))) / 0.01
    assert fit["s"] == pytest.approx(s_sampled, rel=V.FIT_TOL_S)
    assert abs(s_sampled - lin.real) > 3 * V.FIT_TOL_S * abs(lin.real)   # the two differ


@pytest.mark.skipif(not (ROOT / "ssp" / "sphere2d.ssp").is_file(), reason="make ssp not run")
def test_validate_writes_report_and_figures(tmp_path):
    from orchestrator import validate as V
    md = tmp_path / "validation.md"
    V.build(md, tmp_path / "validation", sphere_stop=40.0, run_short=False, work_dir=tmp_path,
            grid=(V.GRID[11], V.GRID[12]), pert_stop=40.0)       # short: the full grid is in the report
    text = md.read_text()
    assert "| quantity | paper | like for like | ours |" in text
    from orchestrator.validation.report import render_md
    assert text == render_md(json.loads((tmp_path / "data" / "validation.json").read_text()))
    assert text.count("stability grid, ") == 2
    for f in ("roots.png", "sphere2d_3d_vs_2d.png", "figure1.png", "figure16_17.png",
              "stability_grid.png", "sphere2d_perturbations.png"):
        assert (tmp_path / "validation" / f).stat().st_size > 1000


def test_envisat_rows_use_the_stored_run_with_the_report_tolerances():
    """The Envisat rows of the report (docs/envisat/envisat.json from the 20-day run): the initial
    spin period reproduces the SLR observation within the row's 1 %; every row either passes or
    carries an explanation."""
    from orchestrator.validate import rows_envisat
    rows = rows_envisat()
    if rows and rows[0]["status"] == "not run":
        pytest.skip("no stored Envisat run")
    period = rows[0]
    assert abs(period["like"] - period["paper"]) / period["paper"] <= period["tol"]
    assert period["status"] == "consistent"
    for r in rows:
        assert r["status"] in ("pass", "consistent", "trend") or r["explanation"], r
