#!/usr/bin/env python3
"""fault_tf_node_respawn.test: kill -9 tf_node; roslaunch starts it again; load_checkpoint: auto resumes from the
newest checkpoint; then a truncated newest checkpoint is skipped, named in the log."""
import os
import sys
import time
import unittest

import rospy
import rostest
import torch
from geometry_msgs.msg import Twist

from tf_node.core import checkpoints
from tf_node.ros import faults

NODE = "/tf_node"


class TfNodeRespawnChecks(unittest.TestCase):
    def _kill(self):
        """kill -9 tf_node; returns (its last status, its learner pids) once its checkpoint writer is gone too."""
        status = faults.status_of(NODE)
        pid = faults.node_pid(NODE)
        faults.kill9(pid)
        killed = time.monotonic()
        while any(faults.alive(p) for p in status.learner_pids) and time.monotonic() - killed < 5.0:
            time.sleep(0.05)
        for learner in status.learner_pids:
            self.assertFalse(faults.alive(learner), f"learner process {learner} outlived its node")
        time.sleep(0.3)  # the writer process goes with it (PR_SET_PDEATHSIG); nothing renames files after this
        return status, pid

    def _respawned(self, old_pid):
        faults.wait_for_new_pid(NODE, old_pid, 60.0)
        status = faults.wait_status(NODE, lambda s: s.phase == "running", 60.0, period=0.02)
        running = time.monotonic()
        return status, running

    def _resumes(self, running):
        answered = None
        while answered is None and time.monotonic() < running + 10.0:
            answered = self.commands.first_after(running)
            time.sleep(0.01)
        self.assertIsNotNone(answered, "the lockstep world and the respawned tf_node wait for each other")
        self.assertLess(answered - running, 2.0)
        count = self.commands.count
        time.sleep(1.5)
        self.assertGreater(self.commands.count, count + 20, "the loop did not go on")
        return answered - running

    def test_respawn_resumes_from_the_newest_valid_checkpoint(self):
        rospy.init_node("fault_tf_node_respawn_checks")
        path = rospy.get_param("~checkpoint_path")
        self.commands = faults.Watch("/husky/cmd_vel", Twist)
        faults.wait_status(NODE, lambda s: s.checkpoints_written >= 2 and s.replay_size >= 100, 90.0)

        before, pid = self._kill()
        newest = checkpoints.newest_first(path)[0]
        saved = torch.load(newest, weights_only=True)
        lost = before.parameter_version - saved["parameter_version"]
        status, running = self._respawned(pid)
        self.assertEqual(status.checkpoint_loaded, newest)
        self.assertGreaterEqual(status.parameter_version, saved["parameter_version"])  # goes on from there
        self.assertGreaterEqual(status.replay_size, len(saved["replay"]["target"]))  # the replay is back
        self.assertGreater(len(saved["replay"]["target"]), 0)
        resumed = self._resumes(running)
        rospy.loginfo("tf_node respawn: loop resumed %.3f s after running; %d parameter versions lost "
                      "(those since the last checkpoint, at most checkpoint_every_s of learning)", resumed, lost)

        # A truncated newest checkpoint: named in the log, and the one before it is used.
        faults.wait_status(NODE, lambda s: s.checkpoints_written >= 2, 30.0)
        _, pid = self._kill()
        files = checkpoints.newest_first(path)
        with open(files[0], "r+b") as stream:
            stream.truncate(os.path.getsize(files[0]) // 2)
        status, running = self._respawned(pid)
        self.assertEqual(status.checkpoint_loaded, files[1])
        # Named in the log (stdout and the node's log file; /rosout may not be connected that early) and in
        # ~status, where the checker can see it.
        self.assertEqual(len(status.checkpoints_skipped), 1, status.checkpoints_skipped)
        self.assertIn(files[0], status.checkpoints_skipped[0])
        self._resumes(running)


if __name__ == "__main__":
    rostest.rosrun("tf_node", "fault_tf_node_respawn", TfNodeRespawnChecks, sys.argv)
