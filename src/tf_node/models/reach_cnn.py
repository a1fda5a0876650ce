"""The reaching network of the thesis's case study 2 (figure 19): an image and the joint states -> joints.

    image (3, H, W) -> conv -> conv -> conv -> flatten --+
                                                        concat -> FC -> FC -> output (6 joints)
    joint states (6) -----------------------------------+

Open loop the output is the goal in joint space; closed loop it is the next waypoint. Two ways to get there:

``residual=True``   the head predicts the change from the input joint states (output = joints + head), trained
                    on the next-waypoint label directly.
``goal_step=s > 0`` the head estimates the goal in joint space from what it sees, and a fixed output layer takes
                    the bounded step toward it (at most ``s`` rad on the fastest joint, the direction kept: the
                    planner's :func:`tf_node.studies.reach.planner.bounded_step`). The output is still the next
                    waypoint; training supervises the goal (:meth:`supervised`), a smooth function of the
                    sphere alone, where the waypoint label is the goal only within ``s`` of it and a
                    direction elsewhere. Near the sphere, where the 5 cm matters, the step is then exactly as
                    good as the net's goal estimate from that view (docs/reach.md).
"""
from __future__ import annotations

from typing import Sequence

import torch
from torch import nn


class ReachCNN(nn.Module):
    def __init__(self, input_shapes: Sequence[Sequence[int]], output_shape: Sequence[int],
                 channels: Sequence[int] = (16, 32, 32), kernel: int = 5, stride: int = 2,
                 hidden: Sequence[int] = (128, 64), residual: bool = False, goal_step: float = 0.0):
        super().__init__()
        if len(input_shapes) != 2 or len(input_shapes[0]) != 3 or len(input_shapes[1]) != 1:
            raise ValueError(f"ReachCNN needs input_shapes [[C, H, W], [J]], got {input_shapes}")
        if len(channels) != 3 or len(hidden) != 2:
            raise ValueError("ReachCNN: three conv layers (channels) and two hidden FC layers (hidden)")
        c, h, w = (int(v) for v in input_shapes[0])
        joints = int(input_shapes[1][0])
        outputs = 1
        for v in output_shape:
            outputs *= int(v)
        self.output_shape = tuple(int(v) for v in output_shape)
        self.residual = bool(residual)
        if (self.residual or goal_step) and outputs != joints:
            raise ValueError("ReachCNN: residual=True or goal_step needs output size == joint-state size")
        if self.residual and goal_step:
            raise ValueError("ReachCNN: residual=True and goal_step are two different closed-loop outputs; "
                             "choose one")
        if not goal_step >= 0.0:
            raise ValueError(f"ReachCNN: goal_step must be >= 0 rad (0 = off), got {goal_step}")
        self.uses_goal_step = goal_step > 0.0
        if self.uses_goal_step:
            # A buffer, so the checkpoint carries the step the net was trained with, and a checkpoint of one kind
            # refuses to load into a net of the other (missing/unexpected key) instead of acting differently.
            self.register_buffer("goal_step", torch.tensor(float(goal_step)))
        layers, previous = [], c
        for ch in channels:
            layers += [nn.Conv2d(previous, int(ch), kernel, stride=stride, padding=kernel // 2), nn.ReLU()]
            previous = int(ch)
        self.conv = nn.Sequential(*layers)
        with torch.no_grad():
            flat = self.conv(torch.zeros(1, c, h, w)).numel()
        self.head = nn.Sequential(nn.Linear(flat + joints, int(hidden[0])), nn.ReLU(),
                                  nn.Linear(int(hidden[0]), int(hidden[1])), nn.ReLU(),
                                  nn.Linear(int(hidden[1]), outputs))

    def _head(self, image: torch.Tensor, joints: torch.Tensor) -> torch.Tensor:
        features = self.conv(image).flatten(1)
        return self.head(torch.cat([features, joints], dim=1))

    def supervised(self, image: torch.Tensor, joints: torch.Tensor) -> torch.Tensor:
        """The output the training target supervises: with ``goal_step`` the goal estimate, else the output."""
        if not self.uses_goal_step:
            return self.forward(image, joints)
        return self._head(image, joints).reshape(image.shape[0], *self.output_shape)

    def forward(self, image: torch.Tensor, joints: torch.Tensor) -> torch.Tensor:
        out = self._head(image, joints)
        if self.residual:
            out = out + joints
        elif self.uses_goal_step:
            delta = out - joints
            span = delta.abs().amax(dim=1, keepdim=True).clamp_min(1e-12)
            out = joints + delta * torch.clamp(self.goal_step / span, max=1.0)
        return out.reshape(out.shape[0], *self.output_shape)
