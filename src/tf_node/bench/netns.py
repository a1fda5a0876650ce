"""Hosts on one machine for tests and the distributed benchmark: Linux network namespaces on a bridge.

``NetnsHosts(3)`` makes namespaces ``tfn<pid>h0`` .. ``h2``, each with one veth whose inside end is ``eth0``
at 10.231.<k>.<i+1>/24 and whose outside end is a port of the bridge ``tfn<pid>br`` in the root namespace
(address .254, so this process can reach every host). A host is then a place to start processes
(:meth:`NetnsHosts.popen`) with the environment a real host would have: ``ROS_IP`` (rospy advertises it
instead of the hostname, which every namespace shares), ``ROS_MASTER_URI`` and ``GLOO_SOCKET_IFNAME=eth0``
(gloo binds to what the hostname resolves to unless told, pytorch/gloo #223). :meth:`link_down` and
:meth:`link_up` take one host's cable out and put it back (``ip link set ... down``).

It needs root (CAP_NET_ADMIN): :func:`unavailable` says why not. Everything made is removed on
:meth:`close` (also from ``with`` and at interpreter exit), and :func:`remove_stale` removes what a killed
run of this module left behind (names carry the creating pid; only dead pids' are removed).
"""
from __future__ import annotations

import atexit
import os
import re
import signal
import socket
import subprocess
import time
from typing import Dict, List, Mapping, Optional, Sequence

from tf_node.core.affinity import die_with_parent
from tf_node.processes import stop_group

PREFIX = "tfn"
INSIDE_IFNAME = "eth0"


def _ip(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    result = subprocess.run(["ip", *args], capture_output=True, text=True)
    if check and result.returncode != 0:
        raise RuntimeError(f"ip {' '.join(args)}: {result.stderr.strip() or result.returncode}")
    return result


def unavailable() -> str:
    """Why namespaces cannot be made here ("" when they can)."""
    if os.geteuid() != 0:
        return "network namespaces need root (ip netns add); CI runs as root"
    if subprocess.run(["which", "ip"], capture_output=True).returncode != 0:
        return "the ip command (iproute2) is not installed"
    name = f"{PREFIX}{os.getpid()}probe"
    probe = _ip("netns", "add", name, check=False)
    if probe.returncode != 0:
        return f"ip netns add failed: {probe.stderr.strip()}"
    _ip("netns", "del", name, check=False)
    return ""


def remove_stale() -> List[str]:
    """Remove namespaces and bridges of this module whose creating process is gone; returns their names."""
    removed = []
    namespaces = _ip("netns", "list", check=False).stdout.split()
    links = re.findall(r"^\d+: ([^:@]+)", _ip("-o", "link", "show", check=False).stdout, re.M)
    for name in namespaces + links:
        found = re.fullmatch(rf"{PREFIX}(\d+)(h\d+|br|probe)", name)
        if not found or _alive(int(found.group(1))):
            continue
        if name in namespaces:
            _ip("netns", "del", name, check=False)
        else:
            _ip("link", "del", name, check=False)
        removed.append(name)
    return removed


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _interrupt_when_orphaned() -> None:
    """In the child before exec: SIGINT when this process dies, also by SIGKILL (rostest's time limit), where
    :meth:`NetnsHosts.close` never runs. ``ip netns exec`` execs the command in place, so the signal reaches
    roslaunch (or roscore), which shuts its nodes down; a worlds' bullet_sim left running would load every
    test after it. The parent is the thread that started the child: start hosts' processes from the main
    thread. A process started with SIGINT ignored (a shell's background job passes that on through exec) is
    only stopped once it installs a handler, as roslaunch and roscore do at their start."""
    die_with_parent(signal.SIGINT)


def _free_subnet() -> int:
    """A third octet k of 10.231.k.0/24 that no interface here uses yet."""
    used = set(int(k) for k in re.findall(r"inet 10\.231\.(\d+)\.", _ip("-o", "addr", "show", check=False).stdout))
    for k in [os.getpid() % 250] + list(range(250)):
        if k not in used:
            return k
    raise RuntimeError("no free 10.231.k.0/24 subnet")


class NetnsHosts:
    """``count`` namespace hosts on one bridge; host 0 is the first address (the learner host in our tests)."""

    def __init__(self, count: int, work_dir: str):
        reason = unavailable()
        if reason:
            raise RuntimeError(reason)
        remove_stale()
        self.tag = f"{PREFIX}{os.getpid()}"
        self.work_dir = work_dir
        os.makedirs(work_dir, exist_ok=True)
        self.subnet = _free_subnet()
        self.bridge = f"{self.tag}br"
        self.names = [f"{self.tag}h{i}" for i in range(count)]
        self.addresses = [f"10.231.{self.subnet}.{i + 1}" for i in range(count)]
        self.outside = [f"{self.tag}v{i}" for i in range(count)]
        self.root_address = f"10.231.{self.subnet}.254"
        self._processes: List[subprocess.Popen] = []
        self._logs: List = []
        self._closed = False
        atexit.register(self.close)
        try:
            _ip("link", "add", self.bridge, "type", "bridge")
            _ip("addr", "add", f"{self.root_address}/24", "dev", self.bridge)
            _ip("link", "set", self.bridge, "up")
            for name, address, outside in zip(self.names, self.addresses, self.outside):
                _ip("netns", "add", name)
                _ip("link", "add", outside, "type", "veth", "peer", "name", f"{outside}p", "netns", name)
                _ip("link", "set", outside, "master", self.bridge)
                _ip("link", "set", outside, "up")
                _ip("-n", name, "link", "set", f"{outside}p", "name", INSIDE_IFNAME)
                _ip("-n", name, "addr", "add", f"{address}/24", "dev", INSIDE_IFNAME)
                _ip("-n", name, "link", "set", INSIDE_IFNAME, "up")
                _ip("-n", name, "link", "set", "lo", "up")
        except BaseException:
            self.close()
            raise

    def __len__(self) -> int:
        return len(self.names)

    # -- processes --------------------------------------------------------------------------------------
    def env(self, host: int, master_host: int = 0, port: int = 11311,
            extra: Optional[Mapping[str, str]] = None) -> Dict[str, str]:
        """The environment of a process on ``host`` that uses the master on ``master_host``."""
        env = dict(os.environ)
        env.pop("ROS_HOSTNAME", None)
        env.pop("ROS_NAMESPACE", None)
        env.update(ROS_IP=self.addresses[host], ROS_MASTER_URI=f"http://{self.addresses[master_host]}:{port}",
                   GLOO_SOCKET_IFNAME=INSIDE_IFNAME, ROS_HOME=os.path.join(self.work_dir, f"ros_home_{host}"),
                   ROS_LOG_DIR=os.path.join(self.work_dir, f"ros_log_{host}"), PYTHONUNBUFFERED="1")
        env.update(extra or {})
        return env

    def popen(self, host: int, command: Sequence[str], log_name: str,
              env: Optional[Mapping[str, str]] = None) -> subprocess.Popen:
        """Start ``command`` inside ``host``'s namespace, in its own session (so :meth:`stop` ends its children),
        its output in ``work_dir/log_name``."""
        log = open(os.path.join(self.work_dir, log_name), "w")
        self._logs.append(log)
        process = subprocess.Popen(["ip", "netns", "exec", self.names[host], *command], stdout=log,
                                   stderr=subprocess.STDOUT, env=dict(env or self.env(host)), start_new_session=True,
                                   preexec_fn=_interrupt_when_orphaned)
        self._processes.append(process)
        return process

    def run(self, host: int, command: Sequence[str], timeout: float = 30.0) -> subprocess.CompletedProcess:
        return subprocess.run(["ip", "netns", "exec", self.names[host], *command], capture_output=True, text=True,
                              timeout=timeout, env=self.env(host))

    # -- faults -------------------------------------------------------------------------------------------
    def link_down(self, host: int) -> None:
        _ip("link", "set", self.outside[host], "down")

    def link_up(self, host: int) -> None:
        _ip("link", "set", self.outside[host], "up")

    def reachable(self, host: int, port: int, timeout: float = 1.0) -> bool:
        """A TCP connection from the root namespace to ``host:port`` (Debian 12 has no ping)."""
        try:
            with socket.create_connection((self.addresses[host], port), timeout):
                return True
        except OSError:
            return False

    # -- clean-up -------------------------------------------------------------------------------------------
    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        for process in reversed(self._processes):
            # More than roslaunch's own escalation (SIGINT, 15 s, SIGTERM, 2 s, SIGKILL): roslaunch starts each
            # node in a session of its own, so a SIGKILL to roslaunch's session before it escalated left a node
            # that hung in its shutdown running (a bullet_sim after remote_three_hosts.test, seen in CI).
            stop_group(process, 20.0)
        for log in self._logs:
            log.close()
        for name in self.names:
            _ip("netns", "del", name, check=False)  # its veth end goes with it, and so the outside end
        _ip("link", "del", self.bridge, check=False)
        deadline = time.monotonic() + 5
        while self.bridge in _ip("-o", "link", "show", check=False).stdout and time.monotonic() < deadline:
            time.sleep(0.1)

    def __enter__(self) -> "NetnsHosts":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
