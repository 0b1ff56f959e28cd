#!/usr/bin/env python3
"""Configuration perpendicular against parallel (seed 000 sec. IV.A.1, eqs 10-11, Fig. 3): the study
behind docs/perpendicular.md.

    python tools/perp_study.py [--out docs/data/perp.json] [--figures docs/figures]
                               [--runs-dir results/perp_study] [--horizon S] [--no-runs]

1. The paper's "the magnetic field decreases to half ... the characteristic time ... divided by
   four", checked: |B_perp|/|B_par| and the torque ratio on a sphere (rate perpendicular to both
   fields) for the dipole (eq 72) and the exact loop (eddybrake.eddy.perpendicular_parallel_field_ratio)
   as a function of d/a; figure perp_ratio.png.
2. Fig. 3's null force at the case geometry with the exact loop (our MTT kernels).
3. The cases ssp/ariane4 and ssp/ariane4_perp run by orchestrator/run.py to the goal |omega_t| <= 3
   deg/s (or --horizon): time to threshold, Delta-V, mean eddy torque and force, pointing and
   coil-axis excursions; figure perp_runs.png.  Wall time (compiled core, both to the goal):
   about 3 min for ariane4 and 6 min for ariane4_perp on the shared 2-core machine (wall_s and
   par.wall_s / perp.wall_s in the data file).

Writes docs/data/perp.json (the data-file contract of /work/notes/numbers.md: study, command,
description, generated_at, commit, wall_s, values) and the two PNGs.  Needs ``make ssp`` first.
"""
from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(ROOT / "orchestrator"))

import numpy as np  # noqa: E402

from eddybrake import coil, eddy  # noqa: E402
from fmu_common.cases import COIL  # noqa: E402

STUDY = "perp"
CASES = ("ariane4", "ariane4_perp")
DAY = 86400.0
DISTANCES_M = (2.5, 3.3, 5.0, 7.5, 10.0, 15.0, 20.0, 30.0, 50.0, 100.0)


def _key(d: float) -> str:
    return f"d{d:g}".replace(".", "p")


def ratio_values() -> dict:
    a = COIL["radius_m"]
    v = {"coil_radius_m": a, "field_ratio_dipole": eddy.perpendicular_parallel_field_ratio(a, 10.0, "dipole")}
    v["torque_ratio_dipole"] = v["field_ratio_dipole"] ** 2
    v["tau_ratio_dipole"] = 1.0 / v["torque_ratio_dipole"]
    for d in DISTANCES_M:
        f = eddy.perpendicular_parallel_field_ratio(a, d)
        v[f"field_ratio_loop.{_key(d)}"] = f
        v[f"torque_ratio_loop.{_key(d)}"] = f * f
        v[f"tau_ratio_loop.{_key(d)}"] = 1.0 / (f * f)
    v["d_over_a_case"] = 10.0 / a
    return v


def null_force_values() -> dict:
    """Fig. 3 at 10 m in the loop's plane with the exact loop: rate in the plane of m_c and r
    against a rate out of it (sphere tensor of the 2D example, eq 69)."""
    M = eddy.sphere_tensor(3.5e7, 2.0, 3e-3)
    r = (0.0, 10.0, 0.0)
    B, L = coil.loop_field_and_jacobian(COIL["turns"], COIL["current_A"], COIL["radius_m"], (0, 0, 0),
                                        (1.0, 0.0, 0.0), r)
    w_null = (math.radians(5.8), math.radians(5.8), 0.0)
    w_out = (0.0, 0.0, math.radians(5.8) * math.sqrt(2.0))
    f_null = np.linalg.norm(eddy.eddy_force(M, w_null, B, L))
    f_out = np.linalg.norm(eddy.eddy_force(M, w_out, B, L))
    m_c = coil.loop_moment(COIL["turns"], COIL["current_A"], COIL["radius_m"], (1.0, 0.0, 0.0))
    f_out_dip = np.linalg.norm(eddy.perpendicular_sphere_force_dipole(M[0][0], m_c, r, w_out))
    # the same rates in configuration parallel (coil axis along r)
    Bp, Lp = coil.loop_field_and_jacobian(COIL["turns"], COIL["current_A"], COIL["radius_m"], (0, 0, 0),
                                          (0.0, 1.0, 0.0), r)
    f_par = np.linalg.norm(eddy.eddy_force(M, w_out, Bp, Lp))
    return {"fig3.force_null_rate_mn": float(f_null) * 1e3, "fig3.force_out_of_plane_rate_mn": float(f_out) * 1e3,
            "fig3.force_out_of_plane_rate_dipole_mn": float(f_out_dip) * 1e3,
            "fig3.force_parallel_same_rate_mn": float(f_par) * 1e3}


def run_case(case: str, out: Path, horizon: float | None) -> Path:
    cmd = [sys.executable, str(ROOT / "orchestrator" / "run.py"), str(ROOT / "ssp" / f"{case}.ssp"),
           "--output-dir", str(out), "--output-interval", "600", "--no-report", "--no-plots"]
    if horizon is not None:
        cmd += ["--stop-time", repr(float(horizon))]
    print(f"running {case} (progress bar below) ...", flush=True)
    rc = subprocess.run(cmd, cwd=ROOT).returncode
    if rc not in (0, 3):
        raise SystemExit(f"error: {case} run failed with exit status {rc} (see {out})")
    return out


def _mag(c: dict, name: str) -> np.ndarray:
    return np.sqrt(sum(c[f"{name}.{k}"] ** 2 for k in "xyz"))


def run_values(case: str, out: Path) -> tuple[dict, dict]:
    from results_csv import read_columns
    s = json.loads((out / "summary.json").read_text())
    c = read_columns(out / "results.csv")
    t = c["time"]
    tag = "par" if case == "ariane4" else "perp"
    first = t <= DAY
    w = c["target.omega_norm_deg_s"]
    slope = np.polyfit(t[first], w[first], 1)[0] * DAY          # deg/s per day over day 1
    after = t >= 3600.0
    r_c = np.stack([c[f"chaser.r_CN_N.{k}"] for k in "xyz"], 1)
    v_c = np.stack([c[f"chaser.v_CN_N.{k}"] for k in "xyz"], 1)
    h = np.cross(r_c, v_c)
    h /= np.linalg.norm(h, axis=1)[:, None]
    axis = np.stack([c[f"chaser.coil_axis_N.{k}"] for k in "xyz"], 1)
    psi = c["controller.pointing_angle_deg"]
    target_psi = 90.0 if tag == "perp" else 0.0
    v = {
        f"{tag}.completed": s.get("stop_kind") == "goal",
        f"{tag}.stop_reason": s.get("stop_reason"),
        f"{tag}.sim_time_d": float(s["sim_time_s"]) / DAY,
        f"{tag}.time_to_threshold_d": (None if s.get("time_to_threshold_s") is None
                                       else float(s["time_to_threshold_s"]) / DAY),
        f"{tag}.dv_m_s": float(s["delta_v_m_s"]),
        f"{tag}.omega_final_deg_s": float(s["omega_target_final_deg_s"]),
        f"{tag}.omega_rate_day1_deg_s_per_day": float(slope),
        f"{tag}.mean_torque_day1_mn_m": float(np.mean(_mag(c, "target.T_eddy_T")[first]) * 1e3),
        f"{tag}.mean_force_mn": float(np.mean(_mag(c, "target.F_eddy_N")) * 1e3),
        f"{tag}.mean_f1_mn": float(np.mean(_mag(c, "controller.F1_N")) * 1e3),
        f"{tag}.mean_f2_mn": float(np.mean(_mag(c, "controller.F2_N")) * 1e3),
        f"{tag}.mean_omega_c_deg_s": float(np.mean(c["controller.omega_c_deg_s"])),
        f"{tag}.dv_rate_m_s_per_day": float(np.polyfit(t[after], c["controller.dv_sum_m_s"][after], 1)[0] * DAY),
        f"{tag}.max_pointing_dev_deg": float(np.max(np.abs(psi[after] - target_psi))),
        f"{tag}.max_coil_out_of_plane_deg": float(np.degrees(np.max(np.abs(np.arcsin(
            np.clip(np.sum(axis * h, 1), -1, 1)))[after]))),
        f"{tag}.max_abs_eps_r": float(np.max(np.abs(c["controller.eps_r"]))),
        f"{tag}.wall_s": float(s["wall_time_s"]),
    }
    series = {"t_d": t / DAY, "omega": w, "dv": c["controller.dv_sum_m_s"]}
    return v, series


def figure_ratio(path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    a = COIL["radius_m"]
    d = np.geomspace(1.2 * a, 100 * a, 400)
    f = np.array([eddy.perpendicular_parallel_field_ratio(a, x) for x in d])
    fig, ax = plt.subplots(figsize=(7.0, 4.2))
    ax.semilogx(d / a, f * f, label="exact loop: torque ratio = (|B⊥|/|B∥|)²")
    ax.axhline(0.25, color="k", ls="--", lw=1, label="dipole (eq 72): 1/4, the paper's 'half the field'")
    ax.axvline(10.0 / a, color="tab:red", ls=":", lw=1, label="ariane4 cases: d = 10 m, a = 1.65 m")
    ax.set_xlabel("distance / coil radius, d/a [-]")
    ax.set_ylabel("T⊥ / T∥ on a sphere (rate ⊥ both fields) [-]")
    ax.set_ylim(0.0, 1.0)
    ax.set_title("Configuration ⊥ vs ∥ at the same distance: torque ratio\n"
                 "(the characteristic time ratio τ⊥/τ∥ is its inverse: ×4 in the dipole model)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def figure_runs(path: Path, series: dict) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10.0, 4.0))
    for tag, label in (("par", "ariane4 (configuration ∥)"), ("perp", "ariane4_perp (configuration ⊥)")):
        s = series[tag]
        a1.plot(s["t_d"], s["omega"], label=label)
        a2.plot(s["t_d"], s["dv"], label=label)
    a1.axhline(3.0, color="k", ls="--", lw=1, label="goal 3 deg/s")
    a1.set_xlabel("time [days]")
    a1.set_ylabel("target |ω| [deg/s]")
    a1.set_title("De-tumbling of the Ariane-4 H10")
    a2.set_xlabel("time [days]")
    a2.set_ylabel("cumulative ΔV, eq 42 [m/s]")
    a2.set_title("ΔV of the chaser")
    for ax in (a1, a2):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0].replace("\n", " "))
    p.add_argument("--out", default="docs/data/perp.json", help="data file (default: %(default)s)")
    p.add_argument("--figures", default="docs/figures", help="folder of the PNGs (default: %(default)s)")
    p.add_argument("--runs-dir", default="results/perp_study", help="run folders (default: %(default)s)")
    p.add_argument("--horizon", type=float, default=None,
                   help="stop time of both runs [s] (default: each case's own, to the goal)")
    p.add_argument("--no-runs", action="store_true",
                   help="only the field/torque ratios and Fig. 3 (no case runs, no perp_runs.png)")
    args = p.parse_args(argv)
    if args.horizon is not None and not (math.isfinite(args.horizon) and args.horizon > 0):
        p.error(f"--horizon must be a positive number of seconds, got {args.horizon!r}")
    for case in CASES:
        if not args.no_runs and not (ROOT / "ssp" / f"{case}.ssp").exists():
            p.error(f"ssp/{case}.ssp not found: run `make ssp` first")
    t0 = time.perf_counter()
    figs = ROOT / args.figures
    figs.mkdir(parents=True, exist_ok=True)
    values = ratio_values()
    values.update(null_force_values())
    figure_ratio(figs / "perp_ratio.png")
    if not args.no_runs:
        series = {}
        for case in CASES:
            out = run_case(case, ROOT / args.runs_dir / case, args.horizon)
            v, s = run_values(case, out)
            values.update(v)
            series["par" if case == "ariane4" else "perp"] = s
        figure_runs(figs / "perp_runs.png", series)
        if values["par.time_to_threshold_d"] and values["perp.time_to_threshold_d"]:
            values["time_ratio_perp_par"] = values["perp.time_to_threshold_d"] / values["par.time_to_threshold_d"]
        else:
            values["time_ratio_perp_par"] = None
        values["dv_ratio_perp_par"] = values["perp.dv_m_s"] / values["par.dv_m_s"]
        t_par = series["par"]["t_d"][-1]                  # where ariane4 stopped (its goal)
        sp = series["perp"]
        values["perp.omega_at_par_end_deg_s"] = float(np.interp(t_par, sp["t_d"], sp["omega"]))
        values["perp.dv_at_par_end_m_s"] = float(np.interp(t_par, sp["t_d"], sp["dv"]))
        values["day1_rate_ratio_perp_par"] = (values["perp.omega_rate_day1_deg_s_per_day"]
                                              / values["par.omega_rate_day1_deg_s_per_day"])
        values["day1_torque_ratio_perp_par"] = (values["perp.mean_torque_day1_mn_m"]
                                                / values["par.mean_torque_day1_mn_m"])
        values["horizon_s"] = args.horizon
    # eq (40) with the chaser turning at the orbital rate n of the 700 km orbit (Agora, d = 10 m, tau_m3)
    from eddybrake import orbit
    from fmu_common.cases import AGORA, ARIANE4
    n = math.sqrt(orbit.MU_EARTH / (orbit.R_EARTH + ARIANE4["orbit"]["altitude_m"]) ** 3)
    values["orbital_rate_deg_s"] = math.degrees(n)
    values["f2_at_orbital_rate_mn"] = AGORA["mass_kg"] * ARIANE4["distance_m"] * n / ARIANE4["tau_m"][2] * 1e3
    from sampled import loop_gains, spectral_radius
    k, c = loop_gains((20.0, 12.0, 700.0, 10.0, 6.0))["pointing"]
    values["pointing_loop_spectral_radius"] = spectral_radius(k, c, 1.0, 2.0)
    sys.path.insert(0, str(ROOT))
    from orchestrator.docdata import write_study
    command = ["tools/perp_study.py", "--out", args.out]
    if args.figures != "docs/figures":
        command += ["--figures", args.figures]
    if args.horizon is not None:
        command += ["--horizon", repr(args.horizon)]
    if args.no_runs:
        command += ["--no-runs"]
    wall = time.perf_counter() - t0
    out = ROOT / args.out
    out.parent.mkdir(parents=True, exist_ok=True)
    write_study(STUDY, command,
                "configuration perpendicular vs parallel: the paper's 'divided by four' (dipole "
                "and exact loop), Fig. 3 null force, ariane4_perp against ariane4 to the goal "
                "(wall ~9 min on a shared 2-core machine, nearly all the two runs)",
                values, wall, path=out)    # (checks the keys, numpy scalars to Python's)
    print(f"wrote {out} ({wall:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
