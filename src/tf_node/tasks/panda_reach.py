"""The Franka Panda reaching random goals from its joint states and the goal's position (issue #26's case study
on a robot nobody here wrote: pybullet_data's panda.urdf, driven through its arm_controller only).

The task is :mod:`tf_node.tasks.arm_reach`'s with the Panda as the arm: the policy moves joints 1, 2 and 4
(base yaw, shoulder, elbow; the others hold home) by a bounded step per control period, sent as a one-point
JointTrajectory to the position JointTrajectoryController; the end effector is the grasp point by the URDF
chain's forward kinematics (as robot_state_publisher computes it); commands stay inside the URDF's limits, which
the controller would refuse past. The same module serves the TFs over ROS and the gymnasium env (SB3).
"""
from __future__ import annotations

import dataclasses
import functools
from typing import List, Sequence

import numpy as np

from tf_node.sim.description import load_description
from tf_node.sim.kinematics import KinematicChain
from tf_node.tasks.arm_reach import Arm, ReachParams, ReachTask

ARM_JOINTS = tuple(f"panda_joint{i}" for i in range(1, 8))
"""The arm controller's joints (config/robots/panda_controllers.yaml), in order."""
HOME = (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785)
"""Franka's ready pose, ARM_JOINTS order."""
ACTED = (0, 1, 3)
"""The policy moves panda_joint1, 2 and 4; the others hold HOME."""
OBSERVATION_SIZE = len(ACTED) + 9
ACTION_SIZE = len(ACTED)
ROOT_LINK, TIP_LINK = "panda_link0", "panda_grasptarget"


@functools.lru_cache(maxsize=1)
def chain() -> KinematicChain:
    """The URDF chain from the base to the grasp point (read once per process)."""
    return KinematicChain(load_description("franka_panda/panda.urdf"), ROOT_LINK, TIP_LINK)


@functools.lru_cache(maxsize=1)
def acted_limits() -> np.ndarray:
    """(lower, upper) of the acted joints from the URDF, shape (2, 3)."""
    joints = load_description("franka_panda/panda.urdf").joints
    return np.array([[joints[ARM_JOINTS[i]].lower for i in ACTED], [joints[ARM_JOINTS[i]].upper for i in ACTED]])


def grasp_point(q: Sequence[float]) -> np.ndarray:
    """World position of panda_grasptarget for the seven arm joints (the base is at the world origin)."""
    return chain().position(list(q))


@dataclasses.dataclass
class PandaReachParams(ReachParams):
    """Goals in a cuboid every point of which the three acted joints reach; 5 cm in 5 s. ReachParams has each
    field's meaning."""

    workspace_low: List[float] = dataclasses.field(default_factory=lambda: [0.35, -0.25, 0.15])
    workspace_high: List[float] = dataclasses.field(default_factory=lambda: [0.65, 0.25, 0.55])
    eval_seed: int = 2026


class _UrdfArm:
    """The Panda's Arm, built from the URDF when first asked for (importing this module reads no file)."""

    def __get__(self, instance, owner) -> Arm:
        return arm()


class PandaReachTask(ReachTask):
    """The Panda's reaching episode."""

    arm = _UrdfArm()


@functools.lru_cache(maxsize=1)
def arm() -> Arm:
    low, high = acted_limits()
    return Arm(home=HOME, acted=ACTED, end_effector=grasp_point, command_low=tuple(float(v) for v in low),
               command_high=tuple(float(v) for v in high))
