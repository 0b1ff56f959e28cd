"""The writer of docs/validation.md: the table of rows, the status summary and the figures."""
from __future__ import annotations

from pathlib import Path


def _fmt(x):
    if x is None:
        return "—"
    if isinstance(x, complex):
        return f"{x.real:.4g} {'+' if x.imag >= 0 else '−'} {abs(x.imag):.4g}i"
    if isinstance(x, float):
        return f"{x:.5g}"
    return str(x)


def report_md(rows, figs, elapsed, md_path) -> str:
    md_path = Path(md_path)
    lines = ["# Validation against the papers and the 2D models", "",
             "Written by `python orchestrator/validate.py` (also `make validate`); do not edit by hand. "
             f"Run time {elapsed:.0f} s.", "",
             "Reference models: `orchestrator/linear2d.py` (seed 000 eqs 67–68), "
             "`orchestrator/nonlinear2d.py` (eqs 54–57 with 77–83), `orchestrator/sampled.py` (the "
             "loops as the co-simulation runs them: step h, hold, delay). Tests: "
             "`tests/test_linear2d.py`, `tests/test_validation.py`, with the same tolerances.", "",
             "Status: **pass** within the tolerance; **fail** outside it, with the reason; **trend** "
             "the paper gives only a figure and its qualitative claim holds; **not run** the long case "
             "run is absent.", "",
             "| # | quantity | paper | ours | rel. diff | tol | status | explanation |",
             "|---|---|---|---|---|---|---|---|"]
    for i, r in enumerate(rows, 1):
        rel = "—" if r["rel"] is None else f"{r['rel']:+.2e}"
        tol = "—" if r["tol"] is None else f"{r['tol']:.0e}"
        cells = [str(i), r["quantity"], _fmt(r["paper"]), _fmt(r["ours"]), rel, tol,
                 f"**{r['status']}**", r["explanation"]]
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    counts = {}
    for r in rows:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    lines += ["", "Summary: " + ", ".join(f"{v} {k}" for k, v in sorted(counts.items())) + ".", "",
              "## Figures", ""]
    for k, title in (("roots", "Roots of |Δ(s)| for the sphere example"),
                     ("traj", "sphere2d: 3D co-simulation vs the 2D nonlinear model"),
                     ("pert", "sphere2d: small perturbations and their fits"),
                     ("grid", "Stability grid: co-simulated envelopes"),
                     ("fig1", "Figure 1 analogue"), ("fig16", "Figures 16 and 17 analogues")):
        if k in figs:
            rel = Path(figs[k]).resolve().relative_to(md_path.parent.resolve())
            lines.append(f"![{title}]({rel.as_posix()})")
            lines.append("")
    text = "\n".join(lines) + "\n"
    md_path.write_text(text)
    return text
