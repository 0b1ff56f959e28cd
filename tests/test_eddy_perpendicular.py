"""Configuration perpendicular (seed 000 sec. IV.A.1, eqs 10-11, Fig. 3): coil axis perpendicular to
the line of sight.

Truths used: magpylib's exact circular-loop field and its point-dipole field (an independent field
source), central finite differences of the interaction energy -m_t . B (the force on a fixed
dipole is grad(m_t . B)) and of the loop field (the Jacobian), numpy cross products written here,
scipy minimisation for the necessity of the null-force conditions, and the symmetry of the loop
(B_rho = 0 in its plane).
"""
from __future__ import annotations

import math

import magpylib
import numpy as np
import pytest
from scipy.optimize import minimize
from scipy.spatial.transform import Rotation

from eddybrake import coil, eddy
from eddybrake.eddy import (MU0, dipole_dipole_force, eddy_force, eddy_torque, induced_moment,
                            null_force_conditions, perpendicular_parallel_field_ratio,
                            perpendicular_sphere_force_dipole, perpendicular_sphere_torque_dipole,
                            sphere_null_force_residual, sphere_tensor)

A, TURNS, CURRENT = 1.65, 500.0, 115.0          # baseline coil, seed 000 sec. II
M_C = TURNS * CURRENT * math.pi * A * A          # |m_c| [A m^2]
K_M = 0.95 * sphere_tensor(3.5e7, 2.0, 3e-3)[0][0]   # 2D-example sphere (eq 69), mu_eff M
RNG = 20261224


def _t(a):
    a = np.asarray(a, dtype=float)
    if a.ndim == 2:
        return tuple(tuple(float(x) for x in row) for row in a)
    return tuple(float(x) for x in a)


def _coil_x():
    """magpylib loop, N I ampere-turns, axis +x, centre at the origin."""
    return magpylib.current.Circle(current=TURNS * CURRENT, diameter=2 * A,
                                   orientation=Rotation.from_rotvec([0, math.pi / 2, 0]))


def _fd_jacobian(src, x, h):
    J = np.empty((3, 3))
    for j in range(3):
        e = np.zeros(3)
        e[j] = h
        J[:, j] = (src.getB(x + e) - src.getB(x - e)) / (2 * h)
    return J


def _perp(rng, r):
    """A random vector perpendicular to r."""
    v = rng.normal(size=3)
    return v - (v @ r) / (r @ r) * r


# --- the paper's "half the field", "divided by four" ----------------------------------------

@pytest.mark.parametrize("d", [2.5, 5.0, 10.0, 20.0, 50.0])
def test_field_ratio_against_magpylib_loop(d):
    """|B| in the loop's plane at rho = d over |B| on its axis at z = d: ours (elliptic integrals)
    against magpylib's loop; the dipole model gives 1/2 (the paper's "half")."""
    c = _coil_x()
    on_axis = np.linalg.norm(c.getB([d, 0.0, 0.0]))
    in_plane = np.linalg.norm(c.getB([0.0, d, 0.0]))
    assert perpendicular_parallel_field_ratio(A, d) == pytest.approx(in_plane / on_axis, rel=1e-9)
    assert perpendicular_parallel_field_ratio(A, d, "dipole") == 0.5
    m = magpylib.misc.Dipole(moment=(M_C, 0, 0))
    assert np.linalg.norm(m.getB([0, d, 0])) / np.linalg.norm(m.getB([d, 0, 0])) == pytest.approx(0.5)


def test_field_ratio_tends_to_half_as_a_over_d_squared():
    """Far from the loop the ratio tends to 1/2; the excess falls like (a/d)^2 (the loop's
    octupole correction: on the axis 1 - 3/2 (a/d)^2, in the plane 1 + 9/8 (a/d)^2 + ...)."""
    ex = [(d, perpendicular_parallel_field_ratio(A, d) - 0.5) for d in (50.0, 100.0, 200.0)]
    for d, x in ex:
        assert x == pytest.approx(0.5 * (9 / 8 + 3 / 2) * (A / d) ** 2, rel=2e-2)
    with pytest.raises(ValueError, match="model must be"):
        perpendicular_parallel_field_ratio(A, 10.0, "quadrupole")


def test_torque_quarter_of_parallel_in_the_dipole_model():
    """Same distance, rate perpendicular to both fields: the perpendicular torque (eq 6 with the
    sphere of eq 11) is a quarter of the parallel one; magpylib's dipole field and numpy cross
    products as the truth of the closed form."""
    rng = np.random.default_rng(RNG)
    dip_par = magpylib.misc.Dipole(moment=(M_C, 0, 0))
    for _ in range(50):
        d = rng.uniform(5.0, 40.0)
        r = np.array([0.0, d, 0.0])                # in the plane of a coil along +x
        w = rng.normal(size=3) * 0.1
        B = dip_par.getB(r)
        T_truth = K_M * np.cross(np.cross(w, B), B)
        T = perpendicular_sphere_torque_dipole(K_M, (M_C, 0.0, 0.0), _t(r), _t(w))
        np.testing.assert_allclose(T, T_truth, rtol=1e-9, atol=1e-12 * np.linalg.norm(T_truth))
        # parallel: the coil turned onto r, same rate component perpendicular to the field
        B_par = magpylib.misc.Dipole(moment=(0, M_C, 0)).getB(r)
        w_both = np.array([0.0, 0.0, w[2]])        # perpendicular to both fields
        T_par = K_M * np.cross(np.cross(w_both, B_par), B_par)
        T_perp = perpendicular_sphere_torque_dipole(K_M, (M_C, 0.0, 0.0), _t(r), _t(w_both))
        assert np.linalg.norm(T_perp) / np.linalg.norm(T_par) == pytest.approx(0.25, rel=1e-9)


def test_torque_ratio_exact_loop_is_the_squared_field_ratio():
    """With the exact loop field (ours and magpylib's) the perpendicular/parallel torque ratio on
    a sphere for a rate perpendicular to both fields is the squared field ratio, > 1/4 at 10 m."""
    c = _coil_x()
    M = sphere_tensor(3.5e7, 2.0, 3e-3)
    w = (0.0, 0.0, 0.1)
    for d in (5.0, 10.0, 20.0):
        B_par = _t(c.getB([d, 0, 0]))
        B_perp = _t(c.getB([0, d, 0]))
        ratio = np.linalg.norm(eddy_torque(M, w, B_perp)) / np.linalg.norm(eddy_torque(M, w, B_par))
        assert ratio == pytest.approx(perpendicular_parallel_field_ratio(A, d) ** 2, rel=1e-9)
    assert perpendicular_parallel_field_ratio(A, 10.0) ** 2 > 0.28


# --- eq (10) in configuration perpendicular -----------------------------------------------

def test_force_closed_form_against_energy_finite_differences():
    """F = grad(m_t . B_c) at fixed m_t (magpylib's dipole field, central differences) equals the
    closed form, with m_t = k_M (omega x B) of eq (11) frozen at the target's position."""
    rng = np.random.default_rng(RNG + 1)
    for _ in range(30):
        m_c = np.array([M_C, 0.0, 0.0])
        r = _perp(rng, m_c)
        r *= rng.uniform(6.0, 30.0) / np.linalg.norm(r)
        w = rng.normal(size=3) * 0.1
        dip = magpylib.misc.Dipole(moment=m_c)
        m_t = K_M * np.cross(w, dip.getB(r))
        h = 1e-4 * np.linalg.norm(r)
        F_fd = np.array([(m_t @ dip.getB(r + h * e) - m_t @ dip.getB(r - h * e)) / (2 * h)
                         for e in np.eye(3)])
        F = perpendicular_sphere_force_dipole(K_M, _t(m_c), _t(r), _t(w))
        np.testing.assert_allclose(F, F_fd, rtol=1e-6, atol=1e-7 * np.linalg.norm(F_fd) + 1e-18)
        # and eq (10) itself with the eq (11) moment in the eq (72) field
        F10 = dipole_dipole_force(_t(m_t), _t(m_c), _t(r))
        np.testing.assert_allclose(F, F10, rtol=1e-9, atol=1e-12 * np.linalg.norm(F10) + 1e-20)
        assert abs(np.dot(F, [0, 1, 0])) + abs(np.dot(F, [0, 0, 1])) <= 1e-12 * np.linalg.norm(F) + 1e-30


def test_null_force_conditions_sufficient_and_each_needed():
    """All three cosines 0 -> eq (10) force 0; breaking any one alone -> a force."""
    rng = np.random.default_rng(RNG + 2)
    for _ in range(50):
        r = rng.normal(size=3) * 5.0
        m_c = _perp(rng, r) * 1e5
        m_t = np.cross(r, m_c)
        m_t *= 1e3 / np.linalg.norm(m_t)
        cos = null_force_conditions(_t(m_t), _t(m_c), _t(r))
        assert max(abs(c) for c in cos) < 1e-12
        scale = 3 * MU0 / (4 * math.pi) * np.linalg.norm(m_t) * np.linalg.norm(m_c) / np.linalg.norm(r) ** 4
        assert np.linalg.norm(dipole_dipole_force(_t(m_t), _t(m_c), _t(r))) < 1e-12 * scale
        u = r / np.linalg.norm(r)
        tilt = Rotation.from_rotvec(0.3 * np.cross(m_c, r) / np.linalg.norm(np.cross(m_c, r)))
        for mt, mc in ((m_t + 0.3 * np.linalg.norm(m_t) * u, m_c),            # m_t . r != 0
                       (m_t, tilt.apply(m_c)),                                 # m_c . r != 0
                       (m_t + 0.3 * np.linalg.norm(m_t) * m_c / np.linalg.norm(m_c), m_c)):  # m_t . m_c
            assert np.linalg.norm(dipole_dipole_force(_t(mt), _t(mc), _t(r))) > 1e-3 * scale


def test_null_force_conditions_necessary():
    """Minimising |F(eq 10)| over the directions of both moments (scipy, many starts): every
    configuration that reaches zero force satisfies the three conditions."""
    r = (0.0, 0.0, 10.0)
    scale = 3 * MU0 / (4 * math.pi) / 10.0 ** 4          # |F| of eq (10) for unit moments ~ this

    def unit(a, b):
        return np.array([math.sin(a) * math.cos(b), math.sin(a) * math.sin(b), math.cos(a)])

    def f(x):
        F = np.array(dipole_dipole_force(_t(unit(x[0], x[1])), _t(unit(x[2], x[3])), r)) / scale
        return float(F @ F)
    rng = np.random.default_rng(RNG + 3)
    hits = 0
    for _ in range(20):
        res = minimize(f, rng.uniform(0, math.pi, 4), method="BFGS", options=dict(gtol=1e-12))
        if res.fun < 1e-12:
            hits += 1
            cos = null_force_conditions(_t(unit(*res.x[:2])), _t(unit(*res.x[2:])), r)
            assert max(abs(c) for c in cos) < 1e-4, (res.x, cos)
    assert hits >= 10


def test_fig3_sphere_null_force_with_dipole_and_exact_loop():
    """Fig. 3: coil axis perpendicular to r, rate in the plane of m_c and r -> zero force, with
    the dipole field (eq 10) and with the exact loop field (our MTT kernels eq 7 and magpylib's
    loop with a finite-difference Jacobian): in the loop's plane B_rho = 0, so Lambda maps the
    induced moment (azimuthal) to zero.  A rate out of that plane gives a force along the coil axis."""
    c = _coil_x()
    M = sphere_tensor(3.5e7, 2.0, 3e-3)
    m_c = (M_C, 0.0, 0.0)
    for d in (5.0, 10.0, 20.0):
        r = (0.0, d, 0.0)
        for w, null in (((0.05, 0.08, 0.0), True), ((0.0, 0.1, 0.0), True), ((0.0, 0.0, 0.1), False),
                        ((0.03, 0.02, 0.07), False)):
            assert (abs(sphere_null_force_residual(m_c, r, w)) < 1e-15) == null
            B, L = coil.loop_field_and_jacobian(TURNS, CURRENT, A, (0, 0, 0), (1, 0, 0), r)
            F_ours = np.array(eddy_force(M, w, B, L))
            x = np.array(r)
            B_mp, L_mp = c.getB(x), _fd_jacobian(c, x, 1e-3)
            F_mp = np.array(eddy_force(M, w, _t(B_mp), _t(L_mp)))
            Bd = coil.dipole_field(m_c, r)
            F_dip = np.array(dipole_dipole_force(induced_moment(M, w, Bd), m_c, r))
            ref = np.linalg.norm(eddy_force(M, (0, 0, 0.1), B, L))   # an out-of-plane rate
            if null:
                assert np.linalg.norm(F_ours) < 1e-12 * ref
                assert np.linalg.norm(F_mp) < 1e-6 * ref
                assert np.linalg.norm(F_dip) < 1e-12 * np.linalg.norm(
                    perpendicular_sphere_force_dipole(M[0][0], m_c, r, (0, 0, 0.1)))
            else:
                np.testing.assert_allclose(F_ours, F_mp, rtol=1e-5, atol=1e-6 * ref)
                assert abs(F_ours[1]) + abs(F_ours[2]) < 1e-9 * abs(F_ours[0])   # along the coil axis
                np.testing.assert_allclose(
                    F_dip, perpendicular_sphere_force_dipole(M[0][0], m_c, r, w), rtol=1e-9)


def test_chaser_is_torqued_about_the_line_of_sight():
    """Eq (9) in configuration perpendicular: the reaction on the chaser has a component along
    u_r, equal to -T_ct . u_r (the target torque's), which drives the chaser's roll to follow
    the target: the reason the cone law damps that roll (guidance.cone_roll_damping).  In
    configuration parallel the component is zero."""
    M = sphere_tensor(3.5e7, 2.0, 3e-3)
    r = (0.0, 10.0, 0.0)
    w = (0.0, 0.1, 0.0)                                           # target spins about r
    for axis, expect_zero in (((1.0, 0.0, 0.0), False), ((0.0, 1.0, 0.0), True)):
        B, L = coil.loop_field_and_jacobian(TURNS, CURRENT, A, (0, 0, 0), axis, r)
        F_ct, T_ct, F_tc, T_tc = eddy.eddy_interaction(M, (1, 0, 0, 0), w, B, L, r)
        along = T_tc[1]
        if expect_zero:
            assert abs(along) < 1e-15
        else:
            assert along == pytest.approx(-T_ct[1], rel=1e-12)
            assert along > 0.0                                   # same sense as the target's spin
            np.testing.assert_allclose(
                T_ct, eddy_torque(M, w, B), rtol=1e-12)


def test_bad_input():
    with pytest.raises(ValueError):
        perpendicular_parallel_field_ratio(-1.0, 10.0)


# --- the case: ssp/ariane4_perp ---------------------------------------------------------------

def test_case_ariane4_perp_short_run_stays_controlled(tmp_path):
    """ssp/ariane4_perp (built by make ssp) for 2000 s: exit 0; the coil axis stays within 1 deg of
    perpendicular to the line of sight and within 1 deg of the chaser's orbital plane; the
    distance within 1 %; the target slows down (|omega| decreasing); the parameters of the case
    (coil along body y) are those the run used."""
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    ssp = root / "ssp" / "ariane4_perp.ssp"
    if not ssp.exists():
        pytest.skip("ssp/ariane4_perp.ssp not built (make ssp)")
    out = tmp_path / "run"
    proc = subprocess.run([sys.executable, str(root / "orchestrator" / "run.py"), str(ssp), "--stop-time",
                           "2000", "--output-interval", "10", "--output-dir", str(out), "--no-report",
                           "--no-plots", "--quiet"], cwd=root, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    sys.path.insert(0, str(root / "orchestrator"))
    from results_csv import read_columns
    c = read_columns(out / "results.csv")
    axis = np.stack([c[f"chaser.coil_axis_N.{k}"] for k in "xyz"], 1)
    r = np.stack([c[f"target.r_TN_N.{k}"] - c[f"chaser.r_CN_N.{k}"] for k in "xyz"], 1)
    u = r / np.linalg.norm(r, axis=1)[:, None]
    h = np.cross(np.stack([c[f"chaser.r_CN_N.{k}"] for k in "xyz"], 1),
                 np.stack([c[f"chaser.v_CN_N.{k}"] for k in "xyz"], 1))
    h /= np.linalg.norm(h, axis=1)[:, None]
    psi = np.degrees(np.arccos(np.clip(np.sum(axis * u, 1), -1, 1)))
    assert np.max(np.abs(psi - 90.0)) < 1.0
    # the controller's output is the angle it sensed at the start of the step (Gauss-Seidel order
    # controller, target, chaser), the recorded bodies are at its end: equal within a step's turn
    np.testing.assert_allclose(c["controller.pointing_angle_deg"], psi, atol=5e-3)
    assert np.max(np.degrees(np.abs(np.arcsin(np.sum(axis * h, 1))))) < 1.0
    assert np.max(np.abs(c["controller.eps_r"])) < 0.01
    w = c["target.omega_norm_deg_s"]
    assert w[-1] < w[0] - 0.01
    assert [c[f"chaser.coil_axis_out_C.{k}"][0] for k in "xyz"] == [0.0, 1.0, 0.0]   # body y
