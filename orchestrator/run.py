#!/usr/bin/env python3
"""Run an SSP system of FMI 2.0 co-simulation FMUs: ``python orchestrator/run.py ssp/ariane4.ssp``.

Writes ``DIR/results.csv`` (streamed), ``DIR/summary.json``, PNG plots and ``DIR/report.html``
(orchestrator/report_html.py).  Stop conditions come
from ``--until``/``--fail-if`` and from the case's own annotation (``org.eddybrake.run`` in the
SSD's DefaultExperiment, see docs/ssp.md); the first that holds ends the run and names the reason.
Warning conditions (``--warn-if``, ``kind="warning"``) are reported the first time they hold and
the run goes on.  ``--checkpoint-every S`` saves ``DIR/checkpoint.json`` (orchestrator/checkpoint.py)
and ``--resume DIR`` continues a killed or interrupted run from it, bit for bit.  ``--order a,b,c``
(or the SSD's ``eb:StepOrder``) names the Gauss-Seidel step order (docs/master.md).

A run goes through phases: load and prepare (:func:`prepare`: every check of the input, nothing
written), then :class:`RunSession` start, initialise, loop, finish and report; how it ended is an
:class:`Outcome`, which :func:`exit_code` alone turns into the exit status.
"""
from __future__ import annotations

import argparse
import contextlib
import enum
import json
import math
import signal
import sys
import time as _time
from dataclasses import dataclass
from pathlib import Path

if __package__ in (None, ""):  # run as a script: make the repository importable
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    __package__ = "orchestrator"

from orchestrator import checkpoint  # noqa: E402
from orchestrator.checkpoint import CheckpointError  # noqa: E402
from orchestrator.conditions import Condition, ConditionError, FirstTrue  # noqa: E402
from orchestrator.master import STATUS, FMUError, Master, NonFiniteOutput, lean_gc  # noqa: E402
from orchestrator.recorder import CsvRecorder, RecorderError  # noqa: E402
from orchestrator.ssp import SSPError, apply_overrides, fmu_variables, load, one_line  # noqa: E402

RUN_ANNOTATION = "org.eddybrake.run"
EB_NS = "https://eddybrake.org/SSP/RunAnnotations"
KINDS = ("goal", "failure", "warning")
#: options that may be given with --resume (the others come from the checkpoint)
RESUME_OPTIONS = ("resume", "quiet", "no_plots", "no_report", "checkpoint_every")
MAX_STEPS = 1e15


class _Parser(argparse.ArgumentParser):
    def error(self, message):          # one line on stderr, like every other error of run.py
        self.exit(2, f"error: {message} (see run.py --help)\n")


def _parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="run.py",
        description="Run an SSP 1.0 system of FMI 2.0 co-simulation FMUs with a fixed-step master "
                    "(Gauss-Seidel or Jacobi) and write results.csv, summary.json and plots.")
    p.add_argument("ssp", nargs="?", help="an .ssp archive, an SSD folder or a SystemStructure.ssd file")
    p.add_argument("--stop-time", type=float, help="stop time [s] (default: the SSD's DefaultExperiment stopTime)")
    p.add_argument("--step", type=float, help="communication step [s] (default: the SSD's osp:FixedStepAlgorithm baseStepSize)")
    p.add_argument("--until", action="append", default=[], metavar="EXPR",
                   help="stop when EXPR over outputs holds, e.g. 'target.omega_norm_deg_s <= 3' (repeatable)")
    p.add_argument("--fail-if", action="append", default=[], metavar="EXPR",
                   help="stop with exit status 3 when EXPR holds, e.g. 'controller.distance_m < 5' (repeatable)")
    p.add_argument("--warn-if", action="append", default=[], metavar="EXPR",
                   help="warn (stderr and summary.json) the first time EXPR holds; the run goes on (repeatable)")
    p.add_argument("--set", action="append", default=[], metavar="COMP.VAR=VALUE",
                   help="override a parameter of the SSP, in the FMU variable's unit, e.g. "
                        "'controller.tau_m1=25' (repeatable; highest precedence)")
    p.add_argument("--algorithm", choices=("gauss-seidel", "jacobi"), default="gauss-seidel")
    p.add_argument("--order", metavar="A,B,...",
                   help="the Gauss-Seidel step order, every component once, e.g. 'controller,target,chaser' "
                        "(default: the SSD's eb:StepOrder, else derived from the connections, a cycle broken "
                        "by the SSD's element order with a warning; docs/master.md)")
    p.add_argument("--parallel", help=argparse.SUPPRESS)   # removed: parse_args ignores it with a note
    p.add_argument("--output-interval", type=float, help="recording interval [s] (default: every step)")
    p.add_argument("--output-dir", default=None, help="results folder (default: results/<system name>)")
    p.add_argument("--checkpoint-every", type=float, metavar="S",
                   help="save DIR/checkpoint.json every S seconds of simulated time (a whole number of steps) "
                        "and at Ctrl-C, for --resume")
    p.add_argument("--resume", metavar="DIR",
                   help="continue the killed or interrupted run whose results folder DIR holds a checkpoint.json; "
                        "the SSP and the options come from the checkpoint (only --quiet, --no-plots, "
                        "and --checkpoint-every may be given)")
    p.add_argument("--no-plots", action="store_true", help="do not draw the PNG plots")
    p.add_argument("--no-report", action="store_true",
                   help="do not write DIR/report.html (the self-contained HTML report, orchestrator/report_html.py)")
    p.add_argument("--report-js", metavar="FILE", default=None,
                   help="report.html loads plotly.js from FILE (written there if missing) instead of embedding "
                        "it: one copy for the runs of a sweep")
    p.add_argument("--no-case-conditions", action="store_true",
                   help="ignore the stop and warning conditions stored in the SSD annotation")
    p.add_argument("--allow-unknown-parameters", action="store_true",
                   help="ignore parameters that match no FMU variable (the SSP standard's behaviour) instead of failing")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def parse_args(argv=None) -> argparse.Namespace:
    args = _parser().parse_args(argv)
    if args.parallel is not None:      # the worker-process mode, removed 2026-12-20 (docs/master.md)
        print(f"note: --parallel {args.parallel} ignored: parallel stepping was removed (it no longer paid "
              "with the compiled physics); the run steps in one process, with the same results", file=sys.stderr)
    del args.parallel
    return args


def step_order_annotation(structure) -> list[str]:
    """The components of ``<eb:StepOrder components="a,b,c"/>`` in the ``org.eddybrake.run``
    annotation (docs/ssp.md), or [] when there is none."""
    a = structure.annotations.get(RUN_ANNOTATION)
    el = None if a is None else a.find(".//eb:StepOrder", {"eb": EB_NS})
    if el is None:
        return []
    order = [n.strip() for n in (el.get("components") or "").split(",") if n.strip()]
    if not order:
        raise SSPError(f"{structure.ssd_path}: {RUN_ANNOTATION} annotation: eb:StepOrder needs the attribute "
                       "components (comma-separated component names)")
    return order


def case_annotation(structure):
    """Stop conditions ``(expr, reason, kind)``, summary keys and the output interval of the
    ``org.eddybrake.run`` annotation (see docs/ssp.md).  Raises SSPError for a malformed one."""
    conds, summary = [], {}
    a = structure.annotations.get(RUN_ANNOTATION)
    if a is None:
        return conds, summary, None
    where = f"{structure.ssd_path}: {RUN_ANNOTATION} annotation"
    ns = {"eb": EB_NS}
    out = a.find(".//eb:Output", ns)
    interval = None
    if out is not None and out.get("interval"):
        try:
            interval = float(out.get("interval"))
        except ValueError:
            raise SSPError(f"{where}: eb:Output interval must be a number of seconds, got "
                           f"'{out.get('interval')}'") from None
    for c in a.findall(".//eb:StopCondition", ns):
        expr, kind = c.get("expr"), c.get("kind", "goal")
        if not expr:
            raise SSPError(f"{where}: eb:StopCondition without an expr attribute")
        if kind not in KINDS:
            raise SSPError(f"{where}: eb:StopCondition '{expr}': kind must be one of {', '.join(KINDS)}, "
                           f"got '{kind}'")
        conds.append((expr, c.get("reason") or expr, kind))
    for s in a.findall(".//eb:Summary", ns):
        if not s.get("key") or not s.get("variable"):
            raise SSPError(f"{where}: eb:Summary needs the attributes key and variable")
        summary[s.get("key")] = s.get("variable")
    return conds, summary, interval


def _fail(message, code: int = 2) -> int:
    """Print ``error: <message>`` as one line on stderr; returns ``code``."""
    print(f"error: {one_line(str(message))}", file=sys.stderr)
    return code


def _finite_or_none(x):
    """JSON has no NaN or inf: such a value is reported as null."""
    return None if isinstance(x, float) and not math.isfinite(x) else x


def main(argv=None) -> int:
    try:
        return _main(argv)
    except KeyboardInterrupt:          # Ctrl-C before the stepping loop (loading, instantiating)
        return _fail("interrupted by the user before the run started", 130)


def _resumed_args(args: argparse.Namespace) -> tuple[argparse.Namespace, dict]:
    """The options of the run to resume (from its checkpoint) and the checkpoint."""
    defaults = vars(parse_args([]))
    given = [k for k, v in vars(args).items() if k not in RESUME_OPTIONS and v != defaults[k]]
    if given:
        names = ["the SSP argument" if k == "ssp" else "--" + k.replace("_", "-") for k in given]
        raise CheckpointError(f"--resume takes the SSP and the options from the checkpoint; "
                              f"{', '.join(names)} cannot be given with it")
    out_dir = Path(args.resume)
    ck = checkpoint.read(out_dir)
    stored = dict(ck["args"])
    stored.pop("parallel", None)               # checkpoints written when --parallel existed (how it stepped)
    stored.setdefault("no_report", False)      # checkpoints written before report.html
    stored.setdefault("report_js", None)
    stored.setdefault("order", None)           # checkpoints written before --order
    if set(stored) != set(defaults):
        raise CheckpointError(f"{out_dir / checkpoint.FILE}: the checkpoint's options "
                              f"({', '.join(sorted(stored))}) are not those of this run.py")
    new = argparse.Namespace(**stored)
    new.output_dir = str(out_dir)
    new.resume = str(out_dir)
    new.quiet = args.quiet or stored["quiet"]
    new.no_plots = args.no_plots or stored["no_plots"]
    new.no_report = args.no_report or stored["no_report"]
    if args.checkpoint_every is not None:
        new.checkpoint_every = args.checkpoint_every
    return new, ck


class InputError(Exception):
    """Bad input found before the run starts (options, SSP, conditions, checkpoint): one line."""


@dataclass
class Plan:
    """A checked run: what :func:`prepare` found valid."""
    args: argparse.Namespace
    resume: dict | None
    ssp_path: str
    structure: object
    step: float
    stop: float
    n_steps: int
    every: int
    ckpt_steps: int | None
    conditions: list
    summary_keys: dict
    fingerprint: str | None
    order: list = ()           # the step order given (--order, eb:StepOrder), () = derived by the master


def prepare(args: argparse.Namespace) -> Plan:
    """Every check of the input before anything is written: the SSP (orchestrator.ssp.load), its
    run annotation, the step, stop time, output and checkpoint intervals, the conditions and the
    names they use, and for ``--resume`` the checkpoint.  Raises :class:`InputError`."""
    resume = None
    if args.resume is not None:
        try:
            args, resume = _resumed_args(args)
        except CheckpointError as exc:
            raise InputError(str(exc)) from None
        ssp_path = resume["ssp_path"]
    elif args.ssp is None:
        raise InputError("no SSP given: an .ssp archive, an SSD folder or a SystemStructure.ssd file (or --resume DIR)")
    else:
        ssp_path = args.ssp
    try:
        structure = load(ssp_path, allow_unknown_parameters=args.allow_unknown_parameters)
        apply_overrides(structure, getattr(args, "set", None) or [])
        case_conds, summary_keys, case_interval = case_annotation(structure)
        order = step_order_annotation(structure)
    except SSPError as exc:
        raise InputError(str(exc)) from None
    if args.order is not None:
        order = [n.strip() for n in args.order.split(",") if n.strip()]
    if order and (sorted(order) != sorted(structure.components) or len(set(order)) != len(order)):
        where = "--order" if args.order is not None else f"{ssp_path}: eb:StepOrder"
        raise InputError(f"{where} {','.join(order)}: must name each component once "
                         f"({', '.join(structure.components)})")
    step = args.step if args.step is not None else structure.step_size
    stop = args.stop_time if args.stop_time is not None else structure.stop_time
    step_from = "--step" if args.step is not None else f"{args.ssp}: osp:FixedStepAlgorithm baseStepSize"
    stop_from = "--stop-time" if args.stop_time is not None else f"{args.ssp}: DefaultExperiment stopTime"
    if step is None:
        raise InputError(f"{args.ssp}: no step size: give --step or an osp:FixedStepAlgorithm baseStepSize")
    if not (step > 0 and math.isfinite(step)):
        raise InputError(f"{step_from} must be > 0 s, got {step}")
    if stop is None or not stop > structure.start_time or not math.isfinite(stop):
        raise InputError(f"{stop_from} must be > the start time {structure.start_time} s, got {stop}")
    span = stop - structure.start_time
    if not span / step <= MAX_STEPS:
        raise InputError(f"{stop_from}: {span:g} s are {span / step:g} steps of {step} s, more than {MAX_STEPS:g}")
    n_steps = math.ceil(span / step - 1e-9)
    if abs(n_steps * step - span) > 1e-9 * max(span, step):
        raise InputError(f"{stop_from} {stop} s is not a whole number of steps of {step} s from the start time "
                         f"{structure.start_time} s")
    if args.no_case_conditions:
        case_conds = []
    interval = args.output_interval if args.output_interval is not None else (case_interval or step)
    if not (interval > 0 and math.isfinite(interval)):
        raise InputError(f"--output-interval must be > 0 s, got {interval}")
    every = max(1, round(interval / step))
    if abs(every * step - interval) > 1e-9 * interval and interval > step:
        raise InputError(f"the output interval {interval} s is not a whole number of steps of {step} s")
    ckpt_steps = None
    if args.checkpoint_every is not None:
        c = args.checkpoint_every
        if not (c > 0 and math.isfinite(c)):
            raise InputError(f"--checkpoint-every must be > 0 s, got {c}")
        ckpt_steps = round(c / step)
        if ckpt_steps < 1 or abs(ckpt_steps * step - c) > 1e-9 * c:
            raise InputError(f"--checkpoint-every {c} s is not a whole number of steps of {step} s")
    try:
        conditions = [(Condition(e), r, k) for e, r, k in case_conds]
        conditions += [(Condition(e), f"--until {e}", "goal") for e in args.until]
        conditions += [(Condition(e), f"--fail-if {e}", "failure") for e in args.fail_if]
        conditions += [(Condition(e), f"--warn-if {e}", "warning") for e in args.warn_if]
    except ConditionError as exc:
        raise InputError(str(exc)) from None
    # every name in a stop condition or summary must be a Real variable of a component
    kinds = {name: {v: var.type for v, var in fmu_variables(c.fmu_path)[0].items()}
             for name, c in structure.components.items()}
    for text, names in [(f"stop condition '{c.text}'", c.names) for c, _, _ in conditions] + [
            (f"summary key '{k}'", [v]) for k, v in summary_keys.items()]:
        for n in names:
            comp, _, var = n.partition(".")
            if var not in kinds.get(comp, {}):
                raise InputError(f"{text}: unknown variable '{n}' (components: "
                                 f"{', '.join(structure.components)})")
            if kinds[comp][var] != "Real":
                raise InputError(f"{text}: '{n}' is {kinds[comp][var]}; only Real variables "
                                 "can be used")
    fingerprint = None
    if ckpt_steps or resume:
        fingerprint = checkpoint.ssp_fingerprint(ssp_path, structure)
    if resume and resume["ssp_sha256"] != fingerprint:
        raise InputError(f"{Path(args.resume) / checkpoint.FILE}: the SSP {ssp_path} has changed since the "
                         "checkpoint was written; a resumed run would mix two systems (start a new run)")
    return Plan(args, resume, ssp_path, structure, step, stop, n_steps, every, ckpt_steps, conditions,
                summary_keys, fingerprint, order)


class Outcome(enum.Enum):
    """How a run ended: what :func:`exit_code`, the one place of the exit statuses, maps."""
    COMPLETED = "completed"          # stop time or a goal condition reached (0)
    FAILURE_CONDITION = "failure"    # a --fail-if / kind="failure" condition held (3)
    FMU_ERROR = "fmu error"          # an FMU returned an error or a non-finite output (1)
    WRITE_ERROR = "write error"      # results, summary or fmu.log could not be written (1)
    INPUT_ERROR = "input error"      # options, SSP, conditions, checkpoint (2)
    INTERRUPTED = "interrupted"      # Ctrl-C or SIGTERM (128 + the signal)


def exit_code(outcome: Outcome, signal_number: int | None = None) -> int:
    """The exit status of run.py for ``outcome`` (the table of docs/errors.md)."""
    if outcome is Outcome.INTERRUPTED:
        return 128 + (signal_number or int(signal.SIGINT))  # 130 Ctrl-C, 143 SIGTERM (shell convention)
    return {Outcome.COMPLETED: 0, Outcome.FAILURE_CONDITION: 3, Outcome.FMU_ERROR: 1,
            Outcome.WRITE_ERROR: 1, Outcome.INPUT_ERROR: 2}[outcome]


def _main(argv=None) -> int:
    args = parse_args(argv)
    try:
        plan = prepare(args)                  # phases load and prepare: every check of the input
    except InputError as exc:
        _fail(str(exc))
        return exit_code(Outcome.INPUT_ERROR)
    session = RunSession(plan)
    session.start()
    session.initialise()
    session.loop()
    session.finish()
    session.report()
    return exit_code(session.outcome, session.signal)


class RunSession:
    """One run of a checked :class:`Plan`, in phases: :meth:`start` (results folder, master),
    :meth:`initialise` (FMUs initialised, or restored from the checkpoint; first row),
    :meth:`loop` (the stepping loop), :meth:`finish` (results closed, summary, FMUs terminated,
    checkpoint kept or removed, summary.json and fmu.log written), :meth:`report` (plots,
    report.html, the closing line).  An error ends the phase it happens in and the later ones
    up to :meth:`finish` do nothing; :attr:`outcome` (and :attr:`signal`) say how the run ended."""

    def __init__(self, plan: Plan):
        self.plan, self.args = plan, plan.args
        self.outcome = None                   # set by the first phase that decides it
        self.signal = None                    # the signal that stopped the run, if one did
        self.write_failed = False
        self.keep_checkpoint = False
        self.recorder = None
        self.resumed_at = []
        self.loop_state = {"warnings": []}
        self.wall_before = 0.0                # wall time of the run before the checkpoint resumed from

    # --- phases --------------------------------------------------------------------------------

    def start(self) -> None:
        plan, args = self.plan, self.args
        self.out_dir = Path(args.output_dir or Path("results") / plan.structure.name)
        self.out_dir.mkdir(parents=True, exist_ok=True)
        if plan.resume is None:
            checkpoint.remove(self.out_dir)   # a new run: an old checkpoint here is no longer valid
        watch = sorted({n for c, _, _ in plan.conditions for n in c.names} | set(plan.summary_keys.values()))
        self.master = Master(plan.structure, step_size=plan.step, start_time=plan.structure.start_time,
                             algorithm=args.algorithm, watch=watch, order=list(plan.order))
        self.summary = {"ssp": str(args.ssp), "system": plan.structure.name, "algorithm": args.algorithm,
                        "step_s": plan.step, "stop_time_s": plan.stop, "stop_reason": None}
        self.stored_args = dict(vars(args), resume=None)
        self.t_wall0 = _time.perf_counter()

    def initialise(self) -> None:
        with self._errors():
            plan, master = self.plan, self.master
            master.initialize(stop_time=plan.stop)
            self.summary["physics_core"] = physics_cores(master)
            if master.order_warning:
                print(f"warning: {one_line(master.order_warning)}", file=sys.stderr)
                self.summary["order_warning"] = master.order_warning
            if (plan.ckpt_steps or plan.resume) and master.state_unsupported():
                raise CheckpointError(f"--checkpoint-every: the FMU(s) of {', '.join(master.state_unsupported())} "
                                      "cannot serialise their state (canGetAndSetFMUstate/canSerializeFMUstate); "
                                      "run without checkpoints")
            resume = plan.resume
            if resume is not None:
                try:
                    master.set_state(resume["master"])
                except (ValueError, KeyError, TypeError) as exc:
                    raise CheckpointError(f"{Path(self.args.resume) / checkpoint.FILE}: does not fit this system: "
                                          f"{exc!s}") from None
                master.messages[:] = list(resume["messages"])
                self.recorder = CsvRecorder.resume(self.out_dir / "results.csv", master.record, resume["recorder"])
                self.loop_state = resume["loop"]
                self.resumed_at = list(self.loop_state.get("resumed_at_s", [])) + [master.time]
                self.wall_before = float(resume["wall_time_s"])
            else:
                self.recorder = CsvRecorder(self.out_dir / "results.csv", master.record)
                self.recorder.write(master.time, master.values())

    def loop(self) -> None:
        if self.outcome is not None:
            return
        with self._errors():
            plan = self.plan
            result = _loop(self.master, self.recorder, plan.conditions, plan.n_steps, plan.every, plan.stop,
                           self.args.quiet, checkpoint_steps=plan.ckpt_steps,
                           save=self._save if plan.ckpt_steps else None,
                           warnings=self.loop_state.get("warnings", []))
            self.keep_checkpoint = bool(plan.ckpt_steps) and result.pop("interrupted", False)
            self.signal = result.pop("signal", None)
            self.summary.update(result)
            if self.signal is not None:
                self.outcome = Outcome.INTERRUPTED
            elif result.get("stop_kind") == "failure":
                self.outcome = Outcome.FAILURE_CONDITION
            else:
                self.outcome = Outcome.COMPLETED

    def finish(self) -> None:
        plan, master, summary, out_dir = self.plan, self.master, self.summary, self.out_dir
        try:
            if self.recorder is not None:
                self.recorder.close()
        except OSError as exc:
            print(f"error: cannot write {out_dir / 'results.csv'}: {exc}", file=sys.stderr)
            self.write_failed = True
        wall = self.wall_before + _time.perf_counter() - self.t_wall0
        sim = master.time - plan.structure.start_time
        summary.update({"sim_time_s": sim, "steps": master.steps, "wall_time_s": wall,
                        "real_time_factor": sim / wall if wall > 0 else None,
                        "us_per_step": 1e6 * wall / master.steps if master.steps else None})
        if self.resumed_at:
            summary["resumed_at_s"] = self.resumed_at
        if master.slaves:
            for key, var in plan.summary_keys.items():
                try:
                    summary[key] = _finite_or_none(master.value(var))
                except Exception:
                    summary[key] = None
        for problem in master.terminate():     # also in fmu.log
            print(f"warning: {one_line(problem)}", file=sys.stderr)
        if plan.ckpt_steps or plan.resume:
            if self.keep_checkpoint and (out_dir / checkpoint.FILE).is_file():
                summary["checkpoint"] = str(out_dir / checkpoint.FILE)
            elif not self.keep_checkpoint:
                checkpoint.remove(out_dir)
        try:
            if master.messages:
                (out_dir / "fmu.log").write_text("\n".join(master.messages) + "\n", encoding="utf-8")
            (out_dir / "summary.json").write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n",
                                                  encoding="utf-8")
        except OSError as exc:
            print(f"error: cannot write {out_dir / 'summary.json'}: {exc}", file=sys.stderr)
            self.write_failed = True
        if self.write_failed and self.outcome in (Outcome.COMPLETED, Outcome.FAILURE_CONDITION,
                                                  Outcome.INTERRUPTED):
            self.outcome = Outcome.WRITE_ERROR

    def report(self) -> None:
        args, master, summary, out_dir = self.args, self.master, self.summary, self.out_dir
        if not args.no_plots and self.recorder is not None and self.recorder.rows > 1:
            try:
                from orchestrator.plots import plot_results
                plot_results(out_dir / "results.csv", out_dir)
            except Exception as exc:  # plots never lose a run
                print(f"warning: plots failed: {exc}", file=sys.stderr)
        if not args.no_report:
            try:
                from orchestrator.report_html import write_run_report
                write_run_report(out_dir, summary, self.plan.structure,
                                 [(c.text, r, k) for c, r, k in self.plan.conditions],
                                 master.messages, js_file=args.report_js)
            except Exception as exc:  # the report never loses a run
                print(f"warning: report.html failed: {exc}", file=sys.stderr)
        print(f"{summary['stop_reason']}; {master.steps} steps, {summary['sim_time_s']:g} s simulated in "
              f"{summary['wall_time_s']:.1f} s -> {out_dir}")
        if summary.get("checkpoint"):
            print(f"continue with: python orchestrator/run.py --resume {out_dir}")

    # --- helpers -------------------------------------------------------------------------------

    def _save(self, k_done: int, warnings: list) -> None:
        """Write the checkpoint after the completed macro step ``k_done``."""
        position = self.recorder.sync()
        checkpoint.write(self.out_dir, {
            "args": self.stored_args, "ssp_path": str(Path(self.plan.ssp_path).resolve()),
            "ssp_sha256": self.plan.fingerprint, "master": self.master.get_state(),
            "loop": {"warnings": warnings, "resumed_at_s": self.resumed_at},
            "recorder": position, "messages": self.master.messages[-10000:],
            "wall_time_s": self.wall_before + _time.perf_counter() - self.t_wall0})

    @contextlib.contextmanager
    def _errors(self):
        """The errors a phase ends with: recorded in the summary and mapped to an :class:`Outcome`."""
        summary = self.summary
        try:
            yield
        except (FMUError, NonFiniteOutput) as exc:
            summary["stop_reason"] = f"error: {one_line(str(exc))}"
            summary["failure"] = _failure(exc)
            _fail(exc)
            self.outcome = Outcome.FMU_ERROR
        except KeyboardInterrupt:
            summary["stop_reason"] = "interrupted by the user"
            summary["stop_kind"] = "interrupted"
            self.outcome, self.signal = Outcome.INTERRUPTED, int(signal.SIGINT)
            self.keep_checkpoint = True           # (the last checkpoint, if any, is still valid)
        except (CheckpointError, RecorderError, ValueError) as exc:
            summary["stop_reason"] = f"error: {one_line(str(exc))}"
            _fail(exc)
            self.outcome = Outcome.INPUT_ERROR
            self.keep_checkpoint = self.plan.resume is not None  # a resume that cannot start leaves it alone
        except OSError as exc:                   # disk full, folder removed: the checkpoint stays usable
            summary["stop_reason"] = f"error: cannot write the results: {exc}"
            print(f"error: cannot write the results in {self.out_dir}: {exc}", file=sys.stderr)
            self.outcome = Outcome.WRITE_ERROR
            self.keep_checkpoint = True


def physics_cores(master) -> dict:
    """summary.json's ``physics_core``: ``{component: "compiled" | "python"}``, each FMU's String
    variable ``physics_core`` after initialization (docs/fmu_interface.md); components without it
    are left out."""
    cores = {}
    for name, sl in master.slaves.items():
        var = sl.vars.get("physics_core")
        if var is not None and var.type == "String":
            try:
                value = sl.fmu.getString([var.valueReference])[0]
                cores[name] = value.decode("utf-8", "replace") if isinstance(value, bytes) else value
            except Exception:           # (fmpy raises on a failed fmi2GetString) not known
                cores[name] = None
    return cores


def _failure(exc) -> dict:
    """summary.json's ``failure``: what failed, where and when."""
    if isinstance(exc, NonFiniteOutput):
        return {"component": exc.component, "variable": exc.variable, "time_s": exc.time,
                "status": f"output {exc.value}", "message": str(exc)}
    status = STATUS[exc.status] if 0 <= exc.status < len(STATUS) else str(exc.status)
    return {"component": exc.component, "function": exc.function, "time_s": exc.time,
            "status": status, "message": str(exc)}


def _loop(master, recorder, conditions, n_steps, every, stop, quiet, checkpoint_steps=None, save=None,
          warnings=()) -> dict:
    """The stepping loop from the master's current step: stop conditions, warnings, recording,
    checkpoints and the progress bar.  ``warnings``: those that fired before (a resumed run)."""
    from tqdm import tqdm
    result = {"stop_reason": f"stop time {stop:g} s reached", "time_to_threshold_s": None}
    warnings = [dict(w) for w in warnings]
    result["warnings"] = warnings
    fired = {(w["expr"], w["reason"]) for w in warnings}
    stops = [(c, r, kind) for c, r, kind in conditions if kind != "warning"]
    pending = [(c, r) for c, r, kind in conditions if kind == "warning" and (c.text, r) not in fired]
    first = master.steps + 1
    bar = None if quiet else tqdm(total=n_steps, initial=master.steps, unit="step", dynamic_ncols=True,
                                  mininterval=0.5, smoothing=0.05, file=sys.stderr)
    names = sorted({n for c, _, _ in conditions for n in c.names})
    sources = {n: master.value_source(n) for n in names}
    first_stop = FirstTrue([c for c, _, _ in stops], sources)
    first_warning = FirstTrue([c for c, _ in pending], sources)
    t0 = _time.perf_counter()
    last = master.steps

    # Ctrl-C, SIGTERM: finish the step, then stop cleanly (results flushed, checkpoint, summary)
    interrupted = []
    handler = lambda s, f: interrupted.append(s)  # noqa: E731
    old = signal.signal(signal.SIGINT, handler)
    old_term = signal.signal(signal.SIGTERM, handler)
    with lean_gc():   # a long loop of short-lived objects (orchestrator.master.lean_gc)
        try:
            for k in range(first, n_steps + 1):
                master.do_step()
                if k % every == 0 or k == n_steps:
                    recorder.write(master.time, master.values())
                if conditions:
                    try:
                        i = first_stop()
                    except ConditionError as exc:
                        raise ConditionError(f"{exc} at t = {master.time:g} s") from None
                    if i >= 0:
                        hit = stops[i][1:]
                        if pending:                # a warning that holds at the stop is reported too
                            _warnings_now(pending, warnings, first_warning, sources, master.time, bar)
                        if k % every:
                            recorder.write(master.time, master.values())
                        result["stop_reason"] = hit[0]
                        result["stop_kind"] = hit[1]
                        result["stop_condition_time_s"] = master.time
                        if hit[1] == "goal":
                            result["time_to_threshold_s"] = master.time
                        break
                if pending:
                    first_warning = _warnings_now(pending, warnings, first_warning, sources, master.time, bar)
                if interrupted:
                    if save is not None and k < n_steps:
                        save(k, warnings)      # before the extra row: a resume cuts that row off
                        result["interrupted"] = True
                    if k % every:
                        recorder.write(master.time, master.values())
                    result["stop_reason"] = ("interrupted by the user" if interrupted[0] == signal.SIGINT
                                             else "interrupted by SIGTERM")
                    result["stop_kind"] = "interrupted"
                    result["signal"] = int(interrupted[0])
                    break
                if checkpoint_steps and k % checkpoint_steps == 0 and k < n_steps:
                    save(k, warnings)
                if bar is not None and k - last >= 1000:
                    wall = _time.perf_counter() - t0
                    bar.update(k - last)
                    last = k
                    bar.set_postfix_str(f"t={master.time:.0f}s RTF={(k - first + 1) * master.step_size / wall:,.0f}"
                                        if wall else "")
        finally:
            signal.signal(signal.SIGINT, old)
            signal.signal(signal.SIGTERM, old_term)
            if bar is not None:
                bar.update(master.steps - last)
                bar.close()
    return result


def _warnings_now(pending, warnings, first_warning, sources, t, bar):
    """Report each pending warning that holds now, once (dropped from ``pending``); returns the
    FirstTrue chain of those still pending."""
    try:
        i = first_warning()
        while i >= 0:
            _warn(pending.pop(i), warnings, t, bar)
            first_warning = FirstTrue([c for c, _ in pending], sources)
            i = first_warning()
    except ConditionError as exc:
        raise ConditionError(f"{exc} at t = {t:g} s") from None
    return first_warning


def _warn(warning, warnings, t, bar) -> None:
    """Report a warning condition that holds at ``t`` (stderr, and summary.json's ``warnings``)."""
    c, r = warning
    warnings.append({"expr": c.text, "reason": r, "time_s": t})
    text = one_line(f"warning: t = {t:g} s: {r}")
    if bar is not None:
        bar.write(text, file=sys.stderr)
    else:
        print(text, file=sys.stderr)


if __name__ == "__main__":
    sys.exit(main())
