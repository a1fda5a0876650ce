#!/usr/bin/env python3
"""Checks of the UR10 bullet world over ROS (see sim_ur10.test): the rates of joint_states and both camera images
(hztest's checks, measured first, side by side, on the untouched world), camera image and info, a
JointTrajectory reaching its goal, bad trajectories ignored, the sphere moved through set_model_state, tf frames,
reset."""
import sys
import time
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from cv_bridge import CvBridge
from geometry_msgs.msg import Pose, PoseStamped, Twist
from sensor_msgs.msg import CameraInfo, Image, JointState
from std_srvs.srv import Empty
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from tf_node.srv import GetModelState, SetModelConfiguration, SetModelState
from tf_node.testing.topics import RateCheck

PKG = "tf_node"
JOINTS = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint",
          "wrist_3_joint"]
HOME = np.array([0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])


def trajectory(names, points):
    msg = JointTrajectory(joint_names=list(names))
    for positions, t in points:
        msg.points.append(JointTrajectoryPoint(positions=list(positions), time_from_start=rospy.Duration(t)))
    return msg


class Ur10Checks(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("sim_ur10_checks")
        # hztest's parameters as the three hztest elements had them; watched from here on, read by test_0_*
        # (typed: the checks below subscribe to the same topics, and rospy gives them all the first one's type)
        cls.rates = {"joint_states": RateCheck("joint_states", hz=50.0, hzerror=10.0, test_duration=3.0,
                                               wait_time=15.0, data_class=JointState),
                     "image": RateCheck("camera/image_raw", hz=10.0, hzerror=3.0, test_duration=2.0, wait_time=15.0,
                                        data_class=Image),
                     "depth": RateCheck("camera/depth/image_raw", hz=10.0, hzerror=3.0, test_duration=2.0,
                                        wait_time=15.0, data_class=Image)}
        for name in ("reset_world", "get_model_state", "set_model_state", "set_model_configuration"):
            rospy.wait_for_service(name, timeout=20.0)
        cls.reset = rospy.ServiceProxy("reset_world", Empty)
        cls.get_state = rospy.ServiceProxy("get_model_state", GetModelState)
        cls.set_state = rospy.ServiceProxy("set_model_state", SetModelState)
        cls.set_joints = rospy.ServiceProxy("set_model_configuration", SetModelConfiguration)
        cls.cmd = rospy.Publisher("arm_controller/command", JointTrajectory, queue_size=10)
        cls.joints = None
        rospy.Subscriber("joint_states", JointState, cls._on_joints, queue_size=1)
        cls.tf_buffer = tf2_ros.Buffer()
        cls.tf_listener = tf2_ros.TransformListener(cls.tf_buffer)
        deadline = time.monotonic() + 10.0
        while (cls.joints is None or cls.cmd.get_num_connections() == 0) and time.monotonic() < deadline:
            time.sleep(0.05)

    @classmethod
    def _on_joints(cls, msg):
        cls.joints = msg

    def positions(self):
        by_name = dict(zip(self.joints.name, self.joints.position))
        return np.array([by_name[n] for n in JOINTS])

    def test_0_joint_states_hz(self):
        self.assertEqual(self.rates["joint_states"].failure(), "")

    def test_0_image_hz(self):
        self.assertEqual(self.rates["image"].failure(), "")

    def test_0_depth_hz(self):
        self.assertEqual(self.rates["depth"].failure(), "")

    def test_1_image_and_camera_info(self):
        image = rospy.wait_for_message("camera/image_raw", Image, timeout=10.0)
        info = rospy.wait_for_message("camera/camera_info", CameraInfo, timeout=10.0)
        self.assertEqual(image.encoding, "rgb8")
        self.assertEqual((image.height, image.width), (64, 64))
        rgb = CvBridge().imgmsg_to_cv2(image, desired_encoding="rgb8")
        self.assertEqual(rgb.shape, (64, 64, 3))
        self.assertEqual(rgb.dtype, np.uint8)
        self.assertGreater(rgb.std(), 5.0, "the image must show something")
        self.assertEqual((info.height, info.width), (64, 64))
        self.assertEqual(info.header.frame_id, image.header.frame_id)
        self.assertAlmostEqual(info.K[2], 31.5)

    def test_1_depth_image(self):
        depth_msg = rospy.wait_for_message("camera/depth/image_raw", Image, timeout=10.0)
        info = rospy.wait_for_message("camera/depth/camera_info", CameraInfo, timeout=10.0)
        self.assertEqual(depth_msg.encoding, "32FC1")
        self.assertEqual(depth_msg.header.frame_id, info.header.frame_id)
        depth = CvBridge().imgmsg_to_cv2(depth_msg, desired_encoding="32FC1")
        self.assertEqual(depth.shape, (64, 64))
        # metres along the optical axis: the workspace centre lies about 1.4 m from the camera
        self.assertTrue(1.0 < float(depth[32, 32]) < 1.8, f"depth at the image centre {depth[32, 32]} m")

    def test_2_trajectory_reaches_goal(self):
        self.reset()
        rospy.sleep(0.2)
        goal = HOME + np.array([0.4, 0.3, -0.4, 0.3, 0.4, 0.5])
        middle = 0.5 * (HOME + goal)
        self.cmd.publish(trajectory(JOINTS, [(middle, 1.0), (goal, 2.0)]))
        rospy.sleep(3.0)
        error = np.abs(self.positions() - goal).max()
        self.assertLess(error, 0.01, f"goal error {error} rad")

    def test_3_bad_trajectories_are_ignored(self):
        rospy.sleep(0.2)
        before, stamp = self.positions(), self.joints.header.stamp
        bad = [
            trajectory(JOINTS[:5] + ["gripper_joint"], [(HOME, 1.0)]),   # unknown joint
            trajectory(JOINTS[:5], [(HOME[:5], 1.0)]),                     # missing joint
            trajectory(JOINTS, [(HOME, 2.0), (HOME, 1.0)]),                # time goes backwards
            trajectory(JOINTS, [([float("nan")] * 6, 1.0)]),               # NaN
        ]
        for msg in bad:
            self.cmd.publish(msg)
        rospy.sleep(1.0)
        self.assertGreater(self.joints.header.stamp, stamp, "simulation must keep running")
        self.assertLess(np.abs(self.positions() - before).max(), 0.01)

    def test_4_sphere_moves_and_reset_restores_start(self):
        start = self.get_state("sphere", "world")
        self.assertTrue(start.success, start.status_message)
        pose = Pose()
        pose.position.x, pose.position.y, pose.position.z, pose.orientation.w = 0.55, 0.35, 0.3, 1.0
        self.assertTrue(self.set_state("sphere", pose, Twist(), "world").success)
        moved = self.get_state("sphere", "world").pose.position
        self.assertAlmostEqual(moved.x, 0.55, places=5)
        self.assertAlmostEqual(moved.y, 0.35, places=5)
        rospy.sleep(0.2)
        topic = rospy.wait_for_message("sphere_pose", PoseStamped, timeout=5.0)
        self.assertAlmostEqual(topic.pose.position.y, 0.35, places=5)
        tf = self.tf_buffer.lookup_transform("world", "sphere", rospy.Time(0), rospy.Duration(2.0))
        self.assertAlmostEqual(tf.transform.translation.z, 0.3, places=4)
        bad = self.get_state("cube", "world")
        self.assertFalse(bad.success)
        self.assertIn("cube", bad.status_message)
        self.reset()
        rospy.sleep(0.3)
        back = self.get_state("sphere", "world").pose.position
        self.assertAlmostEqual(back.y, start.pose.position.y, places=5)
        self.assertLess(np.abs(self.positions() - HOME).max(), 0.01)

    def test_5_tf_frames(self):
        for parent, child in (("world", "base_link"), ("base_link", "ee_link"), ("base_link", "tool0"),
                              ("world", "camera_optical_frame")):
            tf = self.tf_buffer.lookup_transform(parent, child, rospy.Time(0), rospy.Duration(3.0))
            self.assertIsNotNone(tf)


    def test_6_set_model_configuration_teleports_the_arm(self):
        self.reset()
        goal = HOME + np.array([0.3, -0.2, 0.25, 0.0, 0.1, -0.4])
        self.cmd.publish(trajectory(JOINTS, [(HOME - 0.3, 2.0)]))  # a running trajectory, cancelled below
        rospy.sleep(0.2)
        reply = self.set_joints("ur10", JOINTS, list(goal))
        self.assertTrue(reply.success, reply.status_message)
        rospy.sleep(0.5)
        self.assertLess(np.abs(self.positions() - goal).max(), 0.01, "the arm holds the teleported pose")
        for model, names, values, culprit in (("ur10", ["gripper_joint"], [0.0], "gripper_joint"),
                                              ("sphere", JOINTS, list(goal), "sphere"),
                                              ("ur10", JOINTS[:2], [0.0], "2 joint names but 1 positions")):
            bad = self.set_joints(model, names, values)
            self.assertFalse(bad.success)
            self.assertIn(culprit, bad.status_message)
        self.reset()


if __name__ == "__main__":
    rostest.rosrun(PKG, "sim_ur10_checks", Ur10Checks, sys.argv)
