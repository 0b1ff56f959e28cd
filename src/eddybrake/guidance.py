"""Guidance and control of the Eddy Brake chaser: the PD law of seed 000 eqs (34)-(47), (52).

The chaser senses the relative state of the target at communication points ``t_k`` and commands
two forces and a torque (eqs 39-41).  The commands are perturbed by the inaccuracy model
(eqs 44-46), held between samples (zero-order hold) and delayed by ``delay_s`` (eq 47); the
actuator output over a communication step is the exact average of that delayed, held signal
(:class:`DelayLine`).  The Delta-V of eq (42) is integrated over the executed maneuvers.

Layers (all plain floats, stdlib only - this module runs inside the controller FMU):

* pure kernels, one equation each: :func:`distance_error` (35), :func:`distance_error_rate`
  (37), :func:`pointing_error_cosine` (36), :func:`pointing_error_rate_cosine` (38),
  :func:`pointing_error_linear2d` (52), :func:`pointing_error_vector` (3D generalisation of 52),
  :func:`desired_coil_axis` (the vector law's target direction at a desired angle theta_d of
  eq 36, e.g. configuration perpendicular),
  :func:`force_mc1` (39), :func:`force_mc2` (40), :func:`torque_mc1` (41), :func:`draw_chi` (46),
  :func:`inaccurate_gains` (44), :func:`inaccurate_maneuvers` (47), :func:`delta_v` (42);
* :func:`guidance_errors` - all control variables of one sensed state (eqs 34-38, 17, 52);
  :func:`maneuvers` - the three maneuvers for given gains ``R_m1..R_m5`` (eqs 39-41, 44);
* :class:`DelayLine` - zero-order hold plus pure delay, exact interval pieces (eq 47), and
  :func:`hold_average` over them;
* :class:`Controller` - the sampled controller with state save/restore (what the FMU wraps),
  its step composed from the above; ``core="auto"`` runs the compiled mirror of that step
  (``csrc/_ccontroller.c``, module ``eddybrake._ccontroller``: the same operations in the same
  order, the same bits, tests/test_compiled_controller.py) when it can be loaded;
* :func:`distance_loop_spectral_radius` - sampled-data stability of the 1-DOF distance loop.

Timing of :meth:`Controller.step` (``t`` = communication point, ``h`` = step):
the command is computed from the state sensed at ``t``; it is scaled by this sample's
inaccuracy draws, enters the delay line as a sample held from ``t`` until the next sample, and the
returned *executed* maneuver is the average over ``[t, t + h]`` of that held signal delayed by
``delay_s``.  With ``delay_s = 0`` the executed maneuver is the command of ``t`` itself.
"""
from __future__ import annotations

import cmath
import random
from dataclasses import dataclass, fields
from math import atan2, cos, floor, isfinite, pi, sin, sqrt
from typing import NamedTuple, Sequence

from . import compiled
from .vec import (Mat3, Quat, Vec3, add, cross, dot, mat_vec, norm, quat_conj, quat_mul,
                  quat_rotate, scale, sub, unit)

__all__ = [
    "POINTING_LAWS", "EPS_R_DOT_MODES", "INACCURACY_MODES", "COMMAND_WIDTH",
    "Sensed", "GuidanceErrors", "StepOutput", "ControllerParams", "Controller", "DelayLine",
    "distance_error", "distance_error_rate", "pointing_error_cosine",
    "pointing_error_rate_cosine", "pointing_error_linear2d", "pointing_error_rate_linear2d",
    "pointing_error_vector", "pointing_error_rate_vector", "desired_coil_axis", "pointing_angle",
    "relative_attitude_angle", "force_mc1", "force_mc2", "torque_mc1", "draw_chi",
    "guidance_errors", "maneuvers", "nominal_gains", "inaccurate_gains", "inaccurate_maneuvers",
    "hold_average", "delta_v",
    "sampled_pd_loop_characteristic_polynomial", "polynomial_roots",
    "sampled_pd_loop_spectral_radius", "distance_loop_spectral_radius",
]

POINTING_LAWS = ("cosine", "linear2d", "vector")
EPS_R_DOT_MODES = ("derivative", "literal")
INACCURACY_MODES = ("gains", "maneuvers")
#: Components of one command sample: F_mc1 in N (3), F_mc2 in N (3), T_mc1 in C (3).
COMMAND_WIDTH = 9
_Z_N: Vec3 = (0.0, 0.0, 1.0)
_SQRT3 = sqrt(3.0)
_STATE_TAG = "eddybrake.guidance.Controller"
_STATE_VERSION = 1
#: ``_tuple_new(NT, values)`` builds the NamedTuple ``NT`` from ``values`` in field order without
#: its Python-level ``__new__`` (a few tenths of a microsecond less on the hot path).
_tuple_new = tuple.__new__


# --------------------------------------------------------------------------------------------
# sensed input
# --------------------------------------------------------------------------------------------

class Sensed(NamedTuple):
    """What the controller senses at one communication point (all SI, frames in the names).

    ``r_TN_N``, ``v_TN_N`` target COG position [m] / velocity [m/s] in ECI; ``r_CN_N``,
    ``v_CN_N`` the same for the chaser; ``q_CN`` chaser attitude (scalar-first, maps C to N);
    ``omega_CN_C`` chaser body rate [rad/s] in C axes; ``q_TN`` target attitude;
    ``omega_TN_T`` target body rate [rad/s] in T axes.
    """

    r_TN_N: Vec3
    v_TN_N: Vec3
    r_CN_N: Vec3
    v_CN_N: Vec3
    q_CN: Quat
    omega_CN_C: Vec3
    q_TN: Quat
    omega_TN_T: Vec3


_SENSED_SIZES = (3, 3, 3, 3, 4, 3, 4, 3)


def _check_sensed(s: Sensed) -> None:
    """Finiteness of every sensed component; ``ValueError`` naming the first bad field.

    Hot path (once per controller step): one ``isfinite`` on the sum of all 26 components (NaN
    and inf propagate through a sum); the per-field search only when that sum is not finite or
    a field is too short (an overflowing sum of finite values finds nothing and passes).
    """
    r_t, v_t, r_c, v_c, q_c, w_c, q_t, w_t = s
    try:
        if isfinite(r_t[0] + r_t[1] + r_t[2] + v_t[0] + v_t[1] + v_t[2]
                    + r_c[0] + r_c[1] + r_c[2] + v_c[0] + v_c[1] + v_c[2]
                    + q_c[0] + q_c[1] + q_c[2] + q_c[3] + w_c[0] + w_c[1] + w_c[2]
                    + q_t[0] + q_t[1] + q_t[2] + q_t[3] + w_t[0] + w_t[1] + w_t[2]):
            return
    except (IndexError, TypeError):
        pass
    for name, value, size in zip(Sensed._fields, s, _SENSED_SIZES):
        if not all(isfinite(x) for x in value):
            raise ValueError(f"sensed.{name} must be finite, got {tuple(value)}")
        if len(value) < size:
            raise ValueError(f"sensed.{name} must have {size} components, got {tuple(value)}")


# --------------------------------------------------------------------------------------------
# kernels: one equation each
# --------------------------------------------------------------------------------------------

def distance_error(r_norm: float, d: float) -> float:
    """Relative distance error.

    .. math:: \\epsilon_r = \\frac{|\\vec r| - d}{d}

    seed 000 eq (35).

    Parameters
    ----------
    r_norm : float
        Distance |r| between the target COG and the chaser [m].
    d : float
        Desired distance [m], > 0.

    Returns
    -------
    float
        :math:`\\epsilon_r` [-].
    """
    return (r_norm - d) / d


def distance_error_rate(u_r: Vec3, r_dot: Vec3, d: float, mode: str = "derivative") -> float:
    """Rate of the distance error, two readings of seed 000 eq (37).

    .. math::
        \\dot\\epsilon_r = \\frac{\\vec u_r\\cdot\\dot{\\vec r}}{d}
        = \\frac{\\vec r\\cdot\\dot{\\vec r}}{|\\vec r|\\,d}
        \\quad\\text{(``"derivative"``, exact time derivative of eq 35)}, \\qquad
        \\dot\\epsilon_r = \\frac{|\\dot{\\vec r}|}{d}
        \\quad\\text{(``"literal"``, eq 37 as printed, never negative)}

    seed 000 eq (37); SEED-NOTES fact 3.

    Parameters
    ----------
    u_r, r_dot : Vec3
        Unit line of sight chaser -> target and relative velocity [m/s] of the target w.r.t.
        the chaser (same frame, any).
    d : float
        Desired distance [m].
    mode : {"derivative", "literal"}

    Returns
    -------
    float
        :math:`\\dot\\epsilon_r` [1/s].
    """
    if mode == "derivative":
        return dot(u_r, r_dot) / d
    if mode == "literal":
        return norm(r_dot) / d
    raise ValueError(f"eps_r_dot_mode must be one of {EPS_R_DOT_MODES}, got {mode!r}")


def pointing_error_cosine(u_r: Vec3, m_hat: Vec3, theta_d: float = 0.0) -> float:
    """3D pointing error of the coil, cosine law.

    .. math:: \\epsilon_\\theta = \\cos\\theta_d - \\vec u_r\\cdot\\hat m_c

    seed 000 eq (36).  For :math:`\\theta_d = 0` it is :math:`1-\\cos\\psi \\approx \\psi^2/2`
    (quadratic in the pointing angle :math:`\\psi`, SEED-NOTES fact 2).

    Parameters
    ----------
    u_r : Vec3
        Unit line of sight chaser -> target.
    m_hat : Vec3
        Unit coil axis (magnetic moment direction), same frame.
    theta_d : float
        Desired angle between m_hat and u_r [rad].

    Returns
    -------
    float
        :math:`\\epsilon_\\theta` [-].
    """
    return cos(theta_d) - dot(u_r, m_hat)


def pointing_error_rate_cosine(u_r: Vec3, u_r_dot: Vec3, m_hat: Vec3, omega_c: Vec3) -> float:
    """Rate of the cosine pointing error (exact derivative of eq 36).

    .. math::
        \\dot\\epsilon_\\theta = -(\\vec\\omega_c\\times\\hat m_c)\\cdot\\vec u_r
        - \\Big(\\frac{\\dot{\\vec r}}{|\\vec r|}
        - \\frac{(\\vec r\\cdot\\dot{\\vec r})}{|\\vec r|^3}\\vec r\\Big)\\cdot\\hat m_c

    seed 000 eq (38); the bracket is :math:`\\dot{\\vec u}_r`.

    Parameters
    ----------
    u_r, u_r_dot : Vec3
        Unit line of sight and its time derivative [1/s], inertial frame N.
    m_hat : Vec3
        Unit coil axis in N.
    omega_c : Vec3
        Chaser inertial angular velocity in N components [rad/s].

    Returns
    -------
    float
        :math:`\\dot\\epsilon_\\theta` [1/s].
    """
    return -dot(cross(omega_c, m_hat), u_r) - dot(u_r_dot, m_hat)


def _wrap_pi(angle: float) -> float:
    """Wrap to [-pi, pi)."""
    return (angle + pi) % (2.0 * pi) - pi


def pointing_error_linear2d(u_r: Vec3, m_hat: Vec3, theta_d: float = 0.0) -> float:
    """Planar (about z of N) linear pointing error.

    .. math:: \\epsilon_\\theta = \\theta_r - \\theta_c - \\theta_d, \\quad
        \\theta_r = \\operatorname{atan2}(u_{r,y}, u_{r,x}),\\;
        \\theta_c = \\operatorname{atan2}(\\hat m_{c,y}, \\hat m_{c,x})

    seed 000 eq (52) (there with :math:`\\theta_d = 0`), wrapped to [-pi, pi): the signed angle
    from the coil axis to the line of sight about +z of N, minus the desired one.  Vectors are
    projected on the (x, y) plane of N.

    Parameters
    ----------
    u_r, m_hat : Vec3
        Line of sight and coil axis in N (their (x, y) projections must not vanish).
    theta_d : float
        Desired signed angle from m_hat to u_r about +z [rad].

    Returns
    -------
    float
        :math:`\\epsilon_\\theta` [rad].
    """
    if u_r[0] == 0.0 and u_r[1] == 0.0:
        raise ValueError("pointing_law 'linear2d' needs a line of sight off the z axis of N, "
                         f"got u_r = {u_r}")
    if m_hat[0] == 0.0 and m_hat[1] == 0.0:
        raise ValueError("pointing_law 'linear2d' needs a coil axis off the z axis of N, "
                         f"got m_hat = {m_hat}")
    return _wrap_pi(atan2(u_r[1], u_r[0]) - atan2(m_hat[1], m_hat[0]) - theta_d)


def pointing_error_rate_linear2d(r: Vec3, r_dot: Vec3, m_hat: Vec3, m_hat_dot: Vec3) -> float:
    """Exact time derivative of the planar pointing error of eq (52).

    .. math:: \\dot\\epsilon_\\theta = \\dot\\theta_r - \\dot\\theta_c, \\quad
        \\dot\\theta_a = \\frac{a_x\\dot a_y - a_y\\dot a_x}{a_x^2 + a_y^2}

    (derivative of atan2; for planar motion :math:`\\dot\\theta_c = \\omega_{c,z}`).

    Parameters
    ----------
    r, r_dot : Vec3
        Relative position [m] and velocity [m/s] in N.
    m_hat, m_hat_dot : Vec3
        Unit coil axis in N and its derivative :math:`\\vec\\omega_c\\times\\hat m_c` [1/s].

    Returns
    -------
    float
        :math:`\\dot\\epsilon_\\theta` [rad/s].
    """
    theta_r_dot = (r[0] * r_dot[1] - r[1] * r_dot[0]) / (r[0] * r[0] + r[1] * r[1])
    theta_c_dot = ((m_hat[0] * m_hat_dot[1] - m_hat[1] * m_hat_dot[0])
                   / (m_hat[0] * m_hat[0] + m_hat[1] * m_hat[1]))
    return theta_r_dot - theta_c_dot


def pointing_error_vector(u_r: Vec3, m_hat: Vec3) -> Vec3:
    """3D vector pointing error, the generalisation of eq (52).

    .. math:: \\vec e = \\hat m_c \\times \\vec u_r, \\qquad |\\vec e| = \\sin\\psi

    Direction: the rotation axis that turns m_hat onto u_r.  For planar motion about z,
    :math:`\\vec e = \\sin(\\theta_r - \\theta_c)\\,\\vec k`, i.e. eq (52) to first order.
    Not in seed 000; introduced after SEED-NOTES fact 4 (eq 36 is quadratic in psi and leaves
    the conical mode of the error undamped).

    Parameters
    ----------
    u_r, m_hat : Vec3
        Unit line of sight and unit coil axis, same frame.

    Returns
    -------
    Vec3
        :math:`\\vec e` [-], same frame.
    """
    return cross(m_hat, u_r)


def pointing_error_rate_vector(u_r: Vec3, u_r_dot: Vec3, m_hat: Vec3, omega_c: Vec3) -> Vec3:
    """Exact inertial time derivative of the vector pointing error.

    .. math:: \\dot{\\vec e} = (\\vec\\omega_c\\times\\hat m_c)\\times\\vec u_r
        + \\hat m_c\\times\\dot{\\vec u}_r

    Parameters
    ----------
    u_r, u_r_dot : Vec3
        Unit line of sight and its derivative [1/s], N frame.
    m_hat : Vec3
        Unit coil axis in N.
    omega_c : Vec3
        Chaser inertial angular velocity in N [rad/s].

    Returns
    -------
    Vec3
        :math:`\\dot{\\vec e}` [1/s] in N.
    """
    return add(cross(cross(omega_c, m_hat), u_r), cross(m_hat, u_r_dot))


def desired_coil_axis(u_r: Vec3, u_r_dot: Vec3, r_c: Vec3, v_c: Vec3,
                      theta_d: float) -> tuple[Vec3, Vec3]:
    """Desired coil axis at the angle theta_d from the line of sight, and its rate.

    .. math::
        \\hat m_d = \\cos\\theta_d\\,\\vec u_r + \\sin\\theta_d\\,\\hat p, \\quad
        \\hat p = \\frac{\\vec h\\times\\vec u_r}{|\\vec h\\times\\vec u_r|}, \\quad
        \\vec h = \\vec r_c\\times\\vec v_c, \\\\
        \\dot{\\hat m}_d = \\cos\\theta_d\\,\\dot{\\vec u}_r + \\sin\\theta_d\\,\\dot{\\hat p}, \\quad
        \\dot{\\hat p} = \\frac{\\dot{\\vec q} - (\\hat p\\cdot\\dot{\\vec q})\\hat p}{|\\vec q|}, \\quad
        \\vec q = \\vec h\\times\\vec u_r,\\; \\dot{\\vec q} = \\vec h\\times\\dot{\\vec u}_r

    The desired angle of eq (36) fixes the coil axis only up to a turn about u_r; this picks the
    direction of the cone in the chaser's orbital plane (``p`` perpendicular to the orbit normal
    ``h`` and to u_r: for an along-track line of sight, -radial), so the vector law points the
    coil at a direction and holds all of its attitude but the turn about the coil axis, as at
    theta_d = 0 (where ``m_d = u_r``).  theta_d = pi/2 is the configuration perpendicular of seed
    000 sec. IV.A.1.  Not in seed 000.  ``h`` is taken constant in the rate (it moves only with the
    thrust and the perturbations of the chaser's orbit, orders of magnitude slower than u_r).

    Parameters
    ----------
    u_r, u_r_dot : Vec3
        Unit line of sight and its rate [1/s], N.
    r_c, v_c : Vec3
        Chaser position [m] and velocity [m/s], N (their cross product: the orbit normal).
    theta_d : float
        Desired angle between coil axis and line of sight [rad], 0 <= theta_d <= pi/2.

    Returns
    -------
    (Vec3, Vec3)
        ``(m_d, m_d_dot)``: unit desired axis [-] and its rate [1/s], N.

    Raises
    ------
    ValueError
        If the line of sight is along the chaser's orbit normal (no such plane).
    """
    h = cross(r_c, v_c)
    q = cross(h, u_r)
    qn = norm(q)
    if qn == 0.0:
        raise ValueError("pointing_law 'vector' with desired_angle_rad != 0 needs a line of sight "
                         f"off the chaser's orbit normal, got u_r = {u_r}")
    inv_q = 1.0 / qn
    p = scale(inv_q, q)
    q_dot = cross(h, u_r_dot)
    p_dot = scale(inv_q, sub(q_dot, scale(dot(p, q_dot), p)))
    c, sd = cos(theta_d), sin(theta_d)
    return add(scale(c, u_r), scale(sd, p)), add(scale(c, u_r_dot), scale(sd, p_dot))


def pointing_angle(u_r: Vec3, m_hat: Vec3) -> float:
    """Angle psi between coil axis and line of sight, atan2(|m x u|, m . u), in [0, pi] [rad]."""
    return atan2(norm(cross(m_hat, u_r)), dot(m_hat, u_r))


def relative_attitude_angle(q_CN: Quat, q_TN: Quat) -> float:
    """Relative attitude angle of the target w.r.t. the chaser.

    .. math:: q_{TC} = q_{CN}^* \\otimes q_{TN}, \\qquad
        \\epsilon_a = 2\\operatorname{atan2}(|\\vec q_{TC}|, |q_{TC,0}|) \\in [0, \\pi]

    The 3D magnitude of the relative attitude of seed 000 eq (53) (planar case:
    :math:`|\\theta_t - \\theta_c|` wrapped to [0, pi]); its rate is eq (17).

    Parameters
    ----------
    q_CN, q_TN : Quat
        Unit attitude quaternions of chaser and target (scalar first).

    Returns
    -------
    float
        :math:`\\epsilon_a` [rad].
    """
    w, x, y, z = quat_mul(quat_conj(q_CN), q_TN)
    return 2.0 * atan2(sqrt(x * x + y * y + z * z), abs(w))


def force_mc1(mass_kg: float, d: float, eps_r: float, eps_r_dot: float,
              r_m1: float, r_m2: float, u_r: Vec3) -> Vec3:
    """Distance-keeping maneuver (force on the chaser).

    .. math:: \\vec F_{mc1} = m_c d\\,(R_{m1}\\epsilon_r + R_{m2}\\dot\\epsilon_r)\\,\\vec u_r,
        \\quad R_{m1} = 1/\\tau_{m1}^2,\\; R_{m2} = 1/\\tau_{m2}

    seed 000 eq (39) (gains R_m of eq 44).

    Parameters
    ----------
    mass_kg : float
        Chaser mass m_c [kg].
    d : float
        Desired distance [m].
    eps_r, eps_r_dot : float
        Distance error [-] and its rate [1/s].
    r_m1, r_m2 : float
        Gains [1/s^2], [1/s].
    u_r : Vec3
        Unit line of sight (frame of the result).

    Returns
    -------
    Vec3
        Force [N], parallel to u_r.
    """
    return scale(mass_kg * d * (r_m1 * eps_r + r_m2 * eps_r_dot), u_r)


def force_mc2(mass_kg: float, d: float, r_m3: float, omega_c: Vec3, u_r: Vec3) -> Vec3:
    """Maneuver against the chaser's inertial rotation.

    .. math:: \\vec F_{mc2} = m_c d\\,R_{m3}\\,(\\vec\\omega_c\\times\\vec u_r),
        \\quad R_{m3} = 1/\\tau_{m3}

    seed 000 eq (40); :math:`\\vec\\omega_c` is the chaser inertial rate in N components.

    Parameters
    ----------
    mass_kg, d : float
        Chaser mass [kg] and desired distance [m].
    r_m3 : float
        Gain [1/s].
    omega_c, u_r : Vec3
        Chaser inertial rate [rad/s] and unit line of sight, both in N.

    Returns
    -------
    Vec3
        Force [N] in N, perpendicular to u_r.
    """
    return scale(mass_kg * d * r_m3, cross(omega_c, u_r))


def torque_mc1(inertia_C: Mat3, r_m4: float, r_m5: float, p_C: Vec3, d_C: Vec3) -> Vec3:
    """Pointing maneuver (torque on the chaser) in body axes.

    .. math:: \\vec T_{mc1} = \\mathbf I_c\\,(R_{m4}\\,\\vec p + R_{m5}\\,\\vec q),
        \\quad R_{m4} = 1/\\tau_{m4}^2,\\; R_{m5} = 1/\\tau_{m5}

    seed 000 eq (41) with :math:`\\vec p = \\epsilon_\\theta\\,\\vec a`,
    :math:`\\vec q = \\dot\\epsilon_\\theta\\,\\vec a` for the scalar laws (axis
    :math:`\\vec a = \\hat m_c\\times\\vec u_r` for eq 36, :math:`\\vec k` for eq 52) and
    :math:`\\vec p = \\vec e`, :math:`\\vec q = \\dot{\\vec e}` for the vector law.

    Parameters
    ----------
    inertia_C : Mat3
        Chaser inertia in C axes [kg m^2].
    r_m4, r_m5 : float
        Gains [1/s^2], [1/s].
    p_C, d_C : Vec3
        Proportional [-] and derivative [1/s] error vectors in C axes.

    Returns
    -------
    Vec3
        Torque [N m] in C axes.
    """
    return mat_vec(inertia_C, (r_m4 * p_C[0] + r_m5 * d_C[0],
                               r_m4 * p_C[1] + r_m5 * d_C[1],
                               r_m4 * p_C[2] + r_m5 * d_C[2]))


def draw_chi(rng: random.Random, chi_cm: float) -> float:
    """One inaccuracy draw.

    .. math:: \\chi = \\sqrt 3\\,(2\\,\\mathrm{RND} - 1)\\,\\chi_{cm}

    seed 000 eq (46): uniform on :math:`[-\\sqrt3\\chi_{cm}, \\sqrt3\\chi_{cm}]`, so mean 0 and
    RMS :math:`\\chi_{cm}` (eq 45).  RND is ``rng.random()``; evaluated as
    :math:`(\\sqrt 3\\chi_{cm})(2\\,\\mathrm{RND} - 1)` (the controller's bits).

    Parameters
    ----------
    rng : random.Random
        The controller's generator.
    chi_cm : float
        RMS inaccuracy [-].

    Returns
    -------
    float
        :math:`\\chi` [-].
    """
    return _SQRT3 * chi_cm * (2.0 * rng.random() - 1.0)


# --------------------------------------------------------------------------------------------
# one evaluation of the control variables
# --------------------------------------------------------------------------------------------

class GuidanceErrors(NamedTuple):
    """Control variables of one sensed state (eqs 34-38, 17, 52).

    ``p_C`` / ``d_C`` are the proportional / derivative error vectors of the torque law in chaser
    body axes (see :func:`torque_mc1`).
    """

    r_norm: float            #: |r| [m]
    u_r_N: Vec3              #: unit line of sight chaser -> target, N
    omega_c_N: Vec3          #: chaser inertial rate in N [rad/s]
    eps_r: float             #: eq 35 [-]
    eps_r_dot: float         #: eq 37 (selected reading) [1/s]
    eps_theta: float         #: pointing error of the selected law [-] or [rad]
    eps_theta_dot: float     #: its rate [1/s]
    pointing_angle: float    #: psi = angle(m_hat, u_r) [rad]
    eps_a: float             #: relative attitude angle [rad]
    eps_a_dot_N: Vec3        #: eq 17, omega_t - omega_c in N [rad/s]
    omega_c: float           #: eq 34, |omega_c| [rad/s]
    p_C: Vec3                #: torque proportional vector, C axes
    d_C: Vec3                #: torque derivative vector, C axes


def guidance_errors(s: Sensed, coil_axis_C: Vec3, d: float, theta_d: float = 0.0,
                    pointing_law: str = "cosine",
                    eps_r_dot_mode: str = "derivative") -> GuidanceErrors:
    """All control variables of seed 000 eq (34) for one sensed state.

    .. math:: \\vec r = \\vec r_t - \\vec r_c,\\; \\vec u_r = \\vec r/|\\vec r|,\\;
        \\dot{\\vec u}_r = (\\dot{\\vec r} - (\\vec u_r\\cdot\\dot{\\vec r})\\vec u_r)/|\\vec r|,
        \\; \\hat m_c = \\mathbf C_{NC}\\,\\hat a_C,\\;
        \\dot{\\vec\\epsilon}_a = \\vec\\omega_t - \\vec\\omega_c

    seed 000 eqs (16), (17), (34)-(38), (52).  ``pointing_law``:

    * ``"cosine"``: eq (36)/(38), torque axis :math:`\\hat m_c\\times\\vec u_r` (eq 41);
    * ``"linear2d"``: eq (52) about +z of N and its exact rate, torque axis :math:`\\vec k`;
      then :math:`\\mathbf I_c^{-1}\\vec T = (\\epsilon_\\theta R_{m4} +
      \\dot\\epsilon_\\theta R_{m5})\\vec k` as in eq (57);
    * ``"vector"``: :math:`\\vec e = \\hat m_c\\times\\vec u_r`, :math:`\\dot{\\vec e}`;
      scalar outputs ``eps_theta = |e| = sin psi`` and ``eps_theta_dot = d|e|/dt``; with
      ``0 < theta_d <= pi/2`` the same law toward :math:`\\hat m_d` of :func:`desired_coil_axis`
      instead of u_r: :math:`\\vec e = \\hat m_c\\times\\hat m_d`, ``eps_theta`` = sin of the
      angle between them.

    Parameters
    ----------
    s : Sensed
        Sensed state at one communication point.
    coil_axis_C : Vec3
        Unit coil axis in chaser body axes.
    d : float
        Desired distance [m].
    theta_d : float
        Desired angle [rad] (vector law: 0, or a cone half-angle up to pi/2).
    pointing_law : {"cosine", "linear2d", "vector"}
    eps_r_dot_mode : {"derivative", "literal"}

    Returns
    -------
    GuidanceErrors
    """
    # The C mirror (csrc/_ccontroller.c, guidance_errors) performs these operations in this order.
    r_t, v_t, r_c, v_c, q_CN, omega_CN_C, q_TN, omega_TN_T = s
    r = sub(r_t, r_c)                                 # relative position, target w.r.t. chaser
    r_dot = sub(v_t, v_c)
    r_norm = norm(r)
    if r_norm == 0.0:
        raise ValueError("sensed relative position r_TN_N - r_CN_N must be non-zero, got 0 m")
    inv_r = 1.0 / r_norm
    u_r = scale(inv_r, r)
    u_r_dot = scale(inv_r, sub(r_dot, scale(dot(u_r, r_dot), u_r)))
    m_hat = quat_rotate(q_CN, coil_axis_C)            # coil axis in N
    omega_c = quat_rotate(q_CN, omega_CN_C)           # chaser inertial rate in N
    omega_t = quat_rotate(q_TN, omega_TN_T)           # target inertial rate in N
    q_NC = quat_conj(q_CN)                            # quat_rotate(q_NC, .): N -> C components

    eps_r = distance_error(r_norm, d)                                       # eq 35
    eps_r_dot = distance_error_rate(u_r, r_dot, d, eps_r_dot_mode)          # eq 37
    if pointing_law == "cosine":
        eps_theta = pointing_error_cosine(u_r, m_hat, theta_d)             # eq 36
        eps_theta_dot = pointing_error_rate_cosine(u_r, u_r_dot, m_hat, omega_c)   # eq 38
        axis_C = quat_rotate(q_NC, pointing_error_vector(u_r, m_hat))      # m_hat x u_r, eq 41
        p_C = scale(eps_theta, axis_C)
        d_C = scale(eps_theta_dot, axis_C)
    elif pointing_law == "linear2d":
        eps_theta = pointing_error_linear2d(u_r, m_hat, theta_d)           # eq 52
        eps_theta_dot = pointing_error_rate_linear2d(r, r_dot, m_hat, cross(omega_c, m_hat))
        k_C = quat_rotate(q_NC, _Z_N)                                      # eq 57 axis
        p_C = scale(eps_theta, k_C)
        d_C = scale(eps_theta_dot, k_C)
    elif pointing_law == "vector":
        # the axis the coil is pointed at: the line of sight (theta_d = 0), else m_d at theta_d
        if theta_d == 0.0:
            m_d, m_d_dot = u_r, u_r_dot
        elif 0.0 < theta_d <= 0.5 * pi:
            m_d, m_d_dot = desired_coil_axis(u_r, u_r_dot, r_c, v_c, theta_d)
        else:
            raise ValueError("desired_angle_rad must be in [0, pi/2] rad with pointing_law "
                             f"'vector' (a cone half-angle), got {theta_d}")
        e = pointing_error_vector(m_d, m_hat)                              # m_hat x m_d
        e_dot = pointing_error_rate_vector(m_d, m_d_dot, m_hat, omega_c)
        eps_theta = norm(e)                                                # |e| = sin angle(m_hat, m_d)
        eps_theta_dot = dot(e, e_dot) / eps_theta if eps_theta > 0.0 else 0.0   # d|e|/dt
        p_C = quat_rotate(q_NC, e)
        d_C = quat_rotate(q_NC, e_dot)
    else:
        raise ValueError(f"pointing_law must be one of {POINTING_LAWS}, got {pointing_law!r}")
    return _tuple_new(GuidanceErrors, (
        r_norm, u_r, omega_c, eps_r, eps_r_dot, eps_theta, eps_theta_dot,
        pointing_angle(u_r, m_hat), relative_attitude_angle(q_CN, q_TN),
        sub(omega_t, omega_c), norm(omega_c), p_C, d_C))


def nominal_gains(tau_m: Sequence[float]) -> tuple[float, float, float, float, float]:
    """Gains of seed 000 eq (44): R_m1 = 1/tau_m1^2, R_m2 = 1/tau_m2, R_m3 = 1/tau_m3,
    R_m4 = 1/tau_m4^2, R_m5 = 1/tau_m5 (an infinite tau gives a zero gain)."""
    t1, t2, t3, t4, t5 = tau_m
    return (1.0 / (t1 * t1), 1.0 / t2, 1.0 / t3, 1.0 / (t4 * t4), 1.0 / t5)


def maneuvers(err: GuidanceErrors, gains: Sequence[float], mass_kg: float, d: float,
              inertia_C: Mat3) -> tuple[Vec3, Vec3, Vec3]:
    """The three maneuvers of seed 000 eqs (39)-(41) for gains R_m1..R_m5.

    Parameters
    ----------
    err : GuidanceErrors
        Output of :func:`guidance_errors`.
    gains : sequence of 5 floats
        R_m1 [1/s^2], R_m2 [1/s], R_m3 [1/s], R_m4 [1/s^2], R_m5 [1/s] (eq 44).
    mass_kg, d : float
        Chaser mass [kg], desired distance [m].
    inertia_C : Mat3
        Chaser inertia in C axes [kg m^2].

    Returns
    -------
    (Vec3, Vec3, Vec3)
        F_mc1 [N] in N, F_mc2 [N] in N, T_mc1 [N m] in C axes.
    """
    r1, r2, r3, r4, r5 = gains
    return (force_mc1(mass_kg, d, err.eps_r, err.eps_r_dot, r1, r2, err.u_r_N),
            force_mc2(mass_kg, d, r3, err.omega_c_N, err.u_r_N),
            torque_mc1(inertia_C, r4, r5, err.p_C, err.d_C))


def inaccurate_gains(gains: Sequence[float], chi: Sequence[float]
                     ) -> tuple[float, float, float, float, float]:
    """The issued gains of seed 000 eq (44): :math:`R_{mi}(1 + \\chi_i)`, i = 1..5.

    Parameters
    ----------
    gains : sequence of 5 floats
        Nominal gains R_m1..R_m5 (:func:`nominal_gains`).
    chi : sequence of 5 floats
        This sample's draws of eq (46).

    Returns
    -------
    tuple of 5 floats
    """
    return (gains[0] * (1.0 + chi[0]), gains[1] * (1.0 + chi[1]), gains[2] * (1.0 + chi[2]),
            gains[3] * (1.0 + chi[3]), gains[4] * (1.0 + chi[4]))


def inaccurate_maneuvers(nominal: tuple[Vec3, Vec3, Vec3], chi: Sequence[float]
                         ) -> tuple[Vec3, Vec3, Vec3]:
    """The issued maneuvers of seed 000 eq (47): :math:`(1 + \\chi_i)` on F_mc1, F_mc2, T_mc1.

    Parameters
    ----------
    nominal : (Vec3, Vec3, Vec3)
        F_mc1, F_mc2, T_mc1 of :func:`maneuvers` with the nominal gains.
    chi : sequence of >= 3 floats
        This sample's draws of eq (46); the first three are used.

    Returns
    -------
    (Vec3, Vec3, Vec3)
    """
    f1, f2, tq = nominal
    return scale(1.0 + chi[0], f1), scale(1.0 + chi[1], f2), scale(1.0 + chi[2], tq)


def delta_v(pieces: Sequence[tuple[float, Sequence[float]]], mass_kg: float,
            d_th_m: float) -> tuple[float, float]:
    """Delta-V of seed 000 eq (42) over the executed maneuvers of one interval.

    .. math:: \\Delta V = \\int \\frac{|\\vec F_{mc1}| + |\\vec F_{mc2}|}{m_c}\\,dt
        + \\int \\frac{|\\vec T_{mc1}|}{d_{th}\\,m_c}\\,dt

    (as printed), and the same with :math:`|\\vec F_{mc1} + \\vec F_{mc2}|` in place of the
    sum of the two force norms (the thrusters execute the total force).  The integrals are exact
    over piecewise-constant maneuvers.

    Parameters
    ----------
    pieces : sequence of (duration [s], 9 floats)
        The executed signal as :meth:`DelayLine.pieces` returns it: F_mc1 [N], F_mc2 [N],
        T_mc1 [N m] held for each duration.
    mass_kg : float
        Chaser mass m_c [kg].
    d_th_m : float
        Thruster lever arm d_th [m].

    Returns
    -------
    (float, float)
        Delta-V as printed and with the combined force [m/s].
    """
    f1 = f2 = f12 = tq = 0.0
    for dur, v in pieces:
        force1, force2 = v[0:3], v[3:6]
        f1 += dur * norm(force1)
        f2 += dur * norm(force2)
        f12 += dur * norm(add(force1, force2))
        tq += dur * norm(v[6:9])
    inv_m = 1.0 / mass_kg
    dv_torque = tq * inv_m / d_th_m
    return (f1 + f2) * inv_m + dv_torque, f12 * inv_m + dv_torque


# --------------------------------------------------------------------------------------------
# zero-order hold + pure delay
# --------------------------------------------------------------------------------------------

def hold_average(pieces: Sequence[tuple[float, Sequence[float]]], duration: float,
                 width: int = COMMAND_WIDTH) -> tuple[float, ...]:
    """Average over an interval of ``duration`` [s] of a signal given as constant pieces.

    .. math:: \\bar y = \\frac{1}{T}\\sum_k \\Delta t_k\\,\\vec y_k

    (the zero part of the signal contributes nothing).  ``pieces`` as :meth:`DelayLine.pieces`.
    """
    acc = [0.0] * width
    for dur, val in pieces:
        acc = [a + dur * v for a, v in zip(acc, val)]
    inv = 1.0 / duration
    return tuple([a * inv for a in acc])


class DelayLine:
    """Zero-order-held command samples seen through a pure delay, with exact interval averages.

    Sample ``k`` pushed at ``t_k`` holds from ``t_k`` until the next sample (the last one holds
    indefinitely).  The actuator signal is ``y(t) = u(t - delay_s)``, zero before the first
    sample reaches it (``t < t_first + delay_s``).  :meth:`average` returns

    .. math:: \\bar y = \\frac{1}{t_1 - t_0}\\int_{t_0}^{t_1} u(t - \\tau)\\,dt

    exactly (the impulse over the interval is preserved), seed 000 eq (47).  ``delay_s`` is any
    value >= 0, not tied to the sample step.  :meth:`release` forgets what no query starting at
    or after a time can need, so memory stays bounded by about ``delay_s / h + 2`` samples.
    The compiled controller (csrc/_ccontroller.c) holds its own copy of this line with the same
    operations and the same :meth:`get_state` format.

    Parameters
    ----------
    delay_s : float
        Pure delay tau [s], >= 0.
    width : int
        Number of components of each command sample.
    """

    __slots__ = ("delay_s", "width", "_times", "_values", "_t_first", "_horizon")

    def __init__(self, delay_s: float, width: int = COMMAND_WIDTH):
        if not (isinstance(delay_s, (int, float)) and isfinite(delay_s) and delay_s >= 0.0):
            raise ValueError(f"delay_s must be >= 0 s and finite, got {delay_s!r}")
        if not (isinstance(width, int) and width >= 1):
            raise ValueError(f"width must be an integer >= 1, got {width!r}")
        self.delay_s = float(delay_s)
        self.width = width
        self._times: list[float] = []
        self._values: list[tuple[float, ...]] = []
        self._t_first: float | None = None
        self._horizon: float | None = None

    def __len__(self) -> int:
        return len(self._times)

    def push(self, t: float, command: Sequence[float]) -> None:
        """Add the sample taken at ``t`` [s]; times must increase strictly."""
        if len(command) != self.width:
            raise ValueError(f"command must have {self.width} components, got {len(command)}")
        if self._times and not t > self._times[-1]:
            raise ValueError(f"sample time t must be > {self._times[-1]} s (last sample), got {t}")
        if self._t_first is None:
            self._t_first = float(t)
        self._times.append(float(t))
        self._values.append(tuple(map(float, command)))

    def pieces(self, t0: float, t1: float) -> list[tuple[float, tuple[float, ...]]]:
        """The delayed signal on [t0, t1] as ``(duration [s], value)`` pieces of constant value.

        Pieces where the signal is zero (before the first delayed sample) are left out; the
        durations of all pieces plus the zero part sum to ``t1 - t0``.
        """
        if not t1 >= t0:
            raise ValueError(f"interval end t1 must be >= t0 = {t0} s, got {t1}")
        if self._horizon is not None and t0 < self._horizon - 1e-9 * max(1.0, abs(t0)):
            raise ValueError(f"interval start t0 must be >= {self._horizon} s (released), got {t0}")
        out: list[tuple[float, tuple[float, ...]]] = []
        times = self._times
        n = len(times)
        if n == 0:
            return out
        s0 = t0 - self.delay_s
        s1 = t1 - self.delay_s
        for k in range(n):
            a = times[k]
            if a >= s1:
                break
            b = times[k + 1] if k + 1 < n else s1
            lo = a if a > s0 else s0
            hi = b if b < s1 else s1
            if hi > lo:
                out.append((hi - lo, self._values[k]))
        return out

    def average(self, t0: float, t1: float) -> tuple[float, ...]:
        """Average of the delayed held signal over [t0, t1] (its value at t0 if t1 == t0)."""
        if t1 == t0:
            t1 = t0 + 1e-12 * max(1.0, abs(t0))
        return hold_average(self.pieces(t0, t1), t1 - t0, self.width)

    def release(self, t: float) -> None:
        """Forget samples that no query starting at or after ``t`` [s] can need."""
        s = t - self.delay_s
        times = self._times
        drop = 0
        while drop + 1 < len(times) and times[drop + 1] <= s:
            drop += 1
        if drop:
            del times[:drop]
            del self._values[:drop]
        if self._horizon is None or t > self._horizon:
            self._horizon = float(t)

    def get_state(self) -> tuple:
        """Plain-data snapshot: ``(delay_s, width, t_first, horizon, ((t, values), ...))``."""
        return (self.delay_s, self.width, self._t_first, self._horizon,
                tuple((t, v) for t, v in zip(self._times, self._values)))

    def set_state(self, state: Sequence) -> None:
        """Restore a snapshot of :meth:`get_state` (lists accepted for tuples, e.g. from JSON)."""
        try:
            delay_s, width, t_first, horizon, samples = state
        except (TypeError, ValueError):
            raise ValueError("DelayLine state must be (delay_s, width, t_first, horizon, samples)")
        if float(delay_s) != self.delay_s or int(width) != self.width:
            raise ValueError(f"DelayLine state is for delay_s={delay_s}, width={width}; this line "
                             f"has delay_s={self.delay_s}, width={self.width}")
        times = [float(t) for t, _ in samples]
        values = [tuple(float(x) for x in v) for _, v in samples]
        if any(len(v) != self.width for v in values):
            raise ValueError(f"DelayLine state samples must have {self.width} components")
        if any(b <= a for a, b in zip(times, times[1:])):
            raise ValueError("DelayLine state sample times must increase strictly")
        self._times, self._values = times, values
        self._t_first = None if t_first is None else float(t_first)
        self._horizon = None if horizon is None else float(horizon)


# --------------------------------------------------------------------------------------------
# the controller
# --------------------------------------------------------------------------------------------

def _is_real(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


@dataclass(frozen=True)
class ControllerParams:
    """Parameters of :class:`Controller` (validated by :meth:`validate`).

    Attributes
    ----------
    tau_m1, tau_m2, tau_m3, tau_m4, tau_m5 : float
        Characteristic times of eqs (39)-(41) [s], in (0, inf]; ``inf`` switches a term off.
    mass_kg : float
        Chaser mass m_c [kg] (eqs 39, 40, 42).
    inertia_C : Mat3
        Chaser inertia in C axes [kg m^2], symmetric positive definite (eq 41).
    coil_axis_C : Vec3
        Coil axis (magnetic moment direction) in C axes, non-zero; normalised here.
    desired_distance_m : float
        d [m], > 0 (eq 35).
    desired_angle_rad : float
        theta_d [rad] in [-pi, pi] (eq 36; signed for 'linear2d'; in [0, pi/2] for 'vector', where
        theta_d != 0 points the coil at :func:`desired_coil_axis`, in the chaser's orbital plane;
        pi/2 is the configuration perpendicular of seed 000 IV.A.1).
    pointing_law : str
        'cosine' (eq 36/38/41), 'linear2d' (eq 52/57) or 'vector'.
    eps_r_dot_mode : str
        'derivative' (default, exact derivative of eq 35) or 'literal' (eq 37 as printed).
    delay_s : float
        Pure delay tau of the executed maneuvers [s], >= 0 (eq 47).
    chi_cm : float
        RMS inaccuracy of eq (45), in [0, 1/sqrt(3)] so that 1 + chi >= 0.
    inaccuracy_mode : str
        'gains' (eq 44: (1+chi_i) on each R_mi, five draws per sample, default) or
        'maneuvers' (eq 47: (1+chi_i) on F_mc1, F_mc2, T_mc1: the first three of the five draws).
    d_th_m : float
        Thruster lever arm d_th of eq (42) [m], > 0.
    seed : int
        Seed of the controller's ``random.Random``.
    """

    tau_m1: float = 20.0
    tau_m2: float = 2000.0
    tau_m3: float = 700.0
    tau_m4: float = 2.0
    tau_m5: float = 1e-4
    mass_kg: float = 1402.0
    inertia_C: Mat3 = ((2128.0, 0.0, 0.0), (0.0, 2128.0, 0.0), (0.0, 0.0, 1631.0))
    coil_axis_C: Vec3 = (0.0, 0.0, 1.0)
    desired_distance_m: float = 10.0
    desired_angle_rad: float = 0.0
    pointing_law: str = "cosine"
    eps_r_dot_mode: str = "derivative"
    delay_s: float = 0.0
    chi_cm: float = 0.0
    inaccuracy_mode: str = "gains"
    d_th_m: float = 1.65
    seed: int = 0

    def validate(self) -> None:
        """Raise ``ValueError`` naming the first bad parameter, its range and its value."""
        for name in ("tau_m1", "tau_m2", "tau_m3", "tau_m4", "tau_m5"):
            v = getattr(self, name)
            if not (_is_real(v) and v > 0.0):  # NaN fails too; +inf allowed (term off)
                raise ValueError(f"{name} must be > 0 s (inf allowed), got {v!r}")
        for name, unit in (("mass_kg", "kg"), ("desired_distance_m", "m"), ("d_th_m", "m")):
            v = getattr(self, name)
            if not (_is_real(v) and isfinite(v) and v > 0.0):
                raise ValueError(f"{name} must be > 0 {unit} and finite, got {v!r}")
        v = self.delay_s
        if not (_is_real(v) and isfinite(v) and v >= 0.0):
            raise ValueError(f"delay_s must be >= 0 s and finite, got {v!r}")
        v = self.chi_cm
        if not (_is_real(v) and 0.0 <= v <= 1.0 / _SQRT3):
            raise ValueError(f"chi_cm must be in [0, {1.0 / _SQRT3:.6g}], got {v!r}")
        v = self.desired_angle_rad
        if not (_is_real(v) and -pi <= v <= pi):
            raise ValueError(f"desired_angle_rad must be in [-pi, pi] rad, got {v!r}")
        for name, allowed in (("pointing_law", POINTING_LAWS),
                              ("eps_r_dot_mode", EPS_R_DOT_MODES),
                              ("inaccuracy_mode", INACCURACY_MODES)):
            v = getattr(self, name)
            if v not in allowed:
                raise ValueError(f"{name} must be one of {allowed}, got {v!r}")
        if self.pointing_law == "vector" and not (0.0 <= self.desired_angle_rad <= 0.5 * pi):
            raise ValueError("desired_angle_rad must be in [0, pi/2] rad with pointing_law "
                             f"'vector' (a cone half-angle), got {self.desired_angle_rad!r}")
        if not (isinstance(self.seed, int) and not isinstance(self.seed, bool)):
            raise ValueError(f"seed must be an integer, got {self.seed!r}")
        a = self.coil_axis_C
        if not (len(a) == 3 and all(_is_real(x) and isfinite(x) for x in a)
                and (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]) > 0.0):
            raise ValueError(f"coil_axis_C must be a finite non-zero 3-vector, got {a!r}")
        m = self.inertia_C
        if not (len(m) == 3 and all(len(row) == 3 for row in m)
                and all(_is_real(x) and isfinite(x) for row in m for x in row)):
            raise ValueError(f"inertia_C must be a finite 3x3 matrix [kg m^2], got {m!r}")
        scale_m = max(abs(x) for row in m for x in row)
        if any(abs(m[i][j] - m[j][i]) > 1e-9 * scale_m for i in range(3) for j in range(3)):
            raise ValueError(f"inertia_C must be symmetric [kg m^2], got {m!r}")
        minor1 = m[0][0]
        minor2 = m[0][0] * m[1][1] - m[0][1] * m[1][0]
        minor3 = (m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
                  - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
                  + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]))
        if not (minor1 > 0.0 and minor2 > 0.0 and minor3 > 0.0):
            raise ValueError(f"inertia_C must be positive definite [kg m^2], got {m!r}")


class StepOutput(NamedTuple):
    """Result of :meth:`Controller.step` for the interval ``[t, t + h]``.

    ``*_cmd_*``: nominal command computed from the state sensed at ``t`` (exact gains, no
    delay).  ``F_mc1_N``, ``F_mc2_N``, ``T_mc1_C``: executed maneuvers, the average over
    ``[t, t + h]`` of the delayed, held, inaccurate commands (what the chaser must apply during
    this step).  ``dv_*``: Delta-V of eq (42) accumulated over the executed maneuvers up to
    ``t + h``.
    """

    t: float                   #: communication point [s]
    h: float                   #: step [s]
    eps_r: float               #: eq 35 [-]
    eps_r_dot: float           #: eq 37 [1/s]
    eps_theta: float           #: pointing error of the selected law
    eps_theta_dot: float       #: its rate [1/s]
    pointing_angle: float      #: psi [rad]
    eps_a: float               #: relative attitude angle [rad]
    eps_a_dot_norm: float      #: |omega_t - omega_c| [rad/s] (eq 17)
    omega_c: float             #: |omega_c| [rad/s] (eq 34)
    F_mc1_cmd_N: Vec3          #: eq 39 nominal command [N], N
    F_mc2_cmd_N: Vec3          #: eq 40 nominal command [N], N
    T_mc1_cmd_C: Vec3          #: eq 41 nominal command [N m], C
    F_mc1_N: Vec3              #: executed average over [t, t+h] [N], N
    F_mc2_N: Vec3              #: executed average over [t, t+h] [N], N
    T_mc1_C: Vec3              #: executed average over [t, t+h] [N m], C
    chi: tuple[float, float, float, float, float]  #: this sample's five draws of eq 46
    dv_printed: float          #: eq 42 as printed: sum_i int|F_i|/m + int|T|/(d_th m) [m/s]
    dv_combined: float         #: with |F_mc1 + F_mc2| instead of the sum [m/s]


def _output_from_plain(values: Sequence) -> StepOutput:
    out = []
    for v in values:
        out.append(tuple(float(x) for x in v) if isinstance(v, (list, tuple)) else float(v))
    return StepOutput(*out)


class Controller:
    """The sampled PD controller of seed 000 eqs (34)-(47) (what the controller FMU wraps).

    Parameters
    ----------
    params : ControllerParams or mapping
        Validated at construction (``ValueError`` naming the parameter).
    core : {"auto", "compiled", "python"}
        Which implementation runs :meth:`step`: the compiled module ``eddybrake._ccontroller``
        (csrc/_ccontroller.c, the same operations in the same order, tested bit for bit equal
        by tests/test_compiled_controller.py) or this module's Python reference.  ``"auto"``:
        compiled when it can be loaded (see :mod:`eddybrake.compiled`).

    Attributes
    ----------
    core : str
        ``"compiled"`` or ``"python"``: what runs.
    core_reason : str
        Why the Python reference runs (one line for a log), ``""`` when compiled.

    Notes
    -----
    :meth:`step` ``(t, h, sensed)``, at each communication point ``t``:

    1. control variables and nominal maneuvers from the state sensed at ``t`` (eqs 34-41);
    2. five draws of eq (46); the issued command is the nominal one with ``(1+chi_i)`` on each
       gain R_mi (eq 44, ``inaccuracy_mode='gains'``) or on F_mc1, F_mc2, T_mc1 (eq 47,
       ``'maneuvers'``, first three draws);
    3. the issued command enters the delay line, held from ``t`` to the next sample;
    4. the executed maneuver is its average over ``[t, t+h]`` delayed by ``delay_s``; the
       Delta-V integrals of eq (42) are accumulated exactly over the pieces of that interval.

    Communication points must not go back: ``t >= t_prev + h_prev`` (1e-9 relative slack).

    With the compiled core the evolving state (delay line, Delta-V sums, step bookkeeping)
    lives in the compiled object; the random generator stays this object's ``random.Random``
    (the compiled step calls its ``random()`` five times where :meth:`step` draws).  A
    compiled step that returns a nonzero status has changed nothing; the step is then re-run by
    the Python reference, which raises its own ``ValueError``.
    """

    def __init__(self, params: ControllerParams | dict | None = None, core: str = "auto"):
        if params is None:
            params = ControllerParams()
        elif not isinstance(params, ControllerParams):
            names = {f.name for f in fields(ControllerParams)}
            unknown = set(params) - names
            if unknown:
                raise ValueError(f"unknown controller parameter(s) {sorted(unknown)}; "
                                 f"allowed: {sorted(names)}")
            params = ControllerParams(**params)
        params.validate()
        self.params = params
        self._axis_C: Vec3 = unit(params.coil_axis_C)
        self._inertia: Mat3 = tuple(tuple(float(x) for x in row) for row in params.inertia_C)
        self._gains = nominal_gains((params.tau_m1, params.tau_m2, params.tau_m3,
                                     params.tau_m4, params.tau_m5))
        self._rng = random.Random(params.seed)
        # the evolving state of the Python reference (with the compiled core: its copy, loaded
        # from the compiled object by _pull before use and stored back by _push)
        self._delay = DelayLine(params.delay_s, COMMAND_WIDTH)
        self._t_next: float | None = None
        self._n_steps = 0
        self._dv_printed = 0.0
        self._dv_combined = 0.0
        self._last: StepOutput | None = None
        module, self.core_reason = compiled.select("_ccontroller", core)
        self._core = None if module is None else module.Controller(
            self._axis_C, params.desired_distance_m, params.desired_angle_rad,
            POINTING_LAWS.index(params.pointing_law), EPS_R_DOT_MODES.index(params.eps_r_dot_mode),
            params.mass_kg, self._inertia, self._gains, params.chi_cm,
            INACCURACY_MODES.index(params.inaccuracy_mode), params.d_th_m, params.delay_s,
            StepOutput)
        self.core = "python" if self._core is None else "compiled"

    # -- the control evaluation ---------------------------------------------------------

    def evaluate(self, sensed: Sensed) -> tuple[GuidanceErrors, tuple[Vec3, Vec3, Vec3]]:
        """Control variables and nominal maneuvers for ``sensed`` (no state change)."""
        p = self.params
        err = guidance_errors(sensed, self._axis_C, p.desired_distance_m, p.desired_angle_rad,
                              p.pointing_law, p.eps_r_dot_mode)
        return err, maneuvers(err, self._gains, p.mass_kg, p.desired_distance_m, self._inertia)

    def step(self, t: float, h: float, sensed: Sensed, valid: bool = True) -> StepOutput:
        """Sample at ``t`` [s] and return the maneuvers executed during ``[t, t + h]``.

        Parameters
        ----------
        t : float
            Communication point [s] at which ``sensed`` is valid.
        h : float
            Length of the coming communication step [s], > 0 (may vary between calls).
        sensed : Sensed
            The sensed state at ``t``.
        valid : bool
            ``False``: the pose measurement of this sample is invalid (target out of the
            sensor's field of view or range, src/sensor_fmu): :meth:`hold` runs instead and
            ``sensed`` is not read.

        Returns
        -------
        StepOutput
        """
        if not valid:
            return self.hold(t, h)
        core = self._core
        if core is None:
            return self._step_reference(t, h, sensed)
        out = core.step(t, h, sensed, self._rng.random)
        if out is None:   # nonzero status, nothing changed: the reference raises its error
            self._pull()
            try:
                out = self._step_reference(t, h, sensed)
            finally:
                self._push()
        self._last = out
        return out

    def _step_reference(self, t: float, h: float, sensed: Sensed) -> StepOutput:
        """:meth:`step` in Python: the reference the compiled step follows operation for
        operation (csrc/_ccontroller.c, ``controller_step``)."""
        self._check_time(t, h)
        _check_sensed(sensed)
        p = self.params
        d = p.desired_distance_m
        # 1. control variables and nominal maneuvers, eqs 34-41
        err = guidance_errors(sensed, self._axis_C, d, p.desired_angle_rad, p.pointing_law,
                              p.eps_r_dot_mode)
        nominal = maneuvers(err, self._gains, p.mass_kg, d, self._inertia)
        # 2. five draws every sample (eq 46) and the issued command (eq 44 or 47)
        rng, chi_cm = self._rng, p.chi_cm
        chi = (draw_chi(rng, chi_cm), draw_chi(rng, chi_cm), draw_chi(rng, chi_cm),
               draw_chi(rng, chi_cm), draw_chi(rng, chi_cm))
        if chi_cm == 0.0:
            issued = nominal        # chi_i = +-0: 1 + chi_i = 1 exactly, either mode
        elif p.inaccuracy_mode == "gains":
            issued = maneuvers(err, inaccurate_gains(self._gains, chi), p.mass_kg, d,
                               self._inertia)
        else:
            issued = inaccurate_maneuvers(nominal, chi)
        # 3.-4. hold and delay (eq 47): the executed maneuvers over [t, t + h] and eq (42)
        self._delay.push(t, issued[0] + issued[1] + issued[2])
        executed = self._execute(t, h)
        (_, _, _, eps_r, eps_r_dot, eps_theta, eps_theta_dot, psi, eps_a, eps_a_dot_N, omega_c,
         _, _) = err
        f1, f2, tq = nominal
        out = _tuple_new(StepOutput, (
            t, h, eps_r, eps_r_dot, eps_theta, eps_theta_dot, psi, eps_a, norm(eps_a_dot_N),
            omega_c, f1, f2, tq, executed[0:3], executed[3:6], executed[6:9], chi,
            self._dv_printed, self._dv_combined))
        self._last = out
        return out

    def hold(self, t: float, h: float) -> StepOutput:
        """A sample without a valid measurement: no new command, the last one is held.

        Nothing is computed from a sensed state and nothing is drawn (eq 46): no sample enters
        the delay line, whose last sample holds on (its zero-order hold, eq 47), so the executed
        maneuver over ``[t, t + h]`` is the delayed held signal of the last valid sample (zero
        before the first) and the Delta-V of eq (42) goes on accumulating over it.  The error,
        nominal-command and draw fields of the output repeat those of the last output (zeros
        before the first step); ``t``, ``h``, the executed maneuvers and the Delta-V sums are
        this step's.  Same time checks and bookkeeping as :meth:`step`; the compiled core's
        ``hold`` is the C mirror of :meth:`_hold_reference` (tests/test_compiled_controller.py).
        """
        core = self._core
        if core is None:
            executed, dv_printed, dv_combined = self._hold_reference(t, h)
        else:
            held = core.hold(t, h)
            if held is None:   # nonzero status, nothing changed: the reference raises its error
                self._pull()
                try:
                    held = self._hold_reference(t, h)
                finally:
                    self._push()
            executed, dv_printed, dv_combined = held
        last = self._last
        if last is None:
            zero = (0.0, 0.0, 0.0)
            errors = (0.0,) * 8 + (zero, zero, zero)
            chi = (0.0,) * 5
        else:
            errors, chi = tuple(last[2:13]), last.chi
        out = _tuple_new(StepOutput, (t, h) + errors + (
            tuple(executed[0:3]), tuple(executed[3:6]), tuple(executed[6:9]), chi,
            dv_printed, dv_combined))
        self._last = out
        return out

    def _hold_reference(self, t: float, h: float) -> tuple[tuple[float, ...], float, float]:
        """:meth:`hold` in Python: (executed 9 floats, Delta-V sums) with the state advanced;
        the reference the compiled ``hold`` follows operation for operation."""
        self._check_time(t, h)
        executed = self._execute(t, h)
        return executed, self._dv_printed, self._dv_combined

    def _check_time(self, t: float, h: float) -> None:
        """A step [t, t + h] must start where the previous one ended (1e-9 relative slack)."""
        if not (isfinite(t) and isfinite(h) and h > 0.0):
            raise ValueError(f"h must be > 0 s and t, h finite, got t={t!r}, h={h!r}")
        t_next = self._t_next
        # (t < t_next first: t >= t_next passes the slack test too, without computing it)
        if t_next is not None and t < t_next and t < t_next - 1e-9 * max(1.0, abs(t)):
            raise ValueError(f"t must be >= {t_next} s (end of the previous step), got {t}")

    def _execute(self, t: float, h: float) -> tuple[float, ...]:
        """Steps 3-4 of :meth:`step` and all of :meth:`hold`: the delay line's commands executed
        over [t, t + h] (eq 47, held), their Delta-V (eq 42) added to the sums, the step
        committed; returns the executed 9 floats."""
        p = self.params
        line = self._delay
        t1 = t + h
        pieces = line.pieces(t, t1)
        line.release(t1)
        executed = hold_average(pieces, h)
        dv_printed, dv_combined = delta_v(pieces, p.mass_kg, p.d_th_m)
        self._dv_printed += dv_printed
        self._dv_combined += dv_combined
        self._t_next = t1
        self._n_steps += 1
        return executed

    @property
    def last_output(self) -> StepOutput | None:
        """The output of the latest :meth:`step` (``None`` before the first)."""
        return self._last

    # -- state save / restore -----------------------------------------------------------

    def _pull(self) -> None:
        """Compiled core: load its evolving state into the Python reference's attributes."""
        (self._t_next, self._n_steps, self._dv_printed, self._dv_combined,
         delay_state) = self._core.get_state()
        self._delay.set_state(delay_state)

    def _push(self) -> None:
        """Compiled core: store the Python reference's evolving state into it."""
        self._core.set_state(self._t_next, self._n_steps, self._dv_printed, self._dv_combined,
                             self._delay.get_state())

    def get_state(self) -> tuple:
        """Snapshot of everything that evolves, as plain tuples/lists/floats/ints/None.

        ``(tag, version, t_next, n_steps, dv_printed, dv_combined, rng_state, delay_state,
        last_output)``; JSON-serialisable, and :meth:`set_state` accepts it back with lists in
        place of tuples.  Parameters are not part of the state; the format is the same with
        either core, so a state moves between the two.
        """
        if self._core is not None:
            self._pull()
        return (_STATE_TAG, _STATE_VERSION, self._t_next, self._n_steps, self._dv_printed,
                self._dv_combined, self._rng.getstate(), self._delay.get_state(),
                None if self._last is None else tuple(self._last))

    def set_state(self, state: Sequence) -> None:
        """Restore a snapshot of :meth:`get_state` (same parameters)."""
        try:
            (tag, version, t_next, n_steps, dv_printed, dv_combined, rng_state, delay_state,
             last) = state
        except (TypeError, ValueError):
            raise ValueError("controller state must be the 9-tuple returned by get_state()")
        if tag != _STATE_TAG or version != _STATE_VERSION:
            raise ValueError(f"controller state must be ({_STATE_TAG!r}, {_STATE_VERSION}, ...),"
                             f" got ({tag!r}, {version!r}, ...)")
        rv, internal, gauss = rng_state
        rng = random.Random()
        rng.setstate((int(rv), tuple(int(x) for x in internal), gauss))
        self._delay.set_state(delay_state)
        self._rng = rng
        self._t_next = None if t_next is None else float(t_next)
        self._n_steps = int(n_steps)
        self._dv_printed = float(dv_printed)
        self._dv_combined = float(dv_combined)
        self._last = None if last is None else _output_from_plain(last)
        if self._core is not None:
            self._push()


# --------------------------------------------------------------------------------------------
# sampled-data stability of a PD loop with zero-order hold and delay (SEED-NOTES fact 4)
# --------------------------------------------------------------------------------------------

def sampled_pd_loop_characteristic_polynomial(stiffness: float, damping: float, h: float,
                                              delay: float) -> list[float]:
    """Characteristic polynomial of the sampled, held, delayed PD loop on a double integrator.

    Plant :math:`\\ddot x = a(t)`; at :math:`t_k = k h` the controller samples
    :math:`u_k = -k\\,x_k - c\\,\\dot x_k`, holds it over one step and the plant receives it
    delayed by :math:`\\tau = D h + \\delta` (:math:`D = \\lfloor\\tau/h\\rfloor`,
    :math:`0 \\le \\delta < h`): during :math:`[t_k, t_k+\\delta)` the input is
    :math:`u_{k-D-1}`, during :math:`[t_k+\\delta, t_{k+1})` it is :math:`u_{k-D}`.  Exact
    integration over a step gives

    .. math::
        x_{k+1} = x_k + h v_k + \\alpha u_{k-D-1} + \\beta u_{k-D}, \\quad
        v_{k+1} = v_k + \\gamma u_{k-D-1} + \\eta u_{k-D},

        \\alpha = \\delta^2/2 + \\delta(h-\\delta),\\; \\beta = (h-\\delta)^2/2,\\;
        \\gamma = \\delta,\\; \\eta = h - \\delta,

    and, with :math:`A(z) = \\alpha + \\beta z`, :math:`G(z) = \\gamma + \\eta z`,

    .. math:: p(z) = z^{D+1}(z-1)^2 + k\\,[h\\,G(z) + (z-1) A(z)] + c\\,(z-1)\\,G(z).

    Its roots are the eigenvalues of the loop with state
    :math:`(x_k, v_k, u_{k-1}, \\dots, u_{k-D-1})`.  With :math:`\\delta = 0` the trivial root
    :math:`z = 0` is removed.  Models the distance loop of eq (39) (k = 1/tau_m1^2,
    c = 1/tau_m2; gravity gradient and magnetic forces neglected), SEED-NOTES fact 4.

    Parameters
    ----------
    stiffness : float
        k [1/s^2], >= 0.
    damping : float
        c [1/s], >= 0.
    h : float
        Sample step [s], > 0.
    delay : float
        Pure delay tau [s], >= 0.

    Returns
    -------
    list of float
        Coefficients, highest power first.
    """
    for name, v, lo in (("stiffness", stiffness, 0.0), ("damping", damping, 0.0),
                        ("delay", delay, 0.0)):
        if not (_is_real(v) and isfinite(v) and v >= lo):
            raise ValueError(f"{name} must be >= 0 and finite, got {v!r}")
    if not (_is_real(h) and isfinite(h) and h > 0.0):
        raise ValueError(f"h must be > 0 s and finite, got {h!r}")
    big_d = int(floor(delay / h))
    delta = delay - big_d * h
    if delta < 0.0:  # rounding of floor
        big_d -= 1
        delta += h
    if delta >= h:
        big_d += 1
        delta -= h
    alpha = 0.5 * delta * delta + delta * (h - delta)
    beta = 0.5 * (h - delta) ** 2
    gamma = delta
    eta = h - delta
    k, c = stiffness, damping
    deg = big_d + 3
    # ascending coefficients, index = power of z
    asc = [0.0] * (deg + 1)
    # z^{D+1} (z^2 - 2 z + 1)
    asc[big_d + 3] += 1.0
    asc[big_d + 2] += -2.0
    asc[big_d + 1] += 1.0
    # k [h (gamma + eta z) + (z - 1)(alpha + beta z)]
    asc[0] += k * (h * gamma - alpha)
    asc[1] += k * (h * eta + alpha - beta)
    asc[2] += k * beta
    # c (z - 1)(gamma + eta z)
    asc[0] += -c * gamma
    asc[1] += c * (gamma - eta)
    asc[2] += c * eta
    if delta == 0.0:
        asc = asc[1:]  # alpha = gamma = 0: every term carries a factor z
    return asc[::-1]


def polynomial_roots(coeffs: Sequence[float], tol: float = 1e-13,
                     max_iter: int = 500) -> list[complex]:
    """All complex roots of a polynomial (Aberth-Ehrlich iteration, stdlib only).

    Exact zero roots (trailing zero coefficients) are split off first; converged roots are
    frozen; each root gets a final Newton step.  Cost O(n^2) per sweep: about 1 ms for degree
    5, about 1 s for degree 200.

    Parameters
    ----------
    coeffs : sequence of float
        Coefficients, highest power first (leading zeros are dropped).
    tol : float
        Relative Aberth correction at which a root counts as converged.
    max_iter : int
        Sweep limit.

    Returns
    -------
    list of complex
        ``n`` roots for a polynomial of degree ``n``.
    """
    a = [complex(x) for x in coeffs]
    while a and a[0] == 0:
        a = a[1:]
    n = len(a) - 1
    if n < 1:
        return []
    roots_zero = 0
    while n >= 1 and a[-1] == 0:
        a.pop()
        n -= 1
        roots_zero += 1
    if n == 0:
        return [0j] * roots_zero
    lead = a[0]
    a = [x / lead for x in a]

    def p_dp(x: complex) -> tuple[complex, complex]:
        pv = 0j
        dv = 0j
        for cc in a:
            dv = dv * x + pv
            pv = pv * x + cc
        return pv, dv

    # initial guesses on a circle of the Fujiwara-type bound radius, slightly rotated
    radius = max(abs(a[i]) ** (1.0 / i) for i in range(1, n + 1)) or 1.0
    z = [radius * cmath.exp(2j * pi * (k + 0.25) / n) for k in range(n)]
    active = list(range(n))
    for _ in range(max_iter):
        still = []
        for i in active:
            zi = z[i]
            pv, dv = p_dp(zi)
            if pv == 0:
                continue
            ratio = pv / dv if dv != 0 else pv
            s = 0j
            for j in range(n):
                if j != i:
                    diff = zi - z[j]
                    if diff != 0:
                        s += 1.0 / diff
            denom = 1.0 - ratio * s
            w = ratio / denom if denom != 0 else ratio
            z[i] = zi - w
            if abs(w) > tol * max(1.0, abs(z[i])):
                still.append(i)
        active = still
        if not active:
            break
    for i in range(n):  # Newton polish
        pv, dv = p_dp(z[i])
        if dv != 0:
            z[i] -= pv / dv
    return z + [0j] * roots_zero


def sampled_pd_loop_spectral_radius(stiffness: float, damping: float, h: float,
                                    delay: float) -> float:
    """Spectral radius of the sampled PD loop of
    :func:`sampled_pd_loop_characteristic_polynomial` (< 1: asymptotically stable).

    Parameters
    ----------
    stiffness, damping, h, delay : float
        k [1/s^2], c [1/s], step [s], delay [s].

    Returns
    -------
    float
        max |z| over the roots [-].
    """
    coeffs = sampled_pd_loop_characteristic_polynomial(stiffness, damping, h, delay)
    return max(abs(r) for r in polynomial_roots(coeffs))


def distance_loop_spectral_radius(tau_m1: float, tau_m2: float, h: float,
                                  delay: float) -> float:
    """Sampled-data stability of the 1-DOF distance loop of seed 000 eq (39).

    .. math:: \\ddot x = -k\\,x - c\\,\\dot x, \\quad k = 1/\\tau_{m1}^2,\\; c = 1/\\tau_{m2},

    with the command sampled every ``h``, held (ZOH) and delayed by ``delay`` (eq 47); see
    :func:`sampled_pd_loop_characteristic_polynomial`.  SEED-NOTES fact 4: 1.00037 for
    (20 s, 2000 s, 1 s, 0 s).

    Parameters
    ----------
    tau_m1, tau_m2 : float
        Characteristic times [s], > 0 (inf allowed: term off).
    h : float
        Sample step [s].
    delay : float
        Delay [s].

    Returns
    -------
    float
        Spectral radius [-].
    """
    for name, v in (("tau_m1", tau_m1), ("tau_m2", tau_m2)):
        if not (_is_real(v) and v > 0.0):
            raise ValueError(f"{name} must be > 0 s, got {v!r}")
    return sampled_pd_loop_spectral_radius(1.0 / (tau_m1 * tau_m1), 1.0 / tau_m2, h, delay)
