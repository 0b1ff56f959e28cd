"""Gravity-gradient torque of a point-mass Earth on a rigid body, seed 001 eqs (1)-(8).

Vector form (the hot path, any attitude, full inertia tensor): integrating the differential force
of seed 001 eq (5) over the body and keeping the first non-vanishing term in |r|/R gives

.. math:: \\vec T_{gg} = \\frac{3\\mu}{R^3}\\, \\vec u_R \\times (\\mathbf I\\, \\vec u_R)
          = \\frac{3\\mu}{R^5}\\, \\vec R \\times (\\mathbf I\\, \\vec R)

with :math:`\\vec R` the body's centre of mass relative to the Earth's centre and everything in body
axes.  The relative error is O(size/R) (O((size/R)^2) for a body symmetric about its centre of
mass).  The torque is even in :math:`\\vec u_R`, so it does not care whether an axis points to the
zenith or the nadir.

Component form (seed 001 eqs 6-8) in the paper's 1-3-2 Euler angles (yaw psi about x0, pitch theta
about the new z, roll phi about the new y) of the body relative to the orbital frame O, whose
rotation matrix is eq (1).

The orbital frame O of seed 001 §2 (:func:`dcm_NO`, with z0 anti-parallel to the angular
momentum: the one reading of §2 consistent with the nadir statement and eq 3) and the eq (1)
matrix (:func:`dcm_OT_euler132`, body -> O) are defined once in :mod:`eddybrake.energy`, whose
module notes give the reasoning, and re-exported here.  The gravity-gradient torque is the same
in either reading of §2 (it is even in u_R).

Plain floats and the standard library only.
"""
from __future__ import annotations

from math import cos, sin, sqrt

from eddybrake.checks import nonzero_vector
from eddybrake.energy import dcm_NO, dcm_OT_euler132
from eddybrake.rigid_body import validate_inertia
from eddybrake.vec import Mat3, Quat, Vec3, quat_rotate_inv

__all__ = [
    "gravity_gradient_torque", "gravity_gradient_torque_N", "gravity_gradient_torque_euler132",
    "dcm_OT_euler132", "dcm_NO", "validate_inertia", "validate_position",
]


def gravity_gradient_torque(mu: float, r_BN_B: Vec3, I_B: Mat3) -> Vec3:
    """Gravity-gradient torque in body axes, vector form of seed 001 eqs (5)-(8).

    .. math:: \\vec T_{gg} = \\frac{3\\mu}{|\\vec R|^5}\\,\\vec R \\times (\\mathbf I \\vec R)

    No validation (see :func:`validate_inertia`, :func:`validate_position`).

    Parameters
    ----------
    mu : float
        Gravitational parameter of the Earth [m^3/s^2] (seed 001: 0.3986e15).
    r_BN_B : Vec3
        Position of the body's centre of mass relative to the Earth's centre, in body axes [m].
    I_B : Mat3
        Inertia tensor about the centre of mass, body axes [kg m^2] (need not be diagonal).

    Returns
    -------
    Vec3
        Torque about the centre of mass, body axes [N m].
    """
    rx, ry, rz = r_BN_B
    r0, r1, r2 = I_B
    ix = r0[0] * rx + r0[1] * ry + r0[2] * rz
    iy = r1[0] * rx + r1[1] * ry + r1[2] * rz
    iz = r2[0] * rx + r2[1] * ry + r2[2] * rz
    R2 = rx * rx + ry * ry + rz * rz
    k = 3.0 * mu / (R2 * R2 * sqrt(R2))
    return (k * (ry * iz - rz * iy), k * (rz * ix - rx * iz), k * (rx * iy - ry * ix))


def gravity_gradient_torque_N(mu: float, r_BN_N: Vec3, q_BN: Quat, I_B: Mat3) -> Vec3:
    """Gravity-gradient torque in body axes from the inertial position and the attitude.

    .. math:: \\vec T_{gg,B} = \\frac{3\\mu}{R^5}\\,\\vec R_B \\times (\\mathbf I_B \\vec R_B),
              \\quad \\vec R_B = C_{NB}^T \\vec R_N

    seed 001 eqs (5)-(8), vector form; ``C_NB = quat_to_dcm(q_BN)``.

    Parameters
    ----------
    mu : float
        Gravitational parameter [m^3/s^2].
    r_BN_N : Vec3
        Body centre of mass relative to the Earth's centre, N components [m].
    q_BN : Quat
        Unit attitude quaternion of the body relative to N (scalar first).
    I_B : Mat3
        Inertia tensor about the centre of mass, body axes [kg m^2].

    Returns
    -------
    Vec3
        Torque about the centre of mass, body axes [N m].
    """
    return gravity_gradient_torque(mu, quat_rotate_inv(q_BN, r_BN_N), I_B)


def gravity_gradient_torque_euler132(mu: float, R: float, I_xx: float, I_yy: float, I_zz: float,
                                     psi: float, theta: float, phi: float) -> Vec3:
    """Gravity-gradient torque in principal body axes from the 1-3-2 angles, seed 001 eqs (6)-(8).

    .. math::
        T_x = \\frac{3\\mu}{2R^3}(I_{yy}-I_{zz})\\sin 2\\theta\\sin\\phi, \\quad
        T_y = \\frac{3\\mu}{2R^3}(I_{xx}-I_{zz})\\sin 2\\phi\\cos^2\\theta, \\quad
        T_z = \\frac{3\\mu}{2R^3}(I_{xx}-I_{yy})\\sin 2\\theta\\cos\\phi

    Equal to the vector form with :math:`\\vec u_R = \\mp` (first row of eq 1), i.e. with x0 along
    the local vertical; independent of yaw psi.  Valid for a circular orbit (x0 radial).

    Parameters
    ----------
    mu : float
        Gravitational parameter [m^3/s^2].
    R : float
        Orbit radius [m].
    I_xx, I_yy, I_zz : float
        Principal moments of inertia [kg m^2].
    psi, theta, phi : float
        Yaw, pitch, roll of the body w.r.t. the orbital frame [rad] (eq 1).

    Returns
    -------
    Vec3
        Torque in body axes [N m].
    """
    k = 1.5 * mu / (R * R * R)
    s2th = sin(2.0 * theta)
    cth = cos(theta)
    return (k * (I_yy - I_zz) * s2th * sin(phi),
            k * (I_xx - I_zz) * sin(2.0 * phi) * cth * cth,
            k * (I_xx - I_yy) * s2th * cos(phi))


def validate_position(r: Vec3, name: str = "r_BN_N") -> Vec3:
    """Check a position relative to the Earth's centre: 3 finite floats, non-zero.

    Parameters
    ----------
    r : Vec3
        Position [m].
    name : str, optional
        Its name in the error message.

    Returns
    -------
    Vec3
        ``r`` as floats.

    Raises
    ------
    ValueError
        Not a finite 3-vector or zero.
    """
    return nonzero_vector(r, name, "m")
