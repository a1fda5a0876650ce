#!/usr/bin/env python3
"""Checks of tf_node_topics.test: hztest's and publishtest's checks, all over one start of the nodes.

``~rates`` holds hztest's parameters of each topic (topic, hz, hzerror, test_duration, wait_time) and
``~published`` publishtest's ``topics`` (name, timeout); every check watches its topic from this node's start,
so the windows overlap (tf_node.testing.topics). One test case per check, named as the .test names it."""
import unittest

import rospy
import rostest

from tf_node.testing.topics import PublishCheck, RateCheck


def checks_case() -> type:
    rates = [RateCheck(**rate) for rate in rospy.get_param("~rates")]
    published = [PublishCheck(topic["name"], topic["timeout"]) for topic in rospy.get_param("~published")]

    class TopicChecks(unittest.TestCase):
        pass

    for check, name in zip(rates, rospy.get_param("~rate_names")):
        setattr(TopicChecks, f"test_{name}", lambda self, check=check: self.assertEqual(check.failure(), ""))

    def test_stats_published(self):
        failures = [check.failure() for check in published]  # each waits out its own timeout at most
        self.assertEqual([failure for failure in failures if failure], [])
    TopicChecks.test_stats_published = test_stats_published
    return TopicChecks


if __name__ == "__main__":
    rospy.init_node("tf_node_topics_checks")
    rostest.rosrun("tf_node", "tf_node_topics", checks_case())
