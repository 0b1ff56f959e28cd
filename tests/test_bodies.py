"""Tests of eddybrake.bodies (TargetModel, ChaserModel) against independent truths.

The truths are numpy / scipy / magpylib implementations written from the papers' equations,
never our own output:

* point-mass gravity :math:`-\\mu m \\vec r/r^3` (seed 000 eq 22), numpy;
* gravity-gradient torque :math:`3\\mu/R^5\\,\\vec r_T\\times\\mathbf I\\vec r_T` (seed 001
  eqs 6-8 in vector form), numpy;
* attitude: ``scipy.spatial.transform.Rotation`` (scalar-LAST quaternions: our scalar-first
  ``q_TN = (w, x, y, z)`` is passed as ``(x, y, z, w)``; ``as_matrix()`` is dcm_NT, T -> N);
* the coil's exact field: ``magpylib.func.circle_field`` (Ortner et al. 2023 formulation) and its
  gradient by a 5-point central finite difference of magpylib; the coil's dipole field:
  ``magpylib.func.dipole_field`` with :math:`m = N I \\pi a^2 \\hat n`; dipole gradients
  (coil dipole, Earth dipole) from the analytic gradient of seed 000 eq (72) in numpy, itself
  checked against a finite difference of magpylib's dipole;
* Magnetic Tensor Theory (seed 000 eqs 3, 5-7, 17): :math:`\\vec\\Omega = (\\vec\\omega_T -
  \\vec\\omega_C)\\times\\vec B_c + \\vec\\omega_T\\times\\vec B_E - \\Lambda_E\\vec v`,
  :math:`\\vec m = \\mathbf C\\mathbf M_{eff}\\mathbf C^T\\vec\\Omega`, torque
  :math:`\\vec m\\times\\vec B`, force :math:`\\Lambda\\vec m`; reactions eqs (8)-(9);
* the free fall of the coil centre: scipy ``solve_ivp`` (DOP853), and the fourth-order term of
  the Lagrange f and g series (Bate, Mueller & White, *Fundamentals of Astrodynamics*, ch. 4)
  for the size of the remainder of the cubic Taylor expansion the code uses;
* the coil axis: ``Rotation.from_rotvec(omega tau).apply(axis)``;
* conservation of the total linear and angular momentum of target + chaser over a step.

magpylib 6 uses scipy's mu_0 (CODATA 2022); the core uses 4e-7*pi like seed 000.  We take
magpylib's H-field times ``MU0 = 4e-7*pi`` so that the 1.3e-10 difference of mu_0 does not enter.

Tolerances (each test states its own derivation):

* closed forms (gravity, gravity gradient, dipole fields, rotations, MTT products):
  ``1e-12`` of the sum of the magnitudes of the terms that enter (floating-point error analysis:
  a few ulps per operation, amplified by cancellation at most up to that sum);
* the exact loop field: magpylib and the core agree to ``1e-12`` relative at >= 2 a from the
  wire (tests/test_coil.py measures both to a few eps there);
* the gradient of the exact loop field by finite differences: ``2e-10`` of ``|Lambda|``
  (truncation + rounding bound derived in :func:`_circle_field_and_fd_jacobian`, and its
  truncation measured by Richardson at every point).
"""
from __future__ import annotations

import itertools
import math
import os

import magpylib as magpy
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from eddybrake import compiled
from eddybrake.bodies import ChaserModel, TargetModel

RNG_SEED = 12345
MU = 398600.44e9                 # [m^3/s^2], seed 000 (passed explicitly to the models)
MU0 = 4e-7 * math.pi             # [N/A^2], seed 000 after eq (72)
R_ORBIT = 7078.0e3               # [m], 700 km circular orbit
EARTH_M = 7.72e22                # [A m^2], the Earth's dipole moment passed to the model
N_STATES = 200
EPS_CLOSED = 1e-12               # closed forms, relative to the sum of the magnitudes
EPS_FD = 2e-10                   # finite-difference gradient of magpylib, relative to |Lambda|
TARGET_MASS = 3000.0             # [kg]
MU_EFF = 0.95                    # seed 000 eq 5 (SEED-NOTES fact 1)

# The tests that step the models run both cores: the Python reference and the compiled step of
# eddybrake._cbodies (skipped when it is not built, but it must be under CI; its bit-for-bit
# agreement with the reference is tests/test_compiled_bodies.py).  The loads, the coil pose and
# the stage records are the Python reference's own functions.
_COMPILED_MISSING = compiled.load("_cbodies")[0] is None and not os.environ.get("CI")
CORES = ["python", pytest.param("compiled", marks=pytest.mark.skipif(
    _COMPILED_MISSING, reason="eddybrake._cbodies not built (tools/build_ccore.py)"))]


# ------------------------------------------------------------------------------------------
# helpers (numpy truths)
# ------------------------------------------------------------------------------------------

def _tup(a):
    a = np.asarray(a, dtype=float)
    if a.ndim == 1:
        return tuple(float(x) for x in a)
    return tuple(tuple(float(x) for x in row) for row in a)


def _dcm(q_wxyz):
    """dcm_NT of a scalar-first quaternion, by scipy (which wants scalar-last)."""
    q = np.asarray(q_wxyz, float)
    return Rotation.from_quat(q[..., [1, 2, 3, 0]]).as_matrix()


def _unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _random_units(rng, n):
    return _unit(rng.normal(size=(n, 3)))


def _random_inertia(rng):
    """Symmetric inertia tensor: principal moments from a random point-mass extent (so the
    triangle inequality holds), in random principal axes [kg m^2]."""
    s = rng.uniform(1.0, 4.0, 3) ** 2 * TARGET_MASS / 12.0      # int x^2 dm etc.
    principal = np.array([s[1] + s[2], s[0] + s[2], s[0] + s[1]])
    Q = Rotation.random(random_state=rng).as_matrix()
    I = Q @ np.diag(principal) @ Q.T
    return 0.5 * (I + I.T)


def _random_tensor(rng):
    """Symmetric positive semi-definite magnetic tensor [S m^4], ~1e5..1e6."""
    L = rng.normal(size=(3, 3)) * 4e2
    M = L @ L.T
    return 0.5 * (M + M.T)


def _dipole_field_jacobian_np(m, r):
    """Gradient of seed 000 eq (72): dB_i/dr_j = 3 mu0/(4 pi r^5) [m_i r_j + m_j r_i
    + (m.r) delta_ij - 5 (m.r) r_i r_j / r^2] [T/m]; m [A m^2], r [m] (point - dipole)."""
    m, r = np.asarray(m, float), np.asarray(r, float)
    rn = np.linalg.norm(r)
    mr = m @ r
    k = 3.0 * MU0 / (4.0 * np.pi * rn ** 5)
    return k * (np.outer(m, r) + np.outer(r, m) + mr * np.eye(3) - 5.0 * mr * np.outer(r, r) / rn ** 2)


def _dipole_field_np(m, r):
    """seed 000 eq (72): B = mu0/(4 pi) [3 (m.r) r / r^5 - m / r^3] [T]."""
    m, r = np.asarray(m, float), np.asarray(r, float)
    rn = np.linalg.norm(r)
    return MU0 / (4.0 * np.pi) * (3.0 * (m @ r) * r / rn ** 5 - m / rn ** 3)


def _coil_rotations(axes):
    """Rotations that take magpylib's loop axis (local z) to each unit ``axes[k]``."""
    z = np.array([0.0, 0.0, 1.0])
    cr = np.cross(z, axes)
    s = np.linalg.norm(cr, axis=1)
    ang = np.arctan2(s, axes @ z)
    rot = Rotation.from_rotvec(cr / s[:, None] * ang[:, None])
    assert np.abs(rot.apply(z) - axes).max() < 1e-15
    return rot


def _circle_field_and_fd_jacobian(rel, axes, NI, radius):
    """Exact loop field (magpylib) and its gradient by a 5-point central difference.

    ``rel`` = field point - coil centre (n, 3) [m]; ``axes`` unit axes; ``NI`` ampere-turns [A];
    ``radius`` [m].  Step ``delta = 2**floor(log2(1e-3 d))`` (d = distance to the wire), a power
    of two so that ``rel +- k delta`` is exact in floating point (no error in the step itself).

    FD error bound: truncation ``delta^4/30 |d^5 B/ds^5|``; every component of B is harmonic
    and, along a line, analytic in a complex disc of radius d (the singularity of the kernel
    1/|x - y| on the line x + s e lies at |s| = |x - y| >= d), so Cauchy's estimate on the disc
    of radius d/2 gives |d^5 B| <= 5! M / (d/2)^5 with M <~ 2 |B|: truncation
    <= 128 (delta/d)^4 M/d <= 1.3e-10 |Lambda| for delta/d <= 1e-3 (|Lambda| ~ |B|/d..3|B|/d).
    Rounding: 1.5 eps_B |B| / delta with magpylib's eps_B ~ 3e-15 and delta >= 5e-4 d:
    <= 1e-11 |Lambda|.  Total <= 1.5e-10 |Lambda|: tolerance EPS_FD = 2e-10.  The truncation
    actually present is measured by Richardson (stencil at delta vs 2 delta) and returned.

    Returns
    -------
    B (n, 3) [T], Lambda (n, 3, 3) [T/m] with Lambda[k, i, j] = dB_i/dx_j,
    and the Richardson estimate of |error of Lambda| (n,) [T/m].
    """
    n = len(rel)
    z = np.einsum("ij,ij->i", rel, axes)
    rho = np.linalg.norm(rel - z[:, None] * axes, axis=1)
    dwire = np.hypot(rho - radius, z)
    delta = 2.0 ** np.floor(np.log2(1e-3 * dwire))
    offsets = (-4, -2, -1, 1, 2, 4)
    pts = [rel]
    for j in range(3):
        for k in offsets:
            p = rel.copy()
            p[:, j] += k * delta
            pts.append(p)
    P = len(pts)
    obs = np.concatenate(pts)                                # block b = point kind b
    rot = _coil_rotations(axes)
    rot_all = Rotation.concatenate([rot] * P)
    H = magpy.func.circle_field("H", obs, diameters=np.full(n * P, 2.0 * radius),
                                currents=np.tile(np.asarray(NI, float), P),
                                positions=np.zeros((n * P, 3)), orientations=rot_all)
    Bs = MU0 * H.reshape(P, n, 3)
    B = Bs[0]
    L1 = np.empty((n, 3, 3))
    L2 = np.empty((n, 3, 3))
    for j in range(3):
        f = {k: Bs[1 + 6 * j + i] for i, k in enumerate(offsets)}
        L1[:, :, j] = (f[-2] - 8 * f[-1] + 8 * f[1] - f[2]) / (12 * delta[:, None])
        L2[:, :, j] = (f[-4] - 8 * f[-2] + 8 * f[2] - f[4]) / (24 * delta[:, None])
    richardson = np.linalg.norm(L2 - L1, axis=(1, 2)) / 15.0   # error(2 delta) = 16 error(delta)
    return B, L1, richardson


def _magpy_dipole_field(rel, moments):
    return MU0 * magpy.func.dipole_field("H", rel, moments=moments)


# ------------------------------------------------------------------------------------------
# random cases and their truth parts (computed once)
# ------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def cases():
    """N_STATES random target states with a coil 5-40 m away, and the field truths."""
    rng = np.random.default_rng(RNG_SEED)
    n = N_STATES
    u = _random_units(rng, n)
    r = u * (R_ORBIT + rng.uniform(-5e3, 5e3, n))[:, None]
    t_dir = _unit(np.cross(u, _random_units(rng, n)))
    v = t_dir * math.sqrt(MU / R_ORBIT) + rng.uniform(-5.0, 5.0, (n, 3))
    q = Rotation.random(n, random_state=rng).as_quat()[:, [3, 0, 1, 2]]   # scalar first
    q[::2] *= -1.0                                                        # both hemispheres
    w_T = _random_units(rng, n) * np.radians(rng.uniform(0.0, 10.0, n))[:, None]
    dist = rng.uniform(5.0, 40.0, n)
    rel = _random_units(rng, n) * dist[:, None]          # target - coil centre
    c = r - rel
    rel = r - c                                          # exact (Sterbenz), what both codes see
    axis_raw = rng.normal(size=(n, 3)) * 3.0             # not normalised: set_coil normalises
    axis = _unit(axis_raw)
    NI = rng.uniform(0.2, 1.0, n) * 500 * 115.0          # > 0: see test_negative_ampere_turns
    radius = 1.65
    w_C = _random_units(rng, n) * np.radians(rng.uniform(0.0, 10.0, n))[:, None]
    v_c = v + rng.uniform(-1.0, 1.0, (n, 3))
    inertia = np.array([_random_inertia(rng) for _ in range(n)])
    tensor = np.array([_random_tensor(rng) for _ in range(n)])

    B_ex, L_ex, rich = _circle_field_and_fd_jacobian(rel, axis, NI, radius)
    assert np.all(rich <= 0.1 * EPS_FD * np.linalg.norm(L_ex, axis=(1, 2))), \
        "FD truncation larger than its bound: the truth itself is not accurate enough"
    m_c = (NI * math.pi * radius ** 2)[:, None] * axis
    B_dip = _magpy_dipole_field(rel, m_c)
    L_dip = np.array([_dipole_field_jacobian_np(m_c[k], rel[k]) for k in range(n)])
    m_E = np.array([0.0, 0.0, -EARTH_M])
    B_E = np.array([_dipole_field_np(m_E, r[k]) for k in range(n)])
    L_E = np.array([_dipole_field_jacobian_np(m_E, r[k]) for k in range(n)])
    return dict(n=n, r=r, v=v, q=q, w_T=w_T, c=c, v_c=v_c, axis=axis, axis_raw=axis_raw, NI=NI,
                radius=radius, w_C=w_C, inertia=inertia, tensor=tensor, C=_dcm(q),
                B_ex=B_ex, L_ex=L_ex, B_dip=B_dip, L_dip=L_dip, B_E=B_E, L_E=L_E)


def test_truth_dipole_gradient_vs_magpylib_fd():
    """The numpy dipole gradient (truth) vs a 5-point FD of magpylib's dipole: 1e-9.

    Step 1e-3 |r|: truncation |r|^4 1e-12/30 |d^5 B| ~ 1e-12 * 2520/30 |B|/|r| ~ 3e-11 |Lambda|."""
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(20):
        m = rng.normal(size=3) * 1e5
        r = rng.normal(size=3) * 10.0
        h = 1e-3 * np.linalg.norm(r)
        L = np.empty((3, 3))
        for j in range(3):
            e = np.zeros(3)
            e[j] = h
            f = _magpy_dipole_field(np.array([r - 2 * e, r - e, r + e, r + 2 * e]), m)
            L[:, j] = (f[0] - 8 * f[1] + 8 * f[2] - f[3]) / (12 * h)
        ref = _dipole_field_jacobian_np(m, r)
        assert np.linalg.norm(L - ref) <= 1e-9 * np.linalg.norm(ref)
        assert np.linalg.norm(_dipole_field_np(m, r) - _magpy_dipole_field(r, m)) <= \
            1e-13 * np.linalg.norm(_dipole_field_np(m, r))


def _state(cs, k, w_T=None):
    w = cs["w_T"][k] if w_T is None else w_T
    return _tup(np.concatenate([cs["r"][k], cs["v"][k], cs["q"][k], w]))


def _truth_loads(r, v, C, w_T, inertia, M_eff, gravity, gg, coil_parts, earth, w_C):
    """Force (N) and torque (T axes) on the target from the papers' equations, numpy.

    ``coil_parts``: None or (B_c, Lambda_c, relative FD error of Lambda_c); ``earth``: "off",
    "dipole" or "dipole+rate".  Returns F, T_T, error bounds tol_F, tol_T and the coil-only parts
    (F_c, T_c in N, B_c)."""
    F = np.zeros(3)
    T = np.zeros(3)
    sF = sT = 0.0          # sums of magnitudes, for the rounding bound
    sF_fd = 0.0            # magnitude of the FD-gradient force term
    rn = np.linalg.norm(r)
    if gravity:                                               # seed 000 eq 22
        Fg = -MU * TARGET_MASS * r / rn ** 3
        F += Fg
        sF += np.linalg.norm(Fg)
    if gg:                                                    # seed 001 eqs 6-8, vector form
        r_T = C.T @ r
        Ir = inertia @ r_T
        T += 3.0 * MU / rn ** 5 * np.cross(r_T, Ir)
        sT += 3.0 * MU / rn ** 5 * np.linalg.norm(r_T) * np.linalg.norm(Ir)
    w_N = C @ w_T
    F_c = T_c = B_c = np.zeros(3)
    tol_Fc = tol_Tc = 0.0
    if coil_parts is not None or earth != "off":
        Omega = np.zeros(3)
        sO = 0.0
        B_tot = np.zeros(3)
        L_tot = np.zeros((3, 3))
        if coil_parts is not None:
            B_c, L_c, eps_L = coil_parts
            w_rel = w_N - w_C                                   # seed 000 eq 17
            Omega += np.cross(w_rel, B_c)                       # eq 3
            sO += np.linalg.norm(w_rel) * np.linalg.norm(B_c)
            B_tot = B_tot + B_c
            L_tot = L_tot + L_c
        if earth != "off":
            B_E = _dipole_field_np((0.0, 0.0, -EARTH_M), r)
            L_E = _dipole_field_jacobian_np((0.0, 0.0, -EARTH_M), r)
            Omega += np.cross(w_N, B_E)                         # seed 001 eq 50
            sO += np.linalg.norm(w_N) * np.linalg.norm(B_E)
            if earth == "dipole+rate":                          # Omega -= dB/dt = Lambda_E v
                Omega -= L_E @ v
                sO += np.linalg.norm(L_E) * np.linalg.norm(v)
            B_tot = B_tot + B_E
            L_tot = L_tot + L_E
        m = C @ M_eff @ C.T @ Omega                             # eqs 3, 5 (tensor in T)
        sm = np.linalg.norm(M_eff, 2) * sO
        T_N = np.cross(m, B_tot)                                # eq 6 / seed 001 eq 50
        F += L_tot @ m                                          # eq 7
        T += C.T @ T_N
        sT += sm * (np.linalg.norm(B_c) + np.linalg.norm(B_tot))
        sF += sm * (np.linalg.norm(L_tot) + (np.linalg.norm(L_c) if coil_parts is not None else 0.0))
        if coil_parts is not None:
            F_c = L_c @ m
            T_c = np.cross(m, B_c)
            sF_fd = eps_L * np.linalg.norm(L_c) * sm
            # bounds of the coil parts alone (what reacts on the chaser)
            tol_Fc = (2 * EPS_CLOSED + eps_L) * np.linalg.norm(L_c) * sm
            tol_Tc = 2 * EPS_CLOSED * np.linalg.norm(B_c) * sm
    tol_F = EPS_CLOSED * sF + sF_fd
    tol_T = EPS_CLOSED * sT
    return F, T, tol_F, tol_T, (F_c, T_c, B_c, tol_Fc, tol_Tc)


def _target(cs, k, gravity=True, gg=True, coil="exact", earth="off", mu=MU, state=None,
            internal_step_s=1.0, core="auto"):
    model = TargetModel(TARGET_MASS, _tup(cs["inertia"][k]), _tup(cs["tensor"][k]), MU_EFF,
                        _state(cs, k) if state is None else state, mu=mu, gravity=gravity,
                        gravity_gradient=gg, coil_eddy=coil != "off",
                        coil_field="exact" if coil == "off" else coil,
                        earth_field="off" if earth == "off" else "dipole",
                        earth_dipole_A_m2=EARTH_M, earth_field_rate=earth == "dipole+rate",
                        internal_step_s=internal_step_s, core=core)
    model.set_coil(_tup(cs["c"][k]), _tup(cs["v_c"][k]), _tup(cs["axis_raw"][k]), float(cs["NI"][k]),
                   cs["radius"], _tup(cs["w_C"][k]))
    return model


# ------------------------------------------------------------------------------------------
# 1. TargetModel.loads at random states, every switch combination
# ------------------------------------------------------------------------------------------

COMBOS = list(itertools.product([False, True], [False, True], ["off", "exact", "dipole"],
                                ["off", "dipole", "dipole+rate"]))


@pytest.mark.parametrize("core", CORES)
@pytest.mark.parametrize("gravity,gg,coil,earth", COMBOS,
                         ids=[f"grav{int(a)}-gg{int(b)}-coil_{c}-earth_{d}" for a, b, c, d in COMBOS])
def test_target_loads_vs_numpy_magpylib(cases, gravity, gg, coil, earth, core):
    """Force (ECI) and torque (T axes) of ``loads(0, state)`` on a fresh model (time 0 = start of
    the step, so the coil is where ``set_coil`` put it) at N_STATES random states.

    Tolerance: ``EPS_CLOSED`` (1e-12) of the sum of the magnitudes of the terms (gravity,
    3 mu/R^5 |r||I r|, |M_eff| |Omega terms| |B terms|), plus for the exact loop ``EPS_FD``
    (2e-10) of |Lambda_c| |M_eff| |Omega| in the force (the truth's gradient is an FD).  The
    torque never involves the gradient, so it is held to 1e-12 also with the exact loop.
    With gravity on, 1e-12 |F_g| (2.4e-8 N) dominates the force bound: the eddy and Earth-field
    forces are held to their own bounds in the gravity-off combinations, the gravity-on ones
    check the superposition.  (Measured: errors <= 6e-2 of the bounds with the FD gradient,
    <= 2e-3 otherwise.)  Both cores: ``core_loads`` is the compiled core's own loads for
    ``core="compiled"``.
    """
    _check_target_loads(cases, gravity, gg, coil, earth, core)


@pytest.fixture(scope="module")
def principal_cases(cases):
    """The same states with inertia and tensor reduced to their diagonals (principal axes, as in
    every case of the papers): TargetModel.loads and rigid_body.rk4_step then skip the products
    by the zero entries."""
    cs = dict(cases)
    cs["inertia"] = np.array([np.diag(np.diag(m)) for m in cases["inertia"]])
    cs["tensor"] = np.array([np.diag(np.diag(m)) for m in cases["tensor"]])
    return cs


@pytest.mark.parametrize("gravity,gg,coil,earth", [(True, True, "exact", "dipole+rate"), (False, True, "dipole", "off"),
                                                   (False, False, "exact", "dipole")])
@pytest.mark.parametrize("core", CORES)
def test_target_loads_on_principal_axes_vs_numpy_magpylib(principal_cases, gravity, gg, coil, earth, core):
    """``loads`` on principal axes (diagonal inertia and tensor) against the same truths and
    tolerances."""
    _check_target_loads(principal_cases, gravity, gg, coil, earth, core)


def _check_target_loads(cs, gravity, gg, coil, earth, core):
    worst_F = worst_T = 0.0
    for k in range(cs["n"]):
        model = _target(cs, k, gravity, gg, coil, earth, core=core)
        assert model.core == core
        F, T = model.core_loads(0.0, _state(cs, k))
        parts = None
        if coil == "exact":
            parts = (cs["B_ex"][k], cs["L_ex"][k], EPS_FD)
        elif coil == "dipole":
            parts = (cs["B_dip"][k], cs["L_dip"][k], EPS_CLOSED)
        M_eff = MU_EFF * cs["tensor"][k]
        F_ref, T_ref, tol_F, tol_T, _ = _truth_loads(cs["r"][k], cs["v"][k], cs["C"][k], cs["w_T"][k],
                                                     cs["inertia"][k], M_eff, gravity, gg, parts,
                                                     earth, cs["w_C"][k])
        eF = np.linalg.norm(np.array(F) - F_ref)
        eT = np.linalg.norm(np.array(T) - T_ref)
        if tol_F == 0.0:
            assert eF == 0.0
        else:
            worst_F = max(worst_F, eF / tol_F)
        if tol_T == 0.0:
            assert eT == 0.0
        else:
            worst_T = max(worst_T, eT / tol_T)
    assert worst_F <= 1.0, f"force error {worst_F:.3g} x its tolerance"
    assert worst_T <= 1.0, f"torque error {worst_T:.3g} x its tolerance"


def test_target_loads_nontrivial(cases):
    """Guard against a vacuous comparison: the eddy parts are not negligible against the
    tolerances and the exact loop differs from the dipole (by ~(a/d)^2, seed 000 appendix)."""
    cs = cases
    k = int(np.argmin(np.linalg.norm(cs["r"] - cs["c"], axis=1)))      # closest coil
    m_ex = _target(cs, k, False, False, "exact", "off").loads(0.0, _state(cs, k))
    m_dp = _target(cs, k, False, False, "dipole", "off").loads(0.0, _state(cs, k))
    assert np.linalg.norm(m_ex[0]) > 0 and np.linalg.norm(m_ex[1]) > 0
    d = np.linalg.norm(cs["r"][k] - cs["c"][k])
    rel = np.linalg.norm(np.subtract(m_ex[1], m_dp[1])) / np.linalg.norm(m_ex[1])
    assert 0.1 * (cs["radius"] / d) ** 2 < rel < 10 * (cs["radius"] / d) ** 2


@pytest.mark.parametrize("core", CORES)
@pytest.mark.parametrize("coil", ["exact", "dipole"])
def test_negative_ampere_turns(cases, coil, core):
    """A reversed current is a reversed axis: the field flips sign, and the MTT torque and force
    are quadratic in the field (Omega, m flip; m x B and Lambda m do not).  Truth: magpylib with
    the negative current, the same tolerances as test 1."""
    cs = cases
    k = 7
    model = _target(cs, k, False, False, coil, "off", core=core)
    model.set_coil(_tup(cs["c"][k]), _tup(cs["v_c"][k]), _tup(cs["axis_raw"][k]), -float(cs["NI"][k]),
                   cs["radius"], _tup(cs["w_C"][k]))
    F, T = model.core_loads(0.0, _state(cs, k))
    rel = cs["r"][k:k + 1] - cs["c"][k:k + 1]
    if coil == "exact":
        B, L, _ = _circle_field_and_fd_jacobian(rel, cs["axis"][k:k + 1], -cs["NI"][k:k + 1], cs["radius"])
        parts = (B[0], L[0], EPS_FD)
    else:
        m_c = -cs["NI"][k] * math.pi * cs["radius"] ** 2 * cs["axis"][k]
        parts = (_magpy_dipole_field(rel[0], m_c), _dipole_field_jacobian_np(m_c, rel[0]), EPS_CLOSED)
    F_ref, T_ref, tol_F, tol_T, _ = _truth_loads(cs["r"][k], cs["v"][k], cs["C"][k], cs["w_T"][k],
                                                 cs["inertia"][k], MU_EFF * cs["tensor"][k], False,
                                                 False, parts, "off", cs["w_C"][k])
    assert np.linalg.norm(np.array(F) - F_ref) <= tol_F
    assert np.linalg.norm(np.array(T) - T_ref) <= tol_T


# ------------------------------------------------------------------------------------------
# 2. the coil pose inside a step
# ------------------------------------------------------------------------------------------

def _fg_fourth_order(c0, v0):
    """tau^4 coefficient of the Kepler motion r(tau) = f r0 + g v0 (Lagrange f and g series):
    f_4 = (3 u q - 15 u p^2 + u^2)/24, g_4 = u p / 4 with u = mu/r^3, p = r.v/r^2,
    q = v.v/r^2 - u.  For a circular orbit |a_4| = n^4 r/24 (4e-7 m at 7078 km)."""
    rn2 = c0 @ c0
    u = MU / rn2 ** 1.5
    p = (c0 @ v0) / rn2
    qq = (v0 @ v0) / rn2 - u
    return (3 * u * qq - 15 * u * p * p + u * u) / 24.0 * c0 + 0.25 * u * p * v0


def test_coil_centre_free_fall_vs_solve_ivp(cases):
    """``coil_pose(tau)`` centre vs DOP853 of the point-mass free fall from (c, v).

    The code uses the cubic Taylor series c + v tau + g tau^2/2 + g' tau^3/6; its remainder is
    a_4 tau^4 + O(tau^5) with a_4 the Lagrange-series coefficient above (a_4 ~ n^4 r/24,
    |a_5 tau / a_4| ~ n tau/5 < 1e-3 here).  So:

    * |c_code - c_true| <= 1.01 |a_4| tau^4 + 4e-9 m (rounding: the centre is ~7e6 m, 1 ulp =
      0.93e-9 m, and the difference adds a few ulps);
    * the remainder IS the tau^4 term: |c_true - c_code - a_4 tau^4| <= 1e-3 |a_4| tau^4
      + 4e-9 m, which checks the cubic terms exactly (an error in g' would leave a tau^3 residue).

    solve_ivp integrates y = c - c0 - v0 tau (y'' = g(c0 + v0 tau + y), y ~ 4 m) with
    rtol 1e-13: its error ~1e-12 m, far below the bounds.
    """
    cs = cases
    worst = 0.0
    for k in range(0, cs["n"], 8):
        model = _target(cs, k)
        c0, v0 = cs["c"][k], cs["v_c"][k]

        def rhs(tau, y):
            x = c0 + v0 * tau + y[:3]
            return np.concatenate([y[3:], -MU * x / np.linalg.norm(x) ** 3])

        a4 = np.linalg.norm(_fg_fourth_order(c0, v0))
        a4_vec = _fg_fourth_order(c0, v0)
        for tau in (0.25, 0.5, 1.0, 2.0):
            sol = solve_ivp(rhs, (0.0, tau), np.zeros(6), method="DOP853", rtol=1e-13, atol=1e-15)
            y_true = sol.y[:3, -1]
            centre, _ = model.coil_pose(tau)
            y_code = np.array(centre) - c0 - v0 * tau
            err = np.linalg.norm(y_code - y_true)
            assert err <= 1.01 * a4 * tau ** 4 + 4e-9
            assert np.linalg.norm(y_true - y_code - a4_vec * tau ** 4) <= 1e-3 * a4 * tau ** 4 + 4e-9
            worst = max(worst, err)
    assert worst > 1e-7          # the remainder is really there (~4e-7 m at 1 s, 6e-6 m at 2 s)


def test_coil_axis_rotation_vs_scipy(cases):
    """``coil_pose(tau)`` axis vs ``Rotation.from_rotvec(omega_C tau).apply(axis)``: 1e-14
    (unit vectors, rotation angles <= 0.35 rad: a few ulps)."""
    cs = cases
    for k in range(0, cs["n"], 4):
        model = _target(cs, k)
        for tau in (0.0, 0.3, 1.0, 2.0):
            _, axis = model.coil_pose(tau)
            ref = Rotation.from_rotvec(cs["w_C"][k] * tau).apply(cs["axis"][k])
            assert np.linalg.norm(np.array(axis) - ref) <= 1e-14


def test_coil_pose_without_gravity_is_a_straight_line(cases):
    """mu = 0: the centre moves as c + v tau (relative 1e-15 of |c|), the axis still turns."""
    cs = cases
    model = _target(cs, 0, gravity=False, gg=False, mu=0.0)
    for tau in (0.5, 1.0, 3.0):
        centre, axis = model.coil_pose(tau)
        ref = cs["c"][0] + cs["v_c"][0] * tau
        assert np.linalg.norm(np.array(centre) - ref) <= 1e-15 * np.linalg.norm(ref)
        assert np.linalg.norm(np.array(axis)
                              - Rotation.from_rotvec(cs["w_C"][0] * tau).apply(cs["axis"][0])) <= 1e-14


# ------------------------------------------------------------------------------------------
# 3. the reactions accumulated over a step
# ------------------------------------------------------------------------------------------

RK4_W = (1.0 / 6.0, 2.0 / 6.0, 2.0 / 6.0, 1.0 / 6.0)      # seed 000 eqs 89-93


def _record_stages(model):
    """Wrap ``model.stage_loads`` (what the RK4 callback of ``step`` evaluates at every stage;
    Python core) to record every stage."""
    calls = []
    inner = model.stage_loads

    def recorder(t, s):
        out = inner(t, s)
        calls.append((t, tuple(s), out[0:2]))
        return out

    model.stage_loads = recorder
    return calls


@pytest.mark.parametrize("k", [3, 77, 150])
def test_reaction_is_minus_rk4_average_of_stage_coil_loads(cases, k):
    """After ``step(t, h)`` with 2 RK4 sub-steps, all loads on (gravity, gravity gradient,
    exact coil, Earth dipole):

    * the stages are at t + j dt + (0, dt/2, dt/2, dt) (RK4 of seed 000 eqs 89-93);
    * each stage's loads equal the truth at that stage state, with the coil where
      ``coil_pose(tau)`` puts it (tolerances as in test 1);
    * F_tc_avg = -(1/n) sum_j w_j F_c,j (eq 8), T_tc_avg = -(1/n) sum_j w_j [T_c,j + (r_j - c_j)
      x F_c,j] (eq 9, about the coil centre), where F_c, T_c are the coil-field parts only (the
      Earth's part reacts on the Earth);
    * F_eddy_N = -F_tc_avg, B_coil_N = (1/n) sum w_j B_c,j, T_eddy_T = (1/n) sum w_j C_j^T T_c,j.

    Tolerance: the weighted sums of the per-stage bounds of the coil parts: (2 EPS_CLOSED +
    EPS_FD) |Lambda_c| |M_eff| |Omega| for the force, 2 EPS_CLOSED |B_c| |M_eff| |Omega| for the
    torque, plus |r - c| times the force bound for the arm (r - c itself is exact).
    """
    cs = cases
    t0, h = 100.0, 2.0
    model = _target(cs, k, True, True, "exact", "dipole", internal_step_s=1.0, core="python")
    calls = _record_stages(model)
    model.step(t0, h)
    n_sub, dt = 2, 1.0
    assert len(calls) == 4 * n_sub
    M_eff = MU_EFF * cs["tensor"][k]
    stage_t = np.array([c[0] for c in calls])
    expected_t = np.array([t0 + j * dt + f for j in range(n_sub) for f in (0.0, 0.5 * dt, 0.5 * dt, dt)])
    assert np.allclose(stage_t, expected_t, rtol=0, atol=1e-12)
    states = np.array([c[1] for c in calls])
    poses = [model.coil_pose(tt - t0) for tt in stage_t]
    cen = np.array([p[0] for p in poses])
    axs = np.array([p[1] for p in poses])
    rel = states[:, 0:3] - cen
    B, L, rich = _circle_field_and_fd_jacobian(rel, axs, np.full(len(calls), cs["NI"][k]), cs["radius"])
    assert np.all(rich <= 0.1 * EPS_FD * np.linalg.norm(L, axis=(1, 2)))
    F_acc = np.zeros(3)
    T_acc = np.zeros(3)
    B_acc = np.zeros(3)
    TT_acc = np.zeros(3)
    tol_F = tol_T = tol_B = tol_TT = 0.0
    for i, (tt, s, (F, T)) in enumerate(calls):
        s = np.array(s)
        C = _dcm(s[6:10])
        F_ref, T_ref, tF, tT, (F_c, T_c, B_c, fc, tc) = _truth_loads(
            s[0:3], s[3:6], C, s[10:13], cs["inertia"][k], M_eff, True, True,
            (B[i], L[i], EPS_FD), "dipole", cs["w_C"][k])
        assert np.linalg.norm(np.array(F) - F_ref) <= tF
        assert np.linalg.norm(np.array(T) - T_ref) <= tT
        w = RK4_W[i % 4] / n_sub
        arm = s[0:3] - cen[i]                 # exact: both ~7e6 m (Sterbenz)
        F_acc -= w * F_c
        T_acc -= w * (T_c + np.cross(arm, F_c))
        B_acc += w * B_c
        TT_acc += w * (C.T @ T_c)
        tol_F += w * fc
        tol_T += w * (tc + np.linalg.norm(arm) * fc)
        tol_B += w * EPS_CLOSED * np.linalg.norm(B_c)
        tol_TT += w * tc
    assert np.linalg.norm(np.array(model.F_tc_avg_N) - F_acc) <= tol_F
    assert np.linalg.norm(np.array(model.T_tc_avg_N) - T_acc) <= tol_T
    assert np.linalg.norm(np.array(model.F_eddy_N) + np.array(model.F_tc_avg_N)) == 0.0
    assert np.linalg.norm(np.array(model.B_coil_N) - B_acc) <= tol_B
    assert np.linalg.norm(np.array(model.T_eddy_T) - TT_acc) <= tol_TT
    assert np.linalg.norm(F_acc) > 1e3 * tol_F and np.linalg.norm(T_acc) > 1e3 * tol_T
    if not _COMPILED_MISSING:       # the compiled step: the same outputs, bit for bit
        other = _target(cs, k, True, True, "exact", "dipole", internal_step_s=1.0, core="compiled")
        other.step(t0, h)
        for name in ("state", "F_tc_avg_N", "T_tc_avg_N", "F_eddy_N", "B_coil_N", "T_eddy_T"):
            assert getattr(other, name) == getattr(model, name), name


@pytest.mark.parametrize("stage", [0, 1, 2, 3])
def test_reaction_balance_at_each_stage(cases, stage):
    """Eqs 8-9 stage by stage: isolate one RK4 stage's contribution to the reaction by handing
    ``loads`` zero target rate at the three other stages (static coil, Earth off: Omega = 0
    there, so they contribute exactly nothing).  Then, with n = 1 sub-step and the stage's
    weight w:  F_target + F_tc_avg / w = 0  and the torques about a common point P (the coil
    centre at the start of the step):  (r - P) x F_target + C T_target + (c - P) x F_tc
    + T_tc = 0, with F_tc = F_tc_avg / w, T_tc = T_tc_avg / w, c = coil_pose(tau).centre.

    Tolerance: 1e-12 of the magnitudes (|F| and |r - P||F| + |T|): pure bookkeeping, rounding.
    """
    cs = cases
    k = 11
    model = _target(cs, k, False, False, "exact", "off", internal_step_s=1.0, core="python")
    model.set_coil(_tup(cs["c"][k]), _tup(cs["v_c"][k]), _tup(cs["axis_raw"][k]),
                   float(cs["NI"][k]), cs["radius"], (0.0, 0.0, 0.0))
    inner = model.stage_loads
    seen = []

    def isolate(t, s):
        i = len(seen)
        if i % 4 != stage:
            s = tuple(s[0:10]) + (0.0, 0.0, 0.0)
        out = inner(t, s)
        seen.append((t, tuple(s), out[0:2]))
        return out

    model.stage_loads = isolate
    t0, h = 0.0, 1.0
    model.step(t0, h)
    assert len(seen) == 4
    t, s, (F, T) = seen[stage]
    w = RK4_W[stage]
    s = np.array(s)
    F, T = np.array(F), np.array(T)
    assert np.linalg.norm(F) > 0.0
    for i in range(4):
        if i != stage:
            assert seen[i][2] == ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    F_tc = np.array(model.F_tc_avg_N) / w
    T_tc = np.array(model.T_tc_avg_N) / w
    assert np.linalg.norm(F + F_tc) <= 1e-12 * np.linalg.norm(F)
    P = cs["c"][k]
    c = np.array(model.coil_pose(t - t0)[0])
    C = _dcm(s[6:10])
    tot = np.cross(s[0:3] - P, F) + C @ T + np.cross(c - P, F_tc) + T_tc
    scale = np.linalg.norm(s[0:3] - P) * np.linalg.norm(F) + np.linalg.norm(T) + np.linalg.norm(T_tc)
    assert np.linalg.norm(tot) <= 1e-12 * scale


@pytest.mark.parametrize("core", CORES)
def test_momentum_balance_target_plus_chaser_over_a_step(cases, core):
    """End to end, public API only: the target steps with the coil, the chaser applies the
    reactions F_tc_avg, T_tc_avg over the same step (eq 13, 15); no gravity (mu = 0), both
    bodies at rest in translation, the coil static (chaser rate 0).  Then

    * linear momentum:  m_t dv_t + m_c dv_c = 0  (RK4 changes v by exactly h sum w F/m);
    * angular momentum about the origin:  dH_t + r_t x m_t dv_t + dH_c + r_c x m_c dv_c = 0
      (rk4_step projects H_N onto the RK4 quadrature of the torque, rigid_body.rk4_step).

    Residuals of second order: the bodies move by |dr| ~ F h^2/m (m = 1e6 kg here: ~1e-9 m),
    which shifts the arms of the target's stages, of the chaser's COG and of the target's end
    position (3 |dr| |F| h), and the chaser turns by ~T h^2/I_c (I_c = 1e12 kg m^2), which
    turns its lever (|angle| |lever| |F| h).  Rounding: 1e-12 of (|F| + |r||F| + |T|) h, and
    the target's spin momentum H ~ 1e3 N m s is stored to a few ulps (1e-14 |H|).
    """
    cs = cases
    k = 42
    m_t = m_c = 1e6
    q_c = Rotation.from_rotvec([0.3, -0.2, 0.5]).as_quat()[[3, 0, 1, 2]]
    off_C = np.array([1.2, -0.4, 0.7])
    R_c = _dcm(q_c)
    r_c = np.array([3.0, -2.0, 1.0])
    c = r_c + R_c @ off_C
    rel = cs["r"][k] - cs["c"][k]
    r_t = c + rel
    st0 = _tup(np.concatenate([r_t, np.zeros(3), cs["q"][k], cs["w_T"][k]]))
    target = TargetModel(m_t, _tup(cs["inertia"][k]), _tup(cs["tensor"][k]), MU_EFF, st0, mu=0.0,
                         coil_field="exact", core=core)
    axis_C = R_c.T @ cs["axis"][k]
    chaser = ChaserModel(m_c, _tup(np.diag([1e12, 1.1e12, 1.2e12])),
                         _tup(np.concatenate([r_c, np.zeros(3), q_c, np.zeros(3)])),
                         coil_offset_C=_tup(off_C), coil_axis_C=_tup(axis_C), coil_radius_m=cs["radius"],
                         coil_turns=500.0, coil_current_A=float(cs["NI"][k]) / 500.0, mu=0.0, core=core)
    target.set_coil(chaser.coil_centre_N(), chaser.coil_velocity_N(), chaser.coil_axis_N(),
                    500.0 * chaser.coil_current_A, chaser.coil_radius_m, chaser.omega_CN_N())
    h = 1.0

    def ang(model, inertia):
        s = np.array(model.state)
        R = _dcm(s[6:10])
        return R @ inertia @ s[10:13] + model.mass_kg * np.cross(s[0:3], s[3:6]), s

    L_t0, s_t0 = ang(target, cs["inertia"][k])
    L_c0, s_c0 = ang(chaser, np.diag([1e12, 1.1e12, 1.2e12]))
    target.step(0.0, h)
    chaser.set_inputs((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), target.F_tc_avg_N, target.T_tc_avg_N)
    chaser.step(0.0, h)
    L_t1, s_t1 = ang(target, cs["inertia"][k])
    L_c1, s_c1 = ang(chaser, np.diag([1e12, 1.1e12, 1.2e12]))
    F = np.linalg.norm(target.F_tc_avg_N)
    T = np.linalg.norm(target.T_tc_avg_N)
    assert F > 0 and T > 0
    dp = m_t * (s_t1[3:6] - s_t0[3:6]) + m_c * (s_c1[3:6] - s_c0[3:6])
    assert np.linalg.norm(dp) <= 1e-12 * F * h
    dr = max(np.linalg.norm(s_t1[0:3] - s_t0[0:3]), np.linalg.norm(s_c1[0:3] - s_c0[0:3]))
    turn = 2.0 * np.linalg.norm(s_c1[7:10] - s_c0[7:10])          # rotation angle ~ 2 |dq_vec|
    dL = (L_t1 - L_t0) + (L_c1 - L_c0)
    H_t = np.linalg.norm(L_t0)
    bound = (1e-12 * (F + (np.linalg.norm(r_t) * F + T)) * h + 1e-14 * H_t + 3 * dr * F * h
             + turn * np.linalg.norm(off_C) * F * h)
    assert np.linalg.norm(dL) <= bound
    assert np.linalg.norm(L_t1 - L_t0) > 1e3 * bound     # the balance is not vacuous


# ------------------------------------------------------------------------------------------
# 4. ChaserModel
# ------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def chaser_cases():
    rng = np.random.default_rng(RNG_SEED + 1)
    n = N_STATES
    u = _random_units(rng, n)
    r = u * (R_ORBIT + rng.uniform(-5e3, 5e3, n))[:, None]
    v = _unit(np.cross(u, _random_units(rng, n))) * math.sqrt(MU / R_ORBIT) + rng.uniform(-5, 5, (n, 3))
    q = Rotation.random(n, random_state=rng).as_quat()[:, [3, 0, 1, 2]]
    q[1::2] *= -1.0
    w = _random_units(rng, n) * np.radians(rng.uniform(0.0, 10.0, n))[:, None]
    off = _random_units(rng, n) * rng.uniform(0.5, 3.0, n)[:, None]         # non-zero offsets
    axis_raw = rng.normal(size=(n, 3)) * 2.0
    F_man = rng.normal(size=(n, 3)) * 0.5
    T_man = rng.normal(size=(n, 3)) * 0.05
    F_tc = rng.normal(size=(n, 3)) * 1e-3
    T_tc = rng.normal(size=(n, 3)) * 1e-3
    current = rng.uniform(-150.0, 150.0, n)
    return dict(n=n, r=r, v=v, q=q, w=w, off=off, axis_raw=axis_raw, F_man=F_man, T_man=T_man,
                F_tc=F_tc, T_tc=T_tc, current=current)


def _chaser(cc, k, mu=MU, core="auto"):
    s = _tup(np.concatenate([cc["r"][k], cc["v"][k], cc["q"][k], cc["w"][k]]))
    model = ChaserModel(1402.0, ((1631.0, 12.0, -5.0), (12.0, 1500.0, 3.0), (-5.0, 3.0, 1200.0)), s,
                        coil_offset_C=_tup(cc["off"][k]), coil_axis_C=_tup(cc["axis_raw"][k]),
                        coil_radius_m=1.65, coil_turns=500.0, coil_current_A=float(cc["current"][k]),
                        mu=mu, core=core)
    model.set_inputs(_tup(cc["F_man"][k]), _tup(cc["T_man"][k]), _tup(cc["F_tc"][k]), _tup(cc["T_tc"][k]))
    return model, s


@pytest.mark.parametrize("core", CORES)
@pytest.mark.parametrize("mu", [MU, 0.0])
def test_chaser_loads_vs_numpy(chaser_cases, mu, core):
    """Force m g + F_man + F_tc (seed 000 eqs 13, 22) and torque in chaser axes
    R^T (T_tc + (R offset) x F_tc) + T_man (eqs 9, 15), R = dcm_NC from scipy.

    Tolerance 1e-12 of the sums of the magnitudes (|m g| + |F_man| + |F_tc|;
    |T_tc| + |offset||F_tc| + |T_man|): closed forms, rounding only.  The loads do not depend on
    t and are evaluated at a state different from the model's own (as RK4 stages do).
    """
    cc = chaser_cases
    for k in range(cc["n"]):
        model, _ = _chaser(cc, k, mu, core=core)
        j = (k + 1) % cc["n"]                        # a stage state unrelated to model.state
        s = np.concatenate([cc["r"][j], cc["v"][j], cc["q"][j], cc["w"][j]])
        F, T = model.core_loads(123.0, _tup(s))
        R = _dcm(cc["q"][j])
        g = -mu * s[0:3] / np.linalg.norm(s[0:3]) ** 3
        F_ref = 1402.0 * g + cc["F_man"][k] + cc["F_tc"][k]
        lever = R @ cc["off"][k]
        T_ref = R.T @ (cc["T_tc"][k] + np.cross(lever, cc["F_tc"][k])) + cc["T_man"][k]
        sF = 1402.0 * np.linalg.norm(g) + np.linalg.norm(cc["F_man"][k]) + np.linalg.norm(cc["F_tc"][k])
        sT = (np.linalg.norm(cc["T_tc"][k]) + np.linalg.norm(cc["off"][k]) * np.linalg.norm(cc["F_tc"][k])
              + np.linalg.norm(cc["T_man"][k]))
        assert np.linalg.norm(np.array(F) - F_ref) <= EPS_CLOSED * sF
        assert np.linalg.norm(np.array(T) - T_ref) <= EPS_CLOSED * sT


@pytest.mark.parametrize("core", CORES)
def test_chaser_coil_outputs_vs_scipy(chaser_cases, core):
    """coil_centre_N = r + R off; coil_velocity_N = v + (R omega) x (R off); coil_axis_N =
    R axis/|axis|; omega_CN_N = R omega; coil_moment_N = N I pi a^2 coil_axis_N.

    Tolerance: 1e-12 of the sums of magnitudes (|r| + |off|, |v| + |omega||off|, 1, |omega|,
    N |I| pi a^2): rounding of closed forms.  (The centre is ~7e6 m: 1e-12 of it is 7e-6 m,
    the rounding floor of a sum of 7e6 m and a metre-size lever is 1e-9 m, so this holds with
    a wide margin; the lever itself is checked separately to 1e-12 of |off|.)
    """
    cc = chaser_cases
    for k in range(cc["n"]):
        model, _ = _chaser(cc, k, core=core)
        R = _dcm(cc["q"][k])
        lever = R @ cc["off"][k]
        w_N = R @ cc["w"][k]
        centre = np.array(model.coil_centre_N())
        assert np.linalg.norm(centre - (cc["r"][k] + lever)) <= EPS_CLOSED * (np.linalg.norm(cc["r"][k]))
        assert np.linalg.norm((centre - cc["r"][k]) - lever) <= 4e-9   # 2 ulp of 7e6 m
        vel = np.array(model.coil_velocity_N())
        v_ref = cc["v"][k] + np.cross(w_N, lever)
        assert np.linalg.norm(vel - v_ref) <= EPS_CLOSED * (np.linalg.norm(cc["v"][k])
                                                          + np.linalg.norm(w_N) * np.linalg.norm(lever))
        # the lever velocity alone (v is 7.5 km/s): 2 ulp of v plus 1e-12 relative
        assert np.linalg.norm((vel - cc["v"][k]) - np.cross(w_N, lever)) <= \
            4e-12 + EPS_CLOSED * np.linalg.norm(w_N) * np.linalg.norm(lever)
        axis_ref = R @ _unit(cc["axis_raw"][k])
        assert np.linalg.norm(np.array(model.coil_axis_N()) - axis_ref) <= EPS_CLOSED
        assert np.linalg.norm(np.array(model.omega_CN_N()) - w_N) <= EPS_CLOSED * np.linalg.norm(w_N)
        mom = 500.0 * cc["current"][k] * math.pi * 1.65 ** 2
        assert np.linalg.norm(np.array(model.coil_moment_N()) - mom * axis_ref) <= EPS_CLOSED * abs(mom)


@pytest.mark.parametrize("core", CORES)
def test_chaser_step_constant_force_no_gravity(chaser_cases, core):
    """mu = 0, constant force and zero torque: RK4 is exact for v' = F/m, r'' = F/m:
    v1 = v0 + F h/m, r1 = r0 + v0 h + F h^2/(2m), to 8 ulps of the stored v and r."""
    cc = chaser_cases
    model, s = _chaser(cc, 5, mu=0.0, core=core)
    model.set_inputs(_tup(cc["F_man"][5]), (0.0, 0.0, 0.0), _tup(cc["F_tc"][5]), (0.0, 0.0, 0.0))
    # no torque at all: T_tc = 0, but the lever x F_tc torque remains; check translation only
    h = 3.0
    model.step(0.0, h)
    F = cc["F_man"][5] + cc["F_tc"][5]
    s0 = np.array(s)
    s1 = np.array(model.state)
    # rounding: a few ulps of the stored v (~7.5e3 m/s) and r (~7e6 m)
    ulp_v, ulp_r = np.spacing(np.abs(s0[3:6]).max()), np.spacing(np.abs(s0[0:3]).max())
    assert np.linalg.norm(s1[3:6] - s0[3:6] - F * h / 1402.0) <= 8 * ulp_v
    r_ref = s0[0:3] + s0[3:6] * h + F * h * h / (2 * 1402.0)
    assert np.linalg.norm(s1[0:3] - r_ref) <= 8 * ulp_r


# ------------------------------------------------------------------------------------------
# 5. property: the eddy torque dissipates
# ------------------------------------------------------------------------------------------

_unit_f = st.floats(-1.0, 1.0, allow_nan=False)
_vec3 = st.tuples(_unit_f, _unit_f, _unit_f)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(q=st.tuples(_unit_f, _unit_f, _unit_f, _unit_f), w_T=_vec3, w_C=_vec3, direction=_vec3,
       axis=_vec3, dist=st.floats(5.0, 40.0), L=st.tuples(*[st.floats(-1.0, 1.0)] * 6),
       exact=st.booleans())
def test_eddy_power_is_dissipative(q, w_T, w_C, direction, axis, dist, L, exact):
    """In the coil field alone, the eddy torque does negative work in the chaser's frame (the
    Python loads and, where it is built, the compiled core's):
    P = T_N . (omega_T - omega_C) = -Omega^T C M_eff C^T Omega <= 0 (seed 000 eq 4:
    "a dissipative torque"), for any attitude, rates and PSD tensor; and with the Earth dipole
    alone P = T_N . omega_T <= 0 (seed 001 eq 50).  Rounding allowance 1e-12 |T||omega|."""
    qn = math.sqrt(sum(x * x for x in q))
    dn = math.sqrt(sum(x * x for x in direction))
    an = math.sqrt(sum(x * x for x in axis))
    assume(qn > 0.1 and dn > 0.1 and an > 0.1)
    q = tuple(x / qn for x in q)
    w_T = np.radians(10.0) * np.array(w_T)
    w_C = np.radians(10.0) * np.array(w_C)
    Lm = np.array([[L[0], 0, 0], [L[1], L[2], 0], [L[3], L[4], L[5]]]) * 1e3
    M = Lm @ Lm.T
    M = 0.5 * (M + M.T)
    assume(np.linalg.norm(M) > 0.0)
    inertia = ((2000.0, 0.0, 0.0), (0.0, 2500.0, 0.0), (0.0, 0.0, 3000.0))
    r = np.array([R_ORBIT, 0.0, 0.0])
    state = _tup(np.concatenate([r, [0.0, 7500.0, 0.0], q, w_T]))
    C = _dcm(q)
    model = TargetModel(TARGET_MASS, inertia, _tup(M), MU_EFF, state, mu=MU, gravity=False,
                        gravity_gradient=False, coil_field="exact" if exact else "dipole")
    c = r - np.array(direction) / dn * dist
    model.set_coil(_tup(c), (0.0, 7500.0, 0.0), axis, 57500.0, 1.65, _tup(w_C))
    w_rel = C @ w_T - w_C
    for _, T in (model.loads(0.0, state), model.core_loads(0.0, state)):   # both cores
        T_N = C @ np.array(T)
        assert T_N @ w_rel <= 1e-12 * np.linalg.norm(T_N) * np.linalg.norm(w_rel)
    earth = TargetModel(TARGET_MASS, inertia, _tup(M), MU_EFF, state, mu=MU, gravity=False,
                        gravity_gradient=False, coil_eddy=False, earth_field="dipole")
    for _, T in (earth.loads(0.0, state), earth.core_loads(0.0, state)):
        T_N = C @ np.array(T)
        assert T_N @ (C @ w_T) <= 1e-12 * np.linalg.norm(T_N) * np.linalg.norm(w_T)


@pytest.mark.parametrize("core", CORES)
def test_chaser_plain_rk4_is_exact_enough_at_the_orbital_rate(core):
    """ChaserModel integrates with the paper's plain RK4 by default (conserve_invariants=False).
    Justification, checked here on the conservation law it would otherwise enforce: a torque-free
    chaser (no maneuvers, no reactions; point-mass gravity exerts no torque) of the Agora inertia
    turning at the Ariane-4 line-of-sight rate (1.06e-3 rad/s) plus a small transverse rate keeps
    its rotational kinetic energy and |H| to 1e-13 relative over 1e4 steps of 1 s (RK4's
    dissipation there is ~(nu h)^6/72 ~ 1e-20 per step, below round-off).  The projected RK4
    keeps them within the 1e-9 of the rigid-body tests (its own round-off, ~1e-12 here, is
    larger than plain RK4's error at this rate)."""
    import math
    from eddybrake.bodies import ChaserModel
    inertia = ((2128.0, 0.0, 0.0), (0.0, 2128.0, 0.0), (0.0, 0.0, 1631.0))
    w0 = (2e-4, -1e-4, 1.06e-3)
    c = math.sqrt(0.5)
    state0 = (7078137.0, -10.0, 0.0, 0.0106, 7504.28, 0.0, c, 0.0, 0.0, c, *w0)

    def invariants(s):
        w = s[10:13]
        h = [sum(inertia[i][j] * w[j] for j in range(3)) for i in range(3)]
        return 0.5 * sum(w[i] * h[i] for i in range(3)), math.sqrt(sum(x * x for x in h))

    k0, h0 = invariants(state0)
    for conserve in (False, True):
        m = ChaserModel(1402.0, inertia, state0, conserve_invariants=conserve, core=core)
        assert m.core == core
        assert m.conserve_invariants is conserve
        for k in range(10_000):
            m.step(float(k), 1.0)
        k1, h1 = invariants(m.state)
        tol = 1e-9 if conserve else 1e-13
        assert abs(k1 - k0) <= tol * k0 and abs(h1 - h0) <= tol * h0, (conserve, k1 / k0 - 1, h1 / h0 - 1)
    assert ChaserModel(1402.0, inertia, state0).conserve_invariants is False
