"""ros/signals.py: a signal stops a publishing node's loop without doing ROS work in the handler."""
import signal
import subprocess
import sys
import textwrap

import pytest

from tf_node.ros.signals import StopRequest


def test_before_the_loop_a_signal_interrupts_as_python_does():
    stop = StopRequest()
    with pytest.raises(KeyboardInterrupt):
        stop(signal.SIGINT, None)
    assert stop.reason == "SIGINT" and not stop.running()


def test_once_polled_a_signal_only_records_and_calls_back():
    stop, calls = StopRequest(), []
    stop.on_request(lambda: calls.append(1))
    stop.polled()
    assert stop.running() and not stop.requested
    stop(signal.SIGTERM, None)
    stop(signal.SIGINT, None)  # roslaunch's escalation: the first reason is kept
    assert stop.reason == "SIGTERM" and stop.requested and not stop.running()
    assert calls == [1, 1]


LOOP = textwrap.dedent("""
    import signal, sys, time
    from tf_node.ros.signals import StopRequest
    stop = StopRequest()
    signal.signal(signal.SIGINT, stop)
    signal.signal(signal.SIGTERM, stop)
    stop.polled()
    steps = 0
    while stop.running():
        steps += 1
        if steps == 1:
            print("ready", flush=True)
        time.sleep(0.001)
    print("stopped by", stop.reason, "in the loop:", steps > 0, flush=True)  # the work after the loop runs
""")


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_real_signal_ends_the_loop_and_the_process_exits_cleanly(signum):
    # SIGINT ignored on the way in, as in a shell's background job (CI): the handler is installed over it.
    child = subprocess.Popen([sys.executable, "-c", LOOP], stdout=subprocess.PIPE, text=True,
                             preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    try:
        assert child.stdout.readline().strip() == "ready"
        child.send_signal(signum)
        out, _ = child.communicate(timeout=30)
    finally:
        child.kill()
    assert child.returncode == 0
    assert out.strip() == f"stopped by {signal.Signals(signum).name} in the loop: True"
