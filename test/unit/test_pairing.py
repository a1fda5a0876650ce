"""Pairer: stamped pairing in either order with slop; unstamped pairing by arrival within a window."""
import threading

from tf_node.core.pairing import Pairer


class FakeClock:
    def __init__(self, now=100.0):
        self.now = now

    def __call__(self):
        return self.now


def test_stamped_state_first():
    pairer = Pairer(slop=0.0)
    assert pairer.add_state(1.0, ("s1",)) is None
    assert pairer.add_state(2.0, ("s2",)) is None
    assert pairer.add_target(2.0, "t2") == (("s2",), "t2")
    assert pairer.add_target(1.0, "t1") == (("s1",), "t1")
    assert pairer.add_target(1.0, "t1 again") is None  # s1 was used up


def test_stamped_target_first():
    pairer = Pairer(slop=0.0)
    assert pairer.add_target(5.0, "t5") is None
    assert pairer.add_target(6.0, "t6") is None
    assert pairer.add_state(6.0, ("s6",)) == (("s6",), "t6")
    assert pairer.add_state(5.0, ("s5",)) == (("s5",), "t5")
    assert pairer.add_state(5.0, ("s5 again",)) is None


def test_stamped_slop():
    pairer = Pairer(slop=0.01)
    pairer.add_state(1.0, ("s",))
    assert pairer.add_target(1.02, "too far") is None
    assert pairer.add_target(1.009, "close") == (("s",), "close")
    pairer.add_target(3.0, "t")
    assert pairer.add_state(2.98, ("too far",)) is None
    assert pairer.add_state(3.005, ("close",)) == (("close",), "t")


def test_stamped_does_not_pair_with_unstamped():
    pairer = Pairer(slop=10.0, window=10.0)
    pairer.add_state(None, ("unstamped",))
    assert pairer.add_target(1.0, "stamped") is None
    pairer = Pairer(slop=10.0, window=10.0)
    pairer.add_state(1.0, ("stamped",))
    assert pairer.add_target(None, "unstamped") is None


def test_unstamped_pairs_with_the_latest_state():
    clock = FakeClock()
    pairer = Pairer(window=1.0, clock=clock)
    pairer.add_state(None, ("old",))
    clock.now += 0.1
    pairer.add_state(None, ("new",))
    clock.now += 0.5
    assert pairer.add_target(None, "t") == (("new",), "t")
    clock.now += 0.1
    assert pairer.add_target(None, "t2") is None  # "old" can no longer be matched


def test_unstamped_state_expires_beyond_window():
    clock = FakeClock()
    pairer = Pairer(window=1.0, clock=clock)
    pairer.add_state(None, ("s",))
    clock.now += 1.5
    assert pairer.add_target(None, "late") is None


def test_unstamped_target_first_within_window():
    clock = FakeClock()
    pairer = Pairer(window=1.0, clock=clock)
    assert pairer.add_target(None, "t") is None
    clock.now += 0.9
    assert pairer.add_state(None, ("s",)) == (("s",), "t")
    clock.now += 0.05
    assert pairer.add_state(None, ("s2",)) is None  # the target was used up


def test_unstamped_target_first_expires_beyond_window():
    clock = FakeClock()
    pairer = Pairer(window=1.0, clock=clock)
    pairer.add_target(None, "t")
    clock.now += 1.2
    assert pairer.add_state(None, ("s",)) is None
    # The state is now waiting and pairs with the next target.
    clock.now += 0.1
    assert pairer.add_target(None, "t2") == (("s",), "t2")


def test_depth_bounds_the_waiting_lists():
    pairer = Pairer(slop=0.0, depth=4)
    for stamp in range(10):
        pairer.add_state(float(stamp), (stamp,))
    assert pairer.add_target(0.0, "t0") is None  # pushed out by newer states
    assert pairer.add_target(9.0, "t9") == ((9,), "t9")


def test_concurrent_pairing_pairs_every_stamp_once():
    pairer = Pairer(slop=0.0, depth=10000)
    pairs = []
    lock = threading.Lock()

    def feed(add, tag):
        for stamp in range(1, 2001):
            pair = add(float(stamp), (tag, stamp)) if tag == "s" else add(float(stamp), stamp)
            if pair is not None:
                with lock:
                    pairs.append(pair)

    threads = [threading.Thread(target=feed, args=(pairer.add_state, "s")),
               threading.Thread(target=feed, args=(pairer.add_target, "t"))]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert len(pairs) == 2000
    assert all(inputs[1] == target for inputs, target in pairs)
    assert sorted(target for _, target in pairs) == list(range(1, 2001))
