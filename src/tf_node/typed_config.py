"""Typed configs from YAML mappings: one builder for tf_node's, the bullet worlds' and the studies' configs.

``from_mapping(Dataclass, mapping)`` builds nested dataclasses and checks every key against the type hints:
an unknown key, a missing required key or a value of the wrong type raises :class:`ConfigError` naming the
key by its dotted path (``ur10.camera.width``, ``models[0].name``). A nested dataclass given only in part
keeps its field's default for the keys not given (so ``OnlineStage(respawn_every_steps=0)`` as a field
default survives a YAML that sets only ``trials``).
"""
from __future__ import annotations

import dataclasses
import typing
from typing import Any, Dict, List, Mapping


class ConfigError(ValueError):
    """A configuration that cannot be used; the message names the key or file at fault."""


def from_mapping(cls: type, data: Any, where: str = "") -> Any:
    """Recursively build dataclass ``cls`` from a mapping."""
    if not isinstance(data, Mapping):
        raise ConfigError(f"{where.rstrip('.') or 'config'}: expected a mapping, got {type(data).__name__}")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise ConfigError(f"unknown key {where}{unknown[0]!s} (known keys: {', '.join(sorted(fields))})")
    kwargs = {}
    for name, f in fields.items():
        key = f"{where}{name}"
        if name not in data:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise ConfigError(f"missing required key {key}")
            continue
        value = data[name]
        if dataclasses.is_dataclass(hints[name]) and isinstance(value, Mapping):
            default = _default_of(f)
            if default is not None:
                value = merge(dataclasses.asdict(default), value)
        kwargs[name] = _convert(hints[name], value, key)
    return cls(**kwargs)


def _default_of(f: dataclasses.Field) -> Any:
    if f.default_factory is not dataclasses.MISSING:  # type: ignore[misc]
        return f.default_factory()  # type: ignore[misc]
    return None if f.default is dataclasses.MISSING else f.default


def merge(base: Mapping[str, Any], overrides: Mapping[str, Any]) -> Dict[str, Any]:
    """Nested merge of two mappings, ``overrides`` winning."""
    merged = dict(base)
    for key, value in overrides.items():
        if isinstance(value, Mapping) and isinstance(merged.get(key), Mapping):
            merged[key] = merge(merged[key], value)
        else:
            merged[key] = value
    return merged


def _convert(tp: Any, value: Any, key: str) -> Any:
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if tp is Any:
        return value
    if origin is typing.Union:  # Optional[X], or one of several types (Union[str, List[str]])
        if value is None and type(None) in args:
            return None
        choices = [a for a in args if a is not type(None)]
        for choice in choices[:-1]:
            try:
                return _convert(choice, value, key)
            except ConfigError:
                continue  # the next alternative may take it; the last one's error names the key
        return _convert(choices[-1], value, key)
    if origin in (list, List):
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{key}: expected a list, got {value!r}")
        return [_convert(args[0] if args else Any, v, f"{key}[{i}]") for i, v in enumerate(value)]
    if origin in (dict, Dict):
        if not isinstance(value, Mapping):
            raise ConfigError(f"{key}: expected a mapping, got {value!r}")
        return dict(value)
    if dataclasses.is_dataclass(tp):
        return from_mapping(tp, value if value is not None else {}, f"{key}.")
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{key}: expected true or false, got {value!r}")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{key}: expected an integer, got {value!r}")
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{key}: expected a number, got {value!r}")
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{key}: expected a string, got {value!r}")
        return value
    raise ConfigError(f"{key}: unsupported type {tp}")  # pragma: no cover
