"""Transfer functions of case study 3 (RL): the UR10 reaches random spheres, learning from reward.

# ---- This file is the user-editable part of the system. ----------------------------------------------
# With ``algorithm.name: td3`` or ``sac`` in the config, tf_node learns from what these functions say:
#   @world_state   the joint states -> the observation (joints, end effector by forward kinematics, sphere)
#   @action        the action (joint steps, within algorithm.action_low/high) -> a one-point JointTrajectory
#   @reward        progress toward the sphere, a cost per step, a bonus on arrival
#   @episode_end   terminal(success=True) within 5 cm (the time limit is episodes.max_steps)
#   @episode_reset the arm near home and a new sphere, through set_model_configuration and set_model_state
#   @recorded_action  a recorded trajectory -> the joint steps it commanded: training from bags, not used online
# The task (tf_node.tasks.ur10_reach) is ROS-free and shared with tf_node.envs.Ur10ReachEnv, so
# Stable-Baselines3 learns the very same problem. params["ur10_reach"]: fields of Ur10ReachParams.
# --------------------------------------------------------------------------------------------------------
"""
import rospy
from geometry_msgs.msg import Pose
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from tf_node.sim.thesis_ur10 import JOINT_NAMES
from tf_node.srv import SetModelConfiguration, SetModelState
from tf_node.tasks.ur10_reach import ACTED_JOINTS, Ur10ReachParams, Ur10ReachTask
from tf_node.transfer import action, episode_end, episode_reset, latest, recorded_action, reward, world_state


def _positions(msg):
    """The six joint positions in JOINT_NAMES order, whatever order the message lists them in."""
    by_name = dict(zip(msg.name, msg.position))
    return [by_name[name] for name in JOINT_NAMES]


@episode_reset
def new_sphere(world, episode, params):
    task = Ur10ReachTask.start(Ur10ReachParams.from_mapping(params.get("ur10_reach")), episode.rng,
                               episode.eval_index)
    response = world.call("set_model_configuration", SetModelConfiguration, model_name="ur10",
                          joint_names=list(JOINT_NAMES), joint_positions=[float(v) for v in task.start_positions])
    if not response.success:
        raise RuntimeError(f"set_model_configuration refused: {response.status_message}")
    pose = Pose()
    pose.position.x, pose.position.y, pose.position.z = (float(v) for v in task.sphere)
    pose.orientation.w = 1.0
    response = world.call("set_model_state", SetModelState, model_name="sphere", pose=pose, reference_frame="world")
    if not response.success:
        raise RuntimeError(f"set_model_state refused: {response.status_message}")
    episode.data["task"] = task


@world_state("joint_states", JointState)
def observation(msg, episode):
    return episode.data["task"].observation(_positions(msg))


@reward
def progress(msg, action, episode):
    return episode.data["task"].reward(_positions(msg))


@episode_end
def reached(msg, episode):
    return episode.data["task"].end(_positions(msg))


@action("arm_controller/command", JointTrajectory)
def move(action, msg, episode):
    """A one-point trajectory: the acted joints one bounded step on, reached one control period from now.

    ``msg`` is None for the neutral action tf_node sends right after a reset: then hold the new start pose."""
    task = episode.data.get("task")
    if task is None:  # a reset that failed: send nothing, the world's own hold keeps the arm still
        return None
    joints = task.start_positions if msg is None else _positions(msg)
    command = JointTrajectory(joint_names=list(JOINT_NAMES))
    point = JointTrajectoryPoint(positions=task.command(joints, action))
    point.time_from_start = rospy.Duration.from_sec(task.params.control_period)
    command.points.append(point)
    return command


@recorded_action("arm_controller/command", JointTrajectory)
@latest("joints", "joint_states", JointState)
def recorded_move(msg, joints):
    """The inverse of ``move``: the step of each acted joint from the state the command answered (the latest
    joint states before it); None before the first state, or for an empty trajectory."""
    if joints is None or not msg.points:
        return None
    q = _positions(joints)
    target = dict(zip(msg.joint_names, msg.points[0].positions))
    return [target[name] - q[i] for i, name in enumerate(JOINT_NAMES[:ACTED_JOINTS])]
