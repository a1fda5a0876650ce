"""A planner standing in for MoveIt!: IK to the goal, a quintic joint-space trajectory, waypoints.

The trajectory from ``q0`` to ``q1`` is the minimum-jerk quintic ``q(t) = q0 + (q1 - q0) s(t/T)`` with
``s(u) = 10u^3 - 15u^4 + 6u^5`` (zero velocity and acceleration at both ends); its duration ``T`` follows the
largest joint motion at ``max_joint_speed`` (peak speed of the profile = 1.875 |dq| / T), at least
``min_duration``. Waypoints are taken roughly time-equidistantly every ``waypoint_dt`` seconds (the last one is
the goal), and near-duplicates (joint change below ``dedup_tol`` rad from the previous kept waypoint) are
dropped, as one would thin out a MoveIt! plan.
"""
from __future__ import annotations

import dataclasses
from typing import List, Tuple

import numpy as np

PEAK = 1.875  # max of s'(u) for the minimum-jerk profile


@dataclasses.dataclass
class PlannerConfig:
    max_joint_speed: float = 1.0
    """rad/s, peak speed of the fastest joint."""
    min_duration: float = 1.0
    """s, shortest trajectory."""
    waypoint_dt: float = 0.22
    """s between waypoints (roughly; the last interval may be shorter)."""
    dedup_tol: float = 0.01
    """rad (max over joints): a waypoint closer than this to the previous kept one is dropped."""
    closed_loop_step: float = 0.2
    """rad (max over joints): the closed-loop label's largest step per control period (see bounded_step)."""


def quintic_profile(u: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """s(u), s'(u), s''(u) of the minimum-jerk profile on u in [0, 1] (clipped outside)."""
    u = np.clip(np.asarray(u, dtype=np.float64), 0.0, 1.0)
    return (10 * u ** 3 - 15 * u ** 4 + 6 * u ** 5, 30 * u ** 2 - 60 * u ** 3 + 30 * u ** 4,
            60 * u - 180 * u ** 2 + 120 * u ** 3)


def duration(q0, q1, config: PlannerConfig) -> float:
    span = float(np.max(np.abs(np.asarray(q1) - np.asarray(q0))))
    return max(config.min_duration, PEAK * span / config.max_joint_speed)


def quintic(q0, q1, T: float, t) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions, velocities, accelerations at times ``t`` (shape (N,)) -> each (N, J)."""
    q0, q1 = np.asarray(q0, dtype=np.float64), np.asarray(q1, dtype=np.float64)
    s, ds, dds = quintic_profile(np.asarray(t, dtype=np.float64) / T)
    d = q1 - q0
    return q0 + s[:, None] * d, (ds / T)[:, None] * d, (dds / T ** 2)[:, None] * d


def waypoints(q0, q1, config: PlannerConfig) -> Tuple[np.ndarray, np.ndarray]:
    """(times (K,), positions (K, J)) of the waypoints after the start, the last being ``q1``;
    near-duplicates of the previous kept waypoint (or of the start) dropped."""
    T = duration(q0, q1, config)
    n = max(1, int(round(T / config.waypoint_dt)))
    times = np.linspace(0.0, T, n + 1)[1:]
    positions, _, _ = quintic(q0, q1, T, times)
    positions[-1] = np.asarray(q1, dtype=np.float64)
    return dedup(np.asarray(q0, dtype=np.float64), times, positions, config.dedup_tol)


def bounded_step(q, goal, max_step: float) -> np.ndarray:
    """The closed-loop label: the next waypoint from ``q`` toward ``goal`` in joint space, a straight step of
    at most ``max_step`` rad on the fastest joint (the direction kept), the goal itself once it is that close.

    Unlike the next waypoint of a quintic planned once from the start pose, this depends only on the current
    pose and the goal, so the same (pose, sphere) always has the same label wherever the arm came from; it is
    the first control period of a constant-speed trajectory re-planned from ``q`` (at ``max_step`` per period).
    Works on single vectors (J,) and batches (N, J)."""
    q, goal = np.asarray(q, dtype=np.float64), np.asarray(goal, dtype=np.float64)
    d = goal - q
    span = np.max(np.abs(d), axis=-1, keepdims=True)
    scale = np.minimum(1.0, max_step / np.maximum(span, 1e-12))
    return q + d * scale


def dedup(q0: np.ndarray, times: np.ndarray, positions: np.ndarray, tol: float) -> Tuple[np.ndarray, np.ndarray]:
    """Drop waypoints within ``tol`` (max abs over joints) of the previous kept one; the last one (the goal)
    is always kept, replacing the previous kept one if that is a near-duplicate of it."""
    keep: List[int] = []
    previous = q0
    for i in range(len(times)):
        last = i == len(times) - 1
        if np.max(np.abs(positions[i] - previous)) < tol:
            if last:
                if keep:
                    keep[-1] = i
                else:
                    keep.append(i)
            continue
        keep.append(i)
        previous = positions[i]
    return times[keep], positions[keep]


class Planner:
    """IK (on the study's world, seeded from the home pose so one sphere position has one goal) + waypoints."""

    def __init__(self, world, config: PlannerConfig = PlannerConfig()):
        self.world = world
        self.config = config
        self.home = np.asarray(world.home, dtype=np.float64)

    def goal_joints(self, xyz) -> Tuple[np.ndarray, float]:
        """(goal joint positions, IK position error in m)."""
        q = self.world.inverse_kinematics(xyz, q_seed=self.home)
        error = float(np.linalg.norm(self.world.forward_kinematics(q)[0] - np.asarray(xyz)))
        return q, error

    def plan(self, q0, xyz):
        """(goal joints, waypoint times, waypoint positions, IK error)."""
        goal, error = self.goal_joints(xyz)
        times, positions = waypoints(q0, goal, self.config)
        return goal, times, positions, error
