#!/usr/bin/env python3
"""Checks of the Husky bullet world over ROS (see sim_husky.test): the rates of odom and joint_states (hztest's
checks, measured first, side by side, on the untouched world), driving, bad input, services, pause and step,
reset, and two lockstep worlds with the same seed giving identical states."""
import math
import sys
import threading
import time
import unittest

import rospy
import rostest
from geometry_msgs.msg import Pose, Twist
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState
from std_srvs.srv import Empty

from tf_node.srv import DeleteModel, GetModelState, SetModelState, SpawnModel, StepWorld
from tf_node.testing.topics import RateCheck

PKG = "tf_node"


def yaw_of(q):
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def twist(linear, angular):
    msg = Twist()
    msg.linear.x, msg.angular.z = linear, angular
    return msg


class HuskyChecks(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("sim_husky_checks")
        # hztest's parameters as the two hztest elements had them; watched from here on, read by test_0_*
        # (typed: odom is subscribed to below too, and rospy gives every subscriber the first one's type)
        cls.rates = {"odom": RateCheck("odom", hz=50.0, hzerror=10.0, test_duration=3.0, wait_time=15.0,
                                       data_class=Odometry),
                     "joint_states": RateCheck("joint_states", hz=50.0, hzerror=10.0, test_duration=2.0,
                                               wait_time=15.0, data_class=JointState)}
        for name in ("reset_world", "pause_physics", "unpause_physics", "get_model_state", "set_model_state",
                     "spawn_model", "delete_model", "step_world"):
            rospy.wait_for_service(name, timeout=20.0)
        cls.reset = rospy.ServiceProxy("reset_world", Empty)
        cls.pause = rospy.ServiceProxy("pause_physics", Empty)
        cls.unpause = rospy.ServiceProxy("unpause_physics", Empty)
        cls.get_state = rospy.ServiceProxy("get_model_state", GetModelState)
        cls.set_state = rospy.ServiceProxy("set_model_state", SetModelState)
        cls.spawn = rospy.ServiceProxy("spawn_model", SpawnModel)
        cls.delete = rospy.ServiceProxy("delete_model", DeleteModel)
        cls.step = rospy.ServiceProxy("step_world", StepWorld)
        cls.cmd = rospy.Publisher("cmd_vel", Twist, queue_size=10)
        cls.odom = None
        rospy.Subscriber("odom", Odometry, cls._on_odom, queue_size=1)
        deadline = time.monotonic() + 10.0
        while (cls.odom is None or cls.cmd.get_num_connections() == 0) and time.monotonic() < deadline:
            time.sleep(0.05)

    @classmethod
    def _on_odom(cls, msg):
        cls.odom = msg

    def drive(self, linear, angular, sim_seconds):
        """Publish a Twist at 20 Hz (sim time) for sim_seconds."""
        end = rospy.get_time() + sim_seconds
        while rospy.get_time() < end and not rospy.is_shutdown():
            self.cmd.publish(twist(linear, angular))
            rospy.sleep(0.05)

    def pose(self):
        p = self.odom.pose.pose
        return p.position.x, p.position.y, yaw_of(p.orientation)

    def test_0_odom_hz(self):
        self.assertEqual(self.rates["odom"].failure(), "")

    def test_0_joint_states_hz(self):
        self.assertEqual(self.rates["joint_states"].failure(), "")

    def test_1_odom_frames_and_sim_time(self):
        self.assertIsNotNone(self.odom)
        self.assertEqual(self.odom.header.frame_id, "odom")
        # the URDF's root (base_link's x, y, yaw), as robot_state_publisher's tree hangs from it
        self.assertEqual(self.odom.child_frame_id, "base_footprint")
        self.assertGreater(self.odom.header.stamp.to_sec(), 0.0)

    def test_2_twist_moves_forward_and_turns_left(self):
        self.reset()
        rospy.sleep(0.2)
        self.drive(0.5, 0.0, 2.0)
        x, y, yaw = self.pose()
        self.assertGreater(x, 0.6, f"forward: x={x}")
        self.assertLess(abs(y), 0.1)
        self.assertLess(abs(yaw), 0.1)
        self.drive(0.0, 1.0, 1.5)
        self.assertGreater(self.pose()[2] - yaw, 0.3, "positive angular.z must turn left (yaw grows)")
        self.drive(0.0, 0.0, 0.3)

    def test_3_nan_twist_is_ignored_and_sim_keeps_running(self):
        self.drive(0.0, 0.0, 0.5)
        before, stamp = self.pose(), self.odom.header.stamp
        for bad in (twist(float("nan"), 0.0), twist(0.0, float("inf"))):
            self.cmd.publish(bad)
        rospy.sleep(0.5)
        after = self.pose()
        self.assertGreater(self.odom.header.stamp, stamp, "simulation must keep running")
        self.assertLess(math.hypot(after[0] - before[0], after[1] - before[1]), 0.05)

    def test_4_model_services(self):
        ok = self.get_state("husky", "world")
        self.assertTrue(ok.success, ok.status_message)
        bad = self.get_state("boat", "")
        self.assertFalse(bad.success)
        self.assertIn("boat", bad.status_message)
        self.assertFalse(self.set_state("boat", Pose(), Twist(), "world").success)
        self.assertFalse(self.delete("boat").success)
        # (delete_model of the Husky itself succeeds, as in Gazebo: the generic world's robots can leave;
        # robot_world.test checks that; here it would end the file's other checks)
        pose = Pose()
        pose.position.x, pose.position.z, pose.orientation.w = 3.0, 0.5, 1.0
        spawned = self.spawn("crate", "", "cube_small.urdf", pose, False)
        self.assertTrue(spawned.success, spawned.status_message)
        self.assertFalse(self.spawn("crate", "", "cube_small.urdf", pose, False).success)  # exists
        self.assertTrue(self.get_state("crate", "").success)
        self.assertTrue(self.delete("crate").success)
        pose.position.x, pose.position.y = 1.0, -1.0
        self.assertTrue(self.set_state("husky", pose, Twist(), "").success)
        self.assertAlmostEqual(self.get_state("husky", "").pose.position.y, -1.0, places=3)

    def test_5_pause_step_unpause(self):
        self.pause()
        time.sleep(0.2)
        t0 = self.odom.header.stamp.to_sec()
        time.sleep(0.3)
        self.assertEqual(self.odom.header.stamp.to_sec(), t0, "paused: time must not advance")
        res = self.step(10)
        self.assertTrue(res.success)
        self.assertAlmostEqual(res.sim_time - t0, 10 * 0.004, places=6)
        self.unpause()
        time.sleep(0.3)
        self.assertGreater(self.odom.header.stamp.to_sec(), res.sim_time)

    def test_6_reset_restores_start(self):
        self.drive(0.5, 0.3, 0.5)
        self.reset()
        rospy.sleep(0.2)
        x, y, yaw = self.pose()
        self.assertLess(math.hypot(x, y), 0.02)
        self.assertLess(abs(yaw), 0.02)

    def test_7_two_lockstep_runs_are_identical(self):
        commands = [(0.8 * math.sin(0.1 * k), 1.5 * math.cos(0.07 * k)) for k in range(60)]
        runs = {}
        for ns in ("ls0", "ls1"):
            runs[ns] = LockstepRun(ns, commands)
        for run in runs.values():
            run.start()
        for run in runs.values():
            self.assertTrue(run.done.wait(20.0), f"{run.ns}: lockstep run did not finish ({len(run.states)} states)")
        a, b = runs["ls0"].states, runs["ls1"].states
        self.assertEqual(len(a), len(commands) + 1)
        self.assertEqual(a, b, "same seed and commands must give bit-identical states")
        self.assertGreater(abs(a[-1][0]) + abs(a[-1][1]), 0.1, "the robots must have moved")
        stamps = [s[-1] for s in a]
        self.assertAlmostEqual(stamps[-1] - stamps[0], len(commands) * 0.02, places=6)


class LockstepRun:
    """Answer every observation of a lockstep world with the next command; record the states.

    The run starts at the observation of its ``step_world(1)``, known by the stamp the service returns. Until
    then a world nobody has answered repeats its first observation every ``lockstep_timeout``: such a repeat
    arriving after the run armed would be answered as if it were the step's, and shift one run's commands by a
    step against the other's. Observations before the step's stamp, and repeats of an answered one, are not
    answered."""

    def __init__(self, ns, commands):
        self.ns, self.commands, self.states = ns, commands, []
        self.done = threading.Event()
        self.lock = threading.Lock()
        self.first_stamp = None
        self.early = []
        self.pub = rospy.Publisher(f"/{ns}/cmd_vel", Twist, queue_size=10)
        self.sub = rospy.Subscriber(f"/{ns}/odom", Odometry, self.on_odom, queue_size=10)
        self.step = rospy.ServiceProxy(f"/{ns}/step_world", StepWorld)

    def start(self):
        rospy.wait_for_service(f"/{self.ns}/step_world", timeout=10.0)
        deadline = time.monotonic() + 10.0
        while (self.pub.get_num_connections() == 0 or self.sub.get_num_connections() == 0) \
                and time.monotonic() < deadline:
            time.sleep(0.05)
        with self.lock:
            self.early = []  # armed: observations from now on may be the step's
        stamp = self.step(1).sim_time  # publishes an observation now that we listen (same for both worlds)
        with self.lock:
            self.first_stamp = stamp
            early, self.early = self.early, None
            for msg in early:
                self._take(msg)

    def on_odom(self, msg):
        with self.lock:
            if self.early is not None:  # the step's stamp is not known yet: kept until it is
                self.early.append(msg)
                return
            self._take(msg)

    def _take(self, msg):  # with the lock held
        stamp = msg.header.stamp.to_sec()
        if self.done.is_set() or stamp < self.first_stamp - 1e-9 or (self.states and stamp <= self.states[-1][-1]):
            return
        p, o, v = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist
        self.states.append((p.x, p.y, p.z, o.x, o.y, o.z, o.w, v.linear.x, v.angular.z, stamp))
        k = len(self.states) - 1
        if k < len(self.commands):
            self.pub.publish(twist(*self.commands[k]))
        else:
            self.done.set()


if __name__ == "__main__":
    rostest.rosrun(PKG, "sim_husky_checks", HuskyChecks, sys.argv)
