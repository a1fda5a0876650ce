"""Waiting in the rostest checks: one ``wait_for`` for every check script (they poll topics, files, a page)."""
from __future__ import annotations

import time
from typing import Any, Callable


def wait_for(predicate: Callable[[], Any], timeout: float, what: str, period: float = 0.05) -> Any:
    """Poll ``predicate`` every ``period`` s of wall time until it returns something true, and return that;
    after ``timeout`` s raise ``AssertionError`` naming ``what`` and the last value (a failed check, not an
    error of the test itself). Wall time, not ROS time: a sim clock may stand still (paused, between plays).
    Stops early, with the same error, once rospy is shutting down."""
    deadline = time.monotonic() + timeout
    last = None
    while time.monotonic() < deadline and not _ros_down():
        last = predicate()
        if last:
            return last
        time.sleep(period)
    raise AssertionError(f"timed out after {timeout} s waiting for {what} (last: {last!r})")


def _ros_down() -> bool:
    try:
        import rospy
    except ImportError:  # the ROS-free tier
        return False
    return rospy.core.is_initialized() and rospy.is_shutdown()
