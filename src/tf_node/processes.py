"""Stopping a process started in a session of its own (``start_new_session=True``): a roslaunch, a roscore.

SIGINT to its process group (roslaunch then shuts its nodes down in order, as at a Ctrl-C), up to ``timeout``
seconds for it to end, then SIGKILL to the group; whatever of the group outlives its leader gets SIGKILL too (a
child that ignores SIGINT must not live on as an orphan). Every caller that starts such a process stops it here:
the private master, the studies' launches, the soak, ``make launches`` and the network-namespace hosts.
"""
from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import time
from typing import Iterable

KILL_WAIT_S = 5.0
"""How long a SIGKILLed leader is waited for (the kernel ends it at once, unless it sleeps uninterruptibly)."""


def signal_group(process: subprocess.Popen, signum: int) -> None:
    """``signum`` to ``process``'s group (its pid: the session's leader); nothing if the group is gone."""
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(process.pid, signum)


def stop_groups(processes: Iterable[subprocess.Popen], timeout: float) -> None:
    """SIGINT to every group at once, ``timeout`` s in all for the leaders to end, then SIGKILL to each group
    (to the leaders that did not end, and to anything a leader left behind)."""
    # A leader already reaped before this call is left alone: its pid may name another group by now.
    processes = [process for process in processes if process.poll() is None]
    for process in processes:
        signal_group(process, signal.SIGINT)
    deadline = time.monotonic() + timeout
    for process in processes:
        try:
            process.wait(max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            pass
        signal_group(process, signal.SIGKILL)
        if process.poll() is None:
            with contextlib.suppress(subprocess.TimeoutExpired):
                process.wait(KILL_WAIT_S)


def stop_group(process: subprocess.Popen, timeout: float) -> int:
    """:func:`stop_groups` of one process; its exit status (negative: the signal that ended it; None if it
    would not end even after SIGKILL)."""
    stop_groups([process], timeout)
    return process.returncode


def stop_process(process: subprocess.Popen, timeout: float) -> int:
    """SIGINT to one process (not its group: it shares ours, as a node a benchmark starts directly), up to
    ``timeout`` seconds for it to end (a node's shutdown saves its checkpoint and timing log), then SIGKILL;
    its exit status."""
    process.send_signal(signal.SIGINT)
    try:
        process.wait(timeout)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait(KILL_WAIT_S)
    return process.returncode

