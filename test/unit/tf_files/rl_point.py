"""A point on a line driven to a goal: the smallest RL task, for the RL actor's unit tests.

The test plays the world: ``point/state`` (Vector3Stamped: x = position) after each ``point/cmd`` (x =
velocity); the reset TF calls the world's ``reset_point`` service (std_srvs/Empty) and draws the goal.
``params["fail"]`` lets a test break one function on purpose.
"""
import math

import torch
from geometry_msgs.msg import Vector3, Vector3Stamped
from std_srvs.srv import Empty

from tf_node.transfer import action, episode_end, episode_reset, recorded_action, reward, terminal, world_state


_reset_attempts = [0]


@episode_reset
def new_goal(world, episode, params):
    _reset_attempts[0] += 1
    if params.get("fail") == "reset" and _reset_attempts[0] % 2 == 0:  # every other attempt fails
        raise RuntimeError("the world did not answer")
    world.call("reset_point", Empty)
    goal = [-0.5, 0.5][episode.eval_index % 2] if episode.evaluation else float(episode.rng.uniform(-0.8, 0.8))
    episode.data["goal"] = goal


@world_state("point/state", Vector3Stamped)
def observe(msg, episode):
    return torch.tensor([msg.vector.x - episode.data["goal"]])


@reward
def closer(msg, action, episode, params):
    if params.get("fail") == "reward_nan" and msg.header.seq % 5 == 0:
        return math.nan
    if params.get("fail") == "reward_raises" and msg.header.seq % 7 == 0:
        raise ValueError("no reward today")
    return -abs(msg.vector.x - episode.data["goal"])


@episode_end
def arrived(msg, episode):
    if abs(msg.vector.x - episode.data["goal"]) < 0.05:
        return terminal(success=True)
    return None


@action("point/cmd", Vector3Stamped)
def move(action, msg):
    reply = Vector3Stamped(vector=Vector3(float(action[0]), 0.0, 0.0))
    if msg is not None:  # None: the neutral action after a reset answers no state
        reply.header = msg.header
    return reply


@recorded_action("point/cmd", Vector3Stamped)
def recorded_move(msg):
    return [msg.vector.x]
