"""``Ur10ReachEnv``: the UR10 reaching task (:mod:`tf_node.tasks.ur10_reach`) as a gymnasium environment, on the
generic bullet world with the world file and controller YAML that launch/rl_ur10_world.launch gives the ROS
node (:mod:`tf_node.sim.thesis_ur10`), driven the same way: a one-point trajectory to ``arm_controller`` per
step."""
from __future__ import annotations

from typing import Any, Dict, Optional

import gymnasium
import numpy as np

from tf_node.sim.arm import ArmRobot
from tf_node.sim.thesis_ur10 import JOINT_NAMES, RL_WORLD, SPHERE, thesis_ur10
from tf_node.sim.trajectory import TrajectoryCommand, TrajectoryPoint
from tf_node.tasks.ur10_reach import ACTION_SIZE, OBSERVATION_SIZE, Ur10ReachParams, Ur10ReachTask


def ur10_rl_world(params: Ur10ReachParams, seed: int = 0) -> ArmRobot:
    """The study's world (config/worlds/ur10_rl.yaml), lockstep and fast as the ROS node runs it for tf_node."""
    arm = thesis_ur10(RL_WORLD, seed=seed)
    if abs(arm.world.config.control_period - params.control_period) > 1e-9:
        arm.close()
        raise ValueError(f"the world's control period {arm.world.config.control_period} s is not the task's "
                         f"{params.control_period} s ({RL_WORLD})")
    return arm


class Ur10ReachEnv(gymnasium.Env):
    """Observation: the three acted joints, the end effector, the sphere, sphere - end effector (12 floats);
    action: the three joints' change per period (rad). ``reset(options={"eval_index": i})`` sets up
    held-out start i, as tf_node's evaluation episode i does."""

    metadata = {"render_modes": []}

    def __init__(self, params: Optional[Dict[str, Any]] = None, seed: int = 0):
        self.params = Ur10ReachParams.from_mapping(params)
        self.world = ur10_rl_world(self.params, seed)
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
        self.world.world.set_model_state(SPHERE, [float(v) for v in self.task.sphere])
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
