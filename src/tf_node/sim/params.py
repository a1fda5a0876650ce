"""Reading a ros_control-style parameter tree (nested mappings, as ``rospy.get_param(ns)`` returns) with errors
that name the owner and the key. ROS-free.

    params = Params("arm_controller", rospy.get_param("arm_controller"))
    joints = params.get("joints", list)                     # required
    p_gain = params.sub("gains").sub("shoulder").get("p", float)
    rate = params.get("publish_rate", float, 50.0)          # optional with its default

A wrong or missing value raises :class:`ParamError` ("arm_controller: gains/shoulder/p: missing"), which the
world turns into a start-up failure naming the controller and the key, as controller_manager does.
"""
from __future__ import annotations

from typing import Any, List, Mapping

_REQUIRED = object()


class ParamError(ValueError):
    """A parameter that is missing or of the wrong kind; the message is ``owner: path/key: problem``."""


class Params:
    """A view of one mapping of a parameter tree, knowing its owner (for messages) and its path."""

    def __init__(self, owner: str, data: Any, path: str = ""):
        if data is None:
            data = {}
        if not isinstance(data, Mapping):
            raise ParamError(f"{owner}: {path.rstrip('/') or '(parameters)'}: expected a mapping, got {data!r}")
        self.owner = owner
        self.data = data
        self.path = path

    def where(self, key: str) -> str:
        return f"{self.path}{key}"

    def error(self, key: str, problem: str) -> ParamError:
        return ParamError(f"{self.owner}: {self.where(key)}: {problem}")

    def has(self, key: str) -> bool:
        return key in self.data

    def keys(self) -> List[str]:
        return list(self.data)

    def sub(self, key: str, required: bool = False) -> "Params":
        """The mapping under ``key`` (empty when absent, unless ``required``)."""
        if key not in self.data:
            if required:
                raise self.error(key, "missing")
            return Params(self.owner, {}, f"{self.path}{key}/")
        value = self.data[key]
        if not isinstance(value, Mapping):
            raise self.error(key, f"expected a mapping, got {value!r}")
        return Params(self.owner, value, f"{self.path}{key}/")

    def get(self, key: str, kind: type, default: Any = _REQUIRED) -> Any:
        """The value under ``key`` as ``kind`` (bool, int, float, str, list); ints are taken as floats, one string
        as a one-element list of strings (diff_drive_controller's ``left_wheel: name`` or ``[names]``)."""
        if key not in self.data:
            if default is _REQUIRED:
                raise self.error(key, "missing")
            return default
        value = self.data[key]
        if kind is float and isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
        if kind is int and isinstance(value, int) and not isinstance(value, bool):
            return value
        if kind is bool and isinstance(value, bool):
            return value
        if kind is str and isinstance(value, str):
            return value
        if kind is list:
            if isinstance(value, str):
                return [value]
            if isinstance(value, (list, tuple)):
                return list(value)
        names = {float: "a number", int: "an integer", bool: "true or false", str: "a string", list: "a list"}
        raise self.error(key, f"expected {names.get(kind, kind.__name__)}, got {value!r}")

    def floats(self, key: str, length: int, default: Any = _REQUIRED) -> List[float]:
        """A list of ``length`` numbers."""
        value = self.get(key, list, default)
        if value is default and default is not _REQUIRED:
            return value
        if len(value) != length or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
            raise self.error(key, f"expected {length} numbers, got {value!r}")
        return [float(v) for v in value]
