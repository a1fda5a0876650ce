"""The generic world's configuration: the world YAML (objects, sensors, physics) and the robots. ROS-free.

A world file is what a Gazebo user's ``.world`` is, in YAML::

    time_step: 0.004
    control_period_steps: 5
    ground_plane: true
    objects:
      - {name: wall, type: box, size: [0.2, 4.0, 1.0], position: [3.0, 0.0, 0.5]}            # static (mass 0)
      - {name: ball, type: sphere, radius: 0.1, mass: 0.5, position: [1, 0, 1], restitution: 0.8}
      - {name: table, type: urdf, file: table/table.urdf, position: [0.7, 0, 0], fixed_base: true}
      - {name: bin, type: sdf, file: /abs/bin.sdf}
      - {name: rock, type: mesh, file: /abs/rock.obj, scale: [1, 1, 1], mass: 2.0}
    sensors:
      - {name: front_laser, type: laser, model: husky, link: base_link, xyz: [0.4, 0, 0.3], samples: 360}

Every key is checked (``typed_config``): an unknown or ill-typed key is a :class:`ConfigError` naming it
(``objects[1].radius``). Sensor entries keep their own keys (gazebo_ros's names), which the sensor types check.
Robots come from the launch (``robot_world.launch``), not from the file: each is a :class:`RobotSpec`.
"""
from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional

import yaml

from tf_node.typed_config import ConfigError, from_mapping

MODES = ("realtime", "lockstep")
PACKAGE_DIR = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
"""The package's folder (its config/ holds the shipped robots' and worlds' YAML)."""


def config_file(*parts: str) -> str:
    """A file of the package's config/ folder (``config_file("worlds", "empty.yaml")``)."""
    return os.path.join(PACKAGE_DIR, "config", *parts)
OBJECT_TYPES = ("box", "cylinder", "sphere", "mesh", "urdf", "sdf")


@dataclass
class SceneObject:
    """One object of the world file."""

    name: str
    """Unique model name, used by the services (``get_model_state``, ``model::link`` names)."""
    type: str
    """``box``, ``cylinder``, ``sphere``, ``mesh`` (collision and visual from one file), ``urdf`` or ``sdf``."""
    position: List[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    """Position of the object's origin (a primitive's centre) in the world, metres."""
    rpy: List[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    """Orientation as roll, pitch, yaw (fixed axes, like URDF), radians."""
    size: List[float] = field(default_factory=lambda: [1.0, 1.0, 1.0])
    """Box edge lengths x, y, z, metres."""
    radius: float = 0.5
    """Sphere or cylinder radius, metres."""
    length: float = 1.0
    """Cylinder length along its z axis, metres."""
    file: str = ""
    """``mesh``, ``urdf``, ``sdf``: the file (absolute, relative to the world file, or a pybullet_data name)."""
    scale: List[float] = field(default_factory=lambda: [1.0, 1.0, 1.0])
    """``mesh``: scale per axis."""
    mass: float = 0.0
    """Primitives and meshes: kg; 0 makes the object static (Gazebo's ``<static>true``)."""
    fixed_base: bool = False
    """``urdf``: weld the base to the world."""
    color: List[float] = field(default_factory=lambda: [0.6, 0.6, 0.6, 1.0])
    """Primitives and meshes: RGBA in [0, 1] (what a camera sees)."""
    collision: bool = True
    """Primitives and meshes: false makes a visual-only marker (a goal), which nothing touches and rays pass."""
    friction: Optional[float] = None
    """Coulomb friction coefficient of every link (Gazebo's mu); null keeps bullet's or the file's."""
    rolling_friction: Optional[float] = None
    spinning_friction: Optional[float] = None
    restitution: Optional[float] = None
    """Bounciness in [0, 1]; null keeps bullet's (0)."""


@dataclass
class RobotSpec:
    """One robot: where its description and controllers are, where it starts. Filled by the launch file."""

    namespace: str
    """The robot's namespace, absolute (``/robot1``): its topics, its controllers' parameters."""
    model: str = ""
    """Its model name in the world; empty: the namespace's last part (``robot1``), or ``robot`` for ``/``."""
    description: str = "robot_description"
    """Where its URDF is: a parameter name (relative to the namespace) holding URDF text, or a ``.urdf`` /
    ``.xacro`` path or pybullet_data name (the node reads the parameter; the world only sees the text)."""
    spawn: List[str] = field(default_factory=list)
    """The controllers to start, as ``controller_manager spawner`` is given them."""
    position: List[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    rpy: List[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    fixed_base: Optional[bool] = None
    """Weld the base to the world; null: fixed when the URDF's root link is named ``world``, as Gazebo does."""
    joint_positions: Dict[str, float] = field(default_factory=dict)
    """Start positions of joints (spawn_model's ``-J joint value``); the others start at 0."""
    frame_prefix: str = ""
    """Prefix of the tf frames the world publishes for this robot (odom, sensors), e.g. ``robot1/``."""
    position_gain: float = 0.3
    """Bullet's position motor gain for position-interface joints (Gazebo's position interface sets the
    position; bullet's motor is a stiff PD at the velocity level)."""
    velocity_gain: float = 1.0

    @property
    def model_name(self) -> str:
        return self.model or (self.namespace.rstrip("/").rsplit("/", 1)[-1] or "robot")


@dataclass
class WorldFile:
    """A world YAML's keys."""

    time_step: float = 0.004
    """Physics step, seconds."""
    control_period_steps: int = 5
    """Physics steps per control period: one lockstep advance, one publish turn."""
    gravity: float = -9.81
    """Gravity along world z, m/s^2."""
    ground_plane: bool = True
    """Load pybullet_data's plane as ``ground_plane`` (Gazebo's ground_plane model)."""
    ground_friction: Optional[float] = None
    """Friction coefficient of the ground plane; null keeps the plane's (1.0)."""
    objects: List[SceneObject] = field(default_factory=list)
    sensors: List[Dict[str, Any]] = field(default_factory=list)
    """Sensor entries: ``name``, ``type``, ``model`` (a robot or object name; empty: the world), ``link``,
    ``xyz``, ``rpy``, then the type's own keys (tf_node.sim.sensors)."""


@dataclass
class RobotWorldConfig:
    """The whole world node: timing, modes and the one seed (the launch's arguments), the world file's
    contents, and the robots."""

    world_file: str = ""
    """The world YAML read into ``scene`` (for messages); empty: an empty world with a ground plane."""
    scene: WorldFile = field(default_factory=WorldFile)
    robots: List[RobotSpec] = field(default_factory=list)
    seed: int = 0
    """The one seed: sensor noise; the same seed and the same commands give the same run (lockstep)."""
    gui: bool = False
    mode: str = "realtime"
    """``realtime`` (paced to the wall clock) or ``lockstep`` (advance when a controller answers)."""
    fast: bool = False
    """No pacing to the wall clock."""
    paused: bool = False
    """Start paused, as Gazebo's ``paused:=true``."""
    publish_clock: bool = True
    lockstep_timeout: float = 0.0
    """Lockstep: wall seconds to wait for a command before advancing anyway; 0 waits forever."""
    lockstep_start_timeout: float = 0.0
    """Lockstep: before the first answer, republish the first observation every this many wall seconds (never
    advancing; see tf_node.sim.config.WorldConfig); 0 = off."""
    lockstep_resend_s: float = 1.0
    """Lockstep: an unanswered observation is published again after this many wall seconds; 0: never."""
    namespace: str = "/"
    """The world's namespace: its services, and the topics of sensors on no robot (a camera on the scene)."""

    # What tf_node.sim.lockstep.SimLoop and tf_node.sim.world.World read of a config ------------------------
    @property
    def time_step(self) -> float:
        return self.scene.time_step

    @property
    def control_period_steps(self) -> int:
        return self.scene.control_period_steps

    @property
    def control_period(self) -> float:
        return self.scene.time_step * self.scene.control_period_steps

    @property
    def gravity(self) -> float:
        return self.scene.gravity

    models: list = field(default_factory=list, init=False, repr=False)
    """World's configured URDF models: none; objects and robots are loaded by RobotWorld itself."""
    robot_model: str = field(default="", init=False, repr=False)
    """World's undeletable model: none (robots leave through remove_robot)."""

    def validate(self) -> None:
        """Check values, not only types; ConfigError names the key."""
        if self.mode not in MODES:
            raise ConfigError(f"mode: {self.mode!r} is not one of {MODES}")
        scene = self.scene
        if not scene.time_step > 0:
            raise ConfigError(f"time_step: must be > 0, got {scene.time_step}")
        if scene.control_period_steps < 1:
            raise ConfigError(f"control_period_steps: must be >= 1, got {scene.control_period_steps}")
        for key in ("lockstep_timeout", "lockstep_start_timeout", "lockstep_resend_s"):
            if getattr(self, key) < 0:
                raise ConfigError(f"{key}: must be >= 0, got {getattr(self, key)}")
        names = ["ground_plane"] if scene.ground_plane else []
        for i, obj in enumerate(scene.objects):
            where = f"objects[{i}] ({obj.name!r})"
            if obj.type not in OBJECT_TYPES:
                raise ConfigError(f"{where}.type: {obj.type!r} is not one of {OBJECT_TYPES}")
            for key, n in (("position", 3), ("rpy", 3), ("size", 3), ("scale", 3), ("color", 4)):
                _check_vector(getattr(obj, key), n, f"{where}.{key}")
            if obj.type in ("mesh", "urdf", "sdf") and not obj.file:
                raise ConfigError(f"{where}.file: a {obj.type} object needs a file")
            for key in ("radius", "length"):
                if not getattr(obj, key) > 0:
                    raise ConfigError(f"{where}.{key}: must be > 0, got {getattr(obj, key)}")
            if obj.type == "box" and not all(v > 0 for v in obj.size):
                raise ConfigError(f"{where}.size: edges must be > 0, got {obj.size}")
            if obj.mass < 0:
                raise ConfigError(f"{where}.mass: must be >= 0, got {obj.mass}")
            names.append(obj.name)
        for i, robot in enumerate(self.robots):
            _check_vector(robot.position, 3, f"robots[{i}].position")
            _check_vector(robot.rpy, 3, f"robots[{i}].rpy")
            names.append(robot.model_name)
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise ConfigError(f"model names used twice: {duplicates} (objects and robots share one namespace)")
        for i, sensor in enumerate(scene.sensors):
            if not isinstance(sensor, dict) or not sensor.get("name") or not sensor.get("type"):
                raise ConfigError(f"sensors[{i}]: needs at least a name and a type, got {sensor!r}")

    @classmethod
    def from_dict(cls, data: Dict[str, Any]) -> "RobotWorldConfig":
        """From a mapping (``scene`` and ``robots`` as nested mappings); ConfigError names a bad key."""
        config = from_mapping(cls, data)
        config.validate()
        return config

    def to_dict(self) -> Dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.init}


def load_world_file(path: str) -> WorldFile:
    """A world YAML as a WorldFile; relative object files resolve against the world file's folder.
    ConfigError names the file and the key."""
    try:
        with open(path, encoding="utf-8") as f:
            data = yaml.safe_load(f)
    except OSError as exc:
        raise ConfigError(f"world file {path}: cannot read: {exc}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f":{mark.line + 1}:{mark.column + 1}" if mark is not None else ""
        raise ConfigError(f"world file {path}{where}: malformed YAML: {getattr(exc, 'problem', exc)}") from None
    try:
        scene = from_mapping(WorldFile, data if data is not None else {})
    except ConfigError as exc:
        raise ConfigError(f"world file {path}: {exc}") from None
    folder = os.path.dirname(os.path.abspath(path))
    for obj in scene.objects:
        if obj.file and not os.path.isabs(obj.file) and os.path.exists(os.path.join(folder, obj.file)):
            obj.file = os.path.join(folder, obj.file)
    return scene


def package_world_file(path: str) -> WorldFile:
    """:func:`load_world_file` of ``path`` as given, or, when no such file is there and the path is relative, of
    the package's (``config/worlds/husky_rl.yaml`` from any working directory)."""
    if not os.path.isabs(path) and not os.path.exists(path):
        path = os.path.join(PACKAGE_DIR, path)
    return load_world_file(path)


def _check_vector(value: List[float], n: int, where: str) -> None:
    if len(value) != n:
        raise ConfigError(f"{where}: expected {n} numbers, got {len(value)}")
    if not all(math.isfinite(v) for v in value):
        raise ConfigError(f"{where}: values must be finite, got {value}")
