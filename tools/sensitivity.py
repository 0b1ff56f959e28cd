#!/usr/bin/env python3
"""Sensitivity of the de-tumbling to the choices seed 000 leaves open, and the Ariane-5 ΔV
optimisation (issue 19 points 2 and 3; docs/sensitivity.md).

    python tools/sensitivity.py ariane4  [--out docs/data/sensitivity_ariane4.json]
    python tools/sensitivity.py ariane5  [--out docs/data/sensitivity_ariane5.json]
    python tools/sensitivity.py optimise-ariane5 [--out docs/data/optimise_ariane5.json]

Each command is a set of sweeps (orchestrator/sweep: the same run specs, run folders and Dask
executor as ``python orchestrator/sweep.py grid``) over the choices the paper does not state:
the ECI direction of the target's initial ω (a Fibonacci set over the sphere at the printed body
rates, i.e. the target's attitude), the formation (along-track, radial, cross-track line of
sight), the GTO's argument of perigee and RAAN (ariane5), the chaser's initial rate and the seed
of the χ inaccuracy.  The derived parameters (``@omega_dir_*``, ``@formation``, ``@argp_deg``,
``@raan_deg``, ``@chaser_rate_factor``) are expanded by ``orchestrator.sweep.designs.Case`` from
``fmu_common.cases`` into consistent ``--set`` assignments of both bodies.

Every choice is first run over a proxy horizon (ariane4: the first 2 days, ariane5: the first 4
days): the mean decay rate of |ω_t| and the ΔV rates.  The proxy predicts the full run as
t = t_ours * rate_ours / rate and ΔV = ΔV rate * t; a few points are run in full to state how well
it does (ariane4: ours, two sphere directions, the fastest and the slowest, ~26 s of CPU each;
ariane5: ours to 6 deg/s and the fastest to 4 deg/s, ~150-250 s each).  ariane4 also re-runs the
nominal ΔV optimum of docs/sweeps.md in full and over the proxy horizon at four geometries.

optimise-ariane5: ``sweep.py optimise`` on ssp/ariane5.ssp (stability-gated, eq 43 bounds) with a
small budget (1-day proxy horizon, popsize 3, 3 generations, x0 = the case's τ_m), then the
optimum run in full at our geometry and over the proxy horizon at a few geometries of the
sensitivity study, beside ours.

Writes docs/data/<study>.json (the contract of /work/notes/numbers.md: ``command`` re-runs it),
docs/figures/sens_*.png and a table of every run under results/sensitivity/<study>/runs.csv.
Runs under ``nice`` (os.nice(10)) with 2 Dask workers by default.
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "src"))

from orchestrator.docdata import write_study  # noqa: E402
from orchestrator.sweep.constraints import constraint_exprs  # noqa: E402
from orchestrator.sweep.designs import Case, UsageError, grid_design, parse_param  # noqa: E402
from orchestrator.sweep.executors import DaskExecutor, SerialExecutor, execute  # noqa: E402

FIG = REPO / "docs" / "figures"
DATA = REPO / "docs" / "data"
#: the paper's numbers (seed 000 sec. V.A, V.B)
PAPER = {"ariane4_dv": 20.24, "ariane5_dv": 17.6, "ariane5_months_to_4": 4.0}
#: the nominal ΔV optimum of docs/sweeps.md ("Answers for Ariane-4")
A4_OPTIMUM = (4.677, 2.4404, 812.55, 9.956, 2.1942)
A5_TAU = (50.0, 30.0, 3000.0, 10.0, 6.0)
TAU = tuple(f"controller.tau_m{i}" for i in range(1, 6))
#: the eq 43 bounds of the sweeps (defaults of orchestrator/sweep.py), watched at every step
EQ43 = [c for _, c in constraint_exprs(SimpleNamespace(no_constraints=False, max_eps_r=0.01, max_pointing_deg=1.0,
                                                       max_eps_a_dot_deg_s=None, max_omega_c_deg_s=1.0))]
#: the case failure conditions of ssp/make_cases.py (kept when a run drops the case's goal)
CASE_FAIL = ["controller.distance_m < 3", "abs(controller.eps_r) > 0.5", "controller.pointing_angle_deg > 30"]
DAY = 86400.0
N_SPHERE = 10
A5_PROXY_S = 2 * DAY
A5_MID_S = 20 * DAY
A4_PROXY_S = 2 * DAY
A5_OPT = dict(stop_time=1 * DAY, popsize=3, maxiter=3)


# --- runs -------------------------------------------------------------------------------------

class Runner:
    """The runs of one study on one SSP: items -> run specs -> rows (orchestrator.sweep)."""

    def __init__(self, ssp: str, args):
        self.case = Case(str(REPO / ssp), [])
        self.ssp = ssp
        self.runs_dir = Path(args.runs_dir)
        self.quiet = args.quiet
        self.executor = SerialExecutor() if args.serial else DaskExecutor(None, args.workers)
        self.runs_wall_s = 0.0                  #: sum of the runs' own wall times (finished ones too)

    def __enter__(self):
        self.ex = self.executor.__enter__()
        return self

    def __exit__(self, *exc):
        return self.executor.__exit__(*exc)

    def sets(self, item) -> list:
        sets = self.case.expand(item["point"])
        if item.get("tau"):
            sets += [(n, repr(float(t))) for n, t in zip(TAU, item["tau"])]
        self.case.check(sets)
        return sets

    def run(self, items: list[dict], desc: str) -> list[dict]:
        from dataclasses import replace
        specs = []
        for it in items:
            s = self.case.spec(self.sets(it), it.get("stop"), it.get("interval", 600.0), warn_if=EQ43)
            if it.get("until"):
                s = replace(s, until=tuple(it["until"]), no_case_conditions=True, fail_if=tuple(CASE_FAIL))
            specs.append(s)
        rows = execute(specs, self.ex, self.runs_dir, None, any(it.get("keep_csv") for it in items),
                       self.quiet, desc=desc)
        out = []
        for it, s, r in zip(items, specs, rows):
            r = dict(r)
            self.runs_wall_s += float(r.get("wall_time_s") or 0.0)
            r.update(group=it["group"], label=it["label"], run_dir=str(self.runs_dir / s.key))
            r.update({k: v for k, v in it["point"].items()})
            r.update(self.geometry(s.sets))
            out.append(r)
        return out

    def geometry(self, sets) -> dict:
        """The initial angular momentum's direction cosines in the target's perifocal frame
        (P apse line or, circular, initial radius; Q; W orbit normal) and with the initial line
        of sight (target -> chaser), from the run's assignments."""
        from eddybrake import orbit
        from eddybrake.vec import cross, dot, norm, quat_rotate, scale, sub, unit
        s = dict(sets)

        def vec(name, comps="xyz"):
            keys = [f"{name}.{c}" if len(comps) == 3 else f"{name}_{c}" for c in comps]
            return tuple(float(s[k]) if k in s else float(self.case.default(k)) for k in keys)
        r, v = vec("target.r0_TN_N"), vec("target.v0_TN_N")
        q, w = vec("target.q0_TN", "wxyz"), vec("target.omega0_TN_T")
        inertia = [float(s.get(f"target.inertia_T_{c}", self.case.default(f"target.inertia_T_{c}"))) for c in ("xx", "yy", "zz")]
        L = unit(quat_rotate(q, tuple(i * x for i, x in zip(inertia, w))))
        h = cross(r, v)
        W = unit(h)
        ecc = sub(scale(1.0 / orbit.MU_EARTH, cross(v, h)), unit(r))
        P = unit(ecc) if norm(ecc) > 1e-6 else unit(r)
        Q = cross(W, P)
        los = unit(sub(vec("chaser.r0_CN_N"), r))
        return {"l0_p": dot(L, P), "l0_q": dot(L, Q), "l0_w": dot(L, W), "l0_los": dot(L, los)}


def item(group, label, point=None, **kw):
    return dict(group=group, label=label, point=dict(point or {}), **kw)


def sphere_items(n: int, **kw) -> list[dict]:
    pts = grid_design([parse_param(f"@omega_dir=fib:{n}")])
    return [item("omega_dir", f"dir{k:02d}", p, **kw) for k, p in enumerate(pts)]


def ok(r) -> bool:
    return r.get("status") == "ok" and r.get("constraints_ok", True) is not False


def curve(r, cols=("time", "target.omega_norm_deg_s", "controller.dv_sum_m_s", "controller.dv_combined_m_s")):
    from orchestrator.results_csv import read_columns
    p = Path(r["run_dir"]) / "results.csv"
    return read_columns(p, list(cols)) if p.is_file() else None


def crossing(c, level):
    """(time, ΔV eq 42, ΔV |F1+F2|) where |ω_t| first falls to ``level`` (linear between rows)."""
    import numpy as np
    w = c["target.omega_norm_deg_s"]
    idx = np.nonzero(w <= level)[0]
    if not len(idx):
        return None
    k = int(idx[0])
    if k == 0:
        return 0.0, 0.0, 0.0
    f = (w[k - 1] - level) / (w[k - 1] - w[k])
    lerp = lambda a: float(a[k - 1] + f * (a[k] - a[k - 1]))  # noqa: E731
    return lerp(c["time"]), lerp(c["controller.dv_sum_m_s"]), lerp(c["controller.dv_combined_m_s"])


# --- outputs ----------------------------------------------------------------------------------

def write_rows(rows, path: Path):
    path.parent.mkdir(parents=True, exist_ok=True)
    keys = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)




def write_json(study, out, argv, description, values, t0):
    description += ("; runs_wall_s_sum = the runs' own wall times summed (finished runs are reused, so wall_s "
                    "of a re-run is shorter)")
    clean = {}
    for k, v in values.items():
        if isinstance(v, float) and not math.isfinite(v):
            v = None
        clean[k] = v
    wall = time.perf_counter() - t0
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    write_study(study, argv, description, clean, wall, path=out)
    print(f"-> {out} ({wall:.1f} s)")


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def sphere_map(rows, key, label, title, path, marks=()):
    """Scatter of a sphere design on (right ascension, declination), coloured by ``key``."""
    plt = _plt()
    pts = [r for r in rows if r["group"] == "omega_dir"]
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    good = [r for r in pts if r.get(key) is not None]
    bad = [r for r in pts if r.get(key) is None]
    sc = ax.scatter([r["@omega_dir_ra_deg"] for r in good], [r["@omega_dir_dec_deg"] for r in good],
                    c=[r[key] for r in good], s=160, cmap="viridis", edgecolors="k")
    for r in good:
        ax.annotate(f"{r[key]:.3g}", (r["@omega_dir_ra_deg"], r["@omega_dir_dec_deg"]), textcoords="offset points",
                    xytext=(0, 9), ha="center", fontsize=7)
    if bad:
        ax.scatter([r["@omega_dir_ra_deg"] for r in bad], [r["@omega_dir_dec_deg"] for r in bad], marker="x",
                   c="r", s=60, label="not reached / failed")
    for (ra, dec, text, m) in marks:
        ax.scatter([ra], [dec], marker=m, s=90, facecolors="none", edgecolors="r")
        ax.annotate(text, (ra, dec), textcoords="offset points", xytext=(6, -10), fontsize=7, color="r")
    fig.colorbar(sc, ax=ax, label=label)
    ax.set_xlim(-5, 365)
    ax.set_ylim(-92, 92)
    ax.set_xlabel("right ascension of the initial ω (ECI) [deg]")
    ax.set_ylabel("declination of the initial ω [deg]")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    if bad:
        ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def scatter_vs(rows, xkey, ykey, xlabel, ylabel, title, path, base_y=None):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.5, 4))
    groups = sorted({r["group"] for r in rows})
    for g in groups:
        pts = [r for r in rows if r["group"] == g and r.get(ykey) is not None]
        ax.scatter([abs(r[xkey]) for r in pts], [r[ykey] for r in pts], label=g, s=30)
    if base_y is not None:
        ax.axhline(base_y, color="k", lw=0.8, ls="--", label="ours")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def bars(rows, keys, labels, title, path, paper=None):
    """One bar per run (grouped by choice) for each of ``keys``."""
    plt = _plt()
    fig, axes = plt.subplots(len(keys), 1, figsize=(9, 2.6 * len(keys)), sharex=True)
    axes = axes if len(keys) > 1 else [axes]
    names = [f"{r['group']}:{r['label']}" for r in rows]
    for ax, k, lab in zip(axes, keys, labels):
        vals = [r.get(k) if r.get(k) is not None else float("nan") for r in rows]
        ax.bar(range(len(rows)), vals, color=[f"C{sorted({x['group'] for x in rows}).index(r['group'])}" for r in rows])
        ax.set_ylabel(lab, fontsize=8)
        ax.grid(axis="y", alpha=0.3)
        if paper and k in paper:
            ax.axhline(paper[k], color="r", ls="--", lw=1, label="paper")
            ax.legend(fontsize=7)
    axes[-1].set_xticks(range(len(rows)))
    axes[-1].set_xticklabels(names, rotation=70, fontsize=7, ha="right")
    axes[0].set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def spread(vals):
    v = [x for x in vals if x is not None]
    if not v:
        return None, None, None
    return min(v), max(v), (max(v) - min(v))


# --- ariane4 ----------------------------------------------------------------------------------

def _full4(r):
    r["time_days"] = r["time_to_threshold_s"] / DAY if r.get("status") == "ok" and r.get("time_to_threshold_s") else None
    r["dv_eq42"] = r.get("delta_v_m_s") if r["time_days"] else None
    r["dv_comb"] = r.get("delta_v_combined_m_s") if r["time_days"] else None


def _predict(rows, ref_t, ref_rate, tkey):
    """The proxy's prediction of the full run: t = t_ours * rate_ours / rate, ΔV = ΔV rate * t."""
    for r in rows:
        if r.get("decay_deg_s_day") and ref_t and ref_rate:
            r[tkey] = ref_t * ref_rate / r["decay_deg_s_day"]
            r["dv_pred_eq42"] = r["dv_rate"] * r[tkey]
            r["dv_pred_comb"] = r["dvc_rate"] * r[tkey]


def _calibration(pairs):
    """Relative errors and Pearson correlation of (predicted, full) pairs."""
    import numpy as np
    pairs = [(a, b) for a, b in pairs if a and b]
    out = {"n": len(pairs), "max_rel_err": max((abs(a / b - 1) for a, b in pairs), default=None), "pearson": None}
    if len(pairs) >= 3:
        out["pearson"] = float(np.corrcoef([a for a, _ in pairs], [b for _, b in pairs])[0, 1])
    return out


def choice_items(stop, orbit=()):
    """The proxy runs of one case's unstated choices, in table order: ours, the omega directions
    over the sphere, the orbit's orientation (``orbit``: ariane5's AoP and RAAN), the formation,
    the chaser's initial rate and the chi seed."""
    items = [item("ours", "ours", stop=stop)]
    items += sphere_items(N_SPHERE, stop=stop)
    items += list(orbit)
    items += [item("formation", f, {"@formation": f}, stop=stop) for f in ("radial", "cross-track")]
    items += [item("chaser_rate", f"x{k:g}", {"@chaser_rate_factor": k}, stop=stop) for k in (0.0, 3.0)]
    items += [item("seed", f"seed{k}", {"controller.seed": k}, stop=stop) for k in (2, 3)]
    return items


def study_ariane4(args, argv, t0):
    P = A4_PROXY_S
    items = choice_items(P)
    with Runner("ssp/ariane4.ssp", args) as R:
        rows = R.run(items, "ariane4 proxies")
        for r in rows:
            _proxy(r)
        sph = [r for r in rows if r["group"] == "omega_dir" and r.get("decay_deg_s_day")]
        fast = max(sph, key=lambda r: r["decay_deg_s_day"])
        slow = min(sph, key=lambda r: r["decay_deg_s_day"])
        picks = [rows[0]] + [r for r in sph if r["label"] in ("dir00", "dir01")]
        picks += [r for r in (fast,) if r not in picks]
        full_items = [] if args.skip_full else [item("full", f"{r['group']}.{r['label']}", _geom(r)) for r in picks]
        opt_items = [item("optimum", "ours", tau=A4_OPTIMUM, stop=P),
                     item("optimum", "radial", {"@formation": "radial"}, tau=A4_OPTIMUM, stop=P),
                     item("optimum", "cross-track", {"@formation": "cross-track"}, tau=A4_OPTIMUM, stop=P),
                     item("optimum", fast["label"], _geom(fast), tau=A4_OPTIMUM, stop=P)]
        frows = R.run(full_items + opt_items, "ariane4 full runs, optimum")
    orows = [r for r in frows if r["group"] == "optimum"]
    frows = [r for r in frows if r["group"] != "optimum"]
    for r in frows:
        _full4(r)
    for r in orows:
        _proxy(r)
    src = {f"{r['group']}.{r['label']}": r for r in rows}
    ref = frows[0]["time_days"] if frows else None
    _predict(rows + orows, ref, rows[0].get("decay_deg_s_day"), "t_pred_days")
    for r in frows:
        if r["group"] == "full":
            s = src[r["label"]]
            r["t_pred_days"], r["dv_pred_eq42"] = s.get("t_pred_days"), s.get("dv_pred_eq42")
    write_rows(rows + frows + orows, REPO / "results" / "sensitivity" / "ariane4" / "runs.csv")
    FIG.mkdir(parents=True, exist_ok=True)
    marks = [(45.0, 35.26, "ours (1,1,1)", "o"), (0.0, 90.0, "orbit normal", "^")]
    sphere_map(rows, "t_pred_days", "predicted days to 3 deg/s",
               f"ariane4: days to |ω_t| ≤ 3 deg/s predicted from the first {P / DAY:g} days, over the ECI direction "
               "of ω0 (body rates as printed)", FIG / "sens_ariane4_sphere_time.png", marks=marks)
    sphere_map(rows, "dv_pred_eq42", "predicted ΔV eq 42 to 3 deg/s [m/s]",
               "ariane4: ΔV (eq 42 as printed) to 3 deg/s predicted from the proxy, over the ECI direction of ω0",
               FIG / "sens_ariane4_sphere_dv.png", marks=marks)
    bars(rows + orows, ["decay_deg_s_day", "dv_rate", "t_pred_days", "dv_pred_eq42"],
         ["decay [deg/s/day]", "ΔV eq 42 rate [m/s/day]", "predicted days to 3 deg/s", "predicted ΔV eq 42 [m/s]"],
         f"ariane4: every choice over the {P / DAY:g}-day proxy horizon; optimum = the nominal optimum of docs/sweeps.md",
         FIG / "sens_ariane4_choices.png", paper={"dv_pred_eq42": PAPER["ariane4_dv"]})
    scatter_vs([r for r in rows if r.get("decay_deg_s_day")], "l0_w", "decay_deg_s_day",
               "|cos| of the initial angular momentum with the orbit normal", f"decay over {P / DAY:g} days [deg/s per day]",
               "ariane4: decay rate against the orbit-normal share of L0 (all choices)", FIG / "sens_ariane4_decay_vs_LW.png",
               base_y=rows[0]["decay_deg_s_day"])
    calib_plot([(r["t_pred_days"], r["time_days"], r["label"]) for r in frows if r["group"] == "full"],
               [(r["dv_pred_eq42"], r["dv_eq42"], r["label"]) for r in frows if r["group"] == "full"],
               "ariane4", "3 deg/s", FIG / "sens_ariane4_calibration.png")
    v = {"proxy_days": P / DAY}
    for r in rows + orows:
        p = f"{r['group']}.{r['label']}"
        for k in ("decay_deg_s_day", "dv_rate", "dvc_rate", "t_pred_days", "dv_pred_eq42", "dv_pred_comb", "l0_w"):
            v[f"{p}.{k}"] = r.get(k)
        v[f"{p}.status"] = r.get("status")
        v[f"{p}.constraints_ok"] = r.get("constraints_ok")
        if r["group"] == "omega_dir":
            v[p + ".ra_deg"], v[p + ".dec_deg"] = r["@omega_dir_ra_deg"], r["@omega_dir_dec_deg"]
    for r in frows:
        p = f"{r['group']}.{r['label']}"
        for k in ("time_days", "dv_eq42", "dv_comb", "t_pred_days", "dv_pred_eq42", "max_abs_eps_r", "max_pointing_deg"):
            v[f"{p}.{k}"] = r.get(k)
        v[f"{p}.status"] = r.get("status")
    for g in ("ours", "radial", "cross-track", fast["label"]):
        a = (rows[0] if g == "ours" else next((r for r in rows if r["label"] == g), {})).get("dv_rate")
        b = next((r for r in orows if r["label"] == g), {}).get("dv_rate")
        v[f"optimum.saving_pct.{g}"] = 100 * (1 - b / a) if a and b else None
    fulls = [r for r in frows if r["group"] == "full"]
    for k, c in (("t", _calibration([(r["t_pred_days"], r["time_days"]) for r in fulls])),
                 ("dv", _calibration([(r["dv_pred_eq42"], r["dv_eq42"]) for r in fulls]))):
        for kk, vv in c.items():
            v[f"calibration.{k}.{kk}"] = vv
    for grp in ("omega_dir", "formation", "chaser_rate", "seed"):
        g = [r for r in rows if r["group"] == grp and r.get("decay_deg_s_day")]
        for k in ("decay_deg_s_day", "dv_rate", "t_pred_days", "dv_pred_eq42", "dv_pred_comb"):
            lo, hi, _ = spread([r.get(k) for r in g])
            v[f"{grp}.{k}.min"], v[f"{grp}.{k}.max"] = lo, hi
    full_dv = [r["dv_eq42"] for r in fulls if r.get("dv_eq42")]
    v["full.dv_eq42.min"], v["full.dv_eq42.max"] = min(full_dv, default=None), max(full_dv, default=None)
    full_t = [r["time_days"] for r in fulls if r.get("time_days")]
    v["full.time_days.min"], v["full.time_days.max"] = min(full_t, default=None), max(full_t, default=None)
    v["full_runs"] = not args.skip_full
    v["sphere.n"], v["sphere.fastest"], v["sphere.slowest"] = N_SPHERE, fast["label"], slow["label"]
    v["paper.dv_m_s"] = PAPER["ariane4_dv"]
    cands = [(f"{r['group']}.{r['label']}", r.get("dv_eq42"), r.get("dv_comb")) for r in frows] + \
            [(f"{r['group']}.{r['label']}", r.get("dv_pred_eq42"), r.get("dv_pred_comb")) for r in rows + orows]
    near = [n for n, a, _ in cands if a and abs(a / PAPER["ariane4_dv"] - 1) <= 0.05]
    nearc = [n for n, _, b in cands if b and abs(b / PAPER["ariane4_dv"] - 1) <= 0.05]
    v["paper_within_5pct.eq42"] = ",".join(near) or "none"
    v["paper_within_5pct.comb"] = ",".join(nearc) or "none"
    v["runs"] = len(rows) + len(frows) + len(orows)
    v["runs_wall_s_sum"] = round(R.runs_wall_s, 1)
    write_json("sensitivity_ariane4", args.out, argv,
               f"Ariane-4 sensitivity to the unstated choices (omega direction over a {N_SPHERE}-point Fibonacci "
               f"sphere, formation, chaser rate, chi seed) over a {P / DAY:g}-day proxy horizon, {len(fulls)} full runs "
               "to 3 deg/s that calibrate it, and the docs/sweeps.md nominal optimum over the proxy horizon at four geometries; "
               "wall time in wall_s (2 workers on the shared 2-core machine)", v, t0)


def calib_plot(tpairs, dvpairs, case, level, path):
    plt = _plt()
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    for a, pairs, lab in ((ax[0], tpairs, f"days to {level}"), (ax[1], dvpairs, "ΔV eq 42 [m/s]")):
        pts = [(x, y, n) for x, y, n in pairs if x and y]
        if pts:
            a.scatter([x for x, _, _ in pts], [y for _, y, _ in pts])
            for x, y, n in pts:
                a.annotate(n, (x, y), textcoords="offset points", xytext=(4, 4), fontsize=7)
            lo = min(min(x, y) for x, y, _ in pts) * 0.95
            hi = max(max(x, y) for x, y, _ in pts) * 1.05
            a.plot([lo, hi], [lo, hi], "k--", lw=0.8, label="prediction = full run")
            a.legend(fontsize=7)
        a.set_xlabel(f"predicted from the proxy: {lab}")
        a.set_ylabel(f"full run: {lab}")
        a.grid(alpha=0.3)
    ax[0].set_title(f"{case}: the proxy against full runs", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# --- ariane5 ----------------------------------------------------------------------------------

def _proxy(r):
    """Mean decay rate [deg/s per day] and ΔV rates [m/s per day] over the proxy horizon (a run that
    broke an eq 43 bound still counts: the bounds are watched, not enforced; ``constraints_ok``)."""
    if r.get("status") != "ok" or not r.get("sim_time_s"):
        return
    T = r["sim_time_s"] / DAY
    r["decay_deg_s_day"] = (r["omega0_deg_s"] - r["omega_final_deg_s"]) / T
    r["dv_rate"] = r["delta_v_m_s"] / T
    r["dvc_rate"] = r["delta_v_combined_m_s"] / T


FULL5 = dict(keep_csv=True, interval=3600.0, stop=2e7)


def study_ariane5(args, argv, t0):
    P = A5_PROXY_S
    days = f"{P / DAY:g}"
    orbit = [item("argp", f"argp{a:g}", {"@argp_deg": float(a)}, stop=P) for a in (45, 90, 135, 180, 270)]
    orbit += [item("raan", f"raan{a:g}", {"@raan_deg": float(a)}, stop=P) for a in (90, 180)]
    items = choice_items(P, orbit)
    with Runner("ssp/ariane5.ssp", args) as R:
        rows = R.run(items, "ariane5 proxies")
        for r in rows:
            _proxy(r)
        good = [r for r in rows if r.get("decay_deg_s_day")]
        fast = max(good, key=lambda r: r["decay_deg_s_day"])
        mid_items = [item("mid", "ours.ours", {}, **dict(FULL5, stop=A5_MID_S)),
                     item("mid", f"{fast['group']}.{fast['label']}", _geom(fast), **dict(FULL5, stop=A5_MID_S))]
        full_items = [item("full", "ours.ours", {}, until=["target.omega_norm_deg_s <= 6"], **FULL5),
                      item("full", f"{fast['group']}.{fast['label']}", _geom(fast),
                           until=["target.omega_norm_deg_s <= 4"], **dict(FULL5, stop=2.6e7))]
        mrows = R.run(mid_items, f"ariane5 {A5_MID_S / DAY:g}-day runs")
        frows = [] if args.skip_full else R.run(full_items, "ariane5 full runs")
    for r in mrows:
        _proxy(r)
        r["curve"] = curve(r)
    for r in frows:
        c = curve(r)
        r["curve"] = c
        for lev in (6, 4):
            x = crossing(c, lev) if c is not None else None
            r[f"t{lev}_days"], r[f"dv{lev}_eq42"], r[f"dv{lev}_comb"] = (x[0] / DAY, x[1], x[2]) if x else (None,) * 3
    src = {f"{r['group']}.{r['label']}": r for r in rows}
    _predict(rows, frows[0]["t6_days"] if frows else None, rows[0].get("decay_deg_s_day"), "t6_pred_days")
    for r in frows:
        r["t6_pred_days"], r["dv_pred_eq42"] = src[r["label"]].get("t6_pred_days"), src[r["label"]].get("dv_pred_eq42")
    write_rows(rows + [{k: v for k, v in r.items() if k != "curve"} for r in mrows + frows],
               REPO / "results" / "sensitivity" / "ariane5" / "runs.csv")
    FIG.mkdir(parents=True, exist_ok=True)
    marks = [(0.0, 0.0, "apse line (P)", "s"), (270.0, 84.0, "orbit normal", "^"), (33.69, 44.13, "ours (6,4,7)", "o")]
    sphere_map(rows, "decay_deg_s_day", f"mean decay of |ω_t| over {days} days [deg/s per day]",
               f"ariane5: decay over the first {days} days against the ECI direction of ω0 (body rates (6, 4, 7) deg/s)",
               FIG / "sens_ariane5_sphere_decay.png", marks=marks)
    for key, name in (("l0_w", "orbit normal W"), ("l0_p", "apse line P")):
        scatter_vs([r for r in rows if r.get("decay_deg_s_day")], key, "decay_deg_s_day",
                   f"|cos| of the initial angular momentum with the {name}", f"decay over {days} days [deg/s per day]",
                   f"ariane5: decay rate against the share of L0 along the {name} (all choices)",
                   FIG / f"sens_ariane5_decay_vs_{key}.png", base_y=rows[0]["decay_deg_s_day"])
    bars(rows, ["decay_deg_s_day", "dv_rate", "t6_pred_days", "dv_pred_eq42"],
         ["decay [deg/s/day]", "ΔV eq 42 rate [m/s/day]", "predicted days to 6 deg/s", "predicted ΔV eq 42 [m/s]"],
         f"ariane5: every choice over the {days}-day proxy horizon", FIG / "sens_ariane5_choices.png",
         paper={"dv_pred_eq42": PAPER["ariane5_dv"]})
    full_plot(mrows + frows, FIG / "sens_ariane5_full.png")
    v = {"proxy_days": P / DAY}
    for r in rows:
        p = f"{r['group']}.{r['label']}"
        for k in ("decay_deg_s_day", "dv_rate", "dvc_rate", "t6_pred_days", "dv_pred_eq42", "dv_pred_comb",
                  "l0_p", "l0_w", "l0_los"):
            v[f"{p}.{k}"] = r.get(k)
        v[f"{p}.status"] = r.get("status")
        v[f"{p}.constraints_ok"] = r.get("constraints_ok")
        if r["group"] == "omega_dir":
            v[p + ".ra_deg"], v[p + ".dec_deg"] = r["@omega_dir_ra_deg"], r["@omega_dir_dec_deg"]
    for r in frows:
        p = f"full.{r['label']}"
        for k in ("t6_days", "dv6_eq42", "dv6_comb", "t4_days", "dv4_eq42", "dv4_comb", "t6_pred_days",
                  "dv_pred_eq42", "max_abs_eps_r", "max_pointing_deg"):
            v[f"{p}.{k}"] = r.get(k)
        v[f"{p}.status"] = r.get("status")
    v["full.fastest"] = f"{fast['group']}.{fast['label']}"
    v["full_runs"] = not args.skip_full
    v["mid_days"] = A5_MID_S / DAY
    for r in mrows:
        p = f"mid.{r['label']}"
        for k in ("decay_deg_s_day", "dv_rate", "dvc_rate", "omega_final_deg_s", "delta_v_m_s", "delta_v_combined_m_s"):
            v[f"{p}.{k}"] = r.get(k)
        v[f"{p}.status"] = r.get("status")
    if len(mrows) == 2 and all(r.get("decay_deg_s_day") for r in mrows):
        v["mid.decay_ratio"] = mrows[1]["decay_deg_s_day"] / mrows[0]["decay_deg_s_day"]
        v["proxy.decay_ratio"] = fast["decay_deg_s_day"] / rows[0]["decay_deg_s_day"]
        v["mid.dv_rate_ratio"] = mrows[1]["dv_rate"] / mrows[0]["dv_rate"]
        v["proxy.dv_rate_ratio"] = fast["dv_rate"] / rows[0]["dv_rate"]
    c = _calibration([(r["t6_pred_days"], r["t6_days"]) for r in frows])
    for kk, vv in c.items():
        v[f"calibration.t6.{kk}"] = vv
    c = _calibration([(r["dv_pred_eq42"], r["dv6_eq42"]) for r in frows])
    for kk, vv in c.items():
        v[f"calibration.dv6.{kk}"] = vv
    for grp in ("omega_dir", "argp", "raan", "formation", "chaser_rate", "seed"):
        g = [r for r in rows if r["group"] == grp and r.get("decay_deg_s_day")]
        for k in ("decay_deg_s_day", "dv_rate", "t6_pred_days", "dv_pred_eq42", "dv_pred_comb"):
            lo, hi, _ = spread([r.get(k) for r in g])
            v[f"{grp}.{k}.min"], v[f"{grp}.{k}.max"] = lo, hi
    allp = [r for r in rows if r.get("t6_pred_days")]
    for k in ("t6_pred_days", "dv_pred_eq42", "dv_pred_comb"):
        v[f"all.{k}.min"] = min((r[k] for r in allp), default=None)
        v[f"all.{k}.max"] = max((r[k] for r in allp), default=None)
    for k in ("decay_deg_s_day", "dv_rate"):
        v[f"all.{k}.min"] = min(r[k] for r in good)
        v[f"all.{k}.max"] = max(r[k] for r in good)
    v["paper.dv_m_s"], v["paper.months_to_4"] = PAPER["ariane5_dv"], PAPER["ariane5_months_to_4"]
    v["paper.days_to_4"] = PAPER["ariane5_months_to_4"] * 30.44
    v["runs"] = len(rows) + len(mrows) + len(frows)
    v["runs_wall_s_sum"] = round(R.runs_wall_s, 1)
    write_json("sensitivity_ariane5", args.out, argv,
               f"Ariane-5 sensitivity to the unstated choices (omega direction over a {N_SPHERE}-point Fibonacci sphere, "
               f"argument of perigee, RAAN, formation, chaser rate, chi seed) over a {days}-day proxy horizon "
               f"({len(rows)} runs), ours and the fastest over {A5_MID_S / DAY:g} days and (unless --skip-full) in full "
               "(ours to 6 deg/s, the fastest to 4 deg/s); wall time in "
               "wall_s (2 workers on the shared 2-core machine)", v, t0)


def full_plot(frows, path):
    plt = _plt()
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    for r in frows:
        c = r.get("curve")
        if c is None:
            continue
        lab = f"{r['label']} ({'20 days' if r['group'] == 'mid' else 'full'})"
        lw = 0.6 if r["group"] == "mid" else 1.2
        ax[0].plot(c["time"] / DAY, c["target.omega_norm_deg_s"], lw=lw, label=lab)
        ax[1].plot(c["time"] / DAY, c["controller.dv_sum_m_s"], lw=lw, label=lab + " eq 42")
        ax[1].plot(c["time"] / DAY, c["controller.dv_combined_m_s"], lw=lw, ls="--", label=lab + " |F1+F2|")
    ax[0].axhline(6, color="k", lw=0.7, ls=":")
    ax[0].axhline(4, color="k", lw=0.7, ls=":")
    ax[0].scatter([4 * 30.44], [4], marker="*", s=150, c="r", zorder=5, label="paper: ~4 months to 4 deg/s")
    ax[1].axhline(PAPER["ariane5_dv"], color="r", ls="--", lw=1, label="paper: 17.6 m/s to 6 deg/s")
    for a in ax:
        a.set_xlabel("time [days]")
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    ax[0].set_ylabel("|ω_t| [deg/s]")
    ax[1].set_ylabel("ΔV [m/s]")
    ax[0].set_title("ariane5 full runs: |ω_t| (recorded every hour)", fontsize=9)
    ax[1].set_title("cumulative ΔV", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _geom(r):
    return {k: r[k] for k in r if k.startswith("@") or k == "controller.seed"}


# --- optimise-ariane5 -------------------------------------------------------------------------

def study_optimise_ariane5(args, argv, t0):
    out = REPO / "results" / "sensitivity" / "optimise_ariane5"
    cmd = [sys.executable, str(REPO / "orchestrator" / "sweep.py"), "optimise", "--ssp", str(REPO / "ssp" / "ariane5.ssp"),
           "--stop-time", repr(A5_OPT["stop_time"]), "--popsize", str(A5_OPT["popsize"]), "--maxiter", str(A5_OPT["maxiter"]),
           "--x0", ",".join(f"{t:g}" for t in A5_TAU), "--out", str(out), "--runs-dir", str(args.runs_dir),
           "--output-interval", "600", "--seed", "12345"]
    cmd += ["--serial"] if args.serial else ["--workers", str(args.workers)]
    if args.quiet:
        cmd.append("--quiet")
    t1 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=REPO)
    if proc.returncode != 0:
        raise SystemExit(f"error: sweep.py optimise exited with status {proc.returncode}")
    opt_wall = time.perf_counter() - t1
    best = json.loads((out / "best.json").read_text())
    tau = tuple(best["best_tau_m"])
    with open(out / "results.csv") as f:
        table = list(csv.DictReader(f))
    P = A5_PROXY_S
    geoms = [("ours", {}), ("radial", {"@formation": "radial"}), ("argp90", {"@argp_deg": 90.0})]
    items = []
    for g, p in geoms:
        items.append(item("proxy_ours", g, p, stop=P))
        items.append(item("proxy_optimum", g, p, tau=tau, stop=P))
    items += [item("mid", "ours", {}, **dict(FULL5, stop=A5_MID_S)),
              item("mid", "optimum", {}, tau=tau, **dict(FULL5, stop=A5_MID_S))]
    if not args.skip_full:
        items += [item("full", "ours", {}, until=["target.omega_norm_deg_s <= 6"], **FULL5),
                  item("full", "optimum", {}, tau=tau, until=["target.omega_norm_deg_s <= 6"], **FULL5)]
    with Runner("ssp/ariane5.ssp", args) as R:
        rows = R.run(items, "ariane5 optimum")
    for r in rows:
        if r["group"] == "mid":
            _proxy(r)
        elif r["group"] == "full":
            c = curve(r)
            x = crossing(c, 6) if c is not None else None
            r["t6_days"], r["dv6_eq42"], r["dv6_comb"] = (x[0] / DAY, x[1], x[2]) if x else (None,) * 3
        else:
            _proxy(r)
    write_rows(rows, out / "reruns.csv")
    opt_runs_wall = sum(float(t.get("wall_time_s") or 0.0) for t in table)
    v = {"budget.stop_time_s": A5_OPT["stop_time"], "budget.popsize": A5_OPT["popsize"],
         "budget.maxiter": A5_OPT["maxiter"], "budget.evaluated": len(table),
         "budget.simulated": sum(1 for t in table if t.get("status") not in ("gated", "")),
         "optimise_wall_s": round(opt_wall, 1), "generations": best.get("generations", best.get("nit")),
         "runs_wall_s_sum": round(R.runs_wall_s + opt_runs_wall, 1), "optimise.runs_wall_s_sum": round(opt_runs_wall, 1)}
    for i, t in enumerate(tau):
        v[f"best.tau_m{i + 1}"] = t
    v["best.objective"] = best["best_objective"]
    v["x0.objective"] = best.get("x0_objective")
    for r in rows:
        p = f"{r['group']}.{r['label']}"
        for k in ("t6_days", "dv6_eq42", "dv6_comb", "decay_deg_s_day", "dv_rate", "dvc_rate"):
            if r.get(k) is not None:
                v[f"{p}.{k}"] = r[k]
        v[f"{p}.status"] = r.get("status")
        v[f"{p}.constraints_ok"] = r.get("constraints_ok")
        for k in ("max_abs_eps_r", "max_pointing_deg"):
            if r["group"] in ("full", "mid") and r.get(k) is not None:
                v[f"{p}.{k}"] = r[k]
    for g, _ in geoms:
        a, b = v.get(f"proxy_ours.{g}.dv_rate"), v.get(f"proxy_optimum.{g}.dv_rate")
        v[f"saving_pct.{g}"] = 100 * (1 - b / a) if a and b else None
    fo, fb = v.get("full.ours.dv6_eq42"), v.get("full.optimum.dv6_eq42")
    v["saving_pct.full"] = 100 * (1 - fb / fo) if fo and fb else None
    mo, mb = v.get("mid.ours.dv_rate"), v.get("mid.optimum.dv_rate")
    v["saving_pct.mid"] = 100 * (1 - mb / mo) if mo and mb else None
    v["full_runs"] = not args.skip_full
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 4))
    ok_rows = [t for t in table if t.get("objective") and float(t["objective"]) < 100]
    ax.scatter([float(t["controller.tau_m3"]) for t in ok_rows], [float(t["objective"]) for t in ok_rows], s=18)
    ax.scatter([tau[2]], [best["best_objective"]], marker="*", s=150, c="r", label="optimum")
    ax.set_xscale("log")
    ax.set_xlabel("τ_m3 [s]")
    ax.set_ylabel("ΔV(T) / (ω0 − ω(T)) [m/s per deg/s]")
    ax.set_title(f"ariane5 optimise: feasible candidates ({A5_OPT['stop_time'] / DAY:g}-day proxy)", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    FIG.mkdir(parents=True, exist_ok=True)
    fig.savefig(FIG / "sens_ariane5_optimise.png", dpi=110)
    plt.close(fig)
    write_json("optimise_ariane5", args.out, argv,
               f"Ariane-5 Delta-V optimisation of tau_m1..5 (sweep.py optimise, gated, eq 43, "
               f"{A5_OPT['stop_time'] / DAY:g}-day proxy, popsize {A5_OPT['popsize']}, {A5_OPT['maxiter']} generations, "
               f"x0 = the case's), then ours and the optimum in full to 6 deg/s and over {A5_PROXY_S / DAY:g} days at "
               "3 geometries; wall time in wall_s (2 workers on the shared 2-core machine)", v, t0)


# --- CLI --------------------------------------------------------------------------------------

def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    ap = argparse.ArgumentParser(prog="sensitivity.py", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="study", required=True)
    for name, default in (("ariane4", "sensitivity_ariane4"), ("ariane5", "sensitivity_ariane5"),
                          ("optimise-ariane5", "optimise_ariane5")):
        s = sub.add_parser(name, help=f"write docs/data/{default}.json")
        s.add_argument("--out", default=str(DATA / f"{default}.json"), help=f"data file (default docs/data/{default}.json)")
        s.add_argument("--workers", type=int, default=2, help="Dask workers (default 2)")
        s.add_argument("--serial", action="store_true", help="no Dask: one run after the other")
        s.add_argument("--runs-dir", default=str(REPO / "results" / "sensitivity" / "runs"),
                       help="run folders (finished runs are reused)")
        s.add_argument("--quiet", action="store_true", help="no progress bars")
        s.add_argument("--no-nice", action="store_true", help="do not lower this process's priority")
        s.add_argument("--skip-full", action="store_true",
                       help="leave out the full runs to the threshold (their values are then null)")
    args = ap.parse_args(argv)
    if args.workers < 1:
        print("error: --workers must be >= 1", file=sys.stderr)
        return 2
    if not args.no_nice:
        try:
            os.nice(10)
        except OSError:
            pass
    cmd = ["tools/sensitivity.py", args.study, "--out", os.path.relpath(args.out, REPO)]
    if args.skip_full:
        cmd.append("--skip-full")
    t0 = time.perf_counter()
    try:
        {"ariane4": study_ariane4, "ariane5": study_ariane5, "optimise-ariane5": study_optimise_ariane5}[args.study](
            args, cmd, t0)
    except UsageError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted (finished runs are kept)", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
