#!/usr/bin/env python3
"""Checks of bag_replay.test: ``rosbag play --clock`` of a recording drives a running tf_node as its world."""
import os
import signal
import subprocess
import tempfile
import threading
import unittest

import genpy
import numpy as np
import rosbag
import rosgraph
import rospy
import rostest
import torch
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from std_srvs.srv import SetBool

from tf_node.msg import NodeStatus
from tf_node.srv import GetStatus
from tf_node.studies.vdp.launcher import connected
from tf_node.testing.waiting import wait_for

MESSAGES = 250
RATE_HZ = 50.0
RECORDED = "/tmp/tf_node_bag_replay_test/recorded.bag"
CHECKPOINT = "/tmp/tf_node_bag_replay_test/replay.pt"


def write_recording(path, start, seed):
    """A Husky's odometry as bullet_sim publishes it, 50 Hz, stamped and recorded at the same times."""
    points = np.random.default_rng(seed).uniform(-2.5, 2.5, size=(MESSAGES, 2))
    with rosbag.Bag(path, "w") as bag:
        for i, (x, y) in enumerate(points):
            msg = Odometry()
            msg.header.stamp = genpy.Time.from_sec(start + i / RATE_HZ)
            msg.header.frame_id = "odom"
            msg.pose.pose.position.x, msg.pose.pose.position.y = float(x), float(y)
            msg.pose.pose.orientation.w = 1.0
            bag.write("/husky/odom", msg, t=msg.header.stamp)
    return path


class BagReplay(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("bag_replay_checks")
        cls.lock = threading.Lock()
        cls.commands, cls.statuses = [], []
        rospy.Subscriber("/husky/cmd_vel", Twist, cls._append(cls.commands), queue_size=1000)
        rospy.Subscriber("/tf_node/status", NodeStatus, cls._append(cls.statuses), queue_size=100)
        rospy.wait_for_service("/tf_node/get_status", timeout=90)
        cls.get_status = rospy.ServiceProxy("/tf_node/get_status", GetStatus)
        cls.folder = tempfile.mkdtemp(prefix="bag_replay_")

    @classmethod
    def _append(cls, store):
        def callback(msg):
            with cls.lock:
                store.append(msg)
        return callback

    def play(self, bag, name):
        """Play ``bag`` to its end as the node ``/name``: paused until every hop of the loop is connected
        (nothing of the recording is lost, every action is seen here), then resumed through its service."""
        player = f"/{name}"
        # a session of its own: rosbag's script runs the player as its child; a signal to the group reaches both
        process = subprocess.Popen(["rosbag", "play", "--clock", "-q", "--pause", "-d", "0", bag, f"__name:={name}"],
                                   stdin=subprocess.DEVNULL, start_new_session=True)
        try:
            links = [(player, "/husky/odom", "/tf_node"), (player, "/husky/odom", "/tf_node_record"),
                     (player, "/clock", "/tf_node"), (player, "/clock", "/tf_node_record"),
                     ("/tf_node", "/husky/cmd_vel", rospy.get_name())]  # rostest names this node after its test
            try:
                wait_for(lambda: all(connected(*link) for link in links), 30, f"{player}'s loop connected")
            except AssertionError as error:
                raise AssertionError(f"{error}: not {[link for link in links if not connected(*link)]}") from None
            rospy.wait_for_service(f"{player}/pause_playback", timeout=10)
            resumed = rospy.ServiceProxy(f"{player}/pause_playback", SetBool)(False)
            self.assertTrue(resumed.success, resumed.message)
            self.assertEqual(process.wait(timeout=60), 0, f"rosbag play {bag}")
        finally:
            if process.poll() is None:
                os.killpg(process.pid, signal.SIGKILL)
                process.wait()

    def test_1_a_played_recording_drives_the_node_as_the_world_did(self):
        wait_for(lambda: self._subscribed("/husky/odom", "/tf_node_record"), 60, "the recorder")
        self.play(write_recording(os.path.join(self.folder, "first.bag"), 1000.0, seed=0), "play_first")
        expected = {"actor_steps": MESSAGES, "replay_inserted": MESSAGES, "learner_updates": MESSAGES - 20 + 1,
                    "commands": MESSAGES}
        try:  # the node's last steps and updates, and its last actions on their way here
            wait_for(lambda: all(n >= expected[k] for k, n in self._counts().items()), 10,
                     "every state stepped, stored and learned from, every action here")
        except AssertionError:
            pass  # the equalities below name the count that fell short
        status = self.get_status().status
        self.assertEqual(status.actor_steps, MESSAGES)                # one control step per played state
        self.assertEqual(status.replay_inserted, MESSAGES)            # the supervisor reads the same message
        self.assertEqual(status.learner_updates, MESSAGES - 20 + 1)   # serial: one update per step from min_size
        with self.lock:
            self.assertEqual(len(self.commands), MESSAGES)            # an action answers every state
        # the node's clock is the bag's: its status stamps lie inside the recording's time span
        stamp = status.header.stamp.to_sec()
        self.assertTrue(1000.0 <= stamp <= 1000.0 + MESSAGES / RATE_HZ + 1.0, stamp)

    def test_2_the_recorder_records_the_tf_topics_and_the_stats(self):
        _, subscribers, _ = rosgraph.Master("/bag_replay_checks").getSystemState()
        recorded = {topic for topic, nodes in subscribers if "/tf_node_record" in nodes}
        stats = {f"/tf_node/{name}" for name in ("tf_errors", "status", "loss", "test_loss", "replay_size",
                                                 "parameter_version", "learner_stats", "actor_timing")}
        # what the TFs read and write, tf_node's stats, and /clock, which roscpp itself subscribes to under
        # use_sim_time (rosbag record's time source, not a recorded topic)
        self.assertEqual(recorded, {"/husky/odom", "/husky/cmd_vel", "/clock"} | stats)
        active = RECORDED + ".active"
        wait_for(lambda: os.path.isfile(active) and os.path.getsize(active) > 50_000, 10, f"{active} filling")

    def test_3_exit_after_updates_ends_the_run_with_a_checkpoint(self):
        before = self.get_status().status.learner_updates
        self.play(write_recording(os.path.join(self.folder, "second.bag"), 2000.0, seed=1), "play_second")
        wait_for(lambda: not self._service_up(), 15, "tf_node to exit")
        with self.lock:
            final = self.statuses[-1]
        self.assertGreaterEqual(final.learner_updates, 400)
        self.assertLess(final.learner_updates, before + MESSAGES)     # it stopped before the play ended
        state = torch.load(CHECKPOINT, weights_only=True)
        self.assertGreaterEqual(int(state["parameter_version"]), 400)

    def _counts(self):
        status = self.get_status().status
        with self.lock:
            commands = len(self.commands)
        return {"actor_steps": status.actor_steps, "replay_inserted": status.replay_inserted,
                "learner_updates": status.learner_updates, "commands": commands}

    def _subscribed(self, topic, node):
        _, subscribers, _ = rosgraph.Master("/bag_replay_checks").getSystemState()
        return any(name == topic and node in nodes for name, nodes in subscribers)

    def _service_up(self):
        try:
            rosgraph.Master("/bag_replay_checks").lookupService("/tf_node/get_status")
            return True
        except rosgraph.MasterException:
            return False


if __name__ == "__main__":
    rostest.rosrun("tf_node", "bag_replay", BagReplay)
