"""Magnetic field of the chaser's coil: exact circular loop, its Jacobian, and the dipole model.

Pure CPython (``math`` only), plain floats and tuples: this runs inside the FMUs at every step.

Exact loop
    :func:`loop_field_and_jacobian` (B and its Jacobian; the models' hot path),
    :func:`loop_field`, :func:`loop_field_cyl`, :func:`loop_field_cyl_derivatives`: the field of
    an N-turn filamentary circular loop from the complete elliptic integrals (Simpson et al.
    2001), written so that no cancellation occurs near the axis, in the far field or near the
    wire (Ortner et al. 2023), and evaluated with one Bartky/Bulirsch AGM iteration shared by
    the field and all its derivatives.
Dipole
    :func:`dipole_field_and_jacobian`, :func:`dipole_field`: seed 000 eq (72) and its gradient.
Helpers
    :func:`loop_moment` (``m = N I pi a^2 n``), :func:`elliptic_ke` (K(m), E(m) without scipy).

One function per equation (docs/physics/coil.md, "Implementation"): :func:`_cel_uv` (the AGM),
:func:`_kernel_all` (field and derivatives in cylindrical components), :func:`_pose` (the point
in the loop's frame), :func:`_loop_field_and_jacobian` (Cartesian B and Lambda, the axis and
far-field branches) with the coil's :func:`_loop_constants`, :func:`loop_moment`,
:func:`dipole_field_and_jacobian`; the other public functions are these with their constants
computed or a part of their result.  csrc/coil_field.h is their C mirror, operation for
operation (tests/test_compiled_coil.py: equal bits).

The Jacobian convention is ``Lambda[i][j] = dB_i/dx_j`` [T/m]; in vacuum it is symmetric
(curl-free) and traceless (divergence-free), so the transposed convention is the same matrix.
``MU0 = 4e-7*pi`` exactly, the value seed 000 uses after eq (72).  The 2019 SI value
(CODATA 2022: 1.25663706127e-6) is smaller by 1.3e-10 relative.

See docs/physics/coil.md for the derivation, the measured accuracy and the singular cases.
"""
from __future__ import annotations

from functools import partial
from math import isfinite, pi, sqrt

from .checks import finite_vector
from .vec import Mat3, Vec3

MU0 = 4e-7 * pi
"""Vacuum permeability [N/A^2] as used by seed 000 (text after eq 72): ``4 pi 1e-7`` exactly."""

_HALF_PI = 0.5 * pi
_CEL_TOL = 1.5e-8
"""Relative stop test of the AGM (Bulirsch's ``ca``): convergence is quadratic, so the last
iterate is accurate to ~tol^2, i.e. to the last bit."""
_WIRE_TOL = 1e-13
"""A point whose distance to the wire is below ``_WIRE_TOL * radius`` counts as on the wire."""
_AXIS_TOL = 1e-100
"""Below ``rho < _AXIS_TOL * radius`` the on-axis closed forms are used (no radial direction)."""
_FAR_R2 = 1e18
"""Beyond ``|r| > 1e9 radius`` the loop field equals the dipole field to < 1e-17 relative; the
dipole formulas are used there (the exact ones would overflow near 1e34 radius)."""


# --------------------------------------------------------------------------------------------
# elliptic integrals
# --------------------------------------------------------------------------------------------

def _cel_uv(kc: float) -> tuple[float, float]:
    """The two AGM integrals ``U(kc), V(kc)`` that every loop quantity is a combination of.

    Bulirsch's ``cel(kc, 1, c, s) = c B + s D`` (with ``B = (E - kc^2 K)/m``,
    ``D = (K - E)/m``) equals ``c1 U + s1 V`` after its first Bartky step, with
    ``c1 = c + s`` and ``s1 = 2 (s + kc c)``.  ``U`` and ``V`` are that iteration continued from
    ``(c1, s1) = (1, 0)`` and ``(0, 1)``.  They are positive and smooth, ``U(1) = pi/8``,
    ``V(1) = pi/16``; near the wire (``kc -> 0``) ``U -> 1`` and ``V ~ ln(4/kc)/2``.
    The caller forms ``c1, s1`` analytically, so no leading-order cancellation is left.
    """
    # state after the first step from p = 1: p = em = 1 + kc, previous em g = 1
    p = 1.0 + kc
    em = p
    cu, su = 1.0, 0.0
    cv, sv = 0.0, 1.0
    g = 1.0
    qc = kc
    kk = kc
    while abs(g - qc) > g * _CEL_TOL:
        qc = 2.0 * sqrt(kk)
        kk = em * qc
        g = kk / p
        cu, su = cu + su / p, 2.0 * (su + cu * g)
        cv, sv = cv + sv / p, 2.0 * (sv + cv * g)
        p += g
        g = em
        em += qc
    f = _HALF_PI / (em * (em + p))
    return f * (su + cu * em), f * (sv + cv * em)


def elliptic_ke(m: float) -> tuple[float, float]:
    """Complete elliptic integrals of the first and second kind, parameter convention.

    .. math::
        K(m) = \\int_0^{\\pi/2} \\frac{d\\theta}{\\sqrt{1 - m \\sin^2\\theta}}, \\qquad
        E(m) = \\int_0^{\\pi/2} \\sqrt{1 - m \\sin^2\\theta}\\, d\\theta

    (scipy's ``ellipk(m)``, ``ellipe(m)``), by Bulirsch's ``cel`` (Numer. Math. 13, 1969):
    ``K = 2U + 2(1+k_c)V``, ``E = (1+k_c^2)U + 2k_c(1+k_c)V``, ``k_c = sqrt(1-m)``.

    Parameters
    ----------
    m : float
        Parameter ``k^2``, ``0 <= m < 1``.

    Returns
    -------
    tuple of float
        ``(K, E)``, dimensionless.
    """
    if not (0.0 <= m < 1.0):
        raise ValueError(f"m must be in [0, 1), got {m!r}")
    kc = sqrt(1.0 - m)
    u, v = _cel_uv(kc)
    return 2.0 * u + 2.0 * (1.0 + kc) * v, (1.0 + kc * kc) * u + 2.0 * kc * (1.0 + kc) * v


# --------------------------------------------------------------------------------------------
# exact loop, cylindrical kernels (normalised: lengths in units of the radius)
# --------------------------------------------------------------------------------------------

def _kernel_all(r: float, omr: float, z: float) -> tuple[float, float, float, float, float]:
    """Normalised field and derivatives at ``rho = r a``, ``z = z a``; docs/physics/coil.md (5)-(9).

    The one implementation of the loop field in cylindrical components (5)-(6) and of its
    derivatives (7)-(9), all from the one AGM evaluation :func:`_cel_uv`.  Returns
    ``(q, bz, d, bzz, brho)`` with ``q = B_rho/r``, ``d = dB_rho/dz = dB_z/dr``,
    ``bzz = dB_z/dz``, ``brho = B_rho``; field in units ``mu0 N I/(pi a)``, derivatives in
    ``mu0 N I/(pi a^2)``.  ``omr = 1 - r`` must be computed by the caller as ``(a - rho)/a``
    (exact near the wire); the caller also keeps the point off the wire.
    """
    opr = 1.0 + r
    t = z * z
    a2 = omr * omr + t
    b2 = opr * opr + t
    al = sqrt(a2)
    be = sqrt(b2)
    u, v = _cel_uv(al / be)
    w = -omr * opr                     # r^2 - 1, accurate near the wire
    ww = w * w
    ia2 = 1.0 / a2
    ib2 = 1.0 / b2
    ib3 = ib2 / be
    ial = 1.0 / al
    # field, (5)-(6)
    if r <= 1.0:
        sz = opr * al + omr * be
    else:
        sz = 4.0 * r * t / (opr * al - omr * be)
    q = 4.0 * z * ib3 * (u * ia2 + 2.0 * v * ial / (al + be))
    bz = 2.0 * ib3 * ((t - w) * u * ia2 + sz * v * ial)
    # common factors of the derivatives: c1 = num/(a2^2 b2^2 be), s1 = S/(al^3 b2^2 be)
    ib5 = ib3 * ib2
    ia4b5 = ia2 * ia2 * ib5
    ia3b5 = ia2 * ial * ib5
    # dB_rho/dz = dB_z/dr
    e_ = -2.0 * (ww + t * (w + 2.0))
    o_ = 12.0 * r * t
    p_ = e_ - o_
    q_ = e_ + o_
    if p_ * q_ <= 0.0:
        s_ = al * p_ - be * q_
    else:
        g1 = -w * w * w * w + t * (ww * (4.0 * w + 8.0)
                                + t * ((11.0 * w - 16.0) * w - 16.0 + t * (6.0 * w + 12.0)))
        s_ = 16.0 * r * g1 / (al * p_ + be * q_)
    d = (4.0 * r * (ww - t * (2.0 * w + 4.0 + 3.0 * t))) * ia4b5 * u + s_ * ia3b5 * v
    # dB_z/dz
    e_ = 6.0 * z * (w - t)
    o_ = -2.0 * r * z * (w + t)
    p_ = e_ + o_
    q_ = o_ - e_
    if p_ * q_ <= 0.0:
        s_ = al * p_ - be * q_
    else:
        g2 = t * (t * (t * (3.0 * t + 2.0 * w - 4.0) + (16.0 - 5.0 * w) * w)
                  - ww * (4.0 * w + 16.0))
        s_ = 16.0 * r * g2 / (al * p_ + be * q_)
    bzz = (z * (w * (10.0 * w + 16.0) + t * (4.0 * w - 8.0 - 6.0 * t))) * ia4b5 * u + s_ * ia3b5 * v
    return q, bz, d, bzz, r * q


# --------------------------------------------------------------------------------------------
# input checks
# --------------------------------------------------------------------------------------------

def _check_coil(turns: float, current_A: float, radius_m: float) -> None:
    # inline (not eddybrake.checks): loop_moment calls it on every evaluation
    if not (turns > 0.0 and isfinite(turns)):
        raise ValueError(f"turns must be a finite number > 0, got {turns!r}")
    if not isfinite(current_A):
        raise ValueError(f"current_A must be finite [A], got {current_A!r}")
    if not (radius_m > 0.0 and isfinite(radius_m)):
        raise ValueError(f"radius_m must be a finite length > 0 m, got {radius_m!r}")


def _bad_vectors(**vectors: Vec3) -> ValueError:
    """Raise for the first non-finite vector (naming its component); else the overflow error."""
    for name, vec in vectors.items():
        finite_vector(vec, name)
    return ValueError(f"coordinates too large (overflow): {vectors!r}")


# --------------------------------------------------------------------------------------------
# one coil: its constants, the point's pose in its frame, field and Jacobian
# --------------------------------------------------------------------------------------------

def _loop_constants(turns: float, current_A: float, radius_m: float) -> tuple[float, ...]:
    """The constants of one coil (after its checks), for :func:`_loop_field_and_jacobian`.

    A plain tuple (fast to unpack), in the order of the C mirror's ``coil_loop`` struct
    (csrc/coil_field.h, ``coil_loop_init``).
    """
    if not (turns > 0.0 and radius_m > 0.0 and isfinite(turns * radius_m * current_A)):
        _check_coil(turns, current_A, radius_m)
    nia = turns * current_A
    ia = 1.0 / radius_m
    c = MU0 * nia * ia / pi
    wire = _WIRE_TOL * radius_m
    a2 = radius_m * radius_m
    return (turns, current_A, radius_m, ia,
            c, c * ia,                         # c = mu0 N I/(pi a): field unit; c/a: gradient unit
            wire * wire,                       # on the wire below this squared distance
            _AXIS_TOL * radius_m,              # on the axis below this rho
            _FAR_R2 * a2,                      # dipole beyond this squared distance
            a2, 0.5 * MU0 * nia * a2)          # on the axis: B_z = 0.5 mu0 N I a^2 / (a^2 + z^2)^1.5


def _pose(radius_m: float, wire2: float, centre_N: Vec3, axis_N: Vec3, point_N: Vec3):
    """The point in the loop's cylindrical frame: ``(nx, ny, nz, z, ex, ey, ez, rho)``.

    ``n`` the unit axis, ``z = (x - c).n``, ``(ex, ey, ez) = x - c - z n = rho e_rho`` (not
    normalised), ``rho`` its length.  ``ValueError`` for non-finite input, a zero axis, or a
    point closer to the wire than ``sqrt(wire2)`` (:func:`_loop_constants`).
    """
    nx, ny, nz = axis_N
    dx = point_N[0] - centre_N[0]
    dy = point_N[1] - centre_N[1]
    dz = point_N[2] - centre_N[2]
    nn = nx * nx + ny * ny + nz * nz
    if not isfinite(nn + dx + dy + dz):
        raise _bad_vectors(centre_N=centre_N, axis_N=axis_N, point_N=point_N)
    if nn == 0.0:
        raise ValueError(f"axis_N must be a nonzero vector, got {axis_N!r}")
    if nn != 1.0:
        inv = 1.0 / sqrt(nn)
        nx *= inv
        ny *= inv
        nz *= inv
    z = dx * nx + dy * ny + dz * nz
    ex = dx - z * nx
    ey = dy - z * ny
    ez = dz - z * nz
    rho = sqrt(ex * ex + ey * ey + ez * ez)
    dr = rho - radius_m
    if dr * dr + z * z < wire2:
        raise ValueError(
            f"point_N lies on the wire of the loop (distance to the wire must be >= "
            f"{_WIRE_TOL:g} * radius_m = {_WIRE_TOL * radius_m:g} m, got "
            f"{sqrt(dr * dr + z * z):g} m; point_N={point_N!r})")
    return nx, ny, nz, z, ex, ey, ez, rho


def _loop_field_and_jacobian(k: tuple[float, ...], centre_N: Vec3, axis_N: Vec3,
                             point_N: Vec3) -> tuple[Vec3, Mat3]:
    """:func:`loop_field_and_jacobian` of the coil whose constants ``k`` are those of
    :func:`_loop_constants`: the one implementation of the Cartesian field and Jacobian (11).

    Mirrored operation for operation by ``coil_loop_field_and_jacobian`` (csrc/coil_field.h).
    """
    turns, current_A, radius_m, ia, c, cg, wire2, rho_axis, far2, a2, bz_axis = k
    nx, ny, nz, z, ex, ey, ez, rho = _pose(radius_m, wire2, centre_N, axis_N, point_N)
    if rho < rho_axis:                 # on the axis: closed forms (3), no e_rho
        s = a2 + z * z
        bz = bz_axis / (s * sqrt(s))
        bzz = -3.0 * z * bz / s
        q = -0.5 * bzz
        cn = bzz - q
        lxy = cn * nx * ny
        lxz = cn * nx * nz
        lyz = cn * ny * nz
        return ((bz * nx, bz * ny, bz * nz),
                ((q + cn * nx * nx, lxy, lxz),
                 (lxy, q + cn * ny * ny, lyz),
                 (lxz, lyz, q + cn * nz * nz)))
    if rho * rho + z * z > far2:       # far away: the dipole (12)-(13)
        return dipole_field_and_jacobian(loop_moment(turns, current_A, radius_m, (nx, ny, nz)),
                                         (ex + z * nx, ey + z * ny, ez + z * nz))
    q, bz, d, bzz, brho = _kernel_all(rho * ia, (radius_m - rho) * ia, z * ia)
    irho = 1.0 / rho
    ex *= irho
    ey *= irho
    ez *= irho
    brho *= c
    bz *= c
    q *= cg
    d *= cg
    bzz *= cg
    am = -(q + q + bzz)                # dB_rho/drho - B_rho/rho, by (10)
    cn = bzz - q
    # (11): Lambda_ij = q delta_ij + am e_i e_j + cn n_i n_j + d (e_i n_j + n_i e_j)
    aex, aey, aez = am * ex, am * ey, am * ez
    cnx, cny, cnz = cn * nx, cn * ny, cn * nz
    dex, dey, dez = d * ex, d * ey, d * ez
    lxx = q + aex * ex + cnx * nx + 2.0 * dex * nx
    lyy = q + aey * ey + cny * ny + 2.0 * dey * ny
    lzz = q + aez * ez + cnz * nz + 2.0 * dez * nz
    lxy = aex * ey + cnx * ny + dex * ny + dey * nx
    lxz = aex * ez + cnx * nz + dex * nz + dez * nx
    lyz = aey * ez + cny * nz + dey * nz + dez * ny
    return ((brho * ex + bz * nx, brho * ey + bz * ny, brho * ez + bz * nz),
            ((lxx, lxy, lxz), (lxy, lyy, lyz), (lxz, lyz, lzz)))


# --------------------------------------------------------------------------------------------
# public API: exact loop
# --------------------------------------------------------------------------------------------

def loop_moment(turns: float, current_A: float, radius_m: float, axis_N: Vec3) -> Vec3:
    """Magnetic moment of an N-turn circular loop.

    .. math:: \\vec m = N I \\pi a^2 \\hat n

    (right-hand rule: current counter-clockwise seen from the tip of ``axis_N``); with the
    seed 000 baseline coil (a = 1.65 m, N = 500, I = 115 A), ``|m| = 4.918e5 A m^2``.

    Parameters
    ----------
    turns : float
        Number of turns N, > 0.
    current_A : float
        Current I [A] (sign gives the sense about the axis).
    radius_m : float
        Loop radius a [m], > 0.
    axis_N : Vec3
        Loop axis (any nonzero length; normalised here), frame N.

    Returns
    -------
    Vec3
        Magnetic moment [A m^2], frame N.
    """
    _check_coil(turns, current_A, radius_m)
    nx, ny, nz = axis_N
    nn = nx * nx + ny * ny + nz * nz
    if not isfinite(nn):
        raise _bad_vectors(axis_N=axis_N)
    if nn == 0.0:
        raise ValueError(f"axis_N must be a nonzero vector, got {axis_N!r}")
    k = turns * current_A * pi * radius_m * radius_m / sqrt(nn)
    return (k * nx, k * ny, k * nz)


def _cyl(turns: float, current_A: float, radius_m: float, rho_m: float,
         z_m: float) -> tuple[tuple[float, ...], tuple[float, float, float, float, float]]:
    """Checks of :func:`loop_field_cyl` and :func:`loop_field_cyl_derivatives`; the coil's
    constants and :func:`_kernel_all` at the point."""
    k = _loop_constants(turns, current_A, radius_m)
    if not (rho_m >= 0.0 and isfinite(rho_m)):
        raise ValueError(f"rho_m must be a finite distance >= 0 m, got {rho_m!r}")
    if not isfinite(z_m):
        raise ValueError(f"z_m must be finite [m], got {z_m!r}")
    dr = rho_m - radius_m
    if dr * dr + z_m * z_m < k[6]:
        raise ValueError(f"(rho_m, z_m) = ({rho_m!r}, {z_m!r}) lies on the wire of the loop "
                         f"(radius_m = {radius_m!r})")
    ia = k[3]
    return k, _kernel_all(rho_m * ia, (radius_m - rho_m) * ia, z_m * ia)


def loop_field_cyl(turns: float, current_A: float, radius_m: float,
                   rho_m: float, z_m: float) -> tuple[float, float]:
    """Exact field of an N-turn circular current loop in its cylindrical coordinates.

    .. math::
        B_\\rho &= \\frac{\\mu_0 N I}{\\pi a}\\,\\frac{z}{2\\alpha^2\\beta\\,\\rho}
                   \\left[(1+\\rho^2+z^2)E(k^2) - \\alpha^2 K(k^2)\\right] \\\\
        B_z &= \\frac{\\mu_0 N I}{\\pi a}\\,\\frac{1}{2\\alpha^2\\beta}
                   \\left[(1-\\rho^2-z^2)E(k^2) + \\alpha^2 K(k^2)\\right]

    in lengths normalised by ``a``, with ``alpha^2 = (1-rho)^2 + z^2``,
    ``beta^2 = (1+rho)^2 + z^2``, ``k^2 = 1 - alpha^2/beta^2`` (Simpson, Lane, Immer &
    Youngquist 2001, NASA NTRS 20010038494, cylindrical form).  Evaluated in the
    cancellation-free form ``c1 U + s1 V`` of :func:`_cel_uv` (Bulirsch 1969; same idea as
    Ortner et al., Magnetism 3(1) 2023) by :func:`_kernel_all`, so it is accurate to ~1e-15
    relative on the axis, far away and near the wire.  On the axis
    ``B_z = mu0 N I a^2 / (2 (a^2+z^2)^{3/2})``.

    Parameters
    ----------
    turns, current_A, radius_m : float
        N (> 0), I [A], a [m] (> 0).
    rho_m : float
        Distance from the axis [m], >= 0.
    z_m : float
        Axial coordinate from the loop's centre along its axis [m].

    Returns
    -------
    tuple of float
        ``(B_rho, B_z)`` [T]; ``B_phi = 0``.
    """
    k, (_, bz, _, _, brho) = _cyl(turns, current_A, radius_m, rho_m, z_m)
    c = k[4]
    return c * brho, c * bz


def loop_field_cyl_derivatives(
        turns: float, current_A: float, radius_m: float, rho_m: float,
        z_m: float) -> tuple[float, float, float, float, float]:
    """Exact loop field and its cylindrical derivatives (formulation of :func:`loop_field_cyl`).

    .. math::
        \\frac{\\partial B_\\rho}{\\partial z} = \\frac{\\partial B_z}{\\partial \\rho}, \\qquad
        \\frac{\\partial B_\\rho}{\\partial \\rho} = -\\frac{B_\\rho}{\\rho}
            - \\frac{\\partial B_z}{\\partial z}

    (curl-free and divergence-free in vacuum).  ``B_rho/rho``, ``dB_rho/dz`` and ``dB_z/dz``
    come from differentiating Simpson et al. (2001) with ``dK/dm = B/(2 k_c^2)``,
    ``dE/dm = -D/2``, each rewritten as ``c1 U + s1 V`` with cancellation-free ``c1, s1``
    (docs/physics/coil.md).  On the axis ``dB_z/dz = -3 z B_z/(a^2+z^2)``,
    ``B_rho/rho = -dB_z/dz / 2`` and ``dB_rho/dz = 0``.

    Parameters
    ----------
    turns, current_A, radius_m, rho_m, z_m : float
        As :func:`loop_field_cyl`.

    Returns
    -------
    tuple of float
        ``(B_rho, B_z, B_rho/rho, dB_rho/dz, dB_z/dz)``: [T, T, T/m, T/m, T/m].
    """
    k, (q, bz, d, bzz, brho) = _cyl(turns, current_A, radius_m, rho_m, z_m)
    c, cg = k[4], k[5]
    return c * brho, c * bz, cg * q, cg * d, cg * bzz


def loop_field(turns: float, current_A: float, radius_m: float,
               centre_N: Vec3, axis_N: Vec3, point_N: Vec3) -> Vec3:
    """Exact magnetic field of an N-turn circular current loop at a point, any pose.

    .. math:: \\vec B = B_\\rho(\\rho, z)\\,\\hat e_\\rho + B_z(\\rho, z)\\,\\hat n, \\quad
              z = (\\vec x - \\vec c)\\cdot\\hat n, \\quad
              \\rho\\,\\hat e_\\rho = \\vec x - \\vec c - z\\hat n

    with ``B_rho, B_z`` of :func:`loop_field_cyl` (Simpson et al. 2001).  Used for the
    coil of the chaser in place of the dipole of seed 000 eq (72), to which it tends as
    ``(a/r)^2``.  On the axis the closed form ``B = mu0 N I a^2/(2(a^2+z^2)^{3/2}) n`` is used;
    beyond ``1e9 a`` the dipole (equal there to < 1e-17).  The field part of
    :func:`loop_field_and_jacobian` (one implementation; the Jacobian costs ~30 % more).

    Parameters
    ----------
    turns : float
        Number of turns N, > 0.
    current_A : float
        Current I [A]; positive is counter-clockwise about ``axis_N`` (moment along it).
    radius_m : float
        Loop radius a [m], > 0.
    centre_N : Vec3
        Centre of the loop [m], frame N.
    axis_N : Vec3
        Loop axis, frame N (normalised here; must be nonzero).
    point_N : Vec3
        Field point [m], frame N; not on the wire (distance >= 1e-13 a).

    Returns
    -------
    Vec3
        B [T], frame N.

    Raises
    ------
    ValueError
        Non-positive ``turns`` or ``radius_m``, zero ``axis_N``, non-finite input, point on
        the wire.
    """
    return _loop_field_and_jacobian(_loop_constants(turns, current_A, radius_m), centre_N, axis_N,
                                    point_N)[0]


def loop_field_and_jacobian(turns: float, current_A: float, radius_m: float,
                            centre_N: Vec3, axis_N: Vec3, point_N: Vec3) -> tuple[Vec3, Mat3]:
    """Exact loop field and its Jacobian at a point, sharing one elliptic-integral evaluation.

    .. math::
        \\mathbf\\Lambda = \\frac{\\partial \\vec B}{\\partial \\vec x}
        = \\frac{B_\\rho}{\\rho}(\\mathbf 1 - \\hat n\\hat n^T)
        + \\Big(\\frac{\\partial B_\\rho}{\\partial\\rho} - \\frac{B_\\rho}{\\rho}\\Big)
          \\hat e_\\rho \\hat e_\\rho^T
        + \\frac{\\partial B_z}{\\partial z}\\hat n\\hat n^T
        + \\frac{\\partial B_\\rho}{\\partial z}(\\hat e_\\rho\\hat n^T + \\hat n\\hat e_\\rho^T)

    with the cylindrical derivatives of :func:`loop_field_cyl_derivatives`.  This is the
    Jacobian tensor Lambda of seed 000 eq (7) (the MTT force ``F = Lambda M_eff (omega x B)``),
    symmetric and traceless by construction.  On the axis (``rho -> 0``) the
    ``e_rho`` terms vanish and the closed forms are used.  The body is
    :func:`_loop_field_and_jacobian` with the coil's :func:`_loop_constants`.

    Parameters
    ----------
    turns, current_A, radius_m, centre_N, axis_N, point_N
        As :func:`loop_field`.

    Returns
    -------
    tuple
        ``(B_N, Lambda_N)``: B [T] and ``Lambda[i][j] = dB_i/dx_j`` [T/m], frame N.
    """
    return _loop_field_and_jacobian(_loop_constants(turns, current_A, radius_m), centre_N, axis_N,
                                    point_N)


def loop_field_and_jacobian_fn(turns: float, current_A: float, radius_m: float):
    """:func:`loop_field_and_jacobian` of one coil as a function of its pose and the point.

    ``loop_field_and_jacobian_fn(N, I, a)(centre_N, axis_N, point_N)`` is
    ``loop_field_and_jacobian(N, I, a, centre_N, axis_N, point_N)``, bit for bit (the same
    function, :func:`_loop_field_and_jacobian`, with the coil's constants computed once here).
    ``ValueError`` for a bad coil here, for a bad pose or point at the call.

    Returns
    -------
    callable
        ``(centre_N, axis_N, point_N) -> (B_N, Lambda_N)``.
    """
    return partial(_loop_field_and_jacobian, _loop_constants(turns, current_A, radius_m))


# --------------------------------------------------------------------------------------------
# public API: dipole
# --------------------------------------------------------------------------------------------

def dipole_field(moment_N: Vec3, r_N: Vec3) -> Vec3:
    """Field of a point magnetic dipole, seed 000 eq (72).

    .. math:: \\vec B = \\frac{\\mu_0}{4\\pi}\\left[\\frac{3(\\vec m\\cdot\\vec r)\\vec r}{r^5}
              - \\frac{\\vec m}{r^3}\\right]

    with ``mu0 = 4 pi 1e-7`` (seed 000 after eq 72).  For the coil, ``m`` is
    :func:`loop_moment`.  The field part of :func:`dipole_field_and_jacobian` (one
    implementation).

    Parameters
    ----------
    moment_N : Vec3
        Magnetic moment m [A m^2], frame N.
    r_N : Vec3
        Field point relative to the dipole [m], frame N; nonzero.

    Returns
    -------
    Vec3
        B [T], frame N.
    """
    return dipole_field_and_jacobian(moment_N, r_N)[0]


def dipole_field_and_jacobian(moment_N: Vec3, r_N: Vec3) -> tuple[Vec3, Mat3]:
    """Dipole field (seed 000 eq 72) and its Jacobian, analytically.

    .. math::
        \\Lambda_{ij} = \\frac{\\partial B_i}{\\partial r_j}
        = \\frac{3\\mu_0}{4\\pi r^5}\\left[m_i r_j + m_j r_i + (\\vec m\\cdot\\vec r)\\delta_{ij}
          - \\frac{5(\\vec m\\cdot\\vec r) r_i r_j}{r^2}\\right]

    the gradient of eq (72); contracted with a second dipole it gives seed 000 eq (10)/(73).
    Symmetric and traceless.  Mirrored by ``coil_dipole_field_and_jacobian``
    (csrc/coil_field.h).

    Parameters
    ----------
    moment_N, r_N : Vec3
        As :func:`dipole_field`.

    Returns
    -------
    tuple
        ``(B_N, Lambda_N)``: B [T] and ``Lambda[i][j] = dB_i/dr_j`` [T/m], frame N.
    """
    rx, ry, rz = r_N
    mx, my, mz = moment_N
    r2 = rx * rx + ry * ry + rz * rz
    if not isfinite(r2 + mx + my + mz):
        raise _bad_vectors(moment_N=moment_N, r_N=r_N)
    if r2 == 0.0:
        raise ValueError(f"r_N must be nonzero (the dipole field is singular at the dipole), "
                         f"got {r_N!r}")
    ir2 = 1.0 / r2
    k = 1e-7 * ir2 / sqrt(r2)                 # mu0/(4 pi) / r^3
    mr = mx * rx + my * ry + mz * rz
    f = 3.0 * mr * ir2
    g = 3.0 * k * ir2                         # 3 mu0/(4 pi r^5)
    h = 5.0 * mr * ir2
    hx, hy, hz = h * rx, h * ry, h * rz
    lxx = g * (2.0 * mx * rx + mr - hx * rx)
    lyy = g * (2.0 * my * ry + mr - hy * ry)
    lzz = g * (2.0 * mz * rz + mr - hz * rz)
    lxy = g * (mx * ry + my * rx - hx * ry)
    lxz = g * (mx * rz + mz * rx - hx * rz)
    lyz = g * (my * rz + mz * ry - hy * rz)
    return ((k * (f * rx - mx), k * (f * ry - my), k * (f * rz - mz)),
            ((lxx, lxy, lxz), (lxy, lyy, lyz), (lxz, lyz, lzz)))
