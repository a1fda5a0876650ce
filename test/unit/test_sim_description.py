"""Robot descriptions (URDF, xacro, pybullet_data), the world file, and Robot's joint interfaces; no ROS master."""
import math
import os
import textwrap

import numpy as np
import pybullet
import pytest
from pybullet_utils import bullet_client

from tf_node.sim.description import (DescriptionError, RobotDescription, load_description, main,
                                     urdf_for_parameter)
from tf_node.sim.robot import Robot, RobotError
from tf_node.sim.scene import RobotWorldConfig, load_world_file
from tf_node.typed_config import ConfigError

PENDULUM = """<robot name="pendulum">
  <link name="base"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="arm"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><mesh filename="meshes/arm.obj"/></geometry></visual></link>
  <joint name="hinge" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
    <limit lower="-1.0" upper="1.5" effort="2.0" velocity="3.0"/><dynamics damping="0.0" friction="FRICTION"/></joint>
</robot>"""


@pytest.fixture
def client():
    c = bullet_client.BulletClient(pybullet.DIRECT)
    c.setGravity(0, 0, 0)
    c.setTimeStep(0.004)
    yield c
    c.disconnect()


def test_pybullet_data_robots_give_their_joints_limits_and_damping():
    panda = load_description("franka_panda/panda.urdf")
    assert panda.root_link == "panda_link0"
    assert panda.movable_joints == [f"panda_joint{i}" for i in range(1, 8)] + ["panda_finger_joint1",
                                                                              "panda_finger_joint2"]
    assert panda.joints["panda_joint4"].upper == 0.0 and panda.joints["panda_joint4"].lower == pytest.approx(-3.1416)
    assert panda.joints["panda_finger_joint1"].type == "prismatic"
    iiwa = load_description("kuka_iiwa/model.urdf")
    assert iiwa.joints["lbr_iiwa_joint_1"].damping == 0.5
    assert iiwa.joints["lbr_iiwa_joint_1"].effort == 300.0
    # package://meshes/... (pybullet's own reading: beside the URDF) became an absolute file
    meshes = [m for m in panda.urdf.split('filename="')[1:]]
    assert meshes and all(os.path.isabs(m.split('"')[0]) for m in meshes)


def test_malformed_urdf_names_file_and_line(tmp_path):
    path = tmp_path / "broken.urdf"
    path.write_text('<robot name="x">\n  <link name="a"/>\n  <joint name="j" type="revolute"><parent link="a"/>\n</robot>\n')
    with pytest.raises(DescriptionError, match=r"broken\.urdf:4:\d+: malformed XML"):
        load_description(str(path))


def test_bad_joint_facts_name_the_joint():
    text = PENDULUM.replace('effort="2.0"', 'effort="lots"').replace("FRICTION", "0")
    with pytest.raises(DescriptionError, match=r"joint 'hinge': effort='lots' is not a number"):
        RobotDescription.from_text(text, "robot_description")
    with pytest.raises(DescriptionError, match="needs a <limit>"):
        RobotDescription.from_text(PENDULUM.replace('<limit lower="-1.0" upper="1.5" effort="2.0" velocity="3.0"/>', "")
                                   .replace("FRICTION", "0"), "robot_description")
    with pytest.raises(DescriptionError, match="not <robot>"):
        RobotDescription.from_text("<sdf/>", "robot_description")


def test_xacro_arguments_and_missing_argument(tmp_path):
    path = tmp_path / "arm.urdf.xacro"
    path.write_text(textwrap.dedent("""\
        <robot name="arm" xmlns:xacro="http://www.ros.org/wiki/xacro">
          <xacro:arg name="length" default="0.5"/>
          <xacro:arg name="prefix" default=""/>
          <xacro:property name="mass" value="2.0"/>
          <link name="$(arg prefix)base"/>
          <link name="$(arg prefix)arm"><inertial><mass value="${mass}"/>
            <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
          <joint name="$(arg prefix)hinge" type="continuous"><parent link="$(arg prefix)base"/>
            <child link="$(arg prefix)arm"/><origin xyz="0 0 $(arg length)"/></joint>
        </robot>"""))
    description = load_description(str(path), {"prefix": "left_"})
    assert description.movable_joints == ["left_hinge"]
    assert description.root_link == "left_base"
    needs_arg = tmp_path / "needs.xacro"
    needs_arg.write_text('<robot name="x" xmlns:xacro="http://www.ros.org/wiki/xacro"><link name="$(arg side)"/></robot>')
    with pytest.raises(DescriptionError, match=r"needs\.xacro: xacro: .*side"):
        load_description(str(needs_arg))


def test_parameter_text_round_trip_keeps_meshes_readable():
    panda = load_description("franka_panda/panda.urdf")
    text = urdf_for_parameter(panda)
    assert 'filename="file:///' in text  # what rviz reads
    again = RobotDescription.from_text(text, "robot_description")
    assert again.urdf.count('filename="/') == panda.urdf.count('filename="/')


def test_robot_description_script_exit_codes(tmp_path, capsys):
    assert main(["franka_panda/panda.urdf"]) == 0
    assert capsys.readouterr().out.startswith('<robot name="panda">')
    assert main([str(tmp_path / "missing.urdf")]) == 2
    assert "not found" in capsys.readouterr().err
    assert main(["x.xacro", "novalue"]) == 2


def _pendulum(client, tmp_path, friction):
    (tmp_path / "meshes").mkdir(exist_ok=True)
    description = RobotDescription.from_text(PENDULUM.replace("FRICTION", str(friction)), "pendulum",
                                              str(tmp_path))
    description.urdf = description.urdf.replace(f'<visual><geometry><mesh filename="{tmp_path}/meshes/arm.obj" /></geometry></visual>', "")
    return Robot.load(client, description, "pendulum", fixed_base=True)


def test_passive_joint_swings_free_and_urdf_friction_brakes_it(client, tmp_path):
    free = _pendulum(client, tmp_path, 0.0)
    client.resetJointState(free.body, free._joint("hinge").index, 0.0, 1.0)
    for _ in range(25):
        free.apply_commands()
        client.stepSimulation()
    assert free.joint_state("hinge")[1] > 0.98  # no default motor holding it (only bullet's 0.04 link damping)
    braked = _pendulum(client, tmp_path, 0.05)
    client.resetJointState(braked.body, braked._joint("hinge").index, 0.0, 1.0)
    for _ in range(25):  # 0.1 s: 0.05 N m on 0.01 kg m^2 takes 0.5 rad/s off
        braked.apply_commands()
        client.stepSimulation()
    assert braked.joint_state("hinge")[1] == pytest.approx(0.5, abs=0.03)


def test_effort_is_clamped_to_the_urdf_limit_and_reported(client, tmp_path):
    robot = _pendulum(client, tmp_path, 0.0)
    robot.claim("hinge", "effort", "arm_controller")
    robot.set_command("hinge", 10.0)  # limit 2 N m
    robot.apply_commands()
    client.stepSimulation()
    assert robot.joint_state("hinge")[2] == 2.0
    # 2 N m on 0.01 kg m^2 for one 4 ms step: 0.8 rad/s
    assert robot.joint_state("hinge")[1] == pytest.approx(0.8, rel=0.05)


def test_one_owner_per_joint_and_bad_commands(client, tmp_path):
    robot = _pendulum(client, tmp_path, 0.0)
    robot.claim("hinge", "position", "arm_controller")
    with pytest.raises(RobotError, match="already claimed by 'arm_controller'"):
        robot.claim("hinge", "effort", "other_controller")
    with pytest.raises(RobotError, match="no movable joint 'elbow'"):
        robot.claim("elbow", "position", "arm_controller")
    with pytest.raises(RobotError, match="not finite"):
        robot.set_command("hinge", math.nan)
    robot.release("arm_controller")
    robot.claim("hinge", "velocity", "other_controller")


def test_position_interface_respects_limits(client, tmp_path):
    robot = _pendulum(client, tmp_path, 0.0)
    robot.claim("hinge", "position", "arm_controller")
    robot.set_command("hinge", 5.0)  # beyond upper = 1.5
    for _ in range(500):
        robot.apply_commands()
        client.stepSimulation()
    assert robot.joint_state("hinge")[0] == pytest.approx(1.5, abs=0.01)


def test_world_file_errors_name_file_and_key(tmp_path):
    path = tmp_path / "world.yaml"
    path.write_text("objects:\n  - {name: wall, type: box, size: [1, 2]}\n")
    scene = load_world_file(str(path))
    with pytest.raises(ConfigError, match=r"objects\[0\] \('wall'\)\.size: expected 3 numbers"):
        RobotWorldConfig(scene=scene).validate()
    path.write_text("objects:\n  - {name: wall, type: box, colour: red}\n")
    with pytest.raises(ConfigError, match=r"world\.yaml: unknown key objects\[0\]\.colour"):
        load_world_file(str(path))
    path.write_text("objects: [\n")
    with pytest.raises(ConfigError, match=r"world\.yaml:2:1: malformed YAML"):
        load_world_file(str(path))
    path.write_text("objects:\n  - {name: thing, type: teapot}\n")
    with pytest.raises(ConfigError, match="'teapot' is not one of"):
        RobotWorldConfig(scene=load_world_file(str(path))).validate()
    path.write_text("objects:\n  - {name: ground_plane, type: sphere}\n")
    with pytest.raises(ConfigError, match="used twice"):
        RobotWorldConfig(scene=load_world_file(str(path))).validate()


def test_kinematic_chain_matches_pybullet_link_poses(client):
    from tf_node.sim.kinematics import KinematicChain
    description = load_description("franka_panda/panda.urdf")
    robot = Robot.load(client, description, "panda", fixed_base=True)
    chain = KinematicChain(description, "panda_link0", "panda_grasptarget")
    assert chain.joints == [f"panda_joint{i}" for i in range(1, 8)]
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = [rng.uniform(description.joints[j].lower, description.joints[j].upper) for j in chain.joints]
        robot.reset_joints(dict(zip(chain.joints, q)))
        position, _ = robot.link_pose("panda_grasptarget")
        np.testing.assert_allclose(chain.position(q), position, atol=1e-5)
    with pytest.raises(DescriptionError, match="not below"):
        KinematicChain(description, "panda_hand", "panda_link3")


def test_urdf_overrides_move_a_centre_of_mass_and_bound_a_joint(client):
    husky = load_description("husky/husky.urdf")
    assert "base_footprint" in husky.frame_links and "base_link" not in husky.frame_links
    assert husky.joints["front_left_wheel"].effort == math.inf
    fixed = husky.with_overrides({"links": {"base_link": {"inertial_origin": [-0.00065, -0.00085, 0.09947]}},
                                  "joints": {"front_left_wheel": {"effort": 100.0}}})
    assert fixed.joints["front_left_wheel"].effort == 100.0
    assert fixed.joints["front_left_wheel"].type == "continuous" and not fixed.joints["front_left_wheel"].bounded
    assert husky.with_overrides({}) is husky
    original, moved = (Robot.load(client, d, name) for d, name in ((husky, "a"), (fixed, "b")))
    # pybullet's local inertial frame of the base (-1: base_footprint) is unchanged; base_link's moved
    link = moved.link_index["base_link"]
    assert client.getDynamicsInfo(moved.body, link)[3][0] == pytest.approx(-0.00065, abs=1e-9)
    assert client.getDynamicsInfo(original.body, link)[3][0] == pytest.approx(-0.087, abs=1e-3)
    # frame-only links are light, not pybullet's 1 kg
    assert client.getDynamicsInfo(moved.body, moved.link_index["imu_link"])[0] == Robot.FRAME_LINK_MASS
    assert client.getDynamicsInfo(moved.body, -1)[0] == Robot.FRAME_LINK_MASS


@pytest.mark.parametrize("overrides, message", [
    ({"links": {"no_such": {"mass": 1.0}}}, "urdf_overrides/links/no_such: "),
    ({"joints": {"front_left_wheel": {"effort": -1}}}, "urdf_overrides/joints/front_left_wheel/effort: must be > 0"),
    ({"joints": {"front_left_wheel": {"torque": 1}}}, "urdf_overrides/joints/front_left_wheel: expected a mapping"),
    ({"links": {"base_link": {"inertial_origin": [0, 0]}}}, "inertial_origin: expected 3 finite numbers"),
    ({"links": {"base_footprint": {"mass": 2.0}}}, "has no <inertial>"),
    ({"colours": {}}, "unknown key(s) ['colours']"),
])
def test_bad_urdf_overrides_name_the_key(overrides, message):
    with pytest.raises(DescriptionError, match=None) as caught:
        load_description("husky/husky.urdf").with_overrides(overrides)
    assert message in str(caught.value)
