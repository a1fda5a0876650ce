"""A wheeled robot of the generic world driven without ROS: its diff drive's cmd_vel in, its ground truth out.

    world = RobotWorld(RobotWorldConfig(scene=load_world_file("config/worlds/empty.yaml"), mode="lockstep"))
    robot = WheeledRobot.from_files(world, "husky", "husky/husky.urdf", ["config/robots/husky_thesis_controllers.yaml",
                                    "config/robots/husky_urdf_overrides.yaml", "config/robots/husky_ground_truth.yaml"])
    robot.apply_twist(0.5, 1.0)      # m/s, rad/s: the Twist a ROS controller would send
    robot.advance()                  # one control period; the Twist is sent again each period, as a TF does
    x, y, yaw = robot.base_pose()
    odom = robot.odometry()          # the ground-truth sensor's latest reading (an outputs.Odometry)

What ROS-free code (a gymnasium env, a measurement) needs of any robot with a ``DiffDriveController`` and a
``p3d`` sensor on it, with the names of the configuration, so nothing here knows a particular robot.
"""
from __future__ import annotations

import math
from typing import Mapping, Optional, Sequence, Tuple

import numpy as np
import yaml

from .controllers import TwistCommand
from .controllers.diff_drive import DiffDriveController
from .description import load_description
from .outputs import Odometry
from .robot_world import RobotWorld
from .scene import RobotSpec
from .world import WorldError


class WheeledRobot:
    """One robot of ``world`` under the diff drive ``controller``, read through the p3d sensor ``ground_truth``."""

    def __init__(self, world: RobotWorld, model: str, controller: str = "", ground_truth: str = ""):
        self.world = world
        self.model = model
        self.controller = world.controller_of(model, DiffDriveController, "diff drive", controller)
        sensors = [s for s in world._sensors if s.sensor is not None and s.sensor.mount.model == model
                   and s.config.get("type") in ("p3d", "ground_truth")]
        found = [s for s in sensors if not ground_truth or s.config["name"] == ground_truth]
        if len(found) != 1:
            raise WorldError(f"robot {model!r}: expected one p3d sensor{f' {ground_truth!r}' if ground_truth else ''}"
                             f", found {[s.config['name'] for s in sensors]}")
        self._entry = found[0]
        """The world's entry of the sensor: it stays across resets, which mount a new sensor in it."""
        self.twist = (0.0, 0.0)
        self._latest: Optional[Odometry] = None

    @classmethod
    def from_files(cls, world: RobotWorld, model: str, urdf: str, parameter_files: Sequence[str],
                   position: Sequence[float] = (0.0, 0.0, 0.02), spawn: Sequence[str] = ()) -> "WheeledRobot":
        """Add the robot from its description and YAML files (loaded into its namespace in order, as
        ``rosparam load`` does), start every controller they define unless ``spawn`` names some."""
        parameters: dict = {}
        for path in parameter_files:
            with open(path) as f:
                parameters.update(yaml.safe_load(f) or {})
        controllers = list(spawn) or [k for k, v in parameters.items() if isinstance(v, Mapping) and "type" in v]
        world.add_robot(RobotSpec(f"/{model}", model, spawn=controllers, position=list(position)),
                        load_description(urdf), parameters)
        return cls(world, model)

    @property
    def config(self):
        return self.world.config

    @property
    def _sensor(self):
        return self._entry.sensor

    def reset(self) -> None:
        """The world's reset_world; the Twist is zero again."""
        self.world.reset()
        self.twist = (0.0, 0.0)
        self._latest = None

    def apply_twist(self, linear: float, angular: float) -> None:
        """The Twist (linear.x m/s, angular.z rad/s) from the next period on; NaN or inf raises WorldError."""
        for name, value in (("linear.x", linear), ("angular.z", angular)):
            if not math.isfinite(float(value)):
                raise WorldError(f"twist {name} is {value} (must be finite)")
        self.twist = (float(linear), float(angular))

    def advance(self) -> None:
        """Send the Twist, run one control period, read the ground truth (as the world's loop publishes it)."""
        linear, angular = self.twist
        self.world.command(self.model, self.controller, "cmd_vel", TwistCommand((linear, 0.0, 0.0), (0.0, 0.0, angular)))
        self.world.advance()
        self._latest = self._sensor.sample(self.world.sim_time)[0]

    def odometry(self) -> Odometry:
        """The ground truth's reading after the last advance (position, orientation, linear, angular)."""
        if self._latest is None:
            self._latest = self._sensor.sample(self.world.sim_time)[0]
        return self._latest

    def set_model_state(self, name: str, position, orientation=(0, 0, 0, 1), linear_velocity=(0, 0, 0),
                        angular_velocity=(0, 0, 0)) -> None:
        """The world's set_model_state (the service a TF resets an episode with)."""
        self.world.set_model_state(name, position, orientation, linear_velocity, angular_velocity)
        self._latest = None

    def set_base_pose(self, x: float, y: float, yaw: float, z: Optional[float] = None) -> None:
        """Teleport the robot's base to (x, y, yaw) at rest, at height ``z`` (default: where it was spawned),
        as set_model_state does; the Twist stays in force."""
        spec = self.world.robots[self.model].spec
        quat = self.world.client.getQuaternionFromEuler([0.0, 0.0, yaw])
        self.world.set_model_state(self.model, (x, y, spec.position[2] if z is None else z), quat)
        self._latest = None

    def base_link_pose(self) -> Tuple[Tuple[float, float, float], Tuple[float, float, float, float]]:
        """World pose of the ground truth's link."""
        return self._sensor.mount.pose()

    def base_pose(self) -> Tuple[float, float, float]:
        """Planar pose (x, y, yaw) of the ground truth's link in the world."""
        position, orientation = self.base_link_pose()
        return position[0], position[1], self.world.client.getEulerFromQuaternion(orientation)[2]

    def instant_twist(self) -> Tuple[float, float, float]:
        """(forward, lateral, yaw rate) of the link at this instant, in its own frame."""
        position, orientation = self.base_link_pose()
        linear, angular = self._sensor.mount.point_velocity(position)
        rotation = np.array(self.world.client.getMatrixFromQuaternion(orientation)).reshape(3, 3)
        body_linear, body_angular = rotation.T @ linear, rotation.T @ angular
        return float(body_linear[0]), float(body_linear[1]), float(body_angular[2])

    def close(self) -> None:
        self.world.close()


__all__ = ["WheeledRobot"]
