"""Gymnasium environments of the bullet worlds, ROS-free, for Stable-Baselines3 and other gym users.

They drive the same ROS-free worlds the bullet node wraps (:mod:`tf_node.sim`) with the same task code the
RL transfer functions call (:mod:`tf_node.tasks`), stepping one control period per action as a lockstep
world does: a comparison between tf_node over ROS and an SB3 agent on these is a comparison of frameworks,
not of problems.
"""
from tf_node.envs.husky_goal import HuskyGoalEnv

__all__ = ["HuskyGoalEnv"]
