#!/usr/bin/env python3
"""The 2D nonlinear model of seed 000 §IV.D (eqs 54-57 with the appendix forces 77-83), scipy.

State in the orbital plane (ECI x, y): the system's centre of gravity R, V (eq 54, two-body);
the relative position r = r_t - r_c and its rate (eq 55 times d); the target's spin angle and rate
(eq 56) and the chaser's coil-axis angle and rate (eq 57):

.. math::
    \\ddot{\\vec R} = -\\frac{\\mu}{R^3}\\vec R \\qquad (54)

    \\ddot{\\vec r} = d\\Big(\\frac{\\dot\\epsilon_a}{\\tau_r(1+\\epsilon_r)^7}(1-\\tfrac12\\sin^2\\epsilon_\\theta)\\mathbf G
      - \\frac{\\mu(1+\\epsilon_r)}{R^3}\\mathbf P - \\big(\\frac{\\epsilon_r}{\\tau_{m1}^2}
      + \\frac{\\dot\\epsilon_r}{\\tau_{m2}}\\big)\\mathbf I - \\frac{\\dot\\theta_c}{\\tau_{m3}}\\mathbf G\\Big)\\vec u_r \\qquad (55)

    \\ddot\\theta_t = -\\frac{\\dot\\epsilon_a}{\\tau_t}\\frac{1-\\frac34\\sin^2\\epsilon_\\theta}{(1+\\epsilon_r)^6} \\qquad (56)

    \\ddot\\theta_c = -\\frac{1}{\\tau_c}\\frac{\\dot\\epsilon_a}{(1+\\epsilon_r)^6}
      + \\frac{\\epsilon_\\theta}{\\tau_{m4}^2} + \\frac{\\dot\\epsilon_\\theta}{\\tau_{m5}} \\qquad (57)

with :math:`\\epsilon_r = |\\vec r|/d - 1`, :math:`\\dot\\epsilon_r = \\vec r\\cdot\\dot{\\vec r}/(|\\vec r| d)`
(the derivative of eq 35, SEED-NOTES fact 3, the co-simulation's default),
:math:`\\epsilon_\\theta = \\theta_r - \\theta_c` (eq 52), :math:`\\dot\\epsilon_a = \\dot\\theta_t - \\dot\\theta_c`,
P of eq (58) at the COG angle theta_R.  The eddy terms use the closed forms of
``eddybrake.eddy`` (torque_ct_2d, force_ct_2d, torque_tc_2d; eqs 77, 79, 82) with the
characteristic times of ``orchestrator.linear2d`` (eqs 78, 80, 83), and the maneuvers act
continuously (no hold, no delay: the paper's §IV.D).  Initial conditions and parameters come
from the SSP case.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp


from eddybrake.eddy import force_ct_2d, torque_ct_2d, torque_tc_2d  # noqa: E402
from orchestrator.linear2d import Linear2DParams, params_from_ssp  # noqa: E402

__all__ = ["initial_state", "maneuvers", "rhs", "simulate", "simulate_held", "outputs"]

_G = np.array([[0.0, -1.0], [1.0, 0.0]])


def _wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def initial_state(ssp_path) -> tuple[Linear2DParams, np.ndarray]:
    """Parameters and the initial state (R, V, r, r_dot, theta_t, theta_t_dot, theta_c, theta_c_dot)
    of an SSP case (planar: the z components are ignored)."""
    from orchestrator.ssp import load
    p = params_from_ssp(ssp_path)
    s = load(ssp_path, check_fmus=False)
    t, c = s.components["target"].parameters, s.components["chaser"].parameters
    g = lambda comp, n: float(comp[n].value)  # noqa: E731
    rt = np.array([g(t, "r0_TN_N.x"), g(t, "r0_TN_N.y")])
    vt = np.array([g(t, "v0_TN_N.x"), g(t, "v0_TN_N.y")])
    rc = np.array([g(c, "r0_CN_N.x"), g(c, "r0_CN_N.y")])
    vc = np.array([g(c, "v0_CN_N.x"), g(c, "v0_CN_N.y")])
    mt, mc = p.m_t, p.m_c
    R = (mt * rt + mc * rc) / (mt + mc)
    V = (mt * vt + mc * vc) / (mt + mc)
    th_t = 2.0 * math.atan2(g(t, "q0_TN_z"), g(t, "q0_TN_w"))
    ax = (g(c, "coil_axis_C.x"), g(c, "coil_axis_C.y"))
    th_c = 2.0 * math.atan2(g(c, "q0_CN_z"), g(c, "q0_CN_w")) + math.atan2(ax[1], ax[0])
    y0 = np.concatenate([R, V, rt - rc, vt - vc,
                         [th_t, g(t, "omega0_TN_T.z"), th_c, g(c, "omega0_CN_C.z")]])
    return p, y0


def _errors(p, y):
    r, rd = y[4:6], y[6:8]
    rn = math.hypot(r[0], r[1])
    eps_r = rn / p.d - 1.0
    eps_r_dot = float(r @ rd) / (rn * p.d)
    th_r = math.atan2(r[1], r[0])
    th_r_dot = (r[0] * rd[1] - r[1] * rd[0]) / (rn * rn)
    eps_th = _wrap(th_r - y[10])
    eps_th_dot = th_r_dot - y[11]
    eps_a_dot = y[9] - y[11]
    return rn, eps_r, eps_r_dot, eps_th, eps_th_dot, eps_a_dot


def maneuvers(y, p: Linear2DParams):
    """Commanded relative acceleration (eqs 39, 40 over m_c) [m/s^2, 2-vector] and chaser angular
    acceleration (eq 41 over I_cz, linear law 52) [rad/s^2]."""
    t1, t2, t3, t4, t5 = p.tau_m
    rn, eps_r, eps_r_dot, eps_th, eps_th_dot, _ = _errors(p, y)
    u = y[4:6] / rn
    a = -p.d * (eps_r / t1 ** 2 + eps_r_dot / t2) * u - p.d * y[11] / t3 * (_G @ u)
    return a, eps_th / t4 ** 2 + eps_th_dot / t5


def rhs(t, y, p: Linear2DParams, held=None):
    """Right-hand side of eqs (54)-(57); ``held`` = (a_man, alpha_man) replaces the continuous
    maneuvers by values held over a step."""
    R = y[0:2]
    Rn = math.hypot(R[0], R[1])
    rn, eps_r, eps_r_dot, eps_th, eps_th_dot, eps_a_dot = _errors(p, y)
    u = y[4:6] / rn
    Gu = _G @ u
    th_R = math.atan2(R[1], R[0])
    cR, sR = math.cos(th_R), math.sin(th_R)
    Pm = np.array([[1 - 3 * cR * cR, -3 * cR * sR], [-3 * cR * sR, 1 - 3 * sR * sR]])
    n2 = p.mu / Rn ** 3
    # eddy force on the target over m_red (eq 79 / m_red) -> relative acceleration
    a_eddy = force_ct_2d(p.m_red, p.d, p.tau_r, eps_a_dot, eps_th, eps_r) / p.m_red
    a_man, al_man = maneuvers(y, p) if held is None else held
    a = a_eddy * Gu - n2 * p.d * (1.0 + eps_r) * (Pm @ u) + a_man
    tht_dd = torque_ct_2d(p.I_tz, p.tau_t, eps_a_dot, eps_th, eps_r) / p.I_tz
    thc_dd = torque_tc_2d(p.I_cz, p.tau_c, eps_a_dot, eps_r) / p.I_cz + al_man
    out = np.empty(12)
    out[0:2] = y[2:4]
    out[2:4] = -p.mu / Rn ** 3 * R
    out[4:6] = y[6:8]
    out[6:8] = a
    out[8] = y[9]
    out[9] = tht_dd
    out[10] = y[11]
    out[11] = thc_dd
    return out


def simulate_held(ssp_path, t_end: float, h: float, every: int = 1):
    """Eqs (54)-(57) with the maneuvers sampled every ``h`` and held (what the co-simulation's
    controller does with no delay), classical RK4 with step h; outputs every ``every`` steps."""
    p, y = initial_state(ssp_path)
    n = int(round(t_end / h))
    ts, ys = [0.0], [y.copy()]
    for i in range(n):
        held = maneuvers(y, p)
        k1 = rhs(0, y, p, held)
        k2 = rhs(0, y + 0.5 * h * k1, p, held)
        k3 = rhs(0, y + 0.5 * h * k2, p, held)
        k4 = rhs(0, y + h * k3, p, held)
        y = y + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        if (i + 1) % every == 0:
            ts.append((i + 1) * h)
            ys.append(y.copy())
    return outputs(p, np.array(ts), np.array(ys).T)


def simulate(ssp_path, t_end: float, t_eval=None, rtol=1e-10, atol=None):
    """Integrate eqs (54)-(57) from the case's initial state (DOP853), continuous maneuvers.

    Returns
    -------
    dict of ndarray
        ``t``, ``eps_r``, ``eps_theta``, ``theta_t_dot``, ``theta_c_dot`` (and ``eps_a_dot``).
    """
    p, y0 = initial_state(ssp_path)
    if atol is None:
        atol = np.array([1e-4, 1e-4, 1e-7, 1e-7, 1e-9, 1e-9, 1e-11, 1e-11,
                         1e-10, 1e-12, 1e-10, 1e-12])
    sol = solve_ivp(rhs, (0.0, t_end), y0, method="DOP853", t_eval=t_eval, args=(p,),
                    rtol=rtol, atol=atol, max_step=0.05)
    if not sol.success:
        raise RuntimeError(f"solve_ivp failed: {sol.message}")
    return outputs(p, sol.t, sol.y)


def outputs(p, t, Y) -> dict:
    """Control variables along a trajectory (columns of Y are states)."""
    e = np.array([_errors(p, Y[:, i]) for i in range(Y.shape[1])])
    return {"t": np.asarray(t), "eps_r": e[:, 1], "eps_theta": e[:, 3], "eps_a_dot": e[:, 5],
            "theta_t_dot": Y[9], "theta_c_dot": Y[11]}


#: Co-simulation columns of the compared quantities.
COSIM_COLUMNS = {"eps_r": "controller.eps_r", "eps_theta": "controller.eps_theta",
                 "theta_t_dot": "target.omega_TN_T.z", "theta_c_dot": "chaser.omega_CN_C.z"}


def compare_with_cosim(ssp_path, results_csv) -> dict:
    """Compare a co-simulation run of a planar case with the 2D nonlinear model, with bounds.

    The bound of each quantity is built from the models' differences, not from the comparison:

    * **hold** (the co-simulation samples and holds the maneuvers over its step h; the 2D model
      of the paper acts continuously; there is no coupling delay in the Gauss-Seidel order
      controller -> target -> chaser): twice the difference between the 2D model with held
      maneuvers (:func:`simulate_held`) and without;
    * **round-off** (ECI coordinates of 7e6 m carry an ulp q = ulp(|R|), about 9.3e-10 m, so the
      sensed 10 m line of sight is noisy by about q/d per sample): 5 q/d on eps_r and eps_theta;
      the pointing loop follows that noise with its bandwidth omega_n = 1/tau_m4, so omega_n
      times the eps_theta floor on theta_c_dot;
    * **propagation to the spin**: eq (56) makes the target's rate decrement proportional to
      (1+eps_r)^-6, so the eps_r bound enters theta_t_dot as 6 x bound(eps_r) x |total decrement|;
    * **coupling**: inside a step the target FMU propagates the coil pose in free fall from the
      step start, so it sees the chaser's rate with an error up to h max|theta_c_ddot|; the
      eddy torque is proportional to eps_a_dot, hence |decrement| h max|theta_c_ddot| / min|eps_a_dot|
      on theta_t_dot;
    * exact field vs dipole: none (the planar case uses the dipole field, coil_field_model = 1,
      whose MTT torque and force on an isotropic shell are exactly eqs 77, 79);
    * gravity linearisation of eq (55) vs the exact two-body gravity of each body: relative
      acceleration error about n^2 d (d/R) = 1.5e-11 m/s^2, below the round-off terms.

    Returns
    -------
    dict
        For each quantity: ``max_abs_diff``, ``bound``, ``range`` (peak-to-peak of the
        co-simulated signal), ``ok``; and ``t``, ``cosim``, ``model`` arrays for plots.
    """
    from orchestrator.results_csv import read_columns
    cols = read_columns(results_csv, COSIM_COLUMNS.values())
    t = cols["time"]
    co = {k: cols[v] for k, v in COSIM_COLUMNS.items()}
    from orchestrator.ssp import load
    h = float(load(ssp_path, check_fmus=False).step_size)
    model = simulate(ssp_path, t[-1], t_eval=t)
    every = max(1, int(round((t[1] - t[0]) / h)))
    held = simulate_held(ssp_path, t[-1], h, every=every)
    p, y0 = initial_state(ssp_path)
    q = float(np.spacing(np.hypot(y0[0], y0[1])))
    hold = {k: 2.0 * float(np.max(np.abs(held[k][:len(t)] - model[k]))) for k in COSIM_COLUMNS}
    floor_r = 5.0 * q / p.d
    bound = {"eps_r": hold["eps_r"] + floor_r, "eps_theta": hold["eps_theta"] + floor_r}
    bound["theta_t_dot"] = hold["theta_t_dot"] + 6.0 * bound["eps_r"] * abs(
        model["theta_t_dot"][-1] - model["theta_t_dot"][0])
    bound["theta_c_dot"] = hold["theta_c_dot"] + floor_r / p.tau_m[3]
    # coupling: within a step the target sees the chaser's rate of the step start (free-fall
    # propagation of the coil pose), an error up to h max|theta_c_ddot| on eps_a_dot
    thc_dd = np.gradient(model["theta_c_dot"], t)
    bound["theta_t_dot"] += (abs(model["theta_t_dot"][-1] - model["theta_t_dot"][0])
                             * h * float(np.max(np.abs(thc_dd)))
                             / float(np.min(np.abs(model["eps_a_dot"]))))
    out = {"t": t, "cosim": co, "model": model}
    for k in COSIM_COLUMNS:
        diff = float(np.max(np.abs(co[k] - model[k])))
        out[k] = {"max_abs_diff": diff, "bound": bound[k], "range": float(np.ptp(co[k])),
                  "ok": diff <= bound[k]}
    return out
