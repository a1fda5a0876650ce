"""Typed configuration of tf_node, loaded from the YAML file the launch file puts into ``~`` parameters.

Every field has a docstring: :mod:`tf_node.config.sections` is the reference for the config keys, and
:mod:`tf_node.config.checks` checks them against each other. :func:`load_config` turns a
nested mapping into :class:`NodeConfig`, and names the culprit for an unknown key, a missing file or a
value of the wrong type. The one seed of an experiment is ``NodeConfig.seed``.
"""
from __future__ import annotations

import os
from typing import Any, Callable, Mapping, Optional

import yaml

from tf_node.config.checks import (DATASET_KEYS, GROUP_KEYS, IGNORED_ALGORITHM_KEYS, REMOTE_ROLES, RL_KEYS,
                                   SAC_KEYS, TD3_KEYS, check_dataset, check_group, check_remote, ignored_keys,
                                   make_missing_data, missing_datasets, validate)
from tf_node.config.sections import (ALGORITHMS, PACKAGE_DIR, TRANSFER_DIR, ActorConfig, AlgorithmConfig, BagConfig,
                                     EpisodeConfig, EvaluationConfig, LearnerConfig, LearnerGroupConfig, ModelConfig,
                                     NodeConfig, OfflineConfig, RemoteConfig, ReplayConfig, RosConfig, TransferConfig,
                                     action_bounds, transfer_file_candidates)
from tf_node.typed_config import ConfigError, from_mapping, merge

__all__ = [  # every name users imported from tf_node.config when it was one file
    "ALGORITHMS", "PACKAGE_DIR", "TRANSFER_DIR", "ActorConfig", "AlgorithmConfig", "BagConfig", "EpisodeConfig",
    "EvaluationConfig", "LearnerConfig", "LearnerGroupConfig", "ModelConfig", "NodeConfig", "OfflineConfig",
    "RemoteConfig", "ReplayConfig", "RosConfig", "TransferConfig", "action_bounds", "transfer_file_candidates",
    "DATASET_KEYS", "GROUP_KEYS", "IGNORED_ALGORITHM_KEYS", "REMOTE_ROLES", "RL_KEYS", "SAC_KEYS", "TD3_KEYS",
    "check_dataset", "check_group", "check_remote", "ignored_keys", "make_missing_data", "missing_datasets",
    "validate", "ConfigError", "merge", "load_config", "load_config_file"]


def load_config(values: Optional[Mapping[str, Any]] = None, config_dir: str = "",
                make_data_log: Optional[Callable[[str], None]] = None,
                warn: Optional[Callable[[str], None]] = None) -> NodeConfig:
    """Build and validate a :class:`NodeConfig` from a mapping (the node's private parameters).

    With ``make_data_log`` (the node's log; other readers of a config leave it out) a missing data set is made
    first by the config's ``make_data``. ``warn`` gets :func:`ignored_keys`' warnings."""
    values = dict(values or {})
    values.pop("config_dir", None)
    config = from_mapping(NodeConfig, values)
    config.config_dir = config_dir
    if make_data_log is not None:
        make_missing_data(config, make_data_log)
    config = validate(config)
    if warn is not None:
        for warning in ignored_keys(values):
            warn(warning)
    return config


def load_config_file(path: str, overrides: Optional[Mapping[str, Any]] = None) -> NodeConfig:
    """Read a YAML config file; ``overrides`` (nested mapping) wins over its values."""
    if not os.path.isfile(path):
        raise ConfigError(f"config file not found: {path}")
    with open(path) as stream:
        try:
            values = yaml.safe_load(stream) or {}
        except yaml.YAMLError as error:
            raise ConfigError(f"{path}: not valid YAML: {error}") from error
    values = merge(values, overrides or {})
    return load_config(values, config_dir=os.path.dirname(os.path.abspath(path)))
