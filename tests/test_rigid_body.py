"""Tests of eddybrake.rigid_body against independent truths.

Truths: closed-form torque-free motion of an axisymmetric body, the exact amplification factor of
RK4 on that (linear) motion, scipy's DOP853 on an independent numpy implementation of Euler's
equations + quaternion kinematics, scipy.spatial.transform.Rotation, numpy.linalg, and the
conservation laws of torque-free motion.
"""
from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from eddybrake import rigid_body as rb
from eddybrake.vec import quat_to_dcm

DEG = math.pi / 180.0
I_AXI = ((28000.0, 0.0, 0.0), (0.0, 28000.0, 0.0), (0.0, 0.0, 3000.0))   # kg m^2
OMEGA0 = (5.8 * DEG, 5.8 * DEG, 5.8 * DEG)                                # |w| = 10.05 deg/s
ZERO_LOADS = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


def torque_free(t, s):
    return ZERO_LOADS


def full_inertia(seed=12345):
    """diag(11148, 8058, 6479) kg m^2 turned by a random rotation (a full tensor)."""
    R = Rotation.random(random_state=np.random.default_rng(seed)).as_matrix()
    m = R @ np.diag([11148.0, 8058.0, 6479.0]) @ R.T
    m = 0.5 * (m + m.T)
    return tuple(tuple(float(x) for x in row) for row in m)


def as_np(m):
    return np.array(m, dtype=float)


def propagate(step, state, h, n, inertia, loads=torque_free, mass=1000.0, **kw):
    inv = rb.inertia_inverse(inertia)
    t = 0.0
    for _ in range(n):
        state = step(state, t, h, mass, inertia, inv, loads, **kw)
        t += h
    return state


def attitude_error_rad(q_a, q_b):
    """Angle of the rotation between two attitudes (scipy as the independent reference)."""
    Ra = Rotation.from_matrix(np.array(quat_to_dcm(q_a)))
    Rb = Rotation.from_matrix(np.array(quat_to_dcm(q_b)))
    return (Ra.inv() * Rb).magnitude()


def numpy_rhs(inertia, torque=None):
    """Independent numpy rigid body: Euler's equations and dq/dt = 1/2 Omega(w) q."""
    I = as_np(inertia)
    Iinv = np.linalg.inv(I)

    def f(t, y):
        q, w = y[0:4], y[4:7]
        T = np.zeros(3) if torque is None else torque(t, q, w)
        Omega = np.array([[0.0, -w[0], -w[1], -w[2]],
                          [w[0], 0.0, w[2], -w[1]],
                          [w[1], -w[2], 0.0, w[0]],
                          [w[2], w[1], -w[0], 0.0]])
        return np.concatenate([0.5 * Omega @ q, Iinv @ (T - np.cross(w, I @ w))])
    return f


def axisymmetric_exact(t, q0, w0, I1, I3):
    """Closed-form torque-free motion of an axisymmetric body (I1 = I2): returns (q_BN, w_B).

    w_B = Omega_p h_B + nu e3 with Omega_p = |H|/I1 and nu = w3 (I1 - I3)/I1, hence
    C_NB(t) = Rot(h_N, Omega_p t) C_NB(0) Rot(e3, nu t), and w_perp turns at -nu in the body.
    """
    w0 = np.asarray(w0)
    H_B = np.array([I1 * w0[0], I1 * w0[1], I3 * w0[2]])
    C0 = Rotation.from_quat(q0, scalar_first=True)
    H_N = C0.apply(H_B)
    omega_p = np.linalg.norm(H_N) / I1
    nu = w0[2] * (I1 - I3) / I1
    C = Rotation.from_rotvec(omega_p * t * H_N / np.linalg.norm(H_N)) * C0 \
        * Rotation.from_rotvec([0.0, 0.0, nu * t])
    c, s = math.cos(nu * t), math.sin(nu * t)
    w = np.array([c * w0[0] + s * w0[1], -s * w0[0] + c * w0[1], w0[2]])
    return C.as_quat(scalar_first=True), w


# --- derivative and helpers ------------------------------------------------------------------

def test_derivative_matches_numpy_equations():
    rng = np.random.default_rng(12345)
    inertia = full_inertia()
    inv = rb.inertia_inverse(inertia)
    f_np = numpy_rhs(inertia, torque=lambda t, q, w: np.array([0.3, -1.2, 0.7]))
    for _ in range(20):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        state = tuple(rng.normal(size=3) * 7e6) + tuple(rng.normal(size=3) * 7e3) \
            + tuple(q) + tuple(rng.normal(size=3) * 0.2)
        force = tuple(rng.normal(size=3) * 50.0)
        d = rb.derivative(state, 850.0, inertia, inv, force, (0.3, -1.2, 0.7))
        truth = f_np(0.0, np.array(state[6:13]))
        np.testing.assert_allclose(d[0:3], state[3:6], rtol=0, atol=0)
        np.testing.assert_allclose(d[3:6], np.array(force) / 850.0, rtol=1e-15)
        np.testing.assert_allclose(d[6:13], truth, rtol=1e-12, atol=1e-15)


def test_angular_momentum_and_energy_match_numpy():
    rng = np.random.default_rng(12345)
    inertia = full_inertia()
    for _ in range(20):
        q = Rotation.random(random_state=rng)
        w = rng.normal(size=3)
        H = rb.angular_momentum_N(tuple(q.as_quat(scalar_first=True)), tuple(w), inertia)
        np.testing.assert_allclose(H, q.apply(as_np(inertia) @ w), rtol=1e-12, atol=1e-9)
        K = rb.rotational_kinetic_energy(tuple(w), inertia)
        assert K == pytest.approx(0.5 * w @ as_np(inertia) @ w, rel=1e-13)


def test_principal_moments_match_eigvalsh():
    rng = np.random.default_rng(12345)
    for _ in range(200):
        R = Rotation.random(random_state=rng).as_matrix()
        d = rng.uniform(0.1, 1.0, size=3) * 10.0 ** rng.uniform(0, 4)
        if rng.uniform() < 0.2:
            d[1] = d[0]                       # repeated moments
        m = R @ np.diag(d) @ R.T
        m = 0.5 * (m + m.T)
        got = rb.principal_moments(tuple(map(tuple, m)))
        np.testing.assert_allclose(got, np.linalg.eigvalsh(m), rtol=0, atol=1e-11 * d.max())


# --- conservation in torque-free motion -----------------------------------------------------

def _drifts(inertia, state0, state1):
    H0 = np.array(rb.angular_momentum_N(state0[6:10], state0[10:13], inertia))
    H1 = np.array(rb.angular_momentum_N(state1[6:10], state1[10:13], inertia))
    K0 = rb.rotational_kinetic_energy(state0[10:13], inertia)
    K1 = rb.rotational_kinetic_energy(state1[10:13], inertia)
    return np.linalg.norm(H1 - H0) / np.linalg.norm(H0), abs(K1 - K0) / K0


RK4_PLAIN = functools.partial(rb.rk4_step, conserve=False)


@pytest.mark.parametrize("which", ["axisymmetric", "full"])
def test_torque_free_conserves_momentum_and_energy_to_1e9_at_h1(which):
    """Relative drift of H_N and K <= 1e-9 over 10^4 steps of h = 1 s (the default step, with
    the projection onto the invariants implied by the loads; plain RK4 loses 7e-5 here, see the
    next tests)."""
    inertia = I_AXI if which == "axisymmetric" else full_inertia()
    s0 = rb.make_state((7e6, 0, 0), (0, 7.5e3, 0), (1, 0, 0, 0), OMEGA0)
    s1 = propagate(rb.rk4_step, s0, 1.0, 10_000, inertia)
    dH, dK = _drifts(inertia, s0, s1)
    assert dH <= 1e-9 and dK <= 1e-9, (dH, dK)
    assert abs(math.sqrt(sum(c * c for c in s1[6:10])) - 1.0) < 1e-15


@pytest.mark.parametrize("which", ["axisymmetric", "full"])
def test_plain_rk4_conserves_momentum_and_energy_to_1e9_at_h01(which):
    """Plain classic RK4 meets 1e-9 over 10^4 steps only at h = 0.1 s."""
    inertia = I_AXI if which == "axisymmetric" else full_inertia()
    s0 = rb.make_state((7e6, 0, 0), (0, 7.5e3, 0), (1, 0, 0, 0), OMEGA0)
    s1 = propagate(RK4_PLAIN, s0, 0.1, 10_000, inertia)
    dH, dK = _drifts(inertia, s0, s1)
    assert dH <= 1e-9 and dK <= 1e-9, (dH, dK)
    assert abs(math.sqrt(sum(c * c for c in s1[6:10])) - 1.0) < 1e-15


def test_torque_free_h1_drift_is_exactly_the_rk4_dissipation():
    """At h = 1 s, 10^4 steps: the energy and |H| drift equal the RK4 amplification factor.

    For I1 = I2, w3 is constant and w_perp = w1 + i w2 obeys dw_perp/dt = -i nu w_perp (linear),
    so RK4 multiplies it by R(-i nu h) per step, R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24, with
    |R(iy)|^2 = 1 - y^6/72 + y^8/576 < 1.  The predicted K and |H| after N steps follow exactly.
    """
    I1, I3 = I_AXI[0][0], I_AXI[2][2]
    h, n = 1.0, 10_000
    s0 = rb.make_state((7e6, 0, 0), (0, 7.5e3, 0), (1, 0, 0, 0), OMEGA0)
    s1 = propagate(RK4_PLAIN, s0, h, n, I_AXI)
    w1, w2, w3 = OMEGA0
    nu = w3 * (I1 - I3) / I1
    z = -1j * nu * h
    amp2 = abs(1 + z + z ** 2 / 2 + z ** 3 / 6 + z ** 4 / 24) ** (2 * n)
    wp2 = (w1 * w1 + w2 * w2) * amp2
    K_pred = 0.5 * (I1 * wp2 + I3 * w3 * w3)
    H_pred = math.sqrt(I1 * I1 * wp2 + (I3 * w3) ** 2)
    K0 = rb.rotational_kinetic_energy(s0[10:13], I_AXI)
    K1 = rb.rotational_kinetic_energy(s1[10:13], I_AXI)
    H1 = np.linalg.norm(rb.angular_momentum_N(s1[6:10], s1[10:13], I_AXI))
    # rounding accumulated over N steps: allow 2 N eps = 4.4e-12 relative
    tol = 2 * n * np.finfo(float).eps
    assert (K0 - K1) / K0 > 5e-5          # the dissipation is real and large at h = 1 s ...
    assert K1 == pytest.approx(K_pred, rel=tol)   # ... and it is exactly RK4's
    assert H1 == pytest.approx(H_pred, rel=tol)
    assert s1[12] == pytest.approx(w3, rel=1e-13)


def test_torque_free_drift_scales_as_h5_full_tensor():
    """Energy drift of the full tensor over 10^4 s scales as h^5 (RK4 dissipation y^6 per step
    times 1/h steps): it is truncation error of the method, not a bug."""
    inertia = full_inertia()
    s0 = rb.make_state((7e6, 0, 0), (0, 7.5e3, 0), (1, 0, 0, 0), OMEGA0)
    drift = []
    for h, n in ((1.0, 10_000), (0.5, 20_000)):
        drift.append(_drifts(inertia, s0, propagate(RK4_PLAIN, s0, h, n, inertia))[1])
    assert math.log2(drift[0] / drift[1]) == pytest.approx(5.0, abs=0.2)


# --- against scipy DOP853 ---------------------------------------------------------------------

@pytest.mark.parametrize("conserve", [True, False])
def test_against_solve_ivp_dop853_full_tensor_with_state_dependent_torque(conserve):
    """Attitude and rate agree with DOP853 (rtol 1e-12) of an independent numpy model over 1000 s.

    The torque depends on attitude and rate (a linear damper plus a body-fixed dipole in a fixed
    inertial field), so the stage loads are exercised.  At h = 0.1 s the difference must be
    below 1e-8 rad / 1e-9 |w0| (the a-priori RK4 bound 1000 s (w h)^4 w / 120 is 1.4e-7 rad), and
    the rate difference must shrink by 2^4 from h = 0.2 s (it is RK4 truncation error).
    """
    inertia = full_inertia()
    b_N = np.array([1.0, -2.0, 0.5])

    def torque_np(t, q, w):
        b_B = Rotation.from_quat(q / np.linalg.norm(q), scalar_first=True).inv().apply(b_N)
        return -10.0 * w + np.cross([3.0, 1.0, -2.0], b_B)

    def loads(t, s):
        T = torque_np(t, np.array(s[6:10]), np.array(s[10:13]))
        return (0.0, 0.0, 0.0), tuple(T)

    q0 = Rotation.from_rotvec([0.3, -0.2, 0.9]).as_quat(scalar_first=True)
    s0 = rb.make_state((7e6, 0, 0), (0, 7.5e3, 0), tuple(q0), OMEGA0)
    sol = solve_ivp(numpy_rhs(inertia, torque_np), (0.0, 1000.0),
                    np.concatenate([q0, OMEGA0]), method="DOP853", rtol=1e-12, atol=1e-14)
    qT, wT = sol.y[0:4, -1] / np.linalg.norm(sol.y[0:4, -1]), sol.y[4:7, -1]
    err_q, err_w = [], []
    for h in (0.2, 0.1):
        step = functools.partial(rb.rk4_step, conserve=conserve)
        s1 = propagate(step, s0, h, int(round(1000.0 / h)), inertia, loads=loads)
        err_q.append(attitude_error_rad(s1[6:10], qT))
        err_w.append(np.abs(np.array(s1[10:13]) - wT).max())
    assert err_q[1] < 1e-8
    assert err_w[1] < 1e-9 * np.linalg.norm(OMEGA0)
    # (the attitude error is ~1e-10 here, too close to DOP853's own ~3e-11 for an order estimate;
    # the attitude order is checked against the closed form below)
    assert math.log2(err_w[0] / err_w[1]) == pytest.approx(4.0, abs=0.3)
    # the torque did something: the damper removed a good part of the rate
    assert np.linalg.norm(wT) < 0.9 * np.linalg.norm(OMEGA0)


def test_against_solve_ivp_torque_free_h1():
    """At the paper's step h = 1 s the attitude still agrees with DOP853 to ~1e-4 rad over 1000 s
    (RK4 global error ~ 1000 * (w h)^4 w / 120 ~ 1e-3 rad bound), and the rate likewise."""
    inertia = full_inertia()
    q0 = np.array([1.0, 0.0, 0.0, 0.0])
    sol = solve_ivp(numpy_rhs(inertia), (0.0, 1000.0), np.concatenate([q0, OMEGA0]),
                    method="DOP853", rtol=1e-12, atol=1e-14)
    s1 = propagate(rb.rk4_step, rb.make_state((0, 0, 1), (0, 0, 0), q0, OMEGA0), 1.0, 1000,
                   inertia)
    assert attitude_error_rad(s1[6:10], sol.y[0:4, -1]) < 1e-3
    np.testing.assert_allclose(s1[10:13], sol.y[4:7, -1], atol=1e-3 * np.linalg.norm(OMEGA0))


# --- convergence order ------------------------------------------------------------------------

@pytest.mark.parametrize("conserve", [True, False])
def test_convergence_order_4_against_closed_form_axisymmetric(conserve):
    I1, I3 = I_AXI[0][0], I_AXI[2][2]
    q0 = Rotation.from_rotvec([0.1, 0.4, -0.3]).as_quat(scalar_first=True)
    T = 200.0
    q_ex, w_ex = axisymmetric_exact(T, q0, OMEGA0, I1, I3)
    err_q, err_w = [], []
    for h in (1.0, 0.5, 0.25):
        s = propagate(functools.partial(rb.rk4_step, conserve=conserve),
                      rb.make_state((0, 0, 1), (0, 0, 0), q0, OMEGA0), h, int(round(T / h)), I_AXI)
        err_q.append(attitude_error_rad(s[6:10], q_ex))
        err_w.append(np.linalg.norm(np.array(s[10:13]) - w_ex))
    for err in (err_q, err_w):
        for e_coarse, e_fine in zip(err, err[1:]):
            assert math.log2(e_coarse / e_fine) == pytest.approx(4.0, abs=0.2), err


@pytest.mark.parametrize("axes", ["full", "principal"])
def test_generic_rk4_order_and_consistency_with_rk4_step(axes):
    # y' = -y + sin t: order 4 against the closed form y = (3/2) e^-t + (sin t - cos t)/2
    f = lambda t, y: (-y[0] + math.sin(t),)   # noqa: E731
    exact = 1.5 * math.exp(-4.0) + 0.5 * (math.sin(4.0) - math.cos(4.0))
    errs = []
    for n in (40, 80, 160):
        y, h = (1.0,), 4.0 / n
        for k in range(n):
            y = rb.rk4(f, k * h, y, h)
        errs.append(abs(y[0] - exact))
    for a, b in zip(errs, errs[1:]):
        assert math.log2(a / b) == pytest.approx(4.0, abs=0.2)
    # rk4_step is rk4 on derivative() with the stage quaternions normalised, then normalised;
    # "principal": a diagonal inertia (the papers' cases)
    inertia = full_inertia()
    if axes == "principal":
        inertia = tuple(tuple(inertia[i][j] if i == j else 0.0 for j in range(3)) for i in range(3))
    inv = rb.inertia_inverse(inertia)
    s0 = rb.make_state((7e6, 1e5, -2e5), (10.0, 7.5e3, 3.0), (0.5, 0.5, -0.5, 0.5), OMEGA0)
    loads = lambda t, s: ((-3.0 * s[0], -2.0 * s[1], -1.0 * s[2]),   # noqa: E731
                          (0.1 * s[10], -0.2 * s[7], 0.05 * t))

    def f(t, s):
        q = np.array(s[6:10]) / np.linalg.norm(s[6:10])
        s = s[0:6] + tuple(q) + s[10:13]
        return rb.derivative(s, 900.0, inertia, inv, *loads(t, s))
    g = rb.rk4(f, 3.0, s0, 0.7)
    q = np.array(g[6:10])
    s1 = rb.rk4_step(s0, 3.0, 0.7, 900.0, inertia, inv, loads, conserve=False)
    # the loads see unit quaternions at every stage
    seen = []
    rb.rk4_step(s0, 3.0, 0.7, 900.0, inertia, inv,
                lambda t, s: seen.append(np.linalg.norm(s[6:10])) or loads(t, s))
    np.testing.assert_allclose(seen, 1.0, rtol=0, atol=2e-16)
    np.testing.assert_allclose(s1[0:6], g[0:6], rtol=1e-14)
    np.testing.assert_allclose(s1[6:10], q / np.linalg.norm(q), rtol=0, atol=1e-15)
    np.testing.assert_allclose(s1[10:13], g[10:13], rtol=1e-14)
    with pytest.raises(ValueError):
        rb.rk4(lambda t, y: (1.0,), 0.0, (1.0, 2.0), 0.1)


def test_projection_matches_the_impulse_and_work_of_the_loads():
    """With conserve=True the step's H_N and K equal H_N(t) + RK4 quadrature of the torque impulse
    and K(t) + RK4 quadrature of the work, computed here independently from the stage states that
    the loads see (numpy/scipy rotations), and differ from the plain step by O(h^5) only."""
    inertia = full_inertia()
    inv = rb.inertia_inverse(inertia)
    s0 = rb.make_state((7e6, 1e5, -2e5), (10.0, 7.5e3, 3.0), (0.5, 0.5, -0.5, 0.5), OMEGA0)
    stages = []

    def loads(t, s):
        T = (-30.0 * s[10] + 0.2 * s[7], -20.0 * s[11], -10.0 * s[12] + 0.05 * t)
        stages.append((np.array(s[6:10]), np.array(s[10:13]), np.array(T)))
        return (0.0, 0.0, 0.0), T
    h = 0.7
    s1 = rb.rk4_step(s0, 3.0, h, 900.0, inertia, inv, loads)
    wts = np.array([1.0, 2.0, 2.0, 1.0]) * h / 6
    imp = sum(w * Rotation.from_quat(q, scalar_first=True).apply(T) for w, (q, _, T) in zip(wts, stages))
    work = sum(w * T @ om for w, (_, om, T) in zip(wts, stages))
    I = np.array(inertia)
    H0 = Rotation.from_quat(s0[6:10], scalar_first=True).apply(I @ np.array(s0[10:13]))
    H1 = Rotation.from_quat(s1[6:10], scalar_first=True).apply(I @ np.array(s1[10:13]))
    K0 = 0.5 * np.array(s0[10:13]) @ I @ np.array(s0[10:13])
    K1 = 0.5 * np.array(s1[10:13]) @ I @ np.array(s1[10:13])
    np.testing.assert_allclose(H1, H0 + imp, rtol=1e-13, atol=1e-12 * np.linalg.norm(H0))
    assert K1 == pytest.approx(K0 + work, rel=1e-13)
    assert work < 0  # the damping did work: the test is not vacuous
    s_plain = rb.rk4_step(s0, 3.0, h, 900.0, inertia, inv, lambda t, s: loads(t, s), conserve=False)
    assert np.abs(np.array(s_plain[10:13]) - np.array(s1[10:13])).max() < 1e-5 * np.linalg.norm(OMEGA0)


@pytest.mark.parametrize("conserve", [True, False])
def test_weighted_loads_get_the_rk4_quadrature_weights(conserve):
    """With weighted=True the loads see, once per stage and in order, the stage times t, t + h/2,
    t + h/2, t + h and the weights 1/6, 2/6, 2/6, 1/6: the weighted sum of any cubic in t over the
    four calls is its exact mean over the step (Simpson's rule, the quadrature of RK4 for loads
    that depend on time only), and the step is the same as with the unweighted loads."""
    inv = rb.inertia_inverse(I_AXI)
    s0 = rb.make_state((7e6, 0, 0), (0, 7.5e3, 0), (0.5, 0.5, -0.5, 0.5), OMEGA0)
    t0, h = 12.5, 0.8
    seen = []

    def loads(t, s, w):
        seen.append((t, w))
        return (0.0, 0.0, 1.0), (0.01 * s[10], 0.0, 0.001 * t)
    s1 = rb.rk4_step(s0, t0, h, 900.0, I_AXI, inv, loads, conserve, weighted=True)
    assert [t for t, _ in seen] == [t0, t0 + 0.5 * h, t0 + 0.5 * h, t0 + h]
    assert tuple(w for _, w in seen) == rb.RK4_WEIGHTS
    assert math.fsum(rb.RK4_WEIGHTS) == 1.0
    for p in range(4):     # mean of t^p over [t0, t0 + h], exact
        exact = ((t0 + h) ** (p + 1) - t0 ** (p + 1)) / ((p + 1) * h)
        assert sum(w * t ** p for t, w in seen) == pytest.approx(exact, rel=1e-14)
    p = 4                  # not exact for a quartic (Simpson's error term)
    exact = ((t0 + h) ** 5 - t0 ** 5) / (5 * h)
    assert abs(sum(w * t ** p for t, w in seen) - exact) > 1e-9 * exact
    assert s1 == rb.rk4_step(s0, t0, h, 900.0, I_AXI, inv, lambda t, s: loads(t, s, None)[0:2],
                             conserve)


# --- the paper's Euler-parameter (rotation vector) formulation --------------------------------

def test_euler_parameter_matrix_eq88_is_rodrigues():
    rng = np.random.default_rng(12345)
    for _ in range(50):
        a = rng.normal(size=3) * rng.uniform(0, 3)
        np.testing.assert_allclose(rb.euler_parameter_matrix(tuple(a)),
                                   Rotation.from_rotvec(a).as_matrix(), rtol=0, atol=1e-15)
    assert rb.euler_parameter_matrix((0.0, 0.0, 0.0)) == ((1, 0, 0), (0, 1, 0), (0, 0, 1))


def test_rotation_vector_rate_eq85_against_finite_differences():
    """A(t) = exp([alpha(t) x]) along a smooth curve; omega_N from dA/dt A^T (central differences
    of scipy matrices).  'exact' reproduces d alpha/dt; the sign of eq (85)'s first-order term as
    printed (omega x h) is the right one; 'printed' is off at second order."""
    alpha = lambda t: np.array([0.3 * math.sin(t), 0.2 * t, 0.1 * t * t - 0.05])   # noqa: E731
    dalpha = lambda t: np.array([0.3 * math.cos(t), 0.2, 0.2 * t])                 # noqa: E731
    eps = 1e-6
    for t in (0.1, 0.7, 1.3):
        A = lambda s: Rotation.from_rotvec(alpha(s)).as_matrix()   # noqa: E731
        W = (A(t + eps) - A(t - eps)) / (2 * eps) @ A(t).T
        w_N = np.array([W[2, 1], W[0, 2], W[1, 0]])
        a = alpha(t)
        exact = np.array(rb.rotation_vector_rate(tuple(a), tuple(w_N), "exact"))
        np.testing.assert_allclose(exact, dalpha(t), rtol=0, atol=1e-8)
        # the opposite ordering h x omega is wrong by |omega x alpha|
        flipped = exact - np.cross(w_N, a)
        assert np.linalg.norm(flipped - dalpha(t)) > 1e3 * 1e-8
        series = np.array(rb.rotation_vector_rate(tuple(a), tuple(w_N), "series"))
        phi = np.linalg.norm(a)
        remainder = phi ** 2 / 720 * np.linalg.norm(np.cross(a, np.cross(a, w_N)))
        assert np.linalg.norm(series - dalpha(t)) <= 1.2 * remainder + 1e-8
        printed = np.array(rb.rotation_vector_rate(tuple(a), tuple(w_N), "printed"))
        assert np.linalg.norm(printed - dalpha(t)) > 10 * np.linalg.norm(series - dalpha(t))
    with pytest.raises(ValueError, match="kinematics"):
        rb.rotation_vector_rate((0.1, 0, 0), (0, 1, 0), "bogus")


def test_euler_parameters_and_quaternions_give_same_attitude():
    """Both propagations agree with DOP853, hence with each other, to the integrator's accuracy
    (full tensor, 600 s), and both converge with order 4 ('exact' and the corrected 'series'
    kinematics).  The rotation-vector form is the more accurate of the two for the attitude
    (within a step alpha grows almost linearly, which RK4 integrates nearly exactly, and A(alpha)
    is exact), while RK4 on q approximates exp(omega h / 2) by a quartic.  The literal eq (85)
    ('printed') is only third order."""
    inertia = full_inertia()
    q0 = Rotation.from_rotvec([0.3, -0.2, 0.9]).as_quat(scalar_first=True)
    T = 600.0
    sol = solve_ivp(numpy_rhs(inertia), (0.0, T), np.concatenate([q0, OMEGA0]),
                    method="DOP853", rtol=1e-12, atol=1e-14)
    qT, wT = sol.y[0:4, -1], sol.y[4:7, -1]
    s0 = rb.make_state((7e6, 0, 0), (0, 7.5e3, 0), tuple(q0), OMEGA0)
    steps = (1.0, 0.5, 0.25)
    err, final = {}, {}
    for name, step, kw in (("quat", rb.rk4_step, {}),
                           ("exact", rb.rk4_step_euler_parameters, {"kinematics": "exact"}),
                           ("series", rb.rk4_step_euler_parameters, {"kinematics": "series"}),
                           ("printed", rb.rk4_step_euler_parameters, {"kinematics": "printed"})):
        err[name], final[name] = [], []
        for h in steps:
            s = propagate(step, s0, h, int(round(T / h)), inertia, **kw)
            err[name].append(attitude_error_rad(s[6:10], qT))
            final[name].append(s)
    rate_scale = np.linalg.norm(OMEGA0)
    for k, h in enumerate(steps):
        # RK4 global-error budget at |w| h = 0.175 rad: 600 s * (w h)^4 w / 120 ~ 8e-4 rad at h=1
        assert err["quat"][k] < 1e-3 * h ** 4
        for name in ("exact", "series"):
            assert err[name][k] < err["quat"][k]
            difference = attitude_error_rad(final[name][k][6:10], final["quat"][k][6:10])
            assert difference <= err["quat"][k] + err[name][k] + 1e-12
            np.testing.assert_allclose(final[name][k][10:13], wT, atol=1e-6 * h ** 4 * rate_scale)
    for name in ("quat", "exact", "series"):
        for e_coarse, e_fine in zip(err[name], err[name][1:]):
            assert math.log2(e_coarse / e_fine) == pytest.approx(4.0, abs=0.3), (name, err[name])
    # eq (85) as printed: error dominated by the misplaced alpha^2/12 term, third order
    assert math.log2(err["printed"][1] / err["printed"][2]) == pytest.approx(3.0, abs=0.3)
    assert err["printed"][2] > 5 * err["exact"][2]


# --- input checks ---------------------------------------------------------------------------

def test_bad_inputs_raise_clear_value_errors():
    with pytest.raises(ValueError, match=r"mass_kg must be > 0 kg, got -5"):
        rb.validate_mass(-5.0)
    with pytest.raises(ValueError, match="mass_kg must be a finite"):
        rb.validate_mass(float("nan"))
    with pytest.raises(ValueError, match="inertia_T must be positive definite"):
        rb.validate_inertia(((1.0, 0, 0), (0, -2.0, 0), (0, 0, 3.0)), "inertia_T")
    with pytest.raises(ValueError, match="inertia_B violates the triangle inequality I1 \\+ I2"):
        rb.validate_inertia(((1.0, 0, 0), (0, 1.0, 0), (0, 0, 3.0)))
    # the same violation hidden in a full tensor
    R = Rotation.from_rotvec([0.4, 0.5, -0.6]).as_matrix()
    bad = R @ np.diag([1.0, 1.5, 3.0]) @ R.T
    with pytest.raises(ValueError, match="triangle inequality"):
        rb.validate_inertia(tuple(map(tuple, 0.5 * (bad + bad.T))))
    with pytest.raises(ValueError, match="must be symmetric"):
        rb.validate_inertia(((10.0, 1.0, 0), (0, 10.0, 0), (0, 0, 10.0)))
    with pytest.raises(ValueError, match=r"inertia_B\[1\]\[1\] must be a finite"):
        rb.validate_inertia(((10.0, 0, 0), (0, float("nan"), 0), (0, 0, 10.0)))
    with pytest.raises(ValueError, match="3x3"):
        rb.validate_inertia(((10.0, 0), (0, 10.0)))
    # a flat plate (I1 + I2 = I3) is physical
    rb.validate_inertia(((1.0, 0, 0), (0, 2.0, 0), (0, 0, 3.0)))
    inv = rb.inertia_inverse(I_AXI)
    s = rb.make_state((7e6, 0, 0), (0, 7.5e3, 0), (1, 0, 0, 0), OMEGA0)
    with pytest.raises(ValueError, match="mass_kg must be > 0 kg"):
        rb.rk4_step(s, 0.0, 1.0, -5.0, I_AXI, inv, torque_free)
    with pytest.raises(ValueError, match="h must be > 0 s"):
        rb.rk4_step(s, 0.0, float("nan"), 10.0, I_AXI, inv, torque_free)
    with pytest.raises(ValueError, match="non-finite"):
        rb.rk4_step(s[:3] + (float("nan"),) + s[4:], 0.0, 1.0, 10.0, I_AXI, inv, torque_free)
    with pytest.raises(ValueError, match="non-zero finite quaternion"):
        rb.rk4_step(s[:6] + (float("nan"), 0, 0, 0) + s[10:], 0.0, 1.0, 10.0, I_AXI, inv,
                    torque_free)
    with pytest.raises(ValueError, match="non-zero finite quaternion"):
        rb.rk4_step(s[:6] + (0.0, 0.0, 0.0, 0.0) + s[10:], 0.0, 1.0, 10.0, I_AXI, inv,
                    torque_free)
    # a rounded (non-unit) initial quaternion is accepted and normalised
    s_round = rb.rk4_step(s[:6] + (0.7071, 0.7071, 0.0, 0.0) + s[10:], 0.0, 1.0, 10.0, I_AXI,
                          inv, torque_free)
    assert math.sqrt(sum(c * c for c in s_round[6:10])) == pytest.approx(1.0, abs=1e-15)
    with pytest.raises(ValueError, match="non-finite"):
        rb.rk4_step(s, 0.0, 1.0, 10.0, I_AXI, inv,
                    lambda t, y: ((0.0, 0.0, 0.0), (0.0, float("inf"), 0.0)))
    with pytest.raises(ValueError, match="non-finite"):
        rb.rk4_step_euler_parameters(s, 0.0, 1.0, 10.0, I_AXI, inv,
                                     lambda t, y: ((float("nan"), 0.0, 0.0), (0.0, 0.0, 0.0)))
    with pytest.raises(ValueError, match=r"omega_BN_B\[2\] must be a finite"):
        rb.make_state((7e6, 0, 0), (0, 7.5e3, 0), (1, 0, 0, 0), (0, 0, float("nan")))
    with pytest.raises(ValueError, match="q_BN must have a non-zero norm"):
        rb.make_state((7e6, 0, 0), (0, 7.5e3, 0), (0, 0, 0, 0), OMEGA0)
    with pytest.raises(ValueError, match="unit norm"):
        rb.check_state((7e6, 0, 0, 0, 7.5e3, 0, 2.0, 0, 0, 0, 0, 0, 0))
    with pytest.raises(ValueError, match="13 components"):
        rb.check_state((1.0, 2.0))


def test_projection_leaves_principal_axis_spin_alone():
    """A spin-up about a principal axis (g = H x omega ~ rounding): the projection must not turn the
    attitude by a rounding-level energy difference; same result as plain RK4 to 1e-12."""
    inertia = ((2128.0, 0.0, 0.0), (0.0, 2128.0, 0.0), (0.0, 0.0, 1631.0))
    inv = rb.inertia_inverse(inertia)
    s0 = rb.make_state((7e6, 0, 0), (0, 7.5e3, 0), (1, 0, 0, 0), (1e-3, 0.0, 1e-17))

    def loads(t, s):
        return (0.0, 0.0, 0.0), (0.1, 0.0, 0.0)
    a = b = s0
    for k in range(300):
        a = rb.rk4_step(a, float(k), 1.0, 1402.0, inertia, inv, loads)
        b = rb.rk4_step(b, float(k), 1.0, 1402.0, inertia, inv, loads, conserve=False)
    np.testing.assert_allclose(a[6:13], b[6:13], rtol=0, atol=1e-12)
    assert abs(a[12]) < 1e-15
