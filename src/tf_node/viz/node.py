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


class ReachMarkers:
    """The sphere, where the net sends the arm, the end effector's path (tf: world -> ee_link)."""

    def __init__(self, world_frame: str, prefix: str, sphere_diameter: float):
        import tf2_ros

        from tf_node.sim.ur10 import dh_forward_kinematics

        self.fk = dh_forward_kinematics
        self.world, self.prefix, self.diameter = world_frame, prefix, sphere_diameter
        self.buffer = tf2_ros.Buffer()
        self.listener = tf2_ros.TransformListener(self.buffer)
        self.path = markers.PathTrace(step_m=0.005)
        self.sphere = None
        self.target = None
        self.lock = threading.Lock()
        rospy.Subscriber("sphere_pose", PoseStamped, self._on_sphere, queue_size=10)
        rospy.Subscriber("arm_controller/command", JointTrajectory, self._on_command, queue_size=10)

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
        try:
            base = self._transform("base_link")
        except Exception as error:  # noqa: BLE001 - no tf yet: the next command will do
            rospy.logdebug(f"tf_node_markers: no {self.world} -> base_link yet: {error}")
            return
        goal = markers.transform_matrix(base.translation, base.rotation) @ self.fk(msg.points[-1].positions)
        with self.lock:
            self.target = tuple(goal[:3, 3])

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
        return MarkerArray(markers=out)


def main(argv=None) -> None:
    rospy.init_node("tf_node_markers")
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
    publisher = rospy.Publisher("~markers", MarkerArray, queue_size=2)
    # wall-clock timer: the markers go on while a lockstep world (and so /clock) waits
    ee_period, next_publish = 0.05, 0.0
    while not rospy.is_shutdown():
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
