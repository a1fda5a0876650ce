"""rospy wrapper of the bullet worlds: the only ROS-aware module of tf_node.sim (see docs/worlds.md).

``main()`` reads the node's private parameters into a WorldConfig, builds the world and a SimLoop and wires
them to topics, tf2, services and /clock, gazebo_ros-style; all names are relative to the node's namespace
(``/clock`` and ``/tf`` excepted), so ``<group ns="robot0">`` runs several worlds side by side.
"""
from __future__ import annotations

import collections
import sys
import threading
from typing import Deque, List, Tuple

import numpy as np
import rospy
import tf2_ros
from geometry_msgs.msg import Pose, PoseStamped, TransformStamped, Twist
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, JointState
from std_srvs.srv import Empty, EmptyResponse
from trajectory_msgs.msg import JointTrajectory

from tf_node.ros import signals
from tf_node.srv import (DeleteModel, DeleteModelResponse, GetModelState, GetModelStateResponse,
                         SetModelConfiguration, SetModelConfigurationResponse, SetModelState,
                         SetModelStateResponse, SpawnModel, SpawnModelResponse, StepWorld, StepWorldResponse)

from . import make_world
from .config import ConfigError, WorldConfig
from .husky import HuskyWorld
from .lockstep import SimLoop
from .trajectory import TrajectoryCommand, TrajectoryError, TrajectoryPoint
from .ur10 import Ur10World
from .world import World, WorldError

WORLD_FRAME = "world"


def command_from_msg(msg: JointTrajectory) -> TrajectoryCommand:
    """trajectory_msgs/JointTrajectory -> TrajectoryCommand (a zero header stamp means start now)."""
    points = [TrajectoryPoint(list(p.positions), list(p.velocities), list(p.accelerations),
                              p.time_from_start.to_sec()) for p in msg.points]
    start = None if msg.header.stamp.is_zero() else msg.header.stamp.to_sec()
    return TrajectoryCommand(list(msg.joint_names), points, start)


def _transform(parent: str, child: str, stamp, position, orientation) -> TransformStamped:
    t = TransformStamped()
    t.header.stamp = stamp
    t.header.frame_id = parent
    t.child_frame_id = child
    t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = position
    (t.transform.rotation.x, t.transform.rotation.y, t.transform.rotation.z,
     t.transform.rotation.w) = orientation
    return t


def _pose_msg(position, orientation) -> Pose:
    pose = Pose()
    pose.position.x, pose.position.y, pose.position.z = position
    pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w = orientation
    return pose


class _LatestToNewcomers(rospy.SubscribeListener):
    """Lockstep: a subscriber that connects while the world waits for an answer gets the latest message of the
    topic, on its connection only (the others have it already). Without it a lockstep world and a controller
    that restarted (either of them) would each wait for the other forever."""

    def __init__(self, node: "BulletSimNode", topic: str):
        super().__init__()
        self.node = node
        self.topic = topic

    def peer_subscribe(self, topic_name, topic_publish, peer_publish):
        msg = self.node.latest.get(self.topic)
        if msg is not None and self.node.loop.awaiting_answer:
            peer_publish(msg)
            self.node.handed_to_newcomers += 1


class BulletSimNode:
    """Topics, tf, services and /clock around one world and its SimLoop."""

    def __init__(self, world: World):
        self.world = world
        self.config: WorldConfig = world.config
        self.lock = threading.RLock()
        self._pending: Deque[Tuple[str, object]] = collections.deque()
        self._command_subscribers = []
        self.loop = SimLoop(world, self.publish, self.apply_commands, self.lock,
                            command_connections=self._command_connections)
        self.latest = {}
        """The last message of each state topic, for :class:`_LatestToNewcomers`."""
        self.handed_to_newcomers = 0
        self.commands_rejected = 0
        self.prefix = self.config.frame_prefix
        self._last_tf_stamp = None
        self._reset_schedule()

        self.tf = tf2_ros.TransformBroadcaster()
        self.clock_pub = rospy.Publisher("/clock", Clock, queue_size=10) if self.config.publish_clock else None
        # 100: a recorder (rosbag record) beside a fast lockstep loop lags the controller by tens of messages
        # under load, and rospy drops what overflows a connection's queue (10 lost 3 of 2,000 odometry messages)
        self.joint_pub = rospy.Publisher("joint_states", JointState, queue_size=100,
                                         subscriber_listener=_LatestToNewcomers(self, "joint_states"))
        if isinstance(world, HuskyWorld):
            self.odom_pub = rospy.Publisher("odom", Odometry, queue_size=100,
                                            subscriber_listener=_LatestToNewcomers(self, "odom"))
            self._command_subscribers.append(rospy.Subscriber("cmd_vel", Twist, self._on_twist, queue_size=10))
        if isinstance(world, Ur10World):
            self.image_pub = rospy.Publisher("camera/image_raw", Image, queue_size=2,
                                             subscriber_listener=_LatestToNewcomers(self, "camera/image_raw"))
            self.info_pub = rospy.Publisher("camera/camera_info", CameraInfo, queue_size=2)
            self.depth_pub = self.depth_info_pub = None
            if self.config.ur10.camera.depth:
                self.depth_pub = rospy.Publisher("camera/depth/image_raw", Image, queue_size=2)
                self.depth_info_pub = rospy.Publisher("camera/depth/camera_info", CameraInfo, queue_size=2)
            self.sphere_pub = rospy.Publisher("sphere_pose", PoseStamped, queue_size=10)
            self.static_tf = tf2_ros.StaticTransformBroadcaster()
            self._publish_camera_frames()
            self._command_subscribers.append(
                rospy.Subscriber("arm_controller/command", JointTrajectory, self._on_trajectory, queue_size=10))

        rospy.Service("reset_world", Empty, self._srv_reset)
        rospy.Service("pause_physics", Empty, self._srv_pause)
        rospy.Service("unpause_physics", Empty, self._srv_unpause)
        rospy.Service("get_model_state", GetModelState, self._srv_get_model_state)
        rospy.Service("set_model_state", SetModelState, self._srv_set_model_state)
        rospy.Service("set_model_configuration", SetModelConfiguration, self._srv_set_model_configuration)
        rospy.Service("spawn_model", SpawnModel, self._srv_spawn_model)
        rospy.Service("delete_model", DeleteModel, self._srv_delete_model)
        rospy.Service("step_world", StepWorld, self._srv_step_world)

    def _command_connections(self) -> frozenset:
        """Identities of the command subscribers' connections (for the lockstep loop's newcomer check)."""
        found = set()
        for subscriber in self._command_subscribers:
            for connection in list(getattr(subscriber.impl, "connections", [])):
                found.add((getattr(connection, "endpoint_id", ""), id(connection)))
        return frozenset(found)

    def frame(self, name: str) -> str:
        """tf frame id with the configured prefix."""
        return self.prefix + name

    # ------------------------------------------------------------------------------------------- commands
    def _on_twist(self, msg: Twist) -> None:
        self._pending.append(("twist", (msg.linear.x, msg.angular.z)))
        self.loop.notify_command()

    def _on_trajectory(self, msg: JointTrajectory) -> None:
        self._pending.append(("trajectory", command_from_msg(msg)))
        self.loop.notify_command()

    def apply_commands(self) -> None:
        """Apply queued commands in arrival order (loop thread, under the lock); bad ones are logged and ignored."""
        while self._pending:
            kind, command = self._pending.popleft()
            try:
                if kind == "twist":
                    self.world.apply_twist(*command)
                else:
                    self.world.execute_trajectory(command)
            except (WorldError, TrajectoryError) as exc:
                topic = "cmd_vel" if kind == "twist" else "arm_controller/command"
                self.commands_rejected += 1
                if self.commands_rejected <= 10 or self.commands_rejected % 100 == 0:  # a flood must not flood the log
                    rospy.logerr("%s: command ignored (%d so far): %s", rospy.resolve_name(topic),
                                 self.commands_rejected, exc)

    # ------------------------------------------------------------------------------------------ publishing
    def _reset_schedule(self) -> None:
        now = self.world.sim_time
        self._next_state = now
        self._next_camera = now

    def publish(self, observation: bool) -> None:
        """Publish /clock always; state and camera when due (or everything when ``observation``)."""
        t = self.world.sim_time
        stamp = rospy.Time.from_sec(t)
        if self.clock_pub is not None:
            self.clock_pub.publish(Clock(clock=stamp))
        eps = 1e-9
        if observation or t + eps >= self._next_state:
            self._publish_state(stamp)
            while self._next_state <= t + eps:
                self._next_state += 1.0 / self.config.publish_rate
        if isinstance(self.world, Ur10World) and self.config.ur10.camera.rate > 0 and (
                observation or t + eps >= self._next_camera):
            self._publish_camera(stamp)
            while self._next_camera <= t + eps:
                self._next_camera += 1.0 / self.config.ur10.camera.rate

    def _publish_state(self, stamp) -> None:
        names = self.world.joint_names()
        positions, velocities, efforts = self.world.joint_states()
        js = JointState(name=names, position=positions, velocity=velocities, effort=efforts)
        js.header.stamp = stamp
        self.joint_pub.publish(js)
        self.latest["joint_states"] = js
        transforms: List[TransformStamped] = []
        if isinstance(self.world, HuskyWorld):
            odom = self.world.odometry()
            msg = Odometry()
            msg.header.stamp = stamp
            msg.header.frame_id = self.frame("odom")
            msg.child_frame_id = self.frame("base_link")
            msg.pose.pose = _pose_msg(odom.position, odom.orientation)
            msg.twist.twist.linear.x, msg.twist.twist.linear.y, msg.twist.twist.linear.z = odom.linear
            msg.twist.twist.angular.x, msg.twist.twist.angular.y, msg.twist.twist.angular.z = odom.angular
            self.odom_pub.publish(msg)
            self.latest["odom"] = msg
            transforms.append(_transform(self.frame("odom"), self.frame("base_link"), stamp, odom.position,
                                         odom.orientation))
        if isinstance(self.world, Ur10World):
            state = self.world.get_model_state(self.config.robot_model)
            transforms.append(_transform(self.frame(WORLD_FRAME), self.frame("base_link"), stamp, state.position,
                                         state.orientation))
            for parent, child, position, orientation in self.world.link_poses():
                transforms.append(_transform(self.frame(parent), self.frame(child), stamp, position, orientation))
        for name in self.world.model_names():
            if name in (self.config.robot_model, "ground_plane"):
                continue
            state = self.world.get_model_state(name)
            transforms.append(_transform(self.frame(WORLD_FRAME), self.frame(name), stamp, state.position,
                                         state.orientation))
            if isinstance(self.world, Ur10World) and name == self.config.ur10.sphere_model:
                pose = PoseStamped()
                pose.header.stamp = stamp
                pose.header.frame_id = self.frame(WORLD_FRAME)
                pose.pose = _pose_msg(state.position, state.orientation)
                self.sphere_pub.publish(pose)
        if stamp != self._last_tf_stamp:  # tf2 listeners warn about repeated stamps
            self.tf.sendTransform(transforms)
            self._last_tf_stamp = stamp

    def _publish_camera_frames(self) -> None:
        camera = self.world.camera
        stamp = rospy.Time(0)
        self.static_tf.sendTransform([
            _transform(self.frame(WORLD_FRAME), self.frame("camera_link"), stamp, camera.position,
                       camera.link_orientation),
            _transform(self.frame("camera_link"), self.frame("camera_optical_frame"), stamp, (0.0, 0.0, 0.0),
                       (-0.5, 0.5, -0.5, 0.5)),
        ])

    def _publish_camera(self, stamp) -> None:
        if self.depth_pub is not None:
            rgb, depth = self.world.camera_rgbd()
        else:
            rgb, depth = self.world.camera_image(), None
        k = self.world.camera.intrinsics
        image = Image(height=k.height, width=k.width, encoding="rgb8", is_bigendian=0, step=3 * k.width,
                      data=rgb.tobytes())
        image.header.stamp = stamp
        image.header.frame_id = self.frame("camera_optical_frame")
        info = CameraInfo(height=k.height, width=k.width, distortion_model="plumb_bob", D=[0.0] * 5, K=k.K,
                          R=[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0], P=k.P)
        info.header = image.header
        if depth is not None:
            # Depth first: a subscriber that binds the latest depth to each colour image (ur10_reach.py) then
            # usually has this render's depth when the colour image arrives.
            little = sys.byteorder == "little"
            depth_image = Image(height=k.height, width=k.width, encoding="32FC1", is_bigendian=int(not little),
                                step=4 * k.width, data=depth.astype(np.float32).tobytes())
            depth_image.header = image.header
            self.depth_pub.publish(depth_image)
            self.depth_info_pub.publish(info)
        self.image_pub.publish(image)
        self.latest["camera/image_raw"] = image
        self.info_pub.publish(info)

    # ------------------------------------------------------------------------------------------- services
    def _srv_reset(self, _req):
        with self.lock:
            self._pending.clear()
            self.world.reset(keep_time=True)
            self._reset_schedule()
            rospy.loginfo("reset_world: world back to its start state")
        self.loop.republish()  # lockstep controllers get the reset state as their next observation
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
            rospy.logwarn("get_model_state: %s", res.status_message)
            return res
        with self.lock:
            try:
                state = self.world.get_model_state(req.model_name)
            except WorldError as exc:
                res.status_message = str(exc)
                rospy.logwarn("get_model_state: %s", exc)
                return res
            res.header.stamp = rospy.Time.from_sec(self.world.sim_time)
        res.header.frame_id = self.frame(WORLD_FRAME)
        res.pose = _pose_msg(state.position, state.orientation)
        res.twist.linear.x, res.twist.linear.y, res.twist.linear.z = state.linear_velocity
        res.twist.angular.x, res.twist.angular.y, res.twist.angular.z = state.angular_velocity
        res.success = True
        res.status_message = "GetModelState: got properties"
        return res

    def _srv_set_model_configuration(self, req):
        def refuse(message):
            rospy.logwarn("set_model_configuration: %s", message)
            return SetModelConfigurationResponse(False, message)

        if not isinstance(self.world, Ur10World):
            return refuse("only the UR10 world has configurable joints")
        if req.model_name != self.config.robot_model:
            return refuse(f"model {req.model_name!r}: only the robot {self.config.robot_model!r} has joints")
        if len(req.joint_names) != len(req.joint_positions):
            return refuse(f"{len(req.joint_names)} joint names but {len(req.joint_positions)} positions")
        with self.lock:
            names = self.world.joint_names()
            q = list(self.world.joint_positions())
            for name, value in zip(req.joint_names, req.joint_positions):
                if name not in names:
                    return refuse(f"unknown joint {name!r} (joints: {', '.join(names)})")
                q[names.index(name)] = value
            try:
                self.world.set_joint_positions(q)
            except WorldError as exc:
                return refuse(str(exc))
            # A trajectory queued before the teleport was planned from the old pose: drop it.
            kept = [c for c in self._pending if c[0] != "trajectory"]
            self._pending.clear()
            self._pending.extend(kept)
        return SetModelConfigurationResponse(True, "")

    def _srv_set_model_state(self, req):
        if req.reference_frame not in ("", WORLD_FRAME):
            msg = f"reference_frame {req.reference_frame!r}: only 'world' is supported"
            rospy.logwarn("set_model_state: %s", msg)
            return SetModelStateResponse(False, msg)
        p, o, v, w = req.pose.position, req.pose.orientation, req.twist.linear, req.twist.angular
        with self.lock:
            try:
                self.world.set_model_state(req.model_name, (p.x, p.y, p.z), (o.x, o.y, o.z, o.w),
                                           (v.x, v.y, v.z), (w.x, w.y, w.z))
            except WorldError as exc:
                rospy.logwarn("set_model_state: %s", exc)
                return SetModelStateResponse(False, str(exc))
        return SetModelStateResponse(True, f"SetModelState: set {req.model_name!r}")

    def _srv_spawn_model(self, req):
        p, o = req.initial_pose.position, req.initial_pose.orientation
        with self.lock:
            try:
                self.world.spawn_model(req.model_name, req.urdf_path, req.model_xml, (p.x, p.y, p.z),
                                       (o.x, o.y, o.z, o.w), req.fixed_base)
            except WorldError as exc:
                rospy.logwarn("spawn_model: %s", exc)
                return SpawnModelResponse(False, str(exc))
        return SpawnModelResponse(True, f"SpawnModel: spawned {req.model_name!r}")

    def _srv_delete_model(self, req):
        with self.lock:
            try:
                self.world.delete_model(req.model_name)
            except WorldError as exc:
                rospy.logwarn("delete_model: %s", exc)
                return DeleteModelResponse(False, str(exc))
        return DeleteModelResponse(True, f"DeleteModel: deleted {req.model_name!r}")

    def _srv_step_world(self, req):
        if req.steps < 1:
            return StepWorldResponse(False, "steps must be >= 1", self.world.sim_time)
        sim_time = self.loop.step_now(req.steps)
        return StepWorldResponse(True, f"stepped {req.steps} physics steps", sim_time)

    def spin(self) -> None:
        """Run the loop until ROS shuts down."""
        rospy.on_shutdown(self.loop.request_stop)
        self.loop.run(rospy.is_shutdown)


def main(argv=None) -> None:
    """Entry point of scripts/bullet_sim."""
    # The world's loop is the main thread and publishes all the time: rospy's own SIGINT handler would shut rospy
    # down inside a publish and hang there (tf_node.ros.signals). Here a signal only stops the loop.
    stop = signals.init_node("bullet_sim")
    params = rospy.get_param("~", {})
    try:
        config = WorldConfig.from_dict(params)
        world = make_world(config)
    except (ConfigError, WorldError) as exc:
        rospy.logfatal("bullet_sim: bad configuration: %s", exc)
        sys.exit(2)
    node = BulletSimNode(world)
    rospy.loginfo("bullet_sim: %s world, %s mode%s%s, models %s", config.world, config.mode,
                  " (fast)" if config.fast else "",
                  ", paused until unpause_physics" if config.paused else "", world.model_names())
    stop.on_request(node.loop.request_stop)
    stop.polled()
    try:
        node.spin()
    finally:
        if node.loop.unanswered_advances:  # a learning controller's transitions are wrong there
            rospy.logwarn("bullet_sim: %d lockstep periods advanced without an answer (lockstep_timeout %.1f s)",
                          node.loop.unanswered_advances, config.lockstep_timeout)
        world.close()
        rospy.signal_shutdown("bullet_sim stopped")
