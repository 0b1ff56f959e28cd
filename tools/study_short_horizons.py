#!/usr/bin/env python3
"""Study ``short_horizons``: regression checkpoints of every case at a short horizon.

    python tools/study_short_horizons.py [--out docs/data/short_horizons.json] [--runs-dir DIR]

Runs the first 2 days of ariane4 and ariane5, 1 day of envisat, 3 000 s of ariane4_paper (before
it loses control at ~3 424 s) and 200 s of sphere2d (``orchestrator/run.py ... --stop-time T
--no-report``) and stores the state at the horizon: the last row of results.csv for the columns of
:data:`COLUMNS` (positions, velocities, attitudes, rates, the accumulated Delta-V, the distance) and
the summary's Delta-V and final |omega_t|.  tests/test_short_horizons.py re-runs the same horizons
and compares with this file (:func:`compare`), so that a change of the physics that moves a number
of docs/ fails until ``make reproduce`` has re-run the studies.  ~15 s of CPU (wall ~25 s on 2 idle
cores, runs two at a time).
"""
from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from orchestrator.docdata import write_study  # noqa: E402
from orchestrator.results_csv import read_columns, read_header  # noqa: E402

DAY = 86400
HORIZONS = {"ariane4": 2 * DAY, "ariane5": 2 * DAY, "envisat": DAY, "ariane4_paper": 3000, "sphere2d": 200}
# the state at the horizon: vectors (compared against their norm) and scalars
VECTORS = {"target.r_TN_N": "xyz", "target.v_TN_N": "xyz", "target.q_TN": "wxyz", "target.omega_TN_T": "xyz",
           "chaser.r_CN_N": "xyz", "chaser.v_CN_N": "xyz", "chaser.q_CN": "wxyz", "chaser.omega_CN_C": "xyz"}
SCALARS = ["controller.dv_sum_m_s", "controller.dv_combined_m_s", "controller.distance_m",
           "target.omega_norm_deg_s"]
SUMMARY = ["delta_v_m_s", "delta_v_combined_m_s", "omega_target_final_deg_s", "steps"]

#: Relative tolerance of the comparison (of a vector: against its norm).  On one platform the runs
#: are deterministic and the compiled and Python cores bit-identical, so the values repeat exactly
#: and 1e-6 only leaves room for nothing but a real change.  Across platforms it is NOT portable:
#: the tumbling amplifies a last-place difference enormously.  Measured on 2026-12-24: changing the
#: initial omega_x of the target by one ulp (0.10122909661567112 -> ...113 rad/s) moves, after
#: 2 days, ariane4's chaser rates by 1.8e-2, its target attitude by 6e-6 and Delta-V by 5e-6, and
#: ariane5's target attitude and rates by O(1) (a spin near the intermediate axis), its |omega| by
#: 3.6e-2 and Delta-V by 7e-4; positions and velocities by < 2e-8.  So a C library whose sin/cos/
#: exp/atan2 differ in one last place from the one that wrote the checkpoints fails this test with
#: no change of the physics: re-write the checkpoints there (make reproduce).  Any change of the
#: physics (which changes every step by far more than one ulp) fails it too.
RTOL = 1e-6


def _key(case, name):
    return f"{case}.{name}".lower()


def _column_groups(header):
    groups = []
    for base, comps in VECTORS.items():
        names = [f"{base}.{c}" if len(comps) == 3 else f"{base}_{c}" for c in comps]
        if all(n in header for n in names):
            groups.append((base, names))
    groups += [(n, [n]) for n in SCALARS if n in header]
    return groups


def run_case(case, runs_dir: Path):
    """Start one run; returns the Popen."""
    out = runs_dir / case
    argv = [sys.executable, "orchestrator/run.py", f"ssp/{case}.ssp", "--stop-time", str(HORIZONS[case]),
            "--no-report", "--quiet", "--output-dir", str(out)]
    return subprocess.Popen(argv, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def run_all(runs_dir: Path, cases=None, jobs=2) -> dict:
    """Run the horizons (``jobs`` at a time) and return {key: value} of their final states."""
    cases = list(cases or HORIZONS)
    runs_dir.mkdir(parents=True, exist_ok=True)
    pending, running = list(cases), []
    while pending or running:
        while pending and len(running) < jobs:
            c = pending.pop(0)
            running.append((c, run_case(c, runs_dir)))
        c, proc = running.pop(0)
        text, _ = proc.communicate()
        if proc.returncode != 0:
            raise RuntimeError(f"{c}: run.py exited with {proc.returncode}:\n{text[-1500:]}")
    values = {}
    for c in cases:
        values.update(final_state(c, runs_dir / c))
    return values


def final_state(case, out: Path) -> dict:
    summary = json.loads((out / "summary.json").read_text())
    csv_path = out / "results.csv"
    groups = _column_groups(read_header(csv_path))
    cols = read_columns(csv_path, [n for _, names in groups for n in names])
    v = {_key(case, "time_s"): float(cols["time"][-1])}
    for _, names in groups:
        for n in names:
            v[_key(case, n)] = float(cols[n][-1])
    for k in SUMMARY:
        if summary.get(k) is not None:
            v[_key(case, "summary." + k)] = summary[k]
    return v


def _stem(key):
    """The vector a component belongs to: 'a.r_tn_n.x' -> 'a.r_tn_n', 'a.q_tn_w' -> 'a.q_tn'; else None."""
    last = key.rsplit(".", 1)[-1]
    if last in ("x", "y", "z"):
        return key[:-2]
    if last[:2] == "q_" and last[-2:] in ("_w", "_x", "_y", "_z"):
        return key[:-2]
    return None


def compare(new: dict, ref: dict, rtol: float = RTOL) -> list[str]:
    """The differences beyond ``rtol`` between ``new`` and the stored ``ref`` (a vector's components
    against the vector's norm, a scalar against itself), and the keys of ``ref`` that ``new`` lacks."""
    norms = {}
    for k, b in ref.items():
        if _stem(k) is not None:
            norms[_stem(k)] = norms.get(_stem(k), 0.0) + b * b
    bad = []
    for k, b in ref.items():
        if k not in new:
            bad.append(f"{k}: not computed")
            continue
        a = new[k]
        if isinstance(a, str) or isinstance(b, str):
            if a != b:
                bad.append(f"{k}: {a!r} != stored {b!r}")
            continue
        scale = math.sqrt(norms[_stem(k)]) if _stem(k) is not None else abs(b)
        err = abs(a - b) / scale if scale > 0 else abs(a - b)
        if err > rtol:
            bad.append(f"{k}: {a!r} vs stored {b!r} (relative {err:.2e} > {rtol:g})")
    return bad


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=str(REPO / "docs" / "data" / "short_horizons.json"))
    ap.add_argument("--runs-dir", default=None, help="where the runs go (default: a temporary folder)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="short_horizons_") as tmp:
        runs = Path(args.runs_dir) if args.runs_dir else Path(tmp)
        values = run_all(runs)
    values["rtol"] = RTOL
    for c, h in HORIZONS.items():
        values[f"horizon_s.{c}"] = h
    wall = time.perf_counter() - t0
    out = write_study("short_horizons", ["tools/study_short_horizons.py"],
                      "final states of every case at a short horizon (2 d ariane4/ariane5, 1 d envisat, "
                      "3000 s ariane4_paper, 200 s sphere2d), the references of tests/test_short_horizons.py; "
                      "~25 s", values, wall, path=Path(args.out))
    print(f"short_horizons: wrote {out} in {wall:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
