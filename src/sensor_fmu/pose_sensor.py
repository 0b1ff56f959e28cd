"""Pose-sensor FMU (FMI 2.0 co-simulation, pythonfmu) around eddybrake.sensors.PoseSensor.

Between the bodies and the controller: it looks at the true states of the target and the chaser
and gives the controller the target's state as a pose sensor of seed 000 Table 1 measures it
(relative position and attitude, and rates, in the chaser's sensor axes, composed with the
chaser's own state), with the sensor's noise, nominal rate (held between samples), field of view
and range limits, and a validity flag ``valid`` (connected to the controller's
``measurement_valid``: an invalid sample makes it hold its last command and warn).  The physics
and the readings of Table 1 are in :mod:`eddybrake.sensors`; the presets' values are written by
ssp/make_cases.py into each ``ssp/ariane4_<sensor>`` case's sensor.ssv (fmu_common.cases).  The
start values are the paper's chi reading (sec. IV.C.1: 0.001 of the range, 0.003 of a turn,
uniform draws, no FOV or range limit, a sample every communication point).

Timing.  ``doStep(t, h)`` reads the true states at ``t``, takes a sample when one is due
(eddybrake.sensors.sample_index) and sets the outputs to the measurement of the latest sample
composed with the chaser's state at ``t``: the controller, stepped after the sensor in the
Gauss-Seidel order (sensor, controller, target, chaser), senses it at ``t``.  Before the first
doStep the outputs are the truth of the initial inputs (valid).

Variables and connections: docs/fmu_interface.md ("Pose sensor").  Keep this script
declaration-only at top level (pythonfmu executes it twice).
"""
from __future__ import annotations

from pythonfmu.default_experiment import DefaultExperiment

from eddybrake.checks import UNIT_NORM_TOL, is_unit_norm
from eddybrake.sensors import NOISE_DISTRIBUTIONS, PAPER, PoseSensor as SensorCore, SensorSpec, Truth
from fmu_common import FMI_WARNING, NON_NEGATIVE, POSITIVE, FmuSlave, Range

_R_T = 6378137.0 + 700e3      # standalone inputs: 10 m apart on a 700 km orbit, coil axis on the target
_V = 7504.0


class PoseSensor(FmuSlave):
    """Pose sensor (flash LIDAR / camera) of seed 000 Table 1 between the bodies and the controller."""

    description = ("Eddy Brake pose sensor (seed 000 Table 1, sec. IV.C.1): true target and chaser states -> "
                   "sensed target state with noise, nominal rate and hold, field of view and range limits, "
                   "validity flag")
    author = "eddybrake project"
    version = "1.0"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=600.0, step_size=1.0)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        add, vec, integer = self.add_real, self.add_vector, self.add_integer
        p = PAPER
        # ---------------------------------------------------------------- parameters
        add("fov_deg", "parameter", p.fov_deg, "deg",
            "field of view, full cone angle about the boresight (Table 1 FOV); >= 360 sees every direction",
            check=Range(0.0, 360.0, lo_open=True))
        add("range_min_m", "parameter", p.range_min_m, "m", "shortest valid range (Table 1)", check=NON_NEGATIVE)
        add("range_max_m", "parameter", p.range_max_m, "m", "longest valid range (Table 1); 1e300: none",
            check=POSITIVE)
        add("sigma_pos_m", "parameter", p.sigma_pos_m, "m",
            "position noise, standard deviation per sensor axis, absolute part (Table 1 accuracy)",
            check=NON_NEGATIVE)
        add("sigma_pos_rel", "parameter", p.sigma_pos_rel, "1",
            "position noise, standard deviation per axis as a fraction of the range (paper: chi_cm = 0.001)",
            check=NON_NEGATIVE)
        add("sigma_att_deg", "parameter", p.sigma_att_deg, "deg",
            "attitude noise, standard deviation per axis of the small rotation (Table 1; paper 0.003 x 360 deg)",
            check=Range(0.0, 30.0))
        add("rate_hz", "parameter", p.rate_hz, "Hz",
            "nominal sample rate (Table 1), held between samples; 0: a sample at every communication point",
            check=NON_NEGATIVE)
        add("rate_window_s", "parameter", 10.0, "s",
            "estimation window of the rates: their noise is the least-squares slope's of the window's pose fixes",
            check=POSITIVE)
        integer("noise_distribution", "parameter", NOISE_DISTRIBUTIONS.index(p.noise),
                "noise draws: 0 Gaussian (manufacturer sigma), 1 uniform of the same RMS (seed 000 eq 46)",
                lo=0, hi=1)
        vec("boresight_C", "parameter", (1.0, 0.0, 0.0), "1",
            "boresight of the sensor in chaser axes C (the coil axis of the cases); non-zero")
        integer("seed", "parameter", 1, "seed of the sensor's random generator")
        # ---------------------------------------------------------------- inputs: the truth
        vec("r_TN_N", "input", (_R_T, 0.0, 0.0), "m", "true position of the target COG, ECI (N)")
        vec("v_TN_N", "input", (0.0, _V, 0.0), "m/s", "true velocity of the target COG, ECI (N)")
        self._quaternion("q_TN", "input", "true target attitude q_TN (maps T to N)")
        vec("omega_TN_T", "input", (0.0, 0.0, 0.0), "rad/s", "true target body rate w.r.t. N, target axes (T)")
        vec("r_CN_N", "input", (_R_T - 10.0, 0.0, 0.0), "m", "true position of the chaser COG, ECI (N)")
        vec("v_CN_N", "input", (0.0, _V, 0.0), "m/s", "true velocity of the chaser COG, ECI (N)")
        self._quaternion("q_CN", "input", "true chaser attitude q_CN (maps C to N)")
        # ---------------------------------------------------------------- outputs
        vec("sensed_r_TN_N", "output", (_R_T, 0.0, 0.0), "m",
            "sensed target position: chaser position + measured relative position, ECI (N)")
        vec("sensed_v_TN_N", "output", (0.0, _V, 0.0), "m/s",
            "sensed target velocity: chaser velocity + measured relative velocity, ECI (N)")
        self._quaternion("sensed_q_TN", "output", "sensed target attitude: q_CN x measured q_CT")
        vec("sensed_omega_TN_T", "output", (0.0, 0.0, 0.0), "rad/s", "sensed target body rate, target axes (T)")
        add("valid", "output", 1.0, "1",
            "1: the latest sample was inside the field of view and range; 0: invalid (the outputs hold "
            "the last valid measurement; the controller holds its last command)")
        add("range_m", "output", 0.0, "m", "true range |r_TN_N - r_CN_N| at t")
        add("off_boresight_deg", "output", 0.0, "deg", "true angle of the line of sight off the boresight at t")
        add("samples", "output", 0.0, "1", "samples taken so far")
        add("invalid_samples", "output", 0.0, "1", "samples so far outside the field of view or range")
        self._sensor = None

    def _quaternion(self, name, causality, text):
        for c, start in zip("wxyz", (1.0, 0.0, 0.0, 0.0)):
            self.add_real(f"{name}_{c}", causality, start, "1", f"{text}, scalar-first component {c}")

    # ------------------------------------------------------------------ helpers
    def _spec(self) -> SensorSpec:
        return SensorSpec("fmu", self.fov_deg, self.range_min_m, self.range_max_m, self.sigma_pos_m,
                          self.sigma_pos_rel, self.sigma_att_deg, self.rate_hz,
                          NOISE_DISTRIBUTIONS[self.noise_distribution], "FMU parameters")

    def _truth(self) -> Truth:
        return Truth(self.r_TN_N, self.v_TN_N, (self.q_TN_w, self.q_TN_x, self.q_TN_y, self.q_TN_z),
                     self.omega_TN_T, self.r_CN_N, self.v_CN_N,
                     (self.q_CN_w, self.q_CN_x, self.q_CN_y, self.q_CN_z))

    def _quaternion_message(self):
        for name in ("q_TN", "q_CN"):
            q = [getattr(self, f"{name}_{c}") for c in "wxyz"]
            n = sum(x * x for x in q) ** 0.5
            if not is_unit_norm(n):
                return (f"inputs {name}_w, _x, _y, _z must be a unit quaternion (|q| within {UNIT_NORM_TOL:g} "
                        f"of 1), got {tuple(q)!r} with |q| = {n:.17g}")
        return None

    # ------------------------------------------------------------------ FmuSlave hooks
    def validate(self):
        b = self.boresight_C
        if b[0] == 0.0 and b[1] == 0.0 and b[2] == 0.0:
            return "parameter boresight_C must be a non-zero vector [1] (chaser axes), got (0, 0, 0)"
        if not self.range_min_m < self.range_max_m:
            return (f"parameter range_min_m must be < range_max_m, got {self.range_min_m!r} >= "
                    f"{self.range_max_m!r} m")
        return None

    def initialize(self):
        self._sensor = SensorCore(self._spec(), tuple(self.boresight_C), self.seed, self.rate_window_s)
        self.samples = self.invalid_samples = 0.0
        self.valid = 1.0
        if self._quaternion_message() is None:      # initial outputs: the truth of the initial inputs
            self.sensed_r_TN_N, self.sensed_v_TN_N = list(self.r_TN_N), list(self.v_TN_N)
            self.sensed_q_TN_w, self.sensed_q_TN_x, self.sensed_q_TN_y, self.sensed_q_TN_z = (
                self.q_TN_w, self.q_TN_x, self.q_TN_y, self.q_TN_z)
            self.sensed_omega_TN_T = list(self.omega_TN_T)

    def step(self, current_time, step_size):
        message = self._quaternion_message()
        if message:
            self.fail(message)
            return False
        sensor = self._sensor
        was_valid = sensor.valid
        m = sensor.measure(current_time, self._truth())
        self.sensed_r_TN_N, self.sensed_v_TN_N, self.sensed_omega_TN_T = (
            list(m.r_TN_N), list(m.v_TN_N), list(m.omega_TN_T))
        self.sensed_q_TN_w, self.sensed_q_TN_x, self.sensed_q_TN_y, self.sensed_q_TN_z = m.q_TN
        self.valid = 1.0 if m.valid else 0.0
        self.range_m, self.off_boresight_deg = m.range_m, m.off_boresight_deg
        self.samples, self.invalid_samples = float(sensor.samples), float(sensor.invalid_samples)
        if was_valid != m.valid:
            if m.valid:
                self.log_message(f"t = {current_time!r} s: target back in the field of view and range")
            else:
                self.log_message(f"t = {current_time!r} s: invalid measurement: range {m.range_m:.6g} m "
                                 f"(valid {self.range_min_m:g} - {self.range_max_m:g} m), line of sight "
                                 f"{m.off_boresight_deg:.6g} deg off the boresight (FOV/2 = "
                                 f"{0.5 * self.fov_deg:g} deg)", FMI_WARNING)
        return True

    # ------------------------------------------------------------------ FMU state
    def get_model_state(self):
        return {"sensor": None if self._sensor is None else self._sensor.get_state()}

    def set_model_state(self, state):
        if state["sensor"] is None:
            self._sensor = None
            return
        self._sensor = SensorCore(self._spec(), tuple(self.boresight_C), self.seed, self.rate_window_s)
        self._sensor.set_state(state["sensor"])
