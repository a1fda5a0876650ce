"""Transfer functions of case study 3 (RL): the Husky drives to a goal up to 3 m away, learning from reward.

# ---- This file is the user-editable part of the system. ----------------------------------------------
# tf_node loads it (config key ``transfer.files``) and reloads it when it changes on disk. With
# ``algorithm.name: td3`` or ``sac`` in the config, tf_node learns from what these functions say:
#   @world_state   the odometry message -> the policy's observation
#   @action        the policy's action (already scaled to algorithm.action_low/high) -> the Twist sent
#   @reward        the reward of the step that led to this odometry message
#   @episode_end   terminal(success=True) when the goal is reached (the time limit is episodes.max_steps)
#   @episode_reset the next episode: the Husky back at the origin with a new heading, and a new goal
#   @recorded_action  a recorded Twist -> the action: training from bags (offline.dataset), not used online
# The task itself (observation, reward, goals) is ROS-free code in tf_node.tasks.husky_goal, shared with the
# gymnasium environment tf_node.envs.HuskyGoalEnv, so Stable-Baselines3 learns the very same problem.
# Constants come from the config's ``transfer.params`` (argument ``params``): params["husky_goal"] holds the
# fields of tf_node.tasks.husky_goal.HuskyGoalParams. Topics and services are relative: each actor drives
# the world in its own namespace.
# --------------------------------------------------------------------------------------------------------
"""
from geometry_msgs.msg import Pose, Quaternion, Twist
from nav_msgs.msg import Odometry

from tf_node.srv import SetModelState
from tf_node.tasks.husky_goal import HuskyGoalParams, HuskyGoalTask, yaw_of
from tf_node.transfer import action, episode_end, episode_reset, recorded_action, reward, world_state


def _pose(msg):
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    return p.x, p.y, yaw_of((q.x, q.y, q.z, q.w))


@episode_reset
def new_goal(world, episode, params):
    """Teleport the Husky to the origin at rest with the episode's heading; the goal goes into episode.data.

    An evaluation episode (``episode.eval_index`` >= 0) takes held-out start i, the same for every run."""
    task_params = HuskyGoalParams.from_mapping(params.get("husky_goal"))
    task = HuskyGoalTask.start(task_params, episode.rng, episode.eval_index)
    pose = Pose()
    pose.position.z = params.get("start_z", 0.02)  # the Husky's spawn height (husky_world.launch's z)
    pose.orientation = Quaternion(0.0, 0.0, *_half_turn(task.heading))
    response = world.call("set_model_state", SetModelState, model_name="husky", pose=pose, twist=Twist(),
                          reference_frame="world")
    if not response.success:
        raise RuntimeError(f"set_model_state refused: {response.status_message}")
    episode.data["task"] = task


def _half_turn(yaw):
    import math

    return math.sin(yaw / 2.0), math.cos(yaw / 2.0)


@world_state("odom", Odometry)
def observation(msg, episode):
    """The goal in the base frame, its distance, and the base twist (tf_node.tasks.husky_goal)."""
    x, y, yaw = _pose(msg)
    return episode.data["task"].observation(x, y, yaw, msg.twist.twist.linear.x, msg.twist.twist.angular.z)


@reward
def progress(msg, action, episode):
    x, y, _ = _pose(msg)
    return episode.data["task"].reward(x, y)


@episode_end
def reached(msg, episode):
    x, y, _ = _pose(msg)
    return episode.data["task"].end(x, y)


@action("cmd_vel", Twist)
def drive(action, msg):
    """The action (linear m/s, angular rad/s), already within algorithm.action_low/high (``msg`` is None for
    the neutral action after a reset, which this command does not need)."""
    command = Twist()
    command.linear.x, command.angular.z = float(action[0]), float(action[1])
    return command


@recorded_action("cmd_vel", Twist)
def recorded_drive(msg):
    """The inverse of ``drive``: a recorded command (tf_node's own, a joystick's) as the action it stands for."""
    return [msg.linear.x, msg.angular.z]
