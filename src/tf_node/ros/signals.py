"""SIGINT and SIGTERM for nodes whose main thread publishes in a loop.

rospy's own handler shuts rospy down inside the handler, on the main thread. When the signal lands while that
thread is inside a publish, the thread holds the queued connection's lock, and the shutdown's close of that same
connection waits on it for good: the node never returns and roslaunch ends up SIGKILLing it, past any ``finally``
(a bullet_sim after remote_learner_group.test; its stack by the SIGUSR1 dump read ``_closed_connection_callback``
under ``write_data``). Such nodes start rospy through :func:`init_node` here instead: the handler only records the
request, the node's loop sees it and returns, and the node shuts rospy down afterwards, outside any publish.
"""
import faulthandler
import signal
from typing import Callable, List, Optional

import rospy


class StopRequest:
    """The SIGINT/SIGTERM handler, and what it recorded.

    Until :meth:`polled` is called, a signal also raises ``KeyboardInterrupt`` as Python's default handler does,
    so a node still setting up (reading a data set, an offline stage) stops there rather than after it. From
    :meth:`polled` on, the node's loop checks :attr:`requested`; nothing is raised into it, and the handler does
    no ROS work itself (a log line would be a publish to /rosout, in the thread it interrupted)."""

    def __init__(self) -> None:
        self.reason: Optional[str] = None
        self._interrupt = True
        self._callbacks: List[Callable[[], None]] = []

    @property
    def requested(self) -> bool:
        return self.reason is not None

    def polled(self) -> None:
        """From now on the main loop polls :attr:`requested`: a signal only records (and runs the callbacks)."""
        self._interrupt = False

    def on_request(self, callback: Callable[[], None]) -> None:
        """Also call ``callback()`` (in the handler: keep it to setting a flag) when a stop is asked for."""
        self._callbacks.append(callback)

    def running(self) -> bool:
        """The loop condition: no stop asked for, by a signal or through ROS (a master's shutdown request)."""
        return self.reason is None and not rospy.is_shutdown()

    def __call__(self, signum: int, frame) -> None:
        if self.reason is None:
            self.reason = signal.Signals(signum).name
        for callback in self._callbacks:
            callback()
        if self._interrupt:
            raise KeyboardInterrupt(self.reason)


def init_node(name: str, **kwargs) -> StopRequest:
    """``rospy.init_node`` without rospy's signal handlers, a :class:`StopRequest` on SIGINT and SIGTERM instead,
    and every thread's Python stack on ``kill -USR1 <pid>`` (on the node's stderr: gdb cannot get at the Python
    frames of a hung node)."""
    faulthandler.register(signal.SIGUSR1, all_threads=True)
    rospy.init_node(name, disable_signals=True, **kwargs)
    stop = StopRequest()
    signal.signal(signal.SIGINT, stop)
    signal.signal(signal.SIGTERM, stop)
    return stop
