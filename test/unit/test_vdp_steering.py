"""Equations 3.3 to 3.5: signs, clipping, angle wrapping; and the kinematic reference run."""
import math

import numpy as np
import pytest

from tf_node.studies.vdp import oscillator
from tf_node.studies.vdp.steering import (SteeringConstants, angular_velocity, heading_error,
                                          linear_velocity, projection, simulate_unicycle, steer,
                                          wrap_angle, yaw_from_quaternion)

K = SteeringConstants()


def test_projection_on_heading():
    assert projection((3.0, 4.0), 0.0) == pytest.approx(3.0)
    assert projection((3.0, 4.0), math.pi / 2) == pytest.approx(4.0)
    assert projection((3.0, 4.0), math.pi) == pytest.approx(-3.0)


def test_linear_velocity_is_scaled_and_clipped():
    assert linear_velocity(-10.0, K) == K.linear_min
    assert linear_velocity(0.0, K) == K.linear_min
    middle = 0.5 * (K.linear_min + K.linear_max) / K.linear_gain
    assert linear_velocity(middle, K) == pytest.approx(K.linear_gain * middle)
    assert linear_velocity(1e3, K) == K.linear_max


def test_angular_velocity_sign_and_clipping():
    assert angular_velocity(0.05, K) == pytest.approx(K.angular_gain * 0.05)
    assert angular_velocity(-0.05, K) == pytest.approx(-K.angular_gain * 0.05)
    assert angular_velocity(3.0, K) == K.angular_max
    assert angular_velocity(-3.0, K) == -K.angular_max


def test_heading_error_turns_the_short_way_across_pi():
    # heading 170 deg, field pointing at -170 deg: turn left by 20 deg, not right by 340.
    error = heading_error((math.cos(math.radians(-170)), math.sin(math.radians(-170))), math.radians(170))
    assert error == pytest.approx(math.radians(20))


def test_steer_turns_towards_the_field():
    v, w = steer((0.0, 1.0), 0.0)  # field to the left of the robot: turn left (positive w)
    assert w > 0 and v == K.linear_min
    v, w = steer((0.0, -1.0), 0.0)
    assert w < 0
    v, w = steer((1.0, 0.0), 0.0)  # aligned: straight on, speed from the projection
    assert w == 0.0 and v == pytest.approx(min(max(K.linear_gain, K.linear_min), K.linear_max))


def test_wrap_angle_and_yaw():
    for angle in np.linspace(-10, 10, 41):
        wrapped = wrap_angle(angle)
        assert -math.pi < wrapped <= math.pi
        assert math.cos(wrapped) == pytest.approx(math.cos(angle))
        assert math.sin(wrapped) == pytest.approx(math.sin(angle))
    yaw = 2.5
    assert yaw_from_quaternion(0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)) == pytest.approx(yaw)


def test_constants_from_mapping_rejects_unknown_keys():
    assert SteeringConstants.from_mapping({"linear_max": 0.3}).linear_max == 0.3
    with pytest.raises(ValueError, match="linear_mx"):
        SteeringConstants.from_mapping({"linear_mx": 0.3})


def test_kinematic_reference_ends_on_the_limit_cycle():
    cycle = oscillator.limit_cycle(1.0)
    for start in [(-2.3, 2.3, 0.0), (2.3, -2.3, math.pi), (0.2, 0.1, 0.0)]:
        poses = simulate_unicycle(start, oscillator.field, duration=80.0)
        assert oscillator.distance_to_polyline(poses[-1, :2], cycle) < 0.15
