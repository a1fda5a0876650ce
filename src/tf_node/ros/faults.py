"""Fault injection over ROS, for the fault suite (test/rostest/fault_*.test) and the soak (``make soak``).

What a lab would do to a running system: find a node's process through the master and ``kill -9`` it, find
every topic a node subscribes to and publish fuzzed messages there (:mod:`tf_node.ros.fuzz`), and
watch topics and ``~get_status`` with deadlines.
"""
from __future__ import annotations

import os
import signal
import threading
import time
import xmlrpc.client
from typing import Any, Callable, Dict, Iterable, List, Optional, Tuple

import genpy
import rosgraph
import rospy

from tf_node.ros.fuzz import variants


def master() -> rosgraph.Master:
    return rosgraph.Master("/tf_node_faults")


def node_pid(name: str, timeout: float = 30.0) -> int:
    """The pid of the running node ``name`` (its XML-RPC ``getPid``); waits for it to be up."""
    deadline = time.monotonic() + timeout
    while True:
        try:
            uri = master().lookupNode(name)
            code, _, pid = xmlrpc.client.ServerProxy(uri).getPid("/tf_node_faults")
            if code == 1:
                return int(pid)
        except Exception:  # noqa: BLE001 - not up yet, or a dead node's stale URI
            pass
        if time.monotonic() > deadline:
            raise TimeoutError(f"node {name} not up within {timeout:.0f} s")
        time.sleep(0.1)


def alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:  # a zombie (dead, not yet reaped by roslaunch) counts as dead
        with open(f"/proc/{pid}/stat") as stream:
            return stream.read().split(")")[-1].split()[0] != "Z"
    except OSError:
        return False


def kill9(pid: int) -> bool:
    """SIGKILL ``pid``; False if it was gone already."""
    try:
        os.kill(pid, signal.SIGKILL)
        return True
    except ProcessLookupError:
        return False


def wait_for_new_pid(name: str, old_pid: int, timeout: float = 60.0) -> int:
    """After a kill: the pid of the node roslaunch started again under the same name."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            pid = node_pid(name, timeout=1.0)
            if pid != old_pid:
                return pid
        except TimeoutError:
            pass
        time.sleep(0.1)
    raise TimeoutError(f"{name} was not started again within {timeout:.0f} s")


def subscriptions(nodes: Iterable[str]) -> List[Tuple[str, str]]:
    """(topic, type) of every topic one of ``nodes`` subscribes to, from the master."""
    wanted = set(nodes)
    _, subscribers, _ = master().getSystemState()
    types = dict(master().getTopicTypes())
    return sorted((topic, types.get(topic, "")) for topic, names in subscribers if wanted & set(names)
                  and types.get(topic))


class Watch:
    """Counts the messages of a topic and keeps the last one and its arrival time."""

    def __init__(self, topic: str, msg_type, keep: Callable[[Any], bool] = lambda msg: True):
        self.count = 0
        self.last = None
        self.last_time = 0.0
        self.times: List[float] = []
        self.messages: List[Any] = []
        self._keep = keep
        self._lock = threading.Lock()
        self.subscriber = rospy.Subscriber(topic, msg_type, self._on, queue_size=100, tcp_nodelay=True)

    def _on(self, msg) -> None:
        now = time.monotonic()
        if not self._keep(msg):
            return
        with self._lock:
            self.count += 1
            self.last, self.last_time = msg, now
            self.times.append(now)
            self.messages.append(msg)
            if len(self.times) > 20000:  # a long watch (the soak) keeps the recent ones
                del self.times[:10000], self.messages[:10000]

    def first_after(self, moment: float) -> Optional[float]:
        with self._lock:
            later = [t for t in self.times if t > moment]
        return later[0] if later else None

    def wait_count(self, count: int, timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        while self.count < count and time.monotonic() < deadline:
            time.sleep(0.01)
        return self.count >= count

    def unregister(self) -> None:
        self.subscriber.unregister()


def status_of(node: str, timeout: float = 5.0):
    """The node's NodeStatus from ``<node>/get_status`` (None if the service does not answer)."""
    from tf_node.srv import GetStatus

    name = node.rstrip("/") + "/get_status"
    try:
        rospy.wait_for_service(name, timeout=timeout)
        return rospy.ServiceProxy(name, GetStatus)().status
    except (rospy.ROSException, rospy.ServiceException):
        return None


def wait_status(node: str, predicate: Callable[[Any], bool], timeout: float, period: float = 0.05):
    """Poll ``~get_status`` until ``predicate(status)``; returns the status (raises TimeoutError)."""
    deadline = time.monotonic() + timeout
    last = None
    while time.monotonic() < deadline:
        status = status_of(node, timeout=max(0.1, min(2.0, deadline - time.monotonic())))
        if status is not None:
            last = status
            if predicate(status):
                return status
        time.sleep(period)
    raise TimeoutError(f"{node}: condition not met within {timeout:.0f} s; last status: {last}")


def templates() -> Dict[str, Any]:
    """Valid messages to fuzz from, for types whose default message is refused before the field checks."""
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    from tf_node.sim.thesis_ur10 import JOINT_NAMES

    trajectory = JointTrajectory(joint_names=list(JOINT_NAMES), points=[JointTrajectoryPoint(
        positions=[0.0] * 6, velocities=[0.0] * 6, time_from_start=genpy.Duration(1.0))])
    return {"trajectory_msgs/JointTrajectory": trajectory}


def fuzz(topics: Iterable[Tuple[str, str]], rate_hz: float = 500.0, connect_timeout: float = 5.0,
         skip: Iterable[str] = ()) -> Dict[str, int]:
    """Publish every fuzzed variant of each topic's type on it (see :mod:`tf_node.ros.fuzz`); returns
    the number of messages sent per topic. ``skip``: topics to leave alone (``/clock`` in the soak)."""
    import genpy.message

    sent: Dict[str, int] = {}
    bases = templates()
    skipped = set(skip)
    for topic, type_name in topics:
        if topic in skipped:
            continue
        msg_class = genpy.message.get_message_class(type_name)
        if msg_class is None:
            continue
        publisher = rospy.Publisher(topic, msg_class, queue_size=1000)
        deadline = time.monotonic() + connect_timeout
        while publisher.get_num_connections() == 0 and time.monotonic() < deadline:
            time.sleep(0.02)
        count = 0
        for _label, msg in variants(msg_class, bases.get(type_name)):
            publisher.publish(msg)
            count += 1
            time.sleep(1.0 / rate_hz)
        time.sleep(0.2)  # let the queue drain before the publisher goes
        publisher.unregister()
        sent[topic] = count
    return sent
