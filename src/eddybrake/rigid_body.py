"""Rigid-body dynamics (6 DOF) and the fixed-step RK4 integrator of the physics core.

The state of one body is a flat tuple of 13 floats::

    state = (x, y, z,            r_N         position of the COG in ECI [m]
             vx, vy, vz,         v_N         velocity of the COG in ECI [m/s]
             qw, qx, qy, qz,     q_BN        attitude quaternion, scalar first (vec.py convention:
                                             quat_to_dcm(q_BN) = dcm_NB maps B to N components)
             wx, wy, wz)         omega_BN_B  body rate w.r.t. N in body components [rad/s]

Equations (seed 000): Newton's law in ECI, eqs (12)-(13); Euler's equations in the body frame with
the full inertia tensor, eqs (14)-(15); integrated with the classic fourth-order Runge-Kutta
method of the annex, eqs (89)-(93).  The paper propagates the attitude with the rotation vector
("Euler parameters" alpha = alpha h) of eqs (84)-(88); this module uses the quaternion by default
and offers the paper's formulation as :func:`rk4_step_euler_parameters`.  See
``docs/physics/rigid_body.md`` for the derivation, the two misprints of the annex (eq 85 and
eq 89) and the choice of quaternions.

Everything here works on plain floats (no numpy): :func:`rk4_step` runs inside the FMUs.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from .checks import finite_matrix3, finite_vector, positive_float, symmetric3, unit_quaternion
from .vec import Mat3, Quat, Vec3, dcm_to_quat, inv3, mat_mul, quat_to_dcm

State = tuple[float, ...]
"""13-tuple ``r_N (3), v_N (3), q_BN (4), omega_BN_B (3)`` in SI units."""

Loads = Callable[[float, State], tuple[Vec3, Vec3]]
"""``loads(t, state) -> (force_N, torque_B)``: total external force in ECI [N] and torque about
the COG in body components [N m], evaluated at time ``t`` [s] and the (stage) state."""

STATE_SIZE = 13

_SYMMETRY_RTOL = 1e-9       # |I_ij - I_ji| allowed, relative to the largest |I_kl|
_TRIANGLE_RTOL = 1e-12      # I1 + I2 >= I3 (1 - rtol): a flat plate (equality) passes rounding
_KINEMATICS = ("exact", "series", "printed")


# --- state and body parameters -------------------------------------------------------------

def make_state(r_N: Sequence[float], v_N: Sequence[float], q_BN: Sequence[float],
               omega_BN_B: Sequence[float]) -> State:
    """Assemble and check a 13-float rigid-body state.

    Parameters
    ----------
    r_N : Vec3
        Position of the COG relative to the Earth's centre, ECI components [m].
    v_N : Vec3
        Velocity of the COG, ECI components [m/s].
    q_BN : Quat
        Attitude quaternion, scalar first; normalised here (any non-zero norm is accepted).
    omega_BN_B : Vec3
        Body rate w.r.t. ECI in body components [rad/s].

    Returns
    -------
    State
        ``r_N + v_N + q_BN/|q_BN| + omega_BN_B``.

    Raises
    ------
    ValueError
        Wrong length, a non-finite component, or a zero quaternion.
    """
    r = finite_vector(r_N, "r_N", 3, "m")
    v = finite_vector(v_N, "v_N", 3, "m/s")
    q = finite_vector(q_BN, "q_BN", 4)
    w = finite_vector(omega_BN_B, "omega_BN_B", 3, "rad/s")
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    if not n > 0.0:
        raise ValueError(f"q_BN must have a non-zero norm, got {q}")
    return r + v + (q[0] / n, q[1] / n, q[2] / n, q[3] / n) + w


def check_state(state: Sequence[float], name: str = "state") -> State:
    """Check a 13-float state (length, finite, unit quaternion to 1e-6) and return it as a tuple.

    Raises
    ------
    ValueError
        Naming ``name``, the offending component and its value.
    """
    s = finite_vector(state, name, STATE_SIZE)
    unit_quaternion(s[6:10], f"{name}[6:10] (the quaternion q_BN)", 1e-6)
    return s


def split_state(state: Sequence[float]) -> tuple[Vec3, Vec3, Quat, Vec3]:
    """``(r_N, v_N, q_BN, omega_BN_B)`` of a 13-float state."""
    s = tuple(state)
    return s[0:3], s[3:6], s[6:10], s[10:13]  # type: ignore[return-value]


def validate_mass(mass_kg: float, name: str = "mass_kg") -> float:
    """Return ``mass_kg`` as a float; ``ValueError`` unless finite and > 0 kg."""
    return positive_float(mass_kg, name, "kg")


def principal_moments(inertia_B: Mat3) -> tuple[float, float, float]:
    """Eigenvalues of a symmetric 3x3 tensor in ascending order (cyclic Jacobi rotations).

    .. math:: \\mathbf I = \\mathbf V \\operatorname{diag}(I_1, I_2, I_3) \\mathbf V^T,
              \\quad I_1 \\le I_2 \\le I_3

    Jacobi's method (Golub & Van Loan, *Matrix Computations*, sec. 8.5) is accurate to rounding
    also for repeated moments (axisymmetric bodies), where the closed-form trigonometric
    solution loses half the digits.  Only the symmetric part of the input is used.  Meant for
    set-up checks, not for the hot path.

    Parameters
    ----------
    inertia_B : Mat3
        Symmetric tensor, e.g. the inertia tensor [kg m^2].

    Returns
    -------
    tuple of 3 floats
        Principal values, ascending [same unit as the input].
    """
    m = [[0.5 * (inertia_B[i][j] + inertia_B[j][i]) for j in range(3)] for i in range(3)]
    for _ in range(50):   # converges quadratically: < 10 sweeps in practice
        off = m[0][1] * m[0][1] + m[0][2] * m[0][2] + m[1][2] * m[1][2]
        diag2 = m[0][0] * m[0][0] + m[1][1] * m[1][1] + m[2][2] * m[2][2]
        if off <= 1e-36 * diag2 or off == 0.0:
            break
        for p, q in ((0, 1), (0, 2), (1, 2)):
            apq = m[p][q]
            if apq == 0.0:
                continue
            theta = (m[q][q] - m[p][p]) / (2.0 * apq)
            t = math.copysign(1.0, theta) / (abs(theta) + math.sqrt(theta * theta + 1.0))
            c = 1.0 / math.sqrt(t * t + 1.0)
            s = t * c
            for k in range(3):   # m <- J^T m J with the rotation in the (p, q) plane
                mkp, mkq = m[k][p], m[k][q]
                m[k][p], m[k][q] = c * mkp - s * mkq, s * mkp + c * mkq
            for k in range(3):
                mpk, mqk = m[p][k], m[q][k]
                m[p][k], m[q][k] = c * mpk - s * mqk, s * mpk + c * mqk
    return tuple(sorted((m[0][0], m[1][1], m[2][2])))  # type: ignore[return-value]


def validate_inertia(inertia_B: Sequence[Sequence[float]], name: str = "inertia_B") -> Mat3:
    """Check that a 3x3 matrix is a physical inertia tensor and return it as floats.

    Conditions checked, in this order (each failure raises ``ValueError`` naming ``name`` and the
    violated condition with the numbers):

    1. 3x3 of finite reals;
    2. symmetric, :math:`|I_{ij} - I_{ji}| \\le 10^{-9} \\max|I_{kl}|`;
    3. positive definite: smallest principal moment :math:`I_1 > 0`;
    4. triangle inequality of the principal moments :math:`I_1 \\le I_2 \\le I_3`:
       :math:`I_1 + I_2 \\ge I_3` (to a relative 1e-12, so that a flat plate passes).  With
       :math:`I_k > 0` this is the only one of the three inequalities that can fail.  It is
       equivalent to :math:`\\int \\vec\\rho\\,\\vec\\rho^T dm = \\tfrac12\\operatorname{tr}(\\mathbf
       I)\\mathbf 1 - \\mathbf I \\succeq 0`, so it also implies the inequality for the diagonal
       elements in every frame.

    Parameters
    ----------
    inertia_B : Mat3
        Inertia tensor about the COG in body components [kg m^2].
    name : str
        Name used in the error messages.

    Returns
    -------
    Mat3
        The symmetrised tensor :math:`(\\mathbf I + \\mathbf I^T)/2` as a tuple of float tuples.
    """
    m = finite_matrix3(inertia_B, name, "kg m^2")
    if max(abs(x) for row in m for x in row) == 0.0:
        raise ValueError(f"{name} must be positive definite, got the zero matrix")
    symmetric3(m, name, _SYMMETRY_RTOL, "kg m^2")
    sym = tuple(tuple(0.5 * (m[i][j] + m[j][i]) for j in range(3)) for i in range(3))
    i1, i2, i3 = principal_moments(sym)  # type: ignore[arg-type]
    if not i1 > 0.0:
        raise ValueError(f"{name} must be positive definite, got principal moments "
                         f"({i1:.6g}, {i2:.6g}, {i3:.6g}) kg m^2")
    if i1 + i2 < i3 * (1.0 - _TRIANGLE_RTOL):
        raise ValueError(f"{name} violates the triangle inequality I1 + I2 >= I3 of its principal "
                         f"moments: {i1:.6g} + {i2:.6g} = {i1 + i2:.6g} < {i3:.6g} kg m^2 "
                         f"(no mass distribution has these moments)")
    return sym  # type: ignore[return-value]


def inertia_inverse(inertia_B: Sequence[Sequence[float]], name: str = "inertia_B") -> Mat3:
    """Validate an inertia tensor (:func:`validate_inertia`) and return its inverse [1/(kg m^2)].

    Compute it once per body and pass it to :func:`rk4_step` (the step does not invert).
    """
    return inv3(validate_inertia(inertia_B, name))


# --- equations of motion -------------------------------------------------------------------

def derivative(state: State, mass_kg: float, inertia_B: Mat3, inertia_inv_B: Mat3,
               force_N: Vec3, torque_B: Vec3) -> State:
    """Time derivative of the 13-float rigid-body state.

    .. math::
        \\dot{\\vec r}_N = \\vec v_N, \\qquad
        \\dot{\\vec v}_N = \\vec F_N / m, \\qquad
        \\dot q_{BN} = \\tfrac12\\, q_{BN} \\otimes (0, \\vec\\omega_B), \\qquad
        \\dot{\\vec\\omega}_B = \\mathbf I^{-1}\\left(\\vec T_B - \\vec\\omega_B \\times
        \\mathbf I \\vec\\omega_B\\right)

    seed 000 eqs (12)-(15) (Newton in ECI, Euler's equations in body axes with the full inertia
    tensor) and eq (86) with the quaternion in place of the rotation vector.  Eq (86) as printed
    writes :math:`\\dot{\\vec v} = \\sum\\vec F_{ext}`; the division by the mass of eq (12) is
    meant (and done here).

    Parameters
    ----------
    state : State
        ``r_N [m], v_N [m/s], q_BN [-], omega_BN_B [rad/s]``.
    mass_kg : float
        Mass [kg] (> 0, not checked here: see :func:`validate_mass`).
    inertia_B, inertia_inv_B : Mat3
        Inertia tensor about the COG in body axes [kg m^2] and its inverse [1/(kg m^2)].
    force_N : Vec3
        Total external force, ECI components [N].
    torque_B : Vec3
        Total external torque about the COG, body components [N m].

    Returns
    -------
    State
        ``(v_N [m/s], a_N [m/s^2], dq/dt [1/s], domega/dt [rad/s^2])``.
    """
    _, _, _, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz = state
    (i00, i01, i02), (i10, i11, i12), (i20, i21, i22) = inertia_B
    (j00, j01, j02), (j10, j11, j12), (j20, j21, j22) = inertia_inv_B
    fx, fy, fz = force_N
    tx, ty, tz = torque_B
    inv_m = 1.0 / mass_kg
    lx = i00 * wx + i01 * wy + i02 * wz
    ly = i10 * wx + i11 * wy + i12 * wz
    lz = i20 * wx + i21 * wy + i22 * wz
    gx = tx - wy * lz + wz * ly
    gy = ty - wz * lx + wx * lz
    gz = tz - wx * ly + wy * lx
    return (vx, vy, vz, fx * inv_m, fy * inv_m, fz * inv_m,
            -0.5 * (qx * wx + qy * wy + qz * wz),
            0.5 * (qw * wx + qy * wz - qz * wy),
            0.5 * (qw * wy - qx * wz + qz * wx),
            0.5 * (qw * wz + qx * wy - qy * wx),
            j00 * gx + j01 * gy + j02 * gz,
            j10 * gx + j11 * gy + j12 * gz,
            j20 * gx + j21 * gy + j22 * gz)


# --- integrators ---------------------------------------------------------------------------

def rk4(f: Callable[[float, tuple[float, ...]], Sequence[float]], t: float,
        y: Sequence[float], h: float) -> tuple[float, ...]:
    """One step of the classic fourth-order Runge-Kutta method for a tuple of any length.

    .. math::
        \\vec y(t+h) = \\vec y + \\tfrac h6(\\vec k_1 + 2\\vec k_2 + 2\\vec k_3 + \\vec k_4),\\quad
        \\vec k_1 = F(t, \\vec y),\\ \\vec k_2 = F(t+\\tfrac h2, \\vec y + \\tfrac h2\\vec k_1),\\
        \\vec k_3 = F(t+\\tfrac h2, \\vec y + \\tfrac h2\\vec k_2),\\ \\vec k_4 = F(t+h, \\vec y +
        h\\vec k_3)

    seed 000 eqs (89)-(93), with the weights 1, 2, 2, 1 of the classic method: eq (89) as printed
    reads :math:`\\tfrac16(\\vec k_1 + \\vec k_2 + \\vec k_3 + \\vec k_4)`, whose weights sum to
    2/3 and which is not even first-order consistent.  (The paper's :math:`\\vec k_i` include the
    factor :math:`\\Delta t`; here they do not.)

    Parameters
    ----------
    f : callable
        ``f(t, y) -> dy/dt``, a sequence of the same length as ``y``.
    t : float
        Time at the start of the step [s].
    y : sequence of float
        State at ``t``.
    h : float
        Step [s] (any non-zero finite value; negative integrates backwards).

    Returns
    -------
    tuple of float
        State at ``t + h``.

    Raises
    ------
    ValueError
        If ``f`` returns a sequence of another length than ``y``.
    """
    hh = 0.5 * h
    k1 = f(t, tuple(y))
    k2 = f(t + hh, tuple([a + hh * b for a, b in zip(y, k1, strict=True)]))
    k3 = f(t + hh, tuple([a + hh * b for a, b in zip(y, k2, strict=True)]))
    k4 = f(t + h, tuple([a + h * b for a, b in zip(y, k3, strict=True)]))
    h6 = h / 6.0
    return tuple([a + h6 * (b1 + 2.0 * (b2 + b3) + b4)
                  for a, b1, b2, b3, b4 in zip(y, k1, k2, k3, k4, strict=True)])


def rk4_step(state: State, t: float, h: float, mass_kg: float, inertia_B: Mat3,
             inertia_inv_B: Mat3, loads: Loads, conserve: bool = True) -> State:
    """One classic RK4 step of the 6-DOF rigid body, specialised and unrolled for speed.

    The method of :func:`rk4` applied to :func:`derivative` (with the quaternion normalised at
    every stage, see below), the loads re-evaluated at every stage (gravity, gravity gradient
    and eddy torques depend on position, attitude and rate):

    .. math::
        \\vec y_{n+1} = \\vec y_n + \\tfrac h6(\\vec k_1 + 2\\vec k_2 + 2\\vec k_3 + \\vec k_4),
        \\qquad q_{n+1} \\leftarrow q_{n+1}/|q_{n+1}|

    seed 000 eqs (89)-(93) (weights 1, 2, 2, 1; see :func:`rk4` for the misprint of eq 89) on
    eqs (12)-(15).

    Quaternion normalisation: the exact flow keeps :math:`|q| = 1`, RK4 does not.  The stage
    states :math:`\\vec y + \\tfrac h2 \\vec k` have :math:`|q|^2 = 1 + (\\omega h)^2/16 + \\dots`
    (the increment is orthogonal to :math:`q`), i.e. 0.2 % off at :math:`\\omega h = 0.17`, and
    the result of the step is off by :math:`O(h^5)`.  So the input quaternion, each stage
    quaternion (before the loads see it and before it enters the kinematics) and the result are
    normalised.  Normalisation is a smooth projection onto the unit sphere on which the exact
    solution lies, so the order of the method is unchanged; it gives the loads a true rotation
    at every stage and stops the norm from drifting over long runs.

    Parameters
    ----------
    state : State
        ``r_N [m], v_N [m/s], q_BN [-], omega_BN_B [rad/s]`` at ``t``.
    t : float
        Time at the start of the step [s].
    h : float
        Step [s], > 0.
    mass_kg : float
        Mass [kg], > 0.
    inertia_B, inertia_inv_B : Mat3
        Inertia tensor about the COG in body axes [kg m^2] and its inverse (validate and invert
        once with :func:`inertia_inverse`; not re-checked here).
    loads : callable
        ``loads(t, state) -> (force_N [N], torque_B [N m])``, called four times, at ``t``,
        ``t + h/2`` (twice) and ``t + h``.
    conserve : bool
        ``True`` (default): project the RK4 result onto the angular momentum and the rotational
        kinetic energy that the loads' impulse and work over the step imply (see
        :func:`project_rotational_invariants`).  ``False``: the plain classic RK4 of the paper.

    Returns
    -------
    State
        State at ``t + h`` with a unit quaternion.

    Notes
    -----
    Classic RK4 is not conservative: on a torque-free body it loses rotational kinetic energy at
    :math:`(\\nu h)^6/72` per step (:math:`\\nu` the body-frame nutation rate), 7e-5 over 10^4 steps
    of 1 s for the Ariane-4 body at 10 deg/s.  With ``conserve=True`` the step accumulates, with
    the same RK4 weights, the torque impulse in N, :math:`\\int \\mathbf R \\vec T_B\\,dt`, and the
    work :math:`\\int \\vec T_B\\cdot\\vec\\omega_B\\,dt` along the stages, and projects the result
    onto :math:`\\vec H_N(t+h) = \\vec H_N(t) + \\int \\mathbf R\\vec T_B\\,dt` and
    :math:`K(t+h) = K(t) + \\int\\vec T_B\\cdot\\vec\\omega_B\\,dt` (a projection method, Hairer,
    Lubich & Wanner, *Geometric Numerical Integration*, sec. IV.4).  Both quadratures are
    fifth-order locally, so the order of the method stays 4; a torque-free body then keeps
    :math:`\\vec H_N` and :math:`K` to round-off.

    Raises
    ------
    ValueError
        ``h`` or ``mass_kg`` not > 0, a zero or NaN quaternion, or a non-finite result (NaN/inf
        from the state or the loads).
    """
    if not h > 0.0:
        raise ValueError(f"h must be > 0 s, got {h}")
    if not mass_kg > 0.0:
        raise ValueError(f"mass_kg must be > 0 kg, got {mass_kg}")
    (i00, i01, i02), (i10, i11, i12), (i20, i21, i22) = inertia_B
    (j00, j01, j02), (j10, j11, j12), (j20, j21, j22) = inertia_inv_B
    # principal axes (the usual case): I w and I^-1 g without the products by the zero entries.
    # Same values (x + 0.0 * y == x for x != 0); only the sign of an exactly zero component can
    # differ (-0.0 against 0.0), which nothing downstream distinguishes but print.
    diag = (i01 == 0.0 and i02 == 0.0 and i10 == 0.0 and i12 == 0.0 and i20 == 0.0 and i21 == 0.0
            and j01 == 0.0 and j02 == 0.0 and j10 == 0.0 and j12 == 0.0 and j20 == 0.0 and j21 == 0.0)
    inv_m = 1.0 / mass_kg
    hh = 0.5 * h
    tm = t + hh
    sqrt = math.sqrt
    x0, x1, x2, x3, x4, x5, x6, x7, x8, x9, x10, x11, x12 = state
    n = x6 * x6 + x7 * x7 + x8 * x8 + x9 * x9
    if not n > 0.0:
        raise ValueError(f"rk4_step: q_BN = state[6:10] must be a non-zero finite quaternion, "
                         f"got {(x6, x7, x8, x9)}")
    if abs(n - 1.0) > 1e-12:                 # e.g. a rounded initial attitude: normalise it
        n = 1.0 / sqrt(n)
        x6 *= n; x7 *= n; x8 *= n; x9 *= n   # noqa: E702
        state = (x0, x1, x2, x3, x4, x5, x6, x7, x8, x9, x10, x11, x12)
    imp_x = imp_y = imp_z = work = 0.0
    # Each stage: (lx, ly, lz) = I w, (gx, gy, gz) = T - w x I w, k = F(t, y) of derivative().
    # k1 = F(t, y), eq (90)
    (fx, fy, fz), (tx, ty, tz) = loads(t, state)
    if diag:
        lx = i00 * x10; ly = i11 * x11; lz = i22 * x12   # noqa: E702
    else:
        lx = i00 * x10 + i01 * x11 + i02 * x12
        ly = i10 * x10 + i11 * x11 + i12 * x12
        lz = i20 * x10 + i21 * x11 + i22 * x12
    gx = tx - x11 * lz + x12 * ly
    gy = ty - x12 * lx + x10 * lz
    gz = tz - x10 * ly + x11 * lx
    l0x, l0y, l0z = lx, ly, lz               # I w(t), for H_N(t) and K(t) of the projection
    # conserve: torque impulse in N (vec.quat_rotate written out) and work with the RK4 weights
    # 1, 2, 2, 1 (weight 1 adds the term as it is: 1.0 * x == x exactly)
    if conserve:
        _ux = 2.0 * (x8 * tz - x9 * ty)
        _uy = 2.0 * (x9 * tx - x7 * tz)
        _uz = 2.0 * (x7 * ty - x8 * tx)
        imp_x += tx + x6 * _ux + x8 * _uz - x9 * _uy
        imp_y += ty + x6 * _uy + x9 * _ux - x7 * _uz
        imp_z += tz + x6 * _uz + x7 * _uy - x8 * _ux
        work += tx * x10 + ty * x11 + tz * x12
    k1_0 = x3; k1_1 = x4; k1_2 = x5
    k1_3 = fx * inv_m; k1_4 = fy * inv_m; k1_5 = fz * inv_m
    k1_6 = -0.5 * (x7 * x10 + x8 * x11 + x9 * x12)
    k1_7 = 0.5 * (x6 * x10 + x8 * x12 - x9 * x11)
    k1_8 = 0.5 * (x6 * x11 - x7 * x12 + x9 * x10)
    k1_9 = 0.5 * (x6 * x12 + x7 * x11 - x8 * x10)
    if diag:
        k1_10 = j00 * gx; k1_11 = j11 * gy; k1_12 = j22 * gz   # noqa: E702
    else:
        k1_10 = j00 * gx + j01 * gy + j02 * gz
        k1_11 = j10 * gx + j11 * gy + j12 * gz
        k1_12 = j20 * gx + j21 * gy + j22 * gz
    # k2 = F(t + h/2, y + k1/2), eq (91)
    y0 = x0 + hh * k1_0; y1 = x1 + hh * k1_1; y2 = x2 + hh * k1_2; y3 = x3 + hh * k1_3
    y4 = x4 + hh * k1_4; y5 = x5 + hh * k1_5; y6 = x6 + hh * k1_6; y7 = x7 + hh * k1_7
    y8 = x8 + hh * k1_8; y9 = x9 + hh * k1_9; y10 = x10 + hh * k1_10; y11 = x11 + hh * k1_11
    y12 = x12 + hh * k1_12
    n = 1.0 / sqrt(y6 * y6 + y7 * y7 + y8 * y8 + y9 * y9)
    y6 *= n; y7 *= n; y8 *= n; y9 *= n   # noqa: E702
    (fx, fy, fz), (tx, ty, tz) = loads(
        tm, (y0, y1, y2, y3, y4, y5, y6, y7, y8, y9, y10, y11, y12))
    if diag:
        lx = i00 * y10; ly = i11 * y11; lz = i22 * y12   # noqa: E702
    else:
        lx = i00 * y10 + i01 * y11 + i02 * y12
        ly = i10 * y10 + i11 * y11 + i12 * y12
        lz = i20 * y10 + i21 * y11 + i22 * y12
    gx = tx - y11 * lz + y12 * ly
    gy = ty - y12 * lx + y10 * lz
    gz = tz - y10 * ly + y11 * lx
    if conserve:
        _ux = 2.0 * (y8 * tz - y9 * ty)
        _uy = 2.0 * (y9 * tx - y7 * tz)
        _uz = 2.0 * (y7 * ty - y8 * tx)
        imp_x += 2.0 * (tx + y6 * _ux + y8 * _uz - y9 * _uy)
        imp_y += 2.0 * (ty + y6 * _uy + y9 * _ux - y7 * _uz)
        imp_z += 2.0 * (tz + y6 * _uz + y7 * _uy - y8 * _ux)
        work += 2.0 * (tx * y10 + ty * y11 + tz * y12)
    k2_0 = y3; k2_1 = y4; k2_2 = y5
    k2_3 = fx * inv_m; k2_4 = fy * inv_m; k2_5 = fz * inv_m
    k2_6 = -0.5 * (y7 * y10 + y8 * y11 + y9 * y12)
    k2_7 = 0.5 * (y6 * y10 + y8 * y12 - y9 * y11)
    k2_8 = 0.5 * (y6 * y11 - y7 * y12 + y9 * y10)
    k2_9 = 0.5 * (y6 * y12 + y7 * y11 - y8 * y10)
    if diag:
        k2_10 = j00 * gx; k2_11 = j11 * gy; k2_12 = j22 * gz   # noqa: E702
    else:
        k2_10 = j00 * gx + j01 * gy + j02 * gz
        k2_11 = j10 * gx + j11 * gy + j12 * gz
        k2_12 = j20 * gx + j21 * gy + j22 * gz
    # k3 = F(t + h/2, y + k2/2), eq (92)
    y0 = x0 + hh * k2_0; y1 = x1 + hh * k2_1; y2 = x2 + hh * k2_2; y3 = x3 + hh * k2_3
    y4 = x4 + hh * k2_4; y5 = x5 + hh * k2_5; y6 = x6 + hh * k2_6; y7 = x7 + hh * k2_7
    y8 = x8 + hh * k2_8; y9 = x9 + hh * k2_9; y10 = x10 + hh * k2_10; y11 = x11 + hh * k2_11
    y12 = x12 + hh * k2_12
    n = 1.0 / sqrt(y6 * y6 + y7 * y7 + y8 * y8 + y9 * y9)
    y6 *= n; y7 *= n; y8 *= n; y9 *= n   # noqa: E702
    (fx, fy, fz), (tx, ty, tz) = loads(
        tm, (y0, y1, y2, y3, y4, y5, y6, y7, y8, y9, y10, y11, y12))
    if diag:
        lx = i00 * y10; ly = i11 * y11; lz = i22 * y12   # noqa: E702
    else:
        lx = i00 * y10 + i01 * y11 + i02 * y12
        ly = i10 * y10 + i11 * y11 + i12 * y12
        lz = i20 * y10 + i21 * y11 + i22 * y12
    gx = tx - y11 * lz + y12 * ly
    gy = ty - y12 * lx + y10 * lz
    gz = tz - y10 * ly + y11 * lx
    if conserve:
        _ux = 2.0 * (y8 * tz - y9 * ty)
        _uy = 2.0 * (y9 * tx - y7 * tz)
        _uz = 2.0 * (y7 * ty - y8 * tx)
        imp_x += 2.0 * (tx + y6 * _ux + y8 * _uz - y9 * _uy)
        imp_y += 2.0 * (ty + y6 * _uy + y9 * _ux - y7 * _uz)
        imp_z += 2.0 * (tz + y6 * _uz + y7 * _uy - y8 * _ux)
        work += 2.0 * (tx * y10 + ty * y11 + tz * y12)
    k3_0 = y3; k3_1 = y4; k3_2 = y5
    k3_3 = fx * inv_m; k3_4 = fy * inv_m; k3_5 = fz * inv_m
    k3_6 = -0.5 * (y7 * y10 + y8 * y11 + y9 * y12)
    k3_7 = 0.5 * (y6 * y10 + y8 * y12 - y9 * y11)
    k3_8 = 0.5 * (y6 * y11 - y7 * y12 + y9 * y10)
    k3_9 = 0.5 * (y6 * y12 + y7 * y11 - y8 * y10)
    if diag:
        k3_10 = j00 * gx; k3_11 = j11 * gy; k3_12 = j22 * gz   # noqa: E702
    else:
        k3_10 = j00 * gx + j01 * gy + j02 * gz
        k3_11 = j10 * gx + j11 * gy + j12 * gz
        k3_12 = j20 * gx + j21 * gy + j22 * gz
    # k4 = F(t + h, y + k3), eq (93)
    y0 = x0 + h * k3_0; y1 = x1 + h * k3_1; y2 = x2 + h * k3_2; y3 = x3 + h * k3_3
    y4 = x4 + h * k3_4; y5 = x5 + h * k3_5; y6 = x6 + h * k3_6; y7 = x7 + h * k3_7
    y8 = x8 + h * k3_8; y9 = x9 + h * k3_9; y10 = x10 + h * k3_10; y11 = x11 + h * k3_11
    y12 = x12 + h * k3_12
    n = 1.0 / sqrt(y6 * y6 + y7 * y7 + y8 * y8 + y9 * y9)
    y6 *= n; y7 *= n; y8 *= n; y9 *= n   # noqa: E702
    (fx, fy, fz), (tx, ty, tz) = loads(
        t + h, (y0, y1, y2, y3, y4, y5, y6, y7, y8, y9, y10, y11, y12))
    if diag:
        lx = i00 * y10; ly = i11 * y11; lz = i22 * y12   # noqa: E702
    else:
        lx = i00 * y10 + i01 * y11 + i02 * y12
        ly = i10 * y10 + i11 * y11 + i12 * y12
        lz = i20 * y10 + i21 * y11 + i22 * y12
    gx = tx - y11 * lz + y12 * ly
    gy = ty - y12 * lx + y10 * lz
    gz = tz - y10 * ly + y11 * lx
    if conserve:
        _ux = 2.0 * (y8 * tz - y9 * ty)
        _uy = 2.0 * (y9 * tx - y7 * tz)
        _uz = 2.0 * (y7 * ty - y8 * tx)
        imp_x += tx + y6 * _ux + y8 * _uz - y9 * _uy
        imp_y += ty + y6 * _uy + y9 * _ux - y7 * _uz
        imp_z += tz + y6 * _uz + y7 * _uy - y8 * _ux
        work += tx * y10 + ty * y11 + tz * y12
    k4_0 = y3; k4_1 = y4; k4_2 = y5
    k4_3 = fx * inv_m; k4_4 = fy * inv_m; k4_5 = fz * inv_m
    k4_6 = -0.5 * (y7 * y10 + y8 * y11 + y9 * y12)
    k4_7 = 0.5 * (y6 * y10 + y8 * y12 - y9 * y11)
    k4_8 = 0.5 * (y6 * y11 - y7 * y12 + y9 * y10)
    k4_9 = 0.5 * (y6 * y12 + y7 * y11 - y8 * y10)
    if diag:
        k4_10 = j00 * gx; k4_11 = j11 * gy; k4_12 = j22 * gz   # noqa: E702
    else:
        k4_10 = j00 * gx + j01 * gy + j02 * gz
        k4_11 = j10 * gx + j11 * gy + j12 * gz
        k4_12 = j20 * gx + j21 * gy + j22 * gz
    # y + h/6 (k1 + 2 k2 + 2 k3 + k4), eq (89) with the classic weights; then normalise q.
    h6 = h / 6.0
    y0 = x0 + h6 * (k1_0 + 2.0 * (k2_0 + k3_0) + k4_0)
    y1 = x1 + h6 * (k1_1 + 2.0 * (k2_1 + k3_1) + k4_1)
    y2 = x2 + h6 * (k1_2 + 2.0 * (k2_2 + k3_2) + k4_2)
    y3 = x3 + h6 * (k1_3 + 2.0 * (k2_3 + k3_3) + k4_3)
    y4 = x4 + h6 * (k1_4 + 2.0 * (k2_4 + k3_4) + k4_4)
    y5 = x5 + h6 * (k1_5 + 2.0 * (k2_5 + k3_5) + k4_5)
    y6 = x6 + h6 * (k1_6 + 2.0 * (k2_6 + k3_6) + k4_6)
    y7 = x7 + h6 * (k1_7 + 2.0 * (k2_7 + k3_7) + k4_7)
    y8 = x8 + h6 * (k1_8 + 2.0 * (k2_8 + k3_8) + k4_8)
    y9 = x9 + h6 * (k1_9 + 2.0 * (k2_9 + k3_9) + k4_9)
    y10 = x10 + h6 * (k1_10 + 2.0 * (k2_10 + k3_10) + k4_10)
    y11 = x11 + h6 * (k1_11 + 2.0 * (k2_11 + k3_11) + k4_11)
    y12 = x12 + h6 * (k1_12 + 2.0 * (k2_12 + k3_12) + k4_12)
    n = math.sqrt(y6 * y6 + y7 * y7 + y8 * y8 + y9 * y9)
    check = y0 + y1 + y2 + y3 + y4 + y5 + y6 + y7 + y8 + y9 + y10 + y11 + y12
    if not (n > 0.0 and check - check == 0.0):   # NaN or inf anywhere
        raise ValueError(
            f"rk4_step: the state became non-finite in the step from t = {t} s (NaN or inf in "
            f"the state or the loads): {(y0, y1, y2, y3, y4, y5, y6, y7, y8, y9, y10, y11, y12)}")
    n = 1.0 / n
    if not conserve:
        return (y0, y1, y2, y3, y4, y5, y6 * n, y7 * n, y8 * n, y9 * n, y10, y11, y12)
    # H_N(t) = R(q(t)) I w(t) (vec.quat_rotate inlined) plus the torque impulse; K(t) plus the work
    _ux = 2.0 * (x8 * l0z - x9 * l0y)
    _uy = 2.0 * (x9 * l0x - x7 * l0z)
    _uz = 2.0 * (x7 * l0y - x8 * l0x)
    return (y0, y1, y2, y3, y4, y5) + _project(
        y6 * n, y7 * n, y8 * n, y9 * n,
        l0x + x6 * _ux + x8 * _uz - x9 * _uy + h6 * imp_x,
        l0y + x6 * _uy + x9 * _ux - x7 * _uz + h6 * imp_y,
        l0z + x6 * _uz + x7 * _uy - x8 * _ux + h6 * imp_z,
        0.5 * (x10 * l0x + x11 * l0y + x12 * l0z) + h6 * work, inertia_inv_B)


def project_rotational_invariants(q_BN: Quat, H_target_N: Vec3, K_target: float,
                                  inertia_inv_B: Mat3) -> tuple[Quat, Vec3]:
    r"""Attitude and rate with a given inertial angular momentum and rotational kinetic energy.

    .. math::
        \vec\omega_B = \mathbf I^{-1} \mathbf R^T \vec H_N, \qquad
        K = \tfrac12 \vec H_B \cdot \mathbf I^{-1} \vec H_B

    The rate is set so that :math:`\mathbf R\,\mathbf I\vec\omega_B = \vec H_N` exactly.  The
    energy is then a function of the attitude alone; a small body-axes rotation
    :math:`\vec\delta` of the attitude changes it by
    :math:`-\vec\delta\cdot(\vec H_B\times\vec\omega_B)`, so one Newton step along
    :math:`\vec g = \vec H_B \times \vec\omega_B` matches ``K_target`` (to second order in a
    correction that is itself of the size of the integration error).  Where :math:`\vec g`
    vanishes (spin about a principal axis) the energy is stationary in the attitude and is left
    as it is.  Used by :func:`rk4_step`; pure geometry, no paper equation.

    Parameters
    ----------
    q_BN : Quat
        Attitude to correct (unit quaternion).
    H_target_N : Vec3
        Angular momentum about the COG, N components [kg m^2/s].
    K_target : float
        Rotational kinetic energy [J].
    inertia_inv_B : Mat3
        Inverse inertia tensor, body axes [1/(kg m^2)].

    Returns
    -------
    (Quat, Vec3)
        Corrected ``q_BN`` and ``omega_BN_B`` [rad/s].
    """
    r = _project(q_BN[0], q_BN[1], q_BN[2], q_BN[3], H_target_N[0], H_target_N[1], H_target_N[2],
                 K_target, inertia_inv_B)
    return r[0:4], r[4:7]


def _project(qw: float, qx: float, qy: float, qz: float, Hx: float, Hy: float, Hz: float,
             K_target: float, inertia_inv_B: Mat3) -> tuple[float, ...]:
    """:func:`project_rotational_invariants` on plain floats, returning ``q_BN + omega_BN_B``
    flat (once per :func:`rk4_step`): ``vec.quat_rotate`` (with the conjugate quaternion),
    ``vec.mat_vec`` and ``vec.quat_mul`` are written out, same expressions."""
    (j00, j01, j02), (j10, j11, j12), (j20, j21, j22) = inertia_inv_B
    cx, cy, cz = -qx, -qy, -qz                # H_B = dcm_NB^T H_N: rotate by the conjugate
    ux = 2.0 * (cy * Hz - cz * Hy)
    uy = 2.0 * (cz * Hx - cx * Hz)
    uz = 2.0 * (cx * Hy - cy * Hx)
    bx = Hx + qw * ux + cy * uz - cz * uy
    by = Hy + qw * uy + cz * ux - cx * uz
    bz = Hz + qw * uz + cx * uy - cy * ux
    wx = j00 * bx + j01 * by + j02 * bz       # w_B = I^-1 H_B
    wy = j10 * bx + j11 * by + j12 * bz
    wz = j20 * bx + j21 * by + j22 * bz
    K = 0.5 * (bx * wx + by * wy + bz * wz)
    gx = by * wz - bz * wy
    gy = bz * wx - bx * wz
    gz = bx * wy - by * wx
    g2 = gx * gx + gy * gy + gz * gz
    dK = K - K_target
    # |delta| = |dK| / |g|: a correction is made only where it is well conditioned and of the size
    # of an integration error (<= 1e-6 rad).  Near a spin about a principal axis g -> 0 and the
    # energy is stationary in the attitude; there a rounding-level dK would turn the body by a
    # large, meaningless angle, so the attitude is left as the RK4 step made it.
    if dK != 0.0 and dK * dK < 1e-12 * g2:
        s = 0.5 * dK / g2                      # q <- q (x) (1, delta/2), delta = (K - K_t) g / g^2
        px, py, pz = s * gx, s * gy, s * gz    # (x 1.0 is exact: the scalar part's products are kept as is)
        pw_ = qw - qx * px - qy * py - qz * pz
        px_ = qw * px + qx + qy * pz - qz * py
        py_ = qw * py - qx * pz + qy + qz * px
        pz_ = qw * pz + qx * py - qy * px + qz
        n = 1.0 / math.sqrt(pw_ * pw_ + px_ * px_ + py_ * py_ + pz_ * pz_)
        qw, qx, qy, qz = pw_ * n, px_ * n, py_ * n, pz_ * n
        cx, cy, cz = -qx, -qy, -qz
        ux = 2.0 * (cy * Hz - cz * Hy)
        uy = 2.0 * (cz * Hx - cx * Hz)
        uz = 2.0 * (cx * Hy - cy * Hx)
        bx = Hx + qw * ux + cy * uz - cz * uy
        by = Hy + qw * uy + cz * ux - cx * uz
        bz = Hz + qw * uz + cx * uy - cy * ux
        wx = j00 * bx + j01 * by + j02 * bz
        wy = j10 * bx + j11 * by + j12 * bz
        wz = j20 * bx + j21 * by + j22 * bz
    return (qw, qx, qy, qz, wx, wy, wz)


# --- integrals of motion -------------------------------------------------------------------

def angular_momentum_N(q_BN: Quat, omega_BN_B: Vec3, inertia_B: Mat3) -> Vec3:
    """Angular momentum about the COG in inertial components.

    .. math:: \\vec H_N = \\mathbf C_{NB}\\, \\mathbf I_B\\, \\vec\\omega_B

    (the quantity conserved by eq (14) without torque; seed 000 eqs 14-15.)

    Parameters
    ----------
    q_BN : Quat
        Attitude quaternion (``quat_to_dcm(q_BN) = dcm_NB``).
    omega_BN_B : Vec3
        Body rate in body components [rad/s].
    inertia_B : Mat3
        Inertia tensor about the COG in body axes [kg m^2].

    Returns
    -------
    Vec3
        :math:`\\vec H_N` [kg m^2/s] = [N m s].
    """
    (c00, c01, c02), (c10, c11, c12), (c20, c21, c22) = quat_to_dcm(q_BN)
    (i00, i01, i02), (i10, i11, i12), (i20, i21, i22) = inertia_B
    wx, wy, wz = omega_BN_B
    lx = i00 * wx + i01 * wy + i02 * wz
    ly = i10 * wx + i11 * wy + i12 * wz
    lz = i20 * wx + i21 * wy + i22 * wz
    return (c00 * lx + c01 * ly + c02 * lz,
            c10 * lx + c11 * ly + c12 * lz,
            c20 * lx + c21 * ly + c22 * lz)


def rotational_kinetic_energy(omega_BN_B: Vec3, inertia_B: Mat3) -> float:
    """Rotational kinetic energy.

    .. math:: K = \\tfrac12\\, \\vec\\omega_B \\cdot \\mathbf I_B\\, \\vec\\omega_B

    (seed 001 eq (12) writes the same K for the target.)

    Parameters
    ----------
    omega_BN_B : Vec3
        Body rate in body components [rad/s].
    inertia_B : Mat3
        Inertia tensor about the COG in body axes [kg m^2].

    Returns
    -------
    float
        K [J].
    """
    (i00, i01, i02), (i10, i11, i12), (i20, i21, i22) = inertia_B
    wx, wy, wz = omega_BN_B
    return 0.5 * (wx * (i00 * wx + i01 * wy + i02 * wz)
                  + wy * (i10 * wx + i11 * wy + i12 * wz)
                  + wz * (i20 * wx + i21 * wy + i22 * wz))


# --- the paper's attitude propagation: rotation vector ("Euler parameters"), eqs (84)-(88) ---

def euler_parameter_matrix(alpha_N: Vec3) -> Mat3:
    """Rotation matrix of the rotation vector :math:`\\vec\\alpha = \\alpha\\,\\vec h`.

    .. math::
        \\mathbf A = \\cos\\alpha\\,\\mathbf 1 + (1 - \\cos\\alpha)\\,\\vec h\\vec h^T
        + \\sin\\alpha\\,[\\vec h\\times]

    seed 000 eq (88) (Rodrigues' formula; the paper calls :math:`(\\alpha, \\vec h)` Euler
    parameters).  It is the matrix of the rotation by the angle :math:`\\alpha` about the unit
    axis :math:`\\vec h`, i.e. :math:`\\exp([\\vec\\alpha\\times])`.

    Parameters
    ----------
    alpha_N : Vec3
        Rotation vector [rad] (axis times angle; the zero vector gives the identity).

    Returns
    -------
    Mat3
        :math:`\\mathbf A` [-], orthonormal with determinant +1.
    """
    ax, ay, az = alpha_N
    angle = math.sqrt(ax * ax + ay * ay + az * az)
    if angle == 0.0:
        return ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    hx, hy, hz = ax / angle, ay / angle, az / angle
    c = math.cos(angle)
    s = math.sin(angle)
    k = 1.0 - c
    return ((k * hx * hx + c, k * hx * hy - hz * s, k * hx * hz + hy * s),
            (k * hx * hy + hz * s, k * hy * hy + c, k * hy * hz - hx * s),
            (k * hx * hz - hy * s, k * hy * hz + hx * s, k * hz * hz + c))


def rotation_vector_rate(alpha_N: Vec3, omega_N: Vec3, kinematics: str = "exact") -> Vec3:
    """Rate of the rotation vector of eq (87) for a given inertial angular velocity.

    With :math:`\\mathbf C_{NB}(t) = \\mathbf A(\\vec\\alpha(t))\\,\\mathbf C_{NB}(t_0)`
    (eq 87) the angular velocity in inertial components is
    :math:`[\\vec\\omega_N\\times] = \\dot{\\mathbf A}\\mathbf A^T`, and the exact kinematics of
    :math:`\\vec\\alpha` is (the inverse left Jacobian of SO(3))

    .. math::
        \\dot{\\vec\\alpha} = \\vec\\omega_N + \\tfrac12\\,\\vec\\omega_N\\times\\vec\\alpha
        + c(\\alpha)\\,\\vec\\alpha\\times(\\vec\\alpha\\times\\vec\\omega_N),\\qquad
        c(\\alpha) = \\frac{1}{\\alpha^2}\\left(1 - \\frac\\alpha2\\cot\\frac\\alpha2\\right)
        = \\frac1{12} + \\frac{\\alpha^2}{720} + \\frac{\\alpha^4}{30240} + \\dots

    seed 000 eq (85).  ``kinematics`` selects

    * ``"exact"`` - the formula above (default);
    * ``"series"`` - eq (85) truncated as the paper does, with its bracket corrected:
      :math:`\\vec\\omega + \\tfrac\\alpha2\\,\\vec\\omega\\times\\vec h +
      \\tfrac{\\alpha^2}{12}\\vec h\\times(\\vec h\\times\\vec\\omega)`, i.e. :math:`c = 1/12`
      (error :math:`O(\\alpha^4\\omega)`);
    * ``"printed"`` - eq (85) literally, where the :math:`\\alpha^2/12` term sits inside the
      :math:`\\alpha/2` bracket: :math:`c = \\alpha/24`, wrong at second order.

    The ordering :math:`\\vec\\omega_{in}\\times\\vec h` of the first-order term as printed is
    right for an inertial rate and the composition of eq (87); for the body rate (or
    :math:`\\mathbf C_{BN}`) it would change sign.  Singular at :math:`\\alpha = 2\\pi` (the
    within-step rotation is small, so this is never reached).

    Parameters
    ----------
    alpha_N : Vec3
        Rotation vector of the rotation since the start of the step, inertial components [rad].
    omega_N : Vec3
        Body angular velocity w.r.t. N in inertial components [rad/s].
    kinematics : {"exact", "series", "printed"}
        See above.

    Returns
    -------
    Vec3
        :math:`\\dot{\\vec\\alpha}` [rad/s].
    """
    ax, ay, az = alpha_N
    wx, wy, wz = omega_N
    a2 = ax * ax + ay * ay + az * az
    if kinematics == "exact":
        if a2 < 1e-4:   # |alpha| < 0.01 rad: series, truncation error < 1e-16
            c = 1.0 / 12.0 + a2 * (1.0 / 720.0 + a2 / 30240.0)
        else:
            a = math.sqrt(a2)
            c = (1.0 - 0.5 * a / math.tan(0.5 * a)) / a2
    elif kinematics == "series":
        c = 1.0 / 12.0
    elif kinematics == "printed":
        c = math.sqrt(a2) / 24.0
    else:
        raise ValueError(f"kinematics must be one of {_KINEMATICS}, got {kinematics!r}")
    # w x alpha and alpha x (alpha x w) = alpha (alpha.w) - w |alpha|^2
    cx = wy * az - wz * ay
    cy = wz * ax - wx * az
    cz = wx * ay - wy * ax
    aw = ax * wx + ay * wy + az * wz
    return (wx + 0.5 * cx + c * (ax * aw - wx * a2),
            wy + 0.5 * cy + c * (ay * aw - wy * a2),
            wz + 0.5 * cz + c * (az * aw - wz * a2))


def _quat_near(dcm_NB: Mat3, reference: Quat) -> Quat:
    """:func:`dcm_to_quat` with the sign that is continuous with ``reference``."""
    q = dcm_to_quat(dcm_NB)
    if q[0] * reference[0] + q[1] * reference[1] + q[2] * reference[2] + q[3] * reference[3] < 0:
        return (-q[0], -q[1], -q[2], -q[3])
    return q


def rk4_step_euler_parameters(state: State, t: float, h: float, mass_kg: float,
                              inertia_B: Mat3, inertia_inv_B: Mat3, loads: Loads,
                              kinematics: str = "exact") -> State:
    """One RK4 step with the paper's attitude formulation (rotation vector reset each step).

    The alternative to :func:`rk4_step` that follows seed 000 annex eqs (84)-(88) literally.
    Over the step the state is :math:`\\vec y = (\\vec r_N, \\vec v_N, \\vec\\alpha_N,
    \\vec\\omega_B)` (eq 84) with :math:`\\vec\\alpha(t_0) = 0`; each stage reconstructs the
    attitude :math:`\\mathbf C_{NB} = \\mathbf A(\\vec\\alpha)\\,\\mathbf C_{NB}(t_0)`
    (eqs 87, 88), so :math:`\\vec\\omega_N = \\mathbf C_{NB}\\vec\\omega_B` and
    :math:`\\dot{\\vec\\alpha} = f(\\vec\\alpha, \\vec\\omega_N)` (eq 85, see
    :func:`rotation_vector_rate`); the derivative is eq (86) (with the mass in
    :math:`\\dot{\\vec v} = \\vec F/m`).  After the classic RK4 step (:func:`rk4`) the attitude
    is composed once more by eq (87) and returned as a quaternion; :math:`\\vec\\alpha` is reset
    for the next step.

    The interface is the one of :func:`rk4_step` (13-float state with the quaternion in and
    out), so the two formulations can be swapped; the loads see the stage quaternion of
    :math:`\\mathbf A(\\vec\\alpha)\\mathbf C_{NB}(t_0)`, which is exactly unit.  Slower than
    :func:`rk4_step` (trigonometric functions and matrix products per stage); for comparison and
    validation.

    Parameters
    ----------
    state, t, h, mass_kg, inertia_B, inertia_inv_B, loads
        As in :func:`rk4_step`.
    kinematics : {"exact", "series", "printed"}
        Rotation-vector kinematics, see :func:`rotation_vector_rate`.

    Returns
    -------
    State
        State at ``t + h``.
    """
    if not h > 0.0:
        raise ValueError(f"h must be > 0 s, got {h}")
    if not mass_kg > 0.0:
        raise ValueError(f"mass_kg must be > 0 kg, got {mass_kg}")
    if kinematics not in _KINEMATICS:
        raise ValueError(f"kinematics must be one of {_KINEMATICS}, got {kinematics!r}")
    q0: Quat = tuple(state[6:10])  # type: ignore[assignment]
    dcm0 = quat_to_dcm(q0)
    inv_m = 1.0 / mass_kg
    (i00, i01, i02), (i10, i11, i12), (i20, i21, i22) = inertia_B
    (j00, j01, j02), (j10, j11, j12), (j20, j21, j22) = inertia_inv_B

    def rates(tt: float, y: tuple[float, ...]) -> tuple[float, ...]:
        dcm = mat_mul(euler_parameter_matrix(y[6:9]), dcm0)     # eq (87)
        q = _quat_near(dcm, q0)
        (fx, fy, fz), (tx, ty, tz) = loads(tt, y[0:6] + q + y[9:12])
        wx, wy, wz = y[9:12]
        omega_N = (dcm[0][0] * wx + dcm[0][1] * wy + dcm[0][2] * wz,
                   dcm[1][0] * wx + dcm[1][1] * wy + dcm[1][2] * wz,
                   dcm[2][0] * wx + dcm[2][1] * wy + dcm[2][2] * wz)
        da = rotation_vector_rate(y[6:9], omega_N, kinematics)    # eq (85)
        lx = i00 * wx + i01 * wy + i02 * wz
        ly = i10 * wx + i11 * wy + i12 * wz
        lz = i20 * wx + i21 * wy + i22 * wz
        gx = tx - wy * lz + wz * ly
        gy = ty - wz * lx + wx * lz
        gz = tz - wx * ly + wy * lx
        return (y[3], y[4], y[5], fx * inv_m, fy * inv_m, fz * inv_m, da[0], da[1], da[2],
                j00 * gx + j01 * gy + j02 * gz,
                j10 * gx + j11 * gy + j12 * gz,
                j20 * gx + j21 * gy + j22 * gz)                 # eq (86)

    y0 = tuple(state[0:6]) + (0.0, 0.0, 0.0) + tuple(state[10:13])
    y1 = rk4(rates, t, y0, h)
    if not all(math.isfinite(c) for c in y1):
        raise ValueError(f"rk4_step_euler_parameters: the state became non-finite in the step "
                         f"from t = {t} s (NaN or inf in the state or the loads): {y1}")
    q1 = _quat_near(mat_mul(euler_parameter_matrix(y1[6:9]), dcm0), q0)   # eq (87)
    return y1[0:6] + q1 + y1[9:12]
