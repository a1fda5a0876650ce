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

import functools
import math
from typing import Any, Dict, List, Optional, Sequence, Tuple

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


class StackedCritics(nn.Module):
    """``count`` critics Q_i(obs, action) as one network: layer k's weights of every critic in one tensor
    ``weight_k`` [count, in, out] and its biases in ``bias_k`` [count, 1, out], so that a layer of all critics is
    one ``torch.baddbmm`` (and its backward a few batched products) instead of one small matrix product per
    critic. At [64, 64] and batch 128 on one thread that is about 40 % less time for both critics' forward and
    backward than two :class:`Critic` modules (issue #29; ``make rl-bench`` measures the whole update).

    The weights are made as ``count`` separate :class:`Critic` modules would be, one after the other, and
    stacked, so a seed gives the networks it gave before the critics were stacked."""

    def __init__(self, observation_shapes: Sequence[Sequence[int]], action_dim: int, hidden: Sequence[int],
                 activation: str = "relu", count: int = 2):
        super().__init__()
        critics = [Critic(observation_shapes, action_dim, hidden, activation) for _ in range(count)]
        layers = [[layer for layer in critic.net.layers if isinstance(layer, nn.Linear)] for critic in critics]
        self.count, self.depth = int(count), len(layers[0])
        self.activation = activation
        self._names = [(f"weight_{k}", f"bias_{k}") for k in range(self.depth)]
        for k, (weight_name, bias_name) in enumerate(self._names):
            with torch.no_grad():
                weight = torch.stack([critic[k].weight.t() for critic in layers]).contiguous()
                bias = torch.stack([critic[k].bias for critic in layers]).unsqueeze(1)
            self.register_parameter(weight_name, nn.Parameter(weight))
            self.register_parameter(bias_name, nn.Parameter(bias))

    @staticmethod
    def inputs(observations: Sequence[torch.Tensor], action: torch.Tensor) -> torch.Tensor:
        """The critics' input, as :class:`Critic`'s MLP concatenates it: the flattened observations, the action."""
        return torch.cat([x.flatten(1) for x in observations] + [action], dim=1)

    def forward(self, observations: Sequence[torch.Tensor], action: torch.Tensor,
                detached: bool = False) -> torch.Tensor:
        """Every critic's Q(obs, action), [count, batch, 1]. ``detached``: through the weights' values without
        their gradients (a policy loss: its gradient goes to the action only, none is computed for the critics)."""
        x = self.inputs(observations, action)
        x = x.unsqueeze(0).expand(self.count, *x.shape)
        parameters, last, activate = self._parameters, self.depth - 1, ACTIVATIONS[self.activation]
        for k, (weight_name, bias_name) in enumerate(self._names):
            weight, bias = parameters[weight_name], parameters[bias_name]
            if detached:
                weight, bias = weight.detach(), bias.detach()
            x = torch.baddbmm(bias, x, weight)
            if k != last:
                x = activate(x)
        return x

    def single(self, index: int, observations: Sequence[torch.Tensor], action: torch.Tensor,
               detached: bool = False) -> torch.Tensor:
        """Q_index(obs, action) alone, [batch, 1] (TD3's policy loss reads Q1 only)."""
        x = self.inputs(observations, action)
        parameters, last, activate = self._parameters, self.depth - 1, ACTIVATIONS[self.activation]
        for k, (weight_name, bias_name) in enumerate(self._names):
            weight, bias = parameters[weight_name][index], parameters[bias_name][index]
            if detached:
                weight, bias = weight.detach(), bias.detach()
            x = torch.addmm(bias, x, weight)
            if k != last:
                x = activate(x)
        return x

    def view(self, index: int) -> "CriticView":
        return CriticView(self, index)

    # -- the layout of separate critics (checkpoints, optimizer states) -------------------------------------
    def per_critic(self, name: str, tensor: torch.Tensor) -> List[torch.Tensor]:
        """The stacked parameter ``name``'s (or a tensor of its shape, such as an Adam moment) per-critic
        pieces in nn.Linear's layout: weight [out, in], bias [out]; views, no copies."""
        if name.startswith("weight_"):
            return [tensor[i].t() for i in range(self.count)]
        return [tensor[i, 0] for i in range(self.count)]

    def stacked(self, name: str, pieces: Sequence[torch.Tensor]) -> torch.Tensor:
        """The inverse of :meth:`per_critic`: one stacked tensor from the critics' weights or biases."""
        if name.startswith("weight_"):
            return torch.stack([piece.t() for piece in pieces]).contiguous()
        return torch.stack(list(pieces)).unsqueeze(1)

    def layer_keys(self, k: int) -> Tuple[str, str]:
        """The names layer k's weight and bias had in a :class:`Critic` (``net.layers.<i>.weight``)."""
        return f"net.layers.{2 * k}.weight", f"net.layers.{2 * k}.bias"


ACTIVATIONS = {"relu": torch.relu, "tanh": torch.tanh, "elu": F.elu, "sigmoid": torch.sigmoid}
"""The critics' activations, as the MLP's (tf_node.models.mlp.ACTIVATIONS) but as functions."""


class _LayerView:
    def __init__(self, weight: torch.Tensor, bias: torch.Tensor):
        self.weight, self.bias = weight, bias


class _NetView:
    def __init__(self, layers: List[Any]):
        self.layers = layers


class CriticView:
    """One critic of a :class:`StackedCritics`, shaped as a separate :class:`Critic` was: ``net.layers[2k]``
    holds layer k's ``weight`` [out, in] and ``bias`` [out] as views of the stacked parameters (writing into
    them, under ``no_grad``, changes the stacked network), and calling it computes this critic's Q alone.
    A view holds no parameters of its own; ``TwinCritics.critic_1`` and the others make one on each access."""

    def __init__(self, critics: StackedCritics, index: int):
        self.critics, self.index = critics, index
        layers: List[Any] = []
        for k, (weight_name, bias_name) in enumerate(critics._names):
            if k:
                layers.append(critics.activation)  # where the MLP has its activation module
            parameters = critics._parameters
            layers.append(_LayerView(critics.per_critic(weight_name, parameters[weight_name])[index],
                                     critics.per_critic(bias_name, parameters[bias_name])[index]))
        self.net = _NetView(layers)

    def __call__(self, observations: Sequence[torch.Tensor], action: torch.Tensor) -> torch.Tensor:
        return self.critics.single(self.index, observations, action)


class TwinCritics(Algorithm):
    """What TD3 and SAC share: a policy, two critics Q1, Q2(obs, action) with Polyak-averaged targets, the
    transition replay columns, and one optimizer for the policy and one for both critics.

    The two critics are one :class:`StackedCritics` (``critics``, and ``critics_target``); ``critic_1`` ..
    ``critic_2_target`` are views of one of them. ``state_dict()`` keeps the keys and shapes of two separate
    critics (``critic_1.net.layers.0.weight`` ...), so checkpoints written before the critics were stacked
    load as they are, and this node's checkpoints read as before. An optimizer state saved over the separate
    critics' parameters is converted when it is loaded (:func:`stack_optimizer_state`)."""

    def __init__(self, policy: nn.Module, observation_shapes: Sequence[Sequence[int]], action_dim: int,
                 critic_hidden: Sequence[int], activation: str, gamma: float, tau: float,
                 critic_learning_rate: float):
        super().__init__()
        self.policy = policy
        self.observation_shapes = [tuple(s) for s in observation_shapes]
        self.action_dim = int(action_dim)
        self.critics = StackedCritics(observation_shapes, action_dim, critic_hidden, activation, count=2)
        self.critics_target = frozen_copy(self.critics)
        self.gamma, self.tau = float(gamma), float(tau)
        self.critic_learning_rate = float(critic_learning_rate)
        self.register_state_dict_post_hook(_separate_critics_state)
        self.register_load_state_dict_pre_hook(_stacked_critics_state)

    @property
    def critic_1(self) -> CriticView:
        return self.critics.view(0)

    @property
    def critic_2(self) -> CriticView:
        return self.critics.view(1)

    @property
    def critic_1_target(self) -> CriticView:
        return self.critics_target.view(0)

    @property
    def critic_2_target(self) -> CriticView:
        return self.critics_target.view(1)

    @property
    def reinforcement(self) -> bool:
        return True

    def replay_fields(self) -> List[Field]:
        return transition_fields(self.observation_shapes, self.action_dim)

    def make_optimizers(self, config) -> Dict[str, torch.optim.Optimizer]:
        critic_rate = self.critic_learning_rate or config.learning_rate
        critic = make_optimizer(config.optimizer, self.critics.parameters(), critic_rate, fast=True)
        critic.register_load_state_dict_pre_hook(functools.partial(stack_optimizer_state, self.critics))
        return {"policy": make_optimizer(config.optimizer, self.policy.parameters(), config.learning_rate, fast=True),
                "critic": critic}

    def min_target_q(self, next_observations: Sequence[torch.Tensor], next_action: torch.Tensor) -> torch.Tensor:
        """min(Q1_target, Q2_target)(s', a'), [batch, 1]."""
        return torch.amin(self.critics_target(next_observations, next_action), dim=0)

    def critic_loss(self, observations: Sequence[torch.Tensor], action: torch.Tensor,
                    target: torch.Tensor) -> torch.Tensor:
        """MSE(Q1(s, a), y) + MSE(Q2(s, a), y): the sum over both critics' squared errors over the batch size."""
        q = self.critics(observations, action)
        return F.mse_loss(q, target.expand_as(q), reduction="sum") / target.shape[0]

    def update_critic_targets(self) -> None:
        soft_update(self.critics_target, self.critics, self.tau)


CRITIC_NAMES = (("critics", ("critic_1", "critic_2")), ("critics_target", ("critic_1_target", "critic_2_target")))
"""Each stacked module and the names of its critics when they were separate modules."""


def _separate_critics_state(module: TwinCritics, state_dict, prefix: str, local_metadata) -> None:
    """state_dict() post hook: each stacked module's tensors replaced, where they stood, by its critics' views
    under the keys and in the order of separate critics (critic 1's layers, then critic 2's)."""
    items = list(state_dict.items())
    state_dict.clear()
    stacked_names = dict(CRITIC_NAMES)
    for key, value in items:
        stacked, _, parameter = (key[len(prefix):] if key.startswith(prefix) else "").partition(".")
        critics = module._modules.get(stacked) if stacked in stacked_names else None
        if critics is None or parameter not in critics._parameters:
            state_dict[key] = value
            continue
        if parameter != critics._names[0][0]:
            continue  # written with the module's first tensor, below
        pieces = {name: critics.per_critic(name, state_dict_value)
                  for name, state_dict_value in items_of(items, prefix + stacked + ".", critics)}
        for index, critic in enumerate(stacked_names[stacked]):
            for k, names in enumerate(critics._names):
                for name, layer_key in zip(names, critics.layer_keys(k)):
                    state_dict[f"{prefix}{critic}.{layer_key}"] = pieces[name][index]


def items_of(items, prefix: str, critics: StackedCritics):
    """The (parameter name, tensor) pairs of ``critics`` among a state dict's items."""
    return [(key[len(prefix):], value) for key, value in items
            if key.startswith(prefix) and key[len(prefix):] in critics._parameters]


def _stacked_critics_state(module: TwinCritics, state_dict, prefix: str, local_metadata, strict, missing_keys,
                           unexpected_keys, error_msgs) -> None:
    """load_state_dict() pre hook: the separate critics' keys (every checkpoint's) stacked into the tensors
    the critics are; a key that is missing stays missing, and load_state_dict names it."""
    for stacked, critics in CRITIC_NAMES:
        module_ = module._modules[stacked]
        for k in range(module_.depth):
            for parameter, layer_key in zip(module_._names[k], module_.layer_keys(k)):
                keys = [f"{prefix}{critic}.{layer_key}" for critic in critics]
                if all(key in state_dict for key in keys):
                    shapes = {tuple(state_dict[key].shape) for key in keys}
                    if len(shapes) != 1:
                        error_msgs.append(f"critics' {layer_key} differ in shape: {sorted(shapes)}")
                        continue
                    state_dict[f"{prefix}{stacked}.{parameter}"] = module_.stacked(
                        parameter, [state_dict.pop(key) for key in keys])


def stack_optimizer_state(critics: StackedCritics, optimizer: torch.optim.Optimizer, state_dict):
    """Optimizer load_state_dict() pre hook of the critics' optimizer: a state saved over two separate
    critics' parameters (critic 1's, then critic 2's: twice as many as the stacked ones) becomes the state of
    the stacked parameters, each per-parameter tensor (Adam's moments) stacked as the weights are and the
    step counts taken from critic 1 (one optimizer stepped both). The implementation flags (foreach, fused)
    stay this optimizer's: a checkpoint's choice of kernel is not a hyperparameter."""
    names = [name for pair in critics._names for name in pair]
    groups = state_dict["param_groups"]
    current = optimizer.param_groups
    flags = {key: current[0][key] for key in ("foreach", "fused") if key in current[0]}
    if len(groups) == 1 and len(groups[0]["params"]) == critics.count * len(names) != len(current[0]["params"]):
        old_ids, per = groups[0]["params"], len(names)
        state = {}
        for j, name in enumerate(names):
            entries = [state_dict["state"].get(old_ids[i * per + j]) for i in range(critics.count)]
            if all(entry is None for entry in entries):
                continue
            if any(entry is None for entry in entries):
                raise ValueError(f"critic optimizer state: {name} has a state for some critics only")
            stacked = {}
            for key, value in entries[0].items():
                if torch.is_tensor(value) and value.dim() > 0:
                    stacked[key] = critics.stacked(name, [entry[key] for entry in entries])
                else:
                    stacked[key] = value
            state[j] = stacked
        groups = [dict(groups[0], params=list(range(per)))]
        state_dict = {"state": state, "param_groups": groups}
    return dict(state_dict, param_groups=[dict(group, **flags) for group in groups])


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
            next_q = self.min_target_q(next_observations, next_action)
            return reward + self.gamma * (1.0 - terminal) * next_q

    def update(self, columns: Sequence[torch.Tensor], optimizers: Dict[str, torch.optim.Optimizer],
               update_index: int, generator: torch.Generator) -> Optional[float]:
        obs, action, reward, next_obs, terminal = split_transitions(columns, len(self.observation_shapes))
        target = self.critic_target(reward, next_obs, terminal, generator)
        critic_loss = self.critic_loss(obs, action, target)
        value = float(critic_loss.detach())
        if not math.isfinite(value):
            return None
        optimizers["critic"].zero_grad(set_to_none=True)
        critic_loss.backward()
        optimizers["critic"].step()
        if update_index % self.policy_delay == 0:
            # Through Q1's weights without their gradients: the critic step above already took its own.
            policy_loss = -self.critics.single(0, obs, self.policy_action(obs), detached=True).mean()
            if math.isfinite(float(policy_loss.detach())):
                optimizers["policy"].zero_grad(set_to_none=True)
                policy_loss.backward()
                optimizers["policy"].step()
            self.update_critic_targets()
            soft_update(self.policy_target, self.policy, self.tau)
        return value
