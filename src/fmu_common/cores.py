"""FMI variables -> core constructor arguments: one declaration for each FMU.

The three FMU scripts (``src/target_fmu/target_body.py``, ``src/chaser_fmu/chaser_body.py``,
``src/controller_fmu/pd_controller.py``, and through them their FMI 3.0 variants) and the
monolithic reference loop (``orchestrator/monolithic.py``) build the physics core from the FMU's
variables with these functions, so the mapping (which variable is which argument, the integer
codes of the model switches, the date of ``epoch_J2000_s``) is written once.

``p`` is any object with the FMU's variables as attributes, named as the slave holds them: a
scalar ``mass_kg`` as ``p.mass_kg``, a vector ``r0_TN_N.x, .y, .z`` as the list ``p.r0_TN_N``
(``FmuSlave.add_vector``), a tensor ``inertia_T_xx .. _yz`` and a quaternion ``q0_TN_w .. _z``
as their components.  The slave itself, or ``orchestrator.monolithic.component_values``.
"""
from __future__ import annotations

import math

from eddybrake import rigid_body
from eddybrake.bodies import ChaserModel, TargetModel
from eddybrake.checks import UNIT_NORM_TOL, is_unit_norm
from eddybrake.guidance import EPS_R_DOT_MODES, INACCURACY_MODES, POINTING_LAWS, ControllerParams
from eddybrake.vec import quat_normalize

from .slave import symmetric_tensor

#: Components of a symmetric tensor variable, in the order the FMUs declare them.
TENSOR_NAMES = ("xx", "yy", "zz", "xy", "xz", "yz")
#: ``coil_field_model`` of the target FMU -> ``TargetModel(coil_field=...)``.
COIL_FIELD = {0: "exact", 1: "dipole"}
#: ``earth_field_model`` of the target FMU -> ``TargetModel(earth_field=...)``.
EARTH_FIELD = {0: "off", 1: "dipole", 2: "igrf"}
#: Julian date of J2000 (``epoch_J2000_s`` counts seconds from it).
JD_J2000 = 2451545.0


def quaternion(p, base: str) -> tuple:
    """The quaternion variables ``<base>_w, _x, _y, _z`` (scalar first)."""
    return (getattr(p, f"{base}_w"), getattr(p, f"{base}_x"), getattr(p, f"{base}_y"), getattr(p, f"{base}_z"))


def quaternion_message(p, base: str) -> str | None:
    """The error message of a quaternion parameter ``<base>_w .. _z`` that breaks the unit-norm
    rule (``eddybrake.checks.UNIT_NORM_TOL``); ``None`` when it keeps it."""
    nq = math.sqrt(sum(c * c for c in quaternion(p, base)))
    if not is_unit_norm(nq):
        return f"{base} must be a unit quaternion (|q| = 1 within {UNIT_NORM_TOL:g}), got |q| = {nq:.9g}"
    return None


def _initial_state(p, body: str, axes: str) -> tuple:
    """The 13-float state from the parameters ``r0_<body>N_N``, ``v0_``, ``q0_`` (normalised),
    ``omega0_<body>N_<axes>``."""
    q0 = quat_normalize(quaternion(p, f"q0_{body}N"))
    return rigid_body.make_state(getattr(p, f"r0_{body}N_N"), getattr(p, f"v0_{body}N_N"), q0,
                                 getattr(p, f"omega0_{body}N_{axes}"))


def target_initial_state(p) -> tuple:
    """The target's initial state from its parameters ``r0_TN_N``, ``v0_TN_N``, ``q0_TN``, ``omega0_TN_T``."""
    return _initial_state(p, "T", "T")


def target_model(p, state) -> TargetModel:
    """The :class:`TargetModel` of the target FMU's parameters, in the 13-float ``state``."""
    return TargetModel(p.mass_kg, symmetric_tensor(p, "inertia_T"), symmetric_tensor(p, "tensor_T"),
                       p.mu_eff, state, mu=p.mu_m3_s2, gravity=bool(p.gravity_on),
                       gravity_gradient=bool(p.gravity_gradient_on), coil_eddy=bool(p.coil_eddy_on),
                       coil_field=COIL_FIELD[p.coil_field_model], earth_field=EARTH_FIELD[p.earth_field_model],
                       earth_dipole_A_m2=p.earth_dipole_A_m2, internal_step_s=p.internal_step_s,
                       epoch_jd=JD_J2000 + p.epoch_J2000_s / 86400.0, igrf_nmax=p.igrf_nmax,
                       earth_field_rate=bool(p.earth_field_rate_on))


def chaser_initial_state(p) -> tuple:
    """The chaser's initial state from its parameters ``r0_CN_N``, ``v0_CN_N``, ``q0_CN``, ``omega0_CN_C``."""
    return _initial_state(p, "C", "C")


def chaser_model(p, state) -> ChaserModel:
    """The :class:`ChaserModel` of the chaser FMU's parameters, in the 13-float ``state``."""
    return ChaserModel(p.mass_kg, symmetric_tensor(p, "inertia_C"), state,
                       coil_offset_C=tuple(p.coil_offset_C), coil_axis_C=tuple(p.coil_axis_C),
                       coil_radius_m=p.coil_radius_m, coil_turns=p.coil_turns,
                       coil_current_A=p.coil_current_A, mu=p.mu_m3_s2, internal_step_s=p.internal_step_s)


def chaser_parameter_outputs(p, model: ChaserModel) -> dict:
    """The chaser's outputs fixed at initialisation, by FMI variable name (vectors as lists):
    what the target's field model (``coil_ampere_turns_A``, ``coil_loop_radius_m``) and the
    controller (``mass_out_kg``, ``inertia_out_C_*``, ``coil_axis_out_C``, normalised) receive
    over the connections."""
    out = {"mass_out_kg": p.mass_kg}
    out.update((f"inertia_out_C_{c}", getattr(p, f"inertia_C_{c}")) for c in TENSOR_NAMES)
    out["coil_axis_out_C"] = list(model.coil_axis_C)
    out["coil_ampere_turns_A"] = p.coil_turns * p.coil_current_A
    out["coil_loop_radius_m"] = p.coil_radius_m
    return out


def controller_params(p, mass_kg: float, inertia_C, coil_axis_C) -> ControllerParams:
    """The :class:`ControllerParams` of the controller FMU's parameters and the chaser's mass,
    inertia (3x3 rows) and unit coil axis (its inputs ``chaser_mass_kg``, ``chaser_inertia_C_*``,
    ``coil_axis_C``)."""
    return ControllerParams(
        tau_m1=p.tau_m1, tau_m2=p.tau_m2, tau_m3=p.tau_m3, tau_m4=p.tau_m4, tau_m5=p.tau_m5,
        mass_kg=mass_kg, inertia_C=inertia_C, coil_axis_C=coil_axis_C,
        desired_distance_m=p.desired_distance_m, desired_angle_rad=p.desired_angle_rad,
        pointing_law=POINTING_LAWS[p.pointing_law], eps_r_dot_mode=EPS_R_DOT_MODES[p.eps_r_dot_mode],
        delay_s=p.delay_s, chi_cm=p.chi_cm, inaccuracy_mode=INACCURACY_MODES[p.inaccuracy_mode],
        d_th_m=p.d_th_m, seed=p.seed)


#: rad -> deg, as the controller FMU's angle outputs are declared
_RAD2DEG = 180.0 / math.pi


def controller_initial_outputs(err) -> dict:
    """The controller FMU's outputs before its first doStep, by FMI variable name (vectors as
    lists): no maneuver executed yet (F_man_N, T_man_C, F1_N, F2_N, the Delta-V sums and the
    draws chi_1..chi_5 zero) and the errors of the initial sensed state from
    ``Controller.evaluate``'s errors ``err`` (seed 000 eqs 17, 34-37 are the core's; here only
    rad -> deg and |eps_a_dot|).  What src/controller_fmu/pd_controller.py sets at initialisation
    and orchestrator/monolithic.py reports before its first step."""
    e = err.eps_a_dot_N
    return {"F_man_N": [0.0, 0.0, 0.0], "T_man_C": [0.0, 0.0, 0.0], "F1_N": [0.0, 0.0, 0.0],
            "F2_N": [0.0, 0.0, 0.0],
            "eps_r": err.eps_r, "eps_r_dot": err.eps_r_dot, "eps_theta": err.eps_theta,
            "eps_theta_dot": err.eps_theta_dot, "pointing_angle_deg": err.pointing_angle * _RAD2DEG,
            "distance_m": err.r_norm, "eps_a_deg": err.eps_a * _RAD2DEG,
            "eps_a_dot_deg_s": math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]) * _RAD2DEG,
            "omega_c_deg_s": err.omega_c * _RAD2DEG, "dv_sum_m_s": 0.0, "dv_combined_m_s": 0.0,
            "chi_1": 0.0, "chi_2": 0.0, "chi_3": 0.0, "chi_4": 0.0, "chi_5": 0.0}


def controller_outputs(out, r_TN_N, r_CN_N, d: dict | None = None) -> dict:
    """The controller FMU's outputs after a doStep, by FMI variable name (vectors as lists), from
    ``Controller.step``'s result ``out`` for the sensed positions ``r_TN_N``, ``r_CN_N``: the
    executed maneuvers (seed 000 eqs 39-41, 47) with F_mc1 + F_mc2, the errors at t (eqs 35-37),
    the Delta-V sums (eq 42) and the draws chi_1..chi_5 (eq 46); the physics is the core's, here
    only the sum of the forces, rad -> deg and |r_TN_N - r_CN_N|.  What
    src/controller_fmu/pd_controller.py sets and orchestrator/monolithic.py reports.

    Stored into ``d`` (a new dict when None) and returned: the FMU passes its ``__dict__``, where
    its outputs live, so the values are written once, without an intermediate dict."""
    if d is None:
        d = {}
    f1, f2 = out.F_mc1_N, out.F_mc2_N
    d["F_man_N"] = [f1[0] + f2[0], f1[1] + f2[1], f1[2] + f2[2]]
    d["T_man_C"] = list(out.T_mc1_C)
    d["F1_N"] = list(f1)
    d["F2_N"] = list(f2)
    rx, ry, rz = r_TN_N[0] - r_CN_N[0], r_TN_N[1] - r_CN_N[1], r_TN_N[2] - r_CN_N[2]
    d["eps_r"] = out.eps_r
    d["eps_r_dot"] = out.eps_r_dot
    d["eps_theta"] = out.eps_theta
    d["eps_theta_dot"] = out.eps_theta_dot
    d["pointing_angle_deg"] = out.pointing_angle * _RAD2DEG
    d["distance_m"] = math.sqrt(rx * rx + ry * ry + rz * rz)     # = |r| of the core (vec.norm)
    d["eps_a_deg"] = out.eps_a * _RAD2DEG
    d["eps_a_dot_deg_s"] = out.eps_a_dot_norm * _RAD2DEG
    d["omega_c_deg_s"] = out.omega_c * _RAD2DEG
    d["dv_sum_m_s"] = out.dv_printed
    d["dv_combined_m_s"] = out.dv_combined
    d["chi_1"], d["chi_2"], d["chi_3"], d["chi_4"], d["chi_5"] = out.chi
    return d


__all__ = ["TENSOR_NAMES", "COIL_FIELD", "EARTH_FIELD", "JD_J2000", "quaternion", "quaternion_message",
           "target_initial_state",
           "target_model", "chaser_initial_state", "chaser_model", "chaser_parameter_outputs",
           "controller_params", "controller_outputs", "controller_initial_outputs"]
