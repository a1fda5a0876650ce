"""The reaching study's world, ROS-free: the thesis's UR10 of the generic world (:mod:`tf_node.sim.thesis_ur10`)
seen through what the recorder, the planner, DAgger and the evaluations ask of a world.

:class:`ReachWorld` and :class:`.ros_recorder.RosUr10` (the same calls over a running node's topics and services)
are interchangeable in :func:`.dataset.record`; both place the sphere, teleport the arm, step, and read one
camera render and the joints.
"""
from __future__ import annotations

from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from tf_node.sim.arm import ArmRobot
from tf_node.sim.controllers import CommandError
from tf_node.sim.thesis_ur10 import CAMERA, SPHERE, thesis_ur10, workspace_bounds
from tf_node.sim.trajectory import TrajectoryCommand


class ReachWorld:
    """The UR10 at home, the target sphere and the workspace camera of config/worlds/ur10_table.yaml."""

    def __init__(self, arm: Optional[ArmRobot] = None):
        self.arm = arm or thesis_ur10()
        self.home = self.arm.home.copy()
        self.lower_limits, self.upper_limits = self.arm.lower_limits, self.arm.upper_limits
        self.time_step = self.arm.time_step
        self.commands_rejected = 0
        """Trajectories the controller refused (a net's waypoint beyond a joint limit): the node logs and
        ignores them and the arm holds its trajectory; so does this world, and counts them."""

    @property
    def sim_time(self) -> float:
        return self.arm.sim_time

    @property
    def camera_meta(self) -> Dict:
        """The camera's facts for a data set's meta.json: what its images are of."""
        camera = self.arm.camera(CAMERA)
        position, orientation = camera.mount.pose()
        k = camera.intrinsics
        return {"sensor": CAMERA, "width": k.width, "height": k.height, "horizontal_fov": camera.horizontal_fov,
                "near": camera.optics.near, "far": camera.optics.far, "position": [float(v) for v in position],
                "orientation": [float(v) for v in orientation], "rate": camera.rate}

    def workspace_bounds(self) -> Tuple[np.ndarray, np.ndarray]:
        return workspace_bounds()

    def joint_names(self) -> List[str]:
        return list(self.arm.joint_names)

    def inverse_kinematics(self, xyz: Sequence[float], q_seed: Optional[Sequence[float]] = None) -> np.ndarray:
        return self.arm.inverse_kinematics(xyz, q_seed)

    def forward_kinematics(self, q: Sequence[float]):
        return self.arm.forward_kinematics(q)

    def set_sphere_position(self, xyz: Sequence[float]) -> None:
        self.arm.world.set_model_state(SPHERE, [float(v) for v in xyz])

    def set_joint_positions(self, q: Sequence[float]) -> None:
        self.arm.set_joint_positions(q)

    def execute_trajectory(self, command: TrajectoryCommand) -> None:
        try:
            self.arm.execute_trajectory(command)
        except CommandError:
            self.commands_rejected += 1

    def step(self, steps: int = 1) -> None:
        self.arm.step(steps)

    def camera_rgbd(self) -> Tuple[np.ndarray, np.ndarray]:
        return self.arm.camera_rgbd(CAMERA)

    def joint_states(self):
        return self.arm.joint_states()

    def joint_positions(self) -> np.ndarray:
        return self.arm.joint_positions()

    def ee_position(self) -> np.ndarray:
        return self.arm.link_position()

    def close(self) -> None:
        self.arm.close()


__all__ = ["ReachWorld"]
