"""The web node: ``roslaunch tf_node web.launch`` (scripts/tf_node_web). The only rospy code of the page.

It reads tf_node's ``transfer.files`` from the parameter server, subscribes to tf_node's topics (and the
world's odometry or camera, and /rosout for the log) into a :class:`Hub`, and serves the page with
uvicorn in the main thread; rospy's callbacks run in rospy's own threads (no spin needed), as nicegui #2356
advises for a ROS node beside a web server.
"""
from __future__ import annotations

import os
import socket
import sys
import tempfile
import threading
from typing import IO, Any, Dict, List, Optional, Tuple

import rosgraph.names
import rospy
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Log
from sensor_msgs.msg import Image
from std_msgs.msg import Float32, UInt32, UInt64
from std_srvs.srv import Empty, Trigger

from tf_node.msg import ActorTiming, LearnerStats, NodeStatus, TFError
from tf_node.srv import Checkpoint
from tf_node.typed_config import ConfigError
from tf_node.web.checkpoints import CheckpointFolder
from tf_node.web.config import WebConfig, load_web_config
from tf_node.web.files import TfFiles
from tf_node.web.hub import Hub, status_dict
from tf_node.web.security import new_token

LEVELS = {Log.DEBUG: "debug", Log.INFO: "info", Log.WARN: "warn", Log.ERROR: "error", Log.FATAL: "fatal"}
SERVICE_TIMEOUT_S = 5.0


class RosCommands:
    """The page's buttons as service calls: tf_node's own, and the world's gazebo-like ones."""

    def __init__(self, node: str, world: str):
        self._services: Dict[str, Tuple[str, type]] = {
            "start_learning": (f"{node}/start_learning", Trigger),
            "stop_learning": (f"{node}/stop_learning", Trigger),
            "reload": (f"{node}/reload_transfer_functions", Trigger),
            "save_checkpoint": (f"{node}/save_checkpoint", Checkpoint),
            "load_checkpoint": (f"{node}/load_checkpoint", Checkpoint)}
        if world:
            world = world.rstrip("/")
            self._services.update({"pause": (f"{world}/pause_physics", Empty),
                                   "unpause": (f"{world}/unpause_physics", Empty),
                                   "reset": (f"{world}/reset_world", Empty)})
        self._proxies: Dict[str, rospy.ServiceProxy] = {}
        self._lock = threading.Lock()

    def names(self) -> List[str]:
        return list(self._services)

    def call(self, name: str, path: str) -> Tuple[bool, str]:
        service, srv_type = self._services[name]
        try:
            rospy.wait_for_service(service, SERVICE_TIMEOUT_S)
            with self._lock:
                proxy = self._proxies.setdefault(name, rospy.ServiceProxy(service, srv_type))
            if srv_type is Checkpoint:
                response = proxy(path=path)
                return response.success, response.message
            if srv_type is Empty:
                proxy()
                return True, f"{service}: done"
            response = proxy()
            return response.success, response.message
        except (rospy.ROSException, rospy.ServiceException) as error:
            rospy.logwarn(f"tf_node_web: {service}: {error}")
            return False, f"{service}: {error}"


class WebBridge:
    """tf_node's topics into the hub."""

    def __init__(self, config: WebConfig, hub: Hub):
        self.config, self.hub = config, hub
        node = config.node
        value = hub.on_value
        self._subscribers = [
            rospy.Subscriber(f"{node}/status", NodeStatus, self._on_status, queue_size=10),
            rospy.Subscriber(f"{node}/tf_errors", TFError, self._on_error, queue_size=100),
            rospy.Subscriber(f"{node}/loss", Float32, lambda m: value("loss", m.data), queue_size=10),
            rospy.Subscriber(f"{node}/test_loss", Float32, lambda m: value("test_loss", m.data), queue_size=10),
            rospy.Subscriber(f"{node}/replay_size", UInt32, lambda m: value("replay_size", m.data), queue_size=10),
            rospy.Subscriber(f"{node}/parameter_version", UInt64,
                             lambda m: value("parameter_version", m.data), queue_size=10),
            rospy.Subscriber(f"{node}/actor_timing", ActorTiming, self._on_timing, queue_size=10),
            rospy.Subscriber(f"{node}/learner_stats", LearnerStats, self._on_learner, queue_size=10),
            rospy.Subscriber(f"{node}/episode_return", Float32, lambda m: value("episode_return", m.data),
                             queue_size=10),
            rospy.Subscriber(f"{node}/success_rate", Float32, lambda m: value("success_rate", m.data),
                             queue_size=10),
            # /rosout, not /rosout_agg: every node publishes there, with or without the rosout node (rostest
            # runs none)
            rospy.Subscriber("/rosout", Log, self._on_log, queue_size=100)]
        self._log_nodes = set(config.log_nodes or [node])
        self._updates: Dict[int, float] = {}
        if config.odom_topic:
            self._subscribers.append(rospy.Subscriber(config.odom_topic, Odometry, self._on_odom, queue_size=10))
        if config.camera_topic:
            # queue 1 and a large buffer: only the newest frame matters
            self._subscribers.append(rospy.Subscriber(config.camera_topic, Image, self._on_image, queue_size=1,
                                                      buff_size=1 << 22))

    def _on_status(self, msg: NodeStatus) -> None:
        self.hub.on_status(status_dict((k, getattr(msg, k)) for k in msg.__slots__ if k != "header"))

    def _on_error(self, msg: TFError) -> None:
        self.hub.on_tf_error(msg.file, msg.function, msg.line, msg.offset, msg.kind, msg.severity, msg.message)

    def _on_timing(self, msg: ActorTiming) -> None:
        if msg.actor == 0:  # the plot shows actor 0, as the benchmark reports
            self.hub.on_value("loop_median_ms", msg.loop_ms_median)
            self.hub.on_value("loop_p99_ms", msg.loop_ms_p99)

    def _on_learner(self, msg: LearnerStats) -> None:
        # one message per learner per stats period: the plot gets the sum once learner 0 comes round again
        if msg.learner == 0 and self._updates:
            self.hub.on_value("updates_per_s", sum(self._updates.values()))
            self._updates.clear()
        self._updates[msg.learner] = msg.updates_per_s

    def _on_log(self, msg: Log) -> None:
        if msg.name in self._log_nodes:
            self.hub.on_log(LEVELS.get(msg.level, str(msg.level)), msg.name, msg.msg, msg.header.stamp.to_sec())

    def _on_odom(self, msg: Odometry) -> None:
        p = msg.pose.pose.position
        self.hub.on_pose(p.x, p.y)

    def _on_image(self, msg: Image) -> None:
        if msg.encoding != "rgb8" or len(msg.data) != msg.height * msg.width * 3:
            return  # only rgb8 frames are shown (the bullet UR10's camera/image_raw)
        self.hub.on_camera(msg.width, msg.height, bytes(msg.data))


def tf_files_of(node: str) -> TfFiles:
    """tf_node's ``transfer.files``, resolved as tf_node resolves them (its ``config_file`` param gives the
    directory relative names start from)."""
    files = rospy.get_param(f"{node}/transfer/files", None)
    if files is None:
        raise ConfigError(f"{node}/transfer/files: no such parameter (is tf_node {node} launched?)")
    if not isinstance(files, list) or not all(isinstance(f, str) for f in files):
        raise ConfigError(f"{node}/transfer/files: a list of file names, got {files!r}")
    config_file = rospy.get_param(f"{node}/config_file", "")
    return TfFiles(files, os.path.dirname(os.path.abspath(config_file)) if config_file else "")


def checkpoints_of(node: str) -> CheckpointFolder:
    """The folder of tf_node's ``checkpoint_path``, resolved as tf_node resolves it (against its config file's
    folder; without one, against the working directory, which roslaunch makes ROS_HOME for both nodes)."""
    from tf_node.config import NodeConfig

    path = rospy.get_param(f"{node}/checkpoint_path", NodeConfig.checkpoint_path)
    if not isinstance(path, str) or not path:
        raise ConfigError(f"{node}/checkpoint_path: a file name, got {path!r}")
    config_file = rospy.get_param(f"{node}/config_file", "")
    config_dir = os.path.dirname(os.path.abspath(config_file)) if config_file else ""
    return CheckpointFolder(os.path.abspath(NodeConfig(config_dir=config_dir).resolve(path)))


def url_folder() -> str:
    """Where the token URL is written: ``<ROS_HOME>/tf_node_web/`` (mode 0700)."""
    import rospkg

    return os.path.join(rospkg.get_ros_home(), "tf_node_web")


def announce(config: WebConfig, token: str, files: TfFiles, folder: str,
             terminal: Optional[IO[str]] = None) -> Tuple[str, str]:
    """Tell the user where the page is without putting its token in a log anyone can read (rosout, the node's
    log and roslaunch's captured output are mode 0644), as Jupyter does: the token URL goes to a file of mode
    0600 (``folder/page-PORT.url``) and to stdout when stdout is a terminal (roslaunch's output="screen").
    Returns (the line for the ROS log, without the token; the file)."""
    terminal = sys.stdout if terminal is None else terminal
    # a wildcard bind is reached (and its Host allowed) as 127.0.0.1, as Jupyter prints it
    host = {"0.0.0.0": "127.0.0.1", "": "127.0.0.1", "::": "[::1]"}.get(config.host, config.host)
    base = f"http://{f'[{host}]' if ':' in host and not host.startswith('[') else host}:{config.port}/"
    url = f"{base}?token={token}"
    os.makedirs(folder, mode=0o700, exist_ok=True)
    os.chmod(folder, 0o700)
    path = os.path.join(folder, f"page-{config.port}.url")
    fd, temp = tempfile.mkstemp(prefix=".page-", dir=folder)  # created 0600
    try:
        with os.fdopen(fd, "w") as stream:
            stream.write(url + "\n")
        os.chmod(temp, 0o600)
        os.replace(temp, path)
    except BaseException:
        if os.path.exists(temp):
            os.unlink(temp)
        raise
    what = f"the page of {config.node} (files: {', '.join(f.name for f in files.listing())})"
    shown = terminal.isatty()
    if shown:
        print(f"tf_node_web: {what} is at {url}", file=terminal, flush=True)
    return (f"tf_node_web: {what} is at {base} : its token URL is "
            f"{'on the terminal that started it and ' if shown else ''}in {path} (mode 0600)"), path


def name_in_use(name: str) -> Optional[str]:
    """The URI of a running node already registered as ``name``, or None. rospy.init_node under a taken name
    makes the master shut the other node's ROS side down (a second page beside a first): checked first."""
    import xmlrpc.client

    import rosgraph

    try:
        uri = rosgraph.Master("/tf_node_web_probe").lookupNode(name)
    except Exception:  # noqa: BLE001 - not registered, or no master yet (init_node waits for it as usual)
        return None

    class Transport(xmlrpc.client.Transport):
        def make_connection(self, host):
            connection = super().make_connection(host)
            connection.timeout = 2.0
            return connection
    try:
        code, _, _ = xmlrpc.client.ServerProxy(uri, transport=Transport()).getPid("/tf_node_web_probe")
    except Exception:  # noqa: BLE001 - a stale registration: its node is gone
        return None
    return uri if code == 1 else None


def bind(host: str, port: int) -> socket.socket:
    """The page's listening socket (as uvicorn binds it), or OSError."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    listener = socket.socket(family, socket.SOCK_STREAM, socket.IPPROTO_TCP)
    listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        listener.bind((host, port))
    except OSError:
        listener.close()
        raise
    return listener


def world_facts(config: WebConfig) -> Dict[str, Any]:
    facts: Dict[str, Any] = {"camera": bool(config.camera_topic), "top_view": bool(config.odom_topic),
                             "cycle": []}
    if config.limit_cycle_mu > 0:
        from tf_node.studies.vdp.oscillator import limit_cycle  # numpy only

        cycle = limit_cycle(config.limit_cycle_mu)
        step = max(1, len(cycle) // 400)
        facts["cycle"] = [[round(float(x), 4), round(float(y), 4)] for x, y in cycle[::step]]
    return facts


def main(argv=None) -> None:
    import uvicorn

    from tf_node.web.app import build_app

    # web.launch names the node by its port (tf_node_web_8765), so pages on two ports never share a name; a
    # node already running under this name (a second page on the same port) is left alone: this one stops.
    mappings = rosgraph.names.load_mappings(sys.argv)
    if "__name" in mappings:
        name = rosgraph.names.ns_join(rosgraph.names.get_ros_namespace(argv=sys.argv), mappings["__name"])
        running = name_in_use(name)
        if running:
            sys.stderr.write(f"tf_node_web: a node named {name} already runs ({running}): another page on this "
                             "port? Not started (its ROS side would be shut down by the master)\n")
            sys.exit(1)
    # uvicorn owns SIGINT/SIGTERM (roslaunch's stop); rospy is told to shut down after it returns. Run without
    # a name (rosrun), the node is anonymous.
    rospy.init_node("tf_node_web", anonymous=True, disable_signals=True)
    try:
        config = load_web_config(rospy.get_param("~", {}))
        files = tf_files_of(config.node)
        checkpoints = checkpoints_of(config.node)
    except (ConfigError, FileNotFoundError) as error:
        rospy.logfatal(f"tf_node_web: bad configuration: {error}")
        sys.exit(2)
    hub = Hub(files.name_of, max_points=config.max_points, names_by_base=files.names_by_base)
    hub.world = world_facts(config)
    # The master shuts this node's ROS side down when another registers its name, or on rosnode kill: the
    # server goes on, so the page must say that what it shows is frozen.
    rospy.core.add_preshutdown_hook(hub.on_ros_down)
    WebBridge(config, hub)
    token = config.token or new_token()
    try:
        app = build_app(config, files, hub, RosCommands(config.node, config.world), token, checkpoints)
    except FileNotFoundError as error:
        rospy.logfatal(f"tf_node_web: {error}")
        sys.exit(2)
    # Bound before the URL is announced: a page that cannot have its port leaves the running page's file alone.
    try:
        listener = bind(config.host, config.port)
    except OSError as error:
        rospy.logfatal(f"tf_node_web: could not serve on {config.host}:{config.port}: {error.strerror} "
                       "(another page on this port? web.launch port:=...)")
        rospy.signal_shutdown("tf_node_web: port in use")
        sys.exit(1)
    line, url_file = announce(config, token, files, url_folder())
    rospy.loginfo(line)
    server = uvicorn.Server(uvicorn.Config(app, host=config.host, port=config.port, log_level="warning",
                                           ws="websockets", lifespan="off"))
    try:
        server.run(sockets=[listener])
    except KeyboardInterrupt:  # roslaunch's SIGINT: uvicorn has closed its connections; no traceback to print
        pass
    finally:
        rospy.signal_shutdown("tf_node_web stopped")
        if os.path.exists(url_file):
            os.unlink(url_file)
    if not server.started:
        rospy.logfatal(f"tf_node_web: could not serve on {config.host}:{config.port} (in use?)")
        sys.exit(1)
