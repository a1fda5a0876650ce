"""The UR10 reaching random spheres from its joint states and the sphere's position (case study 3).

Each episode the arm starts near its home pose (the three big joints perturbed) and a sphere lies at a
random point of the workspace cuboid. The policy moves the shoulder pan, shoulder lift and elbow joints
(the wrists hold their home angles) by a bounded step per control period, sent as a one-point joint
trajectory. It sees those joints, the end effector's position (forward kinematics of the joint states), the
sphere and the vector from one to the other. The reward is the progress toward the sphere, minus a cost per
step, plus a bonus on reaching it (within ``success_radius``), which ends the episode as terminal.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any, List, Mapping, Optional, Sequence

import numpy as np

from tf_node.core.episodes import EpisodeEnd, terminal
from tf_node.sim.ur10 import dh_forward_kinematics
from tf_node.typed_config import from_mapping

HOME = (0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0)
"""The arm's home pose (config/ur10_world.yaml's ur10.home_positions), JOINT_NAMES order."""
ACTED_JOINTS = 3
"""The policy moves joints 0..2 (pan, lift, elbow); the wrists hold HOME."""
OBSERVATION_SIZE = ACTED_JOINTS + 9
ACTION_SIZE = ACTED_JOINTS


@dataclasses.dataclass
class Ur10ReachParams:
    workspace_low: List[float] = dataclasses.field(default_factory=lambda: [0.45, -0.5, 0.2])
    """Lower corner of the cuboid the spheres are drawn in (docs/worlds.md), m."""
    workspace_high: List[float] = dataclasses.field(default_factory=lambda: [0.95, 0.5, 0.7])
    """Upper corner, m."""
    start_noise: float = 0.3
    """The three acted joints start at HOME plus a uniform offset of up to this, rad."""
    success_radius: float = 0.05
    """The sphere counts as reached when the end effector is this close, m (the issue: 5 cm)."""
    time_limit_s: float = 5.0
    """Sim seconds an episode may take (the issue: 5 s)."""
    control_period: float = 0.1
    """Sim seconds per action (the world's control period)."""
    max_step: float = 0.1
    """Action bound: joint change per control period, rad (1 rad/s at 0.1 s)."""
    progress_weight: float = 5.0
    """Reward per metre of progress toward the sphere."""
    step_cost: float = 0.01
    """Reward subtracted every step."""
    success_bonus: float = 1.0
    """Reward added on reaching the sphere."""
    eval_seed: int = 2025
    """Seed of the held-out evaluation spheres and starts, fixed across runs and frameworks."""
    eval_goals: int = 100
    """Size of the held-out set; evaluation episode i uses start i (mod this)."""

    @property
    def max_steps(self) -> int:
        return int(round(self.time_limit_s / self.control_period))

    @classmethod
    def from_mapping(cls, values: Optional[Mapping[str, Any]]) -> "Ur10ReachParams":
        return from_mapping(cls, dict(values or {}))


def end_effector(q: Sequence[float]) -> np.ndarray:
    """World position of tool0 (= ee_link's origin) for joint positions q; the arm's base is at the origin."""
    return dh_forward_kinematics(q)[:3, 3]


class Ur10ReachTask:
    """One episode's start, sphere and progress; the TFs keep one in ``episode.data``, the env in itself."""

    def __init__(self, params: Ur10ReachParams, start: np.ndarray, sphere: np.ndarray):
        self.params = params
        self.start_positions = start
        self.sphere = sphere
        self.last_distance = float(np.linalg.norm(end_effector(start) - sphere))

    @classmethod
    def start(cls, params: Ur10ReachParams, rng: np.random.Generator, eval_index: int = -1) -> "Ur10ReachTask":
        if eval_index >= 0:
            rng = np.random.default_rng([params.eval_seed, eval_index % params.eval_goals])
        q = np.array(HOME, dtype=np.float64)
        q[:ACTED_JOINTS] += rng.uniform(-params.start_noise, params.start_noise, ACTED_JOINTS)
        sphere = rng.uniform(params.workspace_low, params.workspace_high)
        return cls(params, q, sphere)

    def observation(self, q: Sequence[float]) -> np.ndarray:
        ee = end_effector(q)
        return np.concatenate([np.asarray(q[:ACTED_JOINTS]) / math.pi, ee, self.sphere,
                               self.sphere - ee]).astype(np.float32)

    def distance(self, q: Sequence[float]) -> float:
        return float(np.linalg.norm(end_effector(q) - self.sphere))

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
        (clipped to max_step), the wrists at HOME; the elbow kept inside its +-pi limit."""
        target = list(HOME)
        for i in range(ACTED_JOINTS):
            step = max(-self.params.max_step, min(self.params.max_step, float(action[i])))
            target[i] = float(q[i]) + step
        target[2] = max(-math.pi, min(math.pi, target[2]))
        return target

    @property
    def action_low(self):
        return [-self.params.max_step] * ACTED_JOINTS

    @property
    def action_high(self):
        return [self.params.max_step] * ACTED_JOINTS
