"""Learning curves of the RL study: success rate and return against environment steps, tf_node's and
SB3's, mean +- std over seeds, with each framework's final evaluation (100 held-out episodes) at its budget;
one row per algorithm of the task (TD3, SAC), so the two frameworks compare within a row.

python -m tf_node.studies.rl.plots results/rl/summary.json   # the figures again from a run's summary
"""
from __future__ import annotations

import os
from typing import Any, Dict, List

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from tf_node.studies.rl.report import algorithms_of, summary_argument  # noqa: E402

LABELS = {"ours": "tf_node over ROS (2 actors)", "sb3": "Stable-Baselines3 (gymnasium env)"}
COLOURS = {"ours": "tab:blue", "sb3": "tab:orange"}
SHORT = {"ours": "tf_node", "sb3": "SB3"}
DODGE = {"ours": -0.01, "sb3": 0.01}
"""The final markers sit 1 % of the budget either side of it, so that two equal results do not hide each other."""


def _band(runs: List[Dict[str, Any]], key: str):
    """Curves of several seeds on a common grid of env steps (each seed's points interpolated)."""
    curves = [r["curve"] for r in runs if r.get("curve")]
    if not curves:
        return None
    grid = np.array(sorted({p["env_steps"] for p in curves[0]}))
    values = np.array([np.interp(grid, [p["env_steps"] for p in c], [p[key] for p in c]) for c in curves])
    return grid, values.mean(0), values.std(0)


TITLES = {"husky_goal": "Husky to goals up to 3 m (success: within 0.2 m in 15 s)",
          "ur10_reach": "UR10 reaching spheres (success: within 5 cm in 5 s)",
          "panda_reach": "Franka Panda (pybullet_data) reaching goals (success: within 5 cm in 5 s)"}
"""Each task's figure title: what success means there."""


def learning_curves(task: str, runs: Dict[str, Dict[str, List[Dict[str, Any]]]], path: str, title: str) -> str:
    """``runs``: algorithm -> framework -> that framework's seeds (each with ``curve`` and ``final``)."""
    if not runs:
        raise ValueError(f"{task}: no algorithm's runs to plot")
    # sharey by column: TD3's and SAC's returns on one scale, so the rows compare too
    figure, grid = plt.subplots(len(runs), 2, figsize=(11, 4 * len(runs)), squeeze=False, sharey="col")
    for row, (algorithm, frameworks) in zip(grid, runs.items()):
        for framework, framework_runs in frameworks.items():
            for axis, key, name in ((row[0], "success_rate", "success rate"), (row[1], "mean_return", "return")):
                band = _band(framework_runs, key)
                if band is None:
                    continue
                steps, mean, std = band
                axis.plot(steps, mean, color=COLOURS[framework], marker="o", markersize=3,  # one point shows too
                          label=f"{LABELS[framework]}, {len(framework_runs)} seeds")
                axis.fill_between(steps, mean - std, mean + std, color=COLOURS[framework], alpha=0.2)
                # The curves are the in-loop evaluations (20 episodes); the final one is separate and larger.
                # tf_node's last in-loop point is its last episode boundary before the budget, so without this
                # marker its curve would seem to stop short of SB3's.
                finals = [(r["env_steps"], r["final"][key]) for r in framework_runs if r.get("final")]
                if finals:
                    at, values = np.array(finals, dtype=float).T
                    axis.errorbar([at.mean() * (1.0 + DODGE[framework])], [values.mean()], yerr=[values.std()],
                                  color=COLOURS[framework], marker="D", markersize=5, capsize=3, linestyle="none",
                                  label=f"{SHORT[framework]} final evaluation, "
                                        f"{framework_runs[0]['final']['episodes']} episodes")
                axis.set_xlabel("environment steps")
                axis.set_ylabel(f"held-out {name}")
                axis.set_title(f"{algorithm.upper()}: {name}", fontsize=10)
        row[0].axhline(0.8, color="grey", linestyle=":", linewidth=1)
        row[0].set_ylim(-0.02, 1.02)
        row[0].legend(loc="lower right", fontsize=8)
    figure.suptitle(title)
    figure.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return path


def main(argv=None) -> None:
    summary, folder = summary_argument("The RL study's figures again, from its summary.json.", argv)
    for name, task in summary["tasks"].items():
        runs = {algorithm: {f: entry[f]["runs"] for f in LABELS if f in entry}
                for algorithm, entry in algorithms_of(task).items()}
        print(learning_curves(name, runs, os.path.join(folder, task.get("figure", f"{name}.png")), TITLES[name]))


if __name__ == "__main__":
    main()
