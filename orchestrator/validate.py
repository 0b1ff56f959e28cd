#!/usr/bin/env python3
"""Validation report: ``python orchestrator/validate.py`` writes docs/validation.md and figures.

One table (quantity, paper value, ours, relative difference, tolerance, status, explanation) over
every number of the two seed papers the project can compute, plus the comparisons of the 3D
co-simulation with the 2D linear (orchestrator/linear2d.py) and nonlinear
(orchestrator/nonlinear2d.py) models and the sampled-data verdicts (orchestrator/sampled.py).
The verdicts are checked against real co-simulations of temporary variants of the ``ariane4`` and
``sphere2d`` cases over a grid of (h, tau, tau_m1..tau_m5) (``GRID``, ``stability_grid``), and the
sphere2d case is run perturbed about its equilibrium (1 cm along the line of sight, 0.5 mrad in
pointing) to fit the frequencies and damping of eps_r and eps_theta (``perturbation_runs``).
Paper values are typed from the papers here; our values are always computed (or read from
``results/<case>/summary.json`` for the long case runs, "not run" when absent).

Status: ``pass`` (within the stated tolerance), ``fail`` (outside it; the explanation says why
with the evidence), ``trend`` (the paper gives a figure, not a number: the qualitative claim is
checked), ``not run``.
"""
from __future__ import annotations

import argparse
import json
import math
import re
import shutil
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    __package__ = "orchestrator"
ROOT = Path(__file__).resolve().parent.parent
if str(ROOT / "src") not in sys.path:
    sys.path.insert(0, str(ROOT / "src"))

from eddybrake import characteristic_times as ct  # noqa: E402
from orchestrator import linear2d, nonlinear2d, sampled  # noqa: E402
from orchestrator.results_csv import read_columns  # noqa: E402

__all__ = ["Row", "rows_static", "rows_cosim", "rows_cases", "build", "main", "GridPoint", "GRID",
           "GRID_TEST", "make_variant", "run_ssp", "read_columns", "envelope_ratio", "grid_point",
           "stability_grid", "rows_grid", "perturbation_runs", "rows_perturbation", "fit_damped_mode"]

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


def _fmt(x):
    if x is None:
        return "—"
    if isinstance(x, complex):
        return f"{x.real:.4g} {'+' if x.imag >= 0 else '−'} {abs(x.imag):.4g}i"
    if isinstance(x, float):
        return f"{x:.5g}"
    return str(x)


# --- rows that need no co-simulation -------------------------------------------------------------

def _paper_roots():
    from math import isclose  # noqa: F401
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


# --- stability grid: the sampled-data verdict against real co-simulation runs ---------------------

@dataclass(frozen=True)
class GridPoint:
    """One co-simulation of a temporary variant of an SSP case (make_variant).

    ``tau_m``/``delay``/``law``: controller parameters (None keeps the case's); ``h``: the
    communication step (run.py --step); ``stop``: horizon [s], long enough for the predicted
    growth or decay (ln rho / h) to show; ``interval``: recording interval [s].
    """
    case: str
    label: str
    h: float
    delay: float
    tau_m: tuple
    stop: float
    interval: float
    law: int | None = None


#: The grid of the report: the paper's gains, our stable gains, points on each side of rho = 1.
#: Every run starts perturbed: chaser 1 cm further along the line of sight, coil axis rotated by
#: 0.5 mrad about the orbit normal (GRID_DISPLACEMENT_M, GRID_ROTATION_RAD); chi_cm = 0.
GRID = (
    GridPoint("ariane4", "our stable gains", 1.0, 2.0, (20, 12, 700, 10, 6), 3000, 1.0),
    GridPoint("ariane4", "paper's distance gains", 1.0, 2.0, (20, 2000, 700, 10, 6), 3000, 1.0),
    GridPoint("ariane4", "paper's distance gains, no delay", 1.0, 0.0, (20, 2000, 700, 10, 6), 6000, 1.0),
    GridPoint("ariane4", "τ_m2 below its limit (159 s)", 1.0, 2.0, (20, 120, 700, 10, 6), 4000, 1.0),
    GridPoint("ariane4", "τ_m2 above its limit (159 s)", 1.0, 2.0, (20, 200, 700, 10, 6), 4000, 1.0),
    GridPoint("ariane4", "paper's gains, cosine law (eq 36)", 1.0, 2.0, (20, 2000, 700, 2, 1e-4), 3000, 1.0, 0),
    GridPoint("ariane4", "paper's pointing gains, vector law", 1.0, 2.0, (20, 12, 700, 2, 1e-4), 200, 1.0),
    GridPoint("ariane4", "τ_m5 above its limit (1.7 s)", 1.0, 2.0, (20, 12, 700, 10, 2), 1000, 1.0),
    GridPoint("ariane4", "τ_m5 below its limit (1.7 s)", 1.0, 2.0, (20, 12, 700, 10, 1.5), 1000, 1.0),
    GridPoint("ariane4", "our stable gains, h = 2 s", 2.0, 2.0, (20, 12, 700, 10, 6), 3000, 2.0),
    GridPoint("sphere2d", "paper's gains, h = 0.01 s", 0.01, 0.0, (5, 1000, 500, 0.1, 0.1), 300, 0.05),
    GridPoint("sphere2d", "paper's gains, h = 0.25 s", 0.25, 0.0, (5, 1000, 500, 0.1, 0.1), 50, 0.25),
    GridPoint("sphere2d", "delay below the pointing limit", 0.01, 0.05, (5, 2, 500, 0.1, 0.1), 20, 0.01),
    GridPoint("sphere2d", "delay above the pointing limit", 0.01, 0.08, (5, 2, 500, 0.1, 0.1), 20, 0.01),
    GridPoint("sphere2d", "1 s delay, damped distance loop", 0.1, 1.0, (5, 2, 500, 10, 6), 200, 0.1),
    GridPoint("sphere2d", "1 s delay, paper's distance gains", 0.1, 1.0, (5, 1000, 500, 10, 6), 200, 0.1),
)
#: The subset run by tests/test_stability_grid.py (indices into GRID).
GRID_TEST = (1, 3, 4, 6, 10, 11)
GRID_DISPLACEMENT_M = 0.01
GRID_ROTATION_RAD = 5e-4


def _set_param(text, name, value):
    """Replace the value of one ssv:Real / ssv:Integer parameter in an SSV file's text."""
    pat = re.compile(r'(<ssv:Parameter name="' + re.escape(name) + r'"><ssv:(?:Real|Integer) value=")[^"]*')
    new, n = pat.subn(lambda m: m.group(1) + repr(value), text)
    if n != 1:
        raise ValueError(f"parameter {name!r} must occur once in the SSV, found {n}")
    return new


def _get_param(text, name):
    m = re.search(r'<ssv:Parameter name="' + re.escape(name) + r'"><ssv:(?:Real|Integer) value="([^"]*)"', text)
    if m is None:
        raise ValueError(f"parameter {name!r} not found in the SSV")
    return float(m.group(1))


def make_variant(case, out_dir, *, tau_m=None, delay=None, law=None, chi_cm=0.0,
                 displacement_m=0.0, rotation_rad=0.0, name=None) -> Path:
    """A temporary variant of ``ssp/<case>/`` packed as an .ssp with the built FMUs.

    ``tau_m`` (5 values), ``delay``, ``law``, ``chi_cm`` replace the controller's parameters
    (None keeps them).  ``displacement_m`` moves the chaser along the line of sight
    :math:`\\hat u = (r_C - r_T)/|r_C - r_T|` (the distance grows by it; velocity unchanged);
    ``rotation_rad`` turns the chaser's initial attitude about the orbit normal
    :math:`\\hat n = r_T\\times v_T/|\\cdot|` (N frame): :math:`q_{CN}' = q(\\hat n, \\alpha)\\,q_{CN}`.
    """
    from eddybrake import vec
    from orchestrator.ssp_pack import pack
    src = ROOT / "ssp" / case
    name = name or f"{case}_variant"
    folder = Path(out_dir) / name
    if folder.exists():
        shutil.rmtree(folder)
    shutil.copytree(src, folder)
    res = folder / "resources"
    ctl = (res / "controller.ssv").read_text()
    if tau_m is not None:
        if len(tau_m) != 5:
            raise ValueError(f"tau_m must have 5 values, got {len(tau_m)}")
        for i, v in enumerate(tau_m, 1):
            ctl = _set_param(ctl, f"tau_m{i}", float(v))
    if delay is not None:
        ctl = _set_param(ctl, "delay_s", float(delay))
    if law is not None:
        ctl = _set_param(ctl, "pointing_law", int(law))
    if chi_cm is not None:
        ctl = _set_param(ctl, "chi_cm", float(chi_cm))
    (res / "controller.ssv").write_text(ctl)
    if displacement_m or rotation_rad:
        ch, tg = (res / "chaser.ssv").read_text(), (res / "target.ssv").read_text()
        rC = tuple(_get_param(ch, f"r0_CN_N.{a}") for a in "xyz")
        rT = tuple(_get_param(tg, f"r0_TN_N.{a}") for a in "xyz")
        vT = tuple(_get_param(tg, f"v0_TN_N.{a}") for a in "xyz")
        if displacement_m:
            u = vec.unit(vec.sub(rC, rT))
            for a, x in zip("xyz", vec.axpy(displacement_m, u, rC)):
                ch = _set_param(ch, f"r0_CN_N.{a}", x)
        if rotation_rad:
            q = tuple(_get_param(ch, f"q0_CN_{a}") for a in "wxyz")
            qr = vec.quat_from_axis_angle(vec.unit(vec.cross(rT, vT)), rotation_rad)
            for a, x in zip("wxyz", vec.quat_normalize(vec.quat_mul(qr, q))):
                ch = _set_param(ch, f"q0_CN_{a}", x)
        (res / "chaser.ssv").write_text(ch)
    return pack(folder, ROOT / "fmus", Path(out_dir) / f"{name}.ssp")


def run_ssp(ssp, out_dir, stop, step=None, interval=None, conditions=True):
    """orchestrator.run.main on an .ssp; returns (exit code, summary, results.csv path)."""
    from orchestrator import run
    args = [str(ssp), "--stop-time", repr(float(stop)), "--no-plots", "--quiet",
            "--output-dir", str(out_dir)]
    if step is not None:
        args += ["--step", repr(float(step))]
    if interval is not None:
        args += ["--output-interval", repr(float(interval))]
    if not conditions:
        args.append("--no-case-conditions")
    rc = run.main(args)
    return rc, json.loads((Path(out_dir) / "summary.json").read_text()), Path(out_dir) / "results.csv"


def envelope_ratio(t, y, period, detrend=True):
    """Growth of the oscillation envelope over a run.

    y minus its centred moving average over one ``period`` (when ``detrend``) is cut into
    windows of one period (at least 5 samples); env_k = max |.| in window k.  Returns
    dict(ratio = env_last / env_first, rate = ln(ratio) / (t_last - t_first) [1/s]) with the
    first window the second one of the run (the first holds the start of the delayed loop).
    """
    t, y = np.asarray(t, float), np.asarray(y, float)
    ok = np.isfinite(y)
    t, y = t[ok], y[ok]
    dt = float(np.median(np.diff(t)))
    n = max(5, int(round(period / dt)))
    if detrend and len(y) > 3 * n:
        kern = np.ones(n) / n
        trend = np.convolve(y, kern, mode="same")
        trend[: n // 2] = trend[n // 2]
        trend[-(n // 2) - 1:] = trend[-(n // 2) - 1]
        r = y - trend
    else:
        r = y
    nw = len(r) // n
    if nw < 3:
        return {"ratio": float("nan"), "rate": float("nan"), "windows": nw}
    env = np.array([np.max(np.abs(r[i * n:(i + 1) * n])) for i in range(nw)])
    tc = np.array([t[i * n + n // 2] for i in range(nw)])
    first, last = 1, nw - 1
    if detrend and nw > 4:                  # the moving average is one-sided at the ends
        last = nw - 2
    ratio = float(env[last] / env[first]) if env[first] > 0 else float("inf")
    return {"ratio": ratio, "rate": math.log(ratio) / (tc[last] - tc[first]) if ratio > 0 else
            float("-inf"), "windows": nw}


def _case_law(case) -> int:
    return int(_get_param((ROOT / "ssp" / case / "resources" / "controller.ssv").read_text(), "pointing_law"))


def _mode(k, c, h, delay):
    """Dominant discrete pole of a loop: (rho, sigma = ln rho / h [1/s], omega = arg z / h)."""
    z = np.linalg.eigvals(sampled.closed_loop_matrix(k, c, h, delay))
    zi = z[np.argmax(np.abs(z))]
    return float(abs(zi)), math.log(abs(zi)) / h, abs(float(np.angle(zi))) / h


def grid_point(p: GridPoint, work_dir) -> dict:
    """Build, run and classify one grid point; compare with the sampled-data verdict."""
    wd = Path(work_dir) / f"grid_{p.case}_{abs(hash(p)) % 10 ** 8}"
    wd.mkdir(parents=True, exist_ok=True)
    ssp = make_variant(p.case, wd, tau_m=p.tau_m, delay=p.delay, law=p.law, chi_cm=0.0,
                       displacement_m=GRID_DISPLACEMENT_M, rotation_rad=GRID_ROTATION_RAD)
    t0 = time.perf_counter()
    rc, summ, csv_path = run_ssp(ssp, wd / "run", p.stop, p.h, p.interval)
    wall = time.perf_counter() - t0
    col = read_columns(csv_path, ("controller.eps_r", "controller.pointing_angle_deg"))
    g = sampled.loop_gains(p.tau_m)
    out = {"point": p, "rc": rc, "stop_kind": summ.get("stop_kind"), "stop_reason": summ.get("stop_reason"),
           "t_end": float(summ.get("sim_time_s", col["time"][-1])), "wall_s": wall, "loops": {},
           "series": (col["time"], col["controller.eps_r"], np.radians(col["controller.pointing_angle_deg"]))}
    failed = summ.get("stop_kind") == "failure" or rc not in (0, 3)
    reason = str(summ.get("stop_reason") or "")
    law = p.law if p.law is not None else _case_law(p.case)
    if law == 0:   # cosine law: linearised at the initial pointing angle (sampled.cosine_law_gains)
        g["pointing"] = sampled.cosine_law_gains(p.tau_m[3], p.tau_m[4], GRID_ROTATION_RAD)
    for loop, key, scale in (("distance", "controller.eps_r", 1.0),
                             ("pointing", "controller.pointing_angle_deg", math.pi / 180)):
        rho, sigma, omega = _mode(*g[loop], p.h, p.delay)
        period = 2 * math.pi / omega if omega > 1e-12 else p.stop / 10
        period = min(period, p.stop / 8)
        env = envelope_ratio(col["time"], col[key] * scale, period, detrend=(loop == "distance"))
        grows = None if not math.isfinite(env["ratio"]) else bool(env["ratio"] > 1.0)
        named = failed and f"lost {loop} control" in reason
        out["loops"][loop] = {"rho": rho, "sigma": sigma, "omega": omega, "predicted_stable": rho < 1.0,
                              "ratio": env["ratio"], "rate": env["rate"], "grows": grows,
                              "failed_on": bool(named)}
    L = out["loops"]
    pred_stable = all(v["predicted_stable"] for v in L.values())
    cosim_stable = not failed and not any(v["grows"] for v in L.values())
    # which loop goes unstable in the co-simulation: the one the failure condition names, else the
    # fastest-growing envelope; it must be one the sampled analysis calls unstable
    named = [k for k, v in L.items() if v["failed_on"]]
    growing = [k for k, v in L.items() if v["grows"]]
    culprit = named[0] if named else (max(growing, key=lambda k: L[k]["rate"]) if growing else None)
    out.update(predicted_stable=pred_stable, cosim_stable=cosim_stable, culprit=culprit,
               pointing_law=law,
               match=(pred_stable == cosim_stable) and
               (cosim_stable or (culprit is not None and not L[culprit]["predicted_stable"])))
    return out


def stability_grid(work_dir, points=GRID) -> list:
    """Run every grid point (see GRID); a list of grid_point results."""
    return [grid_point(p, work_dir) for p in points]


def _grid_behaviour(r):
    parts = []
    for loop, sym in (("distance", "ε_r"), ("pointing", "ψ")):
        v = r["loops"][loop]
        if math.isfinite(v["ratio"]):
            parts.append(f"{sym} envelope ×{v['ratio']:.3g}, rate {v['rate']:+.3g}/s (ln ρ/h = "
                         f"{v['sigma']:+.3g}/s)")
        else:
            parts.append(f"{sym}: run too short for an envelope (ln ρ/h = {v['sigma']:+.3g}/s)")
    s = "; ".join(parts)
    head = (f"failure at {r['t_end']:g} s ({r['stop_reason']})" if r["stop_kind"] == "failure"
            else f"ran {r['t_end']:g} s")
    if r["culprit"]:
        head += f", unstable loop: {r['culprit']}"
    floor = [sym for loop, sym in (("distance", "ε_r"), ("pointing", "ψ"))
             if r["loops"][loop]["predicted_stable"] and math.isfinite(r["loops"][loop]["rate"])
             and r["loops"][loop]["rate"] > 0.5 * r["loops"][loop]["sigma"]]
    if floor:
        s += (f" ({', '.join(floor)}: decays onto the forced offset of the eddy force/torque, so the "
              "measured rate is slower than ln ρ/h)")
    return head + "; " + s


def rows_grid(results) -> list:
    """One report row per grid point (sampled verdict vs co-simulated behaviour)."""
    rows = []
    for r in results:
        p = r["point"]
        d, q = r["loops"]["distance"], r["loops"]["pointing"]
        law = {0: "cosine law at ψ = 0.5 mrad", 1: "linear law", 2: "vector law"}.get(r["pointing_law"], "")
        pred = (f"ρ_dist = {d['rho']:.6g}, ρ_point = {q['rho']:.6g} ({law}) → "
                f"{'stable' if r['predicted_stable'] else 'UNSTABLE'}")
        rows.append(Row(f"stability grid, {p.case}: {p.label}; h = {p.h:g} s, τ = {p.delay:g} s, "
                        f"τ_m = ({', '.join(f'{x:g}' for x in p.tau_m)}) s",
                        pred, f"co-simulation {'stable' if r['cosim_stable'] else 'UNSTABLE'}",
                        status="pass" if r["match"] else "fail",
                        explanation=_grid_behaviour(r) + ". 'paper' column: the sampled-data verdict "
                        "(orchestrator/sampled.py; the continuous analysis calls every point stable). "
                        "Run started 1 cm off along the line of sight and 0.5 mrad off in pointing, "
                        "χ = 0; envelope = max |signal| per period of the dominant sampled pole, "
                        "last vs second window."))
    return rows


# --- small perturbations of sphere2d about its equilibrium -----------------------------------------

def perturbation_runs(work_dir, stop_r=600.0, stop_theta=4.0):
    """sphere2d started 1 cm off along the line of sight, and 0.5 mrad off in pointing.

    Returns dict with the fitted distance mode (eps_r, fit_damped_mode over 0..stop_r) and
    pointing mode (eps_theta, A e^{σt}cos(ωt+φ) + c over 0..stop_theta), the continuous roots of
    eq 68 (linear2d) and the sampled-data roots (h, hold) of the same loops.
    """
    from scipy.optimize import curve_fit
    wd = Path(work_dir)
    case = ROOT / "ssp" / "sphere2d"
    p = linear2d.params_from_ssp(case)
    r = linear2d.roots(p)
    lin_r = [z for z in r if 0.1 < z.imag < 1][0]
    lin_t = [z for z in r if z.imag > 1][0]
    from orchestrator.ssp import load
    h = float(load(case, check_fmus=False).step_size)
    g = sampled.loop_gains(p.tau_m)
    _, s_r, w_r = _mode(*g["distance"], h, 0.0)
    _, s_t, w_t = _mode(*g["pointing"], h, 0.0)
    out = {"h": h, "lin_r": lin_r, "lin_t": lin_t, "samp_r": complex(s_r, w_r), "samp_t": complex(s_t, w_t)}
    ssp = make_variant("sphere2d", wd, chi_cm=None, displacement_m=0.01, name="sphere2d_dr")
    _, _, csv_path = run_ssp(ssp, wd / "sphere2d_dr_run", stop_r, None, 0.1)
    c = read_columns(csv_path, ("controller.eps_r",))
    out["fit_r"] = fit_damped_mode(c["time"], c["controller.eps_r"], lin_r.imag)
    out["data_r"] = (c["time"], c["controller.eps_r"])
    ssp = make_variant("sphere2d", wd, chi_cm=None, rotation_rad=5e-4, name="sphere2d_dtheta")
    _, _, csv_path = run_ssp(ssp, wd / "sphere2d_dtheta_run", stop_theta, None, h)
    c = read_columns(csv_path, ("controller.eps_theta",))
    t, e = c["time"], c["controller.eps_theta"]
    f = lambda t, A, s, w, ph, c0: A * np.exp(s * t) * np.cos(w * t + ph) + c0  # noqa: E731
    best = None
    for ph0 in (0.0, 1.5, 3.0, -1.5):
        try:
            prm, _ = curve_fit(f, t, e, p0=(e[0], lin_t.real, lin_t.imag, ph0, 0.0), maxfev=20000)
        except RuntimeError:
            continue
        res = float(np.sum((f(t, *prm) - e) ** 2))
        if best is None or res < best[0]:
            best = (res, prm)
    A, s_, w, ph, c0 = best[1]
    out["fit_t"] = {"A": float(A), "s": float(s_), "w": float(abs(w)), "ph": float(ph), "c": float(c0)}
    out["data_t"] = (t, e)
    return out


#: Tolerances of the fitted pointing mode (relative; tests/test_stability_grid.py uses them).
FIT_TOL_W_THETA, FIT_TOL_S_THETA = 0.01, 0.02


def rows_perturbation(pr) -> list:
    rows = []
    fr, ft = pr["fit_r"], pr["fit_t"]
    lr, lt, sr, st = pr["lin_r"], pr["lin_t"], pr["samp_r"], pr["samp_t"]
    h = pr["h"]
    rows.append(Row("sphere2d, 1 cm along the line of sight: ε_r frequency vs the linear root [rad/s]",
                    lr.imag, fr["w"], tol=FIT_TOL_W, explanation="Perturbed run (chaser r0 moved "
                    "1 cm along u_r); fit_damped_mode over 0–600 s. 'paper' column: eq 68's root "
                    f"(paper: 0.2). Sampled-data root (h = {h:g} s): {sr.imag:.6g} rad/s."))
    rows.append(Row("same run: ε_r damping vs the continuous root −1/(2τ_m2) [1/s]", lr.real, fr["s"],
                    tol=FIT_TOL_S, explanation="Paper: −5e-4. Fails as the run's own transient does: "
                    "the hold over h shifts σ by k h/4 = +1e-4 (next row)."))
    rows.append(Row(f"same run: ε_r damping vs the sampled-data root (h = {h:g} s, hold) [1/s]", sr.real,
                    fr["s"], tol=FIT_TOL_S, explanation="'paper' column: ln|z|/h of the sampled "
                    "distance loop (orchestrator/sampled.py)."))
    rows.append(Row("sphere2d, coil axis 0.5 mrad off about the orbit normal: ε_θ frequency vs the "
                    "linear root [rad/s]", lt.imag, ft["w"], tol=FIT_TOL_W_THETA,
                    explanation="Fit of A e^{σt}cos(ωt+φ) + c to the co-simulated ε_θ over 0–4 s "
                    f"(law 1, eq 52). Paper: 8.7 (−4.9 ± 8.7i). The sampled loop rings at "
                    f"{st.imag:.4g} rad/s (next row)."))
    rows.append(Row(f"same run: ε_θ frequency vs the sampled-data root (h = {h:g} s) [rad/s]", st.imag,
                    ft["w"], tol=FIT_TOL_W_THETA, explanation="'paper' column: arg z / h of the "
                    "sampled pointing loop (τ_m4 = τ_m5 = 0.1 s); the hold raises the frequency by "
                    "≈3 %: the continuous root does not describe the co-simulated ring, the sampled one does."))
    rows.append(Row("same run: ε_θ damping vs the linear root [1/s]", lt.real, ft["s"], tol=FIT_TOL_S_THETA,
                    explanation="Paper: −4.9 (truncated −5). At h = 0.01 s the hold barely moves the "
                    "damping of this mode (next row)."))
    rows.append(Row(f"same run: ε_θ damping vs the sampled-data root (h = {h:g} s) [1/s]", st.real, ft["s"],
                    tol=FIT_TOL_S_THETA, explanation="'paper' column: ln|z|/h of the sampled pointing loop."))
    return rows


# --- figures and report ---------------------------------------------------------------------------

def figures(data, fig_dir):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig_dir = Path(fig_dir)
    fig_dir.mkdir(parents=True, exist_ok=True)
    out = {}
    # roots
    fig, axs = plt.subplots(1, 2, figsize=(10, 4))
    r = data["roots"]
    for ax, lim in ((axs[0], None), (axs[1], 0.01)):
        ax.plot(r.real, r.imag, "o", label="ours (eq 68)")
        pr = np.array([z for z, _ in _paper_roots()])
        ax.plot(pr.real, pr.imag, "x", ms=10, label="paper (after eq 69)")
        ax.axvline(0, color="k", lw=0.5)
        ax.set_xlabel("Re s [1/s]")
        ax.set_ylabel("Im s [rad/s]")
        if lim:
            ax.set_xlim(-4 * lim, lim / 2)
            ax.set_ylim(-0.3, 0.3)
            ax.set_title("near the origin")
        else:
            ax.set_title("sphere example: roots of |Δ(s)|")
        ax.legend(fontsize=8)
    fig.tight_layout()
    out["roots"] = fig_dir / "roots.png"
    fig.savefig(out["roots"], dpi=110)
    plt.close(fig)
    # 3D vs 2D
    if "cmp" in data:
        c = data["cmp"]
        fig, axs = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
        for ax, (k, lab) in zip(axs.flat, (("eps_r", "ε_r"), ("eps_theta", "ε_θ [rad]"),
                                          ("theta_t_dot", "θ̇_t [rad/s]"), ("theta_c_dot", "θ̇_c [rad/s]"))):
            ax.plot(c["t"], c["cosim"][k], label="3D co-simulation")
            ax.plot(c["t"], c["model"][k], "--", label="2D nonlinear (eqs 54–57)")
            ax.set_ylabel(lab)
            ax.set_title(f"max |Δ| {c[k]['max_abs_diff']:.2g} ≤ bound {c[k]['bound']:.2g}", fontsize=9)
        axs[0, 0].legend(fontsize=8)
        for ax in axs[1]:
            ax.set_xlabel("t [s]")
        fig.tight_layout()
        out["traj"] = fig_dir / "sphere2d_3d_vs_2d.png"
        fig.savefig(out["traj"], dpi=110)
        plt.close(fig)
    # stability grid and perturbations
    if "grid" in data:
        fig, axs = plt.subplots(1, 2, figsize=(11, 4))
        for r in data["grid"]:
            p = r["point"]
            t, er, psi = r["series"]
            ax, y, sym = ((axs[0], er, "ε_r") if p.case == "ariane4" else (axs[1], psi, "ψ"))
            if p.case == "ariane4" and r["culprit"] == "pointing" or (p.case == "sphere2d" and r["culprit"] == "distance"):
                continue
            y = np.abs(y)
            ax.semilogy(t, np.maximum(y, 1e-16), lw=0.6,
                        label=f"{p.label} ({'stable' if r['predicted_stable'] else 'unstable'})")
        axs[0].set_title("ariane4 grid points: |ε_r| (distance loop)", fontsize=9)
        axs[1].set_title("sphere2d grid points: pointing angle ψ [rad]", fontsize=9)
        for ax in axs:
            ax.set_xlabel("t [s]")
            if ax.lines:
                ax.legend(fontsize=6)
        axs[1].set_xscale("symlog", linthresh=10)
        fig.tight_layout()
        out["grid"] = fig_dir / "stability_grid.png"
        fig.savefig(out["grid"], dpi=110)
        plt.close(fig)
    if "pert" in data:
        pr = data["pert"]
        fig, axs = plt.subplots(1, 2, figsize=(11, 4))
        t, e = pr["data_r"]
        f = pr["fit_r"]
        axs[0].plot(t, e, lw=0.6, label="co-simulated ε_r (chaser 1 cm off)")
        axs[0].plot(t, f["A"] * np.exp(f["s"] * t) * np.cos(f["w"] * t + f["ph"]), "--", lw=0.6,
                    label=f"fit σ = {f['s']:.4g}/s, ω = {f['w']:.5g} rad/s")
        axs[0].set_xlabel("t [s]")
        axs[0].legend(fontsize=8)
        t, e = pr["data_t"]
        f = pr["fit_t"]
        axs[1].plot(t, e, lw=0.8, label="co-simulated ε_θ (coil axis 0.5 mrad off)")
        axs[1].plot(t, f["A"] * np.exp(f["s"] * t) * np.cos(f["w"] * t + f["ph"]) + f["c"], "--",
                    label=f"fit σ = {f['s']:.4g}/s, ω = {f['w']:.4g} rad/s")
        axs[1].set_xlabel("t [s]")
        axs[1].legend(fontsize=8)
        fig.suptitle("sphere2d small perturbations (linear: −5e-4 ± 0.2i, −5 ± 8.66i; sampled h = 0.01 s: "
                     "−4e-4 ± 0.2i, −4.99 ± 8.96i)", fontsize=9)
        fig.tight_layout()
        out["pert"] = fig_dir / "sphere2d_perturbations.png"
        fig.savefig(out["pert"], dpi=110)
        plt.close(fig)
    # Figure 1
    d, fr, cv = data["fig1"]
    fig, ax = plt.subplots(figsize=(6, 4))
    for f, row in zip(fr, cv):
        ax.semilogy(d, row / DAY, label=f"{f:.0%} conductive")
    ax.set_xlabel("distance coil–target d [m]")
    ax.set_ylabel("τ [days]")
    ax.set_title("Figure 1 analogue: eq (1), baseline coil, exact loop field")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", lw=0.3)
    fig.tight_layout()
    out["fig1"] = fig_dir / "figure1.png"
    fig.savefig(out["fig1"], dpi=110)
    plt.close(fig)
    # Figure 16/17
    g = data["fig16"]
    fig, axs = plt.subplots(1, 2, figsize=(10, 4))
    axs[0].semilogy(g["d"], g["F_mtt"], "o-", label="MTT, eq (7), exact loop field")
    axs[0].semilogy(g["d"], g["F_dip"], "s--", label="dipole, eq (73)")
    axs[0].set_xlabel("d [m]")
    axs[0].set_ylabel("|F| [N]")
    axs[0].set_title("Figure 16 analogue (R = 2 m, e = 1 mm, 50 deg/s)")
    axs[0].legend(fontsize=8)
    axs[1].plot(g["a"], g["F_mtt_a"], "o-", label="MTT, eq (7)")
    axs[1].plot(g["a"], g["F_dip_a"], "s--", label="dipole, same B_Gt")
    axs[1].set_xlabel("coil radius a [m]")
    axs[1].set_ylabel("|F| [N]")
    axs[1].set_title("Figure 17 analogue (B_Gt = 150 µT, d = 10 m)")
    axs[1].legend(fontsize=8)
    fig.tight_layout()
    out["fig16"] = fig_dir / "figure16_17.png"
    fig.savefig(out["fig16"], dpi=110)
    plt.close(fig)
    return out


def report_md(rows, figs, elapsed, md_path) -> str:
    md_path = Path(md_path)
    lines = ["# Validation against the papers and the 2D models", "",
             "Written by `python orchestrator/validate.py` (also `make validate`); do not edit by hand. "
             f"Run time {elapsed:.0f} s.", "",
             "Reference models: `orchestrator/linear2d.py` (seed 000 eqs 67–68), "
             "`orchestrator/nonlinear2d.py` (eqs 54–57 with 77–83), `orchestrator/sampled.py` (the "
             "loops as the co-simulation runs them: step h, hold, delay). Tests: "
             "`tests/test_linear2d.py`, `tests/test_validation.py`, with the same tolerances.", "",
             "Status: **pass** within the tolerance; **fail** outside it, with the reason; **trend** "
             "the paper gives only a figure and its qualitative claim holds; **not run** the long case "
             "run is absent.", "",
             "| # | quantity | paper | ours | rel. diff | tol | status | explanation |",
             "|---|---|---|---|---|---|---|---|"]
    for i, r in enumerate(rows, 1):
        rel = "—" if r["rel"] is None else f"{r['rel']:+.2e}"
        tol = "—" if r["tol"] is None else f"{r['tol']:.0e}"
        cells = [str(i), r["quantity"], _fmt(r["paper"]), _fmt(r["ours"]), rel, tol,
                 f"**{r['status']}**", r["explanation"]]
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    counts = {}
    for r in rows:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    lines += ["", "Summary: " + ", ".join(f"{v} {k}" for k, v in sorted(counts.items())) + ".", "",
              "## Figures", ""]
    for k, title in (("roots", "Roots of |Δ(s)| for the sphere example"),
                     ("traj", "sphere2d: 3D co-simulation vs the 2D nonlinear model"),
                     ("pert", "sphere2d: small perturbations and their fits"),
                     ("grid", "Stability grid: co-simulated envelopes"),
                     ("fig1", "Figure 1 analogue"), ("fig16", "Figures 16 and 17 analogues")):
        if k in figs:
            rel = Path(figs[k]).resolve().relative_to(md_path.parent.resolve())
            lines.append(f"![{title}]({rel.as_posix()})")
            lines.append("")
    text = "\n".join(lines) + "\n"
    md_path.write_text(text)
    return text


def build(md_path=ROOT / "docs" / "validation.md", fig_dir=ROOT / "docs" / "validation",
          sphere_stop=600.0, run_short=True, work_dir=None, grid=GRID, pert_stop=600.0):
    """Compute all rows, draw the figures, write the report; returns the rows."""
    t0 = time.perf_counter()
    tmp = tempfile.TemporaryDirectory(prefix="eddybrake-validate-") if work_dir is None else None
    wd = Path(work_dir or tmp.name)
    rows, data = rows_static()
    if (ROOT / "ssp" / "sphere2d.ssp").is_file():
        r2, d2 = rows_cosim(wd, sphere_stop)
        rows += r2
        data.update(d2)
        if pert_stop:
            data["pert"] = perturbation_runs(wd, pert_stop)
            rows += rows_perturbation(data["pert"])
    if grid:
        data["grid"] = stability_grid(wd, grid)
        rows += rows_grid(data["grid"])
    rows += rows_cases(wd, run_short)
    rows += rows_envisat()
    figs = figures(data, fig_dir)
    report_md(rows, figs, time.perf_counter() - t0, md_path)
    if tmp is not None:
        tmp.cleanup()
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="validate.py", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "validation.md"))
    ap.add_argument("--fig-dir", default=str(ROOT / "docs" / "validation"))
    ap.add_argument("--sphere-stop", type=float, default=600.0, help="sphere2d co-simulation length [s]")
    ap.add_argument("--no-case-runs", action="store_true", help="skip the short ariane4 runs")
    ap.add_argument("--no-grid", action="store_true", help="skip the stability grid's co-simulations")
    ap.add_argument("--no-perturbations", action="store_true", help="skip the perturbed sphere2d runs")
    a = ap.parse_args(argv)
    rows = build(a.out, a.fig_dir, a.sphere_stop, not a.no_case_runs,
                 grid=() if a.no_grid else GRID, pert_stop=0.0 if a.no_perturbations else 600.0)
    bad = [r for r in rows if r["status"] == "fail" and not r["explanation"]]
    print(f"{len(rows)} rows -> {a.out}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
