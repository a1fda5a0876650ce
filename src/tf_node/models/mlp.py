"""The multilayer perceptron of the thesis's VDP study (and of the benchmark's sweeps)."""
from __future__ import annotations

import math
from typing import Sequence

import torch
import torch.nn.functional as F
from torch import nn

ACTIVATIONS = {"relu": nn.ReLU, "tanh": nn.Tanh, "elu": nn.ELU, "sigmoid": nn.Sigmoid}


class MLP(nn.Module):
    """Fully connected network: flattened inputs (concatenated) → hidden layers → linear output."""

    def __init__(self, input_shapes: Sequence[Sequence[int]], output_shape: Sequence[int],
                 hidden: Sequence[int] = (50, 50, 50), activation: str = "relu"):
        super().__init__()
        if activation not in ACTIVATIONS:
            raise ValueError(f"model.activation: unknown {activation!r}; choose from {sorted(ACTIVATIONS)}")
        self.output_shape = tuple(output_shape)
        width_in = sum(math.prod(shape) for shape in input_shapes)
        layers = []
        for width in hidden:
            layers += [nn.Linear(width_in, width), ACTIVATIONS[activation]()]
            width_in = width
        layers.append(nn.Linear(width_in, math.prod(self.output_shape)))
        self.layers = nn.Sequential(*layers)
        # The actor's forward is on the control path: calling F.linear on the layers' own parameters skips
        # nn.Module's call machinery, 28 -> 16 us for 3x50 at batch 1 here. (Hooks on the inner layers are
        # therefore not called; hooks on the MLP itself are.)
        self._steps = [(layer, isinstance(layer, nn.Linear)) for layer in layers]

    def forward(self, *inputs: torch.Tensor) -> torch.Tensor:
        x = inputs[0].flatten(1) if len(inputs) == 1 else torch.cat([x.flatten(1) for x in inputs], dim=1)
        for layer, linear in self._steps:
            x = F.linear(x, layer.weight, layer.bias) if linear else layer.forward(x)
        return x.view(-1, *self.output_shape)
