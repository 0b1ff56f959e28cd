"""Orbit-averaged curves with a min-max band: how a long run is drawn (run plots and docs figures).

A run of weeks recorded every minute holds tens of thousands of samples per curve; drawn as a
line, any quantity that oscillates once per orbit fills a solid band and hides both its trend and
its range.  The papers' long-run figures (seed 000 Figs 8-15, seed 001 Fig. 16) are read as a
trend per orbit and an envelope, so that is what is drawn here:

* :func:`orbit_number` numbers the samples by orbit: the polar angle of the position in the
  orbit plane, unwrapped, divided by 2 pi (a revolution of the line from the Earth's centre, so
  it works for circular and eccentric orbits alike, and needs no orbital elements);
* :func:`orbit_stats` reduces a signal to one point per orbit: the mean time of the orbit's
  samples, the mean, the minimum and the maximum of the signal over them;
* :func:`cumulative_integral` is the running trapezoid integral of a sampled signal (the
  cumulative Delta-V of one maneuver term from its recorded magnitude).

Pure numpy; drawn by :mod:`orchestrator.plots` (``draw_series``), used by ``run.py``'s plots and
``tools/figures.py``.  Tested against analytic signals in ``tests/test_orbit_bands.py``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

TWO_PI = 2.0 * np.pi
# a run is drawn orbit-averaged when it covers at least this many orbits (fewer: every sample)
MIN_ORBITS_FOR_BANDS = 5


def orbit_number(r_N) -> np.ndarray:
    """Orbit count of each sample: floor of the unwrapped in-plane polar angle over 2 pi.

    .. math:: \\hat k = \\frac{\\sum_j \\vec r_j\\times\\vec r_{j+1}}{|\\cdot|},\\quad
              \\lambda_j = \\operatorname{atan2}(\\vec r_j\\cdot\\hat q,\\ \\vec r_j\\cdot\\hat p),
              \\quad n_j = \\left\\lfloor\\frac{\\lambda_j - \\lambda_0}{2\\pi}\\right\\rfloor

    with :math:`\\hat p = \\hat r_0` and :math:`\\hat q = \\hat k\\times\\hat p` (the plane of the
    motion, from the summed cross products of successive positions, so the sense of the motion
    counts forward).  Requires less than half a revolution between samples (the unwrapping);
    the orbit plane may precess slowly (the angle is measured in the mean plane).

    Parameters
    ----------
    r_N : array_like, shape (n, 3)
        Positions [m] of one body, ECI, at increasing times, n >= 2, not all on one line.

    Returns
    -------
    numpy.ndarray of int, shape (n,)
        0 for the samples of the first revolution, 1 for the second, ... (non-decreasing for a
        prograde sampling).
    """
    r = np.asarray(r_N, dtype=float)
    if r.ndim != 2 or r.shape[1] != 3 or r.shape[0] < 2:
        raise ValueError(f"r_N must have shape (n >= 2, 3), got {r.shape}")
    if not np.all(np.isfinite(r)):
        raise ValueError("r_N must be finite")
    k = np.cross(r[:-1], r[1:]).sum(axis=0)
    nk = np.linalg.norm(k)
    if not nk > 0.0:
        raise ValueError("r_N spans no plane (all positions on one line)")
    k /= nk
    p = r[0] - (r[0] @ k) * k
    p /= np.linalg.norm(p)
    q = np.cross(k, p)
    lam = np.unwrap(np.arctan2(r @ q, r @ p))
    return np.floor((lam - lam[0]) / TWO_PI + 1e-12).astype(int)


@dataclass(frozen=True)
class OrbitStats:
    """One row per orbit (arrays of equal length)."""

    t: np.ndarray       # mean time of the orbit's samples
    mean: np.ndarray    # mean of the signal over the orbit's samples (the recording is uniform)
    lo: np.ndarray      # minimum over the orbit
    hi: np.ndarray      # maximum over the orbit
    count: np.ndarray   # samples in the orbit


def orbit_stats(t, y, number) -> OrbitStats:
    """Per-orbit mean, minimum and maximum of ``y``, placed at the orbit's mean sample time.

    .. math:: \\bar y_k = \\frac1{N_k}\\sum_{n_j = k} y_j,\\quad
              y^-_k = \\min_{n_j = k} y_j,\\quad y^+_k = \\max_{n_j = k} y_j

    The mean of the samples is the orbit average of a uniformly recorded signal (the master
    records at a fixed interval).  The last orbit of a run is usually partial: its statistics
    cover the samples it has.

    Parameters
    ----------
    t, y : array_like, shape (n,)
        Sample times and values (finite; NaN samples are ignored in the statistics).
    number : array_like of int, shape (n,)
        Orbit of each sample (:func:`orbit_number`), non-decreasing.

    Returns
    -------
    OrbitStats
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    number = np.asarray(number)
    if not (t.shape == y.shape == number.shape and t.ndim == 1 and t.size >= 1):
        raise ValueError(f"t, y and number must be 1-D of one length >= 1, got {t.shape}, {y.shape}, "
                         f"{number.shape}")
    if np.any(np.diff(number) < 0):
        raise ValueError("number must be non-decreasing (the samples in time order)")
    starts = np.flatnonzero(np.r_[True, np.diff(number) != 0])
    ok = np.isfinite(y)
    yz = np.where(ok, y, 0.0)
    cnt = np.add.reduceat(ok.astype(int), starts)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.add.reduceat(yz, starts) / cnt
    lo = np.fmin.reduceat(np.where(ok, y, np.nan), starts)
    hi = np.fmax.reduceat(np.where(ok, y, np.nan), starts)
    tm = np.add.reduceat(t, starts) / np.diff(np.r_[starts, t.size])
    return OrbitStats(t=tm, mean=mean, lo=lo, hi=hi, count=cnt)


def cumulative_integral(t, y) -> np.ndarray:
    """Running trapezoid integral :math:`\\int_{t_0}^{t_j} y\\,dt` of a sampled signal, 0 at t_0.

    Parameters
    ----------
    t, y : array_like, shape (n,)
        Increasing times and the values there.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.shape != y.shape or t.ndim != 1:
        raise ValueError(f"t and y must be 1-D of one length, got {t.shape} and {y.shape}")
    if t.size == 0:
        return np.zeros(0)
    return np.r_[0.0, np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(t))]


def run_orbits(d) -> np.ndarray | None:
    """Orbit numbers of a results table's rows from the first body position found in it
    (``target.r_TN_N.*``, else ``chaser.r_CN_N.*``), or None when it has none, spans fewer than
    :data:`MIN_ORBITS_FOR_BANDS` orbits or cannot be numbered (e.g. too sparse a recording)."""
    for base in ("target.r_TN_N", "chaser.r_CN_N"):
        keys = [f"{base}.{c}" for c in "xyz"]
        if all(k in d for k in keys) and len(d[keys[0]]) >= 2:
            try:
                n = orbit_number(np.stack([d[k] for k in keys], 1))
            except ValueError:
                return None
            if n[-1] >= MIN_ORBITS_FOR_BANDS and np.all(np.diff(n) >= 0):
                return n
            return None
    return None
