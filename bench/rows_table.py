"""The table that ``python bench/bench_coil.py`` (bench_eddy.py, bench_rigid_body.py) prints: one
row per function, its time per call beside its baseline's and the ratio (> 1: ours is faster)."""
from __future__ import annotations


def print_rows(rows: list[dict], first: str = "function") -> None:
    """``rows``: dicts with ``name``, ``us_per_call``, ``baseline``, ``baseline_us``."""
    w1 = max([len(first)] + [len(r["name"]) for r in rows])
    w2 = max([len("baseline")] + [len(r["baseline"]) for r in rows])
    print(f"{first:{w1}s} {'us/call':>9s}   {'baseline':{w2}s} {'us/call':>9s} {'ratio':>7s}")
    for r in rows:
        print(f"{r['name']:{w1}s} {r['us_per_call']:9.2f}   {r['baseline']:{w2}s} "
              f"{r['baseline_us']:9.2f} {r['baseline_us'] / r['us_per_call']:6.1f}x")


def md_table(head: list[str], rows, align: str | None = None) -> list[str]:
    """The lines of a Markdown table: the header row of ``head``, its rule (``|---|`` per column; with
    ``align``, one letter per column, ``r`` gives ``|---:|``) and one line per row of ``rows`` (each a
    list of cell strings)."""
    rule = "".join("---:|" if a == "r" else "---|" for a in (align or "l" * len(head)))
    return (["| " + " | ".join(head) + " |", "|" + rule]
            + ["| " + " | ".join(cells) + " |" for cells in rows])
