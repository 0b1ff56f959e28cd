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

import sys
from pathlib import Path

if __package__ in (None, ""):  # run as a script: make the repository importable
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    __package__ = "orchestrator"

# the run's input (orchestrator/run_cli.py) and its phases (orchestrator/session.py), importable
# from here as before the split
from orchestrator.run_cli import (EB_NS, KINDS, MAX_STEPS, RESUME_OPTIONS, RUN_ANNOTATION,  # noqa: E402
                                  InputError, Plan, case_annotation, parse_args, prepare,
                                  step_order_annotation)
from orchestrator.session import (Outcome, RunSession, _fail, _finite_or_none, _loop,  # noqa: E402
                                  exit_code, physics_cores)

__all__ = ["EB_NS", "KINDS", "MAX_STEPS", "RESUME_OPTIONS", "RUN_ANNOTATION", "InputError", "Plan",
           "case_annotation", "parse_args", "prepare", "step_order_annotation", "Outcome", "RunSession",
           "_finite_or_none", "_loop", "exit_code", "physics_cores", "main"]


def main(argv=None) -> int:
    try:
        return _main(argv)
    except KeyboardInterrupt:          # Ctrl-C before the stepping loop (loading, instantiating)
        return _fail("interrupted by the user before the run started", 130)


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


if __name__ == "__main__":
    sys.exit(main())
