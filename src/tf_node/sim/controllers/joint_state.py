"""joint_state_controller/JointStateController: every movable joint's state on ``joint_states``. ROS-free.

    joint_state_controller:
      type: joint_state_controller/JointStateController
      publish_rate: 50

It claims nothing, so it runs beside the controllers that command the joints. ``publish_rate`` is required, as
ros_control's controller refuses to start without it (a YAML that works under Gazebo always has it).
"""
from __future__ import annotations

from typing import List

from ..outputs import JointStates, Output
from .base import Controller, register
from .rate import PublishRate


@register("joint_state_controller/JointStateController")
class JointStateController(Controller):
    """Publishes position, velocity and effort of all the robot's movable joints, in URDF order."""

    def __init__(self, name, type_name, params, robot):
        super().__init__(name, type_name, params, robot)
        self.interface = None
        self.rate = PublishRate(params.get("publish_rate", float), "publish_rate", params)

    def start(self, now: float) -> None:
        self.rate.start(now)

    def outputs(self, now: float, force: bool = False) -> List[Output]:
        if not (self.rate.due(now) or force):
            return []
        names = list(self.robot.joint_names)
        positions, velocities, efforts = self.robot.joint_states(names)
        return [JointStates(topic="joint_states", stamp=now, name=names, position=positions,
                            velocity=velocities, effort=efforts)]
