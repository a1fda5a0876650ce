"""A ROS master of our own: ``roscore`` on a free port, for the jobs that start their own nodes.

The benchmark and the case studies start real nodes (tf_node, the bullet world, world clients) against a
master they own, so that they never collide with another master on the machine (a developer's roscore, a
rostest running beside them) and leave nothing behind when they end.
"""
from __future__ import annotations

import os
import socket
import subprocess
import time

from tf_node.processes import stop_group


def free_port() -> int:
    """A TCP port nobody listens on right now (the kernel's choice)."""
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


class PrivateMaster:
    """``roscore -p PORT`` in its own session, its ``ROS_HOME`` and logs under ``work_dir``.

    ``env`` is the environment for the processes that talk to it; this process's own ``os.environ`` points at
    it too, so that rospy calls made here (a client node, ``rosparam``) find it.
    """

    def __init__(self, work_dir: str, timeout_s: float = 30.0):
        os.makedirs(work_dir, exist_ok=True)
        self.port = free_port()
        self.uri = f"http://127.0.0.1:{self.port}"
        self.env = dict(os.environ, ROS_MASTER_URI=self.uri, ROS_HOME=os.path.join(work_dir, "ros_home"),
                        ROS_LOG_DIR=os.path.join(work_dir, "ros_log"), PYTHONUNBUFFERED="1")
        self.env.pop("ROS_NAMESPACE", None)  # our nodes' names must not depend on the caller's namespace
        self.log_path = os.path.join(work_dir, "roscore.log")
        self._log = open(self.log_path, "w")
        self.process = subprocess.Popen(["roscore", "-p", str(self.port)], env=self.env, stdout=self._log,
                                        stderr=subprocess.STDOUT, start_new_session=True)
        os.environ.update({k: self.env[k] for k in ("ROS_MASTER_URI", "ROS_HOME", "ROS_LOG_DIR")})
        import rosgraph

        deadline = time.monotonic() + timeout_s
        while not rosgraph.is_master_online(self.uri):
            if self.process.poll() is not None or time.monotonic() > deadline:
                self.close()
                raise RuntimeError(f"roscore on port {self.port} did not come up (log: {self.log_path})")
            time.sleep(0.1)

    def close(self) -> None:
        """Stop roscore and its rosmaster and rosout (its own session); idempotent."""
        stop_group(self.process, 15.0)
        if not self._log.closed:
            self._log.close()
