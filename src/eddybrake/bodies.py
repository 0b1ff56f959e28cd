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

This module is the readable reference: the loads are composed of the one function per equation
of ``orbit``, ``gravity_gradient``, ``eddy``, ``coil`` and ``vec`` (docs/physics/eddy.md lists
which).  The same steps exist compiled, ``csrc/_cbodies.c`` (module ``eddybrake._cbodies``),
written operation for operation after this code, so they give the same bits
(tests/test_compiled_bodies.py); the models run it where it loads (``core="auto"``) and fall back
to this code otherwise, or for a step the C rejects (the Python step then raises its own error).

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

from . import compiled, orbit, rigid_body
from .coil import dipole_field_and_jacobian, loop_field_and_jacobian_fn, loop_moment
from .eddy import (chaser_reactions, eddy_source, induced_moment_body, moment_force, moment_torque,
                   validate_mu_eff, validate_tensor)
from .gravity_gradient import gravity_gradient_torque
from .orbit import gravity_acceleration, gravity_force
from .vec import (ZERO3, Mat3, Vec3, add, axpy, cross, dot, mat_t_vec, mat_vec, neg, quat_to_dcm,
                  scale, sub, unit)

#: Earth-field models of :class:`TargetModel`
EARTH_FIELDS = ("off", "dipole", "igrf")

#: Earth's dipole moment magnitude [A m^2] (IGRF-13 g10, g11, h11 at 2015: 7.72e22)
EARTH_DIPOLE_A_M2 = 7.72e22


def substeps(step_s: float, internal_step_s: float) -> int:
    """Number of equal RK4 sub-steps so that none exceeds ``internal_step_s``."""
    return max(1, math.ceil(step_s / internal_step_s - 1e-9))


def gravity_rate(r_N: Vec3, v_N: Vec3, mu: float) -> Vec3:
    r"""Time derivative of the point-mass gravity acceleration along a path (seed 000 eq 22).

    .. math:: \dot{\vec g} = -\frac{\mu}{r^3}\left(\vec v - 3\frac{\vec r\cdot\vec v}{r^2}\vec r\right)

    ``(0, 0, 0)`` for ``mu = 0``.  No checks (``r_N`` non-zero).
    """
    if mu == 0.0:
        return ZERO3
    r2 = dot(r_N, r_N)
    return scale(-mu / (r2 * math.sqrt(r2)), axpy(-3.0 * dot(r_N, v_N) / r2, r_N, v_N))


def coil_pose(tau: float, centre_N: Vec3, velocity_N: Vec3, g_N: Vec3, g_rate_N: Vec3,
              axis_N: Vec3, omega_N: Vec3) -> tuple[Vec3, Vec3]:
    r"""Coil centre and axis ``tau`` seconds after they were ``centre_N``, ``axis_N``.

    The centre falls freely (third-order Taylor series of the point-mass free fall, the module
    docstring): :math:`\vec c + \vec v\tau + \tfrac12\vec g\tau^2 + \tfrac16\dot{\vec g}\tau^3`
    (``g_N`` = :func:`orbit.gravity_acceleration`, ``g_rate_N`` = :func:`gravity_rate` at the
    centre); the axis turns with the held chaser rate ``omega_N`` by the angle
    :math:`|\vec\omega|\tau` (Rodrigues: :math:`\hat n + \frac{\sin\phi}{\phi}\vec w\times\hat n +
    \frac{1 - \cos\phi}{\phi^2}\vec w\times(\vec w\times\hat n)`, :math:`\vec w = \vec\omega\tau`,
    :math:`\phi = |\vec w|`).
    """
    centre = axpy(tau * tau * tau / 6.0, g_rate_N, axpy(0.5 * tau * tau, g_N,
                                                         axpy(tau, velocity_N, centre_N)))
    w = scale(tau, omega_N)
    angle2 = dot(w, w)
    if angle2 == 0.0:
        return centre, axis_N
    angle = math.sqrt(angle2)
    c = cross(w, axis_N)
    return centre, axpy((1.0 - math.cos(angle)) / angle2, cross(w, c),
                        axpy(math.sin(angle) / angle, c, axis_N))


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
    core :
        ``"auto"`` (default: the compiled step of ``eddybrake._cbodies`` where it loads, else
        this Python reference), ``"compiled"`` (``ValueError`` if it cannot be loaded) or
        ``"python"``.  ``core`` and ``core_reason`` tell which runs (``eddybrake.compiled``).

    The coil inputs change through :meth:`set_coil` only.  :meth:`step` advances ``state``;
    both cores give the same bits (tests/test_compiled_bodies.py).
    """

    def __init__(self, mass_kg: float, inertia_T: Mat3, tensor_T: Mat3, mu_eff: float,
                 state0, mu: float = orbit.MU_EARTH, gravity: bool = True,
                 gravity_gradient: bool = True, coil_eddy: bool = True, coil_field: str = "exact",
                 earth_field: str = "off", earth_dipole_A_m2: float = EARTH_DIPOLE_A_M2,
                 internal_step_s: float = 1.0, epoch_jd: float = 2456560.5, igrf_nmax: int = 13,
                 earth_field_rate: bool = False, core: str = "auto"):
        self.mass_kg = rigid_body.validate_mass(mass_kg)
        self.inertia_T = rigid_body.validate_inertia(inertia_T, "inertia_T")
        self.inertia_inv_T = rigid_body.inertia_inverse(self.inertia_T, "inertia_T")
        mu_eff = validate_mu_eff(mu_eff)
        tensor_T = validate_tensor(tensor_T, "tensor_T")
        self.M_eff_T = tuple(tuple(mu_eff * x for x in row) for row in tensor_T)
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
        self._BE0: Vec3 = ZERO3
        self._BE_rate: Vec3 = ZERO3
        self._BE_end = None            # (t_end, r_end predicted, B at it) for reuse
        self.B_earth_N: Vec3 = ZERO3   # Earth field at the predicted end of the step
        self.time_s = 0.0              # time of ``state`` [s] (end of the last step)
        self.state = rigid_body.check_state(state0, "state0")
        # coil inputs (held over a step) and outputs of the last step
        self.coil_centre_N: Vec3 = ZERO3
        self.coil_velocity_N: Vec3 = ZERO3
        self.coil_axis_N: Vec3 = (1.0, 0.0, 0.0)
        self.coil_ampere_turns_A = 0.0
        self.coil_radius_m = 1.0
        self.omega_CN_N: Vec3 = ZERO3
        self.F_tc_avg_N: Vec3 = ZERO3
        self.T_tc_avg_N: Vec3 = ZERO3   # about the (moving) coil centre
        self.B_coil_N: Vec3 = ZERO3
        self.F_eddy_N: Vec3 = ZERO3
        self.T_eddy_T: Vec3 = ZERO3
        self._t0 = 0.0                  # start of the current step
        self._fall = None               # (g, dg/dt) at the coil centre: coil_pose's Taylor terms
        self._loop = None               # coil.loop_field_and_jacobian_fn of (N I, a): first use
        self._pose_key = self._pose = None   # coil_pose of the last stage time (stages 2, 3 share it)
        self._sums = (ZERO3,) * 4       # RK4-weighted sums of F_tc, T_tc, B_coil, T_eddy_T
        module, self.core_reason = compiled.select("_cbodies", core)
        self._core = None if module is None else module.TargetCore(
            self.mass_kg, self.inertia_T, self.inertia_inv_T, self.M_eff_T, self.mu,
            self.gravity, self.gravity_gradient, self.coil_eddy, coil_field == "exact",
            EARTH_FIELDS.index(earth_field), self.earth_field_rate, self.m_earth_N,
            self.internal_step_s)
        self.core = "python" if self._core is None else "compiled"

    def set_coil(self, centre_N: Vec3, velocity_N: Vec3, axis_N: Vec3, ampere_turns_A: float,
                 radius_m: float, omega_CN_N: Vec3) -> None:
        """The chaser's coil at the start of the next step: centre [m] and its velocity [m/s]
        (ECI), axis, ampere-turns N I [A], radius [m], and the chaser's angular velocity [rad/s]
        (ECI).  Inside the step the centre falls freely and the axis turns with ``omega_CN_N``."""
        if not radius_m > 0.0:
            raise ValueError(f"coil radius must be > 0 m, got {radius_m!r}")
        ampere_turns_A, radius_m = float(ampere_turns_A), float(radius_m)
        if ampere_turns_A != self.coil_ampere_turns_A or radius_m != self.coil_radius_m:
            self._loop = None
        self._fall = self._pose_key = None
        self.coil_centre_N = tuple(centre_N)
        self.coil_velocity_N = tuple(velocity_N)
        self.coil_axis_N = unit(tuple(axis_N))
        self.coil_ampere_turns_A = ampere_turns_A
        self.coil_radius_m = radius_m
        self.omega_CN_N = tuple(omega_CN_N)

    def coil_pose(self, tau: float) -> tuple[Vec3, Vec3]:
        """Coil centre [m] and axis (ECI) ``tau`` seconds after the start of the step
        (:func:`coil_pose` of the inputs of :meth:`set_coil`)."""
        if self._fall is None:
            c, v = self.coil_centre_N, self.coil_velocity_N
            self._fall = (gravity_acceleration(c, self.mu), gravity_rate(c, v, self.mu))
        g, g_rate = self._fall
        return coil_pose(tau, self.coil_centre_N, self.coil_velocity_N, g, g_rate,
                         self.coil_axis_N, self.omega_CN_N)

    def coil_field_at(self, r_N: Vec3, centre_N: Vec3, axis_N: Vec3) -> tuple[Vec3, Mat3]:
        """Coil field [T] and its Jacobian [T/m] at ``r_N`` for a coil at ``centre_N``, ``axis_N``:
        the exact loop (``coil.loop_field_and_jacobian`` with N = 1, I = N I) or its dipole
        (``coil.loop_moment``, ``coil.dipole_field_and_jacobian``)."""
        if self.coil_field == "dipole":
            return dipole_field_and_jacobian(
                loop_moment(1.0, self.coil_ampere_turns_A, self.coil_radius_m, axis_N),
                sub(r_N, centre_N))
        if self._loop is None:
            self._loop = loop_field_and_jacobian_fn(1.0, self.coil_ampere_turns_A, self.coil_radius_m)
        return self._loop(centre_N, axis_N, r_N)

    def loads(self, t: float, s) -> tuple[Vec3, Vec3]:
        """Force (ECI) and torque (target axes) at the stage state ``s`` and time ``t``
        (:meth:`stage_loads` without the reaction)."""
        return self.stage_loads(t, s)[0:2]

    def core_loads(self, t: float, s) -> tuple[Vec3, Vec3]:
        """:meth:`loads` as this model's core computes them: the compiled core's own loads when
        ``core == "compiled"`` (the same bits; for the tests against independent truths)."""
        if self._core is not None:
            out = self._core.loads(t, self._t0, s, self.coil_centre_N, self.coil_velocity_N,
                                   self.coil_axis_N, self.coil_ampere_turns_A, self.coil_radius_m,
                                   self.omega_CN_N, self._BE0, self._BE_rate)
            if out is not None:
                return out
        return self.loads(t, s)

    def stage_loads(self, t: float, s) -> tuple[Vec3, Vec3, tuple | None]:
        r"""Loads on the target at an RK4 stage, and the coil's reaction.

        Returns ``(F_N, T_T, reaction)``: the force (ECI) and torque (target axes) of

        * point-mass gravity, seed 000 eq 22 (``orbit.gravity_force``);
        * the gravity gradient, seed 001 eqs 6-8 in vector form
          (``gravity_gradient.gravity_gradient_torque`` of :math:`C^T\vec r`);
        * the eddy currents of both fields, superposed (the module docstring):
          :math:`\vec\Omega = (\vec\omega_T - \vec\omega_C)\times\vec B_c + \vec\omega_T\times
          \vec B_E - \dot{\vec B}_E` (``eddy.eddy_source``, seed 000 eqs 2-3, 17; seed 001 eq 50),
          :math:`\vec m = C\,\mathbf M_{eff}C^T\vec\Omega` (``eddy.induced_moment_body``, eqs 3,
          5), torque :math:`\vec m\times(\vec B_c + \vec B_E)` (``eddy.moment_torque``, eq 6)
          and force :math:`(\Lambda_c + \Lambda_E)\vec m` (``eddy.moment_force``, eq 7);

        and ``reaction = (F_tc, T_tc, B_c, T_c_T)`` of the coil field (``None`` without it):
        its reaction on the chaser about the coil centre (``eddy.chaser_reactions``, eqs 8-9),
        the coil field and the coil part of the eddy torque in target axes.
        """
        r, v, w_T = s[0:3], s[3:6], s[10:13]
        C = quat_to_dcm(s[6:10])
        F = gravity_force(r, self.mass_kg, self.mu) if self.gravity else ZERO3
        T = gravity_gradient_torque(self.mu, mat_t_vec(C, r), self.inertia_T) \
            if self.gravity_gradient else ZERO3
        coil = self.coil_eddy and self.coil_ampere_turns_A != 0.0
        earth = self.earth_field != "off"
        if not (coil or earth):
            return F, T, None
        w_N = mat_vec(C, w_T)
        if coil:
            tau = t - self._t0
            if tau != self._pose_key:
                self._pose, self._pose_key = self.coil_pose(tau), tau
            c, n = self._pose
            B_c, L_c = self.coil_field_at(r, c, n)
            Omega = eddy_source(sub(w_N, self.omega_CN_N), B_c)
        if earth:
            if self.igrf is None:
                B_E, L_E = dipole_field_and_jacobian(self.m_earth_N, r)
                dB_E = mat_vec(L_E, v) if self.earth_field_rate else ZERO3
            else:                           # linear in time over the step; its force neglected
                B_E, L_E = axpy(t - self._t0, self._BE_rate, self._BE0), None
                dB_E = self._BE_rate if self.earth_field_rate else ZERO3
            Omega_E = eddy_source(w_N, B_E, dB_E)
            Omega = add(Omega, Omega_E) if coil else Omega_E
        m = induced_moment_body(self.M_eff_T, C, Omega)
        reaction = None
        if coil:
            F_c, T_N = moment_force(L_c, m), moment_torque(m, B_c)
            F = add(F, F_c)
            reaction = chaser_reactions(F_c, T_N, sub(r, c)) + (B_c, mat_t_vec(C, T_N))
        if earth:
            T_E = moment_torque(m, B_E)
            T_N = add(T_N, T_E) if coil else T_E
            if L_E is not None:
                F = add(F, moment_force(L_E, m))
        return F, add(T, mat_t_vec(C, T_N)), reaction

    def _weighted_loads(self, t: float, s, w: float) -> tuple[Vec3, Vec3]:
        """The loads callback of ``rigid_body.rk4_step(..., weighted=True)``: the stage's loads,
        its reaction added to the step sums with the stage's RK4 weight ``w``."""
        F, T, reaction = self.stage_loads(t, s)
        if reaction is not None:
            F_tc, T_tc, B_c, T_c = reaction
            sF, sT, sB, sTc = self._sums
            self._sums = (axpy(w, F_tc, sF), axpy(w, T_tc, sT), axpy(w, B_c, sB), axpy(w, T_c, sTc))
        return F, T

    def _igrf_over_step(self, t: float, h: float, s) -> None:
        """IGRF at the start and at the predicted end of the step [t, t+h]; sets the linear
        interpolation used by :meth:`stage_loads` (module docstring, "The Earth's field")."""
        r = s[0:3]
        end = self._BE_end
        if end is not None and end[0] == t and dot(sub(r, end[1]), sub(r, end[1])) < 1.0:
            b0 = end[2]
        else:
            b0 = self.igrf.field_N(r, t)
        r1 = axpy(0.5 * h * h, gravity_acceleration(r, self.mu), axpy(h, s[3:6], r))
        b1 = self.igrf.field_N(r1, t + h)
        self._BE_end = (t + h, r1, b1)
        self._BE0 = b0
        self._BE_rate = scale(1.0 / h, sub(b1, b0))
        self.B_earth_N = b1

    def earth_field_N(self, r_N: Vec3, t: float) -> Vec3:
        """The Earth's field [T] of this model at ``r_N`` [m] and time ``t`` [s], ECI (exact
        synthesis for IGRF, no interpolation; zeros when ``earth_field="off"``)."""
        if self.earth_field == "dipole":
            return dipole_field_and_jacobian(self.m_earth_N, tuple(r_N))[0]
        if self.igrf is not None:
            return self.igrf.field_N(tuple(r_N), t)
        return ZERO3

    def step(self, t: float, h: float) -> None:
        """Advance by one communication step ``h`` [s] with the coil inputs of :meth:`set_coil`.

        Afterwards ``F_tc_avg_N``, ``T_tc_avg_N`` (reactions on the chaser, torque about the coil
        centre) and the diagnostics ``B_coil_N``, ``F_eddy_N`` (= -F_tc_avg_N), ``T_eddy_T`` hold
        their averages over the step, with the RK4 weights (see the module docstring).  Nothing
        is changed when the step raises (``ValueError`` of the physics: non-finite state...),
        but the IGRF values of the step.
        """
        if self.igrf is not None:
            self._igrf_over_step(t, h, self.state)
        self._t0 = t
        if self._core is not None:
            out = self._core.step(t, h, self.state, self.coil_centre_N, self.coil_velocity_N,
                                  self.coil_axis_N, self.coil_ampere_turns_A, self.coil_radius_m,
                                  self.omega_CN_N, self._BE0, self._BE_rate)
            if out is not None:   # else: bad input or state; the Python step raises its error
                (self.state, self.F_tc_avg_N, self.T_tc_avg_N, self.B_coil_N, self.F_eddy_N,
                 self.T_eddy_T) = out
                self.time_s = t + h
                return
        n = substeps(h, self.internal_step_s)
        dt = h / n
        self._sums = (ZERO3,) * 4
        s = self.state
        for k in range(n):
            s = rigid_body.rk4_step(s, t + k * dt, dt, self.mass_kg, self.inertia_T,
                                    self.inertia_inv_T, self._weighted_loads, weighted=True)
        F_tc, T_tc, B_c, T_c = (scale(1.0 / n, x) for x in self._sums)
        self.state, self.time_s = s, t + h
        self.F_tc_avg_N, self.T_tc_avg_N, self.F_eddy_N = F_tc, T_tc, neg(F_tc)
        self.B_coil_N, self.T_eddy_T = B_c, T_c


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
        projection would only cost time.
    core :
        ``"auto"``, ``"compiled"`` or ``"python"``, as :class:`TargetModel`.

    The parameters are read at construction; the inputs change through :meth:`set_inputs` only.
    """

    def __init__(self, mass_kg: float, inertia_C: Mat3, state0, coil_offset_C: Vec3 = (0.0, 0.0, 0.0),
                 coil_axis_C: Vec3 = (1.0, 0.0, 0.0), coil_radius_m: float = 1.65,
                 coil_turns: float = 500.0, coil_current_A: float = 115.0,
                 mu: float = orbit.MU_EARTH, internal_step_s: float = 1.0,
                 conserve_invariants: bool = False, core: str = "auto"):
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
        self.F_man_N = self.T_man_C = self.F_tc_N = self.T_tc_N = ZERO3
        self._F_held_N = ZERO3                 # F_man_N + F_tc_N of set_inputs
        module, self.core_reason = compiled.select("_cbodies", core)
        self._core = None if module is None else module.ChaserCore(
            self.mass_kg, self.inertia_C, self.inertia_inv_C, self.mu, self.coil_offset_C,
            self.coil_axis_C, float(coil_turns), float(coil_current_A), float(coil_radius_m),
            self.internal_step_s, self.conserve_invariants)
        self.core = "python" if self._core is None else "compiled"

    def set_inputs(self, F_man_N: Vec3, T_man_C: Vec3, F_tc_N: Vec3, T_tc_N: Vec3) -> None:
        """Maneuvers (force ECI, torque body axes) and the target's reactions (force through the
        coil centre, torque about it, ECI), held over the next step.  The reaction is moved to the
        chaser's COG with the body-fixed lever of the coil (seed 000 eq 9)."""
        self.F_man_N, self.T_man_C = tuple(F_man_N), tuple(T_man_C)
        self.F_tc_N, self.T_tc_N = tuple(F_tc_N), tuple(T_tc_N)
        self._F_held_N = add(self.F_man_N, self.F_tc_N)

    def loads(self, t: float, s) -> tuple[Vec3, Vec3]:
        r"""Force (ECI) and torque (chaser axes) at an RK4 stage.

        .. math::
            \vec F = m_c \vec g(\vec r) + \vec F_{man} + \vec F_{tc}, \qquad
            \vec T_C = \mathbf R^T\left(\vec T_{tc} + (\mathbf R \vec l_C) \times \vec F_{tc}\right)
                       + \vec T_{man,C}

        gravity seed 000 eq (22) (``orbit.gravity_force``); the target's reaction (force through
        the coil centre, torque about it) moved to the COG with the lever :math:`\vec l_C` of the
        coil (eq 9).
        """
        C = quat_to_dcm(s[6:10])
        F = add(gravity_force(s[0:3], self.mass_kg, self.mu), self._F_held_N)
        T_N = add(self.T_tc_N, cross(mat_vec(C, self.coil_offset_C), self.F_tc_N))
        return F, add(mat_t_vec(C, T_N), self.T_man_C)

    def core_loads(self, t: float, s) -> tuple[Vec3, Vec3]:
        """:meth:`loads` as this model's core computes them (as ``TargetModel.core_loads``)."""
        if self._core is not None:
            out = self._core.loads(t, s, self._F_held_N, self.T_man_C, self.F_tc_N, self.T_tc_N)
            if out is not None:
                return out
        return self.loads(t, s)

    def step(self, t: float, h: float) -> None:
        """Advance by one communication step ``h`` [s] with the inputs of :meth:`set_inputs`
        (nothing changes when it raises)."""
        if self._core is not None:
            s = self._core.step(t, h, self.state, self._F_held_N, self.T_man_C, self.F_tc_N,
                                self.T_tc_N)
            if s is not None:     # else: bad input or state; the Python step raises its error
                self.state = s
                return
        n = substeps(h, self.internal_step_s)
        dt = h / n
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
        current state in one pass (one attitude matrix): what the chaser FMU publishes after
        every step.  The moment is ``coil.loop_moment`` of the axis in N."""
        s = self.state
        if self._core is not None:
            out = self._core.coil_outputs(s)
            if out is not None:
                return out
        C = quat_to_dcm(s[6:10])
        lever = mat_vec(C, self.coil_offset_C)
        omega_N = mat_vec(C, s[10:13])
        axis = mat_vec(C, self.coil_axis_C)
        return (add(s[0:3], lever), add(s[3:6], cross(omega_N, lever)), axis, omega_N,
                loop_moment(self.coil_turns, self.coil_current_A, self.coil_radius_m, axis))


def osculating_aei(r_N: Vec3, v_N: Vec3, mu: float) -> tuple[float, float, float]:
    """Osculating semi-major axis [m], eccentricity, inclination [rad]; zeros when mu = 0 or the
    orbit is not an ellipse (a reported as 0 then, so that outputs stay finite)."""
    if not mu > 0.0:
        return 0.0, 0.0, 0.0
    a, e, i = orbit.state_to_elements(r_N, v_N, mu)[0:3]
    return (a if (math.isfinite(a) and a > 0.0) else 0.0), e, i


__all__ = ["TargetModel", "ChaserModel", "osculating_aei", "substeps", "EARTH_DIPOLE_A_M2", "EARTH_FIELDS"]
