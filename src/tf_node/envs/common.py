"""What the RL envs share: the world config of an RL study's lockstep world."""
from __future__ import annotations

from tf_node.sim.config import WorldConfig


def rl_world_config(world: str, control_period: float, seed: int = 0) -> WorldConfig:
    """The world of ``config/rl_<world>_world.yaml``: lockstep, fast, no /clock, one control period per
    ``control_period`` sim seconds (as the bullet node runs it for tf_node)."""
    config = WorldConfig(world=world, seed=seed, mode="lockstep", fast=True, publish_clock=False, robot_model=world)
    config.control_period_steps = int(round(control_period / config.time_step))
    config.validate()
    return config
