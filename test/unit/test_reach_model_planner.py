"""ROS-free unit tests of the reaching study: the CNN's shapes, the planner's quintic and waypoints."""
import numpy as np
import pytest
import torch

from tf_node.models.reach_cnn import ReachCNN
from tf_node.studies.reach.planner import PlannerConfig, dedup, duration, quintic, waypoints


@pytest.mark.parametrize("size", [32, 48, 64])
def test_cnn_shapes(size):
    model = ReachCNN([[3, size, size], [6]], [6])
    out = model(torch.zeros(4, 3, size, size), torch.zeros(4, 6))
    assert out.shape == (4, 6)


def test_cnn_residual_adds_joints():
    model = ReachCNN([[3, 32, 32], [6]], [6], residual=True)
    for p in model.head[-1].parameters():
        torch.nn.init.zeros_(p)
    joints = torch.randn(2, 6)
    assert torch.allclose(model(torch.zeros(2, 3, 32, 32), joints), joints)


def test_cnn_goal_step_is_the_planners_bounded_step_toward_its_goal_estimate():
    from tf_node.studies.reach.planner import bounded_step

    torch.manual_seed(0)
    model = ReachCNN([[3, 32, 32], [6]], [6], goal_step=0.2).eval()
    with torch.no_grad():
        model.head[-1].bias.copy_(torch.tensor([1.0, -0.5, 0.3, 0.0, 0.05, -0.02]))
        model.head[-1].weight.mul_(0.01)
    images, joints = torch.randn(3, 3, 32, 32), torch.tensor([[0.0] * 6, [1.0, -0.5, 0.3, 0.0, 0.05, 0.0],
                                                              [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]])
    with torch.no_grad():
        goal, out = model.supervised(images, joints), model(images, joints)
    np.testing.assert_allclose(out.numpy(), bounded_step(joints.numpy(), goal.numpy(), 0.2), rtol=1e-5, atol=1e-6)
    # far from the estimate the fastest joint moves exactly 0.2 rad; within 0.2 rad the output is the estimate
    assert torch.isclose((out[0] - joints[0]).abs().max(), torch.tensor(0.2))
    assert torch.allclose(out[1], goal[1])
    # the step travels with the checkpoint, and a net of the other kind refuses it
    assert "goal_step" in model.state_dict()
    with pytest.raises(RuntimeError):
        ReachCNN([[3, 32, 32], [6]], [6]).load_state_dict(model.state_dict())


def test_learner_and_offline_stage_supervise_the_goal_estimate():
    from tf_node.core.learner import supervised_output

    model = ReachCNN([[3, 32, 32], [6]], [6], goal_step=0.1)
    images, joints = torch.randn(2, 3, 32, 32), torch.zeros(2, 6)
    assert torch.equal(supervised_output(model, [images, joints]), model.supervised(images, joints))
    plain = torch.nn.Linear(3, 2)
    x = torch.randn(4, 3)
    assert torch.equal(supervised_output(plain, [x]), plain(x))


def test_cnn_rejects_bad_shapes():
    with pytest.raises(ValueError):
        ReachCNN([[3, 32, 32]], [6])
    with pytest.raises(ValueError):
        ReachCNN([[3, 32, 32], [6]], [3], residual=True)
    with pytest.raises(ValueError, match="choose one"):
        ReachCNN([[3, 32, 32], [6]], [6], residual=True, goal_step=0.2)
    with pytest.raises(ValueError, match="goal_step"):
        ReachCNN([[3, 32, 32], [6]], [6], goal_step=-1.0)


def test_quintic_boundary_conditions():
    q0, q1, T = np.array([0.0, 1.0, -1.0]), np.array([1.0, -0.5, 2.0]), 2.0
    p, v, a = quintic(q0, q1, T, np.array([0.0, T]))
    np.testing.assert_allclose(p[0], q0)
    np.testing.assert_allclose(p[1], q1)
    np.testing.assert_allclose(v, 0.0, atol=1e-12)
    np.testing.assert_allclose(a, 0.0, atol=1e-12)
    t = np.linspace(0, T, 201)
    p, v, _ = quintic(q0, q1, T, t)
    assert np.all(np.diff(p, axis=0) * np.sign(q1 - q0) >= -1e-12)  # monotone in each joint
    np.testing.assert_allclose(np.abs(v).max(axis=0), 1.875 * np.abs(q1 - q0) / T, rtol=1e-3)


def test_waypoints_monotone_time_and_end_at_goal():
    config = PlannerConfig(max_joint_speed=1.0, waypoint_dt=0.25)
    q0, q1 = np.zeros(6), np.array([1.0, -0.5, 0.3, 0.0, 0.2, -1.0])
    times, positions = waypoints(q0, q1, config)
    assert np.all(np.diff(times) > 0) and times[0] > 0
    np.testing.assert_allclose(times[-1], duration(q0, q1, config))
    np.testing.assert_allclose(positions[-1], q1)
    gaps = np.diff(np.concatenate([[0.0], times]))
    assert gaps.max() - gaps.min() < 1e-9  # time-equidistant before dedup drops anything
    assert len(times) == round(duration(q0, q1, config) / 0.25)


def test_dedup_drops_near_duplicates_keeps_goal():
    q0 = np.zeros(2)
    times = np.arange(1, 6, dtype=float)
    positions = np.array([[0.001, 0], [0.5, 0], [0.505, 0], [1.0, 0], [1.002, 0]])
    t, p = dedup(q0, times, positions, tol=0.01)
    np.testing.assert_allclose(t, [2, 5])
    np.testing.assert_allclose(p[-1], positions[-1])
    t, p = dedup(q0, times[:1], positions[:1], tol=0.01)  # only a near-duplicate goal: still kept
    assert len(t) == 1


def test_zero_motion_gives_only_goal():
    times, positions = waypoints(np.ones(6), np.ones(6), PlannerConfig())
    assert len(times) == 1


def test_bounded_step_is_a_consistent_closed_loop_label():
    import numpy as np

    from tf_node.studies.reach.planner import bounded_step

    q, goal = np.zeros(6), np.array([1.0, -0.5, 0.0, 0.0, 0.2, 0.0])
    step = bounded_step(q, goal, 0.2)
    np.testing.assert_allclose(step, goal * 0.2)             # direction kept, fastest joint moves 0.2 rad
    np.testing.assert_allclose(bounded_step(goal - 0.05, goal, 0.2), goal)   # close: the goal itself
    batch = bounded_step(np.stack([q, goal]), np.stack([goal, goal]), 0.2)   # batches; at the goal: stay
    np.testing.assert_allclose(batch, np.stack([goal * 0.2, goal]))
    # a pose reached along any path gets the same label (unlike the quintic's next waypoint)
    np.testing.assert_allclose(bounded_step(step, goal, 0.2), step + 0.2 * goal)
