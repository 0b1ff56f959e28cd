"""The scenario of an Eddy Brake SSP as one monolithic Python loop over ``src/eddybrake``.

No FMI, no master: the core objects the three FMUs wrap (:class:`eddybrake.guidance.Controller`,
:class:`eddybrake.bodies.TargetModel`, :class:`eddybrake.bodies.ChaserModel`) are built from the
same parameters - the FMUs' start values (their ``modelDescription.xml``) overridden by the SSP's
resolved parameter values (``orchestrator.ssp.load``) - by the same functions as the FMU scripts
(``fmu_common.cores``), and stepped in a plain loop, in the order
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
``controller``, ``target``, ``chaser`` with exactly the connections it writes into the SSD,
``fmu_common.cases.connections``, no unit conversion or linear transformation) and the one-component systems of the target alone (``envisat``,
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

from eddybrake.bodies import ChaserModel, TargetModel
from eddybrake.guidance import Controller, Sensed
from eddybrake.vec import norm
from fmu_common import cases, cores, symmetric_tensor

from .ssp import SystemStructure, fmu_variables

_RAD2DEG = 180.0 / math.pi


_vec, _quat = cases.vec3, cases.quat4      # "r.x, r.y, r.z" and "q_w, q_x, q_y, q_z"
#: The connections of the three-component system (start, variable, end, variable): the data
#: flow hard-wired in :meth:`Monolithic.step`, the list ``ssp/make_cases.py`` writes into the
#: SSD (``fmu_common.cases.connections``, docs/fmu_interface.md).
CONNECTIONS = frozenset((sc, sv, ec, ev) for sc, sv, ec, ev, _ in cases.connections())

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
#: The controller's part of :data:`THREE_BODY_RECORD` as ``(variable, component index or -1)``:
#: where :meth:`Monolithic.values` takes each value in ``fmu_common.cores.controller_outputs``.
_CONTROLLER_KEYS = tuple((base, "xyz".index(c)) if c in ("x", "y", "z") and dot else (name, -1)
                         for name in (n.partition(".")[2] for n in THREE_BODY_RECORD if n.startswith("controller."))
                         for base, dot, c in [name.rpartition(".")])


def component_values(structure: SystemStructure, name: str) -> SimpleNamespace:
    """Every variable of component ``name`` as its FMU would hold it before initialisation: the
    start values of its ``modelDescription.xml`` overridden by the SSP's parameter values (in the
    FMU variable's unit, as ``orchestrator.ssp.load`` resolves them), Real as float.  Attributes
    as the FMU slave holds them (what ``fmu_common.cores`` reads): a vector ``r0_TN_N.x, .y, .z``
    as the list ``r0_TN_N``, and each component also as ``r0_TN_N_x``."""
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
        var = variables.get(p.name)
        values[p.name] = float(p.value) if var is not None and var.type == "Real" else p.value
    attributes = {k.replace(".", "_"): val for k, val in values.items()}
    for k in values:
        base, dot, c = k.rpartition(".")
        if dot and c == "x" and f"{base}.y" in values and f"{base}.z" in values:
            attributes[base] = [values[f"{base}.{c}"] for c in "xyz"]
    return SimpleNamespace(**attributes)


def build_target(p: SimpleNamespace) -> TargetModel:
    """The :class:`TargetModel` that ``src/target_fmu/target_body.py`` builds from its variables
    (``fmu_common.cores``)."""
    return cores.target_model(p, cores.target_initial_state(p))


def build_chaser(p: SimpleNamespace) -> ChaserModel:
    """The :class:`ChaserModel` that ``src/chaser_fmu/chaser_body.py`` builds from its variables
    (``fmu_common.cores``)."""
    return cores.chaser_model(p, cores.chaser_initial_state(p))


def build_controller(p: SimpleNamespace, chaser: ChaserModel, chaser_p: SimpleNamespace) -> Controller:
    """The :class:`Controller` that ``src/controller_fmu/pd_controller.py`` builds from its
    parameters and the chaser's mass, inertia and (normalised) coil axis, which reach it over
    the connections from the chaser's calculated parameters (``fmu_common.cores``)."""
    out = SimpleNamespace(**cores.chaser_parameter_outputs(chaser_p, chaser))
    return Controller(cores.controller_params(p, out.mass_out_kg, symmetric_tensor(out, "inertia_out_C"),
                                              tuple(out.coil_axis_out_C)))


def _check_system(structure: SystemStructure) -> str:
    """``"three-body"`` or ``"target"``; ``ValueError`` for a system this loop does not reproduce."""
    names = list(structure.components)
    where = f"{structure.ssd_path}: monolithic loop"
    if names == ["target"]:
        if structure.connections:
            raise ValueError(f"{where}: a target-only system must have no connections, got "
                             f"{len(structure.connections)}")
        return "target"
    if "sensor" in names:
        raise ValueError(f"{where}: a system with the pose-sensor FMU (component 'sensor', src/sensor_fmu; the "
                         f"ariane4_<sensor> cases) is not reproduced by the monolithic loop, which knows the "
                         f"controller, target and chaser only: run it with orchestrator/run.py")
    if sorted(names) != ["chaser", "controller", "target"]:
        raise ValueError(f"{where}: components must be controller, target, chaser (or target alone), got {names}")
    got = {(c.start_element, c.start_connector, c.end_element, c.end_connector): c for c in structure.connections}
    missing, extra = sorted(CONNECTIONS - set(got)), sorted(set(got) - CONNECTIONS)
    if missing or extra:
        raise ValueError(f"{where}: connections differ from ssp/make_cases.py's (fmu_common.cases.connections): missing {missing[:3]}"
                         f"{'...' if len(missing) > 3 else ''}, extra {extra[:3]}{'...' if len(extra) > 3 else ''}")
    converted = [k for k, c in got.items() if c.factor != 1.0 or c.offset != 0.0]
    if converted:
        raise ValueError(f"{where}: connections must carry values unchanged (factor 1, offset 0), "
                         f"got a conversion on {converted[0]}")
    from .master import step_order         # the master's own ordering rule, on the structure alone
    from .run_cli import step_order_annotation
    order, _ = step_order(structure, step_order_annotation(structure), "gauss-seidel")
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
            out = cores.chaser_parameter_outputs(cp, self.chaser)
            self.coil_ampere_turns_A = out["coil_ampere_turns_A"]
            self.coil_loop_radius_m = out["coil_loop_radius_m"]
            self.record = list(THREE_BODY_RECORD)
        else:
            # unconnected target inputs keep their start values (as in the FMU)
            self.coil_inputs = (tuple(tp.coil_centre_N), tuple(tp.coil_velocity_N), tuple(tp.coil_axis_N),
                                tp.coil_ampere_turns_A, tp.coil_loop_radius_m, tuple(tp.omega_CN_N))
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
        zero maneuvers, as ``pd_controller.py`` sets them; both from ``fmu_common.cores``)."""
        tg = self.target
        s = tg.state
        out = list(s[0:13]) + [norm(s[10:13]) * _RAD2DEG] + list(tg.F_tc_avg_N) + list(tg.T_tc_avg_N) + list(tg.T_eddy_T)
        if self.kind == "target":
            return out
        c = self.chaser.state
        out += list(c[0:13])
        if self._last is None:          # before the first step: no maneuver, errors of the initial state
            o = cores.controller_initial_outputs(self.controller.evaluate(self.sensed())[0])
        else:
            last, sensed = self._last      # the controller's distance is at t, of the sensed positions
            o = cores.controller_outputs(last, sensed.r_TN_N, sensed.r_CN_N)
        out += [o[n] if i < 0 else o[n][i] for n, i in _CONTROLLER_KEYS]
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
