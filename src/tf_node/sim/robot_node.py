"""rospy wrapper of the generic bullet world (``scripts/bullet_world``, ``launch/robot_world.launch``).

Names are those a Gazebo user already has: per robot namespace, ``robot_description``, the controllers'
parameters and topics (``<controller>/command``, ``<controller>/cmd_vel``, ``joint_states``...) and the sensors'
topics; per world, Gazebo's services (``get_model_state``, ``spawn_model``, ``apply_body_wrench``...) and /clock.
The world node runs in the robot's namespace. With ``world_name`` set, the first such node hosts the world and
advertises ``/<world_name>/spawn_robot``; a later one with the same ``world_name`` hands its robot to that host
and stays up as its handle (its end takes the robot out), so two launches put two robots into one world.
"""
from __future__ import annotations

import collections
import sys
import threading
import time
from typing import Any, Deque, Dict, List, Tuple

import pybullet
import rospy
import tf2_ros
from geometry_msgs.msg import TransformStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Image
from std_srvs.srv import Empty, EmptyResponse

from tf_node.msg import LinkState
from tf_node.ros import signals
from tf_node.srv import (ApplyBodyWrench, ApplyBodyWrenchResponse, DeleteModel, DeleteModelResponse, GetLinkState,
                         GetLinkStateResponse, GetModelState, GetModelStateResponse, SetLinkState,
                         SetLinkStateResponse, SetModelConfiguration, SetModelConfigurationResponse, SetModelState,
                         SetModelStateResponse, SpawnModel, SpawnModelResponse, SpawnRobot, SpawnRobotRequest,
                         SpawnRobotResponse, StepWorld, StepWorldResponse)

from . import outputs as out
from .controllers import CommandError, ControllerError
from .description import DescriptionError
from .lockstep import SimLoop
from .node_params import config_from_params, read_description, spec_from_params, spec_from_request
from .params import ParamError
from .robot import RobotError
from .robot_world import WORLD_FRAME, RobotWorld
from .ros_messages import COMMAND_TYPES, command_value, pose_msg, to_message, transform_msg, vector_msg
from .scene import RobotSpec, RobotWorldConfig
from .sensors import SensorError
from .trajectory import TrajectoryError
from .world import WorldError
from tf_node.typed_config import ConfigError

START_ERRORS = (ConfigError, ControllerError, DescriptionError, ParamError, RobotError, SensorError, WorldError)
"""What a bad world file, URDF or controller YAML raises at start: the node logs it and exits 2."""


class _LatestToNewcomers(rospy.SubscribeListener):
    """Lockstep: a subscriber that connects while the world waits for an answer gets the latest message of the
    topic, on its connection only (the others have it already). Without it a lockstep world and a controller
    that restarted (either of them) would each wait for the other forever."""

    def __init__(self, node: "RobotWorldNode", topic: str):
        super().__init__()
        self.node = node
        self.topic = topic

    def peer_subscribe(self, topic_name, topic_publish, peer_publish):
        msg = self.node.latest.get(self.topic)
        if msg is not None and self.node.loop.awaiting_answer:
            peer_publish(msg)
            self.node.handed_to_newcomers += 1


class RobotWorldNode:
    """Topics, tf, services and /clock around one RobotWorld and its SimLoop."""

    def __init__(self, world: RobotWorld, services_ns: str):
        self.world = world
        self.config: RobotWorldConfig = world.config
        self.lock = threading.RLock()
        self._pending: Deque[Tuple[str, str, str, Any]] = collections.deque()
        self._subscribers: Dict[str, List[rospy.Subscriber]] = {}
        """Model name -> its controllers' command subscribers."""
        self._publishers: Dict[str, rospy.Publisher] = {}
        self.latest: Dict[str, Any] = {}
        self.handed_to_newcomers = 0
        self.commands_rejected = 0
        self._last_observation: List[Tuple[rospy.Publisher, Any]] = []
        self._last_stamp = None
        self._last_tf_stamp = None
        self.loop = SimLoop(world, self.publish, self.apply_commands, self.lock,
                            command_connections=self._command_connections)
        self.tf = tf2_ros.TransformBroadcaster()
        self.static_tf = tf2_ros.StaticTransformBroadcaster()
        self._static: Dict[Tuple[str, str], TransformStamped] = {}
        self.clock_pub = rospy.Publisher("/clock", Clock, queue_size=10) if self.config.publish_clock else None
        for name in world.robots:
            self._subscribe(name)
        self._advertise()
        self._send_static()
        ns = services_ns.rstrip("/") + "/"
        for name, srv, handler in (
                ("reset_world", Empty, self._srv_reset), ("reset_simulation", Empty, self._srv_reset),
                ("pause_physics", Empty, self._srv_pause), ("unpause_physics", Empty, self._srv_unpause),
                ("get_model_state", GetModelState, self._srv_get_model_state),
                ("set_model_state", SetModelState, self._srv_set_model_state),
                ("set_model_configuration", SetModelConfiguration, self._srv_set_model_configuration),
                ("get_link_state", GetLinkState, self._srv_get_link_state),
                ("set_link_state", SetLinkState, self._srv_set_link_state),
                ("apply_body_wrench", ApplyBodyWrench, self._srv_apply_body_wrench),
                ("spawn_model", SpawnModel, self._srv_spawn_model),
                ("spawn_urdf_model", SpawnModel, self._srv_spawn_model),
                ("delete_model", DeleteModel, self._srv_delete_model),
                ("step_world", StepWorld, self._srv_step_world),
                ("spawn_robot", SpawnRobot, self._srv_spawn_robot)):
            rospy.Service(ns + name, srv, self._guarded(handler))
        self.closed = False
        """Set (under the lock) when the world is closed: services that come in while rospy winds down (a
        joining robot's delete_model at the end of a launch) are answered with an error, not a traceback."""

    def _guarded(self, handler):
        def guarded(req):
            if self.closed:
                raise rospy.ServiceException("the world has stopped")
            return handler(req)
        return guarded

    def close(self) -> None:
        with self.lock:
            self.closed = True
            self.world.close()

    # ------------------------------------------------------------------------------------------ commands
    def _subscribe(self, model: str) -> None:
        entry = self.world.robots[model]
        subscribers = []
        for controller in entry.controllers.controllers.values():
            for topic, kind in controller.commands.items():
                name = f"{entry.spec.namespace.rstrip('/')}/{controller.name}/{topic}"
                subscribers.append(rospy.Subscriber(
                    name, COMMAND_TYPES[kind], self._on_command, callback_args=(model, controller.name, topic, kind),
                    queue_size=10))
        self._subscribers[model] = subscribers

    def _unsubscribe(self, model: str) -> None:
        for subscriber in self._subscribers.pop(model, []):
            subscriber.unregister()

    def _on_command(self, msg, args) -> None:
        model, controller, topic, kind = args
        try:
            value = command_value(kind, msg)
        except (TrajectoryError, ValueError) as exc:
            self._reject(f"{controller}/{topic}", exc)
            return
        self._pending.append((model, controller, topic, value))
        self.loop.notify_command()

    def _reject(self, where: str, exc: Exception) -> None:
        self.commands_rejected += 1
        if self.commands_rejected <= 10 or self.commands_rejected % 100 == 0:  # a flood must not flood the log
            rospy.logerr("%s: command ignored (%d so far): %s", where, self.commands_rejected, exc)

    def apply_commands(self) -> None:
        """Queued commands in arrival order (loop thread, under the lock); bad ones are logged and ignored."""
        while self._pending:
            model, controller, topic, value = self._pending.popleft()
            try:
                self.world.command(model, controller, topic, value)
            except (CommandError, TrajectoryError, WorldError, RobotError) as exc:
                namespace = self.world.robots[model].spec.namespace if model in self.world.robots else model
                self._reject(f"{namespace.rstrip('/')}/{controller}/{topic}", exc)
        for event in self.world.events:
            rospy.logwarn("%s", event)
        self.world.events.clear()

    def _command_connections(self) -> frozenset:
        found = set()
        for subscribers in list(self._subscribers.values()):
            for subscriber in subscribers:
                for connection in list(getattr(subscriber.impl, "connections", []) or []):
                    found.add((getattr(connection, "endpoint_id", ""), id(connection)))
        return frozenset(found)

    # ------------------------------------------------------------------------------------------ publishing
    def _publisher(self, namespace: str, topic: str, msg_type: type) -> rospy.Publisher:
        name = topic if topic.startswith("/") else f"{namespace.rstrip('/')}/{topic}"
        publisher = self._publishers.get(name)
        if publisher is None:
            # 100: a recorder (rosbag record) beside a fast lockstep loop lags the controller by tens of messages
            # under load, and rospy drops what overflows a connection's queue (10 lost 3 of 2,000 odometry messages)
            publisher = rospy.Publisher(name, msg_type, queue_size=100 if msg_type is not Image else 2,
                                        subscriber_listener=_LatestToNewcomers(self, name))
            self._publishers[name] = publisher
        return publisher

    def _advertise(self) -> None:
        """Register every topic the world will publish before its first publish, then start the world again.
        A world that starts paused publishes nothing until unpause_physics, and a study unpauses it only once
        every subscriber's connection is up (a recorder's, the controller's): they cannot connect to a topic
        nobody has advertised yet. One full set of outputs names the topics; the reset puts the sensors'
        schedules, differences and noise back to where they start, so the run is the one it would have been."""
        for namespace, prefix, output in self.world.outputs(observation=True):
            if not isinstance(output, out.Transform):
                self._publisher(namespace, output.topic, to_message(output, prefix, rospy.Time(0))[0])
        self.world.reset()

    def publish(self, observation: bool) -> None:
        """/clock always; what the controllers and sensors have due (everything, with ``observation``)."""
        t = self.world.sim_time
        stamp = rospy.Time.from_sec(t)
        if self.clock_pub is not None:
            self.clock_pub.publish(Clock(clock=stamp))
        if observation and stamp == self._last_stamp and self._last_observation:
            for publisher, msg in self._last_observation:  # a resend: the same observation again
                publisher.publish(msg)
            return
        messages: List[Tuple[rospy.Publisher, Any]] = []
        transforms: List[TransformStamped] = []
        static_changed = False
        for namespace, prefix, output in self.world.outputs(observation):
            if isinstance(output, out.Transform):
                t_msg = transform_msg(_prefixed(prefix, output.frame_id), _prefixed(prefix, output.child_frame_id),
                                   stamp, output.position, output.orientation)
                if output.static:
                    self._static[(t_msg.header.frame_id, t_msg.child_frame_id)] = t_msg
                    static_changed = True
                else:
                    transforms.append(t_msg)
                continue
            msg_type, msg = to_message(output, prefix, stamp)
            messages.append((self._publisher(namespace, output.topic, msg_type), msg))
        for publisher, msg in messages:
            publisher.publish(msg)
            self.latest[publisher.resolved_name] = msg
        if transforms and stamp != self._last_tf_stamp:  # tf2 listeners warn about repeated stamps
            self.tf.sendTransform(transforms)
            self._last_tf_stamp = stamp
        if static_changed:
            self._send_static()
        if observation:
            self._last_observation, self._last_stamp = messages, stamp

    def _send_static(self) -> None:
        for namespace, prefix, output in self.world.static_transforms():
            t_msg = transform_msg(_prefixed(prefix, output.frame_id), _prefixed(prefix, output.child_frame_id),
                               rospy.Time(0), output.position, output.orientation)
            self._static[(t_msg.header.frame_id, t_msg.child_frame_id)] = t_msg
        if self._static:
            self.static_tf.sendTransform(list(self._static.values()))

    # ------------------------------------------------------------------------------------------- services
    def _srv_reset(self, _req):
        with self.lock:
            self._pending.clear()
            self.world.reset(keep_time=True)
            self._send_static()
            self._last_observation = []
            rospy.loginfo("reset_world: world back to its start state")
        self.loop.republish()
        return EmptyResponse()

    def _srv_pause(self, _req):
        self.world.paused = True
        return EmptyResponse()

    def _srv_unpause(self, _req):
        self.world.paused = False
        self.loop.wake()
        return EmptyResponse()

    def _srv_get_model_state(self, req):
        res = GetModelStateResponse()
        if req.relative_entity_name not in ("", WORLD_FRAME):
            res.status_message = f"relative_entity_name {req.relative_entity_name!r}: only 'world' is supported"
            return res
        with self.lock:
            try:
                state = self.world.get_model_state(req.model_name)
            except WorldError as exc:
                res.status_message = str(exc)
                return res
            res.header.stamp = rospy.Time.from_sec(self.world.sim_time)
        res.header.frame_id = WORLD_FRAME
        res.pose = pose_msg(state.position, state.orientation)
        res.twist.linear, res.twist.angular = vector_msg(state.linear_velocity), vector_msg(state.angular_velocity)
        res.success, res.status_message = True, "GetModelState: got properties"
        return res

    def _srv_set_model_state(self, req):
        if req.reference_frame not in ("", WORLD_FRAME):
            return SetModelStateResponse(False, f"reference_frame {req.reference_frame!r}: only 'world' is supported")
        p, o, v, w = req.pose.position, req.pose.orientation, req.twist.linear, req.twist.angular
        with self.lock:
            try:
                self.world.set_model_state(req.model_name, (p.x, p.y, p.z), (o.x, o.y, o.z, o.w), (v.x, v.y, v.z),
                                           (w.x, w.y, w.z))
            except WorldError as exc:
                return SetModelStateResponse(False, str(exc))
        return SetModelStateResponse(True, f"SetModelState: set {req.model_name!r}")

    def _srv_set_model_configuration(self, req):
        if len(req.joint_names) != len(req.joint_positions):
            return SetModelConfigurationResponse(
                False, f"{len(req.joint_names)} joint names but {len(req.joint_positions)} positions")
        with self.lock:
            try:
                self.world.set_model_configuration(req.model_name, dict(zip(req.joint_names, req.joint_positions)))
            except WorldError as exc:
                return SetModelConfigurationResponse(False, str(exc))
            self._pending.clear()  # commands planned from the old configuration
        return SetModelConfigurationResponse(True, f"SetModelConfiguration: set {req.model_name!r}")

    def _srv_get_link_state(self, req):
        res = GetLinkStateResponse()
        if req.reference_frame not in ("", WORLD_FRAME):
            res.status_message = f"reference_frame {req.reference_frame!r}: only 'world' is supported"
            return res
        with self.lock:
            try:
                position, orientation, linear, angular = self.world.get_link_state(req.link_name)
            except WorldError as exc:
                res.status_message = str(exc)
                return res
        res.link_state = LinkState(link_name=req.link_name, pose=pose_msg(position, orientation),
                                   reference_frame=WORLD_FRAME)
        res.link_state.twist.linear, res.link_state.twist.angular = vector_msg(linear), vector_msg(angular)
        res.success, res.status_message = True, "GetLinkState: got state"
        return res

    def _srv_set_link_state(self, req):
        s = req.link_state
        if s.reference_frame not in ("", WORLD_FRAME):
            return SetLinkStateResponse(False, f"reference_frame {s.reference_frame!r}: only 'world' is supported")
        p, o, v, w = s.pose.position, s.pose.orientation, s.twist.linear, s.twist.angular
        with self.lock:
            try:
                self.world.set_link_state(s.link_name, (p.x, p.y, p.z), (o.x, o.y, o.z, o.w), (v.x, v.y, v.z),
                                          (w.x, w.y, w.z))
            except WorldError as exc:
                return SetLinkStateResponse(False, str(exc))
        return SetLinkStateResponse(True, f"SetLinkState: set {s.link_name!r}")

    def _srv_apply_body_wrench(self, req):
        f, t, p = req.wrench.force, req.wrench.torque, req.reference_point
        with self.lock:
            try:
                self.world.apply_body_wrench(req.body_name, (f.x, f.y, f.z), (t.x, t.y, t.z), (p.x, p.y, p.z),
                                             req.reference_frame, req.start_time.to_sec(), req.duration.to_sec())
            except WorldError as exc:
                return ApplyBodyWrenchResponse(False, str(exc))
        return ApplyBodyWrenchResponse(True, f"ApplyBodyWrench: on {req.body_name!r}")

    def _srv_spawn_model(self, req):
        p, o = req.initial_pose.position, req.initial_pose.orientation
        with self.lock:
            try:
                self.world.spawn_model(req.model_name, req.urdf_path, req.model_xml, (p.x, p.y, p.z),
                                       (o.x, o.y, o.z, o.w), req.fixed_base)
            except WorldError as exc:
                return SpawnModelResponse(False, str(exc))
        return SpawnModelResponse(True, f"SpawnModel: spawned {req.model_name!r}")

    def _srv_delete_model(self, req):
        with self.lock:
            try:
                self.world.delete_model(req.model_name)
            except WorldError as exc:
                return DeleteModelResponse(False, str(exc))
            self._unsubscribe(req.model_name)
        return DeleteModelResponse(True, f"DeleteModel: deleted {req.model_name!r}")

    def _srv_step_world(self, req):
        if req.steps < 1:
            return StepWorldResponse(False, "steps must be >= 1", self.world.sim_time)
        return StepWorldResponse(True, f"stepped {req.steps} physics steps", self.loop.step_now(req.steps))

    def _srv_spawn_robot(self, req):
        try:
            spec = spec_from_request(req)
            description = read_description(spec)
            parameters = rospy.get_param(spec.namespace, {})
        except START_ERRORS + (KeyError,) as exc:
            return SpawnRobotResponse(False, str(exc))
        with self.lock:
            try:
                self.world.add_robot(spec, description, parameters)
            except START_ERRORS as exc:
                return SpawnRobotResponse(False, str(exc))
            self._subscribe(spec.model_name)
            self._send_static()
        rospy.loginfo("spawn_robot: %s joined (controllers %s)", spec.model_name, ", ".join(spec.spawn) or "none")
        return SpawnRobotResponse(True, f"SpawnRobot: {spec.model_name!r} in {spec.namespace}")

    def spin(self) -> None:
        rospy.on_shutdown(self.loop.request_stop)
        self.loop.run(rospy.is_shutdown)


def _prefixed(prefix: str, frame: str) -> str:
    return prefix + frame if frame and frame != WORLD_FRAME else frame


def main(argv=None) -> None:
    """Entry point of scripts/bullet_world."""
    stop = signals.init_node("bullet_world")
    params = rospy.get_param("~", {})
    namespace = rospy.get_namespace().rstrip("/") or "/"
    world_name = str(params.get("world_name", "") or "").strip("/")
    try:
        spec = spec_from_params(params, namespace) if params.get("robot", True) else None
        role = str(params.get("world_role", "auto"))
        if role not in ("auto", "host", "join"):
            raise ConfigError(f"world_role: {role!r} is not auto, host or join")
        if world_name and spec is not None and role != "host" and _world_running(world_name, role):
            _join(world_name, spec, stop)
            return
        config = config_from_params(params, namespace)
        config.namespace = f"/{world_name}" if world_name else namespace
        world = RobotWorld(config)
        if spec is not None:
            world.add_robot(spec, read_description(spec), rospy.get_param(namespace, {}))
    except START_ERRORS as exc:
        rospy.logfatal("bullet_world: bad configuration: %s", exc)
        sys.exit(2)
    node = RobotWorldNode(world, config.namespace)
    rospy.loginfo("bullet_world: %s mode%s, models %s, robots %s", config.mode, " (fast)" if config.fast else "",
                  world.model_names(), {n: list(e.controllers.controllers) for n, e in world.robots.items()})
    stop.on_request(node.loop.request_stop)
    stop.polled()
    try:
        node.spin()
    finally:
        if node.loop.unanswered_advances:
            rospy.logwarn("bullet_world: %d lockstep periods advanced without an answer (lockstep_timeout %.1f s)",
                          node.loop.unanswered_advances, config.lockstep_timeout)
        node.close()
        rospy.signal_shutdown("bullet_world stopped")


def _world_running(world_name: str, role: str) -> bool:
    """Whether a host serves ``world_name``: a brief look for ``auto`` (none: this node hosts), a wait of up to a
    minute for ``join`` (launches started together: the host may still be loading its world)."""
    try:
        rospy.wait_for_service(f"/{world_name}/spawn_robot", timeout=0.5 if role == "auto" else 60.0)
        return True
    except rospy.ROSException:
        if role == "join":
            raise WorldError(f"world_role join: no world {world_name!r} answered on /{world_name}/spawn_robot "
                             "within 60 s") from None
        return False


def _join(world_name: str, spec: RobotSpec, stop) -> None:
    """Hand this node's robot to the world host, stay up as its handle, take it out at the end."""
    spawn = rospy.ServiceProxy(f"/{world_name}/spawn_robot", SpawnRobot)
    req = SpawnRobotRequest(namespace=spec.namespace, model_name=spec.model_name, spawn=spec.spawn,
                            fixed_base=-1 if spec.fixed_base is None else int(spec.fixed_base),
                            frame_prefix=spec.frame_prefix, joint_names=list(spec.joint_positions),
                            joint_positions=list(spec.joint_positions.values()))
    req.initial_pose = pose_msg(spec.position, pybullet.getQuaternionFromEuler(spec.rpy))
    res = spawn(req)
    if not res.success:
        rospy.logfatal("bullet_world: world %s refused robot %s: %s", world_name, spec.model_name, res.status_message)
        sys.exit(2)
    rospy.loginfo("bullet_world: robot %s is in world %s", spec.model_name, world_name)
    stop.polled()
    while stop.running():  # wall time: the handle must notice a stop while the world is paused
        time.sleep(0.2)
    try:
        rospy.ServiceProxy(f"/{world_name}/delete_model", DeleteModel)(spec.model_name)
    except (rospy.ServiceException, rospy.ROSException):
        pass  # the world is gone already
    rospy.signal_shutdown("bullet_world handle stopped")

