"""The one reader of a results.csv (the master's recording, run.py --output-dir DIR).

Format (written by orchestrator/recorder.py; FMPy's ``fmpy.util.read_csv`` reads it too when it
holds no Booleans): one header row of variable names, ``time`` first, then one row per output
point, values as Python ``repr`` (Booleans ``True``/``False``).  Rows whose length is not the
header's (a run cut off while writing its last line) are skipped.  Values are parsed correctly
rounded (numpy's string cast, as Python's ``float``), so a column read here equals, double for
double, what the master recorded (tests/test_results_csv.py).

Used by plots.py, report_html.py (the run report), nonlinear2d.py, validation/, the sweep and tools/envisat_report.py.
"""
from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

_BOOL = {"True": 1.0, "False": 0.0, "true": 1.0, "false": 0.0}


def read_header(path: str | Path) -> list[str]:
    """The column names of a results.csv (empty list for an empty file)."""
    with open(path, newline="") as f:
        return next(csv.reader(f), [])


def _value(s: str) -> float:
    b = _BOOL.get(s)
    return b if b is not None else float(s)


def read_columns(path: str | Path, names=None) -> dict[str, np.ndarray]:
    """Columns of a results.csv as float arrays (Booleans as 1.0/0.0), keyed by name.

    ``names=None`` reads every column, in the file's order; otherwise ``time`` and ``names`` (in
    that order, duplicates dropped).  A name that is not in the header raises ``KeyError`` naming
    the file and the missing columns; a file without a header row raises ``ValueError``.
    """
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader, None)
        if header is None:
            raise ValueError(f"{path}: empty file (no header row)")
        if names is None:
            want = list(header)
        else:
            want = list(dict.fromkeys(("time",) + tuple(names)))
            missing = [n for n in want if n not in header]
            if missing:
                raise KeyError(f"{path}: no column {', '.join(missing)} (has {len(header)} columns)")
        idx = [header.index(n) for n in want]
        n = len(header)
        rows = [[r[i] for i in idx] for r in reader if len(r) == n]
    if not rows:
        data = np.zeros((0, len(want)))
    else:
        try:
            data = np.array(rows, dtype=float)
        except ValueError:
            data = np.array([[_value(s) for s in r] for r in rows], dtype=float)
    return {name: data[:, j] for j, name in enumerate(want)}
