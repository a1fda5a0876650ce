"""HuskyWorld: the diff-drive mapping, driving, tracking, odometry, determinism, bad input (no ROS master)."""
import math
import xml.etree.ElementTree as ElementTree

import numpy as np
import pytest

from tf_node.sim import husky_tracking
from tf_node.sim.config import HuskyConfig, WorldConfig
from tf_node.sim.husky import HuskyWorld, mean_twist, urdf_with_chassis_com, wheel_velocities
from tf_node.sim.world import WorldError, resolve_urdf


def test_wheel_velocities_mapping_and_limits():
    c = HuskyConfig()
    radius = c.wheel_radius * c.wheel_radius_multiplier
    left, right, rear_left, rear_right = wheel_velocities(0.5, 0.0, c)
    assert left == right == rear_left == rear_right == pytest.approx(0.5 / radius)
    left, right, _, _ = wheel_velocities(0.0, 1.0, c)
    assert right == -left == pytest.approx(0.5 * c.wheel_separation * c.wheel_separation_multiplier / radius)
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


# ------------------------------------------------------------------------------------ tracking (issue #18)
@pytest.fixture(scope="module")
def tracking():
    """The whole grid of husky_tracking (|linear| <= 1 m/s, |angular| <= 1.5 rad/s), measured once."""
    return husky_tracking.sweep(WorldConfig(world="husky"))


def test_grid_tracks_yaw_rate_and_speed_within_ten_percent(tracking):
    assert len(tracking) == len(husky_tracking.LINEAR_GRID) * len(husky_tracking.ANGULAR_GRID)
    bad = [(p.linear_cmd, p.angular_cmd, round(p.yaw_rate, 3), round(p.speed, 3)) for p in tracking
           if not (p.yaw_ok(0.10, 0.02) and p.speed_ok(0.10, 0.02))]
    assert not bad, f"(linear, angular, yaw rate, speed) outside 10 % of the command: {bad}"


def test_in_place_turns_drift_at_most_two_cm_per_second(tracking):
    in_place = [p for p in tracking if p.linear_cmd == 0.0 and p.angular_cmd != 0.0]
    assert len(in_place) == 6
    assert max(p.speed for p in in_place) <= 0.02


def test_odometry_twist_is_the_mean_over_the_control_period(tracking):
    assert max(p.odometry_error for p in tracking) <= 0.05


def test_tolerance_rule_fails_what_the_old_dynamics_did():
    # The measurement before the fix: 1 rad/s commanded, 0.53 rad/s and 0.14 m/s of drift.
    before = husky_tracking.TrackingPoint(0.0, 1.0, 0.53, 0.10, 0.10, 0.0, 0.0)
    assert not before.yaw_ok() and not before.speed_ok()
    assert husky_tracking.TrackingPoint(0.5, 1.0, 0.95, 0.46, 0.0, 0.0, 0.0).speed_ok()  # 8 % slow is within


def test_turn_rate_does_not_depend_on_the_heading():
    # bullet's own wheel friction acts along the world's axes: the turn rate swung with the heading.
    world = HuskyWorld()
    rates = []
    for heading in (0.0, 0.4, 0.8, 2.0):
        world.reset()
        world.set_base_pose(0.0, 0.0, heading)
        world.apply_twist(0.0, 1.0)
        for _ in range(50):
            world.advance()
        yaws = [world.base_pose()[2]]
        for _ in range(50):
            world.advance()
            yaws.append(world.base_pose()[2])
        rates.append((np.unwrap(yaws)[-1] - yaws[0]) / (50 * world.config.control_period))
    world.close()
    assert max(rates) - min(rates) < 0.01
    assert rates[0] == pytest.approx(1.0, abs=0.05)


def test_wheels_stay_on_the_ground_and_motors_drive_them():
    world = HuskyWorld()
    world.apply_twist(0.5, 1.5)
    for _ in range(100):
        world.advance()
    for wheel in world.wheel_indices:
        contacts = world.client.getContactPoints(bodyA=world.robot, linkIndexA=wheel)
        assert contacts and sum(c[9] for c in contacts) > 20.0  # N: each wheel carries part of the weight
    _, velocities, torques = world.joint_states()
    assert velocities == pytest.approx(list(wheel_velocities(0.5, 1.5, world.config.husky)), rel=1e-3)
    assert all(0.0 < abs(t) <= world.config.husky.max_wheel_torque for t in torques)
    world.close()


def test_mean_twist_of_a_known_arc():
    # base frame turning at 1.5 rad/s while driving 0.8 m/s forward, over 20 ms, from a tilted start
    client = HuskyWorld().client
    v, w, dt, yaw0 = 0.8, 1.5, 0.02, 0.7
    start = ((1.0, 2.0, 0.1), client.getQuaternionFromEuler([0.0, 0.0, yaw0]))
    radius = v / w
    end_position = (1.0 + radius * (math.sin(yaw0 + w * dt) - math.sin(yaw0)),
                    2.0 - radius * (math.cos(yaw0 + w * dt) - math.cos(yaw0)), 0.1)
    end = (end_position, client.getQuaternionFromEuler([0.0, 0.0, yaw0 + w * dt]))
    linear, angular = mean_twist(start, end, dt)
    assert linear == pytest.approx((v, 0.0, 0.0), abs=1e-4)
    assert angular == pytest.approx((0.0, 0.0, w), abs=1e-9)
    assert mean_twist(end, start, dt)[1] == pytest.approx((0.0, 0.0, -w), abs=1e-9)


def test_odometry_after_a_teleport_is_not_the_jump(world):
    world.reset()
    world.apply_twist(0.5, 0.0)
    for _ in range(20):
        world.advance()
    world.set_base_pose(3.0, 3.0, 1.0)
    assert world.odometry().linear[0] == pytest.approx(0.0, abs=1e-6)  # at rest, not 3 m in 20 ms
    world.advance()
    assert abs(world.odometry().linear[0]) < 0.6


def test_chassis_com_goes_into_the_loaded_urdf(tmp_path):
    text = urdf_with_chassis_com(resolve_urdf("husky/husky.urdf"), [0.01, 0.0, 0.1])
    root = ElementTree.fromstring(text)
    assert root.find("./link[@name='base_link']/inertial/origin").get("xyz") == "0.01 0.0 0.1"
    assert all(m.get("filename").startswith("/") for m in root.iter("mesh"))
    world = HuskyWorld(WorldConfig(world="husky", husky=HuskyConfig(chassis_com=[0.01, 0.0, 0.1])))
    base_link = world.base_link_index
    assert world.client.getDynamicsInfo(world.robot, base_link)[3] == pytest.approx((0.01, 0.0, 0.1))
    world.close()
    as_shipped = HuskyWorld(WorldConfig(world="husky", husky=HuskyConfig(chassis_com=None)))
    assert as_shipped.client.getDynamicsInfo(as_shipped.robot, as_shipped.base_link_index)[3][0] == \
        pytest.approx(-0.08748)
    as_shipped.close()
    bare = tmp_path / "bare.urdf"
    bare.write_text('<robot name="r"><link name="base_link"/></robot>')
    with pytest.raises(WorldError, match="chassis_com"):
        urdf_with_chassis_com(str(bare), [0.0, 0.0, 0.0])
