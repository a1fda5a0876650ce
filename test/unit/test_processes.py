"""tf_node.processes.stop_group: SIGINT to a session's group, then SIGKILL; nothing of the group lives on."""
import os
import signal
import subprocess
import sys
import time

from tf_node.processes import stop_group, stop_groups, stop_process

IGNORES_SIGINT = "import signal, time; signal.signal(signal.SIGINT, signal.SIG_IGN); print('ready', flush=True); time.sleep(60)"
ENDS_ON_SIGINT = "import time; print('ready', flush=True); time.sleep(60)"


def _default_sigint() -> None:
    # A shell without job control starts background jobs with SIGINT ignored, and Python then keeps it ignored:
    # `make test &` from a script made these children deaf to the SIGINT under test (they died by SIGKILL).
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def start(code: str) -> subprocess.Popen:
    process = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True,
                               start_new_session=True, preexec_fn=_default_sigint)
    assert process.stdout.readline().strip() == "ready"  # its handlers are set
    return process


def alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as stream:
            return stream.read().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False


def test_a_process_that_ends_on_sigint_ends_by_it():
    process = start(ENDS_ON_SIGINT)
    started = time.monotonic()
    assert stop_group(process, 10.0) == -signal.SIGINT  # ended by SIGINT itself, not by SIGKILL
    assert time.monotonic() - started < 5.0


def test_a_process_that_ignores_sigint_is_killed_after_the_timeout():
    process = start(IGNORES_SIGINT)
    started = time.monotonic()
    assert stop_group(process, 0.5) == -signal.SIGKILL
    assert 0.5 <= time.monotonic() - started < 5.0


def test_a_child_that_ignores_sigint_goes_with_its_group_though_the_leader_ended():
    # The leader ends on SIGINT; its child, in the same group, ignores SIGINT and would live on as an orphan.
    leader = start("import subprocess, sys, time\n"
                   f"child = subprocess.Popen([sys.executable, '-c', {IGNORES_SIGINT!r}], stdout=subprocess.PIPE)\n"
                   "child.stdout.readline()\n"
                   "print('ready', flush=True); print(child.pid, flush=True); time.sleep(60)")
    child = int(leader.stdout.readline())
    assert os.getpgid(child) == leader.pid and alive(child)
    assert stop_group(leader, 10.0) == -signal.SIGINT
    deadline = time.monotonic() + 5.0
    while alive(child) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not alive(child), "the child that ignores SIGINT outlived stop_group"


def test_several_groups_share_one_timeout():
    processes = [start(IGNORES_SIGINT) for _ in range(3)]
    started = time.monotonic()
    stop_groups(processes, 1.0)
    assert [p.returncode for p in processes] == [-signal.SIGKILL] * 3
    assert time.monotonic() - started < 4.0  # one timeout for all, not one each


def test_a_process_already_gone_is_left_alone():
    process = start(ENDS_ON_SIGINT)
    process.kill()
    process.wait()
    assert stop_group(process, 1.0) == -signal.SIGKILL


def test_stop_process_ends_one_process_by_sigint_or_after_the_timeout_by_sigkill():
    assert stop_process(start(ENDS_ON_SIGINT), 10.0) == -signal.SIGINT
    started = time.monotonic()
    assert stop_process(start(IGNORES_SIGINT), 0.5) == -signal.SIGKILL
    assert 0.5 <= time.monotonic() - started < 5.0
