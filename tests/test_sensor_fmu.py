"""The pose sensors of seed 000 Table 1 (issue 19 point 4): eddybrake.sensors against independent
truths, the sensor FMU (build, fmpy validation, interface), a coupled ariane4_<sensor> run, and the
invalid flag -> the controller holds its last command and warns.

Independent truths: scipy.stats (chi-square bound of a sample variance, Kolmogorov-Smirnov against
the normal, uniform and chi(3) laws), numpy.polyfit (least-squares slopes of simulated fixes),
closed-form cone geometry, the sample instants k/f written out by hand.
"""
from __future__ import annotations

import json
import math
import random
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from eddybrake import sensors as sn
from eddybrake.guidance import Controller, Sensed
from eddybrake.vec import quat_from_axis_angle, quat_mul, quat_rotate, quat_rotate_inv

REPO = Path(__file__).resolve().parents[1]
ALPHA = 1e-4        # two-sided level of every statistical bound (fixed seeds: deterministic)


def _var_bounds(n, sigma):
    """Chi-square bounds of the sample variance of n draws of standard deviation sigma."""
    lo, hi = stats.chi2.ppf([ALPHA / 2, 1 - ALPHA / 2], n - 1)
    return sigma ** 2 * lo / (n - 1), sigma ** 2 * hi / (n - 1)


# ------------------------------------------------------------------------------ noise
def test_gaussian_draw_is_normal_of_the_stated_sigma():
    rng, sigma, n = random.Random(7), 0.05, 20000
    x = np.array([sn.gaussian_draw(rng, sigma) for _ in range(n)])
    lo, hi = _var_bounds(n, sigma)
    assert lo < x.var(ddof=1) < hi
    assert abs(x.mean()) < 4.0 * sigma / math.sqrt(n)
    assert stats.kstest(x / sigma, "norm").pvalue > ALPHA


def test_uniform_draw_is_eq46_uniform_of_rms_sigma():
    """Seed 000 eqs (45)-(46): uniform on [-sqrt(3) sigma, sqrt(3) sigma], RMS sigma, mean 0."""
    rng, sigma, n = random.Random(8), 0.001, 20000
    x = np.array([sn.uniform_draw(rng, sigma) for _ in range(n)])
    a = math.sqrt(3.0) * sigma
    assert x.min() >= -a and x.max() <= a
    assert stats.kstest(x, stats.uniform(loc=-a, scale=2 * a).cdf).pvalue > ALPHA
    # the RMS: the variance of a uniform law is a^2/3 = sigma^2; its sample variance has the
    # standard error sigma^2 sqrt(4/(5 n)) (fourth moment 9 sigma^4 / 5)
    assert abs(x.var(ddof=1) - sigma ** 2) < 4.0 * sigma ** 2 * math.sqrt(0.8 / n)


def test_position_noise_per_axis_independent():
    rng, sigma, n = random.Random(9), 0.15, 8000
    x = np.array([sn.position_noise(rng, sigma) for _ in range(n)])
    lo, hi = _var_bounds(n, sigma)
    for k in range(3):
        assert lo < x[:, k].var(ddof=1) < hi
    corr = np.corrcoef(x.T)
    assert np.all(np.abs(corr[np.triu_indices(3, 1)]) < 4.0 / math.sqrt(n))


def test_attitude_noise_angle_follows_chi3():
    """The rotation angle of the noise quaternion is |dtheta|, dtheta with three N(0, sigma)
    components: angle/sigma follows the chi law with 3 degrees of freedom (small sigma)."""
    rng, sigma, n = random.Random(10), math.radians(0.5), 8000
    q = [sn.attitude_noise(rng, sigma) for _ in range(n)]
    assert all(abs(sum(c * c for c in qq) - 1.0) < 1e-15 for qq in q)
    angle = np.array([2.0 * math.atan2(math.sqrt(x * x + y * y + z * z), w) for w, x, y, z in q])
    assert stats.kstest(angle / sigma, stats.chi(3).cdf).pvalue > ALPHA


def test_rate_noise_sigma_equals_least_squares_slope_spread():
    """Against numpy.polyfit: the slopes of 4000 simulated windows of N noisy fixes; N = 2 is the
    difference of two fixes over 1/f, sigma sqrt(2) f."""
    assert sn.rate_noise_sigma(0.3, 5.0, 0.4) == pytest.approx(0.3 * math.sqrt(2.0) * 5.0, rel=1e-15)
    rng = np.random.default_rng(11)
    for sigma, f, window in ((0.15, 5.0, 10.0), (0.01, 30.0, 2.0), (0.05, 1.0, 7.0)):
        n = round(f * window)
        t = np.arange(n) / f
        slopes = np.array([np.polyfit(t, sigma * rng.standard_normal(n), 1)[0] for _ in range(4000)])
        want = sn.rate_noise_sigma(sigma, f, window)
        lo, hi = _var_bounds(4000, want)
        assert lo < slopes.var(ddof=1) < hi, (sigma, f, window)
    with pytest.raises(ValueError, match="must be > 0"):
        sn.rate_noise_sigma(0.1, 0.0, 10.0)


# ------------------------------------------------------------------------------ validity, timing
@pytest.mark.parametrize("fov", [8.0, 20.0, 30.0, 45.0, 179.0, 300.0])
def test_field_of_view_cone(fov):
    """A line of sight at angle a off the boresight (any boresight, any roll about it) is in the
    cone of full angle FOV exactly when a <= FOV/2: checked just inside and just outside."""
    rng = random.Random(int(fov))
    half = math.radians(fov / 2.0)
    for _ in range(50):
        b = sn.position_noise(rng, 1.0)
        b_hat = np.array(b) / np.linalg.norm(b)
        perp = np.cross(b_hat, np.array(sn.position_noise(rng, 1.0)))
        perp /= np.linalg.norm(perp)
        for a, inside in ((half * (1 - 1e-6), True), (half * (1 + 1e-6), False), (0.0, True)):
            if a > math.pi:
                continue
            los = rng.uniform(0.5, 3000.0) * (math.cos(a) * b_hat + math.sin(a) * perp)
            assert sn.in_field_of_view(tuple(map(float, los)), b, fov) is inside, (fov, a)
    assert sn.in_field_of_view((-1.0, 0.0, 0.0), (1.0, 0.0, 0.0), 360.0)
    assert not sn.in_field_of_view((-1.0, 0.0, 0.0), (1.0, 0.0, 0.0), 359.0)


def test_range_limits():
    assert sn.in_range(1.0, 1.0, 300.0) and sn.in_range(300.0, 1.0, 300.0)
    assert not sn.in_range(0.999, 1.0, 300.0) and not sn.in_range(300.001, 1.0, 300.0)


def test_sample_and_hold_timing():
    """0.4 Hz at a 1 s communication step: the sample instants 0, 2.5, 5, 7.5, 10 s are taken at the
    first communication point at or after each, 0, 3, 5, 8, 10 s; between them the relative
    measurement is held (the sensed target moves with the chaser only); 5 Hz at 1 s: every point."""
    spec = sn.SensorSpec("test", 360.0, 0.0, 1e300, 0.02, 0.0, 0.5, 0.4, "gaussian", "test")
    sensor = sn.PoseSensor(spec, seed=3)
    new_at, rel = [], []
    for k in range(11):
        t = float(k)
        truth = _truth(t)
        m = sensor.measure(t, truth)
        if m.new_sample:
            new_at.append(t)
        rel.append(quat_rotate_inv(truth.q_CN, tuple(a - b for a, b in zip(m.r_TN_N, truth.r_CN_N))))
    assert new_at == [0.0, 3.0, 5.0, 8.0, 10.0]
    for k in range(1, 11):
        if float(k) not in new_at:          # held: the relative measurement in sensor axes
            assert rel[k] == pytest.approx(rel[k - 1], abs=1e-6)
        else:
            assert max(abs(a - b) for a, b in zip(rel[k], rel[k - 1])) > 1e-4
    fast = sn.PoseSensor(sn.PRESETS["tridar"], seed=3)
    assert all(fast.measure(float(k), _truth(float(k))).new_sample for k in range(10))
    assert [sn.sample_index(t, 5.0) for t in (0.0, 0.2, 0.6, 0.6000001, 1.0)] == [0, 1, 3, 3, 5]


# ------------------------------------------------------------------------------ the sensor
def _truth(t, dist=10.0, off_deg=0.0):
    """Target and chaser 7078 km from the Earth's centre, the chaser rotating about z at 1 deg/s;
    the target at ``dist`` along the chaser's body x turned by ``off_deg`` about body z."""
    q_c = quat_from_axis_angle((0.0, 0.0, 1.0), math.radians(1.0) * t)
    q_c = quat_mul(q_c, quat_from_axis_angle((1.0, 1.0, 0.0), 0.3))
    rho_C = (dist * math.cos(math.radians(off_deg)), dist * math.sin(math.radians(off_deg)), 0.0)
    r_c = (7078137.0 + 3.0 * t, 7.5e3 * t, 0.0)
    r_t = tuple(a + b for a, b in zip(r_c, quat_rotate(q_c, rho_C)))
    return sn.Truth(r_t, (1.0, 7500.3, -0.2), quat_from_axis_angle((1.0, 2.0, 3.0), 0.1 * t),
                    (0.1, 0.05, -0.02), r_c, (3.0, 7500.0, 0.0), q_c)


def test_noiseless_sensor_returns_the_truth():
    spec = sn.SensorSpec("exact", 30.0, 0.5, 2000.0, 0.0, 0.0, 0.0, 0.0, "gaussian", "test")
    sensor = sn.PoseSensor(spec)
    for k in range(5):
        s = _truth(float(k), off_deg=10.0)
        m = sensor.measure(float(k), s)
        assert m.valid and m.range_m == pytest.approx(10.0, rel=1e-9)
        assert m.off_boresight_deg == pytest.approx(10.0, abs=1e-5)
        assert m.r_TN_N == pytest.approx(s.r_TN_N, abs=1e-8)
        assert m.v_TN_N == pytest.approx(s.v_TN_N, abs=1e-9)
        assert m.omega_TN_T == pytest.approx(s.omega_TN_T, abs=1e-15)
        dot = abs(sum(a * b for a, b in zip(m.q_TN, s.q_TN)))
        assert dot == pytest.approx(1.0, abs=1e-14)


@pytest.mark.parametrize("name", ["avgs", "dragoneye", "tridar", "vns"])
def test_preset_noise_statistics(name):
    """The sensed relative position errs by the preset's sigma per axis (isotropic, so in ECI
    too); the velocity by rate_noise_sigma; the attitude angle by sigma chi(3)."""
    spec = sn.PRESETS[name]
    sensor = sn.PoseSensor(spec, seed=5, rate_window_s=10.0)
    n = 3000
    dr, dv, ang = [], [], []
    for k in range(n):
        t = k / spec.rate_hz
        s = _truth(t)
        m = sensor.measure(t, s)
        assert m.new_sample and m.valid
        dr.append(np.subtract(m.r_TN_N, s.r_TN_N))
        dv.append(np.subtract(m.v_TN_N, s.v_TN_N))
        w, x, y, z = quat_mul((s.q_TN[0], -s.q_TN[1], -s.q_TN[2], -s.q_TN[3]), m.q_TN)
        ang.append(2.0 * math.atan2(math.sqrt(x * x + y * y + z * z), abs(w)))
    dr, dv = np.array(dr), np.array(dv)
    lo, hi = _var_bounds(n, spec.sigma_pos_m)
    sv = sn.rate_noise_sigma(spec.sigma_pos_m, spec.rate_hz, 10.0)
    lov, hiv = _var_bounds(n, sv)
    for k in range(3):
        assert lo < dr[:, k].var(ddof=1) < hi, (name, k)
        assert lov < dv[:, k].var(ddof=1) < hiv, (name, k)
    assert stats.kstest(np.array(ang) / math.radians(spec.sigma_att_deg), stats.chi(3).cdf).pvalue > ALPHA


def test_paper_preset_is_relative_and_uniform():
    """Sec. IV.C.1: chi_cm = 0.001 of the range (1 cm at 10 m; 5 cm at 50 m), uniform draws."""
    for dist in (10.0, 50.0):
        sensor = sn.PoseSensor(sn.PAPER, seed=6)
        err = np.array([np.subtract(sensor.measure(float(k), _truth(float(k), dist)).r_TN_N,
                                    _truth(float(k), dist).r_TN_N) for k in range(4000)])
        sigma = 0.001 * dist
        assert np.abs(err).max() < math.sqrt(3.0) * sigma * 1.0001 * math.sqrt(3.0)   # |rotated| bound
        assert abs(err.var(ddof=1, axis=0).mean() - sigma ** 2) < 0.06 * sigma ** 2
    assert sn.PAPER.sigma_att_deg == pytest.approx(1.08)


def test_outside_fov_or_range_invalid_holds_and_draws_nothing():
    sensor = sn.PoseSensor(sn.PRESETS["avgs"], seed=4)           # FOV 8 deg, 1 - 300 m
    m0 = sensor.measure(0.0, _truth(0.0))
    assert m0.valid
    state = sensor.rng.getstate()
    rel0 = quat_rotate_inv(_truth(0.0).q_CN, tuple(a - b for a, b in zip(m0.r_TN_N, _truth(0.0).r_CN_N)))
    for t, kw in ((1.0, dict(off_deg=4.01)), (2.0, dict(dist=0.9)), (3.0, dict(dist=301.0))):
        s = _truth(t, **kw)
        m = sensor.measure(t, s)
        assert m.new_sample and not m.valid
        rel = quat_rotate_inv(s.q_CN, tuple(a - b for a, b in zip(m.r_TN_N, s.r_CN_N)))
        assert rel == pytest.approx(rel0, abs=1e-6)                # the last valid measurement, held
    assert sensor.rng.getstate() == state
    assert (sensor.samples, sensor.invalid_samples) == (4, 3)
    assert sensor.measure(4.0, _truth(4.0, off_deg=3.99)).valid
    # before any valid sample: the truth, flagged invalid
    fresh = sn.PoseSensor(sn.PRESETS["avgs"], seed=4)
    s = _truth(0.0, off_deg=20.0)
    m = fresh.measure(0.0, s)
    assert not m.valid and m.r_TN_N == s.r_TN_N


def test_deterministic_and_state_round_trip():
    a, b = sn.PoseSensor(sn.PRESETS["vns"], seed=9), sn.PoseSensor(sn.PRESETS["vns"], seed=9)
    other = sn.PoseSensor(sn.PRESETS["vns"], seed=10)
    ts = [k / 30.0 for k in range(20)]
    ra = [a.measure(t, _truth(t)) for t in ts[:10]]
    saved = json.loads(json.dumps(a.get_state()))
    assert ra == [b.measure(t, _truth(t)) for t in ts[:10]]
    assert ra[3] != other.measure(ts[0], _truth(ts[0]))
    c = sn.PoseSensor(sn.PRESETS["vns"], seed=123)
    c.set_state(saved)
    assert [c.measure(t, _truth(t)) for t in ts[10:]] == [a.measure(t, _truth(t)) for t in ts[10:]]


# ------------------------------------------------------------------------------ the controller side
def test_controller_hold_with_the_sensor_core():
    """Invalid samples make the controller hold: its executed maneuvers with no delay equal the
    last valid sample's while the flag is 0."""
    ctrl = Controller(dict(mass_kg=1402.0, inertia_C=((2128.0, 0, 0), (0, 2128.0, 0), (0, 0, 1631.0)),
                           coil_axis_C=(1.0, 0.0, 0.0), tau_m1=20.0, tau_m2=12.0, tau_m3=700.0, tau_m4=10.0,
                           tau_m5=6.0, pointing_law="vector", delay_s=0.0, chi_cm=0.0))
    sensor = sn.PoseSensor(sn.PRESETS["avgs"], seed=2)
    last = None
    for k in range(8):
        t = float(k)
        s = _truth(t, off_deg=1.0 if k < 4 else 5.0)            # out of AVGS's 4 deg half-angle from t = 4
        m = sensor.measure(t, s)
        sensed = Sensed(m.r_TN_N, m.v_TN_N, s.r_CN_N, s.v_CN_N, s.q_CN, (0.0, 0.0, math.radians(1.0)),
                        m.q_TN, m.omega_TN_T)
        out = ctrl.step(t, 1.0, sensed, m.valid)
        if k >= 4:
            assert not m.valid and out.F_mc1_N == last.F_mc1_N and out.T_mc1_C == last.T_mc1_C
        else:
            assert m.valid
            last = out


# ------------------------------------------------------------------------------ the FMU
def test_sensor_fmu_builds_and_validates(project_fmus):
    from fmpy import read_model_description
    from fmpy.validation import validate_fmu
    fmu = project_fmus["sensor"]
    assert fmu.name == "PoseSensor.fmu"
    assert validate_fmu(str(fmu)) == []
    md = read_model_description(str(fmu))
    assert md.coSimulation.canGetAndSetFMUstate
    by = {v.name: v for v in md.modelVariables}
    outputs = {v.name for v in md.modelVariables if v.causality == "output"}
    from fmu_common.cases import SENSED_TARGET
    assert {s for s, _, _ in SENSED_TARGET} | {"valid"} <= outputs
    assert by["fov_deg"].unit == "deg" and by["rate_hz"].unit == "Hz" and by["sensed_r_TN_N.x"].unit == "m"
    # the start values: the paper's chi reading (sec. IV.C.1)
    assert float(by["sigma_pos_rel"].start) == 0.001 and float(by["fov_deg"].start) == 360.0


def _run(case, tmp_path, *extra, stop=200):
    out = tmp_path / case
    cmd = [sys.executable, str(REPO / "orchestrator" / "run.py"), str(REPO / "ssp" / f"{case}.ssp"),
           "--stop-time", str(stop), "--output-dir", str(out), "--no-report", "--no-plots", "--quiet", *extra]
    proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    return json.loads((out / "summary.json").read_text()), out, proc


@pytest.fixture(scope="module")
def packed():
    ssp = REPO / "ssp" / "ariane4_tridar.ssp"
    if not ssp.is_file():
        pytest.skip("ssp/ariane4_tridar.ssp not built (make ssp)")
    return ssp


def test_coupled_ariane4_sensor_short_run(packed, tmp_path):
    """200 s of ariane4_tridar against ariane4: four components in the sensor-first order, a sample
    each step, none invalid; the sensor noise moves the Delta-V, the de-tumbling goes on."""
    s, out, _ = _run("ariane4_tridar", tmp_path)
    base, _, _ = _run("ariane4", tmp_path)
    assert s["stop_reason"].startswith("stop time")
    assert (s["sensor_samples"], s["invalid_samples"]) == (200.0, 0.0)
    assert s["delta_v_m_s"] > base["delta_v_m_s"]
    assert s["omega_target_final_deg_s"] == pytest.approx(base["omega_target_final_deg_s"], rel=1e-3)
    header = (out / "results.csv").read_text().splitlines()[0].split(",")
    assert "sensor.valid" in header and "sensor.sensed_r_TN_N.x" in header


def test_invalid_flag_controller_holds_and_warns(packed, tmp_path):
    """ariane4_tridar with the range limit set to 10 m: the distance (about 10 m) crosses it, the
    sensor flags samples invalid, the controller holds (its FMI log says so with status warning)
    and the master reports the case's warning."""
    s, out, proc = _run("ariane4_tridar", tmp_path, "--set", "sensor.range_max_m=10.0", stop=300)
    assert s["invalid_samples"] > 0
    assert any("invalid pose measurement" in w.get("reason", "") for w in s["warnings"]), s["warnings"]
    log = (out / "fmu.log").read_text()
    assert "the last command is held" in log and "invalid measurement" in log
    rows = (out / "results.csv").read_text().splitlines()
    header = rows[0].split(",")
    iv, ir = header.index("sensor.valid"), header.index("sensor.range_m")
    data = [list(map(float, r.split(","))) for r in rows[1:]]
    assert all((row[iv] == 0.0) == (row[ir] > 10.0) for row in data[1:])


def test_monolithic_refuses_the_four_component_system(packed):
    from orchestrator import monolithic
    from orchestrator.ssp import load
    structure = load(packed)
    with pytest.raises(ValueError, match="sensor"):
        monolithic.run(structure, 10.0)


def test_controller_fmu_holds_on_an_invalid_flag(project_fmus):
    """The controller FMU alone (delay 0, chi 0): after valid steps, measurement_valid = 0 with
    the target moved 2 m: the executed maneuvers stay those of the last valid step, the Integer
    outputs count the held samples, a warning is logged once; valid again: new commands."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                           fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
    from fmpy import calloc, free
    fmu = project_fmus["controller"]
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    messages = []
    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(lambda env, inst, status, cat, msg: messages.append((status, msg.decode())))
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    s = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu)), modelIdentifier="PdController",
                  instanceName="hold")
    s.instantiate(callbacks=cb, loggingOn=True)
    try:
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.setReal([vr["delay_s"], vr["chi_cm"]], [0.0, 0.0])
        s.exitInitializationMode()
        force = [vr[f"F_man_N.{c}"] for c in "xyz"] + [vr[f"T_man_C.{c}"] for c in "xyz"]
        x0 = s.getReal([vr["r_TN_N.x"]])[0]
        outs = []
        for k, (valid, dx) in enumerate(((1.0, 0.3), (1.0, 0.5), (0.0, 2.0), (0.0, 2.5), (1.0, 0.7))):
            s.setReal([vr["measurement_valid"], vr["r_TN_N.x"]], [valid, x0 + dx])
            s.doStep(float(k), 1.0)
            outs.append((s.getReal(force), s.getInteger([vr["measurement_held"], vr["held_samples"]])))
        assert outs[2][0] == outs[1][0] and outs[3][0] == outs[1][0]          # held
        assert outs[0][0] != outs[1][0] and outs[4][0] != outs[3][0]
        assert [o[1] for o in outs] == [[0, 0], [0, 0], [1, 1], [1, 2], [0, 2]]
        warnings = [m for st, m in messages if st == 1 and "the last command is held" in m]
        assert len(warnings) == 1 and "t = 2.0 s" in warnings[0]
        assert any("measurement valid again" in m for _, m in messages)
    finally:
        s.terminate()
        s.freeInstance()


def test_sensor_fmu_state_restores_the_noise_stream(project_fmus):
    """fmi2GetFMUstate / SetFMUstate (and serialisation into a fresh instance): the steps after a
    restore repeat those after the save bit for bit (random stream, held sample, counters)."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    fmu = project_fmus["sensor"]
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    outs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
    unzip = extract(str(fmu))

    def instance(name):
        s = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier="PoseSensor", instanceName=name)
        s.instantiate(loggingOn=False)
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.setReal([vr["sigma_pos_m"], vr["rate_hz"], vr["fov_deg"]], [0.15, 0.4, 8.0])
        s.exitInitializationMode()
        return s

    def steps(s, k0, n):
        got = []
        for k in range(k0, k0 + n):
            s.setReal([vr["r_TN_N.x"], vr["r_TN_N.y"]], [6378137.0 + 800e3 + 0.01 * k, 0.05 * k])
            s.doStep(float(k), 1.0)
            got.append(s.getReal(outs))
        return got

    a = instance("a")
    try:
        steps(a, 0, 5)
        state = a.getFMUstate()
        blob = a.serializeFMUstate(state)
        after = steps(a, 5, 6)
        assert len({tuple(r) for r in after}) == 6            # new samples and motion: outputs change
        a.setFMUstate(state)
        assert steps(a, 5, 6) == after
        b = instance("b")
        try:
            b.setFMUstate(b.deSerializeFMUstate(blob))
            assert steps(b, 5, 6) == after
        finally:
            b.terminate()
            b.freeInstance()
        a.freeFMUstate(state)
    finally:
        a.terminate()
        a.freeInstance()
