"""Cheap per-step stage timing of the actor loop (the thesis's figure 7 stages).

Each step writes five floats into a preallocated numpy row: no allocation and no lock on the hot path
(each actor owns its log). Windows for the stats topic and the full log for the benchmark read from it.
With ``detail`` (``actors.timing_detail``) a row also holds what the step's thread did meanwhile
(:data:`DETAIL`), which tells a long step that computed from one that waited or was preempted.
"""
from __future__ import annotations

from typing import Dict

import numpy as np

STAGES = ("receive", "compute", "publish", "save", "others")
DETAIL = ("preempted", "waited")
"""Per step, from ``getrusage(RUSAGE_THREAD)`` before and after it: the thread's involuntary context switches
(another task took the core) and its voluntary ones (it blocked: the interpreter lock, the replay memory's lock,
a socket). Not its CPU time: the kernel's per-thread user+system time is sampled and smoothed, so it reads
0 for a step of 0.2 ms."""


class TimingLog:
    """Ring of per-step stage durations in seconds."""

    def __init__(self, capacity: int = 200000, detail: bool = False):
        self.capacity = max(1, int(capacity))
        self.detail = detail
        self.columns = STAGES + DETAIL if detail else STAGES
        self._rows = np.zeros((self.capacity, len(self.columns)), dtype=np.float64)
        self.steps = 0
        self._window_start = 0

    def record(self, receive: float, compute: float, publish: float, save: float, others: float) -> None:
        row = self._rows[self.steps % self.capacity]
        row[0], row[1], row[2], row[3], row[4] = receive, compute, publish, save, others
        self.steps += 1

    def record_detail(self, preempted: int, waited: int) -> None:
        """The :data:`DETAIL` columns of the step :meth:`record` has just written."""
        row = self._rows[(self.steps - 1) % self.capacity]
        row[5], row[6] = preempted, waited

    def rows(self, since: int = 0) -> np.ndarray:
        """Rows from step ``since`` on (those still held), oldest first."""
        first = max(since, self.steps - self.capacity)
        index = np.arange(first, self.steps) % self.capacity
        return self._rows[index].copy()

    def window(self) -> np.ndarray:
        """Rows since the previous call."""
        rows = self.rows(self._window_start)
        self._window_start = self.steps
        return rows


def window_figures(rows: np.ndarray) -> Dict[str, float]:
    """What the ``~actor_timing`` topic shows of a window, in milliseconds: the loop's median, p99 and max and
    each stage's median (empty rows give an empty dict).

    The node's main thread computes this while the actors run, holding the interpreter lock for as long as
    numpy works: an actor step that arrives meanwhile waits. So it is two partitions (the loop's quantiles
    in one call, the stages' medians in another), not one per figure: 0.4 ms for a 5,000-step window here,
    where a median, a mean, a p99 and a max of every column took 1.1 ms, and the window's step waited
    2 to 5 ms in the benchmark (issue 6)."""
    if len(rows) == 0:
        return {}
    ms = rows[:, :len(STAGES)] * 1e3
    loop = ms[:, :4].sum(axis=1)
    median, p99 = np.percentile(loop, [50.0, 99.0])
    figures = {"loop_median": float(median), "loop_p99": float(p99), "loop_max": float(loop.max())}
    for name, value in zip(STAGES, np.median(ms, axis=0)):
        figures[f"{name}_median"] = float(value)
    return figures
