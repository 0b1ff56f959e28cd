"""The self-contained HTML report of a run: ``results/<case>/report.html`` (written by run.py).

One file that opens offline (the page: orchestrator/report_page.py, its stylesheet and script:
orchestrator/report_assets.py): summary, failure, warnings, the time histories drawn from
results.csv, conditions, FMUs, parameters and the FMUs' log.  The sweep's page is
orchestrator/report_sweep.py (:func:`write_sweep_report`, also importable from here).

Time histories are reduced for the browser (:func:`reduce_series`): the rows are cut into at most
``n_bins`` bins of consecutive rows, each drawn as its mean with a min-max envelope, except the
rows within ``window_rows`` recorded rows of an event (the stop, a failure, the first warning, the
end of the run), which are kept at full resolution.  A run of 10^7 steps recorded every 60 s
(170 000 rows) becomes a few thousand points per curve.
"""
from __future__ import annotations

import datetime as _dt
import hashlib
import html
import json
import math
from pathlib import Path

import numpy as np

from orchestrator import results_csv
from orchestrator.report_page import (_Num, _Raw, _esc, _finite, _page, _relpath, _table, _write,
                                      write_shared_js)
from orchestrator.report_sweep import write_sweep_report
from orchestrator.results_csv import read_header

__all__ = ["FIGURES", "read_columns", "reduce_series", "run_figures", "run_report_data", "write_run_report",
           "write_sweep_report", "write_shared_js"]

DEG = 180.0 / math.pi
N_BINS = 1200
WINDOW_ROWS = 250

#: figures of the Eddy Brake systems: (id, title, y label, [(series key, label)], log-y button default)
#: a series key is a results.csv column, ``|base|`` (Euclidean norm of base.x, .y, .z), ``deg:col``
#: (rad -> deg) or ``km:col`` (m -> km)
FIGURES = [
    ("omega_t", "Target angular velocity", "ω [deg/s]",
     [("deg:target.omega_TN_T.x", "ω_x"), ("deg:target.omega_TN_T.y", "ω_y"),
      ("deg:target.omega_TN_T.z", "ω_z"), ("target.omega_norm_deg_s", "|ω|")], False),
    ("omega_c", "Chaser angular velocity", "|ω_c| [deg/s]",
     [("chaser.omega_norm_deg_s", "|ω_c|"), ("controller.omega_c_deg_s", "ω_c (controller)")], False),
    ("distance", "Distance between target and chaser", "distance [m]",
     [("controller.distance_m", "|r|")], False),
    ("pointing", "Pointing angle", "pointing angle [deg]",
     [("controller.pointing_angle_deg", "pointing angle")], False),
    ("forces", "Maneuver forces", "force [N]",
     [("|controller.F1_N|", "|F_mc1|"), ("|controller.F2_N|", "|F_mc2|"),
      ("|controller.F_man_N|", "|F_mc1 + F_mc2|")], True),
    ("torques", "Maneuver torque", "torque [N m]", [("|controller.T_man_C|", "|T_mc1|")], True),
    ("delta_v", "ΔV", "ΔV [m/s]",
     [("controller.dv_sum_m_s", "ΔV (|F1| + |F2|, eq 42)"), ("controller.dv_combined_m_s", "ΔV (|F1 + F2|)")], False),
    ("errors", "Control errors", "error [-]",
     [("controller.eps_r", "ε_r"), ("controller.eps_theta", "ε_θ")], False),
    ("sma", "Semimajor axis", "a [km]", [("km:target.a_m", "target"), ("km:chaser.a_m", "chaser")], False),
    ("ecc", "Eccentricity", "e [-]", [("target.e", "target"), ("chaser.e", "chaser")], False),
    ("inc", "Inclination", "i [deg]", [("target.i_deg", "target"), ("chaser.i_deg", "chaser")], False),
]
MAX_GENERIC = 24


# --- data --------------------------------------------------------------------------------------

def _columns_of(key: str) -> list[str]:
    if key.startswith("|") and key.endswith("|"):
        return [f"{key[1:-1]}.{c}" for c in "xyz"]
    return [key.partition(":")[2] if ":" in key else key]


def _series_value(key: str, cols: dict) -> np.ndarray:
    if key.startswith("|"):
        return np.sqrt(sum(cols[c] ** 2 for c in _columns_of(key)))
    if key.startswith("deg:"):
        return cols[key[4:]] * DEG
    if key.startswith("km:"):
        return cols[key[3:]] / 1e3
    return cols[key]


def read_columns(csv_path: Path, names: list[str]) -> dict[str, np.ndarray]:
    """The columns ``names`` that the file has (and ``time``) as float arrays, Booleans as 0/1
    (orchestrator/results_csv.py, the one results.csv reader)."""
    header = read_header(csv_path)
    return results_csv.read_columns(csv_path, [n for n in dict.fromkeys(names) if n in header])


def reduce_series(t: np.ndarray, ys: dict[str, np.ndarray], events=(), n_bins: int = N_BINS,
                  window_rows: int = WINDOW_ROWS):
    """Reduce rows for the browser: ``(x, {key: (mean, lo, hi)}, band)``.

    Rows within ``window_rows`` rows of an event time (and of the last row) stay as they are; the
    others are cut into bins of ``ceil(n_other / n_bins)`` consecutive rows, each given by the mean
    of its times, the mean of its finite values and their min and max (NaN when none is finite).
    ``band`` is False when every bin holds one row (then lo == hi == mean)."""
    n = len(t)
    if n == 0:
        return np.zeros(0), {k: (np.zeros(0),) * 3 for k in ys}, False
    raw = np.zeros(n, dtype=bool)
    for te in list(events) + [t[-1]]:
        if te is None or not math.isfinite(te):
            continue
        i = int(np.searchsorted(t, te))
        raw[max(0, i - window_rows):min(n, i + window_rows + 1)] = True
    other = np.flatnonzero(~raw)
    size = max(1, math.ceil(len(other) / n_bins)) if len(other) else 1
    # bin starts: every raw row, and every size-th row of each run of non-raw rows
    starts = []
    if len(other):
        runs = np.split(other, np.flatnonzero(np.diff(other) > 1) + 1)
        for r in runs:
            starts.append(r[::size])
    starts.append(np.flatnonzero(raw))
    starts = np.unique(np.concatenate(starts))
    # a bin ends at the next start or at the next raw/non-raw change
    edges = np.unique(np.concatenate([starts, np.flatnonzero(np.diff(raw.astype(np.int8))) + 1]))
    edges = edges[edges < n]
    counts = np.diff(np.append(edges, n))
    x = np.add.reduceat(t, edges) / counts
    out = {}
    for k, y in ys.items():
        y = np.asarray(y, dtype=float)
        finite = np.isfinite(y)
        fin_n = np.add.reduceat(finite.astype(float), edges)
        s = np.add.reduceat(np.where(finite, y, 0.0), edges)
        with np.errstate(invalid="ignore", divide="ignore"):
            mean = np.where(fin_n > 0, s / np.maximum(fin_n, 1), np.nan)
        lo = np.fmin.reduceat(np.where(finite, y, np.nan), edges)
        hi = np.fmax.reduceat(np.where(finite, y, np.nan), edges)
        single = counts == 1                 # one row: its own value, even if not finite (inf shown as gap)
        out[k] = (mean, lo, hi)
        mean[single] = y[edges[single]]
    return x, out, bool(np.any(counts > 1))


def _time_scale(t: np.ndarray):
    span = float(t[-1] - t[0]) if len(t) else 0.0
    for scale, label in ((86400.0, "time [days]"), (3600.0, "time [h]"), (60.0, "time [min]")):
        if span >= 3 * scale:
            return scale, label
    return 1.0, "time [s]"


# --- a run -------------------------------------------------------------------------------------

def _fmu_rows(structure) -> list:
    from fmpy import read_model_description
    rows = []
    for name, comp in structure.components.items():
        try:
            md = read_model_description(str(comp.fmu_path))
            digest = hashlib.sha256(Path(comp.fmu_path).read_bytes()).hexdigest()[:12]
            rows.append([name, comp.source, md.modelName, md.version, md.generationTool,
                         md.generationDateAndTime, md.guid, digest])
        except Exception as exc:  # a report never fails a run
            rows.append([name, comp.source, f"(cannot read: {exc})", None, None, None, None, None])
    return rows


def _parameter_rows(structure) -> list:
    from orchestrator.ssp import fmu_variables
    rows = []
    for name, comp in structure.components.items():
        try:
            variables = fmu_variables(comp.fmu_path)[0]
        except Exception:
            variables = {}
        for pname in sorted(comp.parameters):
            p = comp.parameters[pname]
            v = variables.get(pname)
            fmu_unit = getattr(v, "unit", None) if v is not None else None
            desc = getattr(v, "description", None) if v is not None else None
            over = str(p.origin).startswith("--set")
            origin = str(p.origin).replace(str(structure.root) + "/", "")   # the SSP's own paths
            value = repr(p.value) if isinstance(p.value, float) else p.value     # every digit the FMU got
            cells = [f"{name}.{pname}", value, p.unit or fmu_unit or "", fmu_unit or "", origin, desc or ""]
            if over:
                cells = [_Raw(f'<td class="override">{_esc(c)}</td>') for c in cells]
            rows.append(cells)
    return rows


def _events(summary: dict) -> list[dict]:
    ev = []
    f = summary.get("failure")
    if f and _finite(f.get("time_s")) is not None:
        what = f.get("variable") or f.get("function") or ""
        ev.append({"t": f["time_s"], "kind": "failure", "label": f"failure: {f.get('component')} {what}",
                   "text": f"{f.get('component')}: {what} {f.get('status')} at t = {f['time_s']:g} s: "
                           f"{f.get('message')}"})
    kind = summary.get("stop_kind")
    t = _finite(summary.get("stop_condition_time_s"))
    if t is not None:
        ev.append({"t": t, "kind": "failure" if kind == "failure" else ("goal" if kind == "goal" else "stop"),
                   "label": {"failure": "lost control / failure", "goal": "goal"}.get(kind, "stop"),
                   "text": f"{summary.get('stop_reason')} at t = {t:g} s"})
    for i, w in enumerate(summary.get("warnings") or []):
        if _finite(w.get("time_s")) is not None:
            ev.append({"t": w["time_s"], "kind": "warning", "label": "first warning" if i == 0 else "warning",
                       "text": f"warning at t = {w['time_s']:g} s: {w.get('reason')}", "first": i == 0})
    for t in [x for x in summary.get("resumed_at_s") or [] if _finite(x) is not None]:
        ev.append({"t": t, "kind": "resumed", "label": "resumed", "text": f"resumed from a checkpoint at t = {t:g} s"})
    return ev


def _g(v) -> str:
    return f"{v:g}" if isinstance(v, (int, float)) else str(v)


def _summary_rows(s: dict) -> list:
    def dv(key):
        v = s.get(key)
        return None if v is None else f"{v:.6g} m/s"
    rows = [
        ["stop reason", s.get("stop_reason")],
        ["stop kind", s.get("stop_kind") or ("error" if str(s.get("stop_reason")).startswith("error") else "end")],
        ["time to threshold", None if s.get("time_to_threshold_s") is None
            else f"{s['time_to_threshold_s']:g} s ({s['time_to_threshold_s'] / 86400:.3f} days)"],
        ["ΔV, sum of |F_mc1| and |F_mc2| (seed 000 eq 42)", dv("delta_v_m_s")],
        ["ΔV, |F_mc1 + F_mc2|", dv("delta_v_combined_m_s")],
        ["final target |ω|", None if s.get("omega_target_final_deg_s") is None else f"{s['omega_target_final_deg_s']:.6g} deg/s"],
        ["final distance", None if s.get("distance_final_m") is None else f"{s['distance_final_m']:.6g} m"],
        ["simulated time", None if s.get("sim_time_s") is None else f"{_g(s['sim_time_s'])} s of {_g(s.get('stop_time_s'))} s"],
        ["steps", s.get("steps")],
        ["wall time", None if s.get("wall_time_s") is None else f"{s['wall_time_s']:.2f} s"],
        ["real-time factor", None if s.get("real_time_factor") is None else
            (f"{s['real_time_factor']:,.0f}" if s["real_time_factor"] >= 100 else f"{s['real_time_factor']:.3g}")],
        ["time per step", None if s.get("us_per_step") is None else f"{s['us_per_step']:.1f} µs"],
        ["algorithm, step", f"{s.get('algorithm')}, {_g(s.get('step_s'))} s"],
    ]
    case_keys = {"time to threshold": "time_to_threshold_s", "final target |ω|": "omega_target_final_deg_s",
                 "final distance": "distance_final_m", "ΔV, |F_mc1 + F_mc2|": "delta_v_combined_m_s",
                 "ΔV, sum of |F_mc1| and |F_mc2| (seed 000 eq 42)": "delta_v_m_s"}
    rows = [r for r in rows if r[0] not in case_keys or case_keys[r[0]] in s]   # those of the case's annotation
    shown = {"stop_reason", "stop_kind", "time_to_threshold_s", "delta_v_m_s", "delta_v_combined_m_s",
             "omega_target_final_deg_s", "distance_final_m", "sim_time_s", "stop_time_s", "steps", "wall_time_s",
             "real_time_factor", "us_per_step", "algorithm", "step_s", "warnings", "failure",
             "ssp", "system"}
    for k, v in s.items():                     # whatever else summary.json holds
        if k not in shown:
            rows.append([k, json.dumps(v) if isinstance(v, (dict, list)) else v])
    return rows


def run_figures(header: list[str]) -> list[tuple]:
    """The figures that can be drawn from a results.csv with this header: ours, else one per column."""
    have = set(header)
    figs = []
    for fid, title, ylabel, series, log in FIGURES:
        ok = [(k, lab) for k, lab in series if all(c in have for c in _columns_of(k))]
        if ok:
            figs.append((fid, title, ylabel, ok, log))
    if not figs:
        for i, c in enumerate([h for h in header if h != "time"][:MAX_GENERIC]):
            figs.append((f"col{i}", c, c, [(c, c)], False))
    return figs


def run_report_data(csv_path: Path, summary: dict, units: dict | None = None):
    """(figures, data) of the time histories of a run's results.csv."""
    events = _events(summary)
    if not Path(csv_path).is_file():
        return [], {"events": [], "series": {}, "x": _Num([])}
    header = read_header(csv_path)
    figs = run_figures(header)
    cols = read_columns(csv_path, [c for f in figs for k, _ in f[3] for c in _columns_of(k)])
    t = cols["time"]
    ys = {k: _series_value(k, cols) for f in figs for k, _ in f[3]}
    keep = [e["t"] for e in events if e["kind"] != "warning" or e.get("first")]
    x, red, band = reduce_series(t, ys, keep)
    scale, xlabel = _time_scale(t)
    series = {}
    for k, (m, lo, hi) in red.items():
        d = {"m": _Num(m)}
        if band:
            d["lo"], d["hi"] = _Num(lo, like=m), _Num(hi, like=m)
        series[k] = d
    figures = []
    for fid, title, ylabel, ser, log in figs:
        if units and fid.startswith("col") and units.get(ser[0][0]):
            ylabel = f"{ser[0][0]} [{units[ser[0][0]]}]"
        figures.append({"id": f"plot-{fid}", "title": title, "ylabel": ylabel, "log": log,
                        "series": [{"key": k, "label": lab} for k, lab in ser]})
    data = {"x": _Num(x / scale, "%.10g"), "xlabel": xlabel, "xscale": scale, "series": series, "time_figures": figures,
            "events": [dict(e, x=e["t"] / scale) for e in events],
            "rows": int(len(t)), "points": int(len(x)), "band": band}
    return figures, data


def _units(structure) -> dict:
    from orchestrator.ssp import fmu_variables
    out = {}
    for name, comp in structure.components.items():
        try:
            for v, var in fmu_variables(comp.fmu_path)[0].items():
                if getattr(var, "unit", None):
                    out[f"{name}.{v}"] = var.unit
        except Exception:
            pass
    return out


def write_run_report(out_dir: Path, summary: dict, structure=None, conditions=(), messages=(),
                     js_file: Path | None = None) -> Path:
    """``out_dir/report.html`` of a finished run from its results.csv and ``summary`` (the dict
    written to summary.json); ``structure``: the loaded SSP (FMUs, parameters), ``conditions``:
    ``(expr, reason, kind)`` of the run, ``messages``: the FMUs' log.  ``js_file``: load plotly.js
    from that file (written there if missing) instead of embedding it."""
    out_dir = Path(out_dir)
    units = _units(structure) if structure is not None else {}
    figures, data = run_report_data(out_dir / "results.csv", summary, units)
    s = summary
    kind = s.get("stop_kind") or ("error" if str(s.get("stop_reason", "")).startswith("error") else "ok")
    parts = [f"<h1>{_esc(s.get('system'))}: co-simulation report</h1>",
             f'<p><span class="status {html.escape(kind)}">{_esc(kind)}</span> {_esc(s.get("stop_reason"))}</p>',
             f'<p class="muted">SSP {_esc(s.get("ssp"))} · written '
             f'{_dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")} by orchestrator/run.py</p>']
    f = s.get("failure")
    if f:
        parts.append('<div class="failbox" id="failure"><b>The run failed</b>' + _table(
            [["FMU (component)", f.get("component")], ["variable", f.get("variable")],
             ["function", f.get("function")], ["time", None if f.get("time_s") is None else f"{f['time_s']:g} s"],
             ["status", f.get("status")], ["message", f.get("message")]]) + "</div>")
    parts.append("<h2>Summary</h2>" + _table(_summary_rows(s)))
    w = s.get("warnings") or []
    parts.append("<h2>Warnings</h2>" + (_table([[f"{_g(x.get('time_s'))} s", x.get("reason"), x.get("expr")] for x in w],
                                              ["time", "reason", "condition"], "list") if w else "<p>none</p>"))
    parts.append("<h2>Time histories</h2>")
    if figures:
        parts.append(f'<p class="muted">{data["rows"]} recorded rows drawn as {data["points"]} points: '
                     + ("bins of consecutive rows as their mean with the min–max envelope shaded; full "
                        f"resolution within {WINDOW_ROWS} rows of each event (stop, failure, first warning, end). "
                        if data["band"] else "every row. ")
                     + "Drag to zoom, double-click to reset, hover for values.</p>")
        parts.append('<div class="grid">' + "".join(f'<div class="plot" id="{x["id"]}"></div>' for x in figures)
                     + "</div>")
    else:
        parts.append("<p>no results recorded</p>")
    if conditions:
        parts.append("<h2>Conditions</h2>" + _table([[k, r, e] for e, r, k in conditions],
                                                    ["kind", "reason", "expression"], "list"))
    if structure is not None:
        parts.append("<h2>FMUs</h2>" + _table(_fmu_rows(structure), ["component", "source", "model", "version",
                     "generation tool", "generated", "GUID", "sha256"], "list"))
        prow = _parameter_rows(structure)
        parts.append("<h2>Parameters</h2><p>Every parameter value the run set (SSP parameter bindings and "
                     "<code>--set</code> overrides, highlighted), the unit it was given in, the FMU variable's "
                     "unit it was converted to, and where it came from.</p>"
                     + (_table(prow, ["parameter", "value", "unit", "FMU unit", "source", "description"], "list")
                        if prow else "<p>none: the FMUs' start values</p>"))
    if messages:
        parts.append(f"<h2>FMU log</h2><details><summary>{len(messages)} messages (last 500)</summary><pre>"
                     + html.escape("\n".join(list(messages)[-500:])) + "</pre></details>")
    js = None
    if js_file is not None:
        write_shared_js(Path(js_file))
        js = Path(_relpath(Path(js_file), out_dir)).as_posix()
    return _write(out_dir / "report.html", _page(f"{s.get('system')} report", "\n".join(parts), data, js))
