#!/usr/bin/env python3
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
"""
from __future__ import annotations

import argparse
import csv
import hashlib
import itertools
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

if __package__ in (None, ""):  # run as a script: make the repository importable
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    __package__ = "orchestrator"

REPO = Path(__file__).resolve().parent.parent
DEFAULT_SSP = REPO / "ssp" / "ariane4.ssp"
TAU_NAMES = tuple(f"controller.tau_m{i}" for i in range(1, 6))
#: the stable configuration of ssp/ariane4.ssp (docs/cases.md)
BASELINE_TAU = (20.0, 12.0, 700.0, 10.0, 6.0)
#: the paper's optimised Ariane-4 times (seed 000 sec. V.A)
PAPER_TAU = (20.0, 2000.0, 700.0, 2.0, 1e-4)
#: search space of seed 000 sec. V: tau_mi in [1e-4, 5000] s
PAPER_BOUNDS = (1e-4, 5000.0)
PENALTY = 1.0e3
#: outcome columns of the table, in order (after the index, run id and the parameters)
OUTCOMES = ("status", "stop_kind", "stop_reason", "error", "exit_code", "delta_v_m_s", "delta_v_combined_m_s",
            "time_to_threshold_s", "sim_time_s", "omega0_deg_s", "omega_final_deg_s", "omega_reduction_deg_s",
            "dv_per_deg_s", "max_abs_eps_r", "max_abs_eps_theta", "max_pointing_deg", "max_omega_c_deg_s",
            "max_eps_a_dot_deg_s", "distance_final_m", "constraints_ok", "violated", "first_violation_s",
            "rho_distance", "rho_pointing", "objective", "steps", "wall_time_s")
#: columns that legitimately differ between two executions of the same sweep
VOLATILE = ("wall_time_s", "cached")


class UsageError(Exception):
    """Bad command-line input: one line on stderr, exit status 2."""


class ClusterError(Exception):
    """The Dask cluster could not be started or reached: exit status 1."""


# --- one run ----------------------------------------------------------------------------------

@dataclass(frozen=True)
class RunSpec:
    """Everything that defines one co-simulation run (its hash is the run id)."""

    ssp: str                                   #: absolute path of the SSP
    ssp_digest: str                            #: sha256 of the SSP's content
    sets: tuple[tuple[str, str], ...]          #: run.py --set assignments, COMP.VAR, value text
    stop_time: float | None                    #: None: the SSD's stopTime
    output_interval: float | None              #: recording interval [s]; None: the SSD's
    fail_if: tuple[str, ...] = ()
    warn_if: tuple[str, ...] = ()
    repo: str = str(REPO)                      #: where orchestrator/run.py lives (not hashed)

    @property
    def key(self) -> str:
        d = asdict(self)
        d.pop("repo")
        d.pop("ssp")                           # the content digest identifies the system
        return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()[:16]

    @classmethod
    def from_plain(cls, d: dict) -> "RunSpec":
        d = dict(d)
        d["sets"] = tuple(tuple(x) for x in d["sets"])
        d["fail_if"], d["warn_if"] = tuple(d.get("fail_if", ())), tuple(d.get("warn_if", ()))
        return cls(**d)

    def argv(self, out_dir: Path) -> list[str]:
        cmd = [sys.executable, str(Path(self.repo) / "orchestrator" / "run.py"), self.ssp,
               "--output-dir", str(out_dir), "--quiet", "--no-plots",
               "--report-js", str(Path(out_dir).parent / "plotly.min.js")]   # one copy for all runs' report.html
        if self.stop_time is not None:
            cmd += ["--stop-time", repr(float(self.stop_time))]
        if self.output_interval is not None:
            cmd += ["--output-interval", repr(float(self.output_interval))]
        for name, value in self.sets:
            cmd += ["--set", f"{name}={value}"]
        for e in self.fail_if:
            cmd += ["--fail-if", e]
        for e in self.warn_if:
            cmd += ["--warn-if", e]
        return cmd


#: results.csv columns read for the outcome metrics
_TRACE = {"eps_r": "controller.eps_r", "eps_theta": "controller.eps_theta",
          "pointing": "controller.pointing_angle_deg", "omega_c": "controller.omega_c_deg_s",
          "eps_a_dot": "controller.eps_a_dot_deg_s", "omega_t": "target.omega_norm_deg_s"}


def _trace_metrics(csv_path: Path) -> dict:
    """Maxima over the recorded rows of results.csv and the initial |omega_t|."""
    out = {}
    if not csv_path.is_file():
        return out
    with open(csv_path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader, None)
        if header is None:
            return out
        idx = {k: header.index(c) for k, c in _TRACE.items() if c in header}
        maxima = {k: None for k in idx}
        first = None
        for row in reader:
            if first is None:
                first = row
            for k, i in idx.items():
                try:
                    v = abs(float(row[i]))
                except (ValueError, IndexError):
                    continue
                if math.isfinite(v) and (maxima[k] is None or v > maxima[k]):
                    maxima[k] = v
    names = {"eps_r": "max_abs_eps_r", "eps_theta": "max_abs_eps_theta", "pointing": "max_pointing_deg",
             "omega_c": "max_omega_c_deg_s", "eps_a_dot": "max_eps_a_dot_deg_s"}
    for k, n in names.items():
        if k in maxima:
            out[n] = maxima[k]
    if first is not None and "omega_t" in idx:
        try:
            out["omega0_deg_s"] = float(first[idx["omega_t"]])
        except ValueError:
            pass
    return out


def _outcome(spec: RunSpec, proc_rc: int, stderr: str, out_dir: Path, wall: float) -> dict:
    """The table row of a finished run from its summary.json and results.csv."""
    row = {"run_id": spec.key, "exit_code": proc_rc, "wall_time_s": wall, "error": ""}
    summary = {}
    try:
        summary = json.loads((out_dir / "summary.json").read_text())
    except (OSError, ValueError):
        pass
    last_err = next((ln for ln in reversed(stderr.strip().splitlines()) if ln.startswith("error")), "")
    if not summary:
        row.update(status="error", stop_reason=last_err or f"run.py exited with status {proc_rc}",
                   error=last_err or stderr.strip()[-500:])
        return row
    row.update(stop_reason=summary.get("stop_reason"), stop_kind=summary.get("stop_kind"),
               time_to_threshold_s=summary.get("time_to_threshold_s"), sim_time_s=summary.get("sim_time_s"),
               steps=summary.get("steps"), delta_v_m_s=summary.get("delta_v_m_s"),
               delta_v_combined_m_s=summary.get("delta_v_combined_m_s"),
               omega_final_deg_s=summary.get("omega_target_final_deg_s"),
               distance_final_m=summary.get("distance_final_m"))
    if proc_rc == 0:
        row["status"] = "ok"
    elif proc_rc == 3:
        row["status"] = "failure"
    else:
        row["status"] = "error"
        row["error"] = (summary.get("failure") or {}).get("message") or last_err or str(summary.get("stop_reason"))
    if row["status"] == "error":               # outputs of a run that did not run are not outcomes
        for k in ("delta_v_m_s", "delta_v_combined_m_s", "omega_final_deg_s", "distance_final_m"):
            row[k] = None
        return row
    row.update(_trace_metrics(out_dir / "results.csv"))
    w0, wf = row.get("omega0_deg_s"), row.get("omega_final_deg_s")
    if w0 is not None and wf is not None:
        row["omega_reduction_deg_s"] = w0 - wf
        dv = row.get("delta_v_m_s")
        if dv is not None and w0 - wf > 0:
            row["dv_per_deg_s"] = dv / (w0 - wf)
    # eq 43 constraints: which expressions held, and when first
    hits = [(w["expr"], w["time_s"]) for w in summary.get("warnings", []) if w.get("expr") in spec.warn_if]
    reason = summary.get("stop_reason") or ""
    for e in spec.fail_if:
        if reason == f"--fail-if {e}":
            hits.append((e, summary.get("stop_condition_time_s")))
    if spec.fail_if or spec.warn_if:
        names = {e: n for n, e in _constraint_exprs_from(spec)}
        row["constraints_ok"] = not hits
        row["violated"] = ";".join(sorted({names.get(e, e) for e, _ in hits}))
        row["first_violation_s"] = min((t for _, t in hits if t is not None), default=None)
    return row


def _constraint_exprs_from(spec: RunSpec):
    """(name, expr) of the constraint conditions of a spec (names from the expression)."""
    for e in spec.fail_if + spec.warn_if:
        var = e.split(">")[0].strip()
        yield {"abs(controller.eps_r)": "eps_r", "controller.pointing_angle_deg": "pointing_deg",
               "controller.eps_a_dot_deg_s": "eps_a_dot", "controller.omega_c_deg_s": "omega_c"}.get(var, e), e


def run_spec(spec: RunSpec | dict, runs_dir: str, timeout: float | None = None, keep_csv: bool = False) -> dict:
    """Run one co-simulation (or return its finished row) and return its table row.

    ``spec`` may be a plain dict (``dataclasses.asdict``): that is how tasks travel.

    Runs ``orchestrator/run.py`` as a subprocess in ``runs_dir/<run_id>`` and writes ``row.json``
    there when the run has a definite outcome (finished, failed or refused its input); a timeout or
    a killed process writes none, so a re-run tries it again.  Never raises for a failing run.
    """
    if isinstance(spec, dict):
        spec = RunSpec.from_plain(spec)
    out_dir = Path(runs_dir) / spec.key
    row_file = out_dir / "row.json"
    if row_file.is_file():
        try:
            row = json.loads(row_file.read_text())
            if row.get("run_id") == spec.key:
                row["cached"] = True
                return row
        except (OSError, ValueError):
            pass
    if out_dir.exists():
        shutil.rmtree(out_dir, ignore_errors=True)
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "spec.json").write_text(json.dumps(asdict(spec), indent=1) + "\n")
    t0 = time.perf_counter()
    try:
        proc = subprocess.run(spec.argv(out_dir), capture_output=True, text=True, timeout=timeout,
                              cwd=spec.repo, stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired:
        return {"run_id": spec.key, "status": "error", "stop_reason": f"timeout after {timeout:g} s",
                "error": f"timeout after {timeout:g} s", "wall_time_s": time.perf_counter() - t0}
    except OSError as exc:
        return {"run_id": spec.key, "status": "error", "stop_reason": f"cannot start run.py: {exc}",
                "error": str(exc), "wall_time_s": time.perf_counter() - t0}
    wall = time.perf_counter() - t0
    (out_dir / "stderr.txt").write_text(proc.stderr)
    row = _outcome(spec, proc.returncode, proc.stderr, out_dir, wall)
    if not keep_csv and (out_dir / "results.csv").is_file():
        (out_dir / "results.csv").unlink()
    interrupted = proc.returncode < 0 or proc.returncode in (130, 143) or row.get("stop_kind") == "interrupted"
    if interrupted:                          # killed or interrupted: not an outcome, run it again next time
        row.update(status="error", error=row.get("error") or f"interrupted (exit status {proc.returncode})")
    else:
        tmp = out_dir / "row.json.tmp"
        tmp.write_text(json.dumps(row, indent=1, allow_nan=False, default=str) + "\n")
        os.replace(tmp, row_file)
    row["cached"] = False
    return row


# --- executors ---------------------------------------------------------------------------------

class SerialExecutor:
    """Runs the tasks one after the other in this process (``--serial``)."""

    name = "serial"
    n_workers = 1

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def map_unordered(self, fn, items, **kwargs):
        """Yield (index, result) as the tasks finish."""
        for i, item in enumerate(items):
            yield i, fn(item, **kwargs)

    def map(self, fn, items, **kwargs):
        return [fn(item, **kwargs) for item in items]


class DaskExecutor:
    """Tasks on a dask.distributed cluster: an embedded LocalCluster (default) or ``address``."""

    name = "dask"

    def __init__(self, address: str | None = None, n_workers: int | None = None):
        self.address = address
        self.n_requested = n_workers or os.cpu_count() or 1
        self.cluster = None
        self.client = None

    def __enter__(self):
        import logging
        import site

        from distributed import Client, LocalCluster
        try:
            if self.address is None:
                self.cluster = LocalCluster(n_workers=self.n_requested, threads_per_worker=1, processes=True,
                                            dashboard_address=":0", silence_logs=logging.ERROR)
                self.client = Client(self.cluster)
            else:
                self.client = Client(self.address, timeout=10)
            # tasks name this module by reference (Dask pickles task graphs with the standard
            # pickler): put the repository on the scheduler's and the workers' sys.path
            self.client.run_on_scheduler(site.addsitedir, str(REPO))
            self.client.run(site.addsitedir, str(REPO))
        except (OSError, TimeoutError) as exc:
            self.__exit__()
            where = self.address or "a LocalCluster"
            raise ClusterError(f"cannot {'reach' if self.address else 'start'} {where}: {exc}") from None
        return self

    @property
    def n_workers(self) -> int:
        return max(1, len(self.client.scheduler_info(n_workers=-1).get("workers", {})))

    def __exit__(self, *exc):
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()
        self.client = self.cluster = None
        return False

    def map_unordered(self, fn, items, **kwargs):
        from distributed import as_completed
        futures = self.client.map(fn, list(items), pure=False, **kwargs)
        index = {f.key: i for i, f in enumerate(futures)}
        try:
            for fut in as_completed(futures):
                yield index[fut.key], fut.result()
        finally:
            for f in futures:
                f.cancel()

    def map(self, fn, items, **kwargs):
        futures = self.client.map(fn, list(items), pure=False, **kwargs)
        return self.client.gather(futures)


def make_executor(args):
    if args.serial:
        if args.scheduler:
            raise UsageError("--serial and --scheduler exclude each other")
        return SerialExecutor()
    return DaskExecutor(args.scheduler, args.workers)


def _bar(total, quiet, desc):
    from tqdm import tqdm
    return tqdm(total=total, unit="run", desc=desc, disable=quiet, file=sys.stderr, dynamic_ncols=True)


def execute(specs: list[RunSpec], executor, runs_dir: Path, timeout=None, keep_csv=False, quiet=False,
            desc="runs") -> list[dict]:
    """Rows of ``specs`` (in order): finished ones from their folders, the others run in parallel."""
    rows: list[dict | None] = [None] * len(specs)
    todo = []
    for i, s in enumerate(specs):
        f = runs_dir / s.key / "row.json"
        if f.is_file():
            try:
                r = json.loads(f.read_text())
                if r.get("run_id") == s.key:
                    r["cached"] = True
                    rows[i] = r
                    continue
            except (OSError, ValueError):
                pass
        todo.append(i)
    # identical specs in one design run once
    first: dict[str, int] = {}
    unique = [i for i in todo if first.setdefault(specs[i].key, i) == i]
    with _bar(len(specs), quiet, desc) as bar:
        bar.update(len(specs) - len(todo))
        for j, row in executor.map_unordered(run_spec, [asdict(specs[i]) for i in unique], runs_dir=str(runs_dir),
                                             timeout=timeout, keep_csv=keep_csv):
            rows[unique[j]] = row
            bar.update(1)
        for i in todo:
            if rows[i] is None:
                rows[i] = dict(rows[first[specs[i].key]], cached=True)
                bar.update(1)
    return rows


# --- parameters, designs -----------------------------------------------------------------------

@dataclass
class Dist:
    """One parameter's values: a fixed list (grid) or a distribution (random designs)."""

    name: str
    kind: str                                  # values, uniform, loguniform, normal, choice, seq
    args: tuple = ()
    integer: bool = False

    def grid(self) -> list:
        if self.kind != "values":
            raise UsageError(f"--param {self.name}: a grid needs values (a,b,c or lin:A:B:N or log:A:B:N), "
                             f"got a distribution '{self.kind}'")
        return list(self.args)

    def draw(self, u: float, i: int):
        """The value for the unit-interval coordinate u (sample number i for seq)."""
        k, a = self.kind, self.args
        if k == "uniform":
            v = a[0] + u * (a[1] - a[0])
        elif k == "loguniform":
            v = 10 ** (math.log10(a[0]) + u * (math.log10(a[1]) - math.log10(a[0])))
        elif k == "normal":
            from scipy.stats import norm
            v = float(norm.ppf(min(max(u, 1e-12), 1 - 1e-12), loc=a[0], scale=a[1]))
        elif k in ("choice", "values"):
            v = a[min(int(u * len(a)), len(a) - 1)]
        elif k == "seq":
            v = int(a[0]) + i
        else:  # pragma: no cover - parse_param refuses other kinds
            raise UsageError(f"--param {self.name}: unknown kind {k}")
        if self.integer and not isinstance(v, int):
            v = int(round(v))
        return v


ALIASES = {"@omega0_deg_s": "initial |omega_t| [deg/s]: scales the target's omega0_TN_T, keeping its direction",
           "@distance_m": "desired distance d [m]: sets controller.desired_distance_m and scales the chaser's "
                          "initial offset from the target (position and velocity) to it"}
_INTEGER_VARS = {"controller.seed", "controller.pointing_law", "controller.eps_r_dot_mode",
                 "controller.inaccuracy_mode", "target.coil_field_model", "target.gravity_gradient_on",
                 "target.earth_field_model"}


def _number(text: str, what: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise UsageError(f"{what}: '{text}' is not a number") from None
    if not math.isfinite(v):
        raise UsageError(f"{what}: must be finite, got {text}")
    return v


def _value(text: str, integer: bool):
    text = text.strip()
    if integer:
        try:
            return int(text)
        except ValueError:
            return text                        # let the SSP loader name the type error
    try:
        return float(text)
    except ValueError:
        return text


def parse_param(text: str) -> Dist:
    """``NAME=SPEC``: ``a,b,c`` | ``lin:A:B:N`` | ``log:A:B:N`` | ``uniform:A:B`` |
    ``loguniform:A:B`` | ``normal:MU:SD`` | ``choice:a,b,c`` | ``seq:START``."""
    name, eq, spec = text.partition("=")
    name, spec = name.strip(), spec.strip()
    what = f"--param {text}"
    if not eq or not spec or not name:
        raise UsageError(f"{what}: expected NAME=SPEC, e.g. controller.tau_m2=4,8,12 or controller.seed=seq:1")
    if not (name in ALIASES or ("." in name and not name.startswith("@"))):
        raise UsageError(f"{what}: NAME must be COMPONENT.VARIABLE or one of {', '.join(ALIASES)}")
    integer = name in _INTEGER_VARS
    kind, colon, rest = spec.partition(":")
    if not colon:
        return Dist(name, "values", tuple(_value(v, integer) for v in spec.split(",")), integer)
    kind = kind.strip()
    parts = rest.split(":")
    if kind in ("lin", "log"):
        if len(parts) != 3:
            raise UsageError(f"{what}: {kind}:A:B:N needs three numbers")
        a, b = _number(parts[0], what), _number(parts[1], what)
        n = _number(parts[2], what)
        if n < 1 or n != int(n):
            raise UsageError(f"{what}: N must be an integer >= 1, got {parts[2]}")
        n = int(n)
        if kind == "log":
            if not (a > 0 and b > 0):
                raise UsageError(f"{what}: log:A:B:N needs A, B > 0, got {a}, {b}")
            vals = [a] if n == 1 else [10 ** (math.log10(a) + k * (math.log10(b) - math.log10(a)) / (n - 1))
                                       for k in range(n)]
        else:
            vals = [a] if n == 1 else [a + k * (b - a) / (n - 1) for k in range(n)]
        vals = [float(f"{v:.12g}") for v in vals]
        return Dist(name, "values", tuple(int(round(v)) if integer else v for v in vals), integer)
    if kind in ("uniform", "loguniform", "normal"):
        if len(parts) != 2:
            raise UsageError(f"{what}: {kind}:A:B needs two numbers")
        a, b = _number(parts[0], what), _number(parts[1], what)
        if kind == "normal" and not b > 0:
            raise UsageError(f"{what}: normal:MU:SD needs SD > 0, got {b}")
        if kind != "normal" and not b > a:
            raise UsageError(f"{what}: {kind}:A:B needs B > A, got {a}, {b}")
        if kind == "loguniform" and not a > 0:
            raise UsageError(f"{what}: loguniform:A:B needs A > 0, got {a}")
        return Dist(name, kind, (a, b), integer)
    if kind == "choice":
        return Dist(name, "choice", tuple(_value(v, integer) for v in rest.split(",")), integer)
    if kind == "seq":
        start = _number(rest, what)
        if start != int(start):
            raise UsageError(f"{what}: seq:START needs an integer, got {rest}")
        return Dist(name, "seq", (int(start),), True)
    raise UsageError(f"{what}: unknown kind '{kind}' (lin, log, uniform, loguniform, normal, choice, seq "
                     "or a comma-separated list)")


def grid_design(dists: list[Dist]) -> list[dict]:
    return [dict(zip([d.name for d in dists], combo)) for combo in itertools.product(*[d.grid() for d in dists])]


def random_design(dists: list[Dist], n: int, seed: int, method: str) -> list[dict]:
    """n points: ``lhs`` (Latin hypercube), ``sobol`` (scrambled) or ``iid`` (independent draws)."""
    import numpy as np
    from scipy.stats import qmc
    k = len(dists)
    if method == "lhs":
        u = qmc.LatinHypercube(d=k, seed=seed).random(n)
    elif method == "sobol":
        u = qmc.Sobol(d=k, scramble=True, seed=seed).random(n)
    else:
        u = np.random.default_rng(seed).random((n, k))
    return [{d.name: d.draw(float(u[i, j]), i) for j, d in enumerate(dists)} for i in range(n)]


class Case:
    """The SSP of a sweep: parameter defaults, expansion of aliases, specs, stability gate."""

    def __init__(self, ssp: str, fixed: list[str]):
        from orchestrator.ssp import SSPError, apply_overrides, load
        p = Path(ssp)
        if not p.exists():
            raise UsageError(f"--ssp {ssp}: no such file or folder")
        self.ssp = str(p.resolve())
        self.fixed = list(fixed)
        try:
            self.structure = load(self.ssp)
            apply_overrides(self.structure, self.fixed)
        except SSPError as exc:
            raise UsageError(str(exc)) from None
        self.digest = _digest(p)
        self._apply, self._err = apply_overrides, SSPError
        self._scratch = None                    # a second copy for checking assignments

    def default(self, name: str):
        comp, _, var = name.partition(".")
        try:
            return self.structure.components[comp].parameters[var].value
        except KeyError:
            raise UsageError(f"{name}: the SSP {self.ssp} gives it no value") from None

    def expand(self, point: dict) -> list[tuple[str, str]]:
        """The run.py assignments of one design point (aliases expanded), after the fixed ones."""
        sets = []
        for name, v in point.items():
            if name == "@omega0_deg_s":
                w = [float(self.default(f"target.omega0_TN_T.{c}")) for c in "xyz"]
                norm = math.sqrt(sum(x * x for x in w))
                if norm == 0:
                    raise UsageError("@omega0_deg_s: the case's initial rate is zero (no direction to scale)")
                sets += [(f"target.omega0_TN_T.{c}", repr(x * math.radians(float(v)) / norm)) for c, x in zip("xyz", w)]
            elif name == "@distance_m":
                rt = [float(self.default(f"target.r0_TN_N.{c}")) for c in "xyz"]
                vt = [float(self.default(f"target.v0_TN_N.{c}")) for c in "xyz"]
                rc = [float(self.default(f"chaser.r0_CN_N.{c}")) for c in "xyz"]
                vc = [float(self.default(f"chaser.v0_CN_N.{c}")) for c in "xyz"]
                d0 = math.sqrt(sum((a - b) ** 2 for a, b in zip(rc, rt)))
                s = float(v) / d0
                sets.append(("controller.desired_distance_m", repr(float(v))))
                sets += [(f"chaser.r0_CN_N.{c}", repr(t + (a - t) * s)) for c, a, t in zip("xyz", rc, rt)]
                sets += [(f"chaser.v0_CN_N.{c}", repr(t + (a - t) * s)) for c, a, t in zip("xyz", vc, vt)]
            else:
                sets.append((name, v if isinstance(v, str) else repr(v)))
        return [tuple(a.split("=", 1)) for a in self.fixed] + sets

    def check(self, sets) -> None:
        """Names and types of the assignments (run.py's own check): UsageError if one is bad."""
        if self._scratch is None:
            from orchestrator.ssp import load
            self._scratch = load(self.ssp)
        try:
            self._apply(self._scratch, [f"{n}={v}" for n, v in sets])
        except self._err as exc:
            raise UsageError(str(exc)) from None

    def effective(self, sets) -> dict:
        """Controller tau_m, delay, law and the step after the assignments (for the gate)."""
        vals = {n: float(self.default(n)) for n in TAU_NAMES}
        vals["controller.delay_s"] = float(self.default("controller.delay_s"))
        for n, v in sets:
            if n in vals:
                try:
                    vals[n] = float(v)
                except ValueError:
                    pass
        vals["h"] = float(self.structure.step_size)
        return vals

    def spec(self, sets, stop_time, output_interval, fail_if=(), warn_if=()) -> RunSpec:
        return RunSpec(self.ssp, self.digest, canonical_sets(sets), stop_time, output_interval,
                       tuple(fail_if), tuple(warn_if))


def canonical_sets(sets) -> tuple[tuple[str, str], ...]:
    """The assignments as run.py applies them (the last one of a name wins), sorted by name: the
    same run has the same id whichever way a sweep spells it."""
    last = {}
    for n, v in sets:
        last[n] = str(v)
    return tuple(sorted(last.items()))


def _digest(p: Path) -> str:
    h = hashlib.sha256()
    files = [p] if p.is_file() else sorted(q for q in p.rglob("*") if q.is_file())
    for q in files:
        h.update(str(q.relative_to(p) if q != p else q.name).encode())
        with open(q, "rb") as f:
            for chunk in iter(lambda: f.read(1 << 20), b""):
                h.update(chunk)
    return h.hexdigest()


def spectral_radii(tau, h: float, delay: float) -> tuple[float, float]:
    """Spectral radii of the sampled distance loop (tau_m1, tau_m2) and linear/vector pointing loop
    (tau_m4, tau_m5) at step h and delay (``orchestrator.sampled``; < 1 stable)."""
    from orchestrator.sampled import loop_gains, spectral_radius
    g = loop_gains(tuple(float(t) for t in tau))
    out = []
    for loop in ("distance", "pointing"):
        k, c = g[loop]
        try:
            out.append(spectral_radius(k, c, h, delay))
        except (ValueError, ArithmeticError, OverflowError):
            out.append(float("inf"))
    return out[0], out[1]


def gate_radius(tau, h: float, delays) -> float:
    """The stability gate's value: the largest spectral radius of both loops over ``delays``."""
    return max(max(spectral_radii(tau, h, d)) for d in delays)


def _gate_delays(args, nominal: float) -> list[float]:
    if not args.gate_delays:
        return [nominal]
    out = [_number(v, "--gate-delays") for v in args.gate_delays.split(",")]
    if any(d < 0 for d in out):
        raise UsageError(f"--gate-delays must be >= 0 s, got {args.gate_delays}")
    return out


# --- constraints (eq 43) -----------------------------------------------------------------------

def constraint_exprs(args) -> list[tuple[str, str]]:
    """(name, run.py condition) of the eq 43 constraints that are switched on."""
    if args.no_constraints:
        return []
    out = []
    for name, val, expr in (("eps_r", args.max_eps_r, "abs(controller.eps_r) > {}"),
                            ("pointing_deg", args.max_pointing_deg, "controller.pointing_angle_deg > {}"),
                            ("eps_a_dot", args.max_eps_a_dot_deg_s, "controller.eps_a_dot_deg_s > {}"),
                            ("omega_c", args.max_omega_c_deg_s, "controller.omega_c_deg_s > {}")):
        if val is not None and math.isfinite(val):
            if not val > 0:
                raise UsageError(f"the eq 43 bound of {name} must be > 0, got {val}")
            out.append((name, expr.format(repr(float(val)))))
    return out


def objective(row: dict, horizon: float, kind: str = "dv_per_deg_s") -> float:
    """The optimiser's value of one run: the proxy if it ran to the horizon within the eq 43
    constraints, else a penalty that decreases with the time it held them (PENALTY (2 - t/T)),
    3 PENALTY for a run that errored."""
    if row.get("status") == "error":
        return 3 * PENALTY
    ok = row.get("status") == "ok" and row.get("constraints_ok", True)
    v = row.get(kind)
    if ok and v is not None and math.isfinite(v):
        return float(v)
    t = row.get("first_violation_s") or row.get("sim_time_s") or 0.0
    return PENALTY * (2.0 - min(float(t) / horizon, 1.0))


# --- tables and plots --------------------------------------------------------------------------

def write_table(rows: list[dict], params: list[str], out: Path) -> list[str]:
    """results.csv (and results.parquet with pyarrow) of ``rows``; returns the column names."""
    extra = sorted({k for r in rows for k in r} - set(params) - set(OUTCOMES) - {"index", "run_id"})
    cols = ["index", "run_id", *params, *OUTCOMES, *extra]
    out.mkdir(parents=True, exist_ok=True)
    tmp = out / "results.csv.tmp"
    with open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in cols})
    os.replace(tmp, out / "results.csv")
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        pass
    else:
        data = {c: [None if r.get(c) in (None, "") else r.get(c) for r in rows] for c in cols}
        for c, vals in data.items():       # mixed types (numbers and text) go as text
            kinds = {type(v) for v in vals if v is not None}
            if len(kinds - {int, float}) and len(kinds) > 1:
                data[c] = [None if v is None else str(v) for v in vals]
        pq.write_table(pa.table(data), out / "results.parquet")
    return cols


def read_table(path: Path) -> list[dict]:
    """Rows of a results.csv with numbers converted back."""
    def conv(v):
        if v == "":
            return None
        if v in ("True", "False"):
            return v == "True"
        try:
            f = float(v)
            return int(v) if v.lstrip("-").isdigit() else f
        except ValueError:
            return v
    with open(path, newline="") as f:
        return [{k: conv(v) for k, v in r.items()} for r in csv.DictReader(f)]


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _save(plt, fig, out: Path, name: str, title: str = "") -> Path:
    """Title, layout, ``out/name`` at 110 dpi, figure closed; the file's path."""
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(out / name, dpi=110)
    plt.close(fig)
    return out / name


def plot_vs_params(rows, params, out: Path, y="delta_v_m_s", name="dv_vs_params.png", title=""):
    """Outcome ``y`` against each varied numeric parameter (log axis when it spans > 10x)."""
    num = []
    for p in params:
        vals = [r.get(p) for r in rows if isinstance(r.get(p), (int, float))]
        if len(set(vals)) > 1:
            num.append(p)
    pts = [r for r in rows if isinstance(r.get(y), (int, float))]
    if not num or not pts:
        return None
    plt = _plt()
    from matplotlib.ticker import NullFormatter
    n = len(num)
    ncol = min(n, 3)
    fig, axes = plt.subplots((n + ncol - 1) // ncol, ncol, figsize=(4.2 * ncol, 3.4 * ((n + ncol - 1) // ncol)),
                             squeeze=False)
    for ax, p in zip(axes.flat, num):
        for ok, style in ((True, dict(c="tab:blue", label="ran to the end within eq 43")),
                          (False, dict(c="tab:red", marker="x", label="stopped: lost control or broke eq 43"))):
            sel = [r for r in pts if isinstance(r.get(p), (int, float))
                   and (r.get("status") == "ok" and r.get("constraints_ok", True) is not False) == ok]
            if sel:
                ax.scatter([r[p] for r in sel], [r[y] for r in sel], s=14, alpha=0.75, **style)
        vals = [r[p] for r in pts if isinstance(r.get(p), (int, float))]
        if min(vals) > 0 and max(vals) / min(vals) > 10:
            ax.set_xscale("log")
            ax.xaxis.set_minor_formatter(NullFormatter())
        yv = [r[y] for r in pts if r[y] is not None and r[y] > 0]
        if yv and len(yv) == len(pts) and max(yv) / min(yv) > 100:
            ax.set_yscale("log")
            ax.yaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel(p.replace("controller.", ""))
        ax.set_ylabel(y)
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=7)
    return _save(plt, fig, out, name, title)


def plot_histograms(rows, out: Path, keys=("delta_v_m_s", "dv_per_deg_s", "omega_final_deg_s", "max_abs_eps_r"),
                    name="histograms.png", title="", groups: dict | None = None):
    """Histograms of the outcomes of the runs that ran to the end; ``groups`` ({label: rows})
    draws several sweeps side by side, one row of panels each, on the same x axes."""
    import numpy as np
    from matplotlib.ticker import MaxNLocator
    groups = groups or {"": rows}
    oks = {g: [r for r in rs if r.get("status") == "ok"] for g, rs in groups.items()}
    keys = [k for k in keys if any(isinstance(r.get(k), (int, float)) for ok in oks.values() for r in ok)]
    if not keys:
        return None
    plt = _plt()
    fig, axes = plt.subplots(len(oks), len(keys), figsize=(3.9 * len(keys), 2.9 * len(oks)), squeeze=False,
                             sharex="col")
    for row_axes, (g, ok) in zip(axes, oks.items()):
        for ax, k in zip(row_axes, keys):
            v = np.array([r[k] for r in ok if isinstance(r.get(k), (int, float))], float)
            if len(v):
                ax.hist(v, bins=max(5, min(30, len(v) // 3)), color="tab:blue", alpha=0.8)
                sd = v.std(ddof=1) if len(v) > 1 else 0.0
                ax.set_title(f"{g + ': ' if g else ''}mean {v.mean():.5g}, sd {sd:.2g}\n"
                             f"min {v.min():.5g}, max {v.max():.5g} (n={len(v)})", fontsize=8)
            ax.xaxis.set_major_locator(MaxNLocator(4))
            ax.ticklabel_format(axis="x", useOffset=False)
            ax.grid(alpha=0.3)
        for ax, k in zip(axes[-1], keys):
            ax.set_xlabel(k)
    return _save(plt, fig, out, name, title)


def plot_rank(table, horizons, kind, stats, out: Path, name="proxy_vs_long.png"):
    """Proxy at each horizon against the long-run Delta-V, one panel per horizon."""
    plt = _plt()
    fig, axes = plt.subplots(1, len(horizons), figsize=(4.2 * len(horizons), 3.6), squeeze=False)
    for ax, hz in zip(axes.flat, horizons):
        pts = [(r.get(f"{kind}@{hz:g}"), r.get("delta_v_m_s@long")) for r in table
               if isinstance(r.get(f"{kind}@{hz:g}"), float) and isinstance(r.get("delta_v_m_s@long"), float)]
        ax.scatter([p[0] for p in pts], [p[1] for p in pts], s=22)
        ax.set_xlabel(f"{kind} over {hz:g} s")
        ax.set_ylabel("Delta-V of the long run [m/s]")
        st = stats.get(f"{kind}@{hz:g}", {})
        ax.set_title(f"Spearman {st.get('spearman', float('nan')):.3f} (n = {len(pts)})", fontsize=9)
        ax.grid(alpha=0.3)
    return _save(plt, fig, out, name)


def plot_convergence(rows, out: Path, name="convergence.png"):
    vals = [r.get("objective") for r in rows if isinstance(r.get("objective"), (int, float))]
    if not vals:
        return None
    plt = _plt()
    best = list(itertools.accumulate(vals, min))
    fig, ax = plt.subplots(figsize=(6, 3.4))
    ax.scatter(range(len(vals)), vals, s=8, alpha=0.5, label="evaluation")
    ax.plot(best, c="k", label="best so far")
    ax.set_yscale("log")
    ax.set_xlabel("evaluation (simulated candidates, in order)")
    ax.set_ylabel("objective")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return _save(plt, fig, out, name)


# --- commands ----------------------------------------------------------------------------------

def _finish_rows(rows, points, params):
    for i, (r, p) in enumerate(zip(rows, points)):
        r["index"] = i
        for k in params:
            r[k] = p.get(k)
    return rows


def _design_rows(case: Case, points: list[dict], params: list[str], args, executor) -> list[dict]:
    """Run a design (a list of parameter points) and return its rows in design order."""
    cons = constraint_exprs(args)
    specs, gated, radii = [], {}, []
    for i, p in enumerate(points):
        sets = case.expand(p)
        case.check(sets)
        e = case.effective(sets)
        tau = [e[n] for n in TAU_NAMES]
        rd, rp = spectral_radii(tau, e["h"], e["controller.delay_s"])
        radii.append((rd, rp))
        if args.gate and gate_radius(tau, e["h"], _gate_delays(args, e["controller.delay_s"])) > args.rho_max:
            gated[i] = True
        specs.append(case.spec(sets, args.stop_time, args.output_interval, warn_if=[c for _, c in cons]))
    run_idx = [i for i in range(len(points)) if i not in gated]
    with executor as ex:
        ran = execute([specs[i] for i in run_idx], ex, Path(args.runs_dir), args.timeout, args.keep_csv,
                      args.quiet, desc=args.command)
    rows: list[dict] = [{} for _ in points]
    for i, r in zip(run_idx, ran):
        rows[i] = r
    for i in gated:
        rows[i] = {"run_id": specs[i].key, "status": "gated",
                   "stop_reason": f"not run: a sampled loop's spectral radius > {args.rho_max} (stability gate)"}
    for r, (rd, rp) in zip(rows, radii):
        r["rho_distance"], r["rho_pointing"] = rd, rp
    return _finish_rows(rows, points, params)


def _report(rows, out: Path, args, extra=None) -> None:
    counts = {}
    for r in rows:
        counts[r.get("status")] = counts.get(r.get("status"), 0) + 1
    cached = sum(1 for r in rows if r.get("cached"))
    text = ", ".join(f"{v} {k}" for k, v in sorted(counts.items(), key=lambda kv: str(kv[0])))
    print(f"{len(rows)} runs ({text}; {cached} already finished) -> {out / 'results.csv'}")
    if extra:
        print(extra)


def _save_meta(out: Path, args, **more):
    meta = {k: v for k, v in vars(args).items() if k != "func"}
    meta.update(more)
    meta["argv"] = sys.argv
    try:                                   # which build the runs used (FMUs are built from the tree)
        meta["git_head"] = subprocess.run(["git", "rev-parse", "HEAD"], cwd=REPO, capture_output=True,
                                          text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        pass
    (out / "sweep.json").write_text(json.dumps(meta, indent=1, default=str) + "\n")


def cmd_design(args) -> int:
    case = Case(args.ssp, args.set)
    dists = [parse_param(t) for t in args.param]
    if not dists:
        raise UsageError(f"{args.command}: give at least one --param NAME=SPEC")
    names = [d.name for d in dists]
    if len(set(names)) != len(names):
        raise UsageError(f"--param: {sorted(n for n in names if names.count(n) > 1)[0]} given twice")
    if args.command == "grid":
        points = grid_design(dists)
    else:
        if args.n is None or args.n < 1:
            raise UsageError(f"{args.command}: --n must be an integer >= 1, got {args.n}")
        method = args.design or ("iid" if args.command == "montecarlo" else "lhs")
        points = random_design(dists, args.n, args.seed, method)
    out = Path(args.out or REPO / "results" / "sweeps" / args.command)
    out.mkdir(parents=True, exist_ok=True)
    rows = _design_rows(case, points, names, args, make_executor(args))
    write_table(rows, names, out)
    _save_meta(out, args)
    if not args.no_plots:
        plot_vs_params(rows, names, out, title=f"{Path(args.ssp).name}: {args.command}, stop {args.stop_time} s")
        if args.command == "montecarlo":
            plot_histograms(rows, out, title=f"{Path(args.ssp).name}: Monte-Carlo, n={len(rows)}")
    _report(rows, out, args, _spread(rows) if args.command == "montecarlo" else None)
    return 0


def _spread(rows, key="delta_v_m_s") -> str:
    import numpy as np
    v = np.array([r[key] for r in rows if r.get("status") == "ok" and isinstance(r.get(key), (int, float))])
    if len(v) < 2:
        return f"{key}: fewer than 2 finished runs"
    return (f"{key}: mean {v.mean():.6g}, sd {v.std(ddof=1):.4g} ({100 * v.std(ddof=1) / v.mean():.3g} %), "
            f"min {v.min():.6g}, max {v.max():.6g}, 5-95 % {np.percentile(v, 5):.6g} .. {np.percentile(v, 95):.6g} "
            f"(n = {len(v)})")


class _Evaluate:
    """The optimiser's objective on a worker: log10(tau) -> simulated proxy (picklable)."""

    def __init__(self, base: RunSpec, free: list[int], fixed: dict, horizon: float, kind: str, runs_dir: str,
                 timeout, keep_csv):
        self.base, self.free, self.fixed = base, free, fixed
        self.horizon, self.kind, self.runs_dir = horizon, kind, runs_dir
        self.timeout, self.keep_csv = timeout, keep_csv

    def tau(self, x) -> list[float]:
        tau = dict(self.fixed)
        for i, xi in zip(self.free, x):
            tau[i] = float(f"{10 ** float(xi):.5g}")
        return [tau[i] for i in range(5)]

    def spec(self, x) -> RunSpec:
        tau = self.tau(x)
        sets = [s for s in self.base.sets if s[0] not in TAU_NAMES] + [(n, repr(t)) for n, t in zip(TAU_NAMES, tau)]
        return RunSpec(self.base.ssp, self.base.ssp_digest, canonical_sets(sets), self.base.stop_time,
                       self.base.output_interval, self.base.fail_if, self.base.warn_if, self.base.repo)

    def __call__(self, x) -> float:
        row = run_spec(self.spec(x), self.runs_dir, self.timeout, self.keep_csv)
        return objective(row, self.horizon, self.kind)


class _Mapper:
    """``workers=`` of differential_evolution: evaluates a generation on the executor, in order.

    scipy hands over its ``_FunctionWrapper`` around our objective; the wrapper pickles by
    reference to our module, so the map sends the objective itself (``evaluate``, the same
    function: the optimiser passes no extra ``args``)."""

    def __init__(self, executor, bar, evaluate):
        self.executor, self.bar, self.evaluate, self.evaluated = executor, bar, evaluate, []

    def __call__(self, func, iterable):
        if getattr(func, "f", func) is not self.evaluate:
            raise RuntimeError("differential_evolution called the map with an unexpected function")
        xs = [list(map(float, x)) for x in iterable]
        res: list = [None] * len(xs)
        for i, v in self.executor.map_unordered(self.evaluate, xs):
            res[i] = v
            self.bar.update(1)
        self.evaluated += xs
        return res


def cmd_optimise(args) -> int:
    import numpy as np
    from scipy.optimize import NonlinearConstraint, differential_evolution
    case = Case(args.ssp, args.set)
    lo, hi = _bounds(args.bounds)
    fixed = {}
    for t in args.fix:
        name, eq, v = t.partition("=")
        name = name.strip().replace("controller.", "")
        if not eq or name not in [n.split(".")[1] for n in TAU_NAMES]:
            raise UsageError(f"--fix {t}: expected tau_mI=VALUE with I in 1..5")
        fixed[int(name[-1]) - 1] = _number(v, f"--fix {t}")
    free = [i for i in range(5) if i not in fixed]
    if not free:
        raise UsageError("--fix: all five tau_m are fixed; nothing to optimise")
    x0 = [float(v) for v in args.x0.split(",")] if args.x0 else list(BASELINE_TAU)
    if len(x0) != 5 or not all(v > 0 for v in x0):
        raise UsageError(f"--x0 needs five positive times, got {args.x0}")
    horizon = args.stop_time if args.stop_time is not None else 20000.0
    cons = constraint_exprs(args)
    sets0 = case.expand({})
    case.check(sets0 + [(n, "1.0") for n in TAU_NAMES])
    e = case.effective(sets0)
    h, delay = e["h"], e["controller.delay_s"]
    base = case.spec(sets0, horizon, args.output_interval, fail_if=[c for _, c in cons])
    out = Path(args.out or REPO / "results" / "sweeps" / "optimise")
    out.mkdir(parents=True, exist_ok=True)
    ev = _Evaluate(base, free, fixed, horizon, args.objective, str(Path(args.runs_dir)), args.timeout, args.keep_csv)
    gate_calls = []

    delays = _gate_delays(args, delay)

    def gate(x):
        rho = gate_radius(ev.tau(x), h, delays)
        gate_calls.append(rho)
        return rho

    bounds = [(math.log10(lo), math.log10(hi))] * len(free)
    x0_log = np.clip([math.log10(x0[i]) for i in free], bounds[0][0], bounds[0][1])
    init = feasible_population(args.popsize * len(free), free, fixed, bounds[0], h, delays, args.rho_max,
                               args.seed, x0_log)
    history = []

    def callback(intermediate_result):
        history.append((len(mapper.evaluated), float(intermediate_result.fun)))
        if not args.quiet:
            bar.set_postfix_str(f"best {intermediate_result.fun:.5g}")

    with make_executor(args) as ex, _bar(None, args.quiet, "optimise") as bar:
        mapper = _Mapper(ex, bar, ev)
        res = differential_evolution(ev, bounds, args=(), strategy="best1bin", maxiter=args.maxiter,
                                     popsize=args.popsize, tol=args.tol, mutation=(0.5, 1.0),
                                     recombination=0.7, rng=args.seed, polish=False, init=init,
                                     workers=mapper, updating="deferred", callback=callback,
                                     constraints=(NonlinearConstraint(gate, -np.inf, args.rho_max),))
        # the rows of every simulated candidate, in evaluation order, from their folders
        specs = [ev.spec(x) for x in mapper.evaluated]
        rows = execute(specs, SerialExecutor(), Path(args.runs_dir), quiet=True)
    params = list(TAU_NAMES)
    for i, (r, x) in enumerate(zip(rows, mapper.evaluated)):
        r["index"] = i
        for n, t in zip(TAU_NAMES, ev.tau(x)):
            r[n] = t
        r["objective"] = objective(r, horizon, args.objective)
        r["rho_distance"], r["rho_pointing"] = spectral_radii(ev.tau(x), h, delay)
    write_table(rows, params, out)
    best_tau = ev.tau(res.x)
    best_row = next((r for r, x in zip(rows, mapper.evaluated) if ev.tau(x) == best_tau), {})
    base_spec = ev.spec([math.log10(x0[i]) for i in free])
    base_row = execute([base_spec], SerialExecutor(), Path(args.runs_dir), quiet=True)[0]  # (usually cached)
    summary = {"best_tau_m": best_tau, "best_objective": float(res.fun), "objective": args.objective,
               "horizon_s": horizon, "constraints": dict(cons), "rho_max": args.rho_max, "gate_delays_s": delays,
               "best_row": best_row, "x0_tau_m": x0, "x0_objective": objective(base_row, horizon, args.objective),
               "x0_row": base_row, "simulated": len(rows), "gate_evaluations": len(gate_calls),
               "gated_out": sum(1 for r in gate_calls if r > args.rho_max), "generations": res.nit,
               "message": str(res.message), "history": history}
    (out / "best.json").write_text(json.dumps(summary, indent=1, default=str) + "\n")
    _save_meta(out, args)
    if not args.no_plots:
        feasible = [r for r in rows if r["objective"] < PENALTY]
        plot_vs_params(feasible or rows, params, out, y="objective", name="objective_vs_tau.png",
                       title=f"{args.objective} over {horizon:g} s (feasible candidates)")
        plot_vs_params(rows, params, out, y="delta_v_m_s", name="dv_vs_tau.png",
                       title=f"Delta-V (eq 42) over {horizon:g} s, every simulated candidate")
        plot_convergence(rows, out)
    _report(rows, out, args,
            f"best tau_m = {', '.join(f'{t:.5g}' for t in best_tau)} s: {args.objective} = {res.fun:.6g} "
            f"(x0 {', '.join(f'{t:g}' for t in x0)}: {summary['x0_objective']:.6g}); "
            f"{len(rows)} simulated, {summary['gated_out']} of {len(gate_calls)} gate checks refused, "
            f"{res.nit} generations -> {out / 'best.json'}")
    return 0


def feasible_population(size: int, free, fixed, bound, h, delays, rho_max, seed, x0=None):
    """An initial population in log10(tau) that passes the stability gate.

    The gate factorises: the distance loop depends on (tau_m1, tau_m2), the pointing loop on
    (tau_m4, tau_m5), tau_m3 on neither.  Each pair is drawn uniformly in the log box and kept when
    its loop's spectral radius is <= rho_max (rejection sampling; about 5 % of each square passes
    at h = 1 s, delay 2 s), at every delay of ``delays``; the first member is ``x0``.
    """
    import numpy as np
    rng = np.random.default_rng(seed)
    lo, hi = bound
    fix_log = {i: math.log10(v) for i, v in fixed.items()}
    pop = np.empty((size, 5))
    for col in range(5):
        pop[:, col] = rng.uniform(lo, hi, size) if col not in fix_log else fix_log[col]
    for a, b in ((0, 1), (3, 4)):
        for row in range(size):
            for _ in range(100000):
                ta, tb = (10 ** pop[row, a], 10 ** pop[row, b])
                if all(spectral_radii((ta, tb, 1.0, ta, tb), h, d)[0] <= rho_max for d in delays):
                    break
                for c in (a, b):
                    if c not in fix_log:
                        pop[row, c] = rng.uniform(lo, hi)
                if a in fix_log and b in fix_log:
                    break
    pop = pop[:, list(free)]
    if x0 is not None:
        pop[0] = x0
    return pop


def _bounds(text):
    parts = text.split(":")
    if len(parts) != 2:
        raise UsageError(f"--bounds {text}: expected LO:HI, e.g. 1e-4:5000")
    lo, hi = _number(parts[0], "--bounds"), _number(parts[1], "--bounds")
    if not (0 < lo < hi):
        raise UsageError(f"--bounds needs 0 < LO < HI, got {text}")
    return lo, hi


def cmd_rank(args) -> int:
    """Proxy versus long runs: Spearman rank correlation over a handful of candidates."""
    import numpy as np
    from scipy.stats import spearmanr
    case = Case(args.ssp, args.set)
    cands = [tuple(float(v) for v in c.split(",")) for c in args.include]
    for c, t in zip(cands, args.include):
        if len(c) != 5 or not all(v > 0 for v in c):
            raise UsageError(f"--include {t}: needs five positive times")
    if args.from_table:
        p = Path(args.from_table)
        if not p.is_file():
            raise UsageError(f"--from {p}: no such file")
        table = [r for r in read_table(p) if all(isinstance(r.get(n), (int, float)) for n in TAU_NAMES)]
        ok = sorted((r for r in table if r.get("status") == "ok" and r.get("constraints_ok") is not False
                     and isinstance(r.get(args.objective), (int, float))), key=lambda r: r[args.objective])
        seen = set()
        ok = [r for r in ok if not (tuple(r[n] for n in TAU_NAMES) in seen or seen.add(tuple(r[n] for n in TAU_NAMES)))]
        if ok and args.n > 0:
            picks = sorted({round(k * (len(ok) - 1) / max(args.n - 1, 1)) for k in range(args.n)})
            cands += [tuple(float(ok[k][n]) for n in TAU_NAMES) for k in picks]
    cands = list(dict.fromkeys(cands))
    if len(cands) < 3:
        raise UsageError("rank: needs at least 3 candidates (--include T1,..,T5 and/or --from TABLE --n N)")
    horizons = [_number(v, "--horizons") for v in args.horizons.split(",")]
    cons = constraint_exprs(args)
    specs, meta = [], []
    for c in cands:
        sets = case.expand({}) + [(n, repr(t)) for n, t in zip(TAU_NAMES, c)]
        case.check(sets)
        for hz in horizons:
            specs.append(case.spec(sets, hz, args.output_interval, warn_if=[x for _, x in cons]))
            meta.append((c, hz))
        specs.append(case.spec(sets, args.long_stop_time, args.long_output_interval, warn_if=[x for _, x in cons]))
        meta.append((c, "long"))
    with make_executor(args) as ex:
        rows = execute(specs, ex, Path(args.runs_dir), args.timeout, args.keep_csv, args.quiet, desc="rank")
    table = []
    for c in cands:
        rec = {n: t for n, t in zip(TAU_NAMES, c)}
        for (cc, hz), r in zip(meta, rows):
            if cc != c:
                continue
            tag = "long" if hz == "long" else f"{hz:g}"
            for k in ("delta_v_m_s", "dv_per_deg_s", "status", "stop_reason", "time_to_threshold_s",
                      "sim_time_s", "constraints_ok", "omega_final_deg_s", "delta_v_combined_m_s"):
                rec[f"{k}@{tag}"] = r.get(k)
        table.append(rec)
    out = Path(args.out or REPO / "results" / "sweeps" / "rank")
    out.mkdir(parents=True, exist_ok=True)

    def full_value(rec):                       # a long run that did not reach the goal ranks last
        v = rec.get("delta_v_m_s@long")
        return v if rec.get("status@long") == "ok" and rec.get("time_to_threshold_s@long") else math.inf

    truth = np.array([full_value(r) for r in table])
    stats = {}
    lines = ["| proxy | horizon [s] | Spearman rho | p-value |", "|---|---:|---:|---:|"]
    for hz in horizons:
        for k in ("delta_v_m_s", "dv_per_deg_s"):
            v = np.array([r.get(f"{k}@{hz:g}") if isinstance(r.get(f"{k}@{hz:g}"), (int, float))
                          and r.get(f"status@{hz:g}") == "ok" else math.inf for r in table], float)
            rho, pval = spearmanr(v, truth)
            stats[f"{k}@{hz:g}"] = {"spearman": float(rho), "p": float(pval)}
            lines.append(f"| {k} | {hz:g} | {rho:.3f} | {pval:.2g} |")
    with open(out / "rank.csv", "w", newline="") as f:
        cols = list(dict.fromkeys(k for r in table for k in r))
        w = csv.DictWriter(f, fieldnames=cols)
        w.writeheader()
        w.writerows(table)
    (out / "rank.json").write_text(json.dumps({"candidates": table, "spearman": stats, "horizons": horizons,
                                               "long_stop_time": args.long_stop_time}, indent=1, default=str) + "\n")
    cand_lines = ["| tau_m1..5 [s] | " + " | ".join(f"{args.objective} @ {hz:g} s" for hz in horizons)
                  + " | long run | Delta-V long [m/s] | time to goal [s] |",
                  "|---|" + "---:|" * len(horizons) + "---|---:|---:|"]

    def cell(v, fmt=".5g"):
        return format(v, fmt) if isinstance(v, (int, float)) and not isinstance(v, bool) else str(v)

    for r in table:
        cells = [cell(r.get(f"{args.objective}@{hz:g}")) if r.get(f"status@{hz:g}") == "ok"
                 else str(r.get(f"status@{hz:g}")) for hz in horizons]
        cand_lines.append(f"| {', '.join(f'{r[n]:g}' for n in TAU_NAMES)} | " + " | ".join(cells)
                          + f" | {r.get('stop_reason@long')} | {cell(r.get('delta_v_m_s@long'), '.4g')} | "
                          f"{cell(r.get('time_to_threshold_s@long'), '.0f')} |")
    if not args.no_plots:
        plot_rank(table, horizons, args.objective, stats, out)
    _save_meta(out, args)
    print("\n".join(cand_lines))
    print()
    print("\n".join(lines))
    print(f"-> {out / 'rank.json'}")
    return 0


def cmd_plot(args) -> int:
    """Redraw the plots of a finished sweep from its results.csv (no run); several tables:
    their histograms side by side."""
    if len(args.table) > 1:
        groups = {}
        for t in args.table:
            if not Path(t).is_file():
                raise UsageError(f"plot: {t}: no such file")
            groups[Path(t).parent.name] = read_table(Path(t))
        out = Path(args.out or Path(args.table[0]).parent)
        out.mkdir(parents=True, exist_ok=True)
        print(plot_histograms([], out, keys=tuple(args.keys.split(",")), title=args.title, groups=groups,
                              name="histograms_compared.png"))
        return 0
    table = Path(args.table[0])
    if not table.is_file():
        raise UsageError(f"plot: {table}: no such file")
    rows = read_table(table)
    with open(table, newline="") as f:
        header = next(csv.reader(f), [])
    if "status" not in header or "run_id" not in header:
        raise UsageError(f"plot: {table} is not a sweep table (no run_id/status columns)")
    params = header[header.index("run_id") + 1:header.index("status")]
    out = Path(args.out or table.parent)
    out.mkdir(parents=True, exist_ok=True)
    made = [plot_vs_params(rows, params, out, y=args.y, name=f"{args.y}_vs_params.png", title=args.title)]
    if args.histograms:
        made.append(plot_histograms(rows, out, title=args.title))
    if any(isinstance(r.get("objective"), (int, float)) for r in rows):
        made.append(plot_convergence(rows, out))
        feasible = [r for r in rows if isinstance(r.get("objective"), (int, float)) and r["objective"] < PENALTY]
        made.append(plot_vs_params(feasible, params, out, y="objective", name="objective_vs_params.png",
                                   title=args.title))
    for m in made:
        if m is not None:
            print(m)
    return 0


def cmd_report(args) -> int:
    """report.html of a finished sweep (orchestrator/report_html.py) from its results.csv and
    sweep.json, with links to the runs' own report.html."""
    from orchestrator.report_html import write_sweep_report
    out = Path(args.dir)
    table = out / "results.csv"
    if not table.is_file():
        raise UsageError(f"report: {table}: no such file (DIR must be the --out folder of a sweep)")
    with open(table, newline="") as f:
        header = next(csv.reader(f), [])
    if "status" not in header or "run_id" not in header:
        raise UsageError(f"report: {table} is not a sweep table (no run_id/status columns)")
    params = header[header.index("run_id") + 1:header.index("status")]
    meta = {}
    if (out / "sweep.json").is_file():
        try:
            meta = json.loads((out / "sweep.json").read_text())
        except ValueError as exc:
            raise UsageError(f"report: {out / 'sweep.json'}: not JSON: {exc}") from None
    runs_dir = Path(args.runs_dir or meta.get("runs_dir") or REPO / "results" / "sweeps" / "runs")
    print(write_sweep_report(out, read_table(table), params, meta, runs_dir))
    return 0


# --- command line ------------------------------------------------------------------------------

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

    p = _Parser(prog="sweep.py", description="\n\n".join(__doc__.split("\n\n")[:3]),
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


if __name__ == "__main__":
    from orchestrator import sweep as _module    # the functions shipped to the workers live there
    sys.exit(_module.main())
