"""orchestrator/sweep.py: the same small sweep serially, on an embedded LocalCluster of 2 worker
processes and on a separately started ``dask scheduler`` + ``dask worker`` gives the same table;
failing runs are rows, re-runs skip finished runs, bad input is one line; design parsing, the
aliases, the stability gate (against eddybrake.guidance's independent sampled-loop model) and the
optimiser's penalty."""
from __future__ import annotations

import csv
import json
import math
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
SWEEP = REPO / "orchestrator" / "sweep.py"
ARIANE4 = REPO / "ssp" / "ariane4.ssp"
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "src"))

from orchestrator import sweep  # noqa: E402

needs_case = pytest.mark.skipif(not ARIANE4.is_file(), reason="ssp/ariane4.ssp not built (make ssp)")

#: 4 runs x 200 s: two distance-loop dampings x two inaccuracy seeds
DESIGN = ["--stop-time", "200", "--param", "controller.tau_m2=8,12", "--param", "controller.seed=1,2"]


def _sweep(*argv, timeout=120):
    return subprocess.run([sys.executable, str(SWEEP), *argv], capture_output=True, text=True, timeout=timeout,
                          cwd=REPO)


def _table(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return [{k: v for k, v in r.items() if k not in sweep.VOLATILE} for r in csv.DictReader(f)]


def _grid(tmp_path: Path, name: str, *engine) -> list[dict]:
    out, runs = tmp_path / name, tmp_path / f"runs_{name}"      # own runs folder: nothing cached
    p = _sweep("grid", *DESIGN, "--out", str(out), "--runs-dir", str(runs), "--quiet", "--no-plots", *engine)
    assert p.returncode == 0, p.stderr
    assert "4 runs (4 ok; 0 already finished)" in p.stdout
    return _table(out / "results.csv")


@pytest.fixture(scope="module")
def serial_table(tmp_path_factory):
    return _grid(tmp_path_factory.mktemp("serial"), "serial", "--serial")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@needs_case
def test_serial_table_holds_the_design_and_outcomes(serial_table):
    assert [(r["controller.tau_m2"], r["controller.seed"]) for r in serial_table] == [
        ("8.0", "1"), ("8.0", "2"), ("12.0", "1"), ("12.0", "2")]
    for r in serial_table:
        assert r["status"] == "ok" and r["stop_reason"] == "stop time 200 s reached"
        assert float(r["sim_time_s"]) == 200.0
        assert float(r["delta_v_m_s"]) > 0 and float(r["delta_v_combined_m_s"]) <= float(r["delta_v_m_s"])
        # eq 42: |F1 + F2| <= |F1| + |F2| (SEED-NOTES fact 5), and the 200 s rate decay is small
        assert 0 < float(r["omega_reduction_deg_s"]) < 0.1
        assert r["constraints_ok"] == "True"
    assert len({r["run_id"] for r in serial_table}) == 4
    # different seeds give different inaccuracy draws, hence different Delta-V
    assert serial_table[0]["delta_v_m_s"] != serial_table[1]["delta_v_m_s"]


@needs_case
def test_local_cluster_of_two_workers_gives_the_serial_table(tmp_path, serial_table):
    assert _grid(tmp_path, "local", "--workers", "2") == serial_table


@needs_case
def test_separate_scheduler_and_workers_give_the_serial_table(tmp_path, serial_table):
    dask = Path(sys.executable).parent / "dask"
    if not dask.is_file():
        pytest.skip("no dask command in the environment")
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}   # workers do not import the repo
    procs = []
    try:
        procs.append(subprocess.Popen([str(dask), "scheduler", "--host", "127.0.0.1", "--port", str(port),
                                       "--no-dashboard"], cwd=tmp_path, env=env, start_new_session=True,
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        procs.append(subprocess.Popen([str(dask), "worker", address, "--nworkers", "2", "--nthreads", "1",
                                       "--no-dashboard"], cwd=tmp_path, env=env, start_new_session=True,
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        from distributed import Client
        deadline = time.monotonic() + 30
        while True:
            try:
                with Client(address, timeout=5) as c:
                    c.wait_for_workers(2, timeout=25)
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.3)
        assert _grid(tmp_path, "external", "--scheduler", address) == serial_table
    finally:
        try:                                 # a clean stop of the scheduler and its workers
            from distributed import Client
            with Client(address, timeout=3) as c:
                c.shutdown()
        except Exception:
            pass
        for p in reversed(procs):
            try:
                os.killpg(p.pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
        for p in procs:
            try:
                p.wait(timeout=5)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()


@needs_case
def test_failing_runs_are_rows_and_rerun_skips_finished_runs(tmp_path):
    out, runs = tmp_path / "out", tmp_path / "runs"
    argv = ["grid", "--serial", "--stop-time", "200", "--param", "controller.chi_cm=0.01,5",
            "--max-eps-r", "1e-5", "--out", str(out), "--runs-dir", str(runs), "--quiet"]
    p = _sweep(*argv)
    assert p.returncode == 0, p.stderr
    assert "2 runs (1 error, 1 failure; 0 already finished)" not in p.stdout   # (constraints only warn)
    assert "2 runs (1 error, 1 ok; 0 already finished)" in p.stdout
    ok, bad = _table(out / "results.csv")
    # chi_cm = 5 is outside [0, 1/sqrt(3)]: the controller FMU refuses it at initialisation
    assert bad["status"] == "error" and "chi_cm must be in [0, 0.57735], got 5.0" in bad["error"]
    assert bad["delta_v_m_s"] == ""
    # |eps_r| reaches ~1.7e-4 in 200 s: the eq 43 bound 1e-5 is violated (reported, the run goes on)
    assert ok["status"] == "ok" and ok["constraints_ok"] == "False" and ok["violated"] == "eps_r"
    assert 0 < float(ok["first_violation_s"]) < 200 and float(ok["max_abs_eps_r"]) > 1e-5
    assert (out / "dv_vs_params.png").is_file()
    p = _sweep("plot", str(out / "results.csv"), "--y", "max_abs_eps_r", "--out", str(tmp_path / "replot"))
    assert p.returncode == 0 and (tmp_path / "replot" / "max_abs_eps_r_vs_params.png").is_file(), p.stderr
    stamps = {d.name: (d / "row.json").stat().st_mtime_ns for d in runs.iterdir() if d.is_dir()}
    t0 = time.perf_counter()
    p = _sweep(*argv)
    assert p.returncode == 0 and "2 runs (1 error, 1 ok; 2 already finished)" in p.stdout
    assert {d.name: (d / "row.json").stat().st_mtime_ns for d in runs.iterdir() if d.is_dir()} == stamps
    assert time.perf_counter() - t0 < 10


@needs_case
@pytest.mark.parametrize("argv, message", [
    (["grid", "--param", "controller.nope=1"], "has no variable 'nope'"),
    (["grid", "--param", "tau_m2=1,2"], "NAME must be COMPONENT.VARIABLE"),
    (["grid", "--param", "controller.tau_m2=log:0:5:3"], "log:A:B:N needs A, B > 0"),
    (["random", "--param", "controller.tau_m2=uniform:5:1", "--n", "3"], "needs B > A"),
    (["grid", "--param", "controller.tau_m2=uniform:1:5"], "a grid needs values"),
    (["optimise", "--bounds", "5:1"], "--bounds needs 0 < LO < HI"),
    (["grid", "--stop-time", "-5", "--param", "controller.seed=1"], "expected a finite number > 0"),
    (["grid", "--ssp", "nowhere.ssp", "--param", "controller.seed=1"], "no such file"),
    (["montecarlo", "--param", "controller.seed=seq:1"], "--n must be an integer >= 1"),
])
def test_bad_input_is_one_line_and_status_2(tmp_path, argv, message):
    p = _sweep(*argv, "--serial", "--out", str(tmp_path / "o"), "--runs-dir", str(tmp_path / "r"))
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and message in lines[0], p.stderr
    assert not (tmp_path / "r").exists()


def test_design_parsing_and_sampling():
    d = sweep.parse_param("controller.tau_m2=log:1:1000:4")
    np.testing.assert_allclose(d.grid(), np.logspace(0, 3, 4), rtol=1e-12)
    d = sweep.parse_param("controller.delay_s=lin:1:3:5")
    np.testing.assert_allclose(d.grid(), np.linspace(1, 3, 5), rtol=1e-12)
    assert sweep.parse_param("controller.seed=3,4").grid() == [3, 4]
    dists = [sweep.parse_param("controller.seed=seq:7"), sweep.parse_param("controller.chi_cm=uniform:0:0.02"),
             sweep.parse_param("controller.tau_m1=loguniform:1:100")]
    pts = sweep.random_design(dists, 64, seed=12345, method="lhs")
    assert [p["controller.seed"] for p in pts] == list(range(7, 71))
    chi = np.array([p["controller.chi_cm"] for p in pts])
    assert chi.min() >= 0 and chi.max() <= 0.02
    # a Latin hypercube puts exactly one point in each of the 64 strata of every coordinate
    assert sorted(np.floor(chi / 0.02 * 64).astype(int)) == list(range(64))
    lt = np.log10([p["controller.tau_m1"] for p in pts])
    assert sorted(np.floor(lt / 2 * 64).astype(int)) == list(range(64))


@needs_case
def test_aliases_scale_the_initial_state():
    case = sweep.Case(str(ARIANE4), [])
    sets = dict(case.expand({"@omega0_deg_s": 7.5}))
    w = np.array([float(sets[f"target.omega0_TN_T.{c}"]) for c in "xyz"])
    w0 = np.array([float(case.default(f"target.omega0_TN_T.{c}")) for c in "xyz"])
    assert math.degrees(np.linalg.norm(w)) == pytest.approx(7.5, rel=1e-14)
    np.testing.assert_allclose(w / np.linalg.norm(w), w0 / np.linalg.norm(w0), rtol=1e-14)
    sets = dict(case.expand({"@distance_m": 15.0}))
    rt = np.array([float(case.default(f"target.r0_TN_N.{c}")) for c in "xyz"])
    rc = np.array([float(sets[f"chaser.r0_CN_N.{c}"]) for c in "xyz"])
    assert np.linalg.norm(rc - rt) == pytest.approx(15.0, rel=1e-6)   # 7e6 m coordinates: 1e-9 m rounding
    assert float(sets["controller.desired_distance_m"]) == 15.0


def test_stability_gate_matches_the_guidance_model():
    """orchestrator.sampled (python-control/numpy state matrix) against eddybrake.guidance's own
    characteristic-polynomial model of the same sampled, delayed loop."""
    from eddybrake.guidance import sampled_pd_loop_spectral_radius
    rng = np.random.default_rng(12345)
    for _ in range(20):
        t1, t2, t4, t5 = 10 ** rng.uniform(0, 3, 4)
        rd, rp = sweep.spectral_radii((t1, t2, 700.0, t4, t5), 1.0, 2.0)
        assert rd == pytest.approx(sampled_pd_loop_spectral_radius(1 / t1 ** 2, 1 / t2, 1.0, 2.0), rel=1e-8)
        assert rp == pytest.approx(sampled_pd_loop_spectral_radius(1 / t4 ** 2, 1 / t5, 1.0, 2.0), rel=1e-8)
    pop = sweep.feasible_population(12, [0, 1, 2, 3, 4], {}, (-4, math.log10(5000)), 1.0, [2.0, 3.0], 0.999, 12345)
    assert pop.shape == (12, 5) and pop.min() >= -4 and pop.max() <= math.log10(5000)
    assert all(sweep.gate_radius(10 ** x, 1.0, [2.0, 3.0]) <= 0.999 for x in pop)


def test_objective_penalises_infeasible_runs():
    ok = {"status": "ok", "constraints_ok": True, "dv_per_deg_s": 0.4}
    assert sweep.objective(ok, 1000.0) == 0.4
    early = {"status": "failure", "constraints_ok": False, "first_violation_s": 100.0}
    late = {"status": "failure", "constraints_ok": False, "first_violation_s": 900.0}
    err = {"status": "error"}
    assert sweep.objective(err, 1000.0) > sweep.objective(early, 1000.0) > sweep.objective(late, 1000.0) \
        > sweep.PENALTY > 0.4


@needs_case
def test_optimise_runs_generations_and_writes_the_best(tmp_path):
    out = tmp_path / "opt"
    p = _sweep("optimise", "--serial", "--stop-time", "60", "--popsize", "2", "--maxiter", "1",
               "--fix", "tau_m1=20", "--fix", "tau_m4=10", "--out", str(out), "--runs-dir", str(tmp_path / "r"),
               "--quiet", "--no-plots")
    assert p.returncode == 0, p.stderr
    best = json.loads((out / "best.json").read_text())
    assert best["best_tau_m"][0] == 20 and best["best_tau_m"][3] == 10
    assert best["best_objective"] <= best["x0_objective"]
    rows = _table(out / "results.csv")
    assert len(rows) == best["simulated"] >= 6
    assert all(max(float(r["rho_distance"]), float(r["rho_pointing"])) <= 0.999 for r in rows)


def test_run_id_does_not_depend_on_how_the_assignments_are_spelled():
    a = sweep.RunSpec("x.ssp", "d", sweep.canonical_sets([("controller.tau_m1", "5"), ("controller.seed", "2")]),
                      100.0, 10.0)
    b = sweep.RunSpec("elsewhere.ssp", "d", sweep.canonical_sets([("controller.seed", "1"), ("controller.tau_m1", "5"),
                                                                   ("controller.seed", "2")]), 100.0, 10.0)
    assert a.key == b.key                      # same content digest, same assignments as run.py applies them
    c = sweep.RunSpec("x.ssp", "other build", a.sets, 100.0, 10.0)
    assert c.key != a.key                      # a rebuilt SSP is another run
