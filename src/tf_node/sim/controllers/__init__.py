"""ros_control's controller types for the bullet simulator, ROS-free (the contract: :mod:`.base`).

Importing the package registers every type in ``CONTROLLER_TYPES``; :class:`ControllerManager` builds the ones
a robot's namespace configures.
"""
from . import diff_drive, forward, joint_state, trajectory  # noqa: F401  (each registers its types)
from .base import CONTROLLER_TYPES, CommandError, Controller, ControllerError, TwistCommand
from .manager import ControllerManager

__all__ = ["CONTROLLER_TYPES", "CommandError", "Controller", "ControllerError", "ControllerManager", "TwistCommand"]
