#!/usr/bin/env python3
"""Studies ``sweeps_*``: the result tables of docs/sweeps.md, re-run with the sweep commands it shows.

    python tools/study_sweeps.py --part {paper,optimise,rank,scan,mc_seeds,mc_dispersed,mc} [--work results/reproduce/sweeps]
                                 [--workers 2] [--figures docs/sweeps]

One study per part (``docs/data/sweeps_<part>.json``): ``paper`` is 7 below, ``optimise`` 1-2,
``rank`` 3 and 5, ``scan`` 4, ``mc`` 6; rank, scan and mc read the optima from sweeps_optimise's
data file (its ``needs``, so make reproduce runs it first).  The steps, each an ``orchestrator/sweep.py`` command on ssp/ariane4.ssp (Dask, ``--workers`` worker
processes; one runs folder ``WORK/runs`` shared by all, so a run two commands need is made once):

1. ``optimise`` over three orbits (17 778 s), popsize 6, 15 generations: the nominal optimum;
2. the same with the gate at 1, 2 and 3 s delay, 12 generations: the robust optimum;
3. ``rank``: six candidates evenly along 1's ranking, plus ours (20, 12, 700, 10, 6) and the robust
   optimum, at 1, 3 and 10 orbits and in full (to |omega_t| <= 3 deg/s);
4. ``grid`` over tau_m3 = 700..1000 s (13 values) at the nominal optimum's other four times, over
   3 and 10 orbits (the transition to the radial formation);
5. ``grid`` tau_m3 = 760 and the robust optimum's tau_m3, full runs, with ours and with the robust
   optimum's other four times (where the saving comes from);
6. ``montecarlo``: 50 inaccuracy seeds over three orbits for ours and both optima, then the same
   with delay U(1, 3) s, chi_cm U(0, 5 %) and |omega_0| U(9, 11) deg/s;
7. the paper's tau_m on ssp/ariane4_paper.ssp (full, loses control) and with our vector law on
   ssp/ariane4.ssp.

Reads the tables (``results.csv``, ``best.json``, ``rank.json``, the runs' ``row.json``) into
the data files (orchestrator/docdata.py) and copies the plots docs/sweeps.md shows into
``--figures``.  Wall time of all five: about 30 min on 2 idle cores (mostly 1, 2 and 6: ~800 runs of
17 778 s and 12 full runs).
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import shutil
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from orchestrator.docdata import write_study  # noqa: E402

OURS = (20.0, 12.0, 700.0, 10.0, 6.0)
TAU = [f"controller.tau_m{i}" for i in range(1, 6)]
ORBIT = 5926
H1, H3, H10 = "5926", "17778", "59260"
DISPERSION = ["--param", "controller.delay_s=uniform:1:3", "--param", "controller.chi_cm=uniform:0:0.05",
              "--param", "@omega0_deg_s=uniform:9:11"]


class Study:
    def __init__(self, work: Path, workers: int):
        self.work, self.workers = work, workers
        self.runs = work / "runs"
        self.walls = {}

    def sweep(self, label, *argv, serial=False):
        out = self.work / label
        cmd = [sys.executable, "orchestrator/sweep.py", *argv, "--out", str(out)]
        if argv[0] != "plot":
            cmd += ["--runs-dir", str(self.runs), "--quiet"]
        if serial:
            cmd.append("--serial")
        elif argv[0] != "plot":
            cmd += ["--workers", str(self.workers)]
        print(f"sweeps: {label}: {' '.join(cmd[1:])}", flush=True)
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True)
        self.walls[label] = time.perf_counter() - t0
        (self.work / f"{label}.log").write_text(proc.stdout + proc.stderr)
        if proc.returncode != 0:
            raise SystemExit(f"sweeps: {label} failed (exit {proc.returncode}):\n{proc.stderr[-2000:]}")
        print(f"sweeps: {label}: done in {self.walls[label]:.1f} s", flush=True)
        return out


def _table(path):
    def conv(v):
        if v in ("", None):
            return None
        if v in ("True", "False"):
            return v == "True"
        try:
            return float(v)
        except ValueError:
            return v
    with open(path, newline="") as f:
        return [{k: conv(v) for k, v in r.items()} for r in csv.DictReader(f)]


def _stats(xs):
    n = len(xs)
    mean = sum(xs) / n
    sd = math.sqrt(sum((x - mean) ** 2 for x in xs) / (n - 1)) if n > 1 else 0.0
    return {"n": n, "mean": mean, "sd": sd, "min": min(xs), "max": max(xs), "rel_sd_pct": 100 * sd / mean}


def _sets(tau):
    out = []
    for n, t in zip(TAU, tau):
        out += ["--set", f"{n}={t!r}"]
    return out


def _long_rows(runs_dir, tau, stop_time=None):
    """row.json of the runs with these tau_m (and this stop time, None = the case's full run)."""
    found = []
    for spec_path in runs_dir.glob("*/spec.json"):
        spec = json.loads(spec_path.read_text())
        sets = dict(spec["sets"])
        try:
            vals = tuple(float(sets[n]) for n in TAU)
        except KeyError:
            continue
        if all(math.isclose(a, b, rel_tol=1e-9) for a, b in zip(vals, tau)) and spec["stop_time"] == stop_time \
                and (spec_path.parent / "row.json").is_file() and "ariane4.ssp" in spec["ssp"]:
            found.append(json.loads((spec_path.parent / "row.json").read_text()))
    return found


def _feasible(table):
    """Distinct candidates that ran within eq 43 (the ones ``rank --from`` picks from)."""
    seen = set()
    for r in _table(table):
        if r.get("status") == "ok" and r.get("constraints_ok") is not False and r.get("dv_per_deg_s") is not None:
            seen.add(tuple(r[n] for n in TAU))
    return len(seen)


def _pct(a, b):
    return 100 * (a / b - 1) if isinstance(a, float) and isinstance(b, float) and b else None


def tau_key(tau):
    return ", ".join(f"{t:g}" for t in tau)


def _picks(table, n):
    """The candidates ``rank --from TABLE --n N`` takes: N evenly along the ranking of the distinct
    feasible ones (orchestrator/sweep/commands.py cmd_rank)."""
    rows = [r for r in _table(table) if r.get("status") == "ok" and r.get("constraints_ok") is not False
            and isinstance(r.get("dv_per_deg_s"), float)]
    rows.sort(key=lambda r: r["dv_per_deg_s"])
    seen, ok = set(), []
    for r in rows:
        tau = tuple(r[k] for k in TAU)
        if tau not in seen:
            seen.add(tau)
            ok.append(tau)
    return [ok[k] for k in sorted({round(k * (len(ok) - 1) / max(n - 1, 1)) for k in range(n)})]


def _optima():
    """The optima and picks of the study sweeps_optimise (docs/data/sweeps_optimise.json)."""
    from orchestrator.docdata import read_study
    v = read_study("sweeps_optimise")["values"]
    best = {w: tuple(v[f"optimise.{w}.tau_m{i}"] for i in range(1, 6)) for w in ("nominal", "robust")}
    picks = [tuple(float(x) for x in v[f"picks.{k}"].split(",")) for k in range(v["picks.n"])]
    return {"best": best, "picks": picks}


def part_paper(s, v):
    # 7: the paper's tau_m
    g = s.sweep("paper", "grid", "--ssp", "ssp/ariane4_paper.ssp", "--param", "controller.seed=1",
                "--stop-time", "3000000", "--keep-csv", serial=True)
    r = _table(g / "results.csv")[0]
    v["paper"] = {"stop_s": r["sim_time_s"], "stop_min": r["sim_time_s"] / 60, "stop_reason": r["stop_reason"],
                  "omega0_deg_s": r["omega0_deg_s"], "omega_final_deg_s": r["omega_final_deg_s"],
                  "first_violation_s": r["first_violation_s"], "violated": r["violated"],
                  "dv": r["delta_v_m_s"], "dv_combined": r["delta_v_combined_m_s"],
                  "max_omega_c_deg_s": r["max_omega_c_deg_s"], "rho_distance": r["rho_distance"],
                  "rho_pointing": r["rho_pointing"]}
    csv_path = s.runs / r["run_id"] / "results.csv"
    if csv_path.is_file():
        from orchestrator.results_csv import read_columns
        cols = read_columns(csv_path, ["controller.dv_sum_m_s", "controller.distance_m"])
        t, dv, d = cols["time"], cols["controller.dv_sum_m_s"], cols["controller.distance_m"]
        before = t <= r["sim_time_s"] - 4
        v["paper"].update(dv_before_last4s=float(dv[before][-1]), dv_before_at_s=float(t[before][-1]),
                          dv_last4s=r["delta_v_m_s"] - float(dv[before][-1]),
                          distance_min_m=float(d.min()), distance_max_m=float(d.max()))
        if r["first_violation_s"] is not None:
            v["paper"]["dv_at_first_violation"] = float(dv[t <= r["first_violation_s"]][-1])
    g = s.sweep("ours_same_time", "grid", "--param", "controller.seed=1", "--stop-time", f"{r['sim_time_s']:g}",
                serial=True)
    v["paper"]["ours_dv_same_time"] = _table(g / "results.csv")[0]["delta_v_m_s"]
    g = s.sweep("paper_tau_vector_law", "grid", "--set", "controller.tau_m2=2000", "--set", "controller.tau_m4=2",
                "--set", "controller.tau_m5=0.0001", "--param", "controller.seed=1", serial=True)
    r = _table(g / "results.csv")[0]
    v["paper_vector"] = {"stop_s": r["sim_time_s"], "stop_reason": r["stop_reason"]}


def part_optimise(s, v):
    # 1-2: the optimisations
    nominal = s.sweep("optimise_3orbits", "optimise", "--stop-time", H3, "--popsize", "6", "--maxiter", "15")
    robust = s.sweep("optimise_3orbits_robust", "optimise", "--stop-time", H3, "--popsize", "6", "--maxiter", "12",
                     "--gate-delays", "1,2,3")
    best = {}
    for name, folder in (("nominal", nominal), ("robust", robust)):
        b = json.loads((folder / "best.json").read_text())
        best[name] = tuple(float(t) for t in b["best_tau_m"])
        o = {"simulated": b["simulated"], "gated_out": b["gated_out"], "gate_evaluations": b["gate_evaluations"],
             "generations": b["generations"], "wall_min": s.walls[folder.name] / 60,
             "best_objective": b["best_objective"], "x0_objective": b["x0_objective"],
             "tau": tau_key(best[name]), "feasible": _feasible(folder / "results.csv")}
        for i, t in enumerate(best[name], 1):
            o[f"tau_m{i}"] = t
        v[f"optimise.{name}"] = o
    # the candidates rank --from would pick: six evenly along the nominal optimisation's ranking
    v["picks"] = [list(t) for t in _picks(nominal / "results.csv", 6)]
    v["optimise.proxy_gap_pct"] = 100 * (v["optimise.nominal"]["best_objective"] / v["optimise.robust"]["best_objective"] - 1)
    best_picks = v.pop("picks")
    v["picks.n"] = len(best_picks)
    for k, tau in enumerate(best_picks):
        v[f"picks.{k}"] = ",".join(repr(float(t)) for t in tau)
    _copy(s.work / "optimise_3orbits", "objective_vs_tau.png", "optimise_objective_vs_tau.png")
    _copy(s.work / "optimise_3orbits_robust", "objective_vs_tau.png", "optimise_robust_objective_vs_tau.png")
    _copy(s.work / "optimise_3orbits", "dv_vs_tau.png", "optimise_dv_vs_tau.png")
    _copy(s.work / "optimise_3orbits", "convergence.png", "optimise_convergence.png")


def part_rank(s, v):
    opt = _optima()
    best = opt["best"]
    # 3: proxy against full runs
    includes = [a for tau in [OURS, best["robust"], *opt["picks"]]
                for a in ("--include", ",".join(f"{t:g}" for t in tau))]
    rank = s.sweep("rank", "rank", *includes, "--horizons", f"{H1},{H3},{H10}")
    rk = json.loads((rank / "rank.json").read_text())
    named = {OURS: "ours", best["robust"]: "robust", best["nominal"]: "nominal"}
    cands, maxima = [], {"eps_r": 0.0, "pointing": 0.0, "omega_c": 0.0}
    for i, c in enumerate(rk["candidates"]):
        tau = tuple(c[n] for n in TAU)
        row = {"tau": tau_key(tau), "role": named.get(tau, "")}
        for hz in (H1, H3, H10):
            row[f"proxy_{hz}"] = c.get(f"dv_per_deg_s@{hz}")
        row.update(dv=c.get("delta_v_m_s@long"), dv_combined=c.get("delta_v_combined_m_s@long"),
                   time_s=c.get("time_to_threshold_s@long"), status=c.get("status@long"))
        longs = _long_rows(s.runs, tau)
        if longs:
            lr = longs[0]
            row.update(max_eps_r=lr.get("max_abs_eps_r"), max_pointing_deg=lr.get("max_pointing_deg"),
                       max_omega_c_deg_s=lr.get("max_omega_c_deg_s"), wall_s=lr.get("wall_time_s"),
                       constraints_ok=lr.get("constraints_ok"))
            for k, col in (("eps_r", "max_abs_eps_r"), ("pointing", "max_pointing_deg"), ("omega_c", "max_omega_c_deg_s")):
                if isinstance(lr.get(col), float):
                    maxima[k] = max(maxima[k], lr[col])
        cands.append(row)
    # order as the doc: ours, robust, nominal, then the others by their 3-orbit proxy
    order = {"ours": 0, "robust": 1, "nominal": 2}
    cands.sort(key=lambda r: (order.get(r["role"], 3), r[f"proxy_{H3}"] if r[f"proxy_{H3}"] is not None else math.inf))
    for i, row in enumerate(cands):
        v[f"rank.c{i}"] = row
    v["rank.n"] = len(cands)
    v["rank.all_reached_goal"] = all(r["status"] == "ok" and r["time_s"] for r in cands)
    v["rank.all_within_eq43"] = all(r.get("constraints_ok") is True for r in cands)
    v["rank.max"] = maxima
    walls = [r["wall_s"] for r in cands if r.get("wall_s")]
    v["rank.full_wall_min_s"], v["rank.full_wall_max_s"] = (min(walls), max(walls)) if walls else (None, None)
    for hz in (H1, H3, H10):
        for k in ("delta_v_m_s", "dv_per_deg_s"):
            st = rk["spearman"][f"{k}@{hz}"]
            v[f"rank.spearman.{k}.{hz}"] = {"rho": st["spearman"], "p": st["p"]}
    v["rank.robust_vs_nominal_full_pct"] = 100 * abs(cands[1]["dv"] / cands[2]["dv"] - 1)
    for i in (1, 2):
        for k in ("dv", "dv_combined", "time_s"):
            v[f"rank.c{i}.{k}_vs_ours_pct"] = _pct(cands[i][k], cands[0][k])
    # 5: where the saving comes from (full runs, rows every 60 s)
    tm3_r = best["robust"][2]
    for who, tau in (("ours", OURS), ("robust", best["robust"])):
        others = [a for n, t in zip(TAU, tau) if n != "controller.tau_m3" for a in ("--set", f"{n}={t!r}")]
        g = s.sweep(f"saving_{who}", "grid", *others, "--param", f"controller.tau_m3=760,{tm3_r!r}",
                    "--output-interval", "60")
        for r in _table(g / "results.csv"):
            key = "760" if r["controller.tau_m3"] == 760 else "opt"
            v[f"saving.{who}.{key}"] = r["delta_v_m_s"]
    v["saving.ours.700"] = cands[0]["dv"]
    v["saving.robust_tau_m3"] = tm3_r
    for who in ("ours", "robust"):
        for key in ("760", "opt"):
            v[f"saving.{who}.{key}_pct"] = _pct(v.get(f"saving.{who}.{key}"), cands[0]["dv"])
    v["saving.loop_times_pct"] = _pct(v.get("saving.ours.opt"), cands[0]["dv"]) - _pct(v.get("saving.robust.opt"), cands[0]["dv"])
    v["saving.m3_760_share_pct"] = 100 * v["saving.ours.760_pct"] / v["saving.ours.opt_pct"]
    _copy(s.work / "rank", "proxy_vs_long.png", "proxy_vs_long.png")


def part_mc(s, v, kinds=("seeds", "dispersed")):
    best = _optima()["best"]
    # 6: Monte-Carlo
    for disp, extra in (("seeds", []), ("dispersed", DISPERSION)):
        if disp not in kinds:
            continue
        for who, tau in (("ours", None), ("nominal", best["nominal"]), ("robust", best["robust"])):
            label = f"mc_{disp}_{who}"
            g = s.sweep(label, "montecarlo", "--n", "50", "--stop-time", H3, "--param", "controller.seed=seq:1",
                        *extra, *(_sets(tau) if tau else []))
            rows = _table(g / "results.csv")
            ok = [r for r in rows if r["status"] == "ok"]
            m = {"finished": len(ok), "runs": len(rows),
                 "within_eq43": sum(1 for r in ok if r.get("constraints_ok") is True)}
            m["dv"] = _stats([r["delta_v_m_s"] for r in ok])
            m["dvpd"] = _stats([r["dv_per_deg_s"] for r in ok])
            if disp == "dispersed":
                failed = [r for r in rows if r["status"] != "ok"]
                m["failed_min_delay_s"] = min((r["controller.delay_s"] for r in failed), default=None)
                m["ok_max_delay_s"] = max(r["controller.delay_s"] for r in ok)
                m["failed_all_above_ok"] = (not failed) or m["failed_min_delay_s"] > m["ok_max_delay_s"]
                if failed:
                    f0 = min(failed, key=lambda r: r["controller.delay_s"])
                    o0 = max(ok, key=lambda r: r["controller.delay_s"])
                    m["failed_min_delay_rho"], m["ok_max_delay_rho"] = f0["rho_distance"], o0["rho_distance"]
            v[f"mc.{disp}.{who}"] = m
    if "seeds" in kinds:
        means = [v[f"mc.seeds.{w}"]["dv"]["mean"] for w in ("ours", "nominal", "robust")]
        sds = [v[f"mc.seeds.{w}"]["dv"]["sd"] for w in ("ours", "nominal", "robust")]
        diffs = [abs(a - b) for i, a in enumerate(means) for b in means[i + 1:]]
        v["mc.seeds.diff_over_sd_min"] = min(diffs) / max(sds)
        v["mc.seeds.diff_over_sd_max"] = max(diffs) / min(sds)
        v["mc.seeds.all_within_eq43"] = all(v[f"mc.seeds.{w}"]["within_eq43"] == 50 for w in ("ours", "nominal", "robust"))
    for disp in kinds:
        s.sweep(f"plot_mc_{disp}", "plot", *[str(s.work / f"mc_{disp}_{w}" / "results.csv")
                                             for w in ("ours", "nominal", "robust")], "--histograms")
        _copy(s.work / f"plot_mc_{disp}", "histograms_compared.png", f"mc_{disp}.png")
    if "dispersed" in kinds:
        _copy(s.work / "mc_dispersed_nominal", "dv_vs_params.png", "mc_best_dispersed_vs_params.png")


def part_scan(s, v):
    best = _optima()["best"]
    # 4: the tau_m3 scan at the nominal optimum's other times
    others = [a for n, t in zip(TAU, best["nominal"]) if n != "controller.tau_m3" for a in ("--set", f"{n}={t!r}")]
    for hz, label in ((H3, "tau_m3_3orbits"), (H10, "tau_m3_10orbits")):
        g = s.sweep(label, "grid", *others, "--param", "controller.tau_m3=lin:700:1000:13", "--stop-time", hz)
        rows = sorted(_table(g / "results.csv"), key=lambda r: r["controller.tau_m3"])
        jumps = [(rows[i + 1]["dv_per_deg_s"] / rows[i]["dv_per_deg_s"], i) for i in range(len(rows) - 1)]
        _, i = max(jumps)
        v[f"scan.{hz}"] = {"jump_from_tau_m3": rows[i]["controller.tau_m3"], "jump_to_tau_m3": rows[i + 1]["controller.tau_m3"],
                           "jump_from": rows[i]["dv_per_deg_s"], "jump_to": rows[i + 1]["dv_per_deg_s"],
                           "omega_reduction_before": rows[i]["omega_reduction_deg_s"],
                           "omega_reduction_after": rows[i + 1]["omega_reduction_deg_s"]}
        for r in rows:
            v[f"scan.{hz}.at_{r['controller.tau_m3']:g}"] = r["dv_per_deg_s"]
    t = best["nominal"]
    for label, orbits in (("tau_m3_3orbits", 3), ("tau_m3_10orbits", 10)):
        s.sweep(f"plot_{label}", "plot", str(s.work / label / "results.csv"), "--y", "dv_per_deg_s", "--title",
                f"tau_m3 scan at ({t[0]:g}, {t[1]:g}, -, {t[3]:g}, {t[4]:g}) s, {orbits} orbits")
        _copy(s.work / f"plot_{label}", "dv_per_deg_s_vs_params.png", f"tau_m3_transition_{orbits}orbits.png")


FIGURES = None


def _copy(folder, name, as_name):
    if FIGURES is None:
        return
    src = folder / name
    if src.is_file():
        FIGURES.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(src, FIGURES / as_name)
    else:
        print(f"sweeps: no {src} (figure {as_name} kept)", flush=True)


PARTS = {"paper": (part_paper, "the paper's tau_m on ariane4_paper and with our vector law (3 runs, ~30 s)", []),
         "optimise": (part_optimise, "the two differential-evolution optimisations of tau_m1..5 over three orbits "
                      "(~480 runs of 17 778 s; ~15 min on 2 idle cores)", []),
         "rank": (part_rank, "proxy (1, 3, 10 orbits) against full runs for 8 candidates, and 4 more full runs "
                  "(where the saving comes from); ~8 min on 2 idle cores", ["sweeps_optimise"]),
         "mc_seeds": (lambda s, v: part_mc(s, v, ("seeds",)), "Monte-Carlo: 50 inaccuracy seeds over three orbits "
                      "for ours and both optima (150 runs; ~3 min on 2 idle cores)", ["sweeps_optimise"]),
         "mc_dispersed": (lambda s, v: part_mc(s, v, ("dispersed",)), "Monte-Carlo: 50 runs with seed, delay, chi_cm "
                          "and omega_0 dispersed, three orbits, ours and both optima (150 runs; ~3 min on 2 idle "
                          "cores)", ["sweeps_optimise"]),
         "scan": (part_scan, "tau_m3 scans at the nominal optimum's other times over 3 and 10 orbits (26 runs, "
                  "~1 min)", ["sweeps_optimise"])}


def main(argv=None):
    global FIGURES
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--part", required=True, choices=[*PARTS, "mc"],
                    help="which study: sweeps_<part> (optimise first: the others read its optima; "
                         "mc = mc_seeds then mc_dispersed)")
    ap.add_argument("--out", default=None, help="the data file (default docs/data/sweeps_<part>.json)")
    ap.add_argument("--work", default=str(REPO / "results" / "reproduce" / "sweeps"),
                    help="sweep tables and the shared runs folder (default results/reproduce/sweeps)")
    ap.add_argument("--workers", type=int, default=2, help="Dask workers (default 2)")
    ap.add_argument("--figures", default=str(REPO / "docs" / "sweeps"),
                    help="where the plots of docs/sweeps.md go ('' = none)")
    args = ap.parse_args(argv)
    if args.workers < 1:
        ap.error("--workers must be >= 1")
    FIGURES = Path(args.figures) if args.figures else None
    if args.part == "mc":
        for part in ("mc_seeds", "mc_dispersed"):
            main([a if a != "mc" else part for a in (argv if argv is not None else sys.argv[1:])])
        return 0
    t0 = time.perf_counter()
    work = Path(args.work)
    work.mkdir(parents=True, exist_ok=True)
    study = Study(work, args.workers)
    func, desc, needs = PARTS[args.part]
    name = f"sweeps_{args.part}"
    values = {}
    try:
        func(study, values)
    except Exception as exc:                # a failed sweep: say which, keep the old data file
        raise SystemExit(f"{name}: {type(exc).__name__}: {exc}") from exc
    values["walls_s"] = {k: round(w, 1) for k, w in study.walls.items()}
    wall = time.perf_counter() - t0
    out = write_study(name, ["tools/study_sweeps.py", "--part", args.part], desc, values, wall,
                      path=Path(args.out) if args.out else None, needs=needs)
    print(f"{name}: wrote {out} in {wall:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
