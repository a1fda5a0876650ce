"""Transfer functions of the Panda reaching study (issue #26): a robot nobody here wrote learns from reward.

# ---- This file is the user-editable part of the system. ----------------------------------------------
# The Panda is pybullet_data's panda.urdf in the generic bullet world (launch/rl_panda_reach_world.launch):
# everything goes through its ros_control controllers' topics and Gazebo's services, as it would in Gazebo.
#   @world_state   /<world>/joint_states -> the observation (acted joints, grasp point by the URDF's forward
#                  kinematics, goal, goal - grasp point)
#   @action        the action (joint steps, within algorithm.action_low/high) -> a one-point JointTrajectory on
#                  arm_controller/command (position_controllers/JointTrajectoryController)
#   @reward        progress toward the goal, a cost per step, a bonus on arrival
#   @episode_end   terminal(success=True) within 5 cm (the time limit is episodes.max_steps)
#   @episode_reset the arm near home and a new goal, through set_model_configuration and set_model_state
# The task (tf_node.tasks.panda_reach) is ROS-free and shared with tf_node.envs.PandaReachEnv, so
# Stable-Baselines3 learns the very same problem. params["panda_reach"]: fields of PandaReachParams.
# --------------------------------------------------------------------------------------------------------
"""
import rospy
from geometry_msgs.msg import Pose
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from tf_node.srv import SetModelConfiguration, SetModelState
from tf_node.tasks.panda_reach import ARM_JOINTS, PandaReachParams, PandaReachTask
from tf_node.transfer import action, episode_end, episode_reset, reward, world_state


def _positions(msg):
    """The seven arm joints in ARM_JOINTS order (joint_states also lists the fingers, in the URDF's order)."""
    by_name = dict(zip(msg.name, msg.position))
    return [by_name[name] for name in ARM_JOINTS]


@episode_reset
def new_goal(world, episode, params):
    task = PandaReachTask.start(PandaReachParams.from_mapping(params.get("panda_reach")), episode.rng,
                                episode.eval_index)
    response = world.call("set_model_configuration", SetModelConfiguration, model_name="panda",
                          joint_names=list(ARM_JOINTS), joint_positions=[float(v) for v in task.start_positions])
    if not response.success:
        raise RuntimeError(f"set_model_configuration refused: {response.status_message}")
    pose = Pose()
    pose.position.x, pose.position.y, pose.position.z = (float(v) for v in task.goal)
    pose.orientation.w = 1.0
    response = world.call("set_model_state", SetModelState, model_name="goal", pose=pose, reference_frame="world")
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
    if task is None:  # a reset that failed: send nothing, the controller's hold keeps the arm still
        return None
    joints = task.start_positions if msg is None else _positions(msg)
    command = JointTrajectory(joint_names=list(ARM_JOINTS))
    point = JointTrajectoryPoint(positions=task.command(joints, action))
    point.time_from_start = rospy.Duration.from_sec(task.params.control_period)
    command.points.append(point)
    return command
