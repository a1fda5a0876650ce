"""Cheap per-step stage timing of the actor loop (the thesis's figure 7 stages).

Each step writes five floats into a preallocated numpy row: no allocation and no lock on the hot path
(each actor owns its log). Windows for the stats topic and the full log for the benchmark read from it.
"""
from __future__ import annotations

from typing import Dict

import numpy as np

STAGES = ("receive", "compute", "publish", "save", "others")


class TimingLog:
    """Ring of per-step stage durations in seconds."""

    def __init__(self, capacity: int = 200000):
        self.capacity = max(1, int(capacity))
        self._rows = np.zeros((self.capacity, len(STAGES)), dtype=np.float64)
        self.steps = 0
        self._window_start = 0

    def record(self, receive: float, compute: float, publish: float, save: float, others: float) -> None:
        row = self._rows[self.steps % self.capacity]
        row[0], row[1], row[2], row[3], row[4] = receive, compute, publish, save, others
        self.steps += 1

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


def summarize(rows: np.ndarray) -> Dict[str, Dict[str, float]]:
    """Median, p99 and max in milliseconds per stage and for the loop (receive+compute+publish+save)."""
    if len(rows) == 0:
        return {}
    ms = rows * 1e3
    columns = {name: ms[:, i] for i, name in enumerate(STAGES)}
    columns["loop"] = ms[:, :4].sum(axis=1)
    return {name: {"median": float(np.median(v)), "mean": float(v.mean()),
                   "p99": float(np.percentile(v, 99)), "max": float(v.max())}
            for name, v in columns.items()}
