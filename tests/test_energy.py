"""Tests of eddybrake.energy (seed 001 eqs 1-4, 12-34, 64-77).

Truths used:
* scipy.spatial.transform.Rotation for the 1-3-2 Euler angles (intrinsic X-Z-Y) and quaternions;
* complex-step differentiation of a numpy rotation matrix for eq (2), numerical differentiation of
  the orbital frame along an analytic circular orbit for eq (3);
* numpy R I R^T for eqs (64)-(71);
* a conservation law: an independent numpy model (Euler's equations with the gravity-gradient
  torque 3 n^2 u_R x I u_R, quaternion kinematics, analytic circular orbit) integrated with scipy's
  DOP853 at rtol 1e-12, along which OUR E = K + U_GG + Delta E = K_NI + U_NI must stay constant
  (eq 24, 32) while K and U_GG do not;
* the analytic range of U_NI (maximum of 3a - b over orthonormal pairs) against a numerical
  optimisation over attitudes;
* the paper's printed Envisat numbers (sec. 3.4.1), as far as they reproduce.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import minimize
from scipy.spatial.transform import Rotation

from eddybrake import energy as en

RNG_SEED = 12345
D2R = math.pi / 180.0

# Envisat (seed 001 eq 43) and its orbit (sec. 3.4.1: 770 km); mu as the paper prints it
I_ENVISAT = (129180.25, 124801.21, 16979.74)
MU_PAPER = 0.3986e15
R_EARTH = 6378.137e3
R_ENVISAT = R_EARTH + 770e3


def _tup(a):
    a = np.asarray(a, dtype=float)
    if a.ndim == 1:
        return tuple(float(x) for x in a)
    return tuple(tuple(float(x) for x in row) for row in a)


def _R132_np(psi, theta, phi):
    """R_x(psi) R_z(theta) R_y(phi) in numpy; works with complex angles (complex step)."""
    c, s = np.cos, np.sin
    Rx = np.array([[1, 0, 0], [0, c(psi), -s(psi)], [0, s(psi), c(psi)]])
    Rz = np.array([[c(theta), -s(theta), 0], [s(theta), c(theta), 0], [0, 0, 1]])
    Ry = np.array([[c(phi), 0, s(phi)], [0, 1, 0], [-s(phi), 0, c(phi)]])
    return Rx @ Rz @ Ry


def _random_inertia(rng, principal=False):
    """A physical inertia tensor (triangle inequality) in a random frame."""
    m = rng.uniform(0.5, 2.0, size=3)
    J = np.diag(rng.uniform(0.2, 3.0, size=3))          # second moments  int x x^T dm
    Ip = np.trace(J) * np.eye(3) - J
    if principal:
        return Ip
    Q = Rotation.random(random_state=rng).as_matrix()
    return 1e3 * m[0] * (Q @ Ip @ Q.T)


def _random_angles(rng):
    return rng.uniform(-math.pi, math.pi), rng.uniform(-1.5, 1.5), rng.uniform(-math.pi, math.pi)


# --- eq (1): Euler angles, DCM, quaternion ---------------------------------------------------

def test_dcm_euler132_matches_scipy_intrinsic_XZY():
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(200):
        a = _random_angles(rng)
        truth = Rotation.from_euler("XZY", a).as_matrix()
        assert np.allclose(en.dcm_OT_euler132(*a), truth, atol=1e-15, rtol=0)


def test_euler132_roundtrip_and_quaternion():
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(200):
        a = _random_angles(rng)
        R = en.dcm_OT_euler132(*a)
        assert np.allclose(en.euler132_from_dcm(R), a, atol=1e-12, rtol=0)
        q = en.quat_TO_euler132(*a)
        q_truth = Rotation.from_euler("XZY", a).as_quat(scalar_first=True)
        q_truth = q_truth if q_truth[0] >= 0 else -q_truth
        assert np.allclose(q, q_truth, atol=1e-15, rtol=0)
        assert np.allclose(en.euler132_from_quat(q), a, atol=1e-12, rtol=0)


def test_euler132_gimbal_lock_reproduces_matrix():
    for theta in (math.pi / 2, -math.pi / 2):
        R = _R132_np(0.7, theta, 0.3)
        psi, th, phi = en.euler132_from_dcm(_tup(R))
        assert abs(th - theta) < 1e-7
        assert np.allclose(en.dcm_OT_euler132(psi, th, phi), R, atol=1e-7)


# --- eqs (2)-(4): rates ---------------------------------------------------------------------

def test_eq2_body_rate_from_euler_rates_complex_step():
    """omega_b0^x = R^T dR/dt (body rate), dR/dt by complex step: exact to round-off."""
    rng = np.random.default_rng(RNG_SEED)
    h = 1e-30
    for _ in range(100):
        a = np.array(_random_angles(rng))
        rates = rng.normal(scale=0.05, size=3)
        R = _R132_np(*a)
        dR = _R132_np(*(a + 1j * h * rates)).imag / h
        W = R.T @ dR
        w_truth = np.array([W[2, 1], W[0, 2], W[1, 0]])
        w = en.omega_TO_T_euler132(*a, *rates)
        assert np.allclose(w, w_truth, atol=1e-15, rtol=0)
        assert np.allclose(en.euler132_rates(*a, w), rates, atol=1e-13, rtol=0)


def test_eq4_inertial_rate_and_vector_form():
    rng = np.random.default_rng(RNG_SEED)
    n = 1.05e-3
    for _ in range(100):
        a = np.array(_random_angles(rng))
        rates = rng.normal(scale=0.05, size=3)
        R = _R132_np(*a)
        w_b0 = np.array(en.omega_TO_T_euler132(*a, *rates))
        w_bi_truth = w_b0 + R.T @ np.array([0.0, 0.0, -n])      # omega_0i = -n k0 (eq 3)
        w_bi = en.omega_TN_T_euler132(*a, *rates, n)
        assert np.allclose(w_bi, w_bi_truth, atol=1e-16, rtol=0)
        assert np.allclose(en.omega_TO_T(w_bi, _tup(R), n), w_b0, atol=1e-16, rtol=0)


def test_orbital_frame_axes_and_rate_on_circular_orbit():
    """x0 nadir, y0 along v, right-handed, and the frame turns at omega_0i = -n k0 (eq 3)."""
    rng = np.random.default_rng(RNG_SEED)
    Rr = R_ENVISAT
    n = math.sqrt(MU_PAPER / Rr ** 3)
    for _ in range(20):
        Q = Rotation.random(random_state=rng).as_matrix()
        p, q = Q[:, 0], Q[:, 1]

        def state(t):
            r = Rr * (math.cos(n * t) * p + math.sin(n * t) * q)
            v = Rr * n * (-math.sin(n * t) * p + math.cos(n * t) * q)
            return r, v

        t0 = rng.uniform(0, 6000)
        r, v = state(t0)
        C = np.array(en.dcm_NO(_tup(r), _tup(v)))
        assert np.allclose(C.T @ C, np.eye(3), atol=1e-14)
        assert abs(np.linalg.det(C) - 1) < 1e-14
        assert np.allclose(C[:, 0], -r / Rr, atol=1e-14)                  # nadir
        assert np.allclose(C[:, 1], v / np.linalg.norm(v), atol=1e-14)     # along track
        assert np.allclose(np.cross(C[:, 1], C[:, 2]), C[:, 0], atol=1e-14)  # i0 = j0 x k0
        dt = 1e-2
        Cp = np.array(en.dcm_NO(*map(_tup, state(t0 + dt))))
        Cm = np.array(en.dcm_NO(*map(_tup, state(t0 - dt))))
        W = C.T @ (Cp - Cm) / (2 * dt)                                     # omega_0i^x in O
        assert np.allclose([W[2, 1], W[0, 2], W[1, 0]], [0.0, 0.0, -n], atol=1e-9 * n)
    assert en.mean_motion(Rr, MU_PAPER) == pytest.approx(n, rel=1e-15)


def test_orbital_frame_agrees_with_gravity_gradient_module():
    gg = pytest.importorskip("eddybrake.gravity_gradient")
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(20):
        r, v = rng.normal(size=3) * 7e6, rng.normal(size=3) * 7e3
        assert np.allclose(en.dcm_NO(_tup(r), _tup(v)), gg.dcm_NO(_tup(r), _tup(v)), atol=1e-15)
        a = _random_angles(rng)
        assert np.allclose(en.dcm_OT_euler132(*a), gg.dcm_OT_euler132(*a), atol=1e-15)


# --- eqs (64)-(71): inertia in the orbital frame --------------------------------------------

def test_inertia_orbital_frame_vector_and_angle_forms():
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(200):
        a = _random_angles(rng)
        R = _R132_np(*a)
        Ib = _random_inertia(rng)
        truth = R @ Ib @ R.T
        assert np.allclose(en.inertia_O(_tup(Ib), _tup(R)), truth, atol=1e-12 * np.abs(Ib).max())
        Ip = np.diag(rng.uniform(100, 1000, size=3))
        tp = R @ Ip @ R.T
        got = en.inertia_O_euler132(*np.diag(Ip), *a)
        want = (tp[0, 0], tp[1, 1], tp[2, 2], tp[0, 1], tp[0, 2], tp[1, 2])
        assert np.allclose(got, want, atol=1e-12 * 1000, rtol=0)


def test_eq69_as_printed_is_a_typo():
    """Eq (69) prints -I_yy sin(phi) cos(psi) cos(theta); eq (64) gives sin(theta)."""
    Ixx, Iyy, Izz = 300.0, 200.0, 100.0
    psi, th, ph = 0.3, 0.7, -1.1
    R = _R132_np(psi, th, ph)
    truth = (R @ np.diag([Ixx, Iyy, Izz]) @ R.T)[0, 1]
    c, s = math.cos, math.sin
    printed = (Ixx * (c(th) * c(ph)) * (c(ph) * s(th) * c(psi) + s(ph) * s(psi))
               - Iyy * s(ph) * c(psi) * c(th)
               + Izz * s(ph) * c(th) * (s(ph) * s(th) * c(psi) - c(ph) * s(psi)))
    assert abs(printed - truth) > 1.0
    assert en.inertia_O_euler132(Ixx, Iyy, Izz, psi, th, ph)[3] == pytest.approx(truth, abs=1e-12)


# --- energies: angle forms vs vector forms, identities ---------------------------------------

def test_energy_angle_forms_equal_vector_forms():
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(300):
        a = _random_angles(rng)
        rates = rng.normal(scale=0.03, size=3)
        n = rng.uniform(5e-4, 1.2e-3)
        Ip = np.diag(_random_inertia(rng, principal=True)) * 1e4
        I = _tup(np.diag(Ip))
        R = _tup(_R132_np(*a))
        w_bi = en.omega_TN_T_euler132(*a, *rates, n)
        pairs = [
            (en.kinetic_energy(I, w_bi), en.kinetic_energy_principal(*Ip, w_bi)),
            (en.gg_potential(I, R, n), en.gg_potential_euler132(*Ip, a[1], a[2], n)),
            (en.delta_energy(I, w_bi, R, n), en.delta_energy_euler132(*Ip, w_bi, *a, n)),
            (en.total_energy(I, w_bi, R, n), en.total_energy_euler132(*Ip, w_bi, *a, n)),
            (en.kinetic_energy_ni(I, w_bi, R, n), en.kinetic_energy_ni_euler132(*Ip, *a, *rates)),
            (en.potential_ni(I, R, n), en.potential_ni_euler132(*Ip, *a, n)),
        ]
        ei = en.energy_integrals(I, w_bi, R, n)
        scale = ei.K + abs(ei.delta_E) + ei.U_GG + ei.K_NI + 1e-30
        for vec, ang in pairs:
            assert abs(vec - ang) <= 1e-12 * scale
        for got, want in ((ei.K, pairs[0][0]), (ei.U_GG, pairs[1][0]), (ei.delta_E, pairs[2][0]),
                          (ei.E, pairs[3][0]), (ei.K_NI, pairs[4][0]), (ei.U_NI, pairs[5][0])):
            assert abs(got - want) <= 1e-12 * scale


def test_energy_integrals_numpy_truth_and_identity_eq32():
    """Independent numpy evaluation (any inertia tensor), and E = K + U_GG + dE = K_NI + U_NI."""
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(300):
        Ib = _random_inertia(rng)
        R = Rotation.random(random_state=rng).as_matrix()
        w = rng.normal(scale=0.05, size=3)
        n = rng.uniform(5e-4, 1.2e-3)
        x0, k0 = R[0], R[2]                      # orbital axes in body components
        wn = -n * k0                             # omega_0i in body axes, eq (3)
        K = 0.5 * w @ Ib @ w
        U = 1.5 * n * n * (x0 @ Ib @ x0)
        dE = -(Ib @ w) @ wn
        wb0 = w - wn
        KNI = 0.5 * wb0 @ Ib @ wb0
        UNI = 0.5 * n * n * (3 * x0 @ Ib @ x0 - k0 @ Ib @ k0)
        ei = en.energy_integrals(_tup(Ib), _tup(w), _tup(R), n)
        scale = K + abs(dE) + U
        for got, want in ((ei.K, K), (ei.U_GG, U), (ei.delta_E, dE), (ei.K_NI, KNI), (ei.U_NI, UNI),
                          (ei.E, K + U + dE), (ei.K_NI + ei.U_NI, K + U + dE)):
            assert abs(got - want) <= 1e-13 * scale


def test_energy_integrals_N_equals_dcm_form():
    rng = np.random.default_rng(RNG_SEED)
    Ib = _random_inertia(rng)
    for _ in range(50):
        r, v = rng.normal(size=3) * 7e6, rng.normal(size=3) * 7e3
        q = Rotation.random(random_state=rng).as_quat(scalar_first=True)
        w = rng.normal(scale=0.05, size=3)
        C_NO = np.array(en.dcm_NO(_tup(r), _tup(v)))
        C_NT = Rotation.from_quat(q, scalar_first=True).as_matrix()
        n = math.sqrt(MU_PAPER / np.linalg.norm(r) ** 3)
        a = en.energy_integrals_N(_tup(Ib), _tup(w), _tup(q), _tup(r), _tup(v), MU_PAPER)
        b = en.energy_integrals(_tup(Ib), _tup(w), _tup(C_NO.T @ C_NT), n)
        assert np.allclose(a, b, rtol=1e-12, atol=1e-12 * (b.K + abs(b.delta_E) + b.U_GG))


def test_input_validation():
    I = ((1.0, 0, 0), (0, 2.0, 0), (0, 0, 3.0))
    with pytest.raises(ValueError, match="n must be"):
        en.energy_integrals(I, (0.0, 0.0, 0.0), en.dcm_OT_euler132(0, 0, 0), -1.0)
    with pytest.raises(ValueError, match="span a plane"):
        en.dcm_NO((7e6, 0.0, 0.0), (1.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="a_m"):
        en.mean_motion(0.0)
    with pytest.raises(ValueError, match="theta"):
        en.euler132_rates(0.0, math.pi / 2, 0.0, (0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="I_2"):
        en.potential_ni_range(1.0, -2.0, 3.0, 1e-3)


# --- conservation along an independent gravity-gradient trajectory ---------------------------

def _integrate_gg(I_b, q0, w0, Rr, n, p, q, t_end, n_out):
    """Independent numpy model: Euler + GG torque 3 n^2 u x I u, quaternion kinematics (q_TN)."""
    Iinv = np.linalg.inv(I_b)

    def dcm(qq):
        w, x, y, z = qq / np.linalg.norm(qq)
        return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                         [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                         [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])

    def rhs(t, y):
        qq, w = y[:4], y[4:]
        u_N = math.cos(n * t) * p + math.sin(n * t) * q
        u = dcm(qq).T @ u_N
        T = 3.0 * n * n * np.cross(u, I_b @ u)
        dw = Iinv @ (T - np.cross(w, I_b @ w))
        qw, qx, qy, qz = qq
        ox, oy, oz = w
        dq = 0.5 * np.array([-qx * ox - qy * oy - qz * oz, qw * ox + qy * oz - qz * oy,
                             qw * oy - qx * oz + qz * ox, qw * oz + qx * oy - qy * ox])
        return np.concatenate([dq, dw])

    t_eval = np.linspace(0.0, t_end, n_out)
    sol = solve_ivp(rhs, (0.0, t_end), np.concatenate([q0, w0]), method="DOP853", rtol=1e-12,
                    atol=np.array([1e-13] * 4 + [1e-16] * 3), t_eval=t_eval)
    assert sol.success
    r = Rr * (np.outer(np.cos(n * t_eval), p) + np.outer(np.sin(n * t_eval), q))
    v = Rr * n * (np.outer(-np.sin(n * t_eval), p) + np.outer(np.cos(n * t_eval), q))
    qs = sol.y[:4].T / np.linalg.norm(sol.y[:4].T, axis=1)[:, None]
    return t_eval, qs, sol.y[4:].T, r, v


def _initial_state(I_b, euler_deg, w_deg_s, w_frame, p, q):
    """q_TN and omega_TN_T at t = 0 from the attitude w.r.t. O and a rate in O or T components."""
    C_NO = np.column_stack([-p, q, -np.cross(p, q)])          # at t = 0 (x0 nadir, y0 = v, z0 = -h)
    R = _R132_np(*(np.array(euler_deg) * D2R))               # dcm_OT
    C_NT = C_NO @ R
    q_TN = Rotation.from_matrix(C_NT).as_quat(scalar_first=True)
    w = np.array(w_deg_s) * D2R
    w_T = R.T @ w if w_frame == "O" else w
    return q_TN, w_T


CASES = [
    # name, inertia, Euler angles [deg], rate [deg/s], frame of the rate components
    ("envisat_librating", np.diag(I_ENVISAT), (0.3, 1.0, 88.0), (0.05, 0.05, 0.05), "O"),
    ("envisat_tumbling", np.diag(I_ENVISAT), (0.3, 100.0, 88.0), (1.0, 1.0, 1.0), "O"),
    ("envisat_2013", np.diag(I_ENVISAT), (90.0, 62.0, 0.0), (1.2535, 0.0, 2.3575), "O"),
    ("nonprincipal_tumbling",
     np.array([[300.0, 20.0, -15.0], [20.0, 220.0, 10.0], [-15.0, 10.0, 120.0]]),
     (20.0, -30.0, 50.0), (0.8, -0.5, 0.3), "T"),
]


@pytest.mark.parametrize("name,I_b,euler_deg,w_deg_s,w_frame", CASES, ids=[c[0] for c in CASES])
def test_energy_conserved_under_gravity_gradient(name, I_b, euler_deg, w_deg_s, w_frame):
    Rr = R_ENVISAT
    n = math.sqrt(MU_PAPER / Rr ** 3)
    rng = np.random.default_rng(RNG_SEED)
    Q = Rotation.random(random_state=rng).as_matrix()        # inclined orbit plane
    p, q = Q[:, 0], Q[:, 1]
    q0, w0 = _initial_state(I_b, euler_deg, w_deg_s, w_frame, p, q)
    t_end = 3.0 * 2.0 * math.pi / n                          # three orbits
    t, qs, ws, r, v = _integrate_gg(I_b, q0, w0, Rr, n, p, q, t_end, 600)
    Ibt = _tup(I_b)
    ei = [en.energy_integrals_N(Ibt, _tup(ws[k]), _tup(qs[k]), _tup(r[k]), _tup(v[k]), MU_PAPER)
          for k in range(len(t))]
    E = np.array([e.E for e in ei])
    E_ni = np.array([e.K_NI + e.U_NI for e in ei])
    K = np.array([e.K for e in ei])
    U = np.array([e.U_GG for e in ei])
    E0 = abs(E[0])
    assert E0 > 1e-3                                          # relative measure is meaningful
    tol = 1e-8
    assert np.ptp(E_ni) <= tol * E0, f"K_NI + U_NI varies by {np.ptp(E_ni) / E0:.2e}"
    assert np.ptp(E) <= tol * E0, f"E = K + U_GG + dE varies by {np.ptp(E) / E0:.2e}"
    # not vacuous: the parts exchange energy at least 1000x the tolerance
    assert np.ptp(K) > 1e3 * tol * E0
    assert np.ptp(U) > 1e3 * tol * E0
    # and the wrong sign of eq (3) (omega_0i = +n k0, the "z0 parallel to h" reading) is not conserved
    E_wrong = np.array([e.K + e.U_GG - e.delta_E for e in ei])
    assert np.ptp(E_wrong) > 1e3 * tol * E0


# --- Envisat numbers of seed 001 sec. 3.4.1 ------------------------------------------------

def test_u_ni_range_against_numerical_optimisation():
    """max/min of U_NI over all attitudes = 1/2 n^2 (3 I_max - I_min), 1/2 n^2 (3 I_min - I_max)."""
    n = math.sqrt(MU_PAPER / R_ENVISAT ** 3)
    I = np.diag(I_ENVISAT)
    f = lambda rv: en.potential_ni(_tup(I), _tup(Rotation.from_rotvec(rv).as_matrix()), n)  # noqa: E731
    rng = np.random.default_rng(RNG_SEED)
    best_min, best_max = np.inf, -np.inf
    for _ in range(8):
        x0 = Rotation.random(random_state=rng).as_rotvec()
        best_min = min(best_min, minimize(f, x0, method="Nelder-Mead",
                                          options=dict(xatol=1e-10, fatol=1e-16, maxiter=4000)).fun)
        best_max = max(best_max, -minimize(lambda x: -f(x), x0, method="Nelder-Mead",
                                           options=dict(xatol=1e-10, fatol=1e-16, maxiter=4000)).fun)
    u_min, u_max, du = en.potential_ni_range(*I_ENVISAT, n)
    assert best_min == pytest.approx(u_min, rel=1e-8)
    assert best_max == pytest.approx(u_max, rel=1e-8)
    assert du == pytest.approx(2 * n * n * (I_ENVISAT[0] - I_ENVISAT[2]), rel=1e-14)


@pytest.mark.xfail(strict=True, reason="seed 001 eq (44) prints <= 0.48 J; max - min of eq (34) at "
                   "770 km is 2 n^2 (I_max - I_min) = 0.245 J (0.49 J without the 1/2 of eq 34, which "
                   "does not round to 0.48 either); see docs/physics/energy.md")
def test_threshold_eq44_envisat():
    n = math.sqrt(MU_PAPER / R_ENVISAT ** 3)
    assert en.potential_ni_range(*I_ENVISAT, n)[2] == pytest.approx(0.48, rel=0.01)


@pytest.mark.xfail(strict=True, reason="seed 001 eq (46) prints <= 0.036 J; max - min of eq (34) at "
                   "760 km is 0.0197 J (0.0394 J without the 1/2); see docs/physics/energy.md")
def test_threshold_eq46_flat_satellite():
    n = math.sqrt(MU_PAPER / (R_EARTH + 760e3) ** 3)
    assert en.potential_ni_range(1000.0, 1000.0, 10000.0, n)[2] == pytest.approx(0.036, rel=0.01)


def test_thresholds_printed_digits_single_out_3n2_Imax_plus_Imin():
    """What the two printed thresholds do tell (docs/physics/energy.md, "Thresholds"): among the
    linear forms n^2 (a I_max + c I_min) with a, c multiples of 1/2 in [-4, 4], only a = c = 3
    rounds to both 0.48 J (eq 44, Envisat, 770 km) and 0.036 J (eq 46, flat satellite, 760 km);
    every multiple of the true range 2 n^2 (I_max - I_min) (c = -a) misses one of them.  That is
    why the ratios printed / true range differ (1.96 and 1.83): they follow
    3 (I_max + I_min) / (2 (I_max - I_min)) = 1.5 (1 + r)/(1 - r), r = I_min/I_max, which depends on
    the body.  An empirical form: nothing in the paper derives it."""
    cases = ((I_ENVISAT, R_ENVISAT, 0.48, 2), ((1000.0, 1000.0, 10000.0), R_EARTH + 760e3, 0.036, 3))
    grid = [k / 2 for k in range(-8, 9)]
    fits = [(a, c) for a in grid for c in grid
            if all(round(MU_PAPER / R ** 3 * (a * max(I) + c * min(I)), d) == p for I, R, p, d in cases)]
    assert fits == [(3.0, 3.0)]
    for I, R, p, d in cases:
        n2 = MU_PAPER / R ** 3
        r = min(I) / max(I)
        ratio_true = p / (2 * n2 * (max(I) - min(I)))
        half_unit = 0.5 * 10.0 ** -d / (2 * n2 * (max(I) - min(I)))   # rounding of the printed digits
        assert abs(ratio_true - 1.5 * (1 + r) / (1 - r)) <= half_unit


def test_envisat_2013_initial_state_geometry():
    """Seed 001 sec. 3.4.1, Fig. 9: 2.67 deg/s about the max-inertia axis X_b, 62 deg from nadir in
    the X0-Z0 plane, min-inertia axis Z_b along-track.  With our eq (1), attitude (90, 62, 0) deg
    puts X_b exactly on the rate [1.2535, 0, 2.3575] deg/s read in ORBITAL components: so the
    paper's initial rates are orbital-frame components of omega_bi."""
    R = np.array(en.dcm_OT_euler132(90 * D2R, 62 * D2R, 0.0))
    w_O = np.array([1.2535, 0.0, 2.3575])
    assert np.linalg.norm(w_O) == pytest.approx(2.67, rel=2e-5)
    assert np.allclose(R[:, 0], w_O / np.linalg.norm(w_O), atol=2e-5)     # X_b on the spin
    assert np.allclose(abs(R[1, 2]), 1.0, atol=1e-15)                      # Z_b along +-Y0
    assert math.degrees(math.acos(R[0, 0])) == pytest.approx(62.0, abs=1e-9)  # 62 deg from nadir


ENVISAT_KNI = [
    ("case1", (0.3, 1.0, 88.0), (0.05, 0.05, 0.05), 0.2541),
    ("case2", (0.3, 100.0, 88.0), (1.0, 1.0, 1.0), 45.58),
    ("case3_2013", (90.0, 62.0, 0.0), (1.2535, 0.0, 2.3575), 140.06),
]


def _envisat_state(euler_deg, w_deg_s):
    """n, R_b->0 (eq 1) and the printed rate rotated into the body (read in orbital components)."""
    n = math.sqrt(MU_PAPER / R_ENVISAT ** 3)
    R = _R132_np(*(np.array(euler_deg) * D2R))
    return n, R, R.T @ (np.array(w_deg_s) * D2R)


@pytest.mark.xfail(strict=True, reason="K_NI of seed 001 sec. 3.4.1 (0.2541, 45.58, 140.06 J) does not "
                   "follow from eq (33) with the stated initial states read as w_bi (rate in "
                   "body/orbital axes, sign of eq 3, 1/2 factors, 700-800 km, Euler sequences); "
                   "ours: 0.283, 48.1, 145.9 J.  Cases 2 and 3 follow under another reading: "
                   "test_envisat_printed_value_is_K_of_the_printed_rates; see docs/physics/energy.md")
@pytest.mark.parametrize("name,euler_deg,w_deg_s,paper", ENVISAT_KNI, ids=[c[0] for c in ENVISAT_KNI])
def test_envisat_K_NI_paper_values(name, euler_deg, w_deg_s, paper):
    n, R, w_T = _envisat_state(euler_deg, w_deg_s)           # orbital components, see geometry test
    K_NI = en.kinetic_energy_ni(_tup(np.diag(I_ENVISAT)), _tup(w_T), _tup(R), n)
    assert K_NI == pytest.approx(paper, rel=0.005)


#: the reading "the paper printed K = 1/2 w.Iw of its printed rates" (equivalently: eq 33 with the
#: printed rates taken as w_b0, the rate relative to the orbital frame); case 1 does not follow
_K_READING = [pytest.param(*c, marks=pytest.mark.xfail(
    strict=True, reason="case 1: K of the printed rates is 0.0987 J (orbital components) or 0.103 J "
    "(body components), not 0.2541 J; no reading tried gives it (docs/physics/energy.md)"))
    if c[0] == "case1" else c for c in ENVISAT_KNI]


@pytest.mark.parametrize("name,euler_deg,w_deg_s,paper", _K_READING, ids=[c[0] for c in ENVISAT_KNI])
def test_envisat_printed_value_is_K_of_the_printed_rates(name, euler_deg, w_deg_s, paper):
    """Independent numpy evaluation of 1/2 sum I_i w_i^2 with the printed rate in orbital components
    rotated into the body by eq (1): 45.77 J (case 2, +0.41 %) and 140.27 J (case 3, +0.15 %,
    = 1/2 I_max |w|^2 since the spin lies on X_b) against the printed 45.58 and 140.06 J."""
    _, _, w_T = _envisat_state(euler_deg, w_deg_s)
    K = 0.5 * float(np.sum(np.array(I_ENVISAT) * w_T ** 2))
    assert K == pytest.approx(en.kinetic_energy(_tup(np.diag(I_ENVISAT)), _tup(w_T)), rel=1e-14)
    assert K == pytest.approx(paper, rel=0.005)


def test_printed_bounded_cases_exceed_the_true_range_of_U_NI():
    """The paper's argument for its "bounded" examples (K_NI below the upper limit of the threshold,
    sec. 3.4.1 case 1 and sec. 3.4.2) fails on its own printed numbers once the upper limit is the
    true range of eq (34), 2 n^2 (I_max - I_min) (checked against an optimisation over SO(3) in
    test_u_ni_range_against_numerical_optimisation): 0.2541 J > 0.2449 J and 0.029 J > 0.0197 J.
    Both initial attitudes sit at the minimum of U_NI (within 4e-4 J), so with the printed K_NI the
    energy E exceeds the absolute maximum of U_NI: every attitude is energetically open."""
    for I, R, euler, printed in ((I_ENVISAT, R_ENVISAT, (0.3, 1.0, 88.0), 0.2541),
                                 ((1000.0, 1000.0, 10000.0), R_EARTH + 760e3, (0.1, 0.1, 0.1), 0.029)):
        n2 = MU_PAPER / R ** 3
        du = 2 * n2 * (max(I) - min(I))
        Rm = _R132_np(*(np.array(euler) * D2R))
        Ib = np.diag(I)
        u0 = 0.5 * n2 * (3 * Rm[0] @ Ib @ Rm[0] - Rm[2] @ Ib @ Rm[2])
        u_min, u_max = 0.5 * n2 * (3 * min(I) - max(I)), 0.5 * n2 * (3 * max(I) - min(I))
        assert u_max - u_min == pytest.approx(du, rel=1e-12)
        assert 0.0 <= u0 - u_min < 4e-4
        assert printed > du
        assert u0 + printed > u_max
