"""The study's figures (thesis figures 9, 12 to 16) as PNG, with matplotlib's Agg backend."""
from __future__ import annotations

import os
from typing import Dict, List

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from tf_node.studies.vdp import oscillator  # noqa: E402

COLOURS = {"offline": "tab:orange", "online": "tab:blue", "online_no_exploration": "tab:purple",
           "offline_bag": "tab:green"}
LABELS = {"offline": "offline", "online": "online (respawn exploration)",
          "online_no_exploration": "online, no exploration (thesis set-up)",
          "offline_bag": "offline from the recorded bag (exact-field drive)"}


def _save(fig, path: str) -> str:
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def mse_decay(curves: Dict[str, Dict[str, np.ndarray]], path: str, title: str) -> str:
    """Mean +- std over trials of the test MSE against the update count (figures 12 to 14)."""
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for name, curve in curves.items():
        if not curve["updates"].size:
            continue
        mean, std = curve["test_loss"].mean(axis=0), curve["test_loss"].std(axis=0)
        ax.plot(curve["updates"], mean, color=COLOURS.get(name), label=f"{LABELS.get(name, name)} "
                f"({curve['test_loss'].shape[0]} trials)")
        # mean - std is often below zero, which a log axis cannot show: the band's lower edge stops at the
        # best trial's value instead of plunging to the axis floor.
        lower = np.maximum(mean - std, curve["test_loss"].min(axis=0))
        ax.fill_between(curve["updates"], lower, mean + std, color=COLOURS.get(name), alpha=0.25)
    ax.set_yscale("log")
    ax.set_xlabel("iteration (parameter update, batch 5)")
    ax.set_ylabel("test MSE (100 random test samples)\nmean, band ± std (lower edge ≥ best trial)")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path)


def error_maps(maps: Dict[str, Dict[str, np.ndarray]], mu: float, path: str) -> str:
    """Absolute and relative error of the network's velocity over the state space (figure 15)."""
    fig, axes = plt.subplots(2, len(maps), figsize=(4.2 * len(maps), 7.4), squeeze=False)
    cycle = oscillator.limit_cycle(mu)
    for column, (name, values) in enumerate(maps.items()):
        extent = [values["axis"][0], values["axis"][-1]] * 2
        for row, (key, label, vmax) in enumerate((("absolute", "absolute error |f_net - f|", None),
                                                  ("relative", "relative error |f_net - f| / |f|", 1.0))):
            ax = axes[row, column]
            image = ax.imshow(values[key], origin="lower", extent=extent, cmap="viridis", vmin=0,
                              vmax=vmax if vmax is not None else np.percentile(values[key], 99))
            ax.plot(cycle[:, 0], cycle[:, 1], "w--", lw=0.8)
            ax.set_title(f"{LABELS.get(name, name)}\n{label}", fontsize=9)
            ax.set_xlabel("x [m]")
            ax.set_ylabel("y [m]")
            fig.colorbar(image, ax=ax, fraction=0.046)
    return _save(fig, path)


def _field(ax, mu: float, half_width: float = 2.5) -> None:
    axis = np.linspace(-half_width, half_width, 21)
    grid = np.stack(np.meshgrid(axis, axis), axis=-1)
    velocity = oscillator.field(grid, mu)
    speed = np.linalg.norm(velocity, axis=-1)
    ax.quiver(grid[..., 0], grid[..., 1], velocity[..., 0] / np.maximum(speed, 1e-9),
              velocity[..., 1] / np.maximum(speed, 1e-9), speed, cmap="Greys", alpha=0.6, scale=30)
    cycle = oscillator.limit_cycle(mu)
    ax.plot(cycle[:, 0], cycle[:, 1], "k--", lw=1.0, label="limit cycle")
    ax.set_xlim(-half_width, half_width)
    ax.set_ylim(-half_width, half_width)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def vector_field(references: List[np.ndarray], mu: float, path: str) -> str:
    """The field (3.1), its limit cycle, and the Husky's trajectories on the exact field (figure 9)."""
    fig, ax = plt.subplots(figsize=(5.6, 5.6))
    _field(ax, mu)
    for i, poses in enumerate(references):
        ax.plot(poses[:, 0], poses[:, 1], color="tab:green", lw=1.4, label="exact field" if i == 0 else None)
        ax.plot(*poses[0, :2], "o", color="tab:green")
    ax.set_title(f"Van der Pol field, mu = {mu:g}")
    ax.legend(loc="upper right", fontsize=8)
    return _save(fig, path)


def trajectories(references: List[np.ndarray], driven: List[np.ndarray], mu: float, path: str,
                 network: str) -> str:
    """Exact-field trajectories against the Husky driven by the trained network (figure 16)."""
    fig, ax = plt.subplots(figsize=(5.6, 5.6))
    _field(ax, mu)
    for i, (reference, poses) in enumerate(zip(references, driven)):
        ax.plot(reference[:, 0], reference[:, 1], color="tab:green", lw=1.4,
                label="exact field" if i == 0 else None)
        ax.plot(poses[:, 0], poses[:, 1], color="tab:orange", lw=1.2,
                label=f"network ({network})" if i == 0 else None)
        ax.plot(*poses[0, :2], "o", color="tab:orange")
        ax.plot(*poses[-1, :2], "x", color="tab:red")
    ax.set_title("Husky trajectories: exact field vs trained network")
    ax.legend(loc="upper right", fontsize=8)
    return _save(fig, path)
