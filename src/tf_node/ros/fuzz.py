"""Fuzzed ROS messages for the fault suite and the soak: every field of a message class, one at a time.

``variants(MsgClass)`` yields ``(label, message)``: per float field NaN, +-inf, +-1e38; per integer field its
extremes; per variable-length array empty and 10,000 elements (of the bad floats, of 10 kB strings, of
default sub-messages); fixed-size float arrays all NaN / inf / 1e38; per string 10 kB; ``header.frame_id``
a wrong frame; plus one message with every float NaN. Messages stay serialisable (a fixed array keeps its
length), so they reach the subscriber as a real publisher would send them. No rospy: genpy classes only.
"""
from __future__ import annotations

import copy
from typing import Any, Iterator, List, Tuple

BAD_FLOATS = (float("nan"), float("inf"), float("-inf"), 1e38, -1e38)
LONG_ARRAY = 10000
LONG_STRING = "x" * 10240
WRONG_FRAME = "no_such_frame"
FLOATS = ("float32", "float64")
INTEGERS = {"int8": (-2 ** 7, 2 ** 7 - 1), "uint8": (0, 2 ** 8 - 1), "int16": (-2 ** 15, 2 ** 15 - 1),
            "uint16": (0, 2 ** 16 - 1), "int32": (-2 ** 31, 2 ** 31 - 1), "uint32": (0, 2 ** 32 - 1),
            "int64": (-2 ** 63, 2 ** 63 - 1), "uint64": (0, 2 ** 64 - 1), "byte": (-128, 127),
            "char": (0, 255), "bool": (False, True)}


def _message_class(type_name: str):
    import genpy.message

    return genpy.message.get_message_class(type_name)


def _array(type_name: str) -> Tuple[str, int]:
    """("float64", -1) for ``float64[]``, ("float64", 36) for ``float64[36]``, (type, 0) for no array."""
    if not type_name.endswith("]"):
        return type_name, 0
    base, _, size = type_name[:-1].partition("[")
    return base, int(size) if size else -1


def _paths(msg_class, prefix: Tuple = ()) -> Iterator[Tuple[Tuple, str]]:
    """(path, type) of every field, recursing into sub-messages (a path step is a name or an index)."""
    for name, type_name in zip(msg_class.__slots__, msg_class._slot_types):
        path = prefix + (name,)
        yield path, type_name
        base, size = _array(type_name)
        if size == 0 and base not in FLOATS and base not in INTEGERS and base not in ("string", "time", "duration"):
            yield from _paths(_message_class(base), path)
        elif size == -1 and base not in FLOATS and base not in INTEGERS and base != "string":
            # A variable array of messages: fuzz the fields of one element.
            yield from _paths(_message_class(base), path + (0,))


def _get(msg, path):
    for step in path:
        msg = msg[step] if isinstance(step, int) else getattr(msg, step)
    return msg


def _set(msg, path, value) -> None:
    parent = _get(msg, path[:-1])
    if isinstance(path[-1], int):
        parent[path[-1]] = value
    else:
        setattr(parent, path[-1], value)


def _base(msg_class, path, template=None) -> Any:
    """A copy of ``template`` (or a default message) where every array on ``path`` has the element the path
    indexes."""
    msg = copy.deepcopy(template) if template is not None else msg_class()
    for depth, step in enumerate(path):
        if isinstance(step, int):
            owner = _get(msg, path[:depth])
            if len(owner) > step:
                continue
            base, _ = _array(dict(zip(type(_get(msg, path[:depth - 1])).__slots__,
                                      type(_get(msg, path[:depth - 1]))._slot_types))[path[depth - 1]])
            owner.append(_message_class(base)())
    return msg


def _field_values(type_name: str, length: int = 0) -> List[Tuple[str, Any]]:
    """Bad values of a field; ``length``: the template's length of a variable array (its bad floats are also
    tried at that length, e.g. six NaN joint positions)."""
    base, size = _array(type_name)
    if size == 0:
        if base in FLOATS:
            return [(repr(v), v) for v in BAD_FLOATS]
        if base in INTEGERS:
            low, high = INTEGERS[base]
            return [(str(low), low), (str(high), high)]
        if base == "string":
            return [("10 kB string", LONG_STRING)]
        if base in ("time", "duration"):
            import genpy

            kind = genpy.Time if base == "time" else genpy.Duration
            return [("the latest representable", kind(2 ** 31 - 1, 999999999))]
        return []
    if base in FLOATS or base in INTEGERS:
        bad = list(BAD_FLOATS) if base in FLOATS else [INTEGERS[base][1]]
        if base in ("uint8", "char"):  # bytes (sensor_msgs/Image.data)
            filled = [("empty", b"")] if size == -1 else []
            return filled + ([("10,000 bytes", b"\xff" * LONG_ARRAY)] if size == -1 else [])
        values = []
        if size == -1:
            values.append(("empty", []))
            values += [(f"10,000 x {v!r}", [v] * LONG_ARRAY) for v in bad[:2]]
            if length:
                values += [(f"{length} x {v!r}", [v] * length) for v in bad]
        else:
            values += [(f"all {v!r}", [v] * size) for v in bad]
        return values
    if base == "string":
        if size == -1:
            return [("empty", []), ("10,000 strings", ["joint"] * LONG_ARRAY), ("one 10 kB string", [LONG_STRING])]
        return [("10 kB strings", [LONG_STRING] * size)]
    if size == -1:  # messages
        element = _message_class(base)
        return [("empty", []), ("10,000 elements", [element() for _ in range(LONG_ARRAY)])]
    return []


def variants(msg_class, template=None) -> Iterator[Tuple[str, Any]]:
    """Fuzzed messages of ``msg_class``, one bad field each (see the module docstring), each a copy of
    ``template`` if given (a valid message: then the bad value is what a receiver's checks must catch, not a
    missing joint name)."""
    all_nan = copy.deepcopy(template) if template is not None else msg_class()
    touched = False
    for path, type_name in _paths(msg_class):
        label = ".".join(str(step) for step in path)
        base = _base(msg_class, path, template)
        current = _get(base, path)
        length = len(current) if isinstance(current, (list, tuple)) else 0
        for value_label, value in _field_values(type_name, length):
            msg = _base(msg_class, path, template)
            _set(msg, path, copy.copy(value))
            yield f"{label} = {value_label}", msg
        if path[-1] == "frame_id" or path[-1] == "child_frame_id":
            msg = _base(msg_class, path, template)
            _set(msg, path, WRONG_FRAME)
            yield f"{label} = {WRONG_FRAME!r}", msg
        if type_name in FLOATS and not any(isinstance(step, int) for step in path):
            _set(all_nan, path, float("nan"))
            touched = True
    if touched:
        yield "every float = nan", all_nan
