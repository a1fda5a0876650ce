"""The generic bullet world without ROS: robots from descriptions with their controller YAML, world-file objects
and sensors, link services, wrenches, resets, lockstep repeatability."""
import os

import numpy as np
import pytest
import yaml

from tf_node.sim.controllers import CommandError, ControllerError
from tf_node.sim.description import load_description
from tf_node.sim.outputs import JointStates, LaserScan, Transform
from tf_node.sim.robot_world import RobotWorld
from tf_node.sim.scene import RobotSpec, RobotWorldConfig, load_world_file
from tf_node.sim.trajectory import TrajectoryCommand, TrajectoryPoint
from tf_node.sim.world import WorldError

CONFIG = os.path.join(os.path.dirname(__file__), "..", "..", "config")


def controllers(name: str) -> dict:
    with open(os.path.join(CONFIG, "robots", name)) as f:
        return yaml.safe_load(f)


def panda_world(**kwargs) -> RobotWorld:
    world = RobotWorld(RobotWorldConfig(scene=load_world_file(os.path.join(CONFIG, "worlds", "panda_table.yaml")),
                                        **kwargs))
    world.add_robot(RobotSpec("/panda", "panda", spawn=["joint_state_controller", "arm_controller", "hand_controller"],
                              fixed_base=True), load_description("franka_panda/panda.urdf"),
                    controllers("panda_controllers.yaml"))
    return world


def run(world: RobotWorld, seconds: float):
    found = []
    for _ in range(int(round(seconds / world.config.control_period))):
        world.advance()
        found += world.outputs()
    return found


def test_panda_world_follows_a_trajectory_and_publishes_joint_states():
    world = panda_world()
    try:
        goal = [0.3, -0.4, 0.2, -2.0, 0.1, 1.8, 0.5]
        joints = [f"panda_joint{i}" for i in range(1, 8)]
        world.command("panda", "arm_controller", "command",
                      TrajectoryCommand(joints, [TrajectoryPoint(goal, time_from_start=1.0)]))
        outputs = run(world, 1.5)
        states = [o for _, _, o in outputs if isinstance(o, JointStates)]
        assert len(states) == pytest.approx(75, abs=2)  # publish_rate 50 Hz for 1.5 s
        final = dict(zip(states[-1].name, states[-1].position))
        assert max(abs(final[j] - g) for j, g in zip(joints, goal)) < 0.01
        # the robot's outputs in its namespace, the scene camera (on no robot) in the world's
        assert {ns for ns, _, _ in outputs} == {"/panda", "/"}
        # a fixed robot's base in the world, once, as a static transform
        statics = [o for _, _, o in outputs if isinstance(o, Transform) and o.static]
        assert [(t.frame_id, t.child_frame_id) for t in statics] == [("world", "panda_link0")]
    finally:
        world.close()


def test_bad_controller_yaml_fails_at_start_naming_controller_and_key():
    world = RobotWorld(RobotWorldConfig())
    try:
        params = controllers("panda_controllers.yaml")
        params["arm_controller"]["joints"] = ["panda_joint1", "panda_elbow"]
        with pytest.raises(ControllerError, match=r"arm_controller: joints: joint 'panda_elbow'"):
            world.add_robot(RobotSpec("/panda", "panda", spawn=["arm_controller"], fixed_base=True),
                            load_description("franka_panda/panda.urdf"), params)
        assert "panda" not in world.model_names() and not world.robots  # the world is as it was
        with pytest.raises(ControllerError, match="no parameters under /panda/gripper"):
            world.add_robot(RobotSpec("/panda", "panda", spawn=["gripper"], fixed_base=True),
                            load_description("franka_panda/panda.urdf"), params)
    finally:
        world.close()


def test_bad_commands_are_refused_and_the_world_goes_on():
    world = panda_world()
    try:
        with pytest.raises(CommandError):
            world.command("panda", "hand_controller", "command", [0.01, float("nan")])
        with pytest.raises(CommandError):
            world.command("panda", "hand_controller", "command", [0.01])
        with pytest.raises(WorldError):
            world.command("nobody", "hand_controller", "command", [0.01, 0.01])
        run(world, 0.1)
    finally:
        world.close()


def test_husky_laser_sees_world_file_obstacles():
    scene = load_world_file(os.path.join(CONFIG, "worlds", "husky_obstacles.yaml"))
    world = RobotWorld(RobotWorldConfig(scene=scene))
    try:
        with open(os.path.join(CONFIG, "robots", "husky_sensors.yaml")) as f:
            parameters = dict(controllers("husky_controllers.yaml"), **yaml.safe_load(f))
        world.add_robot(RobotSpec("/husky", "husky", spawn=["joint_state_controller", "husky_velocity_controller"],
                                  position=[0.0, 0.0, 0.02]), load_description("husky/husky.urdf"), parameters)
        scans = [o for _, _, o in run(world, 0.5) if isinstance(o, LaserScan)]
        assert len(scans) == 5  # 10 Hz
        scan = scans[-1]
        x = world.get_link_state("husky::base_link")[0][0]
        ahead = scan.ranges[int(round((0.0 - scan.angle_min) / scan.angle_increment))]
        assert ahead == pytest.approx(3.0 - x, abs=0.02)
        # the robot's own sensors left with it
        world.remove_robot("husky")
        assert not [o for _, _, o in run(world, 0.2) if isinstance(o, LaserScan)]
    finally:
        world.close()


def test_link_state_wrench_and_errors():
    world = RobotWorld(RobotWorldConfig(scene=load_world_file(os.path.join(CONFIG, "worlds", "panda_table.yaml"))))
    try:
        start = world.get_link_state("red_cube")[0]
        assert start[2] == pytest.approx(0.43, abs=0.01)
        # 5 N up on a 0.1 kg cube for 0.2 s against gravity: it lifts
        world.apply_body_wrench("red_cube", (0.0, 0.0, 5.0), (0.0, 0.0, 0.0), duration=0.2)
        run(world, 0.2)
        assert world.get_link_state("red_cube")[0][2] > start[2] + 0.05
        with pytest.raises(WorldError, match="no link 'lid'"):
            world.get_link_state("red_cube::lid")
        with pytest.raises(WorldError, match="unknown model 'teapot'"):
            world.apply_body_wrench("teapot", (1, 0, 0), (0, 0, 0))
    finally:
        world.close()


def test_lockstep_runs_repeat_bit_for_bit_with_noise_and_reset():
    def trace(world):
        world.command("panda", "arm_controller", "command",
                      TrajectoryCommand([f"panda_joint{i}" for i in range(1, 8)],
                                        [TrajectoryPoint([0.2, 0.2, 0.2, -1.5, 0.1, 1.5, 0.1], time_from_start=0.4)]))
        run(world, 0.5)
        return world.state_vector()

    first, second = panda_world(seed=3), panda_world(seed=3)
    try:
        a = trace(first)
        np.testing.assert_array_equal(a, trace(second))
        first.reset()
        np.testing.assert_array_equal(a, trace(first))  # a reset run repeats the first one
    finally:
        first.close()
        second.close()


def test_a_lockstep_observation_holds_every_controllers_state_at_once():
    """The first observation at t = 0, before any rate is due: without it a lockstep world and its controller
    would wait for each other forever."""
    world = panda_world(mode="lockstep")
    try:
        assert not [o for _, _, o in world.outputs() if isinstance(o, JointStates)]  # nothing due at the start
        forced = [o for _, _, o in world.outputs(observation=True)]
        assert [o.topic for o in forced if isinstance(o, JointStates)] == ["joint_states"]
        assert "arm_controller/state" in [o.topic for o in forced]
    finally:
        world.close()


def test_spawn_model_from_urdf_text_resolves_meshes_and_names_a_relative_one(tmp_path):
    import pybullet_data
    world = RobotWorld(RobotWorldConfig())
    try:
        cube = open(os.path.join(pybullet_data.getDataPath(), "cube_small.urdf")).read()  # mesh "cube.obj"
        with pytest.raises(WorldError, match="mesh 'cube.obj' is a relative path"):
            world.spawn_model("box", urdf_xml=cube)
        absolute = cube.replace('filename="cube.obj"', f'filename="file://{pybullet_data.getDataPath()}/cube.obj"')
        world.spawn_model("box", urdf_xml=absolute, position=(1.0, 0.0, 0.5))
        assert world.get_model_state("box").position[0] == pytest.approx(1.0)
    finally:
        world.close()


def thesis_husky(world: RobotWorld) -> None:
    """The thesis's Husky as configurations only: controllers, URDF corrections, ground-truth odometry."""
    parameters = controllers("husky_thesis_controllers.yaml")
    for extra in ("husky_urdf_overrides.yaml", "husky_ground_truth.yaml"):
        parameters.update(controllers(extra))
    world.add_robot(RobotSpec("/husky", "husky", spawn=["joint_state_controller", "husky_velocity_controller"],
                              position=[0.0, 0.0, 0.02]), load_description("husky/husky.urdf"), parameters)


def test_thesis_husky_from_configuration_tracks_and_reports_ground_truth_across_a_teleport():
    from tf_node.sim.controllers import TwistCommand
    from tf_node.sim.outputs import Odometry
    world = RobotWorld(RobotWorldConfig(scene=load_world_file(os.path.join(CONFIG, "worlds", "empty.yaml")),
                                        mode="lockstep", fast=True))
    try:
        thesis_husky(world)
        robot = world.robots["husky"].robot
        link = robot.link_index["base_link"]
        assert world.client.getDynamicsInfo(robot.body, link)[3][0] == pytest.approx(-0.00065, abs=1e-9)
        assert world.client.getDynamicsInfo(robot.body, robot.link_index["imu_link"])[0] < 0.1

        def drive(v, w, periods):
            readings = []
            for _ in range(periods):
                world.command("husky", "husky_velocity_controller", "cmd_vel", TwistCommand((v, 0, 0), (0, 0, w)))
                world.advance()
                readings += [o for _, _, o in world.outputs(observation=True)
                             if isinstance(o, Odometry) and o.topic == "odom"]
            return readings

        odom = drive(0.5, 1.0, 100)[-1]
        # the calibrated drive: within 10 % of the command, in base_link, as the studies read it
        assert odom.linear[0] == pytest.approx(0.5, rel=0.1) and odom.angular[2] == pytest.approx(1.0, rel=0.1)
        assert (odom.frame_id, odom.child_frame_id) == ("odom", "base_footprint")
        np.testing.assert_allclose(odom.position, world.get_link_state("husky::base_footprint")[0], atol=1e-9)
        tf = [o for _, _, o in world.outputs(observation=True) if getattr(o, "topic", "") == "tf"]
        assert [(t.frame_id, t.child_frame_id) for t in tf] == [("odom", "base_footprint")]  # the wheels' is off
        world.set_model_state("husky", (3.0, -2.0, 0.02), (0, 0, 0, 1))
        after = drive(0.0, 0.0, 1)[0]  # a 3.6 m jump: no 180 m/s in the mean over the period
        assert abs(after.linear[0]) < 0.6 and abs(after.linear[1]) < 0.6
    finally:
        world.close()


def test_thesis_husky_through_its_handle_repeats_bit_for_bit_and_after_a_reset():
    from tf_node.sim.thesis_husky import thesis_husky
    runs = []
    for _ in range(2):
        robot = thesis_husky()
        try:
            trace = []
            for round_ in range(2):  # the second round after reset_world
                robot.reset()
                for k in range(60):
                    robot.apply_twist(0.8, 1.2 if k < 30 else -0.7)
                    robot.advance()
                    trace.append(robot.base_pose() + robot.odometry().linear)
            runs.append(trace)
        finally:
            robot.close()
    assert runs[0] == runs[1]
    assert runs[0][:60] == runs[0][60:]
    with pytest.raises(WorldError, match="twist linear.x is nan"):
        robot.apply_twist(float("nan"), 0.0)
