"""The command line of ``python orchestrator/sweep.py`` (``python -m orchestrator.sweep``): parser and exit codes."""
from __future__ import annotations

import argparse
import math
import signal
import sys

from .base import BASELINE_TAU, ClusterError, DEFAULT_SSP, REPO, UsageError
from .commands import cmd_design, cmd_optimise, cmd_plot, cmd_rank, cmd_report
from .designs import ALIASES


class _Parser(argparse.ArgumentParser):
    def error(self, message):          # one line on stderr, like run.py
        self.exit(2, f"error: {message} (see sweep.py --help)\n")


def _positive_int(text):
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got '{text}'") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {v}")
    return v


def _positive_float(text):
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got '{text}'") from None
    if not (v > 0 and math.isfinite(v)):
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text}")
    return v


def parser() -> argparse.ArgumentParser:
    common = argparse.ArgumentParser(add_help=False)
    g = common.add_argument_group("system and runs")
    g.add_argument("--ssp", default=str(DEFAULT_SSP), help="the SSP (default: ssp/ariane4.ssp)")
    g.add_argument("--set", action="append", default=[], metavar="COMP.VAR=VALUE",
                   help="fixed override for every run (run.py --set; repeatable)")
    g.add_argument("--stop-time", type=_positive_float, default=None, metavar="S",
                   help="horizon of each run [s] (default: the SSD's stopTime, i.e. the full case; "
                        "optimise: 20000)")
    g.add_argument("--output-interval", type=_positive_float, default=10.0, metavar="S",
                   help="recording interval of each run [s]; the maxima of the table are over these "
                        "samples (default 10; the eq 43 checks run at every step)")
    g.add_argument("--timeout", type=_positive_float, default=None, metavar="S",
                   help="wall-clock limit per run [s] (an expired run is an error row, retried next time)")
    g.add_argument("--keep-csv", action="store_true", help="keep each run's results.csv (default: deleted "
                   "once its metrics are in the table)")
    g = common.add_argument_group("engine")
    g.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="use this running Dask cluster")
    g.add_argument("--workers", type=_positive_int, default=None, metavar="N",
                   help="worker processes of the embedded LocalCluster (default: one per core)")
    g.add_argument("--serial", action="store_true", help="no Dask: run in this process, one after the other")
    g = common.add_argument_group("output")
    g.add_argument("--out", metavar="DIR", help="folder of the table and plots (default results/sweeps/<command>)")
    g.add_argument("--runs-dir", metavar="DIR", default=str(REPO / "results" / "sweeps" / "runs"),
                   help="folder of the run folders, shared by all sweeps (default results/sweeps/runs)")
    g.add_argument("--no-plots", action="store_true")
    g.add_argument("--quiet", action="store_true", help="no progress bar")
    g = common.add_argument_group("constraints of seed 000 eq 43 (checked by run.py at every step)")
    g.add_argument("--max-eps-r", type=float, default=0.01, metavar="C1", help="|eps_r| <= C1 (default 0.01)")
    g.add_argument("--max-pointing-deg", type=float, default=1.0, metavar="C2",
                   help="pointing angle <= C2 deg, eq 43's |eps_theta| bound as an angle (default 1)")
    g.add_argument("--max-eps-a-dot-deg-s", type=float, default=None, metavar="C3",
                   help="|eps_a_dot| = |omega_t - omega_c| <= C3 deg/s (default: none)")
    g.add_argument("--max-omega-c-deg-s", type=float, default=1.0, metavar="C4",
                   help="|omega_c| <= C4 deg/s (default 1)")
    g.add_argument("--no-constraints", action="store_true", help="no eq 43 checks")
    g.add_argument("--rho-max", type=float, default=0.999, metavar="R",
                   help="stability gate: both sampled loops' spectral radius <= R (default 0.999)")
    g.add_argument("--gate-delays", metavar="D1,D2", default=None,
                   help="delays [s] at which the gate must hold (default: the case's delay_s), e.g. 2,3 "
                        "for a design that stays stable up to 3 s")

    p = _Parser(prog="sweep.py", description="\n\n".join(sys.modules[__package__].__doc__.split("\n\n")[:3]),
                formatter_class=argparse.RawDescriptionHelpFormatter,
                epilog="Parameter specs (--param NAME=SPEC): NAME is COMP.VAR of the SSP (e.g. controller.tau_m2, "
                       "controller.seed, controller.chi_cm, controller.delay_s) or an alias "
                       + "; ".join(f"{k} ({v})" for k, v in ALIASES.items())
                       + ". SPEC: a,b,c | lin:A:B:N | log:A:B:N (grid); uniform:A:B | loguniform:A:B | "
                         "normal:MU:SD | choice:a,b,c | seq:START (random, montecarlo). "
                         "Exit status: 0 table written (failed runs are rows), 1 cluster unavailable, "
                         "2 bad input, 130 interrupted.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name, helptext in (("grid", "full-factorial grid over the --param value lists"),
                           ("random", "space-filling random design (Latin hypercube by default)"),
                           ("montecarlo", "Monte-Carlo dispersion: independent draws, e.g. inaccuracy seeds")):
        s = sub.add_parser(name, parents=[common], help=helptext, description=helptext)
        s.add_argument("--param", action="append", default=[], metavar="NAME=SPEC", help="a varied parameter (repeatable)")
        if name != "grid":
            s.add_argument("--n", type=_positive_int, default=None, help="number of runs")
            s.add_argument("--seed", type=int, default=12345, help="seed of the design (default 12345)")
            s.add_argument("--design", choices=("lhs", "sobol", "iid"), default=None,
                           help="sampling (default: lhs for random, iid for montecarlo)")
        s.add_argument("--gate", action="store_true", help="do not run points that fail the stability gate")
        s.set_defaults(func=cmd_design)
    s = sub.add_parser("optimise", parents=[common], help="minimise the Delta-V proxy over tau_m1..tau_m5",
                       description="Differential evolution over log10(tau_m1..5) with the stability gate as a "
                                   "constraint and the eq 43 constraints as penalties; each generation's "
                                   "candidates run in parallel.")
    s.add_argument("--objective", choices=("dv_per_deg_s", "delta_v_m_s"), default="dv_per_deg_s",
                   help="proxy: Delta-V per deg/s of |omega_t| removed over the horizon (default) or Delta-V")
    s.add_argument("--bounds", default="1e-4:5000", help="search space of every tau_m [s] (seed 000: 1e-4:5000)")
    s.add_argument("--fix", action="append", default=[], metavar="tau_mI=VALUE", help="hold one tau_m fixed")
    s.add_argument("--x0", default=None, metavar="T1,..,T5", help="a starting candidate (default: ariane4's "
                   + ",".join(f"{t:g}" for t in BASELINE_TAU) + ")")
    s.add_argument("--popsize", type=_positive_int, default=6, help="population = popsize x free dimensions")
    s.add_argument("--maxiter", type=_positive_int, default=15, help="generations")
    s.add_argument("--tol", type=float, default=0.01, help="relative convergence tolerance")
    s.add_argument("--seed", type=int, default=12345)
    s.set_defaults(func=cmd_optimise)
    s = sub.add_parser("rank", parents=[common], help="rank correlation of short-horizon proxies with long runs",
                       description="Run candidates at short horizons and at a long horizon (default: the case's "
                                   "full run to its goal) and print the Spearman rank correlation of each proxy "
                                   "with the long-run Delta-V.")
    s.add_argument("--from", dest="from_table", metavar="TABLE", help="pick candidates from a results.csv")
    s.add_argument("--n", type=int, default=6, help="candidates picked from --from, evenly over its ranking")
    s.add_argument("--include", action="append", default=[], metavar="T1,..,T5", help="a candidate (repeatable)")
    s.add_argument("--objective", choices=("dv_per_deg_s", "delta_v_m_s"), default="dv_per_deg_s")
    s.add_argument("--horizons", default="10000,20000,50000", help="proxy horizons [s]")
    s.add_argument("--long-stop-time", type=_positive_float, default=None, metavar="S",
                   help="horizon of the long runs (default: the SSD's stopTime, stopped by the goal)")
    s.add_argument("--long-output-interval", type=_positive_float, default=60.0, metavar="S")
    s.set_defaults(func=cmd_rank)
    s = sub.add_parser("plot", help="redraw the plots of a results.csv", description="Redraw the plots of a "
                       "finished sweep from its table (the parameter columns are those between run_id and status).")
    s.add_argument("table", nargs="+", help="a results.csv written by sweep.py (several: compared histograms)")
    s.add_argument("--keys", default="delta_v_m_s,dv_per_deg_s,omega_final_deg_s",
                   help="outcomes of the compared histograms")
    s.add_argument("--out", metavar="DIR", help="folder of the plots (default: the table's)")
    s.add_argument("--y", default="delta_v_m_s", help="outcome on the y axis (default delta_v_m_s)")
    s.add_argument("--histograms", action="store_true", help="also the Monte-Carlo histograms")
    s.add_argument("--title", default="")
    s.set_defaults(func=cmd_plot)
    s = sub.add_parser("report", help="write DIR/report.html, the self-contained HTML page of a sweep",
                       description="Write DIR/report.html for the sweep whose --out folder is DIR: the sortable "
                       "table of runs, the failing runs with their reasons, maps of the swept parameters against "
                       "time to threshold and Delta-V, and links to each run's report.html.")
    s.add_argument("dir", metavar="DIR", help="the --out folder of a sweep (results.csv, sweep.json)")
    s.add_argument("--runs-dir", metavar="DIR", default=None,
                   help="the run folders (default: the sweep's, from sweep.json)")
    s.set_defaults(func=cmd_report)
    return p


def _terminate(signum, frame):
    raise KeyboardInterrupt               # SIGTERM: stop like Ctrl-C (the cluster is closed)


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    old_term = signal.signal(signal.SIGTERM, _terminate)
    try:
        return args.func(args)
    except UsageError as exc:
        from orchestrator.ssp import one_line
        print(f"error: {one_line(str(exc))}", file=sys.stderr)
        return 2
    except ClusterError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("interrupted; finished runs are kept and skipped next time", file=sys.stderr)
        return 130
    finally:
        signal.signal(signal.SIGTERM, old_term)
