"""The generic bullet world: a world file's objects and sensors, and any number of robots with their
ros_control controllers. ROS-free; ``robot_node.py`` wraps it. Nothing here knows a particular robot.

    world = RobotWorld(config)                                   # objects from the world file, no robot yet
    world.add_robot(spec, description, parameters)               # URDF + the namespace's controller YAML
    world.command("/robot1", "arm_controller", "command", trajectory_command)
    world.advance()                                              # one control period
    for namespace, prefix, output in world.outputs(observation=True): ...

One control period flows one way:
  commands are taken (``command``, queued by the node) -> each physics step: every controller updates its
  joints, wrenches are applied, the robots send their commands to bullet, physics steps -> once per period:
  every controller's due outputs (joint states, odometry, tf, state) and every due sensor's reading.

Resets (``reset_world``) reload the objects and robots and restart their controllers from their start state;
the sensors' noise generators are re-derived from the one seed, so a reset run repeats the first one.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np
import pybullet
import pybullet_data

from .controllers import CommandError, ControllerError, ControllerManager
from .description import DescriptionError, RobotDescription, find_description_file
from .outputs import Output, Transform
from .params import ParamError, Params
from .robot import PositionGains, Robot, RobotError
from .scene import RobotSpec, RobotWorldConfig, SceneObject
from .sensors import SENSOR_TYPES, Mount, Sensor, SensorError, build_sensor, sensor_rng
from .world import ModelConfig, Quaternion, Vector3, World, WorldError, check_finite, normalized_quaternion, \
    quiet_pybullet_output

WORLD_FRAME = "world"


@dataclass
class RobotEntry:
    """A robot in the world: its spec, the loaded body, its controller manager and the text it came from."""

    spec: RobotSpec
    description: RobotDescription
    parameters: Mapping[str, Any]
    """The robot namespace's parameter tree (the controller YAML lives in it)."""
    robot: Optional[Robot] = None
    controllers: Optional[ControllerManager] = None
    static_sent: bool = False


@dataclass
class _Wrench:
    body: int
    link: int
    force: Vector3
    torque: Vector3
    point: Vector3
    start: float
    end: float


@dataclass
class _SensorEntry:
    config: Dict[str, Any]
    owner: str = ""
    """The robot that brought it (its namespace's ``sensors``); '' for the world file's."""
    sensor: Optional[Sensor] = None
    namespace: str = "/"
    prefix: str = ""


class RobotWorld(World):
    """Objects, robots, controllers and sensors in one deterministic pybullet world."""

    def __init__(self, config: RobotWorldConfig):
        self.robots: Dict[str, RobotEntry] = {}
        """Model name -> robot."""
        self._objects: Dict[str, SceneObject] = {o.name: o for o in config.scene.objects}
        self._sensors: List[_SensorEntry] = [_SensorEntry(dict(s)) for s in config.scene.sensors]
        self._wrenches: List[_Wrench] = []
        self.events: List[str] = []
        """Messages for the node's log (a controller's aborted goal); the node empties it."""
        super().__init__(config)  # type: ignore[arg-type]  (World reads the same timing keys)

    # ------------------------------------------------------------------------------------------ loading
    def _on_reset(self) -> None:
        """After resetSimulation: the world file's objects, then the robots, their controllers, the sensors."""
        scene = self.config.scene
        if scene.ground_plane:
            self._load(ModelConfig(name="ground_plane", urdf="plane.urdf", fixed_base=True))
            if scene.ground_friction is not None:
                self.client.changeDynamics(self._bodies["ground_plane"], -1, lateralFriction=scene.ground_friction)
        for obj in self._objects.values():
            self._bodies[obj.name] = self._load_object(obj)
        self._wrenches = []
        for entry in self.robots.values():
            self._load_robot(entry)
        for entry in self._sensors:
            entry.sensor = None
        self._build_sensors()

    def _load_object(self, obj: SceneObject) -> int:
        c = self.client
        quat = c.getQuaternionFromEuler(obj.rpy)
        try:
            with quiet_pybullet_output():
                if obj.type == "urdf":
                    path = _find_file(obj.file, obj.name)
                    body = c.loadURDF(path, obj.position, quat, useFixedBase=obj.fixed_base,
                                      flags=pybullet.URDF_USE_INERTIA_FROM_FILE)
                elif obj.type == "sdf":
                    bodies = c.loadSDF(_find_file(obj.file, obj.name))
                    if len(bodies) != 1:
                        raise WorldError(f"object {obj.name!r}: {obj.file} holds {len(bodies)} models; "
                                         "one SDF model per object")
                    body = bodies[0]
                    c.resetBasePositionAndOrientation(body, obj.position, quat)
                else:
                    body = self._create_primitive(obj, quat)
        except pybullet.error as exc:
            raise WorldError(f"object {obj.name!r}: cannot load {obj.file or obj.type}: {exc}") from None
        for link in range(-1, c.getNumJoints(body)):
            kwargs = {key: value for key, value in (
                ("lateralFriction", obj.friction), ("rollingFriction", obj.rolling_friction),
                ("spinningFriction", obj.spinning_friction), ("restitution", obj.restitution)) if value is not None}
            if kwargs:
                c.changeDynamics(body, link, **kwargs)
        return body

    def _create_primitive(self, obj: SceneObject, quat) -> int:
        c = self.client
        if obj.type == "box":
            half = [0.5 * v for v in obj.size]
            collision = c.createCollisionShape(pybullet.GEOM_BOX, halfExtents=half)
            visual = c.createVisualShape(pybullet.GEOM_BOX, halfExtents=half, rgbaColor=obj.color)
        elif obj.type == "sphere":
            collision = c.createCollisionShape(pybullet.GEOM_SPHERE, radius=obj.radius)
            visual = c.createVisualShape(pybullet.GEOM_SPHERE, radius=obj.radius, rgbaColor=obj.color)
        elif obj.type == "cylinder":
            collision = c.createCollisionShape(pybullet.GEOM_CYLINDER, radius=obj.radius, height=obj.length)
            visual = c.createVisualShape(pybullet.GEOM_CYLINDER, radius=obj.radius, length=obj.length,
                                         rgbaColor=obj.color)
        else:  # mesh
            path = _find_file(obj.file, obj.name)
            collision = c.createCollisionShape(pybullet.GEOM_MESH, fileName=path, meshScale=obj.scale)
            visual = c.createVisualShape(pybullet.GEOM_MESH, fileName=path, meshScale=obj.scale,
                                         rgbaColor=obj.color)
        if collision < 0:
            raise WorldError(f"object {obj.name!r}: bullet could not make its collision shape from "
                             f"{obj.file or obj.type}")
        if not obj.collision:
            collision = -1  # a visual-only marker
        return c.createMultiBody(baseMass=obj.mass, baseCollisionShapeIndex=collision,
                                 baseVisualShapeIndex=visual, basePosition=obj.position, baseOrientation=quat)

    # ------------------------------------------------------------------------------------------- robots
    def add_robot(self, spec: RobotSpec, description: RobotDescription, parameters: Mapping[str, Any]) -> RobotEntry:
        """Load a robot and start its controllers. Raises WorldError (a name in use, an unloadable URDF) or
        ControllerError naming the controller and key; the world is then as it was."""
        name = spec.model_name
        if name in self._bodies or name in self.robots:
            raise WorldError(f"model {name!r} already exists (give the robot another namespace or model name)")
        check_finite(spec.position, f"robot {name!r} position")
        overrides = parameters.get("urdf_overrides") if isinstance(parameters, Mapping) else None
        if overrides:
            try:
                description = description.with_overrides(overrides, f"{spec.namespace.rstrip('/')}/urdf_overrides")
            except DescriptionError as exc:
                raise WorldError(str(exc)) from None
        entry = RobotEntry(spec, description, parameters)
        try:
            self._load_robot(entry)
        except Exception:
            if entry.robot is not None:
                self.client.removeBody(entry.robot.body)
                self._bodies.pop(name, None)
            raise
        self.robots[name] = entry
        self._sensors += self._robot_sensors(spec, parameters)
        self._build_sensors()
        return entry

    def _robot_sensors(self, spec: RobotSpec, parameters: Mapping[str, Any]) -> List[_SensorEntry]:
        """The robot's own sensors: a ``sensors`` list in its namespace (robot_world.launch ``sensors:=FILE``),
        entries as in a world file, ``model`` defaulting to this robot, so a robot that joins a shared world
        brings its laser with it, as a Gazebo robot brings the sensor plugins of its URDF."""
        declared = parameters.get("sensors", []) if isinstance(parameters, Mapping) else []
        if not isinstance(declared, list):
            raise WorldError(f"{spec.namespace}/sensors: expected a list of sensors, got {declared!r}")
        entries = []
        for i, config in enumerate(declared):
            if not isinstance(config, Mapping) or not config.get("name") or not config.get("type"):
                raise WorldError(f"{spec.namespace}/sensors[{i}]: needs at least a name and a type, got {config!r}")
            config = dict(config)
            config.setdefault("model", spec.model_name)
            if config["model"] != spec.model_name:
                raise WorldError(f"{spec.namespace}/sensors[{i}] ({config['name']}): model {config['model']!r} is "
                                 f"not this robot ({spec.model_name!r}); put world sensors in the world file")
            entries.append(_SensorEntry(config, owner=spec.model_name))
        return entries

    def _load_robot(self, entry: RobotEntry) -> None:
        spec, description = entry.spec, entry.description
        name = spec.model_name
        fixed = spec.fixed_base if spec.fixed_base is not None else description.root_link == WORLD_FRAME
        gains = PositionGains(spec.position_gain, spec.velocity_gain)
        entry.robot = Robot.load(self.client, description, name, spec.position,
                                 self.client.getQuaternionFromEuler(spec.rpy), fixed, gains, self._tmpdir.name)
        self._bodies[name] = entry.robot.body
        try:
            entry.robot.reset_joints(dict(spec.joint_positions))
        except RobotError as exc:
            raise WorldError(f"robot {name!r}: joint_positions: {exc}") from None
        entry.controllers = ControllerManager(entry.robot, entry.parameters, list(spec.spawn), spec.namespace)
        entry.controllers.start(self.sim_time)
        entry.static_sent = False

    def remove_robot(self, name: str) -> None:
        """Stop a robot's controllers and take it out of the world."""
        entry = self.robots.pop(name, None)
        if entry is None:
            raise WorldError(f"no robot {name!r} (robots: {', '.join(self.robots) or 'none'})")
        if entry.controllers is not None:
            entry.controllers.stop()
        self.client.removeBody(entry.robot.body)
        self._bodies.pop(name, None)
        self._sensors = [s for s in self._sensors if s.owner != name]  # its own leave with it
        for sensor in self._sensors:
            if sensor.config.get("model") == name:
                sensor.sensor = None  # a world-file sensor on it is mounted again if the robot comes back

    def controller_of(self, model: str, kind: type, what: str, name: str = "") -> str:
        """The name of robot ``model``'s running controller of class ``kind`` (``name``, or the only one): what
        a ROS-free handle drives. WorldError naming the robot and what it has when there is none, or several
        and no ``name``."""
        entry = self.robots.get(model)
        if entry is None:
            raise WorldError(f"no robot {model!r} (robots: {', '.join(self.robots) or 'none'})")
        found = [n for n, c in entry.controllers.controllers.items() if isinstance(c, kind)]
        chosen = name or (found[0] if len(found) == 1 else "")
        if chosen not in found:
            raise WorldError(f"robot {model!r}: no {what} {name!r} among its running controllers "
                             f"({', '.join(found) or 'none'})")
        return chosen

    def robot_by_namespace(self, namespace: str) -> RobotEntry:
        for entry in self.robots.values():
            if entry.spec.namespace == namespace:
                return entry
        raise WorldError(f"no robot in namespace {namespace!r}")

    def spawn_model(self, name: str, urdf_path: str = "", urdf_xml: str = "", position=(0, 0, 0),
                    orientation=(0, 0, 0, 1), fixed_base: bool = False) -> int:
        """As World's, with URDF text read as robot_description is: ``package://`` and ``file://`` meshes resolved
        (Gazebo's spawn_model -param), a relative mesh refused naming it (text in a parameter has no folder)."""
        if urdf_xml:
            try:
                description = RobotDescription.from_text(urdf_xml, f"model {name!r}")
            except DescriptionError as exc:
                raise WorldError(str(exc)) from None
            relative = [m for m in description.urdf.split('filename="')[1:] if not m.startswith("/")]
            if relative:
                raise WorldError(f"model {name!r}: mesh {relative[0].split(chr(34))[0]!r} is a relative path, which "
                                 "URDF text in a parameter cannot resolve: use package:// or an absolute path, or "
                                 "spawn the file (-file)")
            urdf_xml = description.urdf
        return super().spawn_model(name, urdf_path, urdf_xml, position, orientation, fixed_base)

    def delete_model(self, name: str) -> None:
        """Objects and spawned models as World does; a robot through remove_robot."""
        if name in self.robots:
            self.remove_robot(name)
            return
        super().delete_model(name)
        self._objects.pop(name, None)

    # ------------------------------------------------------------------------------------------ sensors
    def _build_sensors(self) -> None:
        """Mount every sensor whose model is in the world (robots join later than the world file's sensors)."""
        for entry in self._sensors:
            if entry.sensor is not None:
                continue
            config = entry.config
            name, model = str(config["name"]), str(config.get("model", ""))
            if model and model not in self._bodies:
                continue  # its robot has not joined yet
            mount, namespace, prefix = self._mount(config)
            params = {k: v for k, v in config.items() if k not in ("name", "type", "model", "link", "xyz", "rpy")}
            context = {"gravity": (0.0, 0.0, self.config.gravity), "name_of": self.collision_name}
            entry.sensor = build_sensor(name, str(config["type"]), Params(f"sensor {name!r}", params), mount,
                                        sensor_rng(self.config.seed, name), **context)
            entry.namespace, entry.prefix = namespace, prefix

    def _mount(self, config: Dict[str, Any]) -> Tuple[Mount, str, str]:
        name, model, link = str(config["name"]), str(config.get("model", "")), str(config.get("link", ""))
        xyz, rpy = config.get("xyz", [0.0, 0.0, 0.0]), config.get("rpy", [0.0, 0.0, 0.0])
        for key, value in (("xyz", xyz), ("rpy", rpy)):
            if not isinstance(value, (list, tuple)) or len(value) != 3:
                raise SensorError(f"sensor {name!r}: {key}: expected 3 numbers, got {value!r}")
        c = self.client
        if model in self.robots:
            entry = self.robots[model]
            robot = entry.robot
            link = link or robot.description.root_link
            if link not in robot.link_index:
                raise SensorError(f"sensor {name!r}: link: robot {model!r} has no link {link!r} "
                                  f"(links: {', '.join(robot.link_index)})")
            return (Mount(c, robot.body, robot.link_index[link], link, lambda: robot.link_pose(link),
                          lambda: robot.link_velocity(link), xyz, rpy, model, link),
                    entry.spec.namespace, entry.spec.frame_prefix)
        if model:
            body = self._bodies[model]
            return (Mount(c, body, -1, model, lambda: self.base_frame(body), lambda: c.getBaseVelocity(body),
                          xyz, rpy, model, "base"), self.config.namespace, "")
        identity = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))
        return (Mount(c, -1, -1, WORLD_FRAME, lambda: identity, lambda: ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0)), xyz,
                      rpy, "", ""), self.config.namespace, "")

    def collision_name(self, body: int, link: int) -> str:
        """``model::link`` of a pybullet body and link (the contact sensor's and the services' names)."""
        model = next((n for n, b in self._bodies.items() if b == body), f"body{body}")
        if link < 0:
            entry = self.robots.get(model)
            return f"{model}::{entry.description.root_link if entry else 'base'}"
        return f"{model}::{self.client.getJointInfo(body, link)[12].decode()}"

    # ----------------------------------------------------------------------------------------- stepping
    def command(self, model: str, controller: str, topic: str, value: Any) -> None:
        """Hand one command to a robot's controller (the loop thread, at a step boundary). CommandError or
        WorldError if it is bad; everything stays as it was."""
        entry = self.robots.get(model)
        if entry is None:
            raise WorldError(f"no robot {model!r}")
        entry.controllers.command(controller, topic, value, self.sim_time)

    def _before_physics_step(self) -> None:
        now, dt = self.sim_time, self.config.time_step
        for entry in self.robots.values():
            entry.controllers.update(now, dt)
            for controller in entry.controllers.controllers.values():
                events = getattr(controller, "events", None)  # a trajectory's aborted or missed goal
                if events:
                    self.events.extend(f"{entry.spec.namespace.rstrip('/')}/{controller.name}: {e}" for e in events)
                    events.clear()
        self._apply_wrenches(now)
        for entry in self.robots.values():
            entry.robot.apply_commands(dt)

    def outputs(self, observation: bool = False) -> List[Tuple[str, str, Output]]:
        """What is due now, as (namespace, frame prefix, output): controllers' outputs and sensor readings;
        with ``observation``, every controller and sensor publishes now (lockstep and step_world publish a full
        observation, whatever the rates)."""
        now = self.sim_time
        found: List[Tuple[str, str, Output]] = []
        for entry in self.robots.values():
            ns, prefix = entry.spec.namespace, entry.spec.frame_prefix
            found += [(ns, prefix, output) for output in entry.controllers.outputs(now, observation)]
            if not entry.static_sent:
                found += [(ns, prefix, t) for t in self._ground_truth(entry)]
                entry.static_sent = True
        for entry in self._sensors:
            sensor = entry.sensor
            if sensor is None:
                continue
            if sensor.due(now) or (observation and sensor.rate > 0):
                found += [(entry.namespace, entry.prefix, output) for output in sensor.sample(now)]
        return found

    def static_transforms(self) -> List[Tuple[str, str, Transform]]:
        """Every sensor's mount on its link (for /tf_static)."""
        return [(e.namespace, e.prefix, t) for e in self._sensors if e.sensor is not None
                for t in e.sensor.static_transforms() if t.child_frame_id != t.frame_id]  # a bumper named as its link

    def _ground_truth(self, entry: RobotEntry) -> List[Transform]:
        """A fixed robot's base in the world, once: what Gazebo's world -> model joint gives robot_state_publisher.
        A robot whose root link is ``world`` already has it in its URDF."""
        robot = entry.robot
        if entry.description.root_link == WORLD_FRAME:
            return []
        fixed = entry.spec.fixed_base if entry.spec.fixed_base is not None else False
        if not fixed:
            return []
        position, orientation = robot.link_pose(entry.description.root_link)
        return [Transform(topic="tf_static", stamp=self.sim_time, frame_id=WORLD_FRAME,
                          child_frame_id=entry.description.root_link, position=position, orientation=orientation,
                          static=True)]

    # ------------------------------------------------------------------------------------ link services
    def _link(self, link_name: str) -> Tuple[str, int, int]:
        """``model::link`` (or a model name: its base) -> (model, body, link index)."""
        model, _, link = link_name.partition("::")
        body = self.body_id(model)
        if not link:
            return model, body, -1
        entry = self.robots.get(model)
        if entry is not None:
            if link not in entry.robot.link_index:
                raise WorldError(f"model {model!r} has no link {link!r} (links: {', '.join(entry.robot.link_index)})")
            return model, body, entry.robot.link_index[link]
        c = self.client
        for j in range(c.getNumJoints(body)):
            if c.getJointInfo(body, j)[12].decode() == link:
                return model, body, j
        base_name = c.getBodyInfo(body)[0].decode()
        if link in (base_name, "base", "link"):
            return model, body, -1
        raise WorldError(f"model {model!r} has no link {link!r}")

    def get_link_state(self, link_name: str) -> Tuple[Vector3, Quaternion, Vector3, Vector3]:
        """World pose and twist of a link's frame (``model::link``)."""
        model, body, link = self._link(link_name)
        c = self.client
        if link < 0:
            position, orientation = self.base_frame(body)
            linear, angular = c.getBaseVelocity(body)
        else:
            state = c.getLinkState(body, link, computeLinkVelocity=1, computeForwardKinematics=True)
            position, orientation, linear, angular = state[4], state[5], state[6], state[7]
        return tuple(position), tuple(orientation), tuple(linear), tuple(angular)

    def set_link_state(self, link_name: str, position: Sequence[float], orientation: Sequence[float],
                       linear: Sequence[float] = (0, 0, 0), angular: Sequence[float] = (0, 0, 0)) -> None:
        """Move a base link (its whole model); a link below a joint cannot be moved on its own in bullet."""
        model, body, link = self._link(link_name)
        if link >= 0:
            raise WorldError(f"{link_name}: bullet moves bodies, not single links; set its joints with "
                             "set_model_configuration, or move the model's base link")
        self.set_model_state(model, position, orientation, linear, angular)

    def apply_body_wrench(self, body_name: str, force: Sequence[float], torque: Sequence[float],
                          point: Sequence[float] = (0.0, 0.0, 0.0), reference_frame: str = "",
                          start_time: float = 0.0, duration: float = -1.0) -> None:
        """A wrench on a link from ``start_time`` (0: now) for ``duration`` seconds (< 0: until reset), applied
        before every physics step (bullet forgets external forces after each). ``point`` and the wrench are in
        ``reference_frame``: world ("" or "world") or a link (``model::link``)."""
        _, body, link = self._link(body_name)
        check_finite(force, "force")
        check_finite(torque, "torque")
        check_finite(point, "reference_point")
        force, torque, point = (tuple(float(v) for v in x) for x in (force, torque, point))
        if reference_frame not in ("", WORLD_FRAME):
            position, orientation, _, _ = self.get_link_state(reference_frame)
            rotation = np.array(self.client.getMatrixFromQuaternion(orientation)).reshape(3, 3)
            force, torque = tuple(rotation @ force), tuple(rotation @ torque)
            point = tuple(np.asarray(position) + rotation @ point)
        else:
            if not any(point):  # Gazebo: the reference point defaults to the body's origin
                point = self.get_link_state(body_name)[0]
        start = self.sim_time if start_time <= 0 else float(start_time)
        end = math.inf if duration < 0 else start + float(duration)
        self._wrenches.append(_Wrench(body, link, force, torque, point, start, end))

    def clear_body_wrenches(self, body_name: str) -> None:
        _, body, link = self._link(body_name)
        self._wrenches = [w for w in self._wrenches if (w.body, w.link) != (body, link)]

    def _apply_wrenches(self, now: float) -> None:
        if not self._wrenches:
            return
        c = self.client
        self._wrenches = [w for w in self._wrenches if now < w.end]
        for w in self._wrenches:
            if now >= w.start:
                c.applyExternalForce(w.body, w.link, w.force, w.point, pybullet.WORLD_FRAME)
                if any(w.torque):
                    c.applyExternalTorque(w.body, w.link, w.torque, pybullet.WORLD_FRAME)

    # ------------------------------------------------------------------------------------ configuration
    def set_model_state(self, name: str, position: Sequence[float], orientation: Sequence[float] = (0, 0, 0, 1),
                        linear_velocity: Sequence[float] = (0, 0, 0),
                        angular_velocity: Sequence[float] = (0, 0, 0)) -> None:
        """World.set_model_state; the sensors on the model are told (a teleport is not motion: a ground-truth
        odometry's mean twist or an IMU's acceleration starts anew from here)."""
        super().set_model_state(name, position, orientation, linear_velocity, angular_velocity)
        self._teleported(name)

    def _teleported(self, model: str) -> None:
        for entry in self._sensors:
            if entry.sensor is not None and entry.sensor.mount.model == model:
                entry.sensor.teleported(self.sim_time)

    def set_model_configuration(self, model: str, positions: Dict[str, float]) -> None:
        """Teleport joints of a robot to positions at rest (set_model_configuration)."""
        entry = self.robots.get(model)
        if entry is None:
            raise WorldError(f"model {model!r} is not a robot (robots: {', '.join(self.robots) or 'none'})")
        try:
            entry.robot.reset_joints(positions)
        except RobotError as exc:
            raise WorldError(str(exc)) from None
        entry.controllers.start(self.sim_time)  # trajectories planned from the old configuration are void
        self._teleported(model)


def _find_file(path: str, owner: str) -> str:
    try:
        return find_description_file(path)
    except DescriptionError:
        raise WorldError(f"object {owner!r}: file {path!r} not found (absolute, relative to the world file, or "
                         f"in pybullet_data {pybullet_data.getDataPath()})") from None


__all__ = ["RobotWorld", "RobotEntry", "WORLD_FRAME", "CommandError", "ControllerError", "ParamError", "SENSOR_TYPES"]
