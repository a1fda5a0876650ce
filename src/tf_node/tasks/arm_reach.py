"""An arm reaching random goals from its joint states, for any arm: the task of ``ur10_reach`` and ``panda_reach``.

Each episode the arm starts near its home pose (the acted joints perturbed) and a goal lies at a random point
of a cuboid. The policy moves the acted joints (the others hold home) by a bounded step per control period,
sent as a one-point joint trajectory. It sees those joints, the end effector's position (forward kinematics of
the joint states), the goal and the vector from one to the other. The reward is the progress toward the goal,
minus a cost per step, plus a bonus on reaching it (within ``success_radius``), which ends the episode as
terminal. An arm is an :class:`Arm`: its home pose, which joints act, its forward kinematics, and the range a
command is kept in (what the arm's controller would refuse past).
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any, Callable, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from tf_node.core.episodes import EpisodeEnd, terminal
from tf_node.typed_config import from_mapping


@dataclasses.dataclass(frozen=True)
class Arm:
    """What the task needs to know of one arm."""

    home: Tuple[float, ...]
    """Joint positions at home, in the arm controller's joint order."""
    acted: Tuple[int, ...]
    """Indices of the joints the policy moves."""
    end_effector: Callable[[Sequence[float]], np.ndarray]
    """World position of the end effector for all joint positions (the arm's base at the world origin)."""
    command_low: Tuple[float, ...]
    """Per acted joint, the lowest position a command may ask for (-inf: any)."""
    command_high: Tuple[float, ...]


@dataclasses.dataclass
class ReachParams:
    """The fields both reaching tasks have; each task's subclass sets its own defaults."""

    workspace_low: List[float] = dataclasses.field(default_factory=lambda: [0.45, -0.5, 0.2])
    """Lower corner of the cuboid the goals are drawn in, m."""
    workspace_high: List[float] = dataclasses.field(default_factory=lambda: [0.95, 0.5, 0.7])
    """Upper corner, m."""
    start_noise: float = 0.3
    """The acted joints start at home plus a uniform offset of up to this, rad."""
    success_radius: float = 0.05
    """The goal counts as reached when the end effector is this close, m."""
    time_limit_s: float = 5.0
    """Sim seconds an episode may take."""
    control_period: float = 0.1
    """Sim seconds per action (the world's control period)."""
    max_step: float = 0.1
    """Action bound: joint change per control period, rad (1 rad/s at 0.1 s)."""
    progress_weight: float = 5.0
    """Reward per metre of progress toward the goal."""
    step_cost: float = 0.01
    """Reward subtracted every step."""
    success_bonus: float = 1.0
    """Reward added on reaching the goal."""
    eval_seed: int = 2025
    """Seed of the held-out evaluation goals and starts, fixed across runs and frameworks."""
    eval_goals: int = 100
    """Size of the held-out set; evaluation episode i uses start i (mod this)."""

    @property
    def max_steps(self) -> int:
        return int(round(self.time_limit_s / self.control_period))

    @classmethod
    def from_mapping(cls, values: Optional[Mapping[str, Any]]):
        return from_mapping(cls, dict(values or {}))


class ReachTask:
    """One episode's start, goal and progress; the TFs keep one in ``episode.data``, the env in itself.
    Subclasses set ``arm``."""

    arm: Arm

    def __init__(self, params: ReachParams, start: np.ndarray, goal: np.ndarray):
        self.params = params
        self.start_positions = start
        self.goal = goal
        self.last_distance = float(np.linalg.norm(self.arm.end_effector(start) - goal))

    @classmethod
    def start(cls, params: ReachParams, rng: np.random.Generator, eval_index: int = -1):
        if eval_index >= 0:
            rng = np.random.default_rng([params.eval_seed, eval_index % params.eval_goals])
        q = np.array(cls.arm.home, dtype=np.float64)
        q[list(cls.arm.acted)] += rng.uniform(-params.start_noise, params.start_noise, len(cls.arm.acted))
        goal = rng.uniform(params.workspace_low, params.workspace_high)
        return cls(params, q, goal)

    def observation(self, q: Sequence[float]) -> np.ndarray:
        tip = self.arm.end_effector(q)
        acted = np.asarray([q[i] for i in self.arm.acted]) / math.pi
        return np.concatenate([acted, tip, self.goal, self.goal - tip]).astype(np.float32)

    def distance(self, q: Sequence[float]) -> float:
        return float(np.linalg.norm(self.arm.end_effector(q) - self.goal))

    def reward(self, q: Sequence[float]) -> float:
        """Progress since the last call, the step cost, and the bonus on arrival (call once per step)."""
        distance = self.distance(q)
        value = self.params.progress_weight * (self.last_distance - distance) - self.params.step_cost
        self.last_distance = distance
        if distance < self.params.success_radius:
            value += self.params.success_bonus
        return value

    def end(self, q: Sequence[float]) -> Optional[EpisodeEnd]:
        return terminal(success=True) if self.distance(q) < self.params.success_radius else None

    def command(self, q: Sequence[float], action: Sequence[float]) -> List[float]:
        """The joint positions to reach one control period from now: the acted joints moved by ``action``
        (clipped to max_step, then into the arm's command range), the others at home."""
        target = list(self.arm.home)
        for k, i in enumerate(self.arm.acted):
            step = max(-self.params.max_step, min(self.params.max_step, float(action[k])))
            target[i] = min(max(float(q[i]) + step, self.arm.command_low[k]), self.arm.command_high[k])
        return target

    @property
    def action_low(self):
        return [-self.params.max_step] * len(self.arm.acted)

    @property
    def action_high(self):
        return [self.params.max_step] * len(self.arm.acted)
