"""The thesis's UR10 as configuration of the generic world (tf_node.sim.thesis_ur10, an ArmRobot): URDF vs DH
kinematics, IK over the workspace, trajectory tracking through arm_controller, the world file's camera and the
sphere's pose sensor, reset, determinism; and that it moves exactly as the Ur10World class it replaced (no ROS
master)."""
import math

import numpy as np
import pytest

from tf_node.sim.arm import ArmRobot
from tf_node.sim.controllers import CommandError
from tf_node.sim.sensors.camera import look_at
from tf_node.sim.thesis_ur10 import (CAMERA, HOME, JOINT_NAMES, SPHERE, dh_forward_kinematics, thesis_ur10,
                                     workspace_bounds)
from tf_node.sim.trajectory import TrajectoryCommand, TrajectoryPoint
from tf_node.sim.world import WorldError


@pytest.fixture(scope="module")
def arm():
    a = thesis_ur10()
    yield a
    a.close()


def test_urdf_matches_dh_parameters_and_starts_at_home(arm):
    arm.reset()
    np.testing.assert_allclose(arm.joint_positions(), HOME, atol=1e-9)
    assert arm.joint_names == list(JOINT_NAMES)
    assert np.allclose(dh_forward_kinematics(np.zeros(6))[:3, 3], [0.612 + 0.5723, 0.163941 + 0.0922, 0.1273 - 0.1157])
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = rng.uniform(-math.pi, math.pi, 6)
        arm.set_joint_positions(q)
        np.testing.assert_allclose(arm.link_position(), arm.forward_kinematics(q)[0], atol=1e-5)
        np.testing.assert_allclose(dh_forward_kinematics(q)[:3, 3], arm.forward_kinematics(q)[0], atol=1e-9)
    arm.reset()


def test_ik_reaches_every_corner_of_the_workspace(arm):
    low, high = workspace_bounds()
    targets = [np.array([a, b, c]) for a in (low[0], high[0]) for b in (low[1], high[1]) for c in (low[2], high[2])]
    targets.append(0.5 * (low + high))
    for target in targets:
        q = arm.inverse_kinematics(target)
        assert np.all(q >= arm.lower_limits) and np.all(q <= arm.upper_limits)
        assert np.linalg.norm(arm.forward_kinematics(q)[0] - target) < 1e-4, target


def test_trajectory_through_the_controller_reaches_its_goal(arm):
    arm.reset()
    goal = arm.inverse_kinematics([0.7, 0.3, 0.5])
    middle = 0.5 * (goal + arm.joint_positions())
    arm.execute_trajectory(TrajectoryCommand(JOINT_NAMES, [TrajectoryPoint(list(middle), [0.0] * 6, time_from_start=1.0),
                                                           TrajectoryPoint(list(goal), [0.0] * 6, time_from_start=2.0)]))
    assert not arm.trajectory_done()
    while not arm.trajectory_done():
        arm.advance()
    arm.step(125)
    assert np.abs(arm.joint_positions() - goal).max() < 0.01
    assert np.linalg.norm(arm.link_position() - [0.7, 0.3, 0.5]) < 0.02


def test_bad_trajectory_names_the_joint_and_keeps_the_running_one(arm):
    arm.reset()
    goal = arm.inverse_kinematics([0.6, 0.0, 0.4])
    arm.move_to(goal, 1.0)
    with pytest.raises(CommandError, match="gripper"):
        arm.execute_trajectory(TrajectoryCommand(list(JOINT_NAMES[:5]) + ["gripper"],
                                                 [TrajectoryPoint([0] * 6, time_from_start=1)]))
    arm.step(400)
    assert np.abs(arm.joint_positions() - goal).max() < 0.01


def test_the_camera_sees_the_sphere_where_the_class_camera_pointed(arm):
    arm.reset()
    camera = arm.camera(CAMERA)
    # the world file's rpy is the class's look-at from (1.95, 0, 1.15) at the workspace centre
    expected = look_at((1.95, 0.0, 1.15), (0.7, 0.0, 0.45), (0.0, 0.0, 1.0))
    np.testing.assert_allclose(camera.pose().optical_rotation, expected.optical_rotation, atol=1e-4)
    low, high = workspace_bounds()
    corners = [[a, b, c] for a in (low[0], high[0]) for b in (low[1], high[1]) for c in (low[2], high[2])]
    uv = camera.optics.project(camera.pose(), corners)
    assert np.all(uv >= 0) and np.all(uv <= 63)
    seen = np.array([0.7, -0.3, 0.6])
    arm.world.set_model_state(SPHERE, seen)
    rgb, _ = arm.camera_rgbd(CAMERA)
    assert rgb.shape == (64, 64, 3) and rgb.dtype == np.uint8
    red = (rgb[:, :, 0] > 150) & (rgb[:, :, 1] < 80) & (rgb[:, :, 2] < 80)
    rows, cols = np.nonzero(red)
    u, v = camera.optics.project(camera.pose(), [seen])[0]
    assert red.sum() >= 3 and abs(cols.mean() - u) < 2.0 and abs(rows.mean() - v) < 2.0
    sphere = np.array([0.6, 0.2, 0.4])
    arm.world.set_model_state(SPHERE, sphere)
    _, depth = arm.camera_rgbd(CAMERA)
    assert depth.shape == (64, 64) and depth.dtype == np.float32
    u, v = camera.optics.project(camera.pose(), [sphere])[0]
    z_centre = ((sphere - np.asarray(camera.pose().position)) @ camera.pose().optical_rotation)[2]
    ui, vi = int(round(u)), int(round(v))
    assert z_centre - 0.08 < depth[vi, ui] < z_centre - 0.02  # the sphere's near side
    assert np.isinf(depth[0]).all()  # the top row looks over the horizon: no return (REP 117)


def test_sphere_is_a_marker_with_a_pose_topic_and_reset_restores_it(arm):
    arm.reset()
    start = arm.world.get_model_state(SPHERE).position
    arm.world.set_model_state(SPHERE, [0.5, 0.4, 0.3])
    readings = {o.topic: o for _, _, o in arm.world.outputs(observation=True)}
    assert readings["sphere_pose"].position == pytest.approx((0.5, 0.4, 0.3))
    assert readings["sphere_pose"].frame_id == "world"
    tf = [o for _, _, o in arm.world.outputs(observation=True) if getattr(o, "child_frame_id", "") == "sphere"]
    assert tf and tf[0].position == pytest.approx((0.5, 0.4, 0.3))
    # visual only: the arm's tool passes through it without moving it
    arm.move_to(arm.inverse_kinematics([0.5, 0.4, 0.3]), 1.0)
    arm.step(400)
    assert np.linalg.norm(arm.link_position() - [0.5, 0.4, 0.3]) < 0.01
    assert arm.world.get_model_state(SPHERE).position == pytest.approx((0.5, 0.4, 0.3))
    arm.reset()
    assert arm.world.get_model_state(SPHERE).position == pytest.approx(start)
    np.testing.assert_allclose(arm.joint_positions(), HOME, atol=1e-9)


def test_an_arm_handle_names_what_it_lacks(arm):
    with pytest.raises(WorldError, match="no robot 'panda'"):
        ArmRobot(arm.world, "panda", "ee_link")
    with pytest.raises(WorldError, match="no trajectory controller 'gripper_controller'"):
        ArmRobot(arm.world, "ur10", "ee_link", controller="gripper_controller")
    with pytest.raises(WorldError, match="no camera 'kinect'"):
        arm.camera("kinect")
    with pytest.raises(WorldError, match="expected 6 values"):
        arm.set_joint_positions([0.0] * 5)


def test_determinism_two_worlds():
    def run():
        a = thesis_ur10()
        a.move_to(a.inverse_kinematics([0.8, -0.2, 0.4]), 0.6)
        states = []
        for _ in range(40):
            a.advance()
            states.append(a.world.state_vector())
        a.close()
        return np.array(states)
    assert run().tobytes() == run().tobytes()


def test_it_moves_as_the_class_it_replaced():
    """ur10_table.yaml + ur10_controllers.yaml against Ur10World (make sim-bench's baseline): the same IK, and a
    trajectory followed bit for bit (same POSITION_CONTROL gains, torque limits, spline and sample times)."""
    from tf_node.sim.config import WorldConfig
    from tf_node.sim.ur10 import Ur10World

    arm, old = thesis_ur10(), Ur10World(WorldConfig(world="ur10"))
    try:
        q = arm.inverse_kinematics([0.7, 0.2, 0.5])
        np.testing.assert_allclose(q, old.inverse_kinematics([0.7, 0.2, 0.5]), atol=1e-9)
        arm.move_to(q, 2.0)
        old.move_to(q, 2.0)
        arm.step(600)
        old.step(600)
        np.testing.assert_array_equal(arm.joint_positions(), old.joint_positions())
    finally:
        arm.close()
        old.close()
