"""``PandaReachEnv``: the Panda reaching task (:mod:`tf_node.tasks.panda_reach`) as a gymnasium environment, on
the generic bullet world with the same world file and controller YAML that launch/rl_panda_reach_world.launch
gives the ROS node, and driven the same way: a one-point trajectory to ``arm_controller`` per step."""
from __future__ import annotations

from typing import Any, Dict, Optional

import gymnasium
import numpy as np
import yaml

from tf_node.sim.description import load_description
from tf_node.sim.robot_world import RobotWorld
from tf_node.sim.scene import RobotSpec, RobotWorldConfig, config_file, load_world_file
from tf_node.sim.trajectory import TrajectoryCommand, TrajectoryPoint
from tf_node.tasks.panda_reach import (ACTION_SIZE, ARM_JOINTS, HOME, OBSERVATION_SIZE, PandaReachParams,
                                       PandaReachTask)

MODEL = "panda"


def panda_rl_world(params: PandaReachParams, seed: int = 0) -> RobotWorld:
    """The study's world: config/worlds/rl_panda_reach.yaml, the Panda with config/robots/panda_rl_controllers.yaml,
    lockstep and fast (as the ROS node runs it for tf_node)."""
    scene = load_world_file(config_file("worlds", "rl_panda_reach.yaml"))
    world = RobotWorld(RobotWorldConfig(scene=scene, seed=seed, mode="lockstep", fast=True, publish_clock=False))
    if abs(world.config.control_period - params.control_period) > 1e-9:
        raise ValueError(f"the world's control period {world.config.control_period} s is not the task's "
                         f"{params.control_period} s (config/worlds/rl_panda_reach.yaml)")
    with open(config_file("robots", "panda_rl_controllers.yaml")) as stream:
        controllers = yaml.safe_load(stream)
    world.add_robot(RobotSpec(f"/{MODEL}", MODEL, spawn=["joint_state_controller", "arm_controller"],
                              fixed_base=True, joint_positions=dict(zip(ARM_JOINTS, HOME))),
                    load_description("franka_panda/panda.urdf"), controllers)
    return world


class PandaReachEnv(gymnasium.Env):
    """Observation: the three acted joints, the grasp point, the goal, goal - grasp point (12 floats); action:
    the three joints' change per period (rad). ``reset(options={"eval_index": i})`` sets up held-out start i,
    as tf_node's evaluation episode i does."""

    metadata = {"render_modes": []}

    def __init__(self, params: Optional[Dict[str, Any]] = None, seed: int = 0):
        self.params = PandaReachParams.from_mapping(params)
        self.world = panda_rl_world(self.params, seed)
        self.robot = self.world.robots[MODEL].robot
        bound = np.full(ACTION_SIZE, self.params.max_step, dtype=np.float32)
        self.action_space = gymnasium.spaces.Box(-bound, bound, (ACTION_SIZE,), np.float32)
        self.observation_space = gymnasium.spaces.Box(-np.inf, np.inf, (OBSERVATION_SIZE,), np.float32)
        self.task: Optional[PandaReachTask] = None
        self.steps = 0

    def joints(self):
        return self.robot.joint_states(ARM_JOINTS)[0]

    def reset(self, *, seed: Optional[int] = None, options: Optional[Dict[str, Any]] = None):
        super().reset(seed=seed)
        self.task = PandaReachTask.start(self.params, self.np_random, int((options or {}).get("eval_index", -1)))
        # As the reset TF and the actor do over ROS: set_model_configuration, move the goal, hold one period.
        self.world.set_model_configuration(MODEL, dict(zip(ARM_JOINTS, self.task.start_positions)))
        self.world.set_model_state("goal", self.task.goal)
        self._command(np.zeros(ACTION_SIZE), self.task.start_positions)
        self.steps = 0
        return self.task.observation(self.joints()), {"goal": self.task.goal}

    def _command(self, action, q=None):
        target = self.task.command(self.joints() if q is None else q, action)
        self.world.command(MODEL, "arm_controller", "command", TrajectoryCommand(
            list(ARM_JOINTS), [TrajectoryPoint(target, time_from_start=self.params.control_period)]))
        self.world.advance()
        return self.joints()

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
