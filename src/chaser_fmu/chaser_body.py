"""Chaser FMU: the 6-DOF rigid body that carries the coil (seed 000 eqs 13, 15).

Marshals FMI variables into :class:`eddybrake.bodies.ChaserModel`; no physics is written here.
Variables and connections: docs/fmu_interface.md.
"""
import math

from pythonfmu.default_experiment import DefaultExperiment

from eddybrake import rigid_body
from eddybrake.bodies import osculating_aei
from eddybrake.vec import norm
from fmu_common import FINITE, NON_NEGATIVE, POSITIVE, FmuSlave, symmetric_tensor
from fmu_common.cases import start_values, start_vector
from fmu_common.cores import (TENSOR_NAMES, chaser_initial_state, chaser_model, chaser_parameter_outputs,
                              quaternion_message)

DEG = 180.0 / math.pi


class ChaserBody(FmuSlave):
    """Chaser spacecraft (Agora) with a circular coil fixed in its body axes."""

    description = ("Eddy Brake chaser: 6-DOF rigid body in ECI carrying a circular coil "
                   "(seed 000 eqs 13, 15); maneuvers and magnetic reactions as inputs")
    author = "eddybrake project"
    version = "0.1.0"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=600.0, step_size=1.0)
    lazy_outputs = ("a_m", "e", "i_deg")      # computed only when a host reads them

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        add, vec = self.add_real, self.add_vector
        # parameter start values: the Ariane-4 case of ssp/ariane4 (its chaser.ssv sets every
        # parameter; fmu_common.cases, one declaration with ssp/make_cases.py)
        s = start_values("chaser")
        # --- parameters: body (Agora, seed 000 sec. IV.D)
        add("mass_kg", "parameter", s["mass_kg"], "kg", "chaser mass", check=POSITIVE)
        for c in TENSOR_NAMES:
            add(f"inertia_C_{c}", "parameter", s[f"inertia_C_{c}"], "kg.m2",
                f"chaser inertia tensor about its COG, body axes C, component {c}", check=FINITE)
        add("mu_m3_s2", "parameter", s["mu_m3_s2"], "m3/s2",
            "gravitational parameter of the Earth (0 switches point-mass gravity off)", check=NON_NEGATIVE)
        add("internal_step_s", "parameter", s["internal_step_s"], "s",
            "largest RK4 step inside one communication step", check=POSITIVE)
        # --- parameters: coil (baseline of seed 000 sec. II: a = 1.65 m, 500 turns, 115 A)
        vec("coil_offset_C", "parameter", start_vector(s, "coil_offset_C"), "m",
            "coil centre relative to the chaser COG, body axes C")
        vec("coil_axis_C", "parameter", start_vector(s, "coil_axis_C"), "1",
            "coil axis (normalised by the FMU), body axes C")
        add("coil_radius_m", "parameter", s["coil_radius_m"], "m", "coil radius a", check=POSITIVE)
        add("coil_turns", "parameter", s["coil_turns"], "1", "number of turns N", check=POSITIVE)
        add("coil_current_A", "parameter", s["coil_current_A"], "A", "coil current I (positive: moment along +axis)",
            check=FINITE)
        # --- parameters: initial state (Ariane-4 case: on the target's 700 km equatorial orbit,
        # 10 m behind it, the coil axis on the line of sight, turning with it)
        vec("r0_CN_N", "parameter", start_vector(s, "r0_CN_N"), "m", "initial position of the chaser COG, ECI")
        vec("v0_CN_N", "parameter", start_vector(s, "v0_CN_N"), "m/s", "initial velocity of the chaser COG, ECI")
        for c in "wxyz":
            add(f"q0_CN_{c}", "parameter", s[f"q0_CN_{c}"], "1",
                f"initial attitude quaternion of C relative to N, component {c} (scalar first)", check=FINITE)
        vec("omega0_CN_C", "parameter", start_vector(s, "omega0_CN_C"), "rad/s",
            "initial angular velocity of C relative to N, body axes C")
        # --- inputs
        vec("F_man_N", "input", (0.0, 0.0, 0.0), "N", "maneuver force (thrusters), ECI", check=FINITE)
        vec("T_man_C", "input", (0.0, 0.0, 0.0), "N.m", "maneuver torque, chaser body axes C", check=FINITE)
        vec("F_tc_N", "input", (0.0, 0.0, 0.0), "N",
            "magnetic reaction force of the target on the chaser (seed 000 eq 8), ECI", check=FINITE)
        vec("T_tc_N", "input", (0.0, 0.0, 0.0), "N.m",
            "magnetic reaction torque of the target on the chaser about the coil centre (seed 000 eq 9), ECI",
            check=FINITE)
        # --- outputs
        vec("r_CN_N", "output", (0.0, 0.0, 0.0), "m", "position of the chaser COG, ECI")
        vec("v_CN_N", "output", (0.0, 0.0, 0.0), "m/s", "velocity of the chaser COG, ECI")
        for c in "wxyz":
            add(f"q_CN_{c}", "output", 1.0 if c == "w" else 0.0, "1",
                f"attitude quaternion of C relative to N, component {c} (scalar first)")
        vec("omega_CN_C", "output", (0.0, 0.0, 0.0), "rad/s", "angular velocity of C relative to N, body axes C")
        vec("omega_CN_N", "output", (0.0, 0.0, 0.0), "rad/s", "angular velocity of C relative to N, ECI components")
        add("omega_norm_deg_s", "output", 0.0, "deg/s", "|omega_CN|")
        vec("coil_centre_N", "output", (0.0, 0.0, 0.0), "m", "coil centre, ECI")
        vec("coil_velocity_N", "output", (0.0, 0.0, 0.0), "m/s", "velocity of the coil centre, ECI")
        vec("coil_axis_N", "output", (1.0, 0.0, 0.0), "1", "coil axis (unit vector), ECI")
        vec("coil_moment_N", "output", (0.0, 0.0, 0.0), "A.m2", "coil magnetic moment N I pi a^2 axis, ECI")
        # what the target's field model and the controller need of the chaser: outputs (a coil
        # current or a chaser mass can change over a run; here they keep their initial values),
        # so that every connection goes from an output to an input (docs/fmu_interface.md)
        add("coil_ampere_turns_A", "output", 0.0, "A", "ampere-turns N I of the coil")
        add("coil_loop_radius_m", "output", s["coil_radius_m"], "m", "coil radius a (for the target's field model)")
        add("mass_out_kg", "output", s["mass_kg"], "kg", "chaser mass (for the controller)")
        for c in TENSOR_NAMES:
            add(f"inertia_out_C_{c}", "output", 0.0, "kg.m2",
                f"chaser inertia, body axes C, component {c} (for the controller)")
        vec("coil_axis_out_C", "output", (1.0, 0.0, 0.0), "1",
            "coil axis (unit vector), body axes C (for the controller)")
        add("a_m", "output", 0.0, "m", "osculating semi-major axis (0 when mu = 0)")
        add("e", "output", 0.0, "1", "osculating eccentricity (0 when mu = 0)")
        add("i_deg", "output", 0.0, "deg", "osculating inclination (0 when mu = 0)")
        self.add_physics_core()
        self.model = None

    def validate(self):
        try:
            rigid_body.validate_inertia(symmetric_tensor(self, "inertia_C"), "inertia_C")
        except ValueError as exc:
            return str(exc)
        if norm(self.coil_axis_C) == 0.0:
            return "coil_axis_C must be a non-zero vector, got (0, 0, 0)"
        return quaternion_message(self, "q0_CN")

    def _build_model(self, state):
        model = chaser_model(self, state)
        self.use_core(model)
        return model

    def initialize(self):
        self.model = self._build_model(chaser_initial_state(self))
        for name, value in chaser_parameter_outputs(self, self.model).items():
            setattr(self, name, value)
        self._publish()

    def step(self, current_time, step_size):
        m = self.model
        m.set_inputs(self.F_man_N, self.T_man_C, self.F_tc_N, self.T_tc_N)
        m.step(current_time, step_size)
        self._publish()
        return True

    def _publish(self):
        m = self.model
        s = m.state
        self.r_CN_N, self.v_CN_N, self.omega_CN_C = s[0:3], s[3:6], s[10:13]
        self.q_CN_w, self.q_CN_x, self.q_CN_y, self.q_CN_z = s[6:10]
        self.omega_norm_deg_s = norm(s[10:13]) * DEG
        (self.coil_centre_N, self.coil_velocity_N, self.coil_axis_N, self.omega_CN_N,
         self.coil_moment_N) = m.coil_outputs()

    def refresh_lazy_outputs(self):
        if self.model is None:  # initialisation failed (or not done): keep the start values
            return
        s = self.model.state
        a, e, i = osculating_aei(s[0:3], s[3:6], self.mu_m3_s2)
        self.a_m, self.e, self.i_deg = a, e, i * DEG

    def get_model_state(self):
        return {"state": list(self.model.state) if self.model is not None else None}

    def set_model_state(self, state):
        if state["state"] is not None:
            self.model = self._build_model(tuple(state["state"]))
