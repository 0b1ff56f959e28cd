"""orchestrator/report_html.py without a browser (issue 21): the reduction of time histories for
the page, what the page embeds, its size for a run as long as the full ariane4 case, and that
writing it changes neither results.csv nor summary.json.

Truths: the reduction against its definition evaluated row by row (numpy on each bin's rows), and
the byte-for-byte results of the same run with ``--no-report``.
"""
from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from orchestrator import report_html as rh
from tests.fixtures.ssp_cases import REPO, RUN_PY

ARIANE4 = REPO / "ssp" / "ariane4.ssp"
VOLATILE = {"wall_time_s", "real_time_factor", "us_per_step"}


def test_reduction_is_mean_min_max_of_consecutive_rows_and_raw_near_events():
    rng = np.random.default_rng(7)
    n = 50_000
    t = np.arange(n) * 60.0
    y = np.sin(t / 5400.0 * 2 * np.pi) + 0.1 * rng.standard_normal(n)
    y[1234] = np.nan                                       # a gap: ignored by mean, min and max
    events = [t[20_000] + 30.0, t[100]]
    x, red, band = rh.reduce_series(t, {"y": y}, events, n_bins=500, window_rows=40)
    mean, lo, hi = red["y"]
    assert band and len(x) <= 500 + 2 * (2 * 40 + 1) + 40 + 10
    # rebuild every bin from the times: raw rows first, then the bins between them
    raw = np.zeros(n, bool)
    for i in (20_001, 100, n - 1):                         # searchsorted: the first row at or after the event
        raw[max(0, i - 40):i + 41] = True
    raw_idx = np.flatnonzero(raw)
    assert np.all(np.isin(t[raw_idx], x))                  # full resolution there ...
    j = np.searchsorted(x, t[raw_idx])
    np.testing.assert_array_equal(mean[j], y[raw_idx])     # ... with the rows' own values
    np.testing.assert_array_equal(lo[j], y[raw_idx])
    others = np.flatnonzero(~raw)
    size = math.ceil(len(others) / 500)
    checked = 0
    for run in np.split(others, np.flatnonzero(np.diff(others) > 1) + 1):
        for k in range(0, len(run), size):
            rows = run[k:k + size]
            tm = t[rows].mean()
            i = int(np.argmin(np.abs(x - tm)))
            assert x[i] == pytest.approx(tm, rel=1e-12)
            assert mean[i] == pytest.approx(np.nanmean(y[rows]), rel=1e-12)
            assert lo[i] == np.nanmin(y[rows]) and hi[i] == np.nanmax(y[rows])
            checked += 1
    assert checked + len(raw_idx) == len(x)


def test_short_series_are_kept_whole_without_a_band():
    t = np.linspace(0, 10, 101)
    x, red, band = rh.reduce_series(t, {"a": t ** 2}, [5.0])
    assert not band
    np.testing.assert_array_equal(x, t)
    np.testing.assert_array_equal(red["a"][0], t ** 2)


def test_numbers_keep_the_digits_that_resolve_their_range():
    a = 7078.137 + 0.02 * np.sin(np.linspace(0, 6, 50))     # a semimajor axis in km: 6 digits are not enough
    text = rh._Num(a).text
    back = np.array(json.loads(text))
    assert np.max(np.abs(back - a)) < 1e-4 * np.ptp(a)
    assert rh._Num([1.0, float("nan"), float("inf")]).text == "[1,null,null]"


def _long_csv(path, n_rows):
    """A results.csv with the columns of the ariane4 figures, n_rows rows 60 s apart."""
    t = np.arange(n_rows) * 60.0
    cols = sorted({c for f in rh.FIGURES for k, _ in f[3] for c in rh._columns_of(k)})
    w = 2 * np.pi / 5900.0
    data = [t] + [np.cos(w * t + i) * (1 + 1e-7 * t) + 7e3 * (c.endswith("a_m")) for i, c in enumerate(cols)]
    np.savetxt(path, np.column_stack(data), delimiter=",", fmt="%.17g", header=",".join(["time"] + cols),
               comments="")
    return t


def test_page_of_a_run_as_long_as_the_full_ariane4_case_is_below_10_mb(tmp_path):
    """170 000 rows (10^7 s at 60 s, the full case's recording), a warning, a lost control at the end."""
    t = _long_csv(tmp_path / "results.csv", 170_000)
    summary = {"system": "long", "ssp": "synthetic", "algorithm": "gauss-seidel", "step_s": 1.0,
               "stop_time_s": 1.1e7, "stop_reason": "pointing angle > 30 deg (lost pointing control)",
               "stop_kind": "failure", "stop_condition_time_s": float(t[-1]), "time_to_threshold_s": None,
               "warnings": [{"expr": "x > 1", "reason": "x > 1", "time_s": float(t[50_000])},
                            {"expr": "y > 1", "reason": "y > 1", "time_s": float(t[90_000])}],
               "sim_time_s": float(t[-1]), "steps": int(t[-1]), "wall_time_s": 800.0}
    page = rh.write_run_report(tmp_path, summary)
    size = page.stat().st_size
    print(f"report.html of 170000 rows: {size / 1e6:.2f} MB")
    assert size < 10e6
    text = page.read_text()
    assert text.count("/* plotly.js ") == 1 and "<script src=" not in text
    data = json.loads(text.split('id="report-data">', 1)[1].split("</script>", 1)[0].replace("<\\/", "</"))
    assert data["rows"] == 170_000 and data["band"] and data["points"] < 3000
    assert [e["kind"] for e in data["events"]] == ["failure", "warning", "warning"]


def test_sweep_runs_share_one_plotly_file(tmp_path):
    (tmp_path / "run").mkdir()
    _long_csv(tmp_path / "run" / "results.csv", 100)
    page = rh.write_run_report(tmp_path / "run", {"system": "s", "stop_reason": "stop time 1 s reached",
                                                  "algorithm": "jacobi", "step_s": 1.0},
                               js_file=tmp_path / "plotly.min.js")
    text = page.read_text()
    assert '<script src="../plotly.min.js"></script>' in text and "/* plotly.js " not in text
    assert (tmp_path / "plotly.min.js").read_text().startswith("/* plotly.js ")
    assert page.stat().st_size < 200_000


@pytest.mark.skipif(not ARIANE4.is_file(), reason="make ssp not run")
def test_the_report_changes_neither_results_csv_nor_summary_json(tmp_path):
    def run(out, *extra):
        r = subprocess.run([sys.executable, str(RUN_PY), str(ARIANE4), "--stop-time", "300", "--quiet",
                            "--no-plots", "--set", "controller.tau_m1=25",
                            "--output-dir", str(out), *extra], capture_output=True, text=True, timeout=300)
        assert r.returncode == 0 and r.stderr == "", r.stderr
        return json.loads((out / "summary.json").read_text())
    s1 = run(tmp_path / "a")
    s2 = run(tmp_path / "b", "--no-report")
    assert (tmp_path / "a" / "results.csv").read_bytes() == (tmp_path / "b" / "results.csv").read_bytes()
    assert {k: v for k, v in s1.items() if k not in VOLATILE} == {k: v for k, v in s2.items() if k not in VOLATILE}
    assert s1.keys() == s2.keys()
    assert not (tmp_path / "b" / "report.html").exists()
    text = (tmp_path / "a" / "report.html").read_text()
    # the override and a parameter of the case's .ssv, each with its unit and where it came from
    assert ('<td class="override">controller.tau_m1</td><td class="override">25.0</td>'
            '<td class="override">s</td>') in text and "--set controller.tau_m1=25" in text
    assert "<td>controller.tau_m2</td><td>12.0</td><td>s</td><td>s</td><td>resources/controller.ssv" in text
    assert "PythonFMU" in text and "PdController" in text             # the FMUs and their generation tool
