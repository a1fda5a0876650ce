"""HuskyWorld: the diff-drive mapping, driving, odometry, determinism, bad input (no ROS master)."""
import math

import numpy as np
import pytest

from tf_node.sim.config import HuskyConfig, WorldConfig
from tf_node.sim.husky import HuskyWorld, wheel_velocities
from tf_node.sim.world import WorldError


def test_wheel_velocities_mapping_and_limits():
    c = HuskyConfig()
    left, right, rear_left, rear_right = wheel_velocities(0.5, 0.0, c)
    assert left == right == rear_left == rear_right == pytest.approx(0.5 / c.wheel_radius)
    left, right, _, _ = wheel_velocities(0.0, 1.0, c)
    assert right == -left == pytest.approx(0.5 * c.wheel_separation * c.wheel_separation_multiplier / c.wheel_radius)
    fast = wheel_velocities(10.0, -10.0, c)
    assert fast == wheel_velocities(c.max_linear_speed, -c.max_angular_speed, c)


@pytest.mark.parametrize("linear, angular, field", [(math.nan, 0.0, "linear.x"), (0.0, math.inf, "angular.z")])
def test_non_finite_twist_is_rejected_and_previous_command_kept(linear, angular, field):
    world = HuskyWorld()
    world.apply_twist(0.3, 0.0)
    with pytest.raises(WorldError, match=field):
        world.apply_twist(linear, angular)
    assert world.command == (0.3, 0.0)
    world.close()


@pytest.fixture(scope="module")
def world():
    w = HuskyWorld(WorldConfig(world="husky"))
    yield w
    w.close()


def test_forward_and_turn(world):
    world.reset()
    world.apply_twist(0.5, 0.0)
    world.step(250)  # 1 s
    x, y, yaw = world.base_pose()
    assert 0.35 < x < 0.6 and abs(y) < 0.03 and abs(yaw) < 0.03
    odom = world.odometry()
    assert odom.linear[0] == pytest.approx(0.5, abs=0.05)
    world.apply_twist(0.0, 1.0)
    world.step(250)
    assert world.base_pose()[2] > 0.15  # left turn: yaw grows
    assert world.odometry().angular[2] > 0.15
    world.apply_twist(0.0, -1.0)
    world.step(500)
    assert world.base_pose()[2] < -0.2


def test_set_base_pose_and_reset(world):
    world.set_base_pose(1.0, 2.0, 0.5)
    x, y, yaw = world.base_pose()
    assert (x, y, yaw) == pytest.approx((1.0, 2.0, 0.5), abs=1e-6)
    world.reset()
    assert world.base_pose() == pytest.approx((0.0, 0.0, 0.0), abs=1e-6)
    assert world.sim_time == 0.0


def run(world, commands):
    world.reset()
    states = []
    for linear, angular in commands:
        world.apply_twist(linear, angular)
        world.advance()
        states.append(world.state_vector())
    return np.array(states)


def test_determinism_same_seed_same_commands():
    rng = np.random.default_rng(0)
    commands = [tuple(rng.uniform(-1, 1, 2)) for _ in range(60)]
    a, b = HuskyWorld(), HuskyWorld()
    first, second = run(a, commands), run(b, commands)
    again = run(a, commands)  # after a reset of a used world
    assert first.tobytes() == second.tobytes() == again.tobytes()
    a.close(), b.close()


def test_model_services_bad_names(world):
    with pytest.raises(WorldError, match="unknown model 'boat'"):
        world.get_model_state("boat")
    with pytest.raises(WorldError, match="unknown model"):
        world.set_model_state("boat", (0, 0, 0))
    with pytest.raises(WorldError, match="unknown model"):
        world.delete_model("boat")
    with pytest.raises(WorldError, match="robot"):
        world.delete_model("husky")
    with pytest.raises(WorldError, match="not found"):
        world.spawn_model("crate", urdf_path="no/such.urdf")
    with pytest.raises(WorldError, match="position"):
        world.set_model_state("husky", (0, math.nan, 0))


def test_spawn_delete_and_reset_keeps_spawned(world):
    world.reset()
    world.spawn_model("duck", urdf_path="cube_small.urdf", position=(2.0, 0.0, 0.5))
    assert "duck" in world.model_names()
    world.step(50)
    assert world.get_model_state("duck").position[2] < 0.5  # fell
    world.reset()
    assert world.get_model_state("duck").position == pytest.approx((2.0, 0.0, 0.5))
    world.delete_model("duck")
    world.reset()
    assert "duck" not in world.model_names()
    xml = open(__import__("tf_node.sim.world", fromlist=["URDF_DIR"]).URDF_DIR + "/sphere.urdf").read()
    world.spawn_model("ball", urdf_xml=xml, position=(1, 1, 1), fixed_base=True)
    assert world.get_model_state("ball").position == pytest.approx((1, 1, 1))
    world.delete_model("ball")
