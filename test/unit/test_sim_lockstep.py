"""SimLoop (tf_node.sim.lockstep): lockstep advances one period per answer; step_now; pause; real-time pacing."""
import threading
import time

import pytest

from tf_node.sim.config import WorldConfig
from tf_node.sim.husky import HuskyWorld
from tf_node.sim.lockstep import SimLoop


def make(mode, fast=True, timeout=0.0):
    world = HuskyWorld(WorldConfig(world="husky", mode=mode, fast=fast, lockstep_timeout=timeout))
    published = []
    loop = SimLoop(world, lambda observation: published.append((world.step_count, observation)), lambda: None)
    thread = threading.Thread(target=loop.run, daemon=True)
    return world, loop, published, thread


def wait_for(predicate, seconds=2.0):
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.005)
    return False


def test_lockstep_advances_one_period_per_answer():
    world, loop, published, thread = make("lockstep")
    thread.start()
    assert wait_for(lambda: len(published) == 1)
    time.sleep(0.05)
    assert world.step_count == 0  # no answer, no advance
    for k in range(1, 4):
        loop.notify_command()
        assert wait_for(lambda: len(published) == k + 1)
        assert world.step_count == k * world.config.control_period_steps
    assert loop.step_now(3) == pytest.approx(world.sim_time)
    assert world.step_count == 3 * 5 + 3 and published[-1] == (18, True)
    world.paused = True
    loop.notify_command()
    time.sleep(0.1)
    assert world.step_count == 18  # paused: the answer waits
    world.paused = False
    assert wait_for(lambda: world.step_count == 23)
    loop.request_stop()
    thread.join(1.0)
    assert not thread.is_alive()
    world.close()


def test_lockstep_timeout_advances_without_answer_once_the_controller_has_answered():
    world, loop, published, thread = make("lockstep", timeout=0.05)
    thread.start()
    # Before any answer a timeout republishes the first observation and the world stays where it is.
    assert wait_for(lambda: len(published) >= 4)
    assert world.step_count == 0
    loop.notify_command()
    assert wait_for(lambda: world.step_count >= 10 * world.config.control_period_steps)
    loop.request_stop()
    thread.join(1.0)
    world.close()


def test_realtime_is_paced_to_the_wall_clock():
    world, loop, published, thread = make("realtime", fast=False)
    start = time.monotonic()
    thread.start()
    time.sleep(0.3)
    loop.request_stop()
    thread.join(1.0)
    elapsed = time.monotonic() - start
    assert 0.5 * elapsed < world.sim_time < 1.2 * elapsed + 0.05
    world.close()


def test_realtime_commands_faster_than_the_period_do_not_speed_sim_time_up():
    # Issue #14: each command woke the pacing sleep, so the world advanced a period per command (4 commands per
    # period: about 4x the wall clock) and then stood still until the wall clock caught up. The bounds are wide
    # on purpose (shared, noisy machines): the bug's shape is 4x during the flood and 0x right after it.
    world, loop, published, thread = make("realtime", fast=False)
    period = world.config.control_period
    thread.start()
    start = time.monotonic()
    flood_s = 0.6
    while time.monotonic() - start < flood_s:
        loop.notify_command()
        time.sleep(period / 4)
    flood_wall = time.monotonic() - start
    flood_sim = world.sim_time
    assert flood_sim < 1.5 * flood_wall + period, f"{flood_sim:.2f} s sim in {flood_wall:.2f} s wall"
    # After the flood the world goes on at once: it has not run ahead of the wall clock to wait for.
    time.sleep(0.3)
    assert world.sim_time - flood_sim >= 3 * period, f"after the flood: {world.sim_time - flood_sim:.3f} s sim"
    loop.request_stop()
    thread.join(1.0)
    assert not thread.is_alive()
    world.close()


def test_realtime_applies_the_commands_once_per_period():
    # The commands that arrived during a period are applied together at its end, not one advance each.
    world = HuskyWorld(WorldConfig(world="husky", mode="realtime", fast=False))
    applied = []
    loop = SimLoop(world, lambda observation: None, lambda: applied.append(world.step_count))
    thread = threading.Thread(target=loop.run, daemon=True)
    thread.start()
    start = time.monotonic()
    notified = 0
    while time.monotonic() - start < 0.4:
        loop.notify_command()
        notified += 1
        time.sleep(world.config.control_period / 4)
    loop.request_stop()
    thread.join(1.0)
    periods = world.step_count // world.config.control_period_steps
    assert len(applied) == periods  # one apply per advance, whatever the number of commands
    assert periods < 0.5 * notified, f"{periods} periods for {notified} commands"
    world.close()


def test_lockstep_started_paused_publishes_the_first_observation_on_unpause():
    world = HuskyWorld(WorldConfig(world="husky", mode="lockstep", fast=True, paused=True))
    published = []
    loop = SimLoop(world, lambda observation: published.append((world.step_count, observation)), lambda: None)
    assert world.paused  # paused: true in the config starts the world paused
    thread = threading.Thread(target=loop.run, daemon=True)
    thread.start()
    loop.notify_command()  # an early command is no answer: nothing has been published yet
    time.sleep(0.1)
    assert published == [] and world.step_count == 0
    world.paused = False
    loop.wake()  # what unpause_physics does
    assert wait_for(lambda: len(published) == 1)
    assert published[0] == (0, True)
    time.sleep(0.05)
    assert world.step_count == 0  # the early command did not count as the answer
    loop.notify_command()
    assert wait_for(lambda: len(published) == 2)
    assert world.step_count == world.config.control_period_steps
    loop.request_stop()
    thread.join(1.0)
    assert not thread.is_alive()
    world.close()


def test_lockstep_without_timeout_never_advances_unanswered():
    world, loop, published, thread = make("lockstep", timeout=0.0)
    thread.start()
    assert wait_for(lambda: len(published) == 1)
    loop.notify_command()
    assert wait_for(lambda: len(published) == 2)
    time.sleep(0.3)
    assert len(published) == 2 and world.step_count == world.config.control_period_steps
    loop.request_stop()
    thread.join(1.0)
    world.close()


def test_paused_start_stops_cleanly():
    world = HuskyWorld(WorldConfig(world="husky", mode="lockstep", fast=True, paused=True))
    loop = SimLoop(world, lambda observation: None, lambda: None)
    thread = threading.Thread(target=loop.run, daemon=True)
    thread.start()
    time.sleep(0.05)
    loop.request_stop()
    thread.join(1.0)
    assert not thread.is_alive()
    world.close()


def test_lockstep_awaits_an_answer_only_between_an_observation_and_its_answer():
    # What the node's newcomer hand-over keys on: a controller that (re)connects then gets the latest state.
    world, loop, published, thread = make("lockstep", fast=False)
    assert not loop.awaiting_answer  # nothing published yet
    thread.start()
    assert wait_for(lambda: len(published) == 1)
    assert not loop.awaiting_answer  # no answer ever yet: a first controller starts the usual way
    loop.notify_command()
    assert wait_for(lambda: len(published) == 2)
    assert loop.awaiting_answer  # the loop has run; the next observation is out, unanswered
    world.paused = True
    assert not loop.awaiting_answer
    loop.request_stop()
    thread.join(1.0)
    world.close()
    realtime, rt_loop, _, _ = make("realtime")
    assert not rt_loop.awaiting_answer
    realtime.close()


def test_lockstep_publishes_again_when_a_controller_connects_its_commands_while_waiting():
    # A restarted controller whose command connection came up after the observation: its answer was lost.
    world = HuskyWorld(WorldConfig(world="husky", mode="lockstep", fast=True, lockstep_timeout=0.0,
                                   lockstep_resend_s=0.0))
    published, connected = [], [frozenset({"tf_node-1"})]
    loop = SimLoop(world, lambda observation: published.append(world.step_count), lambda: None,
                   command_connections=lambda: connected[0])
    thread = threading.Thread(target=loop.run, daemon=True)
    thread.start()
    assert wait_for(lambda: len(published) == 1)
    connected[0] = frozenset({"tf_node-1", "first"})
    time.sleep(0.15)
    assert len(published) == 1  # before the first answer: a first connection, not a restart
    loop.notify_command()
    assert wait_for(lambda: len(published) == 2)
    published.clear()
    published.append(world.step_count)
    connected[0] = frozenset({"tf_node-1", "recorder"})
    time.sleep(0.15)
    assert len(published) == 2  # any new connection: the latest observation again
    connected[0] = frozenset({"tf_node-2"})  # killed and replaced in one master update: the count stays 1
    assert wait_for(lambda: len(published) == 3)
    period = world.config.control_period_steps
    assert published == [period] * 3 and loop.republished_for_newcomers == 2  # the same state again, no advance
    loop.notify_command()
    assert wait_for(lambda: len(published) == 4 and world.step_count == 2 * period)
    loop.request_stop()
    thread.join(1.0)
    world.close()


def test_lockstep_resends_an_unanswered_state_after_lockstep_resend_s():
    world = HuskyWorld(WorldConfig(world="husky", mode="lockstep", fast=True, lockstep_resend_s=0.2))
    published = []
    loop = SimLoop(world, lambda observation: published.append(world.step_count), lambda: None)
    thread = threading.Thread(target=loop.run, daemon=True)
    thread.start()
    assert wait_for(lambda: len(published) >= 3, 2.0)  # the answer was lost: the same state, again and again
    assert set(published) == {0} and loop.resent >= 2 and world.step_count == 0
    loop.notify_command()
    assert wait_for(lambda: world.step_count == world.config.control_period_steps)
    loop.request_stop()
    thread.join(1.0)
    world.close()


def test_lockstep_start_timeout_republishes_until_the_first_answer_and_never_advances_unanswered():
    """A learning controller's world: a late subscriber still gets the first state (republished), and once it
    has answered, a stall of any length (a loaded machine) leaves the world waiting, where lockstep_timeout
    would advance and count an unanswered advance."""
    world = HuskyWorld(WorldConfig(world="husky", mode="lockstep", fast=True, lockstep_start_timeout=0.05))
    published = []
    loop = SimLoop(world, lambda observation: published.append(world.step_count), lambda: None)
    thread = threading.Thread(target=loop.run, daemon=True)
    thread.start()
    assert wait_for(lambda: len(published) >= 4)  # republished, not advanced
    assert world.step_count == 0
    loop.notify_command()
    assert wait_for(lambda: world.step_count == world.config.control_period_steps)
    time.sleep(0.3)  # six start timeouts' worth of stall
    assert world.step_count == world.config.control_period_steps and loop.unanswered_advances == 0
    loop.request_stop()
    thread.join(1.0)
    world.close()
    stalled, loop, _, thread = make("lockstep", timeout=0.05)
    thread.start()
    loop.notify_command()
    assert wait_for(lambda: loop.unanswered_advances >= 2)  # the same stall with lockstep_timeout
    loop.request_stop()
    thread.join(1.0)
    stalled.close()
