#!/usr/bin/env python3
"""fault_learner_kill.test: kill -9 the learner process; restarted within 2 s, actors never stop; 5 deaths
within a minute leave it stopped."""
import sys
import time
import unittest

import rospy
import rostest

from tf_node.ros import faults

NODE = "/tf_node"


class LearnerKillChecks(unittest.TestCase):
    def _kill_and_watch(self, restarts_before):
        """Kill the learner; poll until the pool counts the restart or gives up. Returns (seconds to the restart
        or to giving up, actor step counts seen meanwhile, last status)."""
        status = faults.status_of(NODE)
        pid = status.learner_pids[0]
        faults.kill9(pid)
        killed = time.monotonic()
        steps = []
        while time.monotonic() - killed < 10.0:
            status = faults.status_of(NODE)
            steps.append(status.actor_steps)
            if status.learner_restarts[0] > restarts_before or list(status.learners_stopped):
                break
            time.sleep(0.05)
        return time.monotonic() - killed, steps, status, pid

    def test_killed_learner_restarts_and_one_dying_too_often_stays_stopped(self):
        rospy.init_node("fault_learner_kill_checks")
        status = faults.wait_status(NODE, lambda s: s.learner_updates > 100 and s.checkpoints_written >= 1, 60.0)
        updates = status.learner_updates
        seconds, steps, status, pid = self._kill_and_watch(0)
        self.assertEqual(list(status.learner_restarts), [1])
        self.assertLess(seconds, 2.0, "learner not restarted within 2 s")
        self.assertFalse(faults.alive(pid))
        self.assertNotEqual(status.learner_pids[0], pid)
        # The actor never stopped: its step count rose between the kill and the restart (and stays ahead).
        faults.wait_status(NODE, lambda s: s.actor_steps > steps[0] + 20, 2.0)
        # Learning goes on, from the checkpoint's optimizer and the current parameters.
        after = faults.wait_status(NODE, lambda s: s.learner_updates > updates + 50, 5.0)
        self.assertGreaterEqual(after.parameter_version, status.parameter_version)

        # Four more deaths within the minute: the fifth leaves it stopped, reported, not restarted in a loop.
        for restarts in range(1, 5):
            seconds, steps, status, _ = self._kill_and_watch(restarts)
        self.assertEqual(list(status.learners_stopped), [0], status)
        self.assertEqual(list(status.learner_restarts), [4])
        time.sleep(1.0)
        later = faults.status_of(NODE)
        self.assertEqual(list(later.learner_restarts), [4])
        self.assertGreater(later.actor_steps, status.actor_steps + 20, "the actor stopped with the learner")


if __name__ == "__main__":
    rostest.rosrun("tf_node", "fault_learner_kill", LearnerKillChecks, sys.argv)
