"""The replay memory: a bounded ring of (inputs, target) samples with uniform random mini-batches.

Storage is preallocated tensors, one per model input plus the target, so that with ``shared=True`` the
memory lives in shared memory and learner processes sample from what the actors in the main process
insert. A single lock guards each insert and each sample; both are a few tensor copies.
"""
from __future__ import annotations

import threading
from typing import Dict, List, Optional, Sequence, Tuple

import torch

Batch = Tuple[List[torch.Tensor], torch.Tensor]


FEW_NUMBERS = 64
"""A sample of one dimension and up to this many numbers goes through Python floats, not numpy: the actor's
finite check (transfer layer) and its replay insert (here). For a few numbers the floats are faster, and
they leave no numpy or BLAS code to bring back into the caches after the world node ran on the core."""


def few_numbers(shape: Sequence[int]) -> bool:
    return len(shape) == 1 and shape[0] <= FEW_NUMBERS


class ReplayMemory:
    """Capacity-bounded experience store; the oldest sample is dropped when full."""

    # Counters in one int64 tensor so that they are shared with learner processes too.
    INSERTED, SAMPLED, DROPPED, SIZE, CURSOR = range(5)

    def __init__(self, input_shapes: Sequence[Sequence[int]], target_shape: Sequence[int], capacity: int,
                 min_size: int = 0, shared: bool = False, mp_context=None):
        if capacity < 1:
            raise ValueError(f"replay capacity must be >= 1, got {capacity}")
        self.capacity = int(capacity)
        self.min_size = int(min_size)
        self.input_shapes = [tuple(s) for s in input_shapes]
        self.target_shape = tuple(target_shape)
        self._inputs = [torch.zeros((self.capacity, *shape)) for shape in self.input_shapes]
        self._target = torch.zeros((self.capacity, *self.target_shape))
        self._counters = torch.zeros(5, dtype=torch.int64)
        if shared:
            for tensor in self._inputs + [self._target, self._counters]:
                tensor.share_memory_()
            self._lock = (mp_context or torch.multiprocessing.get_context("spawn")).Lock()
        else:
            self._lock = threading.Lock()
        self._make_views()

    def _make_views(self) -> None:
        # numpy views of the same (possibly shared) memory: an insert is a few array stores instead of a
        # dozen small tensor operations (about 20 us less per actor step, measured in the benchmark).
        self._counts = self._counters.numpy()
        self._input_arrays = [store.numpy() for store in self._inputs]
        self._target_array = self._target.numpy()
        # A few numbers in one dimension are stored from a Python list (0.5 us) rather than a numpy view of
        # the tensor (0.9 us); float32 -> float -> float32 is exact.
        self._input_small = [few_numbers(shape) for shape in self.input_shapes]
        self._target_small = few_numbers(self.target_shape)

    def __getstate__(self) -> Dict:
        # Pickled into a learner process: send the tensors (shared by handle), rebuild the views there.
        state = self.__dict__.copy()
        for key in ("_counts", "_input_arrays", "_target_array", "_input_small", "_target_small"):
            state.pop(key)
        return state

    def __setstate__(self, state: Dict) -> None:
        self.__dict__.update(state)
        self._make_views()

    def __len__(self) -> int:
        return int(self._counts[self.SIZE])

    @property
    def ready(self) -> bool:
        """Enough samples for learning to start (``min_size``)."""
        return len(self) >= max(1, self.min_size)

    def counts(self) -> Dict[str, int]:
        inserted, sampled, dropped, size, _ = (int(c) for c in self._counts)
        return {"size": size, "capacity": self.capacity,
                "inserted": inserted, "sampled": sampled, "dropped": dropped}

    def add(self, inputs: Sequence[torch.Tensor], target: torch.Tensor) -> None:
        """Store one sample (no batch dimension); shapes were checked by the transfer layer."""
        with self._lock:
            self._insert(inputs, target)

    def try_add_many(self, samples: Sequence[Tuple[Sequence[torch.Tensor], torch.Tensor]]) -> bool:
        """Store ``samples`` only if the lock is free right now; False (nothing stored) if a learner holds it.

        The actor's path: a learner process that is preempted while holding the lock (sampling) must not
        stall the control loop for a time slice; the actor keeps the samples and tries again next step.
        """
        if not self._lock.acquire(False):
            return False
        try:
            for inputs, target in samples:
                self._insert(inputs, target)
        finally:
            self._lock.release()
        return True

    def _insert(self, inputs: Sequence[torch.Tensor], target: torch.Tensor) -> None:
        counts = self._counts
        slot = int(counts[self.CURSOR])
        for array, small, value in zip(self._input_arrays, self._input_small, inputs):
            array[slot] = value.tolist() if small else value.numpy()
        self._target_array[slot] = target.tolist() if self._target_small else target.numpy()
        counts[self.CURSOR] = (slot + 1) % self.capacity
        counts[self.INSERTED] += 1
        if counts[self.SIZE] == self.capacity:
            counts[self.DROPPED] += 1
        else:
            counts[self.SIZE] += 1

    def sample(self, batch_size: int, generator: Optional[torch.Generator] = None) -> Batch:
        """A uniform random mini-batch (with replacement) of copies; raises if the memory is empty."""
        with self._lock:
            size = len(self)
            if size == 0:
                raise RuntimeError("cannot sample from an empty replay memory")
            index = torch.randint(size, (batch_size,), generator=generator)
            batch = ([store.index_select(0, index) for store in self._inputs], self._target.index_select(0, index))
            self._counts[self.SAMPLED] += batch_size
            return batch

    def state_dict(self) -> Dict[str, torch.Tensor]:
        """Contents in insertion order (oldest first), for checkpoints."""
        with self._lock:
            size, cursor = len(self), int(self._counters[self.CURSOR])
            order = torch.arange(cursor - size, cursor) % self.capacity
            state = {f"input_{i}": store.index_select(0, order) for i, store in enumerate(self._inputs)}
            state["target"] = self._target.index_select(0, order)
            state["counters"] = self._counters.clone()
            return state

    def load_state_dict(self, state: Dict[str, torch.Tensor]) -> None:
        target = state["target"]
        inputs = [state[f"input_{i}"] for i in range(len(self._inputs))]
        for i, (value, shape) in enumerate(zip(inputs, self.input_shapes)):
            if tuple(value.shape[1:]) != shape:
                raise ValueError(f"checkpoint replay input_{i} has shape {tuple(value.shape[1:])}, memory {shape}")
        if tuple(target.shape[1:]) != self.target_shape:
            raise ValueError(f"checkpoint replay target has shape {tuple(target.shape[1:])}, memory {self.target_shape}")
        keep = min(len(target), self.capacity)
        with self._lock:
            for store, value in zip(self._inputs, inputs):
                store[:keep].copy_(value[len(value) - keep:])
            self._target[:keep].copy_(target[len(target) - keep:])
            self._counters.copy_(state["counters"])
            # Slots 0..keep-1 now hold the samples oldest first; the next insert overwrites the oldest.
            self._counters[self.SIZE] = keep
            self._counters[self.CURSOR] = keep % self.capacity
