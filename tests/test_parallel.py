"""Parallel Gauss-Seidel stepping: components of one level in worker processes
(orchestrator/remote.py, ``Master(parallel=...)``, ``run.py --parallel``).

Truth: the serial schedule of the same master (``parallel=False``), which the rest of the suite
checks against independent references.  Running a component in another process changes nothing
but where its floating-point operations run, so every result must be equal bit for bit:
results.csv byte for byte, every recorded value, the FMU states, and the failures (the same
one-line error, the same summary).  Also: the worker's end (killed worker, killed master,
Ctrl-C to the whole process group) and the machines where parallel stepping is refused.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from orchestrator import remote
from orchestrator.master import FMUError, Master
from orchestrator.ssp import load
from tests.fixtures.ssp_cases import FIXTURES, REPO, RUN_PY, build_fixture_fmus
from tests.test_orchestrator_failures import SSD as CHAIN_SSD
from tests.test_orchestrator_failures import system as failure_system
from tests.test_orchestrator_resume import STOP, start_and_kill, summary_of, without_wall_clock

ARIANE4 = REPO / "ssp" / "ariane4.ssp"
pytestmark = [
    pytest.mark.skipif(not ARIANE4.is_file(), reason="ssp/ariane4.ssp not built (make ssp)"),
    pytest.mark.skipif(not remote.supported(need_cpus=False), reason="parallel stepping needs x86-64"),
]


def run(*args, timeout=120):
    return subprocess.run([sys.executable, str(RUN_PY), *map(str, args)], capture_output=True, text=True,
                          timeout=timeout)


def ariane4_master(parallel, **kw) -> Master:
    m = Master(load(ARIANE4), step_size=1.0, parallel=parallel, **kw)
    m.initialize()
    return m


# --- the schedule ---------------------------------------------------------------------------------

def test_levels_and_the_component_put_in_a_worker():
    m = Master(load(ARIANE4), step_size=1.0, parallel=True)
    m.order = m._step_order()
    assert m.order == ["controller", "target", "chaser"]
    # the controller and the target read only values at t; the chaser reads both at t + h
    assert m.levels() == [["controller", "target"], ["chaser"]]
    assert m._choose_remote() == ["target"]
    assert Master(load(ARIANE4), step_size=1.0, parallel=False)._choose_remote() == []
    jacobi = Master(load(ARIANE4), step_size=1.0, parallel=True, algorithm="jacobi")
    jacobi.order = jacobi._step_order()
    assert jacobi._choose_remote() == []                 # Jacobi: every component at t anyway
    envisat = Master(load(REPO / "ssp" / "envisat.ssp"), step_size=1.0, parallel=True)
    envisat.order = envisat._step_order()
    assert envisat.levels() == [["target"]] and envisat._choose_remote() == []


def test_machines_where_parallel_stepping_is_refused(monkeypatch):
    m = Master(load(ARIANE4), step_size=1.0, parallel="auto")
    m.order = m._step_order()
    monkeypatch.setattr(remote, "usable_cpus", lambda: 1)
    assert m._choose_remote() == []                      # auto: one CPU, nothing to gain
    m.parallel = True
    assert m._choose_remote() == ["target"]              # asked for: allowed (slow, but correct)
    monkeypatch.setattr(remote.platform, "machine", lambda: "aarch64")
    m.parallel = "auto"
    assert m._choose_remote() == []
    m.parallel = True
    with pytest.raises(ValueError, match="x86-64"):
        m._choose_remote()


def test_bad_parallel_values_give_clear_errors(tmp_path):
    with pytest.raises(ValueError, match="parallel must be"):
        Master(load(ARIANE4), step_size=1.0, parallel="yes")
    r = run(ARIANE4, "--parallel", "yes", "--output-dir", tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "--parallel" in r.stderr and "auto" in r.stderr


# --- same results ---------------------------------------------------------------------------------

def test_ariane4_results_are_byte_identical_with_and_without_the_worker(tmp_path):
    outs = {}
    for mode in ("on", "off"):
        outs[mode] = out = tmp_path / mode
        r = run(ARIANE4, "--stop-time", 400, "--quiet", "--no-plots", "--parallel", mode, "--output-dir", out)
        assert r.returncode == 0, r.stderr
    assert summary_of(outs["on"])["worker_processes"] == ["target"]
    assert summary_of(outs["off"])["worker_processes"] == []
    assert (outs["on"] / "results.csv").read_bytes() == (outs["off"] / "results.csv").read_bytes()
    drop = ("worker_processes",)
    on, off = (without_wall_clock(summary_of(outs[k])) for k in ("on", "off"))
    assert {k: v for k, v in on.items() if k not in drop} == {k: v for k, v in off.items() if k not in drop}


def test_master_api_through_the_worker_matches_the_serial_master():
    """values(), value(), FMU states and post_ahead on a master with the target in a worker."""
    par, ser = ariane4_master(True), ariane4_master(False)
    try:
        assert par.remote == ["target"] and par.slaves["target"].remote
        for k in range(60):
            par.do_step()
            ser.do_step()
            if k % 10 == 9:
                assert not par.ahead and par.values() == ser.values()
            elif k % 2:
                assert par.post_ahead() and par.ahead    # the next target step starts now
        assert par.values() == ser.values()
        assert par.value("target.K_J") == ser.value("target.K_J")        # a lazy, record-only output
        assert par.value("target.omega_norm_deg_s") == ser.value("target.omega_norm_deg_s")
        state = par.get_state()
        assert state == ser.get_state()                  # the serialised FMU states too
        for _ in range(20):
            ser.do_step()
        again = ariane4_master(False)                    # a serial master continues the parallel one
        try:
            again.set_state(state)
            for _ in range(20):
                again.do_step()
            assert again.values() == ser.values()
        finally:
            again.terminate()
        assert par.post_ahead() is True and par.post_ahead() is False
        with pytest.raises(RuntimeError, match="between post_ahead and do_step"):
            par.values()
        with pytest.raises(RuntimeError, match="between post_ahead and do_step"):
            par.get_state()
    finally:
        par.terminate()                                  # with a step still on its way
        ser.terminate()


def test_a_checkpoint_of_a_parallel_run_resumes_serially_bit_for_bit(tmp_path):
    ref = tmp_path / "ref"
    r = run(ARIANE4, "--stop-time", STOP, "--quiet", "--no-plots", "--parallel", "off", "--output-dir", ref)
    assert r.returncode == 0, r.stderr
    out = tmp_path / "run"
    start_and_kill(out, 1000.0, extra=("--parallel", "on"))
    r = run("--resume", out, "--parallel", "off", "--quiet")
    assert r.returncode == 0, r.stderr
    assert (out / "results.csv").read_bytes() == (ref / "results.csv").read_bytes()
    assert summary_of(out)["worker_processes"] == []


# --- failures in the worker -----------------------------------------------------------------------

@pytest.fixture(scope="module")
def side_by_side(tmp_path_factory):
    """``src`` and ``bad`` (tests/test_orchestrator_failures.py) without their connection: one
    level of two components, so ``bad`` steps in a worker process."""
    from tools.fmu_build import build_fmu
    fmus = build_fixture_fmus(tmp_path_factory.mktemp("parallel_fmus"))
    build_fmu(FIXTURES / "orch_misbehave.py", fmus)
    start, end = CHAIN_SSD.index("    <ssd:Connections>"), CHAIN_SSD.index("</ssd:Connections>")
    ssd = CHAIN_SSD[:start] + CHAIN_SSD[end + len("</ssd:Connections>\n"):]
    return fmus, ssd


def _system(tmp_path, side_by_side, **times) -> Path:
    fmus, ssd = side_by_side
    return failure_system(tmp_path, fmus, ssd=ssd, **times)


@pytest.mark.parametrize("times", [{"t_nan": 0.35}, {"t_inf": 0.55}, {"t_discard": 0.25},
                                   {"t_warn": 0.1, "t_silent_discard": 0.45}, {"t_error": 0.05},
                                   {"t_warn": 0.3}], ids=lambda t: "+".join(t))
def test_failures_in_the_worker_are_reported_as_in_the_serial_run(tmp_path, side_by_side, times):
    folder = _system(tmp_path, side_by_side, **times)
    got = {}
    for mode in ("on", "off"):
        out = tmp_path / mode
        r = run(folder, "--quiet", "--no-plots", "--parallel", mode, "--warn-if", "bad.z > 1e9",
                "--output-dir", out)
        got[mode] = (r.returncode, r.stderr, (out / "results.csv").read_bytes(),
                     (out / "fmu.log").read_text() if (out / "fmu.log").exists() else "",
                     {k: v for k, v in without_wall_clock(summary_of(out)).items() if k != "worker_processes"})
        assert summary_of(out)["worker_processes"] == (["bad"] if mode == "on" else [])
    assert got["on"] == got["off"]
    if "t_warn" not in times or len(times) > 1:
        assert got["on"][0] == 1 and got["on"][1].startswith("error: FMU 'bad': ")


# --- the worker's end ---------------------------------------------------------------------------

def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(")")[-1].split()[0] != "Z"
    except FileNotFoundError:
        return False


def _workers_of(pid: int) -> list[int]:
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
                cmd = (entry / "cmdline").read_bytes()
            except OSError:
                continue
            if int(stat.split(")")[-1].split()[1]) == pid and b"orchestrator.remote" in cmd:
                found.append(int(entry.name))
    return found


def test_a_killed_worker_stops_the_run_with_an_fmu_error():
    m = ariane4_master(True)
    try:
        for _ in range(5):
            m.do_step()
        proc = m.slaves["target"].fmu.proc
        proc.kill()
        proc.wait()
        with pytest.raises(FMUError, match=r"FMU 'target': fmi2DoStep at t = 5 s .*worker process of 'target' "
                                           r"ended \(signal 9\)"):
            m.do_step()
        assert m.steps == 5
    finally:
        m.terminate()


def _start_long_run(tmp_path, *extra):
    out = tmp_path / "long"
    proc = subprocess.Popen([sys.executable, str(RUN_PY), str(ARIANE4), "--stop-time", "1e6", "--quiet",
                             "--no-plots", "--parallel", "on", "--output-dir", str(out), *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    deadline = time.monotonic() + 60
    workers = []
    while time.monotonic() < deadline and proc.poll() is None and not (workers and (out / "results.csv").is_file()):
        workers = _workers_of(proc.pid)
        time.sleep(0.05)
    time.sleep(0.5)                                      # well inside the stepping loop
    assert proc.poll() is None and len(workers) == 1, (workers, proc.poll())
    return proc, workers[0], out


def test_ctrl_c_to_the_process_group_ends_the_run_and_its_worker(tmp_path):
    proc, worker, out = _start_long_run(tmp_path)
    os.killpg(proc.pid, signal.SIGINT)                   # what Ctrl-C in a terminal does
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert summary_of(out)["stop_kind"] == "interrupted" and "Traceback" not in err
    deadline = time.monotonic() + 10
    while _alive(worker) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _alive(worker)


def test_a_killed_master_leaves_no_worker_behind(tmp_path):
    proc, worker, _ = _start_long_run(tmp_path)
    proc.kill()
    proc.communicate(timeout=30)
    deadline = time.monotonic() + 10
    while _alive(worker) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _alive(worker), "the worker outlived its master"
