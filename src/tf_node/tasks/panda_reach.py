"""The Franka Panda reaching random goals from its joint states and the goal's position (issue #26's case study
on a robot nobody here wrote: pybullet_data's panda.urdf, driven through its arm_controller only).

Each episode the arm starts near its home pose (the three acted joints perturbed) and a goal lies at a random
point of a cuboid in front of it. The policy moves joints 1, 2 and 4 (base yaw, shoulder, elbow; the others hold
home) by a bounded step per control period, sent as a one-point JointTrajectory to the position
JointTrajectoryController. It sees those joints, the grasp point's position (forward kinematics of the URDF
chain, as robot_state_publisher computes it), the goal and the vector from one to the other. The reward is the
progress toward the goal, minus a cost per step, plus a bonus on reaching it (within ``success_radius``), which
ends the episode as terminal. The same module serves the TFs over ROS and the gymnasium env (SB3).
"""
from __future__ import annotations

import dataclasses
import functools
import math
from typing import Any, List, Mapping, Optional, Sequence

import numpy as np

from tf_node.core.episodes import EpisodeEnd, terminal
from tf_node.sim.description import load_description
from tf_node.sim.kinematics import KinematicChain
from tf_node.typed_config import from_mapping

ARM_JOINTS = tuple(f"panda_joint{i}" for i in range(1, 8))
"""The arm controller's joints (config/robots/panda_controllers.yaml), in order."""
HOME = (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785)
"""Franka's ready pose, ARM_JOINTS order."""
ACTED = (0, 1, 3)
"""The policy moves panda_joint1, 2 and 4; the others hold HOME."""
OBSERVATION_SIZE = len(ACTED) + 9
ACTION_SIZE = len(ACTED)
ROOT_LINK, TIP_LINK = "panda_link0", "panda_grasptarget"


@functools.lru_cache(maxsize=1)
def chain() -> KinematicChain:
    """The URDF chain from the base to the grasp point (read once per process)."""
    return KinematicChain(load_description("franka_panda/panda.urdf"), ROOT_LINK, TIP_LINK)


@functools.lru_cache(maxsize=1)
def acted_limits() -> np.ndarray:
    """(lower, upper) of the acted joints from the URDF, shape (2, 3)."""
    joints = load_description("franka_panda/panda.urdf").joints
    return np.array([[joints[ARM_JOINTS[i]].lower for i in ACTED], [joints[ARM_JOINTS[i]].upper for i in ACTED]])


def grasp_point(q: Sequence[float]) -> np.ndarray:
    """World position of panda_grasptarget for the seven arm joints (the base is at the world origin)."""
    return chain().position(list(q))


@dataclasses.dataclass
class PandaReachParams:
    workspace_low: List[float] = dataclasses.field(default_factory=lambda: [0.35, -0.25, 0.15])
    """Lower corner of the goals' cuboid, m (every point of it is reachable with the three acted joints)."""
    workspace_high: List[float] = dataclasses.field(default_factory=lambda: [0.65, 0.25, 0.55])
    """Upper corner, m."""
    start_noise: float = 0.3
    """The acted joints start at HOME plus a uniform offset of up to this, rad."""
    success_radius: float = 0.05
    """Reached when the grasp point is this close to the goal, m."""
    time_limit_s: float = 5.0
    """Sim seconds an episode may take."""
    control_period: float = 0.1
    """Sim seconds per action (the world's control period: config/worlds/rl_panda_reach.yaml)."""
    max_step: float = 0.1
    """Action bound: joint change per control period, rad (1 rad/s, under the Panda's 2.175 rad/s)."""
    progress_weight: float = 5.0
    """Reward per metre of progress toward the goal."""
    step_cost: float = 0.01
    success_bonus: float = 1.0
    eval_seed: int = 2026
    """Seed of the held-out evaluation goals and starts, fixed across runs and frameworks."""
    eval_goals: int = 100
    """Size of the held-out set; evaluation episode i uses start i (mod this)."""

    @property
    def max_steps(self) -> int:
        return int(round(self.time_limit_s / self.control_period))

    @classmethod
    def from_mapping(cls, values: Optional[Mapping[str, Any]]) -> "PandaReachParams":
        return from_mapping(cls, dict(values or {}))


class PandaReachTask:
    """One episode's start, goal and progress; the TFs keep one in ``episode.data``, the env in itself."""

    def __init__(self, params: PandaReachParams, start: np.ndarray, goal: np.ndarray):
        self.params = params
        self.start_positions = start
        self.goal = goal
        self.last_distance = self.distance(start)

    @classmethod
    def start(cls, params: PandaReachParams, rng: np.random.Generator, eval_index: int = -1) -> "PandaReachTask":
        if eval_index >= 0:
            rng = np.random.default_rng([params.eval_seed, eval_index % params.eval_goals])
        q = np.array(HOME, dtype=np.float64)
        q[list(ACTED)] += rng.uniform(-params.start_noise, params.start_noise, len(ACTED))
        goal = rng.uniform(params.workspace_low, params.workspace_high)
        return cls(params, q, goal)

    def observation(self, q: Sequence[float]) -> np.ndarray:
        tip = grasp_point(q)
        acted = np.asarray([q[i] for i in ACTED]) / math.pi
        return np.concatenate([acted, tip, self.goal, self.goal - tip]).astype(np.float32)

    def distance(self, q: Sequence[float]) -> float:
        return float(np.linalg.norm(grasp_point(q) - self.goal))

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
        """The seven joint positions one control period from now: the acted joints moved by ``action``
        (clipped to max_step, then into their URDF limits, which the controller would refuse to pass), the
        others at HOME."""
        low, high = acted_limits()
        target = list(HOME)
        for k, i in enumerate(ACTED):
            step = max(-self.params.max_step, min(self.params.max_step, float(action[k])))
            target[i] = min(max(float(q[i]) + step, float(low[k])), float(high[k]))
        return target

    @property
    def action_low(self):
        return [-self.params.max_step] * ACTION_SIZE

    @property
    def action_high(self):
        return [self.params.max_step] * ACTION_SIZE
