"""Pose sensors of seed 000 Table 1 (AVGS, DragonEye, TriDAR, VNS) and the paper's chi reading.

What the pose-sensor FMU (``src/sensor_fmu/pose_sensor.py``) wraps: between the bodies and the
controller it measures the pose of the target relative to the chaser (relative position and
attitude, and their rates) as a flash LIDAR or camera does, with

* noise from the stated accuracy (:func:`position_noise`, :func:`attitude_noise`,
  :func:`rate_noise_sigma`; one draw function per distribution, :func:`gaussian_draw`,
  :func:`uniform_draw` of seed 000 eq 46);
* its nominal rate with a hold between samples (:func:`sample_index`);
* its field of view and range limits (:func:`in_field_of_view`, :func:`in_range`): outside
  them the sample is invalid and the controller holds its last command.

Table 1 of seed 000 (sec. IV.C), "Performance of pose estimation sensors tested in space"::

    Sensor                    FOV     Range        Accuracy                  Nominal rate
    AVGS                      8 deg   1 - 300 m    0.15 m / 0.5 deg (10 m)   5 Hz
    DragonEye 3D Flash LIDAR  45 deg  < 1.5 km     15 cm (3 sigma)           5 Hz
    TRIDAR                    30 deg  0.5 m - 2 km 1 cm / 1 deg (< 10 m)     5 - 10 Hz
    VNS Flash LIDAR           20 deg  < 5 km       10-20 cm (3 sigma, 10 m)  < 30 Hz

and sec. IV.C.1: "range accuracies in the order of few centimeters or less at our baseline
distance of 10 meters, which is approximately a 0.1 % error (chi_cm = 0.001). Attitude accuracies
... in the order of 1 degree or less, which is approximately a 0.3 % error (chi_cm = 0.003)".

Readings (the table leaves these open; chosen deliberately, :data:`PRESETS` names each):

* FOV is the full cone angle about the boresight: valid while the line of sight is within
  FOV/2 of it.  The boresight is the coil axis (the chaser points its coil, and the sensor with
  it, at the target).
* An accuracy without "3 sigma" is read as one standard deviation (AVGS, TriDAR: the stricter
  reading for the controller); "3 sigma" is divided by 3; a span (VNS 10-20 cm) takes its upper
  end.  The position sigma applies to each of the three components of the relative position in
  sensor axes (a LIDAR's point-cloud centroid errs laterally as much as in range).
* DragonEye and VNS state no attitude accuracy: 1 deg, the paper's "1 degree or less".
* TriDAR's 5 - 10 Hz: 5 Hz (the rate of the quoted 1 cm / 1 deg, "in real time (5 Hz)"); VNS's
  < 30 Hz: 30 Hz.
* The paper's chi reading (:data:`PAPER`): position sigma 0.001 x range, attitude sigma 0.003 of
  a full turn (1.08 deg, the paper's "1 degree ... approximately 0.3 %"), uniform draws as eq
  (46), no FOV or range limit, a sample at every communication point.
* Rates: a pose sensor gives poses; its rates come from an estimator.  We add white noise of the
  standard deviation of the least-squares slope of the N = rate x window pose fixes of an
  estimation window (:func:`rate_noise_sigma`), without the estimator's lag.

Plain floats and the standard library only (this module runs inside the sensor FMU).
"""
from __future__ import annotations

import random
from dataclasses import dataclass
from math import acos, cos, floor, pi, sqrt
from typing import NamedTuple

from .vec import Quat, Vec3, dot, norm, quat_conj, quat_mul, quat_normalize

__all__ = ["SensorSpec", "PRESETS", "PAPER", "NOISE_DISTRIBUTIONS", "gaussian_draw", "uniform_draw",
           "position_noise", "attitude_noise", "rate_noise_sigma", "in_field_of_view", "in_range",
           "sample_index", "Truth", "Measurement", "PoseSensor"]

_DEG = pi / 180.0
_tuple_new = tuple.__new__      # a NamedTuple from its values without its Python-level __new__
_SQRT3 = sqrt(3.0)
#: ``noise_distribution`` of the FMU: 0 Gaussian (manufacturer sigma), 1 uniform (eq 46).
NOISE_DISTRIBUTIONS = ("gaussian", "uniform")


@dataclass(frozen=True)
class SensorSpec:
    """One sensor's numbers (SI and degrees as named); :data:`PRESETS` has Table 1's."""

    name: str
    fov_deg: float              #: full cone angle of the field of view [deg] (360: all directions)
    range_min_m: float          #: shortest valid range [m]
    range_max_m: float          #: longest valid range [m]
    sigma_pos_m: float          #: position sigma per axis, absolute part [m]
    sigma_pos_rel: float        #: position sigma per axis, part proportional to the range [-]
    sigma_att_deg: float        #: attitude sigma per axis (small rotation) [deg]
    rate_hz: float              #: nominal rate [Hz] (0: a sample at every communication point)
    noise: str                  #: "gaussian" or "uniform"
    source: str                 #: where the numbers come from


#: The four sensors of seed 000 Table 1, with the readings of the module docstring.
PRESETS: dict[str, SensorSpec] = {
    "avgs": SensorSpec("AVGS (NASA)", 8.0, 1.0, 300.0, 0.15, 0.0, 0.5, 5.0, "gaussian",
                       "Table 1: 8 deg, 1-300 m, 0.15 m / 0.5 deg at 10 m (read as 1 sigma), 5 Hz"),
    "dragoneye": SensorSpec("DragonEye 3D Flash LIDAR (ASC)", 45.0, 0.0, 1500.0, 0.05, 0.0, 1.0, 5.0,
                            "gaussian", "Table 1: 45 deg, < 1.5 km, 15 cm (3 sigma), 5 Hz; attitude not "
                            "stated: 1 deg (sec. IV.C.1, '1 degree or less')"),
    "tridar": SensorSpec("TriDAR (Neptec)", 30.0, 0.5, 2000.0, 0.01, 0.0, 1.0, 5.0, "gaussian",
                         "Table 1: 30 deg, 0.5 m-2 km, 1 cm / 1 deg below 10 m (read as 1 sigma), "
                         "5-10 Hz: 5 Hz (sec. IV.C: '1 cm/1 degree in real time (5 Hz)')"),
    "vns": SensorSpec("VNS Flash LIDAR (Ball Aerospace)", 20.0, 0.0, 5000.0, 0.20 / 3.0, 0.0, 1.0, 30.0,
                      "gaussian", "Table 1: 20 deg, < 5 km, 10-20 cm (3 sigma at 10 m): 20 cm, < 30 Hz: "
                      "30 Hz; attitude not stated: 1 deg (sec. IV.C.1)"),
}
#: The paper's own reading of the sensors, sec. IV.C.1: chi_cm = 0.001 on the range, 0.003 on the
#: attitude, uniform draws (eq 46), no field-of-view or range limit.
PAPER = SensorSpec("paper chi (sec. IV.C.1)", 360.0, 0.0, 1e300, 0.0, 0.001, 0.003 * 360.0, 0.0, "uniform",
                   "sec. IV.C.1: chi_cm = 0.001 (range, 1 cm at 10 m), 0.003 (attitude, 1.08 deg = 0.3 % "
                   "of a turn), eq (46) uniform")


# --------------------------------------------------------------------------------------------
# noise
# --------------------------------------------------------------------------------------------

def gaussian_draw(rng: random.Random, sigma: float) -> float:
    """One zero-mean normal draw of standard deviation ``sigma`` (the manufacturers' sigma of
    Table 1, seed 000).  ``rng.gauss``."""
    return rng.gauss(0.0, sigma)


def uniform_draw(rng: random.Random, sigma: float) -> float:
    """One zero-mean uniform draw of RMS ``sigma``: :math:`\\sqrt 3\\,(2\\,\\mathrm{RND} - 1)\\,\\sigma`,
    the form of seed 000 eq (46) (uniform on :math:`[-\\sqrt3\\sigma, \\sqrt3\\sigma]`, eq 45)."""
    return _SQRT3 * sigma * (2.0 * rng.random() - 1.0)


_DRAWS = {"gaussian": gaussian_draw, "uniform": uniform_draw}


def position_noise(rng: random.Random, sigma_m: float, noise: str = "gaussian") -> Vec3:
    """Noise of a measured relative position [m]: three independent draws of ``sigma_m`` (Table 1
    accuracy, per axis of the sensor frame)."""
    draw = _DRAWS[noise]
    return (draw(rng, sigma_m), draw(rng, sigma_m), draw(rng, sigma_m))


def attitude_noise(rng: random.Random, sigma_rad: float, noise: str = "gaussian") -> Quat:
    """Noise of a measured relative attitude: the unit quaternion of the small rotation vector
    :math:`\\delta\\vec\\theta` with three independent draws of ``sigma_rad`` (Table 1 attitude
    accuracy), :math:`\\delta q = (1, \\delta\\vec\\theta/2)` normalised (first order, exact to
    :math:`O(\\sigma^3)`; the rotation angle is :math:`|\\delta\\vec\\theta|` to that order)."""
    draw = _DRAWS[noise]
    return quat_normalize((1.0, 0.5 * draw(rng, sigma_rad), 0.5 * draw(rng, sigma_rad),
                           0.5 * draw(rng, sigma_rad)))


def rate_noise_sigma(sigma: float, rate_hz: float, window_s: float) -> float:
    """Standard deviation of a rate estimated from noisy pose fixes.

    .. math:: \\sigma_{\\dot x} = \\sigma \\sqrt{\\frac{12}{N (N^2 - 1)}}\\, f,
        \\quad N = \\max(2, \\mathrm{round}(f\\,T_w))

    the standard deviation of the least-squares slope of N equally spaced fixes (step 1/f) with
    independent errors of ``sigma`` (:math:`\\sigma^2/\\sum (t_i - \\bar t)^2`, with
    :math:`\\sum (t_i - \\bar t)^2 = N (N^2 - 1)/(12 f^2)`).  Our rate model (the module
    docstring): Table 1 gives poses, not rates.  ``rate_hz`` 0 (a fix per communication step)
    is not allowed here: pass the communication rate.
    """
    if not (rate_hz > 0.0 and window_s > 0.0):
        raise ValueError(f"rate_hz and window_s must be > 0, got {rate_hz!r}, {window_s!r}")
    n = max(2, int(round(rate_hz * window_s)))
    return sigma * sqrt(12.0 / (n * (n * n - 1.0))) * rate_hz


# --------------------------------------------------------------------------------------------
# validity and timing
# --------------------------------------------------------------------------------------------

def in_field_of_view(rho_S: Vec3, boresight_S: Vec3, fov_deg: float) -> bool:
    """Whether the target at ``rho_S`` (sensor frame) is inside the cone of full angle
    ``fov_deg`` about ``boresight_S`` (Table 1 FOV, read as the full angle):
    :math:`\\angle(\\vec\\rho, \\vec b) \\le \\mathrm{FOV}/2`, tested as
    :math:`\\vec\\rho\\cdot\\vec b \\ge |\\vec\\rho||\\vec b|\\cos(\\mathrm{FOV}/2)`.  A FOV of 360
    deg or more sees every direction."""
    if fov_deg >= 360.0:
        return True
    return dot(rho_S, boresight_S) >= norm(rho_S) * norm(boresight_S) * cos(0.5 * fov_deg * _DEG)


def in_range(range_m: float, range_min_m: float, range_max_m: float) -> bool:
    """Whether ``range_min_m <= range_m <= range_max_m`` (Table 1 range)."""
    return range_min_m <= range_m <= range_max_m


def sample_index(t: float, rate_hz: float) -> int:
    """Index k of the latest sample instant :math:`t_k = k/f` at or before ``t`` (1e-9 relative
    slack for a t that is a sample instant in exact arithmetic): :math:`k = \\lfloor f t\\rfloor`.
    The sensor takes a new sample at a communication point when k has grown since the last one
    and holds it otherwise (Table 1 nominal rate, zero-order hold); with a communication step
    longer than 1/f it samples at every point.  ``rate_hz`` 0: -1 (no sample grid)."""
    if rate_hz <= 0.0:
        return -1
    x = t * rate_hz
    return int(floor(x + 1e-9 * max(1.0, abs(x))))


# --------------------------------------------------------------------------------------------
# the sensor
# --------------------------------------------------------------------------------------------

class Truth(NamedTuple):
    """The true states the sensor looks at (ECI N; body axes T, C; quaternions scalar first)."""

    r_TN_N: Vec3
    v_TN_N: Vec3
    q_TN: Quat
    omega_TN_T: Vec3
    r_CN_N: Vec3
    v_CN_N: Vec3
    q_CN: Quat


class Measurement(NamedTuple):
    """The sensed target state (composed with the chaser's own state) and the diagnostics."""

    r_TN_N: Vec3            #: sensed target position [m], N
    v_TN_N: Vec3            #: sensed target velocity [m/s], N
    q_TN: Quat              #: sensed target attitude
    omega_TN_T: Vec3        #: sensed target body rate [rad/s], T
    valid: bool             #: the latest sample was inside the FOV and range
    new_sample: bool        #: a sample was taken at this communication point
    range_m: float          #: true range |rho| at this point [m]
    off_boresight_deg: float  #: true angle of the line of sight off the boresight [deg]


class PoseSensor:
    """A pose sensor of :class:`SensorSpec` ``spec`` with its own ``random.Random(seed)``.

    :meth:`measure` at each communication point: a new sample when :func:`sample_index` has
    grown (always with ``rate_hz`` 0).  A sample inside the FOV and range is a new relative
    measurement: relative position and velocity in sensor (chaser body) axes and relative
    attitude q_CT, each with its noise (12 draws: position 3, velocity 3, attitude 3, body rate
    3).  An invalid sample draws nothing and keeps the last measurement.  Between samples and
    after an invalid one, the last relative measurement is held and composed with the current
    chaser state (a held ECI position would be off by the orbital motion).  Before the first
    valid sample the truth itself is passed on (the controller does not read an invalid one).
    """

    def __init__(self, spec: SensorSpec, boresight_C: Vec3 = (1.0, 0.0, 0.0), seed: int = 1,
                 rate_window_s: float = 10.0, comm_step_s: float = 1.0):
        if spec.noise not in _DRAWS:
            raise ValueError(f"noise must be one of {NOISE_DISTRIBUTIONS}, got {spec.noise!r}")
        if norm(boresight_C) == 0.0:
            raise ValueError("boresight_C must be a non-zero vector")
        self.spec = spec
        self.boresight_C = tuple(float(x) for x in boresight_C)
        self._boresight_norm = norm(self.boresight_C)
        self.rng = random.Random(seed)
        self.rate_window_s = float(rate_window_s)
        rate = spec.rate_hz if spec.rate_hz > 0.0 else 1.0 / comm_step_s
        self._sigma_att = spec.sigma_att_deg * _DEG
        # rate sigmas per unit of the pose sigma (the relative part scales with the range)
        self._rate_factor = rate_noise_sigma(1.0, rate, rate_window_s)
        self._draw = _DRAWS[spec.noise]
        self.last_index: int | None = None      # sample index of the latest sample (None: none yet)
        self.held: tuple | None = None          # (rho_C, rho_dot_C, q_CT, omega_TN_T) measured
        self.valid = True
        self.samples = 0
        self.invalid_samples = 0

    def measure(self, t: float, s: Truth) -> Measurement:
        """The measurement at communication point ``t`` [s] of the true state ``s``.

        Hot path (once per communication step): the chaser's rotation matrix is formed once and
        applied to the four vectors; the noise is :func:`position_noise` and the other draws of
        the same distribution, written out (12 draws: position, velocity, attitude, rate)."""
        spec = self.spec
        r_t, v_t, q_t, w_t, r_c, v_c, q_c = s
        cw, cx, cy, cz = q_c
        # dcm_NC of q_CN (vec.quat_to_dcm): C -> N components; its transpose N -> C
        m00 = 1.0 - 2.0 * (cy * cy + cz * cz)
        m01 = 2.0 * (cx * cy - cw * cz)
        m02 = 2.0 * (cx * cz + cw * cy)
        m10 = 2.0 * (cx * cy + cw * cz)
        m11 = 1.0 - 2.0 * (cx * cx + cz * cz)
        m12 = 2.0 * (cy * cz - cw * cx)
        m20 = 2.0 * (cx * cz - cw * cy)
        m21 = 2.0 * (cy * cz + cw * cx)
        m22 = 1.0 - 2.0 * (cx * cx + cy * cy)
        dx, dy, dz = r_t[0] - r_c[0], r_t[1] - r_c[1], r_t[2] - r_c[2]
        rho = (m00 * dx + m10 * dy + m20 * dz, m01 * dx + m11 * dy + m21 * dz,
               m02 * dx + m12 * dy + m22 * dz)                    # relative position, sensor axes
        r = sqrt(rho[0] * rho[0] + rho[1] * rho[1] + rho[2] * rho[2])
        if spec.rate_hz > 0.0:
            k = sample_index(t, spec.rate_hz)
            new = self.last_index is None or k > self.last_index
        else:
            k, new = -1, True
        if new:
            self.last_index = k
            self.samples += 1
            self.valid = (spec.range_min_m <= r <= spec.range_max_m
                          and in_field_of_view(rho, self.boresight_C, spec.fov_deg))
            if self.valid:
                ex, ey, ez = v_t[0] - v_c[0], v_t[1] - v_c[1], v_t[2] - v_c[2]
                draw, rng = self._draw, self.rng
                sp = spec.sigma_pos_m + spec.sigma_pos_rel * r
                sv = sp * self._rate_factor
                sa = self._sigma_att
                sw = sa * self._rate_factor
                p0, p1, p2 = position_noise(rng, sp, spec.noise)
                rho_dot = (m00 * ex + m10 * ey + m20 * ez + draw(rng, sv),
                           m01 * ex + m11 * ey + m21 * ez + draw(rng, sv),
                           m02 * ex + m12 * ey + m22 * ez + draw(rng, sv))
                dq = attitude_noise(rng, sa, spec.noise)
                q_CT = quat_mul(quat_conj(q_c), q_t)
                self.held = ((rho[0] + p0, rho[1] + p1, rho[2] + p2), rho_dot, quat_mul(q_CT, dq),
                             (w_t[0] + draw(rng, sw), w_t[1] + draw(rng, sw), w_t[2] + draw(rng, sw)))
            else:
                self.invalid_samples += 1
        held = self.held
        if held is None:            # no valid sample yet: the truth (not read by the controller)
            out_r, out_v, out_q, out_w = r_t, v_t, q_t, w_t
        else:
            (a0, a1, a2), (b0, b1, b2), m_q_CT, out_w = held
            out_r = (r_c[0] + m00 * a0 + m01 * a1 + m02 * a2, r_c[1] + m10 * a0 + m11 * a1 + m12 * a2,
                     r_c[2] + m20 * a0 + m21 * a1 + m22 * a2)
            out_v = (v_c[0] + m00 * b0 + m01 * b1 + m02 * b2, v_c[1] + m10 * b0 + m11 * b1 + m12 * b2,
                     v_c[2] + m20 * b0 + m21 * b1 + m22 * b2)
            out_q = quat_normalize(quat_mul(q_c, m_q_CT))
        b = self.boresight_C
        c = (rho[0] * b[0] + rho[1] * b[1] + rho[2] * b[2]) / (r * self._boresight_norm) if r > 0.0 else 1.0
        off = acos(max(-1.0, min(1.0, c))) / _DEG
        return _tuple_new(Measurement, (out_r, out_v, out_q, out_w, self.valid, new, r, off))

    def get_state(self) -> dict:
        """JSON-serialisable state (the random stream, the held measurement, the counters)."""
        v, internal, gauss = self.rng.getstate()
        return {"rng": [v, list(internal), gauss], "last_index": self.last_index,
                "held": None if self.held is None else [list(x) for x in self.held],
                "valid": self.valid, "samples": self.samples, "invalid_samples": self.invalid_samples}

    def set_state(self, state: dict) -> None:
        v, internal, gauss = state["rng"]
        self.rng.setstate((int(v), tuple(int(x) for x in internal), gauss))
        self.last_index = state["last_index"]
        held = state["held"]
        self.held = None if held is None else tuple(tuple(float(x) for x in part) for part in held)
        self.valid = bool(state["valid"])
        self.samples = int(state["samples"])
        self.invalid_samples = int(state["invalid_samples"])
