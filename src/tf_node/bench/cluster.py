"""A learner host and actor hosts as network namespaces on this machine, for the three-host rostest and
``make distributed`` (docs/distributed.md).

Host 0 runs the master (``roscore``) and the learner host's tf_node (``remote_learner_host.launch``); hosts
1..k each run ``remote_actor_host.launch`` (a bullet Husky world, the VDP relay, tf_node as an actor host) in
the namespace ``/host<i>``. This process joins the graph from the root namespace (the bridge's address) to
read stats and call services. Like the studies' drivers it talks ROS; nothing in core/ depends on it.
"""
from __future__ import annotations

import os
import subprocess
import threading
import time
from typing import Any, Dict, List, Mapping, Optional

from tf_node.bench.netns import NetnsHosts
from tf_node.processes import stop_group

MASTER_PORT = 11311
"""Each namespace has its own ports: rostest's master on 11311 in the root namespace does not collide."""


class Cluster:
    def __init__(self, work_dir: str, actor_hosts: int):
        self.work_dir = work_dir
        self.hosts = NetnsHosts(1 + actor_hosts, os.path.join(work_dir, "hosts"))
        try:
            self._start_master()
        except BaseException:
            self.hosts.close()
            raise
        self.learner: Optional[subprocess.Popen] = None
        self.actor_hosts: Dict[int, subprocess.Popen] = {}
        self._launches = 0
        self._stats: Dict[str, Any] = {}
        self._stats_lock = threading.Lock()
        self._subscribers: List[Any] = []

    def _start_master(self) -> None:
        import rosgraph

        self.master_uri = f"http://{self.hosts.addresses[0]}:{MASTER_PORT}"
        self.master = self.hosts.popen(0, ["roscore", "-p", str(MASTER_PORT)], "roscore.log")
        deadline = time.monotonic() + 60
        while not rosgraph.is_master_online(self.master_uri):
            if self.master.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f"roscore in {self.hosts.names[0]} did not come up "
                                   f"({os.path.join(self.hosts.work_dir, 'roscore.log')})")
            time.sleep(0.2)
        os.environ.update(ROS_MASTER_URI=self.master_uri, ROS_IP=self.hosts.root_address)
        os.environ.pop("ROS_HOSTNAME", None)
        import rospy
        rospy.init_node("remote_cluster", anonymous=True, disable_signals=True)

    # -- starting hosts -------------------------------------------------------------------------------------
    def _launch(self, host: int, launch_file: str, args: Mapping[str, Any], name: str) -> subprocess.Popen:
        self._launches += 1
        command = ["roslaunch", "--wait", "tf_node", launch_file] + [f"{k}:={v}" for k, v in args.items()]
        return self.hosts.popen(host, command, f"{name}_{self._launches}.log")

    def start_learner(self, config: str) -> subprocess.Popen:
        self.learner = self._launch(0, "remote_learner_host.launch", {"config": config}, "learner")
        return self.learner

    def start_group_member(self, host: int, config: str, ns: str) -> subprocess.Popen:
        """Another learner host of a learner group (``learners.group.rank`` > 0), its tf_node in ``ns``."""
        self.actor_hosts[host] = self._launch(host, "remote_learner_host.launch", {"config": config, "ns": ns},
                                              f"learner_{ns.strip('/')}")
        self.watch(f"/{ns.strip('/')}/tf_node/remote_stats")
        return self.actor_hosts[host]

    def stop_learner(self) -> None:
        if self.learner is not None:
            stop_group(self.learner, 15.0)
            self.learner = None

    def start_actor_host(self, host: int, config: str, seed: int, **args: Any) -> subprocess.Popen:
        values = {"host": f"host{host}", "config": config, "seed": seed}
        values.update(args)
        self.actor_hosts[host] = self._launch(host, "remote_actor_host.launch", values, f"host{host}")
        self.watch(f"/host{host}/tf_node/remote_stats")
        return self.actor_hosts[host]

    def stop_actor_host(self, host: int) -> None:
        process = self.actor_hosts.pop(host, None)
        if process is not None:
            stop_group(process, 15.0)

    # -- watching -------------------------------------------------------------------------------------------
    def watch(self, topic: str) -> None:
        """Keep the latest tf_node/RemoteStats of ``topic`` (:meth:`stats`)."""
        import rospy
        from tf_node.msg import RemoteStats

        def keep(msg, topic=topic):
            with self._stats_lock:
                self._stats[topic] = (time.monotonic(), msg)
        self._subscribers.append(rospy.Subscriber(topic, RemoteStats, keep, queue_size=1))

    def stats(self, topic: str, newer_than: float = 0.0) -> Optional[Any]:
        with self._stats_lock:
            seen = self._stats.get(topic)
        return seen[1] if seen and seen[0] > newer_than else None

    def status(self, node: str = "/tf_node", timeout: float = 3.0) -> Optional[Any]:
        """``node``'s ~get_status (tf_node/NodeStatus), or None when it does not answer within ``timeout``."""
        import rospy
        from tf_node.srv import GetStatus

        answer: Dict[str, Any] = {}

        def call():
            try:
                rospy.wait_for_service(f"{node}/get_status", timeout)
                answer["status"] = rospy.ServiceProxy(f"{node}/get_status", GetStatus)().status
            except Exception:  # noqa: BLE001 - not up, or unreachable: None
                pass
        # A service call into a host whose link is down would wait for TCP's timeout: bound it.
        worker = threading.Thread(target=call, daemon=True)
        worker.start()
        worker.join(timeout + 1.0)
        return answer.get("status")

    def call(self, service: str, srv_type: type, timeout: float = 10.0, **request: Any) -> Any:
        import rospy
        rospy.wait_for_service(service, timeout)
        return rospy.ServiceProxy(service, srv_type)(**request)

    def wait_for(self, condition, timeout: float, what: str, period: float = 0.5) -> Any:
        deadline = time.monotonic() + timeout
        while True:
            value = condition()
            if value:
                return value
            for name, process in [("learner", self.learner)] + [(f"host{i}", p) for i, p in self.actor_hosts.items()]:
                if process is not None and process.poll() is not None:
                    raise RuntimeError(f"{what}: {name}'s roslaunch exited ({self.hosts.work_dir})")
            if time.monotonic() > deadline:
                raise TimeoutError(f"{what}: not after {timeout:.0f} s (logs in {self.hosts.work_dir})")
            time.sleep(period)

    def close(self) -> None:
        import rospy
        for subscriber in self._subscribers:
            subscriber.unregister()
        self.stop_learner()
        for process in self.actor_hosts.values():
            stop_group(process, 15.0)
        rospy.signal_shutdown("cluster closed")
        self.hosts.close()

    def __enter__(self) -> "Cluster":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
