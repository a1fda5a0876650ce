"""A ROS-free, deterministic pybullet world: models by name, stepping, model state, spawn/delete, reset, pause.

Usage (no ROS master needed)::

    world = World(WorldConfig(world="husky"))
    world.step(10)                      # ten physics steps
    state = world.get_model_state("husky")
    world.reset()                       # rebuild the start state (same seed: same run again)

Determinism: every world has its own physics client; ``reset()`` calls resetSimulation and reloads every
model, re-seeds the world's random generator from ``config.seed`` and zeroes the step counter, so the same
seed and the same command sequence give bit-identical states. Simulated time is ``step_count * time_step``;
nothing here reads the wall clock. Subclasses (HuskyWorld, Ur10World) add the robot through the hooks
``_on_reset`` (after the models are loaded) and ``_before_physics_step`` (once before every physics step).
"""
from __future__ import annotations

import contextlib
import ctypes
import math
import os
import re
import sys
import tempfile
import threading
from dataclasses import dataclass
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np
import pybullet
import pybullet_data
from pybullet_utils import bullet_client

from .config import ModelConfig, WorldConfig

URDF_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "urdf")
"""This package's URDF folder (ur10.urdf, table.urdf, sphere.urdf)."""

Vector3 = Tuple[float, float, float]
Quaternion = Tuple[float, float, float, float]


class WorldError(ValueError):
    """A request the world cannot carry out (unknown model, bad pose, unreadable URDF); the world is unchanged."""


@dataclass
class ModelState:
    """Base state of a model in the world frame (like gazebo_msgs/ModelState)."""

    position: Vector3
    """Base position, metres."""
    orientation: Quaternion
    """Base orientation as a unit quaternion (x, y, z, w)."""
    linear_velocity: Vector3 = (0.0, 0.0, 0.0)
    """Base linear velocity in the world frame, m/s."""
    angular_velocity: Vector3 = (0.0, 0.0, 0.0)
    """Base angular velocity in the world frame, rad/s."""


@dataclass
class _Spawned:
    config: ModelConfig
    urdf_xml: Optional[str] = None
    orientation: Optional[Quaternion] = None


# pybullet's C code reports through printf: a b3Warning (b3Error, ...) is "b3Warning[file,line]:\n" followed by
# the message, with no newline after it. The URDF importer warns twice per link without an <inertial> (the
# message, then the link's name); husky.urdf has six such frame-only links, so every load printed a screen of
# them (HuskyWorld gives those links their mass after loading). The client's connect prints a lone "argv[0]=".
# Neither says anything a user can act on.
_B3_MESSAGE = re.compile(r"(b3[A-Za-z]+)\[([^\]\n]*),(\d+)\]:\n")  # b3Warning, b3Error, ...: kind, file, line
_NO_INERTIA = ("b3Warning", "BulletUrdfImporter.cpp", "126")
_CONNECT_NOISE = "argv[0]=\n"
_C_OUTPUT_LOCK = threading.Lock()  # fd 1 and 2 are process-wide: one redirection at a time


def filter_pybullet_output(text: str) -> str:
    """``text`` (pybullet's C output) without the URDF importer's no-inertia warnings and the connect's
    ``argv[0]=`` line; every other message is kept as it was printed."""
    parts = _B3_MESSAGE.split(text.replace(_CONNECT_NOISE, ""))
    kept = [parts[0]]
    for i in range(1, len(parts), 4):
        kind, source, line, message = parts[i:i + 4]
        if (kind, os.path.basename(source), line) != _NO_INERTIA:
            kept.append(f"{kind}[{source},{line}]:\n{message}")
    return "".join(kept)


@contextlib.contextmanager
def quiet_pybullet_output():
    """Send fd 1 and 2 to temporary files while pybullet runs, then write back to each what
    ``filter_pybullet_output`` keeps. Only redirecting the file descriptors reaches the C code's printf.
    Dropping everything would also hide a real error (a missing mesh) and other threads' output in the window,
    so the rest is passed on, a few milliseconds late."""
    libc = ctypes.CDLL(None)
    with _C_OUTPUT_LOCK, tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        captures = {1: out, 2: err}
        for stream in (sys.stdout, sys.stderr):
            stream.flush()
        libc.fflush(None)  # what C stdio buffered before belongs to the real fds
        saved = {fd: os.dup(fd) for fd in captures}
        try:
            for fd, capture in captures.items():
                os.dup2(capture.fileno(), fd)
            yield
        finally:
            for stream in (sys.stdout, sys.stderr):
                stream.flush()
            libc.fflush(None)  # what printf buffered while redirected belongs to the captures
            for fd, capture in captures.items():
                os.dup2(saved[fd], fd)
                os.close(saved[fd])
                capture.seek(0)
                kept = filter_pybullet_output(capture.read().decode("utf-8", "replace"))
                if kept:
                    if not kept.endswith("\n"):  # b3 messages end without one: keep the next line off this one
                        kept += "\n"
                    os.write(fd, kept.encode("utf-8"))


def resolve_urdf(path: str) -> str:
    """Absolute path of a URDF: absolute, or relative to this package's urdf folder, or to pybullet_data."""
    if os.path.isabs(path):
        candidates = [path]
    else:
        candidates = [os.path.join(URDF_DIR, path), os.path.join(pybullet_data.getDataPath(), path)]
    for candidate in candidates:
        if os.path.isfile(candidate):
            return candidate
    raise WorldError(f"URDF {path!r} not found (looked in {', '.join(candidates)})")


def check_finite(values: Sequence[float], what: str) -> None:
    """Raise WorldError naming ``what`` if a value is NaN or infinite."""
    for i, v in enumerate(values):
        if not math.isfinite(float(v)):
            raise WorldError(f"{what}[{i}] is {v} (must be finite)")


def normalized_quaternion(q: Sequence[float], what: str = "orientation") -> Quaternion:
    """Unit quaternion (x, y, z, w) from ``q``; an all-zero quaternion means identity (like Gazebo)."""
    check_finite(q, what)
    if len(q) != 4:
        raise WorldError(f"{what}: expected 4 numbers (x, y, z, w), got {len(q)}")
    norm = math.sqrt(sum(float(v) * float(v) for v in q))
    if norm == 0.0:
        return (0.0, 0.0, 0.0, 1.0)
    return tuple(float(v) / norm for v in q)  # type: ignore[return-value]


class World:
    """A pybullet physics world built from a WorldConfig; ROS-free and deterministic.

    Attributes read by callers: ``config``, ``sim_time`` (seconds), ``step_count``, ``paused`` (the node's
    loop does not advance a paused world; ``step()`` always steps, like Gazebo's step while paused),
    ``rng`` (numpy Generator seeded from ``config.seed`` on every reset), ``client`` (the BulletClient).
    """

    def __init__(self, config: WorldConfig):
        config.validate()  # fills the kind's default models; raises ConfigError naming a bad key
        self.config = config
        with quiet_pybullet_output():
            self.client = bullet_client.BulletClient(pybullet.GUI if config.gui else pybullet.DIRECT)
        self.paused = False
        self.step_count = 0
        self.rng = np.random.default_rng(config.seed)
        self._bodies: Dict[str, int] = {}
        self._spawned: List[_Spawned] = []
        self._tmpdir = tempfile.TemporaryDirectory(prefix="bullet_sim_")
        self.reset()

    # ----------------------------------------------------------------------------------------- lifecycle
    @property
    def sim_time(self) -> float:
        """Simulated seconds since the last reset (exactly step_count * time_step)."""
        return self.step_count * self.config.time_step

    def reset(self, keep_time: bool = False) -> None:
        """Rebuild the start state: configured models at their start poses, plus spawned models at their spawn
        poses; re-seed. Deleted configured models come back. Sim time goes back to 0 unless ``keep_time``
        (Gazebo's reset_world keeps the clock running; the physics state is the same either way)."""
        c = self.client
        c.resetSimulation()
        c.setPhysicsEngineParameter(fixedTimeStep=self.config.time_step, deterministicOverlappingPairs=1)
        c.setGravity(0.0, 0.0, self.config.gravity)
        self.rng = np.random.default_rng(self.config.seed)
        if not keep_time:
            self.step_count = 0
        self._bodies = {}
        for model in self.config.models:
            self._load(model)
        for spawned in self._spawned:
            self._load(spawned.config, spawned.urdf_xml, spawned.orientation)
        self._on_reset()

    def close(self) -> None:
        """Disconnect the physics client."""
        try:
            self.client.disconnect()
        except Exception:  # already disconnected
            pass
        self._tmpdir.cleanup()

    def step(self, steps: int = 1) -> None:
        """Advance ``steps`` physics steps (ignores ``paused``)."""
        for _ in range(int(steps)):
            self._before_physics_step()
            self.client.stepSimulation()
            self.step_count += 1

    def advance(self) -> None:
        """Advance one control period (``config.control_period_steps`` physics steps)."""
        self.step(self.config.control_period_steps)

    # ------------------------------------------------------------------------------------------- models
    def model_names(self) -> List[str]:
        """Names of the models now in the world, in load order."""
        return list(self._bodies)

    def body_id(self, name: str) -> int:
        """pybullet body id of a model; WorldError naming it if unknown."""
        try:
            return self._bodies[name]
        except KeyError:
            raise WorldError(f"unknown model {name!r} (models: {', '.join(self._bodies) or 'none'})") from None

    def get_model_state(self, name: str) -> ModelState:
        """Base pose and twist of a model in the world frame."""
        body = self.body_id(name)
        position, orientation = self.base_frame(body)
        linear, angular = self.client.getBaseVelocity(body)
        return ModelState(tuple(position), tuple(orientation), tuple(linear), tuple(angular))

    def base_frame(self, body: int) -> Tuple[Vector3, Quaternion]:
        """World pose of a body's base link frame (the URDF root link), not of its centre of mass."""
        c = self.client
        com_position, com_orientation = c.getBasePositionAndOrientation(body)
        local_position, local_orientation = c.getDynamicsInfo(body, -1)[3:5]
        inv_position, inv_orientation = c.invertTransform(local_position, local_orientation)
        position, orientation = c.multiplyTransforms(com_position, com_orientation, inv_position, inv_orientation)
        return tuple(position), tuple(orientation)

    def set_model_state(self, name: str, position: Sequence[float], orientation: Sequence[float] = (0, 0, 0, 1),
                        linear_velocity: Sequence[float] = (0, 0, 0),
                        angular_velocity: Sequence[float] = (0, 0, 0)) -> None:
        """Teleport a model's base (and set its base velocity); joints keep their state."""
        body = self.body_id(name)
        check_finite(position, "position")
        check_finite(linear_velocity, "linear_velocity")
        check_finite(angular_velocity, "angular_velocity")
        quat = normalized_quaternion(orientation)
        local_position, local_orientation = self.client.getDynamicsInfo(body, -1)[3:5]
        com_position, com_orientation = self.client.multiplyTransforms(list(position), list(quat), local_position,
                                                                       local_orientation)
        self.client.resetBasePositionAndOrientation(body, com_position, com_orientation)
        self.client.resetBaseVelocity(body, list(linear_velocity), list(angular_velocity))

    def spawn_model(self, name: str, urdf_path: str = "", urdf_xml: str = "",
                    position: Sequence[float] = (0, 0, 0), orientation: Sequence[float] = (0, 0, 0, 1),
                    fixed_base: bool = False) -> int:
        """Load a new model from a URDF file or URDF text; it stays across resets until deleted. Returns its body id."""
        if not name:
            raise WorldError("model name is empty")
        if name in self._bodies:
            raise WorldError(f"model {name!r} already exists")
        check_finite(position, "position")
        quat = normalized_quaternion(orientation)
        if not urdf_xml and not urdf_path:
            raise WorldError(f"model {name!r}: neither model_xml nor urdf_path given")
        spec = _Spawned(ModelConfig(name=name, urdf=urdf_path or "<xml>", position=[float(v) for v in position],
                                    fixed_base=bool(fixed_base)), urdf_xml or None, quat)
        body = self._load(spec.config, spec.urdf_xml, quat)
        self._spawned.append(spec)
        return body

    def delete_model(self, name: str) -> None:
        """Remove a model (the robot model cannot be deleted); a deleted configured model returns on reset."""
        body = self.body_id(name)
        if name == self.config.robot_model:
            raise WorldError(f"model {name!r} is the robot and cannot be deleted")
        self.client.removeBody(body)
        del self._bodies[name]
        self._spawned = [s for s in self._spawned if s.config.name != name]

    def state_vector(self) -> np.ndarray:
        """All base states and joint states of all models as one float64 vector (for determinism checks)."""
        values: List[float] = []
        c = self.client
        for body in self._bodies.values():
            position, orientation = c.getBasePositionAndOrientation(body)
            linear, angular = c.getBaseVelocity(body)
            values += [*position, *orientation, *linear, *angular]
            for j in range(c.getNumJoints(body)):
                q, qd, _, _ = c.getJointState(body, j)
                values += [q, qd]
        return np.asarray(values, dtype=np.float64)

    # ------------------------------------------------------------------------------------- for subclasses
    def _on_reset(self) -> None:
        """Hook: called after every (re)load of the models."""

    def _before_physics_step(self) -> None:
        """Hook: called before every physics step (apply motor targets)."""

    def _load(self, model: ModelConfig, urdf_xml: Optional[str] = None,
              orientation: Optional[Quaternion] = None) -> int:
        if urdf_xml:
            path = os.path.join(self._tmpdir.name, f"{model.name}.urdf")
            with open(path, "w") as f:
                f.write(urdf_xml)
        else:
            path = resolve_urdf(model.urdf)
        quat = orientation if orientation is not None else self.client.getQuaternionFromEuler(model.rpy)
        try:
            with quiet_pybullet_output():
                body = self.client.loadURDF(path, model.position, quat, useFixedBase=model.fixed_base,
                                            flags=pybullet.URDF_USE_INERTIA_FROM_FILE)
        except pybullet.error as exc:
            raise WorldError(f"model {model.name!r}: cannot load URDF {model.urdf!r}: {exc}") from None
        self._bodies[model.name] = body
        return body
