"""A learner forked from the preloaded forkserver dies with its node, also when the node gets SIGKILL.

Without tf_node.core._forkserver_quiet's watcher the child below lives on for good: it holds a copy of the
server's "alive" pipe, so the server never ends, so the child's PR_SET_PDEATHSIG never fires.
"""
import os
import signal
import subprocess
import sys
import textwrap
import time

NODE = textwrap.dedent("""
    import ctypes, multiprocessing, sys, time
    from multiprocessing import forkserver

    def learner():
        ctypes.CDLL("libc.so.6").prctl(1, 9)  # as tf_node.core.affinity.die_with_parent does
        time.sleep(600)

    if __name__ == "__main__":
        forkserver.set_forkserver_preload(sys.argv[1:])
        child = multiprocessing.get_context("forkserver").Process(target=learner, daemon=True)
        child.start()
        print(child.pid, flush=True)
        time.sleep(600)
""")


def alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as stream:
            return stream.read().split(")")[-1].split()[0] != "Z"
    except OSError:
        return False


def test_a_forked_learner_dies_with_its_sigkilled_node(tmp_path):
    script = tmp_path / "node.py"
    script.write_text(NODE)
    node = subprocess.Popen([sys.executable, str(script), "tf_node.core._forkserver_quiet"],
                            stdout=subprocess.PIPE, text=True)
    child = None
    try:
        child = int(node.stdout.readline())
        assert alive(child)
        node.send_signal(signal.SIGKILL)
        node.wait()
        deadline = time.monotonic() + 30.0  # the watcher polls every 50 ms; 30 s only bounds a loaded machine
        while alive(child) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not alive(child), f"learner {child} outlived its SIGKILLed node"
    finally:
        if node.poll() is None:
            node.kill()
        if child is not None and alive(child):
            os.kill(child, signal.SIGKILL)
