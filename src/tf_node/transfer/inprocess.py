"""The middleware adapter of a node with no middleware: ROS name resolution, and messages delivered in the
caller's thread. It has the rospy adapter's interface (:class:`tf_node.transfer.manager.Adapter`).

What drives a :class:`~tf_node.system.System` in-process uses it: the reach study's training, the checkpoint
benchmark, the bag conversion's name resolution, and the tests (as ``tf_node.testing.fakes.FakeAdapter``).
``InProcessAdapter.deliver(topic, msg)`` calls every callback subscribed to ``topic``, in the caller's thread;
publishers record what was published.
"""
from __future__ import annotations

import collections
import threading
from typing import Any, Callable, Dict, List, Tuple


def resolve_name(topic: str, namespace: str, node_namespace: str = "/") -> str:
    """ROS name resolution for the two cases the framework needs: absolute, or relative to a namespace."""
    if topic.startswith("/"):
        return topic
    base = namespace if namespace.startswith("/") else (node_namespace.rstrip("/") + "/" + namespace).rstrip("/")
    return (base.rstrip("/") + "/" + topic) if base else "/" + topic


class InProcessPublisher:
    def __init__(self, topic: str, msg_type: type, adapter: "InProcessAdapter"):
        self.topic = topic
        self.msg_type = msg_type
        self.messages: List[Any] = []
        self.adapter = adapter

    def publish(self, msg: Any) -> None:
        self.messages.append(msg)
        for listener in list(self.adapter.listeners.get(self.topic, [])):
            listener(msg)


class InProcessAdapter:
    def __init__(self, node_namespace: str = "/"):
        self.node_namespace = node_namespace
        self.subscriptions: Dict[int, Tuple[str, type, Callable]] = {}
        self.publishers: Dict[str, InProcessPublisher] = {}
        self.listeners: Dict[str, List[Callable]] = collections.defaultdict(list)
        self.services: Dict[str, Callable] = {}
        """Service name -> handler(*args, **fields), for reset TFs; ``calls`` records each call."""
        self.calls: List[Tuple[str, tuple, dict]] = []
        self._ids = 0
        self._lock = threading.Lock()

    def resolve(self, topic: str, namespace: str) -> str:
        return resolve_name(topic, namespace, self.node_namespace)

    def subscribe(self, topic: str, msg_type: type, callback: Callable[[Any], None]) -> int:
        with self._lock:
            self._ids += 1
            self.subscriptions[self._ids] = (topic, msg_type, callback)
            return self._ids

    def unsubscribe(self, handle: int) -> None:
        with self._lock:
            self.subscriptions.pop(handle, None)

    def advertise(self, topic: str, msg_type: type) -> InProcessPublisher:
        publisher = self.publishers.get(topic)
        if publisher is None:
            publisher = self.publishers[topic] = InProcessPublisher(topic, msg_type, self)
        return publisher

    def subscribed_topics(self) -> List[str]:
        return sorted(topic for topic, _, _ in self.subscriptions.values())

    def deliver(self, topic: str, msg: Any) -> int:
        """Hand ``msg`` to every subscriber of ``topic``; returns how many received it."""
        with self._lock:
            callbacks = [cb for t, _, cb in self.subscriptions.values() if t == topic]
        for callback in callbacks:
            callback(msg)
        return len(callbacks)

    def published(self, topic: str) -> List[Any]:
        publisher = self.publishers.get(topic)
        return publisher.messages if publisher else []

    def call_service(self, name: str, srv_type: type, args: tuple, fields: dict, timeout: float) -> Any:
        self.calls.append((name, args, fields))
        handler = self.services.get(name)
        if handler is None:
            raise RuntimeError(f"service {name} is not available (waited {timeout:.1f} s)")
        return handler(*args, **fields)
