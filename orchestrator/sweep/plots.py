"""The PNG plots of a sweep (matplotlib, Agg)."""
from __future__ import annotations

import itertools
from pathlib import Path


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _save(plt, fig, out: Path, name: str, title: str = "") -> Path:
    """Title, layout, ``out/name`` at 110 dpi, figure closed; the file's path."""
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(out / name, dpi=110)
    plt.close(fig)
    return out / name


def plot_vs_params(rows, params, out: Path, y="delta_v_m_s", name="dv_vs_params.png", title=""):
    """Outcome ``y`` against each varied numeric parameter (log axis when it spans > 10x)."""
    num = []
    for p in params:
        vals = [r.get(p) for r in rows if isinstance(r.get(p), (int, float))]
        if len(set(vals)) > 1:
            num.append(p)
    pts = [r for r in rows if isinstance(r.get(y), (int, float))]
    if not num or not pts:
        return None
    plt = _plt()
    from matplotlib.ticker import NullFormatter
    n = len(num)
    ncol = min(n, 3)
    fig, axes = plt.subplots((n + ncol - 1) // ncol, ncol, figsize=(4.2 * ncol, 3.4 * ((n + ncol - 1) // ncol)),
                             squeeze=False)
    for ax, p in zip(axes.flat, num):
        for ok, style in ((True, dict(c="tab:blue", label="ran to the end within eq 43")),
                          (False, dict(c="tab:red", marker="x", label="stopped: lost control or broke eq 43"))):
            sel = [r for r in pts if isinstance(r.get(p), (int, float))
                   and (r.get("status") == "ok" and r.get("constraints_ok", True) is not False) == ok]
            if sel:
                ax.scatter([r[p] for r in sel], [r[y] for r in sel], s=14, alpha=0.75, **style)
        vals = [r[p] for r in pts if isinstance(r.get(p), (int, float))]
        if min(vals) > 0 and max(vals) / min(vals) > 10:
            ax.set_xscale("log")
            ax.xaxis.set_minor_formatter(NullFormatter())
        yv = [r[y] for r in pts if r[y] is not None and r[y] > 0]
        if yv and len(yv) == len(pts) and max(yv) / min(yv) > 100:
            ax.set_yscale("log")
            ax.yaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel(p.replace("controller.", ""))
        ax.set_ylabel(y)
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=7)
    return _save(plt, fig, out, name, title)


def plot_histograms(rows, out: Path, keys=("delta_v_m_s", "dv_per_deg_s", "omega_final_deg_s", "max_abs_eps_r"),
                    name="histograms.png", title="", groups: dict | None = None):
    """Histograms of the outcomes of the runs that ran to the end; ``groups`` ({label: rows})
    draws several sweeps side by side, one row of panels each, on the same x axes."""
    import numpy as np
    from matplotlib.ticker import MaxNLocator
    groups = groups or {"": rows}
    oks = {g: [r for r in rs if r.get("status") == "ok"] for g, rs in groups.items()}
    keys = [k for k in keys if any(isinstance(r.get(k), (int, float)) for ok in oks.values() for r in ok)]
    if not keys:
        return None
    plt = _plt()
    fig, axes = plt.subplots(len(oks), len(keys), figsize=(3.9 * len(keys), 2.9 * len(oks)), squeeze=False,
                             sharex="col")
    for row_axes, (g, ok) in zip(axes, oks.items()):
        for ax, k in zip(row_axes, keys):
            v = np.array([r[k] for r in ok if isinstance(r.get(k), (int, float))], float)
            if len(v):
                ax.hist(v, bins=max(5, min(30, len(v) // 3)), color="tab:blue", alpha=0.8)
                sd = v.std(ddof=1) if len(v) > 1 else 0.0
                ax.set_title(f"{g + ': ' if g else ''}mean {v.mean():.5g}, sd {sd:.2g}\n"
                             f"min {v.min():.5g}, max {v.max():.5g} (n={len(v)})", fontsize=8)
            ax.xaxis.set_major_locator(MaxNLocator(4))
            ax.ticklabel_format(axis="x", useOffset=False)
            ax.grid(alpha=0.3)
        for ax, k in zip(axes[-1], keys):
            ax.set_xlabel(k)
    return _save(plt, fig, out, name, title)


def plot_rank(table, horizons, kind, stats, out: Path, name="proxy_vs_long.png"):
    """Proxy at each horizon against the long-run Delta-V, one panel per horizon."""
    plt = _plt()
    fig, axes = plt.subplots(1, len(horizons), figsize=(4.2 * len(horizons), 3.6), squeeze=False)
    for ax, hz in zip(axes.flat, horizons):
        pts = [(r.get(f"{kind}@{hz:g}"), r.get("delta_v_m_s@long")) for r in table
               if isinstance(r.get(f"{kind}@{hz:g}"), float) and isinstance(r.get("delta_v_m_s@long"), float)]
        ax.scatter([p[0] for p in pts], [p[1] for p in pts], s=22)
        ax.set_xlabel(f"{kind} over {hz:g} s")
        ax.set_ylabel("Delta-V of the long run [m/s]")
        st = stats.get(f"{kind}@{hz:g}", {})
        ax.set_title(f"Spearman {st.get('spearman', float('nan')):.3f} (n = {len(pts)})", fontsize=9)
        ax.grid(alpha=0.3)
    return _save(plt, fig, out, name)


def plot_convergence(rows, out: Path, name="convergence.png"):
    vals = [r.get("objective") for r in rows if isinstance(r.get("objective"), (int, float))]
    if not vals:
        return None
    plt = _plt()
    best = list(itertools.accumulate(vals, min))
    fig, ax = plt.subplots(figsize=(6, 3.4))
    ax.scatter(range(len(vals)), vals, s=8, alpha=0.5, label="evaluation")
    ax.plot(best, c="k", label="best so far")
    ax.set_yscale("log")
    ax.set_xlabel("evaluation (simulated candidates, in order)")
    ax.set_ylabel("objective")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return _save(plt, fig, out, name)
