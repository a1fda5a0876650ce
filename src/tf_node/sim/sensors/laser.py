"""A planar laser scanner (gazebo_ros_laser on a ``ray`` / ``gpu_ray`` sensor), ROS-free: one sensor_msgs/
LaserScan per reading, from one pybullet ``rayTestBatch`` (more only for rays that meet the sensor's own body).

    - {name: front_laser, type: laser, model: husky, link: base_link, xyz: [0.4, 0, 0.3], update_rate: 10,
       topicName: scan, frameName: laser, samples: 360, min_angle: -3.14159, range: {min: 0.1, max: 10.0},
       noise: {mean: 0.0, stddev: 0.01}}

**Angles** follow Gazebo's rule: reading i is at ``min_angle + i * angle_increment`` with ``angle_increment =
(max_angle - min_angle) / (n - 1)``, so ``max_angle`` is the angle of the last reading. ``-pi .. pi`` therefore
casts the same direction twice, as in Gazebo; the default ``max_angle`` is a full turn without that
duplicate: ``min_angle + 2 pi (n - 1) / n`` (n = 360: one ray per degree, from -180 to +179 degrees).
``n = round(samples * resolution)`` (SDF's horizontal ``resolution``, default 1); one ray is cast per reading,
where Gazebo casts ``samples`` rays and interpolates.

**Rays** lie in the sensor frame's x-y plane and run from ``range/min`` to ``range/max`` from its origin; a
reading is the distance from the origin to the first hit, ``inf`` where nothing is hit before ``range/max``
(REP 117 and gazebo_ros_laser since Gazebo 7). Noise (``noise: {mean, stddev}``, from the sensor's generator)
is Gaussian on every hit range, which is then clamped to [range/min, range/max], as Gazebo's ray noise; misses
stay ``inf``. Intensities are empty.

**The sensor's own body is not seen** (any of its links). pybullet's ray test has no body filter
(``collisionFilterMask`` matches collision groups, which would have to be changed on the robot, and so its
physics), so the rays are cast once for their nearest hits, and only the rays whose nearest hit is the own
body are cast again for all their hits (``reportHitNumber``: one small batch per hit along them), reading the
nearest hit on anything else. A laser mounted clear of its body costs one batch per reading: 360 rays take
about 0.4 ms in a small world (one core), 2 % of a 20 ms control period in a period a reading is due; with
18 of them through a pillar of its own body, 0.75 ms.
"""
from __future__ import annotations

import math
from typing import List

import numpy as np

from ..outputs import LaserScan, Output
from .base import Mount, Params, Sensor, register
from .noise import gaussian_noise

MAX_RAYS = 16384
"""pybullet's largest ray batch (MAX_RAY_INTERSECTION_BATCH_SIZE_STREAMING)."""
_MAX_HITS_PER_RAY = 64
"""Hits looked at along a ray that first meets the own body; past them the nearest found so far is read."""


@register("laser", "ray", "gpu_ray")
class LaserSensor(Sensor):
    """A planar scanner on a link: ``samples`` rays from ``min_angle`` to ``max_angle`` about the mount's z."""

    default_rate = 10.0

    def __init__(self, name: str, params: Params, mount: Mount, rng: np.random.Generator):
        super().__init__(name, params, mount, rng)
        samples = params.get("samples", int, 360)
        if samples < 1:
            raise params.error("samples", f"must be >= 1, got {samples}")
        resolution = params.get("resolution", float, 1.0)
        count = int(round(samples * resolution)) if resolution > 0 else 0
        if not 1 <= count <= MAX_RAYS:
            raise params.error("samples" if resolution == 1.0 else "resolution",
                               f"samples x resolution must give 1 to {MAX_RAYS} readings (pybullet's largest ray "
                               f"batch), got {samples} x {resolution}")
        self.min_angle = params.get("min_angle", float, -math.pi)
        self.max_angle = params.get("max_angle", float, self.min_angle + 2.0 * math.pi * (count - 1) / count)
        if count > 1 and not self.min_angle < self.max_angle:
            raise params.error("max_angle", f"must be > min_angle ({self.min_angle}) for {count} readings, got "
                                            f"{self.max_angle}")
        if count == 1 and self.max_angle != self.min_angle:
            raise params.error("max_angle", f"must equal min_angle ({self.min_angle}) for one reading, got "
                                            f"{self.max_angle}")
        ranges = params.sub("range")
        self.range_min, self.range_max = ranges.get("min", float, 0.1), ranges.get("max", float, 10.0)
        if not self.range_min >= 0.0:
            raise ranges.error("min", f"must be >= 0, got {self.range_min}")
        if not self.range_max > self.range_min:
            raise ranges.error("max", f"must be > range/min ({self.range_min}), got {self.range_max}")
        self.noise_mean, self.noise_stddev = gaussian_noise(params.sub("noise"))
        self.angle_increment = (self.max_angle - self.min_angle) / (count - 1) if count > 1 else 0.0
        angles = self.min_angle + self.angle_increment * np.arange(count)
        self.directions = np.column_stack([np.cos(angles), np.sin(angles), np.zeros(count)])
        """Unit ray directions in the sensor frame, one row per reading."""

    def ranges(self) -> np.ndarray:
        """Noise-free distances (metres, ``inf`` for no hit) of the rays from the sensor's pose now."""
        c = self.mount.client
        position, orientation = self.mount.pose()
        origin = np.asarray(position)
        directions = self.directions @ np.array(c.getMatrixFromQuaternion(orientation)).reshape(3, 3).T
        starts, ends = origin + self.range_min * directions, origin + self.range_max * directions
        span = self.range_max - self.range_min
        ranges = np.full(len(directions), math.inf)
        own = self.mount.body
        on_own_body: List[int] = []
        for i, (body, _, fraction, _, _) in enumerate(c.rayTestBatch(starts, ends)):
            if body >= 0 and body == own:
                on_own_body.append(i)
            elif body >= 0:
                ranges[i] = self.range_min + fraction * span
        if on_own_body:
            self._past_own_body(on_own_body, starts, ends, origin, directions, ranges)
        return ranges

    def _past_own_body(self, rays: List[int], starts: np.ndarray, ends: np.ndarray, origin: np.ndarray,
                       directions: np.ndarray, ranges: np.ndarray) -> None:
        """The nearest hit on anything but the own body of each of ``rays``, into ``ranges``: every hit along
        them, one small batch per hit (pybullet's ``reportHitNumber``, which lists hits in no order of distance).
        Casting again from just past the own hit would not do: bullet reports a hit at the very start of a ray
        that starts within a shape's collision margin, which a thin link is everywhere."""
        c, own = self.mount.client, self.mount.body
        for nth in range(_MAX_HITS_PER_RAY):
            hits = c.rayTestBatch(starts[rays], ends[rays], reportHitNumber=nth)
            more: List[int] = []
            for i, (body, _, _, point, _) in zip(rays, hits):
                if body < 0:
                    continue  # no nth hit: every hit of this ray has been seen
                more.append(i)
                if body != own:
                    ranges[i] = min(ranges[i], float(np.dot(np.asarray(point) - origin, directions[i])))
            rays = more
            if not rays:
                return

    def sample(self, now: float) -> List[Output]:
        ranges = self.ranges()
        noise = self.gaussian(len(ranges), self.noise_stddev, self.noise_mean)  # for every ray, hit or not
        if self.noise_stddev != 0.0 or self.noise_mean != 0.0:
            hit = np.isfinite(ranges)
            ranges[hit] = np.clip(ranges[hit] + noise[hit], self.range_min, self.range_max)
        return [LaserScan(topic=self.topic, stamp=now, frame_id=self.frame_id, angle_min=self.min_angle,
                          angle_max=self.max_angle,
                          angle_increment=self.angle_increment, time_increment=0.0,
                          scan_time=1.0 / self.rate if self.rate > 0 else 0.0, range_min=self.range_min,
                          range_max=self.range_max, ranges=[float(r) for r in ranges], intensities=[])]


__all__ = ["LaserSensor", "MAX_RAYS"]
