"""The thesis's Husky as configuration of the generic world, for ROS-free code (the RL env, the VDP references,
the tracking measurement); ``launch/husky_world.launch`` loads the same files for the node.

    robot = thesis_husky()                                   # config/worlds/empty.yaml, fast lockstep
    robot = thesis_husky("config/worlds/husky_rl.yaml", seed=3)
    robot.apply_twist(0.5, 1.0); robot.advance(); x, y, yaw = robot.base_pose()

Nothing here is code of the world: :data:`FILES` names what is loaded into the robot's namespace, in order.
"""
from __future__ import annotations

import os
from typing import Optional

from .robot_world import RobotWorld
from .scene import PACKAGE_DIR, RobotWorldConfig, package_world_file
from .wheeled import WheeledRobot

FILES = tuple(os.path.join(PACKAGE_DIR, "config", "robots", name) for name in (
    "husky_thesis_controllers.yaml", "husky_urdf_overrides.yaml", "husky_ground_truth.yaml"))
"""The diff drive the studies ran with, the URDF's corrections, the ground-truth odometry."""
URDF = "husky/husky.urdf"
"""pybullet_data's Husky."""
WORLD = os.path.join(PACKAGE_DIR, "config", "worlds", "empty.yaml")
"""The VDP study's world: a ground plane, 4 ms physics, 20 ms control."""
START_Z = 0.02
"""Height of the base at spawn (husky_world.launch's z)."""


def thesis_husky(world_file: Optional[str] = None, seed: int = 0, mode: str = "lockstep",
                 fast: bool = True) -> WheeledRobot:
    """The Husky in a new world from ``world_file`` (default :data:`WORLD`), a handle to drive it."""
    world = RobotWorld(RobotWorldConfig(scene=package_world_file(world_file or WORLD), mode=mode, fast=fast,
                                        seed=seed))
    try:
        return WheeledRobot.from_files(world, "husky", URDF, FILES, position=(0.0, 0.0, START_Z))
    except Exception:
        world.close()
        raise


__all__ = ["FILES", "START_Z", "URDF", "WORLD", "thesis_husky"]
