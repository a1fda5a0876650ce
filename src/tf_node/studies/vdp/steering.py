"""Steering commands from an oscillator velocity (thesis equations 3.3 to 3.5), as pure functions.

The Husky takes a linear velocity along its heading and an angular velocity about z; the oscillator
velocity is given in the world frame. :func:`steer` converts one into the other:

* (3.3) ``projection = v_vpo . o_x`` with ``o_x = (cos yaw, sin yaw)``, the robot's unit heading;
* (3.4) ``v = clip(linear_gain * projection, linear_min, linear_max)``;
* (3.5) ``w = clip(angular_gain * heading_error, -angular_max, angular_max)``, the heading error being the
  angle from the robot's heading to the oscillator velocity, wrapped to (-pi, pi].

The thesis's numbers (v = projection / 100 clipped to [0.1, 0.4] m/s for projections 10 to 40; angular
gain 10 clipped to +-2 rad/s) do not fit a field whose speed is at most ~5.8 in the 5 m x 5 m area: its
linear velocity would sit at the 0.1 m/s floor everywhere. :class:`SteeringConstants` keeps the form and
picks constants (see its docstring) with which the Husky really follows the field.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any, Callable, Mapping, Optional, Tuple

import numpy as np


@dataclasses.dataclass(frozen=True)
class SteeringConstants:
    """Constants of equations 3.4 and 3.5; ``transfer.params.steering`` in the tf_node config overrides them."""

    linear_gain: float = 0.2
    """m/s per unit of projected oscillator speed (thesis: 1/100). Near the limit cycle the field's speed is
    0.5 to 3, so the Husky drives at 0.1 to 0.4 m/s there; 1/100 would pin it to the 0.1 m/s floor."""
    linear_min: float = 0.1
    """Floor of the linear velocity (thesis: 0.1 m/s). Positive, so the robot keeps moving while it turns
    round to a field that points behind it (negative projection)."""
    linear_max: float = 0.4
    """Ceiling of the linear velocity (thesis: 0.4 m/s); keeps the turning radius v / angular_max at most
    0.2 m, small against the cycle's curvature."""
    angular_gain: float = 10.0
    """rad/s per rad of heading error (thesis: 10). The heading lags the field's turning by about
    v * curvature / angular_gain, which sets how far the robot cuts the cycle's bends: with 4 the kinematic
    reference stays within 0.19 m of the cycle, with 10 within 0.08 m."""
    angular_max: float = 2.0
    """Limit of the angular velocity, rad/s (thesis: 2)."""

    @classmethod
    def from_mapping(cls, values: Optional[Mapping[str, Any]]) -> "SteeringConstants":
        """Constants with the keys of ``values`` (e.g. ``transfer.params['steering']``) overriding defaults."""
        values = dict(values or {})
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ValueError(f"steering: unknown key(s) {', '.join(unknown)}; known: {', '.join(sorted(known))}")
        return cls(**{k: float(v) for k, v in values.items()})


def wrap_angle(angle: float) -> float:
    """``angle`` wrapped to (-pi, pi]."""
    wrapped = math.fmod(angle + math.pi, 2.0 * math.pi)
    if wrapped <= 0.0:
        wrapped += 2.0 * math.pi
    return wrapped - math.pi


def yaw_from_quaternion(x: float, y: float, z: float, w: float) -> float:
    """Rotation about z of a quaternion (the robot's heading in the plane)."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def projection(velocity: Tuple[float, float], yaw: float) -> float:
    """Equation 3.3: the oscillator velocity projected on the robot's unit heading vector."""
    return float(velocity[0]) * math.cos(yaw) + float(velocity[1]) * math.sin(yaw)


def linear_velocity(projected: float, constants: SteeringConstants) -> float:
    """Equation 3.4: scaled projection clipped to [linear_min, linear_max]."""
    return min(max(constants.linear_gain * projected, constants.linear_min), constants.linear_max)


def angular_velocity(heading_error: float, constants: SteeringConstants) -> float:
    """Equation 3.5: proportional controller on the heading error, clipped to +-angular_max."""
    return min(max(constants.angular_gain * heading_error, -constants.angular_max), constants.angular_max)


def heading_error(velocity: Tuple[float, float], yaw: float) -> float:
    """Angle from the robot's heading to the oscillator velocity, in (-pi, pi]."""
    return wrap_angle(math.atan2(float(velocity[1]), float(velocity[0])) - yaw)


def steer(velocity: Tuple[float, float], yaw: float, constants: SteeringConstants = SteeringConstants()
          ) -> Tuple[float, float]:
    """Equations 3.3 to 3.5: oscillator velocity (world frame) and robot yaw -> (linear, angular) velocity."""
    return (linear_velocity(projection(velocity, yaw), constants),
            angular_velocity(heading_error(velocity, yaw), constants))


def simulate_unicycle(start: Tuple[float, float, float], velocity_at: Callable[[np.ndarray], np.ndarray],
                      constants: SteeringConstants = SteeringConstants(), dt: float = 0.05,
                      duration: float = 60.0) -> np.ndarray:
    """Kinematic reference run: a unicycle steered by :func:`steer` on ``velocity_at(position)``.

    This is the thesis's figure 9 reference ("recorded using (3.1) and the presented steering command
    conversion"), without the Husky's dynamics. Returns poses ``[steps + 1, 3]`` (x, y, yaw).
    """
    steps = int(round(duration / dt))
    poses = np.empty((steps + 1, 3))
    poses[0] = start
    x, y, yaw = start
    for i in range(steps):
        v, w = steer(velocity_at(np.array([x, y])), yaw, constants)
        # exact integration of constant (v, w) over dt
        if abs(w) > 1e-9:
            x += v / w * (math.sin(yaw + w * dt) - math.sin(yaw))
            y -= v / w * (math.cos(yaw + w * dt) - math.cos(yaw))
        else:
            x += v * dt * math.cos(yaw)
            y += v * dt * math.sin(yaw)
        yaw = wrap_angle(yaw + w * dt)
        poses[i + 1] = (x, y, yaw)
    return poses
