#!/usr/bin/env python3
"""Checks of the reaching closed loop over ROS (see reach_closed_loop.test): the sphere is put at three fixed
points of the workspace cuboid (set_model_state) one after the other, the arm starting wherever the previous
reach left it; tf_node's TFs turn camera images + joint states into one-point JointTrajectories, and the
end effector (world -> ee_link over tf2) must come within 5 cm of the sphere within 12 s for at least two of
the three (the ROS-free evaluation of the same net: 98 % of held-out spheres, docs/reach.md). Two more tests
run the first episodes of the ROS evaluation (tf_node.studies.reach.ros_eval): three static spheres, and two
moving ones; the last opens the web page's camera panel in headless chromium (web_views.py)."""
import sys
import time
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from geometry_msgs.msg import Pose, Twist
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from tf_node.srv import SetModelState
from web_views import check_camera

PKG = "tf_node"
SPHERES = ((0.6, 0.25, 0.45), (0.8, -0.2, 0.35), (0.7, 0.1, 0.6))
TOLERANCE_M, TIMEOUT_S = 0.05, 12.0


class ReachClosedLoopChecks(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("reach_closed_loop_checks")
        rospy.wait_for_service("set_model_state", timeout=20.0)
        cls.set_state = rospy.ServiceProxy("set_model_state", SetModelState)
        cls.tf_buffer = tf2_ros.Buffer()
        cls.tf_listener = tf2_ros.TransformListener(cls.tf_buffer)
        cls.commands = 0
        rospy.Subscriber("arm_controller/command", JointTrajectory, cls._on_command, queue_size=10)
        rospy.wait_for_message("joint_states", JointState, timeout=20.0)

    @classmethod
    def _on_command(cls, msg):
        cls.commands += 1

    def ee(self):
        t = self.tf_buffer.lookup_transform("world", "ee_link", rospy.Time(0), rospy.Duration(2.0)).transform
        return np.array([t.translation.x, t.translation.y, t.translation.z])

    def reach(self, xyz):
        pose = Pose()
        pose.position.x, pose.position.y, pose.position.z = xyz
        pose.orientation.w = 1.0
        self.assertTrue(self.set_state("sphere", pose, Twist(), "world").success)
        start, closest = time.monotonic(), float("inf")
        while time.monotonic() - start < TIMEOUT_S and not rospy.is_shutdown():
            closest = min(closest, float(np.linalg.norm(self.ee() - np.asarray(xyz))))
            if closest < TOLERANCE_M:
                break
            time.sleep(0.05)
        return closest, time.monotonic() - start

    def test_reaches_spheres(self):
        deadline = time.monotonic() + 20.0
        while self.commands == 0 and time.monotonic() < deadline:  # tf_node is up and acting
            time.sleep(0.1)
        self.assertGreater(self.commands, 0, "tf_node sent no arm_controller/command")
        results = [self.reach(xyz) for xyz in SPHERES]
        for xyz, (closest, seconds) in zip(SPHERES, results):
            rospy.loginfo(f"sphere {xyz}: closest {100 * closest:.1f} cm after {seconds:.1f} s")
            print(f"reach_closed_loop: sphere {xyz}: closest {100 * closest:.1f} cm, {seconds:.1f} s wall")
        hits = sum(closest < TOLERANCE_M for closest, _ in results)
        self.assertGreaterEqual(hits, 2, f"reached {hits}/3 spheres: {[(round(100 * c, 1)) for c, _ in results]} cm")

    def test_the_ros_evaluation_runs_episodes(self):
        # The evaluator of `roslaunch tf_node reach_eval_ros.launch` (its first 3 held-out episodes): it teleports
        # arm and sphere, tf_node drives the arm, tf2 gives the end effector.
        from tf_node.studies.reach.ros_eval import run

        summary = run(3, 100, TIMEOUT_S, TOLERANCE_M, "")
        print(f"reach_closed_loop: ROS evaluation, 3 episodes: {summary['success_rate']:.0%}, closest "
              f"{[round(r['closest_cm'], 1) for r in summary['episode_results']]} cm")
        self.assertEqual(len(summary["episode_results"]), 3)
        self.assertGreaterEqual(summary["success_rate"], 2 / 3, summary["episode_results"])

    def test_the_ros_evaluation_moves_the_sphere(self):
        # The first 2 moving-sphere episodes (seed 200, as make reach): the evaluator moves the sphere at 20 Hz
        # through set_model_state while tf_node chases it from the camera images.
        from tf_node.studies.reach.ros_eval import run

        summary = run(2, 200, TIMEOUT_S, TOLERANCE_M, "", moving=True)
        print(f"reach_closed_loop: ROS evaluation, 2 moving-sphere episodes: {summary['success_rate']:.0%}, closest "
              f"{[round(r['closest_cm'], 1) for r in summary['episode_results']]} cm")
        self.assertTrue(summary["moving"])
        self.assertEqual(len(summary["episode_results"]), 2)
        self.assertGreaterEqual(summary["success_rate"], 1 / 2, summary["episode_results"])

    def test_the_web_page_shows_the_camera(self):  # last (unittest sorts by name): the world and node are up
        check_camera(self)


if __name__ == "__main__":
    rostest.rosrun(PKG, "reach_closed_loop_checks", ReachClosedLoopChecks, sys.argv)
