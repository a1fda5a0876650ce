"""The replay memory: a bounded ring of samples with uniform random mini-batches.

A sample is a row of named columns that the learning rule lays out (``Algorithm.replay_fields``):
``input_0.., target`` for supervised learning, ``obs_0.., action, reward, next_obs_0.., terminal`` for the
RL rules' transitions. Storage is one preallocated tensor per column, so that with ``shared=True`` the
memory lives in shared memory and learner processes sample from what the actors in the main process
insert. A single lock guards each insert and each sample; both are a few tensor copies.
"""
from __future__ import annotations

import threading
from typing import Dict, List, Optional, Sequence, Tuple

import torch

Batch = Tuple[List[torch.Tensor], torch.Tensor]
Row = Sequence[torch.Tensor]
"""One sample: a tensor per column, in the memory's field order, without a batch dimension."""


FEW_NUMBERS = 64
"""A sample of one dimension and up to this many numbers goes through Python floats, not numpy: the actor's
finite check (transfer layer) and its replay insert (here). For a few numbers the floats are faster, and
they leave no numpy or BLAS code to bring back into the caches after the world node ran on the core."""


def few_numbers(shape: Sequence[int]) -> bool:
    return len(shape) == 1 and shape[0] <= FEW_NUMBERS


def supervised_fields(input_shapes: Sequence[Sequence[int]], target_shape: Sequence[int]):
    return [(f"input_{i}", tuple(s)) for i, s in enumerate(input_shapes)] + [("target", tuple(target_shape))]


class ReplayMemory:
    """Capacity-bounded experience store; the oldest sample is dropped when full.

    ``ReplayMemory(input_shapes, target_shape, capacity)`` holds supervised pairs;
    :meth:`with_fields` any row layout (an RL rule's transitions)."""

    # Counters in one int64 tensor so that they are shared with learner processes too.
    INSERTED, SAMPLED, DROPPED, SIZE, CURSOR = range(5)

    def __init__(self, input_shapes: Sequence[Sequence[int]], target_shape: Sequence[int], capacity: int,
                 min_size: int = 0, shared: bool = False, mp_context=None, fields=None):
        if capacity < 1:
            raise ValueError(f"replay capacity must be >= 1, got {capacity}")
        self.capacity = int(capacity)
        self.min_size = int(min_size)
        self.fields = [(name, tuple(shape)) for name, shape in
                       (fields if fields is not None else supervised_fields(input_shapes, target_shape))]
        self._columns = [torch.zeros((self.capacity, *shape)) for _, shape in self.fields]
        self._counters = torch.zeros(5, dtype=torch.int64)
        if shared:
            for tensor in self._columns + [self._counters]:
                tensor.share_memory_()
            self._lock = (mp_context or torch.multiprocessing.get_context("spawn")).Lock()
        else:
            self._lock = threading.Lock()
        self._make_views()

    @classmethod
    def with_fields(cls, fields: Sequence[Tuple[str, Sequence[int]]], capacity: int, min_size: int = 0,
                    shared: bool = False, mp_context=None) -> "ReplayMemory":
        return cls([], [], capacity, min_size, shared, mp_context, fields=fields)

    def _make_views(self) -> None:
        # numpy views of the same (possibly shared) memory: an insert is a few array stores instead of a
        # dozen small tensor operations (about 20 us less per actor step, measured in the benchmark).
        self._counts = self._counters.numpy()
        self._arrays = [store.numpy() for store in self._columns]
        # A few numbers in one dimension are stored from a Python list (0.5 us) rather than a numpy view of
        # the tensor (0.9 us); float32 -> float -> float32 is exact.
        self._small = [few_numbers(shape) for _, shape in self.fields]

    def __getstate__(self) -> Dict:
        # Pickled into a learner process: send the tensors (shared by handle), rebuild the views there.
        state = self.__dict__.copy()
        for key in ("_counts", "_arrays", "_small"):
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

    @property
    def inserted(self) -> int:
        """Samples inserted since the start (a shared-memory load: learners pace themselves with it)."""
        return int(self._counts[self.INSERTED])

    def counts(self) -> Dict[str, int]:
        inserted, sampled, dropped, size, _ = (int(c) for c in self._counts)
        return {"size": size, "capacity": self.capacity,
                "inserted": inserted, "sampled": sampled, "dropped": dropped}

    def add(self, inputs: Sequence[torch.Tensor], target: torch.Tensor) -> None:
        """Store one supervised sample (no batch dimension); shapes were checked by the transfer layer."""
        self.add_row((*inputs, target))

    def add_row(self, row: Row) -> None:
        """Store one row (a tensor per field, in order)."""
        with self._lock:
            self._insert(row)

    def try_add_many(self, rows: Sequence[Row]) -> bool:
        """Store ``rows`` only if the lock is free right now; False (nothing stored) if a learner holds it.

        The actor's path: a learner process that is preempted while holding the lock (sampling) must not
        stall the control loop for a time slice; the actor keeps the rows and tries again next step.
        """
        if not self._lock.acquire(False):
            return False
        try:
            for row in rows:
                self._insert(row)
        finally:
            self._lock.release()
        return True

    def add_block(self, columns: Sequence["np.ndarray"]) -> int:
        """Store n rows given column by column (arrays of n x the field's numbers, float32), in a few slice
        copies: the learner host's path for remote experience batches (:mod:`tf_node.remote`). Returns n."""
        count = len(columns[0])
        if count == 0:
            return 0
        if count > self.capacity:  # only the newest capacity rows would survive anyway
            columns = [column[count - self.capacity:] for column in columns]
            dropped_early, count = count - self.capacity, self.capacity
        else:
            dropped_early = 0
        with self._lock:
            counts = self._counts
            # Rows cut off above still move the cursor, so the ring ends where row-by-row inserts leave it.
            cursor = (int(counts[self.CURSOR]) + dropped_early) % self.capacity
            first = min(count, self.capacity - cursor)  # up to the ring's end, then from slot 0
            for array, column in zip(self._arrays, columns):
                flat = array.reshape(self.capacity, -1)
                flat[cursor:cursor + first] = column[:first]
                flat[:count - first] = column[first:]
            counts[self.CURSOR] = (cursor + count) % self.capacity
            counts[self.INSERTED] += count + dropped_early
            size = int(counts[self.SIZE])
            grown = min(self.capacity, size + count)
            counts[self.DROPPED] += size + count - grown + dropped_early
            counts[self.SIZE] = grown
        return count + dropped_early

    def _insert(self, row: Row) -> None:
        counts = self._counts
        slot = int(counts[self.CURSOR])
        for array, small, value in zip(self._arrays, self._small, row):
            array[slot] = value.tolist() if small else value.numpy()
        counts[self.CURSOR] = (slot + 1) % self.capacity
        counts[self.INSERTED] += 1
        if counts[self.SIZE] == self.capacity:
            counts[self.DROPPED] += 1
        else:
            counts[self.SIZE] += 1

    def sample_columns(self, batch_size: int, generator: Optional[torch.Generator] = None) -> List[torch.Tensor]:
        """A uniform random mini-batch (with replacement): one tensor per field, copies; raises if empty."""
        with self._lock:
            size = len(self)
            if size == 0:
                raise RuntimeError("cannot sample from an empty replay memory")
            index = torch.randint(size, (batch_size,), generator=generator)
            batch = [store.index_select(0, index) for store in self._columns]
            self._counts[self.SAMPLED] += batch_size
            return batch

    def sample(self, batch_size: int, generator: Optional[torch.Generator] = None) -> Batch:
        """A supervised mini-batch: (inputs, target), the last column being the target."""
        columns = self.sample_columns(batch_size, generator)
        return columns[:-1], columns[-1]

    def state_dict(self) -> Dict[str, torch.Tensor]:
        """Contents in insertion order (oldest first), one entry per field name, for checkpoints."""
        with self._lock:
            size, cursor = len(self), int(self._counters[self.CURSOR])
            order = torch.arange(cursor - size, cursor) % self.capacity
            state = {name: store.index_select(0, order) for (name, _), store in zip(self.fields, self._columns)}
            state["counters"] = self._counters.clone()
            return state

    def load_state_dict(self, state: Dict[str, torch.Tensor]) -> None:
        for name, shape in self.fields:
            if name not in state:
                raise ValueError(f"checkpoint replay has no {name!r} (it holds {sorted(k for k in state if k != 'counters')})")
            if tuple(state[name].shape[1:]) != shape:
                raise ValueError(f"checkpoint replay {name} has shape {tuple(state[name].shape[1:])}, memory {shape}")
        values = [state[name] for name, _ in self.fields]
        lengths = {len(v) for v in values}
        if len(lengths) != 1:
            raise ValueError(f"checkpoint replay columns differ in length: {sorted(lengths)}")
        keep = min(lengths.pop(), self.capacity)
        with self._lock:
            for store, value in zip(self._columns, values):
                store[:keep].copy_(value[len(value) - keep:])
            self._counters.copy_(state["counters"])
            # Slots 0..keep-1 now hold the samples oldest first; the next insert overwrites the oldest.
            self._counters[self.SIZE] = keep
            self._counters[self.CURSOR] = keep % self.capacity
