"""Target FMU: the tumbling debris as a 6-DOF rigid body with the eddy-current physics.

Marshals FMI variables into :class:`eddybrake.bodies.TargetModel`; no physics is written here.
Loads (each switchable): point-mass gravity (seed 000 eq 22), gravity-gradient torque (seed 001
eqs 6-8), Magnetic Tensor Theory torque and force in the chaser coil's field (seed 000 eqs 6-7;
exact loop field or dipole eq 72) and the eddy torque in the Earth's field (seed 001 eq 50; earth_field_model 1 aligned
dipole, 2 IGRF-14 from the date epoch_J2000_s at t = 0, docs/physics/geomag.md).  Outputs the reactions on the chaser (eqs 8-9)
as step averages, the energies of seed 001 (eqs 12, 33, 34) and the osculating a, e, i.
Variables and connections: docs/fmu_interface.md.
"""
import math

from pythonfmu.default_experiment import DefaultExperiment

from eddybrake import rigid_body
from eddybrake.bodies import osculating_aei
from eddybrake.eddy import validate_tensor
from eddybrake.energy import energy_integrals_N
from eddybrake.vec import norm
from fmu_common import FINITE, NON_NEGATIVE, POSITIVE, FmuSlave, Range, symmetric_tensor
from fmu_common.cases import start_values, start_vector
from fmu_common.cores import TENSOR_NAMES, quaternion_message, target_initial_state, target_model

DEG = 180.0 / math.pi


class TargetBody(FmuSlave):
    """Tumbling target (rocket body, satellite) braked by eddy currents."""

    description = ("Eddy Brake target: 6-DOF rigid body in ECI with Magnetic Tensor Theory eddy torque "
                   "and force in the chaser coil's field, Earth-field eddy torque and gravity gradient "
                   "(seed 000 eqs 6-9, 12, 14; seed 001 eqs 6-11, 50)")
    author = "eddybrake project"
    version = "0.1.0"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=600.0, step_size=1.0)
    lazy_outputs = ("K_J", "K_NI_J", "U_NI_J", "a_m", "e", "i_deg", "B_earth_N")   # computed only when read

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        add, vec, integer = self.add_real, self.add_vector, self.add_integer
        # parameter start values: the Ariane-4 case (H10 upper stage, seed 000 sec. V.A) of
        # ssp/ariane4 where its target.ssv sets the parameter (fmu_common.cases, one declaration
        # with ssp/make_cases.py), the FMU's own default otherwise
        s = start_values("target")
        # --- parameters: body
        add("mass_kg", "parameter", s["mass_kg"], "kg", "target mass", check=POSITIVE)
        for c in TENSOR_NAMES:
            add(f"inertia_T_{c}", "parameter", s[f"inertia_T_{c}"], "kg.m2",
                f"target inertia tensor about its COG, body axes T, component {c}", check=FINITE)
        for c in TENSOR_NAMES:
            add(f"tensor_T_{c}", "parameter", s[f"tensor_T_{c}"], "S.m4",
                f"magnetic tensor M (seed 000 eq 2), body axes T, component {c}", check=FINITE)
        add("mu_eff", "parameter", s["mu_eff"], "1",
            "efficiency factor of the tensor, M_eff = mu_eff M (seed 000 eq 5)", check=Range(0.0, 1.0))
        add("mu_m3_s2", "parameter", s["mu_m3_s2"], "m3/s2",
            "gravitational parameter of the Earth (0 switches gravity and gravity gradient off)", check=NON_NEGATIVE)
        add("internal_step_s", "parameter", s["internal_step_s"], "s",
            "largest RK4 step inside one communication step", check=POSITIVE)
        integer("gravity_on", "parameter", 1, "point-mass gravity: 1 on, 0 off", lo=0, hi=1)
        integer("gravity_gradient_on", "parameter", s["gravity_gradient_on"], "gravity-gradient torque: 1 on, 0 off",
                lo=0, hi=1)
        integer("coil_eddy_on", "parameter", 1, "eddy torque and force in the coil field: 1 on, 0 off", lo=0, hi=1)
        integer("coil_field_model", "parameter", s["coil_field_model"],
                "coil field: 0 exact circular loop, 1 dipole (seed 000 eq 72)", lo=0, hi=1)
        integer("earth_field_model", "parameter", s["earth_field_model"],
                "Earth-field eddy torque (seed 001 eq 50): 0 off, 1 aligned dipole, 2 IGRF-14", lo=0, hi=2)
        add("epoch_J2000_s", "parameter", 433339200.0, "s",
            "date at t = 0 for the IGRF, seconds of UTC since 2000-01-01 12:00 (JD 2451545.0); default "
            "433339200 = 2013-09-25 00:00 (seed 001 sec. 4.4); ECI is the mean equator and equinox of that date",
            check=Range(-3155716800.0, 946728000.0))
        integer("igrf_nmax", "parameter", 13, "degree of the IGRF synthesis", lo=1, hi=13)
        integer("earth_field_rate_on", "parameter", 0,
                "add -dB/dt of the Earth field along the path to the eddy source (0: seed 001 eq 50 as printed)",
                lo=0, hi=1)
        add("earth_dipole_A_m2", "parameter", 7.72e22, "A.m2", "Earth dipole moment magnitude (moment along -z_N)",
            check=NON_NEGATIVE)
        # --- parameters: initial state (Ariane-4 case: 700 km circular equatorial orbit, 5.8 deg/s per axis)
        vec("r0_TN_N", "parameter", start_vector(s, "r0_TN_N"), "m", "initial position of the target COG, ECI")
        vec("v0_TN_N", "parameter", start_vector(s, "v0_TN_N"), "m/s", "initial velocity of the target COG, ECI")
        for c in "wxyz":
            add(f"q0_TN_{c}", "parameter", s[f"q0_TN_{c}"], "1",
                f"initial attitude quaternion of T relative to N, component {c} (scalar first)", check=FINITE)
        vec("omega0_TN_T", "parameter", start_vector(s, "omega0_TN_T"), "rad/s",
            "initial angular velocity of T relative to N, body axes T")
        # --- inputs from the chaser
        vec("coil_centre_N", "input", (7078137.0, -10.0, 0.0), "m", "coil centre at the start of the step, ECI",
            check=FINITE)
        vec("coil_velocity_N", "input", (0.0, 7504.3, 0.0), "m/s",
            "velocity of the coil centre at the start of the step, ECI (the FMU moves the centre in free fall "
            "over the step)", check=FINITE)
        vec("coil_axis_N", "input", (0.0, 1.0, 0.0), "1", "coil axis (normalised by the FMU), ECI", check=FINITE)
        add("coil_ampere_turns_A", "input", 57500.0, "A", "ampere-turns N I of the coil", check=FINITE)
        add("coil_loop_radius_m", "input", 1.65, "m", "coil radius a", check=POSITIVE)
        vec("omega_CN_N", "input", (0.0, 0.0, 0.0), "rad/s",
            "angular velocity of the chaser relative to N, ECI (the coil field turns with it, seed 000 eq 17)",
            check=FINITE)
        # --- outputs
        vec("r_TN_N", "output", (0.0, 0.0, 0.0), "m", "position of the target COG, ECI")
        vec("v_TN_N", "output", (0.0, 0.0, 0.0), "m/s", "velocity of the target COG, ECI")
        for c in "wxyz":
            add(f"q_TN_{c}", "output", 1.0 if c == "w" else 0.0, "1",
                f"attitude quaternion of T relative to N, component {c} (scalar first)")
        vec("omega_TN_T", "output", (0.0, 0.0, 0.0), "rad/s", "angular velocity of T relative to N, body axes T")
        add("omega_norm_deg_s", "output", 0.0, "deg/s", "|omega_TN|")
        vec("B_coil_N", "output", (0.0, 0.0, 0.0), "T", "coil field at the target COG, ECI (average over the last step)")
        vec("T_eddy_T", "output", (0.0, 0.0, 0.0), "N.m",
            "eddy torque of the coil field on the target (seed 000 eq 6), body axes T (average over the last step)")
        vec("F_eddy_N", "output", (0.0, 0.0, 0.0), "N",
            "eddy force of the coil field on the target (seed 000 eq 7), ECI (average over the last step)")
        vec("F_tc_N", "output", (0.0, 0.0, 0.0), "N",
            "reaction force on the chaser (seed 000 eq 8), ECI, average over the last step")
        vec("T_tc_N", "output", (0.0, 0.0, 0.0), "N.m",
            "reaction torque on the chaser about the coil centre (seed 000 eq 9), ECI, average over the last step")
        add("K_J", "output", 0.0, "J", "rotational kinetic energy K (seed 001 eq 12)")
        add("K_NI_J", "output", 0.0, "J", "kinetic energy relative to the orbital frame K_NI (seed 001 eq 33)")
        add("U_NI_J", "output", 0.0, "J", "potential U_NI (seed 001 eq 34)")
        vec("B_earth_N", "output", (0.0, 0.0, 0.0), "T",
            "Earth's magnetic field at the target COG at the current time, ECI (0 when earth_field_model = 0)")
        add("a_m", "output", 0.0, "m", "osculating semi-major axis (0 when mu = 0)")
        add("e", "output", 0.0, "1", "osculating eccentricity (0 when mu = 0)")
        add("i_deg", "output", 0.0, "deg", "osculating inclination (0 when mu = 0)")
        self.add_physics_core()
        self.model = None

    def validate(self):
        try:
            rigid_body.validate_inertia(symmetric_tensor(self, "inertia_T"), "inertia_T")
            validate_tensor(symmetric_tensor(self, "tensor_T"), "tensor_T")
        except ValueError as exc:
            return str(exc)
        return quaternion_message(self, "q0_TN")   # the inputs (coil_axis_N ...) are checked at doStep

    def _build_model(self, state):
        model = target_model(self, state)
        self.use_core(model)
        return model

    def initialize(self):
        self.model = self._build_model(target_initial_state(self))
        self._publish()

    def step(self, current_time, step_size):
        m = self.model
        a = self.coil_axis_N
        if a[0] == 0.0 and a[1] == 0.0 and a[2] == 0.0:
            self.fail(f"input coil_axis_N must be a non-zero vector [1] (ECI), got ({a[0]!r}, {a[1]!r}, {a[2]!r})")
            return False
        m.set_coil(self.coil_centre_N, self.coil_velocity_N, self.coil_axis_N, self.coil_ampere_turns_A,
                   self.coil_loop_radius_m, self.omega_CN_N)
        m.step(current_time, step_size)
        self._publish()
        self.F_tc_N, self.T_tc_N = m.F_tc_avg_N, m.T_tc_avg_N
        self.B_coil_N, self.F_eddy_N, self.T_eddy_T = m.B_coil_N, m.F_eddy_N, m.T_eddy_T
        return True

    def _publish(self):
        m = self.model
        s = m.state
        r, v, q, w = s[0:3], s[3:6], s[6:10], s[10:13]
        self.r_TN_N, self.v_TN_N, self.omega_TN_T = r, v, w
        self.q_TN_w, self.q_TN_x, self.q_TN_y, self.q_TN_z = q
        self.omega_norm_deg_s = norm(w) * DEG

    def refresh_lazy_outputs(self):
        m = self.model
        if m is None:          # initialisation failed (or not done): keep the start values
            return
        s = m.state
        r, v, q, w = s[0:3], s[3:6], s[6:10], s[10:13]
        if self.mu_m3_s2 > 0.0:
            en = energy_integrals_N(m.inertia_T, w, q, r, v, self.mu_m3_s2)
            self.K_J, self.K_NI_J, self.U_NI_J = en.K, en.K_NI, en.U_NI
        else:
            self.K_J = rigid_body.rotational_kinetic_energy(w, m.inertia_T)
            self.K_NI_J, self.U_NI_J = self.K_J, 0.0
        a, e, i = osculating_aei(r, v, self.mu_m3_s2)
        self.a_m, self.e, self.i_deg = a, e, i * DEG
        self.B_earth_N = list(m.earth_field_N(r, m.time_s))

    def get_model_state(self):
        if self.model is None:
            return {"state": None}
        return {"state": list(self.model.state), "time_s": self.model.time_s}

    def set_model_state(self, state):
        if state["state"] is not None:
            self.model = self._build_model(tuple(state["state"]))
            self.model.time_s = state.get("time_s", 0.0)
