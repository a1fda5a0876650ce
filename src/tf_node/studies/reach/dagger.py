"""DAgger for the closed-loop reaching net: run the trained net in closed loop on fresh spheres (its own seed,
disjoint from the evaluation's), keep every image + joint state it acted on, label each with the planner's
answer there (the IK goal of that sphere, and the bounded step toward it, :func:`.planner.bounded_step`: the
targets of the ``goal_step`` and the ``step`` net), and save the samples as a data-set directory (same fields as
the recorder's), to be aggregated with the recorded data for retraining. This fixes the covariate shift of behaviour cloning: the net is taught at the poses its own
mistakes lead to, not only on the planner's straight paths.
"""
from __future__ import annotations

import time
from typing import Dict

import numpy as np

from . import dataset as ds
from .evaluate import closed_loop
from .planner import Planner, bounded_step

TRAJECTORY_OFFSET = 1_000_000
"""DAgger round r's episode e gets trajectory id (r + 1) * TRAJECTORY_OFFSET + e (disjoint from recorded ids)."""


def collect(checkpoint: str, params: Dict, out_dir: str, episodes: int, seed: int, round_index: int,
            timeout_s: float = 5.0, max_step: float = 0.2, start_mode: str = "uniform",
            stop_on_success: bool = False) -> Dict:
    """One DAgger round's data: closed-loop episodes of the net at ``checkpoint``; returns a summary.
    Episodes run to ``timeout_s`` even after the end effector came within 5 cm (``stop_on_success=False``): the
    poses where the net settles near the sphere, and their corrections, are what it most needs to learn."""
    started = time.monotonic()
    record = []
    run = closed_loop(checkpoint, params, episodes, seed, timeout_s, start_mode=start_mode, record=record,
                      stop_on_success=stop_on_success)
    world = ds.make_world()
    planner = Planner(world)
    goals = {}
    rows = {k: [] for k in ds.FIELDS}
    for r in record:
        e = r["episode"]
        if e not in goals:
            goals[e] = planner.goal_joints(r["sphere"])[0]
        rows["image"].append(r["rgb"])
        rows["depth"].append(r["depth"])
        rows["joints"].append(r["joints"])
        rows["goal_joints"].append(goals[e])
        rows["next_waypoint"].append(bounded_step(r["joints"], goals[e], max_step))
        rows["goal_position"].append(r["sphere"])
        rows["trajectory"].append((round_index + 1) * TRAJECTORY_OFFSET + e)
        rows["step"].append(r["step"])
    ds.save_samples(out_dir, rows)
    return {"round": round_index, "episodes": episodes, "samples": len(record),
            "policy_success_rate": run["success_rate"], "policy_closest_cm_median": run["closest_cm_median"],
            "timeout_s": timeout_s, "stop_on_success": stop_on_success, "seconds": round(time.monotonic() - started, 1)}
