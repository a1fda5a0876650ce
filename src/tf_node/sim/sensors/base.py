"""The sensor contract: a sensor on a link (or fixed in the world), sampled at its rate. ROS-free.

Sensors are declared in the world's YAML (``sensors:``), with the parameter names of the gazebo_ros plugins
where they map (``update_rate``, ``topicName``, ``frameName``, ``samples``, ``min_angle``, ``noise/stddev``...)::

    - {name: front_laser, type: laser, model: husky, link: base_link, xyz: [0.4, 0, 0.3], update_rate: 10,
       topicName: scan, frameName: laser, samples: 360, min_angle: -3.14159, max_angle: 3.14159,
       range: {min: 0.1, max: 10.0}, noise: {mean: 0.0, stddev: 0.0}}

The world's loop, once per control period after the physics::

    if sensor.due(now):
        outputs += sensor.sample(now)            # LaserScan, Image + CameraInfo, Imu, Contacts
    sensor.static_transforms()                   # once: link -> sensor frame, on /tf_static

Noise is drawn from ``rng``, a generator the world derives from its one seed and the sensor's name, and
re-derives on every reset: the same seed and the same commands give the same readings.
"""
from __future__ import annotations

import math
import zlib
from typing import Callable, ClassVar, Dict, List, Optional, Sequence, Tuple, Type

import numpy as np

from ..outputs import Output, Transform
from ..params import ParamError, Params

Vector3 = Tuple[float, float, float]
Quaternion = Tuple[float, float, float, float]


class SensorError(ValueError):
    """A sensor that cannot be built; the message names the sensor and the key."""


class Mount:
    """Where a sensor sits: a link of a body (``link_pose`` gives the link's world pose) and an offset from it.

    ``body`` and ``link`` are pybullet ids (-1: the base), for contact queries and to leave the sensor's own body
    out of its rays. ``parent_frame`` is the tf frame of that link (without the robot's prefix)."""

    def __init__(self, client, body: int, link: int, parent_frame: str,
                 link_pose: Callable[[], Tuple[Vector3, Quaternion]],
                 link_velocity: Callable[[], Tuple[Vector3, Vector3]],
                 xyz: Sequence[float] = (0.0, 0.0, 0.0), rpy: Sequence[float] = (0.0, 0.0, 0.0),
                 model: str = "", link_name: str = ""):
        self.client = client
        self.body = body
        self.link = link
        self.parent_frame = parent_frame
        self._link_pose = link_pose
        self._link_velocity = link_velocity
        self.xyz = tuple(float(v) for v in xyz)
        self.orientation = tuple(client.getQuaternionFromEuler([float(v) for v in rpy]))
        """The offset's rotation, quaternion (x, y, z, w)."""
        self.model = model
        self.link_name = link_name

    def pose(self) -> Tuple[Vector3, Quaternion]:
        """World pose of the sensor frame: the link's pose composed with the offset."""
        position, orientation = self._link_pose()
        p, q = self.client.multiplyTransforms(position, orientation, self.xyz, self.orientation)
        return tuple(p), tuple(q)

    def velocity(self) -> Tuple[Vector3, Vector3]:
        """World linear and angular velocity of the link (its centre of mass)."""
        return self._link_velocity()

    def centre_of_mass(self, fallback: np.ndarray) -> np.ndarray:
        """World position of the link's centre of mass (what :meth:`velocity` is the velocity of); ``fallback``
        for a mount fixed in the world."""
        if self.body < 0:
            return fallback
        if self.link < 0:
            return np.asarray(self.client.getBasePositionAndOrientation(self.body)[0])
        return np.asarray(self.client.getLinkState(self.body, self.link, computeForwardKinematics=True)[0])

    def point_velocity(self, point: Sequence[float]) -> Tuple[np.ndarray, np.ndarray]:
        """World linear velocity of the material point of the link now at ``point`` (the rigid-body rule
        ``v_com + w x (p - com)``), and the link's angular velocity."""
        point = np.asarray(point, dtype=np.float64)
        linear, angular = (np.asarray(v, dtype=np.float64) for v in self.velocity())
        return linear + np.cross(angular, point - self.centre_of_mass(point)), angular


class Sensor:
    """Base class: ``rate`` (Hz of sim time; 0: every control period), ``frame_id``, ``topic``."""

    default_topic: ClassVar[str] = ""
    default_rate: ClassVar[float] = 10.0

    def __init__(self, name: str, params: Params, mount: Mount, rng: np.random.Generator):
        self.name = name
        self.params = params
        self.mount = mount
        self.rng = rng
        self.rate = params.get("update_rate", float, self.default_rate)
        if not self.rate >= 0:
            raise params.error("update_rate", f"must be >= 0, got {self.rate}")
        self.frame_id = params.get("frameName", str, name)
        self.topic = params.get("topicName", str, self.default_topic or name)
        self._next = -math.inf

    def rate_alias(self, key: str) -> None:
        """Take ``update_rate`` from ``key`` (a plugin's own name for it, e.g. ``updateRateHZ``) when given; both
        at once is an error naming the alias."""
        if not self.params.has(key):
            return
        if self.params.has("update_rate"):
            raise self.params.error(key, "is an alias of update_rate: give one of them")
        self.rate = self.params.get(key, float)
        if not self.rate >= 0:
            raise self.params.error(key, f"must be >= 0, got {self.rate}")

    def due(self, now: float) -> bool:
        """True when a reading is due at sim time ``now`` (then the next one is scheduled a period on)."""
        if self.rate == 0:
            return True
        if now + 1e-9 < self._next:
            return False
        period = 1.0 / self.rate
        self._next = now + period if self._next == -math.inf else max(self._next + period, now - period + 1e-9)
        return True

    def reset(self, rng: np.random.Generator) -> None:
        """After a world reset: a fresh generator from the seed, the schedule from now."""
        self.rng = rng
        self._next = -math.inf

    def teleported(self, now: float) -> None:
        """The model it is on was moved by a service (set_model_state), not by physics, at sim time ``now``: a
        sensor that differences its readings over time starts anew."""

    def sample(self, now: float) -> List[Output]:
        """The readings at sim time ``now``."""
        raise NotImplementedError

    def static_transforms(self) -> List[Transform]:
        """The sensor frame on its link, for /tf_static (the same offset as ``Mount``)."""
        return [Transform(topic="tf_static", stamp=0.0, frame_id=self.mount.parent_frame,
                          child_frame_id=self.frame_id, position=self.mount.xyz,
                          orientation=self.mount.orientation, static=True)]

    def gaussian(self, size, stddev: float, mean: float = 0.0) -> np.ndarray:
        """Gaussian noise from the sensor's generator (zeros when stddev is 0 and mean is 0)."""
        if stddev == 0.0:
            return np.full(size, mean)
        return self.rng.normal(mean, stddev, size)


def sensor_rng(seed: int, name: str) -> np.random.Generator:
    """The generator of sensor ``name`` in a world seeded with ``seed`` (stable across runs and processes)."""
    return np.random.default_rng([int(seed), zlib.crc32(name.encode("utf-8"))])


SENSOR_TYPES: Dict[str, Type[Sensor]] = {}
"""Sensor type name (``camera``, ``depth_camera``, ``laser``, ``imu``, ``contact``, ``p3d``) -> class."""


def register(*type_names: str):
    """Class decorator: the sensor serves these type names."""
    def add(cls: Type[Sensor]) -> Type[Sensor]:
        for type_name in type_names:
            SENSOR_TYPES[type_name] = cls
        return cls
    return add


__all__ = ["Mount", "ParamError", "Params", "SENSOR_TYPES", "Sensor", "SensorError", "register", "sensor_rng",
           "Optional"]
