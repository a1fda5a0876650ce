"""What controllers and sensors hand the node to publish: plain data, one class per ROS message kind. ROS-free.

The ROS wrapper (``robot_node.py``) turns each into its message; unit tests read them directly. ``topic`` is
relative to the robot's namespace (``joint_states``, ``arm_controller/state``, ``scan``), ``frame_id`` is
without the robot's tf prefix (the node adds it), ``stamp`` is sim time in seconds.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import List, Optional, Sequence, Tuple

import numpy as np

Vector3 = Tuple[float, float, float]
Quaternion = Tuple[float, float, float, float]


@dataclass
class Output:
    """Common fields of everything published."""

    topic: str
    stamp: float
    frame_id: str = ""


@dataclass
class JointStates(Output):
    """sensor_msgs/JointState."""

    name: List[str] = field(default_factory=list)
    position: List[float] = field(default_factory=list)
    velocity: List[float] = field(default_factory=list)
    effort: List[float] = field(default_factory=list)


@dataclass
class Transform(Output):
    """One tf transform ``frame_id`` -> ``child_frame_id`` (geometry_msgs/TransformStamped)."""

    child_frame_id: str = ""
    position: Vector3 = (0.0, 0.0, 0.0)
    orientation: Quaternion = (0.0, 0.0, 0.0, 1.0)
    static: bool = False
    """Sent once on /tf_static (a sensor's mount, a fixed base) instead of on every period on /tf."""


@dataclass
class Odometry(Output):
    """nav_msgs/Odometry: pose in ``frame_id``, twist in ``child_frame_id``; covariances as 36-element rows."""

    child_frame_id: str = ""
    position: Vector3 = (0.0, 0.0, 0.0)
    orientation: Quaternion = (0.0, 0.0, 0.0, 1.0)
    linear: Vector3 = (0.0, 0.0, 0.0)
    angular: Vector3 = (0.0, 0.0, 0.0)
    pose_covariance: List[float] = field(default_factory=lambda: [0.0] * 36)
    twist_covariance: List[float] = field(default_factory=lambda: [0.0] * 36)


@dataclass
class Pose(Output):
    """geometry_msgs/PoseStamped: a frame's pose in ``frame_id``."""

    position: Vector3 = (0.0, 0.0, 0.0)
    orientation: Quaternion = (0.0, 0.0, 0.0, 1.0)


@dataclass
class TrajectoryState(Output):
    """A JointTrajectoryController's ``state`` (the fields of control_msgs/JointTrajectoryControllerState,
    published as tf_node/JointTrajectoryControllerState: control_msgs is not in Debian)."""

    joint_names: List[str] = field(default_factory=list)
    desired_positions: List[float] = field(default_factory=list)
    desired_velocities: List[float] = field(default_factory=list)
    actual_positions: List[float] = field(default_factory=list)
    actual_velocities: List[float] = field(default_factory=list)


@dataclass
class Image(Output):
    """sensor_msgs/Image: ``pixels`` is (h, w, 3) uint8 for rgb8 or (h, w) float32 metres for 32FC1."""

    encoding: str = "rgb8"
    pixels: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 3), np.uint8))


@dataclass
class CameraInfo(Output):
    """sensor_msgs/CameraInfo of a pinhole camera without distortion."""

    width: int = 0
    height: int = 0
    K: List[float] = field(default_factory=lambda: [0.0] * 9)
    P: List[float] = field(default_factory=lambda: [0.0] * 12)


@dataclass
class LaserScan(Output):
    """sensor_msgs/LaserScan."""

    angle_min: float = 0.0
    angle_max: float = 0.0
    angle_increment: float = 0.0
    time_increment: float = 0.0
    scan_time: float = 0.0
    range_min: float = 0.0
    range_max: float = 0.0
    ranges: List[float] = field(default_factory=list)
    intensities: List[float] = field(default_factory=list)


@dataclass
class Imu(Output):
    """sensor_msgs/Imu; covariances as 9-element rows."""

    orientation: Quaternion = (0.0, 0.0, 0.0, 1.0)
    angular_velocity: Vector3 = (0.0, 0.0, 0.0)
    linear_acceleration: Vector3 = (0.0, 0.0, 0.0)
    orientation_covariance: List[float] = field(default_factory=lambda: [0.0] * 9)
    angular_velocity_covariance: List[float] = field(default_factory=lambda: [0.0] * 9)
    linear_acceleration_covariance: List[float] = field(default_factory=lambda: [0.0] * 9)


@dataclass
class Contact:
    """One touching pair (the fields of gazebo_msgs/ContactState that bullet gives)."""

    collision1_name: str
    """``model::link`` of the sensor's side."""
    collision2_name: str
    """``model::link`` of what it touches."""
    positions: List[Vector3] = field(default_factory=list)
    normals: List[Vector3] = field(default_factory=list)
    depths: List[float] = field(default_factory=list)
    total_force: Vector3 = (0.0, 0.0, 0.0)


@dataclass
class Contacts(Output):
    """tf_node/ContactsState (gazebo_msgs/ContactsState's fields; gazebo_msgs is not in Debian)."""

    states: List[Contact] = field(default_factory=list)


def stamped(outputs: Sequence[Output], stamp: float) -> Sequence[Output]:
    """Set every output's stamp (helpers that build outputs before the time is known)."""
    for output in outputs:
        output.stamp = stamp
    return outputs


__all__ = ["Output", "JointStates", "Transform", "Odometry", "Pose", "TrajectoryState", "Image", "CameraInfo", "LaserScan",
           "Imu", "Contact", "Contacts", "stamped", "Optional"]
