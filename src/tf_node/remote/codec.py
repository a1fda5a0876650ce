"""Replay rows and parameter tensors to the fields of tf_node/Experience and tf_node/Parameters, and back.

ROS-free: the functions read and write attributes of any object with the message's fields (the generated
classes, or a ``types.SimpleNamespace`` in unit tests). With ``rospy.numpy_msg`` the float32[] fields are
numpy arrays on both sides, so a 4.76 M-parameter model is one buffer copy, not 4.76 M Python floats.
"""
from __future__ import annotations

import dataclasses
from typing import Any, List, Sequence, Tuple

import numpy as np
import torch
from torch import nn

from tf_node.core.learner import all_finite

# Why an experience batch was dropped (the learner host counts them by reason and host).
WRONG_FIELDS, WRONG_SHAPE, NOT_FINITE, UNKNOWN_VERSION = "wrong_fields", "wrong_shape", "not_finite", "unknown_version"
OUT_OF_RANGE = "out_of_range"
DROP_REASONS = (WRONG_FIELDS, WRONG_SHAPE, NOT_FINITE, UNKNOWN_VERSION, OUT_OF_RANGE)

RL_RANGES = {"action": (-1.0, 1.0), "terminal": (0.0, 1.0)}
"""An RL rule's replay columns with a fixed range: the actors store the action in [-1, 1] (before the
scaling to the bounds) and ``terminal`` as 0 or 1. A batch outside them comes from a sender that scales
differently (another version of the code): learning on it would be silently wrong."""


class BatchRejected(Exception):
    """An experience batch the learner host cannot use; ``reason`` is one of :data:`DROP_REASONS`."""

    def __init__(self, reason: str, detail: str):
        super().__init__(f"{reason}: {detail}")
        self.reason = reason
        self.detail = detail


class ParametersRefused(ValueError):
    """A parameter message that does not fit this host's model; the message names the tensor."""


# -- experience ---------------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class RowLayout:
    """The replay's columns: names and numbers per row, in order (``ReplayMemory.fields`` flattened)."""

    names: Tuple[str, ...]
    shapes: Tuple[Tuple[int, ...], ...]

    @classmethod
    def of(cls, fields: Sequence[Tuple[str, Sequence[int]]]) -> "RowLayout":
        return cls(tuple(name for name, _ in fields), tuple(tuple(shape) for _, shape in fields))

    @property
    def numels(self) -> Tuple[int, ...]:
        return tuple(int(np.prod(shape)) if shape else 1 for shape in self.shapes)

    @property
    def width(self) -> int:
        return sum(self.numels)


def pack_rows(layout: RowLayout, rows: Sequence[Sequence[torch.Tensor]], msg: Any) -> Any:
    """Fill ``msg``'s fields, rows and data from replay rows (a tensor per field, no batch dimension)."""
    data = np.empty((len(rows), layout.width), dtype=np.float32)
    for i, row in enumerate(rows):
        offset = 0
        for value, numel in zip(row, layout.numels):
            data[i, offset:offset + numel] = value.reshape(-1).numpy()
            offset += numel
    msg.fields = list(layout.names)
    msg.numels = np.asarray(layout.numels, dtype=np.uint32)  # numpy_msg writes uint32[] as one buffer
    msg.rows = len(rows)
    msg.data = data.reshape(-1)
    return msg


def unpack_rows(layout: RowLayout, msg: Any) -> List[np.ndarray]:
    """The columns of an experience batch (arrays of rows x numbers), checked against ``layout``; raises
    :class:`BatchRejected` for other fields, a length that does not add up, or NaN / inf."""
    fields, numels = tuple(msg.fields), tuple(int(n) for n in msg.numels)
    if fields != layout.names:
        raise BatchRejected(WRONG_FIELDS, f"fields {list(fields)}, this replay holds {list(layout.names)}")
    if numels != layout.numels:
        wrong = next(i for i, (a, b) in enumerate(zip(numels, layout.numels)) if a != b) \
            if len(numels) == len(layout.numels) else 0
        raise BatchRejected(WRONG_SHAPE, f"{layout.names[wrong]} has {numels[wrong] if numels else '?'} numbers "
                                         f"per row, this replay {layout.numels[wrong]} (shape {layout.shapes[wrong]})")
    data = np.asarray(msg.data, dtype=np.float32)
    rows = int(msg.rows)
    if data.size != rows * layout.width:
        raise BatchRejected(WRONG_SHAPE, f"{data.size} numbers for {rows} rows of {layout.width}")
    if not all_finite(data):
        raise BatchRejected(NOT_FINITE, f"NaN or inf among {rows} rows")
    block = data.reshape(rows, layout.width)
    columns, offset = [], 0
    for numel in layout.numels:
        columns.append(block[:, offset:offset + numel])
        offset += numel
    return columns


def check_ranges(layout: RowLayout, columns: Sequence[np.ndarray]) -> None:
    """Raise :class:`BatchRejected` (``out_of_range``) when a column of :data:`RL_RANGES` leaves its range, or
    ``terminal`` holds anything but 0 and 1. Columns of other names (a supervised replay's) are not checked."""
    for name, column in zip(layout.names, columns):
        if name not in RL_RANGES:
            continue
        low, high = RL_RANGES[name]
        if column.size and (column.min() < low - 1e-6 or column.max() > high + 1e-6):
            raise BatchRejected(OUT_OF_RANGE, f"{name} spans [{column.min():.4g}, {column.max():.4g}], outside "
                                              f"[{low:g}, {high:g}] (scaled actions sent instead of [-1, 1] ones?)")
        if name == "terminal" and not np.all((column == 0.0) | (column == 1.0)):
            raise BatchRejected(OUT_OF_RANGE, "terminal holds values other than 0 and 1")


# -- parameters ---------------------------------------------------------------------------------------------
def tensor_layout(model: nn.Module) -> List[Tuple[str, Tuple[int, ...]]]:
    """(name, shape) of the tensors a ParameterStore snapshot holds, in its order (floating parameters, then
    floating buffers: ``core.parameters._tensors``)."""
    named = list(model.named_parameters()) + list(model.named_buffers())
    return [(name, tuple(tensor.shape)) for name, tensor in named if tensor.is_floating_point()]


def pack_parameters(layout: Sequence[Tuple[str, Tuple[int, ...]]], flat: np.ndarray, version: int, run_id: str,
                    published_wall: float, msg: Any) -> Any:
    msg.run_id = run_id
    msg.version = int(version)
    msg.published_wall = float(published_wall)
    msg.names = [name for name, _ in layout]
    msg.ndims = np.asarray([len(shape) for _, shape in layout], dtype=np.uint32)
    msg.dims = np.asarray([int(d) for _, shape in layout for d in shape], dtype=np.uint32)
    msg.data = flat
    return msg


def unpack_parameters(layout: Sequence[Tuple[str, Tuple[int, ...]]], msg: Any) -> np.ndarray:
    """The flat snapshot of a parameter message, checked tensor by tensor against this host's model; raises
    :class:`ParametersRefused` naming the first tensor that differs (missing, extra, other shape) or NaN."""
    names, ndims, dims = list(msg.names), [int(n) for n in msg.ndims], [int(d) for d in msg.dims]
    if len(ndims) != len(names) or sum(ndims) != len(dims):
        raise ParametersRefused(f"version {msg.version}: {len(names)} names, {len(ndims)} ranks and {len(dims)} "
                                f"dimensions do not describe one list of tensors")
    theirs, offset = {}, 0
    for name, rank in zip(names, ndims):
        theirs[name] = tuple(dims[offset:offset + rank])
        offset += rank
    for name, shape in layout:
        if name not in theirs:
            raise ParametersRefused(f"version {msg.version}: tensor {name} {shape} is missing from the message")
        if theirs[name] != shape:
            raise ParametersRefused(f"version {msg.version}: tensor {name} is {theirs[name]} in the message, "
                                    f"{shape} in this host's model (model.hidden or model.kwargs differ?)")
    extra = [name for name in names if name not in dict(layout)]
    if extra:
        raise ParametersRefused(f"version {msg.version}: tensor {extra[0]} {theirs[extra[0]]} is not in this "
                                f"host's model")
    if names != [name for name, _ in layout]:
        raise ParametersRefused(f"version {msg.version}: tensors in another order than this host's model "
                                f"({names[:3]}...)")
    data = np.asarray(msg.data, dtype=np.float32)
    expected = sum(int(np.prod(shape)) if shape else 1 for _, shape in layout)
    if data.size != expected:
        raise ParametersRefused(f"version {msg.version}: {data.size} numbers for tensors of {expected}")
    if not all_finite(data):
        bad, offset = "?", 0
        for name, shape in layout:
            size = int(np.prod(shape)) if shape else 1
            if not all_finite(data[offset:offset + size]):
                bad = name
                break
            offset += size
        raise ParametersRefused(f"version {msg.version}: tensor {bad} holds NaN or inf")
    return data


def message_bytes(msg: Any) -> int:
    """Serialised size of a genpy message (what goes over TCPROS, less its 4-byte length prefix)."""
    import io

    buffer = io.BytesIO()
    serialize = getattr(msg, "serialize_numpy", None)
    if serialize is not None and isinstance(getattr(msg, "data", None), np.ndarray):
        serialize(buffer, np)
    else:
        msg.serialize(buffer)
    return buffer.tell()
