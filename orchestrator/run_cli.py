"""The input of a run of ``python orchestrator/run.py``: its command line (:func:`parse_args`, the
``--help`` text), the case's ``org.eddybrake.run`` annotation (:func:`case_annotation`,
:func:`step_order_annotation`, docs/ssp.md), the options of a resumed run, and :func:`prepare`,
every check of the input before anything is written, which makes the :class:`Plan` a
``session.RunSession`` runs.
"""
from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from pathlib import Path

from orchestrator import checkpoint
from orchestrator.checkpoint import CheckpointError
from orchestrator.conditions import Condition, ConditionError
from orchestrator.ssp import SSPError, apply_overrides, fmu_variables, load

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
