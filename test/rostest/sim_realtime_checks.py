#!/usr/bin/env python3
"""Checks that the bullet world's real-time mode follows the wall clock under a command flood (issue #14).

A controller that sends ``cmd_vel`` faster than the control period (here 200 Hz against 50 Hz) must not speed
sim time up, and the world must not stand still once the flood stops: the newest command applies at the next
period and /clock advances at the wall-clock rate throughout. Used by sim_realtime.test; run against a world
that is already up (``roslaunch tf_node husky_world.launch``) it measures the same thing:
``rosrun tf_node sim_realtime_checks.py _flood_s:=5 _after_s:=5``.

Times are wall times from time.monotonic (not rospy's clock, which follows /clock under use_sim_time).
"""
import sys
import threading
import time
import unittest

import rospy
import rostest
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock

PKG = "tf_node"
# Wide bands on purpose: the test machines are shared and noisy; the bug this guards against ran sim time
# at about 3.8x the wall clock during a flood and 0x after it.
RATE_BAND = (0.8, 1.2)
ODOM_RATE_HZ = 50.0  # the p3d's rate: every 20 ms control period (config/robots/husky_ground_truth.yaml)


class Recorder:
    """The latest /clock and the number of odometry messages, read together under one lock."""

    def __init__(self):
        self.lock = threading.Lock()
        self.clock = None
        self.odom_count = 0
        rospy.Subscriber("/clock", Clock, self._on_clock, queue_size=100)
        rospy.Subscriber("odom", Odometry, self._on_odom, queue_size=100)

    def _on_clock(self, msg):
        with self.lock:
            self.clock = msg.clock.to_sec()

    def _on_odom(self, _msg):
        with self.lock:
            self.odom_count += 1

    def snapshot(self):
        """(wall time, sim time, odometry count)."""
        with self.lock:
            return time.monotonic(), self.clock, self.odom_count


class Window:
    """What happened between two snapshots: wall seconds, sim seconds, odometry messages."""

    def __init__(self, start, end):
        self.wall = end[0] - start[0]
        self.sim = end[1] - start[1]
        self.odom = end[2] - start[2]
        self.rate = self.sim / self.wall

    def __str__(self):
        return (f"{self.wall:.2f} s wall: /clock +{self.sim:.2f} s (rate {self.rate:.2f}), "
                f"{self.odom} odometry messages ({self.odom / self.wall:.1f}/s)")


class RealtimeChecks(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("sim_realtime_checks")
        cls.flood_hz = float(rospy.get_param("~flood_hz", 200.0))
        cls.flood_s = float(rospy.get_param("~flood_s", 4.0))
        cls.after_s = float(rospy.get_param("~after_s", 3.0))
        cls.recorder = Recorder()
        cls.cmd = rospy.Publisher("cmd_vel", Twist, queue_size=100)
        deadline = time.monotonic() + 20.0
        while time.monotonic() < deadline and (cls.recorder.snapshot()[1] is None
                                               or cls.cmd.get_num_connections() == 0):
            time.sleep(0.05)
        time.sleep(1.0)  # let the world settle after start-up (pybullet loading, first publishes)
        cls.before = cls.recorder.snapshot()
        cls.sent = cls._flood()
        cls.flood_end = cls.recorder.snapshot()
        time.sleep(cls.after_s)
        cls.after_end = cls.recorder.snapshot()
        cls.during = Window(cls.before, cls.flood_end)
        cls.after = Window(cls.flood_end, cls.after_end)
        rospy.loginfo("flood of %d commands (%.0f Hz): %s", cls.sent, cls.sent / cls.during.wall, cls.during)
        rospy.loginfo("after the flood: %s", cls.after)
        sys.stderr.write(f"\n[sim_realtime] flood of {cls.sent} commands ({cls.sent / cls.during.wall:.0f} Hz): "
                         f"{cls.during}\n[sim_realtime] after the flood: {cls.after}\n")

    @classmethod
    def _flood(cls):
        """Publish a slow turn at flood_hz (wall clock) for flood_s; returns the number of messages sent."""
        msg = Twist()
        msg.linear.x, msg.angular.z = 0.2, 0.3
        period = 1.0 / cls.flood_hz
        start = time.monotonic()
        sent = 0
        while time.monotonic() - start < cls.flood_s and not rospy.is_shutdown():
            cls.cmd.publish(msg)
            sent += 1
            # Paced against the start, so a late wake-up is made up for and the mean rate stays flood_hz.
            time.sleep(max(0.0, start + sent * period - time.monotonic()))
        return sent

    def test_1_the_flood_was_a_flood(self):
        # Guards the test itself: several commands per control period, or nothing below would be exercised.
        self.assertIsNotNone(self.before[1], "no /clock from the world")
        self.assertGreater(self.sent / self.during.wall, 2.0 * ODOM_RATE_HZ,
                           f"only {self.sent} commands in {self.during.wall:.2f} s")

    def test_2_sim_time_follows_the_wall_clock_during_the_flood(self):
        self.assertTrue(RATE_BAND[0] <= self.during.rate <= RATE_BAND[1], f"during the flood: {self.during}")

    def test_3_sim_time_follows_the_wall_clock_after_the_flood(self):
        self.assertTrue(RATE_BAND[0] <= self.after.rate <= RATE_BAND[1], f"after the flood: {self.after}")

    def test_4_odometry_at_its_rate_during_and_after(self):
        for name, window in (("during the flood", self.during), ("after the flood", self.after)):
            expected = ODOM_RATE_HZ * window.wall
            self.assertTrue(RATE_BAND[0] * expected <= window.odom <= RATE_BAND[1] * expected,
                            f"{name}: {window} (expected about {expected:.0f})")


if __name__ == "__main__":
    rostest.rosrun(PKG, "sim_realtime_checks", RealtimeChecks, sys.argv)
