"""The checks across a config's keys (a learner group's agreement, the remote roles, the data sets named),
the ignored-key warnings, and making a missing data set with ``make_data``; each error names the key."""
from __future__ import annotations

import dataclasses
import os
from typing import Any, Callable, List, Mapping, Union

from tf_node.config.sections import ALGORITHMS, AlgorithmConfig, NodeConfig, action_bounds
from tf_node.data.sources import DatasetError, expand, is_bag_spec
from tf_node.typed_config import ConfigError


def validate(config: NodeConfig) -> NodeConfig:
    """Cross-field checks; raises :class:`ConfigError` naming the key."""
    check_remote(config)
    check_group(config)
    if not config.actors.namespaces and config.remote.role != "learner":
        raise ConfigError("actors.namespaces: at least one actor is needed (only remote.role: learner may "
                          "run without local actors)")
    if config.learners.count < 0:
        raise ConfigError(f"learners.count: must be >= 0, got {config.learners.count}")
    if config.learners.mode not in ("process", "thread", "serial"):
        raise ConfigError(f"learners.mode: process, thread or serial, got {config.learners.mode!r}")
    if config.replay.capacity < 1 or not 0 <= config.replay.min_size <= config.replay.capacity:
        raise ConfigError(f"replay: need capacity >= 1 and 0 <= min_size <= capacity, got "
                          f"capacity={config.replay.capacity}, min_size={config.replay.min_size}")
    if not 0 <= config.actors.realtime_priority <= 99:
        raise ConfigError(f"actors.realtime_priority: 0 (normal class) or a SCHED_FIFO priority 1-99, got "
                          f"{config.actors.realtime_priority}")
    algorithm = config.algorithm
    if algorithm.name not in ALGORITHMS:
        raise ConfigError(f"algorithm.name: one of {', '.join(ALGORITHMS)}, got {algorithm.name!r}")
    if algorithm.name != "supervised":
        if len(config.model.output_shape) != 1:
            raise ConfigError(f"model.output_shape: an RL policy's action is one vector, got {config.model.output_shape}")
        dim = config.model.output_shape[0]
        for key in ("action_low", "action_high"):
            bounds = getattr(algorithm, key)
            if bounds and len(bounds) != dim:
                raise ConfigError(f"algorithm.{key}: {len(bounds)} values for an action of {dim}")
        low, high = action_bounds(config)
        if any(lo >= hi for lo, hi in zip(low, high)):
            raise ConfigError(f"algorithm.action_low must be below action_high in every dimension: {low} vs {high}")
        if config.actors.exploration and len(config.actors.exploration) != len(config.actors.namespaces):
            raise ConfigError(f"actors.exploration: {len(config.actors.exploration)} scales for "
                              f"{len(config.actors.namespaces)} actors (one per namespace, or none)")
        if config.evaluation.dataset:
            raise ConfigError("evaluation.dataset: a test set of (input, target) pairs needs algorithm.name: "
                              "supervised; RL evaluates with episodes (episodes.eval_every_steps)")
    if config.learners.updates_per_sample < 0:
        raise ConfigError(f"learners.updates_per_sample: must be >= 0, got {config.learners.updates_per_sample}")
    if config.learners.batch_size < 1:
        raise ConfigError(f"learners.batch_size: must be >= 1, got {config.learners.batch_size}")
    for i, shape in enumerate(config.model.input_shapes):
        if not shape or any(d < 1 for d in shape):
            raise ConfigError(f"model.input_shapes[{i}]: dimensions must be >= 1, got {shape}")
    if not config.model.input_shapes:
        raise ConfigError("model.input_shapes: the model needs at least one input")
    if config.offline.enabled:
        if not config.offline.dataset:
            raise ConfigError("offline.dataset: offline.enabled is true but no dataset is named")
        for key in ("dataset", "test_dataset"):
            check_dataset(config, f"offline.{key}", getattr(config.offline, key))
    check_dataset(config, "evaluation.dataset", config.evaluation.dataset)
    if config.offline.exit_when_done and not config.offline.enabled:
        raise ConfigError("offline.exit_when_done: needs offline.enabled (there is no offline stage to wait for)")
    if config.learners.exit_after_updates < 0:
        raise ConfigError(f"learners.exit_after_updates: must be >= 0, got {config.learners.exit_after_updates}")
    if config.bags.reader not in ("auto", "rosbags", "rosbag"):
        raise ConfigError(f"bags.reader: auto, rosbags or rosbag, got {config.bags.reader!r}")
    if config.checkpoint_every_s < 0:
        raise ConfigError(f"checkpoint_every_s: must be >= 0 (0 = off), got {config.checkpoint_every_s}")
    if config.checkpoint_keep < 1:
        raise ConfigError(f"checkpoint_keep: must be >= 1, got {config.checkpoint_keep}")
    if config.learners.max_restarts < 0:
        raise ConfigError(f"learners.max_restarts: must be >= 0, got {config.learners.max_restarts}")
    if config.load_checkpoint not in ("", "auto") and not os.path.isfile(config.resolve(config.load_checkpoint)):
        raise ConfigError(f"load_checkpoint: file not found: {config.resolve(config.load_checkpoint)}")
    return config


REMOTE_ROLES = ("local", "learner", "actor")


def check_remote(config: NodeConfig) -> None:
    """The ``remote`` section against the rest; raises :class:`ConfigError` naming the key."""
    remote = config.remote
    if remote.role not in REMOTE_ROLES:
        raise ConfigError(f"remote.role: one of {', '.join(REMOTE_ROLES)}, got {remote.role!r}")
    if remote.role == "local":
        return
    for key in ("batch_rows", "publish_every_versions", "queue_size"):
        if getattr(remote, key) < 1:
            raise ConfigError(f"remote.{key}: must be >= 1, got {getattr(remote, key)}")
    for key in ("batch_period_s", "publish_period_s", "poll_period_s", "progress_period_s", "progress_timeout_s"):
        if getattr(remote, key) <= 0:
            raise ConfigError(f"remote.{key}: must be > 0, got {getattr(remote, key)}")
    if remote.role == "actor" and config.learners.count != 0:
        raise ConfigError(f"learners.count: an actor host (remote.role: actor) runs no learners, got "
                          f"{config.learners.count}")
    if config.algorithm.name != "supervised" and remote.progress_timeout_s <= remote.progress_period_s:
        raise ConfigError(f"remote.progress_timeout_s: must be longer than remote.progress_period_s "
                          f"({remote.progress_period_s}), got {remote.progress_timeout_s}: every report would be stale")
    if remote.role == "learner" and not config.actors.namespaces and config.learners.mode == "serial":
        raise ConfigError("learners.mode: serial learners are stepped by local actors; a learner host without "
                          "them needs process or thread")


GROUP_KEYS = ("model", "algorithm", "learners.optimizer", "learners.learning_rate", "learners.loss",
              "learners.batch_size", "learners.count", "learners.publish_every")
"""What the members of a learner group must share; the seed may differ (rank 0's parameters are broadcast)."""


def check_group(config: NodeConfig) -> None:
    group = config.learners.group
    if group.world_size < 1 or not 0 <= group.rank < group.world_size:
        raise ConfigError(f"learners.group: need world_size >= 1 and 0 <= rank < world_size, got "
                          f"world_size={group.world_size}, rank={group.rank}")
    if group.world_size == 1:
        return
    if not group.master_addr:
        raise ConfigError("learners.group.master_addr: rank 0's address is needed for a group")
    if group.backend not in ("gloo", "nccl"):
        raise ConfigError(f"learners.group.backend: gloo or nccl, got {group.backend!r}")
    if config.learners.max_updates_per_s:
        raise ConfigError("learners.max_updates_per_s: a learner group steps when all its members can; pace it "
                          "with learners.updates_per_sample instead")
    if config.learners.count != 1 or config.learners.mode == "serial":
        raise ConfigError(f"learners.count: a learner group has one learner process or thread per host, got "
                          f"{config.learners.count} ({config.learners.mode})")
    values = dataclasses.asdict(config)
    agreed = {}
    for key in GROUP_KEYS:
        section, _, name = key.partition(".")
        value = values[section][name] if name else values[section]
        if isinstance(value, dict):
            agreed.update({f"{key}.{k}": v for k, v in value.items()})
        else:
            agreed[key] = value
    group.agreed = agreed


def check_dataset(config: NodeConfig, key: str, value: Union[str, List[str]]) -> None:
    """A data-set key names an existing ``.npz`` or existing bags (a ``.bag``, a folder of them, a list)."""
    if not value:
        return
    if is_bag_spec(value, config.resolve):
        try:
            expand(value, config.resolve, key)
        except DatasetError as error:
            raise ConfigError(str(error)) from error
    elif not os.path.isfile(config.resolve(value)):
        raise ConfigError(f"{key}: file not found: {config.resolve(value)}")


RL_KEYS = ("action_low", "action_high", "gamma", "tau", "critic_hidden", "critic_learning_rate")
TD3_KEYS = ("policy_delay", "target_noise", "target_noise_clip")
SAC_KEYS = ("initial_temperature", "learn_temperature", "target_entropy_per_dim")
IGNORED_ALGORITHM_KEYS = {
    "supervised": RL_KEYS + TD3_KEYS + SAC_KEYS,
    "td3": SAC_KEYS,
    "ddpg": TD3_KEYS + SAC_KEYS,  # DDPG is TD3 with policy_delay 1 and no target smoothing, whatever they say
    "sac": TD3_KEYS,
}
"""The ``algorithm`` keys each rule does not read: set in a config, they are accepted and warned about."""


def ignored_keys(values: Mapping[str, Any]) -> List[str]:
    """A warning for each ``algorithm`` key the config sets that its rule does not use (a TD3 config switched to
    SAC keeps its ``target_noise``; SAC never reads it)."""
    algorithm = values.get("algorithm") or {}
    if not isinstance(algorithm, Mapping):
        return []
    name = algorithm.get("name", AlgorithmConfig.name)
    owners = {**{k: "TD3's" for k in TD3_KEYS}, **{k: "SAC's" for k in SAC_KEYS},
              **{k: "the RL rules'" for k in RL_KEYS}}
    return [f"algorithm.{key}: set, but algorithm.name {name} does not use it ({owners[key]}); ignored"
            for key in IGNORED_ALGORITHM_KEYS.get(name, ()) if key in algorithm]


DATASET_KEYS = (("offline", "dataset"), ("offline", "test_dataset"), ("evaluation", "dataset"))
"""The config's data-set keys that ``make_data`` may make."""


def missing_datasets(config: NodeConfig) -> List[str]:
    """``section.key: path`` of each ``.npz`` data set the config names (where it is used) that does not exist.
    Bags are recordings, which nothing can make: they are left to :func:`check_dataset`."""
    missing = []
    for section, key in DATASET_KEYS:
        if section == "offline" and not config.offline.enabled:
            continue
        value = getattr(getattr(config, section), key)
        if value and not is_bag_spec(value, config.resolve) and not os.path.isfile(config.resolve(value)):
            missing.append(f"{section}.{key}: {config.resolve(value)}")
    return missing


def make_missing_data(config: NodeConfig, log: Callable[[str], None] = print) -> List[str]:
    """Run ``make_data`` when a data set the config names is missing (see its docstring); returns what was
    missing. A command that fails raises :class:`ConfigError` with its output."""
    import shlex
    import subprocess
    import sys

    missing = missing_datasets(config)
    if not missing or not config.make_data:
        return missing
    command = [sys.executable, "-m", *shlex.split(config.make_data)]
    where = config.config_dir or os.getcwd()
    log(f"tf_node: {'; '.join(missing)} missing: making it with make_data (`python -m {config.make_data}` in {where})")
    result = subprocess.run(command, cwd=where, capture_output=True, text=True)
    if result.returncode != 0:
        raise ConfigError(f"make_data: `python -m {config.make_data}` failed (exit {result.returncode}): "
                          f"{(result.stderr or result.stdout).strip()[-2000:]}")
    for line in result.stdout.strip().splitlines():
        log(f"tf_node: make_data: {line}")
    return missing
