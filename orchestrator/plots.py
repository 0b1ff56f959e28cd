"""PNG plots of a results.csv, laid out like the paper's figures (seed 000 Figs 6, 8-15).

Each figure is drawn only when its variables are in the file, so any SSP's results can be
plotted; for systems that are not ours, :func:`plot_results` draws one overview of all columns.
"""
from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from orchestrator.results_csv import read_columns  # noqa: E402

DEG = 180.0 / math.pi


def _time_axis(t: np.ndarray):
    span = t[-1] - t[0] if len(t) else 0.0
    for scale, label in ((86400.0, "time [days]"), (3600.0, "time [h]"), (60.0, "time [min]")):
        if span >= 3 * scale:
            return t / scale, label
    return t, "time [s]"


def _norm(d, base):
    keys = [f"{base}.{c}" for c in "xyz"]
    if all(k in d for k in keys):
        return np.sqrt(sum(d[k] ** 2 for k in keys))
    return None


def _panel(ax, x, series, ylabel, xlabel):
    drawn = False
    for label, y, kw in series:
        if y is not None:
            ax.plot(x, y, label=label, **kw)
            drawn = True
    ax.set_ylabel(ylabel)
    ax.set_xlabel(xlabel)
    ax.grid(True, alpha=0.3)
    if drawn and len(series) > 1:
        ax.legend(fontsize=8)
    return drawn


def plot_results(csv_path: str | Path, out_dir: str | Path) -> list[Path]:
    d = read_columns(csv_path)
    out_dir = Path(out_dir)
    if "time" not in d or len(d["time"]) < 2:
        return []
    x, xl = _time_axis(d["time"])
    written = []

    def save(fig, name):
        p = out_dir / name
        fig.tight_layout()
        fig.savefig(p, dpi=110)
        plt.close(fig)
        written.append(p)

    g = d.get
    if "target.omega_TN_T.x" in d:
        # Figs 6, 8, 12: kinematics of the chaser-target system
        fig, axs = plt.subplots(2, 2, figsize=(11, 7))
        _panel(axs[0, 0], x, [(f"ω_{c}", g(f"target.omega_TN_T.{c}") * DEG, {}) for c in "xyz"]
               + [("|ω|", g("target.omega_norm_deg_s"), {"color": "k"})], "target ω [deg/s]", xl)
        _panel(axs[0, 1], x, [("|ω_c|", g("chaser.omega_norm_deg_s"), {})], "chaser |ω_c| [deg/s]", xl)
        _panel(axs[1, 0], x, [("|r|", g("controller.distance_m"), {})], "distance [m]", xl)
        _panel(axs[1, 1], x, [("pointing angle", g("controller.pointing_angle_deg"), {})],
               "pointing error [deg]", xl)
        fig.suptitle("Kinematics of the chaser-target system")
        save(fig, "kinematics.png")
    if "controller.F_man_N.x" in d:
        # Figs 9, 13: maneuvers executed by the chaser
        fig, axs = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
        for ax, (base, label, unit) in zip(axs, (("controller.F1_N", "F_mc1", "N"), ("controller.F2_N", "F_mc2", "N"),
                                                 ("controller.T_man_C", "T_mc1", "N m"))):
            n = _norm(d, base)
            _panel(ax, x, [(f"|{label}|", n, {})], f"|{label}| [{unit}]", xl)
            if n is not None and np.all(n[1:] > 0):
                ax.set_yscale("log")
        fig.suptitle("Maneuvers exerted by the chaser")
        save(fig, "maneuvers.png")
    for body, fig_name in (("target", "orbit_target.png"), ("chaser", "orbit_chaser.png")):
        if f"{body}.a_m" in d:
            # Figs 10, 11, 14, 15: osculating a, e, i
            fig, axs = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
            _panel(axs[0], x, [("a", g(f"{body}.a_m") / 1e3, {})], "a [km]", xl)
            _panel(axs[1], x, [("e", g(f"{body}.e"), {})], "e [-]", xl)
            _panel(axs[2], x, [("i", g(f"{body}.i_deg"), {})], "i [deg]", xl)
            fig.suptitle(f"Semimajor axis, eccentricity and inclination of the {body}")
            save(fig, fig_name)
    if not written:
        cols = [k for k in d if k != "time"][:12]
        if cols:
            fig, axs = plt.subplots(len(cols), 1, figsize=(9, 1.8 * len(cols) + 1), sharex=True, squeeze=False)
            for ax, c in zip(axs[:, 0], cols):
                _panel(ax, x, [(c, d[c], {})], c, xl)
            save(fig, "overview.png")
    return written
