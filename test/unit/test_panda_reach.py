"""The Panda reaching task (issue #26's case study) and its gymnasium env on the generic world; no ROS master."""
import numpy as np
import pytest

from tf_node.envs.panda_reach import PandaReachEnv
from tf_node.tasks.panda_reach import ACTED, ARM_JOINTS, HOME, PandaReachParams, PandaReachTask, acted_limits, \
    grasp_point


def test_held_out_episodes_are_fixed_and_goals_in_the_cuboid():
    params = PandaReachParams()
    a = PandaReachTask.start(params, np.random.default_rng(1), eval_index=7)
    b = PandaReachTask.start(params, np.random.default_rng(99), eval_index=7)
    np.testing.assert_array_equal(a.goal, b.goal)
    np.testing.assert_array_equal(a.start_positions, b.start_positions)
    assert np.all(a.goal >= params.workspace_low) and np.all(a.goal <= params.workspace_high)
    held = [i for i in range(7) if i not in ACTED]
    np.testing.assert_array_equal(a.start_positions[held], np.asarray(HOME)[held])


def test_command_moves_only_the_acted_joints_within_step_and_limits():
    task = PandaReachTask.start(PandaReachParams(), np.random.default_rng(0))
    q = list(HOME)
    q[3] = acted_limits()[1][2] - 0.02  # joint 4 near its upper limit (0)
    target = task.command(q, [0.5, -0.05, 0.3])
    assert target[0] == pytest.approx(q[0] + 0.1)          # clipped to max_step
    assert target[1] == pytest.approx(q[1] - 0.05)
    assert target[3] == pytest.approx(acted_limits()[1][2])  # into the URDF's limit, which the controller enforces
    assert [target[i] for i in (2, 4, 5, 6)] == [HOME[i] for i in (2, 4, 5, 6)]


def test_reward_is_progress_and_the_bonus_ends_the_episode():
    params = PandaReachParams()
    task = PandaReachTask(params, np.asarray(HOME), grasp_point(HOME) + np.array([0.0, 0.0, 0.02]))
    assert task.reward(HOME) == pytest.approx(-params.step_cost + params.success_bonus)
    end = task.end(HOME)
    assert end is not None and end.success and end.terminal


def test_env_steps_the_generic_world_through_the_arm_controller():
    env = PandaReachEnv()
    try:
        observation, info = env.reset(options={"eval_index": 3})
        assert observation.shape == (12,)
        np.testing.assert_allclose(env.joints(), env.task.start_positions, atol=1e-4)  # held, sagging 3e-6 rad
        np.testing.assert_allclose(env.world.get_model_state("goal").position, info["goal"], atol=1e-9)
        before = np.asarray(env.joints())
        observation, reward, terminated, truncated, info = env.step(np.array([0.1, 0.0, -0.1], np.float32))
        moved = np.asarray(env.joints()) - before
        # one control period of a one-point trajectory: the position controller gets there (within 5 mrad)
        assert moved[0] == pytest.approx(0.1, abs=0.005) and moved[3] == pytest.approx(-0.1, abs=0.005)
        assert abs(moved[2]) < 0.005
        steps = 1
        while not (terminated or truncated):
            observation, reward, terminated, truncated, info = env.step(np.zeros(3, np.float32))
            steps += 1
        assert truncated and steps == env.params.max_steps and not info["is_success"]
    finally:
        env.close()


def test_rl_panda_reach_tf_file_loads():
    import os
    from tf_node.transfer.loader import load_file
    path = os.path.join(os.path.dirname(__file__), "..", "..", "transfer_functions", "rl_panda_reach.py")
    functions, flawed = load_file(path)
    assert not flawed
    assert sorted(f.name for f in functions) == ["move", "new_goal", "observation", "progress", "reached"]
