"""Learning rules, one file each, behind the contract of :mod:`tf_node.algorithms.base`.

``supervised`` (the default, the thesis's), ``td3`` (and ``ddpg``, its special case) and ``sac``.
:func:`build_algorithm` makes the configured one around the model the config describes.
"""
from __future__ import annotations

import dataclasses

import torch

from tf_node.algorithms.base import ActionSelector, Algorithm  # noqa: F401 - the contract
from tf_node.algorithms.sac import SAC
from tf_node.algorithms.supervised import Supervised
from tf_node.algorithms.td3 import TD3


def policy_model_config(config):
    """The ModelConfig the policy network is built from: SAC's outputs mean and log std per action dimension."""
    if config.algorithm.name == "sac":
        return dataclasses.replace(config.model, output_shape=[2 * config.model.output_shape[0]])
    return config.model


def build_algorithm(config, model: torch.nn.Module) -> Algorithm:
    """The rule ``config.algorithm.name`` (a NodeConfig) around ``model`` (built from
    :func:`policy_model_config`), its critics seeded from ``config.seed`` like the model."""
    algorithm = config.algorithm
    shapes = config.model.input_shapes
    if algorithm.name == "supervised":
        return Supervised(model, shapes, config.model.output_shape, config.learners.loss)
    torch.manual_seed(config.seed + 1)  # the critics' initialisation, independent of the policy's
    common = dict(critic_hidden=algorithm.critic_hidden, activation=config.model.activation,
                  gamma=algorithm.gamma, tau=algorithm.tau, critic_learning_rate=algorithm.critic_learning_rate)
    dim = config.model.output_shape[0]
    if algorithm.name in ("td3", "ddpg"):
        ddpg = algorithm.name == "ddpg"
        built = TD3(model, shapes, dim, policy_delay=1 if ddpg else algorithm.policy_delay,
                    target_noise=0.0 if ddpg else algorithm.target_noise,
                    target_noise_clip=algorithm.target_noise_clip, **common)
        built.name = algorithm.name
    elif algorithm.name == "sac":
        built = SAC(model, shapes, dim, initial_temperature=algorithm.initial_temperature,
                    learn_temperature=algorithm.learn_temperature,
                    target_entropy=algorithm.target_entropy_per_dim * dim, **common)
    else:
        raise ValueError(f"algorithm.name: unknown {algorithm.name!r}")
    return built.to(next(model.parameters()).device)
