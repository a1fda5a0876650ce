"""Figures of the reaching study (matplotlib, Agg)."""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def coverage_plot(path, ee, goals, low, high, mode):
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, (i, j, a, b) in zip(axes, ((0, 1, "x", "y"), (0, 2, "x", "z"))):
        ax.scatter(ee[:, i], ee[:, j], s=1, alpha=0.3, label="arm poses (FK)")
        ax.scatter(goals[:, i], goals[:, j], s=1, alpha=0.3, c="r", label="spheres")
        ax.add_patch(plt.Rectangle((low[i], low[j]), high[i] - low[i], high[j] - low[j], fill=False, ec="k"))
        ax.set_xlabel(f"{a} (m)")
        ax.set_ylabel(f"{b} (m)")
        ax.set_aspect("equal")
    axes[0].legend(loc="upper right", markerscale=8)
    fig.suptitle(f"data set coverage, mode {mode}")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def loss_plot(path, curves):
    """curves: {label: (updates, test_loss)}."""
    fig, ax = plt.subplots(figsize=(6, 4))
    for label, (x, y) in curves.items():
        ax.semilogy(x, y, label=label)
    ax.set_xlabel("updates")
    ax.set_ylabel("test MSE (rad^2)")
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def heatmaps(path, xs, ys, zs, errors_cm):
    """errors_cm: (len(zs), len(ys), len(xs))."""
    fig, axes = plt.subplots(1, len(zs), figsize=(4 * len(zs), 4))
    vmax = float(np.nanmax(errors_cm))
    for ax, z, err in zip(np.atleast_1d(axes), zs, errors_cm):
        im = ax.imshow(err, origin="lower", extent=(xs[0], xs[-1], ys[0], ys[-1]), vmin=0, vmax=vmax,
                       aspect="auto", cmap="viridis")
        ax.set_title(f"z = {z:.2f} m, mean {np.nanmean(err):.1f} cm")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
    fig.colorbar(im, ax=axes, label="Cartesian error (cm)")
    fig.savefig(path, dpi=100)
    plt.close(fig)


def closed_loop_plots(out_dir, summary, traces):
    """closed_loop.png: success rate per condition; distance to the sphere over time (the final uniform net,
    static and moving spheres); end-effector paths seen from above (uniform net, static spheres)."""
    import os

    conds = dict(summary.get("closed_loop", {}))
    if "moving_sphere" in summary:
        conds["moving_sphere"] = summary["moving_sphere"]
    fig, axes = plt.subplots(1, 4, figsize=(20, 4.5))
    names = list(conds)
    axes[0].bar(range(len(names)), [100 * conds[n]["success_rate"] for n in names], color="tab:blue")
    axes[0].set_xticks(range(len(names)))
    axes[0].set_xticklabels([n.replace("_", "\n") for n in names], fontsize=7)
    axes[0].set_ylabel("success (%), ee within 5 cm")
    axes[0].set_ylim(0, 100)
    axes[0].set_title("closed loop, 100 held-out spheres")
    for ax, name in zip(axes[1:3], ("uniform", "moving_sphere")):
        for tr in traces.get(name, [])[:40]:
            ax.plot(tr["t"], 100 * np.asarray(tr["distance"]), lw=0.8,
                    color="tab:green" if tr["success"] else "tab:red", alpha=0.7)
        ax.axhline(5, color="k", ls="--", lw=0.8)
        ax.set_yscale("log")
        ax.set_xlabel("sim time (s)")
        ax.set_ylabel("ee - sphere (cm)")
        ax.set_title(f"{name}: 40 episodes (green: success)")
    ax = axes[3]
    for tr in traces.get("uniform", [])[:12]:
        ee = np.asarray(tr["ee"])
        line, = ax.plot(ee[:, 0], ee[:, 1], lw=1)
        ax.plot(ee[0, 0], ee[0, 1], "o", ms=3, color=line.get_color())
        ax.plot(tr["sphere"][0], tr["sphere"][1], "*", ms=10, color=line.get_color())
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    ax.set_title("ee paths from above (o start, * sphere)")
    fig.tight_layout()
    fig.savefig(os.path.join(out_dir, "closed_loop.png"), dpi=100)
    plt.close(fig)
