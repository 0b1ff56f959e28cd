#!/usr/bin/env python3
"""Study ``cases``: the results of docs/cases.md from full runs of the five coupled cases.

    python tools/study_cases.py [--out docs/data/cases.json] [--runs-dir results/reproduce/cases]
                                [--jobs 2] [--only ariane4,...]

Runs ``orchestrator/run.py ssp/<case>.ssp --no-report --output-dir RUNS/<case>`` for ariane4 (to
|omega_t| <= 3 deg/s, ~26 s with the compiled core), ariane4_paper (loses control at ~3 424 s),
ariane5 (to 6 deg/s, ~150 s), ariane5_paper (loses control at ~17 600 s) and sphere2d (200 s at
0.01 s steps), two at a time, and reads each run's ``summary.json`` (stop, steps, Delta-V) and
``results.csv`` (the rows every output interval: distance and pointing ranges, mean forces, |omega|
at given days).  Beside them the sampled-loop spectral radii the text quotes
(``eddybrake.guidance``), the sphere's tau_t (eq 78, ``eddybrake.characteristic_times``) and the
paper's published values the tables compare with (seed 000 sec. V.A, V.B), so that every number of
the results section comes from this file.  Writes ``docs/data/cases.json`` (orchestrator/docdata.py).
Wall time ~3 min on an idle 2-core machine (ariane5 dominates).
"""
from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "src"))

import numpy as np  # noqa: E402

from eddybrake import orbit  # noqa: E402
from eddybrake.characteristic_times import sphere_example  # noqa: E402
from eddybrake.guidance import distance_loop_spectral_radius, sampled_pd_loop_spectral_radius  # noqa: E402
from orchestrator.docdata import write_study  # noqa: E402
from orchestrator.results_csv import read_columns  # noqa: E402

DAY = 86400.0
# case -> extra run.py arguments (the doc's commands)
CASES = {"ariane5": [], "ariane4": [], "ariane4_paper": [], "ariane5_paper": [],
         "sphere2d": ["--stop-time", "200"]}
# the paper's published values the tables compare with (seed 000)
PAPER = {"ariane4.dv_m_s": 20.24,           # sec. V.A, Delta-V of the Ariane-4 de-tumbling
         "ariane5.dv_m_s": 17.6}            # sec. V.B
CHASER_MASS_KG = 1402.0                     # Agora, seed 000 sec. IV.D
DISTANCE_M = 10.0


def _run(case, runs_dir):
    out = runs_dir / case
    argv = [sys.executable, "orchestrator/run.py", f"ssp/{case}.ssp", "--no-report", "--output-dir", str(out),
            *CASES[case]]
    log = open(runs_dir / f"{case}.log", "w")
    return subprocess.Popen(argv, cwd=REPO, stdout=log, stderr=subprocess.STDOUT), log, time.perf_counter()


def run_cases(cases, runs_dir, jobs):
    runs_dir.mkdir(parents=True, exist_ok=True)
    pending, running, walls = list(cases), [], {}
    while pending or running:
        while pending and len(running) < jobs:
            case = pending.pop(0)
            print(f"cases: running {case} ...", flush=True)
            running.append((case, *_run(case, runs_dir)))
        time.sleep(0.5)
        for item in list(running):
            case, proc, log, t0 = item
            rc = proc.poll()
            if rc is None:
                continue
            log.close()
            running.remove(item)
            walls[case] = time.perf_counter() - t0
            ok = rc == 0 or (rc == 3 and case.endswith("_paper"))       # the paper cases lose control
            print(f"cases: {case} exit {rc} in {walls[case]:.1f} s", flush=True)
            if not ok:
                raise SystemExit(f"cases: {case} failed (exit {rc}); see {runs_dir / (case + '.log')}")
    return walls


def _norm(cols, name):
    return np.sqrt(sum(cols[f"{name}.{c}"] ** 2 for c in "xyz"))


def _at(t, y, when):
    i = int(np.argmin(abs(t - when)))
    return float(y[i])


def _read(runs_dir, case, names):
    summary = json.loads((runs_dir / case / "summary.json").read_text())
    cols = read_columns(runs_dir / case / "results.csv", names)
    return summary, cols


COLS = ["controller.distance_m", "controller.pointing_angle_deg", "controller.dv_sum_m_s",
        "controller.omega_c_deg_s", "target.omega_norm_deg_s",
        *[f"controller.{v}.{c}" for v in ("F1_N", "F2_N", "T_man_C") for c in "xyz"],
        *[f"target.omega_TN_T.{c}" for c in "xyz"], *[f"target.r_TN_N.{c}" for c in "xyz"]]


def _common(summary, cols):
    t = cols["time"]
    d = cols["controller.distance_m"]
    return {"time_s": summary.get("time_to_threshold_s") or summary["sim_time_s"],
            "sim_time_s": summary["sim_time_s"], "steps": summary["steps"],
            "stop_reason": summary["stop_reason"],
            "dv_eq42_m_s": summary["delta_v_m_s"], "dv_combined_m_s": summary["delta_v_combined_m_s"],
            "distance_min_m": float(d.min()), "distance_max_m": float(d.max()),
            "pointing_max_deg": float(cols["controller.pointing_angle_deg"].max()),
            "omega_final_deg_s": summary["omega_target_final_deg_s"], "rows": int(len(t)),
            "wall_s": round(summary["wall_time_s"], 1)}


def values(runs_dir, walls):
    v = {"paper": PAPER}
    # --- ariane4
    s, c = _read(runs_dir, "ariane4", COLS)
    a4 = _common(s, c)
    t = c["time"]
    a4["time_days"] = a4["time_s"] / DAY
    a4["dv_combined_below_eq42_pct"] = 100 * (1 - a4["dv_combined_m_s"] / a4["dv_eq42_m_s"])
    a4["dv_above_paper_pct"] = 100 * (a4["dv_eq42_m_s"] / PAPER["ariane4.dv_m_s"] - 1)
    a4["dv_combined_above_paper_pct"] = 100 * (a4["dv_combined_m_s"] / PAPER["ariane4.dv_m_s"] - 1)
    wz = abs(c["target.omega_TN_T.z"]) * 180 / math.pi
    below = np.nonzero(wz > 0.1)[0]                     # |omega_z| <= 0.1 deg/s from then on
    a4["omega_z_gone_days"] = float(t[below[-1] + 1] / DAY) if len(below) and below[-1] + 1 < len(t) else None
    a4["mean_f1_n"] = float(_norm(c, "controller.F1_N").mean())
    a4["mean_f2_n"] = float(_norm(c, "controller.F2_N").mean())
    a4["mean_t_nm"] = float(_norm(c, "controller.T_man_C").mean())
    wc = float(np.mean(c["controller.omega_c_deg_s"])) * math.pi / 180
    a4["mean_omega_c_rad_s"] = wc
    a4["f2_estimate_n"] = CHASER_MASS_KG * DISTANCE_M * wc / 700.0          # m_c d |omega_c| / tau_m3
    r0 = math.sqrt(sum(c[f"target.r_TN_N.{k}"][0] ** 2 for k in "xyz"))
    a4["orbital_rate_rad_s"] = math.sqrt(orbit.MU_EARTH / r0 ** 3)
    v["ariane4"] = a4
    # --- ariane4_paper
    s, c = _read(runs_dir, "ariane4_paper", COLS)
    p4 = _common(s, c)
    t, dv, d = c["time"], c["controller.dv_sum_m_s"], c["controller.distance_m"]
    p4["time_min"] = p4["sim_time_s"] / 60
    p4["dv_before_stop_m_s"] = float(dv[t <= p4["sim_time_s"] - 4][-1])
    p4["dv_before_stop_at_s"] = float(t[t <= p4["sim_time_s"] - 4][-1])
    p4["pointing_max_20min_deg"] = float(c["controller.pointing_angle_deg"][t <= 1200].max())
    p4["dv_20min_m_s"] = _at(t, dv, 1200)
    p4["dv_30min_m_s"] = _at(t, dv, 1800)
    p4["distance_dev_max_50min_m"] = float(abs(d[t <= 3000] - DISTANCE_M).max())
    p4["rho_distance"] = distance_loop_spectral_radius(20.0, 2000.0, 1.0, 2.0)
    v["ariane4_paper"] = p4
    # --- ariane5
    s, c = _read(runs_dir, "ariane5", COLS)
    a5 = _common(s, c)
    t, w = c["time"], c["target.omega_norm_deg_s"]
    a5["time_days"] = a5["time_s"] / DAY
    for day in (30, 60, 90):
        a5[f"omega_day{day}_deg_s"] = _at(t, w, day * DAY)
    a5["mean_f1_n"] = float(_norm(c, "controller.F1_N").mean())
    a5["mean_f2_n"] = float(_norm(c, "controller.F2_N").mean())
    rp, ra = orbit.R_EARTH + 250e3, orbit.R_EARTH + 35786e3           # the case's perigee and apogee
    a = (rp + ra) / 2
    vp, va = (math.sqrt(orbit.MU_EARTH * (2 / r - 1 / a)) for r in (rp, ra))
    a5.update(v_perigee_km_s=vp / 1e3, v_apogee_km_s=va / 1e3, separation_apogee_m=DISTANCE_M * va / vp)
    a5["dv_ratio_paper"] = a5["dv_eq42_m_s"] / PAPER["ariane5.dv_m_s"]
    v["ariane5"] = a5
    # --- ariane5_paper
    s, c = _read(runs_dir, "ariane5_paper", COLS)
    p5 = _common(s, c)
    t, d = c["time"], c["controller.distance_m"]
    r = np.sqrt(sum(c[f"target.r_TN_N.{k}"] ** 2 for k in "xyz"))
    p5["time_h"] = p5["sim_time_s"] / 3600
    p5["r_stop_km"] = float(r[-1]) / 1e3
    p5["r_apogee_km"] = ra / 1e3
    later = t >= 1800
    p5["pointing_median_after_30min_deg"] = float(np.median(c["controller.pointing_angle_deg"][later]))
    p5["distance_dev_max_first_h_m"] = float(abs(d[t <= 3600] - DISTANCE_M).max())
    p5["distance_dev_max_m"] = float(abs(d - DISTANCE_M).max())
    p5["rho_distance"] = distance_loop_spectral_radius(50.0, 3000.0, 1.0, 2.0)
    p5["efold_min"] = 1.0 / math.log(p5["rho_distance"]) / 60           # steps of 1 s
    v["ariane5_paper"] = p5
    # --- sphere2d
    s, c = _read(runs_dir, "sphere2d", COLS)
    sp = {"omega0_deg_s": float(c["target.omega_norm_deg_s"][0]),
          "omega_final_deg_s": s["omega_target_final_deg_s"], "sim_time_s": s["sim_time_s"]}
    ex = sphere_example()
    sp["tau_t_s"] = ex.tau_t
    sp["omega_predicted_deg_s"] = sp["omega0_deg_s"] * math.exp(-sp["sim_time_s"] / ex.tau_t)
    k, cc = 1 / 0.1 ** 2, 1 / 0.1                                        # tau_m4 = tau_m5 = 0.1 s
    sp["rho_pointing"] = sampled_pd_loop_spectral_radius(k, cc, 0.01, 0.0)
    sp["rho_pointing_step_0_2"] = sampled_pd_loop_spectral_radius(k, cc, 0.2, 0.0)
    sp["rho_distance"] = distance_loop_spectral_radius(5.0, 1000.0, 0.01, 0.0)
    v["sphere2d"] = sp
    v["wall"] = {case: round(w, 1) for case, w in walls.items()}
    return v


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=str(REPO / "docs" / "data" / "cases.json"))
    ap.add_argument("--runs-dir", default=str(REPO / "results" / "reproduce" / "cases"))
    ap.add_argument("--jobs", type=int, default=2, help="cases run at once (default 2)")
    ap.add_argument("--no-run", action="store_true", help="read the runs already in --runs-dir")
    args = ap.parse_args(argv)
    if args.jobs < 1:
        ap.error("--jobs must be >= 1")
    t0 = time.perf_counter()
    runs_dir = Path(args.runs_dir)
    walls = {} if args.no_run else run_cases(list(CASES), runs_dir, args.jobs)
    vals = values(runs_dir, walls)
    wall = time.perf_counter() - t0
    out = write_study("cases", ["tools/study_cases.py"],
                      "full runs of ariane4, ariane4_paper, ariane5, ariane5_paper, sphere2d (200 s) "
                      "for docs/cases.md; ~3 min on 2 idle cores", vals, wall,
                      path=Path(args.out))
    print(f"cases: wrote {out} in {wall:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
