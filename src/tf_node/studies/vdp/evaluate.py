"""Evaluation of the VDP study: MSE curves over trials, error maps, trajectories, summary.json.

    python -m tf_node.studies.vdp.evaluate --config config/vdp_full.yaml

reads what the stages left in the study's work_dir and writes figures and ``summary.json`` to results_dir
(keeping the full run's ``wall_seconds``; the evaluation's own time goes to ``evaluate_seconds``).
"""
from __future__ import annotations

import csv
import json
import os
import time
from typing import Any, Dict, List, Optional, Sequence

import numpy as np
import torch

from tf_node.config import ModelConfig
from tf_node.models import build_model
from tf_node.studies.vdp import oscillator
from tf_node.studies.vdp.stage_cli import prepare_data, stage_main
from tf_node.studies.vdp.steering import SteeringConstants, steer
from tf_node.studies.vdp.study import StudyConfig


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
    """Figure 9's references: the Husky (ROS-free, the same configuration of the generic world as
    husky_world.launch's, in ``world_config``) steered by the exact field (3.1)."""
    from tf_node.sim.thesis_husky import thesis_husky

    world = thesis_husky(world_config)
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


# -- the study's evaluation: what the stages left, to figures and summary.json ---------------------------------
ONLINE_STAGES = ("online", "online_no_exploration")
FIELD_STAGES = ("offline",) + ONLINE_STAGES
"""The stages of the thesis's figures 14 and 15 (offline_bag has its own figure beside offline)."""


def bag_summary(study: StudyConfig, trials: List[Dict[str, str]]) -> Dict[str, Any]:
    """The recording behind offline_bag, read as trial 0's node read it (its config, its cache entry)."""
    from tf_node.composition import resolve_transfer_file
    from tf_node.config import load_config_file
    from tf_node.data import bags

    node = load_config_file(os.path.join(os.path.dirname(trials[0]["csv"]), "node.yaml"))
    files = [resolve_transfer_file(f, node) for f in node.transfer.files]
    arrays, report = bags.load_bags(node.offline.dataset, bags.Conversion.of(node, files), node.bags.reader,
                                    True, node.resolve(node.bags.cache_dir))
    reader = bags.reader_class(node.bags.reader)(report.bags[0])
    try:
        topics = {topic: count for topic, _, _, count in reader.connections()}
    finally:
        reader.close()
    work = study.path(study.work_dir)
    return {"bag": os.path.relpath(report.bags[0], work), "topics": topics, "samples": report.samples,
            "rejected": report.rejected, "unpaired": report.unpaired,
            "read_seconds_first": round(report.seconds, 3) if not report.cached else None,
            "positions_min": arrays["input_0"].min(axis=0).round(3).tolist(),
            "positions_max": arrays["input_0"].max(axis=0).round(3).tolist()}


def drive_checkpoint(study: StudyConfig, runs: Dict[str, List[Dict[str, str]]]) -> str:
    network = study.trajectories.network
    if network not in runs or not runs[network]:
        raise ValueError(f"trajectories.network: {network!r} was not run (ran: {', '.join(runs)})")
    return runs[network][0]["checkpoint"]


def evaluate_and_plot(study: StudyConfig, data: Dict[str, str], runs: Dict[str, List[Dict[str, str]]],
                      record_csv: Optional[str], started: float, alone: bool = False) -> Dict[str, Any]:
    """Figures and summary.json from the stages' logs; returns the summary. ``wall_seconds`` counts from
    ``started`` (time.monotonic) to the end of the evaluation; run ``alone``, the evaluation keeps the
    previous summary's ``wall_seconds`` (the full run's) and writes its own time as ``evaluate_seconds``."""
    from tf_node.studies.vdp import plots  # matplotlib only for the figures, not for those loading a network

    out = study.path(study.results_dir)
    os.makedirs(out, exist_ok=True)
    summary: Dict[str, Any] = {"mu": study.mu}
    stage_curves, maps = {}, {}
    for name, trials in runs.items():
        max_updates = getattr(study, name).updates
        stage_curves[name] = curves([t["csv"] for t in trials], max_updates)
        networks = [load_network(t["checkpoint"]) for t in trials]
        summary[name] = stage_summary(stage_curves[name], [test_set_mse(n, data["test"]) for n in networks])
        maps[name] = error_maps(networks[0], study.mu)
    if "offline" in stage_curves:
        plots.mse_decay({"offline": stage_curves["offline"]}, os.path.join(out, "fig12_offline_mse.png"),
                        "Offline training: test MSE decay")
    if "online" in stage_curves:
        plots.mse_decay({k: stage_curves[k] for k in ONLINE_STAGES if k in stage_curves},
                        os.path.join(out, "fig13_online_mse.png"), "Online training: test MSE decay")
    plots.mse_decay({k: v for k, v in stage_curves.items() if k in FIELD_STAGES},
                    os.path.join(out, "fig14_offline_vs_online_mse.png"), "Offline vs online")
    plots.error_maps({k: v for k, v in maps.items() if k in FIELD_STAGES}, study.mu,
                     os.path.join(out, "fig15_error_maps.png"))
    if "offline_bag" in stage_curves:
        plots.mse_decay({k: stage_curves[k] for k in ("offline", "offline_bag") if k in stage_curves},
                        os.path.join(out, "fig17_bag_vs_npz_mse.png"),
                        "Offline: from the .npz vs from the recorded bag")
        summary["bag"] = bag_summary(study, runs["offline_bag"])
    stage = study.trajectories
    constants = SteeringConstants.from_mapping(_steering_params(study))
    references = reference_trajectories(stage.starts, study.mu, stage.duration_s, constants,
                                                 study.path(study.world_config))
    plots.vector_field(references, study.mu, os.path.join(out, "fig09_vector_field.png"))
    summary["reference_trajectories"] = trajectory_summary(references, stage.starts, study.mu,
                                                                    stage.reach_distance_m)
    if record_csv:
        driven = read_trajectories(record_csv, len(stage.starts))
        plots.trajectories(references, driven, study.mu, os.path.join(out, "fig16_trajectories.png"),
                           stage.network)
        summary["trajectories"] = trajectory_summary(driven, stage.starts, study.mu,
                                                              stage.reach_distance_m)
        summary["trajectories_network"] = stage.network
    summary["steering"] = constants.__dict__
    summary["mode"] = study.mode
    seconds = round(time.monotonic() - started, 1)
    summary_path = os.path.join(out, "summary.json")
    previous = {}
    if alone and os.path.isfile(summary_path):
        with open(summary_path) as stream:
            previous = json.load(stream)
    if "wall_seconds" in previous:
        summary["wall_seconds"] = previous["wall_seconds"]
        summary["evaluate_seconds"] = seconds
    else:
        summary["wall_seconds"] = seconds
    write_summary(summary_path, summary)
    return summary


def _steering_params(study: StudyConfig) -> Dict[str, Any]:
    import yaml
    with open(study.path(study.trajectories.node_config)) as stream:
        return (yaml.safe_load(stream).get("transfer", {}).get("params", {}) or {}).get("steering", {})


def collected_runs(study: StudyConfig):
    """What earlier stage runs left in work_dir: trials per stage and the drive's record (or None)."""
    work = study.path(study.work_dir)
    runs: Dict[str, List[Dict[str, str]]] = {}
    for name, csv_name, net in (("offline", "offline.csv", "offline.pt"),
                                ("offline_bag", "offline.csv", "offline.pt"),
                                ("online", "online_eval.csv", "online.pt"),
                                ("online_no_exploration", "online_eval.csv", "online.pt")):
        trials = []
        for trial in range(getattr(study, name).trials):
            folder = os.path.join(work, name, f"trial_{trial}")
            paths = {"csv": os.path.join(folder, csv_name), "checkpoint": os.path.join(folder, net)}
            if all(os.path.isfile(p) for p in paths.values()):
                trials.append(paths)
        if trials:
            runs[name] = trials
    record = os.path.join(work, "trajectories", "husky.csv")
    return runs, (record if os.path.isfile(record) else None)


def print_summary(study: StudyConfig, summary: Dict[str, Any]) -> None:
    out = study.path(study.results_dir)
    for name in ("offline", "offline_bag") + ONLINE_STAGES:
        if name in summary:
            s = summary[name]
            print(f"{name:>22}: {s['trials']} trials x {s['iterations']} updates, final test MSE "
                  f"{s['final_test_mse_mean']:.4f} +- {s['final_test_mse_std']:.4f}")
    for entry in summary.get("trajectories", []):
        print(f"{'trajectory':>22}: start {entry['start']} -> {entry['final_distance_to_limit_cycle_m']:.3f} m "
              f"from the limit cycle ({'reached' if entry['reached'] else 'NOT reached'})")
    print(f"wall time {summary['wall_seconds']:.0f} s; results in {out}/ (summary.json, fig*.png)")


def _run(study: StudyConfig, args) -> None:
    started = time.monotonic()
    runs, record = collected_runs(study)
    print_summary(study, evaluate_and_plot(study, prepare_data(study), runs, record, started, alone=True))


def main(argv=None) -> None:
    stage_main("evaluate", _run, argv)


if __name__ == "__main__":
    main()
