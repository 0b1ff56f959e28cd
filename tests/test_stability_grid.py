"""The sampled-data stability verdict (orchestrator/sampled.py) against real co-simulations.

Truth: the FMUs themselves.  Each grid point is a temporary variant of ssp/ariane4 or
ssp/sphere2d (orchestrator/validate.make_variant: controller tau_m, delay, step h; chaser started
1 cm off along the line of sight and 0.5 mrad off in pointing; chi = 0) run by orchestrator/run.py;
its error envelopes grow or decay as the discrete-time analysis predicts, and at the rate it
predicts.  The full grid is in docs/validation.md (python orchestrator/validate.py); this file
runs a subset (validate.GRID_TEST) and the small-perturbation fits of sphere2d with the report's
tolerances.
"""
import math
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "src"))

from orchestrator import validate as V  # noqa: E402

pytestmark = pytest.mark.skipif(not all((ROOT / "fmus" / f).is_file() for f in
                                        ("ChaserBody.fmu", "TargetBody.fmu", "PdController.fmu")),
                                reason="make fmus not run")


def test_make_variant_edits_the_parameters(tmp_path):
    """The variant carries the requested controller values, the displaced chaser and the rotated
    attitude as --set assignments on the case's archive (checked against numpy: |r_C - r_T| grows
    by 1 cm, the coil axis turns by 0.5 mrad), and ssp.apply_overrides puts them in the structure."""
    from eddybrake.vec import quat_to_dcm
    from orchestrator.ssp import apply_overrides, load
    var = V.make_variant("sphere2d", tau_m=(1, 2, 3, 4, 5), delay=0.25,
                         displacement_m=0.01, rotation_rad=5e-4)
    assert var.ssp == ROOT / "ssp" / "sphere2d.ssp"
    new = {k: float(v) for k, v in (a.split("=") for a in var.sets)}
    assert [new[f"controller.tau_m{i}"] for i in range(1, 6)] == [1, 2, 3, 4, 5]
    assert new["controller.delay_s"] == 0.25 and new["controller.chi_cm"] == 0.0
    old = V.case_parameters("sphere2d")
    st = load(var.ssp, extract_dir=tmp_path)
    apply_overrides(st, list(var.sets))
    assert st.components["controller"].parameters["tau_m2"].value == 2.0
    assert st.components["chaser"].parameters["r0_CN_N.x"].value == new["chaser.r0_CN_N.x"]
    rT = np.array([old[f"target.r0_TN_N.{a}"] for a in "xyz"])
    r0 = np.array([old[f"chaser.r0_CN_N.{a}"] for a in "xyz"])
    r1 = np.array([new[f"chaser.r0_CN_N.{a}"] for a in "xyz"])
    assert np.linalg.norm(r1 - rT) - np.linalg.norm(r0 - rT) == pytest.approx(0.01, abs=1e-8)
    # along the line of sight: the angle between the offsets is round-off of ECI coordinates
    # (ulp of 7e6 m ~ 1e-9 m over 10 m)
    a, b = r1 - rT, r0 - rT
    assert np.linalg.norm(np.cross(a, b)) / (np.linalg.norm(a) * np.linalg.norm(b)) < 1e-9
    q0 = [old[f"chaser.q0_CN_{a}"] for a in "wxyz"]
    q1 = [new[f"chaser.q0_CN_{a}"] for a in "wxyz"]
    R = np.array(quat_to_dcm(tuple(q1))) @ np.array(quat_to_dcm(tuple(q0))).T
    assert math.acos(min(1.0, (np.trace(R) - 1) / 2)) == pytest.approx(5e-4, rel=1e-6)
    assert abs(R[1, 0] - R[0, 1]) / 2 == pytest.approx(math.sin(5e-4), rel=1e-6)  # about +z
    with pytest.raises(ValueError, match="5 values"):
        V.make_variant("sphere2d", tau_m=(1, 2))


def test_envelope_ratio_on_known_signals():
    t = np.arange(0, 2000.0, 1.0)
    for s in (-1e-3, 5e-4):
        y = 1e-3 * np.exp(s * t) * np.cos(0.05 * t) + 2e-5 * (t / 2000)  # slow trend removed
        e = V.envelope_ratio(t, y, 2 * math.pi / 0.05)
        assert e["rate"] == pytest.approx(s, rel=0.05)


@pytest.mark.parametrize("i", V.GRID_TEST)
def test_sampled_verdict_matches_the_cosimulation(i, tmp_path):
    """Stable verdict: every envelope decays and no failure condition fires; unstable verdict: the
    run loses control of (or grows in) a loop the analysis calls unstable.  Where that loop's
    envelope is measured, its growth rate is ln(rho)/h within 10 %."""
    p = V.GRID[i]
    r = V.grid_point(p, tmp_path)
    assert r["match"], V._grid_behaviour(r)
    if r["culprit"] is not None:
        v = r["loops"][r["culprit"]]
        if math.isfinite(v["rate"]):
            assert v["rate"] == pytest.approx(v["sigma"], rel=0.10)
    if r["predicted_stable"]:
        d = r["loops"]["distance"]
        if d["sigma"] > -2e-3:                  # slow distance mode: measured rate = ln(rho)/h
            assert d["rate"] == pytest.approx(d["sigma"], rel=0.10)


def test_grid_covers_the_required_points():
    """Paper's gains, our stable gains, both sides of rho = 1 for the distance loop, two steps
    for sphere2d (0.01 s stable, >= 0.2 s unstable pointing with tau_m4 = tau_m5 = 0.1 s)."""
    from orchestrator import sampled as S
    a4 = [p for p in V.GRID if p.case == "ariane4"]
    sp = [p for p in V.GRID if p.case == "sphere2d"]
    assert len(a4) >= 6 and len(sp) >= 6
    rho_d = [S.spectral_radius(1 / p.tau_m[0] ** 2, 1 / p.tau_m[1], p.h, p.delay) for p in a4]
    assert any(0.998 < r < 1 for r in rho_d) and any(1 < r < 1.002 for r in rho_d)
    assert any(p.tau_m == (20, 2000, 700, 2, 1e-4) for p in a4)
    hs = {p.h: S.spectral_radius(100.0, 10.0, p.h, p.delay) for p in sp if p.tau_m[3:] == (0.1, 0.1)
          and p.delay == 0}
    assert hs[0.01] < 1 and any(h >= 0.2 and r > 1 for h, r in hs.items())


@pytest.fixture(scope="module")
def perturbed(tmp_path_factory):
    return V.perturbation_runs(tmp_path_factory.mktemp("pert"), stop_r=300.0, stop_theta=4.0)


def test_perturbed_distance_mode_matches_the_sampled_root(perturbed):
    """eps_r after a 1 cm displacement: frequency = eq 68's 0.2 rad/s, damping = the sampled
    root ln|z|/h = -4e-4 1/s (not the continuous -5e-4: the hold over h adds k h/4)."""
    f, lin, smp = perturbed["fit_r"], perturbed["lin_r"], perturbed["samp_r"]
    assert f["w"] == pytest.approx(lin.imag, rel=V.FIT_TOL_W)
    assert f["s"] == pytest.approx(smp.real, rel=V.FIT_TOL_S)
    assert abs(f["s"] - lin.real) > 3 * V.FIT_TOL_S * abs(lin.real)


def test_perturbed_pointing_mode_matches_the_sampled_root(perturbed):
    """eps_theta after a 0.5 mrad rotation: -5 +- 8.66i continuous; the co-simulation rings at the
    sampled-data frequency (8.96 rad/s at h = 0.01 s), 3 % above the continuous one."""
    f, lin, smp = perturbed["fit_t"], perturbed["lin_t"], perturbed["samp_t"]
    assert f["w"] == pytest.approx(smp.imag, rel=V.FIT_TOL_W_THETA)
    assert abs(f["w"] - lin.imag) > 2 * V.FIT_TOL_W_THETA * lin.imag
    assert f["s"] == pytest.approx(lin.real, rel=V.FIT_TOL_S_THETA)
    assert f["s"] == pytest.approx(smp.real, rel=V.FIT_TOL_S_THETA)
