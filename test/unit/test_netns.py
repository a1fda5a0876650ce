"""bench/netns.py: what a killed checker leaves behind."""
import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from tf_node.bench import netns

HOLDER = textwrap.dedent("""
    import os, sys, time
    from tf_node.bench import netns
    hosts = netns.NetnsHosts(1, sys.argv[1])
    # As roslaunch and roscore do, the sleeper takes SIGINT itself: a shell's background job (CI) starts with it
    # ignored, and an ignored disposition outlives exec. It says when its handler is in place.
    sleeper = ("import signal, time; signal.signal(signal.SIGINT, signal.default_int_handler); "
               "print('ready', flush=True); time.sleep(600)")
    child = hosts.popen(0, [sys.executable, "-c", sleeper], "sleeper.log")
    log = os.path.join(sys.argv[1], "sleeper.log")
    deadline = time.monotonic() + 60
    while "ready" not in open(log).read():
        if time.monotonic() > deadline:
            sys.exit("the sleeper did not start")
        time.sleep(0.01)
    print(child.pid, flush=True)
    time.sleep(600)
""")


def _alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().split()[2] != "Z"
    except FileNotFoundError:
        return False


@pytest.mark.skipif(bool(netns.unavailable()), reason=netns.unavailable() or "namespaces available")
def test_a_hosts_process_ends_when_its_starter_is_killed(tmp_path):
    # rostest's time limit SIGKILLs a checker, so close() never runs: its hosts' roslaunch (and the worlds under
    # it) lived on and loaded the tests after it.
    holder = subprocess.Popen([sys.executable, "-c", HOLDER, str(tmp_path)], stdout=subprocess.PIPE, text=True)
    child = None
    try:
        child = int(holder.stdout.readline())
        assert _alive(child)
        os.kill(holder.pid, signal.SIGKILL)
        holder.wait(10)
        deadline = time.monotonic() + 10
        while _alive(child) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not _alive(child), "the host's process outlived its killed starter"
    finally:
        if holder.poll() is None:
            holder.kill()
        if child is not None and _alive(child):
            os.kill(child, signal.SIGKILL)  # this test failed: leave no sleeper behind
        netns.remove_stale()  # the killed holder's namespace and bridge
