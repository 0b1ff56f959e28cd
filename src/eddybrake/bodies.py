"""The two bodies of the Eddy Brake as plain-Python models: what each FMU runs inside ``doStep``.

:class:`TargetModel` is the target rigid body with its loads: point-mass gravity (seed 000
eq 22), gravity-gradient torque (seed 001 eqs 6-8, vector form), Magnetic Tensor Theory torque
and force in the chaser coil's field (seed 000 eqs 6-7, exact loop field or dipole) and the eddy
torque in the Earth's field (seed 001 eq 50; aligned dipole or IGRF).  :class:`ChaserModel` is the chaser
rigid body carrying the coil, with gravity, maneuvers and the magnetic reactions (seed 000
eqs 13, 15).  Both integrate over a communication step with ``rigid_body.rk4_step`` in equal
sub-steps, the inputs held over the step.

The FMU scripts (``src/target_fmu``, ``src/chaser_fmu``) only marshal FMI variables into these
classes, so the physics can be run and tested without FMI (and the benchmarks compare the two).

Reactions as step averages
--------------------------
The target's RK4 step changes its momentum by the RK4 quadrature of the loads,
:math:`\\Delta\\vec p = \\tfrac h6 (\\vec F_1 + 2\\vec F_2 + 2\\vec F_3 + \\vec F_4)`, and (with the
projection of ``rk4_step``) its angular momentum by the same quadrature of the torques.
:class:`TargetModel` averages the coil reactions (seed 000 eqs 8-9) with exactly these weights, so
``F_tc_avg_N * h`` is minus the impulse the target received from the coil: the chaser applying it
over its next step closes the momentum balance up to the one step in transit.

The coil pose inside a step
---------------------------
Both bodies fly at ~7.5 km/s: a coil centre held fixed in ECI over a 1 s step would leave the
target kilometres away from it by the end of the step.  The target therefore receives the coil
centre *and its velocity* at the start of the step and moves it, inside the step, as a point in
free fall under the same point-mass gravity (third-order Taylor series,
:math:`\\vec c(\\tau) = \\vec c + \\vec v\\tau + \\tfrac12\\vec g\\tau^2 + \\tfrac16\\dot{\\vec g}\\tau^3`,
error :math:`\\sim \\ddot g\\tau^4/24 \\approx 4\\cdot 10^{-7}` m at 1 s in LEO), and turns the coil axis
with the chaser's angular velocity (held).  What is left out over one step is the chaser's
maneuver and magnetic acceleration (~1e-5 m/s², i.e. ~5e-6 m over 1 s).

Combined coil and Earth fields
------------------------------
The eddy currents are linear in their source (seed 000 eq 2), so the two fields superpose:
:math:`\\vec\\Omega = (\\vec\\omega_T - \\vec\\omega_C)\\times\\vec B_c + \\vec\\omega_T\\times\\vec B_E`
(the coil field rotates with the chaser, eq 17; the aligned-dipole Earth field is steady in N, so
its source is the inertial rate, seed 001 eq 50), :math:`\\vec m = \\mathbf M_{eff}\\vec\\Omega`,
torque :math:`\\vec m\\times(\\vec B_c + \\vec B_E)`, force :math:`(\\Lambda_c + \\Lambda_E)\\vec m`.
Only the coil part (:math:`\\vec m\\times\\vec B_c`, :math:`\\Lambda_c\\vec m`) reacts on the chaser.

The Earth's field
-----------------
``earth_field="dipole"``: the centred dipole of moment ``-earth_dipole_A_m2 z_N``, steady in N,
torque and force (:math:`\\Lambda_E\\vec m`) evaluated at every stage.

``earth_field="igrf"``: the IGRF-14 main field of ``eddybrake.geomag`` (degree 13, rotating with
the Earth, epoch ``epoch_jd`` at t = 0; frames and neglected terms in docs/physics/geomag.md).
A synthesis costs ~55 us, so it is not evaluated at the RK4 stages.  Per communication step
[t0, t0+h] the field is evaluated at the start position and at the free-fall prediction of the
end position :math:`\\vec r + \\vec v h + \\tfrac12 \\vec g h^2` (at t0+h, so the Earth's
rotation is in it), and the stages use the linear interpolation in time
:math:`\\vec B_E(\\tau) = \\vec B_0 + (\\vec B_1 - \\vec B_0)\\tau/h`.  The end value is reused
as the next start value when the next step starts where this one ended (same time, position
within 1 m of the prediction), so there is about one synthesis per step.  Errors at 770 km with
h = 1 s: the field along the path has :math:`|\\ddot{\\vec B}| \\lesssim 6 (v/r)^2 |B| \\approx
7\\cdot10^{-6}|B|` per s², so the interpolation error is :math:`\\le h^2|\\ddot B|/8 \\approx
10^{-6}|B|` (0.03 nT); the prediction misses the end position by :math:`\\sim |\\dot g| h^3/6
\\approx 2` mm, i.e. :math:`10^{-9}|B|` (tests/test_geomag.py, test_bodies_igrf in
tests/test_envisat.py).  The eddy force of the IGRF gradient (:math:`\\Lambda_E\\vec m \\sim
3|B||m|/r \\approx 10^{-11}` N for Envisat) is neglected; the torque is seed 001 eq 50 with the
inertial rate, :math:`\\vec\\Omega = \\vec\\omega_{TN}\\times\\vec B_E`.  Also neglected, as in the
paper: the eddy currents of the field's own change along the orbit and with the Earth's
rotation (:math:`-\\dot{\\vec B}_N` in Ω, about 2n/ω ≈ 4 % of ω×B for Envisat at 2.67 °/s; it
does not rotate with the body, so its mean effect on the spin decay is of second order), unless
``earth_field_rate=True``.
"""
from __future__ import annotations

import math

from . import orbit, rigid_body
from .coil import _check_coil, dipole_field_and_jacobian, loop_field_and_jacobian_fn, loop_moment
from .vec import Mat3, Vec3, quat_to_dcm, unit

#: Earth-field models of :class:`TargetModel`
EARTH_FIELDS = ("off", "dipole", "igrf")

#: Earth's dipole moment magnitude [A m^2] (IGRF-13 g10, g11, h11 at 2015: 7.72e22)
EARTH_DIPOLE_A_M2 = 7.72e22
_W = (1.0 / 6.0, 2.0 / 6.0, 2.0 / 6.0, 1.0 / 6.0)   # RK4 stage weights, calls k1..k4


def _is_diagonal(m: Mat3) -> bool:
    """All off-diagonal entries of the 3x3 ``m`` are zero."""
    return all(m[i][j] == 0.0 for i in range(3) for j in range(3) if i != j)


def substeps(step_s: float, internal_step_s: float) -> int:
    """Number of equal RK4 sub-steps so that none exceeds ``internal_step_s``."""
    return max(1, math.ceil(step_s / internal_step_s - 1e-9))


class TargetModel:
    """Target rigid body with gravity, gravity gradient and eddy-current loads.

    Parameters
    ----------
    mass_kg, inertia_T :
        Mass [kg] and inertia tensor about the COG in target axes T [kg m^2].
    tensor_T :
        Magnetic tensor M in target axes [S m^4] (seed 000 eq 2), symmetric positive semi-definite.
    mu_eff :
        Efficiency factor (seed 000 eq 5), M_eff = mu_eff M.
    state0 :
        13-float state ``r_TN_N, v_TN_N, q_TN, omega_TN_T`` (see ``rigid_body``).
    mu :
        Gravitational parameter [m^3/s^2]; 0 switches gravity (and the gravity gradient) off.
    gravity, gravity_gradient, coil_eddy :
        Switches of the point-mass gravity, the gravity-gradient torque, the coil-field eddy loads.
    coil_field :
        ``"exact"`` (circular loop, elliptic integrals) or ``"dipole"`` (seed 000 eq 72).
    earth_field :
        ``"off"``, ``"dipole"`` (aligned, centred dipole of moment ``-earth_dipole_A_m2 z_N``) or
        ``"igrf"`` (IGRF-14, see the module docstring).
    epoch_jd :
        Julian date (UTC) of t = 0, for ``earth_field="igrf"`` (default 2013-09-25 00:00,
        the Envisat epoch of seed 001 sec. 4.4).  The inertial frame N is then the mean
        equator and equinox of that date.
    igrf_nmax :
        Degree of the IGRF synthesis (1..13).
    earth_field_rate :
        Add the eddy source of the Earth field's own change along the path,
        :math:`\\vec\\Omega = \\vec\\omega_{TN}\\times\\vec B_E - \\dot{\\vec B}_E` (``eddy.eddy_source``),
        with :math:`\\dot{\\vec B}_E = \\Lambda_E\\vec v` for the dipole and the step's interpolation
        rate for the IGRF.  Off by default: seed 001 eq 50 has only ω×B.
    internal_step_s :
        Largest RK4 sub-step [s].

    The coil inputs change through :meth:`set_coil` only (it resets the caches of the hot path:
    the coil field function of (N I, a) and the coil pose of the last stage time).
    """

    def __init__(self, mass_kg: float, inertia_T: Mat3, tensor_T: Mat3, mu_eff: float,
                 state0, mu: float = orbit.MU_EARTH, gravity: bool = True,
                 gravity_gradient: bool = True, coil_eddy: bool = True, coil_field: str = "exact",
                 earth_field: str = "off", earth_dipole_A_m2: float = EARTH_DIPOLE_A_M2,
                 internal_step_s: float = 1.0, epoch_jd: float = 2456560.5, igrf_nmax: int = 13,
                 earth_field_rate: bool = False):
        from .eddy import validate_mu_eff, validate_tensor
        self.mass_kg = rigid_body.validate_mass(mass_kg)
        self.inertia_T = rigid_body.validate_inertia(inertia_T, "inertia_T")
        self.inertia_inv_T = rigid_body.inertia_inverse(self.inertia_T, "inertia_T")
        mu_eff = validate_mu_eff(mu_eff)
        tensor_T = validate_tensor(tensor_T, "tensor_T")
        self.M_eff_T = tuple(tuple(mu_eff * x for x in row) for row in tensor_T)
        # principal axes: loads() skips the products by the zero entries (rigid_body.rk4_step does
        # the same for I and I^-1; same values, see there)
        self._inertia_diag = _is_diagonal(self.inertia_T)
        self._M_diag = _is_diagonal(self.M_eff_T)
        if coil_field not in ("exact", "dipole"):
            raise ValueError(f"coil_field must be 'exact' or 'dipole', got {coil_field!r}")
        if earth_field not in EARTH_FIELDS:
            raise ValueError(f"earth_field must be 'off', 'dipole' or 'igrf', got {earth_field!r}")
        if not (math.isfinite(mu) and mu >= 0.0):
            raise ValueError(f"mu must be >= 0 m^3/s^2, got {mu!r}")
        if not internal_step_s > 0.0:
            raise ValueError(f"internal_step_s must be > 0 s, got {internal_step_s!r}")
        self.mu, self.internal_step_s = mu, internal_step_s
        self.gravity = gravity and mu > 0.0
        self.gravity_gradient = gravity_gradient and mu > 0.0
        self.coil_eddy, self.coil_field, self.earth_field = coil_eddy, coil_field, earth_field
        self.m_earth_N = (0.0, 0.0, -earth_dipole_A_m2)
        self.earth_field_rate = bool(earth_field_rate)
        self.igrf = None
        if earth_field == "igrf":
            from .geomag import IgrfField
            self.igrf = IgrfField(epoch_jd, nmax=igrf_nmax)
        # IGRF field over the current step: B_E(t) = B_E0 + (t - t0) B_E_rate (see the docstring)
        self._BE0: Vec3 = (0.0, 0.0, 0.0)
        self._BE_rate: Vec3 = (0.0, 0.0, 0.0)
        self._BE_end = None            # (t_end, r_end predicted, B at it) for reuse
        self.B_earth_N: Vec3 = (0.0, 0.0, 0.0)   # Earth field at the predicted end of the step
        self.time_s = 0.0                          # time of ``state`` [s] (end of the last step)
        self.state = rigid_body.check_state(state0, "state0")
        # coil inputs (held over a step) and outputs of the last step
        self.coil_centre_N: Vec3 = (0.0, 0.0, 0.0)
        self.coil_velocity_N: Vec3 = (0.0, 0.0, 0.0)
        self.coil_axis_N: Vec3 = (1.0, 0.0, 0.0)
        self.coil_ampere_turns_A = 0.0
        self.coil_radius_m = 1.0
        self.omega_CN_N: Vec3 = (0.0, 0.0, 0.0)
        self.F_tc_avg_N: Vec3 = (0.0, 0.0, 0.0)
        self.T_tc_avg_N: Vec3 = (0.0, 0.0, 0.0)   # about the (moving) coil centre
        self.B_coil_N: Vec3 = (0.0, 0.0, 0.0)
        self.F_eddy_N: Vec3 = (0.0, 0.0, 0.0)
        self.T_eddy_T: Vec3 = (0.0, 0.0, 0.0)
        self._calls = 0
        self._t0 = 0.0
        self._g = self._gdot = (0.0, 0.0, 0.0)
        self._acc = (0.0,) * 12
        # caches of the hot path (bit-identical: the same values, computed once)
        self._coil_fn = None           # coil field + Jacobian of (N I, a): made on first use
        self._pose_tau = None          # coil_pose(tau) of the last stage time (stages 2, 3 share it)
        self._pose = None
        self._substeps = (None, None, 1, 0.0)   # (h, internal_step_s, substeps, h/substeps), last step

    def set_coil(self, centre_N: Vec3, velocity_N: Vec3, axis_N: Vec3, ampere_turns_A: float,
                 radius_m: float, omega_CN_N: Vec3) -> None:
        """The chaser's coil at the start of the next step: centre [m] and its velocity [m/s]
        (ECI), axis, ampere-turns N I [A], radius [m], and the chaser's angular velocity [rad/s]
        (ECI).  Inside the step the centre falls freely and the axis turns with ``omega_CN_N``."""
        if not radius_m > 0.0:
            raise ValueError(f"coil radius must be > 0 m, got {radius_m!r}")
        ampere_turns_A, radius_m = float(ampere_turns_A), float(radius_m)
        if ampere_turns_A != self.coil_ampere_turns_A or radius_m != self.coil_radius_m:
            self._coil_fn = None
        self._pose_tau = None
        self.coil_centre_N = tuple(centre_N)
        self.coil_velocity_N = tuple(velocity_N)
        self.coil_axis_N = unit(tuple(axis_N))
        self.coil_ampere_turns_A = ampere_turns_A
        self.coil_radius_m = radius_m
        self.omega_CN_N = tuple(omega_CN_N)
        # Taylor coefficients of the free fall of the centre: g and dg/dt at the start
        c, v = self.coil_centre_N, self.coil_velocity_N
        if self.mu > 0.0:
            r2 = c[0] * c[0] + c[1] * c[1] + c[2] * c[2]
            r = math.sqrt(r2)
            k = -self.mu / (r2 * r)
            rv = 3.0 * (c[0] * v[0] + c[1] * v[1] + c[2] * v[2]) / r2
            self._g = (k * c[0], k * c[1], k * c[2])
            self._gdot = (k * (v[0] - rv * c[0]), k * (v[1] - rv * c[1]), k * (v[2] - rv * c[2]))
        else:
            self._g = self._gdot = (0.0, 0.0, 0.0)

    def coil_pose(self, tau: float) -> tuple[Vec3, Vec3]:
        """Coil centre [m] and axis (ECI) ``tau`` seconds after the start of the step."""
        (cx, cy, cz), (vx, vy, vz) = self.coil_centre_N, self.coil_velocity_N
        (gx, gy, gz), (jx, jy, jz) = self._g, self._gdot
        a2, a3 = 0.5 * tau * tau, tau * tau * tau / 6.0
        centre = (cx + vx * tau + gx * a2 + jx * a3,
                  cy + vy * tau + gy * a2 + jy * a3,
                  cz + vz * tau + gz * a2 + jz * a3)
        (ox, oy, oz), n = self.omega_CN_N, self.coil_axis_N
        wx, wy, wz = ox * tau, oy * tau, oz * tau
        angle2 = wx * wx + wy * wy + wz * wz
        if angle2 == 0.0:
            return centre, n
        # Rodrigues: rotate n by the angle |w tau| about w
        angle = math.sqrt(angle2)
        sa, ca = math.sin(angle) / angle, (1.0 - math.cos(angle)) / angle2
        nx, ny, nz = n
        cx, cy, cz = wy * nz - wz * ny, wz * nx - wx * nz, wx * ny - wy * nx
        dx, dy, dz = wy * cz - wz * cy, wz * cx - wx * cz, wx * cy - wy * cx
        return centre, (nx + sa * cx + ca * dx, ny + sa * cy + ca * dy, nz + sa * cz + ca * dz)

    def coil_field_at(self, r_N: Vec3, centre_N: Vec3, axis_N: Vec3) -> tuple[Vec3, Mat3]:
        """Coil field [T] and its Jacobian [T/m] at ``r_N`` for a coil at ``centre_N``, ``axis_N``."""
        return (self._coil_fn or self._make_coil_fn())(centre_N, axis_N, r_N)

    def _make_coil_fn(self):
        """``(centre_N, axis_N, r_N) -> (B, Lambda)`` of the current coil (N I, a), kept until
        they change: ``coil.loop_field_and_jacobian`` with its constants computed once, or the
        dipole of ``coil.loop_moment`` (N I as the current: may be < 0) with ``N I pi a^2``
        computed once (same expressions as those functions)."""
        NI, a = self.coil_ampere_turns_A, self.coil_radius_m
        if self.coil_field == "exact":
            fn = loop_field_and_jacobian_fn(1.0, NI, a)
        else:
            _check_coil(1.0, NI, a)
            k_moment = 1.0 * NI * math.pi * a * a

            def fn(centre_N, axis_N, r_N):
                nx, ny, nz = axis_N
                nn = nx * nx + ny * ny + nz * nz
                if not (nn > 0.0 and math.isfinite(nn)):
                    loop_moment(1.0, NI, a, axis_N)            # raises its error
                k = k_moment / math.sqrt(nn)
                return dipole_field_and_jacobian((k * nx, k * ny, k * nz), (
                    r_N[0] - centre_N[0], r_N[1] - centre_N[1], r_N[2] - centre_N[2]))
        self._coil_fn = fn
        return fn

    def loads(self, t: float, s) -> tuple[Vec3, Vec3]:
        """Force (ECI) and torque (target axes) at a stage; accumulates the coil reactions.

        The hot path of the whole co-simulation (four calls per RK4 step): the attitude matrix
        is formed once and every rotation is written out.  ``tests/test_bodies.py`` checks it
        against numpy, scipy and magpylib implementations of the same equations.
        """
        rx, ry, rz, vnx, vny, vnz, qw, qx, qy, qz, w0, w1, w2 = s
        # dcm_NT (T -> N components) of the unit quaternion, as vec.quat_to_dcm
        xx, yy, zz = qx * qx, qy * qy, qz * qz
        xy, xz, yz = qx * qy, qx * qz, qy * qz
        wx_, wy_, wz_ = qw * qx, qw * qy, qw * qz
        a00 = 1.0 - 2.0 * (yy + zz); a01 = 2.0 * (xy - wz_); a02 = 2.0 * (xz + wy_)  # noqa: E702
        a10 = 2.0 * (xy + wz_); a11 = 1.0 - 2.0 * (xx + zz); a12 = 2.0 * (yz - wx_)  # noqa: E702
        a20 = 2.0 * (xz - wy_); a21 = 2.0 * (yz + wx_); a22 = 1.0 - 2.0 * (xx + yy)  # noqa: E702
        fx = fy = fz = tx = ty = tz = 0.0
        if self.gravity or self.gravity_gradient:
            r2 = rx * rx + ry * ry + rz * rz
            rn = math.sqrt(r2)
            k = self.mu / (r2 * rn)
            if self.gravity:                             # seed 000 eq 22
                km = -k * self.mass_kg
                fx, fy, fz = km * rx, km * ry, km * rz
            if self.gravity_gradient:                    # seed 001 eqs 6-8: 3 mu/R^5 r_T x I r_T
                bx = a00 * rx + a10 * ry + a20 * rz
                by = a01 * rx + a11 * ry + a21 * rz
                bz = a02 * rx + a12 * ry + a22 * rz
                (i00, i01, i02), (i10, i11, i12), (i20, i21, i22) = self.inertia_T
                if self._inertia_diag:
                    ix = i00 * bx; iy = i11 * by; iz = i22 * bz  # noqa: E702
                else:
                    ix = i00 * bx + i01 * by + i02 * bz
                    iy = i10 * bx + i11 * by + i12 * bz
                    iz = i20 * bx + i21 * by + i22 * bz
                g = 3.0 * k / r2
                tx, ty, tz = g * (by * iz - bz * iy), g * (bz * ix - bx * iz), g * (bx * iy - by * ix)
        coil = self.coil_eddy and self.coil_ampere_turns_A != 0.0
        earth = self.earth_field != "off"
        if coil or earth:
            # target rate in N
            nx = a00 * w0 + a01 * w1 + a02 * w2
            ny = a10 * w0 + a11 * w1 + a12 * w2
            nz = a20 * w0 + a21 * w1 + a22 * w2
            sx = sy = sz = 0.0
            if coil:
                tau = t - self._t0
                if tau == self._pose_tau:                   # stage 3 at the time of stage 2
                    c, axis = self._pose
                else:
                    c, axis = self._pose = self.coil_pose(tau)
                    self._pose_tau = tau
                (bcx, bcy, bcz), Lc = (self._coil_fn or self._make_coil_fn())(c, axis, (rx, ry, rz))
                ocx, ocy, ocz = self.omega_CN_N
                ox, oy, oz = nx - ocx, ny - ocy, nz - ocz                 # eq 17, in N
                sx = oy * bcz - oz * bcy                                  # Omega = w x B (eq 3)
                sy = oz * bcx - ox * bcz
                sz = ox * bcy - oy * bcx
            if earth:
                if self.igrf is None:
                    Be, Le = dipole_field_and_jacobian(self.m_earth_N, (rx, ry, rz))
                else:
                    dt_, b0, bd = t - self._t0, self._BE0, self._BE_rate
                    Be, Le = (b0[0] + dt_ * bd[0], b0[1] + dt_ * bd[1], b0[2] + dt_ * bd[2]), None
                sx += ny * Be[2] - nz * Be[1]
                sy += nz * Be[0] - nx * Be[2]
                sz += nx * Be[1] - ny * Be[0]
                if self.earth_field_rate:                 # Omega -= dB/dt|_N (eddy.eddy_source)
                    if Le is None:
                        bd = self._BE_rate
                    else:                                 # steady dipole: dB/dt = Lambda v
                        bd = (Le[0][0] * vnx + Le[0][1] * vny + Le[0][2] * vnz,
                              Le[1][0] * vnx + Le[1][1] * vny + Le[1][2] * vnz,
                              Le[2][0] * vnx + Le[2][1] * vny + Le[2][2] * vnz)
                    sx -= bd[0]; sy -= bd[1]; sz -= bd[2]  # noqa: E702
            # induced moment m = C M_eff C^T Omega (seed 000 eqs 3, 5), the tensor applied in T
            ux = a00 * sx + a10 * sy + a20 * sz
            uy = a01 * sx + a11 * sy + a21 * sz
            uz = a02 * sx + a12 * sy + a22 * sz
            (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = self.M_eff_T
            if self._M_diag:
                vx = m00 * ux; vy = m11 * uy; vz = m22 * uz  # noqa: E702
            else:
                vx = m00 * ux + m01 * uy + m02 * uz
                vy = m10 * ux + m11 * uy + m12 * uz
                vz = m20 * ux + m21 * uy + m22 * uz
            mx = a00 * vx + a01 * vy + a02 * vz
            my = a10 * vx + a11 * vy + a12 * vz
            mz = a20 * vx + a21 * vy + a22 * vz
            Tx = Ty = Tz = 0.0
            if coil:
                Tcx = my * bcz - mz * bcy                                 # eq 6: m x B
                Tcy = mz * bcx - mx * bcz
                Tcz = mx * bcy - my * bcx
                (l00, l01, l02), (l10, l11, l12), (l20, l21, l22) = Lc
                Fcx = l00 * mx + l01 * my + l02 * mz                      # eq 7: Lambda m
                Fcy = l10 * mx + l11 * my + l12 * mz
                Fcz = l20 * mx + l21 * my + l22 * mz
                fx += Fcx; fy += Fcy; fz += Fcz                           # noqa: E702
                Tx, Ty, Tz = Tcx, Tcy, Tcz
                ttx = a00 * Tcx + a10 * Tcy + a20 * Tcz                   # in T axes
                tty = a01 * Tcx + a11 * Tcy + a21 * Tcz
                ttz = a02 * Tcx + a12 * Tcy + a22 * Tcz
                # reaction on the coil about its centre (eqs 8-9, arm from the coil centre),
                # accumulated with the RK4 weights, with the field and torque for the outputs
                ax_, ay_, az_ = rx - c[0], ry - c[1], rz - c[2]
                # (the 12 sums as one tuple: unpacked and rebuilt, cheaper than 12 list updates)
                w = _W[self._calls & 3]
                p0, p1, p2, p3, p4, p5, p6, p7, p8, p9, p10, p11 = self._acc
                self._acc = (p0 - w * Fcx, p1 - w * Fcy, p2 - w * Fcz,
                             p3 - w * (Tcx + ay_ * Fcz - az_ * Fcy),
                             p4 - w * (Tcy + az_ * Fcx - ax_ * Fcz),
                             p5 - w * (Tcz + ax_ * Fcy - ay_ * Fcx),
                             p6 + w * bcx, p7 + w * bcy, p8 + w * bcz,
                             p9 + w * ttx, p10 + w * tty, p11 + w * ttz)
            if earth:
                Tx += my * Be[2] - mz * Be[1]                             # seed 001 eq 50
                Ty += mz * Be[0] - mx * Be[2]
                Tz += mx * Be[1] - my * Be[0]
                if Le is not None:
                    (l00, l01, l02), (l10, l11, l12), (l20, l21, l22) = Le
                    fx += l00 * mx + l01 * my + l02 * mz
                    fy += l10 * mx + l11 * my + l12 * mz
                    fz += l20 * mx + l21 * my + l22 * mz
                tx += a00 * Tx + a10 * Ty + a20 * Tz                      # torque to T axes
                ty += a01 * Tx + a11 * Ty + a21 * Tz
                tz += a02 * Tx + a12 * Ty + a22 * Tz
            else:                               # the coil's torque alone: in T axes above
                tx += ttx; ty += tty; tz += ttz                           # noqa: E702
        self._calls += 1
        return (fx, fy, fz), (tx, ty, tz)

    def _igrf_over_step(self, t: float, h: float, s) -> None:
        """IGRF at the start and at the predicted end of the step [t, t+h]; sets the linear
        interpolation used by :meth:`loads` (module docstring, "The Earth's field")."""
        r = (s[0], s[1], s[2])
        end = self._BE_end
        if (end is not None and end[0] == t and (r[0] - end[1][0]) ** 2 + (r[1] - end[1][1]) ** 2
                + (r[2] - end[1][2]) ** 2 < 1.0):
            b0 = end[2]
        else:
            b0 = self.igrf.field_N(r, t)
        if self.mu > 0.0:
            r2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2]
            k = -0.5 * h * h * self.mu / (r2 * math.sqrt(r2))
        else:
            k = 0.0
        r1 = (r[0] + h * s[3] + k * r[0], r[1] + h * s[4] + k * r[1], r[2] + h * s[5] + k * r[2])
        b1 = self.igrf.field_N(r1, t + h)
        self._BE_end = (t + h, r1, b1)
        self._BE0 = b0
        self._BE_rate = ((b1[0] - b0[0]) / h, (b1[1] - b0[1]) / h, (b1[2] - b0[2]) / h)
        self.B_earth_N = b1

    def earth_field_N(self, r_N: Vec3, t: float) -> Vec3:
        """The Earth's field [T] of this model at ``r_N`` [m] and time ``t`` [s], ECI (exact
        synthesis for IGRF, no interpolation; zeros when ``earth_field="off"``)."""
        if self.earth_field == "dipole":
            return dipole_field_and_jacobian(self.m_earth_N, tuple(r_N))[0]
        if self.igrf is not None:
            return self.igrf.field_N(tuple(r_N), t)
        return (0.0, 0.0, 0.0)

    def step(self, t: float, h: float) -> None:
        """Advance by one communication step ``h`` [s] with the coil inputs of :meth:`set_coil`.

        Afterwards ``F_tc_avg_N``, ``T_tc_avg_N`` (reactions on the chaser, torque about the coil
        centre) and the diagnostics ``B_coil_N``, ``F_eddy_N`` (= -F_tc_avg_N), ``T_eddy_T`` hold
        their averages over the step, with the RK4 weights (see the module docstring).
        """
        h_, hi, n, dt = self._substeps
        if h != h_ or hi != self.internal_step_s:
            n = substeps(h, self.internal_step_s)
            dt = h / n
            self._substeps = (h, self.internal_step_s, n, dt)
        self._acc = (0.0,) * 12
        self._calls = 0
        self._t0 = t
        s = self.state
        if self.igrf is not None:
            self._igrf_over_step(t, h, s)
        for k in range(n):
            s = rigid_body.rk4_step(s, t + k * dt, dt, self.mass_kg, self.inertia_T,
                                    self.inertia_inv_T, self.loads)
        self.state = s
        self.time_s = t + h
        a = self._acc
        k = 1.0 / n
        self.F_tc_avg_N = (k * a[0], k * a[1], k * a[2])
        self.T_tc_avg_N = (k * a[3], k * a[4], k * a[5])
        self.F_eddy_N = (-k * a[0], -k * a[1], -k * a[2])
        self.B_coil_N = (k * a[6], k * a[7], k * a[8])
        self.T_eddy_T = (k * a[9], k * a[10], k * a[11])


class ChaserModel:
    """Chaser rigid body with a circular coil fixed in its body axes C.

    Parameters
    ----------
    mass_kg, inertia_C :
        Mass [kg], inertia about the COG in body axes [kg m^2].
    state0 :
        13-float state ``r_CN_N, v_CN_N, q_CN, omega_CN_C``.
    coil_offset_C, coil_axis_C :
        Coil centre relative to the COG [m] and coil axis (normalised here), body axes.
    coil_radius_m, coil_turns, coil_current_A :
        The coil (baseline of seed 000 sec. II: 1.65 m, 500, 115 A).
    mu, internal_step_s :
        Gravitational parameter (0 = no gravity) and the largest RK4 sub-step.
    conserve_invariants :
        ``False`` (default): the paper's plain RK4 (seed 000 eqs 89-93).  ``True``: RK4 projected
        onto the angular momentum and kinetic energy the loads imply, as the target does
        (:func:`rigid_body.rk4_step`).  The projection removes RK4's spurious energy loss of about
        (nu h)^6/72 per step (nu: body-frame nutation rate); the target tumbles at up to 10 deg/s,
        where that is 0.4 % of the eddy decay, but the controlled chaser turns at about the
        orbital rate (1e-3 rad/s), where it is ~1e-20 per step, below round-off, and the
        projection would only cost time (~3.5 us of the chaser's ~11 us step with it).

    The parameters are read at construction (the hot path keeps constants derived from them);
    the inputs change through :meth:`set_inputs` only.
    """

    def __init__(self, mass_kg: float, inertia_C: Mat3, state0, coil_offset_C: Vec3 = (0.0, 0.0, 0.0),
                 coil_axis_C: Vec3 = (1.0, 0.0, 0.0), coil_radius_m: float = 1.65,
                 coil_turns: float = 500.0, coil_current_A: float = 115.0,
                 mu: float = orbit.MU_EARTH, internal_step_s: float = 1.0,
                 conserve_invariants: bool = False):
        self.mass_kg = rigid_body.validate_mass(mass_kg)
        self.inertia_C = rigid_body.validate_inertia(inertia_C, "inertia_C")
        self.inertia_inv_C = rigid_body.inertia_inverse(self.inertia_C, "inertia_C")
        self.state = rigid_body.check_state(state0, "state0")
        self.coil_offset_C = tuple(coil_offset_C)
        self.coil_axis_C = unit(tuple(coil_axis_C))
        if not coil_radius_m > 0.0:
            raise ValueError(f"coil_radius_m must be > 0 m, got {coil_radius_m!r}")
        if not coil_turns > 0.0:
            raise ValueError(f"coil_turns must be > 0, got {coil_turns!r}")
        if not math.isfinite(coil_current_A):
            raise ValueError(f"coil_current_A must be finite, got {coil_current_A!r}")
        if not (math.isfinite(mu) and mu >= 0.0):
            raise ValueError(f"mu must be >= 0 m^3/s^2, got {mu!r}")
        if not internal_step_s > 0.0:
            raise ValueError(f"internal_step_s must be > 0 s, got {internal_step_s!r}")
        self.coil_radius_m, self.coil_turns, self.coil_current_A = coil_radius_m, coil_turns, coil_current_A
        self.mu, self.internal_step_s = mu, internal_step_s
        self.conserve_invariants = bool(conserve_invariants)
        self.F_man_N = self.T_man_C = self.F_tc_N = self.T_tc_N = (0.0, 0.0, 0.0)
        # constants of the hot path, computed once (same expressions as in loads before)
        self._F_held_N = (0.0, 0.0, 0.0)       # F_man_N + F_tc_N of set_inputs
        self._k_gravity = -mu * self.mass_kg   # -mu m_c, for mu > 0
        self._lever = any(c != 0.0 for c in self.coil_offset_C)
        self._substeps = (None, None, 1, 0.0)  # (h, internal_step_s, substeps, h/substeps), last step
        try:                                   # N I pi a^2 of coil.loop_moment (its checks once)
            _check_coil(coil_turns, coil_current_A, coil_radius_m)
            self._k_moment = coil_turns * coil_current_A * math.pi * coil_radius_m * coil_radius_m
        except ValueError:
            self._k_moment = None              # coil_outputs raises loop_moment's error

    def set_inputs(self, F_man_N: Vec3, T_man_C: Vec3, F_tc_N: Vec3, T_tc_N: Vec3) -> None:
        """Maneuvers (force ECI, torque body axes) and the target's reactions (force through the
        coil centre, torque about it, ECI), held over the next step.  The reaction is moved to the
        chaser's COG with the body-fixed lever of the coil (seed 000 eq 9)."""
        Fm, F_tc = tuple(F_man_N), tuple(F_tc_N)
        self.F_man_N, self.T_man_C = Fm, tuple(T_man_C)
        self.F_tc_N, self.T_tc_N = F_tc, tuple(T_tc_N)
        self._F_held_N = (Fm[0] + F_tc[0], Fm[1] + F_tc[1], Fm[2] + F_tc[2])   # loads' sum, once

    def loads(self, t: float, s) -> tuple[Vec3, Vec3]:
        r"""Force (ECI) and torque (chaser axes) at an RK4 stage.

        .. math::
            \vec F = m_c \vec g(\vec r) + \vec F_{man} + \vec F_{tc}, \qquad
            \vec T_C = \mathbf R^T\left(\vec T_{tc} + (\mathbf R \vec l_C) \times \vec F_{tc}\right)
                       + \vec T_{man,C}

        gravity seed 000 eq (22); the target's reaction (force through the coil centre, torque
        about it) moved to the COG with the lever :math:`\vec l_C` of the coil (eq 9).  Second
        hot path of the co-simulation (four calls per step): the attitude matrix is formed once
        and the rotations are written out (``tests/test_bodies.py`` checks it against numpy and
        scipy).
        """
        rx, ry, rz, _, _, _, qw, qx, qy, qz, _, _, _ = s
        fx, fy, fz = self._F_held_N                    # F_man + F_tc (set_inputs)
        if self.mu > 0.0:
            r2 = rx * rx + ry * ry + rz * rz
            k = self._k_gravity / (r2 * math.sqrt(r2))   # -mu m_c / r^3
            fx += k * rx; fy += k * ry; fz += k * rz  # noqa: E702
        # dcm_NC (C -> N components) of the unit quaternion, as vec.quat_to_dcm
        xx, yy, zz = qx * qx, qy * qy, qz * qz
        xy, xz, yz = qx * qy, qx * qz, qy * qz
        wx_, wy_, wz_ = qw * qx, qw * qy, qw * qz
        a00 = 1.0 - 2.0 * (yy + zz); a01 = 2.0 * (xy - wz_); a02 = 2.0 * (xz + wy_)  # noqa: E702
        a10 = 2.0 * (xy + wz_); a11 = 1.0 - 2.0 * (xx + zz); a12 = 2.0 * (yz - wx_)  # noqa: E702
        a20 = 2.0 * (xz - wy_); a21 = 2.0 * (yz + wx_); a22 = 1.0 - 2.0 * (xx + yy)  # noqa: E702
        tx, ty, tz = self.T_tc_N
        if self._lever:                                # (coil centre - COG) x F_tc, in N
            o, F_tc = self.coil_offset_C, self.F_tc_N
            lx = a00 * o[0] + a01 * o[1] + a02 * o[2]
            ly = a10 * o[0] + a11 * o[1] + a12 * o[2]
            lz = a20 * o[0] + a21 * o[1] + a22 * o[2]
            tx += ly * F_tc[2] - lz * F_tc[1]
            ty += lz * F_tc[0] - lx * F_tc[2]
            tz += lx * F_tc[1] - ly * F_tc[0]
        mx, my, mz = self.T_man_C
        return (fx, fy, fz), (a00 * tx + a10 * ty + a20 * tz + mx,       # R^T T_N + T_man
                              a01 * tx + a11 * ty + a21 * tz + my,
                              a02 * tx + a12 * ty + a22 * tz + mz)

    def step(self, t: float, h: float) -> None:
        h_, hi, n, dt = self._substeps
        if h != h_ or hi != self.internal_step_s:
            n = substeps(h, self.internal_step_s)
            dt = h / n
            self._substeps = (h, self.internal_step_s, n, dt)
        s = self.state
        for k in range(n):
            s = rigid_body.rk4_step(s, t + k * dt, dt, self.mass_kg, self.inertia_C,
                                    self.inertia_inv_C, self.loads, self.conserve_invariants)
        self.state = s

    # --- coil outputs (all from :meth:`coil_outputs`, one attitude matrix) -------------------
    def coil_centre_N(self) -> Vec3:
        """Coil centre: r_C + R l_C [m], ECI."""
        return self.coil_outputs()[0]

    def coil_velocity_N(self) -> Vec3:
        """Velocity of the coil centre: v_C + omega x lever [m/s], ECI."""
        return self.coil_outputs()[1]

    def coil_axis_N(self) -> Vec3:
        return self.coil_outputs()[2]

    def omega_CN_N(self) -> Vec3:
        return self.coil_outputs()[3]

    def coil_moment_N(self) -> Vec3:
        return self.coil_outputs()[4]

    def coil_outputs(self) -> tuple[Vec3, Vec3, Vec3, Vec3, Vec3]:
        """``(coil_centre_N, coil_velocity_N, coil_axis_N, omega_CN_N, coil_moment_N)`` of the
        current state in one pass (one attitude matrix instead of six quaternion rotations):
        what the chaser FMU publishes after every step."""
        s = self.state
        (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = quat_to_dcm((s[6], s[7], s[8], s[9]))
        o, n = self.coil_offset_C, self.coil_axis_C
        lx = a00 * o[0] + a01 * o[1] + a02 * o[2]
        ly = a10 * o[0] + a11 * o[1] + a12 * o[2]
        lz = a20 * o[0] + a21 * o[1] + a22 * o[2]
        w0, w1, w2 = s[10], s[11], s[12]
        wx = a00 * w0 + a01 * w1 + a02 * w2
        wy = a10 * w0 + a11 * w1 + a12 * w2
        wz = a20 * w0 + a21 * w1 + a22 * w2
        axis = (a00 * n[0] + a01 * n[1] + a02 * n[2],
                a10 * n[0] + a11 * n[1] + a12 * n[2],
                a20 * n[0] + a21 * n[1] + a22 * n[2])
        centre = (s[0] + lx, s[1] + ly, s[2] + lz)
        velocity = (s[3] + wy * lz - wz * ly, s[4] + wz * lx - wx * lz, s[5] + wx * ly - wy * lx)
        ax, ay, az = axis                       # loop_moment(N, I, a, axis), N I pi a^2 held
        nn = ax * ax + ay * ay + az * az
        k = self._k_moment
        if k is None or not (nn > 0.0 and math.isfinite(nn)):
            return centre, velocity, axis, (wx, wy, wz), loop_moment(
                self.coil_turns, self.coil_current_A, self.coil_radius_m, axis)
        k = k / math.sqrt(nn)
        return centre, velocity, axis, (wx, wy, wz), (k * ax, k * ay, k * az)


def osculating_aei(r_N: Vec3, v_N: Vec3, mu: float) -> tuple[float, float, float]:
    """Osculating semi-major axis [m], eccentricity, inclination [rad]; zeros when mu = 0 or the
    orbit is not an ellipse (a reported as 0 then, so that outputs stay finite)."""
    if not mu > 0.0:
        return 0.0, 0.0, 0.0
    a, e, i = orbit.state_to_elements(r_N, v_N, mu)[0:3]
    return (a if (math.isfinite(a) and a > 0.0) else 0.0), e, i


__all__ = ["TargetModel", "ChaserModel", "osculating_aei", "substeps", "EARTH_DIPOLE_A_M2", "EARTH_FIELDS"]
