"""``Ur10ReachEnv``: the UR10 reaching task (:mod:`tf_node.tasks.ur10_reach`) as a gymnasium environment."""
from __future__ import annotations

from typing import Any, Dict, Optional

import gymnasium
import numpy as np

from tf_node.envs.common import rl_world_config
from tf_node.sim.config import WorldConfig
from tf_node.sim.trajectory import TrajectoryCommand, TrajectoryPoint
from tf_node.sim.ur10 import JOINT_NAMES, Ur10World
from tf_node.tasks.ur10_reach import ACTION_SIZE, OBSERVATION_SIZE, Ur10ReachParams, Ur10ReachTask


def ur10_rl_world_config(params: Ur10ReachParams, seed: int = 0) -> WorldConfig:
    """The world of config/rl_*_world.yaml for this task (its control period)."""
    return rl_world_config("ur10", params.control_period, seed)


class Ur10ReachEnv(gymnasium.Env):
    """Observation: the three acted joints, the end effector, the sphere, sphere - end effector (12 floats);
    action: the three joints' change per period (rad). ``reset(options={"eval_index": i})`` sets up
    held-out start i, as tf_node's evaluation episode i does."""

    metadata = {"render_modes": []}

    def __init__(self, params: Optional[Dict[str, Any]] = None, world_config: Optional[WorldConfig] = None):
        self.params = Ur10ReachParams.from_mapping(params)
        self.world = Ur10World(world_config or ur10_rl_world_config(self.params))
        bound = np.full(ACTION_SIZE, self.params.max_step, dtype=np.float32)
        self.action_space = gymnasium.spaces.Box(-bound, bound, (ACTION_SIZE,), np.float32)
        self.observation_space = gymnasium.spaces.Box(-np.inf, np.inf, (OBSERVATION_SIZE,), np.float32)
        self.task: Optional[Ur10ReachTask] = None
        self.steps = 0

    def reset(self, *, seed: Optional[int] = None, options: Optional[Dict[str, Any]] = None):
        super().reset(seed=seed)
        self.task = Ur10ReachTask.start(self.params, self.np_random, int((options or {}).get("eval_index", -1)))
        # As the reset TF and the actor do over ROS: teleport the arm and the sphere, hold for one period.
        self.world.set_joint_positions(self.task.start_positions)
        self.world.set_sphere_position(self.task.sphere)
        self._command(np.zeros(ACTION_SIZE))
        self.steps = 0
        return self.task.observation(self.world.joint_positions()), {"sphere": self.task.sphere}

    def _command(self, action) -> np.ndarray:
        q = self.world.joint_positions()
        target = self.task.command(q, action)
        self.world.execute_trajectory(TrajectoryCommand(
            list(JOINT_NAMES), [TrajectoryPoint(target, time_from_start=self.params.control_period)]))
        self.world.advance()
        return self.world.joint_positions()

    def step(self, action):
        q = self._command(np.asarray(action, dtype=np.float64))
        self.steps += 1
        end = self.task.end(q)
        reward = self.task.reward(q)
        terminated = end is not None and end.terminal
        truncated = not terminated and self.steps >= self.params.max_steps
        return self.task.observation(q), reward, terminated, truncated, {"is_success": end is not None and end.success}

    def close(self):
        self.world.close()
