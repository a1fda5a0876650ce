"""The multilayer perceptron of the thesis's VDP study (and of the benchmark's sweeps)."""
from __future__ import annotations

import math
from typing import Sequence

import torch
import torch.nn.functional as F
from torch import nn

ACTIVATIONS = {"relu": nn.ReLU, "tanh": nn.Tanh, "elu": nn.ELU, "sigmoid": nn.Sigmoid}
# In-place versions for the single-sample inference path (the activation's input is a fresh tensor there).
_IN_PLACE = {"relu": torch.relu_, "tanh": torch.tanh_, "sigmoid": torch.sigmoid_}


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
        # therefore not called; hooks on the MLP itself are, except in forward_one's fast path.)
        self._steps = [(layer, isinstance(layer, nn.Linear)) for layer in layers]
        # One sample without gradients (the actor's step): a matrix-vector product per layer and the
        # activation in place: 1.6 + 0.5 us against 2.7 + 2.4 us for F.linear and the module's activation at
        # 50 wide. The parameters are read from the layers' own ``_parameters`` (a dict lookup, not
        # nn.Module.__getattr__), so a parameter re-pointed or replaced later is still the one used.
        self._in_place = _IN_PLACE.get(activation)
        self._linear_parameters = [layer._parameters for layer in layers if isinstance(layer, nn.Linear)]

    def _forward_one(self, x: torch.Tensor) -> torch.Tensor:
        activate, last = self._in_place, len(self._linear_parameters) - 1
        for i, parameters in enumerate(self._linear_parameters):
            x = torch.addmv(parameters["bias"], parameters["weight"], x)
            if i != last:
                x = activate(x)
        return x

    def forward_one(self, *inputs: torch.Tensor) -> torch.Tensor:
        """One sample without a batch dimension in and out, for the actor's step (:func:`tf_node.core.actor.
        forward_sample`): without gradients and with one 1-D input it skips the batch dimension's view
        operations (unsqueeze, flatten, [0], view, [0]) around :meth:`_forward_one` (3x50 over ROS, the
        benchmark: round trip 0.185 -> 0.168 ms median); otherwise it is ``self(*batch_of_one)[0]``.
        Forward hooks on the MLP are called only on that second path."""
        if len(inputs) == 1 and self._in_place is not None and inputs[0].dim() == 1 and not torch.is_grad_enabled():
            return self._forward_one(inputs[0]).view(self.output_shape)
        return self(*[x.unsqueeze(0) for x in inputs])[0]

    def forward(self, *inputs: torch.Tensor) -> torch.Tensor:
        x = inputs[0].flatten(1) if len(inputs) == 1 else torch.cat([x.flatten(1) for x in inputs], dim=1)
        if x.shape[0] == 1 and self._in_place is not None and not torch.is_grad_enabled():
            return self._forward_one(x[0]).view(1, *self.output_shape)
        for layer, linear in self._steps:
            x = F.linear(x, layer.weight, layer.bias) if linear else layer.forward(x)
        return x.view(-1, *self.output_shape)
