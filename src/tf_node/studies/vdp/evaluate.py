"""Evaluation of the VDP study: MSE curves over trials, error maps, trajectories, summary.json.

    python -m tf_node.studies.vdp.evaluate --config config/vdp_full.yaml

reads what the stages left in the study's work_dir and writes figures and ``summary.json`` to results_dir
(keeping the full run's ``wall_seconds``; the evaluation's own time goes to ``evaluate_seconds``).
"""
from __future__ import annotations

import csv
import json
import os
from typing import Any, Dict, List, Optional, Sequence

import numpy as np
import torch

from tf_node.config import ModelConfig
from tf_node.models import build_model
from tf_node.studies.vdp import oscillator
from tf_node.studies.vdp.steering import SteeringConstants, steer


def read_csv(path: str) -> Dict[str, np.ndarray]:
    """Columns of a CSV log as float arrays."""
    with open(path) as stream:
        rows = list(csv.DictReader(stream))
    return {key: np.array([float(row[key]) for row in rows]) for key in (rows[0].keys() if rows else [])}


def curves(csv_paths: Sequence[str], max_updates: int) -> Dict[str, np.ndarray]:
    """Test-MSE curves of the trials on their common update grid (rows with update <= max_updates).

    Returns ``updates`` [k] and ``test_loss`` [trials, k].
    """
    logs = [read_csv(path) for path in csv_paths]
    grids = [set(log["update"][log["update"] <= max_updates].astype(int)) for log in logs]
    common = sorted(set.intersection(*grids)) if grids else []
    losses = []
    for log in logs:
        by_update = {int(u): loss for u, loss in zip(log["update"], log["test_loss"])}
        losses.append([by_update[u] for u in common])
    return {"updates": np.array(common), "test_loss": np.array(losses)}


def stage_summary(curve: Dict[str, np.ndarray], full_test_mse: Sequence[float]) -> Dict[str, Any]:
    """The summary.json entry of one stage: final test MSE (100 random test samples, the thesis's
    quantity) mean and std over trials, plus the MSE over the whole test set for reference."""
    final = curve["test_loss"][:, -1] if curve["test_loss"].size else np.array([np.nan])
    return {"trials": int(curve["test_loss"].shape[0]),
            "iterations": int(curve["updates"][-1]) if curve["updates"].size else 0,
            "final_test_mse_mean": float(np.mean(final)), "final_test_mse_std": float(np.std(final)),
            "final_test_mse_per_trial": [float(v) for v in final],
            "full_test_set_mse_mean": float(np.mean(full_test_mse)),
            "full_test_set_mse_std": float(np.std(full_test_mse))}


def load_network(checkpoint: str) -> torch.nn.Module:
    """The model of a tf_node checkpoint (``model_config`` and ``model`` state dict)."""
    state = torch.load(checkpoint, map_location="cpu", weights_only=True)
    saved = state["model_config"]
    config = ModelConfig(**{k: v for k, v in saved.items() if k in ModelConfig.__dataclass_fields__})
    config.device = "cpu"
    model = build_model(config, seed=0)
    model.load_state_dict(state["model"])
    return model.eval()


def predict(model: torch.nn.Module, positions: np.ndarray) -> np.ndarray:
    with torch.no_grad():
        flat = torch.as_tensor(positions.reshape(-1, 2), dtype=torch.float32)
        return model(flat).numpy().reshape(positions.shape)


def test_set_mse(model: torch.nn.Module, test_npz: str) -> float:
    data = np.load(test_npz)
    return float(np.mean((predict(model, data["input_0"]) - data["target"]) ** 2))


def error_maps(model: torch.nn.Module, mu: float, half_width: float = 2.5, points: int = 51) -> Dict[str, np.ndarray]:
    """Absolute error |f_net - f| and relative error |f_net - f| / |f| of the velocity on a grid (figure 15)."""
    axis = np.linspace(-half_width, half_width, points)
    grid = np.stack(np.meshgrid(axis, axis), axis=-1)
    truth = oscillator.field(grid, mu)
    absolute = np.linalg.norm(predict(model, grid) - truth, axis=-1)
    speed = np.linalg.norm(truth, axis=-1)
    return {"axis": axis, "absolute": absolute, "relative": absolute / np.maximum(speed, 0.05)}


def read_trajectories(record_csv: str, count: int) -> List[np.ndarray]:
    """The Husky's recorded poses per start: a list of ``[n, 3]`` (x, y, yaw)."""
    log = read_csv(record_csv)
    segments = log["segment"].astype(int)
    return [np.stack([log["x"][segments == i], log["y"][segments == i], log["yaw"][segments == i]], axis=1)
            for i in range(count)]


def reference_trajectories(starts: Sequence[Sequence[float]], mu: float, duration: float,
                           constants: SteeringConstants, world_config: Optional[str] = None) -> List[np.ndarray]:
    """Figure 9's references: the Husky (ROS-free HuskyWorld) steered by the exact field (3.1)."""
    import yaml

    from tf_node.sim.config import WorldConfig
    from tf_node.sim.husky import HuskyWorld

    values = {"world": "husky"}
    if world_config:
        with open(world_config) as stream:
            values = yaml.safe_load(stream)
    values.update(mode="lockstep", gui=False)
    world = HuskyWorld(WorldConfig.from_dict(values))
    result = []
    try:
        steps = int(round(duration / world.config.control_period))
        for start in starts:
            world.apply_twist(0.0, 0.0)
            world.set_base_pose(*start)
            poses = np.empty((steps, 3))
            for i in range(steps):
                x, y, yaw = world.base_pose()
                poses[i] = (x, y, yaw)
                world.apply_twist(*steer(oscillator.field(np.array([x, y]), mu), yaw, constants))
                world.advance()
            result.append(poses)
    finally:
        world.close()
    return result


def trajectory_summary(trajectories: List[np.ndarray], starts: Sequence[Sequence[float]], mu: float,
                       reach: float) -> List[Dict[str, Any]]:
    cycle = oscillator.limit_cycle(mu)[::2]  # segments of ~8 mm: plenty for distances of centimetres
    entries = []
    for start, poses in zip(starts, trajectories):
        last_lap = oscillator.distance_to_polyline(poses[-1500:, :2], cycle)  # the last 30 s at 50 Hz
        distances = last_lap
        entries.append({"start": [float(start[0]), float(start[1])], "start_yaw": float(start[2]),
                        "final_distance_to_limit_cycle_m": float(distances[-1]),
                        "reached": bool(distances[-1] <= reach),
                        "max_distance_last_30s_m": float(last_lap.max()),
                        "mean_distance_last_30s_m": float(last_lap.mean())})
    return entries


def write_summary(path: str, summary: Dict[str, Any]) -> str:
    """Atomically (a temp file, then rename): a crash never leaves half a summary."""
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    temporary = path + ".tmp"
    with open(temporary, "w") as stream:
        json.dump(summary, stream, indent=2)
        stream.write("\n")
    os.replace(temporary, path)
    return path


def main(argv=None) -> None:
    from tf_node.studies.vdp.run_all import stage_main
    stage_main("evaluate", argv)


if __name__ == "__main__":
    main()
