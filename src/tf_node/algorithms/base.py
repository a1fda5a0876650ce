"""The contract of a learning rule: what the learners, the actors and checkpoints need from an algorithm.

An :class:`Algorithm` is one ``nn.Module`` holding every network of the rule (policy, critics, target
networks, SAC's temperature), so that one ``share_memory()`` puts all of them where learner processes
update them, and one ``state_dict()`` is what a checkpoint stores. It is used in two places:

the learner (:mod:`tf_node.core.learner`), for each mini-batch::

    optimizers = algorithm.make_optimizers(learner_config)      # once, per learner
    columns = replay.sample_columns(batch_size, generator)       # laid out as algorithm.replay_fields
    loss = algorithm.update(columns, optimizers, update_index, generator)   # None: skipped, nothing changed
    store.publish(algorithm.policy)                              # what the actors run

the actor (:mod:`tf_node.core.actor`), for each world state::

    output = policy(observation)                                 # its own copy of algorithm.policy
    action = selector.select(output, exploration_scale, generator)   # in [-1, 1]; scale 0 = deterministic

Actors hold the policy and an :class:`ActionSelector` (no network): the critics never leave the learners.
"""
from __future__ import annotations

import math
from typing import Dict, List, Optional, Sequence, Tuple

import torch
from torch import nn

Field = Tuple[str, Tuple[int, ...]]
"""A replay memory column: its name and the shape of one sample."""


class ActionSelector:
    """Turns the policy's raw output into an action in [-1, 1]; ``scale`` is the exploration scale (0 = the
    deterministic action an evaluation episode takes)."""

    def select(self, output: torch.Tensor, scale: float, generator: torch.Generator) -> torch.Tensor:
        raise NotImplementedError


class IdentitySelector(ActionSelector):
    """Supervised learning: the model output is the action, no exploration."""

    def select(self, output: torch.Tensor, scale: float, generator: torch.Generator) -> torch.Tensor:
        return output


class Algorithm(nn.Module):
    """Base class of a learning rule; subclasses own their networks and their update."""

    name = "base"
    policy: nn.Module
    """The network actors copy and run, and the parameter store versions."""

    def replay_fields(self) -> List[Field]:
        """The replay memory's columns, in the order :meth:`update` receives them."""
        raise NotImplementedError

    def make_optimizers(self, config) -> Dict[str, torch.optim.Optimizer]:
        """One learner's optimizers over the (possibly shared) networks; ``config`` is a LearnerConfig."""
        raise NotImplementedError

    def update(self, columns: Sequence[torch.Tensor], optimizers: Dict[str, torch.optim.Optimizer],
               update_index: int, generator: torch.Generator) -> Optional[float]:
        """One update on a mini-batch; returns the loss shown as the learner's loss, or None when the batch
        gave a non-finite loss and nothing was changed (the shared weights every actor runs stay finite)."""
        raise NotImplementedError

    def selector(self) -> ActionSelector:
        return IdentitySelector()

    @property
    def reinforcement(self) -> bool:
        """True for rules that learn from rewards (transitions, episodes), False for supervised learning."""
        return False


def all_finite(*values: torch.Tensor) -> bool:
    return all(math.isfinite(float(v)) for v in values)


def soft_update(target: nn.Module, source: nn.Module, tau: float) -> None:
    """Polyak averaging, target <- (1 - tau) target + tau source (SB3's and the TD3 paper's)."""
    with torch.no_grad():
        for t, s in zip(target.parameters(), source.parameters()):
            t.mul_(1.0 - tau).add_(s, alpha=tau)


def frozen_copy(module: nn.Module) -> nn.Module:
    """A target network: same weights, no gradients."""
    import copy

    target = copy.deepcopy(module)
    for parameter in target.parameters():
        parameter.requires_grad_(False)
    return target
