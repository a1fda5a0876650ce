"""The web node: ``roslaunch tf_node web.launch`` (scripts/tf_node_web). The only rospy code of the page.

It reads tf_node's ``transfer.files`` from the parameter server, subscribes to tf_node's topics (and the
world's odometry or camera, and /rosout for the log) into a :class:`Hub`, and serves the page with
uvicorn in the main thread; rospy's callbacks run in rospy's own threads (no spin needed), as nicegui #2356
advises for a ROS node beside a web server.
"""
from __future__ import annotations

import os
import sys
import threading
from typing import Any, Dict, List, Tuple

import rospy
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Log
from sensor_msgs.msg import Image
from std_msgs.msg import Float32, UInt32, UInt64
from std_srvs.srv import Empty, Trigger

from tf_node.msg import ActorTiming, LearnerStats, NodeStatus, TFError
from tf_node.srv import Checkpoint
from tf_node.typed_config import ConfigError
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

    # uvicorn owns SIGINT/SIGTERM (roslaunch's stop); rospy is told to shut down after it returns.
    rospy.init_node("tf_node_web", disable_signals=True)
    try:
        config = load_web_config(rospy.get_param("~", {}))
        files = tf_files_of(config.node)
    except (ConfigError, FileNotFoundError) as error:
        rospy.logfatal(f"tf_node_web: bad configuration: {error}")
        sys.exit(2)
    hub = Hub(files.name_of, max_points=config.max_points, names_by_base=files.names_by_base)
    hub.world = world_facts(config)
    WebBridge(config, hub)
    token = config.token or new_token()
    try:
        app = build_app(config, files, hub, RosCommands(config.node, config.world), token)
    except FileNotFoundError as error:
        rospy.logfatal(f"tf_node_web: {error}")
        sys.exit(2)
    rospy.loginfo(f"tf_node_web: the page of {config.node} (files: {', '.join(f.name for f in files.listing())}) "
                  f"is at http://{config.host}:{config.port}/?token={token}")
    server = uvicorn.Server(uvicorn.Config(app, host=config.host, port=config.port, log_level="warning",
                                           ws="websockets", lifespan="off"))
    try:
        server.run()
    except KeyboardInterrupt:  # roslaunch's SIGINT: uvicorn has closed its connections; no traceback to print
        pass
    finally:
        rospy.signal_shutdown("tf_node_web stopped")
    if not server.started:
        rospy.logfatal(f"tf_node_web: could not serve on {config.host}:{config.port} (in use?)")
        sys.exit(1)
