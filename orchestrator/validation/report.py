"""The writer of docs/validation.md and of its data file docs/data/validation.json.

The rows are first written as a study file of the numbers contract (docs/data/validation.json,
flat ``values``: ``rows.NNN.<field>`` and ``figures.<name>``); docs/validation.md is then
:func:`render_md` of that file alone, so every number in the Markdown is in the data file and a
test (tests/test_validation.py) re-renders it and compares.
"""
from __future__ import annotations

import json
import math
from datetime import datetime, timezone
from pathlib import Path

from orchestrator.docdata import git_commit

#: Fields of a row in the data file, in table order
FIELDS = ("kind", "quantity", "paper", "like", "ours", "rel", "tol", "status", "explanation")
#: The figures of the report: key -> title
FIGURES = (("roots", "Roots of |Δ(s)| for the sphere example"),
           ("traj", "sphere2d: 3D co-simulation vs the 2D nonlinear model"),
           ("pert", "sphere2d: small perturbations and their fits"),
           ("grid", "Stability grid: co-simulated envelopes"),
           ("fig1", "Figure 1 analogue"), ("fig16", "Figures 16 and 17 analogues"))
STATUS_ORDER = ("pass", "fail", "trend", "consistent", "inconsistent", "info", "not run")


def _scalar(x):
    """A row value as a JSON scalar: complex numbers as "re+imj" strings, non-finite as strings."""
    if isinstance(x, complex):
        return f"complex:{x.real!r},{x.imag!r}"
    if isinstance(x, bool) or x is None or isinstance(x, str):
        return x
    if isinstance(x, (int, float)):
        x = float(x)
        return x if math.isfinite(x) else f"float:{x!r}"
    try:                                      # numpy scalars
        return _scalar(x.item())
    except AttributeError:
        return str(x)


def _fmt(x):
    if x is None:
        return "—"
    if isinstance(x, str) and x.startswith("complex:"):
        re_, im = (float(v) for v in x[len("complex:"):].split(","))
        return f"{re_:.4g} {'+' if im >= 0 else '−'} {abs(im):.4g}i"
    if isinstance(x, str) and x.startswith("float:"):
        return x[len("float:"):]
    if isinstance(x, bool):
        return str(x)
    if isinstance(x, (int, float)):
        return f"{x:.5g}"
    return str(x)


def study_doc(rows, figs, elapsed, md_path, command, root):
    """The rows, the figures (paths relative to the Markdown) and the run as a study file (dict)."""
    md_path = Path(md_path)
    values = {"rows.count": len(rows)}
    for i, r in enumerate(rows, 1):
        for f in FIELDS:
            values[f"rows.{i:03d}.{f}"] = _scalar(r.get(f))
    for k, _ in FIGURES:
        if k in figs:
            values[f"figures.{k}"] = Path(figs[k]).resolve().relative_to(md_path.parent.resolve()).as_posix()
    return {"study": "validation", "command": list(command),
            "description": "docs/validation.md: every published number of seeds 000 and 001 against ours, "
                           "like for like and in our configuration (orchestrator/validate.py: about 2 min "
                           "from stored runs; the command's --run-full-cases first runs ariane4(_paper), "
                           "ariane5(_paper) and envisat to their ends, about 15 min in all, ariane5 most)",
            "generated_at": datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
            "commit": git_commit(root), "wall_s": round(elapsed, 1), "values": values}


def render_md(doc) -> str:
    """docs/validation.md from the study file alone (deterministic)."""
    v = doc["values"]
    lines = ["# Validation against the papers and the 2D models", "",
             "Written by `python orchestrator/validate.py` (also `make validate`) from its data file "
             "`docs/data/validation.json`; do not edit by hand (tests/test_validation.py re-renders it). "
             f"Run time {doc['wall_s']:.0f} s.", "",
             "Reference models: `orchestrator/linear2d.py` (seed 000 eqs 67–68), "
             "`orchestrator/nonlinear2d.py` (eqs 54–57 with 77–83), `orchestrator/sampled.py` (the "
             "loops as the co-simulation runs them: step h, hold, delay). Tests: "
             "`tests/test_linear2d.py`, `tests/test_validation.py`, with the same tolerances.", "",
             "Columns: **paper** the printed value or claim (for *check* rows: the reference named in "
             "the quantity); **like for like** ours with the paper's law, gains, inputs and reading "
             "(for Ariane-4/5 the `<case>_paper` SSP, eq 42 as printed); **ours** our configuration or "
             "reading where it differs (— when it is the same); **rel. diff** like for like against "
             "paper.", "",
             "Status (of the like-for-like value): **pass** reproduced within the tolerance; **fail** "
             "not reproduced, with the reason (the *ours* column says whether our configuration closes "
             "the gap); **trend** the paper gives only a figure and its qualitative claim holds; "
             "**consistent** / **inconsistent** a *check* row, no published number (our model against "
             "a reference model or a stated value); **info** no verdict; **not run** a long case run is "
             "absent (`python orchestrator/validate.py --run-full-cases`).", "",
             "| # | kind | quantity | paper | like for like | ours | rel. diff | tol | status | explanation |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    n = int(v["rows.count"])
    counts = {}
    for i in range(1, n + 1):
        g = lambda f: v.get(f"rows.{i:03d}.{f}")  # noqa: E731
        rel = "—" if g("rel") is None else (f"{g('rel'):+.2e}" if isinstance(g("rel"), float) else _fmt(g("rel")))
        tol = "—" if g("tol") is None else (f"{g('tol'):.0e}" if isinstance(g("tol"), float) else _fmt(g("tol")))
        cells = [str(i), g("kind"), g("quantity"), _fmt(g("paper")), _fmt(g("like")), _fmt(g("ours")), rel,
                 tol, f"**{g('status')}**", g("explanation") or ""]
        lines.append("| " + " | ".join(str(c).replace("|", "\\|") for c in cells) + " |")
        counts[g("status")] = counts.get(g("status"), 0) + 1
    order = [k for k in STATUS_ORDER if k in counts] + sorted(k for k in counts if k not in STATUS_ORDER)
    lines += ["", "Summary: " + ", ".join(f"{counts[k]} {k}" for k in order) + ".", "", "## Figures", ""]
    for k, title in FIGURES:
        if f"figures.{k}" in v:
            lines.append(f"![{title}]({v[f'figures.{k}']})")
            lines.append("")
    return "\n".join(lines) + "\n"


def report_md(rows, figs, elapsed, md_path, json_path=None, command=("orchestrator/validate.py",),
              root=None) -> str:
    """Write the data file (``json_path``, default docs/data/validation.json beside docs/) and the
    Markdown rendered from it; returns the Markdown."""
    md_path = Path(md_path)
    root = Path(root) if root else Path(__file__).resolve().parents[2]
    json_path = Path(json_path) if json_path else md_path.parent / "data" / "validation.json"
    doc = study_doc(rows, figs, elapsed, md_path, command, root)
    text_json = json.dumps(doc, indent=1, ensure_ascii=False) + "\n"
    json_path.parent.mkdir(parents=True, exist_ok=True)
    json_path.write_text(text_json)
    text = render_md(json.loads(text_json))
    md_path.write_text(text)
    return text
