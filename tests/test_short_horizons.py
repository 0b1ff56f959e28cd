"""Short-horizon regression checkpoints: every case re-run over a short horizon equals the state
stored in docs/data/short_horizons.json (study ``short_horizons``, tools/study_short_horizons.py,
re-written by ``make reproduce``).

The horizons: 2 days of ariane4 and ariane5, 1 day of envisat, 3 000 s of ariane4_paper, 200 s
of sphere2d; compared: positions, velocities, attitudes and rates of the bodies, the accumulated
Delta-V and the distance at the horizon, relative tolerance ``RTOL`` = 1e-6 (a vector against its
norm; the reason for the value, and why it holds on one platform only, is at ``RTOL`` in the
study).  A physics change that moves a number
of docs/ moves these states: the test fails until ``make reproduce`` re-runs the studies behind
the docs (and this file).  Cost: ~15 s of CPU, two runs at a time.
"""
from __future__ import annotations

import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from orchestrator import docdata  # noqa: E402
from tools import study_short_horizons as sh  # noqa: E402

MESSAGE = ("the short-horizon checkpoints moved: a change of the physics or of a case moves the "
           "numbers of docs/ too; if the change is meant, run `make reproduce` (re-runs every study "
           "and rewrites docs/data/ and the tagged numbers), then commit docs/. With no change of the "
           "physics, this machine's C library differs from the one that wrote the checkpoints "
           "(the tumbling amplifies one last-place difference, docs/reproduce.md): run make reproduce here")


@pytest.fixture(scope="module")
def stored():
    try:
        rec = docdata.read_study("short_horizons")
    except docdata.DocDataError as exc:
        pytest.fail(f"{exc}: run `make reproduce ARGS='--only short_horizons'`")
    return rec["values"]


def _ref(values, cases):
    return {k: v for k, v in values.items() if k.split(".")[0] in cases}


def test_stored_horizons_are_the_studys(stored):
    for case, h in sh.HORIZONS.items():
        assert stored.get(f"horizon_s.{case}") == h, f"{case}: stored horizon differs; {MESSAGE}"
        assert stored.get(f"{case}.time_s") == h, f"{case}: stored run did not reach its horizon"
    assert stored.get("rtol") == sh.RTOL


def test_short_horizons_equal_their_checkpoints(stored, tmp_path):
    for case in sh.HORIZONS:
        assert (REPO / "ssp" / f"{case}.ssp").is_file(), f"ssp/{case}.ssp missing: run `make ssp`"
    new = sh.run_all(tmp_path)
    bad = sh.compare(new, _ref(stored, sh.HORIZONS))
    assert not bad, MESSAGE + ":\n" + "\n".join(bad)


def test_compare_sees_a_change():
    ref = {"a.target.r_tn_n.x": 7.0e6, "a.target.r_tn_n.y": 0.0, "a.target.r_tn_n.z": 0.0,
           "a.target.q_tn_w": 1.0, "a.target.q_tn_x": 0.0, "a.controller.dv_sum_m_s": 0.5}
    assert sh.compare(dict(ref), ref) == []
    moved = dict(ref, **{"a.target.r_tn_n.y": 6.9})                 # just below 1e-6 of |r|
    assert sh.compare(moved, ref) == []
    moved = dict(ref, **{"a.target.r_tn_n.y": 7.2})
    assert [b.split(":")[0] for b in sh.compare(moved, ref)] == ["a.target.r_tn_n.y"]
    moved = dict(ref, **{"a.controller.dv_sum_m_s": 0.5 * (1 + 2e-6)})
    assert [b.split(":")[0] for b in sh.compare(moved, ref)] == ["a.controller.dv_sum_m_s"]
    assert sh.compare({}, ref)[0].endswith("not computed")
