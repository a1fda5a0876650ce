"""The rospy implementation of :class:`tf_node.transfer.manager.Adapter`."""
from __future__ import annotations

import warnings
from typing import Any, Callable

import rospy


class RosAdapter:
    def __init__(self, queue_size: int = 1, tcp_nodelay: bool = True, synchronous_publish: bool = True):
        self._proxies = {}
        self.queue_size = queue_size
        self.tcp_nodelay = tcp_nodelay
        self.synchronous_publish = synchronous_publish

    def resolve(self, topic: str, namespace: str) -> str:
        if topic.startswith("/") or not namespace:
            return rospy.resolve_name(topic)
        return rospy.names.ns_join(rospy.resolve_name(namespace), topic)

    def subscribe(self, topic: str, msg_type: type, callback: Callable[[Any], None]) -> rospy.Subscriber:
        def guarded(msg: Any) -> None:
            try:
                callback(msg)
            except rospy.ROSException:
                # A step in flight while the node shuts down publishes to a topic rospy has just closed: not an
                # error of the TFs or the node, and no traceback to print. Any other time it is raised.
                if not rospy.is_shutdown():
                    raise

        return rospy.Subscriber(topic, msg_type, guarded, queue_size=self.queue_size, tcp_nodelay=self.tcp_nodelay)

    def unsubscribe(self, handle: rospy.Subscriber) -> None:
        handle.unregister()

    def advertise(self, topic: str, msg_type: type) -> rospy.Publisher:
        if not self.synchronous_publish:
            return rospy.Publisher(topic, msg_type, queue_size=self.queue_size, tcp_nodelay=self.tcp_nodelay)
        with warnings.catch_warnings():
            # queue_size=None is rospy's synchronous publishing; it warns because it is usually a mistake.
            warnings.simplefilter("ignore")
            return rospy.Publisher(topic, msg_type, queue_size=None, tcp_nodelay=self.tcp_nodelay)

    def call_service(self, name: str, srv_type: type, args: tuple, fields: dict, timeout: float) -> Any:
        """A reset TF's service call (in the actor's thread): waits up to ``timeout`` for the service."""
        proxy = self._proxies.get((name, srv_type))
        if proxy is None:
            rospy.wait_for_service(name, timeout)
            proxy = self._proxies[(name, srv_type)] = rospy.ServiceProxy(name, srv_type)
        try:
            return proxy(*args, **fields)
        except rospy.ServiceException:
            self._proxies.pop((name, srv_type), None)  # a restarted world: connect again next time
            raise
