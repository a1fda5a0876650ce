"""The UR10 reaching random spheres from its joint states and the sphere's position (case study 3).

The task is :mod:`tf_node.tasks.arm_reach`'s with the UR10 as the arm: the policy moves the shoulder pan,
shoulder lift and elbow joints (the wrists hold their home angles), the end effector is tool0 by the DH
forward kinematics, and the elbow is kept inside its +-pi limit. ``sphere`` is the goal.
"""
from __future__ import annotations

import dataclasses
import math
from typing import List, Sequence

import numpy as np

from tf_node.sim.thesis_ur10 import HOME, dh_forward_kinematics
from tf_node.tasks.arm_reach import Arm, ReachParams, ReachTask

ACTED_JOINTS = 3
"""The policy moves joints 0..2 (pan, lift, elbow); the wrists hold HOME."""
OBSERVATION_SIZE = ACTED_JOINTS + 9
ACTION_SIZE = ACTED_JOINTS


def end_effector(q: Sequence[float]) -> np.ndarray:
    """World position of tool0 (= ee_link's origin) for joint positions q; the arm's base is at the origin."""
    return dh_forward_kinematics(q)[:3, 3]


ARM = Arm(home=HOME, acted=(0, 1, 2), end_effector=end_effector, command_low=(-math.inf, -math.inf, -math.pi),
          command_high=(math.inf, math.inf, math.pi))


@dataclasses.dataclass
class Ur10ReachParams(ReachParams):
    """The sphere's cuboid (docs/worlds.md), 5 cm in 5 s (case study 3's issue); ReachParams has each field's
    meaning."""

    workspace_low: List[float] = dataclasses.field(default_factory=lambda: [0.45, -0.5, 0.2])
    workspace_high: List[float] = dataclasses.field(default_factory=lambda: [0.95, 0.5, 0.7])
    eval_seed: int = 2025


class Ur10ReachTask(ReachTask):
    """The UR10's reaching episode; ``sphere`` is the goal."""

    arm = ARM

    @property
    def sphere(self) -> np.ndarray:
        return self.goal
