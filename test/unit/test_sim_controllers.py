"""The ros_control controller types of the bullet simulator (tf_node.sim.controllers), ROS-free: PID, joint
states, the forward and PID command controllers, the joint trajectory controller and its replace rules, the
diff drive on the Husky, and the manager's configuration errors. pybullet DIRECT, short sims (no ROS master)."""
import math
import os

import numpy as np
import pybullet
import pybullet_data
import pytest
import yaml
from pybullet_utils.bullet_client import BulletClient

from tf_node.sim.controllers import (CONTROLLER_TYPES, CommandError, ControllerError, ControllerManager,
                                     TwistCommand)
from tf_node.sim.controllers.diff_drive import WheelContactFriction
from tf_node.sim.controllers.pid import Pid
from tf_node.sim.description import load_description
from tf_node.sim.husky import HuskyWorld
from tf_node.sim.outputs import JointStates, Odometry, TrajectoryState, Transform
from tf_node.sim.params import ParamError, Params
from tf_node.sim.robot import Robot
from tf_node.sim.trajectory import JointState, Trajectory, TrajectoryCommand, TrajectoryPoint

CONFIG = os.path.join(os.path.dirname(__file__), "..", "..", "config")
PANDA_ARM = [f"panda_joint{i}" for i in range(1, 8)]
PANDA_FINGERS = ["panda_finger_joint1", "panda_finger_joint2"]
IIWA = [f"lbr_iiwa_joint_{i}" for i in range(1, 8)]
HUSKY_WHEELS = {"left_wheel": ["front_left_wheel", "rear_left_wheel"],
                "right_wheel": ["front_right_wheel", "rear_right_wheel"]}


class Sim:
    """One robot in a DIRECT world driven like the simulator's loop: command, update, apply, step."""

    def __init__(self, urdf, parameters, spawn, dt=0.004, fixed_base=True, plane=False, position=(0, 0, 0)):
        self.client = BulletClient(pybullet.DIRECT)
        self.client.setGravity(0, 0, -9.81)
        self.client.setTimeStep(dt)
        if plane:
            self.client.setAdditionalSearchPath(pybullet_data.getDataPath())
            self.client.loadURDF("plane.urdf")
        description = load_description(urdf).with_overrides(parameters.get("urdf_overrides") or {})  # as RobotWorld
        self.robot = Robot.load(self.client, description, "robot", position=position, fixed_base=fixed_base)
        self.manager = ControllerManager(self.robot, parameters, spawn)
        self.dt, self.steps = dt, 0
        self.manager.start(self.now)

    @property
    def now(self):
        return self.steps * self.dt  # not a running sum: times land on the steps

    def __getitem__(self, name):
        return self.manager[name]

    def command(self, controller, value, topic="command"):
        self.manager.command(controller, topic, value, self.now)

    def step(self, steps=1):
        for _ in range(steps):
            self.manager.update(self.now, self.dt)
            self.robot.apply_commands()
            self.client.stepSimulation()
            self.steps += 1

    def run_until(self, t):
        self.step(max(0, round((t - self.now) / self.dt)))

    def positions(self, joints):
        return np.array(self.robot.joint_states(joints)[0])

    def velocities(self, joints):
        return np.array(self.robot.joint_states(joints)[1])

    def close(self):
        self.client.disconnect()


@pytest.fixture
def sims():
    made = []

    def make(*args, **kwargs):
        made.append(Sim(*args, **kwargs))
        return made[-1]
    yield make
    for sim in made:
        sim.close()


def jtc(interface="position", joints=PANDA_ARM, **extra):
    return {"type": f"{interface}_controllers/JointTrajectoryController", "joints": list(joints), **extra}


def trajectory(joints, *points, start_time=None):
    """points: (time_from_start, positions[, velocities])."""
    return TrajectoryCommand(list(joints), [TrajectoryPoint(list(p[1]), list(p[2]) if len(p) > 2 else [],
                                                            time_from_start=p[0]) for p in points], start_time)


P1 = [0.3, -0.4, 0.2, -1.5, 0.1, 1.2, 0.5]
P2 = [-0.2, 0.3, -0.3, -2.0, -0.2, 1.8, -0.4]


# ------------------------------------------------------------------------------------------------- PID
def test_pid_matches_a_hand_computation_and_clamps_the_integral_term():
    pid = Pid(p=2.0, i=10.0, d=0.5, i_clamp=1.5)
    assert pid.compute(1.0, 0.2, 0.1) == pytest.approx(2.0 + 10.0 * 0.1 + 0.5 * 0.2)  # 3.1, i term 1.0
    assert pid.compute(1.0, 0.2, 0.1) == pytest.approx(2.0 + 1.5 + 0.1)  # i * 0.2 = 2.0 clamped to 1.5
    assert pid.integral == pytest.approx(0.2)  # the integral itself runs on (no antiwindup)
    assert pid.compute(-1.0, 0.0, 0.1) == pytest.approx(-2.0 + 10.0 * 0.1)
    for _ in range(20):
        low = pid.compute(-1.0, 0.0, 0.1)
    assert low == pytest.approx(-2.0 - 1.5)
    pid.reset()
    assert pid.compute(1.0, 0.0, 0.1) == pytest.approx(3.0)
    assert pid.compute(1.0, 0.0, 0.0) == 0.0 and pid.compute(math.nan, 0.0, 0.1) == 0.0


def test_pid_asymmetric_clamp_antiwindup_and_rate_from_the_error():
    pid = Pid(p=0.0, i=1.0, i_clamp_min=0.5, i_clamp_max=2.0)
    assert (pid.i_min, pid.i_max) == (-0.5, 2.0)
    assert pid.compute(100.0, 0.0, 1.0) == 2.0 and pid.compute(-300.0, 0.0, 1.0) == -0.5
    wound = Pid(p=0.0, i=2.0, i_clamp=1.0, antiwindup=True)
    for _ in range(10):
        wound.compute(1.0, 0.0, 1.0)
    assert wound.integral == pytest.approx(0.5)  # i_clamp / |i|: unwinds at once
    assert wound.compute(-0.25, 0.0, 1.0) == pytest.approx(2.0 * 0.25)
    rate = Pid(p=1.0, d=0.1)
    assert rate.compute_from_error(0.2, 0.01) == pytest.approx(0.2 + 0.1 * 0.2 / 0.01)
    assert rate.compute_from_error(0.3, 0.01) == pytest.approx(0.3 + 0.1 * 0.1 / 0.01)


def test_pid_from_params_needs_p_and_defaults_the_rest():
    pid = Pid.from_params(Params("arm_controller", {"p": 5}, "gains/joint1/"))
    assert (pid.p, pid.i, pid.d, pid.i_max) == (5.0, 0.0, 0.0, 0.0)
    with pytest.raises(ParamError, match="^arm_controller: gains/joint1/p: missing$"):
        Pid.from_params(Params("arm_controller", {"i": 1.0}, "gains/joint1/"))


# ----------------------------------------------------------------------------------------- joint states
def test_joint_state_controller_publishes_every_joint_at_its_rate(sims):
    sim = sims("franka_panda/panda.urdf", {"joint_state_controller": {
        "type": "joint_state_controller/JointStateController", "publish_rate": 25}}, ["joint_state_controller"])
    published = []
    for _ in range(50):  # one second of 20 ms control periods
        sim.step(5)
        published += sim.manager.outputs(sim.now)
    assert len(published) == 25
    assert [round(m.stamp, 3) for m in published[:3]] == [0.04, 0.08, 0.12]
    message = published[-1]
    assert isinstance(message, JointStates) and message.topic == "joint_states"
    assert message.name == PANDA_ARM + PANDA_FINGERS
    positions, velocities, efforts = sim.robot.joint_states()
    assert (message.position, message.velocity, message.effort) == (positions, velocities, efforts)
    assert sim["joint_state_controller"].interface is None and sim.robot.owner("panda_joint1") == ""


# ------------------------------------------------------------------------------------ forward controllers
def test_group_position_controller_moves_the_fingers_and_rejects_bad_commands(sims):
    sim = sims("franka_panda/panda.urdf", {"gripper": {
        "type": "position_controllers/JointGroupPositionController", "joints": PANDA_FINGERS}}, ["gripper"])
    assert sim["gripper"].setpoints == pytest.approx([0.0, 0.0])  # held where they were
    sim.command("gripper", [0.03, 0.01])
    sim.run_until(0.5)
    assert sim.positions(PANDA_FINGERS) == pytest.approx([0.03, 0.01], abs=1e-3)
    for bad, match in (([0.02], "1 values for 2 joints"), ([0.02, math.nan], "panda_finger_joint2"),
                       ([0.02, math.inf], "inf"), ("open", "not a list")):
        with pytest.raises(CommandError, match=f"^gripper: .*{match}"):
            sim.command("gripper", bad)
    assert sim["gripper"].setpoints == [0.03, 0.01] and sim["gripper"].commands_rejected == 4
    with pytest.raises(CommandError, match="no command topic 'cmd'"):
        sim.command("gripper", [0.0, 0.0], topic="cmd")


def test_group_velocity_and_effort_controllers_write_through(sims):
    sim = sims("franka_panda/panda.urdf", {
        "spin": {"type": "velocity_controllers/JointGroupVelocityController", "joints": ["panda_joint1"]},
        "wrist": {"type": "effort_controllers/JointGroupEffortController", "joints": ["panda_joint7"]},
        "hold": {"type": "position_controllers/JointGroupPositionController", "joints": PANDA_ARM[1:6]}},
        ["spin", "wrist", "hold"])
    sim.step(25)
    assert sim.velocities(["panda_joint1"]) == pytest.approx([0.0], abs=1e-3)  # velocity starts at 0
    sim.command("spin", [0.5])
    sim.command("wrist", [0.2])
    sim.step(50)
    assert sim.velocities(["panda_joint1"]) == pytest.approx([0.5], abs=0.01)
    assert sim.robot.joint_state("panda_joint7")[2] == pytest.approx(0.2)  # the effort applied
    first = sim.velocities(["panda_joint7"])[0]
    sim.step(25)
    assert 0.0 < first < sim.velocities(["panda_joint7"])[0]  # accelerating under a constant torque


def test_single_joint_forward_and_pid_controllers(sims):
    sim = sims("kuka_iiwa/model.urdf", {
        "base_position": {"type": "effort_controllers/JointPositionController", "joint": "lbr_iiwa_joint_1",
                          "pid": {"p": 200.0, "d": 20.0}},
        "elbow": {"type": "position_controllers/JointPositionController", "joint": "lbr_iiwa_joint_4"},
        "wrist": {"type": "effort_controllers/JointVelocityController", "joint": "lbr_iiwa_joint_5",
                  "pid": {"p": 5.0, "i": 50.0, "i_clamp": 5.0}},
        "forearm": {"type": "velocity_controllers/JointPositionController", "joint": "lbr_iiwa_joint_3",
                    "pid": {"p": 5.0}},
        "hold": {"type": "position_controllers/JointGroupPositionController",
                 "joints": ["lbr_iiwa_joint_2", "lbr_iiwa_joint_6", "lbr_iiwa_joint_7"]}},
        ["base_position", "elbow", "wrist", "forearm", "hold"], dt=0.001)
    assert sim["base_position"].interface == "effort" and sim["forearm"].interface == "velocity"
    sim.command("base_position", 0.5)
    sim.command("elbow", -0.8)
    sim.command("wrist", 1.0)
    sim.command("forearm", 5.0)  # beyond the URDF's 2.967: clamped, as enforceJointLimits does
    assert sim["forearm"].setpoints == [pytest.approx(2.96705972839)]
    sim.run_until(1.5)
    assert sim.positions(["lbr_iiwa_joint_1", "lbr_iiwa_joint_4"]) == pytest.approx([0.5, -0.8], abs=0.01)
    assert sim.velocities(["lbr_iiwa_joint_5"])[0] == pytest.approx(1.0, abs=0.05)
    assert sim.positions(["lbr_iiwa_joint_3"])[0] == pytest.approx(2.967, abs=0.02)
    with pytest.raises(CommandError, match="^elbow: .*not one number"):
        sim.command("elbow", [0.1])
    with pytest.raises(CommandError, match="^elbow: .*nan"):
        sim.command("elbow", math.nan)
    assert sim["elbow"].setpoints == [-0.8]


# --------------------------------------------------------------------------------- trajectory controller
def test_position_trajectory_reaches_each_point_at_its_time(sims):
    # Measured at 4 ms steps: 0.0024 rad at the first point, 0.0029 at the second; 0.01 leaves a margin of 3.
    sim = sims("franka_panda/panda.urdf", {"arm": jtc()}, ["arm"])
    sim.command("arm", trajectory(PANDA_ARM, (1.0, P1), (2.0, P2)))
    for t, goal in ((1.0, P1), (2.0, P2)):
        sim.run_until(t)
        assert np.abs(sim.positions(PANDA_ARM) - goal).max() < 0.01, t
    state = sim.manager.outputs(sim.now)
    assert len(state) == 1 and isinstance(state[0], TrajectoryState) and state[0].topic == "arm/state"
    assert state[0].joint_names == PANDA_ARM and state[0].desired_positions == pytest.approx(P2)
    # Linear segments end at full speed: with goal_time 0 the stopped_velocity_tolerance fails at the first
    # update from the last point's time on, as in ros_control
    assert sim["arm"].goals_missed == 0
    sim.step()
    assert sim["arm"].goals_missed == 1 and "stopped_velocity_tolerance" in sim["arm"].events[0]


def test_effort_trajectory_with_pid_reaches_the_goal_against_gravity(sims):
    # Gains tuned at 1 ms steps (the iiwa's last links are too light for these d gains at 4 ms). Measured
    # error 1 s after the goal's time: 0.0025 rad (joint 7); 0.01 leaves a margin of 4. No gravity
    # compensation (ros_control's effort adapter has none): the integral terms hold the arm up.
    p = [1000, 1000, 500, 500, 100, 50, 20]
    d = [50, 50, 20, 20, 4, 2, 0.4]
    i_clamp = [100, 100, 50, 50, 10, 5, 2]
    gains = {j: {"p": p[k], "d": d[k], "i": 2 * p[k], "i_clamp": i_clamp[k]} for k, j in enumerate(IIWA)}
    constraints = {"goal_time": 1.0, "stopped_velocity_tolerance": 0.05, **{j: {"goal": 0.02} for j in IIWA}}
    sim = sims("kuka_iiwa/model.urdf", {"arm": jtc("effort", IIWA, gains=gains, constraints=constraints)},
               ["arm"], dt=0.001)
    assert sim.robot.joint("lbr_iiwa_joint_2").damping == 0.5
    sim.run_until(0.5)
    assert np.abs(sim.positions(IIWA)).max() < 0.005  # held where it started
    goal = [0.5, 0.6, -0.4, -1.0, 0.3, 0.8, -0.5]
    sim.command("arm", trajectory(IIWA, (1.5, goal, [0.0] * 7)))
    sim.run_until(3.0)
    assert np.abs(sim.positions(IIWA) - goal).max() < 0.01
    arm = sim["arm"]
    assert (arm.goals_reached, arm.goals_missed, arm.aborted) == (1, 0, 0)
    assert abs(sim.robot.joint_state("lbr_iiwa_joint_2")[2]) > 10.0  # holding the arm up takes torque


def test_effort_command_is_the_pid_of_the_desired_state_at_the_end_of_the_step(sims):
    gains = {j: {"p": 10.0, "d": 2.0} for j in PANDA_ARM}
    sim = sims("franka_panda/panda.urdf", {"arm": jtc("effort", gains=gains)}, ["arm"])
    sim.command("arm", trajectory(PANDA_ARM, (1.0, P1, [0.0] * 7)))
    sim.step(100)
    q, qd = sim.positions(PANDA_ARM), sim.velocities(PANDA_ARM)
    sim.manager.update(sim.now, sim.dt)
    sim.robot.apply_commands()
    desired = sim["arm"].desired(sim.now + sim.dt)
    expected = 10.0 * (desired.positions - q) + 2.0 * (desired.velocities - qd)
    assert np.abs(expected).max() > 0.05  # a test that can tell the two times apart
    assert sim.robot.joint_states(PANDA_ARM)[2] == pytest.approx(expected, rel=1e-9, abs=1e-12)


def test_velocity_trajectory_with_feed_forward(sims):
    sim = sims("kuka_iiwa/model.urdf", {"arm": jtc("velocity", IIWA, gains={j: {"p": 20.0} for j in IIWA},
                                                   velocity_ff={j: 1.0 for j in IIWA})}, ["arm"])
    goal = [0.5, 0.6, -0.4, -1.0, 0.3, 0.8, -0.5]
    sim.command("arm", trajectory(IIWA, (1.0, goal, [0.0] * 7)))
    sim.run_until(1.2)
    assert np.abs(sim.positions(IIWA) - goal).max() < 0.002  # measured 3e-5
    assert sim["arm"].velocity_ff == pytest.approx([1.0] * 7)


def test_future_start_lets_the_current_trajectory_run_until_then(sims):
    sim = sims("franka_panda/panda.urdf", {"arm": jtc()}, ["arm"])
    arm = sim["arm"]
    sim.command("arm", trajectory(PANDA_ARM, (2.0, P1)))
    alone = Trajectory.build(trajectory(PANDA_ARM, (2.0, P1)), PANDA_ARM, 0.0,
                             JointState(np.zeros(7), np.zeros(7), np.zeros(7)))
    sim.run_until(0.5)
    sim.command("arm", trajectory(PANDA_ARM, (1.0, P2), start_time=1.0))
    for t in (0.5, 0.8, 0.996):
        assert arm.desired(t).positions == pytest.approx(alone.sample(t).positions)
    handover = alone.sample(1.0).positions
    assert arm.desired(1.0).positions == pytest.approx(handover)  # the new one starts from there
    assert arm.desired(1.5).positions == pytest.approx(0.5 * (handover + np.array(P2)))
    sim.run_until(0.9)
    assert np.abs(sim.positions(PANDA_ARM) - alone.sample(0.9).positions).max() < 0.01  # still on the first
    sim.run_until(2.0)
    assert np.abs(sim.positions(PANDA_ARM) - P2).max() < 0.01


def test_past_points_are_dropped_and_all_past_is_rejected(sims):
    sim = sims("franka_panda/panda.urdf", {"arm": jtc()}, ["arm"])
    arm = sim["arm"]
    sim.command("arm", trajectory(PANDA_ARM, (1.0, P1), (3.0, P2)))
    sim.run_until(1.0)
    before = arm.desired(2.0).positions
    with pytest.raises(CommandError, match="^arm: all 2 point.*before now.*rejected"):
        sim.command("arm", trajectory(PANDA_ARM, (0.2, P2), (0.5, P1), start_time=0.1))
    assert arm.desired(2.0).positions == pytest.approx(before) and arm.commands_rejected == 1
    here = arm.desired(1.0).positions
    sim.command("arm", trajectory(PANDA_ARM, (0.3, P2), (1.5, [0.0] * 3 + [-1.0] + [0.0] * 3), start_time=0.5))
    assert arm.desired(1.0).positions == pytest.approx(here)  # no jump to the dropped point
    assert arm.desired(1.5).positions == pytest.approx(0.5 * (here + np.array([0, 0, 0, -1.0, 0, 0, 0])))
    assert arm.desired(2.0).positions == pytest.approx([0, 0, 0, -1.0, 0, 0, 0])


def test_empty_trajectory_stops_and_holds(sims):
    sim = sims("franka_panda/panda.urdf", {"arm": jtc()}, ["arm"])
    sim.command("arm", trajectory(PANDA_ARM, (2.0, P1)))
    sim.run_until(1.0)
    assert np.abs(sim.velocities(PANDA_ARM)).max() > 0.1
    stopped_at = sim.positions(PANDA_ARM)
    sim.command("arm", trajectory(PANDA_ARM))
    assert sim["arm"].desired(5.0).positions == pytest.approx(stopped_at)
    sim.run_until(1.5)
    assert np.abs(sim.positions(PANDA_ARM) - stopped_at).max() < 0.01


def test_stop_trajectory_duration_comes_to_rest_from_the_measured_velocity(sims):
    sim = sims("franka_panda/panda.urdf", {"arm": jtc(stop_trajectory_duration=0.4)}, ["arm"])
    sim.command("arm", trajectory(PANDA_ARM, (2.0, P1)))
    sim.run_until(1.0)
    velocity = sim.velocities(PANDA_ARM)
    sim.command("arm", trajectory(PANDA_ARM))
    arm = sim["arm"]
    assert arm.desired(1.0).velocities == pytest.approx(velocity)
    # the stop's quintic, the same shape for every joint: 11/16 of the speed left halfway
    assert arm.desired(1.2).velocities == pytest.approx(11 / 16 * velocity)
    assert np.abs(arm.desired(1.4).velocities).max() < 1e-9


def test_path_tolerance_aborts_and_holds(sims):
    # 1.5 rad in 0.2 s: 7.5 rad/s against panda_joint1's 2.175 rad/s limit; the joint falls behind
    constraints = {"panda_joint1": {"trajectory": 0.1}}
    sim = sims("franka_panda/panda.urdf", {"arm": jtc(constraints=constraints)}, ["arm"])
    sim.command("arm", trajectory(PANDA_ARM, (0.2, [1.5] + [0.0] * 6)))
    sim.run_until(0.3)
    arm = sim["arm"]
    assert arm.aborted == 1 and arm.goals_reached == arm.goals_missed == 0
    assert "panda_joint1" in arm.events[0] and "constraints/panda_joint1/trajectory 0.1" in arm.events[0]
    message = arm.events[0]
    assert message.startswith("trajectory aborted at t=")
    assert sim.manager.take_events() == [f"arm: {message}"] and not arm.events and arm.take_events() == []
    held = arm.desired(sim.now).positions[0]
    assert held < 1.0 and arm.desired(10.0).positions[0] == held
    sim.run_until(0.8)
    assert sim.positions(["panda_joint1"])[0] == pytest.approx(held, abs=0.05)


def test_goal_tolerance_reached_and_missed(sims):
    sim = sims("franka_panda/panda.urdf", {"arm": jtc(constraints={
        "goal_time": 0.3, **{j: {"goal": 0.005} for j in PANDA_ARM}})}, ["arm"])
    arm = sim["arm"]
    sim.command("arm", trajectory(PANDA_ARM, (1.0, P1, [0.0] * 7)))
    sim.run_until(1.3)
    assert (arm.goals_reached, arm.goals_missed) == (1, 0)
    # an obstacle in the way of the goal: the joint cannot get there, the goal is missed after goal_time
    blocked = sims("franka_panda/panda.urdf", {"arm": jtc(constraints={
        "goal_time": 0.3, "panda_joint1": {"goal": 0.005}})}, ["arm"])
    blocked.client.changeDynamics(blocked.robot.body, blocked.robot.link_index["panda_link1"], mass=1e6)
    blocked.command("arm", trajectory(PANDA_ARM, (0.1, [0.5] + [0.0] * 6, [0.0] * 7)))
    blocked.run_until(0.396)
    assert blocked["arm"].goals_missed == 0  # within goal_time yet
    blocked.run_until(0.5)
    assert blocked["arm"].goals_missed == 1 and "goal missed" in blocked["arm"].events[-1]


def test_joint_order_partial_goals_and_limits(sims):
    sim = sims("franka_panda/panda.urdf", {"arm": jtc(), "partial": jtc(
        joints=PANDA_FINGERS, allow_partial_joints_goal=True)}, ["arm", "partial"])
    arm = sim["arm"]
    reverse = list(reversed(PANDA_ARM))
    sim.command("arm", trajectory(reverse, (1.0, list(reversed(P1)))))
    assert arm.desired(1.0).positions == pytest.approx(P1)
    with pytest.raises(CommandError, match=r"^arm: joint\(s\) \['panda_joint7'\] missing.*allow_partial"):
        sim.command("arm", trajectory(PANDA_ARM[:6], (1.0, P1[:6])))
    with pytest.raises(CommandError, match=r"^arm: unknown joint\(s\) \['elbow'\]"):
        sim.command("arm", trajectory(PANDA_ARM[:6] + ["elbow"], (1.0, P1)))
    with pytest.raises(CommandError, match="point 1: position 0.5 of joint 'panda_joint4' is outside"):
        sim.command("arm", trajectory(PANDA_ARM, (1.0, P1), (2.0, P1[:3] + [0.5] + P1[4:])))
    with pytest.raises(CommandError, match="^arm: point 0: positions of joint 'panda_joint2' is nan"):
        sim.command("arm", trajectory(PANDA_ARM, (1.0, [0.1, math.nan] + P1[2:])))
    with pytest.raises(CommandError, match="^arm: point 0: positions has 6 values for 7 joints"):
        sim.command("arm", trajectory(PANDA_ARM, (1.0, P1[:6])))
    assert arm.desired(1.0).positions == pytest.approx(P1) and arm.commands_rejected == 5
    sim.command("partial", trajectory(["panda_finger_joint2"], (0.5, [0.03])))
    assert sim["partial"].desired(1.0).positions == pytest.approx([0.0, 0.03])
    sim.run_until(1.0)
    assert sim.positions(PANDA_FINGERS) == pytest.approx([0.0, 0.03], abs=1e-3)


def test_trajectory_state_publishes_at_its_rate(sims):
    sim = sims("franka_panda/panda.urdf", {"arm": jtc(state_publish_rate=10)}, ["arm"])
    count = 0
    for _ in range(50):
        sim.step(5)
        count += len(sim.manager.outputs(sim.now))
    assert count == 10


# ----------------------------------------------------------------------------------------- diff drive
def husky(sims, **extra):
    overrides = extra.pop("urdf_overrides", None)  # the robot's, not the controller's
    parameters = {"base": {"type": "diff_drive_controller/DiffDriveController", **HUSKY_WHEELS, **extra}}
    if overrides:
        parameters["urdf_overrides"] = overrides
    sim = sims("husky/husky.urdf", parameters, ["base"], fixed_base=False, plane=True, position=(0, 0, 0.02))
    sim.run_until(0.3)  # settle on the ground
    return sim


def base_pose(sim):
    position, orientation = sim.robot.link_pose("base_link")
    return np.array([position[0], position[1], sim.client.getEulerFromQuaternion(orientation)[2]])


def twist(linear=0.0, angular=0.0):
    return TwistCommand((linear, 0.0, 0.0), (0.0, 0.0, angular))


def odometry_pose(controller):
    return np.array([controller.odometry.x, controller.odometry.y, controller.odometry.heading])


def test_diff_drive_geometry_from_the_urdf_and_odometry_on_a_straight_drive(sims):
    sim = husky(sims, cmd_vel_timeout=5.0, pose_covariance_diagonal=[0.001, 0.002, 1e6, 1e6, 1e6, 1000.0])
    base = sim["base"]
    assert base.interface == "velocity" and sim.robot.owner("rear_left_wheel") == "base"
    assert base.wheel_radius == pytest.approx(0.17775)  # husky.urdf's wheel cylinder
    assert base.wheel_separation == pytest.approx(2 * 0.2854)  # its wheel joints at y = +-0.2854
    truth0, odometry0 = base_pose(sim), odometry_pose(base)
    sim.command("base", twist(0.5), topic="cmd_vel")
    sim.run_until(2.3)
    moved, estimated = base_pose(sim) - truth0, odometry_pose(base) - odometry0
    # Measured: 0.9915 m driven, 0.9979 m by the wheels (the tyre sinks into the soft contact); 0.02 m allowed
    assert 0.9 < moved[0] < 1.05 and abs(moved[1]) < 0.01 and abs(moved[2]) < 0.01
    assert np.abs(estimated - moved).max() < 0.02
    assert base.odometry.linear == pytest.approx(0.5, abs=0.01) and abs(base.odometry.angular) < 0.01
    sim.step(4)
    published = sim.manager.outputs(sim.now)
    odometry = next(m for m in published if isinstance(m, Odometry))
    tf = next(m for m in published if isinstance(m, Transform))
    assert odometry.topic == "base/odom" and (odometry.frame_id, odometry.child_frame_id) == ("odom", "base_link")
    assert odometry.position[0] == pytest.approx(base.odometry.x) and odometry.linear[0] == base.odometry.linear
    assert odometry.pose_covariance[0] == 0.001 and odometry.pose_covariance[7] == 0.002
    assert odometry.pose_covariance[35] == 1000.0 and odometry.twist_covariance == [0.0] * 36
    assert (tf.topic, tf.frame_id, tf.child_frame_id) == ("tf", "odom", "base_link")
    assert tf.position == odometry.position and tf.orientation == odometry.orientation


def test_diff_drive_cmd_vel_timeout_stops(sims):
    sim = husky(sims, cmd_vel_timeout=0.25, enable_odom_tf=False)
    sim.command("base", twist(0.5), topic="cmd_vel")
    sim.run_until(0.5)
    assert sim["base"].limited_command == (0.5, 0.0)
    sim.run_until(0.6)
    assert sim["base"].limited_command == (0.0, 0.0)
    sim.run_until(1.2)
    assert np.linalg.norm(sim.robot.link_velocity("base_link")[0]) < 0.02
    sim.step(5)
    assert [type(m) for m in sim.manager.outputs(sim.now)] == [Odometry]  # no tf


def test_diff_drive_velocity_and_acceleration_limits(sims):
    # bullet's own friction cannot turn a skid-steer robot (sim/husky.py): the contact friction drives it
    sim = husky(sims, cmd_vel_timeout=10.0, linear={"x": {
        "has_velocity_limits": True, "max_velocity": 0.3, "has_acceleration_limits": True,
        "max_acceleration": 0.5}}, angular={"z": {"has_velocity_limits": True, "max_velocity": 0.4,
                                                  "min_velocity": -0.2}},
        bullet={"contact_friction": {"mu": 1.0}})
    base = sim["base"]
    start = sim.now
    sim.command("base", twist(1.0, -1.0), topic="cmd_vel")
    sim.step(50)  # 0.2 s: 0.5 m/s^2 allows 0.1 m/s
    assert base.limited_command == pytest.approx((0.1, -0.2))
    sim.run_until(start + 2.0)
    assert base.limited_command == pytest.approx((0.3, -0.2))
    forward = sim.robot.link_velocity("base_link")[0]
    assert math.hypot(forward[0], forward[1]) == pytest.approx(0.3, abs=0.03)
    sim.command("base", twist(-1.0, 1.0), topic="cmd_vel")
    sim.step(1)
    assert base.limited_command == pytest.approx((0.3 - 0.5 * 0.004, 0.4))


def test_diff_drive_open_loop_odometry_and_bad_twists(sims):
    sim = husky(sims, open_loop=True, cmd_vel_timeout=10.0)
    base = sim["base"]
    sim.command("base", twist(0.4), topic="cmd_vel")
    sim.run_until(1.3)
    assert base.odometry.x == pytest.approx(0.4, abs=0.005)  # the commands, integrated (one step late)
    for bad in (twist(math.nan), twist(0.0, math.inf)):
        with pytest.raises(CommandError, match="^base: .*NaN or inf"):
            sim.command("base", bad, topic="cmd_vel")
    assert base.limited_command == (0.4, 0.0) and base.commands_rejected == 2


def test_diff_drive_contact_friction_turns_a_skid_steer_robot(sims):
    # Bullet's own friction lets the Husky turn at a third of the command (husky.py's docstring); with the
    # calibrated contact model and its multipliers, on the Husky they were calibrated for (the URDF's
    # corrections), it turns within 10 % (measured: 1.98 rad for 2.0).
    with open(os.path.join(CONFIG, "robots", "husky_urdf_overrides.yaml")) as f:
        overrides = yaml.safe_load(f)["urdf_overrides"]
    calibrated = {"wheel_separation_multiplier": 1.808, "wheel_radius_multiplier": 0.9888, "cmd_vel_timeout": 10.0,
                  "urdf_overrides": overrides}
    turned = {}
    for model in ("bullet", "contact"):
        extra = {"bullet": {"contact_friction": {"mu": 1.0, "slip_velocity": 0.05}}} if model == "contact" else {}
        sim = husky(sims, **calibrated, **extra)
        start = base_pose(sim)[2]
        sim.command("base", twist(0.0, 1.0), topic="cmd_vel")
        sim.step(500)  # 2 s
        turned[model] = base_pose(sim)[2] - start
    assert turned["contact"] == pytest.approx(2.0, rel=0.1)
    assert turned["bullet"] < 1.0
    friction = sim["base"].friction
    assert isinstance(friction, WheelContactFriction) and len(friction.wheel_links) == 4
    assert sim.client.getDynamicsInfo(sim.robot.body, friction.wheel_links[0])[1] == 0.0  # bullet's is off
    sim.manager.stop()
    assert sim.client.getDynamicsInfo(sim.robot.body, friction.wheel_links[0])[1] == 1.0  # and back
    world = HuskyWorld()  # the Husky world uses the same code
    assert isinstance(world._wheel_friction, WheelContactFriction)
    world.close()


# ------------------------------------------------------------------------------------ configuration errors
def build(urdf, parameters, spawn, namespace=None):
    client = BulletClient(pybullet.DIRECT)
    try:
        robot = Robot.load(client, load_description(urdf), "robot1", fixed_base=True)
        return ControllerManager(robot, parameters, spawn, namespace), robot
    finally:
        client.disconnect()


def build_error(parameters, spawn, urdf="franka_panda/panda.urdf"):
    with pytest.raises(ControllerError) as info:
        build(urdf, parameters, spawn)
    return str(info.value)


def test_configuration_errors_name_the_controller_and_the_key():
    known = CONTROLLER_TYPES.keys()
    assert {"joint_state_controller/JointStateController", "diff_drive_controller/DiffDriveController",
            "effort_controllers/JointTrajectoryController", "effort_controllers/JointPositionController",
            "position_controllers/JointGroupPositionController"} <= known
    message = build_error({"arm": {"joints": PANDA_ARM}}, ["arm"])
    assert message == "arm: type: missing"
    message = build_error({"arm": {"type": "foo_controllers/Bar", "joints": PANDA_ARM}}, ["arm"])
    assert message.startswith("arm: type: unknown controller type 'foo_controllers/Bar' (known: ")
    assert "position_controllers/JointTrajectoryController" in message
    message = build_error({}, ["arm"])
    assert message == ("controller 'arm': no parameters under /robot1/arm (load the controller YAML into the "
                       "robot's namespace)")
    message = build_error({"arm": jtc(joints=PANDA_ARM[:6] + ["elbow"])}, ["arm"])
    assert message.startswith("arm: joints: joint 'elbow' is not a movable joint of the robot's URDF")
    gains = {j: {"p": 10.0} for j in PANDA_ARM if j != "panda_joint3"}
    assert build_error({"arm": jtc("effort", gains=gains)}, ["arm"]) == "arm: gains/panda_joint3/p: missing"
    assert build_error({"hand": {"type": "effort_controllers/JointPositionController", "joint": "panda_joint7"}},
                       ["hand"]) == "hand: pid/p: missing"
    message = build_error({"arm": jtc(), "gripper": {"type": "position_controllers/JointGroupPositionController",
                                                     "joints": ["panda_joint7", "panda_finger_joint1"]}},
                          ["arm", "gripper"])
    assert message == "gripper: joint 'panda_joint7' is already claimed by 'arm'"
    assert build_error({"jsc": {"type": "joint_state_controller/JointStateController"}}, ["jsc"]) == \
        "jsc: publish_rate: missing"
    assert build_error({"arm": jtc(constraints={"panda_joint1": {"goal": -1}})}, ["arm"]) == \
        "arm: constraints/panda_joint1/goal: must be >= 0, got -1.0"
    message = build_error({"base": {"type": "diff_drive_controller/DiffDriveController",
                                    "left_wheel": "panda_finger_joint1", "right_wheel": "panda_finger_joint2",
                                    "wheel_separation": 0.5}},
                          ["base"])
    assert message.startswith("base: wheel_radius: missing, and wheel link 'panda_leftfinger'")
    message = build_error({"base": {"type": "diff_drive_controller/DiffDriveController", **HUSKY_WHEELS,
                                    "right_wheel": "front_right_wheel"}}, ["base"], urdf="husky/husky.urdf")
    assert message.startswith("base: right_wheel: 1 wheel(s) for 2 on the left")
    message = build_error({"base": {"type": "diff_drive_controller/DiffDriveController", **HUSKY_WHEELS,
                                    "linear": {"x": {"has_velocity_limits": True}}}}, ["base"],
                          urdf="husky/husky.urdf")
    assert message == "base: linear/x/max_velocity: missing"


def test_a_failed_claim_frees_the_joints_and_a_good_one_runs_in_order():
    client = BulletClient(pybullet.DIRECT)
    robot = Robot.load(client, load_description("franka_panda/panda.urdf"), "robot1", fixed_base=True)
    parameters = {"arm": jtc(), "hand": {"type": "position_controllers/JointPositionController",
                                         "joint": "panda_joint1"},
                  "jsc": {"type": "joint_state_controller/JointStateController", "publish_rate": 50}}
    with pytest.raises(ControllerError, match="hand: joint 'panda_joint1' is already claimed by 'arm'"):
        ControllerManager(robot, parameters, ["arm", "hand"])
    assert robot.owner("panda_joint1") == ""
    manager = ControllerManager(robot, parameters, ["jsc", "arm"])
    assert manager.subscriptions() == [("arm", "command", "joint_trajectory")]
    with pytest.raises(CommandError, match="^arm: not running"):
        manager.command("arm", "command", trajectory(PANDA_ARM, (1.0, P1)), 0.0)
    with pytest.raises(CommandError, match="no controller 'gripper'"):
        manager.command("gripper", "command", [0.0], 0.0)
    manager.start(0.0)
    manager.command("arm", "command", trajectory(PANDA_ARM, (1.0, P1)), 0.0)
    manager.stop()
    assert robot.owner("panda_joint1") == "" and not manager.running
    client.disconnect()


def _linkage(mimic='<mimic joint="j1" multiplier="-2.0" offset="0.1"/>'):
    """Two hinged arms; j2 mimics j1 (a linkage, a gripper's second finger)."""
    inertial = ('<inertial><mass value="0.5"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" '
                'izz="0.01"/></inertial>')
    return f"""<robot name="linkage">
      <link name="base">{inertial}</link><link name="arm1">{inertial}</link><link name="arm2">{inertial}</link>
      <joint name="j1" type="revolute"><parent link="base"/><child link="arm1"/><axis xyz="0 0 1"/>
        <limit lower="-2" upper="2" effort="50" velocity="5"/></joint>
      <joint name="j2" type="revolute"><parent link="base"/><child link="arm2"/><origin xyz="0.3 0 0"/>
        <axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="50" velocity="5"/>{mimic}</joint>
    </robot>"""


def test_a_mimic_joint_follows_its_master_unless_a_controller_claims_it():
    drive = {"type": "position_controllers/JointPositionController", "joint": "j1"}
    sim = Sim(_linkage(), {"drive": drive}, ["drive"])
    try:
        sim.command("drive", 0.3)
        sim.step(300)
        q1, q2 = sim.positions(["j1", "j2"])
        assert q1 == pytest.approx(0.3, abs=1e-3)
        assert q2 == pytest.approx(-2.0 * q1 + 0.1, abs=1e-3)
    finally:
        sim.close()
    # claimed, it is its controller's: the user who commands both fingers keeps that
    both = {"type": "position_controllers/JointGroupPositionController", "joints": ["j1", "j2"]}
    sim = Sim(_linkage(), {"both": both}, ["both"])
    try:
        sim.command("both", [0.3, 0.2])
        sim.step(300)
        np.testing.assert_allclose(sim.positions(["j1", "j2"]), [0.3, 0.2], atol=1e-3)
    finally:
        sim.close()


@pytest.mark.parametrize("mimic, match", [
    ('<mimic joint="j9"/>', "joint 'j2' mimics 'j9': no such joint"),
    ('<mimic/>', "joint 'j2': <mimic> needs a joint attribute"),
    ('<mimic joint="j1" multiplier="two"/>', "multiplier='two' is not a number"),
])
def test_a_bad_mimic_names_the_joint(mimic, match):
    from tf_node.sim.description import DescriptionError

    with pytest.raises(DescriptionError, match=match):
        load_description(_linkage(mimic))
