"""``HuskyGoalEnv``: the Husky goal task (:mod:`tf_node.tasks.husky_goal`) as a gymnasium environment."""
from __future__ import annotations

from typing import Any, Dict, Optional

import gymnasium
import numpy as np

from tf_node.sim.thesis_husky import thesis_husky
from tf_node.sim.wheeled import WheeledRobot
from tf_node.tasks.husky_goal import ACTION_SIZE, OBSERVATION_SIZE, HuskyGoalParams, HuskyGoalTask, yaw_of


RL_WORLD = "config/worlds/husky_rl.yaml"
"""The world rl_husky_world.launch starts for tf_node: a ground plane, one control period per action."""


def husky_rl_world(params: HuskyGoalParams, seed: int = 0) -> WheeledRobot:
    """The thesis's Husky in :data:`RL_WORLD`, in fast lockstep, as the bullet node runs it for tf_node; the
    world file's control period must be the task's."""
    robot = thesis_husky(RL_WORLD, seed=seed)
    if abs(robot.config.control_period - params.control_period) > 1e-9:
        robot.close()
        raise ValueError(f"{RL_WORLD}: control period {robot.config.control_period} s, the task's is "
                         f"{params.control_period} s")
    return robot


class HuskyGoalEnv(gymnasium.Env):
    """Observation: the goal in the base frame, its distance, the base twist (5 floats); action: Twist's
    (linear.x, angular.z) within the task's bounds. ``reset(options={"eval_index": i})`` sets up held-out
    start i, the same one tf_node's evaluation episode i uses."""

    metadata = {"render_modes": []}

    def __init__(self, params: Optional[Dict[str, Any]] = None):
        self.params = HuskyGoalParams.from_mapping(params)
        self.world = husky_rl_world(self.params)
        self.action_space = gymnasium.spaces.Box(np.array([-self.params.max_linear, -self.params.max_angular],
                                                          dtype=np.float32),
                                                 np.array([self.params.max_linear, self.params.max_angular],
                                                          dtype=np.float32), (ACTION_SIZE,), np.float32)
        self.observation_space = gymnasium.spaces.Box(-np.inf, np.inf, (OBSERVATION_SIZE,), np.float32)
        self.task: Optional[HuskyGoalTask] = None
        self.steps = 0

    def _observe(self):
        odometry = self.world.odometry()
        x, y = odometry.position[0], odometry.position[1]
        return self.task.observation(x, y, yaw_of(odometry.orientation), odometry.linear[0], odometry.angular[2]), x, y

    def reset(self, *, seed: Optional[int] = None, options: Optional[Dict[str, Any]] = None):
        super().reset(seed=seed)
        eval_index = int((options or {}).get("eval_index", -1))
        self.task = HuskyGoalTask.start(self.params, self.np_random, eval_index)
        # As the reset TF and the actor do over ROS: teleport at rest, a zero command, one control period.
        self.world.set_base_pose(0.0, 0.0, self.task.heading)
        self.world.apply_twist(0.0, 0.0)
        self.world.advance()
        self.steps = 0
        observation, _, _ = self._observe()
        return observation, {"goal": self.task.goal}

    def step(self, action):
        action = np.clip(np.asarray(action, dtype=np.float64), self.action_space.low, self.action_space.high)
        self.world.apply_twist(float(action[0]), float(action[1]))
        self.world.advance()
        self.steps += 1
        observation, x, y = self._observe()
        end = self.task.end(x, y)
        reward = self.task.reward(x, y)
        terminated = end is not None and end.terminal
        truncated = not terminated and self.steps >= self.params.max_steps
        return observation, reward, terminated, truncated, {"is_success": end is not None and end.success}

    def close(self):
        self.world.close()
