"""The page of the HTML reports: one self-contained file with the JSON data block, plotly.js and our
script (orchestrator/report_assets.py), shared by the run report (orchestrator/report_html.py) and
the sweep report (orchestrator/report_sweep.py).

The plotting library is taken at run time from the installed ``plotly`` Python package, never from
the network, and embedded once per page, or written once next to a sweep's run folders
(:func:`write_shared_js`) and loaded from there.  Numbers go into the JSON block as short
:class:`_Num` arrays; cells of the HTML tables are escaped by :func:`_esc`.
"""
from __future__ import annotations

import html
import json
import math
import os
from pathlib import Path

import numpy as np

from orchestrator.report_assets import CSS, JS


# --- the JSON data block -----------------------------------------------------------------------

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

def _relpath(target: Path, start: Path) -> str:
    return os.path.relpath(Path(target).resolve(), Path(start).resolve())

