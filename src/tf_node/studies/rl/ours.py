"""One tf_node seed of a task over ROS: ``launch/rl.launch`` (two lockstep bullet worlds and tf_node with the
task's RL transfer functions) against a private master, until tf_node reaches ``episodes.max_env_steps``,
writes its checkpoint and exits. The learning curve is tf_node's own evaluation CSV (its in-loop held-out
evaluations over ROS); the final evaluation runs the checkpoint's policy on the gymnasium env, on the same
held-out episodes as SB3's."""
from __future__ import annotations

import csv
import os
import shutil
import time
from typing import Any, Callable, Dict, List, Optional

import numpy as np
import torch

from tf_node.algorithms import build_algorithm, policy_model_config
from tf_node.config import action_bounds, load_config_file
from tf_node.core.episodes import to_bounds
from tf_node.models import build_model
from tf_node.ros.master import PrivateMaster
from tf_node.studies.rl.evaluate import evaluate, make_env
from tf_node.studies.rl.study import TaskConfig
from tf_node.studies.vdp.launcher import Launch, StageError, package_path, write_node_config

LAUNCH_ACTORS = 2
"""launch/rl.launch starts two worlds, world0 and world1."""


def algorithm_section(h) -> Dict[str, Any]:
    """tf_node's ``algorithm`` section for the study's hyperparameters ``h`` (a Hyper): only the keys the rule
    reads (tf_node warns about the others)."""
    algorithm = {"name": h.algorithm, "gamma": h.gamma, "tau": h.tau, "critic_hidden": list(h.hidden)}
    if h.algorithm in ("td3", "ddpg"):
        algorithm.update(policy_delay=h.policy_delay, target_noise=h.target_noise,
                         target_noise_clip=h.target_noise_clip)
    elif h.algorithm == "sac":
        algorithm.update(initial_temperature=h.initial_temperature, learn_temperature=h.learn_temperature,
                         target_entropy_per_dim=h.target_entropy_per_dim)
    return algorithm


def node_overrides(task: str, config: TaskConfig, seed: int, run_dir: str) -> Dict[str, Any]:
    h = config.hyper
    if config.actors != LAUNCH_ACTORS:
        raise ValueError(f"tasks.{task}.actors: launch/rl.launch starts {LAUNCH_ACTORS} worlds, got {config.actors}")
    return {
        "seed": seed,
        "algorithm": algorithm_section(h),
        "model": {"hidden": list(h.hidden)},
        "learners": {"mode": "process", "count": 1, "learning_rate": h.learning_rate, "batch_size": h.batch_size,
                     "updates_per_sample": h.updates_per_step, "max_update_lag": 10},
        "replay": {"capacity": h.buffer_size, "min_size": h.learning_starts},
        "actors": {"namespaces": [f"world{i}" for i in range(config.actors)],
                   "exploration": list(config.actor_exploration) if h.algorithm == "td3" else [1.0] * config.actors},
        "episodes": {"max_env_steps": config.env_steps, "eval_every_steps": config.eval_every,
                     "eval_episodes": config.eval_episodes, "log_csv": os.path.join(run_dir, "episodes.csv"),
                     "eval_csv": os.path.join(run_dir, "eval.csv"),
                     "tensorboard_dir": os.path.join(run_dir, "tensorboard")},
        "checkpoint_path": os.path.join(run_dir, "final.pt"),
        "transfer": {"watch": False},
    }


def _rows(path: str) -> List[Dict[str, float]]:
    if not os.path.isfile(path):
        return []
    with open(path) as stream:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(stream)]


def policy_actor(node_config_path: str, checkpoint: str) -> Callable[[np.ndarray], np.ndarray]:
    """The checkpoint's policy acting deterministically, as tf_node's evaluation episodes do."""
    config = load_config_file(node_config_path)
    policy = build_model(policy_model_config(config), config.seed)
    policy.load_state_dict(torch.load(checkpoint, map_location="cpu", weights_only=True)["model"])
    policy.eval()
    selector = build_algorithm(config, policy).selector()
    low, high = (torch.tensor(v) for v in action_bounds(config))
    generator = torch.Generator()

    def act(observation: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            action = selector.select(policy(torch.as_tensor(observation).unsqueeze(0))[0], 0.0, generator)
        return to_bounds(action.clamp(-1, 1), low, high).numpy()

    return act


def run_seed(task: str, config: TaskConfig, seed: int, work_dir: str,
             progress: Optional[Callable[[int], None]] = None,
             on_launch: Optional[Callable[[Launch, PrivateMaster], None]] = None) -> Dict[str, Any]:
    """One seed end to end; ``on_launch(launch, master)`` is called once roslaunch has been started (a profile
    watches its processes from there)."""
    run_dir = os.path.join(work_dir, task, config.hyper.algorithm, f"ours_seed{seed}")
    os.makedirs(run_dir, exist_ok=True)
    # A rerun starts clean: an old CSV row, checkpoint or TensorBoard event file would mix into this run's.
    for name in ("eval.csv", "episodes.csv", "final.pt"):
        if os.path.exists(os.path.join(run_dir, name)):
            os.unlink(os.path.join(run_dir, name))
    shutil.rmtree(os.path.join(run_dir, "tensorboard"), ignore_errors=True)
    node_config = write_node_config(package_path("config", f"rl_{task}.yaml"),
                                    node_overrides(task, config, seed, run_dir), os.path.join(run_dir, "tf_node.yaml"))
    master = PrivateMaster(run_dir)
    started = time.monotonic()
    try:
        launch = Launch("rl.launch", {"task": task, "config": node_config, "seed": seed, "output": "log"},
                        os.path.join(run_dir, "roslaunch.log"), master.env)
        try:
            if on_launch is not None:
                on_launch(launch, master)
            while launch.alive():
                if time.monotonic() - started > config.timeout_s:
                    raise StageError(f"{task} seed {seed}: not done after {config.timeout_s:.0f} s "
                                     f"({launch.log_path}):\n{launch.tail()}")
                episodes = _rows(os.path.join(run_dir, "episodes.csv"))
                if progress is not None and episodes:
                    progress(int(episodes[-1]["env_steps"]))
                time.sleep(1.0)
        finally:
            launch.stop()
        # roslaunch exits 0 whatever tf_node did: its own exit code says whether it ended cleanly (issue #28:
        # it had aborted at exit, -6, after writing final.pt, and this study took the run as good).
        launch.check_exit()
    finally:
        master.close()
    checkpoint = os.path.join(run_dir, "final.pt")
    if not os.path.isfile(checkpoint):
        raise StageError(f"{task} seed {seed}: tf_node wrote no checkpoint ({run_dir}/roslaunch.log)")
    episodes = [r for r in _rows(os.path.join(run_dir, "episodes.csv")) if not r["evaluation"]]
    curve = [{"env_steps": int(r["env_steps"]), "episodes": int(r["episodes"]), "success_rate": r["success_rate"],
              "mean_return": r["mean_return"], "std_return": r["std_return"], "mean_steps": r["mean_steps"]}
             for r in _rows(os.path.join(run_dir, "eval.csv"))]
    state = torch.load(checkpoint, map_location="cpu", weights_only=True)
    # tf_node wrote final.pt only on reaching episodes.max_env_steps (System.finished); the episode log's
    # last row stops at the last finished episode and would undercount the steps the updates were made on.
    env_steps = config.env_steps
    span_s = episodes[-1]["wall_s"] - episodes[0]["wall_s"] if len(episodes) > 1 else float("nan")
    span_steps = episodes[-1]["env_steps"] - episodes[0]["env_steps"] if len(episodes) > 1 else float("nan")
    updates = sum(int(s["updates"]) for s in state["learners"])
    env = make_env(task)
    final = evaluate(env, policy_actor(node_config, checkpoint), config.final_eval_episodes)
    env.close()
    return {"curve": curve, "final": final, "env_steps": env_steps, "gradient_steps": updates,
            "wall_s_per_1k_env_steps": 1000.0 * span_s / span_steps, "run_s": time.monotonic() - started}
