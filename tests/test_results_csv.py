"""orchestrator/results_csv.py, the one results.csv reader, against FMPy's reader (fmpy.util.read_csv)
and Python's float: every value read back is the double that was written."""
import math
import random
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from orchestrator.results_csv import read_columns, read_header  # noqa: E402


def _write(path, rows, header=("time", "a.x", "b.flag", "c")):
    path.write_text(",".join(header) + "\n" + "".join(",".join(r) + "\n" for r in rows))
    return path


def test_values_are_the_doubles_written_and_fmpy_reads_the_same(tmp_path):
    from fmpy.util import read_csv
    rng = random.Random(20)
    vals = [(i * 0.1, rng.uniform(-1, 1) * 10 ** rng.randint(-300, 300), i % 2 == 0, math.pi * i)
            for i in range(200)]
    p = _write(tmp_path / "results.csv", [(repr(t), repr(a), str(b), repr(c)) for t, a, b, c in vals])
    cols = read_columns(p)
    assert list(cols) == read_header(p) == ["time", "a.x", "b.flag", "c"]
    assert [float(x) for x in cols["a.x"]] == [a for _, a, _, _ in vals]          # bit for bit
    assert list(cols["b.flag"]) == [1.0 if b else 0.0 for _, _, b, _ in vals]      # Booleans as 1/0
    q = tmp_path / "no_booleans.csv"                     # fmpy.util.read_csv parses numbers only
    q.write_text("".join(",".join(c for i, c in enumerate(line.split(",")) if i != 2) + "\n"
                         for line in p.read_text().splitlines()))
    ref = read_csv(str(q))
    np.testing.assert_array_equal(cols["time"], ref["time"])
    np.testing.assert_array_equal(cols["a.x"], ref["a.x"])
    np.testing.assert_array_equal(cols["c"], ref["c"])


def test_selection_order_and_a_cut_last_line(tmp_path):
    p = _write(tmp_path / "r.csv", [("0.0", "1.5", "True", "nan"), ("0.5", "2.5", "False", "inf"),
                                    ("1.0", "3.")])                               # cut off mid-row
    cols = read_columns(p, ["c", "a.x", "c"])
    assert list(cols) == ["time", "c", "a.x"]
    assert list(cols["a.x"]) == [1.5, 2.5] and math.isnan(cols["c"][0]) and cols["c"][1] == math.inf


def test_errors_name_the_file_and_the_column(tmp_path):
    p = _write(tmp_path / "r.csv", [("0.0", "1", "True", "2")])
    with pytest.raises(KeyError, match=r"r\.csv: no column nope"):
        read_columns(p, ["nope"])
    (tmp_path / "empty.csv").write_text("")
    with pytest.raises(ValueError, match="empty file"):
        read_columns(tmp_path / "empty.csv")
    assert read_header(tmp_path / "empty.csv") == []
    hdr_only = _write(tmp_path / "h.csv", [])
    assert all(len(v) == 0 for v in read_columns(hdr_only).values())
