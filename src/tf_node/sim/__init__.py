"""The bullet robot worlds that stand in for Gazebo (Husky, UR10).

Everything here is ROS-free except ``node.py`` (the rospy wrapper, imported only by scripts/bullet_sim):
``config`` (typed dataclasses from YAML), ``world`` (pybullet world: models, stepping, model state, reset),
``husky`` (diff drive, wheel friction, odometry), ``husky_tracking`` (how well it follows cmd_vel), ``ur10``
(arm, kinematics, camera), ``trajectory`` (joint_trajectory_controller interpolation), ``lockstep`` (when the
world advances: real time or lockstep).
"""
from .config import CameraConfig, ConfigError, HuskyConfig, ModelConfig, Ur10Config, WorldConfig
from .husky import HuskyWorld, wheel_velocities
from .trajectory import Trajectory, TrajectoryCommand, TrajectoryError, TrajectoryPoint
from .ur10 import JOINT_NAMES, Camera, Ur10World, dh_forward_kinematics
from .world import ModelState, World, WorldError


def make_world(config: WorldConfig) -> World:
    """The world class for ``config.world`` (``husky`` or ``ur10``), built from ``config``."""
    config.validate()
    return HuskyWorld(config) if config.world == "husky" else Ur10World(config)


__all__ = ["CameraConfig", "ConfigError", "HuskyConfig", "ModelConfig", "Ur10Config", "WorldConfig", "HuskyWorld",
           "wheel_velocities", "Trajectory", "TrajectoryCommand", "TrajectoryError", "TrajectoryPoint", "JOINT_NAMES",
           "Camera", "Ur10World", "dh_forward_kinematics", "ModelState", "World", "WorldError", "make_world"]
