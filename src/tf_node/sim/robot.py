"""A robot from a description inside a pybullet world: joints by name, their interfaces, their state. ROS-free.

This is what gazebo_ros_control's ``DefaultRobotHWSim`` is to Gazebo: the joints of the URDF with a
position, velocity or effort command interface each, read and written once per physics step.

    robot = Robot.load(client, description, "robot1", position=(0, 0, 0), fixed_base=True)
    robot.claim("panda_joint1", "effort", owner="arm_controller")
    robot.set_command("panda_joint1", 2.0)          # N m, clamped to the URDF's effort limit
    robot.apply_commands()                          # once before each physics step
    q, qd, effort = robot.joint_state("panda_joint1")

Joints no controller claims are passive: pybullet's default velocity motor, which would hold them like a brake,
is switched off, so they swing under gravity with the URDF's damping and friction, as in Gazebo. Limits come
from the URDF: positions by bullet's joint limits, efforts clamped here, velocities as the motor's bound.
"""
from __future__ import annotations

import math
import os
import tempfile
from dataclasses import dataclass
from typing import Dict, List, Optional, Sequence, Tuple

import pybullet

from .description import JointSpec, RobotDescription

INTERFACES = ("position", "velocity", "effort")
"""ros_control's joint command interfaces (hardware_interface::{Position,Velocity,Effort}JointInterface)."""


class RobotError(ValueError):
    """A request about a robot's joints that cannot be met (unknown joint, joint claimed twice)."""


@dataclass
class PositionGains:
    """Gains of bullet's position motor (a stiff PD at the velocity level) for the position interface."""

    position_gain: float = 0.3
    """pybullet POSITION_CONTROL ``positionGain`` (Kp of its velocity-level constraint)."""
    velocity_gain: float = 1.0
    """pybullet POSITION_CONTROL ``velocityGain`` (Kd)."""


@dataclass
class _Joint:
    spec: JointSpec
    index: int
    interface: Optional[str] = None
    owner: str = ""
    command: float = 0.0
    command_velocity: float = 0.0
    """Position interface: the desired velocity that goes with the position (a trajectory's feed-forward)."""
    applied_effort: float = 0.0
    applied_position: float = 0.0
    """Position interface: the target sent to bullet last (the saturation's reference)."""


class Robot:
    """One robot body: its joints' interfaces and state, and its links' poses."""

    def __init__(self, client, body: int, description: RobotDescription, name: str,
                 gains: Optional[PositionGains] = None):
        self.client = client
        self.body = body
        self.description = description
        self.name = name
        self.gains = gains or PositionGains()
        infos = [client.getJointInfo(body, j) for j in range(client.getNumJoints(body))]
        self.link_index: Dict[str, int] = {description.root_link: -1}
        """Link name -> pybullet link index (-1: the base, the URDF's root link)."""
        self._joints: Dict[str, _Joint] = {}
        for info in infos:
            joint_name, link_name = info[1].decode(), info[12].decode()
            self.link_index[link_name] = info[0]
            spec = description.joints.get(joint_name)
            if spec is not None and spec.movable:
                self._joints[joint_name] = _Joint(spec, info[0])
        self.joint_names: List[str] = [n for n in description.movable_joints if n in self._joints]
        """The movable joints in URDF order (what joint_states lists)."""
        self._cid = client._client  # pybullet's own functions with the client id: no BulletClient wrapper per call
        self._groups = None
        self.reset_dynamics()

    @classmethod
    def load(cls, client, description: RobotDescription, name: str, position: Sequence[float] = (0, 0, 0),
             orientation: Sequence[float] = (0, 0, 0, 1), fixed_base: bool = False,
             gains: Optional[PositionGains] = None, folder: Optional[str] = None) -> "Robot":
        """Load ``description`` into ``client`` (a BulletClient) at a base pose; ``folder`` holds the URDF file
        pybullet reads (a temporary one when None)."""
        from .world import quiet_pybullet_output, WorldError  # world imports nothing of this module
        own_folder = None
        if folder is None:
            own_folder = tempfile.mkdtemp(prefix="bullet_robot_")
            folder = own_folder
        path = os.path.join(folder, f"{name.strip('/').replace('/', '_') or 'robot'}.urdf")
        with open(path, "w", encoding="utf-8") as f:
            f.write(description.urdf)
        try:
            with quiet_pybullet_output():
                body = client.loadURDF(path, list(position), list(orientation), useFixedBase=bool(fixed_base),
                                       flags=pybullet.URDF_USE_INERTIA_FROM_FILE | pybullet.URDF_MAINTAIN_LINK_ORDER)
        except pybullet.error as exc:
            raise WorldError(f"robot {name!r}: pybullet cannot load {description.source}: {exc}") from None
        finally:
            if own_folder is not None:
                os.unlink(path)
                os.rmdir(own_folder)
        robot = cls(client, body, description, name, gains)
        robot.lighten_frame_links()
        return robot

    FRAME_LINK_MASS = 0.01
    """kg of a link without ``<inertial>`` (and 1e-5 kg m^2 about each axis): a frame, which Gazebo lumps into
    its parent. pybullet gives such a link 1 kg and a unit inertia: six of them made pybullet_data's Husky 6 kg
    heavier, with inertia high above its chassis."""

    def lighten_frame_links(self) -> None:
        """Give the description's frame-only links :attr:`FRAME_LINK_MASS` (called by :meth:`load`)."""
        for link in self.description.frame_links:
            index = self.link_index.get(link)
            if index is not None:
                self.client.changeDynamics(self.body, index, mass=self.FRAME_LINK_MASS,
                                           localInertiaDiagonal=[1e-5] * 3)

    # ------------------------------------------------------------------------------------------ joints
    def joint(self, name: str) -> JointSpec:
        """The URDF facts of a movable joint; RobotError naming it if the robot has no such joint."""
        return self._joint(name).spec

    def has_joint(self, name: str) -> bool:
        return name in self._joints

    def _joint(self, name: str) -> _Joint:
        try:
            return self._joints[name]
        except KeyError:
            raise RobotError(f"robot {self.name!r} has no movable joint {name!r} "
                             f"(joints: {', '.join(self.joint_names) or 'none'})") from None

    def claim(self, name: str, interface: str, owner: str) -> None:
        """Give ``owner`` (a controller's name) the ``interface`` of joint ``name``. A joint has one owner, as a
        ros_control resource has one claiming controller; a second claim is an error naming both."""
        if interface not in INTERFACES:
            raise RobotError(f"{owner}: unknown interface {interface!r} (one of {INTERFACES})")
        joint = self._joint(name)
        if joint.owner and joint.owner != owner:
            raise RobotError(f"{owner}: joint {name!r} is already claimed by {joint.owner!r}")
        joint.interface, joint.owner = interface, owner
        self._groups = None
        if interface == "position":  # hold where it is until the controller says otherwise
            joint.command = joint.applied_position = self.joint_state(name)[0]
        else:
            joint.command = 0.0
            if interface == "effort":
                self._set_friction(joint)
        joint.command_velocity = 0.0

    def release(self, owner: str) -> None:
        """Free every joint ``owner`` claimed (a controller stopped); they become passive."""
        for joint in self._joints.values():
            if joint.owner == owner:
                joint.interface, joint.owner, joint.command = None, "", 0.0
                self._groups = None
                self._set_friction(joint)

    def owner(self, name: str) -> str:
        """The controller that claimed joint ``name`` ('' when none)."""
        return self._joint(name).owner

    def set_command(self, name: str, value: float, velocity: float = 0.0) -> None:
        """The command of joint ``name`` on its claimed interface (rad or m, rad/s or m/s, N m or N); for the
        position interface ``velocity`` is the desired velocity at that position."""
        joint = self._joint(name)
        if not math.isfinite(value) or not math.isfinite(velocity):
            raise RobotError(f"joint {name!r}: command {value} is not finite")
        joint.command, joint.command_velocity = float(value), float(velocity)

    def set_commands(self, names: Sequence[str], values: Sequence[float],
                     velocities: Optional[Sequence[float]] = None) -> None:
        """``set_command`` for several joints at once (a trajectory controller's every step)."""
        for k, name in enumerate(names):
            joint = self._joints.get(name) or self._joint(name)
            value = float(values[k])
            velocity = float(velocities[k]) if velocities is not None else 0.0
            if value != value or velocity != velocity or abs(value) == math.inf or abs(velocity) == math.inf:
                raise RobotError(f"joint {name!r}: command {value} is not finite")
            joint.command, joint.command_velocity = value, velocity

    def apply_commands(self, dt: Optional[float] = None) -> None:
        """Send every joint's command to bullet for the next physics step (call once before each step): one
        array call per interface. Position commands are saturated as ros_control's PositionJointSaturationHandle
        does in Gazebo's DefaultRobotHWSim: into the URDF's limits and, given the step ``dt``, at most
        ``velocity * dt`` from the previous command; velocities to the velocity limit, efforts to the effort
        limit."""
        groups = self._groups if self._groups is not None else self._build_groups()
        cid = self._cid
        position, velocity, effort = groups
        if self._mimic_indices:
            self._follow_masters(cid)
        if position:
            targets, speeds = [], []
            for joint, (low, high, speed) in zip(position, self._position_limits):
                target = min(max(joint.command, low), high)
                if dt is not None and speed != math.inf:
                    step = speed * dt
                    target = min(max(target, joint.applied_position - step), joint.applied_position + step)
                joint.applied_position = target
                targets.append(target)
                speeds.append(joint.command_velocity)
            pybullet.setJointMotorControlArray(self.body, self._position_indices, pybullet.POSITION_CONTROL,
                                               targetPositions=targets, targetVelocities=speeds,
                                               positionGains=self._position_gains, velocityGains=self._velocity_gains,
                                               forces=self._position_forces, physicsClientId=cid)
        if velocity:
            targets = [min(max(j.command, -j.spec.velocity), j.spec.velocity) for j in velocity]
            pybullet.setJointMotorControlArray(self.body, self._velocity_indices, pybullet.VELOCITY_CONTROL,
                                               targetVelocities=targets, forces=self._velocity_forces,
                                               physicsClientId=cid)
        if effort:
            for joint in effort:
                joint.applied_effort = min(max(joint.command, -joint.spec.effort), joint.spec.effort)
            pybullet.setJointMotorControlArray(self.body, self._effort_indices, pybullet.TORQUE_CONTROL,
                                               forces=[j.applied_effort for j in effort], physicsClientId=cid)

    def _follow_masters(self, cid: int) -> None:
        """Mimic joints no controller claims hold ``multiplier * master + offset`` of their masters' measured
        positions (URDF ``<mimic>``: a gripper's second finger, a linkage), with their own effort limits."""
        masters = pybullet.getJointStates(self.body, self._mimic_master_indices, physicsClientId=cid)
        targets = [k * state[0] + offset for (k, offset), state in zip(self._mimic_terms, masters)]
        pybullet.setJointMotorControlArray(self.body, self._mimic_indices, pybullet.POSITION_CONTROL,
                                           targetPositions=targets, positionGains=self._mimic_gains[0],
                                           velocityGains=self._mimic_gains[1], forces=self._mimic_forces,
                                           physicsClientId=cid)

    def _build_groups(self):
        """The joints of each interface, and their constant arrays (rebuilt after a claim or a release)."""
        joints = list(self._joints.values())
        # a claimed mimic joint is its controller's (a user who commands both fingers keeps that)
        mimic = [j for j in joints if j.spec.mimic and j.interface is None and j.spec.mimic in self._joints]
        self._mimic_indices = [j.index for j in mimic]
        self._mimic_master_indices = [self._joints[j.spec.mimic].index for j in mimic]
        self._mimic_terms = [(j.spec.mimic_multiplier, j.spec.mimic_offset) for j in mimic]
        self._mimic_gains = ([self.gains.position_gain] * len(mimic), [self.gains.velocity_gain] * len(mimic))
        self._mimic_forces = [_finite_force(j.spec.effort) for j in mimic]
        position = [j for j in joints if j.interface == "position"]
        velocity = [j for j in joints if j.interface == "velocity"]
        effort = [j for j in joints if j.interface == "effort"]
        self._position_indices = [j.index for j in position]
        # (lower, upper, velocity limit) per position joint: an unbounded joint's range is infinite
        self._position_limits = [(j.spec.lower, j.spec.upper, j.spec.velocity) if j.spec.bounded
                                 else (-math.inf, math.inf, j.spec.velocity) for j in position]
        self._position_gains = [self.gains.position_gain] * len(position)
        self._velocity_gains = [self.gains.velocity_gain] * len(position)
        self._position_forces = [_finite_force(j.spec.effort) for j in position]
        self._velocity_indices = [j.index for j in velocity]
        self._velocity_forces = [_finite_force(j.spec.effort) for j in velocity]
        self._effort_indices = [j.index for j in effort]
        self._groups = (position, velocity, effort)
        return self._groups

    def _set_friction(self, joint: _Joint) -> None:
        """Coulomb friction of a passive or effort-driven joint: bullet's velocity motor holding zero speed with
        at most the URDF's friction. It persists, and a TORQUE_CONTROL command adds to it (bullet keeps joint
        torques and motors apart); the motors of position and velocity joints stand in for it there."""
        self.client.setJointMotorControl2(self.body, joint.index, pybullet.VELOCITY_CONTROL, targetVelocity=0.0,
                                          force=joint.spec.friction)

    def reset_dynamics(self) -> None:
        """After (re)loading: passive joints free (no default motor), the URDF's damping on every joint."""
        c = self.client
        for joint in self._joints.values():
            c.changeDynamics(self.body, joint.index, jointDamping=joint.spec.damping)
            joint.interface, joint.owner, joint.command, joint.command_velocity = None, "", 0.0, 0.0
            joint.applied_effort = 0.0
            self._set_friction(joint)
        self._groups = None

    # ------------------------------------------------------------------------------------------- state
    def joint_state(self, name: str) -> Tuple[float, float, float]:
        """Position, velocity and effort of one joint."""
        joint = self._joint(name)
        q, qd, _, motor = self.client.getJointState(self.body, joint.index)
        return q, qd, self._effort(joint, motor)

    def joint_states(self, names: Optional[Sequence[str]] = None) -> Tuple[List[float], List[float], List[float]]:
        """Positions, velocities and efforts of ``names`` (default: every movable joint), in that order."""
        names = self.joint_names if names is None else list(names)
        joints = [self._joint(n) for n in names]
        states = self.client.getJointStates(self.body, [j.index for j in joints]) if joints else []
        return ([s[0] for s in states], [s[1] for s in states],
                [self._effort(j, s[3]) for j, s in zip(joints, states)])

    @staticmethod
    def _effort(joint: _Joint, motor_torque: float) -> float:
        # bullet reports only its motors' torque; a TORQUE_CONTROL command is what was applied
        return joint.applied_effort if joint.interface == "effort" else motor_torque

    def reset_joints(self, positions: Dict[str, float]) -> None:
        """Teleport joints to positions at rest (set_model_configuration); position commands follow them."""
        for name, value in positions.items():
            joint = self._joint(name)
            if not math.isfinite(value):
                raise RobotError(f"joint {name!r}: position {value} is not finite")
            self.client.resetJointState(self.body, joint.index, float(value), 0.0)
            if joint.interface == "position":
                joint.command = joint.applied_position = float(value)
                joint.command_velocity = 0.0

    def link_pose(self, link: str) -> Tuple[Tuple[float, float, float], Tuple[float, float, float, float]]:
        """World pose (position, quaternion x y z w) of a link's frame (its URDF origin, not its centre of mass)."""
        index = self.link_index.get(link)
        if index is None:
            raise RobotError(f"robot {self.name!r} has no link {link!r} (links: {', '.join(self.link_index)})")
        c = self.client
        if index < 0:
            com_position, com_orientation = c.getBasePositionAndOrientation(self.body)
            local_position, local_orientation = c.getDynamicsInfo(self.body, -1)[3:5]
            inv_position, inv_orientation = c.invertTransform(local_position, local_orientation)
            position, orientation = c.multiplyTransforms(com_position, com_orientation, inv_position,
                                                         inv_orientation)
            return tuple(position), tuple(orientation)
        state = c.getLinkState(self.body, index, computeForwardKinematics=True)
        return tuple(state[4]), tuple(state[5])

    def link_velocity(self, link: str) -> Tuple[Tuple[float, float, float], Tuple[float, float, float]]:
        """World linear and angular velocity of a link (of its centre of mass)."""
        index = self.link_index.get(link)
        if index is None:
            raise RobotError(f"robot {self.name!r} has no link {link!r}")
        if index < 0:
            linear, angular = self.client.getBaseVelocity(self.body)
            return tuple(linear), tuple(angular)
        state = self.client.getLinkState(self.body, index, computeLinkVelocity=1)
        return tuple(state[6]), tuple(state[7])


def _finite_force(effort: float) -> float:
    # A URDF without an effort limit: a motor strong enough for any robot a user brings, not bullet's default
    return effort if math.isfinite(effort) else 1e6
