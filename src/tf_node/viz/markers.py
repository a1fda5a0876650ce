"""The studies' rviz markers, built from plain numbers: no rospy (message classes only), so unit tests and
the marker rostest check the same functions.

VDP (frame ``odom``, the Husky world's odometry frame, z up): the limit cycle, the field on a grid as arrows,
the Husky's path. Reaching (frame ``world``): the sphere, where the net sends the arm (forward kinematics of
the last point of the trajectory it commanded: in the open loop its goal estimate, in the closed loop the
next waypoint toward it), the end effector's path.
"""
from __future__ import annotations

import collections
import dataclasses
from typing import Deque, Iterable, List, Optional, Sequence, Tuple

import numpy as np
from geometry_msgs.msg import Point, Pose, Quaternion, Vector3
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from tf_node.typed_config import ConfigError, from_mapping

@dataclasses.dataclass
class MarkersConfig:
    """The markers node's private parameters (``rosrun tf_node tf_node_markers _study:=reach``)."""

    study: str = "vdp"
    """``vdp`` (limit cycle, field, Husky path) or ``reach`` (sphere, net target, end-effector path)."""
    period_s: float = 0.5
    """How often the whole MarkerArray is published (wall clock: a paused lockstep world stops /clock)."""
    frame: str = ""
    """Frame of the markers; empty = ``odom`` with ``frame_prefix`` (vdp: the robot's odometry frame) or ``world``
    (reach: the world's frame, which no robot's prefix changes, as in Gazebo)."""
    frame_prefix: str = ""
    """The world's tf prefix (``frame_prefix:=arm/`` of its launch file)."""
    mu: float = 1.0
    """vdp: the oscillator's damping."""
    odom_topic: str = "/husky/odom"
    """vdp: the Husky's nav_msgs/Odometry."""
    sphere_diameter: float = 0.08
    """reach: the sphere's diameter (src/tf_node/sim/urdf/sphere.urdf: radius 0.04 m)."""
    node_config: str = ""
    """reach, closed loop: tf_node's config file (config/reach_node.yaml) and ``checkpoint`` its net: the node then
    runs that net's head on the images it sees and draws its goal estimate (``reach/net_goal_estimate``), which
    the closed-loop net only steps toward (the commanded waypoint is ``reach/net_target``). Empty = not drawn."""
    checkpoint: str = ""
    """reach: the checkpoint whose net's goal estimate is drawn (with ``node_config``)."""
    goal_step: float = -1.0
    """reach: the net's ``model.kwargs.goal_step`` if the launch overrides the config's (< 0: the config's)."""

    def resolved_frame(self) -> str:
        return self.frame or (self.frame_prefix + "odom" if self.study == "vdp" else "world")


def load_markers_config(values) -> MarkersConfig:
    config = from_mapping(MarkersConfig, dict(values))
    if config.study not in ("vdp", "reach"):
        raise ConfigError(f"study: vdp or reach, got {config.study!r}")
    if config.period_s <= 0:
        raise ConfigError(f"period_s: must be > 0, got {config.period_s}")
    if bool(config.node_config) != bool(config.checkpoint):
        raise ConfigError("node_config and checkpoint: both or neither (the goal estimate needs the net and its "
                          f"config), got node_config={config.node_config!r}, checkpoint={config.checkpoint!r}")
    return config


RGBA = Tuple[float, float, float, float]
CYCLE_RGBA: RGBA = (0.15, 0.68, 0.38, 1.0)
FIELD_RGBA: RGBA = (0.35, 0.45, 0.75, 0.8)
PATH_RGBA: RGBA = (0.95, 0.95, 0.95, 1.0)
SPHERE_RGBA: RGBA = (0.9, 0.1, 0.1, 0.9)
TARGET_RGBA: RGBA = (1.0, 0.8, 0.0, 0.9)
GOAL_ESTIMATE_RGBA: RGBA = (0.7, 0.2, 0.9, 0.8)
EE_PATH_RGBA: RGBA = (0.2, 0.8, 1.0, 1.0)
JUMP_M = 0.3
"""A path step longer than this is a respawn or a teleport: the path breaks there instead of drawing it."""


def _marker(ns: str, marker_id: int, kind: int, frame: str, rgba: RGBA, scale: Tuple[float, float, float]) -> Marker:
    marker = Marker(header=Header(frame_id=frame), ns=ns, id=marker_id, type=kind, action=Marker.ADD)
    marker.pose = Pose(orientation=Quaternion(0.0, 0.0, 0.0, 1.0))
    marker.scale = Vector3(*scale)
    marker.color = ColorRGBA(*rgba)
    marker.frame_locked = False
    return marker


def _points(xyz: Iterable[Sequence[float]]) -> List[Point]:
    return [Point(float(p[0]), float(p[1]), float(p[2]) if len(p) > 2 else 0.0) for p in xyz]


def limit_cycle_marker(cycle: np.ndarray, frame: str = "odom", z: float = 0.01, width: float = 0.03) -> Marker:
    """The cycle (an (N, 2) array, :func:`tf_node.studies.vdp.oscillator.limit_cycle`) as a closed line strip."""
    marker = _marker("vdp/limit_cycle", 0, Marker.LINE_STRIP, frame, CYCLE_RGBA, (width, 0.0, 0.0))
    closed = np.vstack([cycle, cycle[:1]])
    marker.points = _points(np.column_stack([closed, np.full(len(closed), z)]))
    return marker


def field_grid(extent: float = 2.5, count: int = 11) -> np.ndarray:
    """(count^2, 2) grid points over [-extent, extent]^2: the VDP study's 5 m x 5 m area."""
    axis = np.linspace(-extent, extent, count)
    xs, ys = np.meshgrid(axis, axis)
    return np.column_stack([xs.ravel(), ys.ravel()])


def field_markers(bases: np.ndarray, velocities: np.ndarray, frame: str = "odom", length: float = 0.3,
                  z: float = 0.02) -> List[Marker]:
    """One arrow per grid point along the field's direction, all of one ``length`` (a shaft to scale would
    reach 10 m at the corners); each arrow's colour says its speed relative to the fastest."""
    speeds = np.linalg.norm(velocities, axis=1)
    top = float(speeds.max()) if len(speeds) and speeds.max() > 0 else 1.0
    markers = []
    for i, (base, velocity, speed) in enumerate(zip(bases, velocities, speeds)):
        direction = velocity / speed if speed > 0 else np.zeros(2)
        tip = base + length * direction
        share = float(speed / top)
        rgba = (FIELD_RGBA[0] + 0.6 * share, FIELD_RGBA[1], FIELD_RGBA[2] * (1 - 0.5 * share), FIELD_RGBA[3])
        arrow = _marker("vdp/field", i, Marker.ARROW, frame, rgba, (0.02, 0.05, 0.06))
        arrow.points = _points([(base[0], base[1], z), (tip[0], tip[1], z)])
        markers.append(arrow)
    return markers


class PathTrace:
    """A robot's path as line segments: a new point only ``step_m`` from the last, at most ``max_points``,
    broken at jumps (respawns) of more than :data:`JUMP_M`."""

    def __init__(self, step_m: float = 0.02, max_points: int = 4000):
        self.step_m = step_m
        self.points: Deque[Tuple[float, float, float]] = collections.deque(maxlen=max_points)

    def add(self, x: float, y: float, z: float = 0.0) -> bool:
        if self.points:
            last = self.points[-1]
            if (x - last[0]) ** 2 + (y - last[1]) ** 2 + (z - last[2]) ** 2 < self.step_m ** 2:
                return False
        self.points.append((float(x), float(y), float(z)))
        return True

    def segments(self) -> List[Tuple[Tuple[float, float, float], Tuple[float, float, float]]]:
        points = list(self.points)
        return [(a, b) for a, b in zip(points, points[1:]) if np.linalg.norm(np.subtract(b, a)) <= JUMP_M]

    def marker(self, ns: str, frame: str, rgba: RGBA = PATH_RGBA, width: float = 0.015,
               z: Optional[float] = None) -> Marker:
        marker = _marker(ns, 0, Marker.LINE_LIST, frame, rgba, (width, 0.0, 0.0))
        marker.points = _points([(p[0], p[1], p[2] if z is None else z) for segment in self.segments()
                                 for p in segment])
        return marker


def sphere_marker(position: Sequence[float], diameter: float, frame: str = "world", ns: str = "reach/sphere",
                  rgba: RGBA = SPHERE_RGBA) -> Marker:
    marker = _marker(ns, 0, Marker.SPHERE, frame, rgba, (diameter, diameter, diameter))
    marker.pose.position = Point(*map(float, position))
    return marker


def vdp_static(mu: float = 1.0, frame: str = "odom") -> MarkerArray:
    """The VDP study's markers that never change: the limit cycle and the field."""
    from tf_node.studies.vdp.oscillator import field, limit_cycle

    cycle = limit_cycle(mu)
    bases = field_grid()
    velocities = np.array([field(base, mu) for base in bases])
    return MarkerArray(markers=[limit_cycle_marker(cycle[:: max(1, len(cycle) // 500)], frame)]
                       + field_markers(bases, velocities, frame))


def transform_matrix(translation, rotation) -> np.ndarray:
    """4x4 homogeneous matrix of a geometry_msgs Transform's translation and unit quaternion (x, y, z, w)."""
    x, y, z, w = rotation.x, rotation.y, rotation.z, rotation.w
    T = np.eye(4)
    T[:3, :3] = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                 [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                 [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    T[:3, 3] = [translation.x, translation.y, translation.z]
    return T
