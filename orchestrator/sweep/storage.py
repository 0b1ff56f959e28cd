"""The sweep's table: results.csv (and results.parquet with pyarrow), read back with numbers."""
from __future__ import annotations

import csv
import os
from pathlib import Path

from .base import OUTCOMES, UsageError


def write_table(rows: list[dict], params: list[str], out: Path) -> list[str]:
    """results.csv (and results.parquet with pyarrow) of ``rows``; returns the column names."""
    extra = sorted({k for r in rows for k in r} - set(params) - set(OUTCOMES) - {"index", "run_id"})
    cols = ["index", "run_id", *params, *OUTCOMES, *extra]
    out.mkdir(parents=True, exist_ok=True)
    tmp = out / "results.csv.tmp"
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in cols})
    os.replace(tmp, out / "results.csv")
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        pass
    else:
        data = {c: [None if r.get(c) in (None, "") else r.get(c) for r in rows] for c in cols}
        for c, vals in data.items():       # mixed types (numbers and text) go as text
            kinds = {type(v) for v in vals if v is not None}
            if len(kinds - {int, float}) and len(kinds) > 1:
                data[c] = [None if v is None else str(v) for v in vals]
        pq.write_table(pa.table(data), out / "results.parquet")
    return cols


def read_table(path: Path) -> list[dict]:
    """Rows of a results.csv with numbers converted back."""
    def conv(v):
        if v == "":
            return None
        if v in ("True", "False"):
            return v == "True"
        try:
            f = float(v)
            return int(v) if v.lstrip("-").isdigit() else f
        except ValueError:
            return v
    with open(path, newline="") as f:
        return [{k: conv(v) for k, v in r.items()} for r in csv.DictReader(f)]


def table_params(path: Path, command: str) -> list[str]:
    """The parameter columns of a sweep table (between ``run_id`` and ``status``); UsageError
    naming ``command`` if the file is not a sweep table."""
    from orchestrator.results_csv import read_header
    header = read_header(path)
    if "status" not in header or "run_id" not in header:
        raise UsageError(f"{command}: {path} is not a sweep table (no run_id/status columns)")
    return header[header.index("run_id") + 1:header.index("status")]
