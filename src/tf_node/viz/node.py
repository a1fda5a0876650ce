"""The markers node: ``rosrun tf_node tf_node_markers _study:=vdp`` (``rviz:=true`` starts it with rviz).

It publishes ``~markers`` (visualization_msgs/MarkerArray), the whole set every ``period_s``: a subscriber
that comes late (rviz, a test) gets the static markers with the next message, with no latching of two
messages needed.
"""
from __future__ import annotations

import sys
import threading
import time

import rospy
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

from tf_node.ros import signals
from tf_node.typed_config import ConfigError
from tf_node.viz import markers


class VdpMarkers:
    """The limit cycle, the field, the Husky's path (from its odometry)."""

    def __init__(self, mu: float, frame: str, odom_topic: str):
        self.static = markers.vdp_static(mu, frame).markers
        self.frame = frame
        self.path = markers.PathTrace()
        self.lock = threading.Lock()
        rospy.Subscriber(odom_topic, Odometry, self._on_odom, queue_size=100)

    def _on_odom(self, msg: Odometry) -> None:
        p = msg.pose.pose.position
        with self.lock:
            self.path.add(p.x, p.y, 0.0)

    def array(self) -> MarkerArray:
        with self.lock:
            path = self.path.marker("vdp/husky_path", self.frame, z=0.03)
        return MarkerArray(markers=self.static + [path])


class NetGoalEstimate:
    """The closed-loop reaching net's own goal estimate: its head (before the output layer's bounded step, see
    :class:`tf_node.models.reach_cnn.ReachCNN`) run on each camera frame and the latest joint states, as the
    node's ``ur10_reach.py`` TF prepares them, on the same checkpoint. ``on_goal(joints)`` gets each estimate.
    (A net learning online would move on from the checkpoint; the closed-loop study only acts.)"""

    def __init__(self, node_config: str, checkpoint: str, goal_step: float, on_goal):
        import torch
        from sensor_msgs.msg import Image, JointState

        from tf_node.config import load_config_file
        from tf_node.models import build_model

        # The net and its TF's preprocessing only: not the offline stage's data sets, as in the launch file.
        overrides = {"offline": {"enabled": False}, "learners": {"start_learning": False}}
        config = load_config_file(node_config, overrides)
        if goal_step >= 0:
            config.model.kwargs = dict(config.model.kwargs, goal_step=goal_step)
        self.model = build_model(config.model, config.seed)
        if not getattr(self.model, "uses_goal_step", False):
            raise ConfigError(f"{node_config}: the goal estimate needs a reach_cnn with goal_step > 0 (the closed "
                              "loop); an open-loop net's output is its goal estimate (reach/net_target)")
        self.model.load_state_dict(torch.load(checkpoint, map_location="cpu", weights_only=True)["model"])
        self.model.eval()
        self.torch = torch
        self.params = config.transfer.params
        self.depth = bool(self.params.get("depth", False))
        self.on_goal = on_goal
        self.joints, self.depth_msg = None, None
        rospy.Subscriber("joint_states", JointState, self._on_joints, queue_size=1)
        if self.depth:
            rospy.Subscriber("camera/depth/image_raw", Image, self._on_depth, queue_size=1)
        rospy.Subscriber("camera/image_raw", Image, self._on_image, queue_size=1, buff_size=2 ** 24)

    def _on_joints(self, msg) -> None:
        self.joints = msg

    def _on_depth(self, msg) -> None:
        self.depth_msg = msg

    def _on_image(self, msg) -> None:
        from tf_node.sim.thesis_ur10 import JOINT_NAMES
        from tf_node.studies.reach.dataset import net_inputs_from_msgs

        inputs = net_inputs_from_msgs(msg, self.joints, self.depth_msg, self.params, JOINT_NAMES)
        if inputs is None:
            return
        image, positions = inputs
        with self.torch.no_grad():
            goal = self.model.supervised(image[None], positions[None])[0]
        self.on_goal([float(v) for v in goal])


class ReachMarkers:
    """The sphere, where the net sends the arm, the end effector's path (tf: world -> ee_link), and with a
    checkpoint the closed-loop net's goal estimate (:class:`NetGoalEstimate`)."""

    def __init__(self, world_frame: str, prefix: str, sphere_diameter: float):
        import tf2_ros

        from tf_node.sim.thesis_ur10 import dh_forward_kinematics

        self.fk = dh_forward_kinematics
        self.world, self.prefix, self.diameter = world_frame, prefix, sphere_diameter
        self.buffer = tf2_ros.Buffer()
        self.listener = tf2_ros.TransformListener(self.buffer)
        self.path = markers.PathTrace(step_m=0.005)
        self.sphere = None
        self.target = None
        self.goal_estimate = None
        self.lock = threading.Lock()
        rospy.Subscriber("sphere_pose", PoseStamped, self._on_sphere, queue_size=10)
        rospy.Subscriber("arm_controller/command", JointTrajectory, self._on_command, queue_size=10)

    def _in_world(self, positions):
        """The end effector's position in the world frame for joint ``positions`` (None before tf has the arm)."""
        try:
            base = self._transform("base_link")
        except Exception as error:  # noqa: BLE001 - no tf yet: the next one will do
            rospy.logdebug(f"tf_node_markers: no {self.world} -> base_link yet: {error}")
            return None
        pose = markers.transform_matrix(base.translation, base.rotation) @ self.fk(positions)
        return tuple(pose[:3, 3])

    def on_goal_estimate(self, positions) -> None:
        position = self._in_world(positions)
        if position is not None:
            with self.lock:
                self.goal_estimate = position

    def _transform(self, child: str):
        t = self.buffer.lookup_transform(self.world, self.prefix + child, rospy.Time(0), rospy.Duration(0.05))
        return t.transform

    def _on_sphere(self, msg: PoseStamped) -> None:
        p = msg.pose.position
        with self.lock:
            self.sphere = (p.x, p.y, p.z)

    def _on_command(self, msg: JointTrajectory) -> None:
        if not msg.points or len(msg.points[-1].positions) != 6:
            return
        position = self._in_world(msg.points[-1].positions)
        if position is not None:
            with self.lock:
                self.target = position

    def sample_ee(self) -> None:
        try:
            ee = self._transform("ee_link").translation
        except Exception:  # noqa: BLE001 - no tf yet
            return
        with self.lock:
            self.path.add(ee.x, ee.y, ee.z)

    def array(self) -> MarkerArray:
        with self.lock:
            out = [self.path.marker("reach/ee_path", self.world, markers.EE_PATH_RGBA, width=0.006)]
            if self.sphere is not None:
                out.append(markers.sphere_marker(self.sphere, self.diameter, self.world))
            if self.target is not None:
                out.append(markers.sphere_marker(self.target, 0.03, self.world, "reach/net_target",
                                                 markers.TARGET_RGBA))
            if self.goal_estimate is not None:
                out.append(markers.sphere_marker(self.goal_estimate, 0.05, self.world, "reach/net_goal_estimate",
                                                 markers.GOAL_ESTIMATE_RGBA))
        return MarkerArray(markers=out)


def main(argv=None) -> None:
    stop = signals.init_node("tf_node_markers")  # the loop publishes in the main thread (tf_node.ros.signals)
    try:
        config = markers.load_markers_config(rospy.get_param("~", {}))
    except ConfigError as error:
        rospy.logfatal(f"tf_node_markers: bad configuration: {error}")
        sys.exit(2)
    period = config.period_s
    if config.study == "vdp":
        source = VdpMarkers(config.mu, config.resolved_frame(), config.odom_topic)
    else:
        source = ReachMarkers(config.resolved_frame(), config.frame_prefix, config.sphere_diameter)
        if config.checkpoint:
            try:
                NetGoalEstimate(config.node_config, config.checkpoint, config.goal_step, source.on_goal_estimate)
            except (ConfigError, OSError, RuntimeError, KeyError) as error:
                rospy.logfatal(f"tf_node_markers: the net's goal estimate: {type(error).__name__}: {error}")
                sys.exit(2)
    publisher = rospy.Publisher("~markers", MarkerArray, queue_size=2)
    # wall-clock timer: the markers go on while a lockstep world (and so /clock) waits
    ee_period, next_publish = 0.05, 0.0
    stop.polled()
    while stop.running():
        now = time.monotonic()
        if isinstance(source, ReachMarkers):
            source.sample_ee()
        if now >= next_publish:
            next_publish = now + period
            stamp = rospy.Time.now()
            array = source.array()
            for marker in array.markers:
                marker.header.stamp = stamp
            publisher.publish(array)
        time.sleep(ee_period)
    rospy.signal_shutdown("markers stopped")
