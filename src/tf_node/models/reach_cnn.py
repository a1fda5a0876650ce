"""The reaching network of the thesis's case study 2 (figure 19): an image and the joint states -> joints.

    image (3, H, W) -> conv -> conv -> conv -> flatten --+
                                                        concat -> FC -> FC -> output (6 joints)
    joint states (6) -----------------------------------+

Open loop the output is the goal in joint space; closed loop it is the next waypoint. With ``residual=True``
the head predicts the change from the input joint states (output = joints + head), which suits the
next-waypoint target: the network then only has to learn where to step, not where the arm already is.
"""
from __future__ import annotations

from typing import Sequence

import torch
from torch import nn


class ReachCNN(nn.Module):
    def __init__(self, input_shapes: Sequence[Sequence[int]], output_shape: Sequence[int],
                 channels: Sequence[int] = (16, 32, 32), kernel: int = 5, stride: int = 2,
                 hidden: Sequence[int] = (128, 64), residual: bool = False):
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
        if self.residual and outputs != joints:
            raise ValueError("ReachCNN: residual=True needs output size == joint-state size")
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

    def forward(self, image: torch.Tensor, joints: torch.Tensor) -> torch.Tensor:
        features = self.conv(image).flatten(1)
        out = self.head(torch.cat([features, joints], dim=1))
        if self.residual:
            out = out + joints
        return out.reshape(out.shape[0], *self.output_shape)
