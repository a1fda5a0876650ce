#!/usr/bin/env python3
"""fault_world_respawn.test: kill -9 a bullet world; roslaunch starts it again; tf_node's loop resumes within 2 s
of the new world's first message, in real time and in lockstep, and under the RL rule in lockstep."""
import sys
import time
import unittest

import rospy
import rostest
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry

from tf_node.ros import faults


class WorldRespawnChecks(unittest.TestCase):
    def _kill_world_and_time_the_resume(self, ns):
        odom = faults.Watch(f"/{ns}/odom", Odometry)
        commands = faults.Watch(f"/{ns}/cmd_vel", Twist)
        self.assertTrue(commands.wait_count(20, 60.0), f"{ns}: tf_node does not drive the world")
        last_stamp = odom.last.header.stamp.to_sec()
        pid = faults.node_pid(f"/{ns}/bullet_sim")
        faults.kill9(pid)
        killed = time.monotonic()
        new_pid = faults.wait_for_new_pid(f"/{ns}/bullet_sim", pid, 60.0)
        # The new world starts at sim time 0: its first message is the first stamped before the old world's last.
        deadline = time.monotonic() + 30.0
        first = None
        while first is None and time.monotonic() < deadline:
            with odom._lock:
                first = next((t for t, m in zip(odom.times, odom.messages) if t > killed
                              and m.header.stamp.to_sec() < last_stamp), None)
            time.sleep(0.02)
        self.assertIsNotNone(first, f"{ns}: no message from the new world")
        answered = None
        while answered is None and time.monotonic() < first + 10.0:
            answered = commands.first_after(first)
            time.sleep(0.01)
        self.assertIsNotNone(answered, f"{ns}: tf_node never answered the new world")
        count = commands.count
        time.sleep(2.0)
        self.assertGreater(commands.count, count + 20, f"{ns}: the loop did not go on after the restart")
        self.assertNotEqual(new_pid, pid)
        return answered - first

    def test_world_killed_and_respawned_the_loop_resumes(self):
        rospy.init_node("fault_world_respawn_checks")
        for node in ("/tf_node", "/tf_node_ls", "/tf_node_rl"):
            faults.wait_status(node, lambda s: s.phase == "running", 60.0)
        for ns in ("husky", "ls", "rl"):
            resumed = self._kill_world_and_time_the_resume(ns)
            rospy.loginfo("%s: loop resumed %.3f s after the new world's first message", ns, resumed)
            self.assertLess(resumed, 2.0, f"{ns}: tf_node's loop resumed after {resumed:.2f} s")


if __name__ == "__main__":
    rostest.rosrun("tf_node", "fault_world_respawn", WorldRespawnChecks, sys.argv)
