"""Message conversion of the bullet node (tf_node.sim.node), with messages built by hand: no master needed."""
import numpy as np
import rospy
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from tf_node.sim.node import command_from_msg
from tf_node.sim.trajectory import JointState, Trajectory
from tf_node.sim.ur10 import JOINT_NAMES


def test_joint_trajectory_message_to_command():
    msg = JointTrajectory(joint_names=list(JOINT_NAMES))
    msg.points = [JointTrajectoryPoint(positions=[0.1] * 6, velocities=[0.0] * 6, time_from_start=rospy.Duration(0.5)),
                  JointTrajectoryPoint(positions=[0.2] * 6, velocities=[0.0] * 6, time_from_start=rospy.Duration(1.5))]
    command = command_from_msg(msg)
    assert command.start_time is None  # zero stamp: start now
    assert [p.time_from_start for p in command.points] == [0.5, 1.5]
    trajectory = Trajectory.build(command, JOINT_NAMES, 3.0, JointState(np.zeros(6), np.zeros(6), np.zeros(6)))
    assert trajectory.order == "cubic" and trajectory.end_time == 4.5
    msg.header.stamp = rospy.Time(10, 500000000)
    assert command_from_msg(msg).start_time == 10.5
