"""The parameter values of the coupled cases (seed 000 sec. V), declared once.

``ssp/make_cases.py`` writes :func:`coupled_parameters` of each coupled case into
``ssp/<case>/resources/{target,chaser,controller}.ssv``; the three FMUs take those of the
Ariane-4 case (:data:`ARIANE4`, ``ssp/ariane4``) as the start values of the same parameters
(:func:`start_values`).  An engine that imports the FMUs without applying the .ssv parameter
sets (FMU Manipulation Toolbox 2.0's ``fmucontainer``, fmpy.ssp, a user's own host) therefore
runs the Ariane-4 case (docs/fmu_interface.md).  The other cases set every one of these values
in their .ssv.

Standard library and :mod:`eddybrake` only: shipped in each FMU's ``resources/`` with fmu_common.
"""
from __future__ import annotations

import math
from functools import lru_cache

from eddybrake import orbit
from eddybrake.vec import add, cross, dcm_to_quat, dot, norm, quat_mul, quat_rotate, quat_rotate_inv, scale, sub, unit

DEG = math.pi / 180.0
MU = orbit.MU_EARTH

AGORA = dict(mass_kg=1402.0, inertia=(2128.0, 2128.0, 1631.0))          # seed 000 sec. IV.D
COIL = dict(radius_m=1.65, turns=500.0, current_A=115.0)                  # seed 000 sec. II
LAWS = {"cosine": 0, "linear2d": 1, "vector": 2}

#: The Ariane-4 case (``ssp/ariane4``): the FMUs' parameter start values.
ARIANE4 = dict(
    title="Ariane-4 H10 upper stage, 700 km circular equatorial orbit (seed 000 sec. V.A), "
          "stable configuration",
    target=dict(mass_kg=2154.0, inertia=(28000.0, 28000.0, 3000.0), tensor=(5.908e6, 5.908e6, 1.951e6),
                omega0_deg_s=(5.8, 5.8, 5.8), mu_eff=0.95),
    orbit=dict(kind="circular", altitude_m=700e3, inclination_deg=0.0),
    distance_m=10.0, delay_s=2.0, chi_cm=0.01, d_th_m=1.65,
    law="vector", tau_m=(20.0, 12.0, 700.0, 10.0, 6.0),
    tau_note="chosen by the sampled-data analysis of docs/cases.md (h = 1 s, delay 2 s): distance loop "
             "spectral radius 0.952, pointing loop 0.868; tau_m1, tau_m3 as the paper",
    step_s=1.0, stop_time_s=3.0e6, output_interval_s=60.0, goal=("target.omega_norm_deg_s <= 3",
                                                               "target |omega| <= 3 deg/s (seed 000 sec. V.A)"))


def vec3(name):
    return [f"{name}.{c}" for c in "xyz"]


def quat4(name):
    return [f"{name}_{c}" for c in "wxyz"]


# --- geometry ---------------------------------------------------------------------------------

def target_state(o: dict):
    """The target's initial ECI state (r, v) of an orbit dict: ``kind`` "circular" (altitude_m,
    inclination_deg) or "perigee_apogee" (perigee/apogee altitudes, inclination_deg).  Optional
    keys, none given by seed 000 (docs/sensitivity.md sweeps them): ``raan_deg`` (default 0),
    ``argp_deg`` (argument of perigee; default 0; ignored for a circular orbit) and ``nu_deg``
    (true anomaly, or argument of latitude for a circular orbit; default 0: the start at perigee
    or at the node).  Classical elements -> state: ``eddybrake.orbit.elements_to_state``
    (Vallado algorithm 10)."""
    raan, argp, nu = (o.get(k, 0.0) * DEG for k in ("raan_deg", "argp_deg", "nu_deg"))
    if o["kind"] == "circular":
        r, v = orbit.circular_orbit_state(o["altitude_m"], o["inclination_deg"] * DEG, raan, nu)
        return tuple(r), tuple(v)
    el = orbit.perigee_apogee_elements(o["perigee_altitude_m"], o["apogee_altitude_m"])
    a, e = el[0], el[1]
    r, v = orbit.elements_to_state(a, e, o["inclination_deg"] * DEG, raan, argp, nu, MU)
    return tuple(r), tuple(v)


def with_elements(r_t, v_t, raan_deg=None, argp_deg=None):
    """The same orbit (a, e, i and true anomaly kept) with another RAAN and/or argument of
    perigee [deg] (None: keep the state's): ``orbit.state_to_elements`` then
    ``orbit.elements_to_state``.  Refuses a circular orbit (no perigee) for ``argp_deg`` and an
    equatorial one (no node) for ``raan_deg``: ValueError."""
    a, e, i, raan, argp, nu = orbit.state_to_elements(r_t, v_t, MU)
    if argp_deg is not None:
        if e < 1e-6:
            raise ValueError("the argument of perigee of a circular orbit is undefined (e < 1e-6)")
        argp = argp_deg * DEG
    if raan_deg is not None:
        if math.sin(i) < 1e-9:
            raise ValueError("the RAAN of an equatorial orbit is undefined (i = 0)")
        raan = raan_deg * DEG
    r, v = orbit.elements_to_state(a, e, i, raan, argp, nu, MU)
    return tuple(r), tuple(v)


def chaser_behind(r_t, v_t, d: float):
    """The chaser on the target's orbit, behind it along the orbit, at chord distance d."""
    a, e, i, raan, argp, nu = orbit.state_to_elements(r_t, v_t, MU)
    lo, hi = 0.0, 4.0 * d / norm(r_t)
    for _ in range(200):                      # bisection on the true-anomaly offset
        mid = 0.5 * (lo + hi)
        r_c, v_c = orbit.elements_to_state(a, e, i, raan, argp, nu - mid, MU)
        if norm(sub(r_t, r_c)) < d:
            lo = mid
        else:
            hi = mid
    return tuple(r_c), tuple(v_c)


def chaser_attitude(r_t, r_c, v_c):
    """Coil axis (C x) pointing at the target (eps_theta = 0), C z along the orbit normal; the
    rate follows the line of sight (the orbital angular rate h / r^2).  When the line of sight is
    along the orbit normal (a cross-track formation), body z is along the radius instead."""
    x = unit(sub(r_t, r_c))
    h = cross(r_c, v_c)
    z = sub(h, scale(dot(h, x), x))
    if norm(z) <= 1e-9 * norm(h):             # line of sight along the orbit normal (cross-track
        z = sub(r_c, scale(dot(r_c, x), x))   # formation): body z along the radius instead
    z = unit(z)
    y = cross(z, x)
    dcm_NC = ((x[0], y[0], z[0]), (x[1], y[1], z[1]), (x[2], y[2], z[2]))
    q = dcm_to_quat(dcm_NC)
    omega_N = scale(1.0 / dot(r_c, r_c), h)
    return q, quat_rotate_inv(q, omega_N)


#: formations of the chaser (seed 000 gives none; docs/sensitivity.md): the unit vector from the
#: target to the chaser in the target's orbital frame (R radial out, T along-track, N orbit normal)
FORMATIONS = {"along-track": (0.0, -1.0, 0.0), "radial": (-1.0, 0.0, 0.0), "cross-track": (0.0, 0.0, 1.0)}


def rtn_axes(r_t, v_t):
    """The target's orbital frame in ECI: R = r/|r|, N = h/|h|, T = N x R."""
    R = unit(r_t)
    N = unit(cross(r_t, v_t))
    return R, cross(N, R), N


def chaser_formation(r_t, v_t, d: float, formation="along-track"):
    """The chaser's initial ECI state at distance d from the target in a formation.

    ``"along-track"`` (our cases): :func:`chaser_behind`, on the target's orbit.  Any other
    formation (a name of :data:`FORMATIONS` or an RTN direction (R, T, N), normalised): the
    chaser at r_t + d e (e the direction in ECI) at rest in the target's orbital frame,
    v_c = v_t + Omega x (d e) with Omega = h / r^2 the frame's rate: the relative position is
    fixed in that frame at the start (held against the natural relative motion by the
    distance loop)."""
    if isinstance(formation, str):
        if formation not in FORMATIONS:
            raise ValueError(f"formation '{formation}': one of {', '.join(FORMATIONS)} or an RTN direction")
        if formation == "along-track":
            return chaser_behind(r_t, v_t, d)
        formation = FORMATIONS[formation]
    f = tuple(float(x) for x in formation)
    if len(f) != 3 or not all(math.isfinite(x) for x in f) or norm(f) == 0.0:
        raise ValueError(f"formation direction {formation}: three finite numbers, not all zero")
    f = unit(f)
    R, T, N = rtn_axes(r_t, v_t)
    e = tuple(f[0] * R[k] + f[1] * T[k] + f[2] * N[k] for k in range(3))
    dr = scale(d, e)
    omega = scale(1.0 / dot(r_t, r_t), cross(r_t, v_t))
    r_c = add(r_t, dr)
    v_c = add(v_t, cross(omega, dr))
    return r_c, v_c


def target_attitude(omega_T, direction_N, q_TN=(1.0, 0.0, 0.0, 0.0)):
    """The target attitude q_TN (scalar first, body T -> ECI N as the FMU's q0_TN) that turns the
    initial rate ``omega_T`` (body axes, as seed 000 prints it) to the ECI direction
    ``direction_N``: the smallest rotation taking the current ECI direction of omega (under
    ``q_TN``, default body axes = ECI) to ``direction_N``, composed with ``q_TN`` (Rodrigues'
    formula; an opposite direction is turned by pi about an axis perpendicular to omega)."""
    w_N = quat_rotate(q_TN, omega_T)
    a, b = unit(w_N), unit(direction_N)
    c = dot(a, b)
    axis = cross(a, b)
    if norm(axis) < 1e-12:
        if c > 0.0:
            return tuple(q_TN)
        p = (1.0, 0.0, 0.0) if abs(a[0]) < 0.9 else (0.0, 1.0, 0.0)
        axis = unit(cross(a, p))
        q_rot = (0.0, axis[0], axis[1], axis[2])
    else:
        ang = math.atan2(norm(axis), c)
        axis = unit(axis)
        s = math.sin(0.5 * ang)
        q_rot = (math.cos(0.5 * ang), s * axis[0], s * axis[1], s * axis[2])
    q = quat_mul(q_rot, q_TN)
    if q[0] < 0.0:
        q = tuple(-x for x in q)
    return tuple(x / math.sqrt(sum(y * y for y in q)) for x in q)


def fibonacci_sphere(n: int):
    """n unit vectors spread over the sphere (the Fibonacci lattice: z_k = 1 - (2k + 1)/n,
    longitude k times the golden angle pi (3 - sqrt 5)); n >= 1."""
    if not (isinstance(n, int) and n >= 1):
        raise ValueError(f"fibonacci_sphere: n must be an integer >= 1, got {n}")
    g = math.pi * (3.0 - math.sqrt(5.0))
    out = []
    for k in range(n):
        z = 1.0 - (2 * k + 1) / n
        rho = math.sqrt(max(0.0, 1.0 - z * z))
        out.append((rho * math.cos(k * g), rho * math.sin(k * g), z))
    return out


# --- the parameter values ---------------------------------------------------------------------

def coupled_parameters(case: dict) -> dict[str, list[tuple[str, float, str | None, str]]]:
    """The .ssv parameters of a coupled case (a resolved case dict of ``ssp/make_cases.py``):
    {"target" | "chaser" | "controller": [(name, value, unit, comment), ...]}, in the FMUs'
    units; ``unit`` None for an Integer."""
    tg = case["target"]
    r_t, v_t = target_state(case["orbit"])
    formation = case.get("formation", "along-track")
    r_c, v_c = chaser_formation(r_t, v_t, case["distance_m"], formation)
    q_c, w_c = chaser_attitude(r_t, r_c, v_c)
    w_c = scale(case.get("chaser_rate_factor", 1.0), w_c) if "chaser_rate_factor" in case else w_c
    w_dir = tg.get("omega0_dir_N")               # None: body axes = ECI axes (our cases)
    q_t = (1.0, 0.0, 0.0, 0.0) if w_dir is None else target_attitude(tuple(x * DEG for x in tg["omega0_deg_s"]), w_dir)
    onote = case["orbit"].get("note", "")
    w0 = tuple(x * DEG for x in tg["omega0_deg_s"])
    I_t, M_t, I_c = tg["inertia"], tg["tensor"], AGORA["inertia"]
    target = [("mass_kg", tg["mass_kg"], "kg", "target mass " + tg.get("note", ""))]
    target += [(f"inertia_T_{c}", v, "kg.m2", "principal inertia" if k == 0 else "")
               for k, (c, v) in enumerate(zip(("xx", "yy", "zz"), I_t))]
    target += [(f"inertia_T_{c}", 0.0, "kg.m2", "") for c in ("xy", "xz", "yz")]
    target += [(f"tensor_T_{c}", v, "S.m4", "magnetic tensor M in target axes (before mu_eff)" if k == 0 else "")
               for k, (c, v) in enumerate(zip(("xx", "yy", "zz"), M_t))]
    target += [(f"tensor_T_{c}", 0.0, "S.m4", "") for c in ("xy", "xz", "yz")]
    target += [("mu_eff", tg["mu_eff"], "1", "efficiency factor (seed 000 sec. V: 95 %)"),
               ("mu_m3_s2", MU, "m3/s2", "398600.44 km3/s2 (seed 000 eq 22)"),
               ("internal_step_s", case["step_s"], "s", "RK4 step inside the FMU"),
               ("coil_field_model", case.get("coil_field_model", 0), None, "0 exact loop field, 1 dipole"),
               ("gravity_gradient_on", case.get("gravity_gradient_on", 1), None, "1 on, 0 off"),
               ("earth_field_model", 0, None, "0 off (the case studies of seed 000 do not include it)")]
    o = case["orbit"]
    orbit_text = (f"{o['altitude_m'] / 1e3:g} km circular, i = {o['inclination_deg']:g} deg" if o["kind"] == "circular"
                  else f"{o['perigee_altitude_m'] / 1e3:g} x {o['apogee_altitude_m'] / 1e3:g} km, i = {o['inclination_deg']:g} deg")
    target += [(n, x, "m", f"initial position: {orbit_text}, ECI {onote}" if k == 0 else "")
               for k, (n, x) in enumerate(zip(vec3("r0_TN_N"), r_t))]
    target += [(n, x, "m/s", "initial velocity, ECI" if k == 0 else "") for k, (n, x) in enumerate(zip(vec3("v0_TN_N"), v_t))]
    att_text = ("initial attitude: body axes = ECI axes (the paper gives none)" if w_dir is None
                else f"initial attitude: omega along ECI {tuple(w_dir)} (the paper gives none)")
    target += [(n, x, "1", att_text if k == 0 else "") for k, (n, x) in enumerate(zip(quat4("q0_TN"), q_t))]
    target += [(n, x, "rad/s", f"initial rate {tg['omega0_deg_s']} deg/s in target axes" if k == 0 else "")
               for k, (n, x) in enumerate(zip(vec3("omega0_TN_T"), w0))]
    chaser = [("mass_kg", AGORA["mass_kg"], "kg", "Agora chaser (seed 000 sec. IV.D)")]
    chaser += [(f"inertia_C_{c}", v, "kg.m2", "") for c, v in zip(("xx", "yy", "zz"), I_c)]
    chaser += [(f"inertia_C_{c}", 0.0, "kg.m2", "") for c in ("xy", "xz", "yz")]
    chaser += [("mu_m3_s2", MU, "m3/s2", ""), ("internal_step_s", case["step_s"], "s", ""),
               ("coil_radius_m", COIL["radius_m"], "m", "baseline coil (seed 000 sec. II): a = 1.65 m, 500 turns, 115 A"),
               ("coil_turns", COIL["turns"], "1", ""), ("coil_current_A", COIL["current_A"], "A", "")]
    axis_C, axis_note = case.get("coil_axis_C", ((1.0, 0.0, 0.0), "coil axis along body x"))
    chaser += [(n, x, "1", axis_note if k == 0 else "") for k, (n, x) in enumerate(zip(vec3("coil_axis_C"), axis_C))]
    chaser += [(n, x, "m", "coil at the chaser COG" if k == 0 else "") for k, (n, x) in enumerate(zip(vec3("coil_offset_C"), (0.0, 0.0, 0.0)))]
    chaser += [(n, x, "m", (f"initial position: on the target's orbit, {case['distance_m']:g} m behind (along-track)"
                          if formation == "along-track" else f"initial position: {case['distance_m']:g} m from the target, "
                          f"formation {formation}, at rest in the target's orbital frame") if k == 0 else "")
               for k, (n, x) in enumerate(zip(vec3("r0_CN_N"), r_c))]
    chaser += [(n, x, "m/s", "") for n, x in zip(vec3("v0_CN_N"), v_c)]
    chaser += [(n, x, "1", "initial attitude: coil axis on the target (eps_theta = 0), body z along the orbit normal" if k == 0 else "")
               for k, (n, x) in enumerate(zip(quat4("q0_CN"), q_c))]
    chaser += [(n, x, "rad/s", "initial rate: the line of sight's (orbital rate h / r^2)" if k == 0 else "")
               for k, (n, x) in enumerate(zip(vec3("omega0_CN_C"), w_c))]
    ctrl = [(f"tau_m{i + 1}", t, "s", case["tau_note"] if i == 0 else "") for i, t in enumerate(case["tau_m"])]
    ctrl += [("pointing_law", LAWS[case["law"]], None, "0 cosine (eqs 36, 38, 41), 1 linear 2D (eq 52), 2 vector (3D linear)"),
             ("desired_distance_m", case["distance_m"], "m", "d"), ("desired_angle_rad", case.get("desired_angle_rad", (0.0, "theta_d: configuration ||"))[0], "rad",
              case.get("desired_angle_rad", (0.0, "theta_d: configuration ||"))[1]),
             ("delay_s", case["delay_s"], "s", "delay of the executed maneuvers (eq 47)"),
             ("chi_cm", case["chi_cm"], "1", "RMS inaccuracy (eqs 44-46)"), ("seed", 1, None, "random seed of chi"),
             ("d_th_m", case["d_th_m"], "m", "thruster lever arm for the torque Delta V (eq 42)")]
    out = {"target": target, "chaser": chaser, "controller": ctrl}
    if case.get("sensor"):
        out["sensor"] = sensor_parameters(case["sensor"])
    return out


def sensor_parameters(preset: str) -> list[tuple[str, float, str | None, str]]:
    """The .ssv parameters of the pose-sensor FMU for a preset of ``eddybrake.sensors`` (``"avgs"``,
    ``"dragoneye"``, ``"tridar"``, ``"vns"`` of seed 000 Table 1, or ``"paper"``, the chi reading
    of sec. IV.C.1), with the boresight on the coil axis (+x of the chaser)."""
    from eddybrake.sensors import NOISE_DISTRIBUTIONS, PAPER, PRESETS
    if preset != "paper" and preset not in PRESETS:
        raise ValueError(f"sensor preset must be 'paper' or one of {sorted(PRESETS)}, got {preset!r}")
    spec = PAPER if preset == "paper" else PRESETS[preset]
    out = [("fov_deg", spec.fov_deg, "deg", f"{spec.name}: {spec.source}"),
           ("range_min_m", spec.range_min_m, "m", ""), ("range_max_m", spec.range_max_m, "m", ""),
           ("sigma_pos_m", spec.sigma_pos_m, "m", "position noise per axis (eddybrake.sensors: the readings)"),
           ("sigma_pos_rel", spec.sigma_pos_rel, "1", ""),
           ("sigma_att_deg", spec.sigma_att_deg, "deg", "attitude noise per axis"),
           ("rate_hz", spec.rate_hz, "Hz", "nominal rate, held between samples"),
           ("rate_window_s", 10.0, "s", "rate noise: least-squares slope of the pose fixes of 10 s (our model)"),
           ("noise_distribution", NOISE_DISTRIBUTIONS.index(spec.noise), None, "0 Gaussian, 1 uniform (eq 46)"),
           ("seed", 1, None, "random seed of the sensor noise")]
    out += [(n, x, "1", "boresight on the coil axis (chaser body x)" if k == 0 else "")
            for k, (n, x) in enumerate(zip(vec3("boresight_C"), (1.0, 0.0, 0.0)))]
    return out


def connections() -> list[tuple[str, str, str, str, str]]:
    """The connections of the three-component system, in the SSD's order: (start component,
    variable, end component, variable, unit).  ``ssp/make_cases.py`` writes them into every
    coupled case's ``SystemStructure.ssd``; ``orchestrator/monolithic.py`` hard-wires this data
    flow and refuses an SSD whose connections differ from these (docs/fmu_interface.md)."""
    out = []
    for base, u in (("coil_centre_N", "m"), ("coil_velocity_N", "m/s"), ("coil_axis_N", "1"), ("omega_CN_N", "rad/s")):
        out += [("chaser", v, "target", v, u) for v in vec3(base)]
    out += [("chaser", "coil_ampere_turns_A", "target", "coil_ampere_turns_A", "A"),
            ("chaser", "coil_loop_radius_m", "target", "coil_loop_radius_m", "m")]
    for base, u in (("F_tc_N", "N"), ("T_tc_N", "N.m")):
        out += [("target", v, "chaser", v, u) for v in vec3(base)]
    for base, u in (("r_TN_N", "m"), ("v_TN_N", "m/s"), ("omega_TN_T", "rad/s")):
        out += [("target", v, "controller", v, u) for v in vec3(base)]
    out += [("target", v, "controller", v, "1") for v in quat4("q_TN")]
    for base, u in (("r_CN_N", "m"), ("v_CN_N", "m/s"), ("omega_CN_C", "rad/s")):
        out += [("chaser", v, "controller", v, u) for v in vec3(base)]
    out += [("chaser", v, "controller", v, "1") for v in quat4("q_CN")]
    out += [("chaser", "mass_out_kg", "controller", "chaser_mass_kg", "kg")]
    out += [("chaser", f"inertia_out_C_{c}", "controller", f"chaser_inertia_C_{c}", "kg.m2")
            for c in ("xx", "yy", "zz", "xy", "xz", "yz")]
    out += [("chaser", f"coil_axis_out_C.{c}", "controller", f"coil_axis_C.{c}", "1") for c in "xyz"]
    for base, u in (("F_man_N", "N"), ("T_man_C", "N.m")):
        out += [("controller", v, "chaser", v, u) for v in vec3(base)]
    return out


#: The inputs of the controller that the pose sensor supplies in a case with a sensor (sensor output ->
#: controller input), the sensor's inputs from the bodies, and its validity flag.
SENSED_TARGET = ([(f"sensed_{v}", v, u) for base, u in (("r_TN_N", "m"), ("v_TN_N", "m/s")) for v in vec3(base)]
                 + [(f"sensed_{v}", v, "1") for v in quat4("q_TN")]
                 + [(f"sensed_{v}", v, "rad/s") for v in vec3("omega_TN_T")])


def sensor_connections() -> list[tuple[str, str, str, str, str]]:
    """The connections of the four-component system with the pose sensor (src/sensor_fmu) between
    the bodies and the controller: :func:`connections` with the target's state going to the sensor
    instead of the controller, the chaser's position, velocity and attitude to the sensor too, the
    sensed target state from the sensor to the controller and ``valid`` -> ``measurement_valid``."""
    to_sensor = {v for _, v, _ in SENSED_TARGET}
    out = [c for c in connections() if not (c[0] == "target" and c[2] == "controller" and c[1] in to_sensor)]
    out += [("target", v, "sensor", v, u) for _, v, u in SENSED_TARGET]
    out += [("chaser", v, "sensor", v, u) for base, u in (("r_CN_N", "m"), ("v_CN_N", "m/s")) for v in vec3(base)]
    out += [("chaser", v, "sensor", v, "1") for v in quat4("q_CN")]
    out += [("sensor", s, "controller", v, u) for s, v, u in SENSED_TARGET]
    out += [("sensor", "valid", "controller", "measurement_valid", "1")]
    return out


@lru_cache(maxsize=None)
def _ariane4_values() -> dict[str, dict[str, float | int]]:
    # the values as the .ssv carries them: Real as float (written with repr, read back exactly),
    # Integer as int
    return {comp: {name: (int(value) if unit_ is None else float(value)) for name, value, unit_, _ in params}
            for comp, params in coupled_parameters(ARIANE4).items()}


def start_values(component: str) -> dict[str, float | int]:
    """{parameter name: value} of the Ariane-4 case for ``component`` ("target", "chaser" or
    "controller"): the FMU's start values of these parameters (vector components as
    ``name.x``, quaternion components as ``name_w``)."""
    return dict(_ariane4_values()[component])


def start_vector(values: dict, name: str) -> tuple[float, float, float]:
    """The three components ``name.x``, ``.y``, ``.z`` of ``values`` (from :func:`start_values`)."""
    return tuple(values[f"{name}.{c}"] for c in "xyz")
