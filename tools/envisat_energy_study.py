#!/usr/bin/env python3
"""Seed 001 sec. 3.4: the printed K_NI values and thresholds against the paper's printed inputs.

    python tools/envisat_energy_study.py [--out docs/data/envisat_energy.json]

Writes the study file of docs/envisat.md and docs/physics/energy.md (the numbers.md contract) in
well under a second; no simulation.  For each initial state of sec. 3.4.1/3.4.2 it evaluates

* ``kni_o``: eq (33), K_NI = 1/2 w_b0 . I w_b0 with w_b0 = w_bi - w_0i, the printed rates read as
  the orbital-frame components of w_bi (our reading 4, docs/physics/energy.md) and w_0i = -n k0;
* ``kni_b``: the same with the rates read as body components;
* ``k_o``: the plain kinetic energy 1/2 w . I w of the printed rates, read in orbital components
  and rotated into the body by eq (1).  This is also eq (33) if the printed rates are taken as
  w_b0 (the rate relative to the orbital frame), the reading "the paper printed K, not K_NI";
* ``k_b``: the same with the rates read as body components;
* ``k_imax``: 1/2 I_max |w|^2 (the whole rate about the maximum axis);
* ``kni_o_plus``, ``kni_b_plus``: eq (33) with the other sign of eq (3) (w_0i = +n k0);

and the thresholds of eqs (44) and (46): the range of eq (34), 2 n^2 (I_max - I_min), the ratio of
the printed value to it, and the linear combinations a I_max + c I_min (a, c multiples of 1/2 in
[-4, 4]) whose n^2 (a I_max + c I_min) rounds to both printed values.  Keys are documented in the
``values`` of the output; tests/test_energy.py checks the same readings independently.
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))
from orchestrator.docdata import write_study  # noqa: E402

I_ENVISAT = (129180.25, 124801.21, 16979.74)          # seed 001 eq (43) [kg m^2]
I_FLAT = (1000.0, 1000.0, 10000.0)                     # seed 001 eq (45) [kg m^2]
MU_PAPER = 0.3986e15                                   # seed 001 sec. 3.1 [m^3/s^2]
R_EARTH = 6378.137e3
ALT_ENVISAT, ALT_FLAT = 770e3, 760e3                   # sec. 3.4.1, 3.4.2 [m]
D2R = math.pi / 180.0

#: (key, inertia, altitude, Euler angles (yaw, pitch, roll) [deg], rates [deg/s], printed K_NI [J])
CASES = (
    ("case1", I_ENVISAT, ALT_ENVISAT, (0.3, 1.0, 88.0), (0.05, 0.05, 0.05), 0.2541),
    ("case2", I_ENVISAT, ALT_ENVISAT, (0.3, 100.0, 88.0), (1.0, 1.0, 1.0), 45.58),
    ("case3", I_ENVISAT, ALT_ENVISAT, (90.0, 62.0, 0.0), (1.2535, 0.0, 2.3575), 140.06),
    ("flat", I_FLAT, ALT_FLAT, (0.1, 0.1, 0.1), (0.5, 0.5, 0.5), 0.029),
)
THRESHOLDS = (("eq44", I_ENVISAT, ALT_ENVISAT, 0.48, 2), ("eq46", I_FLAT, ALT_FLAT, 0.036, 3))


def r132(psi, theta, phi):
    """R_b->0 of seed 001 eq (1) = R_x(psi) R_z(theta) R_y(phi)."""
    c, s = math.cos, math.sin
    Rx = np.array([[1, 0, 0], [0, c(psi), -s(psi)], [0, s(psi), c(psi)]])
    Rz = np.array([[c(theta), -s(theta), 0], [s(theta), c(theta), 0], [0, 0, 1]])
    Ry = np.array([[c(phi), 0, s(phi)], [0, 1, 0], [-s(phi), 0, c(phi)]])
    return Rx @ Rz @ Ry


def mean_motion(alt_m):
    """n = sqrt(mu / R^3), seed 001 eq (3), with the paper's mu."""
    return math.sqrt(MU_PAPER / (R_EARTH + alt_m) ** 3)


def readings(I, alt_m, euler_deg, w_deg_s):
    """The five energies of the module docstring [J]."""
    Ib = np.diag(I)
    R = r132(*(np.array(euler_deg) * D2R))
    n = mean_motion(alt_m)
    w = np.array(w_deg_s) * D2R
    k0_T = R[2, :]                                     # orbit axis z0 in body components
    out = {}
    for frame, w_T in (("o", R.T @ w), ("b", w)):
        w_b0 = w_T - (-n * k0_T)                       # eq (4): w_bi = w_b0 + w_0i, w_0i = -n k0
        out[f"kni_{frame}"] = 0.5 * w_b0 @ Ib @ w_b0
        w_b0p = w_T - (n * k0_T)                       # the other sign of eq (3), w_0i = +n k0
        out[f"kni_{frame}_plus"] = 0.5 * w_b0p @ Ib @ w_b0p
        out[f"k_{frame}"] = 0.5 * w_T @ Ib @ w_T
    out["k_imax"] = 0.5 * max(I) * (w @ w)
    # U_NI of the initial attitude above the absolute minimum, and the range of eq (34)
    Ixx0 = R[0, :] @ Ib @ R[0, :]
    Izz0 = R[2, :] @ Ib @ R[2, :]
    u0 = 0.5 * n * n * (3 * Ixx0 - Izz0)
    u_min = 0.5 * n * n * (3 * min(I) - max(I))
    out["u0_above_min"] = u0 - u_min
    out["du_range"] = 2 * n * n * (max(I) - min(I))
    return out


def threshold_fits(step=0.5, lim=4.0):
    """(a, c) with n^2 (a I_max + c I_min) rounding to 0.48 J (eq 44) and to 0.036 J (eq 46)."""
    grid = np.arange(-lim, lim + step / 2, step)
    fits = []
    for a in grid:
        for c in grid:
            ok = True
            for _, I, alt, printed, digits in THRESHOLDS:
                n2 = mean_motion(alt) ** 2
                ok &= round(n2 * (a * max(I) + c * min(I)), digits) == printed
            if ok:
                fits.append((float(a), float(c)))
    return fits


def study():
    v = {}
    for key, I, alt, eul, w, paper in CASES:
        r = readings(I, alt, eul, w)
        v[f"{key}.paper_J"] = paper
        for k, x in r.items():
            v[f"{key}.{k}_J"] = float(x)
            if not k.startswith(("u0", "du")):
                v[f"{key}.{k}_rel"] = float(x / paper - 1.0)
    for key, I, alt, printed, _ in THRESHOLDS:
        n = mean_motion(alt)
        du = 2 * n * n * (max(I) - min(I))
        v[f"{key}.paper_J"] = printed
        v[f"{key}.n_rad_s"] = n
        v[f"{key}.range_J"] = du
        v[f"{key}.ratio"] = printed / du
        v[f"{key}.range_without_half_J"] = 2 * du
        v[f"{key}.three_n2_imax_plus_imin_J"] = 3 * n * n * (max(I) + min(I))
        r = min(I) / max(I)
        v[f"{key}.ratio_three_sum_over_range"] = 1.5 * (1 + r) / (1 - r)
    fits = threshold_fits()
    v["threshold_fits.count"] = len(fits)
    v["threshold_fits.list"] = "; ".join(f"({a:g}, {c:g})" for a, c in fits)
    v["threshold_fits.only_3_3"] = fits == [(3.0, 3.0)]
    # the "bounded" arguments of case 1 and of the flat satellite: the printed K_NI against the
    # true range of U_NI (the upper limit of the threshold), and E above the absolute maximum
    for case in (CASES[0], CASES[3]):
        r = readings(*case[1:5])
        v[f"{case[0]}.paper_over_range"] = case[5] / r["du_range"]
        v[f"{case[0]}.paper_energy_above_umax_J"] = r["u0_above_min"] + case[5] - r["du_range"]
    return v


def plot(v, path):
    """The printed K_NI of sec. 3.4 against each reading, and the thresholds (log scale)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    cases = ["case1", "case2", "case3", "flat"]
    labels = ["Envisat case 1", "Envisat case 2", "Envisat 2013", "flat satellite"]
    reads = [("kni_o", "eq 33, ω_bi in O (ours)"), ("kni_b", "eq 33, ω_bi in body axes"),
             ("k_o", "K of the printed rates (O)"), ("k_b", "K of the printed rates (body)")]
    fig, ax = plt.subplots(figsize=(9, 4.6))
    x = np.arange(len(cases))
    w = 0.16
    for j, (k, lab) in enumerate(reads):
        ax.bar(x + (j - 1.5) * w, [v[f"{c}.{k}_j"] for c in cases], w, label=lab)
    ax.scatter(x, [v[f"{c}.paper_j"] for c in cases], marker="_", s=900, color="k", zorder=5,
               label="printed K_NI")
    ax.scatter([0, 3], [v["eq44.range_j"], v["eq46.range_j"]], marker="v", s=60, color="tab:red", zorder=6,
               label="true range of U_NI, 2n²(I_max − I_min)")
    ax.scatter([0, 3], [v["eq44.paper_j"], v["eq46.paper_j"]], marker="^", s=60, color="tab:purple", zorder=6,
               label="printed threshold (eqs 44, 46)")
    ax.set_yscale("log")
    ax.set_xticks(x, labels)
    ax.set_ylabel("energy [J]")
    ax.set_title("Seed 001 sec. 3.4: printed K_NI against the readings of the printed initial states", fontsize=10)
    ax.legend(fontsize=7, ncol=2, loc="upper left")
    ax.grid(axis="y", which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="envisat_energy_study.py", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(REPO / "docs" / "data" / "envisat_energy.json"),
                    help="the study file to write (default: docs/data/envisat_energy.json)")
    ap.add_argument("--plot", default=str(REPO / "docs" / "envisat" / "kni_readings.png"),
                    help="the figure to write (default docs/envisat/kni_readings.png; '' for none)")
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    v = study()
    v = {k.lower(): x for k, x in v.items()}          # keys [a-z0-9_.-] (docs numbers contract)
    if a.plot:
        plot(v, a.plot)
    out = Path(a.out)
    write_study(out.stem, ["tools/envisat_energy_study.py", "--out", f"docs/data/{out.name}"],
                "seed 001 sec. 3.4: printed K_NI and thresholds (eqs 33, 34, 44, 46) "
                "against the printed inputs in several readings; < 1 s, no simulation",
                v, time.perf_counter() - t0, path=out)
    for k in ("case1", "case2", "case3", "flat"):
        print(f"{k}: paper {v[k + '.paper_j']:.4g} J; eq 33 (O) {v[k + '.kni_o_j']:.4g}, "
              f"(body) {v[k + '.kni_b_j']:.4g}; K (O) {v[k + '.k_o_j']:.4g}, (body) {v[k + '.k_b_j']:.4g}")
    print(f"thresholds: eq44 ratio {v['eq44.ratio']:.3f}, eq46 ratio {v['eq46.ratio']:.3f}; "
          f"fits {v['threshold_fits.list']}")
    print(f"-> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
