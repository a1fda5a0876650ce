#!/usr/bin/env python3
"""Checks of the reaching recorder over ROS (see reach_recorder_ros.test): three trajectories of each mode
recorded against the bullet node equal the direct recorder's, sample for sample."""
import sys
import tempfile
import unittest

import numpy as np
import rospy
import rostest

from tf_node.studies.reach.dataset import FIELDS, RecorderConfig, make_world, read, record
from tf_node.studies.reach.ros_recorder import RosUr10

PKG = "tf_node"


class ReachRecorderRosChecks(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("reach_recorder_ros_checks")
        cls.ros_world = RosUr10()

    def test_same_samples_as_the_direct_recorder(self):
        for mode in ("same-start", "uniform"):
            config = RecorderConfig(mode=mode, trajectories=3, trajectories_per_shard=2, seed=5)
            with tempfile.TemporaryDirectory() as over_ros, tempfile.TemporaryDirectory() as direct:
                record(over_ros, config, progress=False, world=self.ros_world)
                record(direct, config, progress=False, world=make_world())
                a, b = read(over_ros), read(direct)
            self.assertEqual(set(a), set(FIELDS))
            self.assertGreater(len(a["step"]), 6)
            for key in FIELDS:
                if key in ("image", "depth"):
                    # same render: at most a stray pixel may differ
                    diff = np.abs(a[key].astype(np.int32) - b[key].astype(np.int32))
                    self.assertLess(float((diff > 1).mean()), 1e-3, f"{mode}: {key} differs")
                else:
                    np.testing.assert_allclose(a[key], b[key], atol=1e-5, err_msg=f"{mode}: {key}")


if __name__ == "__main__":
    rostest.rosrun(PKG, "reach_recorder_ros_checks", ReachRecorderRosChecks, sys.argv)
