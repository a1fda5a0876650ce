"""rostest's ``hztest`` and ``publishtest`` checks, several at once in one test node.

rostest starts a .test file's nodes anew for every ``<test>`` element, so three hztest/publishtest elements over
one launch started tf_node three times (tf_node_topics.test: 55 s of make test, two thirds of it starting and
stopping nodes). One checker that watches every topic from its start keeps each check as those nodes make it
and pays for one start:

- :class:`RateCheck` is hztest's: after the first message (within ``wait_time`` s of wall time), the messages of
  ``test_duration`` s of ROS time, stamped with ROS time on arrival; their average rate ``(count - 1) / (last -
  first)`` within ``hz`` +- ``hzerror``.
- :class:`PublishCheck` is publishtest's: a message within ``timeout`` s of ROS time.

Each subscribes when it is made (make them all before waiting on any, so their windows overlap) and stops
counting at its window's end by itself, so a check read later has seen only its own window. A topic the same
node also subscribes to elsewhere needs its type as ``data_class``: rospy gives every subscriber of a topic in
one node the class of the first (``rospy.AnyMsg`` here by default, as hztest's).
"""
from __future__ import annotations

import threading
import time

import rospy


class RateCheck:
    def __init__(self, topic: str, hz: float, hzerror: float, test_duration: float, wait_time: float = 20.0,
                 data_class: type = rospy.AnyMsg):
        assert hz > 0 and hzerror >= 0 and test_duration > 0, "hz > 0, hzerror >= 0, test_duration > 0"
        self.topic, self.hz, self.hzerror, self.test_duration = topic, hz, hzerror, test_duration
        self._first_deadline = time.monotonic() + wait_time
        self._lock = threading.Lock()
        self._first = self._last = self._end = None
        self.count = 0
        self._done = threading.Event()
        self._subscriber = rospy.Subscriber(topic, data_class, self._on_message)

    def _on_message(self, _msg) -> None:
        now = rospy.get_rostime()
        if now.is_zero():  # a sim clock not started yet (hztest skips these too)
            return
        now = now.to_sec()
        with self._lock:
            if self._end is None:
                self._first, self._end = now, now + self.test_duration
            elif now > self._end:
                self._done.set()
                return
            self.count += 1
            self._last = now

    def failure(self) -> str:
        """Wait for the window to end; '' if the rate was within bounds, else what was wrong (hztest's words)."""
        while self._first is None and time.monotonic() < self._first_deadline and not rospy.is_shutdown():
            time.sleep(0.05)
        if self._first is None:
            self._subscriber.unregister()
            return f"{self.topic}: no messages before timeout"
        while not self._done.is_set() and rospy.get_rostime().to_sec() < self._end and not rospy.is_shutdown():
            time.sleep(0.05)
        self._subscriber.unregister()
        with self._lock:
            span = self._last - self._first
            if span <= 0:
                return f"{self.topic}: only one message received"
            rate = (self.count - 1) / span
        low, high = self.hz - self.hzerror, self.hz + self.hzerror
        if rate < low:
            return f"{self.topic}: average rate ({rate:.3f}Hz) exceeded minimum ({low:.3f}Hz)"
        if rate > high:
            return f"{self.topic}: average rate ({rate:.3f}Hz) exceeded maximum ({high:.3f}Hz)"
        return ""


class PublishCheck:
    def __init__(self, topic: str, timeout: float, data_class: type = rospy.AnyMsg):
        self.topic = topic
        self._deadline = rospy.get_rostime() + rospy.Duration(timeout)
        self._seen = threading.Event()
        self._subscriber = rospy.Subscriber(topic, data_class, lambda _msg: self._seen.set())

    def failure(self) -> str:
        """'' once a message has come, or what timed out."""
        while not self._seen.is_set() and rospy.get_rostime() <= self._deadline and not rospy.is_shutdown():
            time.sleep(0.05)
        self._subscriber.unregister()
        return "" if self._seen.is_set() else f"{self.topic}: no message within the timeout"
