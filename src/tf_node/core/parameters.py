"""The shared parameters: one published snapshot, versioned, that learners write and actors copy.

A learner updates its own working model and then *publishes*: the snapshot is overwritten under a lock and
the version counter goes up. An actor *refreshes* only when the version changed, copying the snapshot into
its own model under the same lock, so it never runs on a half-written tensor and never waits for a
learner's backward pass (the lock is held only for a memory copy).

With ``shared=True`` the snapshot, the version and the lock live in shared memory, so learner processes
(``torch.multiprocessing``, spawn) publish into the same store the actors in the main process read.
"""
from __future__ import annotations

import threading
import time
from typing import Iterable, List, Optional

import torch
from torch import nn


def _tensors(model: nn.Module) -> List[torch.Tensor]:
    # Buffers count too (a user model may have batch-norm statistics).
    return [t for t in list(model.parameters()) + list(model.buffers()) if t.is_floating_point()]


class ParameterStore:
    """The parameter server of the thesis's figure 2, in one flat tensor."""

    def __init__(self, model: nn.Module, shared: bool = False, mp_context=None):
        tensors = _tensors(model)
        self._sizes = [t.numel() for t in tensors]
        self.numel = sum(self._sizes)
        self._snapshot = torch.zeros(self.numel, dtype=torch.float32)
        self._version = torch.zeros(1, dtype=torch.int64)
        if shared:
            self._snapshot.share_memory_()
            self._version.share_memory_()
            self._lock = (mp_context or torch.multiprocessing.get_context("spawn")).Lock()
        else:
            self._lock = threading.Lock()
        self._write(tensors)
        self._make_views()

    def _make_views(self) -> None:
        # Actors read the version on every step: a numpy view of the (shared) counter is a plain load.
        self._version_view = self._version.numpy()

    def __getstate__(self):
        state = self.__dict__.copy()
        state.pop("_version_view")
        return state

    def __setstate__(self, state) -> None:
        self.__dict__.update(state)
        self._make_views()

    @property
    def version(self) -> int:
        """Number of publications so far (0 = the initial parameters)."""
        return int(self._version_view[0])

    def _write(self, tensors: Iterable[torch.Tensor]) -> None:
        offset = 0
        for tensor, size in zip(tensors, self._sizes):
            self._snapshot[offset:offset + size].copy_(tensor.detach().reshape(-1))
            offset += size

    def publish(self, model: nn.Module) -> int:
        """Make ``model``'s current parameters the new snapshot; returns the new version."""
        tensors = _tensors(model)
        with self._lock:
            self._write(tensors)
            self._version += 1
            return int(self._version[0])

    def publish_flat(self, flat: torch.Tensor, version: int) -> None:
        """Make ``flat`` (all tensors, one after the other) the snapshot at ``version``: a remote actor host
        storing what the learner host broadcast (:mod:`tf_node.remote`); its actors refresh as from a learner."""
        with self._lock:
            self._snapshot.copy_(flat.reshape(-1))
            self._version[0] = version

    def read_flat(self, flat: torch.Tensor) -> int:
        """Copy the snapshot into one flat tensor (a :class:`ParameterClient`'s buffer); returns the version."""
        with self._lock:
            flat.copy_(self._snapshot)
            return int(self._version[0])

    def try_read_flat(self, flat: torch.Tensor) -> Optional[int]:
        """:meth:`read_flat` if the lock is free right now, else None (a learner is publishing)."""
        if not self._lock.acquire(False):
            return None
        try:
            flat.copy_(self._snapshot)
            return int(self._version[0])
        finally:
            self._lock.release()

    def read_into(self, model: nn.Module) -> int:
        """Copy the snapshot into ``model``; returns the version copied."""
        tensors = _tensors(model)
        with self._lock, torch.no_grad():
            offset = 0
            for tensor, size in zip(tensors, self._sizes):
                tensor.copy_(self._snapshot[offset:offset + size].view_as(tensor))
                offset += size
            return int(self._version[0])

    def set_version(self, version: int) -> None:
        """Restore the counter (after loading a checkpoint)."""
        with self._lock:
            self._version[0] = version


class ParameterClient:
    """All an actor knows about parameters (Acme's VariableClient): a local model refreshed from the store.

    ``maybe_refresh()`` checks the version at most every ``update_period_steps`` calls and
    ``update_period_s`` seconds; reading the version is a single shared-memory load, so checking every step
    costs nothing measurable.
    """

    def __init__(self, store: ParameterStore, model: nn.Module, update_period_steps: int = 1,
                 update_period_s: float = 0.0, clock=time.monotonic):
        self.store = store
        self.model = model
        self.update_period_steps = max(1, int(update_period_steps))
        self.update_period_s = max(0.0, float(update_period_s))
        self.clock = clock
        self._last_refresh = clock()
        self._flat = _flatten(model)
        if self._flat.numel() != store.numel:
            raise ValueError(f"model has {self._flat.numel()} parameters, the store {store.numel}")
        self.version = store.read_flat(self._flat)
        self._calls = 0

    def maybe_refresh(self) -> bool:
        self._calls += 1
        if self._calls % self.update_period_steps:
            return False
        if self.store.version == self.version:
            return False
        if self.update_period_s:
            now = self.clock()
            if now - self._last_refresh < self.update_period_s:
                return False
        # Never wait for a learner that holds the lock (it may be preempted mid-publish): next step then.
        version = self.store.try_read_flat(self._flat)
        if version is None:
            return False
        self.version = version
        self._last_refresh = self.clock() if self.update_period_s else self._last_refresh
        return True

    def refresh(self) -> None:
        self.version = self.store.read_flat(self._flat)
        self._last_refresh = self.clock()


def _flatten(model: nn.Module) -> torch.Tensor:
    """Re-point the model's floating tensors into one flat buffer, so a refresh is a single copy."""
    tensors = _tensors(model)
    device = tensors[0].device if tensors else torch.device("cpu")
    flat = torch.zeros(sum(t.numel() for t in tensors), dtype=torch.float32, device=device)
    offset = 0
    with torch.no_grad():
        for tensor in tensors:
            size = tensor.numel()
            view = flat[offset:offset + size].view_as(tensor)
            view.copy_(tensor)
            tensor.data = view
            offset += size
    return flat


def clone_model(model: nn.Module, device: Optional[str] = None) -> nn.Module:
    """An independent copy (for an actor), in eval mode, without gradients."""
    import copy

    copied = copy.deepcopy(model)
    if device is not None:
        copied = copied.to(device)
    copied.eval()
    for parameter in copied.parameters():
        parameter.requires_grad_(False)
    return copied
