#!/usr/bin/env python3
"""Checks of markers.test: what the rviz markers say, against the oscillator, the odometry, the arm's tf."""
import math
import time
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from geometry_msgs.msg import PoseStamped, Twist
from nav_msgs.msg import Odometry
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
from visualization_msgs.msg import Marker, MarkerArray

from tf_node.sim.thesis_ur10 import JOINT_NAMES
from tf_node.studies.vdp.oscillator import distance_to_polyline, field, limit_cycle
from tf_node.testing.waiting import wait_for


def by_ns(array):
    out = {}
    for marker in array.markers:
        out.setdefault(marker.ns, []).append(marker)
    return out


def xyz(points):
    return np.array([[p.x, p.y, p.z] for p in points])


class Markers(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("markers_checks")
        cls.latest = {}
        cls.odom = None
        rospy.Subscriber("/vdp_markers/markers", MarkerArray, lambda m: cls.latest.__setitem__("vdp", m))
        rospy.Subscriber("/arm/reach_markers/markers", MarkerArray, lambda m: cls.latest.__setitem__("reach", m))
        rospy.Subscriber("/husky/odom", Odometry, lambda m: setattr(cls, "odom", m))
        cls.cmd = rospy.Publisher("/husky/cmd_vel", Twist, queue_size=1)
        cls.arm = rospy.Publisher("/arm/arm_controller/command", JointTrajectory, queue_size=1)
        cls.buffer = tf2_ros.Buffer()
        cls.listener = tf2_ros.TransformListener(cls.buffer)

    def fresh(self, key, after=None):
        """The next MarkerArray of ``key`` published after now (or after ``after``)."""
        self.latest.pop(key, None)
        return wait_for(lambda: self.latest.get(key), 10, f"{key} markers")

    def test_vdp_cycle_and_field(self):
        markers = by_ns(self.fresh("vdp"))
        cycle, = markers["vdp/limit_cycle"]
        self.assertEqual((cycle.type, cycle.header.frame_id), (Marker.LINE_STRIP, "odom"))
        points = xyz(cycle.points)
        np.testing.assert_allclose(points[0], points[-1])  # closed
        reference = limit_cycle(1.0)
        self.assertLess(float(distance_to_polyline(points[:, :2], reference).max()), 0.01)
        # it is the whole cycle, not a piece of it: it reaches the cycle's extremes (|x| ~ 2.0, |y| ~ 2.7)
        self.assertAlmostEqual(float(np.abs(points[:, 0]).max()), float(np.abs(reference[:, 0]).max()), delta=0.02)
        self.assertAlmostEqual(float(np.abs(points[:, 1]).max()), float(np.abs(reference[:, 1]).max()), delta=0.02)
        arrows = markers["vdp/field"]
        self.assertEqual(len(arrows), 121)
        for arrow in arrows:
            self.assertEqual((arrow.type, arrow.header.frame_id), (Marker.ARROW, "odom"))
            base, tip = xyz(arrow.points)
            expected = field(base[:2], 1.0)
            direction = (tip - base)[:2]
            if np.linalg.norm(expected) > 1e-9:
                cosine = direction @ expected / (np.linalg.norm(direction) * np.linalg.norm(expected))
                self.assertGreater(cosine, 0.9999, f"arrow at {base[:2]}")
        bases = np.array([xyz(a.points)[0, :2] for a in arrows])
        np.testing.assert_allclose(bases.min(axis=0), [-2.5, -2.5])
        np.testing.assert_allclose(bases.max(axis=0), [2.5, 2.5])

    def test_vdp_path_follows_the_husky(self):
        wait_for(lambda: self.odom, 20, "the Husky's odometry")
        start = self.odom.pose.pose.position
        deadline = time.monotonic() + 4.0
        while time.monotonic() < deadline:  # drive a curve
            command = Twist()
            command.linear.x, command.angular.z = 0.6, 0.5
            self.cmd.publish(command)
            time.sleep(0.05)
        for _ in range(20):
            self.cmd.publish(Twist())
            time.sleep(0.05)
        time.sleep(0.5)
        end = self.odom.pose.pose.position
        driven = math.hypot(end.x - start.x, end.y - start.y)
        self.assertGreater(driven, 0.8, "the Husky moved")
        path, = by_ns(self.fresh("vdp"))["vdp/husky_path"]
        self.assertEqual((path.type, path.header.frame_id), (Marker.LINE_LIST, "odom"))
        points = xyz(path.points)
        self.assertGreater(len(points), 2 * 30)  # 2 cm steps over more than 0.8 m
        self.assertLess(math.hypot(points[-1, 0] - end.x, points[-1, 1] - end.y), 0.03, "ends where the Husky is")
        # each segment is a step of the path, not a jump across the map
        steps = np.linalg.norm(points[1::2] - points[0::2], axis=1)
        self.assertLess(float(steps.max()), 0.3)

    def test_reach_sphere_target_and_ee_path(self):
        sphere = rospy.wait_for_message("/arm/sphere_pose", PoseStamped, 20).pose.position
        # The markers node loads torch and the net's checkpoint before its loop samples the end effector: an arm
        # commanded before its first markers would move unseen.
        self.fresh("reach")
        goal = [0.3, -1.2, 1.4, -1.8, -1.57, 0.0]
        for _ in range(3):  # a subscriber may connect late: the last one counts
            self.arm.publish(JointTrajectory(joint_names=list(JOINT_NAMES), points=[
                JointTrajectoryPoint(positions=goal, time_from_start=rospy.Duration(1.5))]))
            time.sleep(0.3)
        time.sleep(2.5)  # the arm is there
        markers = by_ns(self.fresh("reach"))
        ball, = markers["reach/sphere"]
        self.assertEqual((ball.type, ball.header.frame_id), (Marker.SPHERE, "world"))
        np.testing.assert_allclose([ball.pose.position.x, ball.pose.position.y, ball.pose.position.z],
                                   [sphere.x, sphere.y, sphere.z], atol=1e-6)
        self.assertAlmostEqual(ball.scale.x, 0.08)  # sphere.urdf: radius 0.04
        ee = self.buffer.lookup_transform("world", "arm/ee_link", rospy.Time(0), rospy.Duration(2)).transform
        ee = np.array([ee.translation.x, ee.translation.y, ee.translation.z])
        target, = markers["reach/net_target"]
        target = np.array([target.pose.position.x, target.pose.position.y, target.pose.position.z])
        # the commanded goal's forward kinematics is where the arm now is
        self.assertLess(float(np.linalg.norm(target - ee)), 0.01)
        path, = markers["reach/ee_path"]
        points = xyz(path.points)
        self.assertGreater(len(points), 10, "the end effector's path while it moved")
        self.assertLess(float(np.linalg.norm(points[-1] - ee)), 0.01)
        # the closed-loop net's goal estimate from this view: where it would send the arm in the end, near the
        # sphere it sees (the net reaches within 5 cm in reach_closed_loop.test), not where the arm is
        estimate, = markers["reach/net_goal_estimate"]
        estimate = np.array([estimate.pose.position.x, estimate.pose.position.y, estimate.pose.position.z])
        at = np.array([sphere.x, sphere.y, sphere.z])
        rospy.loginfo(f"markers: goal estimate {np.linalg.norm(estimate - at):.3f} m from the sphere, "
                      f"{np.linalg.norm(estimate - ee):.3f} m from the end effector")
        self.assertLess(float(np.linalg.norm(estimate - at)), 0.15)
        self.assertGreater(float(np.linalg.norm(estimate - ee)), 0.05)


if __name__ == "__main__":
    rostest.rosrun("tf_node", "markers", Markers)
