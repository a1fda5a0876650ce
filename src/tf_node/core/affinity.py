"""Where and how the node's threads run: pinning the node's process and the learner processes to CPU cores
(``actors.cpus``, ``learners.cpus``), and the real-time class for the threads that run actor steps
(``actors.realtime_priority``).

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
import signal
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


def set_realtime(priority: int) -> str:
    """Put the calling thread in the SCHED_FIFO class at ``priority`` (1-99); returns "" or why it was refused.

    Why an actor wants it (issue 6): at the normal class any runnable task of the same weight may take the
    actor's core in the middle of a step for a scheduler slice. On the benchmark's VM these were a kernel
    thread (``kdamond``, 4 ms), the VM's agent (2.6 ms) and the node's own main thread; a FIFO thread is only
    preempted by higher real-time work. It blocks between steps, so it does not starve the core, and the
    kernel's real-time throttling keeps 5 % of each second for everyone else even if a transfer function spins.
    Needs CAP_SYS_NICE (root) or an ``rtprio`` limit (``ulimit -r``, /etc/security/limits.conf), as
    ros_control's real-time loops do.
    """
    if not hasattr(os, "SCHED_FIFO"):
        return "this platform has no SCHED_FIFO"
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(int(priority)))  # 0: the calling thread
    except (OSError, ValueError) as error:
        return f"SCHED_FIFO {priority} refused ({error}): needs CAP_SYS_NICE or an rtprio limit (ulimit -r)"
    return ""


def die_with_parent(signum: int = signal.SIGKILL) -> None:
    """The kernel sends this process ``signum`` when its parent dies, also by SIGKILL (PR_SET_PDEATHSIG): a
    checkpoint writer or learner must not live on after its node; a test host's roslaunch (bench.netns, SIGINT)
    stops its nodes then."""
    try:
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signum)
    except (OSError, AttributeError):
        pass
