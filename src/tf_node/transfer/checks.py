"""What a transfer function returns, made a tensor the model can take, or a rejected sample.

An actor step runs these twice (the input, the target or action), so they are written for a few numbers:
a float32 CPU tensor passes through as it is, and the finiteness check picks the cheapest test for the size.
A value that is not a tensor, has the wrong shape or holds NaN or inf raises
:class:`~tf_node.core.actor.SampleRejected` with the function's label, and the sample is dropped.
"""
from __future__ import annotations

import math
from typing import Any, Dict, Tuple

import numpy as np
import torch

from tf_node.core.actor import SampleRejected
from tf_node.core.replay import few_numbers


def as_tensor(value: Any, what: str) -> torch.Tensor:
    if isinstance(value, torch.Tensor):
        # On the CPU: the replay memory stores through numpy views, and the actor moves inputs to the device.
        if value.is_cpu and not value.requires_grad and value.dtype == torch.float32:
            return value  # what detach().cpu() would return a view of: skip the two calls (0.5 us)
        tensor = value.detach().cpu()
        return tensor if tensor.dtype == torch.float32 else tensor.float()
    try:
        return torch.as_tensor(np.asarray(value, dtype=np.float32))
    except (TypeError, ValueError) as error:
        raise SampleRejected("not_a_tensor", f"{what} returned {type(value).__name__}, not a tensor: {error}")


_ZEROS: Dict[int, np.ndarray] = {}


def _all_finite(array: np.ndarray) -> bool:
    """No NaN and no inf in a float32 array: its dot product with zeros is 0 exactly when every element is
    finite (0 * inf and 0 * NaN are NaN), never overflows, and is one BLAS call: 0.3 us for 3 floats against
    1.2 us for ``np.isfinite(array).all()``."""
    flat = array.reshape(-1)
    zeros = _ZEROS.get(flat.size)
    if zeros is None:
        zeros = _ZEROS.setdefault(flat.size, np.zeros(flat.size, dtype=np.float32))
    return math.isfinite(flat.dot(zeros))


def check(tensor: torch.Tensor, shape: Tuple[int, ...], label: str, what: str) -> torch.Tensor:
    """``tensor`` if it has ``shape`` and only finite values; ``label`` and ``what`` name it in the error (the
    message is built only then: this runs twice per actor step)."""
    if tensor.shape != shape:
        raise SampleRejected("wrong_shape", f"{label} {what} has shape {tuple(tensor.shape)}, the model needs {shape}")
    if not tensor.is_cpu:
        finite = bool(torch.isfinite(tensor).all())
    elif few_numbers(shape):
        # Python floats (inf and NaN survive tolist), 0.4 us
        finite = all(map(math.isfinite, tensor.tolist()))
    else:
        finite = _all_finite(tensor.numpy())
    if not finite:
        raise SampleRejected("not_finite", f"{label} {what} holds NaN or inf")
    return tensor


def is_number_list(value: Any) -> bool:
    return isinstance(value, list) and all(isinstance(v, (int, float)) for v in value)
