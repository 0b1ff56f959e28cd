"""The one-component cases of seed 001 (``ssp/envisat``, ``ssp/envisat_gg_*``,
``ssp/flat_satellite_gg``) run through ``orchestrator.run.main``, and the spin-period analysis of
``tools/envisat_report.py``.

Truths: the initial state against the geometry the paper states (sec. 3.4.1, 4.4) rebuilt in
numpy; the Jacobi integral K_NI + U_NI of seed 001 eq (32) (conserved under the gravity gradient
alone on a circular orbit); the energy balance dE/dt = omega_b0 . T_eddy with the eddy torque of
seed 001 eq (50) recomputed in numpy from the recorded field and attitude; the least-squares slope
of analytic period series (linear, eq 61 exponential)."""
from __future__ import annotations

import math
import shutil
import sys
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tools"))
import envisat_report as rep  # noqa: E402

from orchestrator import run  # noqa: E402
from orchestrator.results_csv import read_columns as read_csv  # noqa: E402
from orchestrator.ssp import load  # noqa: E402

D2R = math.pi / 180.0
GG_CASES = ["envisat_gg_case1", "envisat_gg_case1_body", "envisat_gg_case2", "envisat_gg_2013",
            "flat_satellite_gg"]


def case_folder(name, fmus, tmp_path) -> Path:
    """ssp/<name>/ with the freshly built target FMU in its resources (as pack_ssp would)."""
    dst = tmp_path / name
    shutil.copytree(REPO / "ssp" / name, dst)
    shutil.copy(fmus["target"], dst / "resources" / "TargetBody.fmu")
    return dst


def ssv_values(name):
    root = ET.parse(REPO / "ssp" / name / "resources" / "target.ssv").getroot()
    out = {}
    for p in root.iter("{http://ssp-standard.org/SSP1/SystemStructureParameterValues}Parameter"):
        v = next(iter(p))
        out[p.get("name")] = float(v.get("value"))
    return out


def run_case(name, fmus, tmp_path, stop, interval):
    folder = case_folder(name, fmus, tmp_path)
    out = tmp_path / f"out_{name}"
    rc = run.main([str(folder), "--stop-time", str(stop), "--output-interval", str(interval),
                   "--output-dir", str(out), "--no-plots", "--quiet"])
    assert rc == 0
    return read_csv(out / "results.csv"), out


def _R(q):
    w, x, y, z = np.asarray(q) / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def orbital_axes(r, v):
    """i0 (nadir), j0 (along-track), k0 (= -orbit normal): docs/physics/energy.md reading 1."""
    k0 = -np.cross(r, v) / np.linalg.norm(np.cross(r, v))
    j0 = v / np.linalg.norm(v)
    return np.cross(j0, k0), j0, k0


# --- the SSD of one component -----------------------------------------------------------------

def test_envisat_ssd_is_one_component_with_target_only_annotation(project_fmus, tmp_path):
    s = load(case_folder("envisat", project_fmus, tmp_path))
    assert list(s.components) == ["target"] and s.connections == []
    assert s.step_size == 1.0 and s.stop_time == 1728000.0        # 20 days at 1 s
    conds, summary, interval = run.case_annotation(s)
    assert conds == [] and interval == 60.0
    assert summary and all(v.startswith("target.") for v in summary.values())


def test_envisat_initial_state_is_the_papers_2013_geometry():
    """Seed 001 sec. 3.4.1/4.4: 770 km circular, 98.4 deg; 2.67 deg/s about the max axis X_b, the
    spin axis perpendicular to along-track, 62 deg from nadir in the +x0/+z0 quadrant, Z_b
    along-track; rates (1.2535, 0, 2.3575) deg/s in the orbital frame (energy.md reading 4);
    ascending node at 22:00 local time (Sun near RA 182 deg on 2013-09-25)."""
    p = ssv_values("envisat")
    r = np.array([p[f"r0_TN_N.{c}"] for c in "xyz"])
    v = np.array([p[f"v0_TN_N.{c}"] for c in "xyz"])
    R = _R([p[f"q0_TN_{c}"] for c in "wxyz"])                     # T -> N
    w_T = np.array([p[f"omega0_TN_T.{c}"] for c in "xyz"])
    assert np.linalg.norm(r) == pytest.approx(6378.137e3 + 770e3, rel=1e-12)
    assert np.linalg.norm(v) == pytest.approx(math.sqrt(398600.44e9 / np.linalg.norm(r)), rel=1e-12)
    h = np.cross(r, v)
    assert math.degrees(math.acos(h[2] / np.linalg.norm(h))) == pytest.approx(98.4, abs=1e-9)
    i0, j0, k0 = orbital_axes(r, v)
    O = np.stack([i0, j0, k0])                                       # rows: N -> O components
    X_b, Z_b = O @ R[:, 0], O @ R[:, 2]
    assert np.allclose(X_b, [math.cos(62 * D2R), 0.0, math.sin(62 * D2R)], atol=1e-12)
    assert abs(abs(Z_b[1]) - 1.0) < 1e-12
    w_O = O @ R @ w_T
    assert np.allclose(w_O, np.array([1.2535, 0.0, 2.3575]) * D2R, rtol=0, atol=1e-15)
    assert np.degrees(np.linalg.norm(w_T)) == pytest.approx(2.67, rel=2e-5)
    # node: RAAN - RA(Sun) = 150 deg (22:00 ascending node); Sun RA on 2013-09-25 is ~182 deg
    raan = math.degrees(math.atan2(h[0], -h[1])) % 360.0
    assert (raan - 150.0) % 360.0 == pytest.approx(182.0, abs=0.5)
    assert p["earth_field_model"] == 2 and p["coil_eddy_on"] == 0 and p["gravity_gradient_on"] == 1
    assert p["epoch_J2000_s"] == 433339200.0                         # 2013-09-25 00:00 UTC
    assert p["mass_kg"] == 7827.9 and p["mu_eff"] == 1.0


# --- short runs ---------------------------------------------------------------------------------

def test_envisat_short_run_dissipates_energy_by_the_eq50_power(project_fmus, tmp_path):
    """600 s of the envisat case: the Jacobi integral E = K_NI + U_NI decreases at every recorded
    step, and its change equals the integral of omega_b0 . T_eddy with eq (50)'s torque
    recomputed in numpy from the recorded field B_earth_N and attitude (1 % tolerance: trapezoid
    over 1 s on the 135 s spin; the FMU interpolates the field over each step)."""
    d, out = run_case("envisat", project_fmus, tmp_path, 600, 1)
    assert len(d["time"]) == 601
    E = d["target.K_NI_J"] + d["target.U_NI_J"]
    assert np.all(np.diff(E) < 0.0)
    M = np.diag([1.059e6, 1.059e6, 0.9315e6])
    q = np.stack([d[f"target.q_TN_{c}"] for c in "wxyz"], 1)
    w = np.stack([d[f"target.omega_TN_T.{c}"] for c in "xyz"], 1)
    B_N = np.stack([d[f"target.B_earth_N.{c}"] for c in "xyz"], 1)
    r = np.stack([d[f"target.r_TN_N.{c}"] for c in "xyz"], 1)
    v = np.stack([d[f"target.v_TN_N.{c}"] for c in "xyz"], 1)
    power = np.empty(len(w))
    for k in range(len(w)):
        R = _R(q[k])
        B = R.T @ B_N[k]
        T = np.cross(M @ np.cross(w[k], B), B)                      # seed 001 eq (50), body axes
        h = np.cross(r[k], v[k])
        n = math.sqrt(398600.44e9 / np.linalg.norm(r[k]) ** 3)
        omega_0i = R.T @ (n * h / np.linalg.norm(h))                 # orbital frame's rate, body axes
        power[k] = (w[k] - omega_0i) @ T
    t = d["time"]
    dE_truth = float(np.sum(0.5 * (power[1:] + power[:-1]) * np.diff(t)))
    assert dE_truth < 0.0
    assert E[-1] - E[0] == pytest.approx(dE_truth, rel=1e-2)
    assert 1e-3 < np.linalg.norm(B_N[0]) * 1e3 < 6e-2                # 20..60 uT: the IGRF in LEO
    s = (out / "summary.json").read_text()
    assert '"omega_target_final_deg_s"' in s


@pytest.mark.parametrize("name", GG_CASES)
def test_gravity_gradient_cases_conserve_the_jacobi_integral(name, project_fmus, tmp_path):
    """Seed 001 eq (32): with the gravity gradient alone, K_NI + U_NI is constant (1e-9 relative
    to K_NI over 1200 s at a 1 s RK4 step), while K and U_NI each vary by far more."""
    d, _ = run_case(name, project_fmus, tmp_path, 1200, 10)
    K_NI, U_NI, K = d["target.K_NI_J"], d["target.U_NI_J"], d["target.K_J"]
    E = K_NI + U_NI
    scale = float(np.max(np.abs(K_NI)))
    assert np.ptp(E) <= 1e-9 * scale, f"K_NI + U_NI varies by {np.ptp(E) / scale:.2e}"
    assert np.ptp(U_NI) > 1e3 * 1e-9 * scale                         # not vacuous
    assert np.ptp(K) > 1e3 * 1e-9 * scale


def test_paper_energy_pictures_bounded_and_unbounded(project_fmus, tmp_path):
    """Seed 001 sec. 3.4.1 as the threshold predicts, over 3 orbits: with the rates in body axes
    case 1 has K_NI < Delta U_NI = 2 n^2 (I_max - I_min) and Z_b stays near nadir; case 2 has
    K_NI >> Delta U_NI and Z_b sweeps from near nadir to near horizontal."""
    n = math.sqrt(398600.44e9 / (6378.137e3 + 770e3) ** 3)
    dU = 2 * n ** 2 * (129180.25 - 16979.74)
    angles = {}
    for name in ("envisat_gg_case1_body", "envisat_gg_case2"):
        d, _ = run_case(name, project_fmus, tmp_path, 18000, 30)
        zb = []
        for k in range(len(d["time"])):
            r = np.array([d[f"target.r_TN_N.{c}"][k] for c in "xyz"])
            R = _R([d[f"target.q_TN_{c}"][k] for c in "wxyz"])
            zb.append(math.degrees(math.acos(abs(R[:, 2] @ (-r / np.linalg.norm(r))))))
        angles[name] = (d["target.K_NI_J"][0], min(zb), max(zb))
    K1, _, z1 = angles["envisat_gg_case1_body"]
    K2, z2min, z2max = angles["envisat_gg_case2"]
    assert K1 < dU < K2
    assert z1 < 35.0
    assert z2min < 20.0 and z2max > 80.0


# --- the spin-period fit ------------------------------------------------------------------------

def test_spin_period_fit_recovers_a_linear_growth_under_orbital_ripple():
    rng = np.random.default_rng(12345)
    t = np.arange(0.0, 20 * 86400.0 + 1, 60.0)
    T0, rate = 134.7, 75.0e-3 / 86400.0                              # 75 ms/day
    orbit = 2 * math.pi / 6000.0
    T = T0 + rate * t + 0.05 * np.sin(orbit * t) + 0.01 * rng.standard_normal(t.size)
    f = rep.spin_period_fit(t, 2 * math.pi / T)
    assert f["Tdot_ms_per_day"] == pytest.approx(75.0, abs=0.05)
    assert f["T0_s"] == pytest.approx(T0, abs=2e-3)
    assert f["span_days"] == pytest.approx(20.0)
    assert f["rms_residual_s"] == pytest.approx(math.sqrt(0.05 ** 2 / 2 + 0.01 ** 2), rel=0.05)


def test_spin_period_fit_of_an_exponential_decay_is_eq62_at_mid_span():
    """omega = omega0 exp(-t/tau) (eq 61): over a span L << tau the least-squares slope of T(t)
    is T(t_mid)/tau (eq 62) to (L/tau)^2/120."""
    tau, T0 = 1500.0 * 86400.0, 134.83
    t = np.linspace(0.0, 20 * 86400.0, 28801)
    f = rep.spin_period_fit(t, (2 * math.pi / T0) * np.exp(-t / tau))
    T_mid = T0 * math.exp(10 * 86400.0 / tau)
    assert f["Tdot_ms_per_day"] == pytest.approx(1e3 * 86400.0 * T_mid / tau, rel=1e-5)


@pytest.mark.parametrize("t,w,match", [
    ([0.0], [0.1], "length >= 2"), ([0.0, 1.0], [0.1], "same length"),
    ([0.0, 1.0], [0.1, -0.1], "> 0"), ([1.0, 1.0], [0.1, 0.1], "non-zero time")])
def test_spin_period_fit_rejects_bad_input(t, w, match):
    with pytest.raises(ValueError, match=match):
        rep.spin_period_fit(t, w)
