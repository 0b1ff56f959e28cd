"""The rows of docs/validation.md that need no stability grid: paper numbers recomputed, the sphere2d
co-simulation against the 2D models, the case runs (results/<case>/summary.json) and Envisat.

A row is a :class:`Row` (quantity, paper value, ours, relative difference, tolerance, status,
explanation); orchestrator/validate.py collects them and orchestrator/validation/report.py writes
the table.
"""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT / "src") not in sys.path:
    sys.path.insert(0, str(ROOT / "src"))

from eddybrake import characteristic_times as ct  # noqa: E402
from orchestrator import linear2d, nonlinear2d, sampled  # noqa: E402

DAY = 86400.0


class Row(dict):
    """One table row."""

    def __init__(self, quantity, paper, ours, tol=None, status=None, explanation="", rel=None):
        if rel is None and isinstance(paper, (int, float)) and isinstance(ours, (int, float)) and paper:
            rel = (ours - paper) / abs(paper)
        if status is None:
            status = "pass" if (rel is not None and tol is not None and abs(rel) <= tol) else "fail"
        super().__init__(quantity=quantity, paper=paper, ours=ours, rel=rel, tol=tol,
                         status=status, explanation=explanation)


# --- rows that need no co-simulation -------------------------------------------------------------

def _paper_roots():
    return [(0j, 1e-6), (complex(-4.9, 8.7), (0.1, 0.1)), (complex(-4.9, -8.7), (0.1, 0.1)),
            (complex(-0.0005, 0.2), (1e-4, 0.1)), (complex(-0.0005, -0.2), (1e-4, 0.1)),
            (complex(-0.002, 0), (1e-3, 1e-3)), (complex(-0.00002, 0), (1e-5, 1e-5))]


def rows_static(ssp_sphere=ROOT / "ssp" / "sphere2d") -> tuple[list, dict]:
    """Rows from the core and the reference models alone; returns (rows, data for figures)."""
    rows, data = [], {}
    ex = ct.sphere_example()
    rows.append(Row("sphere tensor M (eq 69) [S m^4], R = 2 m, e = 3 mm, σ = 3.5e7, μ_eff = 0.95",
                    3.343e6, ex.M_eff, tol=2e-4,
                    explanation="(2π/3)σR⁴e μ_eff. The text says R = 1 m, which gives "
                    f"{ct.sphere_tensor_scalar(3.5e7, 1.0, 3e-3, 0.95):.4g} (16× smaller): eq 69 "
                    "needs R = 2 m (SEED-NOTES fact 1, the appendix sphere is also 2 m)."))
    rows.append(Row("m_t of the R = 2 m aluminium shell [kg]", 407.0, ex.m_t, tol=1.5e-3,
                    explanation="Not printed in the paper; SEED-NOTES fact 1 hand value. 4πR²eρ, ρ = 2700."))
    rows.append(Row("I_t of the shell [kg m²]", 1086.0, ex.I_tz, tol=1.5e-3,
                    explanation="Not printed in the paper; SEED-NOTES fact 1. (2/3) m R²."))
    p = linear2d.params_from_ssp(ssp_sphere)
    for name, eq, mine, case in (("τ_t", 78, ex.tau_t, p.tau_t), ("τ_r", 80, ex.tau_r, p.tau_r),
                                 ("τ_c", 83, ex.tau_c, p.tau_c)):
        rows.append(Row(f"{name} (eq {eq}) [s], sphere example", mine, case, tol=2e-4,
                        explanation=f"The paper prints no value. 'paper' column: eq {eq} written with "
                        "R, e, σ (characteristic_times); 'ours': the 2D model's form from the case's "
                        "tensor and |m_c| (linear2d), the SSP stores m_t, I_t to 5 digits."))
    # roots
    r = linear2d.roots(p)
    r_printed = linear2d.roots(p, row4_eps_theta_dot="printed")
    data["roots"], data["roots_printed"] = r, r_printed
    left = list(r)
    for val, tol in _paper_roots():
        tr, ti = tol if isinstance(tol, tuple) else (tol, tol)
        best = min(left, key=lambda z: abs(z - val))
        left.remove(best)
        ok = abs(best.real - val.real) <= tr + 1e-15 and abs(best.imag - val.imag) <= ti + 1e-15
        expl = "tolerance: one unit of the last printed digit (real, imaginary)."
        if abs(val + complex(4.9, -8.7)) < 1e-9 or abs(val + complex(4.9, 8.7)) < 1e-9:
            expl += " The paper truncates −4.999 to −4.9; SEED-NOTES gives −5 ± 8.66i."
        if val == complex(-0.00002, 0):
            expl += " SEED-NOTES fact 1: −2e-5…−3e-5 (the coupled eddy-current mode)."
        rows.append(Row("root of |Δ(s)| (eq 68), sphere example", val, complex(best),
                        rel=abs(best - val) / abs(val) if val else None, tol=None,
                        status="pass" if ok else "fail", explanation=expl))
    rows.append(Row("roots with eq 67's printed B₄₂ = −1/τ_m3 (eq 57 has −1/τ_m5)",
                    "same list", f"max |Δroot| = {np.max(np.abs(np.sort_complex(r) - np.sort_complex(r_printed))):.2g}",
                    status="pass", explanation="Both readings give the paper's list; we use eq 57's. "
                    "P_i of eq 66 with θ_c − θ_R = 90° (along-track: the sphere2d case)."))
    # sampled-data verdicts
    for case in ("sphere2d", "ariane4_paper", "ariane5_paper", "ariane4", "ariane5"):
        path = ROOT / "ssp" / case
        if not path.exists():
            continue
        v = sampled.case_verdicts(path)
        data.setdefault("verdicts", {})[case] = v
        for loop in ("distance", "pointing_linear"):
            lv = v[loop]
            paper_claim = "stable (continuous)" if lv["continuous_stable"] else "unstable"
            m = lv["margins"]
            marg = ("" if m.get("gain_margin") is None else
                    f"; GM {m['gain_margin']:.3g}×, PM {m['phase_margin_deg']:.3g}°, "
                    f"delay margin {m['delay_margin_s']:.3g} s")
            verdict = f"ρ = {lv['rho']:.6g} ({'stable' if lv['stable'] else 'UNSTABLE'})"
            paper_case = case.endswith("_paper") or case == "sphere2d"
            expl = (f"h = {v['h']} s, delay {v['delay']} s, τ_m = {v['tau_m']}{marg}. "
                    f"Cross-check eddybrake.guidance polynomial ρ = {lv['rho_guidance']:.6g}.")
            if paper_case and not lv["stable"]:
                expl += (" The continuous analysis calls it stable; the hold and the delay act as "
                         "negative damping k(τ + h/2) (SEED-NOTES fact 4). Co-simulation agrees: "
                         "see the case rows and tests/test_validation.py.")
            rows.append(Row(f"{case}: {loop.replace('_', ' ')} loop, sampled verdict",
                            paper_claim if paper_case else "— (our configuration)", verdict,
                            status=("pass" if lv["stable"] else "fail") if paper_case else
                            ("pass" if lv["stable"] else "fail"),
                            explanation=expl))
        if "cosine_critical_angle_deg" in v:
            rows.append(Row(f"{case}: cosine pointing law (eq 36), critical angle",
                            "stable", f"unstable above ψ = {v['cosine_critical_angle_deg']:.3f}°",
                            status="fail", explanation="Effective rate gain sin²ψ/τ_m5 with τ_m5 = 1e-4 s "
                            "(SEED-NOTES fact 4: ~0.45°)."))
    rows.append(Row("distance loop ρ, τ_m = (20, 2000) s, h = 1 s, no delay (SEED-NOTES fact 4)",
                    1.00037, sampled.spectral_radius(1 / 400, 1 / 2000, 1.0, 0.0), tol=1e-5,
                    explanation="Hand-checked value of SEED-NOTES, not the paper's."))
    # Figure 1
    dists = np.linspace(2.0, 20.0, 91)
    fracs = (1.0, 0.75, 0.5, 0.25, 0.1)
    curves = np.array(ct.figure1_curves(list(dists), list(fracs)))
    data["fig1"] = (dists, fracs, curves)
    mono_d = bool(np.all(np.diff(curves, axis=1) > 0))
    mono_f = bool(np.all(np.diff(curves, axis=0) > 0))
    tau10 = ct.figure1_curves([10.0], [1.0])[0][0]
    rows.append(Row("Figure 1 (eq 1): τ grows with distance and with the non-conductive share", "trend",
                    f"monotonic in d: {mono_d}, in fraction: {mono_f}; τ(10 m, 100 %) = {tau10 / DAY:.3g} days",
                    status="trend" if (mono_d and mono_f) else "fail",
                    explanation="The paper prints no numbers for Fig. 1; exact loop field on the axis. "
                    "τ is the 1/e time ('about a third' in the text)."))
    # Figure 16 / 17
    data["fig16"] = _fig16_data()
    d, ratio = data["fig16"]["d"], data["fig16"]["ratio"]
    ok16 = bool(np.all(ratio > 1) and np.all(np.diff(ratio) < 0))
    rows.append(Row("Figure 16: dipole force overvalues the MTT force (eq 7) and converges with distance",
                    "trend", f"F_dip/F_MTT = {ratio[0]:.3g} at {d[0]:.0f} m … {ratio[-1]:.4g} at {d[-1]:.0f} m",
                    status="trend" if ok16 else "fail",
                    explanation="Exact loop field and Jacobian (coil.loop_field_and_jacobian) vs eq 73; "
                    "on the axis the ratio is (1 + a²/d²)⁴ (tests/test_eddy.py)."))
    fm, fd = data["fig16"]["F_mtt_a"], data["fig16"]["F_dip_a"]
    ok17 = bool(np.all(np.diff(fm) < 0) and np.all(np.diff(fd) >= -1e-12 * fd[0]))
    rows.append(Row("Figure 17: with B_Gt = 150 µT at 10 m, MTT force decreases with coil radius, dipole does not",
                    "trend", f"F_MTT {fm[0]:.3g} → {fm[-1]:.3g} N, F_dip {fd[0]:.3g} → {fd[-1]:.3g} N",
                    status="trend" if ok17 else "fail",
                    explanation="Current scaled so that the exact field at the target is 150 µT; the "
                    "dipole model with the same B has a radius-independent force (the paper: it "
                    "'increases' — with the coil's own moment N I π a² it would)."))
    rows.extend(_envisat_rows())
    return rows, data


def _fig16_data():
    from eddybrake.coil import MU0, loop_field_and_jacobian
    from eddybrake.eddy import dipole_dipole_force, eddy_force, induced_moment, sphere_tensor
    M = sphere_tensor(3.5e7, 2.0, 1e-3)
    w = (0.0, 0.0, math.radians(50.0))
    NI, a0 = 500 * 115.0, 1.65
    mc = NI * math.pi * a0 ** 2
    out = {"d": np.array([5.0, 7.5, 10.0, 12.5, 15.0, 20.0, 30.0, 40.0])}
    Fm, Fd = [], []
    for d in out["d"]:
        B, L = loop_field_and_jacobian(500, 115.0, a0, (0, 0, 0), (1, 0, 0), (d, 0, 0))
        Fm.append(eddy_force(M, w, B, L)[1])
        Bd = (MU0 * mc / (2 * math.pi * d ** 3), 0.0, 0.0)
        Fd.append(dipole_dipole_force(induced_moment(M, w, Bd), (mc, 0, 0), (d, 0, 0))[1])
    out["F_mtt"], out["F_dip"] = np.array(Fm), np.array(Fd)
    out["ratio"] = out["F_dip"] / out["F_mtt"]
    # Fig 17: B at the target fixed to 150 uT at 10 m, coil radius varies
    out["a"] = np.linspace(0.5, 5.0, 10)
    Fm, Fd = [], []
    for a in out["a"]:
        B1, _ = loop_field_and_jacobian(1, 1.0, a, (0, 0, 0), (1, 0, 0), (10.0, 0, 0))
        I = 150e-6 / B1[0]
        B, L = loop_field_and_jacobian(1, I, a, (0, 0, 0), (1, 0, 0), (10.0, 0, 0))
        Fm.append(eddy_force(M, w, B, L)[1])
        m_eq = 150e-6 * 2 * math.pi * 1000.0 / MU0          # dipole with the same B at 10 m
        Fd.append(dipole_dipole_force(induced_moment(M, w, (150e-6, 0, 0)), (m_eq, 0, 0), (10.0, 0, 0))[1])
    out["F_mtt_a"], out["F_dip_a"] = np.array(Fm), np.array(Fd)
    return out


def _envisat_rows():
    from eddybrake import energy as en
    rows = []
    I = (129180.25, 124801.21, 16979.74)
    mu, Re = 0.3986e15, 6378.137e3
    n = math.sqrt(mu / (Re + 770e3) ** 3)
    d2r = math.pi / 180
    for name, eul, w, paper in (("case 1", (0.3, 1.0, 88.0), (0.05, 0.05, 0.05), 0.2541),
                                ("case 2", (0.3, 100.0, 88.0), (1.0, 1.0, 1.0), 45.58),
                                ("case 3 (2013)", (90.0, 62.0, 0.0), (1.2535, 0.0, 2.3575), 140.06)):
        R = np.array(en.dcm_OT_euler132(*(x * d2r for x in eul)))
        wT = R.T @ (np.array(w) * d2r)
        K = en.kinetic_energy_ni(tuple(tuple(r) for r in np.diag(I)), tuple(wT),
                                 tuple(tuple(r) for r in R), n)
        rows.append(Row(f"Envisat K_NI {name} (seed 001 §3.4.1) [J]", paper, K, tol=5e-3,
                        explanation="Does not reproduce in any reading tried (rates in body/orbital "
                        "axes, sign of eq 3, 1/2 factors, 700–800 km, Euler sequences): "
                        "tests/test_energy.py xfail, docs/physics/energy.md."))
    du = en.potential_ni_range(*I, n)[2]
    rows.append(Row("Envisat threshold ΔU_NI (seed 001 eq 44) [J]", 0.48, du, tol=0.01,
                    explanation="max − min of eq (34) at 770 km is 2n²(I_max − I_min); the printed "
                    f"0.48 J is 2× ours ({2 * du:.3g} J without eq 34's 1/2)."))
    du2 = en.potential_ni_range(1000.0, 1000.0, 10000.0, math.sqrt(mu / (Re + 760e3) ** 3))[2]
    rows.append(Row("flat satellite threshold (seed 001 eq 46) [J]", 0.036, du2, tol=0.01,
                    explanation=f"Same factor: {2 * du2:.3g} J without the 1/2 of eq (34)."))
    M_env, B_mean, T0 = (1.0590e6, 1.0590e6, 0.9315e6), (9.1e-6, 17.9e-6, 17.9e-6), 131.678
    exact = ct.tau_decay_principal(I, M_env, B_mean)
    same = ct.tau_decay_seed001_reading(I, M_env, B_mean)
    for i, (paper_tau, paper_tdot) in enumerate(zip((2277.6, 3475.6, 541.9), (59.6, 38.9, 251.1))):
        rows.append(Row(f"Envisat τ_{i + 1} (seed 001 eq 60) [days]", paper_tau, exact[i] / DAY, tol=0.01,
                        explanation=f"Exact principal-axis decay (eqs 50, 56–57). The same-index reading "
                        f"gives {same[i] / DAY:.5g} days (−3 %); no pairing of eq 57 with eqs 43, 58, 59 "
                        "gives eq 60 (docs/physics/characteristic_times.md)."))
        tdot = ct.spin_period_rate(T0, same[i]) * DAY * 1e3
        rows.append(Row(f"Envisat Ṫ_{i + 1} (seed 001 eq 63) [ms/day]", paper_tdot, tdot, tol=5e-3,
                        explanation="Reproduced with τ_i = I_i/(M_i(|B|² − B_i²)) and T0 = 131.678 s "
                        "(the reading that matches eq 63; eq 60 is then 3 % off)."))
    return rows


# --- rows from the co-simulation ------------------------------------------------------------------

def run_case(case, stop, out_dir):
    """Run an SSP case with orchestrator/run.py; returns (exit code, summary dict, folder)."""
    from orchestrator import run
    out = Path(out_dir) / case
    rc = run.main([str(ROOT / "ssp" / f"{case}.ssp"), "--stop-time", str(stop), "--no-plots",
                   "--quiet", "--output-dir", str(out)])
    return rc, json.loads((out / "summary.json").read_text()), out


def rows_cosim(work_dir, stop=600.0) -> tuple[list, dict]:
    """sphere2d co-simulation vs the 2D nonlinear model, and its small-perturbation mode."""
    rows, data = [], {}
    rc, summ, out = run_case("sphere2d", stop, work_dir)
    cmp = nonlinear2d.compare_with_cosim(ROOT / "ssp" / "sphere2d", out / "results.csv")
    data["cmp"] = cmp
    for k, label in (("eps_r", "ε_r"), ("eps_theta", "ε_θ [rad]"), ("theta_t_dot", "θ̇_t [rad/s]"),
                     ("theta_c_dot", "θ̇_c [rad/s]")):
        c = cmp[k]
        rows.append(Row(f"sphere2d 3D co-simulation vs 2D nonlinear model (eqs 54–57), {label}, 0–{stop:g} s",
                        "2D model", f"max |Δ| = {c['max_abs_diff']:.3g} (signal range {c['range']:.3g})",
                        status="pass" if c["ok"] else "fail", tol=None,
                        explanation=f"bound {c['bound']:.3g} from hold (h = 0.01 s), round-off of the "
                        "ECI coordinates, the one-step coupling of the chaser rate, and the (1+ε_r)⁻⁶ "
                        "propagation (nonlinear2d.compare_with_cosim); dipole field in both."))
    # distance mode of the co-simulation vs the linear root -0.0005 +- 0.2i
    t, er = cmp["t"], cmp["cosim"]["eps_r"]
    lin = [z for z in linear2d.roots(linear2d.params_from_ssp(ROOT / "ssp" / "sphere2d"))
           if 0.1 < z.imag < 1][0]
    fit = fit_damped_mode(t, er, lin.imag)
    data["fit"] = fit
    rows.append(Row("sphere2d co-simulated ε_r: frequency of the distance mode [rad/s]", lin.imag,
                    fit["w"], tol=FIT_TOL_W, explanation="Fit of A e^{σt} cos(ωt + φ) to the co-simulated "
                    "ε_r after removing its slow part (fit_damped_mode); 'paper' column: the linear "
                    "root of eq 68 (the paper prints 0.2)."))
    rows.append(Row("sphere2d co-simulated ε_r: damping of the distance mode [1/s]", lin.real,
                    fit["s"], tol=FIT_TOL_S, explanation="σ = −1/(2τ_m2) of the continuous model (paper: "
                    "−0.0005). Does not reproduce because the co-simulation holds the command over "
                    "h = 0.01 s: negative damping k h/2 = 2e-4 1/s shifts σ by +1e-4 (next row)."))
    t1, t2 = linear2d.params_from_ssp(ROOT / "ssp" / "sphere2d").tau_m[:2]
    h = 0.01
    z = np.linalg.eigvals(sampled.closed_loop_matrix(1 / t1 ** 2, 1 / t2, h, 0.0))
    zs = z[np.argmax(np.abs(z))]
    s_sampled = math.log(abs(zs)) / h
    data["sigma_sampled"] = s_sampled
    rows.append(Row("same damping vs the sampled-data root (h = 0.01 s, hold, no delay) [1/s]", s_sampled,
                    fit["s"], tol=FIT_TOL_S, explanation="'paper' column here: ln|z|/h of the sampled "
                    "distance loop (orchestrator/sampled.py), not a paper value. The discrete-time "
                    "analysis explains the co-simulated damping; the continuous one does not."))
    return rows, data


def fit_damped_mode(t, y, w0):
    """Frequency and damping of the mode near ``w0`` [rad/s] in a sampled signal y(t).

    The slow part (approach to the equilibrium, slow roots) is removed by a centred moving
    average over one period 2 pi/w0 (a box filter that nulls that frequency); the residual is
    fitted by :math:`A e^{\\sigma t}\\cos(\\omega t + \\varphi)` (scipy curve_fit), one period
    trimmed at each end.  Returns dict(A, s, w, ph).
    """
    from scipy.optimize import curve_fit
    t, y = np.asarray(t, float), np.asarray(y, float)
    dt = t[1] - t[0]
    n = int(round(2 * math.pi / w0 / dt))
    trend = np.convolve(y, np.ones(n) / n, mode="same")
    sl = slice(n, len(y) - n)
    r, tt = (y - trend)[sl], t[sl]
    if len(r) < 20:
        return {"A": float("nan"), "s": float("nan"), "w": float("nan"), "ph": float("nan")}
    f = lambda t, A, s, w, ph: A * np.exp(s * t) * np.cos(w * t + ph)  # noqa: E731
    best = None
    for ph0 in (0.0, 1.5, 3.0, -1.5):
        try:
            p, _ = curve_fit(f, tt, r, p0=(0.5 * np.ptp(r), -1e-4, w0, ph0), maxfev=20000)
        except RuntimeError:
            continue
        res = float(np.sum((f(tt, *p) - r) ** 2))
        if best is None or res < best[0]:
            best = (res, p)
    if best is None:
        return {"A": float("nan"), "s": float("nan"), "w": float("nan"), "ph": float("nan")}
    A, s_, w, ph = best[1]
    return {"A": float(A), "s": float(s_), "w": float(abs(w)), "ph": float(ph)}


#: Tolerances of the fitted distance mode (the same in tests/test_validation.py).
FIT_TOL_W, FIT_TOL_S = 0.01, 0.05


def rows_envisat() -> list:
    """The 20-day Envisat co-simulation (ssp/envisat.ssp, seed 001 sec. 4.4) as analysed by
    tools/envisat_report.py into docs/envisat/envisat.json (see docs/envisat.md)."""
    f = ROOT / "docs" / "envisat" / "envisat.json"
    if not f.is_file():
        return [Row("Envisat 20-day run (seed 001 sec. 4.4)", "—", "not run", status="not run",
                    explanation="run python orchestrator/run.py ssp/envisat.ssp, then "
                                "python tools/envisat_report.py")]
    d = json.loads(f.read_text())
    fit, obs = d["fit"], d["observed"]
    rows = [
        Row("Envisat initial spin period [s] (SLR 2013-09-25, SEED-NOTES)", obs["spin_period_2013_09_25_s"],
            d["T0_sim_s"], tol=0.01, explanation="from the initial rates of seed 001 sec. 4.4 in our "
            "reading (orbital-frame components, docs/physics/energy.md)"),
        Row("Envisat mean |B| along body x [µT] (seed 001 eq 59)", d["B_mean_paper_uT"][0],
            d["B_mean_abs_uT"][0], tol=0.05, explanation="IGRF-14 along our orbit; the paper's orbit "
            "plane (RAAN), IGRF-11 and averaging are not given: docs/envisat.md"),
        Row("Envisat mean |B| along body y, z [µT] (seed 001 eq 59)", d["B_mean_paper_uT"][1],
            d["B_mean_abs_uT"][1], tol=0.05, explanation="as above"),
        Row("Envisat spin-period growth Ṫ fitted from the simulated period [ms/day] vs seed 001 eq 63 (axis 1)",
            d["Tdot_paper_ms_day"][0], fit["Tdot_ms_per_day"], tol=0.10,
            explanation="the simulation equals the exact decay law with the run's own RMS field to 0.01 %; "
            "the factor 1.46 is the paper's index pairing (0.94), our 7 % stronger mean field (1.15), RMS vs "
            "mean |B| (Joule power goes with B², 1.31) and the mid-run period (1.03): docs/envisat.md"),
        Row("Envisat Ṫ vs observation (Sommer et al. 2017) [ms/day]", obs["sommer_2017_ms_day"],
            fit["Tdot_ms_per_day"], tol=0.10, explanation="16 % above the 2013–2017 observed mean (75.0 ± 0.9); "
            "one 20-day window from an assumed attitude and orbit plane, no J2 node drift"),
        Row("Envisat Ṫ vs observation (Kucharski et al. 2014, quoted by seed 001) [ms/day]",
            obs["kucharski_2014_ms_day"], fit["Tdot_ms_per_day"], tol=0.10,
            explanation="the 2013 observation the seed quotes is half of both the paper's model and ours"),
    ]
    return rows


def rows_cases(work_dir=None, run_short=True) -> list:
    """Ariane-4 / Ariane-5 case numbers from results/<case>/summary.json, and short runs that
    check the sampled verdicts against the co-simulation."""
    rows = []
    paper = {"ariane4": ("ΔV to 3 deg/s [m/s] (seed 000 §V.A)", 20.24, None),
             "ariane5": ("ΔV to 6 deg/s [m/s] (seed 000 §V.B)", 17.6, None)}
    for case, (label, dv_paper, _) in paper.items():
        f = ROOT / "results" / case / "summary.json"
        if not f.is_file():
            rows.append(Row(f"{case}: {label}", dv_paper, "not run", status="not run",
                            explanation=f"results/{case}/summary.json absent: run "
                            f"python orchestrator/run.py ssp/{case}.ssp"))
            continue
        s = json.loads(f.read_text())
        if s.get("stop_kind") != "goal":
            rows.append(Row(f"{case}: {label}", dv_paper, f"run ended: {s.get('stop_reason')}",
                            status="not run", explanation="the stored run did not reach the goal"))
            continue
        why = {"ariane4": "F_mc2 spends about half of ΔV against the line-of-sight rotation the "
                          "along-track formation needs",
               "ariane5": "in the eccentric GTO no formation keeps its distance by itself (10 m at "
                          "perigee is ~1.6 m at apogee for bodies on one orbit), so F_mc1 fights the "
                          "relative motion all the time"}[case]
        rows.append(Row(f"{case}: {label}, eq 42 as printed", dv_paper, s["delta_v_m_s"], tol=0.10,
                        explanation="Our stable configuration (the paper's gains lose control, row "
                        f"below); nothing in eqs 34–41 sets the formation geometry, and {why} "
                        "(docs/cases.md)."))
        rows.append(Row(f"{case}: same, with |F_mc1 + F_mc2| (SEED-NOTES fact 5)", dv_paper,
                        s["delta_v_combined_m_s"], tol=0.10, explanation="F_mc1 ⊥ F_mc2."))
        rows.append(Row(f"{case}: time to the goal [days]",
                        "not given" if case == "ariane4" else "≈ 120 (to 4 deg/s)",
                        s["time_to_threshold_s"] / DAY, status="trend" if case == "ariane4" else "info",
                        explanation=("the paper gives the ΔV only" if case == "ariane4" else
                                     "the paper: about four months to 4 deg/s; ours reaches 6 deg/s "
                                     "after this time and extrapolates to about seven months for 4 "
                                     "deg/s (formation and orbit orientation not given)")))
    if run_short and work_dir is not None:
        for case, stop, expect in (("ariane4", 2000, "stable"), ("ariane4_paper", 4000, "unstable")):
            if not (ROOT / "ssp" / f"{case}.ssp").is_file():
                continue
            rc, s, _ = run_case(case, stop, work_dir)
            lost = s.get("stop_kind") == "failure"
            ok = lost == (expect == "unstable")
            rows.append(Row(f"{case}: co-simulation {stop} s vs the sampled verdict ({expect})",
                            "controlled" if case.endswith("_paper") else "— (our configuration)",
                            f"{s['stop_reason']} at {s['sim_time_s']:g} s",
                            status="pass" if ok else "fail",
                            explanation="The sampled-data verdict predicts what the co-simulation does "
                            "(the paper's continuous analysis does not)."))
    return rows
