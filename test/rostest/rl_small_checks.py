#!/usr/bin/env python3
"""Checks of rl_small.test: TD3 over ROS learns the UR10 reach task within a bounded number of steps.

Untrained, the held-out success rate is near 0 (a random arm rarely comes within 5 cm); the bar is that an
evaluation by MAX_ENV_STEPS environment steps reaches SUCCESS_BAR, and that episodes, resets through the
world's services and the status counters all flow over ROS."""
import threading
import time
import unittest

import rospy
import rostest

from tf_node.msg import Episode, Evaluation
from tf_node.srv import GetStatus
from web_views import check_rl_plots

MAX_ENV_STEPS = 6000
SUCCESS_BAR = 0.6


class RlSmall(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("rl_small_checks")

    def test_learns_to_reach_within_bounded_steps(self):
        lock, evaluations, episodes = threading.Lock(), [], []

        def keep(into):
            def callback(msg):
                with lock:
                    into.append(msg)
            return callback

        rospy.Subscriber("/tf_node/evaluation", Evaluation, keep(evaluations), queue_size=100)
        rospy.Subscriber("/tf_node/episodes", Episode, keep(episodes), queue_size=1000)
        deadline = time.monotonic() + 270
        best = None
        while time.monotonic() < deadline and not rospy.is_shutdown():
            with lock:
                done = [e for e in evaluations if e.env_steps <= MAX_ENV_STEPS]
                late = [e for e in evaluations if e.env_steps > MAX_ENV_STEPS]
            if done:
                best = max(done, key=lambda e: e.success_rate)
                if best.success_rate >= SUCCESS_BAR:
                    break
            if late:
                break
            time.sleep(0.5)
        with lock:
            seen = [(e.env_steps, round(e.success_rate, 2)) for e in evaluations]
            training = [e for e in episodes if not e.evaluation]
        print(f"[rl_small] evaluations (env steps, success): {seen}")
        self.assertIsNotNone(best, f"no evaluation within {MAX_ENV_STEPS} env steps (seen: {seen})")
        self.assertGreaterEqual(best.success_rate, SUCCESS_BAR, f"evaluations (env steps, success): {seen}")
        self.assertGreater(len(training), 20)
        self.assertTrue(all(e.steps <= 50 for e in training))  # episodes.max_steps, the time limit
        rospy.wait_for_service("/tf_node/get_status", 10)
        status = rospy.ServiceProxy("/tf_node/get_status", GetStatus)().status
        self.assertGreater(status.learner_updates, 1000)
        self.assertEqual(status.samples_rejected, 0, status.rejected_reasons)

    def test_the_web_page_plots_the_evaluations(self):  # after the one above (unittest sorts by name)
        check_rl_plots(self)


if __name__ == "__main__":
    rostest.rosrun("tf_node", "rl_small", RlSmall)
