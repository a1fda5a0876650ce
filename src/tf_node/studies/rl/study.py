"""The RL study's configuration (``config/rl_full.yaml``, ``config/rl_test.yaml``)."""
from __future__ import annotations

import dataclasses
import os
from typing import Any, Dict, List

import yaml

from tf_node.typed_config import from_mapping

PACKAGE_DIR = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(
    os.path.realpath(__file__))))))


@dataclasses.dataclass
class Hyper:
    """The hyperparameters both frameworks get (SB3's names in brackets)."""

    algorithm: str = "td3"
    """td3 or sac (the same for tf_node's ``algorithm.name`` and SB3's class)."""
    learning_rate: float = 1e-3
    batch_size: int = 128
    hidden: List[int] = dataclasses.field(default_factory=lambda: [64, 64])
    """Policy and critic widths (net_arch)."""
    buffer_size: int = 100000
    learning_starts: int = 1000
    """Random actions and no updates until the replay holds this many transitions."""
    gamma: float = 0.99
    tau: float = 0.005
    policy_delay: int = 2
    target_noise: float = 0.2
    target_noise_clip: float = 0.5
    exploration: float = 0.1
    """TD3: Gaussian action noise std in the [-1, 1] action space (SB3's NormalActionNoise); SAC: unused."""
    updates_per_step: float = 1.0
    """Gradient steps per environment step (train_freq=1, gradient_steps=1)."""


@dataclasses.dataclass
class TaskConfig:
    env_steps: int = 15000
    """Environment steps per seed, for both frameworks (all of tf_node's actors together)."""
    eval_every: int = 2500
    """A learning-curve point (held-out evaluation) every this many environment steps."""
    eval_episodes: int = 20
    """Held-out episodes per learning-curve point."""
    final_eval_episodes: int = 100
    """Held-out episodes of the final evaluation (the issue: 100)."""
    actors: int = 2
    """tf_node's actor-world pairs (m)."""
    actor_exploration: List[float] = dataclasses.field(default_factory=lambda: [0.1, 0.2])
    """tf_node's per-actor exploration scales (Ape-X); SB3's single env uses hyper.exploration."""
    hyper: Hyper = dataclasses.field(default_factory=Hyper)
    timeout_s: float = 1800.0
    """Longest one tf_node run may take before it is stopped and reported."""


@dataclasses.dataclass
class StudyConfig:
    seeds: List[int] = dataclasses.field(default_factory=lambda: [0, 1, 2])
    tasks: Dict[str, TaskConfig] = dataclasses.field(default_factory=dict)
    frameworks: List[str] = dataclasses.field(default_factory=lambda: ["ours", "sb3"])
    results_dir: str = "results/rl"
    work_dir: str = "data/rl/full"
    config_dir: str = ""

    def path(self, value: str) -> str:
        return value if os.path.isabs(value) else os.path.join(PACKAGE_DIR, value)


def load_study(path: str) -> StudyConfig:
    with open(path) as stream:
        values: Dict[str, Any] = yaml.safe_load(stream) or {}
    tasks = {name: from_mapping(TaskConfig, task or {}, f"tasks.{name}.") for name, task in
             (values.pop("tasks", None) or {}).items()}
    study = from_mapping(StudyConfig, values)
    study.tasks = tasks
    unknown = sorted(set(tasks) - {"husky_goal", "ur10_reach", "panda_reach"})
    if unknown:
        from tf_node.typed_config import ConfigError
        raise ConfigError(f"tasks: unknown task {unknown[0]!r} (husky_goal, ur10_reach, panda_reach)")
    return study
