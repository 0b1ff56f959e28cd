"""The scenario of an Eddy Brake SSP as one monolithic Python loop over ``src/eddybrake``.

No FMI, no master: the core objects the three FMUs wrap (:class:`eddybrake.guidance.Controller`,
:class:`eddybrake.bodies.TargetModel`, :class:`eddybrake.bodies.ChaserModel`) are built from the
same parameters - the FMUs' start values (their ``modelDescription.xml``) overridden by the SSP's
resolved parameter values (``orchestrator.ssp.load``) - and stepped in a plain loop, in the order
and with the data flow of the co-simulation (``orchestrator/master.py``, Gauss-Seidel):

1. the controller senses the target's and the chaser's states at ``t`` and returns the maneuvers
   executed over ``[t, t + h]`` (``F_man_N = F_mc1_N + F_mc2_N``, ``T_man_C = T_mc1_C``);
2. the target steps in the field of the coil posed by the chaser's state at ``t`` and returns
   the step-averaged reactions ``F_tc_N``, ``T_tc_N``;
3. the chaser steps with the maneuvers and those reactions.

Each value crosses exactly as it would cross the FMU boundary (an IEEE double), so the loop
reproduces the co-simulation's trajectory to round-off (``tests/test_monolithic.py``), and its
cost is the physics plus a few microseconds of glue: the reference of the co-simulation overhead
(``bench/monolithic_bench.py``, issue 9).  It is a reference model: it reads the FMUs'
model descriptions for their start values but never calls or imports an FMU.

Supported systems: the three-component system of ``ssp/make_cases.py`` (components
``controller``, ``target``, ``chaser`` with exactly its connections, no unit conversion or
linear transformation) and the one-component systems of the target alone (``envisat``,
``flat_satellite_gg``): anything else is refused with a ``ValueError`` naming the difference.

    >>> from orchestrator.ssp import load
    >>> from orchestrator.monolithic import run
    >>> traj = run(load("ssp/ariane4.ssp"), stop=300.0)
    >>> traj.column("target.omega_norm_deg_s")[-1]      # doctest: +SKIP
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import SimpleNamespace

from eddybrake import rigid_body
from eddybrake.bodies import ChaserModel, TargetModel
from eddybrake.guidance import (EPS_R_DOT_MODES, INACCURACY_MODES, POINTING_LAWS, Controller,
                                ControllerParams, Sensed)
from eddybrake.vec import norm, quat_normalize

from .ssp import SystemStructure, fmu_variables

_RAD2DEG = 180.0 / math.pi
_TENSOR = ("xx", "yy", "zz", "xy", "xz", "yz")
_COIL_FIELD = {0: "exact", 1: "dipole"}             # target_body.py's coil_field_model
_EARTH_FIELD = {0: "off", 1: "dipole", 2: "igrf"}   # target_body.py's earth_field_model


def _vec(base):
    return [f"{base}.{c}" for c in "xyz"]


def _quat(base):
    return [f"{base}_{c}" for c in "wxyz"]


#: The connections of the three-component system (start, variable, end, variable): the data
#: flow hard-wired in :meth:`Monolithic.step` (``ssp/make_cases.py``, docs/fmu_interface.md).
CONNECTIONS = frozenset(
    [("chaser", v, "target", v) for b in ("coil_centre_N", "coil_velocity_N", "coil_axis_N", "omega_CN_N")
     for v in _vec(b)]
    + [("chaser", v, "target", v) for v in ("coil_ampere_turns_A", "coil_loop_radius_m")]
    + [("target", v, "chaser", v) for b in ("F_tc_N", "T_tc_N") for v in _vec(b)]
    + [("target", v, "controller", v) for b in ("r_TN_N", "v_TN_N", "omega_TN_T") for v in _vec(b)]
    + [("target", v, "controller", v) for v in _quat("q_TN")]
    + [("chaser", v, "controller", v) for b in ("r_CN_N", "v_CN_N", "omega_CN_C") for v in _vec(b)]
    + [("chaser", v, "controller", v) for v in _quat("q_CN")]
    + [("chaser", "mass_out_kg", "controller", "chaser_mass_kg")]
    + [("chaser", f"inertia_out_C_{c}", "controller", f"chaser_inertia_C_{c}") for c in _TENSOR]
    + [("chaser", f"coil_axis_out_C.{c}", "controller", f"coil_axis_C.{c}") for c in "xyz"]
    + [("controller", v, "chaser", v) for b in ("F_man_N", "T_man_C") for v in _vec(b)])

#: Variables :meth:`Monolithic.values` reports, named as the FMU outputs (``component.variable``).
TARGET_RECORD = (_vec("target.r_TN_N") + _vec("target.v_TN_N") + _quat("target.q_TN")
                 + _vec("target.omega_TN_T") + ["target.omega_norm_deg_s"]
                 + _vec("target.F_tc_N") + _vec("target.T_tc_N") + _vec("target.T_eddy_T"))
THREE_BODY_RECORD = (TARGET_RECORD
                     + _vec("chaser.r_CN_N") + _vec("chaser.v_CN_N") + _quat("chaser.q_CN")
                     + _vec("chaser.omega_CN_C")
                     + _vec("controller.F_man_N") + _vec("controller.T_man_C")
                     + ["controller.eps_r", "controller.eps_theta", "controller.pointing_angle_deg",
                        "controller.distance_m", "controller.dv_sum_m_s", "controller.dv_combined_m_s"])


def component_values(structure: SystemStructure, name: str) -> SimpleNamespace:
    """Every variable of component ``name`` as its FMU would hold it before initialisation: the
    start values of its ``modelDescription.xml`` overridden by the SSP's parameter values (in the
    FMU variable's unit, as ``orchestrator.ssp.load`` resolves them).  Attribute access uses the
    variable name with ``.`` replaced by ``_`` (``r0_TN_N.x`` -> ``r0_TN_N_x``)."""
    comp = structure.components[name]
    variables, _ = fmu_variables(comp.fmu_path)
    values = {}
    for v in variables.values():
        if v.start is None:
            continue
        if v.type == "Real":
            values[v.name] = float(v.start)
        elif v.type in ("Integer", "Enumeration"):
            values[v.name] = int(v.start)
        elif v.type == "Boolean":
            values[v.name] = str(v.start).lower() in ("true", "1")
    for p in comp.parameters.values():
        values[p.name] = p.value
    return SimpleNamespace(**{k.replace(".", "_"): val for k, val in values.items()})


def _tensor(p, prefix):
    g = lambda c: float(getattr(p, f"{prefix}_{c}"))  # noqa: E731
    return ((g("xx"), g("xy"), g("xz")), (g("xy"), g("yy"), g("yz")), (g("xz"), g("yz"), g("zz")))


def _v3(p, base):
    return (float(getattr(p, f"{base}_x")), float(getattr(p, f"{base}_y")), float(getattr(p, f"{base}_z")))


def _q4(p, base):
    return tuple(float(getattr(p, f"{base}_{c}")) for c in "wxyz")


def build_target(p: SimpleNamespace) -> TargetModel:
    """The :class:`TargetModel` that ``src/target_fmu/target_body.py`` builds from its variables."""
    state0 = rigid_body.make_state(_v3(p, "r0_TN_N"), _v3(p, "v0_TN_N"), quat_normalize(_q4(p, "q0_TN")),
                                   _v3(p, "omega0_TN_T"))
    return TargetModel(p.mass_kg, _tensor(p, "inertia_T"), _tensor(p, "tensor_T"), p.mu_eff, state0,
                       mu=p.mu_m3_s2, gravity=bool(p.gravity_on), gravity_gradient=bool(p.gravity_gradient_on),
                       coil_eddy=bool(p.coil_eddy_on), coil_field=_COIL_FIELD[p.coil_field_model],
                       earth_field=_EARTH_FIELD[p.earth_field_model], earth_dipole_A_m2=p.earth_dipole_A_m2,
                       internal_step_s=p.internal_step_s, epoch_jd=2451545.0 + p.epoch_J2000_s / 86400.0,
                       igrf_nmax=p.igrf_nmax, earth_field_rate=bool(p.earth_field_rate_on))


def build_chaser(p: SimpleNamespace) -> ChaserModel:
    """The :class:`ChaserModel` that ``src/chaser_fmu/chaser_body.py`` builds from its variables."""
    state0 = rigid_body.make_state(_v3(p, "r0_CN_N"), _v3(p, "v0_CN_N"), quat_normalize(_q4(p, "q0_CN")),
                                   _v3(p, "omega0_CN_C"))
    return ChaserModel(p.mass_kg, _tensor(p, "inertia_C"), state0, coil_offset_C=_v3(p, "coil_offset_C"),
                       coil_axis_C=_v3(p, "coil_axis_C"), coil_radius_m=p.coil_radius_m,
                       coil_turns=p.coil_turns, coil_current_A=p.coil_current_A, mu=p.mu_m3_s2,
                       internal_step_s=p.internal_step_s)


def build_controller(p: SimpleNamespace, chaser: ChaserModel, chaser_p: SimpleNamespace) -> Controller:
    """The :class:`Controller` that ``src/controller_fmu/pd_controller.py`` builds from its
    parameters and the chaser's mass, inertia and (normalised) coil axis, which reach it over
    the connections from the chaser's calculated parameters."""
    return Controller(ControllerParams(
        tau_m1=p.tau_m1, tau_m2=p.tau_m2, tau_m3=p.tau_m3, tau_m4=p.tau_m4, tau_m5=p.tau_m5,
        mass_kg=chaser_p.mass_kg, inertia_C=_tensor(chaser_p, "inertia_C"), coil_axis_C=tuple(chaser.coil_axis_C),
        desired_distance_m=p.desired_distance_m, desired_angle_rad=p.desired_angle_rad,
        pointing_law=POINTING_LAWS[p.pointing_law], eps_r_dot_mode=EPS_R_DOT_MODES[p.eps_r_dot_mode],
        delay_s=p.delay_s, chi_cm=p.chi_cm, inaccuracy_mode=INACCURACY_MODES[p.inaccuracy_mode],
        d_th_m=p.d_th_m, seed=p.seed))


def _check_system(structure: SystemStructure) -> str:
    """``"three-body"`` or ``"target"``; ``ValueError`` for a system this loop does not reproduce."""
    names = list(structure.components)
    where = f"{structure.ssd_path}: monolithic loop"
    if names == ["target"]:
        if structure.connections:
            raise ValueError(f"{where}: a target-only system must have no connections, got "
                             f"{len(structure.connections)}")
        return "target"
    if sorted(names) != ["chaser", "controller", "target"]:
        raise ValueError(f"{where}: components must be controller, target, chaser (or target alone), got {names}")
    got = {(c.start_element, c.start_connector, c.end_element, c.end_connector): c for c in structure.connections}
    missing, extra = sorted(CONNECTIONS - set(got)), sorted(set(got) - CONNECTIONS)
    if missing or extra:
        raise ValueError(f"{where}: connections differ from ssp/make_cases.py's: missing {missing[:3]}"
                         f"{'...' if len(missing) > 3 else ''}, extra {extra[:3]}{'...' if len(extra) > 3 else ''}")
    converted = [k for k, c in got.items() if c.factor != 1.0 or c.offset != 0.0]
    if converted:
        raise ValueError(f"{where}: connections must carry values unchanged (factor 1, offset 0), "
                         f"got a conversion on {converted[0]}")
    from .master import Master             # the master's own ordering rule, on the structure alone
    order = Master._step_order(SimpleNamespace(structure=structure))
    if order != ["controller", "target", "chaser"]:
        raise ValueError(f"{where}: the master's Gauss-Seidel order must be controller, target, chaser, got {order}")
    return "three-body"


@dataclass
class Trajectories:
    """Values after each recorded step: ``time[i]`` and ``columns[name][i]``."""
    time: list[float] = field(default_factory=list)
    columns: dict[str, list[float]] = field(default_factory=dict)

    def column(self, name: str) -> list[float]:
        return self.columns[name]


class Monolithic:
    """The core objects of an SSP's components, stepped by :meth:`step` as the master steps the
    FMUs (Gauss-Seidel, order controller -> target -> chaser).

    Parameters
    ----------
    structure : SystemStructure
        From ``orchestrator.ssp.load`` (parameters resolved, ``--set`` overrides applied).
    step : float, optional
        Communication step [s]; default the SSP's ``baseStepSize``.

    Attributes
    ----------
    target, chaser, controller :
        The core objects (``chaser`` and ``controller`` are ``None`` for a target-only system).
    time : float
        Current time [s] (``start_time + steps * step``, as the master computes it).
    coil_ampere_turns_A, coil_loop_radius_m : float
        Three-body system: the chaser's calculated parameters the target receives (N I, a).
    coil_inputs : tuple
        Target alone: its unconnected coil inputs (start values), passed to ``set_coil`` each step.
    """

    def __init__(self, structure: SystemStructure, step: float | None = None):
        step = structure.step_size if step is None else step
        if step is None or not (step > 0.0 and math.isfinite(step)):
            raise ValueError(f"step must be > 0 s and finite, got {step!r} (no baseStepSize in the SSP?)")
        self.kind = _check_system(structure)
        self.step_size, self.start_time = float(step), float(structure.start_time)
        self.steps = 0
        self.time = self.start_time
        tp = component_values(structure, "target")
        self.target = build_target(tp)
        self.chaser = self.controller = None
        self._last = None                          # the controller's last (StepOutput, Sensed)
        if self.kind == "three-body":
            cp = component_values(structure, "chaser")
            self.chaser = build_chaser(cp)
            self.controller = build_controller(component_values(structure, "controller"), self.chaser, cp)
            # chaser calculated parameters -> target inputs (fixed after initialisation)
            self.coil_ampere_turns_A = cp.coil_turns * cp.coil_current_A
            self.coil_loop_radius_m = cp.coil_radius_m
            self.record = list(THREE_BODY_RECORD)
        else:
            # unconnected target inputs keep their start values (as in the FMU)
            self.coil_inputs = (_v3(tp, "coil_centre_N"), _v3(tp, "coil_velocity_N"), _v3(tp, "coil_axis_N"),
                                tp.coil_ampere_turns_A, tp.coil_loop_radius_m, _v3(tp, "omega_CN_N"))
            self.record = list(TARGET_RECORD)

    # --- one macro step, in three parts (timed separately by bench/cases_bench.py) ------------

    def sensed(self) -> Sensed:
        """What the controller receives at the current time: the two bodies' states."""
        ts, cs = self.target.state, self.chaser.state
        return Sensed(ts[0:3], ts[3:6], cs[0:3], cs[3:6], cs[6:10], cs[10:13], ts[6:10], ts[10:13])

    def step(self) -> None:
        """Advance every model by one communication step (Gauss-Seidel)."""
        t, h = self.time, self.step_size
        target = self.target
        if self.kind == "target":
            target.set_coil(*self.coil_inputs)
            target.step(t, h)
        else:
            chaser = self.chaser
            # 1. controller: sensed state at t -> maneuvers executed over [t, t + h]
            sensed = self.sensed()
            out = self.controller.step(t, h, sensed)
            f1, f2 = out.F_mc1_N, out.F_mc2_N
            # 2. target in the coil field posed by the chaser at t -> reactions over the step
            centre, velocity, axis, omega_CN_N, _ = chaser.coil_outputs()   # as chaser_body.py publishes
            target.set_coil(centre, velocity, axis, self.coil_ampere_turns_A, self.coil_loop_radius_m, omega_CN_N)
            target.step(t, h)
            # 3. chaser with the maneuvers and the target's reactions
            chaser.set_inputs((f1[0] + f2[0], f1[1] + f2[1], f1[2] + f2[2]), out.T_mc1_C,
                              target.F_tc_avg_N, target.T_tc_avg_N)
            chaser.step(t, h)
            self._last = out, sensed
        self.steps += 1
        self.time = self.start_time + self.steps * h   # as the master: no drift from additions

    # --- reporting ---------------------------------------------------------------------------

    def values(self) -> list[float]:
        """The :attr:`record` variables now, as the FMUs would output them (controller outputs:
        those of its last step, or before the first step the errors of the initial state and
        zero maneuvers, as ``pd_controller.py`` sets them)."""
        tg = self.target
        s = tg.state
        out = list(s[0:13]) + [norm(s[10:13]) * _RAD2DEG] + list(tg.F_tc_avg_N) + list(tg.T_tc_avg_N) + list(tg.T_eddy_T)
        if self.kind == "target":
            return out
        c = self.chaser.state
        out += list(c[0:13])
        last = self._last
        if last is None:
            err, _ = self.controller.evaluate(self.sensed())
            out += [0.0] * 6 + [err.eps_r, err.eps_theta, err.pointing_angle * _RAD2DEG, err.r_norm, 0.0, 0.0]
        else:
            last, sensed = last
            f1, f2 = last.F_mc1_N, last.F_mc2_N
            rt, rc = sensed.r_TN_N, sensed.r_CN_N            # the controller's distance is at t
            rx, ry, rz = rt[0] - rc[0], rt[1] - rc[1], rt[2] - rc[2]
            out += [f1[0] + f2[0], f1[1] + f2[1], f1[2] + f2[2], *last.T_mc1_C, last.eps_r, last.eps_theta,
                    last.pointing_angle * _RAD2DEG, math.sqrt(rx * rx + ry * ry + rz * rz),
                    last.dv_printed, last.dv_combined]
        return out


def run(structure: SystemStructure, stop: float, step: float | None = None,
        record_every: int | None = 1) -> Trajectories:
    """Run the SSP's scenario monolithically from its start time to ``stop`` [s].

    Parameters
    ----------
    structure : SystemStructure
        From ``orchestrator.ssp.load``.
    stop : float
        Stop time [s]; ``stop - start`` must be a whole number of steps.
    step : float, optional
        Communication step [s] (default: the SSP's).
    record_every : int or None
        Record the initial values and every ``record_every``-th step (and the last);
        ``None``: record nothing (the loop alone, for timing).

    Returns
    -------
    Trajectories
        ``time`` and the :attr:`Monolithic.record` columns (``component.variable``, the FMU
        output names, so they compare one to one with the master's ``results.csv``).
    """
    loop = Monolithic(structure, step)
    span = float(stop) - loop.start_time
    n = math.ceil(span / loop.step_size - 1e-9)
    if not span > 0.0 or abs(n * loop.step_size - span) > 1e-9 * max(span, loop.step_size):
        raise ValueError(f"stop must be start + a whole number of steps of {loop.step_size} s, got {stop!r}")
    if record_every is not None and not (isinstance(record_every, int) and record_every >= 1):
        raise ValueError(f"record_every must be an integer >= 1 or None, got {record_every!r}")
    traj = Trajectories(columns={name: [] for name in loop.record})
    cols = [traj.columns[name] for name in loop.record]

    def keep():
        traj.time.append(loop.time)
        for col, v in zip(cols, loop.values()):
            col.append(v)

    if record_every is not None:
        keep()
    step_once = loop.step
    for k in range(1, n + 1):
        step_once()
        if record_every is not None and (k % record_every == 0 or k == n):
            keep()
    return traj


__all__ = ["Monolithic", "Trajectories", "run", "component_values", "build_target", "build_chaser",
           "build_controller", "CONNECTIONS", "THREE_BODY_RECORD", "TARGET_RECORD"]
