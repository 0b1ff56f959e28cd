"""PD-controller FMU (FMI 2.0 co-simulation, pythonfmu) around eddybrake.guidance.Controller.

The slave only marshals FMI variables and calls the core: the PD law of seed 000 eqs (34)-(47)
and (52), its delay line and inaccuracy generator all live in :mod:`eddybrake.guidance`.
Variable names and connections follow ``docs/fmu_interface.md``; the user guide, the timing
and the measured overhead are in ``docs/controller_fmu.md``.

Timing.  ``doStep(t, h)`` reads the inputs (the state sensed at ``t``), calls
``Controller.step(t, h, sensed)`` and sets the maneuver outputs to the maneuvers *executed over
[t, t + h]* (delayed by ``delay_s``, perturbed by ``chi_cm``).  The error outputs are those of
the state sensed at ``t``.  A Gauss-Seidel master that steps the controller before the chaser
applies the maneuvers in the same macro step; a Jacobi master adds one step ``h`` of delay.
Before the first ``doStep`` the maneuver outputs are zero and the error outputs are computed
from the initial inputs when these are valid (zero otherwise: an engine may leave the inputs of a
loop unset or at zero until the first ``doStep``, where they are checked).

State.  ``fmi2GetFMUstate``/``SetFMUstate``/serialisation carry, besides every FMI variable,
``Controller.get_state()`` (delay line, random generator, Delta-V sums, step bookkeeping) and the
chaser mass/inertia/coil axis the controller was built with, so a restored instance continues
bit-identically.

Keep this script declaration-only at top level (pythonfmu executes it twice).
"""
from __future__ import annotations

from math import pi, sqrt

from pythonfmu.default_experiment import DefaultExperiment

from eddybrake import orbit
from eddybrake.checks import UNIT_NORM_TOL, is_unit_norm  # the tolerance of the coil axis and quaternion inputs
from eddybrake.guidance import EPS_R_DOT_MODES, INACCURACY_MODES, Controller, ControllerParams, Sensed
from fmu_common import FINITE, FMI_WARNING, NON_NEGATIVE, POSITIVE, FmuSlave, Range
from fmu_common.cases import start_values, start_vector
from fmu_common.cores import controller_initial_outputs, controller_outputs, controller_params

_INERTIA = ("xx", "yy", "zz", "xy", "xz", "yz")
_TAU_TEXT = ("switch the term off with a very large value, e.g. 1e300 (1/tau^2 is then exactly 0, "
             "1/tau a negligible 1e-300)")

# Standalone start values: the Agora chaser (SEED-NOTES fact 1) 10 m radially below the target
# on an 800 km circular equatorial orbit, both in the same circular motion, coil axis +x of C
# with q_CN = identity, so the coil points at the target (all errors zero at t = 0).
_MU_EARTH = orbit.MU_EARTH             # m^3/s^2, the paper's 398600.44 km^3/s^2 (seed 000 eq 22)
_R_TARGET = 6378137.0 + 800e3         # m
_N_ORBIT = sqrt(_MU_EARTH / _R_TARGET ** 3)   # rad/s
_R_CHASER = _R_TARGET - 10.0


class PdController(FmuSlave):
    """PD controller of the Eddy Brake chaser, seed 000 eqs (34)-(47), (52)."""

    description = ("Eddy Brake PD controller (seed 000 eqs 34-47, 52): sensed relative state -> "
                   "delayed, inaccurate maneuvers F_mc1 + F_mc2 (ECI) and T_mc1 (chaser axes)")
    author = "eddybrake project"
    version = "1.0"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=600.0, step_size=1.0)
    input_flags = ("_inputs_dirty",)   # every fmi2SetReal flags the inputs for _check_inputs

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        # parameter start values: the Ariane-4 case of ssp/ariane4 (its controller.ssv;
        # fmu_common.cases, one declaration with ssp/make_cases.py) where it sets the parameter,
        # the core's defaults otherwise; the chaser inputs start at the case's chaser values
        s = start_values("controller")
        chaser = start_values("chaser")
        d = ControllerParams()   # the core's defaults
        # ---------------------------------------------------------------- parameters
        for i in range(1, 6):
            self.add_real(f"tau_m{i}", "parameter", s[f"tau_m{i}"], "s",
                          f"characteristic time tau_m{i} of seed 000 eq (44), gain "
                          f"R_m{i} = 1/tau_m{i}{'^2' if i in (1, 4) else ''}; {_TAU_TEXT}",
                          check=POSITIVE)
        self.add_real("desired_distance_m", "parameter", s["desired_distance_m"], "m",
                      "desired distance d between chaser and target COG (seed 000 eq 35)",
                      check=POSITIVE)
        self.add_real("desired_angle_rad", "parameter", s["desired_angle_rad"], "rad",
                      "desired angle theta_d between coil axis and line of sight (eq 36; signed "
                      "about +z of ECI for pointing_law 1; a cone half-angle in [0, pi/2] for "
                      "pointing_law 2: pi/2 is the configuration perpendicular)",
                      check=Range(-pi, pi))
        self.add_real("delay_s", "parameter", s["delay_s"], "s",
                      "pure delay tau of the executed maneuvers (seed 000 eq 47), any value >= 0",
                      check=NON_NEGATIVE)
        self.add_real("chi_cm", "parameter", s["chi_cm"], "1",
                      "RMS inaccuracy chi_cm of seed 000 eqs (45)-(46), in [0, 1/sqrt(3)]",
                      check=Range(0.0, 1.0 / sqrt(3.0)))
        self.add_integer("seed", "parameter", s["seed"],
                         "seed of the controller's random generator (eq 46 draws)")
        self.add_integer("pointing_law", "parameter", s["pointing_law"],
                         "pointing law: 0 cosine (seed 000 eqs 36/38/41), 1 linear planar about "
                         "+z of ECI (eq 52/57), 2 vector (3D generalisation of eq 52)", lo=0, hi=2)
        self.add_integer("eps_r_dot_mode", "parameter", EPS_R_DOT_MODES.index(d.eps_r_dot_mode),
                         "reading of eq (37): 0 derivative of eq 35 (r.r_dot/(|r| d)), "
                         "1 literal |r_dot|/d", lo=0, hi=1)
        self.add_integer("inaccuracy_mode", "parameter", INACCURACY_MODES.index(d.inaccuracy_mode),
                         "where chi acts: 0 on the gains R_m1..R_m5 (eq 44), 1 on the maneuvers "
                         "F_mc1, F_mc2, T_mc1 (eq 47)", lo=0, hi=1)
        self.add_real("d_th_m", "parameter", s["d_th_m"], "m",
                      "thruster lever arm d_th of the torque term of eq (42)", check=POSITIVE)
        # ---------------------------------------------------------------- inputs
        v_t = _N_ORBIT * _R_TARGET
        v_c = _N_ORBIT * _R_CHASER
        self.add_vector("r_TN_N", "input", (_R_TARGET, 0.0, 0.0), "m",
                        "sensed position of the target COG w.r.t. the Earth's centre, ECI (N)")
        self.add_vector("v_TN_N", "input", (0.0, v_t, 0.0), "m/s",
                        "sensed velocity of the target COG, ECI (N)")
        self._add_quaternion("q_TN", "target attitude q_TN (maps target body T to N)")
        self.add_vector("omega_TN_T", "input", (0.0, 0.0, 0.0), "rad/s",
                        "sensed target body rate w.r.t. N, target body axes (T)")
        self.add_vector("r_CN_N", "input", (_R_CHASER, 0.0, 0.0), "m",
                        "sensed position of the chaser COG w.r.t. the Earth's centre, ECI (N)")
        self.add_vector("v_CN_N", "input", (0.0, v_c, 0.0), "m/s",
                        "sensed velocity of the chaser COG, ECI (N)")
        self._add_quaternion("q_CN", "chaser attitude q_CN (maps chaser body C to N)")
        self.add_vector("omega_CN_C", "input", (0.0, 0.0, 0.0), "rad/s",
                        "sensed chaser body rate w.r.t. N, chaser body axes (C)")
        self.add_real("chaser_mass_kg", "input", chaser["mass_kg"], "kg",
                      "chaser mass m_c (eqs 39, 40, 42), from the chaser FMU", check=POSITIVE)
        for name in _INERTIA:
            i, j = "xyz".index(name[0]), "xyz".index(name[1])
            self.add_real(f"chaser_inertia_C_{name}", "input", chaser[f"inertia_C_{name}"], "kg.m2",
                          f"chaser inertia tensor element I_{name} about the COG, chaser axes C "
                          "(eq 41); the six elements must form a positive definite matrix",
                          check=POSITIVE if i == j else FINITE)
        self.add_vector("coil_axis_C", "input", start_vector(chaser, "coil_axis_C"), "1",
                        f"coil axis (direction of the magnetic moment), unit vector in chaser "
                        f"axes C (|a| within {UNIT_NORM_TOL:g} of 1), from the chaser FMU")
        self.add_real("measurement_valid", "input", 1.0, "1",
                      "1 (default): the sensed state is a valid pose measurement; 0: invalid "
                      "(target outside the pose sensor's field of view or range, sensor FMU "
                      "output valid): no new command, the last one is held (Controller.hold) "
                      "and a warning is logged; values below 0.5 count as invalid",
                      check=Range(0.0, 1.0))
        # ---------------------------------------------------------------- outputs
        self.add_vector("F_man_N", "output", (0.0, 0.0, 0.0), "N",
                        "executed maneuver force F_mc1 + F_mc2 on the chaser, average over "
                        "[t, t+h] of the delayed inaccurate command (eqs 39, 40, 47), ECI (N)")
        self.add_vector("T_man_C", "output", (0.0, 0.0, 0.0), "N.m",
                        "executed maneuver torque T_mc1 on the chaser, average over [t, t+h] "
                        "(eqs 41, 47), chaser body axes (C)")
        self.add_vector("F1_N", "output", (0.0, 0.0, 0.0), "N",
                        "executed distance-keeping force F_mc1 (eq 39), average over [t, t+h], N")
        self.add_vector("F2_N", "output", (0.0, 0.0, 0.0), "N",
                        "executed anti-rotation force F_mc2 (eq 40), average over [t, t+h], N")
        self.add_real("eps_r", "output", 0.0, "1",
                      "distance error (|r| - d)/d of the state sensed at t (eq 35)")
        self.add_real("eps_r_dot", "output", 0.0, "1/s",
                      "rate of the distance error [1/s] at t (eq 37, reading eps_r_dot_mode)")
        self.add_real("eps_theta", "output", 0.0, "1",
                      "pointing error at t, by pointing_law: 0 cos(theta_d) - u_r.m_c [-] "
                      "(eq 36), 1 signed planar angle [rad] (eq 52), 2 |m_c x u_r| = sin(psi) [-] "
                      "(|sin(psi - theta_d)| for theta_d != 0)")
        self.add_real("eps_theta_dot", "output", 0.0, "1/s",
                      "rate of the pointing error at t [1/s] (rad/s for pointing_law 1)")
        self.add_real("pointing_angle_deg", "output", 0.0, "deg",
                      "angle psi between the coil axis and the line of sight chaser -> target at t")
        self.add_real("distance_m", "output", 0.0, "m",
                      "distance |r_TN_N - r_CN_N| between target and chaser COG at t")
        self.add_real("eps_a_deg", "output", 0.0, "deg",
                      "relative attitude angle of the target w.r.t. the chaser at t (eq 53, 3D)")
        self.add_real("eps_a_dot_deg_s", "output", 0.0, "deg/s",
                      "|omega_t - omega_c| at t, relative angular rate of eq (17), ECI")
        self.add_real("omega_c_deg_s", "output", 0.0, "deg/s",
                      "|omega_c|, chaser inertial angular rate at t (eq 34)")
        self.add_real("dv_sum_m_s", "output", 0.0, "m/s",
                      "Delta-V of eq (42) as printed (sum of int|F_mci|/m_c plus the torque "
                      "term) over the executed maneuvers up to t+h")
        self.add_real("dv_combined_m_s", "output", 0.0, "m/s",
                      "Delta-V with int|F_mc1 + F_mc2|/m_c plus the torque term, up to t+h")
        for k in range(1, 6):
            self.add_real(f"chi_{k}", "output", 0.0, "1",
                          f"inaccuracy draw chi_{k} of eq (46) of the sample at t (gains mode: on "
                          f"R_m{k}; maneuvers mode: chi_1..3 on F_mc1, F_mc2, T_mc1)")
        # Integers, not Reals: a master records every Real output, and the results of the cases
        # without a sensor stay as they were (their results.csv hashes)
        self.add_integer("measurement_held", "output", 0,
                         "1 when the sample at t had no valid measurement (measurement_valid < 0.5) "
                         "and the last command is held over [t, t+h], else 0 (a warning)")
        self.add_integer("held_samples", "output", 0,
                         "number of samples so far without a valid measurement (commands held)")
        self.add_physics_core()
        self._controller = None
        self._built_key = None       # (mass, 6 inertia elements, 3 axis components) of the core
        self._valid_key = None       # the same inputs, last validated
        self._inputs_dirty = True    # an input was set since the last check (input_flags)
        self._build_access_tables()

    def _add_quaternion(self, name, text):
        for c, start in zip("wxyz", (1.0, 0.0, 0.0, 0.0)):
            self.add_real(f"{name}_{c}", "input", start, "1",
                          f"{text}, scalar-first component {c}; unit norm within "
                          f"{UNIT_NORM_TOL:g}")

    # ------------------------------------------------------------------ helpers
    def _chaser_key(self):
        a = self.coil_axis_C
        return (self.chaser_mass_kg, self.chaser_inertia_C_xx, self.chaser_inertia_C_yy,
                self.chaser_inertia_C_zz, self.chaser_inertia_C_xy, self.chaser_inertia_C_xz,
                self.chaser_inertia_C_yz, a[0], a[1], a[2])

    def _params(self, key):
        m, xx, yy, zz, xy, xz, yz, ax, ay, az = key
        return controller_params(self, m, ((xx, xy, xz), (xy, yy, yz), (xz, yz, zz)), (ax, ay, az))

    def _build(self, key, state=None):
        """(Re)build the core controller for the chaser inputs ``key``, keeping ``state``."""
        controller = Controller(self._params(key))
        if state is not None:
            controller.set_state(state)
        self.use_core(controller)
        self._controller = controller
        self._built_key = key

    def _sensed(self):
        return Sensed(self.r_TN_N, self.v_TN_N, self.r_CN_N, self.v_CN_N,
                      (self.q_CN_w, self.q_CN_x, self.q_CN_y, self.q_CN_z), self.omega_CN_C,
                      (self.q_TN_w, self.q_TN_x, self.q_TN_y, self.q_TN_z), self.omega_TN_T)

    # ------------------------------------------------------------------ FmuSlave hooks
    def validate(self):
        """The core's parameter combinations (e.g. desired_angle_rad in [0, pi/2] with pointing_law 2),
        checked with the start values of the chaser inputs; messages name the FMI variables.

        The base class calls this at initialization and whenever a parameter changed.  The
        inputs (quaternions, chaser mass, inertia, coil axis) are checked where they are used,
        before each doStep that follows a change (:meth:`_check_inputs`): an engine may leave
        them unset or at zero until the first doStep."""
        try:
            self._params(self._nominal_key).validate()
        except ValueError as exc:
            return f"parameter {exc}"
        return None

    def _chaser_message(self, key):
        """Error message if the chaser inputs ``key`` (mass, inertia, coil axis) are not valid
        together: unit coil axis, positive mass, positive definite inertia."""
        ax, ay, az = key[7:]
        n = sqrt(ax * ax + ay * ay + az * az)
        if not is_unit_norm(n):
            return (f"input coil_axis_C must be a unit vector (|a| within {UNIT_NORM_TOL:g} of "
                    f"1) in chaser axes, got ({ax!r}, {ay!r}, {az!r}) with |a| = {n:.17g}")
        try:
            self._params(key).validate()
        except ValueError as exc:
            text = str(exc)
            if text.startswith("inertia_C"):
                values = ", ".join(f"{e}={v!r}" for e, v in zip(_INERTIA, key[1:7]))
                return (f"inputs chaser_inertia_C_xx, _yy, _zz, _xy, _xz, _yz must form a "
                        f"positive definite matrix [kg.m2], got {values}")
            if text.startswith("mass_kg"):
                return f"input chaser_{text}"
            return f"parameter {text}"
        return None

    def _inputs_quietly_valid(self, key):
        """Every input finite and in range, the chaser inputs and quaternions valid (no log)."""
        for attribute in self._all_input_attributes:
            value = getattr(self, attribute)
            check = self._checks[attribute][3]
            if not all(map(check.contains, value if isinstance(value, list) else [value])):
                return False
        return self._chaser_message(key) is None and self._quaternion_message() is None

    def _quaternion_message(self):
        """Error message if q_TN or q_CN is not a unit quaternion (|q| within the tolerance)."""
        for name, q in (("q_TN", (self.q_TN_w, self.q_TN_x, self.q_TN_y, self.q_TN_z)),
                        ("q_CN", (self.q_CN_w, self.q_CN_x, self.q_CN_y, self.q_CN_z))):
            w, x, y, z = q
            n2 = w * w + x * x + y * y + z * z
            if not is_unit_norm(sqrt(n2)):
                return (f"inputs {name}_w, {name}_x, {name}_y, {name}_z must be a unit quaternion "
                        f"(|q| within {UNIT_NORM_TOL:g} of 1), got ({w!r}, {x!r}, {y!r}, {z!r}) "
                        f"with |q| = {sqrt(n2):.17g}")
        return None

    def initialize(self):
        """Build the core controller when the inputs are already valid (a master that
        propagates the initial outputs in Initialization Mode): the error outputs then describe
        the initial state.  Otherwise (inputs unset or zero, as some engines leave a loop until
        the first doStep) the core is built at the first doStep, from the inputs it gets."""
        self._controller = self._built_key = self._valid_key = None
        self._inputs_dirty = True           # the inputs are checked before the first doStep
        key = self._chaser_key()
        if self._inputs_quietly_valid(key):
            self._build(key)
            self._valid_key = key
            self._set_errors_at_init()

    def _set_errors_at_init(self):
        """Error outputs from the initial inputs (no state change); maneuvers zero."""
        try:
            err, _ = self._controller.evaluate(self._sensed())
        except ValueError:   # e.g. chaser on the target, linear2d axis on z: doStep reports it
            return
        self.__dict__.update(controller_initial_outputs(err))     # the outputs are plain attributes

    def _check_inputs(self):
        """Checks of the inputs the host set since the last step (flagged by ``input_flags``).

        fmu_common has already checked every input for NaN/inf and its range before the step
        (one ``isfinite`` of their sum, the per-variable message only on failure).  Here: the
        unit-norm checks, and the full check of mass/inertia/coil axis only when they changed.
        On a change of the chaser's mass, inertia or coil axis the core controller is rebuilt
        with the new values and its state carried over.
        """
        key = self._chaser_key()
        if key != self._valid_key:
            if not self._check(self._chaser_attributes, validate=False):   # ranges
                return False
            message = self._chaser_message(key)
            if message:
                self.fail(message)
                return False
            self._valid_key = key
        message = self._quaternion_message()
        if message:
            self.fail(message)
            return False
        if self._controller is None:        # inputs not valid at initialization: build now
            self._build(key)
        elif key != self._built_key:
            self._build(key, self._controller.get_state())
        self._inputs_dirty = False
        return True

    def step(self, current_time, step_size):
        if self._inputs_dirty and not self._check_inputs():
            return False
        if self.measurement_valid < 0.5:
            out = self._held_step(current_time, step_size)
        else:
            if self.measurement_held:
                self.measurement_held = 0
                self.log_message(f"t = {current_time!r} s: measurement valid again, new commands")
            out = self._controller.step(current_time, step_size, self._sensed())
        controller_outputs(out, self.r_TN_N, self.r_CN_N, self.__dict__)   # the outputs are plain attributes
        return True

    def _held_step(self, current_time, step_size):
        """A sample without a valid measurement: the core holds its last command
        (:meth:`eddybrake.guidance.Controller.hold`); warning log when a hold starts."""
        if not self.measurement_held:
            self.measurement_held = 1
            self.log_message(f"t = {current_time!r} s: measurement_valid = "
                             f"{self.measurement_valid!r}: invalid pose measurement, the last "
                             "command is held", FMI_WARNING)
        self.held_samples += 1
        return self._controller.hold(current_time, step_size)

    # ------------------------------------------------------------------ FMI value access
    def _build_access_tables(self):
        """The chaser's parameters carried over connections (checked in full when they change).
        Value transfer itself is fmu_common's table-based get_real/set_real."""
        self._chaser_attributes = ("chaser_mass_kg",) + tuple(
            f"chaser_inertia_C_{e}" for e in _INERTIA) + ("coil_axis_C",)
        self._all_input_attributes = tuple(a for a, e in self._checks.items() if e[0] == "input")
        self._nominal_key = self._chaser_key()     # the start values: valid together

    # ------------------------------------------------------------------ FMU state
    def get_model_state(self):
        if self._controller is None:     # before initialization
            return {"controller": None, "built_key": None}
        return {"controller": self._controller.get_state(), "built_key": list(self._built_key)}

    def set_model_state(self, state):
        self._inputs_dirty = True
        self._valid_key = None
        if state["controller"] is None:
            self._controller = None
            self._built_key = None
            return
        # the variables (parameters included) are already restored by the base class
        self._build(tuple(float(x) for x in state["built_key"]), state["controller"])
