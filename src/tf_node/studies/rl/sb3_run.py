"""One Stable-Baselines3 seed of a task on its gymnasium env, with the study's hyperparameters.

Learning runs in chunks of ``eval_every`` environment steps; after each, the deterministic policy is
evaluated on the held-out episodes (outside the timed ``learn`` calls, as tf_node's wall time is measured
over its training interval)."""
from __future__ import annotations

import time
from typing import Any, Callable, Dict, Optional

import numpy as np
import torch

from tf_node.studies.rl.evaluate import evaluate, make_env
from tf_node.studies.rl.study import TaskConfig


def build_agent(task: str, config: TaskConfig, seed: int, env):
    from stable_baselines3 import SAC, TD3
    from stable_baselines3.common.logger import Logger
    from stable_baselines3.common.noise import NormalActionNoise

    h = config.hyper
    common = dict(learning_rate=h.learning_rate, buffer_size=h.buffer_size, learning_starts=h.learning_starts,
                  batch_size=h.batch_size, tau=h.tau, gamma=h.gamma, train_freq=1,
                  gradient_steps=int(round(h.updates_per_step)), policy_kwargs=dict(net_arch=list(h.hidden)),
                  seed=seed, verbose=0, device="cpu")
    if h.algorithm == "td3":
        dim = env.action_space.shape[0]
        # SB3 adds the noise to the action scaled to [-1, 1], as tf_node's actors do.
        noise = NormalActionNoise(np.zeros(dim), h.exploration * np.ones(dim))
        agent = TD3("MlpPolicy", env, action_noise=noise, policy_delay=h.policy_delay,
                    target_policy_noise=h.target_noise, target_noise_clip=h.target_noise_clip, **common)
    elif h.algorithm == "sac":
        ent_coef = f"auto_{h.initial_temperature}" if h.learn_temperature else h.initial_temperature
        agent = SAC("MlpPolicy", env, ent_coef=ent_coef,
                    target_entropy=h.target_entropy_per_dim * env.action_space.shape[0], **common)
    else:
        raise ValueError(f"hyper.algorithm: td3 or sac, got {h.algorithm!r}")
    # SB3's default logger makes an empty /tmp/SB3-<time> folder at every learn() call (one per evaluation
    # chunk); a logger with no outputs keeps its records in memory only.
    agent.set_logger(Logger(folder=None, output_formats=[]))
    return agent


def run_seed(task: str, config: TaskConfig, seed: int,
             progress: Optional[Callable[[int], None]] = None) -> Dict[str, Any]:
    torch.set_num_threads(1)
    env, eval_env = make_env(task), make_env(task)
    agent = build_agent(task, config, seed, env)
    act = (lambda observation: agent.predict(observation, deterministic=True)[0])
    curve, learn_s, done = [], 0.0, 0
    while done < config.env_steps:
        chunk = min(config.eval_every, config.env_steps - done)
        started = time.perf_counter()
        agent.learn(chunk, reset_num_timesteps=False)
        learn_s += time.perf_counter() - started
        done += chunk
        curve.append({"env_steps": done, **evaluate(eval_env, act, config.eval_episodes)})
        if progress is not None:
            progress(done)
    final = evaluate(eval_env, act, config.final_eval_episodes)
    env.close()
    eval_env.close()
    return {"curve": curve, "final": final, "env_steps": done, "learn_s": learn_s,
            "wall_s_per_1k_env_steps": 1000.0 * learn_s / done, "gradient_steps": int(agent._n_updates)}
