"""Ur10World: URDF vs DH kinematics, IK over the workspace, trajectory tracking, camera, sphere, reset,
determinism (no ROS master)."""
import math

import numpy as np
import pytest

from tf_node.sim.config import WorldConfig
from tf_node.sim.trajectory import TrajectoryCommand, TrajectoryError, TrajectoryPoint
from tf_node.sim.ur10 import JOINT_NAMES, Ur10World, dh_forward_kinematics
from tf_node.sim.world import WorldError


@pytest.fixture(scope="module")
def world():
    w = Ur10World(WorldConfig(world="ur10"))
    yield w
    w.close()


def test_urdf_matches_dh_parameters(world):
    rng = np.random.default_rng(0)
    assert np.allclose(dh_forward_kinematics(np.zeros(6))[:3, 3], [0.612 + 0.5723, 0.163941 + 0.0922, 0.1273 - 0.1157])
    for _ in range(5):
        q = rng.uniform(-math.pi, math.pi, 6)
        world.set_joint_positions(q)
        np.testing.assert_allclose(world.ee_position(), world.forward_kinematics(q)[0], atol=1e-5)
    world.reset()


def test_ik_reaches_every_corner_of_the_workspace(world):
    low, high = world.workspace_bounds()
    targets = [np.array([a, b, c]) for a in (low[0], high[0]) for b in (low[1], high[1]) for c in (low[2], high[2])]
    targets.append(0.5 * (low + high))
    for target in targets:
        q = world.inverse_kinematics(target)
        assert np.all(q >= world.lower_limits) and np.all(q <= world.upper_limits)
        assert np.linalg.norm(world.forward_kinematics(q)[0] - target) < 1e-4, target


def test_trajectory_reaches_goal_and_follows_interpolation(world):
    world.reset()
    goal = world.inverse_kinematics([0.7, 0.3, 0.5])
    middle = 0.5 * (goal + world.joint_positions())
    command = TrajectoryCommand(JOINT_NAMES, [TrajectoryPoint(list(middle), [0.0] * 6, time_from_start=1.0),
                                              TrajectoryPoint(list(goal), [0.0] * 6, time_from_start=2.0)])
    trajectory = world.execute_trajectory(command)
    assert trajectory.order == "cubic"
    worst = 0.0
    while world.sim_time < 2.0:
        world.advance()
        worst = max(worst, np.abs(world.joint_positions() - trajectory.sample(world.sim_time).positions).max())
    world.step(125)
    assert np.abs(world.joint_positions() - goal).max() < 0.01
    assert worst < 0.05  # tracking error along the way
    assert np.linalg.norm(world.ee_position() - [0.7, 0.3, 0.5]) < 0.02


def test_bad_trajectory_keeps_the_running_one(world):
    world.reset()
    running = world.move_to(world.inverse_kinematics([0.6, 0.0, 0.4]), 1.0)
    with pytest.raises(TrajectoryError, match="unknown joint name"):
        world.execute_trajectory(TrajectoryCommand(list(JOINT_NAMES[:5]) + ["gripper"],
                                                   [TrajectoryPoint([0] * 6, time_from_start=1)]))
    assert world.trajectory is running


def test_camera_sees_cuboid_and_sphere(world):
    world.reset()
    cam = world.camera
    low, high = world.workspace_bounds()
    corners = [[a, b, c] for a in (low[0], high[0]) for b in (low[1], high[1]) for c in (low[2], high[2])]
    uv = cam.project(corners)
    assert np.all(uv >= 0) and np.all(uv[:, 0] <= cam.config.width - 1) and np.all(uv[:, 1] <= cam.config.height - 1)
    world.set_sphere_position([0.7, -0.3, 0.6])
    image = world.camera_image()
    assert image.shape == (64, 64, 3) and image.dtype == np.uint8
    red = (image[:, :, 0] > 150) & (image[:, :, 1] < 80) & (image[:, :, 2] < 80)
    assert red.sum() >= 3
    rows, cols = np.nonzero(red)
    expected_u, expected_v = cam.project([[0.7, -0.3, 0.6]])[0]
    assert abs(cols.mean() - expected_u) < 2.0 and abs(rows.mean() - expected_v) < 2.0
    # camera_link -> optical is the standard ROS rotation (-0.5, 0.5, -0.5, 0.5)
    import pybullet
    R = np.array(pybullet.getMatrixFromQuaternion((-0.5, 0.5, -0.5, 0.5))).reshape(3, 3)
    np.testing.assert_allclose(cam.link_rotation @ R, cam.optical_rotation, atol=1e-9)


def test_depth_image_measures_distance_along_the_optical_axis(world):
    world.reset()
    cam = world.camera
    sphere = np.array([0.6, 0.2, 0.4])
    world.set_sphere_position(sphere)
    rgb, depth = world.camera_rgbd()
    np.testing.assert_array_equal(rgb, world.camera_image())  # the same render
    assert depth.shape == (64, 64) and depth.dtype == np.float32
    u, v = np.round(cam.project([sphere])[0]).astype(int)
    z_centre = ((sphere - np.asarray(cam.position)) @ cam.optical_rotation)[2]
    # the ray through the centre pixel hits the sphere's near side: about a radius (5 cm) before its centre
    assert z_centre - 0.08 < depth[v, u] < z_centre - 0.02
    # the sphere stands out from what lies behind it, and nothing is nearer than the near plane
    assert depth[v, u] < np.median(depth) and depth.min() >= cam.config.near


def test_sphere_moves_and_reset_restores_start(world):
    world.reset()
    start_q, start_sphere = world.joint_positions(), world.sphere_position()
    world.set_sphere_position([0.5, 0.4, 0.3])
    assert world.get_model_state("sphere").position == pytest.approx((0.5, 0.4, 0.3))
    world.move_to(np.zeros(6), 0.5)
    world.step(100)
    world.reset()
    np.testing.assert_allclose(world.joint_positions(), start_q)
    np.testing.assert_allclose(world.sphere_position(), start_sphere)
    with pytest.raises(WorldError, match="unknown model 'ball'"):
        world.get_model_state("ball")


def test_random_sphere_from_seed_is_in_workspace_and_repeatable():
    config = WorldConfig.from_dict({"world": "ur10", "seed": 7, "ur10": {"sphere_position": None}})
    a = Ur10World(config)
    first = a.sphere_position()
    low, high = a.workspace_bounds()
    assert np.all(first >= low) and np.all(first <= high)
    a.reset()
    np.testing.assert_array_equal(a.sphere_position(), first)
    a.close()


def test_determinism_two_worlds():
    def run():
        w = Ur10World()
        w.move_to(w.inverse_kinematics([0.8, -0.2, 0.4]), 0.6)
        states = []
        for _ in range(40):
            w.advance()
            states.append(w.state_vector())
        w.close()
        return np.array(states)
    assert run().tobytes() == run().tobytes()


def test_quaternions_match_rotations(world):
    import pybullet
    cam = world.camera
    for quat, R in ((cam.link_orientation, cam.link_rotation), (cam.optical_orientation, cam.optical_rotation)):
        np.testing.assert_allclose(np.array(pybullet.getMatrixFromQuaternion(quat)).reshape(3, 3), R, atol=1e-9)
    q = np.array([0.3, -1.2, 1.1, -0.4, 0.9, 0.2])
    world.set_joint_positions(q)
    tool0 = world.client.getLinkState(world.robot, world.link_indices["tool0"], computeForwardKinematics=True)
    _, quat = world.forward_kinematics(q)
    # same rotation (q and -q are the same rotation)
    assert abs(abs(np.dot(quat, tool0[5])) - 1.0) < 1e-6
    world.reset()
