"""Magnetic Tensor Theory (MTT): eddy-current torque and force between the chaser's coil and the target.

The physics of seed 000 section IV.A (eqs 2-11, the configurations parallel and perpendicular of
IV.A.1) and its appendix (eqs 72-82), and the Earth-field eddy
torque of seed 001 eq (50).  Plain floats and the standard library only (this runs inside the FMUs).

Frames
------
The magnetic tensor is a constant property of the target expressed in target body axes (T).  The
field ``B``, its Jacobian ``Lambda``, the relative rate and the relative position are naturally
known in the inertial frame (N).  :func:`induced_moment_body` (and :func:`eddy_interaction`) take the eddy source
:math:`\\vec\\Omega = \\vec\\omega \\times \\vec B` in N (a cross product is frame-covariant under proper
rotations), rotate only that one vector into T, apply the tensor there, and rotate the moment
back to N: two 3x3 rotations, against four matrix products for :math:`M_N = C_{NT} M_T C_{NT}^T`.

Relative rate
-------------
seed 000 eq (17): :math:`\\dot{\\vec\\epsilon}_a = \\vec\\omega_t - \\vec\\omega_c`, both vectors in the
same frame (each body's rate relative to N, expressed in N; :func:`relative_rate_N` forms it).  The
coil field is frozen in the chaser body, so in the chaser frame the target turns at that rate.  The
change of the field seen by the target because it *moves* through the non-uniform coil field
(relative translation, and the sweep of the line of sight when the chaser turns about an axis
normal to it) is neglected, as in the paper.

Field Jacobian
--------------
``Lambda[i][j] = dB_i/dx_j`` [T/m].  Then ``Lambda m = (m . grad) B``, while the force on a dipole
of fixed moment is ``grad(m . B)`` = ``Lambda^T m``; the two agree because outside the sources the
field is curl-free, so ``Lambda`` is symmetric (and traceless, div B = 0).  :func:`validate_jacobian`
checks both properties.

Hot-path functions do no validation; call the ``validate_*`` functions once where inputs enter
(parameters of an FMU, a scenario file).
"""
from __future__ import annotations

from math import pi, sin, sqrt

from eddybrake.checks import (UNIT_NORM_TOL, finite_matrix3, finite_vector, nonzero_vector, symmetric3,
                              symmetric_psd, unit_quaternion)
from eddybrake.coil import MU0, loop_field_cyl
from eddybrake.vec import Mat3, Quat, Vec3, cross, dot, mat_t_vec, mat_vec, quat_rotate, quat_to_dcm

__all__ = [
    "MU0",
    "effective_tensor", "sphere_tensor",
    "eddy_source", "induced_moment", "induced_moment_body", "moment_torque", "moment_force",
    "eddy_torque", "eddy_force", "chaser_reactions",
    "eddy_interaction", "relative_rate_N", "earth_field_eddy_torque",
    "dipole_dipole_force",
    "null_force_conditions", "sphere_null_force_residual", "perpendicular_sphere_torque_dipole",
    "perpendicular_sphere_force_dipole", "perpendicular_parallel_field_ratio",
    "torque_ct_2d", "force_ct_2d", "force_tc_2d", "torque_tc_2d",
    "validate_tensor", "validate_mu_eff", "validate_vector", "validate_quaternion",
    "validate_jacobian", "validate_interaction_inputs",
]


# --- tensors ---------------------------------------------------------------------------------

def effective_tensor(M: Mat3, mu_eff: float) -> Mat3:
    """Effective magnetic tensor, seed 000 eq (5).

    .. math:: \\mathbf M_{eff} = \\mu_{eff}\\,\\mathbf M

    Parameters
    ----------
    M : Mat3
        Magnetic tensor of the target [S m^4] (symmetric positive semi-definite, seed 001 eq 53).
    mu_eff : float
        Efficiency factor [-] for the non-uniformity of the field over the target, 0 <= mu_eff <= 1.

    Returns
    -------
    Mat3
        ``mu_eff * M`` [S m^4], same frame as ``M``.
    """
    r0, r1, r2 = M
    k = mu_eff
    return ((k * r0[0], k * r0[1], k * r0[2]),
            (k * r1[0], k * r1[1], k * r1[2]),
            (k * r2[0], k * r2[1], k * r2[2]))


def sphere_tensor(sigma: float, radius: float, thickness: float) -> Mat3:
    """Magnetic tensor of a thin conducting spherical shell, seed 000 eq (11) (and eq 76).

    .. math:: \\mathbf M = \\frac{2\\pi}{3}\\,\\sigma R^4 e\\;\\mathbf 1

    Valid for a thin shell (``thickness << radius``) at low magnetic Reynolds number.

    Parameters
    ----------
    sigma : float
        Electrical conductivity [S/m].
    radius : float
        Shell radius R [m].
    thickness : float
        Wall thickness e [m].

    Returns
    -------
    Mat3
        Isotropic tensor [S m^4] (any frame).
    """
    k = (2.0 * pi / 3.0) * sigma * radius ** 4 * thickness
    return ((k, 0.0, 0.0), (0.0, k, 0.0), (0.0, 0.0, k))


# --- MTT building blocks (any one frame) -----------------------------------------------------

def eddy_source(omega: Vec3, B: Vec3, dB_dt: Vec3 = (0.0, 0.0, 0.0)) -> Vec3:
    """Source vector of the eddy currents, seed 000 eq (2)-(3).

    .. math:: \\vec\\Omega = \\vec\\omega \\times \\vec B - \\dot{\\vec B}

    For a body turning at ``omega`` in a steady uniform field this is eq (3)'s
    :math:`\\vec\\omega \\times \\vec B`; a uniform field that changes in time adds
    :math:`-\\dot{\\vec B}` (seed 000 §IV.A: "a stationary conductor subject to a time-varying
    field"): in both cases :math:`\\vec\\Omega = -\\,d\\vec B/dt` seen from the body.

    Parameters
    ----------
    omega : Vec3
        Angular velocity of the body relative to the frame in which the field is steady [rad/s].
    B : Vec3
        Magnetic field at the body's centre of mass [T].
    dB_dt : Vec3, optional
        Time derivative of B at the centre of mass in that frame [T/s]; default 0.

    Returns
    -------
    Vec3
        :math:`\\vec\\Omega` [T/s], same frame as the inputs.
    """
    return (omega[1] * B[2] - omega[2] * B[1] - dB_dt[0],
            omega[2] * B[0] - omega[0] * B[2] - dB_dt[1],
            omega[0] * B[1] - omega[1] * B[0] - dB_dt[2])


def induced_moment(M_eff: Mat3, omega: Vec3, B: Vec3) -> Vec3:
    """Magnetic moment induced in the target, seed 000 eq (3) with eq (5).

    .. math:: \\vec m = \\mathbf M_{eff} (\\vec\\omega \\times \\vec B)

    Parameters
    ----------
    M_eff : Mat3
        Effective magnetic tensor [S m^4], same frame as the vectors.
    omega : Vec3
        Relative angular velocity of the target w.r.t. the field source [rad/s] (eq 17).
    B : Vec3
        Field at the target's centre of mass [T].

    Returns
    -------
    Vec3
        Moment [A m^2] (S m^4 times T/s).
    """
    return mat_vec(M_eff, eddy_source(omega, B))


def induced_moment_body(M_eff_B: Mat3, C_NB: Mat3, Omega_N: Vec3) -> Vec3:
    """Induced moment with the tensor in body axes, seed 000 eqs (3), (5).

    .. math:: \\vec m_N = C_{NB}\\, \\mathbf M_{eff,B}\\, C_{NB}^T \\vec\\Omega_N

    The source :math:`\\vec\\Omega` (:func:`eddy_source`, any superposition of sources: the
    eddy currents are linear in it) is rotated into the body axes, the tensor applied there and
    the moment rotated back: two matrix-vector products instead of the four of
    :math:`M_N = C_{NB} M_B C_{NB}^T`.

    Parameters
    ----------
    M_eff_B : Mat3
        Effective magnetic tensor in body axes [S m^4].
    C_NB : Mat3
        ``dcm_NB`` (body -> N components), e.g. ``vec.quat_to_dcm(q_BN)``.
    Omega_N : Vec3
        Eddy source in N [T/s].

    Returns
    -------
    Vec3
        Moment [A m^2], N components.
    """
    return mat_vec(C_NB, mat_vec(M_eff_B, mat_t_vec(C_NB, Omega_N)))


def moment_torque(m: Vec3, B: Vec3) -> Vec3:
    """Torque on the induced moment, seed 000 eq (6) (and seed 001 eq 50).

    .. math:: \\vec T = \\vec m \\times \\vec B

    Parameters
    ----------
    m : Vec3
        Induced moment [A m^2] (:func:`induced_moment`, :func:`induced_moment_body`).
    B : Vec3
        Field at the centre of mass [T], same frame.

    Returns
    -------
    Vec3
        Torque about the centre of mass [N m].
    """
    return cross(m, B)


def moment_force(Lambda: Mat3, m: Vec3) -> Vec3:
    """Force on the induced moment, seed 000 eq (7).

    .. math:: \\vec F = \\mathbf\\Lambda\\, \\vec m

    Parameters
    ----------
    Lambda : Mat3
        Field Jacobian at the centre of mass, ``Lambda[i][j] = dB_i/dx_j`` [T/m].
    m : Vec3
        Induced moment [A m^2], same frame.

    Returns
    -------
    Vec3
        Force on the centre of mass [N].
    """
    return mat_vec(Lambda, m)


def eddy_torque(M_eff: Mat3, omega: Vec3, B: Vec3) -> Vec3:
    """Eddy-current torque on the target, Magnetic Tensor Theory, seed 000 eqs (4), (6).

    .. math:: \\vec T_{ct} = (\\mathbf M_{eff} (\\vec\\omega \\times \\vec B)) \\times \\vec B

    Dissipative: :math:`\\vec T\\cdot\\vec\\omega = -\\vec\\Omega^T \\mathbf M_{eff}\\vec\\Omega \\le 0`
    (seed 001 eq 51); zero when omega is parallel to B.

    Parameters
    ----------
    M_eff : Mat3
        Effective magnetic tensor [S m^4], same frame as the vectors.
    omega : Vec3
        Relative angular velocity of the target [rad/s].
    B : Vec3
        Field at the target's centre of mass [T].

    Returns
    -------
    Vec3
        Torque on the target [N m].
    """
    return moment_torque(induced_moment(M_eff, omega, B), B)


def eddy_force(M_eff: Mat3, omega: Vec3, B: Vec3, Lambda: Mat3) -> Vec3:
    """Eddy-current force on the target's centre of mass, seed 000 eq (7).

    .. math:: \\vec F_{ct} = \\mathbf\\Lambda_{Gt}\\, \\mathbf M_{eff} (\\vec\\omega \\times \\vec B_{Gt})

    Parameters
    ----------
    M_eff : Mat3
        Effective magnetic tensor [S m^4], same frame as the vectors.
    omega : Vec3
        Relative angular velocity of the target [rad/s].
    B : Vec3
        Field at the target's centre of mass [T].
    Lambda : Mat3
        Field Jacobian at the centre of mass, ``Lambda[i][j] = dB_i/dx_j`` [T/m].

    Returns
    -------
    Vec3
        Force on the target [N].
    """
    return moment_force(Lambda, induced_moment(M_eff, omega, B))


def chaser_reactions(F_ct: Vec3, T_ct: Vec3, r: Vec3) -> tuple[Vec3, Vec3]:
    """Reactions on the chaser, seed 000 eqs (8), (9).

    .. math::
        \\vec F_{tc} = -\\vec F_{ct}, \\qquad
        \\vec T_{tc} = -(\\vec T_{ct} + \\vec r \\times \\vec F_{ct})

    (the torque summed left to right, then negated: the association of the pre-issue-17
    ``TargetModel``, commit a944a7d, so the reactions keep its bits).

    Parameters
    ----------
    F_ct : Vec3
        Force on the target [N].
    T_ct : Vec3
        Torque on the target about its centre of mass [N m].
    r : Vec3
        Position of the target's centre of mass relative to the chaser's, ``r_t - r_c`` [m] (eq 16).

    Returns
    -------
    tuple of Vec3
        ``(F_tc, T_tc)``: force [N] and torque about the chaser's centre of mass [N m].
    """
    fx, fy, fz = F_ct
    rx, ry, rz = r
    return ((-fx, -fy, -fz),
            (-(T_ct[0] + ry * fz - rz * fy),
             -(T_ct[1] + rz * fx - rx * fz),
             -(T_ct[2] + rx * fy - ry * fx)))


# --- seed 000 eqs (3), (5)-(9) in one call ---------------------------------------------------

def eddy_interaction(M_eff_T: Mat3, q_TN: Quat, omega_rel_N: Vec3, B_N: Vec3, Lambda_N: Mat3,
                     r_N: Vec3) -> tuple[Vec3, Vec3, Vec3, Vec3]:
    """Chaser-target magnetic interaction in one call: seed 000 eqs (3), (5)-(9).

    .. math::
        \\vec\\Omega_N = \\vec\\omega_{rel} \\times \\vec B_N, \\quad
        \\vec m_N = C_{NT}\\, \\mathbf M_{eff,T}\\, C_{NT}^T \\vec\\Omega_N, \\\\
        \\vec T_{ct} = \\vec m_N \\times \\vec B_N, \\quad
        \\vec F_{ct} = \\mathbf\\Lambda_N \\vec m_N, \\quad
        \\vec F_{tc} = -\\vec F_{ct}, \\quad
        \\vec T_{tc} = -\\vec T_{ct} - \\vec r \\times \\vec F_{ct}

    The tensor is applied in target axes (:math:`C_{NT}` = ``quat_to_dcm(q_TN)``); every other
    quantity is in N.  No validation (see :func:`validate_interaction_inputs`).

    Parameters
    ----------
    M_eff_T : Mat3
        Effective magnetic tensor in target body axes [S m^4] (eq 5).
    q_TN : Quat
        Unit attitude quaternion of the target relative to N, scalar first.
    omega_rel_N : Vec3
        Relative angular velocity of the target w.r.t. the chaser, ``omega_TN - omega_CN``, in N
        components [rad/s] (eq 17; see :func:`relative_rate_N`).
    B_N : Vec3
        Coil field at the target's centre of mass, N components [T].
    Lambda_N : Mat3
        Field Jacobian at the target's centre of mass, ``Lambda_N[i][j] = dB_i/dx_j``, N [T/m].
    r_N : Vec3
        ``r_t - r_c``, target centre of mass relative to the chaser's, N components [m].

    Returns
    -------
    tuple of Vec3
        ``(F_ct_N, T_ct_N, F_tc_N, T_tc_N)``: force [N] and torque [N m] on the target (about its
        centre of mass) and on the chaser (about its centre of mass), all in N components.
    """
    m = induced_moment_body(M_eff_T, quat_to_dcm(q_TN), eddy_source(omega_rel_N, B_N))
    F_ct, T_ct = moment_force(Lambda_N, m), moment_torque(m, B_N)
    return (F_ct, T_ct) + chaser_reactions(F_ct, T_ct, r_N)


def relative_rate_N(q_TN: Quat, omega_TN_T: Vec3, q_CN: Quat, omega_CN_C: Vec3) -> Vec3:
    """Relative angular velocity of the target w.r.t. the chaser in N, seed 000 eq (17).

    .. math:: \\dot{\\vec\\epsilon}_a = C_{NT}\\vec\\omega_{TN,T} - C_{NC}\\vec\\omega_{CN,C}

    Parameters
    ----------
    q_TN, q_CN : Quat
        Unit attitude quaternions of target and chaser relative to N.
    omega_TN_T : Vec3
        Target body rate w.r.t. N in target axes [rad/s].
    omega_CN_C : Vec3
        Chaser body rate w.r.t. N in chaser axes [rad/s].

    Returns
    -------
    Vec3
        ``omega_TN_N - omega_CN_N`` [rad/s].
    """
    a = quat_rotate(q_TN, omega_TN_T)
    b = quat_rotate(q_CN, omega_CN_C)
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def earth_field_eddy_torque(M_eff: Mat3, omega: Vec3, B: Vec3,
                            dB_dt: Vec3 = (0.0, 0.0, 0.0)) -> Vec3:
    """Eddy-current torque from the Earth's magnetic field, seed 001 eq (50).

    .. math:: \\vec T = (\\mathbf M (\\vec\\omega \\times \\vec B - \\dot{\\vec B})) \\times \\vec B

    With ``dB_dt = 0`` this is eq (50) exactly, where seed 001 takes for ``omega`` the body rate
    w.r.t. the inertial frame.  That neglects that the geomagnetic field is steady in the
    Earth-fixed frame, not in N: along the orbit the field seen by the body turns at about twice
    the orbital rate (~2e-3 rad/s in LEO) and the Earth adds 7.3e-5 rad/s.  To include it, pass the
    inertial time derivative of B at the body's centre of mass along its trajectory (all vectors in
    one frame, e.g. body axes with ``omega = omega_TN_T``); the relative error of eq (50) is of the
    order of that field-rotation rate divided by the tumbling rate.

    Parameters
    ----------
    M_eff : Mat3
        (Effective) magnetic tensor [S m^4], same frame as the vectors.
    omega : Vec3
        Body rate w.r.t. the inertial frame [rad/s].
    B : Vec3
        Geomagnetic field at the centre of mass [T].
    dB_dt : Vec3, optional
        Inertial time derivative of B at the centre of mass, same components [T/s]; default 0.

    Returns
    -------
    Vec3
        Torque [N m], same frame.
    """
    return moment_torque(mat_vec(M_eff, eddy_source(omega, B, dB_dt)), B)


# --- dipole approximation ------------------------------------------------------------------

def dipole_dipole_force(m_t: Vec3, m_c: Vec3, r: Vec3) -> Vec3:
    """Force between two magnetic dipoles, seed 000 eqs (10), (73).

    .. math::
        \\vec F = \\frac{3\\mu_0}{4\\pi r^5}\\Big((\\vec m_t\\cdot\\vec r)\\vec m_c
        + (\\vec m_c\\cdot\\vec r)\\vec m_t + (\\vec m_c\\cdot\\vec m_t)\\vec r
        - \\frac{5(\\vec m_t\\cdot\\vec r)(\\vec m_c\\cdot\\vec r)}{r^2}\\vec r\\Big)

    Symmetric in the two moments and odd in ``r``: with ``r = r_t - r_c`` it is the force on the
    target (``F_ct``); it equals :math:`\\nabla(\\vec m_t\\cdot\\vec B_c)` for the dipole field of eq (72).

    Parameters
    ----------
    m_t : Vec3
        Target moment [A m^2].
    m_c : Vec3
        Chaser (coil) moment [A m^2].
    r : Vec3
        Position of the target relative to the chaser [m], non-zero.

    Returns
    -------
    Vec3
        Force on the target [N].
    """
    rx, ry, rz = r
    r2 = rx * rx + ry * ry + rz * rz
    tr = m_t[0] * rx + m_t[1] * ry + m_t[2] * rz
    cr = m_c[0] * rx + m_c[1] * ry + m_c[2] * rz
    ct = m_c[0] * m_t[0] + m_c[1] * m_t[1] + m_c[2] * m_t[2]
    k = 3.0 * MU0 / (4.0 * pi * r2 * r2 * sqrt(r2))
    s = ct - 5.0 * tr * cr / r2
    return (k * (tr * m_c[0] + cr * m_t[0] + s * rx),
            k * (tr * m_c[1] + cr * m_t[1] + s * ry),
            k * (tr * m_c[2] + cr * m_t[2] + s * rz))


# --- configuration perpendicular (seed 000 sec. IV.A.1, eqs 10-11, Fig. 3) -----------------------
# The coil moment m_c perpendicular to the line of sight r.  In the dipole field (eq 72) the field at
# the target is then B = -mu0 m_c / (4 pi r^3): half the on-axis field of configuration parallel and
# antiparallel to m_c.  The exact loop field in the loop's plane is along the axis too (B_rho = 0 at
# z = 0 by symmetry), so the null-force geometry below holds for it as well (tests/test_eddy_perpendicular.py).

def null_force_conditions(m_t: Vec3, m_c: Vec3, r: Vec3) -> tuple[float, float, float]:
    """The three conditions of zero dipole force, seed 000 sec. IV.A.1 (after eq 10), as cosines.

    .. math:: (\\hat m_c\\cdot\\hat r,\\; \\hat m_t\\cdot\\hat r,\\; \\hat m_t\\cdot\\hat m_c)

    The force of eq (10) (:func:`dipole_dipole_force`) vanishes when all three are zero: the coil
    moment perpendicular to r, the target moment perpendicular to r, and the two moments
    perpendicular to each other.  For non-zero moments they are also necessary (eq 10's three
    vectors then leave no cancellation; tests/test_eddy_perpendicular.py).

    Parameters
    ----------
    m_t, m_c : Vec3
        Target and coil moments [A m^2], non-zero.
    r : Vec3
        Target relative to the coil [m], non-zero.

    Returns
    -------
    tuple of float
        The three cosines [-], each in [-1, 1]; all 0 is the null-force configuration.
    """
    nt, nc, nr = sqrt(dot(m_t, m_t)), sqrt(dot(m_c, m_c)), sqrt(dot(r, r))
    return dot(m_c, r) / (nc * nr), dot(m_t, r) / (nt * nr), dot(m_t, m_c) / (nt * nc)


def sphere_null_force_residual(m_c: Vec3, r: Vec3, omega: Vec3) -> float:
    """Fig. 3 of seed 000: the null-force condition of a spherical shell in configuration perpendicular.

    .. math:: \\hat\\omega\\cdot(\\hat m_c\\times\\hat r)

    With m_c perpendicular to r the dipole field at the target is along -m_c (eq 72), so the
    sphere's moment :math:`\\vec m_t = \\frac{2\\pi}{3}\\sigma R^4 e\\,(\\vec\\omega\\times\\vec B)` (eq 11)
    is perpendicular to m_c (third condition of :func:`null_force_conditions`) and
    :math:`\\vec m_t\\cdot\\vec r \\propto \\vec\\omega\\cdot(\\vec m_c\\times\\vec r)`: the force is zero
    exactly when the rate lies in the plane of m_c and r (this residual 0).  The torque is then
    largest when omega is along r (perpendicular to B).

    Parameters
    ----------
    m_c : Vec3
        Coil moment [A m^2], perpendicular to r.
    r : Vec3
        Target relative to the coil [m].
    omega : Vec3
        Relative rate of the target (eq 17) [rad/s], non-zero.

    Returns
    -------
    float
        The cosine [-]; 0 is the configuration of Fig. 3.
    """
    n = cross(m_c, r)
    return dot(omega, n) / sqrt(dot(omega, omega) * dot(n, n))


def perpendicular_sphere_torque_dipole(k_M: float, m_c: Vec3, r: Vec3, omega: Vec3) -> Vec3:
    """Torque on a spherical shell in configuration perpendicular, dipole field, seed 000 eqs (6), (11), (72).

    .. math:: \\vec T_{ct} = -k_M \\Big(\\frac{\\mu_0}{4\\pi r^3}\\Big)^2
        \\left(|\\vec m_c|^2\\vec\\omega - (\\vec\\omega\\cdot\\vec m_c)\\vec m_c\\right)

    Eq (6) with the isotropic tensor of eq (11) (``k_M`` = its diagonal, times mu_eff) and the
    field :math:`\\vec B = -\\mu_0\\vec m_c/(4\\pi r^3)` of eq (72) at a point where
    :math:`\\vec m_c\\perp\\vec r`.  In configuration parallel the field is
    :math:`2\\mu_0\\vec m_c/(4\\pi r^3)`, so for the same rate perpendicular to the field the
    torque here is a quarter of it: the "magnetic field decreases to half" of sec. IV.A.1, and the
    characteristic time (eq 78: proportional to 1/B^2) is *multiplied* by four (the paper writes
    "divided by four").

    Parameters
    ----------
    k_M : float
        Effective tensor of the sphere, :math:`\\mu_{eff}\\frac{2\\pi}{3}\\sigma R^4 e` [S m^4].
    m_c : Vec3
        Coil moment [A m^2], perpendicular to r (not checked).
    r : Vec3
        Target relative to the coil [m].
    omega : Vec3
        Relative rate of the target (eq 17) [rad/s].

    Returns
    -------
    Vec3
        Torque on the target [N m].
    """
    r2 = dot(r, r)
    g = MU0 / (4.0 * pi * r2 * sqrt(r2))
    k = -k_M * g * g
    wm = dot(omega, m_c)
    mm = dot(m_c, m_c)
    return (k * (mm * omega[0] - wm * m_c[0]), k * (mm * omega[1] - wm * m_c[1]),
            k * (mm * omega[2] - wm * m_c[2]))


def perpendicular_sphere_force_dipole(k_M: float, m_c: Vec3, r: Vec3, omega: Vec3) -> Vec3:
    """Force on a spherical shell in configuration perpendicular, dipole model, seed 000 eqs (10), (11), (72).

    .. math:: \\vec F_{ct} = -\\frac{3\\mu_0^2 k_M}{16\\pi^2 r^8}
        \\big(\\vec\\omega\\cdot(\\vec m_c\\times\\vec r)\\big)\\,\\vec m_c

    Eq (10) with :math:`\\vec m_c\\cdot\\vec r = 0` and the moment of eq (11) in the field of
    eq (72), :math:`\\vec m_t = -k_M\\mu_0(\\vec\\omega\\times\\vec m_c)/(4\\pi r^3)`, which is
    perpendicular to m_c: only the term :math:`(\\vec m_t\\cdot\\vec r)\\vec m_c` of eq (10) is
    left.  Along the coil axis, zero in the configuration of Fig. 3
    (:func:`sphere_null_force_residual`).

    Parameters
    ----------
    k_M, m_c, r, omega
        As :func:`perpendicular_sphere_torque_dipole`.

    Returns
    -------
    Vec3
        Force on the target [N].
    """
    r2 = dot(r, r)
    k = -3.0 * MU0 * MU0 * k_M / (16.0 * pi * pi * r2 * r2 * r2 * r2) * dot(omega, cross(m_c, r))
    return (k * m_c[0], k * m_c[1], k * m_c[2])


def perpendicular_parallel_field_ratio(radius_m: float, distance_m: float,
                                       model: str = "loop") -> float:
    """|B| in configuration perpendicular over |B| in configuration parallel at the same distance.

    .. math:: \\frac{|\\vec B(\\rho = d, z = 0)|}{|\\vec B(\\rho = 0, z = d)|}

    seed 000 sec. IV.A.1: "the magnetic field decreases to half of the value with respect to
    configuration (parallel)".  ``model="dipole"`` (eq 72) gives 1/2 at every distance;
    ``model="loop"`` the exact circular loop (:func:`eddybrake.coil.loop_field_cyl`) of radius a
    in its plane at rho = d against its axis at z = d, which tends to 1/2 as (a/d)^2.  The
    squared ratio is that of the torques on a sphere for a rate perpendicular to the field, and
    the inverse square that of the characteristic times (eq 78).

    Parameters
    ----------
    radius_m : float
        Coil radius a [m], > 0.
    distance_m : float
        Distance d of the target's centre from the coil's [m], > 0 and != a.
    model : {"loop", "dipole"}

    Returns
    -------
    float
        The ratio [-].
    """
    if model == "dipole":
        return 0.5
    if model != "loop":
        raise ValueError(f"model must be 'loop' or 'dipole', got {model!r}")
    b_rho, b_z = loop_field_cyl(1.0, 1.0, radius_m, distance_m, 0.0)
    a_rho, a_z = loop_field_cyl(1.0, 1.0, radius_m, 0.0, distance_m)
    return sqrt(b_rho * b_rho + b_z * b_z) / sqrt(a_rho * a_rho + a_z * a_z)


# --- 2D closed forms of the appendix (spherical shell, dipole coil field) -----------------------
# Frame of the appendix: X along u_r (chaser -> target), Z along the orbital angular momentum k,
# Y along G u_r = k x u_r.  |r| = d (1 + eps_r); the coil moment makes eps_theta with u_r (eq 74);
# the target turns at eps_a_dot about k relative to the chaser.  The characteristic times
# tau_t, tau_r, tau_c (eqs 78, 80, 83) are inputs here (eddybrake.characteristic_times).

def torque_ct_2d(I_tz: float, tau_t: float, eps_a_dot: float, eps_theta: float,
                 eps_r: float) -> float:
    """Z component of the eddy torque on a spherical shell target, 2D, seed 000 eq (77).

    .. math:: T_{ct,z} = -\\frac{I_{tz}}{\\tau_t}\\dot\\epsilon_a
        \\frac{1 - \\frac34\\sin^2\\epsilon_\\theta}{(1+\\epsilon_r)^6}

    Parameters
    ----------
    I_tz : float
        Target inertia about Z [kg m^2].
    tau_t : float
        Characteristic time of eq (78) [s].
    eps_a_dot : float
        Relative rate of the target about Z [rad/s].
    eps_theta : float
        Pointing error of the coil w.r.t. u_r [rad].
    eps_r : float
        Relative distance error (|r| - d)/d [-] (eq 35).

    Returns
    -------
    float
        Torque along k [N m] (the X and Y components are zero).
    """
    s = sin(eps_theta)
    return -I_tz / tau_t * eps_a_dot * (1.0 - 0.75 * s * s) / (1.0 + eps_r) ** 6


def force_ct_2d(m_red: float, d: float, tau_r: float, eps_a_dot: float, eps_theta: float,
                eps_r: float) -> float:
    """Component along G u_r of the force on a spherical shell target, 2D, seed 000 eq (79).

    .. math:: F_{ct} = \\frac{m_{red} d}{\\tau_r}\\dot\\epsilon_a
        \\frac{1 - \\frac12\\sin^2\\epsilon_\\theta}{(1+\\epsilon_r)^7}

    The component along u_r vanishes exactly.

    Parameters
    ----------
    m_red : float
        Reduced mass m_t m_c/(m_t + m_c) [kg].
    d : float
        Nominal distance [m].
    tau_r : float
        Characteristic time of eq (80) [s].
    eps_a_dot, eps_theta, eps_r : float
        As in :func:`torque_ct_2d`.

    Returns
    -------
    float
        Force along ``G u_r = k x u_r`` [N].
    """
    s = sin(eps_theta)
    return m_red * d / tau_r * eps_a_dot * (1.0 - 0.5 * s * s) / (1.0 + eps_r) ** 7


def force_tc_2d(m_red: float, d: float, tau_r: float, eps_a_dot: float, eps_theta: float,
                eps_r: float, literal_eq81: bool = False) -> float:
    """Component along G u_r of the reaction force on the chaser, 2D, seed 000 eqs (8), (81).

    .. math:: F_{tc} = -F_{ct} = -\\frac{m_{red} d}{\\tau_r}\\dot\\epsilon_a
        \\frac{1 - \\frac12\\sin^2\\epsilon_\\theta}{(1+\\epsilon_r)^7}

    Eq (81) as printed lacks the factor :math:`(1+\\epsilon_r)^{-7}`; that contradicts eq (8) with
    eq (79) (and eq 55 of the paper keeps it), so by default the factor is kept.  Set
    ``literal_eq81=True`` for the printed formula (equal at eps_r = 0).

    Parameters
    ----------
    m_red, d, tau_r, eps_a_dot, eps_theta, eps_r : float
        As in :func:`force_ct_2d`.
    literal_eq81 : bool, optional
        Reproduce eq (81) as printed (without the distance factor).

    Returns
    -------
    float
        Force along ``G u_r`` [N].
    """
    if literal_eq81:
        s = sin(eps_theta)
        return -m_red * d / tau_r * eps_a_dot * (1.0 - 0.5 * s * s)
    return -force_ct_2d(m_red, d, tau_r, eps_a_dot, eps_theta, eps_r)


def torque_tc_2d(I_cz: float, tau_c: float, eps_a_dot: float, eps_r: float) -> float:
    """Z component of the reaction torque on the chaser, 2D, seed 000 eqs (9), (82).

    .. math:: T_{tc,z} = -\\frac{I_{cz}}{\\tau_c}\\frac{\\dot\\epsilon_a}{(1+\\epsilon_r)^6}

    Independent of eps_theta: the eps_theta terms of -T_ct and -r x F_ct cancel exactly.

    Parameters
    ----------
    I_cz : float
        Chaser inertia about Z [kg m^2].
    tau_c : float
        Characteristic time of eq (83) [s].
    eps_a_dot, eps_r : float
        As in :func:`torque_ct_2d`.

    Returns
    -------
    float
        Torque along k about the chaser's centre of mass [N m].
    """
    return -I_cz / tau_c * eps_a_dot / (1.0 + eps_r) ** 6


# --- validation (call once at the edges, not in the loop) ----------------------------------

validate_vector = finite_vector
"""``validate_vector(v, name)``: a 3-vector of finite floats (:func:`eddybrake.checks.finite_vector`)."""


def validate_tensor(M: Mat3, name: str = "M", rel_tol: float = 1e-9) -> Mat3:
    """Check a magnetic tensor: 3x3, finite, symmetric and positive semi-definite.

    The magnetic tensor is a Gram matrix of the current modes, :math:`M_{kl} = \\int
    \\vec j^{(k)}\\cdot\\vec j^{(l)}/\\sigma\\,dV` (seed 001 eq 53), hence symmetric and PSD; the
    dissipation :math:`-\\vec\\Omega^T M\\vec\\Omega \\le 0` (seed 001 eq 51) needs it.  PSD is checked
    by all principal minors >= 0 (tolerance ``rel_tol`` times the matching power of max |M_ij|).

    Parameters
    ----------
    M : Mat3
        Tensor [S m^4].
    name : str, optional
        Its name in the error message.
    rel_tol : float, optional
        Relative tolerance of the symmetry and sign checks.

    Returns
    -------
    Mat3
        ``M`` as a tuple of float rows.

    Raises
    ------
    ValueError
        If ``M`` is not a finite 3x3 matrix, not symmetric or not positive semi-definite.
    """
    return symmetric_psd(M, name, "S m^4", rel_tol)


def validate_mu_eff(mu_eff: float) -> float:
    """Check the efficiency factor of seed 000 eq (5): finite, 0 <= mu_eff <= 1.

    The paper introduces it as a *loss* of efficiency from the non-uniform field (0.95 in its
    example); 0 switches the interaction off.

    Parameters
    ----------
    mu_eff : float
        Efficiency factor [-].

    Returns
    -------
    float
        ``mu_eff``.

    Raises
    ------
    ValueError
        Outside [0, 1] or not a finite number.
    """
    try:
        v = float(mu_eff)
    except (TypeError, ValueError):
        raise ValueError(f"mu_eff must be a number in [0, 1], got {mu_eff!r}") from None
    if not (0.0 <= v <= 1.0):  # also rejects NaN
        raise ValueError(f"mu_eff must be in [0, 1], got {mu_eff!r}")
    return v


def validate_quaternion(q: Quat, name: str = "q_TN", tol: float = UNIT_NORM_TOL) -> Quat:
    """Check an attitude quaternion (:func:`eddybrake.checks.unit_quaternion`, named ``q_TN``).

    Parameters
    ----------
    q, tol
        Quaternion (scalar first) and allowed deviation of its norm from 1.
    name : str, optional
        Its name in the error message.

    Returns
    -------
    Quat
        ``q`` as floats; ``ValueError`` if not 4 finite floats of unit norm.
    """
    return unit_quaternion(q, name, tol)


def validate_jacobian(Lambda: Mat3, name: str = "Lambda_N", rel_tol: float = 1e-6) -> Mat3:
    """Check a field Jacobian of a source-free region: finite, symmetric, traceless.

    curl B = 0 makes ``dB_i/dx_j`` symmetric and div B = 0 makes it traceless, within
    ``rel_tol`` times max |Lambda_ij| (loose enough for finite-difference Jacobians).

    Parameters
    ----------
    Lambda : Mat3
        ``Lambda[i][j] = dB_i/dx_j`` [T/m].
    name : str, optional
        Its name in the error message.
    rel_tol : float, optional
        Relative tolerance.

    Returns
    -------
    Mat3
        ``Lambda`` as float rows.

    Raises
    ------
    ValueError
        Not finite, not symmetric or not traceless.
    """
    A = symmetric3(finite_matrix3(Lambda, name, "T/m"), name, rel_tol, "T/m", "curl B = 0")
    tol = rel_tol * max(abs(c) for row in A for c in row)
    tr = A[0][0] + A[1][1] + A[2][2]
    if abs(tr) > tol:
        raise ValueError(f"{name} must be traceless (div B = 0; tolerance {tol:g}), got trace {tr!r}")
    return A


def validate_interaction_inputs(M_eff_T: Mat3, q_TN: Quat, omega_rel_N: Vec3, B_N: Vec3,
                                Lambda_N: Mat3, r_N: Vec3) -> None:
    """Validate the arguments of :func:`eddy_interaction` once (not in the loop).

    Parameters
    ----------
    M_eff_T, q_TN, omega_rel_N, B_N, Lambda_N, r_N
        As in :func:`eddy_interaction`.

    Returns
    -------
    None

    Raises
    ------
    ValueError
        Naming the first offending argument.
    """
    validate_tensor(M_eff_T, "M_eff_T")
    validate_quaternion(q_TN, "q_TN")
    finite_vector(omega_rel_N, "omega_rel_N", 3, "rad/s")
    finite_vector(B_N, "B_N", 3, "T")
    validate_jacobian(Lambda_N, "Lambda_N")
    nonzero_vector(r_N, "r_N", "m")   # distinct centres of mass
