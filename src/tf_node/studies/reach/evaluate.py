"""Evaluation of the reaching networks: open loop (numbers, heat maps, reach in sim) and closed loop in sim.

Both loops go through the study's transfer functions (transfer_functions/ur10_reach.py): the world's camera
images and joint states are packed into the same sensor_msgs the bullet node publishes (Image rgb8, Image
32FC1 depth, JointState), the world-state TF turns them into the model input, and the action TF's
JointTrajectory is executed by the world with ros_control semantics. This runs ROS-free against :class:`.world.ReachWorld` (the
simulation ur10_world.launch runs): no roscore, no tf2; the end-effector position is the world's ``ee_link``
position, the frame the node publishes on /tf.
"""
from __future__ import annotations

import importlib.util
import math
import os
import time
from typing import Dict, List, Optional

import numpy as np
import torch

from tf_node.config import TRANSFER_DIR
from tf_node.models import build_model
from tf_node.sim.trajectory import TrajectoryCommand, TrajectoryPoint

from .dataset import RecorderConfig, make_world, start_pose
from .planner import Planner


def load_transfer_functions(path: str = os.path.join(TRANSFER_DIR, "ur10_reach.py")):
    spec = importlib.util.spec_from_file_location("ur10_reach_tf", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def load_model(checkpoint: str):
    state = torch.load(checkpoint, map_location="cpu", weights_only=True)
    from tf_node.config import ModelConfig

    config = ModelConfig(**{k: v for k, v in state["model_config"].items() if k in ModelConfig.__dataclass_fields__})
    config.device = "cpu"
    model = build_model(config, 0)
    model.load_state_dict(state["model"])
    model.eval()
    return model


def _messages(world):
    """(Image rgb8, Image 32FC1 depth, JointState) of the world now, as the bullet node publishes them."""
    import sys

    from sensor_msgs.msg import Image, JointState

    rgb, depth = world.camera_rgbd()
    image = Image(height=rgb.shape[0], width=rgb.shape[1], encoding="rgb8", step=rgb.shape[1] * 3,
                  data=rgb.tobytes())
    depth_image = Image(height=depth.shape[0], width=depth.shape[1], encoding="32FC1",
                        is_bigendian=int(sys.byteorder != "little"), step=depth.shape[1] * 4,
                        data=depth.astype(np.float32).tobytes())
    positions, velocities, efforts = world.joint_states()
    joints = JointState(name=world.joint_names(), position=positions, velocity=velocities, effort=efforts)
    return image, depth_image, joints


def _input(tfs, params, image, depth, joints):
    return tfs.image_to_input(image, joints=joints, depth=depth, params=params)


def act(world, model, tfs, params, keep: Optional[Dict] = None) -> Optional[np.ndarray]:
    """One actor step through the TFs: observe, infer, send the trajectory to the world; returns the output.
    ``keep`` (a dict) receives the observation: ``rgb`` (H, W, 3) uint8, ``depth`` (H, W) uint16 mm and
    ``joints`` (6,)."""
    from .dataset import depth_from_msg, depth_to_mm, rgb_from_msg

    image, depth, joints = _messages(world)
    if keep is not None:
        keep["rgb"] = rgb_from_msg(image).copy()
        keep["depth"] = depth_to_mm(depth_from_msg(depth))
        keep["joints"] = np.asarray(joints.position, dtype=np.float32)
    inputs = _input(tfs, params, image, depth, joints)
    if inputs is None:
        return None
    with torch.no_grad():
        output = model(*[x.unsqueeze(0) for x in inputs])[0]
    msg = tfs.output_to_trajectory(output, image, params)
    points = [TrajectoryPoint(list(p.positions), time_from_start=p.time_from_start.to_sec()) for p in msg.points]
    world.execute_trajectory(TrajectoryCommand(list(msg.joint_names), points))
    return output.numpy()


def predict(model, images: np.ndarray, joints: np.ndarray, batch: int = 256) -> np.ndarray:
    out = []
    with torch.no_grad():
        for i in range(0, len(images), batch):
            out.append(model(torch.as_tensor(images[i:i + batch]), torch.as_tensor(joints[i:i + batch])).numpy())
    return np.concatenate(out)


def open_loop(checkpoint: str, test_npz: str, params: Dict, grid: Dict, sim_spheres: int, seed: int,
              out_dir: str) -> Dict:
    """Test joint MSE, Cartesian error by FK (test set and heat maps at three z), reach error in sim."""
    from .plots import heatmaps

    model = load_model(checkpoint)
    world = make_world()
    with np.load(test_npz) as d:
        images, joints, target, goals = d["input_0"], d["input_1"], d["target"], d["goal_position"]
    pred = predict(model, images, joints)
    mse = float(np.mean((pred - target) ** 2))
    ee = np.array([world.forward_kinematics(q)[0] for q in pred])
    err_cm = np.linalg.norm(ee - goals, axis=1) * 100
    # heat maps: arm at home, sphere on a grid at three heights
    tfs = load_transfer_functions()
    p = dict(params, loop="open")
    home = np.asarray(world.home)
    low, high = world.workspace_bounds()
    xs = np.linspace(low[0], high[0], grid["nx"])
    ys = np.linspace(low[1], high[1], grid["ny"])
    zs = grid["zs"]
    maps = np.zeros((len(zs), len(ys), len(xs)))
    world.set_joint_positions(home)
    world.step(1)
    for k, z in enumerate(zs):
        for j, y in enumerate(ys):
            for i, x in enumerate(xs):
                world.set_sphere_position([x, y, z])
                image, depth, js = _messages(world)
                inputs = _input(tfs, p, image, depth, js)
                with torch.no_grad():
                    q = model(*[t.unsqueeze(0) for t in inputs])[0].numpy()
                maps[k, j, i] = np.linalg.norm(world.forward_kinematics(q)[0] - np.array([x, y, z])) * 100
    heatmaps(os.path.join(out_dir, "open_loop_heatmaps.png"), xs, ys, zs, maps)
    # reach in simulation: the action TF sends the arm to the predicted goal
    rng = np.random.default_rng([seed, 7])
    reach = []
    steps = int(math.ceil((float(p.get("goal_seconds", 3.0)) + 1.0) / world.time_step))
    for _ in range(sim_spheres):
        sphere = rng.uniform(low, high)
        world.set_joint_positions(home)
        world.set_sphere_position(sphere)
        world.step(1)
        act(world, model, tfs, p)
        world.step(steps)
        reach.append(np.linalg.norm(world.ee_position() - sphere) * 100)
    return {"test_joint_mse": mse, "test_samples": int(len(target)),
            "cartesian_error_cm_mean": float(err_cm.mean()), "cartesian_error_cm_p95": float(np.percentile(err_cm, 95)),
            "heatmap_error_cm_mean": float(maps.mean()), "heatmap_zs": list(map(float, zs)),
            "heatmap_error_cm_mean_per_z": [float(m.mean()) for m in maps],
            "sim_reach_error_cm_mean": float(np.mean(reach)), "sim_reach_spheres": int(sim_spheres)}


def sphere_at(sphere0: np.ndarray, t: float, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """The moving sphere at ``t`` s into an episode: y(t) = y0 + 0.15 sin(2 pi t / 10 s), clipped to the cuboid."""
    sphere = np.array(sphere0, dtype=float)
    sphere[1] = float(np.clip(sphere0[1] + 0.15 * math.sin(2 * math.pi * t / 10.0), low[1], high[1]))
    return sphere


def closed_loop(checkpoint: str, params: Dict, episodes: int, seed: int, timeout_s: float = 15.0,
                tolerance_m: float = 0.05, moving: bool = False, start_mode: str = "uniform",
                record: Optional[List[Dict]] = None, traces: Optional[List[Dict]] = None,
                stop_on_success: bool = True) -> Dict:
    """Episodes from random start poses (the uniform recorder's start distribution, a held-out seed) to
    held-out spheres: every ``step_seconds`` the TFs turn the image and joints into the next waypoint, until
    ee_link is within ``tolerance_m`` of the sphere centre (success) or ``timeout_s`` sim seconds pass.
    ``moving``: the sphere moves along y, y(t) = y0 + 0.15 sin(2 pi t / 10 s), clipped to the cuboid.
    ``record`` (DAgger) receives every observation the net acted on (``rgb``, ``joints``, ``sphere``,
    ``episode``, ``step``); ``traces`` one dict per episode (times, distances, end-effector path, sphere).
    ``stop_on_success=False`` (DAgger) runs every episode to the timeout, success still counted the same."""
    model = load_model(checkpoint)
    tfs = load_transfer_functions()
    p = dict(params, loop="closed")
    world = make_world()
    planner = Planner(world)
    low, high = world.workspace_bounds()
    dt = world.time_step
    per_act = max(1, int(round(float(p.get("step_seconds", 0.25)) / dt)))
    rng = np.random.default_rng([seed, 1000 + int(moving)])
    recorder = RecorderConfig(mode=start_mode)
    results: List[Dict] = []
    started = time.monotonic()
    for _ in range(episodes):
        sphere0 = rng.uniform(low, high)
        q0 = start_pose(world, planner, start_mode, rng, recorder)
        world.set_joint_positions(q0)
        world.set_sphere_position(sphere0)
        world.step(1)
        t0 = world.sim_time
        success, elapsed, closest = False, timeout_s, float("inf")
        trace = {"t": [], "distance": [], "ee": [], "sphere": sphere0.tolist(), "success": False}
        step = 0
        while world.sim_time - t0 < timeout_s:
            t = world.sim_time - t0
            sphere = sphere0.copy()
            if moving:
                sphere = sphere_at(sphere0, t, low, high)
                world.set_sphere_position(sphere)
            ee = world.ee_position()
            distance = float(np.linalg.norm(ee - sphere))
            closest = min(closest, distance)
            trace["t"].append(t)
            trace["distance"].append(distance)
            trace["ee"].append(ee.tolist())
            if distance < tolerance_m and not success:
                success, elapsed = True, t
                if stop_on_success:
                    break
            keep = {} if record is not None else None
            act(world, model, tfs, p, keep)
            if keep is not None:
                record.append(dict(keep, sphere=sphere.copy(), episode=len(results), step=step))
            step += 1
            world.step(per_act)
        trace["success"] = success
        if traces is not None:
            traces.append(trace)
        results.append({"success": success, "seconds": elapsed, "closest_cm": closest * 100})
    ok = [r for r in results if r["success"]]
    return {"episodes": episodes, "success_rate": len(ok) / max(1, episodes),
            "median_seconds": float(np.median([r["seconds"] for r in ok])) if ok else None,
            "closest_cm_median": float(np.median([r["closest_cm"] for r in results])),
            "timeout_s": timeout_s, "tolerance_cm": tolerance_m * 100, "start": start_mode, "moving": moving,
            "commands_rejected": world.commands_rejected, "wall_seconds": round(time.monotonic() - started, 1)}
