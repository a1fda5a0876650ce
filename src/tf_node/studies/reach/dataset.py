"""The reaching data set: recorder (against the bullet UR10 world), shards, reader, summary, export.

Recording is ROS-free: it drives :class:`.world.ReachWorld` (the thesis's UR10 of the generic world, the
simulation ur10_world.launch runs) directly, for speed, or the node itself over ROS (:mod:`.ros_recorder`). Per trajectory ``i`` (its own generator, seeded ``(seed, i)``, so a resumed run
records exactly what an uninterrupted one would):

1. a sphere uniform in the workspace cuboid (0.5 x 1.0 x 0.5 m in front of the robot);
2. a start pose: the home pose (mode ``same-start``, the thesis) or, mode ``uniform``, the IK of a point drawn
   in a larger box around the cuboid plus small joint noise, so that the waypoints cover the workspace;
3. the planner (:mod:`.planner`): IK to the goal, quintic trajectory, time-equidistant waypoints, dedup;
4. the arm is put at the start and at each waypoint in turn, and the camera's colour and depth images of one
   render are saved there.

A sample (one per arm pose, the goal pose included, whose next waypoint is the goal itself): ``image``
(H, W, 3) uint8 RGB, ``depth`` (H, W) uint16 millimetres along the optical axis (the 16UC1 convention of ROS
depth images), ``goal_position`` (3) world m, ``joints`` (6) measured rad, ``next_waypoint`` (6),
``goal_joints`` (6), ``trajectory`` (index), ``step`` (index in its trajectory).

On disk (``out_dir``): ``meta.json`` (mode, seed, sizes, planner, camera), ``shard_NNNNN.npz`` (compressed
numpy, ``trajectories_per_shard`` trajectories each, the arrays above, sample-aligned), ``pending/`` (one
compressed file per finished trajectory not yet packed into a shard). A crash loses at most the trajectory in
progress: on restart, shards and pending trajectories are counted and recording continues with the next index.
``summary.json`` and ``coverage.png`` are written at the end.
"""
from __future__ import annotations

import argparse
import dataclasses
import glob
import json
import os
import time
from typing import Dict, List, Optional, Sequence, Tuple

import cv2
import numpy as np

from .planner import Planner, PlannerConfig

MODES = ("same-start", "uniform")
FIELDS = ("image", "depth", "goal_position", "joints", "next_waypoint", "goal_joints", "trajectory", "step")
FORMAT = 2
"""Data-set format: 2 added ``depth``; a format-1 set (colour only) is still read, without it."""
IMAGE_MEAN, IMAGE_STD = 0.5, 0.25
DEPTH_RANGE_M = (0.5, 3.0)
"""Depth is clipped to this range (the workspace lies 1.0 to 1.9 m from the camera; beyond is floor and sky)."""
DEPTH_MEAN_M, DEPTH_STD_M = 1.5, 0.5


def preprocess_image(rgb: np.ndarray, size: int) -> np.ndarray:
    """RGB uint8 (H, W, 3) -> float32 (3, size, size): OpenCV resize (area), scale to [0, 1], normalise."""
    if rgb.shape[0] != size or rgb.shape[1] != size:
        rgb = cv2.resize(rgb, (size, size), interpolation=cv2.INTER_AREA)
    x = (rgb.astype(np.float32) / 255.0 - IMAGE_MEAN) / IMAGE_STD
    return np.ascontiguousarray(x.transpose(2, 0, 1))


def preprocess_depth(depth_m: np.ndarray, size: int) -> np.ndarray:
    """Depth float (H, W) metres -> float32 (1, size, size): OpenCV resize (nearest: no depth between an edge's
    two sides), clipped to DEPTH_RANGE_M, normalised. NaN (no return) counts as far."""
    d = np.nan_to_num(np.asarray(depth_m, dtype=np.float32), nan=DEPTH_RANGE_M[1])
    if d.shape[0] != size or d.shape[1] != size:
        d = cv2.resize(d, (size, size), interpolation=cv2.INTER_NEAREST)
    d = (np.clip(d, *DEPTH_RANGE_M) - DEPTH_MEAN_M) / DEPTH_STD_M
    return np.ascontiguousarray(d[None].astype(np.float32))


def depth_to_mm(depth_m: np.ndarray) -> np.ndarray:
    """Depth in metres -> uint16 millimetres, as stored in the data set."""
    return np.clip(np.round(np.asarray(depth_m, dtype=np.float64) * 1000.0), 0, 65535).astype(np.uint16)


def rgb_from_msg(msg) -> np.ndarray:
    """sensor_msgs/Image (rgb8 or bgr8) -> (H, W, 3) uint8 RGB."""
    data = np.frombuffer(msg.data, dtype=np.uint8)
    rgb = data.reshape(msg.height, msg.step)[:, :msg.width * 3].reshape(msg.height, msg.width, 3)
    if msg.encoding == "bgr8":
        rgb = rgb[:, :, ::-1]
    elif msg.encoding != "rgb8":
        raise ValueError(f"camera image encoding {msg.encoding!r}: expected rgb8 or bgr8")
    return rgb


def depth_from_msg(msg) -> np.ndarray:
    """sensor_msgs/Image (32FC1 metres or 16UC1 millimetres, the two ROS depth conventions) -> (H, W) float m."""
    if msg.encoding == "32FC1":
        dtype, scale = np.dtype(np.float32), 1.0
    elif msg.encoding == "16UC1":
        dtype, scale = np.dtype(np.uint16), 0.001
    else:
        raise ValueError(f"depth image encoding {msg.encoding!r}: expected 32FC1 or 16UC1")
    dtype = dtype.newbyteorder(">" if msg.is_bigendian else "<")
    rows = np.frombuffer(msg.data, dtype=np.uint8).reshape(msg.height, msg.step)[:, :msg.width * dtype.itemsize]
    return np.ascontiguousarray(rows).view(dtype).reshape(msg.height, msg.width).astype(np.float32) * scale


def joints_from_msg(msg, names: Sequence[str]) -> np.ndarray:
    """sensor_msgs/JointState -> float32 positions in the order of ``names``."""
    index = {name: i for i, name in enumerate(msg.name)}
    return np.array([msg.position[index[name]] for name in names], dtype=np.float32)


def inputs_from_msgs(image, joints, depth, size: int, use_depth: bool,
                     names: Sequence[str]) -> Tuple[np.ndarray, np.ndarray]:
    """The net's two inputs from live messages (camera Image, JointState, depth Image or None without
    ``use_depth``), as arrays; :func:`net_inputs_from_msgs` is what the study's ``@world_state`` TF and the rviz
    markers' goal estimate both call, so what rviz shows is what the net in the loop sees."""
    depth_m = depth_from_msg(depth) if use_depth else None
    return _image_input(rgb_from_msg(image), depth_m, size), joints_from_msg(joints, names)


def net_inputs_from_msgs(image, joints, depth, params: Dict, names: Sequence[str]):
    """The net's two inputs as tensors, (image (3 or 4, S, S), joints (6,)), from live messages and the TF's
    ``transfer.params`` (``image_size``, ``depth``); None until the joints (and with ``depth`` the depth image)
    have arrived. The ``@world_state`` TF returns it and the rviz goal estimate feeds it to the net."""
    import torch  # here: the recorder and the data set tools need no torch

    use_depth = bool(params.get("depth", False))
    if joints is None or (use_depth and depth is None):
        return None
    x, positions = inputs_from_msgs(image, joints, depth, int(params.get("image_size", 64)), use_depth, names)
    return torch.from_numpy(x), torch.from_numpy(positions)


def _image_input(rgb: np.ndarray, depth_m: Optional[np.ndarray], size: int) -> np.ndarray:
    """(3, S, S) colour, or (4, S, S) colour + depth in metres: the one stacking of both paths' images."""
    x = preprocess_image(rgb, size)
    return x if depth_m is None else np.concatenate([x, preprocess_depth(depth_m, size)])


def net_input(rgb: np.ndarray, depth_mm: Optional[np.ndarray], size: int, use_depth: bool) -> np.ndarray:
    """The image input of the net: (3, S, S) colour, or (4, S, S) colour + depth (``use_depth``)."""
    if not use_depth:
        return _image_input(rgb, None, size)
    if depth_mm is None:
        raise ValueError("the net takes depth (inputs: rgbd) but the data set has no depth images: record it again")
    return _image_input(rgb, depth_mm.astype(np.float32) / 1000.0, size)


@dataclasses.dataclass
class RecorderConfig:
    mode: str = "same-start"
    trajectories: int = 2300
    seed: int = 0
    trajectories_per_shard: int = 100
    start_box_low: Tuple[float, float, float] = (0.3, -0.7, 0.15)
    """uniform mode: start end-effector points are drawn in this box (world m), then IK from home."""
    start_box_high: Tuple[float, float, float] = (1.05, 0.7, 0.9)
    start_joint_noise: float = 0.1
    """uniform mode: rad, std of Gaussian noise added to the start joints."""
    planner: PlannerConfig = dataclasses.field(default_factory=PlannerConfig)


def make_world():
    """The study's world, ROS-free (:class:`.world.ReachWorld`)."""
    from .world import ReachWorld  # here: reading a data set needs no simulator

    return ReachWorld()


def start_pose(world, planner: Planner, mode: str, rng: np.random.Generator, config: RecorderConfig) -> np.ndarray:
    if mode == "same-start":
        return planner.home.copy()
    point = rng.uniform(config.start_box_low, config.start_box_high)
    q = world.inverse_kinematics(point, q_seed=planner.home)
    q = q + rng.normal(0.0, config.start_joint_noise, size=6)
    return np.clip(q, world.lower_limits, world.upper_limits)


def record_trajectory(world, planner: Planner, config: RecorderConfig, index: int) -> Dict[str, np.ndarray]:
    rng = np.random.default_rng([config.seed, index])
    low, high = world.workspace_bounds()
    sphere = rng.uniform(low, high)
    q0 = start_pose(world, planner, config.mode, rng, config)
    world.set_sphere_position(sphere)
    goal, _, positions, _ = planner.plan(q0, sphere)
    poses = [q0] + list(positions)
    rows: Dict[str, List] = {k: [] for k in FIELDS}
    for step, q in enumerate(poses):
        world.set_joint_positions(q)
        world.step(1)
        rgb, depth = world.camera_rgbd()
        rows["image"].append(rgb)
        rows["depth"].append(depth_to_mm(depth))
        rows["joints"].append(world.joint_positions())
        rows["next_waypoint"].append(poses[min(step + 1, len(poses) - 1)])
        rows["goal_joints"].append(goal)
        rows["goal_position"].append(sphere)
        rows["trajectory"].append(index)
        rows["step"].append(step)
    out = {k: np.asarray(v) for k, v in rows.items()}
    for k in ("joints", "next_waypoint", "goal_joints", "goal_position"):
        out[k] = out[k].astype(np.float32)
    out["trajectory"] = out["trajectory"].astype(np.int32)
    out["step"] = out["step"].astype(np.int16)
    out["image"] = out["image"].astype(np.uint8)
    out["depth"] = out["depth"].astype(np.uint16)
    return out


def _atomic_savez(path: str, arrays: Dict[str, np.ndarray]) -> None:
    tmp = path + ".tmp.npz"
    np.savez_compressed(tmp, **arrays)
    os.replace(tmp, path)


def concat(parts: Sequence[Dict[str, np.ndarray]]) -> Dict[str, np.ndarray]:
    """Sample-aligned concatenation of the FIELDS every part has (a format-1 part has no ``depth``)."""
    keys = [k for k in FIELDS if all(k in p for p in parts)]
    return {k: np.concatenate([p[k] for p in parts]) for k in keys}


def _load(path: str) -> Dict[str, np.ndarray]:
    with np.load(path) as archive:
        return {k: archive[k] for k in archive.files}


def _shard_paths(out_dir: str) -> List[str]:
    return sorted(glob.glob(os.path.join(out_dir, "shard_[0-9][0-9][0-9][0-9][0-9].npz")))


def _pending_paths(out_dir: str) -> List[str]:
    return sorted(glob.glob(os.path.join(out_dir, "pending", "traj_[0-9]*.npz")))


def recorded_trajectories(out_dir: str, per_shard: int) -> int:
    """Trajectories already on disk (shards are full by construction except possibly the last)."""
    count = 0
    for path in _shard_paths(out_dir):
        with np.load(path) as archive:
            count += len(np.unique(archive["trajectory"]))
    return count + len(_pending_paths(out_dir))


def _pack(out_dir: str, shard_index: int) -> None:
    pending = _pending_paths(out_dir)
    if not pending:
        return
    _atomic_savez(os.path.join(out_dir, f"shard_{shard_index:05d}.npz"), concat([_load(p) for p in pending]))
    for p in pending:
        os.remove(p)


def record(out_dir: str, config: RecorderConfig, progress: bool = True, world=None,
           crash_after: Optional[int] = None) -> Dict:
    """Record (or resume recording) the data set; returns the summary. ``crash_after`` (tests) raises after
    that many newly recorded trajectories, as a crash would."""
    if config.mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {config.mode!r}")
    os.makedirs(os.path.join(out_dir, "pending"), exist_ok=True)
    meta_path = os.path.join(out_dir, "meta.json")
    meta = {"format": FORMAT, "mode": config.mode, "seed": config.seed, "trajectories": config.trajectories,
            "trajectories_per_shard": config.trajectories_per_shard, "fields": list(FIELDS),
            "recorder": dataclasses.asdict(config)}
    if os.path.isfile(meta_path):
        with open(meta_path) as f:
            old = json.load(f)
        for key in ("format", "mode", "seed", "trajectories_per_shard"):
            if old.get(key, 1) != meta[key]:
                raise ValueError(f"{out_dir}: existing data set has {key}={old.get(key)!r}, config says {meta[key]!r}")
    world = world or make_world()
    planner = Planner(world, config.planner)
    meta["camera"] = world.camera_meta
    with open(meta_path, "w") as f:
        json.dump(meta, f, indent=2)
    per = config.trajectories_per_shard
    # a crash between writing a shard and deleting its pending files leaves duplicates: drop them
    in_shards = set()
    for path in _shard_paths(out_dir):
        with np.load(path) as archive:
            in_shards.update(int(t) for t in np.unique(archive["trajectory"]))
    for p in _pending_paths(out_dir):
        if int(os.path.basename(p)[5:-4]) in in_shards:
            os.remove(p)
    done = recorded_trajectories(out_dir, per)
    started = time.monotonic()
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=config.trajectories, initial=min(done, config.trajectories), desc=f"record {config.mode}",
                   unit="traj")
    new = 0
    for index in range(done, config.trajectories):
        arrays = record_trajectory(world, planner, config, index)
        _atomic_savez(os.path.join(out_dir, "pending", f"traj_{index:06d}.npz"), arrays)
        new += 1
        if (index + 1) % per == 0:
            _pack(out_dir, index // per)
        if bar is not None:
            bar.update(1)
        if crash_after is not None and new >= crash_after:
            raise RuntimeError("simulated crash")
    if _pending_paths(out_dir):
        _pack(out_dir, (config.trajectories - 1) // per)
    if bar is not None:
        bar.close()
    summary = summarize(out_dir, world=world)
    summary["record_seconds_this_run"] = round(time.monotonic() - started, 1)
    with open(os.path.join(out_dir, "summary.json"), "w") as f:
        json.dump(summary, f, indent=2)
    return summary


def read(out_dir: str) -> Dict[str, np.ndarray]:
    """All samples of a data set directory (shards then pending), sample-aligned arrays."""
    parts = [_load(p) for p in _shard_paths(out_dir) + _pending_paths(out_dir)]
    if not parts:
        raise FileNotFoundError(f"{out_dir}: no shards")
    return concat(parts)


def summarize(out_dir: str, world=None, plot: bool = True) -> Dict:
    data = read(out_dir)
    with open(os.path.join(out_dir, "meta.json")) as f:
        meta = json.load(f)
    trajectories = len(np.unique(data["trajectory"]))
    world = world or make_world()
    ee = np.array([world.forward_kinematics(q)[0] for q in data["joints"]])
    low, high = world.workspace_bounds()
    inside = np.all((ee >= low) & (ee <= high), axis=1)
    # coverage: fraction of the 5 x 10 x 5 grid cells of the cuboid visited by some arm pose
    cells = np.floor((ee[inside] - low) / (high - low) * np.array([5, 10, 5])).astype(int)
    cells = np.clip(cells, 0, [4, 9, 4])
    coverage = len({tuple(c) for c in cells}) / 250.0
    goal_err = np.linalg.norm(np.array([world.forward_kinematics(q)[0] for q in data["goal_joints"][data["step"] == 0]])
                              - data["goal_position"][data["step"] == 0], axis=1)
    summary = {"mode": meta["mode"], "trajectories": int(trajectories), "samples": int(len(data["step"])),
               "samples_per_trajectory_mean": round(len(data["step"]) / max(1, trajectories), 2),
               "shards": len(_shard_paths(out_dir)), "image_shape": list(data["image"].shape[1:]),
               "depth": "depth" in data,
               "poses_in_workspace_fraction": round(float(inside.mean()), 3),
               "workspace_cell_coverage_5x10x5": round(coverage, 3),
               "ik_error_mm_max": round(float(goal_err.max() * 1000), 3)}
    if plot:
        from .plots import coverage_plot

        coverage_plot(os.path.join(out_dir, "coverage.png"), ee, data["goal_position"], low, high, meta["mode"])
    return summary


def split_trajectories(trajectory: np.ndarray, test_fraction: float, seed: int) -> Tuple[np.ndarray, np.ndarray]:
    """Boolean train / test masks over samples, splitting whole trajectories (no sphere in both)."""
    ids = np.unique(trajectory)
    rng = np.random.default_rng(seed)
    test_ids = rng.choice(ids, size=max(1, int(round(len(ids) * test_fraction))), replace=False)
    test = np.isin(trajectory, test_ids)
    return ~test, test


def labels(data: Dict[str, np.ndarray], target: str, max_step: float = 0.2) -> np.ndarray:
    """Targets of ``target``: ``goal`` (open loop: goal joints), ``step`` (closed loop: the bounded step from
    the sample's joints toward its goal joints, :func:`.planner.bounded_step`, consistent wherever the pose came
    from) or ``next`` (the previous engineer's closed-loop label: the next waypoint of the quintic planned once
    from the trajectory's start pose)."""
    from .planner import bounded_step

    if target == "goal":
        return data["goal_joints"].astype(np.float32)
    if target == "next":
        return data["next_waypoint"].astype(np.float32)
    if target == "step":
        return bounded_step(data["joints"], data["goal_joints"], max_step).astype(np.float32)
    raise ValueError(f"target must be goal, step or next, got {target!r}")


def export_offline(data: Dict[str, np.ndarray], target: str, size: int, train_path: str, test_path: str,
                   test_fraction: float = 0.3, seed: int = 0, max_step: float = 0.2,
                   extra_train: Optional[Dict[str, np.ndarray]] = None, use_depth: bool = False) -> Dict[str, int]:
    """tf_node offline .npz files (input_0 image (N, 3 or 4, size, size) as :func:`net_input`, input_1
    joints, target) from samples; ``target`` as in :func:`labels`. ``extra_train`` (DAgger's aggregated
    samples) all go to the training file, so the test file stays the held-out 30 % of the recorded
    trajectories."""
    y = labels(data, target, max_step)
    train, test = split_trajectories(data["trajectory"], test_fraction, seed)
    os.makedirs(os.path.dirname(os.path.abspath(train_path)), exist_ok=True)
    parts = {"train": [(data, train, y)], "test": [(data, test, y)]}
    if extra_train is not None and len(extra_train["step"]):
        parts["train"].append((extra_train, np.ones(len(extra_train["step"]), bool),
                               labels(extra_train, target, max_step)))
    counts = {}
    for name, path in (("train", train_path), ("test", test_path)):
        cols = {k: [] for k in ("input_0", "input_1", "target", "trajectory", "goal_position")}
        for d, mask, yy in parts[name]:
            idx = np.flatnonzero(mask)
            depth = d.get("depth")
            channels = 4 if use_depth else 3
            cols["input_0"].append(
                np.stack([net_input(d["image"][i], None if depth is None else depth[i], size, use_depth)
                          for i in idx]) if len(idx) else np.zeros((0, channels, size, size), np.float32))
            cols["input_1"].append(d["joints"][idx])
            cols["target"].append(yy[idx])
            cols["trajectory"].append(d["trajectory"][idx])
            cols["goal_position"].append(d["goal_position"][idx])
        arrays = {k: np.concatenate(v) for k, v in cols.items()}
        np.savez(path, **arrays)
        counts[name] = int(len(arrays["target"]))
    return counts


def save_samples(out_dir: str, rows: Dict[str, List]) -> Dict[str, np.ndarray]:
    """Write samples (lists per FIELD) as one shard of a data set directory (atomic); returns the arrays."""
    os.makedirs(out_dir, exist_ok=True)
    out = {k: np.asarray(rows[k]) for k in FIELDS}
    for k in ("joints", "next_waypoint", "goal_joints", "goal_position"):
        out[k] = out[k].astype(np.float32).reshape(-1, 3 if k == "goal_position" else 6)
    out["trajectory"] = out["trajectory"].astype(np.int32)
    out["step"] = out["step"].astype(np.int16)
    out["image"] = out["image"].astype(np.uint8)
    out["depth"] = out["depth"].astype(np.uint16)
    _atomic_savez(os.path.join(out_dir, "shard_00000.npz"), out)
    return out


def parse_recorder_args(argv: Optional[Sequence[str]], description: str) -> Tuple[str, RecorderConfig]:
    """The recorders' command line (this module's and :mod:`.ros_recorder`'s): output folder and config."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--out", required=True)
    parser.add_argument("--mode", choices=MODES, default="same-start")
    parser.add_argument("--trajectories", type=int, default=2300)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--per-shard", type=int, default=100)
    args = parser.parse_args(argv)
    return args.out, RecorderConfig(mode=args.mode, trajectories=args.trajectories, seed=args.seed,
                                    trajectories_per_shard=args.per_shard)


def main(argv=None) -> None:
    out, config = parse_recorder_args(argv, "Record the UR10 reaching data set (resumable).")
    summary = record(out, config)
    print(json.dumps(summary, indent=2))


if __name__ == "__main__":
    main()
