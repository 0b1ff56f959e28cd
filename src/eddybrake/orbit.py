"""Two-body orbit: point-mass gravity, classical orbital elements, local orbital frame.

Plain floats and the standard library only (runs inside the FMUs).  Frames: N = ECI (inertial),
R = local orbital frame RSW (radial, along-track, cross-track), see :func:`dcm_RN`; it is not
the orbital frame O of seed 001 §2 (x0 nadir, y0 along v, z0 = -h/|h|), which is
``eddybrake.energy.dcm_NO``.  SI units throughout; the paper's
value of the Earth's gravitational parameter (seed 000, text after eq 22) is the default.

Element conventions (``docs/physics/orbit.md``):

* ``(a, e, i, raan, argp, nu)``: semi-major axis [m], eccentricity [-], inclination [rad] in
  [0, pi], right ascension of the ascending node [rad], argument of perigee [rad], true anomaly
  [rad]; angles returned by :func:`state_to_elements` are in [0, 2 pi).
* circular orbit (e below ``E_CIRCULAR``): ``argp := 0`` and ``nu`` is the argument of latitude
  (angle from the ascending node to the position);
* equatorial orbit (i below ``I_EQUATORIAL`` or above pi - ``I_EQUATORIAL``): ``raan := 0`` and
  the angles are measured from the ECI x axis (so ``argp`` is the longitude of perigee);
* circular and equatorial: ``raan := 0``, ``argp := 0`` and ``nu`` is the true longitude;
* for a retrograde equatorial orbit (i = pi) the angles measured from x grow clockwise seen from
  +z (the direction of motion), consistent with ``raan = 0, i = pi`` in :func:`elements_to_state`.
"""
from __future__ import annotations

import math
from .checks import finite_float, finite_vector, positive_float
from .vec import Mat3, Vec3

MU_EARTH = 398600.44e9
"""Earth's gravitational parameter [m^3/s^2], the value of seed 000 (text after eq 22)."""

R_EARTH = 6378.137e3
"""Earth's equatorial radius [m] (WGS-84), for altitudes."""

E_CIRCULAR = 1e-11
"""Eccentricity below which :func:`state_to_elements` treats the orbit as circular."""

I_EQUATORIAL = 1e-11
"""Inclination [rad] within which of 0 or pi :func:`state_to_elements` treats the orbit as
equatorial."""

_TWO_PI = 2.0 * math.pi

Elements = tuple[float, float, float, float, float, float]


def _mu(mu: float) -> float:
    return positive_float(mu, "mu", "m^3/s^2")


def _wrap(angle: float) -> float:
    """Angle in [0, 2 pi)."""
    a = math.fmod(angle, _TWO_PI)
    if a < 0.0:
        a += _TWO_PI
    return 0.0 if a >= _TWO_PI else a


# --- gravity -------------------------------------------------------------------------------

def _gravity_coefficient(r_N: Vec3, mu: float) -> float:
    """:math:`-\\mu/|\\vec r|^3` [1/s^2] of :func:`gravity_acceleration` and
    :func:`gravity_force` for ``mu != 0``, with their checks."""
    if not mu > 0.0:
        raise ValueError(f"mu must be >= 0 m^3/s^2, got {mu}")
    x, y, z = r_N
    r2 = x * x + y * y + z * z
    if r2 == 0.0:
        raise ValueError("gravity_acceleration: r_N must be non-zero (the centre of the Earth), "
                         "got (0, 0, 0)")
    return -mu / (r2 * math.sqrt(r2))


def gravity_acceleration(r_N: Vec3, mu: float = MU_EARTH) -> Vec3:
    """Point-mass gravity acceleration.

    .. math:: \\vec g = -\\mu \\frac{\\vec r}{|\\vec r|^3}

    seed 000 eq (22) divided by the mass (:math:`\\vec F_{gi} = m_i \\vec g(\\vec r_i)`).

    Parameters
    ----------
    r_N : Vec3
        Position relative to the Earth's centre, ECI components [m].
    mu : float
        Gravitational parameter [m^3/s^2], >= 0; ``mu = 0`` switches gravity off (returns the
        zero vector, also at r = 0).

    Returns
    -------
    Vec3
        Acceleration, ECI components [m/s^2].

    Raises
    ------
    ValueError
        ``mu < 0`` (or NaN), or ``r_N = 0`` with ``mu > 0``.
    """
    if mu == 0.0:
        return (0.0, 0.0, 0.0)
    x, y, z = r_N
    k = _gravity_coefficient(r_N, mu)
    return (k * x, k * y, k * z)


def gravity_force(r_N: Vec3, mass_kg: float, mu: float = MU_EARTH) -> Vec3:
    """Point-mass gravity force :math:`\\vec F_g = -\\mu m \\vec r / r^3` [N], seed 000 eq (22).

    Evaluated as :math:`((-\\mu/r^3)\\,m)\\,\\vec r` (one scale of the position, the association
    of the pre-issue-17 ``TargetModel``, commit a944a7d: same bits as that code).

    Parameters
    ----------
    r_N : Vec3
        Position relative to the Earth's centre, ECI components [m].
    mass_kg : float
        Mass of the body [kg] (not checked: hot path).
    mu : float
        Gravitational parameter [m^3/s^2], >= 0 (0 = off).

    Returns
    -------
    Vec3
        Force, ECI components [N].
    """
    if mu == 0.0:
        return (0.0, 0.0, 0.0)
    x, y, z = r_N
    k = _gravity_coefficient(r_N, mu) * mass_kg
    return (k * x, k * y, k * z)


# --- scalar relations ----------------------------------------------------------------------

def mean_motion(a_m: float, mu: float = MU_EARTH) -> float:
    """Mean motion of an ellipse; the orbital rate of a circular orbit, seed 001 eq (3).

    .. math:: n = \\frac{2\\pi}{T} = \\sqrt{\\frac{\\mu}{a^3}}

    (Kepler's third law).  On a circular orbit ``a`` is the radius R of seed 001 eq (3) and
    ``n`` the rate at which its orbital frame turns, :math:`\\vec\\omega_{0i} = -n\\vec k_0`.

    Parameters
    ----------
    a_m : float
        Semi-major axis (orbit radius for a circular orbit) [m], > 0.
    mu : float, optional
        Gravitational parameter [m^3/s^2], > 0; default ``MU_EARTH`` (seed 000).

    Returns
    -------
    float
        n [rad/s].

    Raises
    ------
    ValueError
        ``a_m`` or ``mu`` not finite and > 0.
    """
    a = positive_float(a_m, "a_m", "m")
    return math.sqrt(_mu(mu) / (a * a * a))


def orbital_period(a_m: float, mu: float = MU_EARTH) -> float:
    """Orbital period :math:`T = 2\\pi \\sqrt{a^3/\\mu}` [s] (Kepler's third law), ``a_m`` > 0
    [m]."""
    return _TWO_PI / mean_motion(a_m, mu)


def specific_energy(r_N: Vec3, v_N: Vec3, mu: float = MU_EARTH) -> float:
    """Specific orbital energy :math:`\\varepsilon = v^2/2 - \\mu/r` [J/kg] (vis-viva:
    :math:`\\varepsilon = -\\mu/(2a)`)."""
    x, y, z = r_N
    r = math.sqrt(x * x + y * y + z * z)
    if r == 0.0:
        raise ValueError("specific_energy: r_N must be non-zero, got (0, 0, 0)")
    return 0.5 * (v_N[0] * v_N[0] + v_N[1] * v_N[1] + v_N[2] * v_N[2]) - mu / r


def specific_angular_momentum(r_N: Vec3, v_N: Vec3) -> Vec3:
    """Specific angular momentum :math:`\\vec h = \\vec r \\times \\vec v` [m^2/s], ECI."""
    return (r_N[1] * v_N[2] - r_N[2] * v_N[1],
            r_N[2] * v_N[0] - r_N[0] * v_N[2],
            r_N[0] * v_N[1] - r_N[1] * v_N[0])


# --- classical elements --------------------------------------------------------------------

def elements_to_state(a_m: float, e: float, i_rad: float, raan_rad: float, argp_rad: float,
                      nu_rad: float, mu: float = MU_EARTH) -> tuple[Vec3, Vec3]:
    """ECI position and velocity of an elliptic orbit from its classical elements.

    .. math::
        p = a(1 - e^2),\\quad r = \\frac{p}{1 + e\\cos\\nu},\\quad
        \\vec r = r(\\cos\\nu\\,\\hat P + \\sin\\nu\\,\\hat Q),\\quad
        \\vec v = \\sqrt{\\mu/p}\\,(-\\sin\\nu\\,\\hat P + (e + \\cos\\nu)\\,\\hat Q)

    with the perifocal axes :math:`\\hat P, \\hat Q` = first two columns of
    :math:`R_3(\\Omega) R_1(i) R_3(\\omega)` (Vallado, *Fundamentals of Astrodynamics*, 4th ed.,
    algorithm 10 COE2RV).  The circular / equatorial conventions of :func:`state_to_elements`
    are the natural reading here: with ``e = 0`` ``argp + nu`` is the argument of latitude, with
    ``i = 0`` ``raan + argp + nu`` is the true longitude, so any split round-trips.

    Parameters
    ----------
    a_m : float
        Semi-major axis [m], > 0.
    e : float
        Eccentricity [-], 0 <= e < 1 (ellipses only).
    i_rad : float
        Inclination [rad], 0 <= i <= pi.
    raan_rad, argp_rad, nu_rad : float
        Right ascension of the ascending node, argument of perigee, true anomaly [rad], finite.
    mu : float
        Gravitational parameter [m^3/s^2], > 0.

    Returns
    -------
    (Vec3, Vec3)
        ``r_N`` [m], ``v_N`` [m/s].

    Raises
    ------
    ValueError
        Non-finite input, ``a_m <= 0``, ``e`` outside [0, 1) (parabolic and hyperbolic orbits
        are not supported), ``i_rad`` outside [0, pi], ``mu <= 0``.
    """
    a = finite_float(a_m, "a_m", "m")
    e = finite_float(e, "e")
    inc = finite_float(i_rad, "i_rad", "rad")
    raan = finite_float(raan_rad, "raan_rad", "rad")
    argp = finite_float(argp_rad, "argp_rad", "rad")
    nu = finite_float(nu_rad, "nu_rad", "rad")
    mu = _mu(mu)
    if not a > 0.0:
        raise ValueError(f"a_m must be > 0 m (elliptic orbits only), got {a}")
    if not 0.0 <= e < 1.0:
        raise ValueError(f"e must be in [0, 1) (elliptic orbits only; parabolic e = 1 and "
                         f"hyperbolic e > 1 are not supported), got {e}")
    if not 0.0 <= inc <= math.pi:
        raise ValueError(f"i_rad must be in [0, pi] rad, got {inc}")
    p = a * (1.0 - e * e)
    co, so = math.cos(raan), math.sin(raan)
    ci, si = math.cos(inc), math.sin(inc)
    cw, sw = math.cos(argp), math.sin(argp)
    # perifocal unit vectors P (to perigee) and Q (90 deg ahead in the orbit plane)
    px, py, pz = co * cw - so * sw * ci, so * cw + co * sw * ci, sw * si
    qx, qy, qz = -co * sw - so * cw * ci, -so * sw + co * cw * ci, cw * si
    cn, sn = math.cos(nu), math.sin(nu)
    r = p / (1.0 + e * cn)
    rc, rs = r * cn, r * sn
    k = math.sqrt(mu / p)
    vp, vq = -k * sn, k * (e + cn)
    return ((rc * px + rs * qx, rc * py + rs * qy, rc * pz + rs * qz),
            (vp * px + vq * qx, vp * py + vq * qy, vp * pz + vq * qz))


def state_to_elements(r_N: Vec3, v_N: Vec3, mu: float = MU_EARTH) -> Elements:
    """Classical orbital elements of an ECI state (robust for circular and equatorial orbits).

    .. math::
        \\vec h = \\vec r\\times\\vec v,\\quad \\vec n = \\hat z\\times\\vec h,\\quad
        \\vec e = \\frac{(v^2 - \\mu/r)\\,\\vec r - (\\vec r\\cdot\\vec v)\\,\\vec v}{\\mu},\\quad
        a = -\\frac{\\mu}{2\\varepsilon},\\quad \\varepsilon = \\frac{v^2}2 - \\frac\\mu r

    :math:`i = \\operatorname{atan2}(|\\vec h_{xy}|, h_z)`,
    :math:`\\Omega = \\operatorname{atan2}(n_y, n_x)`, the argument of latitude
    :math:`u = \\operatorname{atan2}(z/\\sin i,\\ x\\cos\\Omega + y\\sin\\Omega)` and the true
    anomaly :math:`\\nu = \\operatorname{atan2}(h(\\vec r\\cdot\\vec v)/(\\mu r),\\ h^2/(\\mu r) -
    1)` (i.e. :math:`e\\sin\\nu` and :math:`e\\cos\\nu`); then :math:`\\omega = u - \\nu`
    (Vallado algorithm 9 RV2COE, rewritten with atan2 so that no quadrant checks and no arccos of
    rounded cosines are needed).  Special cases (conventions of the module docstring):

    * circular, :math:`e <` ``E_CIRCULAR``: :math:`\\omega := 0`, :math:`\\nu := u`;
    * equatorial, :math:`\\sin i <` ``I_EQUATORIAL``: :math:`\\Omega := 0` and
      :math:`u := \\operatorname{atan2}(y, x)` (prograde) or :math:`\\operatorname{atan2}(-y, x)`
      (retrograde, i = pi); :math:`\\omega = u - \\nu` is then the longitude of perigee;
    * both: :math:`\\Omega = \\omega = 0`, :math:`\\nu` = true longitude.

    Non-elliptic states are not rejected: a hyperbola returns ``a < 0`` (from the energy) and
    ``e > 1``; an exactly parabolic state (zero energy) returns ``a = nan`` and ``e`` = 1 to
    rounding.  So ``a >= 0`` only for ellipses.  :func:`elements_to_state` accepts ellipses only.

    Parameters
    ----------
    r_N : Vec3
        Position, ECI [m], non-zero.
    v_N : Vec3
        Velocity, ECI [m/s], not parallel to ``r_N``.
    mu : float
        Gravitational parameter [m^3/s^2], > 0.

    Returns
    -------
    tuple
        ``(a [m], e [-], i [rad], raan [rad], argp [rad], nu [rad])``, angles in [0, 2 pi)
        (``i`` in [0, pi]).

    Raises
    ------
    ValueError
        Non-finite input, ``r_N = 0``, or rectilinear motion (``r x v = 0``: no orbit plane).
    """
    x, y, z = finite_vector(r_N, "r_N", 3, "m")
    vx, vy, vz = finite_vector(v_N, "v_N", 3, "m/s")
    mu = _mu(mu)
    r = math.sqrt(x * x + y * y + z * z)
    if r == 0.0:
        raise ValueError("r_N must be non-zero, got (0, 0, 0)")
    v2 = vx * vx + vy * vy + vz * vz
    rv = x * vx + y * vy + z * vz
    hx, hy, hz = y * vz - z * vy, z * vx - x * vz, x * vy - y * vx
    hxy = math.hypot(hx, hy)
    h = math.hypot(hxy, hz)
    if not h > 1e-14 * r * math.sqrt(v2):
        raise ValueError(f"rectilinear motion: r_N x v_N = 0 (no orbit plane), r_N = {r_N}, "
                         f"v_N = {v_N}")
    energy = 0.5 * v2 - mu / r
    a = -mu / (2.0 * energy) if energy != 0.0 else math.nan
    k1 = (v2 - mu / r) / mu
    k2 = rv / mu
    ex, ey, ez = k1 * x - k2 * vx, k1 * y - k2 * vy, k1 * z - k2 * vz
    e = math.sqrt(ex * ex + ey * ey + ez * ez)
    inc = math.atan2(hxy, hz)
    # true anomaly from e cos(nu) = p/r - 1 and e sin(nu) = h (r.v) / (mu r)
    nu = math.atan2(h * rv / (mu * r), h * h / (mu * r) - 1.0)
    if hxy > I_EQUATORIAL * h:                         # inclined: node line defined
        raan = math.atan2(hx, -hy)                     # n = z x h = (-hy, hx, 0)
        co, so = math.cos(raan), math.sin(raan)
        u = math.atan2(z * h / hxy, x * co + y * so)   # sin i = hxy / h
    else:                                              # equatorial
        raan = 0.0
        inc = 0.0 if hz > 0.0 else math.pi
        u = math.atan2(y, x) if hz > 0.0 else math.atan2(-y, x)
    if e < E_CIRCULAR:
        argp = 0.0
        nu = u
    else:
        argp = u - nu
    return (a, e, inc, _wrap(raan), _wrap(argp), _wrap(nu))


# --- convenience ---------------------------------------------------------------------------

def circular_orbit_state(altitude_m: float, inclination_rad: float = 0.0, raan_rad: float = 0.0,
                         arg_latitude_rad: float = 0.0, mu: float = MU_EARTH,
                         body_radius_m: float = R_EARTH) -> tuple[Vec3, Vec3]:
    """ECI state on a circular orbit of the given altitude.

    .. math:: a = R_\\oplus + h,\\quad |\\vec v| = \\sqrt{\\mu / a}

    Parameters
    ----------
    altitude_m : float
        Altitude above ``body_radius_m`` [m]; the radius ``a`` must be > 0.
    inclination_rad : float
        Inclination [rad] in [0, pi].
    raan_rad : float
        Right ascension of the ascending node [rad].
    arg_latitude_rad : float
        Argument of latitude (from the ascending node, or from the x axis if equatorial) [rad].
    mu : float
        Gravitational parameter [m^3/s^2], > 0.
    body_radius_m : float
        Reference radius [m], default ``R_EARTH``.

    Returns
    -------
    (Vec3, Vec3)
        ``r_N`` [m], ``v_N`` [m/s].
    """
    a = (finite_float(body_radius_m, "body_radius_m", "m")
         + finite_float(altitude_m, "altitude_m", "m"))
    if not a > 0.0:
        raise ValueError(f"altitude_m must be > -body_radius_m = {-body_radius_m} m, got "
                         f"{altitude_m}")
    return elements_to_state(a, 0.0, inclination_rad, raan_rad, 0.0, arg_latitude_rad, mu)


def perigee_apogee_elements(perigee_altitude_m: float, apogee_altitude_m: float,
                            body_radius_m: float = R_EARTH) -> tuple[float, float]:
    """Semi-major axis and eccentricity from perigee and apogee altitudes.

    .. math:: r_p = R + h_p,\\ r_a = R + h_a,\\quad a = \\frac{r_p + r_a}2,\\quad
              e = \\frac{r_a - r_p}{r_a + r_p}

    Parameters
    ----------
    perigee_altitude_m, apogee_altitude_m : float
        Altitudes above ``body_radius_m`` [m], ``0 < R + h_p <= R + h_a``.
    body_radius_m : float
        Reference radius [m].

    Returns
    -------
    (float, float)
        ``a`` [m], ``e`` [-].
    """
    radius = finite_float(body_radius_m, "body_radius_m", "m")
    rp = radius + finite_float(perigee_altitude_m, "perigee_altitude_m", "m")
    ra = radius + finite_float(apogee_altitude_m, "apogee_altitude_m", "m")
    if not rp > 0.0:
        raise ValueError(f"perigee_altitude_m must be > -body_radius_m = {-radius} m, "
                         f"got {perigee_altitude_m}")
    if not ra >= rp:
        raise ValueError(f"apogee_altitude_m must be >= perigee_altitude_m = "
                         f"{perigee_altitude_m} m, got {apogee_altitude_m}")
    return 0.5 * (rp + ra), (ra - rp) / (ra + rp)


def state_from_perigee_apogee(perigee_altitude_m: float, apogee_altitude_m: float,
                              inclination_rad: float = 0.0, raan_rad: float = 0.0,
                              argp_rad: float = 0.0, nu_rad: float = 0.0, mu: float = MU_EARTH,
                              body_radius_m: float = R_EARTH) -> tuple[Vec3, Vec3]:
    """ECI state of an ellipse given by perigee and apogee altitudes (e.g. GTO 250 x 35786 km).

    :func:`perigee_apogee_elements` then :func:`elements_to_state`; ``nu_rad = 0`` is the
    perigee.

    Parameters
    ----------
    perigee_altitude_m, apogee_altitude_m : float
        Altitudes [m] above ``body_radius_m``.
    inclination_rad, raan_rad, argp_rad, nu_rad : float
        Orientation and position on the orbit [rad].
    mu : float
        Gravitational parameter [m^3/s^2].
    body_radius_m : float
        Reference radius [m].

    Returns
    -------
    (Vec3, Vec3)
        ``r_N`` [m], ``v_N`` [m/s].
    """
    a, e = perigee_apogee_elements(perigee_altitude_m, apogee_altitude_m, body_radius_m)
    return elements_to_state(a, e, inclination_rad, raan_rad, argp_rad, nu_rad, mu)


# --- local orbital frame -------------------------------------------------------------------

def dcm_RN(r_N: Vec3, v_N: Vec3) -> Mat3:
    """Direction cosine matrix from ECI to the local orbital frame R (radial, along-track,
    cross-track; Vallado's RSW).

    .. math::
        \\hat o_1 = \\frac{\\vec r}{r},\\quad \\hat o_3 = \\frac{\\vec r\\times\\vec v}{|\\vec r
        \\times\\vec v|},\\quad \\hat o_2 = \\hat o_3\\times\\hat o_1

    The rows are the R axes in N components, so ``mat_vec(dcm_RN(r, v), x_N)`` gives ``x_R`` and
    its transpose is ``dcm_NR``.  ``o_2`` is the along-track direction: it is the velocity
    direction on a circular orbit and has a positive velocity component on any orbit.  (The
    seed 001 orbital frame O is another frame: ``energy.dcm_NO``; its axes are
    ``(-o_1, o_2, -o_3)`` on a circular orbit.)

    Parameters
    ----------
    r_N : Vec3
        Position, ECI [m], non-zero.
    v_N : Vec3
        Velocity, ECI [m/s], not parallel to ``r_N``.

    Returns
    -------
    Mat3
        ``dcm_RN`` [-], orthonormal, determinant +1.

    Raises
    ------
    ValueError
        ``r_N = 0`` or ``r_N x v_N = 0``.
    """
    x, y, z = r_N
    r = math.sqrt(x * x + y * y + z * z)
    if r == 0.0:
        raise ValueError("dcm_RN: r_N must be non-zero, got (0, 0, 0)")
    hx, hy, hz = y * v_N[2] - z * v_N[1], z * v_N[0] - x * v_N[2], x * v_N[1] - y * v_N[0]
    h = math.sqrt(hx * hx + hy * hy + hz * hz)
    if not h > 0.0:
        raise ValueError(f"dcm_RN: r_N x v_N must be non-zero (no orbit plane), r_N = {r_N}, "
                         f"v_N = {v_N}")
    o1 = (x / r, y / r, z / r)
    o3 = (hx / h, hy / h, hz / h)
    o2 = (o3[1] * o1[2] - o3[2] * o1[1], o3[2] * o1[0] - o3[0] * o1[2],
          o3[0] * o1[1] - o3[1] * o1[0])
    return (o1, o2, o3)
