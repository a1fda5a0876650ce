"""The Husky world, ROS-free: pybullet_data's husky.urdf on a plane, driven like diff_drive_controller.

    world = HuskyWorld(WorldConfig(world="husky"))
    world.apply_twist(0.5, 0.0)          # m/s forward, rad/s about z (left turn positive)
    world.step(250)                      # one second at the default 4 ms step
    x, y, yaw = world.base_pose()

Odometry is ground truth (like Gazebo's p3d plugin): the pose of ``base_link`` in the world, which is also the
``odom`` frame, and its mean velocity over the last control period.

**Wheel friction.** The wheels' friction with the ground is computed here, not by bullet: bullet's multibody
solver puts each contact's two friction directions along fixed axes of the contact plane (btPlaneSpace1 of the
normal: the world's x and y on flat ground) and clamps them there, so a skid-steer turn, in which every wheel
slides, got a friction force that depended on the heading: the Husky stick-slipped between 0.15 and 1.5 rad/s
on a 1 rad/s command, at half the commanded rate on average. Bullet still makes the contacts and their normal
forces (wheels on the ground, the URDF's soft contact); each physics step every wheel then gets the Coulomb
force ``-mu N slip / sqrt(|slip|^2 + slip_velocity^2)`` at the centre of its contact patch (below the hub,
at the contact depth), opposite to the slip of the tyre over the ground in any direction, and the body it
touches gets the reaction. The wheel motors (velocity control, ``max_wheel_torque``) turn the wheels against
it, so how far the robot turns and drives is the physics of a skid-steer robot: friction, wheel torque, load.
"""
from __future__ import annotations

import collections
import math
import os
import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass
from typing import Deque, List, Optional, Sequence, Tuple

import numpy as np
import pybullet

from .config import HuskyConfig, ModelConfig, WorldConfig
from .controllers.diff_drive import WheelContactFriction
from .sensors.p3d import mean_twist  # the generic world's ground truth (p3d) computes the same mean
from .world import Quaternion, Vector3, World, WorldError, resolve_urdf

WHEEL_JOINTS = ("front_left_wheel", "front_right_wheel", "rear_left_wheel", "rear_right_wheel")
"""The four wheel joints (husky.urdf); left wheels are the first and third."""
_DUMMY_LINKS = ("imu_link", "top_plate_link", "user_rail_link", "front_bumper_link", "rear_bumper_link")


def wheel_velocities(linear: float, angular: float, config: HuskyConfig) -> Tuple[float, float, float, float]:
    """Twist (m/s, rad/s) -> wheel angular velocities (rad/s) in WHEEL_JOINTS order, after clamping to the
    configured speed limits. Raises WorldError naming the field if a value is NaN or inf."""
    for name, value in (("linear.x", linear), ("angular.z", angular)):
        if not math.isfinite(float(value)):
            raise WorldError(f"twist {name} is {value} (must be finite)")
    v = float(np.clip(linear, -config.max_linear_speed, config.max_linear_speed))
    w = float(np.clip(angular, -config.max_angular_speed, config.max_angular_speed))
    half_track = 0.5 * config.wheel_separation * config.wheel_separation_multiplier
    radius = config.wheel_radius * config.wheel_radius_multiplier
    left = (v - w * half_track) / radius
    right = (v + w * half_track) / radius
    return (left, right, left, right)


def urdf_with_chassis_com(path: str, com: Sequence[float]) -> str:
    """The URDF at ``path`` as text, with ``base_link``'s inertial origin at ``com`` and every relative mesh
    file name made absolute (the text is loaded from another folder). Raises WorldError if there is no
    base_link inertial."""
    root = ElementTree.parse(path).getroot()
    origin = root.find("./link[@name='base_link']/inertial/origin")
    if origin is None:
        raise WorldError(f"{path}: no <link name='base_link'> with an <inertial><origin> to put chassis_com in")
    origin.set("xyz", " ".join(repr(float(v)) for v in com))
    folder = os.path.dirname(os.path.abspath(path))
    for mesh in root.iter("mesh"):
        name = mesh.get("filename", "")
        if name and "://" not in name and not os.path.isabs(name):
            mesh.set("filename", os.path.join(folder, name))
    return ElementTree.tostring(root, encoding="unicode")


@dataclass
class Odometry:
    """Pose and twist of base_link (like nav_msgs/Odometry: pose in odom, twist in base_link)."""

    position: Tuple[float, float, float]
    """base_link position in odom (= world), metres."""
    orientation: Tuple[float, float, float, float]
    """base_link orientation in odom, quaternion (x, y, z, w)."""
    linear: Tuple[float, float, float]
    """Linear velocity in the base_link frame, m/s."""
    angular: Tuple[float, float, float]
    """Angular velocity in the base_link frame, rad/s."""


class HuskyWorld(World):
    """A Husky on a plane; ``apply_twist`` sets the wheel motors, ``step`` / ``advance`` run the physics."""

    def __init__(self, config: Optional[WorldConfig] = None):
        """``config`` defaults to ``WorldConfig(world="husky")``."""
        super().__init__(config or WorldConfig(world="husky"))

    def _on_reset(self) -> None:
        c = self.client
        self.robot = self.body_id(self.config.robot_model)
        joints = {c.getJointInfo(self.robot, j)[1].decode(): j for j in range(c.getNumJoints(self.robot))}
        links = {c.getJointInfo(self.robot, j)[12].decode(): j for j in range(c.getNumJoints(self.robot))}
        missing = [n for n in WHEEL_JOINTS if n not in joints]
        if missing:
            raise WorldError(f"model {self.config.robot_model!r} has no wheel joint(s) {missing}")
        self.wheel_indices = [joints[n] for n in WHEEL_JOINTS]
        self.base_link_index = links.get("base_link", -1)
        # husky.urdf leaves the frame-only links without inertia; pybullet would give each 1 kg and a unit inertia.
        for link in [-1] + [links[n] for n in _DUMMY_LINKS if n in links]:
            c.changeDynamics(self.robot, link, mass=0.01, localInertiaDiagonal=[1e-5] * 3)
        # The wheels' friction is _apply_wheel_friction's (module docstring); bullet's would act twice.
        self._wheel_friction = WheelContactFriction(c, self.robot, self.wheel_indices, self.config.husky.wheel_friction,
                                                    self.config.husky.slip_velocity)
        self._wheel_friction.disable_bullet_friction()
        self._pose_history: Deque[Tuple[Vector3, Quaternion]] = collections.deque(
            maxlen=self.config.control_period_steps)
        self.command = (0.0, 0.0)
        self._command_time = 0.0
        self._set_wheels(0.0, 0.0)

    # ----------------------------------------------------------------------------------------- commands
    def apply_twist(self, linear: float, angular: float) -> None:
        """Command forward speed (m/s) and yaw rate (rad/s, positive turns left); clamped to the limits.
        A NaN or inf raises WorldError and leaves the previous command in force."""
        self._set_wheels(linear, angular)
        self._command_time = self.sim_time

    def _set_wheels(self, linear: float, angular: float) -> None:
        speeds = wheel_velocities(linear, angular, self.config.husky)
        self.command = (float(linear), float(angular))
        self.client.setJointMotorControlArray(
            self.robot, self.wheel_indices, pybullet.VELOCITY_CONTROL, targetVelocities=list(speeds),
            forces=[self.config.husky.max_wheel_torque] * 4)

    def _before_physics_step(self) -> None:
        timeout = self.config.husky.cmd_timeout
        if timeout > 0 and self.command != (0.0, 0.0) and self.sim_time - self._command_time >= timeout:
            self._set_wheels(0.0, 0.0)
        self._pose_history.append(self.base_link_pose())
        self._apply_wheel_friction()

    def _load(self, model: ModelConfig, urdf_xml: Optional[str] = None,
              orientation: Optional[Quaternion] = None) -> int:
        com = self.config.husky.chassis_com
        if model.name == self.config.robot_model and not urdf_xml and com is not None:
            urdf_xml = urdf_with_chassis_com(resolve_urdf(model.urdf), com)
        return super()._load(model, urdf_xml, orientation)

    # ---------------------------------------------------------------------------------------- friction
    def _apply_wheel_friction(self) -> None:
        """Coulomb friction at every wheel's contact patch with each body it touches (module docstring), as
        diff_drive_controller's ``bullet/contact_friction`` applies it to any robot: WheelContactFriction."""
        husky = self.config.husky
        self._wheel_friction.mu, self._wheel_friction.slip_velocity = husky.wheel_friction, husky.slip_velocity
        self._wheel_friction.apply()

    # -------------------------------------------------------------------------------------------- state
    def base_link_pose(self) -> Tuple[Tuple[float, float, float], Tuple[float, float, float, float]]:
        """Position and quaternion (x, y, z, w) of base_link in the world."""
        if self.base_link_index < 0:
            position, orientation = self.client.getBasePositionAndOrientation(self.robot)
        else:
            state = self.client.getLinkState(self.robot, self.base_link_index, computeForwardKinematics=True)
            position, orientation = state[4], state[5]
        return tuple(position), tuple(orientation)

    def base_pose(self) -> Tuple[float, float, float]:
        """Planar pose (x, y, yaw) of base_link in the world, metres and radians."""
        position, orientation = self.base_link_pose()
        yaw = self.client.getEulerFromQuaternion(orientation)[2]
        return (position[0], position[1], yaw)

    def set_model_state(self, name: str, position: Sequence[float], orientation: Sequence[float] = (0, 0, 0, 1),
                        linear_velocity: Sequence[float] = (0, 0, 0),
                        angular_velocity: Sequence[float] = (0, 0, 0)) -> None:
        """World.set_model_state; moving the robot also starts its odometry's velocity window anew (a
        teleport is not motion)."""
        super().set_model_state(name, position, orientation, linear_velocity, angular_velocity)
        if name == self.config.robot_model:
            self._pose_history.clear()

    def set_base_pose(self, x: float, y: float, yaw: float) -> None:
        """Teleport the Husky to (x, y, yaw) on the ground, at rest (wheel commands unchanged)."""
        start_z = next(m.position[2] for m in self.config.models if m.name == self.config.robot_model)
        quat = self.client.getQuaternionFromEuler([0.0, 0.0, yaw])
        self.set_model_state(self.config.robot_model, (x, y, start_z), quat)

    def odometry(self) -> Odometry:
        """Ground-truth odometry of base_link: pose in odom (= world) now; twist in base_link, the mean over the
        last control period (``control_period_steps`` physics steps, or those since the last reset or teleport).

        A mean, not the velocity at this instant: a controller acting once per period wants what the robot did
        over it, and the instant's velocity of a skid-steer body carries the contacts' step-to-step jitter.
        Straight after a reset or a teleport (no step yet) it is the body's velocity at this instant."""
        position, orientation = self.base_link_pose()
        if self._pose_history:
            seconds = len(self._pose_history) * self.config.time_step
            linear, angular = mean_twist(self._pose_history[0], (position, orientation), seconds)
        else:
            world_linear, world_angular = self.client.getBaseVelocity(self.robot)
            rotation = np.array(self.client.getMatrixFromQuaternion(orientation)).reshape(3, 3)
            linear = tuple(float(v) for v in rotation.T @ np.array(world_linear))
            angular = tuple(float(v) for v in rotation.T @ np.array(world_angular))
        return Odometry(position, orientation, linear, angular)

    def joint_names(self) -> List[str]:
        """Names of the published joints (the wheels)."""
        return list(WHEEL_JOINTS)

    def joint_states(self) -> Tuple[List[float], List[float], List[float]]:
        """Wheel positions (rad), velocities (rad/s) and applied motor torques (N m), WHEEL_JOINTS order."""
        states = self.client.getJointStates(self.robot, self.wheel_indices)
        return [s[0] for s in states], [s[1] for s in states], [s[3] for s in states]
