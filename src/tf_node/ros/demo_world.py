"""The smallest real closed loop: a world-state publisher with a supervisor, for the demo and the rostest.

Each step it publishes a random 3-D state (geometry_msgs/Vector3Stamped) on ``demo/state``, waits up to
``~timeout`` for tf_node's action on ``demo/action``, and publishes the supervising signal, what the
hidden linear controller ``A @ state`` would do, on ``demo/target`` with the state's stamp. It logs the
action error (falling as tf_node learns) and the loop rate, and publishes the error on ``demo/action_error``.
"""
from __future__ import annotations

import threading
import time

import numpy as np
import rospy
from geometry_msgs.msg import Vector3, Vector3Stamped
from std_msgs.msg import Float32

from tf_node.ros import signals

CONTROLLER = np.array([[0.5, -1.0, 0.0], [0.0, 1.0, 0.3], [1.0, 0.0, -0.5]])


class DemoWorld:
    def __init__(self, seed: int, timeout: float, rate: float):
        self.random = np.random.default_rng(seed)
        self.timeout = timeout
        self.period = 1.0 / rate if rate > 0 else 0.0
        self.state_pub = rospy.Publisher("demo/state", Vector3Stamped, queue_size=1, tcp_nodelay=True)
        self.target_pub = rospy.Publisher("demo/target", Vector3Stamped, queue_size=1, tcp_nodelay=True)
        self.error_pub = rospy.Publisher("demo/action_error", Float32, queue_size=10)
        self._answer = threading.Event()
        self._action = None
        rospy.Subscriber("demo/action", Vector3Stamped, self._on_action, queue_size=1, tcp_nodelay=True)

    def _on_action(self, msg: Vector3Stamped) -> None:
        self._action = msg
        self._answer.set()

    def run(self, stop: signals.StopRequest) -> None:
        step, answered, errors, window_start = 0, 0, [], time.monotonic()
        stop.polled()
        while stop.running():
            started = time.monotonic()
            state = self.random.uniform(-1.0, 1.0, 3)
            msg = Vector3Stamped(vector=Vector3(*state))
            msg.header.stamp = rospy.Time.now()
            msg.header.seq = step
            self._answer.clear()
            self.state_pub.publish(msg)
            target = CONTROLLER @ state
            reply = Vector3Stamped(vector=Vector3(*target))
            reply.header = msg.header
            self.target_pub.publish(reply)
            if self._answer.wait(self.timeout) and self._action is not None:
                answered += 1
                action = self._action.vector
                error = float(np.mean((np.array([action.x, action.y, action.z]) - target) ** 2))
                errors.append(error)
                self.error_pub.publish(Float32(error))
            step += 1
            if time.monotonic() - window_start >= 2.0:
                seconds = time.monotonic() - window_start
                mean = f"{np.mean(errors):.4f}" if errors else "n/a"
                rospy.loginfo(f"demo world: {answered / seconds:.0f} answered steps/s, action MSE {mean}")
                answered, errors, window_start = 0, [], time.monotonic()
            if self.period:
                time.sleep(max(0.0, self.period - (time.monotonic() - started)))


def main() -> None:
    stop = signals.init_node("demo_world")  # the loop publishes in the main thread (tf_node.ros.signals)
    world = DemoWorld(rospy.get_param("~seed", 0), rospy.get_param("~timeout", 0.05), rospy.get_param("~rate", 200.0))
    rospy.sleep(0.5)  # let the subscribers connect before the first state
    world.run(stop)
    rospy.signal_shutdown("demo world stopped")
