"""SAC (Haarnoja et al. 2018, the version with a learned temperature and two critics, as Stable-Baselines3's).

Networks: a Gaussian policy whose output is ``[mean, log_std]`` (twice the action's size), squashed by tanh
into [-1, 1]; two critics and their Polyak-averaged targets; ``log_alpha``, the log of the temperature.
One update, in SB3's order (``SAC.train``):

    a~, log pi(a~|s) = rsample of tanh(N(mean, std))          (with tanh's change-of-variables term)
    temperature loss = -log_alpha * (log pi + target_entropy)  (target_entropy = -action_dim by default)
    y = reward + gamma (1 - terminal) (min_i Q_i_target(s', a') - alpha log pi(a'|s')),  a' ~ pi(.|s')
    critic loss = 0.5 sum_i MSE(Q_i(s, a), y)
    policy loss = alpha log pi(a~|s) - min_i Q_i(s, a~)
    then Polyak-average the critics' targets.

An actor samples from the policy while it explores (``scale`` multiplies the standard deviation: 1 is the
policy's own, 0 the deterministic ``tanh(mean)`` of an evaluation episode).
"""
from __future__ import annotations

import math
from typing import Dict, Optional, Sequence, Tuple

import torch
import torch.nn.functional as F
from torch import nn

from tf_node.algorithms.base import ActionSelector
from tf_node.algorithms.supervised import make_optimizer
from tf_node.algorithms.td3 import TwinCritics, split_transitions

LOG_STD_MIN, LOG_STD_MAX = -20.0, 2.0
"""SB3's bounds on the policy's log standard deviation."""


def gaussian_parameters(output: torch.Tensor) -> Tuple[torch.Tensor, torch.Tensor]:
    """(mean, log_std) from the policy's output ``[..., 2 * action_dim]``; log_std clamped as SB3 does."""
    mean, log_std = output.chunk(2, dim=-1)
    return mean, log_std.clamp(LOG_STD_MIN, LOG_STD_MAX)


def squashed_sample(mean: torch.Tensor, log_std: torch.Tensor,
                    noise: torch.Tensor) -> Tuple[torch.Tensor, torch.Tensor]:
    """tanh(mean + std * noise) and its log-probability summed over the action's dimensions.

    log pi(a) = log N(u; mean, std) - sum log(1 - tanh(u)^2), with the second term in the numerically stable
    form 2 (log 2 - u - softplus(-2u)) (the same identity the SAC paper's appendix C uses)."""
    std = log_std.exp()
    u = mean + std * noise
    log_normal = (-0.5 * noise.pow(2) - log_std - 0.5 * math.log(2 * math.pi)).sum(-1, keepdim=True)
    correction = (2.0 * (math.log(2.0) - u - F.softplus(-2.0 * u))).sum(-1, keepdim=True)
    return torch.tanh(u), log_normal - correction


class SquashedGaussian(ActionSelector):
    def select(self, output: torch.Tensor, scale: float, generator: torch.Generator) -> torch.Tensor:
        mean, log_std = gaussian_parameters(output)
        if scale <= 0:
            return torch.tanh(mean)
        return torch.tanh(mean + scale * log_std.exp() * torch.randn(mean.shape, generator=generator))


class SAC(TwinCritics):
    name = "sac"

    def __init__(self, policy: nn.Module, observation_shapes: Sequence[Sequence[int]], action_dim: int,
                 critic_hidden: Sequence[int] = (256, 256), activation: str = "relu", gamma: float = 0.99,
                 tau: float = 0.005, initial_temperature: float = 1.0, learn_temperature: bool = True,
                 target_entropy: Optional[float] = None, critic_learning_rate: float = 0.0):
        super().__init__(policy, observation_shapes, action_dim, critic_hidden, activation, gamma, tau,
                         critic_learning_rate)
        if initial_temperature <= 0:
            raise ValueError(f"algorithm.initial_temperature must be > 0, got {initial_temperature}")
        self.log_alpha = nn.Parameter(torch.tensor([math.log(initial_temperature)]),
                                      requires_grad=bool(learn_temperature))
        self.learn_temperature = bool(learn_temperature)
        self.target_entropy = float(-self.action_dim if target_entropy is None else target_entropy)

    @property
    def temperature(self) -> float:
        return float(self.log_alpha.detach().exp())

    def selector(self) -> ActionSelector:
        return SquashedGaussian()

    def make_optimizers(self, config) -> Dict[str, torch.optim.Optimizer]:
        optimizers = super().make_optimizers(config)
        if self.learn_temperature:
            optimizers["temperature"] = make_optimizer(config.optimizer, [self.log_alpha], config.learning_rate,
                                                       fast=True)
        return optimizers

    def sample(self, observations: Sequence[torch.Tensor],
               generator: torch.Generator) -> Tuple[torch.Tensor, torch.Tensor]:
        mean, log_std = gaussian_parameters(self.policy(*observations))
        return squashed_sample(mean, log_std, torch.randn(mean.shape, generator=generator))

    def critic_target(self, reward: torch.Tensor, next_observations: Sequence[torch.Tensor],
                      terminal: torch.Tensor, alpha: torch.Tensor, generator: torch.Generator) -> torch.Tensor:
        with torch.no_grad():
            next_action, next_log_prob = self.sample(next_observations, generator)
            next_q = self.min_target_q(next_observations, next_action)
            return reward + self.gamma * (1.0 - terminal) * (next_q - alpha * next_log_prob)

    def update(self, columns: Sequence[torch.Tensor], optimizers: Dict[str, torch.optim.Optimizer],
               update_index: int, generator: torch.Generator) -> Optional[float]:
        obs, action, reward, next_obs, terminal = split_transitions(columns, len(self.observation_shapes))
        policy_action, log_prob = self.sample(obs, generator)
        if self.learn_temperature:
            temperature_loss = -(self.log_alpha * (log_prob.detach() + self.target_entropy)).mean()
        alpha = self.log_alpha.detach().exp()
        target = self.critic_target(reward, next_obs, terminal, alpha, generator)
        critic_loss = 0.5 * self.critic_loss(obs, action, target)
        value = float(critic_loss.detach())
        if not math.isfinite(value):
            return None
        if self.learn_temperature:
            optimizers["temperature"].zero_grad(set_to_none=True)
            temperature_loss.backward()
            optimizers["temperature"].step()
        optimizers["critic"].zero_grad(set_to_none=True)
        critic_loss.backward()
        optimizers["critic"].step()
        # Through the critics' new weights without their gradients: their step above already took its own.
        q_policy = torch.amin(self.critics(obs, policy_action, detached=True), dim=0)
        policy_loss = (alpha * log_prob - q_policy).mean()
        if math.isfinite(float(policy_loss.detach())):
            optimizers["policy"].zero_grad(set_to_none=True)
            policy_loss.backward()
            optimizers["policy"].step()
        self.update_critic_targets()
        return value
