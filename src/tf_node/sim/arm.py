"""An arm of the generic world driven without ROS: joint trajectories to its trajectory controller in, joint
states, link poses and the world's cameras out, and kinematics from its URDF.

    world = RobotWorld(RobotWorldConfig(scene=load_world_file("config/worlds/ur10_table.yaml"), mode="lockstep"))
    arm = ArmRobot.from_files(world, "ur10", "src/tf_node/sim/urdf/ur10.urdf", ["config/robots/ur10_controllers.yaml"],
                              tip="ee_link", joint_positions={"shoulder_lift_joint": -1.5708, ...})
    q = arm.inverse_kinematics([0.7, 0.2, 0.5])            # radians, the controller's joint order
    arm.move_to(q, 2.0)                                    # a one-point trajectory, as a TF publishes one
    arm.step(600)                                          # 2.4 s at 4 ms
    arm.link_position(), arm.forward_kinematics(q)[0]      # measured against the URDF's chain
    rgb, depth = arm.camera_rgbd("camera")                 # one render of a camera of the world file

What ROS-free code (a gymnasium env, a data set recorder, an evaluation) needs of any robot with a
``JointTrajectoryController``, with the names of its configuration: nothing here knows a particular arm. The
commands go through the controller exactly as its ``command`` topic would give them (ros_control's replace
and start-time rules, the URDF's limits), so what such code measures is what a TF over ROS gets.
"""
from __future__ import annotations

from typing import Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np
import pybullet
import yaml

from .controllers.trajectory import JointTrajectoryController
from .description import load_description
from .kinematics import KinematicChain
from .robot_world import RobotWorld
from .scene import RobotSpec
from .sensors.camera import CameraSensor, quaternion_from_matrix
from .trajectory import TrajectoryCommand, TrajectoryPoint
from .world import WorldError, check_finite


class ArmRobot:
    """Robot ``model`` of ``world`` under its trajectory controller ``controller`` (the only one, when empty);
    ``tip`` is the link whose position :meth:`link_position`, the kinematics and the IK are about."""

    def __init__(self, world: RobotWorld, model: str, tip: str, controller: str = ""):
        self.world = world
        self.model = model
        self.controller = world.controller_of(model, JointTrajectoryController, "trajectory controller", controller)
        entry = world.robots[model]
        self.joint_names: List[str] = list(entry.controllers.controllers[self.controller].joints)
        """The controller's joints: the order of every joint vector here."""
        robot = entry.robot
        self.tip = tip
        self.chain = KinematicChain(entry.description, entry.description.root_link, tip)
        if self.chain.joints != self.joint_names:
            raise WorldError(f"robot {model!r}: the chain {entry.description.root_link} -> {tip} moves "
                             f"{self.chain.joints}, not the controller {self.controller!r}'s {self.joint_names}")
        specs = [robot.joint(n) for n in self.joint_names]
        self.lower_limits = np.array([s.lower if s.bounded else -np.inf for s in specs])
        self.upper_limits = np.array([s.upper if s.bounded else np.inf for s in specs])
        self.home = np.array([entry.spec.joint_positions.get(n, 0.0) for n in self.joint_names])
        """The joints' positions at spawn (spawn_model's ``-J``): where a reset puts them, the IK's default seed."""
        c = world.client
        infos = [c.getJointInfo(robot.body, i) for i in range(c.getNumJoints(robot.body))]
        self._ik_joints = [info[1].decode() for info in infos if info[2] != pybullet.JOINT_FIXED]
        """Every movable joint of the body in bullet's order, the order of calculateInverseKinematics' arrays
        (the URDF's, so a reset's reload keeps it)."""

    @classmethod
    def from_files(cls, world: RobotWorld, model: str, urdf: str, parameter_files: Sequence[str], tip: str,
                   joint_positions: Optional[Mapping[str, float]] = None, position: Sequence[float] = (0, 0, 0),
                   fixed_base: bool = True, spawn: Sequence[str] = ()) -> "ArmRobot":
        """Add the robot from its description and YAML files (loaded into its namespace in order, as
        ``rosparam load`` does) and start every controller they define unless ``spawn`` names some."""
        parameters: dict = {}
        for path in parameter_files:
            with open(path) as f:
                parameters.update(yaml.safe_load(f) or {})
        controllers = list(spawn) or [k for k, v in parameters.items() if isinstance(v, Mapping) and "type" in v]
        world.add_robot(RobotSpec(f"/{model}", model, spawn=controllers, position=list(position),
                                  fixed_base=fixed_base, joint_positions=dict(joint_positions or {})),
                        load_description(urdf), parameters)
        return cls(world, model, tip)

    # ------------------------------------------------------------------------------------------- world
    @property
    def robot(self):
        return self.world.robots[self.model].robot

    @property
    def _trajectory(self) -> JointTrajectoryController:
        """The controller now: a reset builds the robot's controllers anew, so none is kept across one."""
        return self.world.robots[self.model].controllers.controllers[self.controller]

    @property
    def sim_time(self) -> float:
        return self.world.sim_time

    @property
    def time_step(self) -> float:
        return self.world.config.time_step

    def step(self, steps: int = 1) -> None:
        self.world.step(steps)

    def advance(self) -> None:
        """One control period."""
        self.world.advance()

    def reset(self) -> None:
        """The world's reset_world: the arm back at :attr:`home`, holding."""
        self.world.reset()

    def close(self) -> None:
        self.world.close()

    # ------------------------------------------------------------------------------------------ joints
    def joint_states(self) -> Tuple[List[float], List[float], List[float]]:
        """Measured positions, velocities and efforts of :attr:`joint_names`."""
        return self.robot.joint_states(self.joint_names)

    def joint_positions(self) -> np.ndarray:
        return np.array(self.joint_states()[0])

    def set_joint_positions(self, q: Sequence[float]) -> None:
        """Teleport the joints to ``q`` at rest (set_model_configuration): the controller holds there, a running
        trajectory is void."""
        q = np.asarray(q, dtype=np.float64)
        if q.shape != (len(self.joint_names),):
            raise WorldError(f"joint positions: expected {len(self.joint_names)} values, got {q.shape}")
        check_finite(q, "joint positions")
        self.world.set_model_configuration(self.model, dict(zip(self.joint_names, (float(v) for v in q))))

    def execute_trajectory(self, command: TrajectoryCommand) -> None:
        """The trajectory to the controller, as its ``command`` topic gives it; CommandError naming what is wrong
        leaves the running one as it was."""
        self.world.command(self.model, self.controller, "command", command)

    def move_to(self, q: Sequence[float], duration: float) -> None:
        """A one-point trajectory to ``q`` reached after ``duration`` seconds."""
        self.execute_trajectory(TrajectoryCommand(self.joint_names, [TrajectoryPoint(list(q), time_from_start=duration)]))

    def trajectory_done(self) -> bool:
        """True when the controller's last trajectory has ended."""
        return self.world.sim_time >= self._trajectory.end_time

    # -------------------------------------------------------------------------------------- kinematics
    def base_transform(self) -> np.ndarray:
        """4x4 world pose of the robot's root link."""
        position, orientation = self.robot.link_pose(self.chain_root)
        T = np.eye(4)
        T[:3, :3] = np.array(pybullet.getMatrixFromQuaternion(orientation)).reshape(3, 3)
        T[:3, 3] = position
        return T

    @property
    def chain_root(self) -> str:
        return self.world.robots[self.model].description.root_link

    def forward_kinematics(self, q: Sequence[float]) -> Tuple[np.ndarray, Tuple[float, float, float, float]]:
        """World position and quaternion (x, y, z, w) of the tip for joint positions ``q``, from the URDF's
        chain (robot_state_publisher's computation): the simulation is not touched."""
        T = self.base_transform() @ self.chain.forward(q)
        return T[:3, 3].copy(), quaternion_from_matrix(T[:3, :3])

    def link_position(self, link: str = "") -> np.ndarray:
        """Measured world position of ``link`` (default: the tip)."""
        return np.asarray(self.robot.link_pose(link or self.tip)[0])

    def inverse_kinematics(self, xyz: Sequence[float], q_seed: Optional[Sequence[float]] = None,
                           iterations: int = 30, tolerance: float = 1e-5) -> np.ndarray:
        """Joint positions (within the limits) that put the tip at world position ``xyz``, any orientation.

        pybullet's calculateInverseKinematics (null-space form with the limits, seeded with ``q_seed`` or
        :attr:`home`; it reads the body but moves nothing), then up to ``iterations`` damped least-squares
        steps on the URDF chain. Check the result with forward_kinematics: a target out of reach gives the
        closest pose found."""
        target = np.asarray(xyz, dtype=np.float64)
        check_finite(target, "ik target")
        seed = np.asarray(q_seed if q_seed is not None else self.home, dtype=np.float64)
        q = self._bullet_ik(target, seed)
        low, high = self.lower_limits, self.upper_limits
        base = self.base_transform()
        n = len(self.joint_names)
        for _ in range(iterations):
            position = (base @ self.chain.forward(q))[:3, 3]
            error = target - position
            if np.linalg.norm(error) < tolerance:
                break
            J = np.empty((3, n))
            for i in range(n):
                dq = np.zeros(n)
                dq[i] = 1e-6
                J[:, i] = ((base @ self.chain.forward(q + dq))[:3, 3] - position) / 1e-6
            q = np.clip(q + J.T @ np.linalg.solve(J @ J.T + 1e-4 * np.eye(3), error), low, high)
        return q

    def _bullet_ik(self, target: np.ndarray, seed: np.ndarray) -> np.ndarray:
        """pybullet's IK over every movable joint of the body (its order), the chain's joints picked out."""
        robot = self.robot
        c = self.world.client
        names = self._ik_joints
        by_name: Dict[str, int] = {name: k for k, name in enumerate(names)}
        current = np.array(robot.joint_states(names)[0])
        rest = current.copy()
        lower, upper = np.full(len(names), -2 * np.pi), np.full(len(names), 2 * np.pi)
        for j, name in enumerate(self.joint_names):
            k = by_name[name]
            rest[k] = current[k] = seed[j]
            lower[k] = max(self.lower_limits[j], -1e3)
            upper[k] = min(self.upper_limits[j], 1e3)
        solution = c.calculateInverseKinematics(
            robot.body, robot.link_index[self.tip], list(target), lowerLimits=list(lower), upperLimits=list(upper),
            jointRanges=list(upper - lower), restPoses=list(rest), currentPositions=list(current),
            maxNumIterations=200, residualThreshold=1e-6)
        return np.clip(np.array([solution[by_name[n]] for n in self.joint_names]), self.lower_limits, self.upper_limits)

    # ----------------------------------------------------------------------------------------- cameras
    def camera(self, name: str) -> CameraSensor:
        """The world's camera sensor ``name`` (a world file's or a robot's)."""
        for entry in self.world._sensors:
            if entry.config.get("name") == name and isinstance(entry.sensor, CameraSensor):
                return entry.sensor
        raise WorldError(f"no camera {name!r} in the world (cameras: "
                         f"{[e.config.get('name') for e in self.world._sensors if isinstance(e.sensor, CameraSensor)]})")

    def camera_rgbd(self, name: str) -> Tuple[np.ndarray, np.ndarray]:
        """RGB (H, W, 3) uint8 and depth (H, W) float32 metres along the optical axis of one render of camera
        ``name``, as its topics carry them: no noise drawn, +inf where no ray returns (REP 117)."""
        camera = self.camera(name)
        rgb, z, hit = camera.render()
        depth = camera.optics.linear_depth(z).astype(np.float32)
        depth[~hit] = np.inf
        return rgb, depth


__all__ = ["ArmRobot"]
