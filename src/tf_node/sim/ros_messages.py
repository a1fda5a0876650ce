"""ROS messages of the generic bullet world: commands in, the world's outputs (tf_node.sim.outputs) out. The
rospy side's one place for conversions, shared by the world node (robot_node.py) and its spawn helpers;
unit-tested with messages built by hand, no master needed.
"""
from __future__ import annotations

import sys
from typing import Any, Tuple

import numpy as np
from geometry_msgs.msg import Pose, PoseStamped, TransformStamped, Twist, Vector3
from nav_msgs.msg import Odometry
from sensor_msgs.msg import CameraInfo, Image, Imu, JointState, LaserScan
from std_msgs.msg import Float64, Float64MultiArray
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from tf_node.msg import ContactState, ContactsState, JointTrajectoryControllerState

from . import outputs as out
from .controllers import TwistCommand
from .robot_world import WORLD_FRAME
from .trajectory import TrajectoryCommand, TrajectoryPoint


def command_from_msg(msg: JointTrajectory) -> TrajectoryCommand:
    """trajectory_msgs/JointTrajectory -> TrajectoryCommand (a zero header stamp means start now)."""
    points = [TrajectoryPoint(list(p.positions), list(p.velocities), list(p.accelerations),
                              p.time_from_start.to_sec()) for p in msg.points]
    start = None if msg.header.stamp.is_zero() else msg.header.stamp.to_sec()
    return TrajectoryCommand(list(msg.joint_names), points, start)


def transform_msg(parent: str, child: str, stamp, position, orientation) -> TransformStamped:
    t = TransformStamped()
    t.header.stamp = stamp
    t.header.frame_id = parent
    t.child_frame_id = child
    t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = position
    (t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z,
     t.transform.rotation.w) = orientation
    return t


def pose_msg(position, orientation) -> Pose:
    pose = Pose()
    pose.position.x, pose.position.y, pose.position.z = position
    pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w = orientation
    return pose


COMMAND_TYPES = {"joint_trajectory": JointTrajectory, "float64_array": Float64MultiArray, "float64": Float64,
                 "twist": Twist}


def command_value(kind: str, msg) -> Any:
    """A command message as the plain value its controller takes (controllers.base.COMMAND_KINDS)."""
    if kind == "joint_trajectory":
        return command_from_msg(msg)
    if kind == "float64_array":
        return list(msg.data)
    if kind == "float64":
        return float(msg.data)
    return TwistCommand((msg.linear.x, msg.linear.y, msg.linear.z), (msg.angular.x, msg.angular.y, msg.angular.z))


def vector_msg(values) -> Vector3:
    return Vector3(*(float(v) for v in values))


def _point(positions, velocities) -> JointTrajectoryPoint:
    return JointTrajectoryPoint(positions=list(positions), velocities=list(velocities))


def to_message(output: out.Output, prefix: str, stamp) -> Tuple[type, Any]:
    """(message type, message) of one output; frame ids get the robot's tf prefix."""
    def frame(name: str) -> str:
        return prefix + name if name and name != WORLD_FRAME else name

    if isinstance(output, out.JointStates):
        msg = JointState(name=output.name, position=output.position, velocity=output.velocity, effort=output.effort)
    elif isinstance(output, out.Odometry):
        msg = Odometry()
        msg.child_frame_id = frame(output.child_frame_id)
        msg.pose.pose = pose_msg(output.position, output.orientation)
        msg.pose.covariance = list(output.pose_covariance)
        msg.twist.twist.linear, msg.twist.twist.angular = vector_msg(output.linear), vector_msg(output.angular)
        msg.twist.covariance = list(output.twist_covariance)
    elif isinstance(output, out.Pose):
        msg = PoseStamped(pose=pose_msg(output.position, output.orientation))
    elif isinstance(output, out.TrajectoryState):
        error_q = np.subtract(output.desired_positions, output.actual_positions)
        error_v = np.subtract(output.desired_velocities, output.actual_velocities)
        msg = JointTrajectoryControllerState(
            joint_names=output.joint_names,
            desired=_point(output.desired_positions, output.desired_velocities),
            actual=_point(output.actual_positions, output.actual_velocities), error=_point(error_q, error_v))
    elif isinstance(output, out.Image):
        pixels = np.ascontiguousarray(output.pixels)
        height, width = pixels.shape[:2]
        if output.encoding == "32FC1":
            pixels = pixels.astype(np.float32, copy=False)
            msg = Image(height=height, width=width, encoding="32FC1", is_bigendian=int(sys.byteorder != "little"),
                        step=4 * width, data=pixels.tobytes())
        else:
            msg = Image(height=height, width=width, encoding=output.encoding, is_bigendian=0,
                        step=pixels.shape[2] * width if pixels.ndim == 3 else width, data=pixels.tobytes())
    elif isinstance(output, out.CameraInfo):
        msg = CameraInfo(height=output.height, width=output.width, distortion_model="plumb_bob", D=[0.0] * 5,
                         K=list(output.K), R=[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0], P=list(output.P))
    elif isinstance(output, out.LaserScan):
        msg = LaserScan(angle_min=output.angle_min, angle_max=output.angle_max,
                        angle_increment=output.angle_increment, time_increment=output.time_increment,
                        scan_time=output.scan_time, range_min=output.range_min, range_max=output.range_max,
                        ranges=list(output.ranges), intensities=list(output.intensities))
    elif isinstance(output, out.Imu):
        msg = Imu()
        msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w = output.orientation
        msg.angular_velocity = vector_msg(output.angular_velocity)
        msg.linear_acceleration = vector_msg(output.linear_acceleration)
        msg.orientation_covariance = list(output.orientation_covariance)
        msg.angular_velocity_covariance = list(output.angular_velocity_covariance)
        msg.linear_acceleration_covariance = list(output.linear_acceleration_covariance)
    elif isinstance(output, out.Contacts):
        msg = ContactsState()
        for contact in output.states:
            state = ContactState(info=f"{contact.collision1_name} touches {contact.collision2_name}",
                                 collision1_name=contact.collision1_name, collision2_name=contact.collision2_name,
                                 contact_positions=[vector_msg(p) for p in contact.positions],
                                 contact_normals=[vector_msg(n) for n in contact.normals], depths=list(contact.depths))
            state.total_wrench.force = vector_msg(contact.total_force)
            msg.states.append(state)
    else:
        raise TypeError(f"no message for {type(output).__name__}")
    msg.header.stamp = stamp
    msg.header.frame_id = frame(output.frame_id)
    return type(msg), msg


__all__ = ["COMMAND_TYPES", "command_from_msg", "command_value", "pose_msg", "to_message", "transform_msg", "vector_msg"]
