#!/usr/bin/env python3
"""Validation report: ``python orchestrator/validate.py`` writes docs/validation.md and figures.

One table (quantity, paper value, ours, relative difference, tolerance, status, explanation) over
every number of the two seed papers the project can compute, plus the comparisons of the 3D
co-simulation with the 2D linear (orchestrator/linear2d.py) and nonlinear
(orchestrator/nonlinear2d.py) models and the sampled-data verdicts (orchestrator/sampled.py).
The verdicts are checked against real co-simulations of temporary variants of the ``ariane4`` and
``sphere2d`` cases over a grid of (h, tau, tau_m1..tau_m5) (``GRID``, ``stability_grid``), and the
sphere2d case is run perturbed about its equilibrium (1 cm along the line of sight, 0.5 mrad in
pointing) to fit the frequencies and damping of eps_r and eps_theta (``perturbation_runs``).
Paper values are typed from the papers here; our values are always computed (or read from
``results/<case>/summary.json`` for the long case runs, "not run" when absent;
``--run-full-cases`` runs them first: ariane4, ariane4_paper, ariane5, ariane5_paper, and the Envisat
study ``tools/envisat_report.py --run`` (envisat and the five sec. 3.4 cases),
about 15 minutes, most of it ariane5's 119 days).  Beside the paper's value each row has the like-for-like value (the paper's
law, gains, inputs and reading) and ours where our configuration differs; the status judges the
like-for-like value.  The rows go to the study file docs/data/validation.json (the numbers
contract of docs) and docs/validation.md is rendered from that file alone.

Status: ``pass`` (reproduced like for like within the stated tolerance), ``fail`` (not
reproduced; the explanation says why with the evidence), ``trend`` (the paper gives a figure, not a
number: the qualitative claim is checked), ``consistent``/``inconsistent`` (check rows: no
published number), ``info``, ``not run``.

The parts live in orchestrator/validation/: ``rows`` (paper numbers, the sphere2d co-simulation
against the 2D models, the case runs, Envisat), ``grid`` (stability grid and perturbation runs),
``figures`` and ``report`` (the Markdown writer); this module runs them (:func:`build`) and is the
command line.
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    __package__ = "orchestrator"

from orchestrator.results_csv import read_columns  # noqa: E402
from orchestrator.validation.figures import figures  # noqa: E402
from orchestrator.validation.grid import (GRID, GRID_DISPLACEMENT_M, GRID_ROTATION_RAD,  # noqa: E402
                                          FIT_TOL_S_THETA, FIT_TOL_W_THETA, GRID_TEST, GridPoint,
                                          Variant, _grid_behaviour, case_parameters, envelope_ratio,
                                          grid_point, make_variant, perturbation_runs, rows_grid,
                                          rows_perturbation, run_ssp, stability_grid)
from orchestrator.validation.report import report_md  # noqa: E402
from orchestrator.validation.rows import (DAY, FIT_TOL_S, FIT_TOL_W, ROOT, Row,  # noqa: E402
                                          fit_damped_mode, rows_cases, rows_cosim, rows_envisat,
                                          rows_static)

__all__ = ["Row", "rows_static", "rows_cosim", "rows_cases", "build", "main", "GridPoint", "GRID",
           "GRID_TEST", "make_variant", "run_ssp", "read_columns", "envelope_ratio", "grid_point",
           "stability_grid", "rows_grid", "perturbation_runs", "rows_perturbation", "fit_damped_mode",
           "rows_envisat", "figures", "report_md", "DAY", "ROOT", "GRID_DISPLACEMENT_M",
           "GRID_ROTATION_RAD", "FIT_TOL_W", "FIT_TOL_S", "FIT_TOL_W_THETA", "FIT_TOL_S_THETA",
           "Variant", "case_parameters", "_grid_behaviour"]   # the last: for tests/test_stability_grid.py


#: The full case runs behind the case rows (results/<case>/), in the order --run-full-cases runs them;
#: then the Envisat study (tools/envisat_report.py --run: the 20-day run and the five sec. 3.4 cases)
FULL_CASES = ("ariane4_paper", "ariane5_paper", "ariane4", "ariane5")


def run_full_cases(cases=FULL_CASES, envisat=True) -> None:
    """Run each case to its stop condition into results/<case>/ (run.py, progress bar on stderr),
    then the Envisat study (tools/envisat_report.py --run --data docs/data/envisat_run.json, which
    rewrites docs/envisat/envisat.json and its maps): the Envisat rows read both."""
    from orchestrator import run as run_mod
    for k, case in enumerate(cases, 1):
        ssp = ROOT / "ssp" / f"{case}.ssp"
        if not ssp.is_file():
            raise SystemExit(f"validate.py: {ssp} is missing: run make ssp first")
        print(f"[{k}/{len(cases)}] {case}: python orchestrator/run.py ssp/{case}.ssp", file=sys.stderr, flush=True)
        rc = run_mod.main([str(ssp), "--no-plots", "--no-report", "--output-dir", str(ROOT / "results" / case)])
        if rc not in (0, 3):           # 3: a failure condition ended the run (the _paper cases do)
            raise SystemExit(f"validate.py: the {case} run ended with exit status {rc}")
    if envisat:
        print("[envisat] python tools/envisat_report.py --run --data docs/data/envisat_run.json",
              file=sys.stderr, flush=True)
        sys.path.insert(0, str(ROOT / "tools"))
        import envisat_report
        rc = envisat_report.main(["--run", "--data", str(ROOT / "docs" / "data" / "envisat_run.json")])
        if rc != 0:
            raise SystemExit(f"validate.py: the Envisat study ended with exit status {rc}")


def build(md_path=ROOT / "docs" / "validation.md", fig_dir=ROOT / "docs" / "validation",
          sphere_stop=600.0, run_short=True, work_dir=None, grid=GRID, pert_stop=600.0,
          json_path=None, full_cases=False, command=("orchestrator/validate.py",)):
    """Compute all rows, draw the figures, write the data file and the report; returns the rows."""
    t0 = time.perf_counter()
    if full_cases:
        run_full_cases()
    tmp = tempfile.TemporaryDirectory(prefix="eddybrake-validate-") if work_dir is None else None
    wd = Path(work_dir or tmp.name)
    rows, data = rows_static()
    if (ROOT / "ssp" / "sphere2d.ssp").is_file():
        r2, d2 = rows_cosim(wd, sphere_stop)
        rows += r2
        data.update(d2)
        if pert_stop:
            data["pert"] = perturbation_runs(wd, pert_stop)
            rows += rows_perturbation(data["pert"])
    if grid:
        data["grid"] = stability_grid(wd, grid)
        rows += rows_grid(data["grid"])
    rows += rows_cases(wd, run_short)
    rows += rows_envisat()
    figs = figures(data, fig_dir)
    report_md(rows, figs, time.perf_counter() - t0, md_path, json_path, command, ROOT)
    if tmp is not None:
        tmp.cleanup()
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="validate.py", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "validation.md"))
    ap.add_argument("--fig-dir", default=str(ROOT / "docs" / "validation"))
    ap.add_argument("--sphere-stop", type=float, default=600.0, help="sphere2d co-simulation length [s]")
    ap.add_argument("--no-case-runs", action="store_true", help="skip the short ariane4 runs")
    ap.add_argument("--no-grid", action="store_true", help="skip the stability grid's co-simulations")
    ap.add_argument("--no-perturbations", action="store_true", help="skip the perturbed sphere2d runs")
    ap.add_argument("--data", default=None, help="the data file the report is rendered from (default: "
                    "data/validation.json beside --out, i.e. docs/data/validation.json)")
    ap.add_argument("--run-full-cases", action="store_true",
                    help="first run " + ", ".join(FULL_CASES) + " to their stop conditions into results/, then "
                    "the Envisat study (tools/envisat_report.py --run) "
                    "(about 15 minutes; without it their rows read the stored results/<case>/summary.json "
                    "or say 'not run')")
    a = ap.parse_args(argv)
    if not a.sphere_stop > 0:
        ap.error(f"--sphere-stop must be > 0 s, got {a.sphere_stop}")
    default_out = Path(a.out).resolve() == (ROOT / "docs" / "validation.md").resolve()
    command = ["orchestrator/validate.py", "--run-full-cases"] if default_out else ["orchestrator/validate.py"]
    rows = build(a.out, a.fig_dir, a.sphere_stop, not a.no_case_runs,
                 grid=() if a.no_grid else GRID, pert_stop=0.0 if a.no_perturbations else 600.0,
                 json_path=a.data, full_cases=a.run_full_cases, command=command)
    bad = [r for r in rows if r["status"] == "fail" and not r["explanation"]]
    print(f"{len(rows)} rows -> {a.out}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
