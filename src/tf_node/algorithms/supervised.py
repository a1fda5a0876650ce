"""Supervised learning, the thesis's rule and tf_node's default: the model learns the supervising signal.

The replay memory holds (inputs, target) pairs; an update is one optimizer step on ``loss(model(inputs),
target)``. The model is the policy: what the actors run is what learns.
"""
from __future__ import annotations

import math

from typing import Callable, Dict, List, Optional, Sequence

import torch
from torch import nn

from tf_node.algorithms.base import Algorithm, Field

LOSSES: Dict[str, Callable[[], nn.Module]] = {"mse": nn.MSELoss, "l1": nn.L1Loss, "huber": nn.HuberLoss}
OPTIMIZERS = {"adam": torch.optim.Adam, "sgd": torch.optim.SGD, "rmsprop": torch.optim.RMSprop}
FUSED = {"adam", "sgd"}
"""The optimizers with a fused CPU kernel in the installed PyTorch (RMSprop has none)."""


def make_loss(name: str) -> nn.Module:
    if name not in LOSSES:
        raise ValueError(f"learners.loss: unknown {name!r}; choose from {sorted(LOSSES)}")
    return LOSSES[name]()


def make_optimizer(name: str, parameters, learning_rate: float, fast: bool = False) -> torch.optim.Optimizer:
    """``learners.optimizer`` over ``parameters``. ``fast``: its fused kernel (all parameters in one kernel per
    step; Adam's and SGD's run on the CPU), else its foreach one, where PyTorch's default on the CPU is a loop over
    the parameters. The RL rules use it (issue #29: Adam's step was a third of a TD3 update at [64, 64]); the
    supervised rule keeps the default, so the VDP and reaching studies' numbers stay as they were."""
    if name not in OPTIMIZERS:
        raise ValueError(f"learners.optimizer: unknown {name!r}; choose from {sorted(OPTIMIZERS)}")
    options = {"fused": True} if fast and name in FUSED else {"foreach": True} if fast else {}
    return OPTIMIZERS[name](parameters, lr=learning_rate, **options)


def supervised_forward(model: nn.Module) -> Callable[..., torch.Tensor]:
    """What computes the output the supervising signal is compared with: ``model.supervised`` where the model
    defines it, else the model itself. A model may act with one output and learn another: the reaching net's
    closed-loop variant acts with the next waypoint, a fixed bounded step toward the goal it estimates, and
    learns the goal (:class:`tf_node.models.reach_cnn.ReachCNN`)."""
    supervised = getattr(model, "supervised", None)
    return supervised if supervised is not None else model


def supervised_output(model: nn.Module, inputs: Sequence[torch.Tensor]) -> torch.Tensor:
    """The output the supervising signal is compared with (:func:`supervised_forward`) for ``inputs``."""
    return supervised_forward(model)(*inputs)


class Supervised(Algorithm):
    name = "supervised"

    def __init__(self, model: nn.Module, input_shapes: Sequence[Sequence[int]], output_shape: Sequence[int],
                 loss: str = "mse"):
        super().__init__()
        self.policy = model
        self.input_shapes = [tuple(s) for s in input_shapes]
        self.output_shape = tuple(output_shape)
        self.loss_name = loss
        self.loss = make_loss(loss)
        self._forward = supervised_forward(model)  # looked up once: the model does not change

    def __setstate__(self, state) -> None:
        # Pickled into a learner process: the bound method refers to the pickled model, look it up again.
        super().__setstate__(state)
        self._forward = supervised_forward(self.policy)

    def replay_fields(self) -> List[Field]:
        return [(f"input_{i}", shape) for i, shape in enumerate(self.input_shapes)] + [("target", self.output_shape)]

    def make_optimizers(self, config) -> Dict[str, torch.optim.Optimizer]:
        return {"model": make_optimizer(config.optimizer, self.policy.parameters(), config.learning_rate)}

    def update(self, columns: Sequence[torch.Tensor], optimizers: Dict[str, torch.optim.Optimizer],
               update_index: int, generator: torch.Generator) -> Optional[float]:
        *inputs, target = columns
        optimizer = optimizers["model"]
        optimizer.zero_grad(set_to_none=True)
        loss = self.loss(self._forward(*inputs), target)
        value = float(loss.detach())
        if not math.isfinite(value):
            return None  # a diverging batch must not write NaN into the weights every actor runs
        loss.backward()
        optimizer.step()
        return value
