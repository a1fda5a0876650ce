#!/usr/bin/env python3
"""fault_fuzz.test: fuzz every topic tf_node and the bullet worlds subscribe to, then check all three work."""
import math
import sys
import time
import unittest

import rospy
import rostest
from nav_msgs.msg import Odometry
from sensor_msgs.msg import Image

from tf_node.ros import faults

NODES = ("/tf_node", "/husky/bullet_sim", "/ur10/bullet_sim")


def finite_odometry(msg):
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    return all(math.isfinite(v) for v in (p.x, p.y, p.z, q.x, q.y, q.z, q.w)) and abs(p.z) < 10.0


class FuzzChecks(unittest.TestCase):
    def test_fuzz_every_subscribed_topic_then_all_still_work(self):
        rospy.init_node("fault_fuzz_checks")
        faults.wait_status("/tf_node", lambda s: s.phase == "running" and s.actor_steps > 20, 60.0)
        pids = {name: faults.node_pid(name) for name in NODES}
        topics = faults.subscriptions(NODES)
        names = [topic for topic, _ in topics]
        for expected in ("/husky/odom", "/husky/cmd_vel", "/ur10/arm_controller/command"):
            self.assertIn(expected, names)
        before = faults.status_of("/tf_node")
        sent = faults.fuzz(topics, rate_hz=400.0)
        rospy.loginfo("fuzzed: %s", sent)
        self.assertTrue(all(count >= (1 if topic == "/clock" else 20) for topic, count in sent.items()), sent)

        # After the fuzz: all three processes are the same ones, and each does its job.
        for name, pid in pids.items():
            self.assertTrue(faults.alive(pid), f"{name} died under the fuzz")
        odom = faults.Watch("/husky/odom", Odometry)
        image = faults.Watch("/ur10/camera/image_raw", Image)
        steps = faults.status_of("/tf_node").actor_steps
        time.sleep(3.0)
        self.assertGreater(odom.count, 50, "odometry stopped")
        self.assertTrue(finite_odometry(odom.last), f"the world's state is broken: {odom.last.pose.pose}")
        self.assertGreaterEqual(image.count, 5, "camera images stopped")
        after = faults.status_of("/tf_node")
        self.assertGreater(after.actor_steps, steps + 50, "tf_node's actor stopped")
        self.assertEqual(after.phase, "running")
        # The fuzzed odometry tf_node could not use was dropped and counted, by reason.
        self.assertGreater(after.samples_rejected, before.samples_rejected, after.rejected_reasons)


if __name__ == "__main__":
    rostest.rosrun("tf_node", "fault_fuzz", FuzzChecks, sys.argv)
