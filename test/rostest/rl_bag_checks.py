#!/usr/bin/env python3
"""Checks of rl_bag.test: a recording of an RL run gives back, through the node's own TFs, the transitions the
node stored in its replay memory (its checkpoint at ``episodes.max_env_steps``).

The recorder subscribes after the node's services appear and each topic connects on its own, so the bag
misses the run's first steps: every converted
transition must be one the node stored, and nearly all of those the bag can give: one per recorded state
after the first recorded command, less one per episode start and the evaluation episodes' steps."""
import os
import signal
import subprocess
import time
import unittest

import numpy as np
import rosgraph
import rostest
import torch

from tf_node.config import load_config_file
from tf_node.data import bags
from tf_node.system import resolve_transfer_file
from tf_node.testing.waiting import wait_for

HERE = os.path.dirname(os.path.abspath(__file__))
FOLDER = "/tmp/tf_node_rl_bag_test"
BAG = os.path.join(FOLDER, "run.bag")
CHECKPOINT = os.path.join(FOLDER, "rl_bag.pt")
LAST_AFTER_CHECKPOINT = 5


def rows(columns):
    table = np.concatenate([np.asarray(c, dtype=np.float64).reshape(len(c), -1) for c in columns], axis=1)
    return table[np.lexsort(table.T[::-1])]


class RlBag(unittest.TestCase):
    def test_a_recording_gives_back_the_stored_transitions(self):
        started = time.time()  # an earlier run's checkpoint and bag may still be there: only newer ones count
        for stale in (CHECKPOINT, BAG):
            if os.path.isfile(stale) and os.path.getmtime(stale) < started:
                os.remove(stale)
        master = rosgraph.Master("/rl_bag_checks")

        def recorder_on(topic):
            _, subscribers, _ = master.getSystemState()
            return any(name == topic and "/tf_node_record" in nodes for name, nodes in subscribers)

        for topic in ("/world0/odom", "/world0/cmd_vel", "/tf_node/episode_starts"):
            wait_for(lambda: recorder_on(topic), 90, f"the recorder on {topic}")
        wait_for(lambda: os.path.isfile(CHECKPOINT) and os.path.getmtime(CHECKPOINT) >= started, 100,
                 f"{CHECKPOINT} (max_env_steps)")
        # rosbag record closes the bag on SIGINT (BAG.active -> BAG), as roslaunch's shutdown would.
        found = subprocess.run(["pgrep", "-f", f"record .*{BAG}"], capture_output=True, text=True)
        pids = [pid for pid in found.stdout.split() if int(pid) != os.getpid()]
        self.assertTrue(pids, "no rosbag record process")
        for pid in pids:
            os.kill(int(pid), signal.SIGINT)
        wait_for(lambda: os.path.isfile(BAG), 30, f"{BAG} closed")

        config = load_config_file(os.path.join(HERE, "rl_bag.yaml"))
        files = [resolve_transfer_file(f, config) for f in config.transfer.files]
        arrays, report = bags.load_bags(BAG, bags.Conversion.of(config, files), cache=False)
        print(f"[rl_bag] {report.summary()}")
        stored = torch.load(CHECKPOINT, weights_only=False)["replay"]
        fields = [name for name in arrays]
        online = rows([stored[name].numpy() for name in fields])
        # The node stops at max_env_steps and writes its checkpoint while the real-time world and the recorder
        # go on for a moment: the recording's last few transitions came after the checkpoint's.
        got = rows([arrays[name][:-LAST_AFTER_CHECKPOINT] for name in fields])
        self.assertFalse(report.rejected, report.summary())
        self.assertGreater(report.episodes, 8)
        possible = self.transitions_in(BAG)
        self.assertGreater(len(got), 0.9 * possible, f"{len(got)} transitions of about {possible} the bag holds "
                                                     f"({len(online)} stored)")
        self.assertLessEqual(len(got), len(online))
        distance = np.concatenate([np.abs(chunk[:, None, :] - online[None, :, :]).max(axis=2).min(axis=1)
                                   for chunk in np.array_split(got, max(1, len(got) // 100))])
        self.assertLess(float(distance.max()), 1e-4, f"{int((distance > 1e-4).sum())} transitions not stored")

    @staticmethod
    def transitions_in(path):
        import rosbag
        with rosbag.Bag(path) as bag:
            since = min(t.to_sec() for _, _, t in bag.read_messages(topics=["/world0/cmd_vel"]))
            after = [(topic, msg) for topic, msg, t in
                     bag.read_messages(topics=["/world0/odom", "/tf_node/episode_starts", "/tf_node/episodes"])
                     if t.to_sec() > since]
        states = sum(topic == "/world0/odom" for topic, _ in after)
        starts = sum(topic == "/tf_node/episode_starts" for topic, _ in after)
        evaluating = sum(msg.steps + 1 for topic, msg in after if topic == "/tf_node/episodes" and msg.evaluation)
        return states - starts - evaluating


if __name__ == "__main__":
    rostest.rosrun("tf_node", "rl_bag", RlBag)
