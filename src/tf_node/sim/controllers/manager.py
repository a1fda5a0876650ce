"""The controllers of one robot: controller_manager's ``spawner`` and its update loop, ROS-free.

    manager = ControllerManager(robot, rospy.get_param(namespace), ["joint_state_controller", "arm_controller"])
    manager.start(now)
    for every physics step:
        manager.command("arm_controller", "command", trajectory, now)   # what arrived since the last step
        manager.update(now, dt); robot.apply_commands(); physics steps
    outputs = manager.outputs(now)                                     # once per control period
    manager.stop()

Everything that can be wrong with the configuration is found at construction, before anything moves, and
raised as one :class:`ControllerError` whose message starts with the controller's name: no parameters under
its name (the YAML was not loaded into the robot's namespace), no or an unknown ``type``, a bad or missing
parameter, a joint the URDF does not have, a joint two controllers command.
"""
from __future__ import annotations

from typing import Any, Dict, List, Mapping, Optional, Sequence

from ..outputs import Output
from ..params import ParamError, Params
from ..robot import Robot, RobotError
from .base import CONTROLLER_TYPES, CommandError, Controller, ControllerError


class ControllerManager:
    """Builds the spawned controllers from the robot namespace's parameters, claims their joints, runs them."""

    def __init__(self, robot: Robot, parameters: Mapping[str, Any], spawn: Sequence[str],
                 namespace: Optional[str] = None):
        """``parameters`` is the robot namespace's whole tree, ``spawn`` the controller names in start order,
        ``namespace`` that namespace for messages (default ``/<robot name>``)."""
        self.robot = robot
        self.namespace = namespace if namespace is not None else "/" + robot.name.strip("/")
        self.controllers: Dict[str, Controller] = {}
        duplicates = sorted({n for n in spawn if list(spawn).count(n) > 1})
        if duplicates:
            raise ControllerError(f"{duplicates[0]}: spawned twice")
        for name in spawn:
            self.controllers[name] = self._build(name, parameters)
        self._claim()
        self.running = False

    def _build(self, name: str, parameters: Mapping[str, Any]) -> Controller:
        where = f"{self.namespace.rstrip('/')}/{name}"
        data = parameters.get(name) if isinstance(parameters, Mapping) else None
        if data is None:
            raise ControllerError(f"controller {name!r}: no parameters under {where} (load the controller YAML "
                                  "into the robot's namespace)")
        try:
            params = Params(name, data)
            type_name = params.get("type", str)
            cls = CONTROLLER_TYPES.get(type_name)
            if cls is None:
                raise params.error("type", f"unknown controller type {type_name!r} (known: "
                                           f"{', '.join(sorted(CONTROLLER_TYPES))})")
            return cls(name, type_name, params, self.robot)
        except (ParamError, RobotError) as exc:
            message = str(exc)
            raise ControllerError(message if message.startswith(f"{name}:") else f"{name}: {message}") from None

    def _claim(self) -> None:
        """Every command controller's joints on its interface; a joint already claimed undoes them all."""
        try:
            for name, controller in self.controllers.items():
                if controller.interface is None:
                    continue
                for joint in controller.joints:
                    self.robot.claim(joint, controller.interface, name)
        except RobotError as exc:
            for name in self.controllers:
                self.robot.release(name)
            raise ControllerError(str(exc)) from None

    def __getitem__(self, name: str) -> Controller:
        return self.controllers[name]

    def start(self, now: float) -> None:
        for controller in self.controllers.values():
            controller.start(now)
        self.running = True

    def command(self, controller_name: str, topic: str, value: Any, now: float) -> None:
        """Hand one command to a controller; CommandError (and that controller's ``commands_rejected`` counts
        it) when the controller, the topic or the value is wrong."""
        controller = self.controllers.get(controller_name)
        if controller is None:
            raise CommandError(f"no controller {controller_name!r} (controllers: {', '.join(self.controllers)})")
        if topic not in controller.commands:
            controller.commands_rejected += 1
            raise CommandError(f"{controller_name}: no command topic {topic!r} "
                               f"(topics: {', '.join(controller.commands) or 'none'})")
        try:
            controller.command(topic, value, now)
        except CommandError:
            controller.commands_rejected += 1
            raise

    def update(self, now: float, dt: float) -> None:
        """Before each physics step: every controller writes its joints' commands."""
        for controller in self.controllers.values():
            controller.update(now, dt)

    def outputs(self, now: float, force: bool = False) -> List[Output]:
        """Once per control period: what every controller has due (everything, with ``force``)."""
        published: List[Output] = []
        for controller in self.controllers.values():
            published.extend(controller.outputs(now, force))
        return published

    def take_events(self) -> List[str]:
        """What the controllers reported since the last call (``<controller>: <event>``), for the node to log as
        warnings (a trajectory aborted, a goal missed), in controller order."""
        events: List[str] = []
        for name, controller in self.controllers.items():
            take = getattr(controller, "take_events", None)
            if take is not None:
                events.extend(f"{name}: {event}" for event in take())
        return events

    def stop(self) -> None:
        """Stop every controller (in reverse start order) and free its joints."""
        for name, controller in reversed(list(self.controllers.items())):
            controller.stop()
            self.robot.release(name)
        self.running = False

    def subscriptions(self) -> List[tuple]:
        """(controller name, topic suffix, command kind) for each command the node must subscribe."""
        return [(name, topic, kind) for name, controller in self.controllers.items()
                for topic, kind in controller.commands.items()]
