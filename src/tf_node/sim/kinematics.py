"""Forward kinematics of a URDF chain from joint positions, in numpy, without a physics client. ROS-free.

    chain = KinematicChain(load_description("franka_panda/panda.urdf"), "panda_link0", "panda_grasptarget")
    chain.joints                                  # the movable joints on the way, root to tip
    T = chain.forward([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])   # 4x4, tip in the root frame

What a task needs for its observation (an end effector's position from ``joint_states``) the way
robot_state_publisher computes it, so one task module serves a TF over ROS and a gymnasium env alike, for any
robot: the URDF's joint origins and axes, revolute and continuous joints rotating about the axis, prismatic
ones sliding along it, fixed ones only offsetting. A unit test checks it against pybullet's link poses.
"""
from __future__ import annotations

from typing import List, Sequence

import numpy as np

from .description import DescriptionError, RobotDescription


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """URDF's fixed-axis roll, pitch, yaw: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def axis_rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues' rotation about a unit axis."""
    x, y, z = axis
    c, s = np.cos(angle), np.sin(angle)
    C = 1.0 - c
    return np.array([[c + x * x * C, x * y * C - z * s, x * z * C + y * s],
                     [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
                     [z * x * C - y * s, z * y * C + x * s, c + z * z * C]])


class KinematicChain:
    """The joints from ``root`` down to ``tip`` (a URDF's tree walked up from the tip)."""

    def __init__(self, description: RobotDescription, root: str, tip: str):
        by_child = {joint.child: joint for joint in description.joints.values()}
        for link in (root, tip):
            if link not in description.links:
                raise DescriptionError(f"{description.source}: no link {link!r} for a kinematic chain")
        path = []
        link = tip
        while link != root:
            joint = by_child.get(link)
            if joint is None:
                raise DescriptionError(f"{description.source}: link {tip!r} is not below {root!r}")
            path.append(joint)
            link = joint.parent
        self.path = list(reversed(path))
        self.joints: List[str] = [j.name for j in self.path if j.movable]
        """The movable joints of the chain, root to tip: ``forward``'s positions in this order."""
        self._origins = []
        for joint in self.path:
            T = np.eye(4)
            T[:3, :3] = rpy_matrix(*joint.origin_rpy)
            T[:3, 3] = joint.origin_xyz
            axis = np.asarray(joint.axis, dtype=np.float64)
            self._origins.append((T, axis / np.linalg.norm(axis), joint.type))

    def forward(self, positions: Sequence[float]) -> np.ndarray:
        """4x4 pose of the tip link's frame in the root link's frame for the chain's joint positions."""
        if len(positions) != len(self.joints):
            raise ValueError(f"expected {len(self.joints)} joint positions ({self.joints}), got {len(positions)}")
        T = np.eye(4)
        values = iter(positions)
        for origin, axis, kind in self._origins:
            T = T @ origin
            if kind in ("revolute", "continuous"):
                motion = np.eye(4)
                motion[:3, :3] = axis_rotation(axis, float(next(values)))
                T = T @ motion
            elif kind == "prismatic":
                motion = np.eye(4)
                motion[:3, 3] = axis * float(next(values))
                T = T @ motion
        return T

    def position(self, positions: Sequence[float]) -> np.ndarray:
        """The tip's position in the root frame."""
        return self.forward(positions)[:3, 3].copy()
