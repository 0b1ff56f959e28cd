#!/usr/bin/env python3
"""The 2D linear stability model of seed 000 §IV.D (eqs 48-68) as numpy / python-control objects.

``python orchestrator/linear2d.py ssp/sphere2d.ssp`` prints the roots of :math:`|\\Delta(s)|` as
JSON (a list of ``[real, imag]``); ``--tau-m t1 t2 t3 t4 t5`` overrides the characteristic times.

Model (seed 000 eq 67), :math:`\\vec Z = (\\epsilon_r, \\epsilon_\\theta, \\epsilon_a, \\dot\\theta_c)`:

.. math:: \\mathbf A\\ddot{\\vec Z} + \\mathbf B\\dot{\\vec Z} + \\mathbf C\\vec Z = \\mathbf D,
          \\qquad \\Delta(s) = s^2\\mathbf A + s\\mathbf B + \\mathbf C \\quad (68)

The fourth row is first order (A_44 = 0): it is eq (57) for :math:`\\ddot\\theta_c`, so the
determinant has degree 2*3 + 1 = 7 (the paper's seven roots).

Readings (documented in docs/validation.md):

* **B_42.** Eq (67) prints :math:`B_{42} = -1/\\tau_{m3}`; eq (57), from which row 4 comes,
  has :math:`-\\dot\\epsilon_\\theta/\\tau_{m5}`.  ``row4_eps_theta_dot="eq57"`` (default) uses
  :math:`-1/\\tau_{m5}`, ``"printed"`` the printed :math:`-1/\\tau_{m3}`.  Row 4 does not feed
  the other rows except through :math:`\\dot\\theta_c/\\tau_{m3}` in row 2, and both readings
  give the paper's list to its printed digits (the test shows it).
* **D.** Eq (67) prints :math:`-\\frac{\\mu}{R^3}(P_1, P_2, 0, 0)`; linearising eq (55) gives
  :math:`-(P_1, P_2, 0, 0)` (P_i already carry :math:`\\mu/R^3`).  D does not enter the roots;
  we use the eq (55) form.
* **Geometry.** P_i of eq (66) depend on :math:`\\theta_c - \\theta_R`.  With the coil on the
  target (:math:`\\epsilon_\\theta = 0`) :math:`\\theta_c = \\theta_r`, the direction of the line
  of sight.  The default reads it from the case: the angle between the target's position
  vector and the chaser-to-target vector at t = 0 (sphere2d: along-track, 90 deg, so
  :math:`P_1 = n^2, P_2 = 0, P_3 = -2n^2`).
* **Characteristic times** eqs (78), (80), (83) written with the case's tensor
  (:math:`M_{eff} = \\mu_{eff}\\,\\bar M`, :math:`\\bar M` the mean of the in-plane diagonal
  components :math:`M_{xx}, M_{yy}` of the target, isotropic for the sphere) and the dipole field
  at the target :math:`B = \\mu_0|\\vec m_c|/(2\\pi d^3)`:
  :math:`\\tau_t = I_{tz}/(M_{eff}B^2)`, :math:`\\tau_r = 2m_{red}d^2/(3M_{eff}B^2)`,
  :math:`\\tau_c = 2I_{cz}/(M_{eff}B^2)` (identical to eqs 78, 80, 83 for a thin shell:
  ``eddybrake.characteristic_times``).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.polynomial import polynomial as P

if __package__ in (None, ""):  # run as a script
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    __package__ = "orchestrator"
    import orchestrator  # noqa: F401,E402  (puts src/ on sys.path)

from eddybrake.coil import MU0  # noqa: E402

__all__ = ["Linear2DParams", "params_from_ssp", "matrices", "char_poly", "roots", "state_space",
           "equilibrium", "main"]


@dataclass(frozen=True)
class Linear2DParams:
    """Parameters of the 2D linear model (SI units)."""

    m_t: float          #: target mass [kg]
    I_tz: float         #: target inertia about the orbit normal [kg m^2]
    m_c: float          #: chaser mass [kg]
    I_cz: float         #: chaser inertia about the orbit normal [kg m^2]
    M_eff: float        #: mu_eff times the in-plane tensor component [S m^4]
    m_coil: float       #: coil moment |m_c| [A m^2]
    d: float            #: nominal distance [m]
    R: float            #: orbit radius of the system's COG [m]
    mu: float           #: gravitational parameter [m^3/s^2]
    tau_m: tuple        #: (tau_m1 .. tau_m5) [s]
    phi: float = math.pi / 2  #: theta_c - theta_R [rad] (along-track: pi/2)

    @property
    def B_t(self) -> float:
        """Dipole field at the target on the coil axis, mu0 |m_c|/(2 pi d^3) [T] (eq 75)."""
        return MU0 * self.m_coil / (2.0 * math.pi * self.d ** 3)

    @property
    def m_red(self) -> float:
        """Reduced mass [kg]."""
        return self.m_t * self.m_c / (self.m_t + self.m_c)

    @property
    def tau_t(self) -> float:
        """Eq (78) [s]."""
        return self.I_tz / (self.M_eff * self.B_t ** 2)

    @property
    def tau_r(self) -> float:
        """Eq (80) [s]."""
        return 2.0 * self.m_red * self.d ** 2 / (3.0 * self.M_eff * self.B_t ** 2)

    @property
    def tau_c(self) -> float:
        """Eq (83) [s]."""
        return 2.0 * self.I_cz / (self.M_eff * self.B_t ** 2)

    @property
    def n2(self) -> float:
        """mu/R^3 [1/s^2]."""
        return self.mu / self.R ** 3

    def P(self) -> tuple[float, float, float]:
        """P_1, P_2, P_3 of eq (66) [1/s^2]."""
        n2, phi = self.n2, self.phi
        return (n2 * (1.0 - 3.0 * math.cos(phi) ** 2), 1.5 * n2 * math.sin(2.0 * phi),
                n2 * (1.0 - 3.0 * math.sin(phi) ** 2))


def _p(comp, name):
    try:
        return float(comp.parameters[name].value)
    except KeyError:
        raise ValueError(f"SSP component '{comp.name}' has no parameter '{name}'") from None


def params_from_ssp(path, tau_m=None, phi=None) -> Linear2DParams:
    """Read the 2D model's parameters from an SSP case (archive or folder).

    Parameters
    ----------
    path : str or Path
        ``ssp/<case>.ssp`` or ``ssp/<case>``.
    tau_m : sequence of 5 float, optional
        Overrides the controller's tau_m1..tau_m5 [s].
    phi : float, optional
        theta_c - theta_R [rad]; default from the initial positions (line of sight vs radius).

    Returns
    -------
    Linear2DParams
    """
    from orchestrator.ssp import load
    s = load(path, check_fmus=False)
    t, c, k = s.components["target"], s.components["chaser"], s.components["controller"]
    r_t = np.array([_p(t, f"r0_TN_N.{a}") for a in "xyz"])
    r_c = np.array([_p(c, f"r0_CN_N.{a}") for a in "xyz"])
    if phi is None:
        los = r_t - r_c
        cosang = float(np.dot(r_t, los) / (np.linalg.norm(r_t) * np.linalg.norm(los)))
        phi = math.acos(max(-1.0, min(1.0, cosang)))
    m_t, m_c = _p(t, "mass_kg"), _p(c, "mass_kg")
    R = float(np.linalg.norm((m_t * r_t + m_c * r_c) / (m_t + m_c)))
    M_plane = 0.5 * (_p(t, "tensor_T_xx") + _p(t, "tensor_T_yy"))
    taus = tuple(float(x) for x in tau_m) if tau_m is not None else tuple(
        _p(k, f"tau_m{i}") for i in range(1, 6))
    if len(taus) != 5 or not all(x > 0 for x in taus):
        raise ValueError(f"tau_m must be 5 values > 0 s, got {taus}")
    return Linear2DParams(
        m_t=m_t, I_tz=_p(t, "inertia_T_zz"), m_c=m_c, I_cz=_p(c, "inertia_C_zz"),
        M_eff=_p(t, "mu_eff") * M_plane,
        m_coil=_p(c, "coil_turns") * _p(c, "coil_current_A") * math.pi * _p(c, "coil_radius_m") ** 2,
        d=_p(k, "desired_distance_m"), R=R, mu=_p(t, "mu_m3_s2"), tau_m=taus, phi=phi)


def matrices(p: Linear2DParams, row4_eps_theta_dot: str = "eq57"):
    """A, B, C, D of seed 000 eq (67).

    Parameters
    ----------
    p : Linear2DParams
    row4_eps_theta_dot : {"eq57", "printed"}
        B_42 = -1/tau_m5 (eq 57) or -1/tau_m3 (eq 67 as printed).

    Returns
    -------
    (ndarray, ndarray, ndarray, ndarray)
        A, B, C (4x4) and D (4,), Z = (eps_r, eps_theta, eps_a, theta_c_dot).
    """
    t1, t2, t3, t4, t5 = p.tau_m
    P1, P2, P3 = p.P()
    if row4_eps_theta_dot == "eq57":
        b42 = -1.0 / t5
    elif row4_eps_theta_dot == "printed":
        b42 = -1.0 / t3
    else:
        raise ValueError(f"row4_eps_theta_dot must be 'eq57' or 'printed', got {row4_eps_theta_dot!r}")
    A = np.diag([1.0, 1.0, 1.0, 0.0])
    B = np.array([[1.0 / t2, 0.0, 0.0, 0.0],
                  [0.0, 1.0 / t5, -(1.0 / p.tau_r + 1.0 / p.tau_c), 0.0],
                  [0.0, 1.0 / t5, 1.0 / p.tau_t - 1.0 / p.tau_c, 0.0],
                  [0.0, b42, 1.0 / p.tau_c, 1.0]])
    C = np.array([[1.0 / t1 ** 2 + P1, P2, 0.0, 0.0],
                  [P2, 1.0 / t4 ** 2 + P3, 0.0, 1.0 / t3],
                  [0.0, 1.0 / t4 ** 2, 0.0, 0.0],
                  [0.0, -1.0 / t4 ** 2, 0.0, 0.0]])
    D = -np.array([P1, P2, 0.0, 0.0])
    return A, B, C, D


def char_poly(p: Linear2DParams, **kw) -> np.ndarray:
    """Coefficients of :math:`|s^2\\mathbf A + s\\mathbf B + \\mathbf C|` (eq 68), highest power first.

    Exact polynomial arithmetic (Leibniz expansion over the 24 permutations of 4x4 entries that
    are polynomials of degree <= 2).
    """
    from itertools import permutations
    A, B, C, _ = matrices(p, **kw)
    ent = [[np.array([C[i, j], B[i, j], A[i, j]]) for j in range(4)] for i in range(4)]
    det = np.zeros(1)
    for perm in permutations(range(4)):
        sign = np.linalg.det(np.eye(4)[list(perm)])
        term = np.ones(1)
        for i, j in enumerate(perm):
            term = P.polymul(term, ent[i][j])
        det = P.polyadd(det, sign * term)
    det = np.trim_zeros(np.asarray(det, float), "b")
    return det[::-1]


def state_space(p: Linear2DParams, **kw):
    """First-order form x' = F x + g of eq (67) as a ``control.ss`` (input: the constant D).

    State :math:`x = (\\epsilon_r, \\epsilon_\\theta, \\epsilon_a, \\dot\\epsilon_r,
    \\dot\\epsilon_\\theta, \\dot\\epsilon_a, \\dot\\theta_c)`; input u = 1 scales D (a step gives
    the forced response); outputs eps_r, eps_theta, eps_a_dot, theta_c_dot.
    Its eigenvalues are the roots of eq (68).
    """
    import control
    A, B, C, D = matrices(p, **kw)
    F = np.zeros((7, 7))
    g = np.zeros((7, 1))
    F[0:3, 3:6] = np.eye(3)
    # rows 1..3: Z'' = -B Z' - C Z + D with Z' = (x3, x4, x5, x6), Z = (x0, x1, x2, .)
    zdot_idx = [3, 4, 5, 6]
    z_idx = [0, 1, 2, None]   # theta_c itself is not a state (C[:, 3] multiplies theta_c_dot)

    def add_row(target, i, scale=1.0):
        for j in range(4):
            F[target, zdot_idx[j]] -= scale * B[i, j]
            if j < 3:
                F[target, z_idx[j]] -= scale * C[i, j]
            else:  # C[:, 3] multiplies Z_4 = theta_c_dot
                F[target, 6] -= scale * C[i, 3]
        g[target, 0] += scale * D[i]

    for i in range(3):
        add_row(3 + i, i)
    # row 4: B_44 * theta_c_ddot + ... = D_4  (A_44 = 0, B_44 = 1)
    F4 = np.zeros(7)
    for j in range(3):
        F4[zdot_idx[j]] -= B[3, j]
        F4[z_idx[j]] -= C[3, j]
    F4[6] -= C[3, 3]
    F[6] = F4 / B[3, 3]
    g[6, 0] = D[3] / B[3, 3]
    Cout = np.zeros((4, 7))
    Cout[0, 0] = Cout[1, 1] = Cout[2, 5] = Cout[3, 6] = 1.0
    return control.ss(F, g, Cout, np.zeros((4, 1)),
                      states=["eps_r", "eps_theta", "eps_a", "eps_r_dot", "eps_theta_dot",
                              "eps_a_dot", "theta_c_dot"],
                      outputs=["eps_r", "eps_theta", "eps_a_dot", "theta_c_dot"], inputs=["D"])


def roots(p: Linear2DParams, **kw) -> np.ndarray:
    """Roots of eq (68), sorted by real part (most negative first), then imaginary part."""
    r = np.roots(char_poly(p, **kw))
    return np.array(sorted(r, key=lambda z: (round(z.real, 14), z.imag)))


def equilibrium(p: Linear2DParams, **kw) -> np.ndarray:
    """Constant solution of eq (67): C Z = D with eps_a free (set 0); returns Z."""
    _, _, C, D = matrices(p, **kw)
    idx = [0, 1, 3]
    z = np.linalg.solve(C[np.ix_([0, 1, 2], idx)], D[[0, 1, 2]])
    Z = np.zeros(4)
    Z[idx] = z
    return Z


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="linear2d.py",
                                 description="Roots of the 2D linear model of seed 000 eq (68) for an SSP case.")
    ap.add_argument("ssp", help="ssp/<case>.ssp or ssp/<case> folder")
    ap.add_argument("--tau-m", nargs=5, type=float, metavar=("T1", "T2", "T3", "T4", "T5"),
                    help="override tau_m1..tau_m5 [s]")
    ap.add_argument("--phi-deg", type=float, help="theta_c - theta_R [deg] (default: from the case)")
    ap.add_argument("--printed-b42", action="store_true",
                    help="use eq (67)'s printed B_42 = -1/tau_m3 instead of eq (57)'s -1/tau_m5")
    a = ap.parse_args(argv)
    p = params_from_ssp(a.ssp, a.tau_m, None if a.phi_deg is None else math.radians(a.phi_deg))
    r = roots(p, row4_eps_theta_dot="printed" if a.printed_b42 else "eq57")
    print(json.dumps([[float(z.real), float(z.imag)] for z in r]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
