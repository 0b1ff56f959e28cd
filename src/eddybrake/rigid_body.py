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

Everything here works on plain floats (no numpy): :func:`rk4_step` is the FMUs' pure-Python
path and the one readable reference.  One function per equation (:func:`angular_acceleration`,
:func:`derivative`, :func:`rk4_stage`, :func:`rk4_combine`, :func:`with_unit_quaternion`,
:func:`project_rotational_invariants`); :func:`rk4_step` is one loop over :data:`RK4_STAGES`
calling them.  The compiled hot path runs their C mirror, ``csrc/rigid_body.h``, written in the
same operation order: it gives the same bits (``tests/test_compiled_rigid.py``).
"""
from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from .checks import finite_matrix3, finite_vector, positive_float, symmetric3, unit_quaternion
from .vec import (Mat3, Quat, Vec3, axpy, cross, dcm_to_quat, dot, inv3, mat_mul, mat_vec,
                  quat_derivative, quat_mul, quat_norm, quat_rotate, quat_rotate_inv, quat_to_dcm,
                  scale)

State = tuple[float, ...]
"""13-tuple ``r_N (3), v_N (3), q_BN (4), omega_BN_B (3)`` in SI units."""

Loads = Callable[[float, State], tuple[Vec3, Vec3]]
"""``loads(t, state) -> (force_N, torque_B)``: total external force in ECI [N] and torque about
the COG in body components [N m], evaluated at time ``t`` [s] and the (stage) state."""

WeightedLoads = Callable[[float, State, float], tuple[Vec3, Vec3]]
"""``loads(t, state, w) -> (force_N, torque_B)``: as :data:`Loads`, with the RK4 quadrature weight
``w`` of the stage (:data:`RK4_WEIGHTS`); see :func:`rk4_step` with ``weighted=True``."""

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
    """Check a 13-float state (length, finite, unit quaternion within ``checks.UNIT_NORM_TOL``) and
    return it as a tuple.

    Raises
    ------
    ValueError
        Naming ``name``, the offending component and its value.
    """
    s = finite_vector(state, name, STATE_SIZE)
    unit_quaternion(s[6:10], f"{name}[6:10] (the quaternion q_BN)")
    return s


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

def angular_acceleration(omega_B: Vec3, torque_B: Vec3, inertia_B: Mat3,
                         inertia_inv_B: Mat3) -> Vec3:
    """Euler's equations of the rigid body with the full inertia tensor.

    .. math:: \\dot{\\vec\\omega}_B = \\mathbf I^{-1}\\left(\\vec T_B - \\vec\\omega_B \\times
              \\mathbf I \\vec\\omega_B\\right)

    seed 000 eqs (14)-(15).  The bracket is written out as ``T - w x L`` component by component
    (``tx - wy lz + wz ly``...), the order the compiled mirror (``csrc/rigid_body.h``,
    ``rb_angular_acceleration``) repeats.

    Parameters
    ----------
    omega_B : Vec3
        Body rate w.r.t. N in body components [rad/s].
    torque_B : Vec3
        Total external torque about the COG, body components [N m].
    inertia_B, inertia_inv_B : Mat3
        Inertia tensor about the COG in body axes [kg m^2] and its inverse [1/(kg m^2)].

    Returns
    -------
    Vec3
        :math:`\\dot{\\vec\\omega}_B` [rad/s^2].
    """
    wx, wy, wz = omega_B
    tx, ty, tz = torque_B
    lx, ly, lz = mat_vec(inertia_B, omega_B)           # L = I w
    return mat_vec(inertia_inv_B, (tx - wy * lz + wz * ly,
                                   ty - wz * lx + wx * lz,
                                   tz - wx * ly + wy * lx))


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
    tensor: :func:`angular_acceleration`) and eq (86) with the quaternion in place of the
    rotation vector (:func:`vec.quat_derivative`).  Eq (86) as printed writes
    :math:`\\dot{\\vec v} = \\sum\\vec F_{ext}`; the division by the mass of eq (12) is meant
    (and done here, as a product by ``1/m``).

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
    omega_B = state[10:13]
    return (state[3:6] + scale(1.0 / mass_kg, force_N) + quat_derivative(state[6:10], omega_B)
            + angular_acceleration(omega_B, torque_B, inertia_B, inertia_inv_B))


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
    factor :math:`\\Delta t`; here they do not.)  :func:`rk4_step` is this method on the rigid
    body, with the same stage states and the same final combination (:func:`rk4_combine`).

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
    y = tuple(y)
    ks: list[Sequence[float]] = []
    for c, _, _ in RK4_STAGES:
        k = f(t + c * h, rk4_stage(y, c * h, ks[-1]) if ks else y)
        if len(k) != len(y):
            raise ValueError(f"rk4: f returned {len(k)} values for a state of {len(y)}")
        ks.append(k)
    return rk4_combine(y, h, *ks)


RK4_STAGES = ((0.0, 1.0, 1.0 / 6.0), (0.5, 2.0, 2.0 / 6.0), (0.5, 2.0, 2.0 / 6.0),
              (1.0, 1.0, 1.0 / 6.0))
"""The classic RK4 tableau, one row per stage ``(c, b, w)``: the stage is at ``t + c h`` from
``y + c h k_previous``; ``b`` its integer weight in ``h/6 (k1 + 2 k2 + 2 k3 + k4)``; ``w = b/6``
its weight in the quadrature of the mean over the step, ``sum(w) = 1`` (the ``w`` that
``rk4_step(..., weighted=True)`` hands to the loads)."""

RK4_WEIGHTS = tuple(w for _, _, w in RK4_STAGES)
"""``(1/6, 2/6, 2/6, 1/6)``: the RK4 quadrature weights of the four stages (sum 1)."""


def rk4_stage(y: Sequence[float], ch: float, k: Sequence[float]) -> tuple[float, ...]:
    """``y + ch k``: the argument of the next RK4 stage (``ch`` = ``c h`` of :data:`RK4_STAGES`,
    ``h/2`` or ``h``)."""
    return tuple([a + ch * b for a, b in zip(y, k)])


def rk4_combine(y: Sequence[float], h: float, k1: Sequence[float], k2: Sequence[float],
                k3: Sequence[float], k4: Sequence[float]) -> tuple[float, ...]:
    """``y + h/6 (k1 + 2 (k2 + k3) + k4)``: the RK4 result from the four stage derivatives."""
    h6 = h / 6.0
    return tuple([a + h6 * (b1 + 2.0 * (b2 + b3) + b4)
                  for a, b1, b2, b3, b4 in zip(y, k1, k2, k3, k4)])


def with_unit_quaternion(state: State) -> State:
    """The state with its quaternion ``state[6:10]`` scaled to unit norm, ``q (1/|q|)``
    (a zero quaternion gives ``ZeroDivisionError``; :func:`rk4_step` checks before)."""
    q = state[6:10]
    n = 1.0 / quat_norm(q)
    return state[0:6] + (q[0] * n, q[1] * n, q[2] * n, q[3] * n) + state[10:13]


def rk4_step(state: State, t: float, h: float, mass_kg: float, inertia_B: Mat3,
             inertia_inv_B: Mat3, loads: Loads | WeightedLoads, conserve: bool = True, *,
             weighted: bool = False) -> State:
    """One classic RK4 step of the 6-DOF rigid body (the reference the compiled core mirrors).

    The method of :func:`rk4` applied to :func:`derivative`, the loads re-evaluated at every
    stage (gravity, gravity gradient and eddy torques depend on position, attitude and rate),
    with the quaternion normalised at every stage (see below):

    .. math::
        \\vec y_{n+1} = \\vec y_n + \\tfrac h6(\\vec k_1 + 2\\vec k_2 + 2\\vec k_3 + \\vec k_4),
        \\qquad q_{n+1} \\leftarrow q_{n+1}/|q_{n+1}|

    seed 000 eqs (89)-(93) (weights 1, 2, 2, 1; see :func:`rk4` for the misprint of eq 89) on
    eqs (12)-(15).  Stage ``i`` (:data:`RK4_STAGES`): state ``y_i`` = ``y_n`` (i = 1), else
    ``y_n + c_i h k_{i-1}`` with its quaternion normalised; ``(F, T) = loads(t + c_i h, y_i)``;
    ``k_i = derivative(y_i, ..., F, T)``.

    Quaternion normalisation: the exact flow keeps :math:`|q| = 1`, RK4 does not.  The stage
    states :math:`\\vec y + \\tfrac h2 \\vec k` have :math:`|q|^2 = 1 + (\\omega h)^2/16 + \\dots`
    (the increment is orthogonal to :math:`q`), i.e. 0.2 % off at :math:`\\omega h = 0.17`, and
    the result of the step is off by :math:`O(h^5)`.  So the input quaternion (when it is more
    than 1e-12 off in squared norm), each stage quaternion (before the loads see it and before
    it enters the kinematics) and the result are normalised.  Normalisation is a smooth
    projection onto the unit sphere on which the exact solution lies, so the order of the method
    is unchanged; it gives the loads a true rotation at every stage and stops the norm from
    drifting over long runs.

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
        ``loads(t, state) -> (force_N [N], torque_B [N m])``, called once per stage, in order,
        at ``t``, ``t + h/2`` (twice) and ``t + h``; with ``weighted=True``
        ``loads(t, state, w)``, ``w`` the stage's RK4 quadrature weight (:data:`RK4_WEIGHTS`,
        1/6, 2/6, 2/6, 1/6): ``sum(w_i Q_i)`` over the four calls is the RK4 mean over the step
        of any quantity ``Q`` the loads compute (e.g. a reaction to report).  If the step
        raises, the loads may have been called already: discard what they accumulated.
    conserve : bool
        ``True`` (default): project the RK4 result onto the angular momentum and the rotational
        kinetic energy that the loads' impulse and work over the step imply (see
        :func:`project_rotational_invariants`).  ``False``: the plain classic RK4 of the paper.
    weighted : bool
        Keyword only: call ``loads`` with the stage weight as third argument (see ``loads``).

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
    state = tuple(state)
    q = state[6:10]
    n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]
    if not n2 > 0.0:
        raise ValueError(f"rk4_step: q_BN = state[6:10] must be a non-zero finite quaternion, "
                         f"got {tuple(q)}")
    if abs(n2 - 1.0) > 1e-12:                # e.g. a rounded initial attitude: normalise it
        state = with_unit_quaternion(state)
    ks = []
    impulse_N: Vec3 = (0.0, 0.0, 0.0)        # sum b_i R(q_i) T_i, b = 1, 2, 2, 1 (conserve)
    work = 0.0                               # sum b_i T_i . w_i
    y = state
    for c, b, w in RK4_STAGES:
        if ks:                               # stages 2-4: y + c h k_previous, unit quaternion
            y = with_unit_quaternion(rk4_stage(state, c * h, ks[-1]))
        force_N, torque_B = loads(t + c * h, y, w) if weighted else loads(t + c * h, y)
        ks.append(derivative(y, mass_kg, inertia_B, inertia_inv_B, force_N, torque_B))
        if conserve:
            impulse_N = axpy(b, quat_rotate(y[6:10], torque_B), impulse_N)
            work += b * dot(torque_B, y[10:13])
    y = rk4_combine(state, h, *ks)
    if not all(map(math.isfinite, y)) or quat_norm(y[6:10]) == 0.0:
        raise ValueError(
            f"rk4_step: the state became non-finite in the step from t = {t} s (NaN or inf in "
            f"the state or the loads): {y}")
    y = with_unit_quaternion(y)
    if not conserve:
        return y
    h6 = h / 6.0
    q_BN, omega_B = project_rotational_invariants(
        y[6:10],
        axpy(h6, impulse_N, angular_momentum_N(state[6:10], state[10:13], inertia_B)),
        rotational_kinetic_energy(state[10:13], inertia_B) + h6 * work, inertia_inv_B)
    return y[0:6] + q_BN + omega_B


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
    correction that is itself of the size of the integration error):
    :math:`q \leftarrow q \otimes (1, \vec\delta/2)` normalised,
    :math:`\vec\delta = (K - K_{target})\,\vec g/g^2`.  Where :math:`\vec g` vanishes (spin
    about a principal axis) the energy is stationary in the attitude and is left as it is.  Used
    by :func:`rk4_step`; pure geometry, no paper equation.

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
    H_B = quat_rotate_inv(q_BN, H_target_N)
    omega_B = mat_vec(inertia_inv_B, H_B)                # w_B = I^-1 H_B
    g = cross(H_B, omega_B)
    g2 = dot(g, g)
    dK = 0.5 * dot(H_B, omega_B) - K_target
    # |delta| = |dK| / |g|: a correction is made only where it is well conditioned and of the size
    # of an integration error (<= 1e-6 rad).  Near a spin about a principal axis g -> 0 and the
    # energy is stationary in the attitude; there a rounding-level dK would turn the body by a
    # large, meaningless angle, so the attitude is left as the RK4 step made it.
    if dK != 0.0 and dK * dK < 1e-12 * g2:
        half_delta = scale(0.5 * dK / g2, g)
        q = quat_mul(q_BN, (1.0, *half_delta))
        n = 1.0 / quat_norm(q)
        q_BN = (q[0] * n, q[1] * n, q[2] * n, q[3] * n)
        omega_B = mat_vec(inertia_inv_B, quat_rotate_inv(q_BN, H_target_N))
    return q_BN, omega_B


# --- integrals of motion -------------------------------------------------------------------

def angular_momentum_N(q_BN: Quat, omega_BN_B: Vec3, inertia_B: Mat3) -> Vec3:
    """Angular momentum about the COG in inertial components.

    .. math:: \\vec H_N = \\mathbf C_{NB}\\, \\mathbf I_B\\, \\vec\\omega_B

    (the quantity conserved by eq (14) without torque; seed 000 eqs 14-15.)

    Parameters
    ----------
    q_BN : Quat
        Attitude quaternion (``quat_rotate(q_BN, .)`` = ``dcm_NB``, B to N components).
    omega_BN_B : Vec3
        Body rate in body components [rad/s].
    inertia_B : Mat3
        Inertia tensor about the COG in body axes [kg m^2].

    Returns
    -------
    Vec3
        :math:`\\vec H_N` [kg m^2/s] = [N m s].
    """
    return quat_rotate(q_BN, mat_vec(inertia_B, omega_BN_B))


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
    return 0.5 * dot(omega_BN_B, mat_vec(inertia_B, omega_BN_B))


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

    def rates(tt: float, y: tuple[float, ...]) -> tuple[float, ...]:
        dcm = mat_mul(euler_parameter_matrix(y[6:9]), dcm0)     # eq (87)
        q = _quat_near(dcm, q0)
        force_N, torque_B = loads(tt, y[0:6] + q + y[9:12])
        omega_B = y[9:12]
        da = rotation_vector_rate(y[6:9], mat_vec(dcm, omega_B), kinematics)    # eq (85)
        return (y[3:6] + scale(1.0 / mass_kg, force_N) + da                      # eq (86)
                + angular_acceleration(omega_B, torque_B, inertia_B, inertia_inv_B))

    y0 = tuple(state[0:6]) + (0.0, 0.0, 0.0) + tuple(state[10:13])
    y1 = rk4(rates, t, y0, h)
    if not all(math.isfinite(c) for c in y1):
        raise ValueError(f"rk4_step_euler_parameters: the state became non-finite in the step "
                         f"from t = {t} s (NaN or inf in the state or the loads): {y1}")
    q1 = _quat_near(mat_mul(euler_parameter_matrix(y1[6:9]), dcm0), q0)   # eq (87)
    return y1[0:6] + q1 + y1[9:12]
