"""The controller contract: ros_control's Controller, for one robot in a bullet world. ROS-free.

A controller is built from its parameters (the mapping under its name in the robot's namespace, exactly what a
Gazebo user loads before ``controller_manager spawner``), claims joints on one interface, and then, in the
world's loop thread::

    controller.start(now)                       # like ros_control's starting(): hold where the joints are
    for every physics step:
        controller.command(topic, value, now)   # the commands that arrived since the last step, in order
        controller.update(now, dt)              # write the claimed joints' commands (Robot.set_command)
        robot.apply_commands(); physics steps
    controller.outputs(now, force)              # once per control period: what is due (all, when forced)
    controller.stop()

The node subscribes ``<namespace>/<name>/<topic>`` for each entry of ``commands`` and converts the message to
the plain value of its kind (see ``COMMAND_KINDS``); a bad command raises :class:`CommandError`, which the node
logs and counts, leaving the controller as it was (ros_control's controllers log and ignore, too).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Dict, List, Optional, Type

from ..outputs import Output
from ..params import ParamError, Params
from ..robot import Robot

COMMAND_KINDS = {
    "joint_trajectory": "trajectory_msgs/JointTrajectory -> tf_node.sim.trajectory.TrajectoryCommand",
    "float64_array": "std_msgs/Float64MultiArray -> list of floats (its data)",
    "float64": "std_msgs/Float64 -> float",
    "twist": "geometry_msgs/Twist -> TwistCommand",
}
"""The command kinds a controller may take, and what the node hands it for each."""


class ControllerError(ValueError):
    """A controller that cannot be built or started; the message names the controller and the key."""


class CommandError(ValueError):
    """A command a controller rejects (NaN, wrong length, unknown joint); it keeps its previous command."""


@dataclass
class TwistCommand:
    """geometry_msgs/Twist as plain numbers."""

    linear: tuple = (0.0, 0.0, 0.0)
    angular: tuple = (0.0, 0.0, 0.0)


INTERFACE_OF_PACKAGE = {"position_controllers": "position", "velocity_controllers": "velocity",
                        "effort_controllers": "effort"}
"""The interface a ros_control type claims, by its package: ``effort_controllers/X`` claims effort."""


class Controller:
    """Base class. ``interface`` is what it claims (position, velocity, effort; None for a controller that only
    reads, like JointStateController): by default from its type's package (INTERFACE_OF_PACKAGE), or the class's
    ``default_interface`` (diff_drive_controller: velocity). ``commands`` maps topic suffix -> command kind."""

    default_interface: ClassVar[Optional[str]] = None
    commands: ClassVar[Dict[str, str]] = {}

    def __init__(self, name: str, type_name: str, params: Params, robot: Robot):
        self.name = name
        self.type_name = type_name
        self.params = params
        self.robot = robot
        self.interface: Optional[str] = INTERFACE_OF_PACKAGE.get(type_name.split("/")[0], self.default_interface)
        self.joints: List[str] = []
        """The joints this controller claims, in its configured order."""
        self.commands_rejected = 0

    def check_joints(self, names: List[str], key: str = "joints") -> List[str]:
        """``names`` if the robot has every one, else an error naming the controller, the key and the joint."""
        if not names:
            raise self.params.error(key, "is empty")
        for joint in names:
            if not isinstance(joint, str):
                raise self.params.error(key, f"expected joint names, got {joint!r}")
            if not self.robot.has_joint(joint):
                raise self.params.error(key, f"joint {joint!r} is not a movable joint of the robot's URDF "
                                             f"(movable joints: {', '.join(self.robot.joint_names) or 'none'})")
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise self.params.error(key, f"joint(s) {duplicates} listed twice")
        return list(names)

    def start(self, now: float) -> None:
        """Called once when the controller starts (after its joints are claimed)."""

    def stop(self) -> None:
        """Called once when it stops; the world releases its joints afterwards."""

    def command(self, topic: str, value: Any, now: float) -> None:
        """Take one command that arrived on ``topic`` (a key of ``commands``); CommandError if it is bad."""
        raise CommandError(f"{self.name}: takes no commands")

    def update(self, now: float, dt: float) -> None:
        """Before each physics step of ``dt`` seconds at sim time ``now``: write the claimed joints' commands."""

    def outputs(self, now: float, force: bool = False) -> List[Output]:
        """Once per control period: what is due to be published (joint states, odometry, tf, state). With
        ``force`` everything it publishes, now, whatever its rate: a lockstep observation or a step_world
        answer must hold the state it answers (a rate counts from the controller's start, as in ros_control,
        so the first observation would otherwise have none)."""
        return []


CONTROLLER_TYPES: Dict[str, Type[Controller]] = {}
"""ros_control type name (``position_controllers/JointTrajectoryController``) -> class."""


def register(*type_names: str):
    """Class decorator: the controller serves these ros_control type names."""
    def add(cls: Type[Controller]) -> Type[Controller]:
        for type_name in type_names:
            CONTROLLER_TYPES[type_name] = cls
        return cls
    return add


__all__ = ["COMMAND_KINDS", "CONTROLLER_TYPES", "CommandError", "Controller", "ControllerError", "ParamError",
           "Params", "TwistCommand", "register"]
