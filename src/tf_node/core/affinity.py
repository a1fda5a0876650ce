"""Pinning the node's process and the learner processes to CPU cores (``actors.cpus``, ``learners.cpus``)."""
from __future__ import annotations

import os
from typing import Sequence


def pin_to_cpus(cpus: Sequence[int]) -> list:
    """Pin the calling process to those of ``cpus`` this machine has; returns the cores used (may be [])."""
    available = os.sched_getaffinity(0)
    chosen = sorted(c for c in cpus if c in available)
    if chosen:
        os.sched_setaffinity(0, chosen)
    return chosen
