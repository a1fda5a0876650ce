"""Joint trajectories with ros_control's joint_trajectory_controller semantics, ROS-free.

A command (:class:`TrajectoryCommand`, the plain mirror of trajectory_msgs/JointTrajectory) becomes a
:class:`Trajectory`: knots at ``start_time + time_from_start``; between two knots a polynomial segment whose
order follows what the waypoints carry, as in ros_control's QuinticSplineSegment:

* positions only: linear,
* positions and velocities: cubic (Hermite),
* positions, velocities and accelerations: quintic.

If the first point's ``time_from_start`` is > 0 the trajectory starts with a segment from the current (desired)
state at ``start_time``, as ros_control does; a first point at time 0 is jumped to. Before ``start_time`` and
after the last knot the trajectory holds its first / last state with zero velocity and acceleration (the last
knot's velocities are kept only inside the trajectory).

``Trajectory.build`` validates everything and raises :class:`TrajectoryError` naming the culprit: unknown,
missing or duplicate joint names, no points, a point with the wrong number of values, NaN or inf, times that
are negative or do not strictly increase, velocities or accelerations given in some points but not in others.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Sequence, Tuple

import numpy as np


class TrajectoryError(ValueError):
    """A trajectory command that cannot be executed; the message names the joint, point or field."""


@dataclass
class TrajectoryPoint:
    """One waypoint (like trajectory_msgs/JointTrajectoryPoint); values in the command's joint order."""

    positions: Sequence[float]
    """Joint positions, radians."""
    velocities: Sequence[float] = ()
    """Joint velocities, rad/s; empty when not given."""
    accelerations: Sequence[float] = ()
    """Joint accelerations, rad/s^2; empty when not given (requires velocities when given)."""
    time_from_start: float = 0.0
    """Seconds after the trajectory's start time."""


@dataclass
class TrajectoryCommand:
    """A trajectory command (like trajectory_msgs/JointTrajectory)."""

    joint_names: Sequence[str]
    """Joint names, in the order of the point values; must be exactly the controller's joints (any order)."""
    points: Sequence[TrajectoryPoint]
    """Waypoints with strictly increasing time_from_start."""
    start_time: Optional[float] = None
    """Sim time at which time_from_start counts from; None (a zero header stamp) means now."""


@dataclass
class JointState:
    """Desired positions, velocities and accelerations of all joints at one time."""

    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray


def segment_coefficients(p0, v0, a0, p1, v1, a1, duration: float, order: str) -> np.ndarray:
    """Polynomial coefficients c[k] (shape (..., 6), of tau**k) of one segment of the given order.

    Closed forms of ros_control's QuinticSplineSegment (works on arrays of joints at once)."""
    p0, v0, a0, p1, v1, a1 = (np.asarray(x, dtype=np.float64) for x in (p0, v0, a0, p1, v1, a1))
    T = float(duration)
    c = np.zeros(p0.shape + (6,))
    c[..., 0] = p0
    if T <= 0.0:
        return c
    if order == "linear":
        c[..., 1] = (p1 - p0) / T
    elif order == "cubic":
        c[..., 1] = v0
        c[..., 2] = (-3.0 * p0 + 3.0 * p1 - 2.0 * v0 * T - v1 * T) / T**2
        c[..., 3] = (2.0 * p0 - 2.0 * p1 + v0 * T + v1 * T) / T**3
    elif order == "quintic":
        c[..., 1] = v0
        c[..., 2] = 0.5 * a0
        c[..., 3] = (-20.0 * p0 + 20.0 * p1 - 3.0 * a0 * T**2 + a1 * T**2 - 12.0 * v0 * T - 8.0 * v1 * T) / (2.0 * T**3)
        c[..., 4] = (30.0 * p0 - 30.0 * p1 + 3.0 * a0 * T**2 - 2.0 * a1 * T**2 + 16.0 * v0 * T + 14.0 * v1 * T) / (2.0 * T**4)
        c[..., 5] = (-12.0 * p0 + 12.0 * p1 - a0 * T**2 + a1 * T**2 - 6.0 * v0 * T - 6.0 * v1 * T) / (2.0 * T**5)
    else:
        raise ValueError(f"unknown segment order {order!r}")
    return c


_D1 = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
_D2 = np.array([2.0, 6.0, 12.0, 20.0])


def _evaluate(c: np.ndarray, tau: float) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    # One matrix product for all three: a controller samples every physics step, so numpy's per-call
    # overhead (not the arithmetic) is what this costs.
    t2 = tau * tau
    powers = np.array([1.0, tau, t2, t2 * tau, t2 * t2, t2 * t2 * tau])
    basis = np.zeros((6, 3))
    basis[:, 0] = powers
    basis[1:, 1] = _D1 * powers[:5]
    basis[2:, 2] = _D2 * powers[:4]
    values = c @ basis
    return values[..., 0], values[..., 1], values[..., 2]


class Trajectory:
    """A validated trajectory over the controller's joints; ``sample(t)`` gives the desired state at sim time t.

    ``times`` (K,), ``positions`` / ``velocities`` / ``accelerations`` (K, J) are the knots in the
    controller's joint order; ``order`` is ``linear``, ``cubic`` or ``quintic``.
    """

    def __init__(self, times: np.ndarray, positions: np.ndarray, velocities: np.ndarray,
                 accelerations: np.ndarray, order: str):
        self.times = np.asarray(times, dtype=np.float64)
        self.positions = np.asarray(positions, dtype=np.float64)
        self.velocities = np.asarray(velocities, dtype=np.float64)
        self.accelerations = np.asarray(accelerations, dtype=np.float64)
        self.order = order
        self._coefficients = np.stack([
            segment_coefficients(self.positions[k], self.velocities[k], self.accelerations[k],
                                 self.positions[k + 1], self.velocities[k + 1], self.accelerations[k + 1],
                                 self.times[k + 1] - self.times[k], order)
            for k in range(len(self.times) - 1)]) if len(self.times) > 1 else np.zeros((0,) + self.positions.shape[1:] + (6,))

    @property
    def start_time(self) -> float:
        """Sim time of the first knot."""
        return float(self.times[0])

    @property
    def end_time(self) -> float:
        """Sim time of the last knot (the goal)."""
        return float(self.times[-1])

    @property
    def goal(self) -> np.ndarray:
        """Positions of the last knot."""
        return self.positions[-1].copy()

    def sample(self, t: float) -> JointState:
        """Desired positions, velocities and accelerations at sim time ``t``."""
        zeros = np.zeros(self.positions.shape[1])
        if t < self.times[0]:
            return JointState(self.positions[0].copy(), zeros, zeros.copy())
        if t >= self.times[-1] or len(self.times) == 1:
            return JointState(self.positions[-1].copy(), zeros, zeros.copy())
        k = int(np.searchsorted(self.times, t, side="right")) - 1
        q, qd, qdd = _evaluate(self._coefficients[k], t - self.times[k])
        return JointState(q, qd, qdd)

    @classmethod
    def build(cls, command: TrajectoryCommand, controller_joints: Sequence[str], now: float,
              current: JointState) -> "Trajectory":
        """Validate ``command`` against ``controller_joints`` and build the trajectory that starts at
        ``command.start_time`` (or ``now``) from the ``current`` desired state."""
        joints = list(controller_joints)
        names = list(command.joint_names)
        unknown = [n for n in names if n not in joints]
        if unknown:
            raise TrajectoryError(f"unknown joint name(s) {unknown} (controller joints: {joints})")
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise TrajectoryError(f"duplicate joint name(s) {duplicates}")
        missing = [n for n in joints if n not in names]
        if missing:
            raise TrajectoryError(f"missing joint name(s) {missing}")
        points = list(command.points)
        if not points:
            raise TrajectoryError("trajectory has no points")
        J = len(joints)
        has_vel = [len(p.velocities) > 0 for p in points]
        has_acc = [len(p.accelerations) > 0 for p in points]
        if any(has_vel) and not all(has_vel):
            raise TrajectoryError(f"velocities given in some points but not in point {has_vel.index(False)}")
        if any(has_acc) and not all(has_acc):
            raise TrajectoryError(f"accelerations given in some points but not in point {has_acc.index(False)}")
        if all(has_acc) and not all(has_vel):
            raise TrajectoryError("accelerations given without velocities")
        order = "quintic" if all(has_acc) else "cubic" if all(has_vel) else "linear"
        previous = -math.inf
        for i, p in enumerate(points):
            for fname in ("positions",) + (("velocities",) if has_vel[0] else ()) + (("accelerations",) if has_acc[0] else ()):
                values = getattr(p, fname)
                if len(values) != J:
                    raise TrajectoryError(f"point {i}: {fname} has {len(values)} values for {J} joints")
                for j, v in enumerate(values):
                    if not math.isfinite(float(v)):
                        raise TrajectoryError(f"point {i}: {fname} of joint {names[j]!r} is {v}")
            t = float(p.time_from_start)
            if not math.isfinite(t) or t < 0.0:
                raise TrajectoryError(f"point {i}: time_from_start {t} must be finite and >= 0")
            if t <= previous:
                raise TrajectoryError(f"point {i}: time_from_start {t} does not increase (previous {previous})")
            previous = t
        start = now if command.start_time is None else float(command.start_time)
        if not math.isfinite(start):
            raise TrajectoryError(f"start time {start} is not finite")
        perm = [names.index(n) for n in joints]  # controller order <- command order

        def take(p: TrajectoryPoint, fname: str, given: bool) -> np.ndarray:
            if not given:
                return np.zeros(J)
            return np.asarray(getattr(p, fname), dtype=np.float64)[perm]

        times = [start + float(p.time_from_start) for p in points]
        positions = [take(p, "positions", True) for p in points]
        velocities = [take(p, "velocities", has_vel[0]) for p in points]
        accelerations = [take(p, "accelerations", has_acc[0]) for p in points]
        if points[0].time_from_start > 0.0:
            times.insert(0, start)
            positions.insert(0, np.asarray(current.positions, dtype=np.float64))
            velocities.insert(0, np.asarray(current.velocities, dtype=np.float64) if has_vel[0] else np.zeros(J))
            accelerations.insert(0, np.asarray(current.accelerations, dtype=np.float64) if has_acc[0] else np.zeros(J))
        return cls(np.array(times), np.array(positions), np.array(velocities), np.array(accelerations), order)


def hold_trajectory(time: float, positions: Sequence[float]) -> Trajectory:
    """A trajectory that stays at ``positions`` (from ``time`` on, and before it)."""
    q = np.asarray(positions, dtype=np.float64)
    zeros = np.zeros_like(q)
    return Trajectory(np.array([float(time)]), q[None], zeros[None], zeros[None], "linear")


def stopping_trajectory(time: float, positions: Sequence[float], velocities: Sequence[float],
                        duration: float) -> Trajectory:
    """From ``positions`` moving at ``velocities`` to rest in ``duration`` seconds, then holding: ros_control's
    setHoldPosition with a stop_trajectory_duration. As there, the rest state is the midpoint of the quintic
    from (q, v) to (q, -v) over twice the duration (zero velocity by symmetry), and the stop is the quintic from
    (q, v) to that state; ``duration`` <= 0 holds ``positions`` at once."""
    q = np.asarray(positions, dtype=np.float64)
    v = np.asarray(velocities, dtype=np.float64)
    if duration <= 0.0:
        return hold_trajectory(time, q)
    zeros = np.zeros_like(q)
    there_and_back = Trajectory(np.array([time, time + 2.0 * duration]), np.stack([q, q]), np.stack([v, -v]),
                                np.stack([zeros, zeros]), "quintic")
    rest = there_and_back.sample(time + duration)
    return Trajectory(np.array([time, time + duration]), np.stack([q, rest.positions]),
                      np.stack([v, rest.velocities]), np.stack([zeros, rest.accelerations]), "quintic")
