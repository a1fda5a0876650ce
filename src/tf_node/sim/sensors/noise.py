"""SDF's ``<noise>`` element as the sensors read it: ``{type: gaussian, mean: 0.0, stddev: 0.0}``. ROS-free.

Gazebo's sensors take additive Gaussian noise (``mean`` is a bias, ``stddev`` the spread) on each value they
report; every sensor here reads its noise through this one function so that the same keys mean the same thing
on a camera, a laser and an IMU.
"""
from __future__ import annotations

from typing import Tuple

from ..params import Params

NOISE_TYPES = ("gaussian", "none")
"""The SDF noise types this simulator draws (``gaussian_quantized`` and custom models are not)."""


def gaussian_noise(noise: Params, stddev: float = 0.0, mean: float = 0.0) -> Tuple[float, float]:
    """(mean, stddev) of the ``noise`` mapping, the given defaults where absent; ``type: none`` gives (0, 0).
    Raises ParamError naming the key for a negative stddev or another type."""
    kind = noise.get("type", str, "gaussian")
    if kind not in NOISE_TYPES:
        raise noise.error("type", f"unknown noise type {kind!r} (one of {', '.join(NOISE_TYPES)})")
    mean = noise.get("mean", float, mean)
    stddev = noise.get("stddev", float, stddev)
    if not stddev >= 0.0:
        raise noise.error("stddev", f"must be >= 0, got {stddev}")
    if kind == "none":
        return 0.0, 0.0
    return mean, stddev
