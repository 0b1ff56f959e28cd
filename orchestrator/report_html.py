"""Self-contained HTML reports: ``results/<case>/report.html`` of a run (written by run.py) and the
page of a sweep (``sweep.py report DIR``).

One file that opens offline: the plotting library (plotly.js, taken at run time from the installed
``plotly`` Python package, never from the network) is embedded once, the data follow as one JSON
block, and a small script of ours draws the interactive plots (zoom, pan, hover).  Sweep runs may
share one copy of the library written next to their folders (``js_file``).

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
import os
from pathlib import Path

import numpy as np

from orchestrator import results_csv
from orchestrator.results_csv import read_header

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


class _Num:
    """Numbers for the JSON block, short: enough significant digits to resolve 1e-4 of the range
    of the values (at least 5, at most 12; time: 10), non-finite as null."""

    def __init__(self, values, fmt=None, like=None):
        values = np.asarray(values, float)
        if fmt is None:
            ref = values if like is None else np.asarray(like, float)
            f = ref[np.isfinite(ref)]
            digits = 5
            if len(f):
                big, span = float(np.max(np.abs(f))), float(np.max(f) - np.min(f))
                if big > 0 and span > 0:
                    digits = int(min(12, max(5, 4 + math.ceil(math.log10(big / span)))))
            fmt = f"%.{digits}g"
        self.text = "[" + ",".join((fmt % v) if math.isfinite(v) else "null" for v in np.asarray(values, float).tolist()) + "]"


def _dumps(obj) -> str:
    """JSON with :class:`_Num` arrays inlined, safe inside a <script> element."""
    parts = []

    def default(o):
        if isinstance(o, _Num):
            parts.append(o.text)
            return f"@@NUM{len(parts) - 1}@@"
        if isinstance(o, (np.floating, np.integer)):
            return o.item()
        if isinstance(o, Path):
            return str(o)
        raise TypeError(type(o).__name__)

    text = json.dumps(obj, default=default, allow_nan=False, ensure_ascii=False)
    for i, p in enumerate(parts):
        text = text.replace(f'"@@NUM{i}@@"', p, 1)
    return text.replace("</", "<\\/").replace("<!--", "<\\!--")


def _finite(v):
    return v if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) else None


# --- the page ----------------------------------------------------------------------------------

def plotly_js() -> tuple[str, str]:
    """(plotly.js source, its version) from the installed plotly package."""
    import plotly
    from plotly.offline import get_plotlyjs_version
    path = Path(plotly.__file__).parent / "package_data" / "plotly.min.js"
    return path.read_text(encoding="utf-8"), get_plotlyjs_version()


def _esc(v) -> str:
    if v is None:
        return "–"
    if isinstance(v, float):
        return html.escape(f"{v:.6g}")
    return html.escape(str(v))


def _table(rows, head=None, cls="kv") -> str:
    out = [f'<table class="{cls}">']
    if head:
        out.append("<thead><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in head) + "</tr></thead>")
    out.append("<tbody>")
    for r in rows:
        out.append("<tr>" + "".join(c if isinstance(c, _Raw) else f"<td>{_esc(c)}</td>" for c in r) + "</tr>")
    out.append("</tbody></table>")
    return "".join(out)


class _Raw(str):
    """A ready-made table cell."""


CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",sans-serif;margin:0 auto;max-width:1280px;padding:1em 1.5em;color:#222}
h1{font-size:1.5em;margin:.3em 0}h2{font-size:1.2em;margin-top:1.5em;border-bottom:1px solid #ccc}
table{border-collapse:collapse;font-size:.9em;margin:.4em 0}td,th{border:1px solid #ddd;padding:.25em .6em;text-align:left;vertical-align:top}
th{background:#f3f3f3}table.kv td:first-child{font-weight:600;background:#fafafa}
.status{display:inline-block;padding:.15em .6em;border-radius:.3em;font-weight:600}
.ok,.goal{background:#dff3df}.failure,.error{background:#fbdcdc}.warning,.gated{background:#fff0cc}.interrupted{background:#e6e6e6}
.failbox{border:2px solid #c62828;background:#fff4f4;padding:.6em 1em;margin:1em 0}
.plot{width:100%;height:420px}.grid{display:grid;grid-template-columns:repeat(auto-fit,minmax(560px,1fr));gap:.5em}
.override{background:#fff7d6}.muted{color:#777}pre{white-space:pre-wrap;font-size:.85em;max-height:20em;overflow:auto;background:#f7f7f7;padding:.5em}
.wide{overflow-x:auto}th.sortable{cursor:pointer}th.sortable:after{content:" ⇅";color:#aaa}
"""

JS = r"""
(function(){
  var D = JSON.parse(document.getElementById('report-data').textContent);
  var C = ['#1f77b4','#ff7f0e','#2ca02c','#d62728','#9467bd','#8c564b','#e377c2','#7f7f7f'];
  function rgba(hex, a){var n=parseInt(hex.slice(1),16);return 'rgba('+(n>>16)+','+((n>>8)&255)+','+(n&255)+','+a+')';}
  var EV = {failure:'#c62828', stop:'#555', goal:'#2e7d32', warning:'#ef6c00', resumed:'#1565c0'};
  function marks(events){
    var shapes=[], notes=[];
    (events||[]).forEach(function(e){
      shapes.push({type:'line', xref:'x', yref:'paper', x0:e.x, x1:e.x, y0:0, y1:1, name:e.kind,
                   line:{color:EV[e.kind]||'#555', width:e.kind=='failure'?2.5:1.5, dash:e.kind=='warning'?'dot':'dash'}});
      notes.push({x:e.x, xref:'x', yref:'paper', y:1, yanchor:'bottom', text:e.label, showarrow:false,
                  font:{size:10, color:EV[e.kind]||'#555'}, hovertext:e.text});
    });
    return [shapes, notes];
  }
  function logButtons(log){
    return [{type:'buttons', direction:'left', x:0, xanchor:'left', y:1.13, yanchor:'bottom', showactive:true,
             active: log?1:0, pad:{r:2,t:2,b:2,l:2}, font:{size:10},
             buttons:[{label:'linear', method:'relayout', args:['yaxis.type','linear']},
                      {label:'log', method:'relayout', args:['yaxis.type','log']}]}];
  }
  var cfg = {responsive:true, displaylogo:false, scrollZoom:true};
  // plots are drawn when they come near the window (a long page stays responsive while it loads);
  // REPORT_DRAW_ALL() draws the others at once (screenshots, tests)
  var pending = {};
  window.REPORT_PLOTS = 0;
  function later(id, draw){ pending[id] = function(){ delete pending[id]; draw(); window.REPORT_PLOTS++; }; }
  window.REPORT_DRAW_ALL = function(){ Object.keys(pending).forEach(function(id){ pending[id](); }); return window.REPORT_PLOTS; };
  (D.time_figures||[]).forEach(function(f){ later(f.id, function(){
    var traces=[];
    f.series.forEach(function(s, i){
      var col = C[i % C.length], d = D.series[s.key];
      if (d.lo) {
        traces.push({x:D.x, y:d.lo, mode:'lines', line:{width:0, color:col}, showlegend:false, hoverinfo:'skip', legendgroup:s.key, type:'scatter'});
        traces.push({x:D.x, y:d.hi, mode:'lines', line:{width:0, color:col}, fill:'tonexty', fillcolor:rgba(col,0.22),
                     showlegend:false, hoverinfo:'skip', legendgroup:s.key, type:'scatter', name:s.label+' min–max'});
      }
      traces.push({x:D.x, y:d.m, mode:'lines', name:s.label, line:{color:col, width:1.4}, legendgroup:s.key, type:'scatter',
                   hovertemplate:s.label+' = %{y:.5g}<br>'+D.xlabel+' %{x:.6g}<extra></extra>'});
    });
    var m = marks(D.events);
    var layout = {title:{text:f.title, font:{size:14}}, margin:{l:70,r:20,t:60,b:50}, hovermode:'closest',
                  xaxis:{title:{text:D.xlabel}}, yaxis:{title:{text:f.ylabel}, type:f.log?'log':'linear', exponentformat:'power'},
                  shapes:m[0], annotations:m[1], updatemenus:logButtons(f.log), legend:{orientation:'h', y:-0.18}};
    Plotly.newPlot(f.id, traces, layout, cfg);
  }); });
  (D.scatter_figures||[]).forEach(function(f){ later(f.id, function(){ Plotly.newPlot(f.id, f.traces, f.layout, cfg); }); });
  if ('IntersectionObserver' in window) {
    var io = new IntersectionObserver(function(entries){
      entries.forEach(function(e){ if (e.isIntersecting && pending[e.target.id]) { io.unobserve(e.target); pending[e.target.id](); } });
    }, {rootMargin: '600px 0px'});
    Object.keys(pending).forEach(function(id){ io.observe(document.getElementById(id)); });
  } else {
    window.REPORT_DRAW_ALL();
  }
  // sortable tables: click a header
  Array.prototype.forEach.call(document.querySelectorAll('table.sortable'), function(tb){
    var ths = tb.querySelectorAll('th');
    Array.prototype.forEach.call(ths, function(th, ci){
      th.classList.add('sortable');
      th.addEventListener('click', function(){
        var body = tb.tBodies[0], rows = Array.prototype.slice.call(body.rows);
        var dir = th.dataset.dir == 'asc' ? -1 : 1; th.dataset.dir = dir > 0 ? 'asc' : 'desc';
        rows.sort(function(a, b){
          var x = a.cells[ci].dataset.v !== undefined ? a.cells[ci].dataset.v : a.cells[ci].textContent;
          var y = b.cells[ci].dataset.v !== undefined ? b.cells[ci].dataset.v : b.cells[ci].textContent;
          var nx = parseFloat(x), ny = parseFloat(y);
          if (!isNaN(nx) && !isNaN(ny)) return dir * (nx - ny);
          if (!isNaN(nx)) return -1; if (!isNaN(ny)) return 1;
          return dir * x.localeCompare(y);
        });
        rows.forEach(function(r){ body.appendChild(r); });
      });
    });
  });
  window.REPORT_READY = true;
})();
"""


def _page(title: str, body: str, data: dict, js_file: str | None = None) -> str:
    """The whole page; the library inline (or from ``js_file``, a path relative to the page)."""
    if js_file is None:
        src, version = plotly_js()
        lib = f"<script>/* plotly.js {version}, from the installed plotly package */\n{src}\n</script>"
    else:
        lib = f'<script src="{html.escape(js_file)}"></script>'
    return (f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
            f'<meta name="viewport" content="width=device-width, initial-scale=1">'
            f"<title>{html.escape(title)}</title><style>{CSS}</style></head><body>\n{body}\n"
            f'<script type="application/json" id="report-data">{_dumps(data)}</script>\n{lib}\n'
            f"<script>{JS}</script></body></html>\n")


def write_shared_js(path: Path) -> None:
    """Write plotly.js to ``path`` once (the sweep runs' shared copy)."""
    path = Path(path)
    src, version = plotly_js()
    text = f"/* plotly.js {version}, from the installed plotly package */\n{src}\n"
    if path.is_file() and path.stat().st_size == len(text.encode("utf-8")):
        return
    tmp = path.with_name(path.name + f".{os.getpid()}.tmp")      # runs of a sweep may race: same text
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)


def _write(path: Path, text: str) -> Path:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)
    return path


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


def _relpath(target: Path, start: Path) -> str:
    import os
    return os.path.relpath(Path(target).resolve(), Path(start).resolve())


# --- a sweep -----------------------------------------------------------------------------------

OUTCOME_COLUMNS = [("status", "status"), ("stop_reason", "stop reason"), ("delta_v_m_s", "ΔV eq 42 [m/s]"),
                   ("delta_v_combined_m_s", "ΔV |F1+F2| [m/s]"), ("time_to_threshold_s", "time to threshold [s]"),
                   ("omega_final_deg_s", "final |ω_t| [deg/s]"), ("max_pointing_deg", "max pointing [deg]"),
                   ("max_abs_eps_r", "max |ε_r|"), ("violated", "violated"), ("objective", "objective"),
                   ("wall_time_s", "wall [s]")]
STATUS_SYMBOL = {"ok": "circle", "failure": "x", "error": "diamond", "gated": "triangle-up"}


def _cell(v, link=None) -> _Raw:
    text = _esc(v) if v not in ("", None) else ""
    attr = f' data-v="{html.escape(repr(float(v)))}"' if isinstance(v, (int, float)) and not isinstance(v, bool) \
        and math.isfinite(v) else ""
    if link:
        text = f'<a href="{html.escape(link)}">{text}</a>'
    return _Raw(f"<td{attr}>{text}</td>")


def _scatter(fid, title, xname, yname, rows, color=None, logx=False, logy=False):
    traces = []
    for st in ("ok", "failure", "error", "gated"):
        sel = [r for r in rows if r.get("status") == st and _finite(r.get(xname)) is not None
               and _finite(r.get(yname)) is not None]
        if not sel:
            continue
        tr = {"type": "scatter", "mode": "markers", "name": st, "x": [r[xname] for r in sel],
              "y": [r[yname] for r in sel], "text": [f"run {r.get('index')} {r.get('run_id')}" for r in sel],
              "marker": {"symbol": STATUS_SYMBOL.get(st, "circle"), "size": 9},
              "hovertemplate": f"{xname} = %{{x:.5g}}<br>{yname} = %{{y:.5g}}<br>%{{text}}<extra>{st}</extra>"}
        if color:
            c = [_finite(r.get(color)) for r in sel]
            tr["marker"].update(color=[v if v is not None else 0 for v in c], colorscale="Viridis",
                                showscale=st == "ok", colorbar={"title": {"text": color}})
            tr["hovertemplate"] = tr["hovertemplate"].replace("<br>%{text}", f"<br>{color} = %{{marker.color:.5g}}<br>%{{text}}")
        traces.append(tr)
    if not traces:
        return None
    layout = {"title": {"text": title, "font": {"size": 14}}, "margin": {"l": 70, "r": 20, "t": 50, "b": 50},
              "xaxis": {"title": {"text": xname}, "type": "log" if logx else "linear"},
              "yaxis": {"title": {"text": yname}, "type": "log" if logy else "linear"}, "hovermode": "closest"}
    return {"id": fid, "traces": traces, "layout": layout}


def _wants_log(vals) -> bool:
    v = [x for x in vals if _finite(x) is not None]
    return bool(v) and min(v) > 0 and max(v) / min(v) > 100


def write_sweep_report(out: Path, rows: list[dict], params: list[str], meta: dict | None = None,
                       runs_dir: Path | None = None) -> Path:
    """``out/report.html`` of a sweep: its table, the failing runs, maps of the swept parameters
    against time to threshold and ΔV, links to each run's report.html (in ``runs_dir``)."""
    out = Path(out)
    meta = meta or {}
    counts = {}
    for r in rows:
        counts[r.get("status")] = counts.get(r.get("status"), 0) + 1
    title = f"sweep {meta.get('command', '')}: {Path(str(meta.get('ssp', ''))).name}"
    parts = [f"<h1>{_esc(title)}</h1>",
             "<p>" + " ".join(f'<span class="status {html.escape(str(k))}">{v} {_esc(k)}</span>'
                              for k, v in sorted(counts.items(), key=lambda kv: str(kv[0]))) + f" of {len(rows)} runs</p>"]
    settings = [[k, json.dumps(v) if isinstance(v, (list, dict)) else v] for k, v in meta.items()
                if k not in ("argv",) and v not in (None, [], False)]
    if meta.get("argv"):
        settings.insert(0, ["command line", " ".join(map(str, meta["argv"]))])
    parts.append("<h2>Settings</h2>" + _table(settings))
    outcome_cols = [(k, lab) for k, lab in OUTCOME_COLUMNS if any(r.get(k) not in (None, "") for r in rows)]
    head = ["#", "run"] + params + [lab for _, lab in outcome_cols]
    body = []
    for r in rows:
        link = None
        if runs_dir is not None and r.get("run_id") and (Path(runs_dir) / str(r["run_id"]) / "report.html").is_file():
            link = Path(_relpath(Path(runs_dir) / str(r["run_id"]) / "report.html", out)).as_posix()
        cells = [_cell(r.get("index")), _cell(r.get("run_id"), link)] + [_cell(r.get(p)) for p in params]
        for k, _ in outcome_cols:
            c = _cell(r.get(k))
            if k == "status":
                c = _Raw(c.replace("<td", f'<td class="{html.escape(str(r.get(k)))}"', 1))
            cells.append(c)
        body.append(cells)
    parts.append("<h2>Runs</h2><p class=\"muted\">Click a column heading to sort; a run id links to that run's "
                 "report.</p><div class=\"wide\">" + _table(body, head, "list sortable") + "</div>")
    bad = [r for r in rows if r.get("status") != "ok"]
    parts.append("<h2>Failing runs</h2>" + (_table([[r.get("index"), r.get("run_id"), r.get("status"),
                                                    r.get("stop_reason"), r.get("error")] for r in bad],
                                                  ["#", "run", "status", "stop reason", "error"], "list")
                                           if bad else "<p>none</p>"))
    scatters = []
    ys = [y for y in ("time_to_threshold_s", "delta_v_m_s", "delta_v_combined_m_s", "objective")
          if any(_finite(r.get(y)) is not None for r in rows)]
    for i, p in enumerate(params):
        for y in ys:
            fig = _scatter(f"map-{i}-{y}", f"{y} against {p}", p, y, rows,
                           logx=_wants_log([r.get(p) for r in rows]))
            if fig:
                scatters.append(fig)
    for i, (a, b) in enumerate([(a, b) for j, a in enumerate(params) for b in params[j + 1:]][:6]):
        for y in ys[:2]:
            fig = _scatter(f"pair-{i}-{y}", f"{y} over {a} and {b}", a, b, rows, color=y,
                           logx=_wants_log([r.get(a) for r in rows]), logy=_wants_log([r.get(b) for r in rows]))
            if fig:
                scatters.append(fig)
    if bad:                                      # where the failing runs are in the swept space
        cats = ["ok", "failure", "error", "gated"]
        for i, p in enumerate(params):
            pts = [r for r in rows if _finite(r.get(p)) is not None]
            if not pts:
                continue
            traces = [{"type": "scatter", "mode": "markers", "name": st, "x": [r[p] for r in pts if r.get("status") == st],
                       "y": [st] * sum(1 for r in pts if r.get("status") == st),
                       "text": [f"run {r.get('index')}: {r.get('stop_reason')}" for r in pts if r.get("status") == st],
                       "marker": {"symbol": STATUS_SYMBOL.get(st, "circle"), "size": 10},
                       "hovertemplate": f"{p} = %{{x:.5g}}<br>%{{text}}<extra></extra>"}
                      for st in cats if any(r.get("status") == st for r in pts)]
            scatters.append({"id": f"status-{i}", "traces": traces, "layout": {
                "title": {"text": f"outcome against {p}", "font": {"size": 14}},
                "margin": {"l": 70, "r": 20, "t": 50, "b": 50}, "hovermode": "closest",
                "xaxis": {"title": {"text": p}, "type": "log" if _wants_log([r.get(p) for r in pts]) else "linear"},
                "yaxis": {"type": "category", "categoryorder": "array", "categoryarray": cats}}})
    if any(_finite(r.get("objective")) is not None for r in rows):
        fig = _scatter("convergence", "objective of each evaluated candidate", "index", "objective", rows,
                       logy=_wants_log([r.get("objective") for r in rows]))
        if fig:
            scatters.append(fig)
    parts.append("<h2>Maps</h2>" + ('<div class="grid">' + "".join(f'<div class="plot" id="{f["id"]}"></div>'
                                                                  for f in scatters) + "</div>"
                                   if scatters else "<p>no finite outcome to draw</p>"))
    data = {"scatter_figures": scatters}
    return _write(out / "report.html", _page(title, "\n".join(parts), data))
