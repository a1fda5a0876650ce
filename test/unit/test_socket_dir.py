"""multiprocessing under a long TMPDIR: a learner's first tensor sent needs a socket path of at most 107 bytes
(tf_node.core.socket_dir). Found when the tiny RL study ran under pytest-xdist's longer tmp_path: the learner
died with "AF_UNIX path too long" and took tf_node with it."""
import os
import subprocess
import sys
import tempfile

from tf_node.core import socket_dir

SCRIPT = '''
import sys

import torch
import torch.multiprocessing as mp


def send(connection):  # a shared tensor travels as a file descriptor, through a socket under the temp folder
    connection.send(torch.arange(3.0).share_memory_())
    connection.recv()  # the receiver fetches the descriptor from this process: stay until it has


if __name__ == "__main__":
    if sys.argv[1] == "fixed":
        from tf_node.core.socket_dir import ensure_short_socket_dir
        print("folder", ensure_short_socket_dir())
    context = mp.get_context("spawn")
    mine, theirs = context.Pipe()
    child = context.Process(target=send, args=(theirs,))
    child.start()
    theirs.close()
    print("received", mine.recv().tolist())
    mine.send("ok")
    child.join()
'''


def run(tmp_path, tmpdir, mode):
    script = tmp_path / "send.py"
    script.write_text(SCRIPT)
    return subprocess.run([sys.executable, str(script), mode], capture_output=True, text=True, timeout=120,
                          env=dict(os.environ, TMPDIR=tmpdir))


def long_dir(tmp_path):
    path = tmp_path / ("x" * max(1, socket_dir.SUN_PATH_MAX - socket_dir.SOCKET_SUFFIX - len(str(tmp_path)) + 5))
    path.mkdir()
    return str(path)


def test_a_long_tmpdir_breaks_a_sent_tensor_unless_the_folder_is_made_short(tmp_path):
    tmpdir = long_dir(tmp_path)
    plain = run(tmp_path, tmpdir, "plain")
    assert plain.returncode != 0 and "AF_UNIX path too long" in plain.stderr  # the bug this guards against
    fixed = run(tmp_path, tmpdir, "fixed")
    assert fixed.returncode == 0, fixed.stderr
    assert "received [0.0, 1.0, 2.0]" in fixed.stdout
    folder = fixed.stdout.split("folder ", 1)[1].split()[0]
    assert not folder.startswith(tmpdir) and len(folder) + socket_dir.SOCKET_SUFFIX <= socket_dir.SUN_PATH_MAX
    assert not os.path.exists(folder)  # removed at exit, as multiprocessing's own folder is


def test_a_short_tmpdir_is_kept(tmp_path):
    short = tempfile.mkdtemp(prefix="sd", dir="/tmp")
    try:
        fixed = run(tmp_path, short, "fixed")
        assert fixed.returncode == 0, fixed.stderr
        assert fixed.stdout.split("folder ", 1)[1].split()[0].startswith(short + "/pymp-")
    finally:
        os.rmdir(short)
