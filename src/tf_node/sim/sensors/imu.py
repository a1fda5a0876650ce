"""An IMU on a link (gazebo_ros_imu_sensor), ROS-free: orientation, angular velocity and specific force, as
sensor_msgs/Imu.

    - {name: imu, type: imu, model: husky, link: imu_link, update_rate: 50, topicName: imu/data, frameName: imu_link,
       gaussianNoise: 0.0, angular_velocity: {noise: {stddev: 0.0002}}, linear_acceleration: {noise: {stddev: 0.017}}}

What it reads, all of the sensor frame (the mount: link pose composed with ``xyz``/``rpy``):

- ``orientation``: the sensor frame's orientation in the world (ENU, z up);
- ``angular_velocity``: the link's angular velocity, in the sensor frame;
- ``linear_acceleration``: the specific force ``a - g`` in the sensor frame, where ``a`` is the acceleration
  of the mount point and ``g`` the world's gravity: at rest a z-up IMU reads +9.81 on z, as a real IMU and
  Gazebo's do. The world's gravity is the keyword argument ``gravity`` (default (0, 0, -9.81)), which
  ``build_sensor`` passes from the world.

**The acceleration is a finite difference** of the mount point's velocity between consecutive readings (the
world samples a sensor once per control period at most, not every physics step): ``a = (v(t) - v(t_prev)) /
(t - t_prev)``, with ``v`` the link's centre-of-mass velocity carried to the mount point by the rigid-body
rule ``v_com + w x (p - com)``. It is the mean acceleration over the last interval: exact for a constant one
(at rest it is exactly zero, so the reading is exactly gravity), a boxcar low-pass of a varying one, and the
centripetal ``w^2 r`` of a steady spin up to a relative ``(w dt)^2 / 24``, turned into the sensor frame of the
reading (so it leans back by half the interval's rotation, ``w dt / 2``). The first reading (and the first
after a reset) has no previous velocity and takes ``a = 0``.

**Noise** (Gaussian, from the sensor's generator): ``gaussianNoise`` is the stddev of all three kinds (radians
of a small rotation of the orientation about the sensor's axes, rad/s, m/s^2), as gazebo_ros_imu's;
``angular_velocity/noise`` and ``linear_acceleration/noise`` (``{mean, stddev}``, SDF's IMU noise) override it
for their kind. Each covariance is ``stddev^2`` on its diagonal. ``updateRateHZ`` (gazebo_ros_imu's name) is
an alias of ``update_rate``.
"""
from __future__ import annotations

import math
from typing import List, Sequence

import numpy as np

from ..outputs import Imu, Output
from .base import Mount, Params, Sensor, SensorError, register
from .noise import gaussian_noise


@register("imu")
class ImuSensor(Sensor):
    """An IMU on a link; ``gravity`` is the world's (m/s^2, world frame)."""

    default_rate = 10.0

    def __init__(self, name: str, params: Params, mount: Mount, rng: np.random.Generator, *,
                 gravity: Sequence[float] = (0.0, 0.0, -9.81)):
        super().__init__(name, params, mount, rng)
        self.rate_alias("updateRateHZ")
        stddev = params.get("gaussianNoise", float, 0.0)
        if not stddev >= 0.0:
            raise params.error("gaussianNoise", f"must be >= 0, got {stddev}")
        self.orientation_stddev = stddev
        self.angular_noise = gaussian_noise(params.sub("angular_velocity").sub("noise"), stddev)
        """(mean, stddev) of the angular velocity's noise, rad/s."""
        self.linear_noise = gaussian_noise(params.sub("linear_acceleration").sub("noise"), stddev)
        """(mean, stddev) of the linear acceleration's noise, m/s^2."""
        self.gravity = np.asarray(gravity, dtype=np.float64)
        if self.gravity.shape != (3,) or not np.all(np.isfinite(self.gravity)):
            raise SensorError(f"{params.owner}: gravity: expected 3 finite numbers, got {gravity!r}")
        self._previous = None
        """(time, mount point velocity) of the last reading."""
        self._acceleration = np.zeros(3)

    def reset(self, rng: np.random.Generator) -> None:
        super().reset(rng)
        self._previous = None
        self._acceleration = np.zeros(3)

    def teleported(self, now: float) -> None:
        """A teleport is no acceleration: the next reading starts the difference anew (as after a reset)."""
        self._previous = None
        self._acceleration = np.zeros(3)

    def sample(self, now: float) -> List[Output]:
        c = self.mount.client
        position, orientation = self.mount.pose()
        velocity, angular = self.mount.point_velocity(position)
        if self._previous is not None and now > self._previous[0]:
            self._acceleration = (velocity - self._previous[1]) / (now - self._previous[0])
        self._previous = (now, velocity)
        R = np.array(c.getMatrixFromQuaternion(orientation)).reshape(3, 3)  # sensor -> world
        if self.orientation_stddev > 0.0:
            rotation = self.gaussian(3, self.orientation_stddev)  # a small rotation about the sensor's axes
            angle = float(np.linalg.norm(rotation))
            axis = rotation / angle if angle > 0.0 else np.zeros(3)
            delta = tuple(axis * math.sin(0.5 * angle)) + (math.cos(0.5 * angle),)
            orientation = c.multiplyTransforms((0, 0, 0), orientation, (0, 0, 0), delta)[1]
        gyro = R.T @ angular + self.gaussian(3, self.angular_noise[1], self.angular_noise[0])
        specific_force = R.T @ (self._acceleration - self.gravity) + self.gaussian(3, self.linear_noise[1],
                                                                                   self.linear_noise[0])
        return [Imu(topic=self.topic, stamp=now, frame_id=self.frame_id, orientation=tuple(orientation),
                    angular_velocity=tuple(float(v) for v in gyro),
                    linear_acceleration=tuple(float(v) for v in specific_force),
                    orientation_covariance=_diagonal(self.orientation_stddev ** 2),
                    angular_velocity_covariance=_diagonal(self.angular_noise[1] ** 2),
                    linear_acceleration_covariance=_diagonal(self.linear_noise[1] ** 2))]


def _diagonal(value: float) -> List[float]:
    """A 3x3 row-major covariance with ``value`` on the diagonal."""
    return [value, 0.0, 0.0, 0.0, value, 0.0, 0.0, 0.0, value]


__all__ = ["ImuSensor"]
