"""Pinning the node's process and the learner processes to CPU cores (``actors.cpus``, ``learners.cpus``).

Two traps of ``os.sched_setaffinity`` that this module exists to avoid (both cost the benchmark's learner half
its speed before they were found, issue 6):

- On Linux it pins one *thread*, not the process. rospy starts its XML-RPC and TCPROS threads in
  ``init_node``, before the configuration is even read, and those threads start the subscriber threads that
  receive every state; pinning only the calling thread left them free to run on the learner's core.
- A spawned child inherits its parent's mask. A learner process started by the pinned node must be allowed
  to move to the cores the machine has, not only to those its parent was left with.
"""
from __future__ import annotations

import os
from typing import Sequence, Set


def online_cpus() -> Set[int]:
    """The machine's online cores, not the current thread's mask (a cpuset may still refuse some: see below)."""
    try:
        with open("/sys/devices/system/cpu/online") as stream:
            allowed = _parse_cpu_list(stream.read())
        if allowed:
            return allowed
    except OSError:
        pass
    return set(range(os.cpu_count() or 1))


def _parse_cpu_list(text: str) -> Set[int]:
    """``"0-3,6"`` -> {0, 1, 2, 3, 6} (the kernel's cpu-list format)."""
    cpus: Set[int] = set()
    for part in text.strip().split(","):
        if not part:
            continue
        low, _, high = part.partition("-")
        cpus.update(range(int(low), int(high or low) + 1))
    return cpus


def pin_to_cpus(cpus: Sequence[int]) -> list:
    """Pin every thread of the calling process to those of ``cpus`` the machine has; returns the cores used.

    Threads started later inherit the mask of the thread that starts them, so after this call the whole
    process stays on ``cpus``. An empty ``cpus``, or one naming no core of this machine, changes nothing.
    """
    chosen = sorted(c for c in cpus if c in online_cpus())
    if not chosen:
        return []
    try:
        os.sched_setaffinity(0, chosen)  # the calling thread first: if a cpuset refuses, nothing has moved
    except OSError:
        return []
    for tid in os.listdir("/proc/self/task"):
        try:
            os.sched_setaffinity(int(tid), chosen)
        except (OSError, ValueError):
            pass  # a thread that ended meanwhile
    return chosen
