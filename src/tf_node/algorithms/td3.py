"""TD3 (Fujimoto et al. 2018), and DDPG as its special case (no policy delay, no target smoothing).

Networks: a deterministic policy ``pi(obs)`` whose output is squashed by tanh into [-1, 1], two critics
``Q1, Q2(obs, action)`` and a target copy of each of the three. The replay memory holds transitions
(observation, action in [-1, 1], reward, next observation, terminal). One update, as in the paper and in
Stable-Baselines3's ``TD3.train``:

    a'  = clip(tanh(pi_target(next_obs)) + clip(N(0, target_noise), -c, c), -1, 1)
    y   = reward + gamma * (1 - terminal) * min(Q1_target, Q2_target)(next_obs, a')
    critic loss = MSE(Q1(obs, action), y) + MSE(Q2(obs, action), y)
    every policy_delay updates: policy loss = -Q1(obs, tanh(pi(obs))), then Polyak-average the targets.

A time limit is not terminal: the transition bootstraps from the next observation (``terminal`` = 0).
"""
from __future__ import annotations

import math
from typing import Dict, List, Optional, Sequence

import torch
import torch.nn.functional as F
from torch import nn

from tf_node.algorithms.base import ActionSelector, Algorithm, Field, frozen_copy, soft_update
from tf_node.algorithms.supervised import make_optimizer
from tf_node.models.mlp import MLP


def transition_fields(observation_shapes: Sequence[Sequence[int]], action_dim: int) -> List[Field]:
    """The replay columns of an off-policy RL rule: obs_i..., action, reward, next_obs_i..., terminal."""
    shapes = [tuple(s) for s in observation_shapes]
    return ([(f"obs_{i}", s) for i, s in enumerate(shapes)] + [("action", (action_dim,)), ("reward", (1,))]
            + [(f"next_obs_{i}", s) for i, s in enumerate(shapes)] + [("terminal", (1,))])


def split_transitions(columns: Sequence[torch.Tensor], observations: int):
    """(obs list, action, reward, next obs list, terminal) from the columns of :func:`transition_fields`."""
    k = observations
    return list(columns[:k]), columns[k], columns[k + 1], list(columns[k + 2:2 * k + 2]), columns[2 * k + 2]


class Critic(nn.Module):
    """Q(obs, action): an MLP over the flattened observations and the action."""

    def __init__(self, observation_shapes: Sequence[Sequence[int]], action_dim: int, hidden: Sequence[int],
                 activation: str = "relu"):
        super().__init__()
        self.net = MLP(list(observation_shapes) + [[action_dim]], [1], hidden, activation)

    def forward(self, observations: Sequence[torch.Tensor], action: torch.Tensor) -> torch.Tensor:
        return self.net(*observations, action)


class GaussianNoise(ActionSelector):
    """tanh of the policy output plus N(0, scale) noise per dimension (TD3's and DDPG's exploration; Ape-X gives
    each actor its own scale). The actor clips the result into [-1, 1] and counts the actions it had to clip."""

    def select(self, output: torch.Tensor, scale: float, generator: torch.Generator) -> torch.Tensor:
        action = torch.tanh(output)
        if scale > 0:
            action = action + scale * torch.randn(action.shape, generator=generator)
        return action


class TwinCritics(Algorithm):
    """What TD3 and SAC share: a policy, two critics Q1, Q2(obs, action) with Polyak-averaged targets, the
    transition replay columns, and one optimizer for the policy and one for both critics."""

    def __init__(self, policy: nn.Module, observation_shapes: Sequence[Sequence[int]], action_dim: int,
                 critic_hidden: Sequence[int], activation: str, gamma: float, tau: float,
                 critic_learning_rate: float):
        super().__init__()
        self.policy = policy
        self.observation_shapes = [tuple(s) for s in observation_shapes]
        self.action_dim = int(action_dim)
        self.critic_1 = Critic(observation_shapes, action_dim, critic_hidden, activation)
        self.critic_2 = Critic(observation_shapes, action_dim, critic_hidden, activation)
        self.critic_1_target = frozen_copy(self.critic_1)
        self.critic_2_target = frozen_copy(self.critic_2)
        self.gamma, self.tau = float(gamma), float(tau)
        self.critic_learning_rate = float(critic_learning_rate)

    @property
    def reinforcement(self) -> bool:
        return True

    def replay_fields(self) -> List[Field]:
        return transition_fields(self.observation_shapes, self.action_dim)

    def make_optimizers(self, config) -> Dict[str, torch.optim.Optimizer]:
        critic_rate = self.critic_learning_rate or config.learning_rate
        return {"policy": make_optimizer(config.optimizer, self.policy.parameters(), config.learning_rate),
                "critic": make_optimizer(config.optimizer, list(self.critic_1.parameters())
                                         + list(self.critic_2.parameters()), critic_rate)}

    def update_critic_targets(self) -> None:
        soft_update(self.critic_1_target, self.critic_1, self.tau)
        soft_update(self.critic_2_target, self.critic_2, self.tau)


class TD3(TwinCritics):
    name = "td3"

    def __init__(self, policy: nn.Module, observation_shapes: Sequence[Sequence[int]], action_dim: int,
                 critic_hidden: Sequence[int] = (256, 256), activation: str = "relu", gamma: float = 0.99,
                 tau: float = 0.005, policy_delay: int = 2, target_noise: float = 0.2,
                 target_noise_clip: float = 0.5, critic_learning_rate: float = 0.0):
        super().__init__(policy, observation_shapes, action_dim, critic_hidden, activation, gamma, tau,
                         critic_learning_rate)
        self.policy_target = frozen_copy(policy)
        self.policy_delay = max(1, int(policy_delay))
        self.target_noise, self.target_noise_clip = float(target_noise), float(target_noise_clip)

    def selector(self) -> ActionSelector:
        return GaussianNoise()

    def policy_action(self, observations: Sequence[torch.Tensor], target: bool = False) -> torch.Tensor:
        return torch.tanh((self.policy_target if target else self.policy)(*observations))

    def critic_target(self, reward: torch.Tensor, next_observations: Sequence[torch.Tensor],
                      terminal: torch.Tensor, generator: torch.Generator) -> torch.Tensor:
        """y = r + gamma (1 - terminal) min_i Q_i_target(s', a'), a' the smoothed target action."""
        with torch.no_grad():
            next_action = self.policy_action(next_observations, target=True)
            if self.target_noise > 0:
                noise = (self.target_noise * torch.randn(next_action.shape, generator=generator)).clamp_(
                    -self.target_noise_clip, self.target_noise_clip)
                next_action = (next_action + noise).clamp_(-1.0, 1.0)
            next_q = torch.min(self.critic_1_target(next_observations, next_action),
                               self.critic_2_target(next_observations, next_action))
            return reward + self.gamma * (1.0 - terminal) * next_q

    def update(self, columns: Sequence[torch.Tensor], optimizers: Dict[str, torch.optim.Optimizer],
               update_index: int, generator: torch.Generator) -> Optional[float]:
        obs, action, reward, next_obs, terminal = split_transitions(columns, len(self.observation_shapes))
        target = self.critic_target(reward, next_obs, terminal, generator)
        critic_loss = F.mse_loss(self.critic_1(obs, action), target) + F.mse_loss(self.critic_2(obs, action), target)
        value = float(critic_loss.detach())
        if not math.isfinite(value):
            return None
        optimizers["critic"].zero_grad(set_to_none=True)
        critic_loss.backward()
        optimizers["critic"].step()
        if update_index % self.policy_delay == 0:
            policy_loss = -self.critic_1(obs, self.policy_action(obs)).mean()
            if math.isfinite(float(policy_loss.detach())):
                optimizers["policy"].zero_grad(set_to_none=True)
                policy_loss.backward()
                optimizers["policy"].step()
            self.update_critic_targets()
            soft_update(self.policy_target, self.policy, self.tau)
        return value
