#!/usr/bin/env python3
"""Open a report.html (orchestrator/report_html.py) in headless Chromium and say what it did.

``python tools/report_browser.py PAGE [--png OUT] [--height PX] [--scroll-to ID]`` prints the page's
size, its first paint (``performance.getEntriesByType('paint')``), the time until its plots were drawn,
the plots and their points, the console errors and the URLs it requested; ``--png`` saves a
screenshot (docs/report.png is one).  tests/test_report_browser.py drives the browser with the same
functions.  Needs Debian's chromium and chromium-driver, and selenium (requirements.lock).

Chromium runs with its proxy set to an unreachable address, so a page that needed the network
would show it (failed requests, missing plots).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

CHROMIUM = os.environ.get("EDDYBRAKE_CHROMIUM", "/usr/bin/chromium")
CHROMEDRIVER = os.environ.get("EDDYBRAKE_CHROMEDRIVER", "/usr/bin/chromedriver")


def missing() -> str | None:
    """Why the browser cannot run here, or None."""
    for what, path in (("chromium", CHROMIUM), ("chromedriver (Debian package chromium-driver)", CHROMEDRIVER)):
        if not (Path(path).is_file() and os.access(path, os.X_OK)):
            return f"{what} not found at {path} (apt-get install chromium chromium-driver)"
    try:
        import selenium  # noqa: F401
    except ImportError:
        return "selenium is not installed (requirements.lock)"
    return None


def driver(width: int = 1400, height: int = 1800):
    """A headless Chromium WebDriver with console and DevTools performance (network) logs."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
              f"--window-size={width},{height}", "--no-first-run", "--disable-extensions",
              "--disable-background-networking", "--disable-component-update",
              "--proxy-server=http://127.0.0.1:9", "--proxy-bypass-list=<-loopback>"):
        opts.add_argument(a)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL", "performance": "ALL"})
    d = webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)
    d.set_page_load_timeout(120)
    return d


def load(d, page: str | Path, timeout: float = 120.0) -> dict:
    """Open ``page`` (a file path or a URL) and wait for its plots; what the load did."""
    d.get_log("browser")                       # drop what earlier pages logged
    d.get_log("performance")
    url = page if "://" in str(page) else Path(page).resolve().as_uri()
    t0 = time.monotonic()
    d.get(url)
    while not d.execute_script("return window.REPORT_READY === true"):
        if time.monotonic() - t0 > timeout:
            raise TimeoutError(f"{page}: the report's script did not finish in {timeout:g} s")
        time.sleep(0.05)
    ready_ms = d.execute_script("return performance.now()")
    d.execute_script("window.REPORT_DRAW_ALL && window.REPORT_DRAW_ALL()")    # the plots not yet in view
    info = d.execute_script("""
        var D = document.getElementById('report-data');
        return {
          divs: document.querySelectorAll('div.plot').length,
          plots: Array.from(document.querySelectorAll('.js-plotly-plot')).map(function(g){
            return {id: g.id, traces: g.data.length,
                    points: g.data.map(function(t){ return (t.x || []).filter(function(v){ return v !== null; }).length; }),
                    shapes: ((g.layout && g.layout.shapes) || []).map(function(s){ return {name: s.name, x: s.x0}; })};
          }),
          paint: performance.getEntriesByType('paint').map(function(e){ return [e.name, e.startTime]; }),
          drawn_ms: performance.now(),
          resources: performance.getEntriesByType('resource').map(function(e){ return e.name; }),
          xscale: D ? (JSON.parse(D.textContent).xscale || 1) : 1,
          plotly: typeof Plotly === 'undefined' ? null : Plotly.version,
        };""")
    info["ready_ms"] = ready_ms
    info["console"] = d.get_log("browser")
    info["network"] = [json.loads(e["message"])["message"] for e in d.get_log("performance")]
    info["requests"] = [m["params"]["request"]["url"] for m in info["network"]
                        if m.get("method") == "Network.requestWillBeSent"]
    return info


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("page")
    p.add_argument("--png", help="save a screenshot here")
    p.add_argument("--height", type=int, default=1800, help="window height [px] (the screenshot's)")
    p.add_argument("--scroll-to", metavar="ID", help="scroll this element to the top before the screenshot")
    p.add_argument("--palette", action="store_true", help="store the screenshot with a 256-colour palette "
                   "(about a third of the size; for docs/)")
    a = p.parse_args(argv)
    why = missing()
    if why:
        print(f"error: {why}", file=sys.stderr)
        return 2
    d = driver(height=a.height)
    try:
        info = load(d, a.page)
        if a.png:
            if a.scroll_to:
                d.execute_script("document.getElementById(arguments[0]).scrollIntoView()", a.scroll_to)
                time.sleep(0.3)
            d.save_screenshot(a.png)
            if a.palette:
                from PIL import Image
                Image.open(a.png).convert("RGB").quantize(256).save(a.png, optimize=True)
    finally:
        d.quit()
    paint = dict(info["paint"])
    size = Path(a.page).stat().st_size if "://" not in a.page else None
    print(f"{a.page}: {size / 1e6:.2f} MB" if size else a.page)
    print(f"first paint {paint.get('first-paint', float('nan')):.0f} ms, first contentful paint "
          f"{paint.get('first-contentful-paint', float('nan')):.0f} ms, page ready (plots in view drawn) at "
          f"{info['ready_ms']:.0f} ms, all plots drawn at {info['drawn_ms']:.0f} ms")
    print(f"{len(info['plots'])} plots, {sum(max(x['points'] or [0]) for x in info['plots'])} points (the longest "
          f"curve of each plot); plotly.js {info['plotly']}")
    severe = [e for e in info["console"] if e.get("level") == "SEVERE"]
    print(f"console errors: {len(severe)}" + "".join(f"\n  {e['message']}" for e in severe))
    print("requests: " + ", ".join(sorted({u.split(':', 1)[0] + ':' for u in info["requests"]})))
    if a.png:
        print(f"-> {a.png}")
    return 1 if severe else 0


if __name__ == "__main__":
    sys.exit(main())
