#!/usr/bin/env python3
"""Why the mean Earth field along Envisat's body axes is 7-10 % above seed 001 eq (59).

    python tools/envisat_field_study.py [--out docs/data/envisat_field.json] [--step 60]

Seed 001 eq (59) prints B_mean = (9.1, 17.9, 17.9) uT along the principal axes over its 20-day
IGRF-11 run from 2013-09-25 (770 km, 98.4 deg); our 20-day co-simulation (ssp/envisat.ssp,
docs/envisat/envisat.json) gives (9.98, 19.16, 19.17) uT.  This study recomputes the field along
the body axes with **ppigrf** (an IGRF implementation independent of eddybrake.geomag) on a
Keplerian circular orbit, with the attitude the run keeps: the spin axis X_b fixed in inertial
space where seed 001 sec. 4.4 puts it at the start (62 deg from nadir, in the +x0/+z0 quadrant of
the orbital frame), the body spinning fast about it (135 s against the 100-min orbit), so that
along the transverse axes

    mean |B_y| = mean |B_z| = (2/pi) mean |B_perp|,   RMS B_y = RMS B_z = sqrt(mean |B_perp|^2 / 2),

with B_perp the part of B normal to X_b (the spin average; tests/test_envisat_field.py checks it
against an explicitly spinning body).  Then it changes one choice at a time and reports each
factor relative to that baseline: field model (IGRF-13 vs IGRF-14 coefficients), epoch (2010.0,
the IGRF-11 base epoch, and 2015.0: a bound on the secular-variation error of IGRF-11's 2013
prediction), dipole-only and axial-dipole fields, altitude (760/780 km), orbit plane (RAAN over
the full circle, i.e. local time of the node), the start point on the orbit, the
sun-synchronous node drift (0.9856 deg/day, absent in the run), the averaging window (one orbit,
one day, 20 days), the statistic (mean |B_i|, RMS, mean |B| with the paper's split), and the
reading of the orbital frame (z0 = -h, ours, or z0 = +h, the paper's words "parallel to the
orbital angular momentum", which mirrors the spin axis across the orbit plane).

About 20 s (about 30 ppigrf evaluations of 28 801 points).  Output: the numbers.md study file
(flat ``values``, lower case: ``<variant>.x_ut``, ``<variant>.yz_ut``, ``<variant>.x_rel``, ``<variant>.yz_rel``
relative to the baseline, and ``..._vs_paper`` relative to eq 59).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from datetime import datetime, timedelta
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "src"))
sys.path.insert(0, str(REPO))
from orchestrator.docdata import write_study  # noqa: E402

from eddybrake import geomag  # noqa: E402  (Julian date and GMST only; the field is ppigrf's)

MU = 398600.44e9                     # seed 000 / eddybrake.orbit.MU_EARTH [m^3/s^2]
R_EARTH = 6378.137e3                 # [m]
OMEGA_EARTH = 7.2921158553e-5        # [rad/s]
B_PAPER_UT = (9.1, 17.9)             # seed 001 eq (59): along X_b, and along Y_b = Z_b
EPOCH = (2013, 9, 25)
RAAN_RUN_DEG = 331.92                # ssp/make_cases.py: 22:00 ascending node on 2013-09-25
SPIN_FROM_NADIR_DEG = 62.0           # seed 001 sec. 3.4.1 / 4.4
SIDEREAL_DRIFT_DEG_DAY = 0.9856      # sun-synchronous node rate


def _ppigrf_file(name):
    import ppigrf
    return str(Path(ppigrf.__file__).parent / name)


def body_field(days=20.0, step_s=60.0, alt_km=770.0, inc_deg=98.4, raan_deg=RAAN_RUN_DEG,
               u0_deg=0.0, node_drift_deg_day=0.0, field_year=None, coeff="IGRF14.shc",
               max_degree=13, axial_dipole=False, z0_sign=-1.0, spin_deg_s=None, epoch=EPOCH):
    """The Earth field along the body axes of the spinning Envisat over a circular orbit.

    The orbit starts at argument of latitude ``u0_deg`` (0: the ascending node, as the run) on
    ``epoch`` 00:00 UTC; X_b = cos 62 x0 + sin 62 z0 at the start (x0 nadir, z0 = z0_sign h/|h|)
    and stays fixed in ECI.  ``field_year`` (a datetime) fixes the IGRF epoch (default: the run's
    mid-point).  With ``spin_deg_s`` the transverse axes spin explicitly about X_b (Y_b starts
    along y0 x X_b); otherwise the spin average of the module docstring is used.

    Returns dict: t [s], B_x, B_perp [T] per sample, mean_abs (x, y), rms (x, y), mean |B| [T].
    """
    import ppigrf
    t = np.arange(0.0, days * 86400.0 + step_s / 2, step_s)
    R = R_EARTH + alt_km * 1e3
    n = math.sqrt(MU / R ** 3)
    inc, u = math.radians(inc_deg), math.radians(u0_deg) + n * t
    om = math.radians(raan_deg) + math.radians(node_drift_deg_day) / 86400.0 * t
    def position(u, om):
        return R * np.stack([np.cos(om) * np.cos(u) - np.sin(om) * np.sin(u) * math.cos(inc),
                             np.sin(om) * np.cos(u) + np.cos(om) * np.sin(u) * math.cos(inc),
                             np.sin(u) * math.sin(inc)], -1)
    r_N = position(u, om)
    # attitude at the start (orbital frame of seed 001 in our reading, z0 = -h)
    r0 = position(np.array([u[0]]), np.array([om[0]]))[0]
    r1 = position(np.array([u[0] + 1e-6]), np.array([om[0]]))[0]
    x0 = -r0 / np.linalg.norm(r0)
    h = np.cross(r0, r1 - r0)
    z0 = z0_sign * h / np.linalg.norm(h)
    a = math.radians(SPIN_FROM_NADIR_DEG)
    X = math.cos(a) * x0 + math.sin(a) * z0
    # ECI -> ECEF -> geocentric spherical, the IGRF from ppigrf, back to ECI
    jd0 = geomag.julian_date(*epoch)
    th = geomag.gmst_rad(jd0) + OMEGA_EARTH * t
    c, s = np.cos(th), np.sin(th)
    xF, yF, zF = c * r_N[:, 0] + s * r_N[:, 1], -s * r_N[:, 0] + c * r_N[:, 1], r_N[:, 2]
    rr = np.sqrt(xF ** 2 + yF ** 2 + zF ** 2)
    colat, lon = np.arccos(zF / rr), np.arctan2(yF, xF)
    date = field_year or (datetime(*epoch) + timedelta(days=days / 2))
    kw = dict(coeff_fn=_ppigrf_file(coeff), max_degree=max_degree)
    if axial_dipole:
        kw["max_degree"] = 1
    Br, Bt, Bp = (np.asarray(b)[0] * 1e-9 for b in
                  ppigrf.igrf_gc(rr / 1e3, np.degrees(colat), np.degrees(lon), date, **kw))
    if axial_dipole:        # g10 alone: B_r = 2 g10 (a/r)^3 cos th, B_th = g10 (a/r)^3 sin th, B_ph = 0
        with np.errstate(invalid="ignore", divide="ignore"):      # B_ph at the pole: 0/0, unused
            Br0 = np.asarray(ppigrf.igrf_gc(rr / 1e3, 0.0 * colat, 0.0 * lon, date, **kw)[0])[0] * 1e-9
        gA = Br0 / 2.0                                             # g10 (a/r)^3 along the orbit
        Br, Bt, Bp = 2.0 * gA * np.cos(colat), gA * np.sin(colat), 0.0 * colat
    st, ct, sp, cp = np.sin(colat), np.cos(colat), np.sin(lon), np.cos(lon)
    BF = np.stack([Br * st * cp + Bt * ct * cp - Bp * sp,
                   Br * st * sp + Bt * ct * sp + Bp * cp,
                   Br * ct - Bt * st], -1)
    B_N = np.stack([c * BF[:, 0] - s * BF[:, 1], s * BF[:, 0] + c * BF[:, 1], BF[:, 2]], -1)
    Bx = B_N @ X
    Bperp = np.sqrt(np.maximum(np.sum(B_N ** 2, 1) - Bx ** 2, 0.0))
    out = {"t": t, "B_x": Bx, "B_perp": Bperp, "mean_B": float(np.mean(np.linalg.norm(B_N, axis=1)))}
    if spin_deg_s is None:
        out["mean_abs"] = (float(np.mean(np.abs(Bx))), float(2.0 / math.pi * np.mean(Bperp)))
        out["rms"] = (float(np.sqrt(np.mean(Bx ** 2))), float(np.sqrt(np.mean(Bperp ** 2) / 2.0)))
    else:
        y0 = np.cross(z0, x0)
        Y = np.cross(y0, X)
        Y /= np.linalg.norm(Y)
        Z = np.cross(X, Y)
        ph = math.radians(spin_deg_s) * t
        By = np.cos(ph) * (B_N @ Y) + np.sin(ph) * (B_N @ Z)
        Bz = -np.sin(ph) * (B_N @ Y) + np.cos(ph) * (B_N @ Z)
        out["mean_abs"] = (float(np.mean(np.abs(Bx))), float(np.mean(np.abs(By))), float(np.mean(np.abs(Bz))))
        out["rms"] = (float(np.sqrt(np.mean(Bx ** 2))), float(np.sqrt(np.mean(By ** 2))),
                      float(np.sqrt(np.mean(Bz ** 2))))
    return out


def study(step_s=60.0, progress=True):
    """All variants; returns the flat values of the study file."""
    v = {"paper.x_uT": B_PAPER_UT[0], "paper.yz_uT": B_PAPER_UT[1]}
    run = REPO / "docs" / "envisat" / "envisat.json"
    if run.is_file():
        d = json.loads(run.read_text())
        v["run.x_uT"], v["run.yz_uT"] = d["B_mean_abs_uT"][0], 0.5 * (d["B_mean_abs_uT"][1] + d["B_mean_abs_uT"][2])
        v["run.rms_x_uT"], v["run.rms_yz_uT"] = d["B_rms_uT"][0], 0.5 * (d["B_rms_uT"][1] + d["B_rms_uT"][2])
    else:
        v["run.x_uT"] = v["run.yz_uT"] = v["run.rms_x_uT"] = v["run.rms_yz_uT"] = None
    variants = [("baseline", {})]
    variants += [("igrf13", dict(coeff="IGRF13.shc")),
                 ("epoch2010", dict(field_year=datetime(2010, 1, 1))),
                 ("epoch2015", dict(field_year=datetime(2015, 1, 1))),
                 ("dipole", dict(max_degree=1)), ("axial_dipole", dict(axial_dipole=True)),
                 ("alt760", dict(alt_km=760.0)), ("alt780", dict(alt_km=780.0)),
                 ("node_drift", dict(node_drift_deg_day=SIDEREAL_DRIFT_DEG_DAY)),
                 ("z0_plus_h", dict(z0_sign=+1.0)),
                 ("window_1orbit", dict(days=6052.0 / 86400.0)), ("window_1day", dict(days=1.0))]
    variants += [(f"raan{k:03d}", dict(raan_deg=(RAAN_RUN_DEG + k) % 360.0)) for k in range(30, 360, 30)]
    variants += [(f"u0_{k:03d}", dict(u0_deg=float(k))) for k in (90, 180, 270)]
    res = {}
    for i, (name, kw) in enumerate(variants):
        if progress:
            print(f"\r[{i + 1}/{len(variants)}] {name:<14}", end="", file=sys.stderr, flush=True)
        r = body_field(step_s=step_s, **kw)
        res[name] = r
        x, yz = (1e6 * b for b in r["mean_abs"])
        v[f"{name}.x_uT"], v[f"{name}.yz_uT"] = x, yz
        v[f"{name}.rms_x_uT"], v[f"{name}.rms_yz_uT"] = (1e6 * b for b in r["rms"])
        v[f"{name}.mean_B_uT"] = 1e6 * r["mean_B"]
    if progress:
        print(file=sys.stderr)
    bx, byz = v["baseline.x_uT"], v["baseline.yz_uT"]
    for name, _ in variants:
        v[f"{name}.x_rel"] = v[f"{name}.x_uT"] / bx - 1.0
        v[f"{name}.yz_rel"] = v[f"{name}.yz_uT"] / byz - 1.0
        v[f"{name}.x_vs_paper"] = v[f"{name}.x_uT"] / B_PAPER_UT[0] - 1.0
        v[f"{name}.yz_vs_paper"] = v[f"{name}.yz_uT"] / B_PAPER_UT[1] - 1.0
    if v["run.x_uT"] is not None:
        v["baseline.x_vs_run"] = bx / v["run.x_uT"] - 1.0
        v["baseline.yz_vs_run"] = byz / v["run.yz_uT"] - 1.0
    # the orbit plane over the full circle of RAAN (incl. the baseline)
    names = ["baseline"] + [f"raan{k:03d}" for k in range(30, 360, 30)]
    for ax in ("x", "yz"):
        vals = [v[f"{nm}.{ax}_uT"] for nm in names]
        v[f"raan_sweep.{ax}_min_uT"], v[f"raan_sweep.{ax}_max_uT"] = min(vals), max(vals)
        v[f"raan_sweep.{ax}_min_vs_paper"] = min(vals) / v[f"paper.{ax}_uT"] - 1.0
        v[f"raan_sweep.{ax}_max_vs_paper"] = max(vals) / v[f"paper.{ax}_uT"] - 1.0
    # the paper's y/x ratio against ours, and the uniform scale that would close the gap
    v["paper.yz_over_x"] = B_PAPER_UT[1] / B_PAPER_UT[0]
    v["baseline.yz_over_x"] = byz / bx
    v["dipole.yz_over_x"] = v["dipole.yz_uT"] / v["dipole.x_uT"]
    # a uniform scale of the field closes both gaps alike: the factor, and the altitude that
    # would give it through B ~ r^-3
    for ax in ("x", "yz"):
        v[f"paper_over_baseline.{ax}"] = v[f"paper.{ax}_uT"] / v[f"baseline.{ax}_uT"]
    f = 0.5 * (v["paper_over_baseline.x"] + v["paper_over_baseline.yz"])
    v["uniform_scale.altitude_equiv_km"] = ((R_EARTH + 770e3) * f ** (-1.0 / 3.0) - R_EARTH) / 1e3
    # the Joule power goes with B^2: RMS over mean |B| along the transverse axes
    v["baseline.rms_over_mean_yz"] = v["baseline.rms_yz_uT"] / byz
    v["baseline.rms_over_mean_x"] = v["baseline.rms_x_uT"] / bx
    return v


def plot(v, path):
    """Bar chart of the variants: mean |B| along X_b and along Y_b/Z_b against eq 59."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    names = ["baseline", "igrf13", "epoch2010", "epoch2015", "dipole", "axial_dipole", "alt760", "alt780",
             "z0_plus_h", "u0_090", "u0_180", "u0_270", "node_drift", "window_1day", "window_1orbit"]
    labels = ["baseline (IGRF-14)", "IGRF-13", "epoch 2010.0", "epoch 2015.0", "dipole only", "axial dipole",
              "760 km", "780 km", "z0 = +h reading", "start u0 = 90°", "start u0 = 180°", "start u0 = 270°",
              "node drift 0.99°/d", "1-day window", "1-orbit window"]
    fig, axs = plt.subplots(1, 2, figsize=(11, 5.2), sharey=True)
    y = np.arange(len(names))
    for ax, key, paper, title in ((axs[0], "x", B_PAPER_UT[0], "along X_b (spin axis)"),
                                  (axs[1], "yz", B_PAPER_UT[1], "along Y_b, Z_b (spinning)")):
        vals = [v[f"{k}.{key}_ut"] for k in names]
        ax.barh(y, vals, color=["tab:blue"] + ["tab:gray"] * (len(names) - 1), label="this study (ppigrf)")
        lo, hi = v[f"raan_sweep.{key}_min_ut"], v[f"raan_sweep.{key}_max_ut"]
        ax.axvspan(lo, hi, color="tab:green", alpha=0.3, label="RAAN over 360°")
        ax.axvline(paper, color="tab:red", lw=2, label="seed 001 eq 59")
        if v.get(f"run.{key}_ut") is not None:
            ax.axvline(v[f"run.{key}_ut"], color="k", ls="--", label="our 20-day co-simulation")
        ax.set_xlabel("mean |B| [µT]")
        ax.set_title(f"mean |B| {title}", fontsize=10)
        ax.set_xlim(0.7 * paper, 1.2 * max(vals))
        ax.grid(axis="x", alpha=0.3)
    axs[0].set_yticks(y, labels, fontsize=8)
    axs[0].invert_yaxis()
    axs[1].legend(fontsize=7, loc="lower right")
    fig.suptitle("Envisat, 20 days from 2013-09-25: mean field along the body axes, one choice varied at a time",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="envisat_field_study.py", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(REPO / "docs" / "data" / "envisat_field.json"),
                    help="the study file to write (default: docs/data/envisat_field.json)")
    ap.add_argument("--step", type=float, default=60.0, help="sampling step along the orbit [s] (default 60)")
    ap.add_argument("--quiet", action="store_true", help="no progress line")
    ap.add_argument("--plot", default=str(REPO / "docs" / "envisat" / "field_study.png"),
                    help="the figure to write (default docs/envisat/field_study.png; '' for none)")
    a = ap.parse_args(argv)
    if not a.step > 0:
        ap.error(f"--step must be > 0 s, got {a.step}")
    t0 = time.perf_counter()
    v = study(a.step, progress=not a.quiet)
    v = {k.lower(): x for k, x in v.items()}          # keys [a-z0-9_.-] (docs numbers contract)
    out = Path(a.out)
    write_study(out.stem, ["tools/envisat_field_study.py", "--out", f"docs/data/{out.name}", "--quiet"],
                "mean Earth field along Envisat's body axes (seed 001 eq 59) with ppigrf, one "
                "choice varied at a time (model, epoch, dipole, altitude, RAAN, start, node "
                "drift, window, statistic, frame reading); about 20 s",
                v, time.perf_counter() - t0, path=out)
    if a.plot:
        plot(v, a.plot)
    print(f"baseline (ppigrf) mean |B| along X_b {v['baseline.x_ut']:.3f} uT, Y_b/Z_b {v['baseline.yz_ut']:.3f} uT "
          f"(run {v['run.x_ut']}, {v['run.yz_ut']}; paper 9.1, 17.9)")
    for k in sorted({k.split('.')[0] for k in v if k.endswith('.x_rel')}):
        print(f"  {k:<14} x {v[k + '.x_ut']:7.3f} ({v[k + '.x_rel']:+.2%})  yz {v[k + '.yz_ut']:7.3f} "
              f"({v[k + '.yz_rel']:+.2%})")
    print(f"-> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
