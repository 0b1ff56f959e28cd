"""Parameter sweeps, Monte-Carlo dispersions and the Delta-V optimisation of tau_m1..tau_m5, on Dask.

``python orchestrator/sweep.py {grid,random,montecarlo,optimise,rank,plot,report} --help``

Every run is one ``orchestrator/run.py`` co-simulation, started as a subprocess from a task in a
``dask.distributed`` worker process (the FMUs load per process; a crash kills only that run).  By
default the command starts an embedded ``LocalCluster`` (one single-threaded worker process per
core) and stops it at the end; ``--scheduler tcp://HOST:PORT`` sends the same tasks to an existing
cluster (workers must see the repository and the runs folder at the same paths, i.e. a shared
file system, and run the same Python environment; the command puts the repository on the
scheduler's and the workers' ``sys.path``); ``--serial`` runs them one after the other in this process (the reference the tests
compare the parallel tables with).

Each run has its own folder ``RUNS/<run_id>``, ``run_id`` being a hash of everything that defines
it (SSP content, parameter assignments, stop time, recording interval, conditions).  A run whose
folder holds ``row.json`` is finished and is not run again: re-running a sweep (or another sweep
that contains the same run) only runs what is missing.  A run that fails (bad parameter value,
FMU error, lost control) is a row of the table with its stop reason and error, never a failure of
the sweep; the sweep exits 0 once the table is written, 2 on bad command-line input (one line on
stderr), 1 when the cluster cannot be started or reached, 130 when interrupted.

Outputs in ``OUT``: ``results.csv`` (and ``results.parquet`` when pyarrow is importable), one row
per run with the parameters and the outcomes (Delta-V of seed 000 eq 42 as printed and with
|F1 + F2|, time to the goal threshold, final |omega_t|, max |eps_r|, max |eps_theta|, max pointing
angle, max |omega_c|, stop reason, wall time, eq 43 constraint verdicts, sampled-loop spectral
radii), ``sweep.json`` (the command and its settings) and PNG plots (Delta-V against each varied
parameter, histograms for Monte-Carlo designs, convergence of the optimiser).

Delta-V optimisation (``optimise``, seed 000 eqs 42-43 and sec. V): minimise a short-horizon proxy
of the de-tumbling Delta-V over log10(tau_m1..tau_m5) in [1e-4, 5000] s with
``scipy.optimize.differential_evolution``; the population of each generation is evaluated in
parallel through ``workers=`` (a map over the executor).  The stability gate (spectral radius of
the sampled distance and pointing loops, ``orchestrator.sampled``) is a constraint of the
optimiser: candidates that fail it are never simulated.  The eq 43 constraints
(|eps_r| <= c1, pointing angle <= c2, |eps_a_dot| <= c3, |omega_c| <= c4) are checked by run.py at
every step (``--fail-if``) and a violating run is stopped and penalised.

The package (one concern per module): ``base`` (paths, constants, errors), ``specs`` (one run:
its spec, run.py subprocess and table row), ``executors`` (serial and Dask, cached execution),
``designs`` (``--param`` specs, grid and random designs, the SSP ``Case``), ``constraints``
(stability gate, eq 43, objective), ``storage`` (results.csv / results.parquet), ``plots``,
``commands`` (one function per command) and ``cli`` (parser, exit codes).  The script
``orchestrator/sweep.py`` and ``python -m orchestrator.sweep`` run ``cli.main``.
"""
from __future__ import annotations

from .base import (BASELINE_TAU, DEFAULT_SSP, OUTCOMES, PAPER_BOUNDS, PAPER_TAU, PENALTY, REPO, TAU_NAMES,
                   VOLATILE, ClusterError, UsageError)
from .cli import main, parser
from .commands import cmd_design, cmd_optimise, cmd_plot, cmd_rank, cmd_report
from .constraints import constraint_exprs, feasible_population, gate_radius, objective, spectral_radii
from .designs import ALIASES, Case, Dist, grid_design, parse_param, random_design
from .executors import DaskExecutor, SerialExecutor, execute, make_executor
from .plots import plot_convergence, plot_histograms, plot_rank, plot_vs_params
from .specs import RunSpec, canonical_sets, run_spec
from .storage import read_table, write_table

__all__ = ["ALIASES", "BASELINE_TAU", "DEFAULT_SSP", "OUTCOMES", "PAPER_BOUNDS", "PAPER_TAU", "PENALTY", "REPO",
           "TAU_NAMES", "VOLATILE", "Case", "ClusterError", "DaskExecutor", "Dist", "RunSpec", "SerialExecutor",
           "UsageError", "canonical_sets", "cmd_design", "cmd_optimise", "cmd_plot", "cmd_rank", "cmd_report",
           "constraint_exprs", "execute", "feasible_population", "gate_radius", "grid_design", "main",
           "make_executor", "objective", "parse_param", "parser", "plot_convergence", "plot_histograms",
           "plot_rank", "plot_vs_params", "random_design", "read_table", "run_spec", "spectral_radii",
           "write_table"]
