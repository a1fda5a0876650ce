"""One implementation, two faces: the RL transfer functions over (fake) ROS and the gymnasium env give the
same observations and rewards for the same actions, from the same held-out start. The ROS face is played
by the ROS-free world behind a fake adapter, converting messages as the bullet node does; this is the check
that caught the neutral action after a reset undoing the UR10's reset."""
import inspect
import os

import numpy as np
import torch
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState

from tf_node.config import TRANSFER_DIR
from tf_node.core.episodes import Episode
from tf_node.envs.husky_goal import HuskyGoalEnv
from tf_node.envs.ur10_reach import Ur10ReachEnv
from tf_node.sim.ros_messages import command_from_msg
from tf_node.testing.fakes import FakeAdapter
from tf_node.transfer.loader import load_file
from tf_node.transfer.services import WorldServices


class Response:
    success, status_message = True, ""


def odometry(world):
    state = world.odometry()
    msg = Odometry()
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    p.x, p.y, p.z = state.position
    q.x, q.y, q.z, q.w = state.orientation
    t = msg.twist.twist
    t.linear.x, t.linear.y, t.linear.z = state.linear
    t.angular.x, t.angular.y, t.angular.z = state.angular
    return msg


def _act(function, action, msg, episode):
    """Call an @action TF as the framework does: ``episode`` only if the function asks for it."""
    return function(action, msg, episode=episode) if "episode" in inspect.signature(function).parameters \
        else function(action, msg)


def _functions(name):
    functions, flawed = load_file(os.path.join(TRANSFER_DIR, name))
    assert not flawed, flawed
    return {f.kind: f.function for f in functions}


def _faces(tf_file, env, world_to_msg, apply_action, services, params, actions):
    tfs = _functions(tf_file)
    adapter = FakeAdapter()
    world = type(env)().world  # a second world of the same config for the ROS face
    for name, handler in services(world).items():
        adapter.services[f"/{name}"] = handler
    episode = Episode(0, np.random.default_rng(0), evaluation=True, eval_index=3)
    tfs["episode_reset"](WorldServices(adapter, ""), episode, params)
    apply_action(world, _act(tfs["action"], torch.zeros(len(actions[0])), None, episode))  # the neutral action
    world.advance()
    ros_obs, ros_rewards = [tfs["world_state"](world_to_msg(world), episode)], []
    env_obs, _ = env.reset(options={"eval_index": 3})
    env_observations, env_rewards = [env_obs], []
    for action in actions:
        msg = world_to_msg(world)
        apply_action(world, _act(tfs["action"], torch.tensor(action), msg, episode))
        world.advance()
        msg = world_to_msg(world)
        ros_obs.append(tfs["world_state"](msg, episode))
        ros_rewards.append(tfs["reward"](msg, torch.tensor(action), episode))
        observation, reward, *_ = env.step(np.array(action))
        env_observations.append(observation)
        env_rewards.append(reward)
    world.close()
    env.close()
    return np.array(ros_obs), np.array(env_observations), np.array(ros_rewards), np.array(env_rewards)


def test_husky_goal_faces_agree():
    def services(world):
        def set_model_state(model_name, pose, twist, reference_frame):
            p, q = pose.position, pose.orientation
            world.set_model_state(model_name, (p.x, p.y, p.z), (q.x, q.y, q.z, q.w))
            return Response()
        return {"set_model_state": set_model_state}

    def apply(world, twist):
        world.apply_twist(twist.linear.x, twist.angular.z)

    actions = [[0.8, 0.5], [1.0, -1.0], [0.2, 1.5], [-0.5, 0.0], [1.0, 0.0]] * 4
    ros, env, ros_r, env_r = _faces("rl_husky_goal.py", HuskyGoalEnv(), odometry, apply, services,
                                    {"start_z": 0.02}, actions)
    np.testing.assert_allclose(ros, env, atol=1e-5)
    np.testing.assert_allclose(ros_r, env_r, atol=1e-5)


def test_ur10_reach_faces_agree():
    """The generic world's UR10 (as rl_ur10_world.launch runs it): the commands go through arm_controller."""
    def services(arm):
        def set_model_configuration(model_name, joint_names, joint_positions):
            arm.world.set_model_configuration(model_name, dict(zip(joint_names, joint_positions)))
            return Response()

        def set_model_state(model_name, pose, reference_frame):
            arm.world.set_model_state(model_name, (pose.position.x, pose.position.y, pose.position.z))
            return Response()
        return {"set_model_configuration": set_model_configuration, "set_model_state": set_model_state}

    def apply(arm, trajectory):
        arm.execute_trajectory(command_from_msg(trajectory))

    def arm_joint_states(arm):
        positions, velocities, efforts = arm.joint_states()
        return JointState(name=list(arm.joint_names), position=positions, velocity=velocities, effort=efforts)

    actions = [[0.1, -0.05, 0.08], [0.0, 0.1, -0.1], [-0.1, 0.02, 0.0], [0.05, 0.05, 0.05]] * 4
    ros, env, ros_r, env_r = _faces("rl_ur10_reach.py", Ur10ReachEnv(), arm_joint_states, apply, services, {},
                                    actions)
    np.testing.assert_allclose(ros, env, atol=1e-5)
    np.testing.assert_allclose(ros_r, env_r, atol=1e-5)


def test_panda_reach_faces_agree():
    """The generic world's Panda: the TFs' commands go through the arm controller as the node hands them."""
    from tf_node.envs.panda_reach import MODEL, PandaReachEnv
    from tf_node.tasks.panda_reach import ARM_JOINTS

    def services(world):
        def set_model_configuration(model_name, joint_names, joint_positions):
            world.set_model_configuration(model_name, dict(zip(joint_names, joint_positions)))
            return Response()

        def set_model_state(model_name, pose, reference_frame):
            world.set_model_state(model_name, (pose.position.x, pose.position.y, pose.position.z))
            return Response()
        return {"set_model_configuration": set_model_configuration, "set_model_state": set_model_state}

    def apply(world, trajectory):
        world.command(MODEL, "arm_controller", "command", command_from_msg(trajectory))

    def panda_joint_states(world):
        robot = world.robots[MODEL].robot
        positions, velocities, efforts = robot.joint_states()
        return JointState(name=list(robot.joint_names), position=positions, velocity=velocities, effort=efforts)

    actions = [[0.1, -0.05, 0.08], [0.0, 0.1, -0.1], [-0.1, 0.02, 0.0], [0.05, 0.05, 0.05]] * 4
    ros, env, ros_r, env_r = _faces("rl_panda_reach.py", PandaReachEnv(), panda_joint_states, apply, services, {},
                                    actions)
    assert ros.shape == (len(actions) + 1, 12) and len(ARM_JOINTS) == 7
    np.testing.assert_allclose(ros, env, atol=1e-5)
    np.testing.assert_allclose(ros_r, env_r, atol=1e-5)
