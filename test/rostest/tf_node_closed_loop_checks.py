#!/usr/bin/env python3
"""Checks of tf_node_closed_loop.test: the node learning the demo loop, driven over real ROS topics."""
import os
import threading
import time
import unittest

import rospy
import rostest
from geometry_msgs.msg import Vector3Stamped
from std_msgs.msg import Float32

from tf_node.msg import NodeStatus, TFError
from tf_node.srv import Checkpoint, GetStatus
from tf_node.testing.waiting import wait_for

TF_FILE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "closed_loop_echo.py")
BROKEN_LINE = 11


class ClosedLoop(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("tf_node_closed_loop_checks")
        cls.lock = threading.Lock()
        cls.states, cls.actions, cls.echoes, cls.statuses, cls.errors, cls.action_errors = {}, {}, {}, [], [], []
        rospy.Subscriber("/demo/state", Vector3Stamped, cls._keyed(cls.states), queue_size=100)
        rospy.Subscriber("/demo/action", Vector3Stamped, cls._keyed(cls.actions), queue_size=100)
        rospy.Subscriber("/demo/action_echo", Vector3Stamped, cls._keyed(cls.echoes), queue_size=100)
        rospy.Subscriber("/tf_node/status", NodeStatus, cls._append(cls.statuses), queue_size=100)
        rospy.Subscriber("/tf_node/tf_errors", TFError, cls._append(cls.errors), queue_size=100)
        rospy.Subscriber("/demo/action_error", Float32, cls._append(cls.action_errors), queue_size=1000)
        rospy.wait_for_service("/tf_node/get_status", timeout=90)
        cls.get_status = rospy.ServiceProxy("/tf_node/get_status", GetStatus)
        with open(TF_FILE) as stream:
            cls.original = stream.read()

    @classmethod
    def _keyed(cls, store):
        def callback(msg):
            with cls.lock:
                store[msg.header.stamp.to_nsec()] = msg
        return callback

    @classmethod
    def _append(cls, store):
        def callback(msg):
            with cls.lock:
                store.append(msg)
        return callback

    def test_1_actions_learning_and_loss(self):
        wait_for(lambda: self.get_status().status.learner_updates > 2000, 90, "2,000 learner updates")
        time.sleep(1.0)
        with self.lock:
            states, actions = dict(self.states), dict(self.actions)
            statuses, errors = list(self.statuses), [m.data for m in self.action_errors]
        # Every state the world published once the node was up (but the last few in flight) got its action,
        # matched by stamp.
        first_answer = min(actions)
        stamps = [stamp for stamp in sorted(states) if stamp >= first_answer][:-5]
        answered = sum(1 for stamp in stamps if stamp in actions)
        self.assertGreater(len(stamps), 500)
        self.assertGreaterEqual(answered / len(stamps), 0.95, f"{answered} of {len(stamps)} states answered")
        # No learner update before the replay memory held min_size (300) samples, and learning did start.
        before = [s for s in statuses if s.replay_size < 300]
        self.assertTrue(before, "no status seen before min_size was reached")
        self.assertTrue(all(s.learner_updates == 0 for s in before),
                        [(s.replay_size, s.learner_updates) for s in before if s.learner_updates])
        self.assertGreater(statuses[-1].learner_updates, 0)
        # The action error the world measures falls by an order of magnitude.
        first, last = errors[:100], errors[-100:]
        self.assertGreater(sum(first) / len(first), 10 * sum(last) / len(last))

    def test_2_checkpoint_save_and_load(self):
        save = rospy.ServiceProxy("/tf_node/save_checkpoint", Checkpoint)
        load = rospy.ServiceProxy("/tf_node/load_checkpoint", Checkpoint)
        path = "/tmp/tf_node_rostest_%d.pt" % os.getpid()
        saved = save(path)
        self.assertTrue(saved.success, saved.message)
        self.assertTrue(os.path.isfile(path))
        wait_for(lambda: self.get_status().status.parameter_version > saved.parameter_version + 50, 30,
                 "learning to go on after the save")
        loaded = load(path)
        self.assertTrue(loaded.success, loaded.message)
        # The node went back to the saved parameters: the version the load restored is the saved one.
        self.assertEqual(loaded.parameter_version, saved.parameter_version)
        missing = load("/tmp/does-not-exist.pt")
        self.assertFalse(missing.success)
        self.assertIn("does-not-exist", missing.message)
        steps = self.get_status().status.actor_steps
        wait_for(lambda: self.get_status().status.actor_steps > steps + 100, 10, "the actor to go on after load")
        os.unlink(path)

    def test_3_broken_edit_keeps_old_version(self):
        lines = self.original.splitlines(keepends=True)
        self.assertIn("reply = ", lines[BROKEN_LINE - 1])
        broken = "".join(lines[:BROKEN_LINE - 1]) + "    reply = +* 1\n" + "".join(lines[BROKEN_LINE:])
        try:
            with open(TF_FILE, "w") as stream:
                stream.write(broken)
            wait_for(lambda: any(e.kind == "compile" for e in list(self.errors)), 20, "a compile error on ~tf_errors")
            error = [e for e in list(self.errors) if e.kind == "compile"][-1]
            self.assertEqual(os.path.basename(error.file), "closed_loop_echo.py")
            self.assertEqual(error.line, BROKEN_LINE)
            # The last good version of echo_action keeps publishing while the file on disk is broken.
            echoed = len(self.echoes)
            wait_for(lambda: len(self.echoes) > echoed + 100, 10, "the old echo_action to keep publishing")
            self.assertTrue(self.get_status().status.flawed)
        finally:
            with open(TF_FILE, "w") as stream:
                stream.write(self.original)
        wait_for(lambda: not self.get_status().status.flawed, 20, "the fixed file to reload cleanly")


if __name__ == "__main__":
    rostest.rosrun("tf_node", "tf_node_closed_loop", ClosedLoop)
