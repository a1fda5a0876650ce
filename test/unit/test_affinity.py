"""CPU pinning: every thread of the process moves, and a child may widen its inherited mask."""
import os
import threading

import pytest

from tf_node.core.affinity import _parse_cpu_list, online_cpus, pin_to_cpus


def test_parse_cpu_list():
    assert _parse_cpu_list("0-3,6\n") == {0, 1, 2, 3, 6}
    assert _parse_cpu_list("0") == {0}


@pytest.fixture
def restore_affinity():
    before = os.sched_getaffinity(0)
    yield
    pin_to_cpus(sorted(before))


def test_unknown_cores_change_nothing(restore_affinity):
    before = os.sched_getaffinity(0)
    assert pin_to_cpus([]) == []
    assert pin_to_cpus([10_000]) == []
    assert os.sched_getaffinity(0) == before


@pytest.mark.skipif(len(online_cpus()) < 2 or len(os.sched_getaffinity(0)) < 2, reason="needs two cores")
def test_pins_threads_started_before_and_widens_again(restore_affinity):
    first, second = sorted(os.sched_getaffinity(0))[:2]
    started, release = threading.Event(), threading.Event()
    ids = {}

    def worker():
        ids["tid"] = threading.get_native_id()
        started.set()
        release.wait(10)

    thread = threading.Thread(target=worker)
    thread.start()  # like rospy's threads: running before the node pins itself
    started.wait(10)
    try:
        assert pin_to_cpus([first]) == [first]
        assert os.sched_getaffinity(ids["tid"]) == {first}
        # What a learner process does after inheriting the actors' mask: move to another core.
        assert pin_to_cpus([second]) == [second]
        assert os.sched_getaffinity(0) == {second} and os.sched_getaffinity(ids["tid"]) == {second}
    finally:
        release.set()
        thread.join()
