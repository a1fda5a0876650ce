"""The thesis's UR10 as configuration of the generic world, for ROS-free code (the reaching study's recorder and
evaluations, the RL env); ``launch/ur10_world.launch`` loads the same files for the node.

    arm = thesis_ur10()                                       # config/worlds/ur10_table.yaml, fast lockstep
    arm = thesis_ur10(RL_WORLD, seed=3)                       # the RL study's world: no camera, 0.1 s periods
    q = arm.inverse_kinematics([0.7, 0.2, 0.5]); arm.move_to(q, 2.0); arm.step(600)
    arm.world.set_model_state(SPHERE, [0.6, 0.1, 0.4])        # the target sphere, a static object of the world

Nothing here is code of the world: the files, the names the configuration gives things, the arm's home pose,
and the UR10's DH kinematics (the planner's own model of the arm, as MoveIt! has one, and what the RL task's
observation is computed with on both sides of ROS).
"""
from __future__ import annotations

import math
import os
from typing import Optional, Sequence, Tuple

import numpy as np

from .arm import ArmRobot
from .robot_world import RobotWorld
from .scene import PACKAGE_DIR, RobotWorldConfig, config_file, package_world_file

URDF = os.path.join(PACKAGE_DIR, "src", "tf_node", "sim", "urdf", "ur10.urdf")
"""The UR10 from its DH parameters, with ur_description's link and joint names."""
FILES = (config_file("robots", "ur10_controllers.yaml"),)
"""The joint state controller and ``arm_controller``, a position JointTrajectoryController on the six joints."""
WORLD = config_file("worlds", "ur10_table.yaml")
"""The reaching study's scene: the table, the target sphere and its pose topic, the workspace camera."""
RL_WORLD = config_file("worlds", "ur10_rl.yaml")
"""The RL study's world: the same table and sphere, no camera (the task sees joint states), 0.1 s periods."""
MODEL = "ur10"
SPHERE = "sphere"
"""The target sphere's object name in both world files (visual only: the arm reaches into it)."""
CAMERA = "camera"
"""The workspace camera's sensor name in ur10_table.yaml (topics ``camera/image_raw``, ``camera/depth/...``)."""
TIP = "ee_link"
"""End-effector link (x along the tool axis); tool0 has the same origin with z along the tool axis."""

JOINT_NAMES = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint",
               "wrist_3_joint")
"""The arm's joints, as ros-industrial's ur_description names them; every joint vector uses this order."""
HOME = (0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0)
"""The arm's home pose (the launch's joint_positions), JOINT_NAMES order: elbow up, tool pointing down."""

WORKSPACE_LOW = (0.45, -0.5, 0.2)
WORKSPACE_HIGH = (0.95, 0.5, 0.7)
"""The cuboid the spheres are drawn in (world m): centre (0.7, 0, 0.45), 0.5 x 1.0 x 0.5 m. Its farthest
corner is 1.22 m from the shoulder, inside the UR10's 1.3 m reach; its nearest point is 0.45 m in front of the
base axis, clear of the wrist-over-base singularity. The table top (z = 0.15) is just under it, and the
camera of ur10_table.yaml sees every corner."""

# UR10 DH parameters (Universal Robots), standard convention: T_i = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i).
DH_D = (0.1273, 0.0, 0.0, 0.163941, 0.1157, 0.0922)
DH_A = (0.0, -0.612, -0.5723, 0.0, 0.0, 0.0)
DH_ALPHA = (math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0)
# base_link (ROS, x forward) -> base (the DH base frame): a rotation of pi about z.
_BASE_LINK_T_BASE = np.diag([-1.0, -1.0, 1.0, 1.0])


def dh_forward_kinematics(q: Sequence[float]) -> np.ndarray:
    """4x4 transform base_link -> tool0 for joint positions ``q`` (JOINT_NAMES order), from the DH parameters."""
    T = _BASE_LINK_T_BASE.copy()
    for theta, d, a, alpha in zip(q, DH_D, DH_A, DH_ALPHA):
        ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
        T = T @ np.array([[ct, -st * ca, st * sa, a * ct],
                          [st, ct * ca, -ct * sa, a * st],
                          [0.0, sa, ca, d],
                          [0.0, 0.0, 0.0, 1.0]])
    return T


def workspace_bounds() -> Tuple[np.ndarray, np.ndarray]:
    """Lower and upper corners of the sphere's cuboid (world frame)."""
    return np.array(WORKSPACE_LOW), np.array(WORKSPACE_HIGH)


def thesis_ur10(world_file: Optional[str] = None, seed: int = 0, mode: str = "lockstep",
                fast: bool = True) -> ArmRobot:
    """The UR10 at home in a new world from ``world_file`` (default :data:`WORLD`), a handle to drive it."""
    world = RobotWorld(RobotWorldConfig(scene=package_world_file(world_file or WORLD), mode=mode, fast=fast,
                                        seed=seed, publish_clock=False))
    try:
        return ArmRobot.from_files(world, MODEL, URDF, FILES, TIP, joint_positions=dict(zip(JOINT_NAMES, HOME)))
    except Exception:
        world.close()
        raise


__all__ = ["CAMERA", "FILES", "HOME", "JOINT_NAMES", "MODEL", "RL_WORLD", "SPHERE", "TIP", "URDF", "WORLD",
           "WORKSPACE_HIGH", "WORKSPACE_LOW", "dh_forward_kinematics", "thesis_ur10", "workspace_bounds"]
