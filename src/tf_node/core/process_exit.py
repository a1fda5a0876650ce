"""Ending a process whose daemon threads may be inside torch, without the interpreter's teardown.

CPython (up to 3.13) ends a daemon thread that wants the interpreter lock back after finalization has begun
with ``pthread_exit``. glibc implements it by a forced unwinding of the thread's stack, and when that stack
holds a C++ frame that may not throw (torch's bindings give the lock back in a destructor, ``noexcept``),
the unwinding calls ``std::terminate``: the process aborts with "terminate called without an active
exception", exit code -6 under roslaunch, after its work is done (CPython issue 87135; issue #28, item 12:
2 of 11 SAC batch runs of tf_node). rospy runs every subscriber and service in a daemon thread, so in a node
any callback that happens to be in a torch call at exit does it.

:func:`exit_process` runs what the interpreter would run at exit (the ``atexit`` callbacks: rospy's shutdown,
multiprocessing's finalizers, which stop its helper processes and remove their temporary folder, logging's
flush), flushes stdout and stderr, and ends the process with ``os._exit``: the daemon threads end with it, the
exit status is the one given. tf_node stops its own steps before (``Actor.stop``); this covers what is left.
"""
from __future__ import annotations

import atexit
import os
import sys
from typing import NoReturn


def exit_process(status: int = 0) -> NoReturn:
    """Run the ``atexit`` callbacks, flush, and end the process with ``status`` (no interpreter teardown)."""
    try:
        atexit._run_exitfuncs()
    finally:
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except (OSError, ValueError, AttributeError):  # closed or replaced
                pass
        os._exit(int(status))
