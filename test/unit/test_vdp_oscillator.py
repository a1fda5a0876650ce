"""The Van der Pol field (3.1), its limit cycle and the distance to it: ROS-free."""
import numpy as np
import pytest

from tf_node.studies.vdp import oscillator


def test_field_matches_equation_3_1_elementwise():
    points = np.array([[0.0, 0.0], [1.0, 2.0], [-2.5, 2.5], [2.0, -1.0]])
    for mu in (0.5, 1.0, 2.0):
        expected = [[mu * (x - x ** 3 / 3 - y), x / mu] for x, y in points]
        np.testing.assert_allclose(oscillator.field(points, mu), expected)


def test_field_keeps_leading_shape():
    grid = np.zeros((4, 5, 2))
    assert oscillator.field(grid).shape == (4, 5, 2)


def test_rk4_matches_fine_euler():
    start = np.array([1.0, 0.5])
    rk4 = oscillator.integrate(start, 1.0, dt=0.05)[-1]
    euler = start.copy()
    for _ in range(100000):
        euler = euler + 1e-5 * oscillator.field(euler)
    np.testing.assert_allclose(rk4, euler, atol=1e-3)


def test_limit_cycle_is_closed_and_of_known_size():
    cycle = oscillator.limit_cycle(1.0)
    np.testing.assert_allclose(cycle[0], cycle[-1])
    x_max, y_max = oscillator.cycle_extent(cycle)
    assert x_max == pytest.approx(2.0086, abs=5e-3)  # the classic VdP amplitude ~2.01 for mu = 1
    assert 1.5 < y_max < 2.5
    perimeter = np.linalg.norm(np.diff(cycle, axis=0), axis=1).sum()
    assert 12.5 < perimeter < 14.0


def test_limit_cycle_is_invariant_and_attracting():
    cycle = oscillator.limit_cycle(1.0)
    on_cycle = oscillator.integrate(cycle[100], 5.0, dt=0.01)
    assert oscillator.distance_to_polyline(on_cycle, cycle).max() < 1e-3
    for start in ([0.1, 0.0], [2.5, 2.5], [-2.5, -2.5]):
        end = oscillator.integrate(np.array(start), 30.0, dt=0.01)[-1]
        assert oscillator.distance_to_polyline(end, cycle) < 1e-2


def test_distance_to_polyline_against_plain_loop():
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]], dtype=float)
    points = np.array([[0.5, 0.5], [2.0, 0.5], [0.5, -0.25], [-1.0, -1.0]])
    np.testing.assert_allclose(oscillator.distance_to_polyline(points, square),
                               [0.5, 1.0, 0.25, np.sqrt(2.0)])
    assert oscillator.distance_to_polyline(np.array([0.2, 0.0]), square) == pytest.approx(0.0)


def test_scalar_field_matches_the_array_field():
    # the supervisor TF's fast path against the plain one, at random points and three dampings
    points = np.random.default_rng(3).uniform(-3, 3, size=(200, 2))
    for mu in (0.5, 1.0, 2.0):
        expected = oscillator.field(points, mu)
        got = np.array([oscillator.field_xy(x, y, mu) for x, y in points])
        np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12)
