"""A folder for multiprocessing's sockets that fits AF_UNIX's path limit, whatever ``TMPDIR`` is.

multiprocessing puts its sockets (the forkserver's, and the one a process opens to pass a tensor's file
descriptor to another) at ``$TMPDIR/pymp-XXXXXXXX/listener-XXXXXXXX``. Under a long ``TMPDIR`` that path is over
the 107 bytes a socket path may have, and the first tensor a learner sends fails with "AF_UNIX path too long":
the learner dies and takes tf_node down with it. Later CPythons fall back to /tmp there (gh-132124); this is
that rule for Debian 12's Python 3.11.
"""
from __future__ import annotations

import os
import shutil
import tempfile
from multiprocessing import process, util

SUN_PATH_MAX = 107
"""Bytes of ``sockaddr_un.sun_path`` on Linux (108) less the terminating NUL."""
SOCKET_SUFFIX = len("/pymp-XXXXXXXX/listener-XXXXXXXX")


def ensure_short_socket_dir() -> str:
    """Make this process's multiprocessing folder (which the processes it starts inherit) one whose sockets
    fit; returns it. Idempotent; changes nothing where ``TMPDIR`` is short enough or the folder is made."""
    config = process.current_process()._config  # where util.get_temp_dir() keeps it, and children inherit it
    if config.get("tempdir") is None:
        base = tempfile.gettempdir()
        if len(os.fsencode(base)) + SOCKET_SUFFIX > SUN_PATH_MAX:
            short = next((d for d in ("/tmp", "/var/tmp", "/usr/tmp") if os.access(d, os.W_OK | os.X_OK)), None)
            if short is None:
                raise OSError(f"TMPDIR {base!r} is too long for multiprocessing's sockets "
                              f"({SUN_PATH_MAX - SOCKET_SUFFIX} bytes at most) and /tmp is not writable")
            tempdir = tempfile.mkdtemp(prefix="pymp-", dir=short)
            # as util.get_temp_dir() does: removed at exit, after the processes that use it are gone
            util.Finalize(None, util._remove_temp_dir, args=(shutil.rmtree, tempdir), exitpriority=-100)
            config["tempdir"] = tempdir
    return util.get_temp_dir()
