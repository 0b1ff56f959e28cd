"""One run: its spec (the hash is the run id), run.py as a subprocess, the table row of its outcome."""
from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from .base import REPO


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
    until: tuple[str, ...] = ()                #: run.py --until goals (hashed only when given)
    no_case_conditions: bool = False           #: run.py --no-case-conditions (hashed only when set)

    @property
    def key(self) -> str:
        d = asdict(self)
        d.pop("repo")
        d.pop("ssp")                           # the content digest identifies the system
        for k, default in (("until", ()), ("no_case_conditions", False)):
            if not d[k] or d[k] == default:    # unset: the run ids of before these fields
                d.pop(k)
        return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()[:16]

    @classmethod
    def from_plain(cls, d: dict) -> "RunSpec":
        d = dict(d)
        d["sets"] = tuple(tuple(x) for x in d["sets"])
        d["fail_if"], d["warn_if"] = tuple(d.get("fail_if", ())), tuple(d.get("warn_if", ()))
        d["until"] = tuple(d.get("until", ()))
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
        if self.no_case_conditions:
            cmd += ["--no-case-conditions"]
        for e in self.until:
            cmd += ["--until", e]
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
    """Maxima of |value| over the recorded rows of results.csv (``orchestrator.results_csv``, the
    one reader of a run's table) and the initial |omega_t|; a column the run did not record is left out."""
    import numpy as np

    from orchestrator.results_csv import read_columns, read_header
    if not csv_path.is_file():
        return {}
    header = read_header(csv_path)
    present = {k: c for k, c in _TRACE.items() if c in header}
    if not present:
        return {}
    try:
        cols = read_columns(csv_path, list(present.values()))
    except ValueError:                      # a cell that is not a number: no metrics
        return {}
    out = {}
    names = {"eps_r": "max_abs_eps_r", "eps_theta": "max_abs_eps_theta", "pointing": "max_pointing_deg",
             "omega_c": "max_omega_c_deg_s", "eps_a_dot": "max_eps_a_dot_deg_s"}
    for k, n in names.items():
        if k in present:
            v = abs(cols[present[k]])
            v = v[np.isfinite(v)]
            out[n] = float(v.max()) if len(v) else None
    if "omega_t" in present and len(cols[present["omega_t"]]):
        out["omega0_deg_s"] = float(cols[present["omega_t"]][0])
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


def canonical_sets(sets) -> tuple[tuple[str, str], ...]:
    """The assignments as run.py applies them (the last one of a name wins), sorted by name: the
    same run has the same id whichever way a sweep spells it."""
    last = {}
    for n, v in sets:
        last[n] = str(v)
    return tuple(sorted(last.items()))
