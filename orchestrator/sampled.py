#!/usr/bin/env python3
"""Discrete-time analysis of the Eddy Brake PD loops as the co-simulation runs them.

The paper's linear analysis (seed 000 eqs 67-68) is continuous.  The co-simulation samples the
sensed state every communication step h, holds the command over the step (zero-order hold), and
the controller FMU delays it by tau (eq 47) and hands the chaser the *average* of the delayed
held signal over each step (``eddybrake.guidance.DelayLine.average``).  This module builds that
loop as python-control discrete-time objects for each 1-DOF loop:

* **distance** (eq 39): :math:`\\ddot\\epsilon_r = -\\epsilon_r/\\tau_{m1}^2 - \\dot\\epsilon_r/\\tau_{m2}`;
* **pointing, linear law** (eqs 41, 52, 57): :math:`\\ddot\\epsilon_\\theta = -\\epsilon_\\theta/\\tau_{m4}^2
  - \\dot\\epsilon_\\theta/\\tau_{m5}` (the vector law of the stable cases is the same loop per axis,
  also at theta_d != 0: toward guidance.desired_coil_axis the error m_c x m_d linearises the same);
* **pointing, cosine law** (eqs 36, 38, 41) linearised at a pointing angle psi: stiffness
  :math:`(\\sin^2\\psi + (1-\\cos\\psi)\\cos\\psi)/\\tau_{m4}^2`, damping :math:`\\sin^2\\psi/\\tau_{m5}`
  (the torque axis :math:`\\hat m_c\\times\\vec u_r` carries a sin psi; SEED-NOTES fact 2 and 4).

Plant :math:`\\dot x = A x + B u` with x = (error, rate), A = [[0, 1], [0, 0]], B = (0, 1),
feedback :math:`u_k = -K x_k`, K = (k, c).  Delay :math:`\\tau = D h + \\delta`, 0 <= delta < h.

* ``hold="average"`` (the co-simulation): the plant gets, over step k, the constant
  :math:`\\bar u_k = (\\delta/h) u_{k-D-1} + (1-\\delta/h) u_{k-D}`; exact ZOH discretisation
  :math:`x_{k+1} = \\Phi x_k + \\Gamma\\bar u_k` (``control.c2d``).
* ``hold="exact"``: the true delayed ZOH signal (u_{k-D-1} over the first delta of the step,
  u_{k-D} after), :math:`x_{k+1} = \\Phi x_k + \\Gamma_1 u_{k-D-1} + \\Gamma_0 u_{k-D}` with
  :math:`\\Gamma_0 = \\int_0^{h-\\delta}e^{As}B\\,ds`, :math:`\\Gamma_1 = e^{A(h-\\delta)}\\int_0^\\delta e^{As}B\\,ds`
  (Åström & Wittenmark, *Computer-Controlled Systems*, §2.3); the model of
  ``eddybrake.guidance.sampled_pd_loop_characteristic_polynomial``.
* ``method="pade"``: the continuous loop with a Padé approximant of :math:`e^{-s\\tau}` and of
  the hold, discretised by ``control.c2d`` (a check only; it is not exact).

Verdict: spectral radius of the closed loop (< 1 stable) and, from the open loop
:math:`L(z) = K (zI-\\Phi)^{-1}\\Gamma\\,z^{-D}\\ldots`, gain and phase margins
(``control.stability_margins``).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.linalg

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    __package__ = "orchestrator"
    import orchestrator  # noqa: F401,E402  (puts src/ on sys.path)

__all__ = ["split_delay", "open_loop", "closed_loop_matrix", "spectral_radius", "margins",
           "LoopVerdict", "loop_verdict", "loop_gains", "cosine_law_gains",
           "cosine_law_critical_angle", "case_verdicts", "simulate_loop"]

_A = np.array([[0.0, 1.0], [0.0, 0.0]])
_B = np.array([[0.0], [1.0]])


def split_delay(delay: float, h: float) -> tuple[int, float]:
    """tau = D h + delta with D integer, 0 <= delta < h (delta snapped to 0 within 1e-9 h)."""
    if not (h > 0 and math.isfinite(h)):
        raise ValueError(f"h must be > 0 s and finite, got {h}")
    if not (delay >= 0 and math.isfinite(delay)):
        raise ValueError(f"delay must be >= 0 s and finite, got {delay}")
    D = int(math.floor(delay / h + 1e-9))
    delta = delay - D * h
    if abs(delta) < 1e-9 * h:
        delta = 0.0
    return D, max(delta, 0.0)


def _gammas(h: float, delta: float):
    """Phi, Gamma_0 (over h - delta), Gamma_1 (over delta, propagated) for the double integrator."""
    n = 2
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = _A
    M[:n, n:] = _B

    def phi_gam(t):
        E = scipy.linalg.expm(M * t)
        return E[:n, :n], E[:n, n:]

    Phi, _ = phi_gam(h)
    Phi_r, G0 = phi_gam(h - delta)
    _, Gd = phi_gam(delta)
    return Phi, G0, Phi_r @ Gd


def closed_loop_matrix(k: float, c: float, h: float, delay: float, hold: str = "average") -> np.ndarray:
    """Closed-loop transition matrix of the sampled, held, delayed PD loop.

    State :math:`(x_k, v_k, u_{k-1}, \\dots, u_{k-D-1})` (the u-part is empty when D = 0 and
    delta = 0).  Its eigenvalues are the loop's poles.

    Parameters
    ----------
    k, c : float
        Stiffness [1/s^2] and damping [1/s] of :math:`u = -k x - c\\dot x`.
    h, delay : float
        Step and delay [s].
    hold : {"average", "exact"}
        How the delayed held signal reaches the plant (module docstring).
    """
    D, delta = split_delay(delay, h)
    K = np.array([[k, c]])
    if hold == "average":
        Phi, G, _ = _gammas(h, 0.0)
        w_old, w_new = delta / h, 1.0 - delta / h
        G_new, G_old = G * w_new, G * w_old
    elif hold == "exact":
        Phi, G_new, G_old = _gammas(h, delta)
    else:
        raise ValueError(f"hold must be 'average' or 'exact', got {hold!r}")
    nu = D + 1 if delta > 0 else D        # stored past commands u_{k-1} .. u_{k-nu}
    n = 2 + nu
    F = np.zeros((n, n))
    F[:2, :2] = Phi
    # u_j = -K x_j ; plant input at step k uses u_{k-D} (weight new) and u_{k-D-1} (weight old)
    def add_u(lag, G):
        if lag == 0:
            F[:2, :2] += -G @ K
        else:
            F[:2, 2 + lag - 1] += G[:, 0]
    add_u(D, G_new)
    if delta > 0:
        add_u(D + 1, G_old)
    if nu:
        F[2, :2] = -K[0]                  # new u_{k} becomes u_{(k+1)-1}
        for i in range(1, nu):
            F[2 + i, 2 + i - 1] = 1.0
    return F


def spectral_radius(k, c, h, delay, hold="average") -> float:
    """max |eig| of :func:`closed_loop_matrix` (< 1: asymptotically stable)."""
    return float(np.max(np.abs(np.linalg.eigvals(closed_loop_matrix(k, c, h, delay, hold)))))


def open_loop(k: float, c: float, h: float, delay: float, method: str = "average"):
    """Discrete open loop L (command u_k -> feedback K x_k) as a ``control`` transfer function.

    ``method``: "average" (the co-simulation), "exact" (true delayed ZOH), or "pade" (continuous
    :math:`K(sI-A)^{-1}B` times a 6th-order Padé approximant of :math:`e^{-s\\tau}`, discretised by
    ``control.c2d`` with ZOH; a check).  The closed loop is ``control.feedback(L, 1)`` and its
    poles equal the eigenvalues of :func:`closed_loop_matrix` (up to pole-zero cancellations).
    """
    import control
    D, delta = split_delay(delay, h)
    Kc = np.array([[k, c]])
    if method == "pade":
        P = control.ss(_A, _B, Kc, 0)
        num, den = control.pade(delay, 6) if delay > 0 else ([1.0], [1.0])
        Lc = control.tf(num, den) * control.tf(P)
        return control.c2d(Lc, h, method="zoh")
    Pd = control.c2d(control.ss(_A, _B, Kc, 0), h, method="zoh")
    if method == "average":
        w = delta / h
        hold = control.tf([1.0 - w, w], [1.0, 0.0], h)     # (1-w) + w z^-1
        L = control.tf(Pd) * hold
    elif method == "exact":
        Phi, G0, G1 = _gammas(h, delta)
        # x_{k+1} = Phi x_k + G0 u_k + G1 u_{k-1}: state (x, u_{k-1})
        Aa = np.block([[Phi, G1], [np.zeros((1, 2)), np.zeros((1, 1))]])
        Ba = np.vstack([G0, [[1.0]]])
        Ca = np.hstack([Kc, [[0.0]]])
        L = control.tf(control.ss(Aa, Ba, Ca, 0, h))
    else:
        raise ValueError(f"method must be 'average', 'exact' or 'pade', got {method!r}")
    if D:
        L = L * control.tf([1.0], [1.0] + [0.0] * D, h)
    return L


def margins(k, c, h, delay, method="average", n_freq=20000) -> dict:
    """Gain margin (factor), phase margin [deg], delay margin [s] of the open loop L(z).

    Evaluated on the unit circle :math:`z = e^{j\\omega h}`, :math:`\\omega` from 1e-7/h to pi/h
    (log grid).  A PD loop on a double integrator has :math:`|L| \\to \\infty` and phase
    -180 deg as :math:`\\omega \\to 0`, so only the *upper* margins are meaningful: phase margin
    at the highest gain crossover (|L| = 1), gain margin 1/|L| at the first phase crossover
    (-180 deg) above it, delay margin PM/omega_c.  Reported only for a stable loop (spectral
    radius < 1); ``control.stability_margins`` is not used because its polynomial and FRD methods
    are unreliable for these lightly damped loops with a double pole at z = 1.
    """
    if spectral_radius(k, c, h, delay) >= 1.0:
        return {"gain_margin": None, "phase_margin_deg": None, "w_gain_crossover_rad_s": None,
                "delay_margin_s": None, "note": "unstable: margins not meaningful"}
    L = open_loop(k, c, h, delay, method)
    w = np.logspace(math.log10(1e-7 / h), math.log10(math.pi / h), n_freq)
    val = np.asarray(L(np.exp(1j * w * h)), dtype=complex).ravel()
    mag = np.abs(val)
    ph = np.unwrap(np.angle(val))
    # shift so that the low-frequency phase is -180 deg (double integrator)
    ph = ph - 2 * np.pi * np.round((ph[0] + np.pi) / (2 * np.pi))
    cross = np.nonzero((mag[:-1] >= 1.0) & (mag[1:] < 1.0))[0]
    if len(cross) == 0:
        return {"gain_margin": None, "phase_margin_deg": None, "w_gain_crossover_rad_s": None,
                "delay_margin_s": None, "note": "no gain crossover"}
    i = cross[-1]
    f = (0.0 - math.log(mag[i])) / (math.log(mag[i + 1]) - math.log(mag[i]))
    wc = w[i] * (w[i + 1] / w[i]) ** f
    phc = ph[i] + f * (ph[i + 1] - ph[i])
    pm = math.degrees(phc) + 180.0
    gm = float("inf")
    pc = np.nonzero((ph[i:-1] > -np.pi) & (ph[i + 1:] <= -np.pi))[0]
    if len(pc):
        j = i + pc[0]
        gm = float(1.0 / mag[j])
    return {"gain_margin": gm, "phase_margin_deg": pm, "w_gain_crossover_rad_s": wc,
            "delay_margin_s": math.radians(pm) / wc if pm > 0 else 0.0}


@dataclass
class LoopVerdict:
    loop: str
    k: float
    c: float
    h: float
    delay: float
    rho: float              #: spectral radius, co-simulation hold
    rho_exact: float        #: spectral radius, exact delayed ZOH
    rho_guidance: float     #: eddybrake.guidance.sampled_pd_loop_spectral_radius (exact model)
    continuous_stable: bool  #: the paper's continuous verdict (no hold, no delay)
    margins: dict

    @property
    def stable(self) -> bool:
        return self.rho < 1.0

    @property
    def e_fold_s(self) -> float | None:
        """Time for a factor e of growth (rho > 1) or decay (rho < 1) [s]."""
        if self.rho == 1.0:
            return None
        return self.h / abs(math.log(self.rho))

    def as_dict(self):
        d = dict(self.__dict__)
        d["stable"] = self.stable
        d["e_fold_s"] = self.e_fold_s
        return d


def loop_verdict(loop: str, k: float, c: float, h: float, delay: float) -> LoopVerdict:
    """All verdicts for one PD loop (u = -k x - c x')."""
    from eddybrake.guidance import sampled_pd_loop_spectral_radius
    try:
        m = margins(k, c, h, delay)
    except Exception as exc:  # pragma: no cover - margins are informative only
        m = {"error": str(exc)}
    return LoopVerdict(loop, k, c, h, delay, spectral_radius(k, c, h, delay, "average"),
                       spectral_radius(k, c, h, delay, "exact"),
                       sampled_pd_loop_spectral_radius(k, c, h, delay),
                       bool(k > 0 and c > 0), m)


def loop_gains(tau_m) -> dict:
    """(k, c) of the distance loop (tau_m1, tau_m2) and the linear pointing loop (tau_m4, tau_m5)."""
    t1, t2, t3, t4, t5 = tau_m
    return {"distance": (1.0 / t1 ** 2, 1.0 / t2), "pointing": (1.0 / t4 ** 2, 1.0 / t5)}


def cosine_law_gains(tau_m4: float, tau_m5: float, psi: float) -> tuple[float, float]:
    """Effective (k, c) of the cosine pointing law (eqs 36, 38, 41) linearised at angle psi [rad].

    .. math:: \\tau = I(\\epsilon_\\theta/\\tau_{m4}^2 + \\dot\\epsilon_\\theta/\\tau_{m5})\\sin\\psi,\\quad
              \\epsilon_\\theta = 1-\\cos\\psi,\\ \\dot\\epsilon_\\theta = \\sin\\psi\\,\\dot\\psi
              \\Rightarrow k = \\frac{d}{d\\psi}[(1-\\cos\\psi)\\sin\\psi]/\\tau_{m4}^2,\\ c = \\sin^2\\psi/\\tau_{m5}
    """
    s, co = math.sin(psi), math.cos(psi)
    return (s * s + (1.0 - co) * co) / tau_m4 ** 2, s * s / tau_m5


def cosine_law_critical_angle(tau_m4, tau_m5, h, delay, hi=math.radians(10.0)) -> float:
    """Smallest pointing angle psi [rad] at which the linearised cosine-law loop becomes unstable
    (bisection on the spectral radius; the loop is marginal at psi -> 0)."""
    lo = 1e-6
    if spectral_radius(*cosine_law_gains(tau_m4, tau_m5, hi), h, delay) < 1.0:
        return float("inf")
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if spectral_radius(*cosine_law_gains(tau_m4, tau_m5, mid), h, delay) < 1.0:
            lo = mid
        else:
            hi = mid
    return hi


def case_verdicts(ssp_path) -> dict:
    """Verdicts of the distance and pointing loops for an SSP case (its tau_m, step, delay, law)."""
    from orchestrator.ssp import load
    s = load(ssp_path, check_fmus=False)
    ctl = s.components["controller"].parameters
    tau_m = [float(ctl[f"tau_m{i}"].value) for i in range(1, 6)]
    delay = float(ctl["delay_s"].value)
    law = int(ctl["pointing_law"].value)
    h = float(s.step_size)
    g = loop_gains(tau_m)
    out = {"case": s.name, "h": h, "delay": delay, "tau_m": tau_m, "pointing_law": law,
           "distance": loop_verdict("distance", *g["distance"], h, delay).as_dict(),
           "pointing_linear": loop_verdict("pointing", *g["pointing"], h, delay).as_dict()}
    if law == 0:
        out["cosine_critical_angle_deg"] = math.degrees(
            cosine_law_critical_angle(tau_m[3], tau_m[4], h, delay))
    return out


def simulate_loop(k, c, h, delay, n_steps, x0=(1e-3, 0.0), substeps=1):
    """Brute-force proxy of the co-simulation for one loop: the controller's own DelayLine.

    Each step: sample u = -k x - c v at t_k, push it into ``eddybrake.guidance.DelayLine``,
    apply the line's average over [t_k, t_k + h] as a constant input, and integrate the double
    integrator exactly over the step (x += v h + a h^2/2, v += a h).  Returns the array of
    |(x, v h)| per step (a norm mixing position and rate on the same scale).
    """
    from eddybrake.guidance import DelayLine
    line = DelayLine(delay, 1)
    x, v = float(x0[0]), float(x0[1])
    out = np.empty(n_steps + 1)
    out[0] = math.hypot(x, v * h)
    t = 0.0
    for i in range(n_steps):
        line.push(t, (-k * x - c * v,))
        a = line.average(t, t + h)[0]
        x += v * h + 0.5 * a * h * h
        v += a * h
        line.release(t)
        t = (i + 1) * h
        out[i + 1] = math.hypot(x, v * h)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="sampled.py", description="Sampled-data verdicts of an SSP case's loops.")
    ap.add_argument("ssp", nargs="+")
    a = ap.parse_args(argv)
    print(json.dumps([case_verdicts(p) for p in a.ssp], indent=2, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main())
