"""tf_node's end without the abort at exit (issue #28, item 12): 2 of 11 SAC batch runs aborted after writing their
checkpoint with "terminate called without an active exception", exit code -6. The cause: an actor step (a rospy
subscriber's daemon thread) still inside a torch call when the interpreter finalized; CPython ends such a thread
with pthread_exit, whose forced unwinding through torch's noexcept C++ frames calls std::terminate
(tf_node.core.process_exit). The fix: the system stops its actors before it shuts down, and the node ends with
exit_process (atexit callbacks, flush, os._exit)."""
import os
import subprocess
import sys
import threading
import time

import pytest
from geometry_msgs.msg import Vector3, Vector3Stamped

from test_rl_system import PointWorlds, point_config, systems  # noqa: F401 - the fixture

DAEMON_IN_TORCH = '''
import atexit, sys, threading, time
import torch
from tf_node.core.process_exit import exit_process

torch.set_num_threads(1)
policy = torch.nn.Sequential(torch.nn.Linear(5, 64), torch.nn.ReLU(), torch.nn.Linear(64, 4))
state = torch.zeros(5)
started = threading.Event()


def actor():  # an SAC actor's step, over and over, in a daemon thread as rospy's subscribers are
    while True:
        with torch.inference_mode():
            mean, log_std = policy(state).chunk(2)
            torch.tanh(mean + log_std.clamp(-20, 2).exp() * torch.randn(2))
        started.set()


threading.Thread(target=actor, daemon=True).start()
started.wait()
time.sleep(0.05)
atexit.register(lambda: open(sys.argv[2], "w").write("atexit ran"))
if sys.argv[1] == "exit_process":
    exit_process(int(sys.argv[3]))
sys.exit(int(sys.argv[3]))
'''


def _end(tmp_path, how, status=0):
    script = tmp_path / "daemon_in_torch.py"
    script.write_text(DAEMON_IN_TORCH)
    marker = tmp_path / f"atexit_{how}"
    result = subprocess.run([sys.executable, str(script), how, str(marker), str(status)], capture_output=True,
                            text=True, timeout=120)
    return result, marker


def test_exit_process_ends_with_its_status_while_a_daemon_thread_is_in_torch(tmp_path):
    for _ in range(3):
        result, marker = _end(tmp_path, "exit_process", 3)
        assert result.returncode == 3, result.stderr
        assert "terminate called" not in result.stderr
        assert marker.read_text() == "atexit ran"  # rospy's shutdown, multiprocessing's finalizers, logging
        marker.unlink()


@pytest.mark.skipif(sys.version_info >= (3, 14), reason="CPython 3.14 hangs such threads instead (gh-87135)")
def test_sys_exit_there_aborts(tmp_path):
    """What the node did before: the interpreter's teardown with a daemon thread in torch aborts (SIGABRT)."""
    aborted = 0
    for _ in range(2):  # 23 of 23 aborted here
        result, _ = _end(tmp_path, "sys_exit", 0)
        aborted += result.returncode == -6 and "terminate called without an active exception" in result.stderr
    assert aborted >= 1


def test_shutdown_stops_the_actors_first(tmp_path, systems):
    """After System.shutdown no actor step runs, and a step in progress has ended before the learners stop."""
    system = systems(point_config(tmp_path, learners={"start_learning": False}))
    worlds = PointWorlds(system, ["p0"])
    worlds.run(20)
    actor = system.actors[0]
    inside, release, calls = threading.Event(), threading.Event(), []
    functions = actor.functions

    def slow_functions():
        real = functions()

        class Slow:
            def __getattr__(self, name):
                return getattr(real, name)

            def to_input(self, msg):
                calls.append(msg)
                inside.set()
                release.wait(5)
                return real.to_input(msg)
        return Slow()

    actor.functions = slow_functions
    msg = Vector3Stamped(vector=Vector3(0.1, 0.0, 0.0))
    msg.header.stamp.secs = 1000
    step = threading.Thread(target=actor.on_world_state, args=(msg,), daemon=True)
    step.start()
    assert inside.wait(5)
    stopping = threading.Thread(target=system.shutdown)
    stopping.start()
    time.sleep(0.3)
    assert stopping.is_alive(), "shutdown returned while a step was still running"
    release.set()
    stopping.join(10)
    assert not stopping.is_alive() and not step.is_alive()
    later = Vector3Stamped(vector=Vector3(0.2, 0.0, 0.0))
    later.header.stamp.secs = 1001
    assert actor.on_world_state(later) is None
    assert len(calls) == 1, "a step ran after the shutdown"


def test_a_stopped_rate_limiter_does_not_hold_an_actor(tmp_path, systems):
    system = systems(point_config(tmp_path, learners={"mode": "thread", "updates_per_sample": 1.0,
                                                      "max_update_lag": 1, "max_wait_s": 30.0,
                                                      "start_learning": False}))
    limiter = system.rate_limiter
    limiter.learning = lambda: True
    limiter.updates = lambda: 0  # learners that never catch up
    limiter.replay = type("Replay", (), {"inserted": 500, "min_size": 100, "ready": True})()
    waited = threading.Thread(target=limiter.wait)
    started = time.monotonic()
    waited.start()
    time.sleep(0.2)
    assert waited.is_alive()
    limiter.stopped = True
    waited.join(5)
    assert not waited.is_alive() and time.monotonic() - started < 5


def test_the_node_ends_through_exit_process():
    """tf_node's main() ends with exit_process, not sys.exit (whose teardown aborted)."""
    import inspect

    from tf_node.ros import node
    source = inspect.getsource(node.main)
    assert "exit_process(status)" in source and "sys.exit" not in source.replace("Not sys.exit", "")


def test_exit_process_module_is_ros_free():
    result = subprocess.run([sys.executable, "-c", "import sys, tf_node.core.process_exit; "
                             "print('rospy' in sys.modules, 'torch' in sys.modules)"],
                            capture_output=True, text=True, timeout=60, env=dict(os.environ))
    assert result.stdout.split() == ["False", "False"], result.stderr
