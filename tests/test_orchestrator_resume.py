"""Checkpoint and resume of ``orchestrator/run.py`` (issue 10), run as a user runs it.

Truth: an uninterrupted run of the same SSP with the same seed.  A run with ``--checkpoint-every``
is killed with SIGKILL (``kill -9``: no handler, no flush) in the middle, ``--resume`` continues
it, and its ``results.csv`` must be byte-identical to the uninterrupted one and its summary equal
except for wall-clock fields.  The Ariane-4 case exercises every kind of FMU state: both bodies'
integrators, the controller's 2 s delay line and its seeded random generator (chi_cm = 0.01,
recorded as controller.chi_1..5).
"""
from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from fmpy.util import read_csv

from tests.fixtures.ssp_cases import REPO, RUN_PY

ARIANE4 = REPO / "ssp" / "ariane4.ssp"
STOP, EVERY = 3000, 500
WALL_KEYS = ("wall_time_s", "real_time_factor", "us_per_step", "resumed_at_s")

pytestmark = pytest.mark.skipif(not ARIANE4.is_file(), reason="ssp/ariane4.ssp not built (make ssp)")


def run(*args, timeout=120):
    return subprocess.run([sys.executable, str(RUN_PY), *map(str, args)], capture_output=True, text=True,
                          timeout=timeout)


def summary_of(out):
    return json.loads((out / "summary.json").read_text())


def without_wall_clock(summary):
    return {k: v for k, v in summary.items() if k not in WALL_KEYS}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The uninterrupted run (no checkpoints)."""
    out = tmp_path_factory.mktemp("reference")
    r = run(ARIANE4, "--stop-time", STOP, "--quiet", "--no-plots", "--output-dir", out)
    assert r.returncode == 0, r.stderr
    return out


def start_and_kill(out: Path, kill_after_s: float, extra=()) -> dict:
    """Start a checkpointed run, SIGKILL it once a checkpoint at >= kill_after_s is on disk;
    return that checkpoint (as read while the run was writing new ones)."""
    proc = subprocess.Popen([sys.executable, str(RUN_PY), str(ARIANE4), "--stop-time", str(STOP),
                             "--checkpoint-every", str(EVERY), "--quiet", "--no-plots", "--output-dir", str(out),
                             *extra], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    path, seen, ck = out / "checkpoint.json", set(), None
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and proc.poll() is None:
            if path.is_file():
                ck = json.loads(path.read_bytes())   # atomic replace: never a half-written file
                seen.add(ck["master"]["time"])
                if ck["master"]["time"] >= kill_after_s:
                    os.kill(proc.pid, signal.SIGKILL)
                    break
            time.sleep(0.002)
        proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == -signal.SIGKILL, f"the run was not killed mid-run (exit {proc.returncode})"
    assert ck is not None and seen <= {float(t) for t in range(EVERY, STOP, EVERY)}
    assert not (out / "summary.json").exists()          # a killed run writes no summary
    return ck


def test_kill_9_then_resume_is_byte_identical(reference, tmp_path):
    out = tmp_path / "run"
    ck = start_and_kill(out, 1000.0)
    assert ck["master"]["steps"] == ck["master"]["time"] >= 1000
    assert ck["recorder"]["bytes"] <= (out / "results.csv").stat().st_size
    # a half-written row after the checkpoint (what a kill can leave): the resume cuts it off
    with open(out / "results.csv", "ab") as f:
        f.write(b"1234.0,0.5,1e-")
    r = run("--resume", out)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith(f"stop time {STOP} s reached; {STOP} steps")
    assert (out / "results.csv").read_bytes() == (reference / "results.csv").read_bytes()
    resumed, ref = summary_of(out), summary_of(reference)
    assert without_wall_clock(resumed) == without_wall_clock(ref)
    assert resumed["resumed_at_s"] == [ck["master"]["time"]]
    assert not (out / "checkpoint.json").exists()      # the run has ended: no checkpoint left
    # the random inaccuracies really are in the state: they vary along the run
    data = read_csv(reference / "results.csv")
    after = data["time"] > ck["master"]["time"]
    for i in range(1, 6):
        assert len(set(data[f"controller.chi_{i}"][after])) > 10
    # resuming a finished run says so
    r = run("--resume", out)
    assert r.returncode == 2 and "no checkpoint: the run in" in r.stderr and "has ended (stop time" in r.stderr


def test_resume_twice_after_two_kills(reference, tmp_path):
    """Killed at >= 500 s, resumed, killed again at >= 2000 s, resumed: still identical."""
    out = tmp_path / "run"
    start_and_kill(out, 500.0)
    proc = subprocess.Popen([sys.executable, str(RUN_PY), "--resume", str(out), "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and proc.poll() is None:
            p = out / "checkpoint.json"
            if p.is_file() and json.loads(p.read_bytes())["master"]["time"] >= 2000:
                os.kill(proc.pid, signal.SIGKILL)
                break
            time.sleep(0.002)
        proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == -signal.SIGKILL
    r = run("--resume", out)
    assert r.returncode == 0, r.stderr
    assert (out / "results.csv").read_bytes() == (reference / "results.csv").read_bytes()
    s = summary_of(out)
    assert without_wall_clock(s) == without_wall_clock(summary_of(reference))
    assert len(s["resumed_at_s"]) == 2 and s["resumed_at_s"][1] >= 2000


def test_sigint_keeps_a_checkpoint_and_resume_completes_identically(reference, tmp_path):
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, str(RUN_PY), str(ARIANE4), "--stop-time", str(STOP),
                             "--checkpoint-every", str(EVERY), "--quiet", "--no-plots", "--output-dir", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not (out / "checkpoint.json").is_file():
            time.sleep(0.002)
        proc.send_signal(signal.SIGINT)                 # at some step after 500 s, not a checkpoint step
        stdout, stderr = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 130, stderr
    assert stdout.startswith("interrupted by the user") and f"--resume {out}" in stdout
    s = summary_of(out)
    assert s["stop_reason"] == "interrupted by the user" and s["checkpoint"] == str(out / "checkpoint.json")
    ck = json.loads((out / "checkpoint.json").read_bytes())
    assert ck["master"]["steps"] == s["steps"]           # saved at the interrupted step
    r = run("--resume", out, "--no-plots")
    assert r.returncode == 0, r.stderr
    assert (out / "results.csv").read_bytes() == (reference / "results.csv").read_bytes()
    assert without_wall_clock(summary_of(out)) == without_wall_clock(summary_of(reference))


@pytest.fixture(scope="module")
def killed(tmp_path_factory):
    """A killed run's folder, copied by the tests that damage it."""
    out = tmp_path_factory.mktemp("killed") / "run"
    start_and_kill(out, 500.0)
    return out


def damaged(killed, tmp_path, edit) -> Path:
    out = tmp_path / "run"
    shutil.copytree(killed, out)
    edit(out)
    return out


def _edit_checkpoint(change):
    def edit(out):
        ck = json.loads((out / "checkpoint.json").read_bytes())
        change(ck)
        (out / "checkpoint.json").write_text(json.dumps(ck))
    return edit


BAD_RESUMES = {
    "changed SSP": (_edit_checkpoint(lambda ck: ck.update(ssp_sha256="0" * 64)),
                    "has changed since the checkpoint was written"),
    "edited results": (lambda out: (out / "results.csv").write_bytes(
        (out / "results.csv").read_bytes().replace(b"\n0.0,", b"\n0.5,", 1)),
        "differ from those at the checkpoint"),
    "cut results": (lambda out: os.truncate(out / "results.csv", 100), "shorter than the"),
    "garbage checkpoint": (lambda out: (out / "checkpoint.json").write_bytes(b"{\"format\": "),
                           "cannot read the checkpoint"),
    "other version": (_edit_checkpoint(lambda ck: ck.update(version=99)), "checkpoint version 99 is not supported"),
    "missing part": (_edit_checkpoint(lambda ck: ck.pop("master")), "damaged checkpoint: no master"),
    "wrong FMU state": (_edit_checkpoint(lambda ck: ck["master"]["outputs"]["target"]["names"].reverse()),
                        "does not fit this system"),
}


@pytest.mark.parametrize("name", list(BAD_RESUMES))
def test_bad_resume_gives_one_line_and_keeps_the_checkpoint(killed, tmp_path, name):
    edit, expected = BAD_RESUMES[name]
    out = damaged(killed, tmp_path, edit)
    before = (out / "checkpoint.json").read_bytes()
    r = run("--resume", out)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and expected in lines[0], r.stderr
    assert (out / "checkpoint.json").read_bytes() == before


def test_resume_refuses_other_options_and_missing_checkpoints(killed, tmp_path):
    for args, expected in (
            (["--resume", killed, "--step", "2"], "--step cannot be given with it"),
            (["--resume", killed, str(ARIANE4)], "the SSP argument cannot be given with it"),
            (["--resume", tmp_path / "nothing"], "no such folder"),
            (["--resume", tmp_path], "no checkpoint (start runs with --checkpoint-every S"),
            ([ARIANE4, "--checkpoint-every", "0.5", "--output-dir", tmp_path / "o"],
             "--checkpoint-every 0.5 s is not a whole number of steps of 1.0 s"),
            ([ARIANE4, "--checkpoint-every", "-1", "--output-dir", tmp_path / "o"], "--checkpoint-every must be > 0 s"),
            ([], "no SSP given")):
        r = run(*args)
        assert r.returncode == 2, (args, r.stderr)
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and expected in lines[0], (args, r.stderr)


def test_a_checkpoint_naming_the_removed_parallel_option_resumes_identically(reference, killed, tmp_path):
    """A checkpoint written when ``--parallel`` existed stores it among its options: it is dropped
    (it said how the run stepped, not what it computed), and ``--parallel`` given with ``--resume``
    is ignored with the one-line note of run.parse_args."""
    out = damaged(killed, tmp_path, _edit_checkpoint(lambda ck: ck["args"].update(parallel="on")))
    r = run("--resume", out, "--parallel", "on")
    assert r.returncode == 0, r.stderr
    assert r.stderr.startswith("note: --parallel on ignored") and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert (out / "results.csv").read_bytes() == (reference / "results.csv").read_bytes()
    assert without_wall_clock(summary_of(out)) == without_wall_clock(summary_of(reference))


def test_a_new_run_in_the_folder_removes_an_old_checkpoint(killed, tmp_path):
    out = tmp_path / "run"
    shutil.copytree(killed, out)
    r = run(ARIANE4, "--stop-time", 10, "--quiet", "--no-plots", "--output-dir", out)
    assert r.returncode == 0, r.stderr
    assert not (out / "checkpoint.json").exists()
    assert summary_of(out)["steps"] == 10
