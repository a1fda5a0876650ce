"""core/world_clock.py: which worlds' stamps follow the local clock, and where a state sits on it."""
from tf_node.core.world_clock import WorldClock


def fed(points):
    clock = WorldClock(window=50)
    for local, stamp in points:
        clock.observe(local, stamp)
    return clock


def test_a_real_time_world_keeps_the_offset_of_its_quickest_state():
    # 10 Hz, sim time 100 s ahead of the local clock, delivered 1-9 ms late; one state 60 ms late.
    points = [(100.0 + 0.1 * i + 0.001 * (1 + i % 9) + (0.06 if i == 20 else 0.0), 0.1 * i) for i in range(40)]
    clock = fed(points)
    assert abs(clock.offset() - 100.001) < 1e-9
    assert abs(clock.published(2.0) - 102.001) < 1e-9
    assert abs(clock.stamp_at(103.5) - 3.499) < 1e-9


def test_a_late_first_state_does_not_hide_a_real_time_world():
    # The first callback of a process can start 50 ms late: the slope from the first to the last state would
    # read 1.1 over half a second, but the quickest states of each half keep one offset.
    points = [(0.05 if i == 0 else 0.1 * i, 0.1 * i) for i in range(6)]
    assert fed(points).offset() == 0.0


def test_lockstep_fast_and_slow_worlds_have_no_offset():
    fast = fed([(0.005 * i, 0.1 * i) for i in range(30)])  # 20 x real time
    slow = fed([(0.2 * i, 0.1 * i) for i in range(30)])  # half of it
    for clock in (fast, slow):
        assert clock.offset() is None and clock.published(1.0) is None and clock.stamp_at(1.0) is None


def test_too_few_states_repeats_and_stamps_from_before_a_reset_are_left_out():
    clock = fed([(0.1 * i, 0.1 * i) for i in range(4)])
    assert clock.offset() is None
    clock.observe(0.5, 0.3)  # older than the newest stamp: not a new point
    clock.observe(0.6, None)
    assert clock.offset() is None
    clock.observe(0.4, 0.4)
    assert clock.offset() == 0.0
