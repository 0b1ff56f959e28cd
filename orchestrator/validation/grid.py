"""The stability grid and the perturbation runs of docs/validation.md: temporary variants of the
ariane4 and sphere2d cases (:func:`make_variant`: parameter overrides), co-simulated (:func:`run_ssp`) and classified
against the sampled-data verdicts of orchestrator/sampled.py.
"""
from __future__ import annotations

import json
import math
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from orchestrator import linear2d, sampled
from orchestrator.results_csv import read_columns
from orchestrator.validation.rows import FIT_TOL_S, FIT_TOL_W, ROOT, Row, fit_damped_mode

# --- stability grid: the sampled-data verdict against real co-simulation runs ---------------------

@dataclass(frozen=True)
class GridPoint:
    """One co-simulation of a variant of an SSP case (make_variant).

    ``tau_m``/``delay``/``law``: controller parameters (None keeps the case's); ``h``: the
    communication step (run.py --step); ``stop``: horizon [s], long enough for the predicted
    growth or decay (ln rho / h) to show; ``interval``: recording interval [s].
    """
    case: str
    label: str
    h: float
    delay: float
    tau_m: tuple
    stop: float
    interval: float
    law: int | None = None


#: The grid of the report: the paper's gains, our stable gains, points on each side of rho = 1.
#: Every run starts perturbed: chaser 1 cm further along the line of sight, coil axis rotated by
#: 0.5 mrad about the orbit normal (GRID_DISPLACEMENT_M, GRID_ROTATION_RAD); chi_cm = 0.
GRID = (
    GridPoint("ariane4", "our stable gains", 1.0, 2.0, (20, 12, 700, 10, 6), 3000, 1.0),
    GridPoint("ariane4", "paper's distance gains", 1.0, 2.0, (20, 2000, 700, 10, 6), 3000, 1.0),
    GridPoint("ariane4", "paper's distance gains, no delay", 1.0, 0.0, (20, 2000, 700, 10, 6), 6000, 1.0),
    GridPoint("ariane4", "τ_m2 below its limit (159 s)", 1.0, 2.0, (20, 120, 700, 10, 6), 4000, 1.0),
    GridPoint("ariane4", "τ_m2 above its limit (159 s)", 1.0, 2.0, (20, 200, 700, 10, 6), 4000, 1.0),
    GridPoint("ariane4", "paper's gains, cosine law (eq 36)", 1.0, 2.0, (20, 2000, 700, 2, 1e-4), 3000, 1.0, 0),
    GridPoint("ariane4", "paper's pointing gains, vector law", 1.0, 2.0, (20, 12, 700, 2, 1e-4), 200, 1.0),
    GridPoint("ariane4", "τ_m5 above its limit (1.7 s)", 1.0, 2.0, (20, 12, 700, 10, 2), 1000, 1.0),
    GridPoint("ariane4", "τ_m5 below its limit (1.7 s)", 1.0, 2.0, (20, 12, 700, 10, 1.5), 1000, 1.0),
    GridPoint("ariane4", "our stable gains, h = 2 s", 2.0, 2.0, (20, 12, 700, 10, 6), 3000, 2.0),
    GridPoint("sphere2d", "paper's gains, h = 0.01 s", 0.01, 0.0, (5, 1000, 500, 0.1, 0.1), 300, 0.05),
    GridPoint("sphere2d", "paper's gains, h = 0.25 s", 0.25, 0.0, (5, 1000, 500, 0.1, 0.1), 50, 0.25),
    GridPoint("sphere2d", "delay below the pointing limit", 0.01, 0.05, (5, 2, 500, 0.1, 0.1), 20, 0.01),
    GridPoint("sphere2d", "delay above the pointing limit", 0.01, 0.08, (5, 2, 500, 0.1, 0.1), 20, 0.01),
    GridPoint("sphere2d", "1 s delay, damped distance loop", 0.1, 1.0, (5, 2, 500, 10, 6), 200, 0.1),
    GridPoint("sphere2d", "1 s delay, paper's distance gains", 0.1, 1.0, (5, 1000, 500, 10, 6), 200, 0.1),
)
#: The subset run by tests/test_stability_grid.py (indices into GRID).
GRID_TEST = (1, 3, 4, 6, 10, 11)
GRID_DISPLACEMENT_M = 0.01
GRID_ROTATION_RAD = 5e-4


@dataclass(frozen=True)
class Variant:
    """A case run with some parameters replaced: ``ssp`` the case's archive (ssp/<case>.ssp),
    ``sets`` the ``COMPONENT.VARIABLE=VALUE`` assignments that run.py applies on top of its
    parameter bindings (``--set``, ``ssp.apply_overrides``)."""
    ssp: Path
    sets: tuple


def case_parameters(case) -> dict:
    """``{"component.variable": value}`` of the parameters bound in ``ssp/<case>.ssp`` (ssp.load)."""
    from orchestrator.ssp import load
    with tempfile.TemporaryDirectory(prefix="eddybrake-variant-") as tmp:
        st = load(ROOT / "ssp" / f"{case}.ssp", extract_dir=tmp)
    return {f"{c.name}.{n}": p.value for c in st.components.values() for n, p in c.parameters.items()}


def make_variant(case, *, tau_m=None, delay=None, law=None, chi_cm=0.0,
                 displacement_m=0.0, rotation_rad=0.0) -> Variant:
    """A variant of ``ssp/<case>.ssp``: the case with parameter overrides.

    ``tau_m`` (5 values), ``delay``, ``law``, ``chi_cm`` replace the controller's parameters
    (None keeps them).  ``displacement_m`` moves the chaser along the line of sight
    :math:`\\hat u = (r_C - r_T)/|r_C - r_T|` (the distance grows by it; velocity unchanged);
    ``rotation_rad`` turns the chaser's initial attitude about the orbit normal
    :math:`\\hat n = r_T\\times v_T/|\\cdot|` (N frame): :math:`q_{CN}' = q(\\hat n, \\alpha)\\,q_{CN}`.
    Every assignment is checked against the FMUs by ``ssp.apply_overrides`` here (SSPError).
    """
    from eddybrake import vec
    from orchestrator.ssp import apply_overrides, load
    sets = {}
    if tau_m is not None:
        if len(tau_m) != 5:
            raise ValueError(f"tau_m must have 5 values, got {len(tau_m)}")
        for i, v in enumerate(tau_m, 1):
            sets[f"controller.tau_m{i}"] = float(v)
    if delay is not None:
        sets["controller.delay_s"] = float(delay)
    if law is not None:
        sets["controller.pointing_law"] = int(law)
    if chi_cm is not None:
        sets["controller.chi_cm"] = float(chi_cm)
    if displacement_m or rotation_rad:
        par = case_parameters(case)
        rC = tuple(float(par[f"chaser.r0_CN_N.{a}"]) for a in "xyz")
        rT = tuple(float(par[f"target.r0_TN_N.{a}"]) for a in "xyz")
        vT = tuple(float(par[f"target.v0_TN_N.{a}"]) for a in "xyz")
        if displacement_m:
            u = vec.unit(vec.sub(rC, rT))
            for a, x in zip("xyz", vec.axpy(displacement_m, u, rC)):
                sets[f"chaser.r0_CN_N.{a}"] = x
        if rotation_rad:
            q = tuple(float(par[f"chaser.q0_CN_{a}"]) for a in "wxyz")
            qr = vec.quat_from_axis_angle(vec.unit(vec.cross(rT, vT)), rotation_rad)
            for a, x in zip("wxyz", vec.quat_normalize(vec.quat_mul(qr, q))):
                sets[f"chaser.q0_CN_{a}"] = x
    variant = Variant(ROOT / "ssp" / f"{case}.ssp", tuple(f"{k}={v!r}" for k, v in sets.items()))
    with tempfile.TemporaryDirectory(prefix="eddybrake-variant-") as tmp:
        apply_overrides(load(variant.ssp, extract_dir=tmp), list(variant.sets))
    return variant


def run_ssp(ssp, out_dir, stop, step=None, interval=None, conditions=True):
    """orchestrator.run.main on an .ssp or a :class:`Variant` (its ``sets`` passed as ``--set``);
    returns (exit code, summary, results.csv path)."""
    from orchestrator import run
    sets = ()
    if isinstance(ssp, Variant):
        ssp, sets = ssp.ssp, ssp.sets
    args = [str(ssp), "--stop-time", repr(float(stop)), "--no-plots", "--quiet",
            "--output-dir", str(out_dir)]
    for a in sets:
        args += ["--set", a]
    if step is not None:
        args += ["--step", repr(float(step))]
    if interval is not None:
        args += ["--output-interval", repr(float(interval))]
    if not conditions:
        args.append("--no-case-conditions")
    rc = run.main(args)
    return rc, json.loads((Path(out_dir) / "summary.json").read_text()), Path(out_dir) / "results.csv"


def envelope_ratio(t, y, period, detrend=True):
    """Growth of the oscillation envelope over a run.

    y minus its centred moving average over one ``period`` (when ``detrend``) is cut into
    windows of one period (at least 5 samples); env_k = max |.| in window k.  Returns
    dict(ratio = env_last / env_first, rate = ln(ratio) / (t_last - t_first) [1/s]) with the
    first window the second one of the run (the first holds the start of the delayed loop).
    """
    t, y = np.asarray(t, float), np.asarray(y, float)
    ok = np.isfinite(y)
    t, y = t[ok], y[ok]
    dt = float(np.median(np.diff(t)))
    n = max(5, int(round(period / dt)))
    if detrend and len(y) > 3 * n:
        kern = np.ones(n) / n
        trend = np.convolve(y, kern, mode="same")
        trend[: n // 2] = trend[n // 2]
        trend[-(n // 2) - 1:] = trend[-(n // 2) - 1]
        r = y - trend
    else:
        r = y
    nw = len(r) // n
    if nw < 3:
        return {"ratio": float("nan"), "rate": float("nan"), "windows": nw}
    env = np.array([np.max(np.abs(r[i * n:(i + 1) * n])) for i in range(nw)])
    tc = np.array([t[i * n + n // 2] for i in range(nw)])
    first, last = 1, nw - 1
    if detrend and nw > 4:                  # the moving average is one-sided at the ends
        last = nw - 2
    ratio = float(env[last] / env[first]) if env[first] > 0 else float("inf")
    return {"ratio": ratio, "rate": math.log(ratio) / (tc[last] - tc[first]) if ratio > 0 else
            float("-inf"), "windows": nw}


def _case_law(case) -> int:
    return int(case_parameters(case)["controller.pointing_law"])


def _mode(k, c, h, delay):
    """Dominant discrete pole of a loop: (rho, sigma = ln rho / h [1/s], omega = arg z / h)."""
    z = np.linalg.eigvals(sampled.closed_loop_matrix(k, c, h, delay))
    zi = z[np.argmax(np.abs(z))]
    return float(abs(zi)), math.log(abs(zi)) / h, abs(float(np.angle(zi))) / h


def grid_point(p: GridPoint, work_dir) -> dict:
    """Build, run and classify one grid point; compare with the sampled-data verdict."""
    wd = Path(work_dir) / f"grid_{p.case}_{abs(hash(p)) % 10 ** 8}"
    wd.mkdir(parents=True, exist_ok=True)
    ssp = make_variant(p.case, tau_m=p.tau_m, delay=p.delay, law=p.law, chi_cm=0.0,
                       displacement_m=GRID_DISPLACEMENT_M, rotation_rad=GRID_ROTATION_RAD)
    t0 = time.perf_counter()
    rc, summ, csv_path = run_ssp(ssp, wd / "run", p.stop, p.h, p.interval)
    wall = time.perf_counter() - t0
    col = read_columns(csv_path, ("controller.eps_r", "controller.pointing_angle_deg"))
    g = sampled.loop_gains(p.tau_m)
    out = {"point": p, "rc": rc, "stop_kind": summ.get("stop_kind"), "stop_reason": summ.get("stop_reason"),
           "t_end": float(summ.get("sim_time_s", col["time"][-1])), "wall_s": wall, "loops": {},
           "series": (col["time"], col["controller.eps_r"], np.radians(col["controller.pointing_angle_deg"]))}
    failed = summ.get("stop_kind") == "failure" or rc not in (0, 3)
    reason = str(summ.get("stop_reason") or "")
    law = p.law if p.law is not None else _case_law(p.case)
    if law == 0:   # cosine law: linearised at the initial pointing angle (sampled.cosine_law_gains)
        g["pointing"] = sampled.cosine_law_gains(p.tau_m[3], p.tau_m[4], GRID_ROTATION_RAD)
    for loop, key, scale in (("distance", "controller.eps_r", 1.0),
                             ("pointing", "controller.pointing_angle_deg", math.pi / 180)):
        rho, sigma, omega = _mode(*g[loop], p.h, p.delay)
        period = 2 * math.pi / omega if omega > 1e-12 else p.stop / 10
        period = min(period, p.stop / 8)
        env = envelope_ratio(col["time"], col[key] * scale, period, detrend=(loop == "distance"))
        grows = None if not math.isfinite(env["ratio"]) else bool(env["ratio"] > 1.0)
        named = failed and f"lost {loop} control" in reason
        out["loops"][loop] = {"rho": rho, "sigma": sigma, "omega": omega, "predicted_stable": rho < 1.0,
                              "ratio": env["ratio"], "rate": env["rate"], "grows": grows,
                              "failed_on": bool(named)}
    L = out["loops"]
    pred_stable = all(v["predicted_stable"] for v in L.values())
    cosim_stable = not failed and not any(v["grows"] for v in L.values())
    # which loop goes unstable in the co-simulation: the one the failure condition names, else the
    # fastest-growing envelope; it must be one the sampled analysis calls unstable
    named = [k for k, v in L.items() if v["failed_on"]]
    growing = [k for k, v in L.items() if v["grows"]]
    culprit = named[0] if named else (max(growing, key=lambda k: L[k]["rate"]) if growing else None)
    out.update(predicted_stable=pred_stable, cosim_stable=cosim_stable, culprit=culprit,
               pointing_law=law,
               match=(pred_stable == cosim_stable) and
               (cosim_stable or (culprit is not None and not L[culprit]["predicted_stable"])))
    return out


def stability_grid(work_dir, points=GRID) -> list:
    """Run every grid point (see GRID); a list of grid_point results."""
    return [grid_point(p, work_dir) for p in points]


def _grid_behaviour(r):
    parts = []
    for loop, sym in (("distance", "ε_r"), ("pointing", "ψ")):
        v = r["loops"][loop]
        if math.isfinite(v["ratio"]):
            parts.append(f"{sym} envelope ×{v['ratio']:.3g}, rate {v['rate']:+.3g}/s (ln ρ/h = "
                         f"{v['sigma']:+.3g}/s)")
        else:
            parts.append(f"{sym}: run too short for an envelope (ln ρ/h = {v['sigma']:+.3g}/s)")
    s = "; ".join(parts)
    head = (f"failure at {r['t_end']:g} s ({r['stop_reason']})" if r["stop_kind"] == "failure"
            else f"ran {r['t_end']:g} s")
    if r["culprit"]:
        head += f", unstable loop: {r['culprit']}"
    floor = [sym for loop, sym in (("distance", "ε_r"), ("pointing", "ψ"))
             if r["loops"][loop]["predicted_stable"] and math.isfinite(r["loops"][loop]["rate"])
             and r["loops"][loop]["rate"] > 0.5 * r["loops"][loop]["sigma"]]
    if floor:
        s += (f" ({', '.join(floor)}: decays onto the forced offset of the eddy force/torque, so the "
              "measured rate is slower than ln ρ/h)")
    return head + "; " + s


def rows_grid(results) -> list:
    """One report row per grid point (sampled verdict vs co-simulated behaviour)."""
    rows = []
    for r in results:
        p = r["point"]
        d, q = r["loops"]["distance"], r["loops"]["pointing"]
        law = {0: "cosine law at ψ = 0.5 mrad", 1: "linear law", 2: "vector law"}.get(r["pointing_law"], "")
        pred = (f"ρ_dist = {d['rho']:.6g}, ρ_point = {q['rho']:.6g} ({law}) → "
                f"{'stable' if r['predicted_stable'] else 'UNSTABLE'}")
        rows.append(Row(f"stability grid, {p.case}: {p.label}; h = {p.h:g} s, τ = {p.delay:g} s, "
                        f"τ_m = ({', '.join(f'{x:g}' for x in p.tau_m)}) s",
                        pred, f"co-simulation {'stable' if r['cosim_stable'] else 'UNSTABLE'}",
                        status="pass" if r["match"] else "fail", kind="check",
                        explanation=_grid_behaviour(r) + ". 'paper' column: the sampled-data verdict "
                        "(orchestrator/sampled.py; the continuous analysis calls every point stable). "
                        "Run started 1 cm off along the line of sight and 0.5 mrad off in pointing, "
                        "χ = 0; envelope = max |signal| per period of the dominant sampled pole, "
                        "last vs second window."))
    return rows


# --- small perturbations of sphere2d about its equilibrium -----------------------------------------

def perturbation_runs(work_dir, stop_r=600.0, stop_theta=4.0):
    """sphere2d started 1 cm off along the line of sight, and 0.5 mrad off in pointing.

    Returns dict with the fitted distance mode (eps_r, fit_damped_mode over 0..stop_r) and
    pointing mode (eps_theta, A e^{σt}cos(ωt+φ) + c over 0..stop_theta), the continuous roots of
    eq 68 (linear2d) and the sampled-data roots (h, hold) of the same loops.
    """
    from scipy.optimize import curve_fit
    wd = Path(work_dir)
    case = ROOT / "ssp" / "sphere2d"
    p = linear2d.params_from_ssp(case)
    r = linear2d.roots(p)
    lin_r = [z for z in r if 0.1 < z.imag < 1][0]
    lin_t = [z for z in r if z.imag > 1][0]
    from orchestrator.ssp import load
    h = float(load(case, check_fmus=False).step_size)
    g = sampled.loop_gains(p.tau_m)
    _, s_r, w_r = _mode(*g["distance"], h, 0.0)
    _, s_t, w_t = _mode(*g["pointing"], h, 0.0)
    out = {"h": h, "lin_r": lin_r, "lin_t": lin_t, "samp_r": complex(s_r, w_r), "samp_t": complex(s_t, w_t)}
    ssp = make_variant("sphere2d", chi_cm=None, displacement_m=0.01)
    _, _, csv_path = run_ssp(ssp, wd / "sphere2d_dr_run", stop_r, None, 0.1)
    c = read_columns(csv_path, ("controller.eps_r",))
    out["fit_r"] = fit_damped_mode(c["time"], c["controller.eps_r"], lin_r.imag)
    out["data_r"] = (c["time"], c["controller.eps_r"])
    ssp = make_variant("sphere2d", chi_cm=None, rotation_rad=5e-4)
    _, _, csv_path = run_ssp(ssp, wd / "sphere2d_dtheta_run", stop_theta, None, h)
    c = read_columns(csv_path, ("controller.eps_theta",))
    t, e = c["time"], c["controller.eps_theta"]
    f = lambda t, A, s, w, ph, c0: A * np.exp(s * t) * np.cos(w * t + ph) + c0  # noqa: E731
    best = None
    for ph0 in (0.0, 1.5, 3.0, -1.5):
        try:
            prm, _ = curve_fit(f, t, e, p0=(e[0], lin_t.real, lin_t.imag, ph0, 0.0), maxfev=20000)
        except RuntimeError:
            continue
        res = float(np.sum((f(t, *prm) - e) ** 2))
        if best is None or res < best[0]:
            best = (res, prm)
    A, s_, w, ph, c0 = best[1]
    out["fit_t"] = {"A": float(A), "s": float(s_), "w": float(abs(w)), "ph": float(ph), "c": float(c0)}
    out["data_t"] = (t, e)
    return out


#: Tolerances of the fitted pointing mode (relative; tests/test_stability_grid.py uses them).
FIT_TOL_W_THETA, FIT_TOL_S_THETA = 0.01, 0.02


def rows_perturbation(pr) -> list:
    rows = []
    fr, ft = pr["fit_r"], pr["fit_t"]
    lr, lt, sr, st = pr["lin_r"], pr["lin_t"], pr["samp_r"], pr["samp_t"]
    h = pr["h"]
    rows.append(Row("sphere2d, 1 cm along the line of sight: ε_r frequency vs the linear root [rad/s]",
                    lr.imag, fr["w"], tol=FIT_TOL_W, explanation="Perturbed run (chaser r0 moved "
                    "1 cm along u_r); fit_damped_mode over 0–600 s. 'paper' column: eq 68's root "
                    f"(paper: 0.2). Sampled-data root (h = {h:g} s): {sr.imag:.6g} rad/s."))
    rows.append(Row("same run: ε_r damping vs the continuous root −1/(2τ_m2) [1/s]", lr.real, fr["s"],
                    tol=FIT_TOL_S, explanation="Paper: −5e-4. Fails as the run's own transient does: "
                    "the hold over h shifts σ by k h/4 = +1e-4 (next row)."))
    rows.append(Row(f"same run: ε_r damping vs the sampled-data root (h = {h:g} s, hold) [1/s]", sr.real,
                    fr["s"], tol=FIT_TOL_S, kind="check", explanation="'paper' column: ln|z|/h of the sampled "
                    "distance loop (orchestrator/sampled.py)."))
    rows.append(Row("sphere2d, coil axis 0.5 mrad off about the orbit normal: ε_θ frequency vs the "
                    "linear root [rad/s]", lt.imag, ft["w"], tol=FIT_TOL_W_THETA,
                    explanation="Fit of A e^{σt}cos(ωt+φ) + c to the co-simulated ε_θ over 0–4 s "
                    f"(law 1, eq 52). Paper: 8.7 (−4.9 ± 8.7i). The sampled loop rings at "
                    f"{st.imag:.4g} rad/s (next row)."))
    rows.append(Row(f"same run: ε_θ frequency vs the sampled-data root (h = {h:g} s) [rad/s]", st.imag,
                    ft["w"], tol=FIT_TOL_W_THETA, kind="check", explanation="'paper' column: arg z / h of the "
                    "sampled pointing loop (τ_m4 = τ_m5 = 0.1 s); the hold raises the frequency by "
                    "≈3 %: the continuous root does not describe the co-simulated ring, the sampled one does."))
    rows.append(Row("same run: ε_θ damping vs the linear root [1/s]", lt.real, ft["s"], tol=FIT_TOL_S_THETA,
                    explanation="Paper: −4.9 (truncated −5). At h = 0.01 s the hold barely moves the "
                    "damping of this mode (next row)."))
    rows.append(Row(f"same run: ε_θ damping vs the sampled-data root (h = {h:g} s) [1/s]", st.real, ft["s"],
                    tol=FIT_TOL_S_THETA, kind="check",
                    explanation="'paper' column: ln|z|/h of the sampled pointing loop."))
    return rows
