"""What the world node reads, as the ROS-free world takes it: its private parameters (robot_world.launch's
arguments) as a RobotWorldConfig and a RobotSpec, a ``spawn_robot`` request as a RobotSpec, and the URDF from the
namespace's ``robot_description`` parameter (as Gazebo's ``spawn_model -param``).
"""
from __future__ import annotations

from typing import Any, Dict

import pybullet
import rospy

from .description import DescriptionError, RobotDescription
from .scene import RobotSpec, RobotWorldConfig, WorldFile, load_world_file
from tf_node.typed_config import ConfigError


def spec_from_params(params: Dict[str, Any], namespace: str) -> RobotSpec:
    """The robot of this node, from its private parameters (robot_world.launch sets them)."""
    spawn = params.get("spawn", [])
    if isinstance(spawn, str):
        spawn = spawn.split()
    joints = params.get("joint_positions", {}) or {}
    fixed = params.get("fixed_base", "auto")
    spec = RobotSpec(namespace=namespace, model=str(params.get("model", "")),
                     description=str(params.get("description", "robot_description")), spawn=list(spawn),
                     position=[float(params.get(k, 0.0)) for k in ("x", "y", "z")],
                     rpy=[float(params.get(k, 0.0)) for k in ("R", "P", "Y")],
                     fixed_base=None if fixed in ("auto", "", None) else _bool(fixed, "fixed_base"),
                     joint_positions={str(k): float(v) for k, v in joints.items()},
                     frame_prefix=str(params.get("frame_prefix", "")),
                     position_gain=float(params.get("position_gain", 0.3)),
                     velocity_gain=float(params.get("velocity_gain", 1.0)))
    return spec


def _bool(value, key: str) -> bool:
    if isinstance(value, bool):
        return value
    if str(value).lower() in ("true", "1"):
        return True
    if str(value).lower() in ("false", "0"):
        return False
    raise ConfigError(f"{key}: expected true, false or auto, got {value!r}")


def spec_from_request(req) -> RobotSpec:
    p, o = req.initial_pose.position, req.initial_pose.orientation
    quaternion = (o.x, o.y, o.z, o.w) if (o.x, o.y, o.z, o.w) != (0, 0, 0, 0) else (0, 0, 0, 1)
    rpy = pybullet.getEulerFromQuaternion(quaternion)
    if len(req.joint_names) != len(req.joint_positions):
        raise ConfigError(f"{len(req.joint_names)} joint names but {len(req.joint_positions)} positions")
    return RobotSpec(namespace=req.namespace, model=req.model_name, spawn=list(req.spawn),
                     position=[p.x, p.y, p.z], rpy=list(rpy),
                     fixed_base=None if req.fixed_base < 0 else bool(req.fixed_base),
                     joint_positions=dict(zip(req.joint_names, req.joint_positions)),
                     frame_prefix=req.frame_prefix)


def read_description(spec: RobotSpec) -> RobotDescription:
    """The robot's URDF from its namespace's parameter (``spec.description``), as a Gazebo spawn_model -param."""
    name = spec.description
    key = name if name.startswith("/") else f"{spec.namespace.rstrip('/')}/{name}"
    if not rospy.has_param(key):
        raise DescriptionError(f"parameter {key} is not set: give robot_world.launch urdf:=FILE, or set it "
                               "before the world starts (as Gazebo's spawn_model -param needs it)")
    return RobotDescription.from_text(rospy.get_param(key), key)


def config_from_params(params: Dict[str, Any], namespace: str) -> RobotWorldConfig:
    """The world's config: the world file, the launch's arguments, and this node's robot (if any)."""
    world_file = str(params.get("world", "") or "")
    scene = load_world_file(world_file) if world_file else WorldFile()
    data = {key: params[key] for key in ("seed", "gui", "mode", "fast", "paused", "publish_clock",
                                         "lockstep_timeout", "lockstep_start_timeout", "lockstep_resend_s")
            if key in params}
    config = RobotWorldConfig.from_dict(data)
    config.world_file, config.scene = world_file, scene
    apply_sensor_rates(scene, params.get("sensor_rates", {}) or {}, world_file)
    config.validate()
    return config


def apply_sensor_rates(scene: WorldFile, rates: Dict[str, Any], world_file: str) -> None:
    """Set the ``update_rate`` of world-file sensors by name (the launch's ``sensor_rates``, e.g. a test that
    needs the camera at 1 Hz), so a launch can slow a sensor without a copy of the world file. An unknown
    name or a negative rate is a ConfigError naming it."""
    if not isinstance(rates, dict):
        raise ConfigError(f"sensor_rates: expected a mapping {{sensor: Hz}}, got {rates!r}")
    by_name = {str(sensor.get("name")): sensor for sensor in scene.sensors}
    for name, rate in rates.items():
        if str(name) not in by_name:
            raise ConfigError(f"sensor_rates: no sensor {name!r} in the world file {world_file or '(none)'} "
                              f"(sensors: {', '.join(by_name) or 'none'})")
        try:
            value = float(rate)
        except (TypeError, ValueError):
            value = -1.0
        if not value >= 0.0:
            raise ConfigError(f"sensor_rates: {name}: expected a rate >= 0 Hz, got {rate!r}")
        sensor = by_name[str(name)]
        sensor.pop("updateRate", None)  # Gazebo's alias would otherwise be a second, contradicting value
        sensor["update_rate"] = value


__all__ = ["apply_sensor_rates", "config_from_params", "read_description", "spec_from_params", "spec_from_request"]
