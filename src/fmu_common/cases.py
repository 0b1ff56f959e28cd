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
from eddybrake.vec import cross, dcm_to_quat, dot, norm, quat_rotate_inv, scale, sub, unit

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
    if o["kind"] == "circular":
        r, v = orbit.circular_orbit_state(o["altitude_m"], o["inclination_deg"] * DEG)
        return tuple(r), tuple(v)
    el = orbit.perigee_apogee_elements(o["perigee_altitude_m"], o["apogee_altitude_m"])
    a, e = el[0], el[1]
    r, v = orbit.elements_to_state(a, e, o["inclination_deg"] * DEG, 0.0, 0.0, 0.0, MU)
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
    rate follows the line of sight (the orbital angular rate h / r^2)."""
    x = unit(sub(r_t, r_c))
    h = cross(r_c, v_c)
    z = unit(sub(h, scale(dot(h, x), x)))
    y = cross(z, x)
    dcm_NC = ((x[0], y[0], z[0]), (x[1], y[1], z[1]), (x[2], y[2], z[2]))
    q = dcm_to_quat(dcm_NC)
    omega_N = scale(1.0 / dot(r_c, r_c), h)
    return q, quat_rotate_inv(q, omega_N)


# --- the parameter values ---------------------------------------------------------------------

def coupled_parameters(case: dict) -> dict[str, list[tuple[str, float, str | None, str]]]:
    """The .ssv parameters of a coupled case (a resolved case dict of ``ssp/make_cases.py``):
    {"target" | "chaser" | "controller": [(name, value, unit, comment), ...]}, in the FMUs'
    units; ``unit`` None for an Integer."""
    tg = case["target"]
    r_t, v_t = target_state(case["orbit"])
    r_c, v_c = chaser_behind(r_t, v_t, case["distance_m"])
    q_c, w_c = chaser_attitude(r_t, r_c, v_c)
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
    target += [(n, x, "1", "initial attitude: body axes = ECI axes (the paper gives none)" if k == 0 else "")
               for k, (n, x) in enumerate(zip(quat4("q0_TN"), (1.0, 0.0, 0.0, 0.0)))]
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
    chaser += [(n, x, "m", f"initial position: on the target's orbit, {case['distance_m']:g} m behind (along-track)" if k == 0 else "")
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
