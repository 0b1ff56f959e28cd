"""One run of a checked ``run_cli.Plan`` (orchestrator/run_cli.py) in phases,
:class:`RunSession` start, initialise, loop, finish and report, and how it ended: an
:class:`Outcome`, which :func:`exit_code` alone turns into run.py's exit status.
"""
from __future__ import annotations

import contextlib
import enum
import json
import math
import signal
import sys
import time as _time
from pathlib import Path

from orchestrator import checkpoint
from orchestrator.checkpoint import CheckpointError
from orchestrator.conditions import ConditionError, FirstTrue
from orchestrator.master import STATUS, FMUError, Master, NonFiniteOutput, lean_gc
from orchestrator.recorder import CsvRecorder, RecorderError
from orchestrator.run_cli import Plan
from orchestrator.ssp import one_line

def _fail(message, code: int = 2) -> int:
    """Print ``error: <message>`` as one line on stderr; returns ``code``."""
    print(f"error: {one_line(str(message))}", file=sys.stderr)
    return code


def _finite_or_none(x):
    """JSON has no NaN or inf: such a value is reported as null."""
    return None if isinstance(x, float) and not math.isfinite(x) else x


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
                ctrl = self.plan.structure.components.get("controller")
                d_th = ctrl.parameters.get("d_th_m") if ctrl is not None else None
                plot_results(out_dir / "results.csv", out_dir,
                             d_th_m=float(d_th.value) if d_th is not None else None)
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
