"""Ground truth of a link (gazebo_ros_p3d), ROS-free: its pose in the world and its twist, as nav_msgs/Odometry.

    - {name: ground_truth, type: p3d, model: husky, link: base_link, update_rate: 50, topicName: odom,
       frameName: odom, twist_frame: body, twist_mean: true}

What it reads, for the mount (the link's frame composed with ``xyz``/``rpy``, Gazebo's ``xyzOffsets`` and
``rpyOffsets``):

- the pose in the world. ``frameName`` (default ``world``) is the name the message gives the world frame: a
  robot whose odom frame is the world (a ground-truth odometry, as the thesis's Husky) names it ``odom``. A
  frame that moves (Gazebo's p3d relative to another link) is not supported;
- the twist, by default as Gazebo's p3d gives it: the velocity of the mount point and the link's angular
  velocity at this instant, in the world frame. Two options of this simulator:
  ``twist_frame: body`` gives it in the mount's own frame, as nav_msgs/Odometry defines its twist (in
  ``child_frame_id``); ``twist_mean: true`` gives the mean over the interval since the last reading (the
  displacement and the rotation over the time, :func:`mean_twist`) instead of the instant: a controller acting
  once per period wants what the body did over it, and the instant's velocity of a skid-steer body carries its
  contacts' step-to-step jitter. The first reading, and the first after a reset, has no interval and gives the
  instant; a teleport (set_model_state) starts the interval anew.

``gaussianNoise`` (stddev, m/s and rad/s) is added to the twist, as Gazebo's p3d adds it, and is the twist's
covariance diagonal. ``publish_tf: true`` (this simulator's) also sends the pose as the tf ``frameName`` ->
the link, for a robot whose odom frame is the ground truth (then switch its diff drive's ``enable_odom_tf``
off, or the link has two parents). ``updateRate`` (Gazebo's name) is an alias of ``update_rate``; ``child_frame_id`` is the
link's frame (Gazebo's ``bodyName``).
"""
from __future__ import annotations

import math
from typing import List, Optional, Tuple

import numpy as np

from ..outputs import Odometry, Output, Pose, Transform
from .base import Mount, Params, Quaternion, Sensor, Vector3, register

TWIST_FRAMES = ("world", "body")


def _quaternion_product(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of quaternions (x, y, z, w)."""
    (ax, ay, az, aw), (bx, by, bz, bw) = a, b
    return np.array([aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz])


def rotation_matrix(q) -> np.ndarray:
    """The rotation matrix of quaternion ``q`` (x, y, z, w), normalized first."""
    x, y, z, w = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _mean_motion(before: Tuple[Vector3, Quaternion], after: Tuple[Vector3, Quaternion],
                 seconds: float) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`mean_twist` as arrays, with the orientation halfway between the two poses (the frame the linear
    part is in), so a caller wanting the world frame turns it back without computing the rotation again."""
    (p0, q0), (p1, q1) = before, after
    q0 = np.asarray(q0, dtype=float)
    delta = _quaternion_product(q0 * np.array([-1.0, -1.0, -1.0, 1.0]), np.asarray(q1, dtype=float))
    if delta[3] < 0.0:  # the same rotation the short way round
        delta = -delta
    sine = float(np.linalg.norm(delta[:3]))
    angle = 2.0 * math.atan2(sine, delta[3])
    axis = delta[:3] / sine if sine > 0.0 else np.zeros(3)
    halfway = _quaternion_product(q0, np.append(axis * math.sin(0.25 * angle), math.cos(0.25 * angle)))
    linear = rotation_matrix(halfway).T @ ((np.asarray(p1, dtype=float) - np.asarray(p0, dtype=float)) / seconds)
    return linear, axis * (angle / seconds), halfway


def mean_twist(before: Tuple[Vector3, Quaternion], after: Tuple[Vector3, Quaternion],
               seconds: float) -> Tuple[Vector3, Vector3]:
    """Mean linear and angular velocity (body frame) of a frame that moved from pose ``before`` to ``after``
    in ``seconds``: the displacement over the time, in the frame's orientation halfway between the two (exact
    for a constant twist up to the chord of the arc, 4e-5 relative at 1.5 rad/s over 20 ms), and the rotation
    vector of the relative rotation over the time. In float64 with atan2: a 20 ms rotation is a few 1e-4 rad,
    which pybullet's getAxisAngleFromQuaternion (acos of w) rounds away."""
    linear, angular, _ = _mean_motion(before, after, seconds)
    return tuple(float(v) for v in linear), tuple(float(v) for v in angular)


@register("p3d", "ground_truth")
class P3dSensor(Sensor):
    """The ground-truth pose and twist of its mount."""

    default_rate = 50.0

    def __init__(self, name: str, params: Params, mount: Mount, rng: np.random.Generator):
        super().__init__(name, params, mount, rng)
        self.rate_alias("updateRate")
        self.frame_id = params.get("frameName", str, "world")
        self.child_frame_id = mount.link_name or mount.parent_frame
        self.stddev = params.get("gaussianNoise", float, 0.0)
        if not self.stddev >= 0.0:
            raise params.error("gaussianNoise", f"must be >= 0, got {self.stddev}")
        self.twist_frame = params.get("twist_frame", str, "world")
        if self.twist_frame not in TWIST_FRAMES:
            raise params.error("twist_frame", f"must be one of {TWIST_FRAMES}, got {self.twist_frame!r}")
        self.twist_mean = params.get("twist_mean", bool, False)
        self.publish_tf = params.get("publish_tf", bool, False)
        self._previous: Optional[Tuple[float, Tuple[Vector3, Quaternion]]] = None
        """(sim time, mount pose) of the last reading or teleport: where the mean twist's interval starts."""

    def reset(self, rng: np.random.Generator) -> None:
        super().reset(rng)
        self._previous = None

    def teleported(self, now: float) -> None:
        self._previous = (now, self.mount.pose())

    def static_transforms(self) -> List[Transform]:
        return []  # it reads the link's own frame: no frame of its own to mount

    def _twist(self, now: float, pose: Tuple[Vector3, Quaternion]) -> Tuple[np.ndarray, np.ndarray]:
        """(linear, angular) in the world frame, or in the body frame with twist_frame: body."""
        previous = self._previous
        if self.twist_mean and previous is not None and now > previous[0]:
            linear, angular, halfway = _mean_motion(previous[1], pose, now - previous[0])
            if self.twist_frame == "body":
                return linear, angular
            # the linear part is in the orientation halfway; the rotation's axis is the same in both end frames
            return rotation_matrix(halfway) @ linear, rotation_matrix(pose[1]) @ angular
        linear, angular = self.mount.point_velocity(pose[0])
        if self.twist_frame == "body":
            rotation = rotation_matrix(pose[1])
            return rotation.T @ linear, rotation.T @ angular
        return linear, angular

    def sample(self, now: float) -> List[Output]:
        pose = self.mount.pose()
        linear, angular = self._twist(now, pose)
        self._previous = (now, pose)
        if self.stddev > 0.0:
            linear = linear + self.gaussian(3, self.stddev)
            angular = angular + self.gaussian(3, self.stddev)
        variance = self.stddev ** 2
        twist_covariance = [0.0] * 36
        for i in range(6):
            twist_covariance[7 * i] = variance
        position, orientation = tuple(float(v) for v in pose[0]), tuple(float(v) for v in pose[1])
        readings: List[Output] = [Odometry(
            topic=self.topic, stamp=now, frame_id=self.frame_id, child_frame_id=self.child_frame_id,
            position=position, orientation=orientation, linear=tuple(float(v) for v in linear),
            angular=tuple(float(v) for v in angular), twist_covariance=twist_covariance)]
        if self.publish_tf:
            readings.append(Transform(topic="tf", stamp=now, frame_id=self.frame_id,
                                      child_frame_id=self.child_frame_id, position=position, orientation=orientation))
        return readings


@register("pose")
class PoseSensor(Sensor):
    """The pose of its mount in the world as geometry_msgs/PoseStamped: what a user of Gazebo reads from
    ``gazebo/model_states`` or ``get_model_state`` for one model, as a topic at a rate (the UR10 study's target
    sphere, ``sphere_pose``). No Gazebo plugin has this name; ``topicName``, ``frameName`` (default ``world``)
    and ``publish_tf`` (the pose also as the tf ``frameName`` -> the mount's frame: the link, or an object's
    model name) are p3d's."""

    default_rate = 50.0

    def __init__(self, name: str, params: Params, mount: Mount, rng: np.random.Generator):
        super().__init__(name, params, mount, rng)
        self.rate_alias("updateRate")
        self.frame_id = params.get("frameName", str, "world")
        self.child_frame_id = mount.parent_frame
        self.publish_tf = params.get("publish_tf", bool, False)

    def static_transforms(self) -> List[Transform]:
        return []  # it reads the mount's own frame

    def sample(self, now: float) -> List[Output]:
        position, orientation = self.mount.pose()
        position, orientation = tuple(float(v) for v in position), tuple(float(v) for v in orientation)
        readings: List[Output] = [Pose(topic=self.topic, stamp=now, frame_id=self.frame_id, position=position,
                                       orientation=orientation)]
        if self.publish_tf:
            readings.append(Transform(topic="tf", stamp=now, frame_id=self.frame_id,
                                      child_frame_id=self.child_frame_id, position=position, orientation=orientation))
        return readings


__all__ = ["P3dSensor", "PoseSensor", "mean_twist", "rotation_matrix"]
