"""Message conversion of the bullet world node (tf_node.sim.ros_messages), with messages built by hand: no master needed."""
import numpy as np
import rospy
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from tf_node.sim.ros_messages import command_from_msg
from tf_node.sim.trajectory import JointState, Trajectory
from tf_node.sim.thesis_ur10 import JOINT_NAMES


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


def test_a_pose_output_is_a_pose_stamped_in_its_frame():
    from geometry_msgs.msg import PoseStamped

    from tf_node.sim.outputs import Pose
    from tf_node.sim.ros_messages import to_message

    msg_type, msg = to_message(Pose(topic="sphere_pose", stamp=1.5, frame_id="world", position=(0.5, 0.4, 0.3),
                                    orientation=(0.0, 0.0, 0.0, 1.0)), "arm/", "stamp")
    assert msg_type is PoseStamped and msg.header.frame_id == "world"  # the world frame takes no robot prefix
    assert (msg.pose.position.x, msg.pose.position.y, msg.pose.position.z) == (0.5, 0.4, 0.3)


def test_sensor_rates_set_world_file_sensors_and_name_the_culprit():
    import pytest

    from tf_node.sim.node_params import apply_sensor_rates
    from tf_node.sim.scene import WorldFile
    from tf_node.typed_config import ConfigError

    scene = WorldFile(sensors=[{"name": "camera", "type": "camera", "updateRate": 10},
                               {"name": "sphere_pose", "type": "pose", "update_rate": 50}])
    apply_sensor_rates(scene, {"camera": 1.0}, "ur10_table.yaml")
    assert scene.sensors[0]["update_rate"] == 1.0 and "updateRate" not in scene.sensors[0]
    assert scene.sensors[1]["update_rate"] == 50
    with pytest.raises(ConfigError, match=r"sensor_rates: no sensor 'kinect' in the world file ur10_table.yaml "
                                          r"\(sensors: camera, sphere_pose\)"):
        apply_sensor_rates(scene, {"kinect": 5.0}, "ur10_table.yaml")
    with pytest.raises(ConfigError, match="sensor_rates: camera: expected a rate >= 0 Hz, got -1"):
        apply_sensor_rates(scene, {"camera": -1}, "ur10_table.yaml")
    with pytest.raises(ConfigError, match="expected a mapping"):
        apply_sensor_rates(scene, [5.0], "ur10_table.yaml")
