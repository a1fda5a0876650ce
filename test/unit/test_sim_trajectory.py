"""Trajectory interpolation (tf_node.sim.trajectory) against a plain reference, and its validation."""
import math

import numpy as np
import pytest

from tf_node.sim.trajectory import JointState, Trajectory, TrajectoryCommand, TrajectoryError, TrajectoryPoint

JOINTS = ["a", "b", "c"]


def reference_sample(times, pos, vel, acc, order, t):
    """Plain reference: per joint, per segment, solve the boundary-condition linear system for the polynomial."""
    if t >= times[-1]:
        return list(pos[-1])
    k = max(i for i in range(len(times) - 1) if times[i] <= t)
    T, tau = times[k + 1] - times[k], t - times[k]
    out = []
    for j in range(len(pos[0])):
        if order == "linear":
            out.append(pos[k][j] + (pos[k + 1][j] - pos[k][j]) * tau / T)
            continue
        n = 4 if order == "cubic" else 6
        rows, rhs = [], []

        def d(power, deriv, x):  # derivative `deriv` of x**power
            if power < deriv:
                return 0.0
            return math.factorial(power) / math.factorial(power - deriv) * x ** (power - deriv)
        for deriv, values in enumerate([pos, vel, acc][: n // 2]):
            rows.append([d(p, deriv, 0.0) for p in range(n)]); rhs.append(values[k][j])
            rows.append([d(p, deriv, T) for p in range(n)]); rhs.append(values[k + 1][j])
        c = np.linalg.solve(np.array(rows), np.array(rhs))
        out.append(sum(c[p] * tau ** p for p in range(n)))
    return out


def random_command(rng, order, n_points=4):
    points, t = [], 0.0
    for _ in range(n_points):
        t += rng.uniform(0.2, 1.0)
        points.append(TrajectoryPoint(
            list(rng.uniform(-2, 2, 3)),
            list(rng.uniform(-1, 1, 3)) if order in ("cubic", "quintic") else [],
            list(rng.uniform(-1, 1, 3)) if order == "quintic" else [],
            t))
    return TrajectoryCommand(JOINTS, points)


@pytest.mark.parametrize("order", ["linear", "cubic", "quintic"])
def test_interpolation_matches_reference(order):
    rng = np.random.default_rng(1)
    current = JointState(rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3))
    trajectory = Trajectory.build(random_command(rng, order), JOINTS, now=10.0, current=current)
    assert trajectory.order == order
    assert trajectory.start_time == 10.0 and len(trajectory.times) == 5  # current state prepended
    zero = np.zeros(3)
    vel = trajectory.velocities if order != "linear" else [zero] * 5
    acc = trajectory.accelerations if order == "quintic" else [zero] * 5
    for t in np.linspace(10.0, trajectory.end_time + 0.5, 97):
        expected = reference_sample(list(trajectory.times), trajectory.positions, vel, acc, order, t)
        np.testing.assert_allclose(trajectory.sample(t).positions, expected, atol=1e-9)


def test_knots_are_hit_with_their_derivatives():
    rng = np.random.default_rng(2)
    current = JointState(np.zeros(3), np.zeros(3), np.zeros(3))
    trajectory = Trajectory.build(random_command(rng, "quintic"), JOINTS, 0.0, current)
    for k in range(1, len(trajectory.times) - 1):
        s = trajectory.sample(trajectory.times[k])
        np.testing.assert_allclose(s.positions, trajectory.positions[k], atol=1e-9)
        np.testing.assert_allclose(s.velocities, trajectory.velocities[k], atol=1e-9)
        np.testing.assert_allclose(s.accelerations, trajectory.accelerations[k], atol=1e-7)


def test_joint_order_is_mapped_and_first_point_at_zero_is_not_prepended():
    command = TrajectoryCommand(["c", "a", "b"], [TrajectoryPoint([3, 1, 2], time_from_start=0.0),
                                                  TrajectoryPoint([6, 4, 5], time_from_start=1.0)])
    trajectory = Trajectory.build(command, JOINTS, 0.0, JointState(np.zeros(3), np.zeros(3), np.zeros(3)))
    assert len(trajectory.times) == 2
    np.testing.assert_allclose(trajectory.sample(0.5).positions, [2.5, 3.5, 4.5])
    np.testing.assert_allclose(trajectory.sample(5.0).positions, [4, 5, 6])
    assert not trajectory.sample(5.0).velocities.any()


def test_start_time_in_future_holds_the_current_state():
    command = TrajectoryCommand(JOINTS, [TrajectoryPoint([1, 1, 1], time_from_start=1.0)], start_time=2.0)
    trajectory = Trajectory.build(command, JOINTS, 0.0, JointState(np.zeros(3), np.zeros(3), np.zeros(3)))
    np.testing.assert_allclose(trajectory.sample(1.0).positions, 0.0)
    np.testing.assert_allclose(trajectory.sample(2.5).positions, 0.5)


@pytest.mark.parametrize("names, points, culprit", [
    (["a", "b", "x"], [TrajectoryPoint([0, 0, 0], time_from_start=1)], "unknown joint name(s) ['x']"),
    (["a", "b"], [TrajectoryPoint([0, 0], time_from_start=1)], "missing joint name(s) ['c']"),
    (["a", "a", "b", "c"], [TrajectoryPoint([0, 0, 0, 0], time_from_start=1)], "duplicate"),
    (JOINTS, [], "no points"),
    (JOINTS, [TrajectoryPoint([0, 0, 0], time_from_start=2), TrajectoryPoint([0, 0, 0], time_from_start=1)],
     "point 1: time_from_start 1.0 does not increase"),
    (JOINTS, [TrajectoryPoint([0, 0, 0], time_from_start=1), TrajectoryPoint([0, 0, 0], time_from_start=1)],
     "does not increase"),
    (JOINTS, [TrajectoryPoint([0, float("nan"), 0], time_from_start=1)], "positions of joint 'b' is nan"),
    (JOINTS, [TrajectoryPoint([0, 0], time_from_start=1)], "point 0: positions has 2 values"),
    (JOINTS, [TrajectoryPoint([0, 0, 0], [0, 0, 0], time_from_start=1), TrajectoryPoint([0, 0, 0], time_from_start=2)],
     "velocities given in some points"),
    (JOINTS, [TrajectoryPoint([0, 0, 0], time_from_start=-1)], "must be finite and >= 0"),
])
def test_bad_commands_name_the_culprit(names, points, culprit):
    with pytest.raises(TrajectoryError) as info:
        Trajectory.build(TrajectoryCommand(names, points), JOINTS, 0.0,
                         JointState(np.zeros(3), np.zeros(3), np.zeros(3)))
    assert culprit in str(info.value)
