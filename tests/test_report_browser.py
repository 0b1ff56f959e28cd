"""The HTML reports (issue 21) opened in a real browser: headless Chromium driven by Selenium.

Pages: the report.html of a short ariane4 run, of two failed runs (an FMU that returns discard in
the misbehave fixture system of tests/test_orchestrator_failures.py, and an ariane4 run stopped by
a failure condition), and of a small sweep with one erroring parameter value.  Truth: the page's
own contract: it loads with no JavaScript error (no SEVERE entry in the browser's console log),
every plot area holds a plotly graph with data, a failure is marked on every time history at the
failure's time, and the page makes no network request (Chromium runs with its proxy set to an
unreachable address, and every request it logs through the DevTools Network domain, the page's own
included, is file: or data:).  Screenshots go to the test's temporary folder.

The browser is driven by tools/report_browser.py (Selenium).  Needs Debian's ``chromium`` and
``chromium-driver`` (.ci/run installs them); skipped when they are missing, except under CI, where
that fails.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.fixtures.ssp_cases import REPO, RUN_PY
from tools.report_browser import driver, load, missing

ARIANE4 = REPO / "ssp" / "ariane4.ssp"
SWEEP = REPO / "orchestrator" / "sweep.py"
#: the issue's bound for first paint (ms)
FIRST_PAINT_MS = 3000


def _need(path: Path):
    if not path.is_file():
        if os.environ.get("CI"):
            pytest.fail(f"{path} missing: run make ssp")
        pytest.skip(f"{path} missing: run make ssp")


@pytest.fixture(scope="module")
def browser():
    why = missing()
    if why:
        if os.environ.get("CI"):
            pytest.fail(f"CI: {why}")
        pytest.skip(why)
    d = driver()
    yield d
    d.quit()


def _run(*args, timeout=300):
    return subprocess.run([sys.executable, *map(str, args)], capture_output=True, text=True, timeout=timeout,
                          cwd=REPO)


@pytest.fixture(scope="module")
def pages(tmp_path_factory):
    """{name: report.html} of the runs and the sweep."""
    _need(ARIANE4)
    tmp = tmp_path_factory.mktemp("reports")
    out = {}
    r = _run(RUN_PY, ARIANE4, "--stop-time", 1200, "--output-interval", 10, "--quiet", "--no-plots",
             "--warn-if", "controller.distance_m > 10.0005", "--output-dir", tmp / "short")
    assert r.returncode == 0, r.stderr
    out["short"] = tmp / "short" / "report.html"
    r = _run(RUN_PY, ARIANE4, "--stop-time", 1200, "--output-interval", 10, "--quiet", "--no-plots",
             "--fail-if", "target.omega_norm_deg_s < 10.02", "--output-dir", tmp / "lost")
    assert r.returncode == 3, r.stderr
    out["lost_control"] = tmp / "lost" / "report.html"
    from tests.fixtures.ssp_cases import build_fixture_fmus
    from tests.test_orchestrator_failures import system
    from tools.fmu_build import build_fmu
    fmus = build_fixture_fmus(tmp / "fmus")
    build_fmu(REPO / "tests" / "fixtures" / "orch_misbehave.py", fmus)
    folder = system(tmp / "sys", fmus, t_discard=0.55, t_warn=0.25)
    r = _run(RUN_PY, folder, "--quiet", "--no-plots", "--warn-if", "bad.y > 0.3", "--output-dir", tmp / "failed")
    assert r.returncode == 1, r.stderr
    out["fmu_failure"] = tmp / "failed" / "report.html"
    r = _run(SWEEP, "grid", "--serial", "--quiet", "--stop-time", 200, "--param", "controller.tau_m1=5,80",
             "--param", "controller.chi_cm=0.01,5", "--out", tmp / "sweep", "--runs-dir", tmp / "runs")
    assert r.returncode == 0, r.stderr
    r = _run(SWEEP, "report", tmp / "sweep")
    assert r.returncode == 0, r.stderr
    out["sweep"] = tmp / "sweep" / "report.html"
    for p in out.values():
        assert p.is_file(), p
    return out


def _open(d, page: Path) -> dict:
    return load(d, page, timeout=60)


NAMES = ("short", "lost_control", "fmu_failure", "sweep")


@pytest.mark.parametrize("name", NAMES)
def test_page_loads_without_errors_and_every_plot_holds_data(browser, pages, name, tmp_path):
    info = _open(browser, pages[name])
    severe = [e for e in info["console"] if e.get("level") == "SEVERE"]
    assert severe == [], severe
    assert info["plotly"], "plotly.js did not load"
    assert info["divs"] > 0 and len(info["plots"]) == info["divs"], info
    for p in info["plots"]:
        assert p["traces"] > 0 and max(p["points"]) > 0, p
    shot = tmp_path / f"{name}.png"
    browser.save_screenshot(str(shot))
    assert shot.stat().st_size > 10_000
    paint = dict(info["paint"])
    print(f"{name}: {pages[name].stat().st_size / 1e6:.2f} MB, {len(info['plots'])} plots, first paint "
          f"{paint.get('first-paint')} ms, screenshot {shot}")
    assert paint.get("first-paint") is not None and paint["first-paint"] < FIRST_PAINT_MS, info["paint"]


@pytest.mark.parametrize("name", NAMES)
def test_page_makes_no_network_request(browser, pages, name):
    info = _open(browser, pages[name])
    urls = info["requests"]
    assert any(u.startswith("file:") for u in urls), urls       # the log did record the page itself
    assert all(u.split(":", 1)[0] in ("file", "data", "about", "blob") for u in urls), urls
    assert all(u.split(":", 1)[0] in ("file", "data", "blob") for u in info["resources"]), info["resources"]
    failed = [m for m in info["network"] if m.get("method") == "Network.loadingFailed"]
    assert failed == [], failed


@pytest.mark.parametrize("name", ["fmu_failure", "lost_control"])
def test_the_failure_is_marked_on_every_time_history(browser, pages, name):
    summary = json.loads((pages[name].parent / "summary.json").read_text())
    t_fail = (summary.get("failure") or {}).get("time_s", summary.get("stop_condition_time_s"))
    assert t_fail is not None
    info = _open(browser, pages[name])
    for p in info["plots"]:
        xs = [s["x"] * info["xscale"] for s in p["shapes"] if s["name"] == "failure"]   # [s]
        assert xs and min(abs(x - t_fail) for x in xs) < 1e-9 * max(1.0, t_fail), p
    text = browser.find_element("tag name", "body").text
    if summary.get("failure"):
        f = summary["failure"]
        box = browser.find_element("id", "failure").text
        for v in (f["component"], f["function"], f["status"], f["message"]):
            assert v in box, (v, box)
    assert summary["stop_reason"] in text


def test_sweep_table_sorts_and_links_to_each_runs_report(browser, pages):
    page = pages["sweep"]
    info = _open(browser, page)
    assert not [e for e in info["console"] if e.get("level") == "SEVERE"]
    heads = browser.find_elements("css selector", "table.sortable th")
    col = [h.text for h in heads].index(next(h.text for h in heads if h.text.startswith("ΔV eq 42")))
    heads[col].click()
    values = browser.execute_script(
        "var c = arguments[0]; return Array.from(document.querySelectorAll('table.sortable tbody tr'))"
        ".map(function(r){ return r.cells[c].dataset.v; });", col)
    nums = [float(v) for v in values if v is not None]
    assert len(nums) == 2 and nums == sorted(nums)
    assert values[len(nums):] == [None] * (len(values) - len(nums))   # runs without a ΔV last
    body = browser.find_element("tag name", "body").text
    assert body.count("chi_cm must be in [0, 0.57735]") >= 2        # the two erroring runs, with the reason
    links = [a.get_attribute("href") for a in browser.find_elements("css selector", "table.sortable a")]
    assert len(links) == 4
    for url in links:                              # each run's page, with the shared plotly.js beside the runs
        run = _open(browser, url)
        assert not [e for e in run["console"] if e.get("level") == "SEVERE"], url
        assert run["plotly"] and all(max(p["points"]) > 0 for p in run["plots"]), url
        assert all(u.split(":", 1)[0] in ("file", "data") for u in run["requests"]), run["requests"]
