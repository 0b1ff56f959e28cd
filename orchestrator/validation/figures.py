"""The figures of docs/validation.md (docs/validation/*.png) from the data the rows computed."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from orchestrator.validation.rows import DAY, _paper_roots


def _save(fig, out, key, path):
    """Lay out, write (110 dpi) and close one figure; ``out[key]`` = its path."""
    import matplotlib.pyplot as plt
    fig.tight_layout()
    out[key] = path
    fig.savefig(path, dpi=110)
    plt.close(fig)


def figures(data, fig_dir):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig_dir = Path(fig_dir)
    fig_dir.mkdir(parents=True, exist_ok=True)
    out = {}
    # roots
    fig, axs = plt.subplots(1, 2, figsize=(10, 4))
    r = data["roots"]
    for ax, lim in ((axs[0], None), (axs[1], 0.01)):
        ax.plot(r.real, r.imag, "o", label="ours (eq 68)")
        pr = np.array([z for z, _ in _paper_roots()])
        ax.plot(pr.real, pr.imag, "x", ms=10, label="paper (after eq 69)")
        ax.axvline(0, color="k", lw=0.5)
        ax.set_xlabel("Re s [1/s]")
        ax.set_ylabel("Im s [rad/s]")
        if lim:
            ax.set_xlim(-4 * lim, lim / 2)
            ax.set_ylim(-0.3, 0.3)
            ax.set_title("near the origin")
        else:
            ax.set_title("sphere example: roots of |Δ(s)|")
        ax.legend(fontsize=8)
    _save(fig, out, "roots", fig_dir / "roots.png")
    # 3D vs 2D
    if "cmp" in data:
        c = data["cmp"]
        fig, axs = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
        for ax, (k, lab) in zip(axs.flat, (("eps_r", "ε_r"), ("eps_theta", "ε_θ [rad]"),
                                          ("theta_t_dot", "θ̇_t [rad/s]"), ("theta_c_dot", "θ̇_c [rad/s]"))):
            ax.plot(c["t"], c["cosim"][k], label="3D co-simulation")
            ax.plot(c["t"], c["model"][k], "--", label="2D nonlinear (eqs 54–57)")
            ax.set_ylabel(lab)
            ax.set_title(f"max |Δ| {c[k]['max_abs_diff']:.2g} ≤ bound {c[k]['bound']:.2g}", fontsize=9)
        axs[0, 0].legend(fontsize=8)
        for ax in axs[1]:
            ax.set_xlabel("t [s]")
        _save(fig, out, "traj", fig_dir / "sphere2d_3d_vs_2d.png")
    # stability grid and perturbations
    if "grid" in data:
        fig, axs = plt.subplots(1, 2, figsize=(11, 4))
        for r in data["grid"]:
            p = r["point"]
            t, er, psi = r["series"]
            ax, y, sym = ((axs[0], er, "ε_r") if p.case == "ariane4" else (axs[1], psi, "ψ"))
            if p.case == "ariane4" and r["culprit"] == "pointing" or (p.case == "sphere2d" and r["culprit"] == "distance"):
                continue
            y = np.abs(y)
            ax.semilogy(t, np.maximum(y, 1e-16), lw=0.6,
                        label=f"{p.label} ({'stable' if r['predicted_stable'] else 'unstable'})")
        axs[0].set_title("ariane4 grid points: |ε_r| (distance loop)", fontsize=9)
        axs[1].set_title("sphere2d grid points: pointing angle ψ [rad]", fontsize=9)
        for ax in axs:
            ax.set_xlabel("t [s]")
            if ax.lines:
                ax.legend(fontsize=6)
        axs[1].set_xscale("symlog", linthresh=10)
        _save(fig, out, "grid", fig_dir / "stability_grid.png")
    if "pert" in data:
        pr = data["pert"]
        fig, axs = plt.subplots(1, 2, figsize=(11, 4))
        t, e = pr["data_r"]
        f = pr["fit_r"]
        axs[0].plot(t, e, lw=0.6, label="co-simulated ε_r (chaser 1 cm off)")
        axs[0].plot(t, f["A"] * np.exp(f["s"] * t) * np.cos(f["w"] * t + f["ph"]), "--", lw=0.6,
                    label=f"fit σ = {f['s']:.4g}/s, ω = {f['w']:.5g} rad/s")
        axs[0].set_xlabel("t [s]")
        axs[0].legend(fontsize=8)
        t, e = pr["data_t"]
        f = pr["fit_t"]
        axs[1].plot(t, e, lw=0.8, label="co-simulated ε_θ (coil axis 0.5 mrad off)")
        axs[1].plot(t, f["A"] * np.exp(f["s"] * t) * np.cos(f["w"] * t + f["ph"]) + f["c"], "--",
                    label=f"fit σ = {f['s']:.4g}/s, ω = {f['w']:.4g} rad/s")
        axs[1].set_xlabel("t [s]")
        axs[1].legend(fontsize=8)
        fig.suptitle("sphere2d small perturbations (linear: −5e-4 ± 0.2i, −5 ± 8.66i; sampled h = 0.01 s: "
                     "−4e-4 ± 0.2i, −4.99 ± 8.96i)", fontsize=9)
        _save(fig, out, "pert", fig_dir / "sphere2d_perturbations.png")
    # Figure 1
    d, fr, cv = data["fig1"]
    fig, ax = plt.subplots(figsize=(6, 4))
    for f, row in zip(fr, cv):
        ax.semilogy(d, row / DAY, label=f"{f:.0%} conductive")
    ax.set_xlabel("distance coil–target d [m]")
    ax.set_ylabel("τ [days]")
    ax.set_title("Figure 1 analogue: eq (1), baseline coil, exact loop field")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", lw=0.3)
    _save(fig, out, "fig1", fig_dir / "figure1.png")
    # Figure 16/17
    g = data["fig16"]
    fig, axs = plt.subplots(1, 2, figsize=(10, 4))
    # one panel each: (log y?, x, MTT force and label, dipole force and label, x label, title)
    panels = ((True, "d", "F_mtt", "MTT, eq (7), exact loop field", "F_dip", "dipole, eq (73)", "d [m]",
               "Figure 16 analogue (R = 2 m, e = 1 mm, 50 deg/s)"),
              (False, "a", "F_mtt_a", "MTT, eq (7)", "F_dip_a", "dipole, same B_Gt", "coil radius a [m]",
               "Figure 17 analogue (B_Gt = 150 µT, d = 10 m)"))
    for ax, (logy, x, mtt, mtt_label, dip, dip_label, xlabel, title) in zip(axs, panels):
        draw = ax.semilogy if logy else ax.plot
        draw(g[x], g[mtt], "o-", label=mtt_label)
        draw(g[x], g[dip], "s--", label=dip_label)
        ax.set_xlabel(xlabel)
        ax.set_ylabel("|F| [N]")
        ax.set_title(title)
        ax.legend(fontsize=8)
    _save(fig, out, "fig16", fig_dir / "figure16_17.png")
    return out
