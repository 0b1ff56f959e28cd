#!/usr/bin/env python3
"""The papers' figures reproduced from our runs: ``make figures`` (docs/figures.md).

    python tools/figures.py [--out docs/data/figures.json] [--figures-dir docs/figures]
                            [--envisat-dir docs/envisat] [--runs build/figures_runs] [--reuse]

Runs the cases behind the figures with ``orchestrator/run.py`` (each into ``RUNS/<case>``):
``sphere2d`` (3600 s, seed 000 Fig. 6), ``ariane4`` (to 3 deg/s, Figs 8-11), ``ariane5`` (to
6 deg/s, recorded every 120 s so that the perigee passes are sampled, Figs 12-15), ``envisat``
(20 days, seed 001 Figs 16-17, spin period) and the five gravity-gradient cases of seed 001
sec. 3.4 (Figs 3-14), and the first orbit of ariane4 and ariane5 recorded every step; then draws

* ``FIGURES/fig06_sphere2d_kinematics.png``, ``fig08_ariane4_kinematics.png``,
  ``fig09_ariane4_maneuvers.png``, ``fig09b_ariane4_maneuvers_first_orbit.png`` (every step of
  the first orbit: the start-up transient), ``fig10_ariane4_orbit_target.png``,
  ``fig11_ariane4_orbit_chaser.png``, ``fig12_ariane5_kinematics.png``,
  ``fig13_ariane5_maneuvers.png``, ``fig13b_ariane5_maneuvers_first_orbit.png``,
  ``fig14_ariane5_orbit_target.png``, ``fig15_ariane5_orbit_chaser.png`` with the builders of :mod:`orchestrator.plots` (the run
  plots' own: orbit means with a min-max band for long runs, maneuvers on log axes, cumulative
  Delta-V per term of eq 42);
* the Envisat figures with ``tools/envisat_report.py`` into ``ENVISAT_DIR`` (its own files:
  spin period, body rates, U_GG maps, U_NI planes);

and writes the numbers the captions of docs/figures.md quote to ``OUT`` (the data-file contract
of docs/data: ``make reproduce`` re-runs this command).  On a fresh clone, ``make figures``
took 22.7 min (19 min of it this script) on the shared 2-core machine at load ~18, 7 min of CPU;
ariane5 (1.03e7 steps) is most of it.  ``--reuse`` skips a case whose results folder
already holds a summary.json (for re-drawing only; the data file then still says what it read).
"""
from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "src"))

from orchestrator import plots  # noqa: E402
from orchestrator.docdata import write_study  # noqa: E402
from orchestrator.orbit_bands import orbit_stats, run_orbits  # noqa: E402
from orchestrator.results_csv import read_columns, read_header  # noqa: E402

DAY_S = 86400.0
D_TH_M = 1.65                                  # seed 000 sec. V, the thrusters' lever arm (controller d_th_m)
GG_CASES = ("envisat_gg_case1", "envisat_gg_case1_body", "envisat_gg_case2", "envisat_gg_2013",
            "flat_satellite_gg")
# run name -> (ssp/<case>.ssp, extra run.py options).  The *_first_orbit runs record every step
# of the first orbit: the start-up transient of the maneuvers (seed 000 Fig. 9's peaks) lasts
# minutes, which the full runs' 60 s / 120 s recording cannot resolve.
CASES = {"sphere2d": ("sphere2d", []), "ariane4": ("ariane4", []),
         "ariane4_first_orbit": ("ariane4", ["--stop-time", "5940", "--output-interval", "1"]),
         "ariane5": ("ariane5", ["--output-interval", "120"]),
         "ariane5_first_orbit": ("ariane5", ["--stop-time", "38000", "--output-interval", "1"]),
         "envisat": ("envisat", []), **{c: (c, []) for c in GG_CASES}}
SEED000_FIGURES = {"sphere2d": {"kinematics": "fig06"},
                   "ariane4": {"kinematics": "fig08", "maneuvers": "fig09", "orbit_target": "fig10",
                               "orbit_chaser": "fig11"},
                   "ariane5": {"kinematics": "fig12", "maneuvers": "fig13", "orbit_target": "fig14",
                               "orbit_chaser": "fig15"}}
TITLES = {"sphere2d": "sphere (2D example, seed 000 §IV.D)", "ariane4": "Ariane-4 H10 (seed 000 §V.A)",
          "ariane5": "Ariane-5 EPS (seed 000 §V.B)"}


class FigureError(Exception):
    """A case cannot be run or read: one line for the user."""


def run_case(case: str, runs: Path, reuse: bool) -> Path:
    out = runs / case
    if reuse and (out / "summary.json").is_file() and (out / "results.csv").is_file():
        print(f"  {case}: reusing {out}", flush=True)
        return out
    name, extra = CASES[case]
    ssp = REPO / "ssp" / f"{name}.ssp"
    if not ssp.is_file():
        raise FigureError(f"{ssp.relative_to(REPO)} is missing: run `make ssp` first")
    cmd = [sys.executable, str(REPO / "orchestrator" / "run.py"), str(ssp), "--output-dir", str(out),
           "--no-report", "--no-plots", *extra, *([] if sys.stderr.isatty() else ["--quiet"])]
    print(f"  {case}: running {' '.join(cmd[2:])}", flush=True)
    t0 = time.perf_counter()
    r = subprocess.run(cmd, cwd=REPO)
    if r.returncode != 0:
        raise FigureError(f"{case}: orchestrator/run.py exited with status {r.returncode} ({' '.join(cmd[1:])})")
    print(f"  {case}: {time.perf_counter() - t0:.1f} s", flush=True)
    return out


def read_run(out: Path, prefixes=("controller.", "target.", "chaser.")):
    """The columns the figures use (not the whole table: ariane5 has 86 000 rows of 111)."""
    header = read_header(out / "results.csv")
    keep = [h for h in header if h != "time" and h.startswith(prefixes)
            and not h.startswith(("controller.chi_", "chaser.inertia_out", "chaser.coil_", "target.B_coil",
                                  "target.F_tc", "target.T_tc", "target.T_eddy", "target.F_eddy",
                                  "chaser.omega_CN_", "chaser.q_CN"))]
    d = read_columns(out / "results.csv", keep)
    summary = json.loads((out / "summary.json").read_text())
    return d, summary


# --- numbers of the captions -----------------------------------------------------------------------

def _f(x):
    x = float(x)
    return x if math.isfinite(x) else None


def _first_below(t, y, level):
    """First time [days] at which y <= level, None if never."""
    k = np.flatnonzero(np.asarray(y) <= level)
    return _f(t[k[0]] / DAY_S) if k.size else None


def coupled_values(case: str, d, summary) -> dict:
    """Caption numbers of one chaser-target run (seed 000 Figs 6, 8-15)."""
    t = d["time"]
    v = {"stop_days": _f(t[-1] / DAY_S), "stop_s": _f(t[-1]), "rows": int(len(t)),
         "record_interval_s": _f(t[2] - t[1]) if len(t) > 2 else None,
         "omega_start_deg_s": _f(d["target.omega_norm_deg_s"][0]),
         "omega_end_deg_s": _f(d["target.omega_norm_deg_s"][-1]),
         "dv_sum_m_s": _f(summary.get("delta_v_m_s", d["controller.dv_sum_m_s"][-1])),
         "dv_combined_m_s": _f(summary.get("delta_v_combined_m_s", d["controller.dv_combined_m_s"][-1]))}
    orbits = run_orbits(d)
    v["orbits"] = int(orbits[-1]) if orbits is not None else 0
    # after the transient: from the second orbit on (or after 10 % of a short run)
    late = orbits >= 1 if orbits is not None else t >= t[0] + 0.1 * (t[-1] - t[0])
    early = ~late
    F1, F2 = plots.norm3(d, "controller.F1_N"), plots.norm3(d, "controller.F2_N")
    T = plots.norm3(d, "controller.T_man_C")
    for name, y, scale in (("f1_mn", F1, 1e3), ("f2_mn", F2, 1e3), ("t_mnm", T, 1e3)):
        v[f"{name}_mean_after_transient"] = _f(scale * np.mean(y[late]))
        v[f"{name}_max_after_transient"] = _f(scale * np.max(y[late]))
        v[f"{name}_max_transient"] = _f(scale * np.max(y[early])) if early.any() else None
    terms = plots.maneuver_dv_terms(d, D_TH_M)
    total = sum(c[-1] for c in terms.values())
    for name, cum in terms.items():
        v[f"dv_term_{name.lower()}_m_s"] = _f(cum[-1])
        v[f"dv_term_{name.lower()}_pct"] = _f(100.0 * cum[-1] / total)
    v["dv_terms_over_exact"] = _f(total / v["dv_sum_m_s"]) if v["dv_sum_m_s"] else None
    dist, pa = d["controller.distance_m"], d["controller.pointing_angle_deg"]
    v["distance_min_m"], v["distance_max_m"] = _f(dist[late].min()), _f(dist[late].max())
    v["pointing_max_deg"] = _f(pa[late].max())
    v["chaser_omega_max_deg_s"] = _f(d["chaser.omega_norm_deg_s"][late].max())
    # target rate components: body axes and ECI (the two readings of the paper's Fig. 8 text)
    w_T = np.stack([d[f"target.omega_TN_T.{c}"] for c in "xyz"], 1) * plots.DEG
    w_N = plots.target_omega(d)[0] * plots.DEG
    for frame, w in (("body", w_T), ("eci", w_N)):
        wz, wxy = np.abs(w[:, 2]), np.hypot(w[:, 0], w[:, 1])
        v[f"omega_z_{frame}_start_deg_s"] = _f(wz[0])
        v[f"omega_z_{frame}_end_deg_s"] = _f(wz[-1])
        v[f"omega_xy_{frame}_end_deg_s"] = _f(wxy[-1])
        if orbits is not None:
            zmax = orbit_stats(t, wz, orbits).hi
            tz = orbit_stats(t, t, orbits).t
            k = np.flatnonzero(zmax <= 0.1 * wz[0])
            v[f"omega_z_{frame}_below_10pct_days"] = _f(tz[k[0]] / DAY_S) if k.size else None
    for days in (30, 60, 90):
        k = np.searchsorted(t, days * DAY_S)
        v[f"omega_at_{days}d_deg_s"] = _f(d["target.omega_norm_deg_s"][k]) if k < len(t) else None
    v["time_to_4_deg_s_days"] = _first_below(t, d["target.omega_norm_deg_s"], 4.0)
    # orbital elements: change of a over the run (orbit means, last minus first), e and i ranges
    for body in ("target", "chaser"):
        a, e, i = plots.body_elements(d, body)
        if orbits is not None:
            am = orbit_stats(t, a, orbits).mean
            v[f"{body}_da_m"] = _f(am[-2] - am[0]) if len(am) > 2 else None
            v[f"{body}_a_osc_ptp_m_max"] = _f(np.max(orbit_stats(t, a, orbits).hi - orbit_stats(t, a, orbits).lo))
        else:
            v[f"{body}_da_m"] = _f(a[-1] - a[0])
        v[f"{body}_de_max"] = _f(np.max(np.abs(e - e[0])))
        v[f"{body}_di_max_deg"] = _f(np.max(np.abs(i - i[0])))
    # where the maneuvers peak (GTO): mean |F_mc1 + F_mc2| near perigee (|r| < 2 r_p) over the rest
    r = np.sqrt(sum(d[f"target.r_TN_N.{c}"] ** 2 for c in "xyz"))
    near = late & (r < 2.0 * r.min())
    far = late & ~near
    Fm = plots.norm3(d, "controller.F_man_N")
    if near.any() and far.any() and r.max() > 1.5 * r.min():
        v["f_near_perigee_over_rest"] = _f(np.mean(Fm[near]) / np.mean(Fm[far]))
        v["t_near_perigee_over_rest"] = _f(np.mean(T[near]) / np.mean(T[far]))
        v["time_near_perigee_pct"] = _f(100.0 * near.sum() / late.sum())
    return v


def transient_values(d, minutes=10.0) -> dict:
    """Peaks of the maneuvers in the first ``minutes`` of a run recorded every step against their
    mean and peak over the rest of it (the start-up transient of seed 000 Fig. 9)."""
    t = d["time"]
    early = t <= t[0] + 60.0 * minutes
    v = {}
    for name, base in (("f1_mn", "controller.F1_N"), ("f2_mn", "controller.F2_N"), ("t_mnm", "controller.T_man_C")):
        y = 1e3 * plots.norm3(d, base)
        v[f"{name}_peak_first_10min"] = _f(y[early].max())
        v[f"{name}_peak_first_10min_at_s"] = _f(t[np.argmax(np.where(early, y, -np.inf))])
        v[f"{name}_mean_rest"] = _f(y[~early].mean())
        v[f"{name}_peak_rest"] = _f(y[~early].max())
    return v


def gg_values(d) -> dict:
    """K_NI(0), K(0) and the Jacobi integral's drift of a seed 001 sec. 3.4 / 4.4 run."""
    out = {}
    if "target.K_NI_J" in d:
        E = d["target.K_NI_J"] + d["target.U_NI_J"]
        out["k_ni0_j"] = _f(d["target.K_NI_J"][0])
        out["e_rel_ptp"] = _f(np.ptp(E) / d["target.K_NI_J"][0])
    if "target.K_J" in d:
        out["k0_j"] = _f(d["target.K_J"][0])
        out["k_end_j"] = _f(d["target.K_J"][-1])
    return out


# --- drawing -----------------------------------------------------------------------------------

def draw_seed000(case: str, d, fig_dir: Path) -> list[Path]:
    orbits = run_orbits(d)
    names = SEED000_FIGURES[case]
    what = TITLES[case]
    written = []
    figs = {"kinematics": lambda: plots.kinematics_figure(d, orbits, f"Kinematics of the chaser-target system: {what}"),
            "maneuvers": lambda: plots.maneuvers_figure(d, orbits, D_TH_M, f"Maneuvers exerted by the chaser: {what}"),
            "orbit_target": lambda: plots.orbit_figure(d, "target", orbits,
                                                       f"Semimajor axis, eccentricity and inclination of the target: {what}"),
            "orbit_chaser": lambda: plots.orbit_figure(d, "chaser", orbits,
                                                       f"Semimajor axis, eccentricity and inclination of the chaser: {what}")}
    for kind, number in names.items():
        written.append(plots.save(figs[kind](), fig_dir / f"{number}_{case}_{kind}.png"))
    return written


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                epilog="Figures: docs/figures.md; data-file contract: docs/data/*.json")
    p.add_argument("--out", default="docs/data/figures.json", help="the data file of the captions' numbers")
    p.add_argument("--figures-dir", default="docs/figures", help="where the seed 000 figures go")
    p.add_argument("--envisat-dir", default="docs/envisat", help="where tools/envisat_report.py draws")
    p.add_argument("--runs", default="build/figures_runs", help="results folders of the runs")
    p.add_argument("--reuse", action="store_true", help="reuse a case's results when its summary.json exists")
    args = p.parse_args(argv)
    t0 = time.perf_counter()
    runs, fig_dir, env_dir = (REPO / args.runs, REPO / args.figures_dir, REPO / args.envisat_dir)
    for folder in (runs, fig_dir, env_dir, (REPO / args.out).parent):
        folder.mkdir(parents=True, exist_ok=True)
    values = {}
    try:
        print(f"[1/3] running {len(CASES)} cases into {runs}", flush=True)
        outs = {case: run_case(case, runs, args.reuse) for case in CASES}
        print("[2/3] seed 000 figures", flush=True)
        for case in SEED000_FIGURES:
            d, summary = read_run(outs[case])
            for path in draw_seed000(case, d, fig_dir):
                print(f"  {path.relative_to(REPO)}", flush=True)
            for k, x in coupled_values(case, d, summary).items():
                values[f"{case}.{k}"] = x
            del d
        for case, number in (("ariane4", "fig09b"), ("ariane5", "fig13b")):
            d, _ = read_run(outs[f"{case}_first_orbit"])
            fig = plots.maneuvers_figure(d, None, D_TH_M, f"Maneuvers in the first orbit, every step: {TITLES[case]}")
            path = plots.save(fig, fig_dir / f"{number}_{case}_maneuvers_first_orbit.png")
            print(f"  {path.relative_to(REPO)}", flush=True)
            for k, x in transient_values(d).items():
                values[f"{case}.first_orbit.{k}"] = x
            del d
        print("[3/3] seed 001 figures (tools/envisat_report.py)", flush=True)
        from tools import envisat_report
        envisat_report.main([str(outs["envisat"] / "results.csv"), "--out", str(env_dir),
                             *[a for c in GG_CASES for a in ("--gg", str(outs[c]))]])
        rep = json.loads((env_dir / "envisat.json").read_text())
        values["envisat.tdot_fit_ms_day"] = _f(rep["fit"]["Tdot_ms_per_day"])
        values["envisat.t0_s"] = _f(rep["T0_sim_s"])
        values["envisat.span_days"] = _f(rep["span_days"])
        values["envisat.omega_start_deg_s"], values["envisat.omega_end_deg_s"] = map(_f, rep["omega_norm_deg_s_start_end"])
        w = read_columns(outs["envisat"] / "results.csv", [f"target.omega_TN_T.{c}" for c in "xyz"])
        values["envisat.omega_x_body_min_deg_s"] = _f(np.degrees(np.abs(w["target.omega_TN_T.x"]).min()))
        values["envisat.omega_yz_body_max_deg_s"] = _f(np.degrees(max(np.abs(w["target.omega_TN_T.y"]).max(),
                                                                      np.abs(w["target.omega_TN_T.z"]).max())))
        for case in ("envisat",) + GG_CASES:
            d = read_columns(outs[case] / "results.csv", [c for c in ("target.K_NI_J", "target.U_NI_J", "target.K_J")
                                                          if c in read_header(outs[case] / "results.csv")])
            for k, x in gg_values(d).items():
                values[f"{case}.{k}"] = x
    except FigureError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except (OSError, KeyError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    wall = time.perf_counter() - t0
    values["reused_runs"] = bool(args.reuse)
    write_study(Path(args.out).stem, ["tools/figures.py", "--out", args.out],
                "the papers' figures (seed 000 Figs 6, 8-15; seed 001 maps, Fig. 16, spin period): "
                "numbers quoted in docs/figures.md's captions, from full runs of sphere2d, ariane4, "
                "ariane5, envisat and the five gravity-gradient cases (19 min on the shared 2-core "
                "machine at load ~18, 7 min of CPU; ariane5 is most of it)",
                values, wall, path=REPO / args.out)
    print(f"{args.out}: {len(values)} values; {wall:.0f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
