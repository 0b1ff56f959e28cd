"""Tests of src/eddybrake/guidance.py (seed 000 eqs 34-47, 52) against independent truths.

Truths: a numpy/scipy implementation of eqs (35)-(41) written from the paper (scipy Rotation for
the attitudes), finite differences along propagated motions, brute-force numerical integration of
the delayed zero-order-hold signal, scipy.integrate for the sampled-data loop, numpy.roots, and
analytic results for constant maneuvers.

The controller tests run on both cores (``core`` fixture): the Python reference and the compiled
step of eddybrake._ccontroller (skipped when it is not built, failing then under ``CI``); their
bit-for-bit agreement is tests/test_compiled_controller.py.
"""
from __future__ import annotations

import json
import math
import os
import random

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from eddybrake import compiled
from eddybrake import guidance as g
from eddybrake.guidance import (Controller, ControllerParams, DelayLine, Sensed, StepOutput)

RNG_SEED = 12345


@pytest.fixture(params=["python", "compiled"])
def core(request):
    """The Controller core a test runs on; 'compiled' skips (fails under CI) when the module
    eddybrake._ccontroller cannot be loaded."""
    if request.param == "compiled":
        module, reason = compiled.load("_ccontroller")
        if module is None:
            if os.environ.get("CI") and not compiled.forced_python():
                pytest.fail(f"CI: the compiled module is required: {reason}")
            pytest.skip(reason)
    return request.param


# ----------------------------------------------------------------------------------------------
# independent numpy truth of eqs 35-41
# ----------------------------------------------------------------------------------------------

def rot(q):
    """dcm_NB of a scalar-first quaternion q_BN (scipy, active rotation)."""
    return Rotation.from_quat(np.asarray(q, float), scalar_first=True).as_matrix()


def truth(s, axis_C, d, theta_d, law, mode, inertia, mass, gains, fd_dt=None):
    """Eqs (35)-(41) in numpy, written from the paper. Returns a dict."""
    R_C = rot(s.q_CN)
    R_T = rot(s.q_TN)
    r = np.subtract(s.r_TN_N, s.r_CN_N)
    rd = np.subtract(s.v_TN_N, s.v_CN_N)
    rn = np.linalg.norm(r)
    u = r / rn
    ud = rd / rn - (r @ rd) / rn**3 * r                    # bracket of eq 38
    a = np.asarray(axis_C, float) / np.linalg.norm(axis_C)
    m = R_C @ a
    w = R_C @ np.asarray(s.omega_CN_C, float)
    eps_r = (rn - d) / d                                    # eq 35
    eps_r_dot = (r @ rd) / (rn * d) if mode == "derivative" else np.linalg.norm(rd) / d
    R1, R2, R3, R4, R5 = gains
    F1 = mass * d * (R1 * eps_r + R2 * eps_r_dot) * u       # eq 39
    F2 = mass * d * R3 * np.cross(w, u)                     # eq 40
    I = np.asarray(inertia, float)
    out = dict(eps_r=eps_r, eps_r_dot=eps_r_dot, F1=F1, F2=F2, u=u, m=m, w=w,
               psi=math.acos(np.clip(m @ u, -1, 1)))
    if law == "cosine":
        eps = math.cos(theta_d) - u @ m                     # eq 36
        eps_dot = -np.cross(w, m) @ u - ud @ m              # eq 38
        T = (R4 * eps + R5 * eps_dot) * (I @ (R_C.T @ np.cross(m, u)))   # eq 41
    else:
        # instantaneous motion r(t) = r + rd t, m(t) = exp(skew(w) t) m, for the rates by FD
        def geom(t):
            rr = r + rd * t
            mm = Rotation.from_rotvec(w * t).apply(m)
            return rr / np.linalg.norm(rr), mm
        dt = fd_dt or 1e-5
        if law == "linear2d":
            def f(t):
                uu, mm = geom(t)
                ang = math.atan2(mm[0] * uu[1] - mm[1] * uu[0], mm[0] * uu[0] + mm[1] * uu[1])
                return (ang - theta_d + math.pi) % (2 * math.pi) - math.pi
            eps = f(0.0)
            eps_dot = (f(dt) - f(-dt)) / (2 * dt)
            k_C = R_C.T @ np.array([0.0, 0.0, 1.0])
            T = (R4 * eps + R5 * eps_dot) * (I @ k_C)
        else:
            def f(t):
                uu, mm = geom(t)
                return np.cross(mm, uu)
            e = f(0.0)
            e_dot = (f(dt) - f(-dt)) / (2 * dt)
            eps, eps_dot = np.linalg.norm(e), None
            out["e"], out["e_dot"] = e, e_dot
            T = I @ (R_C.T @ (R4 * e + R5 * e_dot))
    out.update(eps_theta=eps, eps_theta_dot=eps_dot, T=T)
    rel = Rotation.from_matrix(R_C.T @ R_T)
    out["eps_a"] = rel.magnitude()
    out["eps_a_dot"] = R_T @ np.asarray(s.omega_TN_T, float) - w
    return out


def random_unit_quat(rng):
    q = rng.normal(size=4)
    return tuple(q / np.linalg.norm(q))


def random_sensed(rng, d=10.0):
    r_c = rng.normal(size=3) * 7.0e6
    r_rel = rng.normal(size=3)
    r_rel *= d * rng.uniform(0.5, 1.5) / np.linalg.norm(r_rel)
    return Sensed(r_TN_N=tuple(r_c + r_rel), v_TN_N=tuple(rng.normal(size=3) * 7.5e3),
                  r_CN_N=tuple(r_c), v_CN_N=tuple(rng.normal(size=3) * 7.5e3),
                  q_CN=random_unit_quat(rng), omega_CN_C=tuple(rng.normal(size=3) * 0.05),
                  q_TN=random_unit_quat(rng), omega_TN_T=tuple(rng.normal(size=3) * 0.2))


def small_rel_velocity(s, rng, scale=0.3):
    """Same sensed state with a moderate relative velocity (keeps the FD truth accurate)."""
    v_t = np.asarray(s.v_CN_N) + rng.normal(size=3) * scale
    return s._replace(v_TN_N=tuple(v_t))


def random_inertia(rng):
    A = rng.normal(size=(3, 3))
    I = A @ A.T * 300.0 + np.diag([1500.0, 1800.0, 2100.0])
    return tuple(tuple(row) for row in I)


TAUS = (20.0, 2000.0, 700.0, 2.0, 0.5)


# ----------------------------------------------------------------------------------------------
# eqs 35-41 against the numpy truth
# ----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("law", g.POINTING_LAWS)
@pytest.mark.parametrize("mode", g.EPS_R_DOT_MODES)
def test_eqs_35_to_41_match_numpy_truth(law, mode):
    """Random geometries; tolerance 1e-12 relative for closed forms, 1e-6 for FD-based rates."""
    rng = np.random.default_rng(RNG_SEED)
    gains = g.nominal_gains(TAUS)
    for _ in range(40):
        s = small_rel_velocity(random_sensed(rng), rng)
        axis = tuple(rng.normal(size=3))
        inertia = random_inertia(rng)
        theta_d = 0.0 if law == "vector" else float(rng.uniform(-1.0, 1.0))
        if law == "cosine":
            theta_d = abs(theta_d)
        err = g.guidance_errors(s, tuple(np.asarray(axis) / np.linalg.norm(axis)), 10.0,
                                theta_d, law, mode)
        f1, f2, tq = g.maneuvers(err, gains, 1402.0, 10.0, inertia)
        tr = truth(s, axis, 10.0, theta_d, law, mode, inertia, 1402.0, gains)
        assert err.eps_r == pytest.approx(tr["eps_r"], rel=1e-12, abs=1e-14)
        assert err.eps_r_dot == pytest.approx(tr["eps_r_dot"], rel=1e-10, abs=1e-13)
        np.testing.assert_allclose(err.u_r_N, tr["u"], rtol=0, atol=1e-13)
        np.testing.assert_allclose(f1, tr["F1"], rtol=1e-10, atol=1e-10 * np.linalg.norm(tr["F1"]))
        np.testing.assert_allclose(f2, tr["F2"], rtol=1e-10, atol=1e-12 * np.linalg.norm(tr["F2"]))
        assert err.pointing_angle == pytest.approx(tr["psi"], abs=1e-7)
        assert err.eps_a == pytest.approx(tr["eps_a"], abs=1e-9)
        np.testing.assert_allclose(err.eps_a_dot_N, tr["eps_a_dot"], atol=1e-13)
        assert err.omega_c == pytest.approx(np.linalg.norm(tr["w"]), rel=1e-13)
        if law == "cosine":
            assert err.eps_theta == pytest.approx(tr["eps_theta"], abs=1e-13)
            assert err.eps_theta_dot == pytest.approx(tr["eps_theta_dot"], abs=1e-13)
            tol = 1e-10 * np.linalg.norm(tr["T"]) + 1e-12
        else:
            tol = 1e-6 * np.linalg.norm(tr["T"]) + 1e-9  # rate truth by central difference
            if law == "linear2d":
                assert err.eps_theta == pytest.approx(tr["eps_theta"], abs=1e-12)
                assert err.eps_theta_dot == pytest.approx(tr["eps_theta_dot"], abs=1e-7)
            else:
                assert err.eps_theta == pytest.approx(tr["eps_theta"], abs=1e-13)
        np.testing.assert_allclose(tq, tr["T"], rtol=0, atol=tol)


def test_force_directions():
    """F_mc1 parallel to u_r, F_mc2 perpendicular to u_r (eqs 39, 40); 1e-12 relative."""
    rng = np.random.default_rng(RNG_SEED)
    gains = g.nominal_gains(TAUS)
    for _ in range(50):
        s = random_sensed(rng)
        err = g.guidance_errors(s, (0.0, 0.0, 1.0), 10.0)
        f1, f2, _ = g.maneuvers(err, gains, 1402.0, 10.0, g.ControllerParams().inertia_C)
        u = np.asarray(err.u_r_N)
        assert np.linalg.norm(np.cross(f1, u)) <= 1e-12 * np.linalg.norm(f1)
        assert abs(np.dot(f2, u)) <= 1e-12 * np.linalg.norm(f2)
        # sign: too far (eps_r > 0, not receding) -> force toward the target
        if err.eps_r > 0.1 and err.eps_r_dot >= 0:
            assert np.dot(f1, u) > 0


def test_kernels_agree_with_guidance_errors():
    """The one-equation kernels give the same numbers as guidance_errors (1e-13)."""
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(20):
        s = small_rel_velocity(random_sensed(rng), rng)
        axis = (1.0, 0.0, 0.0)
        r = tuple(np.subtract(s.r_TN_N, s.r_CN_N))
        rd = tuple(np.subtract(s.v_TN_N, s.v_CN_N))
        R = rot(s.q_CN)
        m = tuple(R @ axis)
        w = tuple(R @ s.omega_CN_C)
        rn = np.linalg.norm(r)
        u = tuple(np.asarray(r) / rn)
        ud = tuple(np.asarray(rd) / rn - np.dot(r, rd) / rn**3 * np.asarray(r))
        for law in g.POINTING_LAWS:
            err = g.guidance_errors(s, axis, 10.0, 0.0, law)
            if law == "cosine":
                assert err.eps_theta == pytest.approx(g.pointing_error_cosine(u, m), abs=1e-13)
                assert err.eps_theta_dot == pytest.approx(
                    g.pointing_error_rate_cosine(u, ud, m, w), abs=1e-13)
            elif law == "linear2d":
                assert err.eps_theta == pytest.approx(g.pointing_error_linear2d(u, m), abs=1e-13)
                assert err.eps_theta_dot == pytest.approx(g.pointing_error_rate_linear2d(
                    r, rd, m, tuple(np.cross(w, m))), abs=1e-12)
            else:
                e = g.pointing_error_vector(u, m)
                assert err.eps_theta == pytest.approx(np.linalg.norm(e), abs=1e-13)
        assert g.distance_error(rn, 10.0) == pytest.approx(err.eps_r, abs=1e-14)
        assert g.distance_error_rate(u, rd, 10.0) == pytest.approx(err.eps_r_dot, abs=1e-14)
        assert g.distance_error_rate(u, rd, 10.0, "literal") == pytest.approx(
            np.linalg.norm(rd) / 10.0, rel=1e-15)


# ----------------------------------------------------------------------------------------------
# rates against finite differences along propagated motions
# ----------------------------------------------------------------------------------------------

def propagated(t, s0, a_rel, rng_unused=None):
    """Sensed state at t: target accelerates (a_rel) relative to a chaser in uniform motion;
    the chaser spins at its constant body rate (exact: q(t) = q0 (x) exp(omega_C t / 2))."""
    r_c = np.asarray(s0.r_CN_N) + np.asarray(s0.v_CN_N) * t
    r_t = np.asarray(s0.r_TN_N) + np.asarray(s0.v_TN_N) * t + 0.5 * a_rel * t * t
    v_t = np.asarray(s0.v_TN_N) + a_rel * t
    R = Rotation.from_quat(s0.q_CN, scalar_first=True) * Rotation.from_rotvec(
        np.asarray(s0.omega_CN_C) * t)
    Rt = Rotation.from_quat(s0.q_TN, scalar_first=True) * Rotation.from_rotvec(
        np.asarray(s0.omega_TN_T) * t)
    return s0._replace(r_TN_N=tuple(r_t), v_TN_N=tuple(v_t), r_CN_N=tuple(r_c),
                       q_CN=tuple(R.as_quat(scalar_first=True)),
                       q_TN=tuple(Rt.as_quat(scalar_first=True)))


@pytest.mark.parametrize("law", g.POINTING_LAWS)
def test_rates_match_finite_differences_along_motion(law):
    """eq 38 vs FD of eq 36; exact rate of eq 52; e_dot of the vector law; eps_r_dot (derivative
    reading) vs FD of eq 35.  Central differences, dt = 1e-3 s: tolerance 1e-6 abs."""
    rng = np.random.default_rng(RNG_SEED + 1)
    dt = 1e-3
    for _ in range(20):
        s0 = random_sensed(rng)
        s0 = s0._replace(r_CN_N=(0.0, 0.0, 0.0), r_TN_N=tuple(np.subtract(s0.r_TN_N, s0.r_CN_N)))
        s0 = small_rel_velocity(s0, rng, scale=0.5)
        a_rel = rng.normal(size=3) * 0.05
        axis = tuple(np.asarray(rng.normal(size=3)) / np.linalg.norm(rng.normal(size=3)))
        axis = tuple(np.asarray(axis) / np.linalg.norm(axis))
        f = lambda t: g.guidance_errors(propagated(t, s0, a_rel), axis, 10.0, 0.0, law)
        e0, ep, em = f(0.0), f(dt), f(-dt)
        assert e0.eps_r_dot == pytest.approx((ep.eps_r - em.eps_r) / (2 * dt), abs=1e-7)
        if law in ("cosine", "linear2d"):
            fd = (ep.eps_theta - em.eps_theta) / (2 * dt)
            assert e0.eps_theta_dot == pytest.approx(fd, abs=1e-6)
        else:
            # e = m x u in N: rebuild it from the outputs and difference it
            def e_of(t):
                st = propagated(t, s0, a_rel)
                m = rot(st.q_CN) @ axis
                r = np.subtract(st.r_TN_N, st.r_CN_N)
                return np.cross(m, r / np.linalg.norm(r))
            fd_vec = (e_of(dt) - e_of(-dt)) / (2 * dt)
            R = rot(s0.q_CN)
            e_dot_N = R @ np.asarray(e0.d_C)
            np.testing.assert_allclose(e_dot_N, fd_vec, atol=1e-6)
            assert e0.eps_theta_dot == pytest.approx((ep.eps_theta - em.eps_theta) / (2 * dt),
                                                     abs=1e-6)


def test_literal_eps_r_dot_is_speed_over_d():
    """eq 37 read literally: |r_dot|/d >= 0 even when approaching (SEED-NOTES fact 3)."""
    s = Sensed((10.0, 0, 0), (-0.2, 0.1, 0), (0, 0, 0), (0, 0, 0), (1, 0, 0, 0), (0, 0, 0),
               (1, 0, 0, 0), (0, 0, 0))
    lit = g.guidance_errors(s, (1, 0, 0), 8.0, eps_r_dot_mode="literal").eps_r_dot
    der = g.guidance_errors(s, (1, 0, 0), 8.0, eps_r_dot_mode="derivative").eps_r_dot
    assert lit == pytest.approx(math.hypot(0.2, 0.1) / 8.0, rel=1e-15)
    assert der == pytest.approx(-0.2 / 8.0, rel=1e-15)


# ----------------------------------------------------------------------------------------------
# the three pointing laws: planar reduction, eq 57, theta_d
# ----------------------------------------------------------------------------------------------

def planar_state(theta_r, theta_c, r_dot_perp, omega_z, dist=10.0):
    """Planar geometry about z of N; coil axis C = x_C; chaser attitude a rotation about z."""
    u = np.array([math.cos(theta_r), math.sin(theta_r), 0.0])
    perp = np.array([-math.sin(theta_r), math.cos(theta_r), 0.0])
    q = (math.cos(theta_c / 2), 0.0, 0.0, math.sin(theta_c / 2))
    return Sensed(tuple(dist * u), tuple(r_dot_perp * perp + 0.01 * u), (0, 0, 0), (0, 0, 0),
                  q, (0.0, 0.0, omega_z), (1, 0, 0, 0), (0, 0, 0.1))


@pytest.mark.parametrize("eps", [1e-1, 1e-2, 1e-3])
def test_vector_law_reduces_to_linear2d_to_first_order(eps):
    """Planar motion: T_vector - T_linear2d bounded by the Taylor remainders
    |sin x - x| <= x^3/6, |cos x - 1| <= x^2/2 (so they agree to first order in eps)."""
    inertia = ((1631.0, 0, 0), (0, 2128.0, 0), (0, 0, 1700.0))
    gains = g.nominal_gains(TAUS)
    theta_c = 0.7
    s = planar_state(theta_c + eps, theta_c, 0.05, 0.002)
    e_lin = g.guidance_errors(s, (1, 0, 0), 10.0, 0.0, "linear2d")
    e_vec = g.guidance_errors(s, (1, 0, 0), 10.0, 0.0, "vector")
    assert e_lin.eps_theta == pytest.approx(eps, abs=1e-14)
    assert e_vec.eps_theta == pytest.approx(math.sin(eps), abs=1e-14)
    t_lin = np.asarray(g.maneuvers(e_lin, gains, 1402.0, 10.0, inertia)[2])
    t_vec = np.asarray(g.maneuvers(e_vec, gains, 1402.0, 10.0, inertia)[2])
    x, xd = e_lin.eps_theta, e_lin.eps_theta_dot
    bound = (gains[3] * x**3 / 6 + gains[4] * abs(xd) * x**2 / 2) * 1700.0
    assert np.linalg.norm(t_vec - t_lin) <= bound * (1 + 1e-9) + 1e-12
    # torque along z only in the planar case
    assert abs(t_vec[0]) + abs(t_vec[1]) <= 1e-12 * np.linalg.norm(t_vec)


def test_linear2d_torque_is_eq57():
    """I_c^-1 T_mc1 = (eps R_m4 + eps_dot R_m5) k for any attitude and full inertia (1e-12)."""
    rng = np.random.default_rng(RNG_SEED)
    gains = g.nominal_gains(TAUS)
    for _ in range(20):
        s = small_rel_velocity(random_sensed(rng), rng)
        inertia = random_inertia(rng)
        err = g.guidance_errors(s, (0.0, 1.0, 0.0), 10.0, 0.3, "linear2d")
        tq = g.maneuvers(err, gains, 1402.0, 10.0, inertia)[2]
        acc_N = rot(s.q_CN) @ np.linalg.solve(np.asarray(inertia), tq)
        expect = (gains[3] * err.eps_theta + gains[4] * err.eps_theta_dot) * np.array([0, 0, 1.0])
        np.testing.assert_allclose(acc_N, expect, atol=1e-12 * (1 + np.linalg.norm(expect)))


def test_linear2d_signed_and_theta_d():
    """eq 52 sign: u_r at +0.2 rad from m_hat about z -> +0.2; theta_d shifts it."""
    s = planar_state(1.2, 1.0, 0.0, 0.0)
    assert g.guidance_errors(s, (1, 0, 0), 10.0, 0.0, "linear2d").eps_theta == pytest.approx(0.2)
    assert g.guidance_errors(s, (1, 0, 0), 10.0, 0.2, "linear2d").eps_theta == pytest.approx(
        0.0, abs=1e-14)
    s = planar_state(1.0, 1.2, 0.0, 0.0)
    assert g.guidance_errors(s, (1, 0, 0), 10.0, 0.0, "linear2d").eps_theta == pytest.approx(-0.2)
    # wrap: +179 deg - (-179 deg) is -2 deg
    s = planar_state(math.radians(179), math.radians(-179), 0.0, 0.0)
    assert g.guidance_errors(s, (1, 0, 0), 10.0, 0.0, "linear2d").eps_theta == pytest.approx(
        math.radians(-2))
    # cosine law with theta_d: zero on the cone
    assert g.pointing_error_cosine((1, 0, 0), (math.cos(0.4), math.sin(0.4), 0), 0.4) == \
        pytest.approx(0.0, abs=1e-15)


def test_vector_law_rejects_theta_d_off_its_cone_range_and_linear2d_rejects_axis_on_z():
    s = planar_state(1.2, 1.0, 0.0, 0.0)
    for bad in (-0.1, 0.5 * math.pi + 1e-9, 3.0):      # a cone half-angle: [0, pi/2]
        with pytest.raises(ValueError, match=r"desired_angle_rad must be in \[0, pi/2\] rad"):
            g.guidance_errors(s, (1, 0, 0), 10.0, bad, "vector")
    with pytest.raises(ValueError, match="coil axis off the z axis"):
        g.guidance_errors(s, (0, 0, 1), 10.0, 0.0, "linear2d")
    with pytest.raises(ValueError, match="pointing_law must be one of"):
        g.guidance_errors(s, (1, 0, 0), 10.0, 0.0, "sine")


@pytest.mark.parametrize("theta_d", [math.pi / 2, 0.4, 1e-3])
@pytest.mark.parametrize("mode", g.EPS_R_DOT_MODES)
def test_vector_law_at_theta_d_matches_numpy_truth(theta_d, mode):
    """The vector law at a desired angle: the coil pointed at m_d, the direction at theta_d from
    u_r in the chaser's orbital plane, built here with numpy (m_d . u_r = cos theta_d,
    m_d . h = 0, unit, on the side of h x u_r); e = m_hat x m_d; e_dot by central differences
    along the instantaneous motion (r + r_dot t, the chaser turning at omega_c, h fixed); the
    torque of eq (41) with p = e, q = e_dot."""
    rng = np.random.default_rng(RNG_SEED + 7)
    gains = g.nominal_gains(TAUS)
    R1, R2, R3, R4, R5 = gains
    for _ in range(40):
        s = small_rel_velocity(random_sensed(rng), rng)
        a = rng.normal(size=3)
        a /= np.linalg.norm(a)
        inertia = random_inertia(rng)
        err = g.guidance_errors(s, tuple(a), 10.0, theta_d, "vector", mode)
        tq = g.maneuvers(err, gains, 1402.0, 10.0, inertia)[2]
        R_C = rot(s.q_CN)
        r = np.subtract(s.r_TN_N, s.r_CN_N)
        rd = np.subtract(s.v_TN_N, s.v_CN_N)
        h = np.cross(s.r_CN_N, s.v_CN_N)
        m = R_C @ a
        w = R_C @ np.asarray(s.omega_CN_C, float)

        def m_d_at(t):
            uu = (r + rd * t) / np.linalg.norm(r + rd * t)
            hp = h - (h @ uu) * uu                      # h projected off u_r
            p = np.cross(hp, uu) / np.linalg.norm(np.cross(hp, uu))
            return math.cos(theta_d) * uu + math.sin(theta_d) * p, uu

        md, u = m_d_at(0.0)
        assert md @ u == pytest.approx(math.cos(theta_d), abs=1e-12)
        p_part = md - math.cos(theta_d) * u          # sin(theta_d) p: perpendicular to h and u_r
        assert p_part @ h == pytest.approx(0.0, abs=1e-12 * np.linalg.norm(h))
        assert np.linalg.norm(md) == pytest.approx(1.0, abs=1e-14)
        assert np.cross(h, u) @ md >= 0.0

        def e_at(t):
            return np.cross(Rotation.from_rotvec(w * t).apply(m), m_d_at(t)[0])
        dt = 1e-5
        e, e_dot = e_at(0.0), (e_at(dt) - e_at(-dt)) / (2 * dt)
        np.testing.assert_allclose(R_C @ np.asarray(err.p_C), e, atol=1e-12)
        np.testing.assert_allclose(R_C @ np.asarray(err.d_C), e_dot, atol=1e-6 * (1 + np.linalg.norm(e_dot)))
        assert err.eps_theta == pytest.approx(np.linalg.norm(e), abs=1e-13)
        assert err.pointing_angle == pytest.approx(math.acos(np.clip(m @ u, -1, 1)), abs=1e-7)
        T = np.asarray(inertia) @ (R_C.T @ (R4 * e + R5 * e_dot))
        np.testing.assert_allclose(tq, T, atol=1e-6 * np.linalg.norm(T) + 1e-9)
        m_d, m_d_dot = g.desired_coil_axis(tuple(u), tuple((rd - (u @ rd) * u) / np.linalg.norm(r)),
                                           s.r_CN_N, s.v_CN_N, theta_d)
        np.testing.assert_allclose(m_d, md, atol=1e-13)
        np.testing.assert_allclose(m_d_dot, (m_d_at(dt)[0] - m_d_at(-dt)[0]) / (2 * dt), atol=1e-8)


def test_vector_law_at_theta_d_zero_on_target_and_degenerate_axis():
    """Along-track line of sight in an equatorial orbit: m_d = -radial at pi/2, zero error there
    and zero torque; a line of sight along the orbit normal has no such direction: ValueError."""
    r_c, v_c = (7.0e6, 0.0, 0.0), (0.0, 7.5e3, 0.0)
    u = (0.0, 1.0, 0.0)
    m_d, _ = g.desired_coil_axis(u, (0.0, 0.0, 0.0), r_c, v_c, math.pi / 2)
    np.testing.assert_allclose(m_d, (-1.0, 0.0, 0.0), atol=1e-16)
    m_d, _ = g.desired_coil_axis(u, (0.0, 0.0, 0.0), r_c, v_c, 0.3)
    np.testing.assert_allclose(m_d, (-math.sin(0.3), math.cos(0.3), 0.0), atol=1e-16)
    # chaser body axes = N, coil along -x of N: on target, no torque
    s = Sensed((7.0e6, 10.0, 0.0), v_c, r_c, v_c, (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0),
               (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    err = g.guidance_errors(s, (-1.0, 0.0, 0.0), 10.0, math.pi / 2, "vector")
    assert err.eps_theta < 1e-16 and err.pointing_angle == pytest.approx(math.pi / 2)   # cos(pi/2)
    with pytest.raises(ValueError, match="line of sight off the chaser's orbit normal"):
        g.guidance_errors(s._replace(r_TN_N=(7.0e6, 0.0, 10.0)), (-1.0, 0.0, 0.0), 10.0,
                          math.pi / 2, "vector")


def test_cosine_law_is_quadratic_in_pointing_angle():
    """SEED-NOTES fact 2: eps_theta = 1 - cos(psi) for theta_d = 0 and |m x u| = sin(psi)."""
    for psi in (1e-3, 0.1, 1.0):
        s = planar_state(0.3 + psi, 0.3, 0.0, 0.0)
        err = g.guidance_errors(s, (1, 0, 0), 10.0, 0.0, "cosine")
        assert err.eps_theta == pytest.approx(1 - math.cos(psi), rel=1e-9)
        assert err.pointing_angle == pytest.approx(psi, rel=1e-12)


# ----------------------------------------------------------------------------------------------
# delay line
# ----------------------------------------------------------------------------------------------

def brute_average(times, values, tau, a, b, n_cells):
    """Midpoint rule of the delayed ZOH signal on [a, b] with n_cells cells (full history)."""
    times = np.asarray(times)
    values = np.asarray(values)
    t = a + (np.arange(n_cells) + 0.5) * (b - a) / n_cells
    idx = np.searchsorted(times, t - tau, side="right") - 1
    y = np.where((idx >= 0)[:, None], values[np.clip(idx, 0, None)], 0.0)
    return y.mean(axis=0), y


@pytest.mark.parametrize("tau_in_h", [0.0, 1.5, 2.0, 0.25, 3.0])
def test_delay_line_exact_on_uniform_steps(tau_in_h):
    """h = 1 s, delays 0, 1.5 h, 2 h, ...: brute-force midpoint integration on 2000 cells per
    step is exact here (jumps fall on cell edges), so tolerance 1e-12."""
    rng = np.random.default_rng(RNG_SEED)
    h, tau = 1.0, tau_in_h * 1.0
    line = DelayLine(tau, 3)
    times, values = [], []
    for k in range(30):
        t = k * h
        c = tuple(rng.normal(size=3))
        line.push(t, c)
        times.append(t)
        values.append(c)
        got = line.average(t, t + h)
        exp, _ = brute_average(times, values, tau, t, t + h, 2000)
        np.testing.assert_allclose(got, exp, rtol=0, atol=1e-12)
        line.release(t + h)
        # explicit values: tau = 0 -> the command of t itself; 2h -> command of t - 2h;
        # 1.5h -> mean of commands at t - 2h and t - h
        if tau_in_h == 0.0:
            np.testing.assert_allclose(got, c, atol=1e-15)
        if tau_in_h == 2.0:
            np.testing.assert_allclose(got, values[k - 2] if k >= 2 else (0, 0, 0), atol=1e-15)
        if tau_in_h == 1.5 and k >= 2:
            np.testing.assert_allclose(got, 0.5 * (np.add(values[k - 2], values[k - 1])),
                                       atol=1e-15)
        if tau_in_h == 1.5 and k == 1:
            np.testing.assert_allclose(got, 0.5 * np.asarray(values[0]), atol=1e-15)


def test_delay_line_variable_steps_and_memory():
    """Random step sizes and delay: vs brute force with 1e5 cells; the midpoint error is at most
    (number of jumps) * (max jump) * cell / (b - a).  Memory stays <= ceil(tau/h_min) + 2."""
    rng = np.random.default_rng(RNG_SEED)
    tau = 2.345
    line = DelayLine(tau, 2)
    times, values = [], []
    t = 0.3
    h_min = 0.2
    max_len = 0
    for _ in range(200):
        h = float(rng.uniform(h_min, 1.5))
        c = tuple(rng.normal(size=2))
        line.push(t, c)
        times.append(t)
        values.append(c)
        n = 100_000
        got = line.average(t, t + h)
        exp, _ = brute_average(times, values, tau, t, t + h, n)
        jumps = sum(1 for tk in times if t < tk + tau < t + h) + 1
        span = np.ptp(np.asarray(values), axis=0).max() + np.abs(values).max()
        assert np.max(np.abs(np.subtract(got, exp))) <= jumps * span / n + 1e-13
        # the pieces cover the interval exactly
        pieces = line.pieces(t, t + h)
        zero_part = max(0.0, min(t + h, times[0] + tau) - t)
        assert sum(p[0] for p in pieces) + zero_part == pytest.approx(h, abs=1e-12)
        line.release(t + h)
        max_len = max(max_len, len(line))
        t += h
    assert max_len <= math.ceil(tau / h_min) + 2


def test_delay_line_state_roundtrip_and_released_query():
    line = DelayLine(1.5, 2)
    for k in range(10):
        line.push(0.5 * k, (k, -k))
        line.release(0.5 * k + 0.5)
    state = json.loads(json.dumps(line.get_state()))
    other = DelayLine(1.5, 2)
    other.set_state(state)
    assert other.average(5.0, 5.5) == line.average(5.0, 5.5)
    assert other.get_state() == line.get_state()
    with pytest.raises(ValueError, match="interval start t0 must be >="):
        line.average(1.0, 1.5)
    with pytest.raises(ValueError, match="sample time t must be >"):
        line.push(4.5, (0, 0))
    with pytest.raises(ValueError, match="delay_s must be >= 0 s"):
        DelayLine(-1.0)
    with pytest.raises(ValueError, match="DelayLine state is for delay_s"):
        DelayLine(1.0, 2).set_state(state)


# ----------------------------------------------------------------------------------------------
# controller: timing, inaccuracy, determinism, Delta-V
# ----------------------------------------------------------------------------------------------

def trajectory_state(t):
    """A smooth synthetic sensed trajectory (not a dynamics solution; only for the controller)."""
    ang = 0.01 * t
    r_rel = np.array([10.0 + 0.5 * math.sin(0.05 * t), 1.0 * math.cos(0.03 * t), 0.3])
    return Sensed(tuple(7.0e6 * np.array([math.cos(ang), math.sin(ang), 0.0]) + r_rel),
                  (0.0, 7.5e3, 0.01 * math.cos(0.05 * t)),
                  tuple(7.0e6 * np.array([math.cos(ang), math.sin(ang), 0.0])), (0.0, 7.5e3, 0.0),
                  tuple(Rotation.from_rotvec([0.1 * math.sin(0.02 * t), 0.05, 0.01 * t])
                        .as_quat(scalar_first=True)),
                  (0.01, -0.02, 0.03 * math.cos(0.1 * t)), (1.0, 0.0, 0.0, 0.0), (0.1, 0.1, 0.1))


def run(ctrl, t0, steps, hs):
    outs = []
    t = t0
    for k in range(steps):
        h = hs[k % len(hs)]
        outs.append(ctrl.step(t, h, trajectory_state(t)))
        t += h
    return outs, t


PARAMS = dict(tau_m1=20.0, tau_m2=2000.0, tau_m3=700.0, tau_m4=2.0, tau_m5=0.5,
              coil_axis_C=(1.0, 0.0, 0.0), delay_s=1.3, chi_cm=0.01, seed=7)


def test_determinism_and_state_restore_mid_run(core):
    """Same seed -> identical outputs; save (through JSON) at step 20, restore into a fresh
    controller -> bit-identical continuation."""
    hs = [0.7, 1.0, 0.4]
    a, _ = run(Controller(PARAMS, core=core), 0.0, 50, hs)
    b, _ = run(Controller(PARAMS, core=core), 0.0, 50, hs)
    assert a == b
    c1 = Controller(PARAMS, core=core)
    first, t_mid = run(c1, 0.0, 20, hs)
    saved = json.loads(json.dumps(c1.get_state()))
    rest1 = [c1.step(t, h, trajectory_state(t)) for t, h in zip(
        np.cumsum([t_mid] + [hs[(20 + k) % 3] for k in range(29)]).tolist(),
        [hs[(20 + k) % 3] for k in range(30)])]
    c2 = Controller(PARAMS, core=core)
    c2.set_state(saved)
    assert c2.last_output == first[-1]
    rest2 = [c2.step(o.t, o.h, trajectory_state(o.t)) for o in rest1]
    assert rest1 == rest2
    assert first + rest1 == a  # same as the uninterrupted run
    # a different seed gives a different sequence
    d, _ = run(Controller(dict(PARAMS, seed=8), core=core), 0.0, 5, hs)
    assert d[0].chi != a[0].chi


def test_chi_is_eq46_from_stdlib_random(core):
    """The five draws per sample are sqrt(3)(2 RND - 1) chi_cm from random.Random(seed)."""
    ctrl = Controller(PARAMS, core=core)
    outs, _ = run(ctrl, 0.0, 10, [1.0])
    ref = random.Random(PARAMS["seed"])
    for o in outs:
        expect = tuple(math.sqrt(3) * (2 * ref.random() - 1) * PARAMS["chi_cm"] for _ in range(5))
        assert o.chi == pytest.approx(expect, abs=1e-17)


def test_chi_statistics():
    """eq 45: mean 0, RMS chi_cm over 1e5 draws.  Tolerances 5 sigma: mean sigma = chi_cm/sqrt(N)
    (|mean| < 0.016 chi_cm); the mean of chi^2 has sigma sqrt(0.8/N) chi_cm^2 (RMS within 0.7%);
    support within +-sqrt(3) chi_cm."""
    chi_cm = 0.01
    rng = random.Random(RNG_SEED)
    x = np.array([g.draw_chi(rng, chi_cm) for _ in range(100_000)])
    assert abs(x.mean()) < 5 * chi_cm / math.sqrt(x.size)
    assert math.sqrt(np.mean(x * x)) == pytest.approx(chi_cm, rel=5 * math.sqrt(0.8 / x.size) / 2)
    assert np.abs(x).max() <= math.sqrt(3) * chi_cm


@pytest.mark.parametrize("mode", g.INACCURACY_MODES)
def test_inaccuracy_modes_with_no_delay(mode, core):
    """delay 0: executed = command of t with (1+chi_i) on each gain (eq 44) or on each maneuver
    (eq 47), against the numpy truth (1e-10 relative)."""
    p = dict(PARAMS, delay_s=0.0, chi_cm=0.05, inaccuracy_mode=mode)
    ctrl = Controller(p, core=core)
    gains = np.asarray(g.nominal_gains((20.0, 2000.0, 700.0, 2.0, 0.5)))
    inertia = ControllerParams().inertia_C
    for k in range(5):
        t = 1.0 * k
        s = trajectory_state(t)
        o = ctrl.step(t, 1.0, s)
        chi = np.asarray(o.chi)
        nom = truth(s, (1, 0, 0), 10.0, 0.0, "cosine", "derivative", inertia, 1402.0, gains)
        np.testing.assert_allclose(o.F_mc1_cmd_N, nom["F1"], rtol=1e-10)
        if mode == "gains":
            tr = truth(s, (1, 0, 0), 10.0, 0.0, "cosine", "derivative", inertia, 1402.0,
                       gains * (1 + chi))
            exp = tr["F1"], tr["F2"], tr["T"]
        else:
            exp = (1 + chi[0]) * nom["F1"], (1 + chi[1]) * nom["F2"], (1 + chi[2]) * nom["T"]
        for got, e in zip((o.F_mc1_N, o.F_mc2_N, o.T_mc1_C), exp):
            np.testing.assert_allclose(got, e, rtol=1e-10, atol=1e-12 * np.linalg.norm(e))


def test_no_delay_no_inaccuracy_executes_command(core):
    ctrl = Controller(dict(PARAMS, delay_s=0.0, chi_cm=0.0), core=core)
    for k in range(5):
        o = ctrl.step(0.5 * k, 0.5, trajectory_state(0.5 * k))
        assert o.F_mc1_N == pytest.approx(o.F_mc1_cmd_N, abs=1e-15)
        assert o.F_mc2_N == pytest.approx(o.F_mc2_cmd_N, abs=1e-15)
        assert o.T_mc1_C == pytest.approx(o.T_mc1_cmd_C, abs=1e-15)


def test_delay_through_controller_is_2h_exact(core):
    """delay = 2 h: the executed maneuver over [t_k, t_k + h] is the command of t_{k-2}."""
    ctrl = Controller(dict(PARAMS, delay_s=2.0, chi_cm=0.0), core=core)
    outs = [ctrl.step(float(k), 1.0, trajectory_state(float(k))) for k in range(8)]
    for k, o in enumerate(outs):
        exp = outs[k - 2].F_mc1_cmd_N if k >= 2 else (0.0, 0.0, 0.0)
        assert o.F_mc1_N == pytest.approx(exp, abs=1e-15)


def constant_state():
    """Fixed geometry with eps_r = 0.2, a pointing error and a spinning chaser."""
    q = tuple(Rotation.from_rotvec([0.0, 0.2, 0.1]).as_quat(scalar_first=True))
    u = np.array([0.6, -0.48, 0.64])
    return Sensed(tuple(12.0 * u), (0.0, 0.0, 0.0), (0, 0, 0), (0, 0, 0), q,
                  (0.01, 0.02, 0.03), (1, 0, 0, 0), (0, 0, 0.17))


@pytest.mark.parametrize("delay", [0.0, 1.5, 2.0])
def test_delta_v_constant_maneuver(delay, core):
    """eq 42, hand-integrated: a constant command starts at delay and runs to T:
    dv = (|F1| + |F2|)/m (T - delay) + |T|/(d_th m)(T - delay); combined: |F1 + F2| =
    sqrt(|F1|^2 + |F2|^2) since F1 is perpendicular to F2.  Tolerance 1e-12 relative."""
    p = dict(PARAMS, delay_s=delay, chi_cm=0.0, d_th_m=1.65)
    ctrl = Controller(p, core=core)
    s = constant_state()
    hs = [1.0, 0.5, 0.25, 1.25]
    t = 0.0
    for k in range(16):
        o = ctrl.step(t, hs[k % 4], s)
        t += hs[k % 4]
    tr = truth(s, (1, 0, 0), 10.0, 0.0, "cosine", "derivative", ControllerParams().inertia_C,
               1402.0, g.nominal_gains((20.0, 2000.0, 700.0, 2.0, 0.5)))
    f1, f2, tq = (np.linalg.norm(tr[k]) for k in ("F1", "F2", "T"))
    dur = t - delay
    expect = (f1 + f2) / 1402.0 * dur + tq / (1.65 * 1402.0) * dur
    expect_comb = math.hypot(f1, f2) / 1402.0 * dur + tq / (1.65 * 1402.0) * dur
    assert o.dv_printed == pytest.approx(expect, rel=1e-12)
    assert o.dv_combined == pytest.approx(expect_comb, rel=1e-12)
    assert o.dv_combined < o.dv_printed


def test_delta_v_integrates_norm_not_norm_of_average(core):
    """Commands alternate sign each step and the delay is h/2: the executed average over a step
    is ~0, but int |F| dt is not.  Truth: brute-force integral of |y(t)| on a fine grid."""
    h, delay = 1.0, 0.5
    ctrl = Controller(dict(PARAMS, delay_s=delay, chi_cm=0.0, tau_m3=math.inf,
                           tau_m4=math.inf, tau_m5=math.inf), core=core)
    u = np.array([0.6, -0.48, 0.64])
    s_far = Sensed(tuple(12.0 * u), (0, 0, 0), (0, 0, 0), (0, 0, 0), (1, 0, 0, 0), (0, 0, 0),
                   (1, 0, 0, 0), (0, 0, 0))
    s_near = s_far._replace(r_TN_N=tuple(8.0 * u))
    times, values = [], []
    for k in range(12):
        s = s_far if k % 2 == 0 else s_near
        o = ctrl.step(k * h, h, s)
        times.append(k * h)
        values.append(o.F_mc1_cmd_N)
    _, y = brute_average(times, values, delay, 0.0, 12 * h, 12_000)
    integral = np.linalg.norm(y, axis=1).mean() * 12 * h
    assert o.dv_printed == pytest.approx(integral / 1402.0, rel=1e-12)
    assert np.linalg.norm(o.F_mc1_N) < 1e-12 * np.linalg.norm(values[0])


def test_step_rejects_time_going_back(core):
    ctrl = Controller(PARAMS, core=core)
    ctrl.step(0.0, 1.0, trajectory_state(0.0))
    with pytest.raises(ValueError, match=r"t must be >= 1.0 s"):
        ctrl.step(0.5, 1.0, trajectory_state(0.5))
    with pytest.raises(ValueError, match="h must be > 0 s"):
        ctrl.step(1.0, 0.0, trajectory_state(1.0))
    bad = trajectory_state(1.0)._replace(omega_CN_C=(0.0, float("nan"), 0.0))
    with pytest.raises(ValueError, match="sensed.omega_CN_C must be finite"):
        ctrl.step(1.0, 1.0, bad)


@pytest.mark.parametrize("name,value,message", [
    ("tau_m1", -1.0, "tau_m1 must be > 0 s (inf allowed), got -1.0"),
    ("tau_m5", 0.0, "tau_m5 must be > 0 s (inf allowed), got 0.0"),
    ("mass_kg", -5.0, "mass_kg must be > 0 kg and finite, got -5.0"),
    ("desired_distance_m", 0.0, "desired_distance_m must be > 0 m and finite, got 0.0"),
    ("d_th_m", float("nan"), "d_th_m must be > 0 m and finite, got nan"),
    ("delay_s", -0.1, "delay_s must be >= 0 s and finite, got -0.1"),
    ("chi_cm", 0.7, "chi_cm must be in [0, 0.57735], got 0.7"),
    ("desired_angle_rad", 4.0, "desired_angle_rad must be in [-pi, pi] rad, got 4.0"),
    ("pointing_law", "sine", "pointing_law must be one of ('cosine', 'linear2d', 'vector'), "
                             "got 'sine'"),
    ("eps_r_dot_mode", "abs", "eps_r_dot_mode must be one of"),
    ("inaccuracy_mode", "x", "inaccuracy_mode must be one of"),
    ("seed", 1.5, "seed must be an integer, got 1.5"),
    ("coil_axis_C", (0.0, 0.0, 0.0), "coil_axis_C must be a finite non-zero 3-vector"),
    ("inertia_C", ((1, 0, 0), (0, 1, 0), (0, 0, -1)), "inertia_C must be positive definite"),
    ("inertia_C", ((1, 0.5, 0), (0, 1, 0), (0, 0, 1)), "inertia_C must be symmetric"),
])
def test_parameter_validation_messages(name, value, message):
    with pytest.raises(ValueError) as exc:
        Controller({name: value})
    assert message in str(exc.value)


def test_parameter_combinations_and_unknown_names():
    for bad in (-0.1, 2.0):
        with pytest.raises(ValueError, match=r"desired_angle_rad must be in \[0, pi/2\] rad with "
                                             "pointing_law 'vector'"):
            Controller(dict(pointing_law="vector", desired_angle_rad=bad))
    Controller(dict(pointing_law="vector", desired_angle_rad=0.5 * math.pi))   # configuration perp
    with pytest.raises(ValueError, match=r"unknown controller parameter\(s\) \['tau_m6'\]"):
        Controller(dict(tau_m6=1.0))
    Controller(dict(tau_m3=math.inf))  # inf switches a term off


def test_state_is_plain_data(core):
    ctrl = Controller(PARAMS, core=core)
    run(ctrl, 0.0, 3, [1.0])
    state = ctrl.get_state()

    def plain(x):
        if isinstance(x, (tuple, list)):
            return all(plain(y) for y in x)
        return x is None or isinstance(x, (int, float, str))
    assert plain(state)
    with pytest.raises(ValueError, match="controller state must be"):
        ctrl.set_state(("other", 1, 0, 0, 0, 0, None, None, None))


# ----------------------------------------------------------------------------------------------
# sampled-data stability of the distance loop (SEED-NOTES fact 4)
# ----------------------------------------------------------------------------------------------

def brute_one_step_map(k, c, h, tau):
    """One-step map of the sampled loop x'' = a(t), a(t) = u(t - tau), u held from each sample
    u_j = -k x(t_j) - c v(t_j), built by integrating with scipy (DOP853) from unit states.
    State: (x, v, u_{-1}, ..., u_{-M}), u_{-j} the command sampled at t = -j h."""
    M = int(math.ceil(tau / h)) + 1
    n = 2 + M
    phi = np.zeros((n, n))
    for col in range(n):
        z = np.eye(n)[col]
        x, v = z[0], z[1]
        t_s = [-(j + 1) * h for j in range(M)][::-1] + [0.0]
        u_s = list(z[2:][::-1]) + [-k * x - c * v]
        edges = sorted({0.0, h} | {ts + tau for ts in t_s if 0.0 < ts + tau < h})
        y = np.array([x, v])
        for a_, b_ in zip(edges, edges[1:]):
            mid = 0.5 * (a_ + b_) - tau
            idx = int(np.searchsorted(t_s, mid, side="right")) - 1
            acc = u_s[idx] if idx >= 0 else 0.0
            sol = solve_ivp(lambda t, yy: [yy[1], acc], (a_, b_), y, method="DOP853",
                            rtol=1e-12, atol=1e-14)
            y = sol.y[:, -1]
        phi[:, col] = np.concatenate([y, [u_s[-1]], z[2:2 + M - 1]])
    return phi


@pytest.mark.parametrize("k,c,h,tau", [
    (1 / 400, 5e-4, 1.0, 0.0), (1 / 400, 5e-4, 1.0, 1.5), (1 / 400, 5e-4, 1.0, 2.0),
    (1 / 400, 5e-4, 0.7, 2.0), (1 / 25, 1e-3, 1.0, 0.3), (0.04, 0.5, 0.1, 0.25),
    (1 / 400, 0.05, 1.0, 2.0), (2.0, 3.0, 0.1, 0.0)])
def test_loop_radius_matches_brute_force_simulation(k, c, h, tau):
    """Spectral radius of the polynomial model vs eigenvalues of the brute-force one-step map
    (scipy integration of the delayed held loop): 1e-9."""
    rho = g.sampled_pd_loop_spectral_radius(k, c, h, tau)
    rho_bf = max(abs(np.linalg.eigvals(brute_one_step_map(k, c, h, tau))))
    assert rho == pytest.approx(rho_bf, abs=1e-9)


def test_distance_loop_seed_notes_values():
    """SEED-NOTES fact 4: 1.00037 at h = 1 s, no delay, (20 s, 2000 s); analytic value without
    delay is sqrt(1 + k h^2/2 - c h) (complex pair of z^2 + (k h^2/2 + c h - 2) z + 1 + k h^2/2
    - c h), 1e-12.  With the 2 s delay it e-folds in 'about 6 minutes' (accept 5-7 min)."""
    rho = g.distance_loop_spectral_radius(20.0, 2000.0, 1.0, 0.0)
    assert rho == pytest.approx(math.sqrt(1 + 0.5 / 400 - 5e-4), abs=1e-12)
    assert rho == pytest.approx(1.00037, abs=5e-6)
    rho2 = g.distance_loop_spectral_radius(20.0, 2000.0, 1.0, 2.0)
    efold_min = 1.0 / math.log(rho2) / 60.0
    assert 5.0 < efold_min < 7.0
    # sphere example gains (5 s, 1000 s) are worse (SEED-NOTES fact 4)
    assert g.distance_loop_spectral_radius(5.0, 1000.0, 1.0, 0.0) > rho
    assert g.distance_loop_spectral_radius(5.0, 1000.0, 1.0, 2.0) > rho2


def test_distance_loop_efold_from_direct_simulation():
    """Direct brute-force simulation of the delayed sampled loop (exact constant-acceleration
    pieces, time-based delay lookup), 1 s step, 2 s delay, (20 s, 2000 s): the envelope
    sqrt(k x^2 + v^2) grows with the rate ln(rho)/h of the model (10 % over 40 min)."""
    k, c, h, tau = 1 / 400, 5e-4, 1.0, 2.0
    t_s, u_s = [], []
    x, v = 1.0, 0.0
    env = []
    n = 2400
    for j in range(n):
        t0 = j * h
        t_s.append(t0)
        u_s.append(-k * x - c * v)
        edges = sorted({t0, t0 + h} | {ts + tau for ts in t_s if t0 < ts + tau < t0 + h})
        for a_, b_ in zip(edges, edges[1:]):
            idx = int(np.searchsorted(t_s, 0.5 * (a_ + b_) - tau, side="right")) - 1
            acc = u_s[idx] if idx >= 0 else 0.0
            dt = b_ - a_
            x, v = x + v * dt + 0.5 * acc * dt * dt, v + acc * dt
        env.append(math.sqrt(k * x * x + v * v))
    # average the envelope over one oscillation period (~126 s) at two times, 1800 s apart
    period = int(round(2 * math.pi / math.sqrt(k)))
    e1 = np.mean(env[300:300 + period])
    e2 = np.mean(env[2100:2100 + period])
    rate_sim = math.log(e2 / e1) / 1800.0
    rate_model = math.log(g.distance_loop_spectral_radius(20.0, 2000.0, h, tau)) / h
    assert rate_sim == pytest.approx(rate_model, rel=0.1)


def test_stable_configuration_exists():
    """A damped choice (tau_m2 = 20 s) is stable with the 1 s step and 2 s delay, by the model
    and by the brute-force one-step map."""
    rho = g.distance_loop_spectral_radius(20.0, 20.0, 1.0, 2.0)
    assert rho < 1.0
    assert max(abs(np.linalg.eigvals(brute_one_step_map(1 / 400, 1 / 20, 1.0, 2.0)))) < 1.0


def test_pointing_rate_loop_limit_045_deg():
    """SEED-NOTES fact 4: the rate term of eq 36/38 has gain sin^2(psi)/tau_m5; with
    tau_m5 = 1e-4 s, h = 1 s and a 2 s delay the rate loop is stable only for psi < ~0.45 deg.
    Model: k = 0 (the z = 1 root of the un-regulated angle is removed)."""
    def rho_rate(psi_deg):
        cgain = math.sin(math.radians(psi_deg)) ** 2 / 1e-4
        roots = np.roots(g.sampled_pd_loop_characteristic_polynomial(0.0, cgain, 1.0, 2.0))
        return max(abs(r) for r in roots if abs(r - 1.0) > 1e-9)
    assert rho_rate(0.44) < 1.0 < rho_rate(0.46)


def test_polynomial_roots_against_numpy():
    """Aberth roots vs numpy.roots (companion eigenvalues): matched within 1e-9 relative."""
    rng = np.random.default_rng(RNG_SEED)
    cases = [g.sampled_pd_loop_characteristic_polynomial(1 / 400, 5e-4, 0.05, 2.0),
             g.sampled_pd_loop_characteristic_polynomial(0.04, 0.5, 0.1, 0.25)]
    cases += [list(rng.normal(size=n)) for n in (2, 3, 5, 8, 13)]
    for coeffs in cases:
        ours = np.array(g.polynomial_roots(coeffs))
        ref = np.roots(coeffs)
        assert ours.size == ref.size
        for r in ref:
            assert np.min(np.abs(ours - r)) <= 1e-9 * max(1.0, abs(r))


# ----------------------------------------------------------------------------------------------
# guidance_errors and Controller.step against the same composition written out here from the
# vec.py operations, the kernels and DelayLine, bit for bit: a check of the composition (which
# kernel, which frame, which order), the physics truths are the tests above
# ----------------------------------------------------------------------------------------------

def bits(x):
    """Exact identity of nested float data (distinguishes -0.0 from 0.0 and compares NaN)."""
    if isinstance(x, (tuple, list)):
        return tuple(bits(v) for v in x)
    return float(x).hex() if isinstance(x, float) else x


def outcome(fn, *args):
    """bits() of the result, or the type and message of the exception raised."""
    try:
        return bits(fn(*args))
    except (ValueError, ZeroDivisionError) as exc:
        return type(exc), str(exc)


def composed_guidance_errors(s, axis_C, d, theta_d, law, mode):
    """guidance_errors composed from the vec.py operations and the one-equation kernels."""
    from eddybrake import vec
    r = vec.sub(s.r_TN_N, s.r_CN_N)
    r_dot = vec.sub(s.v_TN_N, s.v_CN_N)
    r_norm = vec.norm(r)
    u_r = vec.scale(1.0 / r_norm, r)
    u_r_dot = vec.scale(1.0 / r_norm, vec.sub(r_dot, vec.scale(vec.dot(u_r, r_dot), u_r)))
    m_hat = vec.quat_rotate(s.q_CN, axis_C)
    omega_c = vec.quat_rotate(s.q_CN, s.omega_CN_C)
    omega_t = vec.quat_rotate(s.q_TN, s.omega_TN_T)
    e = g.pointing_error_vector(u_r, m_hat)
    e_norm = vec.norm(e)
    if law == "cosine":
        eps = g.pointing_error_cosine(u_r, m_hat, theta_d)
        eps_dot = g.pointing_error_rate_cosine(u_r, u_r_dot, m_hat, omega_c)
        a_C = vec.quat_rotate_inv(s.q_CN, e)
        p_C, d_C = vec.scale(eps, a_C), vec.scale(eps_dot, a_C)
    elif law == "linear2d":
        eps = g.pointing_error_linear2d(u_r, m_hat, theta_d)
        eps_dot = g.pointing_error_rate_linear2d(r, r_dot, m_hat, vec.cross(omega_c, m_hat))
        k_C = vec.quat_rotate_inv(s.q_CN, (0.0, 0.0, 1.0))
        p_C, d_C = vec.scale(eps, k_C), vec.scale(eps_dot, k_C)
    else:
        e_dot = g.pointing_error_rate_vector(u_r, u_r_dot, m_hat, omega_c)
        eps, eps_dot = e_norm, (vec.dot(e, e_dot) / e_norm if e_norm > 0.0 else 0.0)
        p_C, d_C = vec.quat_rotate_inv(s.q_CN, e), vec.quat_rotate_inv(s.q_CN, e_dot)
    return g.GuidanceErrors(
        r_norm=r_norm, u_r_N=u_r, omega_c_N=omega_c, eps_r=g.distance_error(r_norm, d),
        eps_r_dot=(vec.dot(u_r, r_dot) / d if mode == "derivative" else vec.norm(r_dot) / d),
        eps_theta=eps, eps_theta_dot=eps_dot, pointing_angle=g.pointing_angle(u_r, m_hat),
        eps_a=g.relative_attitude_angle(s.q_CN, s.q_TN), eps_a_dot_N=vec.sub(omega_t, omega_c),
        omega_c=vec.norm(omega_c), p_C=p_C, d_C=d_C)


def edge_sensed(rng, k):
    """Random states, every fourth one with exact alignments, zeros and signed zeros; some with
    lists (as the FMU passes them) or integers in place of tuples of floats."""
    s = random_sensed(rng)
    kind = k % 8
    if kind == 1:      # coil axis exactly on the line of sight: e = 0
        s = s._replace(q_CN=(1.0, 0.0, 0.0, 0.0),
                       r_TN_N=(s.r_CN_N[0] + 10.0, s.r_CN_N[1], s.r_CN_N[2]))
    elif kind == 3:
        s = s._replace(omega_CN_C=(0.0, -0.0, 0.0), v_TN_N=s.v_CN_N, q_TN=s.q_CN)
    elif kind == 5:
        s = s._replace(q_CN=(-0.0, 0.0, -0.0, 1.0), omega_TN_T=(0, 0, 0), q_TN=(1, 0, 0, 0))
    elif kind == 7:
        s = Sensed(*(list(f) for f in s))
    return s


@pytest.mark.parametrize("law", g.POINTING_LAWS)
@pytest.mark.parametrize("mode", g.EPS_R_DOT_MODES)
def test_guidance_errors_bits_match_composed_kernels(law, mode):
    """guidance_errors gives the bits of the kernels composed as written here."""
    rng = np.random.default_rng(RNG_SEED)
    for k in range(300):
        s = edge_sensed(rng, k)
        axis = [(1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.6, 0.0, 0.8)][k % 3]
        theta_d = 0.0 if law == "vector" else [0.0, -0.0, 0.3][k % 3]
        got = outcome(g.guidance_errors, s, axis, 10.0, theta_d, law, mode)
        assert got == outcome(composed_guidance_errors, s, axis, 10.0, theta_d, law, mode)


class ComposedController:
    """Controller.step composed from evaluate(), maneuvers(), DelayLine and the eq (42) sums."""

    def __init__(self, params):
        self.ctrl = Controller(params)
        p = self.ctrl.params
        self.rng = random.Random(p.seed)
        self.line = DelayLine(p.delay_s, g.COMMAND_WIDTH)
        self.dv_printed = self.dv_combined = 0.0

    def step(self, t, h, s):
        from eddybrake import vec
        p = self.ctrl.params
        err, (f1, f2, tq) = self.ctrl.evaluate(s)
        chi = tuple(g._SQRT3 * p.chi_cm * (2.0 * self.rng.random() - 1.0) for _ in range(5))
        if p.inaccuracy_mode == "gains":
            gains = tuple(gi * (1.0 + x) for gi, x in zip(self.ctrl._gains, chi))
            i1, i2, it = g.maneuvers(err, gains, p.mass_kg, p.desired_distance_m,
                                     self.ctrl._inertia)
        else:
            i1, i2, it = (vec.scale(1.0 + x, f) for x, f in zip(chi, (f1, f2, tq)))
        self.line.push(t, i1 + i2 + it)
        t1 = t + h
        acc = [0.0] * 9
        dv = [0.0] * 4
        for dur, v in self.line.pieces(t, t1):
            for i in range(9):
                acc[i] += dur * v[i]
            dv[0] += dur * vec.norm(v[0:3])
            dv[1] += dur * vec.norm(v[3:6])
            dv[2] += dur * vec.norm(vec.add(v[0:3], v[3:6]))
            dv[3] += dur * vec.norm(v[6:9])
        self.line.release(t1)
        avg = [a * (1.0 / h) for a in acc]
        inv_m = 1.0 / p.mass_kg
        dv_torque = dv[3] * inv_m / p.d_th_m
        self.dv_printed += (dv[0] + dv[1]) * inv_m + dv_torque
        self.dv_combined += dv[2] * inv_m + dv_torque
        return StepOutput(t, h, err.eps_r, err.eps_r_dot, err.eps_theta, err.eps_theta_dot,
                          err.pointing_angle, err.eps_a, vec.norm(err.eps_a_dot_N), err.omega_c,
                          f1, f2, tq, tuple(avg[0:3]), tuple(avg[3:6]), tuple(avg[6:9]), chi,
                          self.dv_printed, self.dv_combined)


@pytest.mark.parametrize("law", g.POINTING_LAWS)
@pytest.mark.parametrize("inaccuracy", g.INACCURACY_MODES)
@pytest.mark.parametrize("delay,chi_cm", [(0.0, 0.0), (2.0, 0.01), (1.3, 0.2), (2.0, 0.0)])
def test_step_bits_match_composed_controller(law, inaccuracy, delay, chi_cm, core):
    """Controller.step (either core) gives the bits of the step composed here from the public
    pieces: outputs, delay-line state and random stream, over uniform and varying steps."""
    params = dict(pointing_law=law, inaccuracy_mode=inaccuracy, delay_s=delay, chi_cm=chi_cm,
                  seed=3, eps_r_dot_mode="literal" if delay == 1.3 else "derivative",
                  desired_angle_rad=0.2 if law == "linear2d" else 0.0,
                  coil_axis_C=(1.0, 0.0, 0.0),
                  inertia_C=random_inertia(np.random.default_rng(RNG_SEED)),
                  tau_m3=math.inf if chi_cm == 0.2 else 700.0)
    fast, ref = Controller(params, core=core), ComposedController(params)
    hs = [1.0] if delay == 2.0 else [0.7, 1.0, 0.25, 1.9]
    t = 0.0
    for k in range(60):
        h = hs[k % len(hs)]
        s = trajectory_state(t)
        assert bits(fast.step(t, h, s)) == bits(ref.step(t, h, s))
        t += h
    assert bits(fast.get_state()[6:8]) == bits((ref.rng.getstate(), ref.line.get_state()))


def test_sensed_check_names_the_field(core):
    """The one-sum finiteness check: every non-finite component of every field is reported
    with the field's name and value; finite values whose sum overflows pass; a field that is
    too short is named too."""
    s = trajectory_state(3.0)
    ctrl = Controller(PARAMS, core=core)
    for name in Sensed._fields:
        size = len(getattr(s, name))
        for i in range(size):
            for bad in (math.nan, math.inf, -math.inf):
                value = list(getattr(s, name))
                value[i] = bad
                with pytest.raises(ValueError) as exc:
                    ctrl.step(0.0, 1.0, s._replace(**{name: value}))
                assert str(exc.value) == f"sensed.{name} must be finite, got {tuple(value)}"
    two_bad = s._replace(v_CN_N=(math.nan, 0.0, 0.0), omega_TN_T=(0.0, math.inf, 0.0))
    with pytest.raises(ValueError, match=r"^sensed\.v_CN_N must be finite"):
        g._check_sensed(two_bad)
    g._check_sensed(s._replace(r_TN_N=(1.5e308, 1.5e308, 0.0), r_CN_N=(1.5e308, 1.0, 0.0)))
    with pytest.raises(ValueError, match=r"sensed\.q_TN must have 4 components"):
        g._check_sensed(s._replace(q_TN=(1.0, 0.0, 0.0)))
    assert ctrl.get_state()[3] == 0          # rejected steps leave no trace
