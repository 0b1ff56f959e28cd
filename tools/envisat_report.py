#!/usr/bin/env python3
"""Envisat in the Earth's field (seed 001 sec. 4.4): decay times, spin-period growth and maps
from a simulated run.

    python tools/envisat_report.py [results/envisat/results.csv] [--out docs/envisat] [--gg DIR ...]

Reads the ``results.csv`` of ``python orchestrator/run.py ssp/envisat.ssp`` (the target alone,
gravity gradient + IGRF eddy currents, 20 days) and prints, and writes to ``OUT/envisat.json``:

* the mean Earth field along the body axes over the run (seed 001 eq 59), as the mean of |B_i|
  (the paper's "mean value") and as the root mean square (the average that enters the Joule
  power, which is quadratic in B);
* the decay times tau_i of eq (57) / (60) from that field, in two readings
  (``eddybrake.characteristic_times``: the exact principal-axis formula and the index pairing
  that reproduces the paper's eq 63), and the period growth T_dot_i = T0 / tau_i (eqs 61-63);
* the period growth fitted from the simulated spin period itself, T = 2 pi / |omega_TN| (a
  straight line over the run, ms/day, :func:`spin_period_fit`);
* the paper's (59.6, 38.9, 251.1) ms/day and the observations (SEED-NOTES: Kucharski 36.7 ms/day,
  Sommer 75.0 +- 0.9 ms/day, 134.7 s on 2013-09-25) beside them.

Plots (PNG, ``OUT``): the spin period over time with the fit (``spin_period.png``), the body rates
(Fig. 16, ``body_rates.png``), U_GG(theta, phi) with the trajectory coloured by time (Fig. 17,
``ugg_map.png``) and the U_NI(i_x0x0, i_z0z0) plane with its boundaries (eqs 38-42,
``uni_plane.png``).  ``--gg DIR`` adds the same two maps for the gravity-gradient-only runs of
seed 001 sec. 3.4 (results folders of ``ssp/envisat_gg_*``, ``ssp/flat_satellite_gg``).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))

from eddybrake import characteristic_times as ct  # noqa: E402
from eddybrake import energy  # noqa: E402
from eddybrake.orbit import MU_EARTH  # noqa: E402

DAY_S = 86400.0
I_ENVISAT = (129180.25, 124801.21, 16979.74)          # seed 001 eq (43) [kg m^2]
M_ENVISAT = (1.059e6, 1.059e6, 0.9315e6)              # seed 001 eq (58) [S m^4]
B_MEAN_PAPER = (9.1e-6, 17.9e-6, 17.9e-6)              # seed 001 eq (59) [T]
TAU_PAPER_DAYS = (2277.6, 3475.6, 541.9)               # seed 001 eq (60)
TDOT_PAPER_MS_DAY = (59.6, 38.9, 251.1)                # seed 001 eq (63)
T0_PAPER_S = 131.678                                   # seed 001 sec. 4.4 (centre of the 2013 data)
OBSERVED = {                                           # ../shared/SEED-NOTES.md
    "kucharski_2014_ms_day": 36.7, "sommer_2017_ms_day": 75.0, "sommer_2017_sigma_ms_day": 0.9,
    "spin_period_2013_09_25_s": 134.7,
}


# --- analysis (plain numpy; tested in tests/test_envisat_case.py) -------------------------------

def spin_period_fit(t_s, omega_norm_rad_s):
    """Straight-line fit of the spin period T = 2 pi / |omega| over time.

    .. math:: T_k = \\frac{2\\pi}{|\\vec\\omega_k|},\\qquad
              \\min_{T_0,\\dot T}\\ \\sum_k (T_k - T_0 - \\dot T\\,t_k)^2

    The slope is the mean spin-period growth of seed 001 eq (62) over the fitted span.

    Parameters
    ----------
    t_s : array_like
        Times [s], at least 2 distinct.
    omega_norm_rad_s : array_like
        |omega_TN| [rad/s] at those times, > 0.

    Returns
    -------
    dict
        ``T0_s`` (the line at t[0]), ``Tdot_ms_per_day``, ``rms_residual_s``, ``T_start_s`` and
        ``T_end_s`` (the line at the ends), ``span_days``.
    """
    t = np.asarray(t_s, dtype=float)
    w = np.asarray(omega_norm_rad_s, dtype=float)
    if t.shape != w.shape or t.ndim != 1 or t.size < 2:
        raise ValueError(f"t_s and omega_norm_rad_s must be 1-D of the same length >= 2, got shapes "
                         f"{t.shape} and {w.shape}")
    if not (np.all(np.isfinite(w)) and np.all(w > 0.0)):
        raise ValueError("omega_norm_rad_s must be finite and > 0 rad/s")
    if not np.ptp(t) > 0.0:
        raise ValueError("t_s must span a non-zero time")
    T = 2.0 * math.pi / w
    slope, intercept = np.polyfit(t - t[0], T, 1)
    resid = T - (intercept + slope * (t - t[0]))
    return {"T0_s": float(intercept), "Tdot_ms_per_day": float(slope * DAY_S * 1e3),
            "rms_residual_s": float(np.sqrt(np.mean(resid ** 2))),
            "T_start_s": float(intercept), "T_end_s": float(intercept + slope * (t[-1] - t[0])),
            "span_days": float((t[-1] - t[0]) / DAY_S)}


def read_results(path):
    """Columns of a results.csv as float arrays (orchestrator.results_csv.read_columns)."""
    sys.path.insert(0, str(REPO))
    from orchestrator.results_csv import read_columns
    return read_columns(path)


def _quat_to_dcm_np(q):
    """dcm_NT of scalar-first quaternions q_TN, shape (n, 4) -> (n, 3, 3) (vec.quat_to_dcm)."""
    q = q / np.linalg.norm(q, axis=1)[:, None]
    w, x, y, z = q.T
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], 1)


def body_field(d):
    """Earth's field in body axes B_T = dcm_NT^T B_N at each row [T], shape (n, 3)."""
    R = _quat_to_dcm_np(np.stack([d[f"target.q_TN_{c}"] for c in "wxyz"], 1))
    B_N = np.stack([d[f"target.B_earth_N.{c}"] for c in "xyz"], 1)
    return np.einsum("nji,nj->ni", R, B_N)


def attitude_in_orbit_frame(d, inertia, mu=MU_EARTH):
    """Per row: the 1-3-2 angles (psi, theta, phi) [rad] relative to the orbital frame, I_x0x0 and
    I_z0z0 [kg m^2] (seed 001 eqs 1, 64-68) of the principal ``inertia`` and n [rad/s], from the
    recorded r, v, q; shape (n, 6)."""
    I_b = np.diag(inertia)
    r = np.stack([d[f"target.r_TN_N.{c}"] for c in "xyz"], 1)
    v = np.stack([d[f"target.v_TN_N.{c}"] for c in "xyz"], 1)
    R_NT = _quat_to_dcm_np(np.stack([d[f"target.q_TN_{c}"] for c in "wxyz"], 1))
    out = np.empty((len(r), 6))
    for k in range(len(r)):
        dcm_NO = np.array(energy.dcm_NO(tuple(r[k]), tuple(v[k])))
        dcm_OT = dcm_NO.T @ R_NT[k]
        out[k, 0:3] = energy.euler132_from_dcm(tuple(map(tuple, dcm_OT)))
        out[k, 5] = math.sqrt(mu / float(r[k] @ r[k]) ** 1.5)
        out[k, 3] = dcm_OT[0] @ I_b @ dcm_OT[0]
        out[k, 4] = dcm_OT[2] @ I_b @ dcm_OT[2]
    return out



#: The gravity-gradient-only cases of seed 001 sec. 3.4 (ssp/<case>.ssp, 20 orbits each)
GG_CASES = ("envisat_gg_case1", "envisat_gg_case1_body", "envisat_gg_case2", "envisat_gg_2013",
            "flat_satellite_gg")


def gg_analysis(d, inertia):
    """Bounded or not (docs/envisat.md, the sec. 3.4 table): K_NI(0) against the range of U_NI, the
    angle of Z_b from nadir over the run, and the drift of the Jacobi integral K_NI + U_NI."""
    att = attitude_in_orbit_frame(d, inertia)
    R_NT = _quat_to_dcm_np(np.stack([d[f"target.q_TN_{c}"] for c in "wxyz"], 1))
    r = np.stack([d[f"target.r_TN_N.{c}"] for c in "xyz"], 1)
    zb_N = R_NT[:, :, 2]
    nadir = -r / np.linalg.norm(r, axis=1)[:, None]
    ang = np.degrees(np.arccos(np.clip(np.abs(np.sum(zb_N * nadir, 1)), -1.0, 1.0)))
    E = d["target.K_NI_J"] + d["target.U_NI_J"]
    n0 = float(att[0, 5])
    du = energy.potential_ni_range(*inertia, n0)[2]
    return {"k_ni0_j": float(d["target.K_NI_J"][0]), "du_range_j": float(du),
            "above_range": bool(d["target.K_NI_J"][0] > du),
            "zb_nadir_min_deg": float(np.min(ang)), "zb_nadir_max_deg": float(np.max(ang)),
            "jacobi_ptp_rel": float(np.ptp(E) / d["target.K_NI_J"][0]), "orbits": float(
                (d["time"][-1] - d["time"][0]) * n0 / (2 * math.pi))}


def decay_analysis(d):
    """Mean field, decay times and period growth of one Envisat run (the numbers of docs/envisat.md)."""
    t = d["time"]
    B_T = body_field(d)
    B_abs = np.mean(np.abs(B_T), axis=0)
    B_rms = np.sqrt(np.mean(B_T ** 2, axis=0))
    w = np.stack([d[f"target.omega_TN_T.{c}"] for c in "xyz"], 1)
    wn = np.linalg.norm(w, axis=1)
    T0_sim = 2.0 * math.pi / wn[0]
    fit = spin_period_fit(t, wn)
    T_mid = 0.5 * (fit["T_start_s"] + fit["T_end_s"])     # eq (62) at mid-span is the fitted slope
    out = {"span_days": float((t[-1] - t[0]) / DAY_S), "rows": int(len(t)),
           "B_mean_abs_uT": (B_abs * 1e6).tolist(), "B_rms_uT": (B_rms * 1e6).tolist(),
           "B_mean_paper_uT": [b * 1e6 for b in B_MEAN_PAPER], "T0_paper_s": T0_PAPER_S, "T0_sim_s": T0_sim,
           "tau_paper_days": list(TAU_PAPER_DAYS), "Tdot_paper_ms_day": list(TDOT_PAPER_MS_DAY),
           "observed": OBSERVED, "readings": {}}
    for fname, fn in (("exact", ct.tau_decay_principal), ("seed001_eq63", ct.tau_decay_seed001_reading)):
        for bname, B in (("paper_eq59", B_MEAN_PAPER), ("sim_mean_abs", B_abs), ("sim_rms", B_rms)):
            tau = fn(I_ENVISAT, M_ENVISAT, tuple(float(b) for b in B))
            out["readings"][f"{fname}/{bname}"] = {
                "tau_days": [x / DAY_S for x in tau],
                "Tdot_ms_day_T0_paper": [1e3 * DAY_S * ct.spin_period_rate(T0_PAPER_S, x) for x in tau],
                "Tdot_ms_day_T0_sim": [1e3 * DAY_S * ct.spin_period_rate(T0_sim, x) for x in tau],
                "Tdot_ms_day_T_mid": [1e3 * DAY_S * ct.spin_period_rate(T_mid, x) for x in tau]}
    out["T_mid_s"] = T_mid
    out["fit"] = fit
    # fit over the first and the last 5 days too: is the growth steady?
    for name, sel in (("fit_first_5_days", t - t[0] <= 5 * DAY_S), ("fit_last_5_days", t - t[0] >= t[-1] - t[0] - 5 * DAY_S)):
        if np.count_nonzero(sel) >= 2:
            out[name] = spin_period_fit(t[sel], wn[sel])
    # the energy budget: K at the ends (the eddy torque only dissipates; gravity gradient exchanges)
    if "target.K_J" in d:
        out["K_start_J"], out["K_end_J"] = float(d["target.K_J"][0]), float(d["target.K_J"][-1])
    if "target.K_NI_J" in d:
        E = d["target.K_NI_J"] + d["target.U_NI_J"]
        out["E_start_J"], out["E_end_J"] = float(E[0]), float(E[-1])
    # direction of the spin in body axes at the ends
    out["omega_dir_T_start"] = (w[0] / wn[0]).tolist()
    out["omega_dir_T_end"] = (w[-1] / wn[-1]).tolist()
    out["omega_norm_deg_s_start_end"] = [math.degrees(wn[0]), math.degrees(wn[-1])]
    return out


# --- plots ----------------------------------------------------------------------------------

MAX_POINTS = 8000          # trajectory points drawn on a map (evenly subsampled)


def _sub(n):
    return slice(None, None, max(1, -(-n // MAX_POINTS)))


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _bands():
    """The shared orbit-mean + min-max drawing of long runs (orchestrator.plots.draw_series) and
    the orbit numbering of a results table (orchestrator.orbit_bands.run_orbits)."""
    sys.path.insert(0, str(REPO))
    from orchestrator.orbit_bands import run_orbits
    from orchestrator.plots import BAND_NOTE, draw_series
    return run_orbits, draw_series, BAND_NOTE


def plot_spin_period(d, fit, path):
    plt = _plt()
    run_orbits, draw_series, note = _bands()
    t = d["time"]
    wn = np.linalg.norm(np.stack([d[f"target.omega_TN_T.{c}"] for c in "xyz"], 1), axis=1)
    T = 2 * math.pi / wn
    fig, ax = plt.subplots(figsize=(8, 4.5))
    orbits = run_orbits(d)
    draw_series(ax, t / DAY_S, T, orbits, "simulated T = 2π/|ω|" + (" (orbit mean, min–max band)" if orbits is not None
                                                                    else ""), lw=0.8)
    td = (t - t[0]) / DAY_S
    ax.plot(t / DAY_S, fit["T0_s"] + fit["Tdot_ms_per_day"] * 1e-3 * td, "k--",
            label=f"linear fit: {fit['Tdot_ms_per_day']:.1f} ms/day")
    for rate, lab, st in ((OBSERVED["kucharski_2014_ms_day"], "Kucharski 2014", ":"),
                          (OBSERVED["sommer_2017_ms_day"], "Sommer 2017", "-."),
                          (TDOT_PAPER_MS_DAY[0], "seed 001 eq 63, axis 1", (0, (5, 2, 1, 2)))):
        ax.plot(t / DAY_S, fit["T0_s"] + rate * 1e-3 * td, ls=st, lw=1.2, label=f"{lab}: {rate:.1f} ms/day")
    _finish(plt, fig, ax, path, "days from 2013-09-25", "spin period [s]",
            "Envisat: gravity gradient + IGRF eddy currents (seed 001 sec. 4.4)")


def _finish(plt, fig, ax, path, xlabel, ylabel, title):
    """Axis labels, title, grid and legend of a time plot; saved to ``path`` and closed."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_body_rates(d, path):
    plt = _plt()
    run_orbits, draw_series, note = _bands()
    t = d["time"] / DAY_S
    fig, ax = plt.subplots(figsize=(8, 4.5))
    orbits = run_orbits(d)
    for c in "xyz":
        draw_series(ax, t, np.degrees(d[f"target.omega_TN_T.{c}"]), orbits, f"ω_{c} (body)", lw=0.8)
    _finish(plt, fig, ax, path, "days", "ω_TN in body axes [deg/s]", "Body rates (cf. seed 001 Fig. 16)"
            + (f"\n({note})" if orbits is not None else ""))


def plot_ugg_map(d, inertia, path, title):
    """U_GG(theta, phi) = 3/2 n^2 I_x0x0 (seed 001 eq 26) with the trajectory coloured by time
    (red at the start to green at the end, as the paper's Fig. 17)."""
    plt = _plt()
    att = attitude_in_orbit_frame(d, inertia)
    n = float(np.mean(att[:, 5]))
    # theta from a DCM lies in [-90, 90] deg (the paper unwraps integrated angles to [-180, 180];
    # U_GG(180 - theta, phi + 180) = U_GG(theta, phi), so the half shown holds every attitude)
    th, ph = np.meshgrid(np.linspace(-np.pi / 2, np.pi / 2, 121), np.linspace(-np.pi, np.pi, 241), indexing="ij")
    Ixx, Iyy, Izz = inertia
    U = 1.5 * n ** 2 * (Ixx * (np.cos(th) * np.cos(ph)) ** 2 + Iyy * np.sin(th) ** 2
                        + Izz * (np.sin(ph) * np.cos(th)) ** 2)
    fig, ax = plt.subplots(figsize=(7, 5.5))
    cs = ax.contourf(np.degrees(ph), np.degrees(th), U, 30, cmap="viridis")
    ax.contour(np.degrees(ph), np.degrees(th), U, 10, colors="k", linewidths=0.4, alpha=0.6)
    fig.colorbar(cs, ax=ax, label="U_GG [J]")
    t = d["time"]
    from matplotlib.colors import LinearSegmentedColormap
    rg = LinearSegmentedColormap.from_list("rg", ["red", "green"])
    k = _sub(len(t))
    ax.scatter(np.degrees(att[k, 2]), np.degrees(att[k, 1]), c=t[k], cmap=rg, s=2.5, alpha=0.6, linewidths=0)
    ax.set_ylim(-90, 90)
    ax.set_xlabel("roll φ [deg]")
    ax.set_ylabel("pitch θ [deg]")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_uni_plane(d, inertia, path, title):
    """The U_NI(i_x0x0, i_z0z0) plane (seed 001 Fig. 3): rectangle [i_min, 1]^2, the trace
    boundaries of eq (40), the energy boundary of eq (42) at the initial E, and the trajectory."""
    plt = _plt()
    att = attitude_in_orbit_frame(d, inertia)
    n = float(np.mean(att[:, 5]))
    Is = sorted(inertia)
    Imin, Imed, Imax = Is
    imin, imed = Imin / Imax, Imed / Imax
    ix, iz = att[:, 3] / Imax, att[:, 4] / Imax
    g = np.linspace(imin, 1.0, 201)
    X, Z = np.meshgrid(g, g)
    U = 0.5 * n ** 2 * Imax * (3 * X - Z)
    fig, ax = plt.subplots(figsize=(6.5, 5.5))
    cs = ax.contourf(X, Z, U, 30, cmap="viridis")
    fig.colorbar(cs, ax=ax, label="U_NI [J]")
    ax.plot([imin, 1, 1, imin, imin], [imin, imin, 1, 1, imin], "k-", lw=1, label="I_min ≤ I ≤ I_max")
    ax.plot(g, 1 + imed - g, "w--", lw=1, label="trace: i_x + i_z ≤ 1 + i_med (BD)")
    ax.plot(g, imed + imin - g, "w:", lw=1.5, label="trace: i_x + i_z ≥ i_med + i_min (IG)")
    if "target.K_NI_J" in d:
        E0 = float(d["target.K_NI_J"][0] + d["target.U_NI_J"][0])
        ax.plot(g, 3 * g - E0 / (0.5 * n ** 2 * Imax), "r-", lw=1, label=f"energy (eq 42), E = {E0:.3g} J")
    from matplotlib.colors import LinearSegmentedColormap
    rg = LinearSegmentedColormap.from_list("rg", ["red", "green"])
    k = _sub(len(ix))
    ax.scatter(ix[k], iz[k], c=d["time"][k], cmap=rg, s=2.5, alpha=0.6, linewidths=0)
    ax.set_xlim(imin - 0.02, 1.02)
    ax.set_ylim(imin - 0.02, 1.02)
    ax.set_xlabel("i_x0x0 = I_x0x0 / I_max")
    ax.set_ylabel("i_z0z0 = I_z0z0 / I_max")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _inertia_of(results_dir: Path):
    """Principal inertia from the case's target.ssv next to the results (by case name) or Envisat's."""
    ssv = REPO / "ssp" / results_dir.name / "resources" / "target.ssv"
    if ssv.is_file():
        from lxml import etree
        root = etree.parse(str(ssv)).getroot()
        vals = {}
        for p in root.iter("{*}Parameter"):
            real = p.find("{*}Real")
            if real is not None:
                vals[p.get("name")] = float(real.get("value"))
        return tuple(vals[f"inertia_T_{c}"] for c in ("xx", "yy", "zz"))
    return I_ENVISAT


def flatten(d, prefix=""):
    """Nested dicts and lists -> flat {key: scalar}, keys lower-case [a-z0-9_.-] (numbers.md)."""
    import re
    out = {}
    items = d.items() if isinstance(d, dict) else enumerate(d)
    for k, v in items:
        key = re.sub(r"[^a-z0-9_.-]", ".", f"{prefix}{k}".lower())
        if isinstance(v, (dict, list, tuple)):
            out.update(flatten(v, key + "."))
        else:
            out[key] = v
    return out


def derived(res):  # noqa: C901
    """The factor chain of docs/envisat.md from the analysis (axis 1, the spin axis)."""
    r = res["readings"]
    t_ex59 = r["exact/paper_eq59"]["Tdot_ms_day_T0_paper"][0]
    t_p63 = r["seed001_eq63/paper_eq59"]["Tdot_ms_day_T0_paper"][0]
    t_exmean = r["exact/sim_mean_abs"]["Tdot_ms_day_T0_paper"][0]
    t_exrms = r["exact/sim_rms"]["Tdot_ms_day_T0_paper"][0]
    t_exrms_mid = r["exact/sim_rms"]["Tdot_ms_day_T_mid"][0]
    fit = res["fit"]["Tdot_ms_per_day"]
    ax = res["omega_dir_T_end"]
    return {"derived.factor_pairing": t_ex59 / t_p63, "derived.factor_mean_field": t_exmean / t_ex59,
            "derived.factor_rms": t_exrms / t_exmean, "derived.factor_t_mid": t_exrms_mid / t_exrms,
            "derived.factor_paper_pairing_vs_printed": t_p63 / TDOT_PAPER_MS_DAY[0],
            "derived.factor_product": fit / TDOT_PAPER_MS_DAY[0],
            "derived.fit_vs_exact_rms_mid": fit / t_exrms_mid - 1.0,
            "derived.fit_vs_sommer": fit / OBSERVED["sommer_2017_ms_day"] - 1.0,
            "derived.fit_over_kucharski": fit / OBSERVED["kucharski_2014_ms_day"],
            "derived.tensor_scale_for_sommer": OBSERVED["sommer_2017_ms_day"] / fit,
            "derived.rms2_over_mean2_transverse": (res["B_rms_uT"][1] / res["B_mean_abs_uT"][1]) ** 2,
            "derived.mean_field_over_eq59_x": res["B_mean_abs_uT"][0] / B_MEAN_PAPER[0] / 1e6,
            "derived.mean_field_over_eq59_yz": 0.5 * (res["B_mean_abs_uT"][1] + res["B_mean_abs_uT"][2])
            / B_MEAN_PAPER[1] / 1e6,
            "derived.k_drop_j": res["K_start_J"] - res["K_end_J"],
            "derived.tau1_rms_years": r["exact/sim_rms"]["tau_days"][0] / 365.25,
            "derived.spin_axis_off_xb_rad": math.asin(min(1.0, math.hypot(ax[1], ax[2])))}


def write_study_file(res, path: Path, wall_s: float):
    """The analysis as a study file of the numbers contract (command: re-run the case, re-analyse)."""
    sys.path.insert(0, str(REPO))
    from orchestrator.docdata import write_study
    values = flatten(res)
    values.update(flatten(OBSERVED, "observed."))
    values.update(derived(res))
    summ = REPO / "results" / "envisat" / "summary.json"
    if summ.is_file():
        sd = json.loads(summ.read_text())
        for k in ("wall_time_s", "us_per_step", "steps", "real_time_factor"):
            if isinstance(sd.get(k), (int, float)):
                values[f"run.{k}"] = sd[k]
    path.parent.mkdir(parents=True, exist_ok=True)
    write_study(path.stem, ["tools/envisat_report.py", "--run", "--data", f"docs/data/{path.name}"],
                "the 20-day Envisat co-simulation (seed 001 sec. 4.4: ssp/envisat.ssp) and its "
                "analysis: mean field, decay times, spin-period growth, and the five gravity-gradient cases of sec. 3.4 "
                "(20 orbits each); 2-6 minutes (the 1.7e6 steps of the 20-day run, machine load)",
                values, wall_s, path=path)


def _fmt(v):
    return ", ".join(f"{x:.4g}" for x in v)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("csv", nargs="?", default=str(REPO / "results" / "envisat" / "results.csv"))
    p.add_argument("--out", default=str(REPO / "docs" / "envisat"))
    p.add_argument("--gg", action="append", default=[], metavar="DIR",
                   help="results folder of a gravity-gradient-only case: draw its U_GG and U_NI maps")
    p.add_argument("--no-plots", action="store_true")
    p.add_argument("--run", action="store_true",
                   help="first run the 20-day case (orchestrator/run.py ssp/envisat.ssp, about 1-2 minutes) "
                        "into the folder of CSV (default results/envisat)")
    p.add_argument("--data", metavar="JSON",
                   help="also write the numbers as a study file of docs/numbers contract (flat values), "
                        "e.g. docs/data/envisat_run.json")
    args = p.parse_args(argv)
    t0 = time.perf_counter()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.run:
        ssp = REPO / "ssp" / "envisat.ssp"
        if not ssp.is_file():
            p.error(f"{ssp} is missing: run make ssp first")
        sys.path.insert(0, str(REPO))
        from orchestrator import run as run_mod
        rc = run_mod.main([str(ssp), "--no-plots", "--no-report", "--output-dir", str(Path(args.csv).parent)])
        if rc != 0:
            print(f"error: the envisat run ended with exit status {rc}", file=sys.stderr)
            return rc
        for case in GG_CASES:                  # sec. 3.4: gravity gradient only, 20 orbits each
            gssp = REPO / "ssp" / f"{case}.ssp"
            if not gssp.is_file():
                p.error(f"{gssp} is missing: run make ssp first")
            rc = run_mod.main([str(gssp), "--no-plots", "--no-report", "--quiet",
                               "--output-dir", str(REPO / "results" / case)])
            if rc != 0:
                print(f"error: the {case} run ended with exit status {rc}", file=sys.stderr)
                return rc
            if str(REPO / "results" / case) not in args.gg:
                args.gg.append(str(REPO / "results" / case))
    if not Path(args.csv).is_file():
        p.error(f"{args.csv} not found: run python orchestrator/run.py ssp/envisat.ssp first, or pass --run")
    d = read_results(args.csv)
    res = decay_analysis(d)
    (out / "envisat.json").write_text(json.dumps(res, indent=2) + "\n")
    gg = {}
    for g in args.gg:
        gd = Path(g)
        gg[gd.name] = gg_analysis(read_results(gd / "results.csv"), _inertia_of(gd))
        a_ = gg[gd.name]
        print(f"{gd.name}: K_NI(0) {a_['k_ni0_j']:.4g} J vs range {a_['du_range_j']:.4g} J; Z_b from nadir "
              f"{a_['zb_nadir_min_deg']:.1f} .. {a_['zb_nadir_max_deg']:.1f} deg; ptp(K_NI + U_NI)/K_NI "
              f"{a_['jacobi_ptp_rel']:.2g}")
    if args.data:
        write_study_file(dict(res, gg=gg), Path(args.data), time.perf_counter() - t0)
    print(f"run: {res['span_days']:.2f} days, {res['rows']} rows; |omega| {res['omega_norm_deg_s_start_end'][0]:.4f} -> "
          f"{res['omega_norm_deg_s_start_end'][1]:.4f} deg/s; T0 = {res['T0_sim_s']:.3f} s")
    print(f"mean |B| along body axes [uT]: {_fmt(res['B_mean_abs_uT'])} (paper eq 59: 9.1, 17.9, 17.9); "
          f"rms: {_fmt(res['B_rms_uT'])}")
    print(f"tau [days] and T_dot [ms/day] (T0 = 131.678 s as the paper / T0 = {res['T0_sim_s']:.3f} s of the run / "
          f"T = {res['T_mid_s']:.3f} s at mid-run):")
    print(f"  paper eqs 60, 63: tau {_fmt(TAU_PAPER_DAYS)}; T_dot {_fmt(TDOT_PAPER_MS_DAY)}")
    for k, r in res["readings"].items():
        print(f"  {k:28s} tau {_fmt(r['tau_days'])}; T_dot {_fmt(r['Tdot_ms_day_T0_paper'])} / "
              f"{_fmt(r['Tdot_ms_day_T0_sim'])} / {_fmt(r['Tdot_ms_day_T_mid'])}")
    f = res["fit"]
    print(f"fitted from the simulated period: T_dot = {f['Tdot_ms_per_day']:.2f} ms/day over {f['span_days']:.1f} days "
          f"(rms residual {f['rms_residual_s']:.3f} s)")
    for k in ("fit_first_5_days", "fit_last_5_days"):
        if k in res:
            print(f"  {k}: {res[k]['Tdot_ms_per_day']:.2f} ms/day")
    o = OBSERVED
    print(f"observed: Kucharski {o['kucharski_2014_ms_day']:.1f} ms/day, Sommer {o['sommer_2017_ms_day']:.1f} "
          f"+- {o['sommer_2017_sigma_ms_day']:.1f} ms/day; period {o['spin_period_2013_09_25_s']:.1f} s on 2013-09-25")
    if not args.no_plots:
        plot_spin_period(d, f, out / "spin_period.png")
        plot_body_rates(d, out / "body_rates.png")
        plot_ugg_map(d, I_ENVISAT, out / "ugg_map.png", "Envisat, gravity gradient + IGRF eddy currents, 20 days "
                     "(cf. seed 001 Fig. 17)")
        plot_uni_plane(d, I_ENVISAT, out / "uni_plane.png", "Envisat, gravity gradient + IGRF eddy currents")
        for g in args.gg:
            gd = Path(g)
            dd = read_results(gd / "results.csv")
            inertia = _inertia_of(gd)
            plot_ugg_map(dd, inertia, out / f"{gd.name}_ugg_map.png", f"{gd.name}: U_GG(θ, φ) and trajectory")
            plot_uni_plane(dd, inertia, out / f"{gd.name}_uni_plane.png", f"{gd.name}: U_NI plane")
        print(f"plots -> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
