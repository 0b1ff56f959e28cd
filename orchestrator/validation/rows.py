"""The rows of docs/validation.md that need no stability grid: paper numbers recomputed, the sphere2d
co-simulation against the 2D models, the case runs (results/<case>/summary.json) and Envisat.

A row is a :class:`Row` (quantity, paper value, ours, relative difference, tolerance, status,
explanation); orchestrator/validate.py collects them and orchestrator/validation/report.py writes
the table.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]

from eddybrake import characteristic_times as ct  # noqa: E402
from orchestrator import linear2d, nonlinear2d, sampled  # noqa: E402

DAY = 86400.0


#: ``like`` left at this value: the like-for-like value is ``ours`` (we run the paper as written)
SAME = object()

#: Status of a check row (no paper number: our model against a reference model or a stated value)
_CHECK_STATUS = {"pass": "consistent", "fail": "inconsistent"}


class Row(dict):
    """One table row.

    ``paper``: the paper's printed value or claim (for ``kind="check"`` rows: the reference the
    row compares with, named in the quantity); ``like``: ours computed like for like, with the
    paper's law, gains, inputs and reading (default: ``ours`` itself, when our configuration is
    the paper's); ``ours``: our configuration or reading where it differs.  ``rel`` and the
    status judge ``like`` against ``paper``: **pass** only for a number reproduced like for like.
    ``kind``: "paper" (a published number or claim), "check" (no published number: status
    consistent / inconsistent) or "info".
    """

    def __init__(self, quantity, paper, ours, tol=None, status=None, explanation="", rel=None,
                 like=SAME, kind="paper"):
        same = like is SAME
        if same:
            like = ours
        if rel is None and isinstance(paper, (int, float)) and isinstance(like, (int, float)) and paper \
                and not isinstance(paper, bool) and not isinstance(like, bool):
            rel = (like - paper) / abs(paper)
        if status is None:
            status = "pass" if (rel is not None and tol is not None and abs(rel) <= tol) else "fail"
        if kind == "check":
            status = _CHECK_STATUS.get(status, status)
        super().__init__(quantity=quantity, paper=paper, like=like, ours=None if same else ours,
                         rel=rel, tol=tol, status=status, explanation=explanation, kind=kind)


# --- rows that need no co-simulation -------------------------------------------------------------

def _paper_roots():
    return [(0j, 1e-6), (complex(-4.9, 8.7), (0.1, 0.1)), (complex(-4.9, -8.7), (0.1, 0.1)),
            (complex(-0.0005, 0.2), (1e-4, 0.1)), (complex(-0.0005, -0.2), (1e-4, 0.1)),
            (complex(-0.002, 0), (1e-3, 1e-3)), (complex(-0.00002, 0), (1e-5, 1e-5))]


def rows_static(ssp_sphere=ROOT / "ssp" / "sphere2d") -> tuple[list, dict]:
    """Rows from the core and the reference models alone; returns (rows, data for figures)."""
    rows, data = [], {}
    ex = ct.sphere_example()
    m_printed = ct.sphere_tensor_scalar(3.5e7, 1.0, 3e-3, 0.95)
    rows.append(Row("sphere tensor M (eq 69) [S m^4] from the printed inputs R = 1 m, e = 3 mm, "
                    "σ = 3.5e7 S/m, μ_eff = 0.95", 3.343e6, ex.M_eff, like=m_printed, tol=2e-4,
                    explanation="(2π/3)σR⁴e μ_eff with the text's R = 1 m is 16× smaller than the "
                    "printed tensor. 'ours': the same formula with R = 2 m (next row), which the cases use."))
    rows.append(Row("same, read with R = 2 m (the appendix sphere; SEED-NOTES fact 1)", 3.343e6, ex.M_eff,
                    tol=2e-4, explanation="Eq 69 needs R = 2 m; the appendix's sphere (Figs 16–17) is also "
                    "2 m. The reading every sphere2d number below rests on."))
    rows.append(Row("m_t of the R = 2 m aluminium shell [kg] vs the SEED-NOTES hand value", 407.0, ex.m_t,
                    tol=1.5e-3, kind="check",
                    explanation="Not printed in the paper; SEED-NOTES fact 1 hand value. 4πR²eρ, ρ = 2700."))
    rows.append(Row("I_t of the shell [kg m²] vs the SEED-NOTES hand value", 1086.0, ex.I_tz, tol=1.5e-3,
                    kind="check", explanation="Not printed in the paper; SEED-NOTES fact 1. (2/3) m R²."))
    p = linear2d.params_from_ssp(ssp_sphere)
    for name, eq, mine, case in (("τ_t", 78, ex.tau_t, p.tau_t), ("τ_r", 80, ex.tau_r, p.tau_r),
                                 ("τ_c", 83, ex.tau_c, p.tau_c)):
        rows.append(Row(f"{name} (eq {eq}) [s], sphere example: case file vs eq {eq}", mine, case,
                        tol=2e-4, kind="check", explanation=f"The paper prints no value. 'paper' column: eq {eq} written with "
                        "R, e, σ (characteristic_times); 'like for like': the 2D model's form from the case's "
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
        expl = ("tolerance: one unit of the last printed digit (real, imaginary). Printed tensor "
                "(eq 69) and gains; m_t, I_t of the R = 2 m shell (not printed).")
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
                            status=("pass" if lv["stable"] else "fail") if paper_case else "info",
                            kind="paper" if paper_case else "info", explanation=expl))
        if "cosine_critical_angle_deg" in v:
            rows.append(Row(f"{case}: cosine pointing law (eq 36), critical angle",
                            "stable", f"unstable above ψ = {v['cosine_critical_angle_deg']:.3f}°",
                            status="fail", explanation="Effective rate gain sin²ψ/τ_m5 with τ_m5 = 1e-4 s "
                            "(SEED-NOTES fact 4: ~0.45°)."))
    rows.append(Row("distance loop ρ, τ_m = (20, 2000) s, h = 1 s, no delay (SEED-NOTES fact 4)",
                    1.00037, sampled.spectral_radius(1 / 400, 1 / 2000, 1.0, 0.0), tol=1e-5, kind="check",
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
    rows.extend(_seed000_extra_rows())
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


def _seed000_extra_rows():
    """Seed 000 numbers beyond the 2D example: the ⊥ configuration (§IV.A.1) and the Ariane-4
    tensor (eq 70) and conductive share (§V.A)."""
    from eddybrake import tensor_fem as tf
    from eddybrake.coil import loop_field_and_jacobian
    rows = []
    # ⊥ configuration: the field at the target with the coil axis across the line of sight
    d = 10.0
    b_par = loop_field_and_jacobian(500, 115.0, 1.65, (0, 0, 0), (1, 0, 0), (d, 0, 0))[0]
    b_perp = loop_field_and_jacobian(500, 115.0, 1.65, (0, 0, 0), (0, 1, 0), (d, 0, 0))[0]
    ratio = float(np.linalg.norm(b_perp) / np.linalg.norm(b_par))
    rows.append(Row("⊥ configuration (seed 000 §IV.A.1): |B| at the target vs the ∥ configuration, "
                    "baseline coil at 10 m", 0.5, ratio, like=0.5, tol=0.01,
                    explanation="'like for like': the paper's dipole field (eq 72), on the axis 2× its "
                    "value across it, exactly; 'ours': the exact loop field (a = 1.65 m, 500 × 115 A) "
                    f"with the axis across the line of sight vs along it, {ratio:.4f} at 10 m."))
    rows.append(Row("⊥ configuration: characteristic time of the de-tumbling vs the ∥ configuration",
                    "÷ 4", f"× {ratio ** -2:.3g} (exact loop fields)",
                    like=f"× {1.0 / (1.0 - 0.75):g} (eq 77 at ε_θ = 90°, dipole)", status="fail",
                    explanation="The torque goes with B²: half the field is a quarter of the torque, so the "
                    "time is multiplied by four (eq 77's factor 1 − ¾ sin²ε_θ = ¼ at 90°), not divided "
                    "as the text says."))
    # sec. III.C.1: the inaccuracies chi_cm from the sensor accuracies
    rows.append(Row("χ_cm for range (seed 000 §IV.C.1): 'a few centimeters or less at 10 m'", 0.001, 0.01 / 10.0,
                    tol=0.05, explanation="1 cm at the 10 m baseline distance, as the text reasons."))
    rows.append(Row("χ_cm for attitude (seed 000 §IV.C.1): '1 degree or less'", 0.003, 1.0 / 360.0, tol=0.1,
                    explanation="1° of a full turn, 0.28 %, printed to one digit; the text gives no formula."))
    # sec. IV.D: the orbital period as printed, tau = 2 pi R^3 / mu (dimensionally s^2)
    R700 = 6378.137e3 + 700e3
    rows.append(Row("orbital period τ_⊕ = 2πR³/μ as printed (seed 000 §IV.D), 700 km: 'of the order of one hour'",
                    "≈ 1 h", f"{2 * math.pi * math.sqrt(R700 ** 3 / 398600.44e9) / 3600:.2f} h with 2π√(R³/μ)",
                    like=f"{2 * math.pi * R700 ** 3 / 398600.44e9:.3g} s² (not a time)", status="fail",
                    explanation="The printed formula lacks the square root; with it the period is of the order "
                    "of an hour in LEO (and a day in GEO) as the text says."))
    # eq 70: the Ariane-4 H10 tensor; the paper's tank geometry is in its refs [22, 48], not here
    M = np.diag(tf.magnetic_tensor(tf.ariane4_h10_model()))
    rows.append(Row("Ariane-4 tensor M_xx = M_yy (seed 000 eq 70) [S m^4]", 5.908e6, float(M[0]),
                    like="not computable (tank geometry not given)", status="fail",
                    explanation="'ours': bar-grid FEM (eq 55 of seed 001) of two 2 mm aluminium capsules "
                    "R = 1.3 m, cylinders 4.0 / 0.6 m, not connected (our reading of public data, "
                    f"docs/physics/tensor_fem.md): {M[0] / 5.908e6 - 1:+.0%}. M_xx/M_zz = 3.03 of eq 70 "
                    "is out of reach of any uniform thin capsule (< 2); the cases use eq 70 as printed."))
    rows.append(Row("Ariane-4 tensor M_zz (seed 000 eq 70) [S m^4]", 1.951e6, float(M[2]),
                    like="not computable (tank geometry not given)", status="info", kind="info",
                    explanation=f"'ours' {M[2] / 1.951e6 - 1:+.1%}, but the 2 mm wall was chosen to match "
                    "it: not a prediction."))
    R, e, rho = 1.3, 2.0e-3, 2700.0
    area = sum(2 * math.pi * R * L + 4 * math.pi * R * R for L in (4.0, 0.6))
    rows.append(Row("Ariane-4 conductive share of the 2154 kg stage (seed 000 §V.A) [%]", 32.0,
                    100.0 * area * e * rho / 2154.0, like="not computable (tank geometry not given)",
                    status="fail", explanation="'ours': the two 2 mm aluminium capsules of the tensor "
                    f"model above, {area * e * rho:.0f} kg. The paper's 32 % (ref [48]) would be "
                    f"{0.32 * 2154:.0f} kg of aluminium, i.e. thicker walls or more metal than the tanks."))
    return rows


def _envisat_rows():
    """Seed 001 numbers that need no simulation: K_NI (sec. 3.4.1-2), the thresholds (eqs 44, 46),
    the tensor and conductive mass (eq 58), the decay times and period growth (eqs 60, 63)."""
    from eddybrake import energy as en
    from eddybrake import tensor_fem as tf
    rows = []
    I = (129180.25, 124801.21, 16979.74)
    mu, Re = 0.3986e15, 6378.137e3
    n = math.sqrt(mu / (Re + 770e3) ** 3)
    d2r = math.pi / 180
    du = en.potential_ni_range(*I, n)[2]
    for name, eul, w, paper in (("case 1", (0.3, 1.0, 88.0), (0.05, 0.05, 0.05), 0.2541),
                                ("case 2", (0.3, 100.0, 88.0), (1.0, 1.0, 1.0), 45.58),
                                ("case 3 (2013)", (90.0, 62.0, 0.0), (1.2535, 0.0, 2.3575), 140.06)):
        R = np.array(en.dcm_OT_euler132(*(x * d2r for x in eul)))
        wT = R.T @ (np.array(w) * d2r)
        K = en.kinetic_energy_ni(tuple(tuple(r) for r in np.diag(I)), tuple(wT),
                                 tuple(tuple(r) for r in R), n)
        rows.append(Row(f"Envisat K_NI {name} (seed 001 §3.4.1, eq 33) [J]", paper, K, tol=5e-3,
                        explanation="Eq 33 with the printed rates read as ω_bi in orbital components "
                        "(docs/physics/energy.md reading 4); no reading of ω_bi reproduces it "
                        "(tests/test_energy.py xfail). Next row: the reading that does for cases 2 and 3."))
        Kp = en.kinetic_energy(tuple(tuple(r) for r in np.diag(I)), tuple(wT))
        last = name.startswith("case 1")
        rows.append(Row(f"Envisat K_NI {name} read as K = ½ω·Iω of the printed rates (= eq 33 with the "
                        "rates taken as ω_b0)", paper, Kp, tol=5e-3,
                        explanation=("Case 1 does not follow in this reading either (0.103 J with body "
                                     "components). With the true range of U_NI, 0.2449 J (eq 44 row), the "
                                     "printed 0.2541 J is above the upper limit: the case-1 argument for a "
                                     "bounded motion fails on the paper's own numbers (docs/envisat.md).")
                                    if last else
                                    f"Printed value reproduced to {Kp / paper - 1:+.2%} (tests/test_energy.py); "
                                    "K_NI proper is the row above (docs/envisat.md)."))
    Rf = np.diag((1000.0, 1000.0, 10000.0))
    n_f = math.sqrt(mu / (Re + 760e3) ** 3)
    Rm = np.array(en.dcm_OT_euler132(*(0.1 * d2r,) * 3))
    wTf = Rm.T @ (np.array((0.5, 0.5, 0.5)) * d2r)
    K_f = en.kinetic_energy_ni(tuple(tuple(r) for r in Rf), tuple(wTf), tuple(tuple(r) for r in Rm), n_f)
    du2 = en.potential_ni_range(1000.0, 1000.0, 10000.0, n_f)[2]
    rows.append(Row("flat satellite K_NI (seed 001 §3.4.2, eq 45 inertia, 760 km) [J]", 0.029, K_f, tol=5e-3,
                    explanation=f"19× the printed value; even K = ½ω·Iω of the printed rates is 0.457 J. The "
                    f"printed 0.029 J is itself above the true range of U_NI ({du2:.4g} J, next rows): the "
                    "'bounded' argument of §3.4.2 fails on the paper's own numbers. Eq 45's inertia also "
                    "violates I₁ + I₂ ≥ I₃ (not a rigid body; docs/envisat.md)."))
    rows.append(Row("Envisat threshold ΔU_NI (seed 001 eq 44) [J]", 0.48, du, tol=0.01,
                    explanation="max − min of eq (34) at 770 km is 2n²(I_max − I_min); the printed "
                    f"0.48 J is {0.48 / du:.2f}× ours ({2 * du:.3g} J without eq 34's 1/2 does not round "
                    "to 0.48)."))
    rows.append(Row("flat satellite threshold (seed 001 eq 46) [J]", 0.036, du2, tol=0.01,
                    explanation=f"Printed / ours = {0.036 / du2:.2f}, not the {0.48 / du:.2f} of eq 44: no "
                    f"single factor explains both ({2 * du2:.3g} J without the 1/2)."))
    for lab, Iq, nq, pr in (("eq 44", I, n, 0.48), ("eq 46", (1000.0, 1000.0, 10000.0), n_f, 0.036)):
        rows.append(Row(f"{lab} threshold as 3n²(I_max + I_min) [J]", pr, 3 * nq * nq * (max(Iq) + min(Iq)),
                        tol=0.02, status="info", kind="info",
                        explanation="The only n²(a I_max + c I_min) with a, c multiples of ½ that rounds to "
                        "both printed thresholds (tests/test_energy.py); it gives the two ratios "
                        "1.5(1 + r)/(1 − r), r = I_min/I_max, but nothing in the paper derives it."))
    # eq 69 (appendix A) against eq 64, R I R^T, at one attitude
    Rz = np.array(en.dcm_OT_euler132(0.3, 0.7, 1.1))
    I0 = Rz @ np.diag(I) @ Rz.T
    ps, th, ph = 0.3, 0.7, 1.1
    c, s_ = math.cos, math.sin
    printed = (I[0] * c(th) * c(ph) * (c(ph) * s_(th) * c(ps) + s_(ph) * s_(ps)) - I[1] * s_(ph) * c(ps) * c(th)
               + I[2] * s_(ph) * c(th) * (s_(ph) * s_(th) * c(ps) - c(ph) * s_(ps)))
    rows.append(Row("I_x0y0 of seed 001 eq 69 as printed vs eq 64 (R I Rᵀ), Envisat, (ψ, θ, φ) = (0.3, 0.7, 1.1) rad "
                    "[kg m²]", float(I0[0, 1]), float(I0[0, 1]), like=printed, tol=1e-9,
                    explanation="The I_yy term is printed −I_yy sin φ cos ψ cos θ; eq 64 gives −I_yy sin θ cos ψ "
                    "cos θ ('ours', tests/test_energy.py). The 'paper' column here is eq 64, the paper's own "
                    "definition."))
    # eq 58 and the conductive mass of sec. 4.4
    box = np.diag(tf.magnetic_tensor(tf.box_shell((4.0, 4.0, 4.0), 0.3e-3)))
    env = np.diag(tf.magnetic_tensor(tf.envisat_model()))
    for j, lab, pr in ((0, "M_xx = M_yy", 1.059e6), (2, "M_zz", 0.9315e6)):
        rows.append(Row(f"Envisat tensor {lab} (seed 001 eq 58) [S m^4]", pr, float(env[j]),
                        like=float(box[j]), tol=0.01,
                        explanation="'like for like': the bar-grid FEM (eq 55) of the stated 4×4×4 m, 0.3 mm "
                        "aluminium box alone, since the payload frame's geometry (Fig. 15) is not given; "
                        "'ours': box + a one-bay frame of 40 mm × 0.3 mm tubes "
                        + ("8.25 m long, the length fitted to this M_xx (not a prediction)." if j == 0 else
                           f"fitted to M_xx: M_zz is then predicted to {env[2] / pr - 1:+.1%} "
                           "(docs/physics/tensor_fem.md).")))
    box_kg = 6 * 16.0 * 0.3e-3 * 2700.0
    rows.append(Row("Envisat conductive mass (seed 001 §4.4): share of 7827.9 kg [%]", 2.5,
                    100.0 * (box_kg + 6.6) / 7827.9, like=100.0 * box_kg / 7827.9, tol=0.05,
                    explanation=f"'like for like': the stated box shell, {box_kg:.1f} kg; 'ours': box + the "
                    "fitted frame (≈ 6.6 kg). The paper's 2.5 % (196 kg) needs more metal than the model it "
                    "describes, or the frame carries most of it."))
    M_env, B_mean, T0 = (1.0590e6, 1.0590e6, 0.9315e6), (9.1e-6, 17.9e-6, 17.9e-6), 131.678
    exact = ct.tau_decay_principal(I, M_env, B_mean)
    same = ct.tau_decay_seed001_reading(I, M_env, B_mean)
    for i, (paper_tau, paper_tdot) in enumerate(zip((2277.6, 3475.6, 541.9), (59.6, 38.9, 251.1))):
        rows.append(Row(f"Envisat τ_{i + 1} (seed 001 eq 60) [days]", paper_tau, exact[i] / DAY, tol=0.01,
                        explanation="Uniaxial decay under eq 56 (the paper's torque, eq 50) solved exactly, "
                        "1/τ_i = (M_j B_k² + M_k B_j²)/I_i with eq 59's field. The pairing that reproduces "
                        f"eq 63 gives {same[i] / DAY:.5g} days; no pairing of eq 57 with eqs 43, 58, 59 gives "
                        "eq 60 (docs/physics/characteristic_times.md)."))
        rows.append(Row(f"Envisat Ṫ_{i + 1} (seed 001 eq 63) [ms/day]", paper_tdot,
                        ct.spin_period_rate(T0, exact[i]) * DAY * 1e3, tol=5e-3,
                        explanation="Eq 62 with T0 = 131.678 s and the exact τ_i of the row above."))
        rows.append(Row(f"same, read as τ_i = I_i/(M_i(|B|² − B_i²)) [ms/day]", paper_tdot,
                        ct.spin_period_rate(T0, same[i]) * DAY * 1e3, tol=5e-3,
                        explanation="The index pairing that reproduces the printed eq 63 (eq 57 says M_j, "
                        "j ≠ i); eq 60 is then 3 % off."))
        rows.append(Row(f"Envisat Ṫ_{i + 1} from the paper's own eq 60 by eq 62 (T0 = 131.678 s) [ms/day]",
                        paper_tdot, ct.spin_period_rate(T0, paper_tau * DAY) * DAY * 1e3, tol=5e-3,
                        explanation="The paper's eqs 60 and 63 are not linked by its eq 62: T0/τ_i of the "
                        "printed τ_i is 3 % below the printed Ṫ_i."))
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
                        status="pass" if c["ok"] else "fail", tol=None, kind="check",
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
                    fit["s"], tol=FIT_TOL_S, kind="check", explanation="'paper' column here: ln|z|/h of the sampled "
                    "distance loop (orchestrator/sampled.py), not a paper value. The discrete-time "
                    "analysis explains the co-simulated damping; the continuous one does not."))
    rows.append(Row(f"Figure 6: sphere2d with the paper's gains (τ_m = 5, 1000, 500, 0.1, 0.1 s), no delay: "
                    f"stable control, 0–{stop:g} s", "stable", f"{summ.get('stop_reason')} at "
                    f"{summ.get('sim_time_s', 0.0):g} s", status="trend" if summ.get("stop_kind") != "failure"
                    else "fail", explanation="The case runs the paper's configuration (R = 2 m reading); "
                    "distance and pointing stay controlled (the rows above compare it with the 2D model)."))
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
    tools/envisat_report.py into docs/envisat/envisat.json (see docs/envisat.md).  Our run is the
    paper's setup (its law, tensor, attitude, orbit) with the choices it leaves open (orbit plane,
    epoch of the day, IGRF-14): like for like."""
    f = ROOT / "docs" / "envisat" / "envisat.json"
    if not f.is_file():
        return [Row("Envisat 20-day run (seed 001 sec. 4.4)", "—", "not run", status="not run",
                    explanation="run python orchestrator/run.py ssp/envisat.ssp, then "
                                "python tools/envisat_report.py")]
    d = json.loads(f.read_text())
    fit, obs = d["fit"], d["observed"]
    w0, w1 = d["omega_norm_deg_s_start_end"]
    # the factor chain (derived.*) as tools/envisat_report.py wrote it beside envisat.json: read,
    # not imported (tools/ is the layer above, docs/architecture.md)
    fd = ROOT / "docs" / "data" / "envisat_run.json"
    if not fd.is_file():
        return [Row("Envisat 20-day run (seed 001 sec. 4.4)", "—", "not run", status="not run",
                    explanation="docs/data/envisat_run.json is missing: run "
                                "python tools/envisat_report.py --run --data docs/data/envisat_run.json")]
    fc = {k: v for k, v in json.loads(fd.read_text())["values"].items() if k.startswith("derived.")}
    ff = ROOT / "docs" / "data" / "envisat_field.json"
    scale = ""
    if ff.is_file():
        fv = json.loads(ff.read_text())["values"]
        scale = (f" by {fv['paper_over_baseline.x']:.3f} (X_b) and {fv['paper_over_baseline.yz']:.3f} (Y_b, Z_b) "
                 "of the ppigrf study")
    ax_end = d["omega_dir_T_end"]
    rows = [
        Row("Envisat initial spin period [s] vs the SLR observation of 2013-09-25 (SEED-NOTES)",
            obs["spin_period_2013_09_25_s"], d["T0_sim_s"], tol=0.01, kind="check",
            explanation="from the initial rates of seed 001 sec. 4.4 in our reading (orbital-frame "
            "components, docs/physics/energy.md): the paper's 2.67 deg/s against the observation"),
        Row("Envisat mean |B| along body x [µT] (seed 001 eq 59)", d["B_mean_paper_uT"][0],
            d["B_mean_abs_uT"][0], tol=0.05, explanation="IGRF-14 along our orbit. The paper's eq 59 is "
            f"ours scaled uniformly{scale} (same y/x ratio); no choice of model, epoch, orbit plane, "
            "altitude, window or statistic tested gives that: docs/envisat.md, docs/data/envisat_field.json"),
        Row("Envisat mean |B| along body y, z [µT] (seed 001 eq 59)", d["B_mean_paper_uT"][1],
            0.5 * (d["B_mean_abs_uT"][1] + d["B_mean_abs_uT"][2]), tol=0.05, explanation="as above"),
        Row("Figure 16: the rate about X_b dominates and decreases", "trend",
            f"spin axis in body axes at 20 days ({ax_end[0]:.6f}, {ax_end[1]:.2g}, {ax_end[2]:.2g}); "
            f"|ω| {w0:.4f} → {w1:.4f} deg/s", status="trend" if (ax_end[0] > 0.99 and w1 < w0) else "fail",
            explanation="The other two components oscillate about zero with the field along the orbit "
            "(docs/envisat/body_rates.png)."),
    ]
    rows += _gg_rows()
    rows += [
        Row("Envisat spin-period growth Ṫ fitted from the simulated period [ms/day] vs seed 001 eq 63 (axis 1)",
            d["Tdot_paper_ms_day"][0], fit["Tdot_ms_per_day"], tol=0.10,
            explanation=f"the simulation equals the exact decay law with the run's own RMS field to "
            f"{fc['derived.fit_vs_exact_rms_mid']:+.2%}; the factor {fc['derived.factor_product']:.3f} is the "
            f"exact pairing against the paper's ({fc['derived.factor_pairing']:.3f}), our stronger mean field "
            f"({fc['derived.factor_mean_field']:.3f}), RMS vs mean |B| (Joule power goes with B², "
            f"{fc['derived.factor_rms']:.3f}), the mid-run period ({fc['derived.factor_t_mid']:.3f}) and the "
            f"eq-63 reading against the printed value ({fc['derived.factor_paper_pairing_vs_printed']:.4f}): "
            "docs/envisat.md"),
        Row("Envisat Ṫ vs observation (Sommer et al. 2017) [ms/day]", obs["sommer_2017_ms_day"],
            fit["Tdot_ms_per_day"], tol=0.10, kind="check",
            explanation=f"not a paper number: {fc['derived.fit_vs_sommer']:.0%} above the 2013–2017 observed "
            "mean (75.0 ± 0.9); one 20-day window from an assumed attitude and orbit plane, no J2 node drift"),
        Row("Envisat Ṫ vs observation (Kucharski et al. 2014, quoted by seed 001) [ms/day]",
            obs["kucharski_2014_ms_day"], fit["Tdot_ms_per_day"], tol=0.10,
            explanation="the paper calls its eq 63 (59.6, 38.9, 251.1 ms/day) 'consistent' with this "
            "36.7 ms/day; both the paper's model and ours are 1.6 to 2.4 times faster"),
    ]
    return rows


def _gg_rows() -> list:
    """Seed 001 sec. 3.4, Figs 5-8, 10-14: bounded or unbounded under the gravity gradient alone, from
    the five 20-orbit runs of docs/data/envisat_run.json (tools/envisat_report.py --run)."""
    f = ROOT / "docs" / "data" / "envisat_run.json"
    v = json.loads(f.read_text())["values"] if f.is_file() else {}
    if "gg.envisat_gg_case1.k_ni0_j" not in v:
        return [Row("seed 001 §3.4 bounded / unbounded examples (Figs 5–14)", "trend", "not run", like="not run",
                    status="not run", explanation="run python tools/envisat_report.py --run --data "
                    "docs/data/envisat_run.json")]
    g = lambda c, k: v[f"gg.{c}.{k}"]  # noqa: E731
    def desc(c):
        return (f"K_NI(0) = {g(c, 'k_ni0_j'):.4g} J vs range {g(c, 'du_range_j'):.4g} J; Z_b {g(c, 'zb_nadir_min_deg'):.1f}° "
                f"… {g(c, 'zb_nadir_max_deg'):.1f}° from nadir over {g(c, 'orbits'):.0f} orbits")
    rows = []
    ok1, okb = g("envisat_gg_case1", "zb_nadir_max_deg") < 45.0, g("envisat_gg_case1_body", "zb_nadir_max_deg") < 45.0
    rows.append(Row("Figures 5–6: Envisat case 1 stays bounded about the equilibrium (gravity gradient only)",
                    "bounded", desc("envisat_gg_case1_body"), like=desc("envisat_gg_case1"),
                    status="trend" if ok1 else "fail",
                    explanation="'like for like': the printed rates read as ω_bi in orbital components (our "
                    "reading 4, the one the 2013 geometry fixes): K_NI above the range of U_NI, the attitude leaves "
                    "the well. 'ours' here: the rates read in body axes, which gives the paper's picture "
                    f"({'bounded' if okb else 'not bounded'}). docs/envisat.md"))
    for case, figs, name in (("envisat_gg_case2", "7–8", "Envisat case 2"),
                             ("envisat_gg_2013", "10–11", "Envisat 2013 state")):
        unb = g(case, "above_range") and g(case, "zb_nadir_max_deg") > 80.0
        rows.append(Row(f"Figures {figs}: {name} moves unbounded", "unbounded", desc(case),
                        status="trend" if unb else "fail", explanation="K_NI far above the range of U_NI; Z_b "
                        "sweeps from near nadir to the orbit plane."))
    flat_ok = g("flat_satellite_gg", "zb_nadir_max_deg") < 45.0
    rows.append(Row("Figures 13–14: flat satellite stays near the minimum of U_GG (K_NI 0.029 J < 0.036 J)",
                    "bounded", desc("flat_satellite_gg"), status="trend" if flat_ok else "fail",
                    explanation="Eq 45's inertia is not a rigid body; the case runs the disc diag(5000, 5000, "
                    "10000) with the paper's rates, whose K_NI is far above its range; the paper's own 0.029 J "
                    "is above the true range too (the flat-satellite K_NI row)."))
    return rows


def _summary(case):
    f = ROOT / "results" / case / "summary.json"
    return json.loads(f.read_text()) if f.is_file() else None


def _claims(case, s):
    """Figure claims of seed 000 sec. V from results/<case>/results.csv (the columns needed only)."""
    from orchestrator.results_csv import read_columns
    f = ROOT / "results" / case / "results.csv"
    if s is None or not f.is_file():
        return None
    cols = [f"target.F_tc_N.{c}" for c in "xyz"] + [f"target.T_tc_N.{c}" for c in "xyz"] + \
           [f"controller.F1_N.{c}" for c in "xyz"] + [f"controller.F2_N.{c}" for c in "xyz"] + \
           [f"controller.T_man_C.{c}" for c in "xyz"] + [f"target.omega_TN_T.{c}" for c in "xyz"] + \
           [f"target.q_TN_{c}" for c in "wxyz"] + [f"target.r_TN_N.{c}" for c in "xyz"] + \
           ["target.a_m", "target.e", "target.i_deg", "controller.distance_m", "controller.pointing_angle_deg"]
    d = read_columns(f, cols)
    t = d["time"]
    nrm = lambda p: np.sqrt(sum(d[f"{p}.{c}"] ** 2 for c in "xyz"))  # noqa: E731
    F1, F2, T = nrm("controller.F1_N"), nrm("controller.F2_N"), nrm("controller.T_man_C")
    late = t > DAY                                       # after the transient of the first day
    dt = np.gradient(t)
    out = {"F1_med_mN": 1e3 * float(np.median(F1[late])), "F2_med_mN": 1e3 * float(np.median(F2[late])),
           "T_med_mNm": 1e3 * float(np.median(T[late])), "F_max_mN": 1e3 * float(np.max(F1 + F2)),
           "T_max_mNm": 1e3 * float(np.max(T))}
    I1, I2, It = float(np.sum(F1 * dt)), float(np.sum(F2 * dt)), float(np.sum(T * dt)) / 1.65
    out["share_F1"], out["share_F2"], out["share_T"] = (x / (I1 + I2 + It) for x in (I1, I2, It))
    # inertial rate components: omega_N = R_NT omega_T
    q = np.stack([d[f"target.q_TN_{c}"] for c in "wxyz"], 1)
    q /= np.linalg.norm(q, axis=1)[:, None]
    w_, x_, y_, z_ = q.T
    wT = np.stack([d[f"target.omega_TN_T.{c}"] for c in "xyz"], 1)
    R = np.stack([np.stack([1 - 2 * (y_ * y_ + z_ * z_), 2 * (x_ * y_ - w_ * z_), 2 * (x_ * z_ + w_ * y_)], -1),
                  np.stack([2 * (x_ * y_ + w_ * z_), 1 - 2 * (x_ * x_ + z_ * z_), 2 * (y_ * z_ - w_ * x_)], -1),
                  np.stack([2 * (x_ * z_ - w_ * y_), 2 * (y_ * z_ + w_ * x_), 1 - 2 * (x_ * x_ + y_ * y_)], -1)], 1)
    wN = np.einsum("nij,nj->ni", R, wT)
    out["wN_ratio"] = [float(abs(wN[-1, k]) / max(abs(wN[0, k]), 1e-30)) for k in range(3)]
    out["wT_ratio"] = [float(abs(wT[-1, k]) / max(abs(wT[0, k]), 1e-30)) for k in range(3)]
    a, e, inc = d["target.a_m"], d["target.e"], d["target.i_deg"]
    out["da_rel"], out["de"], out["di_deg"] = float(np.ptp(a) / a[0]), float(np.ptp(e)), float(np.ptp(inc))
    r = np.sqrt(sum(d[f"target.r_TN_N.{c}"] ** 2 for c in "xyz"))
    near = r < np.quantile(r, 0.1)
    out["F_perigee_over_mean"] = float(np.mean((F1 + F2)[near]) / np.mean(F1 + F2))
    Ftc = np.sqrt(sum(d[f"target.F_tc_N.{c}"] ** 2 for c in "xyz"))
    Ttc = np.sqrt(sum(d[f"target.T_tc_N.{c}"] ** 2 for c in "xyz"))
    out["Ftc_med_mN"], out["Ttc_med_mNm"] = 1e3 * float(np.median(Ftc[late])), 1e3 * float(np.median(Ttc[late]))
    out["dist_max_err_m"] = float(np.max(np.abs(d["controller.distance_m"][late] - 10.0)))
    out["point_max_deg"] = float(np.max(d["controller.pointing_angle_deg"][late]))
    return out


def rows_cases(work_dir=None, run_short=True) -> list:
    """Ariane-4 / Ariane-5 numbers and figure claims of seed 000 sec. V.

    Like for like is the ``<case>_paper`` SSP (the paper's gains and cosine pointing law, eq 42
    as printed); ``ours`` is the ``<case>`` SSP (our stable gains, vector pointing law).  Both
    full runs are read from results/<case>/summary.json (``python orchestrator/run.py
    ssp/<case>.ssp``; ``validate.py --run-full-cases`` runs them), "not run" when absent; short
    runs check the sampled verdicts against the co-simulation."""
    rows = []
    spec = {"ariane4": dict(label="ΔV to 3 deg/s [m/s] (seed 000 §V.A)", dv=20.24,
                            why="F_mc2 spends about half of ΔV against the line-of-sight rotation the "
                                "along-track formation needs"),
            "ariane5": dict(label="ΔV to 6 deg/s [m/s] (seed 000 §V.B)", dv=17.6,
                            why="in the eccentric GTO no formation keeps its distance by itself (10 m at "
                                "perigee is ~1.6 m at apogee for bodies on one orbit), so F_mc1 fights the "
                                "relative motion all the time")}
    for case, sp in spec.items():
        s, sp_ = _summary(case), _summary(f"{case}_paper")
        if sp_ is None:
            like = like_c = "not run"
        elif sp_.get("stop_kind") == "goal":
            like, like_c = sp_["delta_v_m_s"], sp_["delta_v_combined_m_s"]
        else:
            like = like_c = (f"{sp_.get('stop_reason')} at {sp_.get('sim_time_s', 0.0) / DAY:.3g} days "
                             f"(ΔV by then {sp_.get('delta_v_m_s', float('nan')):.3g} m/s, ω = "
                             f"{sp_.get('omega_target_final_deg_s', float('nan')):.3g} deg/s)")
        ours = ours_c = "not run"
        if s is not None:
            ours, ours_c = ((s["delta_v_m_s"], s["delta_v_combined_m_s"]) if s.get("stop_kind") == "goal"
                            else (f"run ended: {s.get('stop_reason')}",) * 2)
        missing = [c for c, x in ((f"{case}_paper", sp_), (case, s)) if x is None]
        run_hint = ("; not run: " + ", ".join(f"python orchestrator/run.py ssp/{c}.ssp --output-dir results/{c}"
                                              for c in missing)) if missing else ""
        st = "not run" if sp_ is None else None
        rel_ours = (f" 'ours' {ours / sp['dv'] - 1:+.0%}." if isinstance(ours, float) else "")
        rel_ours_c = (f" 'ours' {ours_c / sp['dv'] - 1:+.0%}." if isinstance(ours_c, float) else "")
        rows.append(Row(f"{case}: {sp['label']}, eq 42 as printed", sp["dv"], ours, like=like, tol=0.10,
                        status=st, explanation="'like for like': ssp/" + case + "_paper (the paper's τ_m, "
                        "cosine pointing law eq 36, χ and delay of §V); 'ours': ssp/" + case + " (our stable "
                        "gains and vector pointing law)." + rel_ours + " Nothing in eqs 34–41 sets the "
                        f"formation geometry, and {sp['why']} (docs/cases.md){run_hint}."))
        rows.append(Row(f"{case}: same, with |F_mc1 + F_mc2| (SEED-NOTES fact 5)", sp["dv"], ours_c,
                        like=like_c, tol=0.10, status=st,
                        explanation="A reading of eq 42 (F_mc1 ⊥ F_mc2: one thrust vector)." + rel_ours_c))
        if case == "ariane4":
            rows.append(Row("ariane4: time to the goal [days]", "not given",
                            s["time_to_threshold_s"] / DAY if s and s.get("time_to_threshold_s") else "not run",
                            like="—", status="info", kind="info", explanation="the paper gives the ΔV only"))
        else:
            rows.append(Row("ariane5: time to 4 deg/s [days] (seed 000 §V.B: 'approximately four months')",
                            "≈ 120", (f"{s['time_to_threshold_s'] / DAY:.4g} days to 6 deg/s (the case's goal); "
                                      "about seven months to 4 deg/s by extrapolation") if s and
                            s.get("time_to_threshold_s") else "not run",
                            like=like if isinstance(like, str) else "reached 6 deg/s", status="fail",
                            explanation="formation and orbit orientation not given (docs/cases.md, docs/sweeps.md)"))
        cl = _claims(case, s)
        lost = isinstance(like, str)
        lk = "the paper's configuration loses control (rows above)" if lost else "—"
        if cl is None:
            rows.append(Row(f"{case}: figure claims of seed 000 §V (Figs {'8–11' if case == 'ariane4' else '12–15'})",
                            "trend", "not run", like="not run", status="not run",
                            explanation=f"results/{case}/results.csv absent"))
            continue
        if case == "ariane4":
            rows.append(Row("Figure 8: ω_z (normal to the orbit plane) decreases much faster than the other two",
                            "trend", "final/initial |ω_N| x, y, z = " + ", ".join(f"{x:.3g}" for x in cl["wN_ratio"])
                            + "; body x, y, z = " + ", ".join(f"{x:.3g}" for x in cl["wT_ratio"]),
                            like=lk, status="fail" if lost else None,
                            explanation="'ours': inertial components (the orbit is equatorial: Z is the orbit "
                            "normal) and body components at the goal against the start."))
        rows.append(Row(f"Figure {9 if case == 'ariane4' else 13}: maneuvers after the transient "
                        f"{'tens of mN and tens of mN·m' if case == 'ariane4' else 'tens of mN and mN·m'}",
                        "trend", f"median |F_mc1| {cl['F1_med_mN']:.3g} mN, |F_mc2| {cl['F2_med_mN']:.3g} mN, "
                        f"|T_mc1| {cl['T_med_mNm']:.3g} mN·m (after day 1); peaks {cl['F_max_mN']:.3g} mN, "
                        f"{cl['T_max_mNm']:.3g} mN·m", like=lk, status="fail" if lost else None,
                        explanation="'ours': our gains; the torque is far below the paper's statement."
                        if case == "ariane4" else "'ours': our gains."))
        rows.append(Row(f"{case}: magnetic force and torque on the chaser 'of the order of millinewtons and "
                        "millinewtons per meter' (seed 000 §III.B)", "trend",
                        f"median |F_tc| {cl['Ftc_med_mN']:.3g} mN, |T_tc| {cl['Ttc_med_mNm']:.3g} mN·m (after day 1)",
                        like=lk, status="fail" if lost else None, explanation="'ours': our gains and formation."))
        rows.append(Row(f"Figure {9 if case == 'ariane4' else 13}: the distance-keeping forces consume most",
                        "trend", f"shares of ∫|F| dt and ∫|T|/d_th dt: F_mc1 {cl['share_F1']:.0%}, F_mc2 "
                        f"{cl['share_F2']:.0%}, torque {cl['share_T']:.0%}", like=lk,
                        status="fail" if lost else None,
                        explanation="'ours': F_mc1 (eq 39) keeps the distance, F_mc2 (eq 40) turns the line "
                        "of sight with the chaser's rate."))
        if case == "ariane5":
            rows.append(Row("Figure 13: maneuver peaks near perigee", "trend",
                            f"mean |F| over the lowest 10 % of radius / overall mean = "
                            f"{cl['F_perigee_over_mean']:.3g}", like=lk, status="fail" if lost else None,
                            explanation="'ours'."))
        rows.append(Row(f"Figures {'10–11' if case == 'ariane4' else '14–15'}: the interactions change mainly "
                        "the semimajor axis; e and i hardly change", "trend",
                        f"target: ptp(a)/a = {cl['da_rel']:.3g}, ptp(e) = {cl['de']:.3g}, ptp(i) = "
                        f"{cl['di_deg']:.3g}°", like=lk, status="fail" if lost else None,
                        explanation="'ours': over the whole run (peak to peak, includes the orbital "
                        "oscillation of the osculating elements)."))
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
                            status="pass" if ok else "fail", kind="check",
                            explanation="The sampled-data verdict predicts what the co-simulation does "
                            "(the paper's continuous analysis does not)."))
    return rows
