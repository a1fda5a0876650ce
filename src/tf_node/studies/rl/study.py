"""The RL study's configuration (``config/rl_full.yaml``, ``config/rl_test.yaml``).

Each task names the algorithms it runs (``tasks.NAME.algorithms: [td3, sac]``); every algorithm of a task runs
with the task's one ``hyper`` block, for each seed and framework. A run sees its algorithm as
``hyper.algorithm`` of :meth:`TaskConfig.for_algorithm`'s copy."""
from __future__ import annotations

import dataclasses
import os
from typing import Any, Dict, List

import yaml

from tf_node.typed_config import ConfigError, from_mapping

ALGORITHMS = ("td3", "sac")
"""What both frameworks run: tf_node's ``algorithm.name`` and SB3's class of the same name."""
TASKS = ("husky_goal", "ur10_reach", "panda_reach")

PACKAGE_DIR = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(
    os.path.realpath(__file__))))))


@dataclasses.dataclass
class Hyper:
    """The hyperparameters both frameworks get (SB3's names in brackets)."""

    algorithm: str = "td3"
    """The algorithm of one run (td3 or sac: tf_node's ``algorithm.name`` and SB3's class). Not a YAML key: the
    study sets it from ``tasks.NAME.algorithms`` (:meth:`TaskConfig.for_algorithm`); the benchmarks set it per case."""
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
    """TD3: Gaussian action noise std in the [-1, 1] action space (SB3's NormalActionNoise); SAC: unused (SAC
    samples from its own policy: SB3's SAC, and tf_node's actors at exploration 1.0, a multiplier of SAC's std)."""
    updates_per_step: float = 1.0
    """Gradient steps per environment step (train_freq=1, gradient_steps=1)."""
    initial_temperature: float = 1.0
    """SAC: the entropy temperature alpha at the start (tf_node's ``algorithm.initial_temperature``; SB3's
    ``ent_coef='auto_X'``, or ``ent_coef=X`` when the temperature is not learned)."""
    learn_temperature: bool = True
    """SAC: learn alpha toward the target entropy (SB3's ``ent_coef='auto...'``); false keeps the initial one."""
    target_entropy_per_dim: float = -1.0
    """SAC: target entropy per action dimension (tf_node's ``algorithm.target_entropy_per_dim``; SB3's
    ``target_entropy`` is this times the action's size)."""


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
    """tf_node's per-actor exploration scales under TD3 (Ape-X); SB3's single env uses hyper.exploration. Under SAC
    every actor samples from the policy (1.0)."""
    algorithms: List[str] = dataclasses.field(default_factory=lambda: ["td3"])
    """The algorithms this task runs, each for every seed and framework, in this order (td3, sac)."""
    hyper: Hyper = dataclasses.field(default_factory=Hyper)
    timeout_s: float = 1800.0
    """Longest one tf_node run may take before it is stopped and reported."""

    def for_algorithm(self, algorithm: str) -> "TaskConfig":
        """This task's config for one run of ``algorithm`` (one of :attr:`algorithms`)."""
        if algorithm not in self.algorithms:
            raise ValueError(f"{algorithm!r} is not one of this task's algorithms {self.algorithms}")
        return dataclasses.replace(self, hyper=dataclasses.replace(self.hyper, algorithm=algorithm))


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


def task_config(name: str, values: Any) -> TaskConfig:
    """``tasks.NAME`` of a study file, checked: errors name the dotted key."""
    values = values or {}
    hyper = values.get("hyper") if isinstance(values, dict) else None
    if isinstance(hyper, dict) and "algorithm" in hyper:
        raise ConfigError(f"tasks.{name}.hyper.algorithm: the study runs a list now; write "
                          f"tasks.{name}.algorithms: [{hyper['algorithm']}] (or [td3, sac])")
    config = from_mapping(TaskConfig, values, f"tasks.{name}.")
    if not config.algorithms:
        raise ConfigError(f"tasks.{name}.algorithms: empty; name at least one of {', '.join(ALGORITHMS)}")
    for i, algorithm in enumerate(config.algorithms):
        if algorithm not in ALGORITHMS:
            raise ConfigError(f"tasks.{name}.algorithms[{i}]: {algorithm!r} is not one of {', '.join(ALGORITHMS)}")
        if algorithm in config.algorithms[:i]:
            raise ConfigError(f"tasks.{name}.algorithms[{i}]: {algorithm!r} is named twice")
    return config


def load_study(path: str) -> StudyConfig:
    with open(path) as stream:
        values: Dict[str, Any] = yaml.safe_load(stream) or {}
    tasks = values.pop("tasks", None) or {}
    if not isinstance(tasks, dict):
        raise ConfigError(f"{path}: tasks: expected a mapping of task names, got {type(tasks).__name__}")
    unknown = sorted(set(tasks) - set(TASKS))
    if unknown:
        raise ConfigError(f"tasks: unknown task {unknown[0]!r} ({', '.join(TASKS)})")
    study = from_mapping(StudyConfig, values)
    study.tasks = {name: task_config(name, task) for name, task in tasks.items()}
    unknown = sorted(set(study.frameworks) - {"ours", "sb3"})
    if unknown:
        raise ConfigError(f"frameworks: unknown framework {unknown[0]!r} (ours, sb3)")
    return study
