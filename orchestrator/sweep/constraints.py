"""The stability gate (sampled-loop spectral radii), the eq 43 constraints and the optimiser's
objective and feasible initial population."""
from __future__ import annotations

import math

from .base import PENALTY, UsageError, _number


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
