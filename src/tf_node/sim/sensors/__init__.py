"""The simulator's sensors, ROS-free: ``camera``, ``depth_camera``, ``laser`` (``ray``, ``gpu_ray``), ``imu``,
``contact`` (``bumper``), ``p3d`` (``ground_truth``), ``pose``, each a :class:`Sensor` on a :class:`Mount` (see base.py for the contract).

    sensor = build_sensor("front_laser", "laser", Params("sensor 'front_laser'", {"samples": 360}), mount,
                          sensor_rng(seed, "front_laser"), gravity=(0, 0, -9.81), name_of=world.collision_name)

Importing this package registers every type in ``SENSOR_TYPES``.
"""
from __future__ import annotations

import inspect
from typing import Any, Mapping, Union

import numpy as np

from .base import SENSOR_TYPES, Mount, ParamError, Params, Sensor, SensorError, register, sensor_rng
from .camera import CameraSensor, DepthCameraSensor, PinholeOptics
from .contact import ContactSensor
from .imu import ImuSensor
from .laser import LaserSensor
from .p3d import P3dSensor, PoseSensor


def build_sensor(name: str, type_name: str, params: Union[Params, Mapping[str, Any], None], mount: Mount,
                 rng: np.random.Generator, **context: Any) -> Sensor:
    """The sensor ``name`` of type ``type_name``. ``context`` holds the world's facts a type may take as
    keyword arguments (``gravity`` for the IMU, ``name_of`` for the contact sensor); each type gets those it
    names, so the world passes the same context to every sensor. A bad type or parameter raises SensorError
    naming the sensor (and the key; for a type, the known ones)."""
    cls = SENSOR_TYPES.get(type_name)
    if cls is None:
        raise SensorError(f"sensor {name!r}: type: unknown sensor type {type_name!r} "
                          f"(known: {', '.join(sorted(SENSOR_TYPES))})")
    accepted = {p.name for p in inspect.signature(cls.__init__).parameters.values()
                if p.kind is inspect.Parameter.KEYWORD_ONLY}
    try:
        if not isinstance(params, Params):
            params = Params(f"sensor {name!r}", params)
        return cls(name, params, mount, rng, **{k: v for k, v in context.items() if k in accepted})
    except ParamError as exc:
        message = str(exc)
        raise SensorError(message if name in message else f"sensor {name!r}: {message}") from None


__all__ = ["SENSOR_TYPES", "CameraSensor", "ContactSensor", "DepthCameraSensor", "ImuSensor", "LaserSensor", "Mount",
           "P3dSensor", "PoseSensor", "ParamError", "Params", "PinholeOptics", "Sensor", "SensorError", "build_sensor", "register",
           "sensor_rng"]
