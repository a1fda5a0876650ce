"""The UR10 world class that ``ur10_world.launch`` ran before the generic world: ``make sim-bench``'s baseline
only (the studies run :mod:`.thesis_ur10`). ROS-free: the arm (urdf/ur10.urdf, from the UR10 DH parameters) on
the floor at the world origin facing +x, a table, a red target sphere in the workspace cuboid, and a fixed
camera that sees it.

    world = Ur10World(WorldConfig(world="ur10"))
    q = world.inverse_kinematics([0.7, 0.2, 0.5])                # radians, JOINT_NAMES order
    world.execute_trajectory(TrajectoryCommand(JOINT_NAMES, [TrajectoryPoint(q, time_from_start=2.0)]))
    world.step(600)                                               # 2.4 s at the default 4 ms step
    print(world.ee_position(), world.forward_kinematics(q)[0])   # actual vs. goal
    rgb = world.camera_image()                                    # (64, 64, 3) uint8

Workspace cuboid (``ur10.workspace_centre`` / ``workspace_size``): default centre (0.7, 0.0, 0.45) m, size
0.5 x 1.0 x 0.5 m, i.e. x in [0.45, 0.95], y in [-0.5, 0.5], z in [0.2, 0.7] in the world frame (arm base_link at
the origin, shoulder at z = 0.1273). Its farthest corner is 1.22 m from the shoulder, inside the UR10's 1.3 m
reach, and its nearest point is 0.45 m in front of the base axis, clear of the wrist-over-base singularity.
The table top (z = 0.15) is just under it. The default camera looks from (1.95, 0, 1.15) at the cuboid centre
with a 60 degree vertical field of view; every corner of the cuboid lies in the image.
"""
from __future__ import annotations

from typing import List, Optional, Sequence, Tuple

import numpy as np
import pybullet

from .config import CameraConfig, WorldConfig
from .sensors.camera import PinholeOptics, look_at
from .sensors.camera import quaternion_from_matrix as _quaternion_from_matrix
from .thesis_ur10 import JOINT_NAMES, TIP as EE_LINK, dh_forward_kinematics
from .trajectory import JointState, Trajectory, TrajectoryCommand, TrajectoryError, TrajectoryPoint
from .world import World, WorldError, check_finite

class Camera:
    """A fixed camera: pose from eye / target / up, pybullet view and projection matrices, intrinsics, rendering.

    Frames: ``camera_link`` (x along the optical axis, z up) and ``camera_optical_frame`` (z along the optical
    axis, x right, y down, as ROS cameras use); both at ``eye``. The maths (look-at pose, projection, intrinsics,
    render, depth) is the mounted cameras' of sensors/camera.py.
    """

    def __init__(self, config: CameraConfig):
        self.config = config
        try:
            pose = look_at(config.eye, config.target, config.up)
        except ValueError as exc:
            raise WorldError(f"camera: {exc}") from None
        self.pose = pose
        self.position = pose.position
        self.optical_rotation = pose.optical_rotation
        """World rotation of camera_optical_frame (columns: x right, y down, z forward)."""
        self.link_rotation = pose.link_rotation
        """World rotation of camera_link (columns: x forward, y left, z up)."""
        self.view_matrix = pose.view_matrix
        self.optics = PinholeOptics(config.width, config.height, config.fov_deg, config.near, config.far)
        self.projection_matrix = self.optics.projection_matrix
        self.intrinsics = self.optics.intrinsics

    @property
    def optical_orientation(self) -> Tuple[float, float, float, float]:
        """Quaternion (x, y, z, w) of camera_optical_frame in the world."""
        return _quaternion_from_matrix(self.optical_rotation)

    @property
    def link_orientation(self) -> Tuple[float, float, float, float]:
        """Quaternion (x, y, z, w) of camera_link in the world."""
        return _quaternion_from_matrix(self.link_rotation)

    def project(self, points_world: Sequence[Sequence[float]]) -> np.ndarray:
        """Pixel coordinates (u, v) of world points (N, 3) -> (N, 2); NaN for points behind the camera."""
        return self.optics.project(self.pose, points_world)

    def render(self, client) -> np.ndarray:
        """RGB image (height, width, 3) uint8 from a BulletClient, ER_TINY_RENDERER (no GPU or display)."""
        return self.render_rgbd(client)[0]

    def render_rgbd(self, client) -> Tuple[np.ndarray, np.ndarray]:
        """RGB (height, width, 3) uint8 and depth (height, width) float32 metres along the optical axis, of one
        render. Where nothing is hit the depth is ``far``."""
        rgb, z, _ = self.optics.render(client, self.view_matrix)
        return rgb, self.optics.linear_depth(z).astype(np.float32)


class Ur10World(World):
    """A UR10 tracking joint trajectories by position control, a target sphere, a camera; ROS-free."""

    def __init__(self, config: Optional[WorldConfig] = None):
        """``config`` defaults to ``WorldConfig(world="ur10")``."""
        cfg = config or WorldConfig(world="ur10")
        self.camera = Camera(cfg.ur10.camera)
        super().__init__(cfg)

    def _on_reset(self) -> None:
        c = self.client
        u = self.config.ur10
        self.robot = self.body_id(self.config.robot_model)
        infos = [c.getJointInfo(self.robot, j) for j in range(c.getNumJoints(self.robot))]
        joints = {info[1].decode(): info[0] for info in infos}
        self.link_indices = {info[12].decode(): info[0] for info in infos}
        """Link name -> pybullet link index (-1 is base_link)."""
        missing = [n for n in JOINT_NAMES if n not in joints]
        if missing:
            raise WorldError(f"model {self.config.robot_model!r} has no joint(s) {missing}")
        self.joint_indices = [joints[n] for n in JOINT_NAMES]
        self.lower_limits = np.array([infos[j][8] for j in self.joint_indices])
        self.upper_limits = np.array([infos[j][9] for j in self.joint_indices])
        self.ee_index = self.link_indices[EE_LINK]
        home = np.asarray(u.home_positions, dtype=np.float64)
        for j, q in zip(self.joint_indices, home):
            c.resetJointState(self.robot, j, float(q), 0.0)
        self.trajectory: Optional[Trajectory] = None
        self._hold = JointState(home.copy(), np.zeros(6), np.zeros(6))
        self.desired = self._hold
        """Desired joint state sent to the motors at the last physics step."""
        if u.sphere_model in self._bodies:
            position = u.sphere_position if u.sphere_position is not None else self.random_workspace_point()
            self.set_sphere_position(position)

    # ---------------------------------------------------------------------------------------- workspace
    def workspace_bounds(self) -> Tuple[np.ndarray, np.ndarray]:
        """Lower and upper corners of the workspace cuboid (world frame)."""
        centre = np.asarray(self.config.ur10.workspace_centre)
        half = 0.5 * np.asarray(self.config.ur10.workspace_size)
        return centre - half, centre + half

    def random_workspace_point(self) -> np.ndarray:
        """A point drawn uniformly in the workspace cuboid from the world's seeded generator."""
        low, high = self.workspace_bounds()
        return self.rng.uniform(low, high)

    def set_sphere_position(self, xyz: Sequence[float]) -> None:
        """Move the target sphere (WorldError if the world has none or xyz is not finite)."""
        self.set_model_state(self.config.ur10.sphere_model, xyz)

    def sphere_position(self) -> np.ndarray:
        """World position of the target sphere."""
        return np.asarray(self.get_model_state(self.config.ur10.sphere_model).position)

    # -------------------------------------------------------------------------------------------- joints
    def joint_names(self) -> List[str]:
        """The arm's joint names (JOINT_NAMES)."""
        return list(JOINT_NAMES)

    def joint_states(self) -> Tuple[List[float], List[float], List[float]]:
        """Measured positions (rad), velocities (rad/s) and applied torques (N m), JOINT_NAMES order."""
        states = self.client.getJointStates(self.robot, self.joint_indices)
        return [s[0] for s in states], [s[1] for s in states], [s[3] for s in states]

    def joint_positions(self) -> np.ndarray:
        """Measured joint positions (rad), JOINT_NAMES order."""
        return np.array(self.joint_states()[0])

    def set_joint_positions(self, q: Sequence[float]) -> None:
        """Teleport the arm to ``q`` at rest and hold it there (cancels the running trajectory)."""
        q = np.asarray(q, dtype=np.float64)
        if q.shape != (6,):
            raise WorldError(f"joint positions: expected 6 values, got {q.shape}")
        check_finite(q, "joint positions")
        for j, value in zip(self.joint_indices, q):
            self.client.resetJointState(self.robot, j, float(value), 0.0)
        self.trajectory = None
        self._hold = JointState(q.copy(), np.zeros(6), np.zeros(6))
        self.desired = self._hold

    # ------------------------------------------------------------------------------------- trajectories
    def execute_trajectory(self, command: TrajectoryCommand) -> Trajectory:
        """Replace the running trajectory, starting from the current desired state (like ros_control).
        Raises TrajectoryError naming the culprit; the running trajectory then continues unchanged."""
        trajectory = Trajectory.build(command, JOINT_NAMES, self.sim_time, self.desired)
        # A finite but absurd target (1e38 rad) would have the motors chase it at full force forever.
        order = [list(command.joint_names).index(name) for name in JOINT_NAMES]
        for i, point in enumerate(command.points):
            for j, name in enumerate(JOINT_NAMES):
                low, high = self.lower_limits[j], self.upper_limits[j]
                value = float(point.positions[order[j]])
                if low < high and not low - 1e-6 <= value <= high + 1e-6:
                    raise TrajectoryError(f"point {i}: position of joint {name!r} is {value}, outside its limits "
                                          f"[{low:.4f}, {high:.4f}]")
        self.trajectory = trajectory
        return trajectory

    def move_to(self, q: Sequence[float], duration: float) -> Trajectory:
        """Convenience: a one-point trajectory to ``q`` reached after ``duration`` seconds."""
        return self.execute_trajectory(TrajectoryCommand(JOINT_NAMES, [TrajectoryPoint(list(q), time_from_start=duration)]))

    def trajectory_done(self) -> bool:
        """True when no trajectory runs or its last knot time has passed."""
        return self.trajectory is None or self.sim_time >= self.trajectory.end_time

    def _before_physics_step(self) -> None:
        t_next = self.sim_time + self.config.time_step
        self.desired = self.trajectory.sample(t_next) if self.trajectory is not None else self._hold
        u = self.config.ur10
        self.client.setJointMotorControlArray(
            self.robot, self.joint_indices, pybullet.POSITION_CONTROL,
            targetPositions=list(self.desired.positions), targetVelocities=list(self.desired.velocities),
            positionGains=[u.position_gain] * 6, velocityGains=[u.velocity_gain] * 6, forces=list(u.max_forces))

    # -------------------------------------------------------------------------------------- kinematics
    def base_transform(self) -> np.ndarray:
        """4x4 world transform of the arm's base_link."""
        position, orientation = self.base_frame(self.robot)
        T = np.eye(4)
        T[:3, :3] = np.array(self.client.getMatrixFromQuaternion(orientation)).reshape(3, 3)
        T[:3, 3] = position
        return T

    def forward_kinematics(self, q: Sequence[float]) -> Tuple[np.ndarray, Tuple[float, float, float, float]]:
        """World position and quaternion (x, y, z, w) of tool0 (same origin as ee_link) for joint positions q.
        Pure computation from the DH parameters: the simulation is not touched."""
        T = self.base_transform() @ dh_forward_kinematics(q)
        return T[:3, 3].copy(), _quaternion_from_matrix(T[:3, :3])

    def ee_position(self) -> np.ndarray:
        """Measured world position of ee_link."""
        state = self.client.getLinkState(self.robot, self.ee_index, computeForwardKinematics=True)
        return np.asarray(state[4])

    def inverse_kinematics(self, xyz: Sequence[float], q_seed: Optional[Sequence[float]] = None,
                           iterations: int = 30, tolerance: float = 1e-5) -> np.ndarray:
        """Joint positions (within the joint limits) that put ee_link at world position ``xyz``; any orientation.

        pybullet's calculateInverseKinematics (null-space form with the joint limits, seeded with ``q_seed`` or
        the home pose, never touching the simulation state) followed by up to ``iterations`` damped
        least-squares refinements on the DH forward kinematics. Check the result with forward_kinematics:
        targets out of reach give the closest pose found."""
        target = np.asarray(xyz, dtype=np.float64)
        check_finite(target, "ik target")
        seed = np.asarray(q_seed if q_seed is not None else self.config.ur10.home_positions, dtype=np.float64)
        ranges = self.upper_limits - self.lower_limits
        q = np.array(self.client.calculateInverseKinematics(
            self.robot, self.ee_index, list(target), lowerLimits=list(self.lower_limits),
            upperLimits=list(self.upper_limits), jointRanges=list(ranges), restPoses=list(seed),
            currentPositions=list(seed), maxNumIterations=200, residualThreshold=1e-6))[:6]
        base = self.base_transform()
        damping = 1e-4
        for _ in range(iterations):
            position = (base @ dh_forward_kinematics(q))[:3, 3]
            error = target - position
            if np.linalg.norm(error) < tolerance:
                break
            J = np.empty((3, 6))
            for i in range(6):
                dq = np.zeros(6)
                dq[i] = 1e-6
                J[:, i] = ((base @ dh_forward_kinematics(q + dq))[:3, 3] - position) / 1e-6
            step = J.T @ np.linalg.solve(J @ J.T + damping * np.eye(3), error)
            q = np.clip(q + step, self.lower_limits, self.upper_limits)
        return q

    # ------------------------------------------------------------------------------------------- camera
    def camera_image(self) -> np.ndarray:
        """RGB image (height, width, 3) uint8 of the workspace camera."""
        return self.camera.render(self.client)

    def camera_rgbd(self) -> Tuple[np.ndarray, np.ndarray]:
        """RGB image (uint8) and depth image (float32 m along the optical axis) of one render of the camera."""
        return self.camera.render_rgbd(self.client)

    def link_poses(self) -> List[Tuple[str, str, Tuple[float, ...], Tuple[float, ...]]]:
        """(parent link, child link, position, quaternion) of every link relative to its parent (for tf),
        from the measured joint positions."""
        c = self.client
        world_poses = {}
        base_name = c.getBodyInfo(self.robot)[0].decode()
        world_poses[-1] = self.base_frame(self.robot)
        out = []
        for j in range(c.getNumJoints(self.robot)):
            info = c.getJointInfo(self.robot, j)
            state = c.getLinkState(self.robot, j, computeForwardKinematics=True)
            world_poses[j] = (state[4], state[5])
            parent = info[16]
            parent_name = base_name if parent == -1 else c.getJointInfo(self.robot, parent)[12].decode()
            inv_p, inv_q = c.invertTransform(*world_poses[parent])
            rel_p, rel_q = c.multiplyTransforms(inv_p, inv_q, state[4], state[5])
            out.append((parent_name, info[12].decode(), tuple(rel_p), tuple(rel_q)))
        return out
