"""Typed configuration of a bullet world, loaded from a YAML mapping (or a node's private parameters).

ROS-free. ``WorldConfig.from_dict(data)`` checks every key: an unknown key, a missing required key or a value
of the wrong type raises :class:`ConfigError` naming the key by its dotted path (``ur10.camera.width``).
The one seed of a world is ``WorldConfig.seed``.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional

from tf_node.typed_config import ConfigError, from_mapping

WORLD_KINDS = ("husky", "ur10")
MODES = ("realtime", "lockstep")


@dataclass
class ModelConfig:
    """One model of the world, loaded from a URDF at the start and on every reset."""

    name: str
    """Unique model name used by the services (``husky``, ``ur10``, ``sphere``, ``ground_plane``)."""
    urdf: str
    """URDF file: absolute, or relative to this package's ``sim/urdf`` folder, or to pybullet_data."""
    position: List[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    """Start position of the model's base in the world frame, metres."""
    rpy: List[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    """Start orientation of the base as roll, pitch, yaw in radians (fixed axes, like URDF)."""
    fixed_base: bool = False
    """Weld the base to the world (tables, stands, the arm, floating target markers)."""


@dataclass
class HuskyConfig:
    """Skid-steer drive of the Husky, like husky_control's diff_drive_controller, and its wheels' contact.

    The two multipliers are calibrated against measurement (``python -m tf_node.sim.husky_tracking
    --calibrate``, docs/worlds.md): with them a Twist is tracked within 10 % over |linear| <= 1 m/s,
    |angular| <= 1.5 rad/s. Change the friction or the chassis and calibrate again.
    """

    wheel_radius: float = 0.17775
    """Wheel radius in metres (husky.urdf)."""
    wheel_radius_multiplier: float = 0.9888
    """Effective rolling radius / wheel_radius (diff_drive_controller's ``wheel_radius_multiplier``): the
    tyre sinks about 4 mm into the soft ground contact (husky.urdf's contact stiffness), so it rolls on a
    smaller radius. Calibrated: straight drives at 0.5 and 1 m/s."""
    wheel_separation: float = 0.5708
    """Distance between the left and right wheel centres in metres (husky.urdf)."""
    wheel_separation_multiplier: float = 1.808
    """Effective track / wheel_separation for turning (diff_drive_controller's skid-steer factor; husky_control
    uses 1.875). Turning in place a skid-steer robot drags its wheels sideways, so the wheels must run faster
    than the bare separation says. Calibrated: in-place turns at 0.5 to 1.5 rad/s."""
    max_linear_speed: float = 1.0
    """Limit on |linear.x| in m/s; faster commands are clamped."""
    max_angular_speed: float = 2.0
    """Limit on |angular.z| in rad/s; faster commands are clamped."""
    max_wheel_torque: float = 100.0
    """Motor torque limit per wheel in N m."""
    wheel_friction: float = 1.0
    """Coulomb friction coefficient between a wheel and what it touches, the same in every direction
    (husky.urdf's lateral_friction and Gazebo mu1 = mu2 = 1.0)."""
    slip_velocity: float = 0.05
    """Slip speed in m/s below which a wheel's friction force grows in proportion to its slip instead of being
    the full mu N (regularised Coulomb friction, like Drake's stiction tolerance or ODE's slip). It keeps the
    explicit friction step stable at the 4 ms physics step; tracking does not depend on it (0.01 to 0.2 give
    the same yaw rates within 1 %)."""
    chassis_com: Optional[List[float]] = field(default_factory=lambda: [-0.00065, -0.00085, 0.09947])
    """Centre of mass of ``base_link`` in its frame, metres, written into the robot's URDF at load; null keeps
    the URDF's. pybullet_data's husky.urdf (2015) has it at x = -0.087, which puts two thirds of the weight on
    the rear axle, so the Husky turned about a point near its rear wheels (0.15 m/s of drift per rad/s of an
    in-place turn). Clearpath's current husky_description has x = -0.00065 (inertial_link); y and z are the
    URDF's."""
    cmd_timeout: float = 0.0
    """Sim seconds after the last Twist when the wheels stop; 0 keeps the last command forever."""


@dataclass
class CameraConfig:
    """A fixed pinhole camera rendered with ER_TINY_RENDERER."""

    width: int = 64
    """Image width in pixels."""
    height: int = 64
    """Image height in pixels."""
    fov_deg: float = 60.0
    """Vertical field of view in degrees."""
    eye: List[float] = field(default_factory=lambda: [1.95, 0.0, 1.15])
    """Camera position in the world frame, metres."""
    target: List[float] = field(default_factory=lambda: [0.7, 0.0, 0.45])
    """Point the optical axis goes through, world frame (default: the workspace centre)."""
    up: List[float] = field(default_factory=lambda: [0.0, 0.0, 1.0])
    """World direction that appears up in the image."""
    near: float = 0.05
    """Near clipping plane, metres."""
    far: float = 5.0
    """Far clipping plane, metres."""
    rate: float = 10.0
    """Image and CameraInfo rate in Hz in real-time mode (lockstep publishes one per control period); 0 turns the
    camera off (an RL task that sees joint states only need not pay for a render every step)."""
    depth: bool = True
    """Also publish the depth image of the same render (``camera/depth/image_raw``, 32FC1, metres along the
    optical axis, as gazebo_ros's depth camera): an RGB-D camera such as a Kinect or a RealSense."""


@dataclass
class Ur10Config:
    """The UR10 arm world: arm, table, target sphere, camera."""

    workspace_centre: List[float] = field(default_factory=lambda: [0.7, 0.0, 0.45])
    """Centre of the cuboid where target spheres are placed, world frame (arm base at the origin)."""
    workspace_size: List[float] = field(default_factory=lambda: [0.5, 1.0, 0.5])
    """Edge lengths (x, y, z) of that cuboid in metres."""
    sphere_model: str = "sphere"
    """Name of the target sphere model."""
    sphere_position: Optional[List[float]] = None
    """Start position of the sphere; null draws it uniformly in the workspace from the seed (on every reset)."""
    home_positions: List[float] = field(default_factory=lambda: [0.0, -1.5708, 1.5708, -1.5708, -1.5708, 0.0])
    """Joint positions at the start and after a reset, radians, in joint-name order."""
    position_gain: float = 0.3
    """pybullet POSITION_CONTROL position gain (tracking of the trajectory's desired positions)."""
    velocity_gain: float = 1.0
    """pybullet POSITION_CONTROL velocity gain (tracking of the desired velocities)."""
    max_forces: List[float] = field(default_factory=lambda: [330.0, 330.0, 150.0, 54.0, 54.0, 54.0])
    """Joint torque limits in N m (UR10 data sheet), in joint-name order."""
    camera: CameraConfig = field(default_factory=CameraConfig)
    """The camera that sees the workspace."""


@dataclass
class WorldConfig:
    """A whole world: physics, timing, modes, models and the robot's settings."""

    world: str = "husky"
    """Kind of world: ``husky`` or ``ur10``."""
    time_step: float = 0.004
    """Physics time step in seconds."""
    control_period_steps: int = 5
    """Physics steps per control period (one lockstep advance, one real-time loop turn)."""
    publish_rate: float = 50.0
    """Rate of odom / joint_states / tf in Hz in real-time mode (lockstep publishes once per period)."""
    seed: int = 0
    """The one seed: random start placements; same seed + same commands give bit-identical runs."""
    gravity: float = -9.81
    """Gravity along the world z axis, m/s^2."""
    gui: bool = False
    """Open the pybullet GUI instead of the headless DIRECT connection."""
    mode: str = "realtime"
    """``realtime`` (physics paced to the wall clock) or ``lockstep`` (advance when the controller answers)."""
    fast: bool = False
    """No pacing to the wall clock: lockstep advances as soon as answered, real time runs free."""
    lockstep_timeout: float = 0.0
    """Lockstep: wall seconds to wait for an answer before advancing anyway; 0 waits forever."""
    lockstep_start_timeout: float = 0.0
    """Lockstep: until the first answer, publish the first observation again every this many wall seconds (a
    controller that subscribed late gets it); never advances, and does nothing after the first answer. What a
    learning controller wants instead of ``lockstep_timeout``, whose advance without an answer pairs an
    observation with the wrong next state when the controller stalls (a loaded machine). 0 = off."""
    lockstep_resend_s: float = 1.0
    """Lockstep: an observation unanswered for this many wall seconds is published again (not advanced): the
    answer of a controller that restarted, or that this world restarted under, can be lost while its
    connections come up (issue #14). 0 = never; a controller slower than this then sees a state twice."""
    paused: bool = False
    """Start paused (Gazebo's ``paused:=true``): nothing advances until ``unpause_physics``; in lockstep the first
    observation is published on unpause, so a supervisor can unpause once its controllers are connected."""
    publish_clock: bool = True
    """Publish the global ``/clock`` (only one world of several should)."""
    frame_prefix: str = ""
    """Prefix of every tf frame id this world publishes (e.g. ``robot0/``)."""
    robot_model: str = ""
    """Name of the robot model among ``models``; empty means the world kind (``husky`` or ``ur10``)."""
    models: List[ModelConfig] = field(default_factory=list)
    """Models loaded at the start and on reset; empty means the kind's default models."""
    husky: HuskyConfig = field(default_factory=HuskyConfig)
    """Husky drive settings (world ``husky``)."""
    ur10: Ur10Config = field(default_factory=Ur10Config)
    """Arm world settings (world ``ur10``)."""

    @property
    def control_period(self) -> float:
        """Seconds of simulated time per control period."""
        return self.time_step * self.control_period_steps

    @classmethod
    def from_dict(cls, data: Dict[str, Any]) -> "WorldConfig":
        """Build and validate a config from a YAML mapping; raises ConfigError naming the bad key."""
        config = from_mapping(cls, data)
        config.validate()
        return config

    def validate(self) -> None:
        """Check values (not just types); fill defaults that depend on the world kind."""
        if self.world not in WORLD_KINDS:
            raise ConfigError(f"world: {self.world!r} is not one of {WORLD_KINDS}")
        if self.mode not in MODES:
            raise ConfigError(f"mode: {self.mode!r} is not one of {MODES}")
        for key in ("time_step", "publish_rate"):
            if not getattr(self, key) > 0:
                raise ConfigError(f"{key}: must be > 0, got {getattr(self, key)!r}")
        if self.control_period_steps < 1:
            raise ConfigError(f"control_period_steps: must be >= 1, got {self.control_period_steps}")
        if self.lockstep_resend_s < 0:
            raise ConfigError(f"lockstep_resend_s: must be >= 0, got {self.lockstep_resend_s}")
        for key in ("lockstep_timeout", "lockstep_start_timeout"):
            if getattr(self, key) < 0:
                raise ConfigError(f"{key}: must be >= 0, got {getattr(self, key)}")
        if not self.robot_model:
            self.robot_model = self.world
        if not self.models:
            self.models = default_models(self.world)
        names = [m.name for m in self.models]
        if len(set(names)) != len(names):
            raise ConfigError(f"models: duplicate model names in {names}")
        if self.robot_model not in names:
            raise ConfigError(f"robot_model: {self.robot_model!r} is not among models {names}")
        for i, model in enumerate(self.models):
            for key, n in (("position", 3), ("rpy", 3)):
                _check_vector(getattr(model, key), n, f"models[{i}].{key}")
        u = self.ur10
        _check_vector(u.workspace_centre, 3, "ur10.workspace_centre")
        _check_vector(u.workspace_size, 3, "ur10.workspace_size")
        _check_vector(u.home_positions, 6, "ur10.home_positions")
        _check_vector(u.max_forces, 6, "ur10.max_forces")
        if u.sphere_position is not None:
            _check_vector(u.sphere_position, 3, "ur10.sphere_position")
        cam = u.camera
        if cam.width < 1 or cam.height < 1:
            raise ConfigError(f"ur10.camera: width and height must be >= 1, got {cam.width}x{cam.height}")
        if not 0 < cam.fov_deg < 180:
            raise ConfigError(f"ur10.camera.fov_deg: must be in (0, 180), got {cam.fov_deg}")
        if not cam.rate >= 0:
            raise ConfigError(f"ur10.camera.rate: must be >= 0 (0 = camera off), got {cam.rate}")
        for key in ("eye", "target", "up"):
            _check_vector(getattr(cam, key), 3, f"ur10.camera.{key}")
        h = self.husky
        for key in ("wheel_radius", "wheel_radius_multiplier", "wheel_separation", "wheel_separation_multiplier",
                    "max_linear_speed", "max_angular_speed", "max_wheel_torque", "slip_velocity"):
            if not getattr(h, key) > 0:
                raise ConfigError(f"husky.{key}: must be > 0, got {getattr(h, key)!r}")
        if not h.wheel_friction >= 0:
            raise ConfigError(f"husky.wheel_friction: must be >= 0, got {h.wheel_friction!r}")
        if h.chassis_com is not None:
            _check_vector(h.chassis_com, 3, "husky.chassis_com")

    def to_dict(self) -> Dict[str, Any]:
        """Plain nested dict (YAML-able)."""
        return dataclasses.asdict(self)


def default_models(world: str) -> List[ModelConfig]:
    """The models of a world kind when the config lists none."""
    plane = ModelConfig(name="ground_plane", urdf="plane.urdf", fixed_base=True)
    if world == "husky":
        return [plane, ModelConfig(name="husky", urdf="husky/husky.urdf", position=[0.0, 0.0, 0.02])]
    return [
        plane,
        ModelConfig(name="ur10", urdf="ur10.urdf", fixed_base=True),
        ModelConfig(name="table", urdf="table.urdf", position=[0.7, 0.0, 0.0], fixed_base=True),
        ModelConfig(name="sphere", urdf="sphere.urdf", position=[0.7, 0.0, 0.45], fixed_base=True),
    ]


def _check_vector(value: List[float], n: int, where: str) -> None:
    if len(value) != n:
        raise ConfigError(f"{where}: expected {n} numbers, got {len(value)}")
    if not all(math.isfinite(v) for v in value):
        raise ConfigError(f"{where}: values must be finite, got {value}")
