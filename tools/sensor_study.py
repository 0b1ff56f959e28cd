#!/usr/bin/env python3
"""The pose sensors of seed 000 Table 1 against the paper's chi model: docs/data/sensors.json.

    python tools/sensor_study.py [--horizon-s S | --full] [--cases ariane4,ariane4_avgs,...]
                                 [--bench-steps N] [--out docs/data/sensors.json] [--csv FILE]

Runs ``orchestrator/run.py ssp/<case>.ssp`` for the baseline ``ariane4`` (the paper's chi model
only, chi_cm = 0.01 on the gains) and each ``ariane4_<sensor>`` case (the same with the pose-sensor
FMU of src/sensor_fmu between the bodies and the controller), over ``--horizon-s`` (default 2 days)
or, with ``--full``, to the case's goal |omega_t| <= 3 deg/s (about 1.6e6 steps each).  Per case:
stability (no failure condition: distance >= 3 m, |eps_r| <= 0.5, pointing <= 30 deg), time to
the threshold (when reached), Delta-V of eq (42) as printed and with |F_mc1 + F_mc2|, |omega_t| at
the end, the fraction of invalid samples, the range of the true distance and pointing angle (and of
the sensed ones the controller acts on), the run's us per step; then the per-call cost of the sensor FMU's step and the controller FMU's step measured in
one loop (fmpy, the same geometry).  Writes the data file of docs/sensors.md (numbers.md contract)
and, with ``--csv``, the table as CSV.  Wall time: the sensor adds one FMU step per macro step, about
the controller FMU's (sensor_to_controller_step_ratio in the data file); 2 days of the five cases
took 349 s on a loaded 2-core machine (load about 8), the full runs about ten times that.  Needs
``make ssp``.
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
for p in (REPO, REPO / "src"):
    if str(p) not in sys.path:
        sys.path.insert(0, str(p))

SENSORS = ("avgs", "dragoneye", "tridar", "vns")
CASES = ("ariane4",) + tuple(f"ariane4_{s}" for s in SENSORS)
DEFAULT_HORIZON_S = 172800.0          # 2 days
STUDY = "sensors"




def run_case(case: str, out_dir: Path, horizon_s: float | None) -> dict:
    """One run.py run; its summary plus the ranges of distance and pointing from results.csv."""
    from orchestrator.results_csv import read_columns
    ssp = REPO / "ssp" / f"{case}.ssp"
    if not ssp.is_file():
        raise SystemExit(f"error: {ssp.relative_to(REPO)} not found: run `make ssp` first")
    cmd = [sys.executable, str(REPO / "orchestrator" / "run.py"), str(ssp), "--output-dir", str(out_dir),
           "--no-plots", "--no-report", "--quiet"]
    if horizon_s is not None:
        cmd += ["--stop-time", repr(horizon_s)]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    summary_path = out_dir / "summary.json"
    if not summary_path.is_file():
        raise SystemExit(f"error: {case}: run.py wrote no summary (exit {proc.returncode}): {proc.stderr.strip()[-400:]}")
    s = json.loads(summary_path.read_text())
    # the true distance and pointing: the controller's distance_m / pointing_angle_deg are those of
    # the state it senses, which in a sensor case is the measurement; the sensor's range_m and
    # off_boresight_deg (boresight = coil axis) are the truth.  Row 0: before the first step.
    names = (["sensor.range_m", "sensor.off_boresight_deg"] if case != "ariane4"
             else ["controller.distance_m", "controller.pointing_angle_deg"])
    cols = read_columns(out_dir / "results.csv", names)
    d, psi = cols[names[0]][1:], cols[names[1]][1:]
    sensed = read_columns(out_dir / "results.csv", ["controller.distance_m", "controller.pointing_angle_deg"])
    d_s, psi_s = sensed["controller.distance_m"][1:], sensed["controller.pointing_angle_deg"][1:]
    samples = s.get("sensor_samples")
    invalid = s.get("invalid_samples")
    return {"case": case, "exit": proc.returncode, "wall_s": wall, "stop_reason": s.get("stop_reason"),
            "stop_kind": s.get("stop_kind"), "stable": proc.returncode == 0 and s.get("stop_kind") != "failure",
            "sim_time_s": s.get("sim_time_s"), "time_to_threshold_s": s.get("time_to_threshold_s"),
            "dv_m_s": s.get("delta_v_m_s"), "dv_combined_m_s": s.get("delta_v_combined_m_s"),
            "omega_final_deg_s": s.get("omega_target_final_deg_s"),
            "invalid_fraction": (invalid / samples) if samples else (0.0 if case == "ariane4" else None),
            "sensor_samples": samples, "distance_min_m": float(d.min()), "distance_max_m": float(d.max()),
            "pointing_max_deg": float(psi.max()), "sensed_distance_min_m": float(d_s.min()),
            "sensed_distance_max_m": float(d_s.max()), "sensed_pointing_max_deg": float(psi_s.max()),
            "us_per_step": s.get("us_per_step"),
            "warnings": len(s.get("warnings") or [])}


def noise_dv_rate(preset: str, rate_window_s: float = 10.0) -> float:
    """Delta-V rate [m/s per s] that the sensor noise alone costs the ariane4 controller: an
    estimate to set beside the runs (the noise is white from one 1 s sample to the next, and the
    PD law of seed 000 eqs 39 and 41 passes it to the actuators unfiltered).

    With the position noise sigma per axis and the rate noise sigma_v (eddybrake.sensors), at
    d = 10 m: F_mc1 = m_c (R_m1 dr + R_m2 dv) along the line of sight, one normal component, so
    E|F_mc1| = m_c sqrt((R_m1 sigma)^2 + (R_m2 sigma_v)^2) sqrt(2/pi); the pointing errors are the
    two lateral components of the line of sight, e = dr/d and its rate dv/d, so T_mc1 = I (R_m4 e +
    R_m5 e_dot) has two normal components and E|T_mc1| = sigma_T sqrt(pi/2) (Rayleigh) with
    sigma_T = I sqrt((R_m4 sigma/d)^2 + (R_m5 sigma_v/d)^2), I the RMS of the two lateral
    inertias; then eq (42): E|F_mc1|/m_c + E|T_mc1|/(d_th m_c).  F_mc2 (the chaser's own rate) and
    the closed loop's response to the noise are left out."""
    from eddybrake.sensors import PRESETS, rate_noise_sigma
    from fmu_common.cases import AGORA, ARIANE4
    spec = PRESETS[preset]
    m, (ixx, iyy, izz) = AGORA["mass_kg"], AGORA["inertia"]
    t1, t2, _, t4, t5 = ARIANE4["tau_m"]
    d, d_th = ARIANE4["distance_m"], ARIANE4["d_th_m"]
    sigma = spec.sigma_pos_m + spec.sigma_pos_rel * d
    sigma_v = rate_noise_sigma(sigma, spec.rate_hz, rate_window_s)
    force = m * math.hypot(sigma / t1 ** 2, sigma_v / t2) * math.sqrt(2.0 / math.pi)
    inertia = math.sqrt(0.5 * (iyy * iyy + izz * izz))        # coil axis along body x
    torque = inertia * math.hypot(sigma / (d * t4 ** 2), sigma_v / (d * t5)) * math.sqrt(math.pi / 2.0)
    return force / m + torque / (d_th * m)


def bench_fmu_steps(n: int) -> dict:
    """us per call of fmi2SetReal + fmi2DoStep + fmi2GetReal of the sensor FMU and of the controller
    FMU (fmus/*.fmu, start values: 10 m apart, coil on the target), interleaved in one loop; best of
    three batches of ``n``."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    def slave(fmu: Path, name: str):
        md = read_model_description(str(fmu))
        s = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu)),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        s.instantiate(loggingOn=False)
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        vin = [v.valueReference for v in md.modelVariables if v.causality == "input" and v.type == "Real"]
        vout = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
        xin = s.getReal(vin)
        return s, vin, vout, xin

    fmus = {"sensor": REPO / "fmus" / "PoseSensor.fmu", "controller": REPO / "fmus" / "PdController.fmu"}
    for f in fmus.values():
        if not f.is_file():
            raise SystemExit(f"error: {f.relative_to(REPO)} not found: run `make fmus` first")
    slaves = {k: slave(f, f"bench_{k}") for k, f in fmus.items()}
    best = {k: math.inf for k in slaves}
    t = 0.0
    for _ in range(3):
        acc = dict.fromkeys(slaves, 0.0)
        for _ in range(n):
            for k, (s, vin, vout, xin) in slaves.items():
                t0 = time.perf_counter()
                s.setReal(vin, xin)
                s.doStep(t, 1.0)
                s.getReal(vout)
                acc[k] += time.perf_counter() - t0
            t += 1.0
        for k in slaves:
            best[k] = min(best[k], acc[k] / n * 1e6)
    for s, *_ in slaves.values():
        s.terminate()
        s.freeInstance()
    return {"sensor_fmu_step_us": best["sensor"], "controller_fmu_step_us": best["controller"],
            "sensor_to_controller_step_ratio": best["sensor"] / best["controller"]}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    g = p.add_mutually_exclusive_group()
    g.add_argument("--horizon-s", type=float, default=DEFAULT_HORIZON_S,
                   help=f"simulated horizon of every case [s] (default {DEFAULT_HORIZON_S:g} = 2 days)")
    g.add_argument("--full", action="store_true", help="run every case to its goal |omega_t| <= 3 deg/s")
    p.add_argument("--cases", default=",".join(CASES), help=f"comma-separated cases (default {','.join(CASES)})")
    p.add_argument("--jobs", type=int, default=1, help="cases run at the same time (1 or 2; default 1)")
    p.add_argument("--bench-steps", type=int, default=3000,
                   help="steps per batch of the FMU step-cost measurement (0: skip it)")
    p.add_argument("--out", type=Path, default=REPO / "docs" / "data" / f"{STUDY}.json",
                   help="data file to write; its stem is the study name (docs/data/sensors.json; the full "
                        "runs: docs/data/sensors_full.json)")
    p.add_argument("--csv", type=Path, default=None, help="also write the table as CSV")
    args = p.parse_args(argv)
    cases = [c.strip() for c in args.cases.split(",") if c.strip()]
    unknown = [c for c in cases if c not in CASES]
    if unknown:
        p.error(f"unknown case(s) {unknown}; choose from {list(CASES)}")
    if not args.full and not (args.horizon_s > 0 and math.isfinite(args.horizon_s)):
        p.error(f"--horizon-s must be > 0 s, got {args.horizon_s!r}")
    if args.bench_steps < 0:
        p.error("--bench-steps must be >= 0")
    if args.jobs not in (1, 2):
        p.error(f"--jobs must be 1 or 2 (a shared machine), got {args.jobs}")
    horizon = None if args.full else args.horizon_s
    study = args.out.stem
    if not study or not all(c.isdigit() or c == "_" or "a" <= c <= "z" for c in study) or args.out.suffix != ".json":
        p.error(f"--out must be a <study>.json file with a study name of [a-z0-9_], got {args.out}")
    from tqdm import tqdm

    t_start = time.perf_counter()
    from concurrent.futures import ThreadPoolExecutor
    with tempfile.TemporaryDirectory(prefix="sensor_study_") as tmp, \
            ThreadPoolExecutor(max_workers=args.jobs) as pool:       # each case is a run.py child
        futures = [pool.submit(run_case, case, Path(tmp) / case, horizon) for case in cases]
        rows = []
        with tqdm(total=len(cases), desc="cases", unit="case") as bar:
            for future in futures:                  # in the order of --cases
                rows.append(future.result())
                bar.set_postfix_str(rows[-1]["case"])
                bar.update(1)
    bench = bench_fmu_steps(args.bench_steps) if args.bench_steps else {}
    wall = time.perf_counter() - t_start

    values: dict = {"horizon_s": horizon, "horizon_days": None if horizon is None else horizon / 86400.0,
                    "full": args.full}
    base = next((r for r in rows if r["case"] == "ariane4"), None)
    for r in rows:
        key = r["case"]
        for k in ("stable", "stop_reason", "time_to_threshold_s", "dv_m_s", "dv_combined_m_s", "omega_final_deg_s",
                  "invalid_fraction", "distance_min_m", "distance_max_m", "pointing_max_deg",
                  "sensed_distance_min_m", "sensed_distance_max_m", "sensed_pointing_max_deg", "us_per_step",
                  "sim_time_s", "warnings"):
            values[f"{key}.{k}"] = r[k]
        tt = r["time_to_threshold_s"]
        values[f"{key}.time_to_threshold_days"] = None if tt is None else tt / 86400.0
        values[f"{key}.invalid_percent"] = None if r["invalid_fraction"] is None else 100.0 * r["invalid_fraction"]
        if key != "ariane4":
            rate = noise_dv_rate(key.split("_", 1)[1])
            values[f"{key}.noise_dv_estimate_m_s"] = rate * r["sim_time_s"]
            if base is not None and r["sim_time_s"] == base["sim_time_s"]:
                values[f"{key}.dv_minus_baseline_m_s"] = r["dv_m_s"] - base["dv_m_s"]
        if base is not None and key != "ariane4":
            values[f"{key}.dv_ratio"] = r["dv_m_s"] / base["dv_m_s"] if base["dv_m_s"] else None
            values[f"{key}.us_per_step_ratio"] = (r["us_per_step"] / base["us_per_step"]
                                                  if base["us_per_step"] else None)
    values.update(bench)
    command = ["tools/sensor_study.py"] + (["--full"] if args.full else ["--horizon-s", repr(args.horizon_s)]) \
        + ["--cases", ",".join(cases), "--jobs", str(args.jobs), "--bench-steps", str(args.bench_steps),
           "--out", str(args.out.resolve().relative_to(REPO)) if args.out.resolve().is_relative_to(REPO)
           else str(args.out)]
    what = "to |omega_t| <= 3 deg/s" if args.full else f"over {args.horizon_s / 86400.0:g} days"
    from orchestrator.docdata import write_study
    args.out.parent.mkdir(parents=True, exist_ok=True)
    write_study(study, command,
                f"ariane4 and ariane4_<sensor> (seed 000 Table 1 pose sensors) {what}: stability, time to "
                f"threshold, Delta-V, invalid samples, FMU step cost (wall time of this run: wall_s)",
                values, wall, path=args.out)
    if args.csv:
        fields = list(rows[0])
        with open(args.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=fields)
            w.writeheader()
            w.writerows(rows)
    print(f"{'case':20s} {'stable':>6s} {'t_thr [d]':>9s} {'dV [m/s]':>10s} {'|w| [deg/s]':>11s} {'invalid %':>9s}")
    for r in rows:
        tt = r["time_to_threshold_s"]
        inv = r["invalid_fraction"]
        print(f"{r['case']:20s} {str(r['stable']):>6s} {('-' if tt is None else f'{tt / 86400:.2f}'):>9s} "
              f"{r['dv_m_s']:10.4f} {r['omega_final_deg_s']:11.4f} {('-' if inv is None else f'{100 * inv:.3f}'):>9s}")
    if bench:
        print(f"FMU step: sensor {bench['sensor_fmu_step_us']:.1f} us, controller {bench['controller_fmu_step_us']:.1f} us "
              f"(ratio {bench['sensor_to_controller_step_ratio']:.2f})")
    print(f"wrote {args.out} in {wall:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
