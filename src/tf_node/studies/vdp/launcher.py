"""Running the study's stages through roslaunch: a private ROS master, launch files, service calls.

Every stage runs real nodes (tf_node, the bullet world, the VDP relay) started by ``roslaunch`` against a
master that this process starts on a free port, so that the study never collides with another master
(a developer's roscore, a rostest). :class:`RosSession` owns that master and this process's rospy client.
"""
from __future__ import annotations

import contextlib
import glob
import os
import re
import subprocess
import tempfile
import time
from typing import Any, Callable, Dict, Iterator, Mapping, Optional

import yaml

from tf_node.config import merge
from tf_node.processes import stop_group
from tf_node.ros.master import PrivateMaster

PACKAGE_DIR = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(
    os.path.realpath(__file__))))))
"""The tf_node package root (config/, launch/, transfer_functions/)."""


_CALLER_ID = "/study"
"""Who asks, in the master and slave API calls made here (the APIs only record it)."""


class StageError(RuntimeError):
    """A stage did not finish (node died, deadline passed); the message names the log file."""


def package_path(*parts: str) -> str:
    return os.path.join(PACKAGE_DIR, *parts)


def write_node_config(base_file: str, overrides: Mapping[str, Any], path: str) -> str:
    """The tf_node config ``base_file`` with ``overrides`` merged in, written to ``path`` (one per trial).

    Relative paths of the base file are made absolute first, since the copy lives in another folder, and its
    ``make_data`` is left out.
    """
    with open(base_file) as stream:
        values = yaml.safe_load(stream) or {}
    base_dir = os.path.dirname(os.path.abspath(base_file))
    for section, key in (("offline", "dataset"), ("offline", "test_dataset"), ("offline", "log_csv"),
                         ("evaluation", "dataset"), ("evaluation", "log_csv")):
        value = values.get(section, {}).get(key)
        if value and not os.path.isabs(value):
            values[section][key] = os.path.normpath(os.path.join(base_dir, value))
    for key in ("checkpoint_path", "load_checkpoint", "timing_log"):
        if values.get(key) and not os.path.isabs(values[key]):
            values[key] = os.path.normpath(os.path.join(base_dir, values[key]))
    # The studies make their own data sets (into their work_dir) before any trial; a copy's make_data would
    # make the base file's ones, relative to the copy's folder.
    values.pop("make_data", None)
    values = merge(values, overrides)
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with open(path, "w") as stream:
        yaml.safe_dump(values, stream, sort_keys=False)
    return path


ANSI = re.compile(r"\x1b\[[0-9;]*m")
EXIT_LINES = (
    # roslaunch's console, for a node that ended by itself: required, or not
    re.compile(r"REQUIRED process \[(?P<name>[^\]]+)\] has died!\s*process has (?:finished (?P<clean>cleanly)|"
               r"died \[pid \d+, exit code (?P<code>-?\d+)|died without exit code)"),
    re.compile(r"\[(?P<name>[^\]\s]+)\] process has (?:finished (?P<clean>cleanly)|died \[pid \d+, exit code "
               r"(?P<code>-?\d+)|died without exit code)"),
    # roslaunch's own log file, for a node it stopped at its shutdown
    re.compile(r"process\[(?P<name>[^\]]+)\]: (?:SIGINT|SIGTERM) killed with return value (?P<code>-?\d+)"),
)
STARTED = re.compile(r"process\[(?P<name>[^\]]+)\]: started with pid \[\d+\]")


def node_exit_codes(console: str, roslaunch_log: str = "") -> Dict[str, Optional[int]]:
    """The exit code of each process roslaunch started (``tf_node-3``, ``husky/bullet_sim-1``: its names), from
    its console output and its own log file; None for a process whose end neither records (roslaunch killed
    first, or still running). roslaunch itself exits 0 whatever its nodes did, so this is where a node's
    failure shows: a required node that ends prints ``REQUIRED process [tf_node-3] has died!`` and then
    ``process has finished cleanly`` (exit 0, a batch run's normal end) or ``process has died [pid .., exit
    code -6, ..]``; a node roslaunch stops at its shutdown has ``SIGINT killed with return value 0`` in the log
    file."""
    text = ANSI.sub("", console)
    codes: Dict[str, Optional[int]] = {m.group("name"): None for m in STARTED.finditer(text)}
    for source in (text, roslaunch_log):
        for pattern in EXIT_LINES:
            for match in pattern.finditer(source):
                groups = match.groupdict()
                code = 0 if groups.get("clean") else (int(groups["code"]) if groups.get("code") else None)
                if codes.get(match.group("name")) is None:
                    codes[match.group("name")] = code
    return codes


def is_node(process_name: str, node: str) -> bool:
    """Whether roslaunch's process name (``tf_node-3``, ``robot0/tf_node-2``) is node ``node``'s."""
    base = process_name.rsplit("-", 1)[0] if re.search(r"-\d+$", process_name) else process_name
    return base.split("/")[-1] == node


def roslaunch_log_text(ros_log_dir: str, pid: int) -> str:
    """roslaunch's own log file (``ROS_LOG_DIR/<run id>/roslaunch-<host>-<pid>.log``), '' when there is none."""
    seen, texts = set(), []
    for path in glob.glob(os.path.join(ros_log_dir, "*", f"roslaunch-*-{pid}.log")):
        real = os.path.realpath(path)
        if real not in seen:
            seen.add(real)
            with open(real, errors="replace") as stream:
                texts.append(stream.read())
    return "\n".join(texts)


def check_node_exit(console: str, roslaunch_log: str, node: str, where: str) -> Optional[int]:
    """tf_node's (``node``'s) exit code in a launch that has ended: StageError unless every process of that node
    exited 0; None when the launch started no such node (issue #28, item 12: roslaunch returned 0 while tf_node
    had aborted at exit with -6, and no study noticed)."""
    codes = {name: code for name, code in node_exit_codes(console, roslaunch_log).items() if is_node(name, node)}
    bad = {name: code for name, code in codes.items() if code != 0}
    if bad:
        said = ", ".join(f"{name}: {'no exit code recorded' if code is None else f'exit code {code}'}"
                         for name, code in sorted(bad.items()))
        raise StageError(f"{node} did not end cleanly ({said}; {where})")
    return 0 if codes else None


class Launch:
    """One ``roslaunch tf_node FILE args...`` child process, its output in ``log_path``."""

    def __init__(self, launch_file: str, args: Mapping[str, Any], log_path: str, env: Mapping[str, str]):
        self.log_path = log_path
        self.ros_log_dir = env.get("ROS_LOG_DIR") or (os.path.join(env["ROS_HOME"], "log") if env.get("ROS_HOME")
                                                      else os.path.expanduser("~/.ros/log"))
        os.makedirs(os.path.dirname(os.path.abspath(log_path)), exist_ok=True)
        self._log = open(log_path, "w")
        command = ["roslaunch", "--wait", "tf_node", launch_file]
        command += [f"{k}:={_arg(v)}" for k, v in args.items()]
        self._log.write(" ".join(command) + "\n")
        self._log.flush()
        self.process = subprocess.Popen(command, stdout=self._log, stderr=subprocess.STDOUT, env=dict(env),
                                        start_new_session=True)

    def alive(self) -> bool:
        return self.process.poll() is None

    def check_exit(self, node: str = "tf_node") -> Optional[int]:
        """After :meth:`stop`: StageError unless ``node`` (every process of it) exited 0, see
        :func:`check_node_exit`; None when the launch started no such node."""
        with open(self.log_path, errors="replace") as stream:
            console = stream.read()
        ros_log = roslaunch_log_text(self.ros_log_dir, self.process.pid) if self.ros_log_dir else ""
        return check_node_exit(console, ros_log, node, f"{self.log_path}:\n{self.tail()}")

    def stop(self, timeout: float = 15.0) -> None:
        """SIGINT (roslaunch shuts its nodes down in order), then SIGKILL of the group if it hangs."""
        stop_group(self.process, timeout)
        self._log.close()

    def tail(self, lines: int = 25) -> str:
        if not self._log.closed:
            self._log.flush()
        with open(self.log_path, errors="replace") as stream:
            return "".join(stream.readlines()[-lines:])


def _arg(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return yaml.safe_dump(list(value), default_flow_style=True).strip()
    return str(value)


class RosSession:
    """A private master (:class:`tf_node.ros.master.PrivateMaster`) and this process's rospy node, named
    ``node_name`` (anonymous: a study's own client)."""

    def __init__(self, work_dir: str, node_name: str = "vdp_study"):
        self.work_dir = work_dir
        try:
            self.master = PrivateMaster(work_dir)
        except RuntimeError as error:
            raise StageError(str(error)) from error
        import rospy
        rospy.init_node(node_name, anonymous=True, disable_signals=True)

    @contextlib.contextmanager
    def launch(self, launch_file: str, args: Mapping[str, Any], log_name: str) -> Iterator[Launch]:
        running = Launch(launch_file, args, os.path.join(self.work_dir, "logs", log_name), self.master.env)
        try:
            yield running
        finally:
            running.stop()
            self.clear_global_params()
        running.check_exit()  # reached only when the stage itself went well: tf_node must have exited 0 too

    def clear_global_params(self) -> None:
        """Drop ``/use_sim_time`` after a stage: the world's launch files set it, but vdp_offline.launch (no world)
        does not, and its tf_node must not wait for a /clock nobody publishes. What a stage's launch put under a
        node's ``~`` needs no clearing: every node of launch/ has ``clear_params="true"`` (issue #28, item 10;
        the study deleted /tf_node, /husky and /bullet_sim here before)."""
        import rosgraph
        with contextlib.suppress(Exception):
            rosgraph.Master(_CALLER_ID).deleteParam("/use_sim_time")

    def close(self) -> None:
        import rospy
        rospy.signal_shutdown("study done")
        self.master.close()

    def __enter__(self) -> "RosSession":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def wait_until(condition: Callable[[], Any], timeout: float, what: str, launch: Optional[Launch] = None,
               period: float = 0.1) -> Any:
    """Poll ``condition`` until it returns a true value; StageError (with the launch log's tail) otherwise."""
    deadline = time.monotonic() + timeout
    while True:
        value = condition()
        if value:
            return value
        if launch is not None and not launch.alive():
            raise StageError(f"{what}: roslaunch exited ({launch.log_path}):\n{launch.tail()}")
        if time.monotonic() > deadline:
            tail = f" ({launch.log_path}):\n{launch.tail()}" if launch is not None else ""
            raise StageError(f"{what}: not done after {timeout:.0f} s{tail}")
        time.sleep(period)


def call_service(name: str, service_class: type, timeout: float = 5.0, **request: Any) -> Any:
    """Call a ROS service once it exists; ``None`` when it does not appear within ``timeout``."""
    import rospy
    try:
        rospy.wait_for_service(name, timeout)
    except rospy.ROSException:
        return None
    return rospy.ServiceProxy(name, service_class)(**request)


def connected(publisher_node: str, topic: str, subscriber_node: str) -> bool:
    """Whether ``publisher_node`` has an established connection to ``subscriber_node`` on ``topic``.

    Asks the publisher itself (its slave API's getBusInfo, as ``rosnode info`` does): the master only knows who
    registered, not whose TCP connection is up. rospy adds a publisher's outbound connection after the handshake,
    so a message published from then on reaches that subscriber.
    """
    import xmlrpc.client

    import rosgraph
    import rosnode
    try:
        uri = rosnode.get_api_uri(rosgraph.Master(_CALLER_ID), publisher_node, skip_cache=True)
        if not uri:
            return False
        code, _, info = xmlrpc.client.ServerProxy(uri).getBusInfo(_CALLER_ID)
    except Exception:  # the node is not up (yet)
        return False
    return code == 1 and any(c[2] == "o" and c[4] == topic and c[1] == subscriber_node and c[5] for c in info)


def start_lockstep_world(links, world_ns: str, launch: Launch, timeout: float = 120.0) -> None:
    """Unpause the lockstep world in ``world_ns`` (started with ``paused:=true``) once every link is connected.

    ``links``: (publisher node, topic, subscriber node) for every hop of the control loop. The world then
    publishes its first observation into connections that are all up: nothing is lost, nothing answered twice,
    and with ``lockstep_timeout: 0`` nothing advances unanswered, so a seed repeats the run exactly.
    """
    from std_srvs.srv import Empty

    wait_until(lambda: all(connected(*link) for link in links), timeout, "lockstep loop connections", launch)
    if call_service(f"{world_ns}/unpause_physics", Empty, timeout=timeout) is None:
        raise StageError(f"{world_ns}/unpause_physics did not appear ({launch.log_path}):\n{launch.tail()}")


def husky_loop_links(ns: str = "/husky", node: str = "/tf_node", odom_to_relay: bool = False):
    """The hops of the VDP loop: world odom -> tf_node cmd_vel -> relay cmd_vel_applied -> world."""
    world, relay = f"{ns}/bullet_sim", f"{ns}/vdp_explorer"
    links = [(world, f"{ns}/odom", node), (node, f"{ns}/cmd_vel", relay), (relay, f"{ns}/cmd_vel_applied", world)]
    if odom_to_relay:
        links.append((world, f"{ns}/odom", relay))
    return links


def temp_dir(parent: str, prefix: str) -> str:
    os.makedirs(parent, exist_ok=True)
    return tempfile.mkdtemp(prefix=prefix, dir=parent)


Config = Dict[str, Any]
