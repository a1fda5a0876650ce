"""The held-out evaluation both frameworks share: deterministic episodes on the gymnasium env, episode i
set up from held-out start i (``reset(options={"eval_index": i})``), as tf_node's evaluation episodes are."""
from __future__ import annotations

from typing import Callable, Dict

import numpy as np

from tf_node.envs.husky_goal import HuskyGoalEnv
from tf_node.envs.panda_reach import PandaReachEnv
from tf_node.envs.ur10_reach import Ur10ReachEnv

ENVS = {"husky_goal": HuskyGoalEnv, "ur10_reach": Ur10ReachEnv, "panda_reach": PandaReachEnv}


def make_env(task: str):
    return ENVS[task]()


def evaluate(env, act: Callable[[np.ndarray], np.ndarray], episodes: int) -> Dict[str, float]:
    """Success rate, mean and std return, mean steps over held-out episodes 0..episodes-1."""
    successes, returns, steps = [], [], []
    for index in range(episodes):
        observation, _ = env.reset(options={"eval_index": index})
        total, count = 0.0, 0
        while True:
            observation, reward, terminated, truncated, info = env.step(act(observation))
            total += reward
            count += 1
            if terminated or truncated:
                break
        successes.append(bool(info["is_success"]))
        returns.append(total)
        steps.append(count)
    return {"episodes": episodes, "success_rate": float(np.mean(successes)), "mean_return": float(np.mean(returns)),
            "std_return": float(np.std(returns)), "mean_steps": float(np.mean(steps))}
