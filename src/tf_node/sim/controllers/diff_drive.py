"""diff_drive_controller/DiffDriveController, ROS-free, as ros_controllers' (Husky, Jackal, TurtleBot).

    mobile_base_controller:
      type: diff_drive_controller/DiffDriveController
      left_wheel: [front_left_wheel, rear_left_wheel]      # a name or a list
      right_wheel: [front_right_wheel, rear_right_wheel]
      wheel_separation_multiplier: 1.875                   # separation and radius: from the URDF when absent
      publish_rate: 50
      pose_covariance_diagonal: [0.001, 0.001, 1000000.0, 1000000.0, 1000000.0, 1000.0]
      twist_covariance_diagonal: [0.001, 0.001, 1000000.0, 1000000.0, 1000000.0, 1000.0]
      cmd_vel_timeout: 0.25
      linear: {x: {has_velocity_limits: true, max_velocity: 1.0, has_acceleration_limits: true,
                   max_acceleration: 3.0}}
      angular: {z: {has_velocity_limits: true, max_velocity: 2.0}}
      bullet:                                              # this simulator's, optional
        contact_friction: {mu: 1.0, slip_velocity: 0.05}

A Twist on ``<name>/cmd_vel`` (linear.x, angular.z; NaN or inf rejected) becomes wheel velocities on the
velocity interface, after the speed limiter (jerk, acceleration, then velocity; ``min_*`` default to
``-max_*``); with no Twist for ``cmd_vel_timeout`` seconds the wheels are commanded to stop. Odometry is the
real controller's: integrated exactly each step from the mean left and mean right wheel positions (or from the
limited command with ``open_loop``), its twist a rolling mean over ``velocity_rolling_window_size`` steps,
published at ``publish_rate`` as ``<name>/odom`` (relative to the controller's namespace, as the real one) and,
with ``enable_odom_tf``, as the tf ``odom_frame_id`` -> ``base_frame_id``.

Without ``wheel_separation`` / ``wheel_radius`` they come from the URDF as the real controller finds them: the
distance between the first left and first right wheel joints' origins, and the radius of the first left wheel
link's collision cylinder or sphere. Deviations, each for a simulator: the wheel positions' odometry starts
from where the wheels are at start (the real one from 0, where Gazebo's wheels start), the limits'
``max_*`` are required once ``has_*_limits`` is true (the real one takes 0), and ``wheel_radius_multiplier``,
when given, sets both sides' multipliers (so does the real one: it is the deprecated form of the two).

**Contact friction.** ``bullet/contact_friction`` switches the wheels' bullet friction off and applies
:class:`WheelContactFriction` instead, every physics step: the calibrated skid-steer model of
:mod:`tf_node.sim.husky` (why bullet's own friction cannot turn a skid-steer robot: its module docstring).
"""
from __future__ import annotations

import collections
import math
import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass
from typing import Deque, Dict, List, Optional, Sequence, Tuple

import numpy as np
import pybullet

from ..outputs import Odometry, Output, Transform
from ..params import Params
from .base import CommandError, Controller, TwistCommand, register
from .rate import PublishRate

Vector3 = Tuple[float, float, float]


# ---------------------------------------------------------------------------------------------- friction
def point_velocity(client, body: int, link: int, point: Vector3) -> Vector3:
    """World velocity of the material point of ``body``'s ``link`` (-1: base) now at ``point``."""
    c = client
    if link < 0:
        linear, angular = c.getBaseVelocity(body)
        if not any(linear) and not any(angular):  # the ground plane, a fixed base: nothing to add
            return (0.0, 0.0, 0.0)
        centre = c.getBasePositionAndOrientation(body)[0]
    else:
        state = c.getLinkState(body, link, computeLinkVelocity=1)
        centre, linear, angular = state[0], state[6], state[7]
    rx, ry, rz = point[0] - centre[0], point[1] - centre[1], point[2] - centre[2]
    return (linear[0] + angular[1] * rz - angular[2] * ry, linear[1] + angular[2] * rx - angular[0] * rz,
            linear[2] + angular[0] * ry - angular[1] * rx)


class WheelContactFriction:
    """Coulomb friction at every wheel's contact patch with each body it touches, computed here, not by bullet
    (the why: :mod:`tf_node.sim.husky`). Each physics step, before it: :meth:`apply`.

    ``wheel_links`` are pybullet link indices of ``body``; ``mu`` the friction coefficient, the same in every
    direction; ``slip_velocity`` (m/s) the slip below which the force grows in proportion to the slip instead
    of being the full mu N (regularised Coulomb friction: keeps the explicit friction step stable). The caller
    switches the wheels' bullet friction off (:meth:`disable_bullet_friction`), or it would act twice."""

    def __init__(self, client, body: int, wheel_links: Sequence[int], mu: float, slip_velocity: float):
        self.client = client
        self.body = body
        self.wheel_links = list(wheel_links)
        self.mu = mu
        self.slip_velocity = slip_velocity
        self._rows: Dict[int, int] = {link: row for row, link in enumerate(self.wheel_links)}

    def disable_bullet_friction(self) -> List[Tuple[float, float, float]]:
        """Zero the wheels' bullet friction; returns their (lateral, spinning, rolling) friction before."""
        before = []
        for wheel in self.wheel_links:
            info = self.client.getDynamicsInfo(self.body, wheel)
            before.append((info[1], info[7], info[6]))
            self.client.changeDynamics(self.body, wheel, lateralFriction=0.0, spinningFriction=0.0,
                                       rollingFriction=0.0)
        return before

    def restore_bullet_friction(self, before: Sequence[Tuple[float, float, float]]) -> None:
        for wheel, (lateral, spinning, rolling) in zip(self.wheel_links, before):
            self.client.changeDynamics(self.body, wheel, lateralFriction=lateral, spinningFriction=spinning,
                                       rollingFriction=rolling)

    def apply(self) -> None:
        """Apply this step's friction forces (and their reactions on what the wheels touch).

        The contacts and normal forces are bullet's from the last step. The patch is the wheel's point at the
        contact depth straight below the hub along the contact normal: a cylinder on a plane gets its contact
        points on the tyre's two edges, from one or two steps back, and friction applied there, one step late,
        dragged the wheel (speed in turns 8 % lower, loads on the wrong side). Plain floats, one query for all
        contacts and one for all wheels: this runs every physics step (numpy's cross on 3-vectors made the
        step five times slower)."""
        c = self.client
        contacts = c.getContactPoints(bodyA=self.body)
        patches = {}
        for contact in contacts:  # (wheel, other body, its link) -> that patch's contact points
            if contact[3] in self._rows and contact[9] > 0.0:
                patches.setdefault((contact[3], contact[2], contact[4]), []).append(contact)
        if not patches:
            return
        mu, slip_squared = self.mu, self.slip_velocity ** 2
        states = c.getLinkStates(self.body, self.wheel_links, computeLinkVelocity=1)
        for (wheel, other, other_link), points in patches.items():
            state = states[self._rows[wheel]]
            hub, hub_velocity, spin = state[0], state[6], state[7]
            normal_force = nx = ny = nz = 0.0
            for p in points:  # contactNormalOnB (towards the wheel) weighted by each point's normal force
                normal_force += p[9]
                nx, ny, nz = nx + p[7][0] * p[9], ny + p[7][1] * p[9], nz + p[7][2] * p[9]
            length = math.sqrt(nx * nx + ny * ny + nz * nz)
            nx, ny, nz = nx / length, ny / length, nz / length
            depth = sum(((hub[0] - p[6][0]) * nx + (hub[1] - p[6][1]) * ny + (hub[2] - p[6][2]) * nz) * p[9]
                        for p in points) / normal_force
            arm = (-depth * nx, -depth * ny, -depth * nz)  # hub -> patch
            patch = (hub[0] + arm[0], hub[1] + arm[1], hub[2] + arm[2])
            ground = point_velocity(c, other, other_link, patch)
            sx = hub_velocity[0] + spin[1] * arm[2] - spin[2] * arm[1] - ground[0]
            sy = hub_velocity[1] + spin[2] * arm[0] - spin[0] * arm[2] - ground[1]
            sz = hub_velocity[2] + spin[0] * arm[1] - spin[1] * arm[0] - ground[2]
            along = sx * nx + sy * ny + sz * nz  # slip is tangential: drop the part along the normal
            sx, sy, sz = sx - along * nx, sy - along * ny, sz - along * nz
            scale = -mu * normal_force / math.sqrt(sx * sx + sy * sy + sz * sz + slip_squared)
            force = [scale * sx, scale * sy, scale * sz]
            c.applyExternalForce(self.body, wheel, force, patch, pybullet.WORLD_FRAME)
            c.applyExternalForce(other, other_link, [-force[0], -force[1], -force[2]], patch, pybullet.WORLD_FRAME)


# ------------------------------------------------------------------------------------- wheel geometry
def _origin(element) -> Tuple[np.ndarray, np.ndarray]:
    """Translation and rotation matrix of an element's ``<origin xyz rpy>`` (identity when absent)."""
    origin = element.find("origin")
    xyz = [float(v) for v in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()]
    roll, pitch, yaw = [float(v) for v in (origin.get("rpy", "0 0 0") if origin is not None else "0 0 0").split()]
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch), math.cos(yaw),
                              math.sin(yaw))
    rotation = np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                         [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                         [-sp, cp * sr, cp * cr]])
    return np.array(xyz), rotation


def joint_origin_in_root(urdf: ElementTree.Element, joint: str) -> np.ndarray:
    """Position of a joint's origin in the root link's frame, the joints above it at zero. The distance between
    two wheel joints' origins is then the real controller's (which takes both relative to their parent) for
    wheels on one link, and still right for wheels on different links (a bogie, a fixed mount)."""
    joints = {j.get("name"): j for j in urdf.findall("joint")}
    by_child = {j.find("child").get("link"): j for j in joints.values()}
    position = np.zeros(3)
    element = joints[joint]
    while element is not None:
        translation, rotation = _origin(element)
        position = translation + rotation @ position
        element = by_child.get(element.find("parent").get("link"))
    return position


def wheel_link_radius(urdf: ElementTree.Element, link: str) -> Optional[float]:
    """Radius of a link's first collision shape if it is a cylinder or a sphere (diff_drive_controller's
    getWheelRadius), else None."""
    element = urdf.find(f"./link[@name='{link}']")
    collision = element.find("collision") if element is not None else None
    geometry = collision.find("geometry") if collision is not None else None
    if geometry is None:
        return None
    for shape in ("cylinder", "sphere"):
        found = geometry.find(shape)
        if found is not None and found.get("radius") is not None:
            return float(found.get("radius"))
    return None


# ---------------------------------------------------------------------------------------------- limiter
@dataclass
class SpeedLimiter:
    """diff_drive_controller's SpeedLimiter for one velocity (linear x or angular z)."""

    has_velocity_limits: bool = False
    has_acceleration_limits: bool = False
    has_jerk_limits: bool = False
    min_velocity: float = 0.0
    max_velocity: float = 0.0
    min_acceleration: float = 0.0
    max_acceleration: float = 0.0
    min_jerk: float = 0.0
    max_jerk: float = 0.0

    @classmethod
    def from_params(cls, params: Params) -> "SpeedLimiter":
        """From ``linear/x`` or ``angular/z``: ``has_{velocity,acceleration,jerk}_limits``, ``max_*`` (required
        once its ``has_*`` is true) and ``min_*`` (default ``-max_*``)."""
        limiter = cls()
        for quantity in ("velocity", "acceleration", "jerk"):
            on = params.get(f"has_{quantity}_limits", bool, False)
            setattr(limiter, f"has_{quantity}_limits", on)
            if on:
                top = params.get(f"max_{quantity}", float)
                bottom = params.get(f"min_{quantity}", float, -top)
                if bottom > top:
                    raise params.error(f"min_{quantity}", f"{bottom} is above max_{quantity} {top}")
                setattr(limiter, f"max_{quantity}", top)
                setattr(limiter, f"min_{quantity}", bottom)
        return limiter

    def limit(self, v: float, v0: float, v1: float, dt: float) -> float:
        """``v`` limited, given the last two limited commands ``v0`` (one step back) and ``v1``."""
        if self.has_jerk_limits:
            dv, dv0, dt2 = v - v0, v0 - v1, 2.0 * dt * dt
            v = v0 + dv0 + min(max(dv - dv0, self.min_jerk * dt2), self.max_jerk * dt2)
        if self.has_acceleration_limits:
            v = v0 + min(max(v - v0, self.min_acceleration * dt), self.max_acceleration * dt)
        if self.has_velocity_limits:
            v = min(max(v, self.min_velocity), self.max_velocity)
        return v


# --------------------------------------------------------------------------------------------- odometry
class WheelOdometry:
    """diff_drive_controller's Odometry: pose integrated exactly (Runge-Kutta 2 when hardly turning), twist the
    rolling mean of the last ``window`` steps' velocities."""

    def __init__(self, separation: float, left_radius: float, right_radius: float, window: int = 10):
        self.separation, self.left_radius, self.right_radius = separation, left_radius, right_radius
        self.x = self.y = self.heading = 0.0
        self.linear = self.angular = 0.0
        self._linear: Deque[float] = collections.deque(maxlen=window)
        self._angular: Deque[float] = collections.deque(maxlen=window)
        self._left = self._right = 0.0
        self.stamp = 0.0

    def start(self, now: float, left_position: float, right_position: float) -> None:
        """Count from these wheel positions (rad) at ``now``; the pose is kept."""
        self._linear.clear()
        self._angular.clear()
        self._left, self._right = left_position * self.left_radius, right_position * self.right_radius
        self.stamp = now

    def update(self, left_position: float, right_position: float, now: float) -> None:
        """From the mean left and mean right wheel positions (rad) at ``now``."""
        left, right = left_position * self.left_radius, right_position * self.right_radius
        left_step, right_step = left - self._left, right - self._right
        self._left, self._right = left, right
        linear, angular = 0.5 * (right_step + left_step), (right_step - left_step) / self.separation
        self._integrate(linear, angular)
        dt = now - self.stamp
        if dt < 0.0001:  # too short a step to estimate a speed from
            return
        self.stamp = now
        self._linear.append(linear / dt)
        self._angular.append(angular / dt)
        self.linear = sum(self._linear) / len(self._linear)
        self.angular = sum(self._angular) / len(self._angular)

    def update_open_loop(self, linear: float, angular: float, now: float) -> None:
        """From the commanded twist since the last update."""
        self.linear, self.angular = linear, angular
        dt, self.stamp = now - self.stamp, now
        self._integrate(linear * dt, angular * dt)

    def _integrate(self, linear: float, angular: float) -> None:
        if abs(angular) < 1e-6:
            direction = self.heading + 0.5 * angular
            self.x += linear * math.cos(direction)
            self.y += linear * math.sin(direction)
            self.heading += angular
            return
        heading_before = self.heading
        radius = linear / angular
        self.heading += angular
        self.x += radius * (math.sin(self.heading) - math.sin(heading_before))
        self.y += -radius * (math.cos(self.heading) - math.cos(heading_before))


# ------------------------------------------------------------------------------------------- controller
def _diagonal(values: Sequence[float]) -> List[float]:
    covariance = [0.0] * 36
    for k, value in enumerate(values):
        covariance[7 * k] = value
    return covariance


@register("diff_drive_controller/DiffDriveController")
class DiffDriveController(Controller):
    """Twist in, wheel velocities out, odometry from the wheels; see the module docstring for the parameters."""

    default_interface = "velocity"
    commands = {"cmd_vel": "twist"}

    def __init__(self, name, type_name, params, robot):
        super().__init__(name, type_name, params, robot)
        self.left_wheels = self.check_joints(params.get("left_wheel", list), "left_wheel")
        self.right_wheels = self.check_joints(params.get("right_wheel", list), "right_wheel")
        if len(self.left_wheels) != len(self.right_wheels):
            raise params.error("right_wheel", f"{len(self.right_wheels)} wheel(s) for "
                                              f"{len(self.left_wheels)} on the left; there must be as many")
        self.joints = self.check_joints(self.left_wheels + self.right_wheels, "left_wheel, right_wheel")
        self._read_geometry(params)
        self.cmd_vel_timeout = params.get("cmd_vel_timeout", float, 0.5)
        self.rate = PublishRate(params.get("publish_rate", float, 50.0), "publish_rate", params)
        self.base_frame_id = params.get("base_frame_id", str, "base_link")
        self.odom_frame_id = params.get("odom_frame_id", str, "odom")
        self.enable_odom_tf = params.get("enable_odom_tf", bool, True)
        self.open_loop = params.get("open_loop", bool, False)
        self.pose_covariance = _diagonal(params.floats("pose_covariance_diagonal", 6, [0.0] * 6))
        self.twist_covariance = _diagonal(params.floats("twist_covariance_diagonal", 6, [0.0] * 6))
        window = params.get("velocity_rolling_window_size", int, 10)
        if window < 1:
            raise params.error("velocity_rolling_window_size", f"must be >= 1, got {window}")
        self.linear_limiter = SpeedLimiter.from_params(params.sub("linear").sub("x"))
        self.angular_limiter = SpeedLimiter.from_params(params.sub("angular").sub("z"))
        self.odometry = WheelOdometry(self.separation, self.left_radius, self.right_radius, window)
        self.friction = self._contact_friction(params.sub("bullet"))
        self._bullet_friction: List[Tuple[float, float, float]] = []
        self._command = (0.0, 0.0, -math.inf)
        """The last Twist: linear x, angular z, when it came."""
        self._last = [(0.0, 0.0), (0.0, 0.0)]
        """The last two limited commands (linear, angular), newest first."""
        self._running = False

    def _read_geometry(self, params: Params) -> None:
        """Wheel separation and radius (given, or from the URDF) and their multipliers."""
        urdf = ElementTree.fromstring(self.robot.description.urdf)
        separation = params.get("wheel_separation", float, None)
        if separation is None:
            separation = self._separation_from_urdf(urdf)
        self.wheel_separation = self._positive("wheel_separation", separation)
        radius = params.get("wheel_radius", float, None)
        self.wheel_radius = self._positive("wheel_radius", self._radius_from_urdf(urdf) if radius is None else radius)
        self.wheel_separation_multiplier = self._positive(
            "wheel_separation_multiplier", params.get("wheel_separation_multiplier", float, 1.0))
        if params.has("wheel_radius_multiplier"):  # the deprecated form of the two: both sides
            self.left_wheel_radius_multiplier = self.right_wheel_radius_multiplier = self._positive(
                "wheel_radius_multiplier", params.get("wheel_radius_multiplier", float))
        else:
            self.left_wheel_radius_multiplier, self.right_wheel_radius_multiplier = (
                self._positive(key, params.get(key, float, 1.0))
                for key in ("left_wheel_radius_multiplier", "right_wheel_radius_multiplier"))

    @property
    def separation(self) -> float:
        """The separation the wheels' speeds and the odometry use (with its multiplier)."""
        return self.wheel_separation * self.wheel_separation_multiplier

    @property
    def left_radius(self) -> float:
        return self.wheel_radius * self.left_wheel_radius_multiplier

    @property
    def right_radius(self) -> float:
        return self.wheel_radius * self.right_wheel_radius_multiplier

    def _positive(self, key: str, value: float) -> float:
        if not (math.isfinite(value) and value > 0.0):
            raise self.params.error(key, f"must be > 0, got {value!r}")
        return value

    def _separation_from_urdf(self, urdf) -> float:
        left, right = self.left_wheels[0], self.right_wheels[0]
        return float(np.linalg.norm(joint_origin_in_root(urdf, left) - joint_origin_in_root(urdf, right)))

    def _radius_from_urdf(self, urdf) -> float:
        link = self.robot.joint(self.left_wheels[0]).child
        radius = wheel_link_radius(urdf, link)
        if radius is None:
            raise self.params.error("wheel_radius", f"missing, and wheel link {link!r} (of {self.left_wheels[0]!r})"
                                                    " has no collision cylinder or sphere to take it from")
        return radius

    def _contact_friction(self, bullet: Params) -> Optional[WheelContactFriction]:
        if not bullet.has("contact_friction"):
            return None
        friction = bullet.sub("contact_friction")
        mu = friction.get("mu", float)
        slip_velocity = friction.get("slip_velocity", float, 0.05)
        if not mu >= 0.0:
            raise friction.error("mu", f"must be >= 0, got {mu!r}")
        if not slip_velocity > 0.0:
            raise friction.error("slip_velocity", f"must be > 0 m/s, got {slip_velocity!r}")
        links = [self.robot.link_index[self.robot.joint(j).child] for j in self.joints]
        return WheelContactFriction(self.robot.client, self.robot.body, links, mu, slip_velocity)

    # ------------------------------------------------------------------------------------------ lifecycle
    def _wheel_positions(self) -> Tuple[float, float]:
        """Mean left and mean right wheel positions (rad)."""
        positions = self.robot.joint_states(self.joints)[0]
        n = len(self.left_wheels)
        return sum(positions[:n]) / n, sum(positions[n:]) / n

    def start(self, now: float) -> None:
        self._brake()
        self.rate.start(now)
        self.odometry.start(now, *self._wheel_positions())
        if self.friction is not None and not self._bullet_friction:
            self._bullet_friction = self.friction.disable_bullet_friction()
        self._running = True

    def stop(self) -> None:
        self._brake()
        if self.friction is not None and self._bullet_friction:
            self.friction.restore_bullet_friction(self._bullet_friction)
            self._bullet_friction = []
        self._running = False

    def _brake(self) -> None:
        for joint in self.joints:
            self.robot.set_command(joint, 0.0)

    def command(self, topic: str, value, now: float) -> None:
        if topic not in self.commands:
            raise CommandError(f"{self.name}: no command topic {topic!r} (topics: {', '.join(self.commands)})")
        if not self._running:
            raise CommandError(f"{self.name}: not running, cannot accept a velocity command")
        if not isinstance(value, TwistCommand):
            raise CommandError(f"{self.name}: expected a TwistCommand, got {type(value).__name__}")
        try:
            linear, angular = float(value.linear[0]), float(value.angular[2])
        except (TypeError, ValueError, IndexError):
            raise CommandError(f"{self.name}: twist {value!r} is not numbers") from None
        if not (math.isfinite(linear) and math.isfinite(angular)):
            raise CommandError(f"{self.name}: twist linear.x {linear}, angular.z {angular}: NaN or inf; ignored")
        self._command = (linear, angular, now)

    @property
    def limited_command(self) -> Tuple[float, float]:
        """The linear and angular velocity the wheels were last commanded (after timeout and limits)."""
        return self._last[0]

    def update(self, now: float, dt: float) -> None:
        if not self._running:
            return
        if self.open_loop:
            self.odometry.update_open_loop(*self._last[0], now)
        else:
            self.odometry.update(*self._wheel_positions(), now)
        linear, angular, stamp = self._command
        if now - stamp > self.cmd_vel_timeout:
            linear = angular = 0.0
        (linear0, angular0), (linear1, angular1) = self._last
        linear = self.linear_limiter.limit(linear, linear0, linear1, dt)
        angular = self.angular_limiter.limit(angular, angular0, angular1, dt)
        self._last = [(linear, angular), self._last[0]]
        half_turn = 0.5 * angular * self.separation
        left, right = (linear - half_turn) / self.left_radius, (linear + half_turn) / self.right_radius
        for joint in self.left_wheels:
            self.robot.set_command(joint, left)
        for joint in self.right_wheels:
            self.robot.set_command(joint, right)
        if self.friction is not None:
            self.friction.apply()

    def outputs(self, now: float, force: bool = False) -> List[Output]:
        if not self._running or not (self.rate.due(now) or force):
            return []
        odometry = self.odometry
        half = 0.5 * odometry.heading
        orientation = (0.0, 0.0, math.sin(half), math.cos(half))
        position = (odometry.x, odometry.y, 0.0)
        published: List[Output] = [Odometry(
            topic=f"{self.name}/odom", stamp=now, frame_id=self.odom_frame_id, child_frame_id=self.base_frame_id,
            position=position, orientation=orientation, linear=(odometry.linear, 0.0, 0.0),
            angular=(0.0, 0.0, odometry.angular), pose_covariance=list(self.pose_covariance),
            twist_covariance=list(self.twist_covariance))]
        if self.enable_odom_tf:
            published.append(Transform(topic="tf", stamp=now, frame_id=self.odom_frame_id,
                                       child_frame_id=self.base_frame_id, position=position,
                                       orientation=orientation))
        return published


__all__ = ["DiffDriveController", "SpeedLimiter", "WheelContactFriction", "WheelOdometry", "joint_origin_in_root",
           "point_velocity", "wheel_link_radius"]
