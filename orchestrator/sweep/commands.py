"""The commands: grid/random/montecarlo designs, optimise, rank, plot and report."""
from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
from pathlib import Path

from .base import BASELINE_TAU, PENALTY, REPO, TAU_NAMES, UsageError, _number
from .constraints import (_bounds, _gate_delays, constraint_exprs, feasible_population, gate_radius,
                          objective, spectral_radii)
from .designs import Case, grid_design, parse_param, random_design
from .executors import SerialExecutor, _bar, execute, make_executor
from .plots import plot_convergence, plot_histograms, plot_rank, plot_vs_params
from .specs import RunSpec, canonical_sets, run_spec
from .storage import read_table, table_params, write_table


def _finish_rows(rows, points, params):
    for i, (r, p) in enumerate(zip(rows, points)):
        r["index"] = i
        for k in params:
            r[k] = p.get(k)
    return rows


def _design_rows(case: Case, points: list[dict], params: list[str], args, executor) -> list[dict]:
    """Run a design (a list of parameter points) and return its rows in design order."""
    cons = constraint_exprs(args)
    specs, gated, radii = [], {}, []
    for i, p in enumerate(points):
        sets = case.expand(p)
        case.check(sets)
        e = case.effective(sets)
        tau = [e[n] for n in TAU_NAMES]
        rd, rp = spectral_radii(tau, e["h"], e["controller.delay_s"])
        radii.append((rd, rp))
        if args.gate and gate_radius(tau, e["h"], _gate_delays(args, e["controller.delay_s"])) > args.rho_max:
            gated[i] = True
        specs.append(case.spec(sets, args.stop_time, args.output_interval, warn_if=[c for _, c in cons]))
    run_idx = [i for i in range(len(points)) if i not in gated]
    with executor as ex:
        ran = execute([specs[i] for i in run_idx], ex, Path(args.runs_dir), args.timeout, args.keep_csv,
                      args.quiet, desc=args.command)
    rows: list[dict] = [{} for _ in points]
    for i, r in zip(run_idx, ran):
        rows[i] = r
    for i in gated:
        rows[i] = {"run_id": specs[i].key, "status": "gated",
                   "stop_reason": f"not run: a sampled loop's spectral radius > {args.rho_max} (stability gate)"}
    for r, (rd, rp) in zip(rows, radii):
        r["rho_distance"], r["rho_pointing"] = rd, rp
    return _finish_rows(rows, points, params)


def _report(rows, out: Path, args, extra=None) -> None:
    counts = {}
    for r in rows:
        counts[r.get("status")] = counts.get(r.get("status"), 0) + 1
    cached = sum(1 for r in rows if r.get("cached"))
    text = ", ".join(f"{v} {k}" for k, v in sorted(counts.items(), key=lambda kv: str(kv[0])))
    print(f"{len(rows)} runs ({text}; {cached} already finished) -> {out / 'results.csv'}")
    if extra:
        print(extra)


def _save_meta(out: Path, args, **more):
    meta = {k: v for k, v in vars(args).items() if k != "func"}
    meta.update(more)
    meta["argv"] = sys.argv
    try:                                   # which build the runs used (FMUs are built from the tree)
        meta["git_head"] = subprocess.run(["git", "rev-parse", "HEAD"], cwd=REPO, capture_output=True,
                                          text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        pass
    (out / "sweep.json").write_text(json.dumps(meta, indent=1, default=str) + "\n")


def cmd_design(args) -> int:
    case = Case(args.ssp, args.set)
    dists = [parse_param(t) for t in args.param]
    if not dists:
        raise UsageError(f"{args.command}: give at least one --param NAME=SPEC")
    names = [c for d in dists for c in d.cols]     # table columns (a sphere design gives two)
    if len(set(names)) != len(names):
        raise UsageError(f"--param: {sorted(n for n in names if names.count(n) > 1)[0]} given twice")
    if args.command == "grid":
        points = grid_design(dists)
    else:
        if args.n is None or args.n < 1:
            raise UsageError(f"{args.command}: --n must be an integer >= 1, got {args.n}")
        method = args.design or ("iid" if args.command == "montecarlo" else "lhs")
        points = random_design(dists, args.n, args.seed, method)
    out = Path(args.out or REPO / "results" / "sweeps" / args.command)
    out.mkdir(parents=True, exist_ok=True)
    rows = _design_rows(case, points, names, args, make_executor(args))
    write_table(rows, names, out)
    _save_meta(out, args)
    if not args.no_plots:
        plot_vs_params(rows, names, out, title=f"{Path(args.ssp).name}: {args.command}, stop {args.stop_time} s")
        if args.command == "montecarlo":
            plot_histograms(rows, out, title=f"{Path(args.ssp).name}: Monte-Carlo, n={len(rows)}")
    _report(rows, out, args, _spread(rows) if args.command == "montecarlo" else None)
    return 0


def _spread(rows, key="delta_v_m_s") -> str:
    import numpy as np
    v = np.array([r[key] for r in rows if r.get("status") == "ok" and isinstance(r.get(key), (int, float))])
    if len(v) < 2:
        return f"{key}: fewer than 2 finished runs"
    return (f"{key}: mean {v.mean():.6g}, sd {v.std(ddof=1):.4g} ({100 * v.std(ddof=1) / v.mean():.3g} %), "
            f"min {v.min():.6g}, max {v.max():.6g}, 5-95 % {np.percentile(v, 5):.6g} .. {np.percentile(v, 95):.6g} "
            f"(n = {len(v)})")


class _Evaluate:
    """The optimiser's objective on a worker: log10(tau) -> simulated proxy (picklable)."""

    def __init__(self, base: RunSpec, free: list[int], fixed: dict, horizon: float, kind: str, runs_dir: str,
                 timeout, keep_csv):
        self.base, self.free, self.fixed = base, free, fixed
        self.horizon, self.kind, self.runs_dir = horizon, kind, runs_dir
        self.timeout, self.keep_csv = timeout, keep_csv

    def tau(self, x) -> list[float]:
        tau = dict(self.fixed)
        for i, xi in zip(self.free, x):
            tau[i] = float(f"{10 ** float(xi):.5g}")
        return [tau[i] for i in range(5)]

    def spec(self, x) -> RunSpec:
        tau = self.tau(x)
        sets = [s for s in self.base.sets if s[0] not in TAU_NAMES] + [(n, repr(t)) for n, t in zip(TAU_NAMES, tau)]
        return RunSpec(self.base.ssp, self.base.ssp_digest, canonical_sets(sets), self.base.stop_time,
                       self.base.output_interval, self.base.fail_if, self.base.warn_if, self.base.repo)

    def __call__(self, x) -> float:
        row = run_spec(self.spec(x), self.runs_dir, self.timeout, self.keep_csv)
        return objective(row, self.horizon, self.kind)


class _Mapper:
    """``workers=`` of differential_evolution: evaluates a generation on the executor, in order.

    scipy hands over its ``_FunctionWrapper`` around our objective; the wrapper pickles by
    reference to our module, so the map sends the objective itself (``evaluate``, the same
    function: the optimiser passes no extra ``args``)."""

    def __init__(self, executor, bar, evaluate):
        self.executor, self.bar, self.evaluate, self.evaluated = executor, bar, evaluate, []

    def __call__(self, func, iterable):
        if getattr(func, "f", func) is not self.evaluate:
            raise RuntimeError("differential_evolution called the map with an unexpected function")
        xs = [list(map(float, x)) for x in iterable]
        res: list = [None] * len(xs)
        for i, v in self.executor.map_unordered(self.evaluate, xs):
            res[i] = v
            self.bar.update(1)
        self.evaluated += xs
        return res


def cmd_optimise(args) -> int:
    import numpy as np
    from scipy.optimize import NonlinearConstraint, differential_evolution
    case = Case(args.ssp, args.set)
    lo, hi = _bounds(args.bounds)
    fixed = {}
    for t in args.fix:
        name, eq, v = t.partition("=")
        name = name.strip().replace("controller.", "")
        if not eq or name not in [n.split(".")[1] for n in TAU_NAMES]:
            raise UsageError(f"--fix {t}: expected tau_mI=VALUE with I in 1..5")
        fixed[int(name[-1]) - 1] = _number(v, f"--fix {t}")
    free = [i for i in range(5) if i not in fixed]
    if not free:
        raise UsageError("--fix: all five tau_m are fixed; nothing to optimise")
    x0 = [float(v) for v in args.x0.split(",")] if args.x0 else list(BASELINE_TAU)
    if len(x0) != 5 or not all(v > 0 for v in x0):
        raise UsageError(f"--x0 needs five positive times, got {args.x0}")
    horizon = args.stop_time if args.stop_time is not None else 20000.0
    cons = constraint_exprs(args)
    sets0 = case.expand({})
    case.check(sets0 + [(n, "1.0") for n in TAU_NAMES])
    e = case.effective(sets0)
    h, delay = e["h"], e["controller.delay_s"]
    base = case.spec(sets0, horizon, args.output_interval, fail_if=[c for _, c in cons])
    out = Path(args.out or REPO / "results" / "sweeps" / "optimise")
    out.mkdir(parents=True, exist_ok=True)
    ev = _Evaluate(base, free, fixed, horizon, args.objective, str(Path(args.runs_dir)), args.timeout, args.keep_csv)
    gate_calls = []

    delays = _gate_delays(args, delay)

    def gate(x):
        rho = gate_radius(ev.tau(x), h, delays)
        gate_calls.append(rho)
        return rho

    bounds = [(math.log10(lo), math.log10(hi))] * len(free)
    x0_log = np.clip([math.log10(x0[i]) for i in free], bounds[0][0], bounds[0][1])
    init = feasible_population(args.popsize * len(free), free, fixed, bounds[0], h, delays, args.rho_max,
                               args.seed, x0_log)
    history = []

    def callback(intermediate_result):
        history.append((len(mapper.evaluated), float(intermediate_result.fun)))
        if not args.quiet:
            bar.set_postfix_str(f"best {intermediate_result.fun:.5g}")

    with make_executor(args) as ex, _bar(None, args.quiet, "optimise") as bar:
        mapper = _Mapper(ex, bar, ev)
        res = differential_evolution(ev, bounds, args=(), strategy="best1bin", maxiter=args.maxiter,
                                     popsize=args.popsize, tol=args.tol, mutation=(0.5, 1.0),
                                     recombination=0.7, rng=args.seed, polish=False, init=init,
                                     workers=mapper, updating="deferred", callback=callback,
                                     constraints=(NonlinearConstraint(gate, -np.inf, args.rho_max),))
        # the rows of every simulated candidate, in evaluation order, from their folders
        specs = [ev.spec(x) for x in mapper.evaluated]
        rows = execute(specs, SerialExecutor(), Path(args.runs_dir), quiet=True)
    params = list(TAU_NAMES)
    for i, (r, x) in enumerate(zip(rows, mapper.evaluated)):
        r["index"] = i
        for n, t in zip(TAU_NAMES, ev.tau(x)):
            r[n] = t
        r["objective"] = objective(r, horizon, args.objective)
        r["rho_distance"], r["rho_pointing"] = spectral_radii(ev.tau(x), h, delay)
    write_table(rows, params, out)
    best_tau = ev.tau(res.x)
    best_row = next((r for r, x in zip(rows, mapper.evaluated) if ev.tau(x) == best_tau), {})
    base_spec = ev.spec([math.log10(x0[i]) for i in free])
    base_row = execute([base_spec], SerialExecutor(), Path(args.runs_dir), quiet=True)[0]  # (usually cached)
    summary = {"best_tau_m": best_tau, "best_objective": float(res.fun), "objective": args.objective,
               "horizon_s": horizon, "constraints": dict(cons), "rho_max": args.rho_max, "gate_delays_s": delays,
               "best_row": best_row, "x0_tau_m": x0, "x0_objective": objective(base_row, horizon, args.objective),
               "x0_row": base_row, "simulated": len(rows), "gate_evaluations": len(gate_calls),
               "gated_out": sum(1 for r in gate_calls if r > args.rho_max), "generations": res.nit,
               "message": str(res.message), "history": history}
    (out / "best.json").write_text(json.dumps(summary, indent=1, default=str) + "\n")
    _save_meta(out, args)
    if not args.no_plots:
        feasible = [r for r in rows if r["objective"] < PENALTY]
        plot_vs_params(feasible or rows, params, out, y="objective", name="objective_vs_tau.png",
                       title=f"{args.objective} over {horizon:g} s (feasible candidates)")
        plot_vs_params(rows, params, out, y="delta_v_m_s", name="dv_vs_tau.png",
                       title=f"Delta-V (eq 42) over {horizon:g} s, every simulated candidate")
        plot_convergence(rows, out)
    _report(rows, out, args,
            f"best tau_m = {', '.join(f'{t:.5g}' for t in best_tau)} s: {args.objective} = {res.fun:.6g} "
            f"(x0 {', '.join(f'{t:g}' for t in x0)}: {summary['x0_objective']:.6g}); "
            f"{len(rows)} simulated, {summary['gated_out']} of {len(gate_calls)} gate checks refused, "
            f"{res.nit} generations -> {out / 'best.json'}")
    return 0


def cmd_rank(args) -> int:
    """Proxy versus long runs: Spearman rank correlation over a handful of candidates."""
    import numpy as np
    from scipy.stats import spearmanr
    case = Case(args.ssp, args.set)
    cands = [tuple(float(v) for v in c.split(",")) for c in args.include]
    for c, t in zip(cands, args.include):
        if len(c) != 5 or not all(v > 0 for v in c):
            raise UsageError(f"--include {t}: needs five positive times")
    if args.from_table:
        p = Path(args.from_table)
        if not p.is_file():
            raise UsageError(f"--from {p}: no such file")
        table = [r for r in read_table(p) if all(isinstance(r.get(n), (int, float)) for n in TAU_NAMES)]
        ok = sorted((r for r in table if r.get("status") == "ok" and r.get("constraints_ok") is not False
                     and isinstance(r.get(args.objective), (int, float))), key=lambda r: r[args.objective])
        seen = set()
        ok = [r for r in ok if not (tuple(r[n] for n in TAU_NAMES) in seen or seen.add(tuple(r[n] for n in TAU_NAMES)))]
        if ok and args.n > 0:
            picks = sorted({round(k * (len(ok) - 1) / max(args.n - 1, 1)) for k in range(args.n)})
            cands += [tuple(float(ok[k][n]) for n in TAU_NAMES) for k in picks]
    cands = list(dict.fromkeys(cands))
    if len(cands) < 3:
        raise UsageError("rank: needs at least 3 candidates (--include T1,..,T5 and/or --from TABLE --n N)")
    horizons = [_number(v, "--horizons") for v in args.horizons.split(",")]
    cons = constraint_exprs(args)
    specs, meta = [], []
    for c in cands:
        sets = case.expand({}) + [(n, repr(t)) for n, t in zip(TAU_NAMES, c)]
        case.check(sets)
        for hz in horizons:
            specs.append(case.spec(sets, hz, args.output_interval, warn_if=[x for _, x in cons]))
            meta.append((c, hz))
        specs.append(case.spec(sets, args.long_stop_time, args.long_output_interval, warn_if=[x for _, x in cons]))
        meta.append((c, "long"))
    with make_executor(args) as ex:
        rows = execute(specs, ex, Path(args.runs_dir), args.timeout, args.keep_csv, args.quiet, desc="rank")
    table = []
    for c in cands:
        rec = {n: t for n, t in zip(TAU_NAMES, c)}
        for (cc, hz), r in zip(meta, rows):
            if cc != c:
                continue
            tag = "long" if hz == "long" else f"{hz:g}"
            for k in ("delta_v_m_s", "dv_per_deg_s", "status", "stop_reason", "time_to_threshold_s",
                      "sim_time_s", "constraints_ok", "omega_final_deg_s", "delta_v_combined_m_s"):
                rec[f"{k}@{tag}"] = r.get(k)
        table.append(rec)
    out = Path(args.out or REPO / "results" / "sweeps" / "rank")
    out.mkdir(parents=True, exist_ok=True)

    def full_value(rec):                       # a long run that did not reach the goal ranks last
        v = rec.get("delta_v_m_s@long")
        return v if rec.get("status@long") == "ok" and rec.get("time_to_threshold_s@long") else math.inf

    truth = np.array([full_value(r) for r in table])
    stats = {}
    lines = ["| proxy | horizon [s] | Spearman rho | p-value |", "|---|---:|---:|---:|"]
    for hz in horizons:
        for k in ("delta_v_m_s", "dv_per_deg_s"):
            v = np.array([r.get(f"{k}@{hz:g}") if isinstance(r.get(f"{k}@{hz:g}"), (int, float))
                          and r.get(f"status@{hz:g}") == "ok" else math.inf for r in table], float)
            rho, pval = spearmanr(v, truth)
            stats[f"{k}@{hz:g}"] = {"spearman": float(rho), "p": float(pval)}
            lines.append(f"| {k} | {hz:g} | {rho:.3f} | {pval:.2g} |")
    with open(out / "rank.csv", "w", newline="") as f:
        cols = list(dict.fromkeys(k for r in table for k in r))
        w = csv.DictWriter(f, fieldnames=cols)
        w.writeheader()
        w.writerows(table)
    (out / "rank.json").write_text(json.dumps({"candidates": table, "spearman": stats, "horizons": horizons,
                                               "long_stop_time": args.long_stop_time}, indent=1, default=str) + "\n")
    cand_lines = ["| tau_m1..5 [s] | " + " | ".join(f"{args.objective} @ {hz:g} s" for hz in horizons)
                  + " | long run | Delta-V long [m/s] | time to goal [s] |",
                  "|---|" + "---:|" * len(horizons) + "---|---:|---:|"]

    def cell(v, fmt=".5g"):
        return format(v, fmt) if isinstance(v, (int, float)) and not isinstance(v, bool) else str(v)

    for r in table:
        cells = [cell(r.get(f"{args.objective}@{hz:g}")) if r.get(f"status@{hz:g}") == "ok"
                 else str(r.get(f"status@{hz:g}")) for hz in horizons]
        cand_lines.append(f"| {', '.join(f'{r[n]:g}' for n in TAU_NAMES)} | " + " | ".join(cells)
                          + f" | {r.get('stop_reason@long')} | {cell(r.get('delta_v_m_s@long'), '.4g')} | "
                          f"{cell(r.get('time_to_threshold_s@long'), '.0f')} |")
    if not args.no_plots:
        plot_rank(table, horizons, args.objective, stats, out)
    _save_meta(out, args)
    print("\n".join(cand_lines))
    print()
    print("\n".join(lines))
    print(f"-> {out / 'rank.json'}")
    return 0


def cmd_plot(args) -> int:
    """Redraw the plots of a finished sweep from its results.csv (no run); several tables:
    their histograms side by side."""
    if len(args.table) > 1:
        groups = {}
        for t in args.table:
            if not Path(t).is_file():
                raise UsageError(f"plot: {t}: no such file")
            groups[Path(t).parent.name] = read_table(Path(t))
        out = Path(args.out or Path(args.table[0]).parent)
        out.mkdir(parents=True, exist_ok=True)
        print(plot_histograms([], out, keys=tuple(args.keys.split(",")), title=args.title, groups=groups,
                              name="histograms_compared.png"))
        return 0
    table = Path(args.table[0])
    if not table.is_file():
        raise UsageError(f"plot: {table}: no such file")
    rows = read_table(table)
    params = table_params(table, "plot")
    out = Path(args.out or table.parent)
    out.mkdir(parents=True, exist_ok=True)
    made = [plot_vs_params(rows, params, out, y=args.y, name=f"{args.y}_vs_params.png", title=args.title)]
    if args.histograms:
        made.append(plot_histograms(rows, out, title=args.title))
    if any(isinstance(r.get("objective"), (int, float)) for r in rows):
        made.append(plot_convergence(rows, out))
        feasible = [r for r in rows if isinstance(r.get("objective"), (int, float)) and r["objective"] < PENALTY]
        made.append(plot_vs_params(feasible, params, out, y="objective", name="objective_vs_params.png",
                                   title=args.title))
    for m in made:
        if m is not None:
            print(m)
    return 0


def cmd_report(args) -> int:
    """report.html of a finished sweep (orchestrator/report_sweep.py) from its results.csv and
    sweep.json, with links to the runs' own report.html."""
    from orchestrator.report_sweep import write_sweep_report
    out = Path(args.dir)
    table = out / "results.csv"
    if not table.is_file():
        raise UsageError(f"report: {table}: no such file (DIR must be the --out folder of a sweep)")
    params = table_params(table, "report")
    meta = {}
    if (out / "sweep.json").is_file():
        try:
            meta = json.loads((out / "sweep.json").read_text())
        except ValueError as exc:
            raise UsageError(f"report: {out / 'sweep.json'}: not JSON: {exc}") from None
    runs_dir = Path(args.runs_dir or meta.get("runs_dir") or REPO / "results" / "sweeps" / "runs")
    print(write_sweep_report(out, read_table(table), params, meta, runs_dir))
    return 0
