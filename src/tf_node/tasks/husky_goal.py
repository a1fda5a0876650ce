"""The Husky driving to a goal up to 3 m away, from reward alone (case study 3).

Each episode the Husky stands at the origin with a random heading and a goal lies at a random distance
(``goal_min``..``goal_max``) and bearing. The policy commands a Twist (linear, angular) at ``control_period``;
it sees the goal in its own base frame and its own velocity. The reward is the progress toward the goal
(metres closer, times ``progress_weight``), minus a small cost per step, plus ``success_bonus`` on reaching
it; reaching it (within ``success_radius``) ends the episode as terminal, the time limit as a cut.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any, Mapping, Optional, Tuple

import numpy as np

from tf_node.core.episodes import EpisodeEnd, terminal
from tf_node.typed_config import from_mapping


@dataclasses.dataclass
class HuskyGoalParams:
    goal_min: float = 0.5
    """Closest goal, m."""
    goal_max: float = 3.0
    """Farthest goal, m (the issue: up to 3 m away)."""
    success_radius: float = 0.2
    """The goal counts as reached within this distance of base_link, m."""
    time_limit_s: float = 15.0
    """Sim seconds an episode may take."""
    control_period: float = 0.1
    """Sim seconds per action (the world's control period); time_limit_s / control_period steps per episode."""
    max_linear: float = 1.0
    """Action bound on linear.x, m/s (the Husky's top speed)."""
    max_angular: float = 1.5
    """Action bound on angular.z, rad/s."""
    progress_weight: float = 2.0
    """Reward per metre of progress toward the goal."""
    step_cost: float = 0.01
    """Reward subtracted every step (so dawdling costs)."""
    success_bonus: float = 1.0
    """Reward added on reaching the goal."""
    eval_seed: int = 2024
    """Seed of the held-out evaluation goals, fixed across runs and seeds (not the experiment's seed)."""
    eval_goals: int = 100
    """Size of the held-out set; evaluation episode i uses goal i (mod this)."""

    @property
    def max_steps(self) -> int:
        return int(round(self.time_limit_s / self.control_period))

    @classmethod
    def from_mapping(cls, values: Optional[Mapping[str, Any]]) -> "HuskyGoalParams":
        return from_mapping(cls, dict(values or {}))


OBSERVATION_SIZE = 5
ACTION_SIZE = 2


def random_start(rng: np.random.Generator, params: HuskyGoalParams) -> Tuple[float, Tuple[float, float]]:
    """(start heading, goal (x, y)) with the Husky at the origin."""
    heading = float(rng.uniform(-math.pi, math.pi))
    # Uniform over the annulus's area, not its radius: far goals are as common as the ring is large.
    radius = math.sqrt(rng.uniform(params.goal_min ** 2, params.goal_max ** 2))
    bearing = float(rng.uniform(-math.pi, math.pi))
    return heading, (radius * math.cos(bearing), radius * math.sin(bearing))


def held_out_start(index: int, params: HuskyGoalParams) -> Tuple[float, Tuple[float, float]]:
    """Evaluation start ``index`` of the fixed held-out set (the same for every run, seed and framework)."""
    rng = np.random.default_rng([params.eval_seed, index % params.eval_goals])
    return random_start(rng, params)


class HuskyGoalTask:
    """One episode's goal and progress; the TFs keep one in ``episode.data``, the env in itself."""

    def __init__(self, params: HuskyGoalParams, heading: float, goal: Tuple[float, float]):
        self.params = params
        self.heading = heading
        self.goal = goal
        self.last_distance = math.hypot(*goal)  # the Husky starts at the origin

    @classmethod
    def start(cls, params: HuskyGoalParams, rng: np.random.Generator, eval_index: int = -1) -> "HuskyGoalTask":
        heading, goal = held_out_start(eval_index, params) if eval_index >= 0 else random_start(rng, params)
        return cls(params, heading, goal)

    def distance(self, x: float, y: float) -> float:
        return math.hypot(self.goal[0] - x, self.goal[1] - y)

    def observation(self, x: float, y: float, yaw: float, linear: float, angular: float) -> np.ndarray:
        """The goal in the base frame (m, scaled by goal_max), its distance, and the base twist."""
        dx, dy = self.goal[0] - x, self.goal[1] - y
        cos, sin = math.cos(yaw), math.sin(yaw)
        scale = self.params.goal_max
        forward, left = (cos * dx + sin * dy) / scale, (-sin * dx + cos * dy) / scale
        return np.array([forward, left, math.hypot(forward, left), linear / self.params.max_linear,
                         angular / self.params.max_angular], dtype=np.float32)

    def reward(self, x: float, y: float) -> float:
        """Progress since the last call, the step cost, and the bonus on arrival (call once per step)."""
        distance = self.distance(x, y)
        value = self.params.progress_weight * (self.last_distance - distance) - self.params.step_cost
        self.last_distance = distance
        if distance < self.params.success_radius:
            value += self.params.success_bonus
        return value

    def end(self, x: float, y: float) -> Optional[EpisodeEnd]:
        """Terminal with success on arrival; otherwise None (the time limit is the caller's step count)."""
        return terminal(success=True) if self.distance(x, y) < self.params.success_radius else None

    @property
    def action_low(self):
        return [-self.params.max_linear, -self.params.max_angular]

    @property
    def action_high(self):
        return [self.params.max_linear, self.params.max_angular]


def yaw_of(quaternion) -> float:
    """Yaw of an (x, y, z, w) quaternion, rad."""
    x, y, z, w = quaternion
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
