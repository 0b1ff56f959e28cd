"""The HTML report of a sweep (``python orchestrator/sweep.py report DIR``, docs/sweeps.md): the
sortable table of runs, the failing runs, maps of the swept parameters against the outcomes, and
links to each run's own report.html (orchestrator/report_html.py)."""
from __future__ import annotations

import html
import json
import math
from pathlib import Path

from orchestrator.report_page import _Raw, _esc, _finite, _page, _relpath, _table, _write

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
