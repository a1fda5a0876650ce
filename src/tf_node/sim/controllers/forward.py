"""The forward command controllers of ros_controllers, and their PID cousins. ROS-free.

    gripper_controller:                       # one value per joint on <name>/command (Float64MultiArray)
      type: position_controllers/JointGroupPositionController
      joints: [panda_finger_joint1, panda_finger_joint2]
    joint1_controller:                        # one joint, one value on <name>/command (Float64)
      type: effort_controllers/JointPositionController
      joint: lbr_iiwa_joint_1
      pid: {p: 100.0, i: 0.01, d: 10.0}

The plain ones (``position_controllers/JointPositionController``, ``.../JointGroup*Controller``,
``velocity_controllers/JointVelocityController``, ``effort_controllers/JointEffortController``) write the value
straight to the claimed interface. Those whose package is not the quantity they take close a PID loop, as
ros_controllers does: ``effort_controllers/JointPositionController`` and
``velocity_controllers/JointPositionController`` take a position (clamped to the URDF's limits, error wrapped on
continuous joints) and loop over effort or velocity with the ``pid`` gains;
``effort_controllers/JointVelocityController`` loops a velocity over effort; and
``effort_controllers/JointGroupPositionController`` is the group of position loops with ``gains/<joint>``.
Their rate of error is the error's change per step (control_toolbox's ``computeCommand(error, dt)``).

On start a position setpoint is where the joint is; velocity and effort setpoints are 0.
"""
from __future__ import annotations

import math
from typing import Any, List

from .base import CommandError, Controller, register
from .pid import Pid


def position_error(robot, joint: str, target: float, current: float) -> float:
    """``target - current``, the short way round on a continuous joint (angles::shortest_angular_distance)."""
    if robot.joint(joint).type == "continuous":
        return math.remainder(target - current, 2.0 * math.pi)
    return target - current


def within_limits(robot, joint: str, position: float) -> float:
    """``position`` clamped to a bounded joint's URDF range (ros_controllers' enforceJointLimits)."""
    spec = robot.joint(joint)
    return min(max(position, spec.lower), spec.upper) if spec.bounded else position


class JointGroupForwardController(Controller):
    """``joints``; ``command``: one value per joint, in ``joints`` order, written through."""

    commands = {"command": "float64_array"}

    def __init__(self, name, type_name, params, robot):
        super().__init__(name, type_name, params, robot)
        self.joints = self.check_joints(params.get("joints", list))
        self.setpoints: List[float] = [0.0] * len(self.joints)
        """The last accepted command, one value per joint."""

    def start(self, now: float) -> None:
        if self.interface == "position":
            self.setpoints = list(self.robot.joint_states(self.joints)[0])
        else:
            self.setpoints = [0.0] * len(self.joints)

    def command(self, topic: str, value: Any, now: float) -> None:
        if topic not in self.commands:
            raise CommandError(f"{self.name}: no command topic {topic!r} (topics: {', '.join(self.commands)})")
        self.setpoints = self._accepted(self._values(value))

    def _values(self, value: Any) -> List[float]:
        """The command's values, checked: as many as joints, every one finite."""
        try:
            values = [float(v) for v in value]
        except (TypeError, ValueError):
            raise CommandError(f"{self.name}: command {value!r} is not a list of numbers") from None
        if len(values) != len(self.joints):
            raise CommandError(f"{self.name}: command has {len(values)} values for {len(self.joints)} joints "
                               f"({', '.join(self.joints)}); not executed")
        for joint, v in zip(self.joints, values):
            if not math.isfinite(v):
                raise CommandError(f"{self.name}: command for joint {joint!r} is {v}; not executed")
        return values

    def _accepted(self, values: List[float]) -> List[float]:
        """What a valid command becomes (the position loops clamp it to the joints' limits)."""
        return values

    def update(self, now: float, dt: float) -> None:
        for joint, value in zip(self.joints, self.setpoints):
            self.robot.set_command(joint, value)


class JointForwardController(JointGroupForwardController):
    """``joint``; ``command``: one number, written through."""

    commands = {"command": "float64"}

    def __init__(self, name, type_name, params, robot):
        Controller.__init__(self, name, type_name, params, robot)
        self.joints = self.check_joints([params.get("joint", str)], "joint")
        self.setpoints = [0.0]

    def _values(self, value: Any) -> List[float]:
        try:
            number = float(value)
        except (TypeError, ValueError):
            raise CommandError(f"{self.name}: command {value!r} is not one number") from None
        return super()._values([number])


class _PositionLoop:
    """Mixin: a position setpoint clamped to the URDF's limits, and a PID per joint over the claimed
    interface (effort or velocity)."""

    pids: List[Pid]

    def start(self, now: float) -> None:
        positions = self.robot.joint_states(self.joints)[0]
        self.setpoints = [within_limits(self.robot, j, q) for j, q in zip(self.joints, positions)]
        for pid in self.pids:
            pid.reset()

    def _accepted(self, values: List[float]) -> List[float]:
        return [within_limits(self.robot, j, v) for j, v in zip(self.joints, values)]

    def update(self, now: float, dt: float) -> None:
        positions = self.robot.joint_states(self.joints)[0]
        for joint, pid, target, q in zip(self.joints, self.pids, self.setpoints, positions):
            error = position_error(self.robot, joint, target, q)
            self.robot.set_command(joint, pid.compute_from_error(error, dt))


@register("position_controllers/JointGroupPositionController", "velocity_controllers/JointGroupVelocityController",
          "effort_controllers/JointGroupEffortController")
class JointGroupCommandController(JointGroupForwardController):
    """The group forward controllers: positions (held where they are on start), velocities or efforts."""


@register("position_controllers/JointPositionController", "velocity_controllers/JointVelocityController",
          "effort_controllers/JointEffortController")
class JointCommandController(JointForwardController):
    """The single-joint forward controllers."""


@register("effort_controllers/JointPositionController", "velocity_controllers/JointPositionController")
class JointPositionPidController(_PositionLoop, JointForwardController):
    """A position command for one joint, reached by a PID (``pid/{p,i,d,i_clamp}``) over effort or velocity."""

    def __init__(self, name, type_name, params, robot):
        super().__init__(name, type_name, params, robot)
        self.pids = [Pid.from_params(params.sub("pid"))]


@register("effort_controllers/JointGroupPositionController")
class JointGroupPositionPidController(_PositionLoop, JointGroupForwardController):
    """Position commands for a group, each joint's PID over effort from ``gains/<joint>``."""

    def __init__(self, name, type_name, params, robot):
        super().__init__(name, type_name, params, robot)
        gains = params.sub("gains")
        self.pids = [Pid.from_params(gains.sub(joint)) for joint in self.joints]


@register("effort_controllers/JointVelocityController")
class JointVelocityPidController(JointForwardController):
    """A velocity command for one joint, reached by a PID (``pid``) over effort; 0 on start."""

    def __init__(self, name, type_name, params, robot):
        super().__init__(name, type_name, params, robot)
        self.pids = [Pid.from_params(params.sub("pid"))]

    def start(self, now: float) -> None:
        super().start(now)
        self.pids[0].reset()

    def update(self, now: float, dt: float) -> None:
        velocity = self.robot.joint_states(self.joints)[1][0]
        self.robot.set_command(self.joints[0], self.pids[0].compute_from_error(self.setpoints[0] - velocity, dt))
