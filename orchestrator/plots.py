"""PNG plots of a results.csv, laid out like the paper's figures (seed 000 Figs 6, 8-15).

Each figure is drawn only when its variables are in the file, so any SSP's results can be
plotted; for systems that are not ours, :func:`plot_results` draws one overview of all columns.

Long runs (at least ``orbit_bands.MIN_ORBITS_FOR_BANDS`` orbits of the target, or of the chaser)
are drawn the way the paper's long-run figures are read: one point per orbit, the orbit mean as
the curve and the orbit's minimum and maximum as a shaded band (:func:`draw_series`,
:mod:`orchestrator.orbit_bands`); shorter runs draw every sample.  The maneuvers are drawn on a
log scale with the cumulative Delta-V of each term of eq (42) beside them.  The figure builders
(:func:`kinematics_figure`, :func:`maneuvers_figure`, :func:`orbit_figure`) are shared with
``tools/figures.py`` (the docs' side-by-side figures), so both draw a run the same way.
"""
from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from orchestrator.orbit_bands import cumulative_integral, orbit_stats, run_orbits  # noqa: E402
from orchestrator.results_csv import read_columns  # noqa: E402

DEG = 180.0 / math.pi
DPI = 110
BAND_NOTE = "curves: orbit means; shaded: min–max over each orbit"


def time_axis(t: np.ndarray):
    """(t scaled, axis label): days, hours or minutes once the span is 3 of them, else seconds."""
    span = t[-1] - t[0] if len(t) else 0.0
    for scale, label in ((86400.0, "time [days]"), (3600.0, "time [h]"), (60.0, "time [min]")):
        if span >= 3 * scale:
            return t / scale, label
    return t, "time [s]"


def norm3(d, base):
    """|v| of the columns ``base.x, base.y, base.z``, or None when one is missing."""
    keys = [f"{base}.{c}" for c in "xyz"]
    if all(k in d for k in keys):
        return np.sqrt(sum(d[k] ** 2 for k in keys))
    return None


def draw_series(ax, x, y, orbits=None, label=None, color=None, positive=False, **kw):
    """One curve: every sample (``orbits`` None) or the orbit means with a min-max band.

    ``positive``: only the values > 0 (for a log axis; a band edge at 0 is dropped to the smallest
    positive value of the curve).  Returns True when something was drawn.
    """
    if y is None or len(y) == 0:
        return False
    y = np.asarray(y, dtype=float)
    if orbits is None:
        if positive:
            y = np.where(y > 0, y, np.nan)
        ax.plot(x, y, label=label, color=color, **kw)
        return True
    s = orbit_stats(x, y, orbits)
    lo, hi, mean = s.lo, s.hi, s.mean
    if positive:
        pos = mean[mean > 0]
        floor = float(pos.min()) if pos.size else np.nan
        lo = np.where(lo > 0, lo, floor)
        mean = np.where(mean > 0, mean, np.nan)
    (line,) = ax.plot(s.t, mean, label=label, color=color, **kw)
    ax.fill_between(s.t, lo, hi, color=line.get_color(), alpha=0.22, linewidth=0)
    return True


def _positive_curve_min(x, y, orbits):
    """Smallest positive value of the drawn curve (orbit means, or the samples)."""
    c = np.asarray(y, dtype=float) if orbits is None else orbit_stats(x, y, orbits).mean
    c = c[np.isfinite(c) & (c > 0)]
    return float(c.min()) if c.size else float("nan")


def _finish_panel(ax, ylabel, xlabel, legend=True, log=False):
    ax.set_ylabel(ylabel)
    ax.set_xlabel(xlabel)
    if log:
        ax.set_yscale("log")
    ax.grid(True, alpha=0.3, which="both" if log else "major")
    if legend and ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)


def _title(fig, text, orbits):
    fig.suptitle(text + (f"\n({BAND_NOTE})" if orbits is not None else ""), fontsize=11)


def target_omega(d):
    """(ω_TN components [rad/s], frame name): in ECI (``dcm_NT ω_T``, :func:`eddybrake.vec.quat_rotate`
    of the recorded ``target.q_TN_*``) when the attitude is recorded, else in body axes; None
    without ``target.omega_TN_T.*``.  The paper's Fig. 8 reads ω_z as the component normal to the
    (equatorial) orbit plane, i.e. ECI z."""
    wk = [f"target.omega_TN_T.{c}" for c in "xyz"]
    if not all(k in d for k in wk):
        return None
    w_T = np.stack([d[k] for k in wk], 1)
    qk = [f"target.q_TN_{c}" for c in "wxyz"]
    if not all(k in d for k in qk):
        return w_T, "body axes"
    from eddybrake.vec import quat_rotate
    q = np.stack([d[k] for k in qk], 1)
    q = q / np.linalg.norm(q, axis=1)[:, None]
    return np.array([quat_rotate(tuple(qj), tuple(wj)) for qj, wj in zip(q.tolist(), w_T.tolist())]), "ECI"


def _log_floor(ax, orbits_curve_min):
    """Keep a log axis' lower end within four decades of the smallest curve value (a band
    edge near zero would otherwise stretch it over many empty decades)."""
    if np.isfinite(orbits_curve_min) and orbits_curve_min > 0:
        lo, hi = ax.get_ylim()
        ax.set_ylim(max(lo, orbits_curve_min * 1e-4), hi)


def kinematics_figure(d, orbits=None, title="Kinematics of the chaser-target system"):
    """Target ω in body axes and in ECI (with |ω|), chaser |ω_c|, distance, pointing angle
    (Figs 6, 8, 12), those panels whose variables are recorded.  The paper's state is ω_TN in
    body axes; its Fig. 8 text reads ω_z as the component normal to the orbit plane, which is ECI
    z for an equatorial orbit: both are drawn."""
    x, xl = time_axis(d["time"])
    g = d.get
    panels = []                                   # (draw(ax), ylabel, legend, log)
    w = target_omega(d)
    if w is not None:
        w_T = np.stack([d[f"target.omega_TN_T.{c}"] for c in "xyz"], 1)
        for frame, comps in [("body axes", w_T)] + ([("ECI", w[0])] if w[1] == "ECI" else []):
            def omega(ax, comps=comps):
                for j, (c, col) in enumerate(zip("xyz", ("C0", "C1", "C2"))):
                    draw_series(ax, x, comps[:, j] * DEG, orbits, f"ω_{c}", col, lw=1.0)
                draw_series(ax, x, g("target.omega_norm_deg_s"), orbits, "|ω|", "k", lw=1.2, ls="--")
            panels.append((omega, f"target ω_TN, {frame} [deg/s]", True, False))
    for key, label, col, log in (("chaser.omega_norm_deg_s", "chaser inertial rate |ω_c| [deg/s]", "C3", False),
                                 ("controller.distance_m", "coil–target distance d [m]", "C4", False),
                                 ("controller.pointing_angle_deg", "pointing angle ∠(m_c, r) [deg]", "C5", True)):
        if key in d:
            def one(ax, y=d[key], col=col, log=log):
                draw_series(ax, x, y, orbits, None, col, positive=log)
            panels.append((one, label, False, log))
    ncols = min(3, len(panels))
    nrows = -(-len(panels) // ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.7 * ncols, 3.5 * nrows + 0.5), squeeze=False)
    for ax, (draw, ylabel, legend, log) in zip(axes.flat, panels):
        draw(ax)
        _finish_panel(ax, ylabel, xl, legend=legend, log=log)
        if log:
            ys = [ln.get_ydata() for ln in ax.get_lines()]
            _log_floor(ax, min((float(np.nanmin(y)) for y in ys if np.any(np.isfinite(y))), default=float("nan")))
        elif not legend:
            ax.ticklabel_format(axis="y", useOffset=False)
    for ax in list(axes.flat)[len(panels):]:
        fig.delaxes(ax)
    if "chaser.omega_norm_deg_s" not in d and title == "Kinematics of the chaser-target system":
        title = "Kinematics of the target"
    _title(fig, title, orbits)
    return fig


def maneuver_dv_terms(d, d_th_m=None):
    """Cumulative Delta-V of each term of seed 000 eq (42) from the recorded samples [m/s]:
    ``{"F_mc1": ∫|F_mc1|/m_c, "F_mc2": ∫|F_mc2|/m_c, "T_mc1": ∫|T_mc1|/(d_th m_c)}`` (trapezoid
    over the recording, so an estimate of the exact per-step sums when recorded every minute; the
    torque term only with ``d_th_m``).  Empty without the forces and ``chaser.mass_out_kg``."""
    if "chaser.mass_out_kg" not in d:
        return {}
    t, m_c = d["time"], d["chaser.mass_out_kg"]
    out = {}
    for name, base, scale in (("F_mc1", "controller.F1_N", 1.0), ("F_mc2", "controller.F2_N", 1.0),
                              ("T_mc1", "controller.T_man_C", None if d_th_m is None else 1.0 / d_th_m)):
        n = norm3(d, base)
        if n is not None and scale is not None:
            out[name] = cumulative_integral(t, n * scale / m_c)
    return out


def maneuvers_figure(d, orbits=None, d_th_m=None, title="Maneuvers exerted by the chaser"):
    """|F_mc1|, |F_mc2| [mN], |T_mc1| [mN·m] on log axes and the cumulative Delta-V (Figs 9, 13)."""
    x, xl = time_axis(d["time"])
    fig, axs = plt.subplots(2, 2, figsize=(11, 7))
    panels = ((axs[0, 0], "controller.F1_N", "|F_mc1| (distance, eq 39) [mN]", "C0"),
              (axs[0, 1], "controller.F2_N", "|F_mc2| (chaser rotation, eq 40) [mN]", "C1"),
              (axs[1, 0], "controller.T_man_C", "|T_mc1| (pointing, eq 41) [mN·m]", "C2"))
    for ax, base, ylabel, col in panels:
        n = norm3(d, base)
        draw_series(ax, x, None if n is None else 1e3 * n, orbits, None, col, positive=True, lw=1.0)
        _finish_panel(ax, ylabel, xl, legend=False, log=True)
        if n is not None:
            _log_floor(ax, _positive_curve_min(x, 1e3 * n, orbits))
    ax = axs[1, 1]
    for key, label, kw in (("controller.dv_sum_m_s", "ΔV eq 42 as printed (Σ|F_i| + |T|/d_th)", {"color": "k"}),
                           ("controller.dv_combined_m_s", "ΔV with |F_mc1 + F_mc2|", {"color": "0.5", "ls": "--"})):
        if key in d:
            ax.plot(x, d[key], label=label, **kw)
    for (name, cum), col in zip(maneuver_dv_terms(d, d_th_m).items(), ("C0", "C1", "C2")):
        ax.plot(x, cum, color=col, lw=1.0, label=f"term {name} (from the samples)")
    _finish_panel(ax, "cumulative ΔV [m/s]", xl)
    _title(fig, title, orbits)
    return fig


def body_elements(d, body):
    """(a [m], e [-], i [deg]) of ``body`` ("target"/"chaser") at each row: the recorded
    ``<body>.a_m, .e, .i_deg`` or, without them, ``eddybrake.orbit.state_to_elements`` of the
    recorded position and velocity; None when neither is there."""
    if all(f"{body}.{k}" in d for k in ("a_m", "e", "i_deg")):
        return d[f"{body}.a_m"], d[f"{body}.e"], d[f"{body}.i_deg"]
    frame = {"target": "TN", "chaser": "CN"}.get(body)
    rk = [f"{body}.r_{frame}_N.{c}" for c in "xyz"]
    vk = [f"{body}.v_{frame}_N.{c}" for c in "xyz"]
    if frame is None or not all(k in d for k in rk + vk):
        return None
    from eddybrake.orbit import state_to_elements
    el = np.array([state_to_elements(tuple(float(d[k][j]) for k in rk), tuple(float(d[k][j]) for k in vk))[:3]
                   for j in range(len(d["time"]))])
    return el[:, 0], el[:, 1], np.degrees(el[:, 2])


def orbit_figure(d, body, orbits=None, title=None):
    """Osculating a (as a − a(0) [m]), e and i [deg] of one body (Figs 10, 11, 14, 15); None
    without the body's elements or state."""
    el = body_elements(d, body)
    if el is None:
        return None
    a, e, i = el
    x, xl = time_axis(d["time"])
    fig, axs = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    draw_series(axs[0], x, a - a[0], orbits, None, "C0")
    _finish_panel(axs[0], f"a − a(0) [m]\n(a(0) = {a[0] / 1e3:.3f} km)", "", legend=False)
    draw_series(axs[1], x, e, orbits, None, "C1")
    _finish_panel(axs[1], "e [-]", "", legend=False)
    draw_series(axs[2], x, i, orbits, None, "C2")
    _finish_panel(axs[2], "i [deg]", xl, legend=False)
    for ax in axs:
        ax.ticklabel_format(axis="y", useOffset=False, style="sci", scilimits=(-3, 4))
    _title(fig, title or f"Semimajor axis, eccentricity and inclination of the {body}", orbits)
    return fig


def save(fig, path):
    """Lay out, write at :data:`DPI` and close; returns the path."""
    path = Path(path)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def plot_results(csv_path: str | Path, out_dir: str | Path, d_th_m: float | None = None) -> list[Path]:
    """The run's figures into ``out_dir``: kinematics.png, maneuvers.png, orbit_target.png,
    orbit_chaser.png (those whose variables are recorded), else overview.png.  ``d_th_m``: the
    thruster lever arm of eq (42) (the controller's ``d_th_m``), for the torque's ΔV term."""
    d = read_columns(csv_path)
    out_dir = Path(out_dir)
    if "time" not in d or len(d["time"]) < 2:
        return []
    orbits = run_orbits(d)
    written = []
    if "target.omega_TN_T.x" in d:
        written.append(save(kinematics_figure(d, orbits), out_dir / "kinematics.png"))
    if "controller.F_man_N.x" in d:
        written.append(save(maneuvers_figure(d, orbits, d_th_m), out_dir / "maneuvers.png"))
    for body in ("target", "chaser"):
        if f"{body}.a_m" in d:
            written.append(save(orbit_figure(d, body, orbits), out_dir / f"orbit_{body}.png"))
    if not written:
        x, xl = time_axis(d["time"])
        cols = [k for k in d if k != "time"][:12]
        if cols:
            fig, axs = plt.subplots(len(cols), 1, figsize=(9, 1.8 * len(cols) + 1), sharex=True, squeeze=False)
            for ax, c in zip(axs[:, 0], cols):
                draw_series(ax, x, d[c], orbits, c)
                _finish_panel(ax, c, xl, legend=False)
            written.append(save(fig, out_dir / "overview.png"))
    return written
