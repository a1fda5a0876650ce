"""tf_node.remote without ROS: the message codec, the outbox and inbox of an actor host, the learner host's
ingest and broadcast rule, and two Systems (an actor host and a learner host) joined through the codec the
way the ROS link joins them; with an RL rule, its transitions, the learner host's pace and the actor host's
rate limiter and warm-up read off it."""
import collections
import os
import threading
import time
import types

import numpy as np
import pytest
import torch

from tf_node.config import ConfigError, RemoteConfig, load_config
from tf_node.core.parameters import ParameterClient, ParameterStore, clone_model
from tf_node.core.replay import ReplayMemory
from tf_node.models.mlp import MLP
from tf_node.remote import codec
from tf_node.remote.actor_host import (ActorHost, ExperienceOutbox, LagClock, LearnerPace, LinkWatch, ParameterInbox,
                                      RemoteRateLimiter, TimedParameterClient)
from tf_node.remote.learner_host import Broadcaster, ExperienceIngest, Progress
from tf_node.system import System
from tf_node.testing.fakes import FakeAdapter

FIELDS = [("input_0", (2,)), ("input_1", (2, 3)), ("target", (4,))]


def msg(**fields):
    return types.SimpleNamespace(**fields)


def random_rows(count, seed=0):
    g = torch.Generator().manual_seed(seed)
    return [tuple(torch.randn(shape, generator=g) for _, shape in FIELDS) for _ in range(count)]


# -- codec -----------------------------------------------------------------------------------------------
def test_rows_round_trip_match_a_plain_concatenation():
    layout = codec.RowLayout.of(FIELDS)
    rows = random_rows(7)
    packed = codec.pack_rows(layout, rows, msg())
    assert packed.rows == 7 and list(packed.numels) == [2, 6, 4] and packed.fields == ["input_0", "input_1", "target"]
    plain = torch.stack([torch.cat([t.reshape(-1) for t in row]) for row in rows]).numpy().reshape(-1)
    np.testing.assert_array_equal(packed.data, plain)
    columns = codec.unpack_rows(layout, packed)
    for i, (_, shape) in enumerate(FIELDS):
        np.testing.assert_array_equal(columns[i].reshape(7, *shape), torch.stack([r[i] for r in rows]).numpy())


@pytest.mark.parametrize("change, reason, named", [
    (dict(fields=["input_0", "input_1", "goal"]), codec.WRONG_FIELDS, "goal"),
    (dict(numels=np.array([2, 5, 4], np.uint32)), codec.WRONG_SHAPE, "input_1"),
    (dict(rows=8), codec.WRONG_SHAPE, "8 rows"),
])
def test_a_batch_with_other_fields_or_shapes_is_rejected_naming_the_problem(change, reason, named):
    layout = codec.RowLayout.of(FIELDS)
    packed = codec.pack_rows(layout, random_rows(7), msg())
    for key, value in change.items():
        setattr(packed, key, value)
    with pytest.raises(codec.BatchRejected) as caught:
        codec.unpack_rows(layout, packed)
    assert caught.value.reason == reason and named in caught.value.detail


def test_a_batch_with_nan_is_rejected():
    layout = codec.RowLayout.of(FIELDS)
    packed = codec.pack_rows(layout, random_rows(3), msg())
    packed.data[5] = np.nan
    with pytest.raises(codec.BatchRejected, match="NaN"):
        codec.unpack_rows(layout, packed)


def model(hidden=(8, 8), seed=0):
    torch.manual_seed(seed)
    return MLP([[2]], [2], list(hidden))


def test_parameters_round_trip_into_a_store_and_a_client():
    source, target = model(seed=1), model(seed=2)
    store = ParameterStore(source)
    flat = torch.empty(store.numel)
    store.read_flat(flat)
    packed = codec.pack_parameters(codec.tensor_layout(source), flat.numpy(), 7, "run", 1.0, msg())
    data = codec.unpack_parameters(codec.tensor_layout(target), packed)
    local = ParameterStore(target)
    local.publish_flat(torch.from_numpy(data), 7)
    client = ParameterClient(local, clone_model(target))
    assert client.version == 7
    for a, b in zip(source.state_dict().values(), client.model.state_dict().values()):
        torch.testing.assert_close(a, b)


def test_parameters_of_another_shape_are_refused_naming_the_tensor():
    big, small = model((8, 8)), model((8, 9))
    store = ParameterStore(big)
    flat = torch.empty(store.numel)
    store.read_flat(flat)
    packed = codec.pack_parameters(codec.tensor_layout(big), flat.numpy(), 1, "run", 1.0, msg())
    with pytest.raises(codec.ParametersRefused, match=r"tensor layers\.2\.weight is \(8, 8\) in the message, \(9, 8\)"):
        codec.unpack_parameters(codec.tensor_layout(small), packed)
    packed.data = packed.data.copy()
    packed.data[-1] = np.inf
    name = codec.tensor_layout(big)[-1][0]
    with pytest.raises(codec.ParametersRefused, match=f"tensor {name} holds NaN"):
        codec.unpack_parameters(codec.tensor_layout(big), packed)


# -- the replay's block insert ---------------------------------------------------------------------------------
@pytest.mark.parametrize("blocks", [[3, 4], [6, 6, 6], [25], [9, 1, 13]])
def test_block_insert_matches_row_by_row_inserts(blocks):
    by_row, by_block = (ReplayMemory.with_fields(FIELDS, 10) for _ in range(2))
    layout = codec.RowLayout.of(FIELDS)
    for i, count in enumerate(blocks):
        rows = random_rows(count, seed=i)
        for row in rows:
            by_row.add_row(row)
        by_block.add_block(codec.unpack_rows(layout, codec.pack_rows(layout, rows, msg())))
    a, b = by_row.state_dict(), by_block.state_dict()
    for key in a:
        torch.testing.assert_close(a[key], b[key], msg=key)
    assert by_row.counts() == by_block.counts()


# -- actor host --------------------------------------------------------------------------------------------------
class Clock:
    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


def test_outbox_sends_full_batches_and_after_the_period_and_holds_rows_until_it_can_send():
    clock, sent = Clock(), []
    outbox = ExperienceOutbox(FIELDS, batch_rows=4, batch_period_s=0.5, tag=lambda: ("run", 3), clock=clock,
                              hold_rows=80)
    rows = random_rows(30)
    for row in rows[:10]:  # no sender yet: rows wait, bounded
        assert outbox.try_add_many([row])
    assert len(outbox) == 10 and sent == []
    outbox.send = lambda part, run_id, version: sent.append((len(part), run_id, version))
    outbox.add_row(rows[10])
    assert sent == [(4, "run", 3), (4, "run", 3), (3, "run", 3)]
    outbox.add_row(rows[11])
    assert len(sent) == 3  # 1 row, period not over
    clock.now = 0.6
    assert outbox.flush(force=False) == 1 and sent[-1] == (1, "run", 3)
    assert outbox.rows_sent == 12 and outbox.counts()["inserted"] == 12
    outbox.send = None
    for row in random_rows(200):
        outbox.add_row(row)
    assert len(outbox) == outbox.capacity == 80 and outbox.rows_dropped == 200 - outbox.capacity


class FakeLink:
    """rospy's queued publisher as the outbox meets it: a message goes to the subscribers connected when it is
    published (with none it is gone), and a connection's queue drops its oldest message beyond ``queue_size``;
    ``write`` is the connection's writer thread putting queued messages on the wire."""

    def __init__(self, queue_size=20):
        self.connected = False
        self.queue_size = queue_size
        self.queue = collections.deque()
        self.delivered, self.lost = [], 0

    def publish(self, rows, run_id, version):
        if not self.connected:
            self.lost += len(rows)
            return
        if len(self.queue) == self.queue_size:
            self.lost += len(self.queue.popleft())
        self.queue.append(list(rows))

    def room(self):
        return self.queue_size - len(self.queue) if self.connected else 0

    def write(self, batches=1 << 30):
        while self.queue and batches > 0:
            self.delivered.extend(self.queue.popleft())
            batches -= 1


def wired_outbox(link, clock, **kwargs):
    outbox = ExperienceOutbox(FIELDS, batch_rows=50, batch_period_s=0.1, tag=lambda: ("", 0), clock=clock, **kwargs)
    outbox.send, outbox.listening, outbox.room = link.publish, lambda: link.connected, link.room
    return outbox


def test_rows_stored_before_the_learner_host_listens_are_held_and_all_arrive_once_it_does():
    # Issue #28 item 15: an actor host started ~20 s before its learner host counted 1,578 rows as sent that
    # rospy had published to no subscriber, and no drop counter had them.
    clock, link = Clock(), FakeLink(queue_size=20)
    outbox = wired_outbox(link, clock)
    rows = random_rows(1578)
    for i, row in enumerate(rows):
        clock.now = 0.0127 * i
        outbox.add_row(row)
        if i % 8 == 0:
            outbox.flush(False)  # the ROS link's timer
    assert link.lost == 0 and not link.queue and outbox.rows_sent == 0
    assert outbox.held == 1578 and outbox.rows_dropped == 0 and outbox.inserted == 1578
    link.connected = True  # the learner host's subscriber connects
    outbox.flush(False)
    # as much as the publisher's queue takes (20 batches), not all 32 at once: a full queue drops its oldest
    assert len(link.queue) == 20 and outbox.rows_sent == 1000 and outbox.held == 578 and link.lost == 0
    while outbox.held:
        clock.now += 0.1
        link.write(batches=7)  # a slow wire
        outbox.flush(False)
    link.write()
    assert link.lost == 0 and outbox.rows_sent == len(link.delivered) == 1578 and outbox.rows_dropped == 0
    for sent, row in zip(link.delivered, rows):  # all of them, oldest first
        assert all(torch.equal(a, b) for a, b in zip(sent, row))
    # a link that cannot tell its room: whether anybody listens is enough to hold the rows
    quiet = FakeLink()
    outbox = ExperienceOutbox(FIELDS, batch_rows=50, batch_period_s=0.1, tag=lambda: ("", 0), clock=clock)
    outbox.send, outbox.listening = quiet.publish, lambda: quiet.connected
    for row in rows[:120]:
        outbox.add_row(row)
    assert outbox.flush() == 0 and outbox.held == 120 and quiet.lost == 0
    quiet.connected = True
    assert outbox.flush() == 120 and len(quiet.queue) == 3 and quiet.lost == 0


def test_an_rl_actor_host_drops_and_counts_rows_while_no_learner_host_listens():
    """An RL actor host does not hold rows for an absent learner host: its rate limiter paces the world by the
    learner it hears, and a held backlog reaching the learner in one burst ran it past the lag the limiter keeps
    (remote_three_hosts.test's RL phase: lag 246 against 200, and a rate timeout). Nothing is lost unseen:
    the rows are counted as no_learner_host and left out of ``inserted``, the limiter's count."""
    clock, link, warnings = Clock(), FakeLink(queue_size=20), []
    outbox = wired_outbox(link, clock, warn=warnings.append)
    outbox.hold_while_unheard = False
    rows = random_rows(300)
    for i, row in enumerate(rows[:200]):
        clock.now = 0.01 * i
        outbox.add_row(row)
        outbox.flush(False)
    assert outbox.held == 0 and outbox.rows_sent == 0 and link.lost == 0
    assert outbox.rows_dropped == 200 and dict(outbox.dropped) == {"no_learner_host": 200}
    assert outbox.inserted == 0 and len(warnings) == 1 and "does not hold" in warnings[0]
    link.connected = True
    for row in rows[200:]:
        outbox.add_row(row)
    outbox.flush()
    link.write()
    assert outbox.rows_sent == len(link.delivered) == 100 and outbox.inserted == 100 and outbox.rows_dropped == 200


def test_the_hold_is_bounded_and_what_it_cannot_keep_is_counted_by_reason_in_the_stats():
    clock, link = Clock(), FakeLink(queue_size=2)
    net = model()
    host = ActorHost(RemoteConfig(role="actor", host="h1", batch_rows=10), ParameterStore(net), net, FIELDS,
                     clock=clock)
    outbox, warnings = host.outbox, []
    assert outbox.capacity >= 20 * 10 and outbox.capacity == ExperienceOutbox.HOLD_BYTES // (3 * 600 + 4 * 12)
    outbox.capacity, outbox.warn = 200, warnings.append
    outbox.send, outbox.listening, outbox.room = link.publish, lambda: link.connected, link.room
    rows = random_rows(500)
    for row in rows:  # no learner host listens
        outbox.add_row(row)
    assert outbox.held == 200 and outbox.rows_dropped == 300 and outbox.inserted == 200
    assert len(warnings) == 1 and "no learner host listens" in warnings[0] and "200 rows" in warnings[0]
    stats = host.stats()
    assert (stats["rows_held"], stats["rows_dropped"], stats["dropped"]) == (200, 300, {"no_learner_host": 300})
    link.connected = True  # it listens, then its link stalls: 2 batches fit the queue, the rest is held
    outbox.flush()
    assert len(link.queue) == 2 and outbox.held == 180 and link.lost == 0
    for row in random_rows(100, seed=1):
        outbox.add_row(row)
    assert outbox.held == 200 and outbox.dropped == {"no_learner_host": 300, "link_full": 80} and link.lost == 0
    assert len(warnings) == 2 and "takes no more" in warnings[1]
    while outbox.held:  # the link is back: 2 batches a flush, as the queue frees
        link.write()
        outbox.flush(False)
        assert len(link.queue) <= 2
    link.write()
    assert outbox.held == 0 and len(link.delivered) == 220 and outbox.rows_sent == 220 and link.lost == 0
    assert host.stats()["dropped"] == {"link_full": 80, "no_learner_host": 300}
    assert outbox.inserted == outbox.rows_sent  # what the warm-up counts: all of it out, the dropped not


def test_actor_host_stats_show_a_cut_link_by_the_age_of_what_it_last_heard():
    # Issue #28 item 16: during a 10 s cut the actor host reported version_lag 0 throughout (the lag is from the
    # version last heard). The ages and the link state show the cut.
    from tf_node.msg import RemoteStats

    clock, learner, net = Clock(), model(seed=1), model(seed=2)
    host = ActorHost(RemoteConfig(role="actor", host="h1"), ParameterStore(net), net, FIELDS, clock=clock)
    stats = host.stats()
    assert (stats["link"], stats["parameters_age_s"], stats["learner_heard_age_s"]) == ("waiting", -1.0, -1.0)
    learner_store = ParameterStore(learner)
    broadcaster = Broadcaster(RemoteConfig(), learner_store, learner, "run-a")
    for _ in range(3):
        learner_store.publish(learner)
    clock.now = 10.0
    latched = broadcaster.make(msg())
    assert host.inbox.apply(latched)
    host.inbox.heard_version(3)
    stats = host.stats()
    assert (stats["link"], stats["parameters_age_s"], stats["version_lag"]) == ("up", 0.0, 0)
    clock.now = 11.0
    host.inbox.heard_version(3)  # the learner's ~parameter_version at 2 Hz: the link is up, no new parameters
    clock.now = 11.5
    assert not host.inbox.apply(latched)  # the latched copy again on a reconnect: heard, not newer
    stats = host.stats()
    assert stats["link"] == "up" and stats["parameters_age_s"] == 1.5 and stats["learner_heard_age_s"] == 0.0
    clock.now = 11.5 + LinkWatch.STALE_S  # the cut: nothing heard
    stats = host.stats()
    assert (stats["link"], stats["learner_heard_age_s"], stats["version_lag"]) == ("stale", 2.0, 0)
    clock.now = 21.5  # 10 s into it
    stats = host.stats()
    assert stats["link"] == "down" and stats["learner_heard_age_s"] == 10.0 and stats["parameters_age_s"] == 11.5
    assert stats["version_lag"] == 0, "the lag alone does not show it"
    assert (stats["link_stale_s"], stats["link_down_s"]) == (LinkWatch.STALE_S, LinkWatch.DOWN_S) == (2.0, 5.0)
    for key in ("link", "link_stale_s", "link_down_s", "learner_heard_age_s", "parameters_age_s", "rows_held",
                "rows_dropped", "dropped"):  # ~remote_stats carries them (ros.py fills each by its name)
        assert key in RemoteStats.__slots__, key
    clock.now = 22.0  # the link is back: the version heard first, then a new broadcast
    host.inbox.heard_version(40)
    stats = host.stats()
    assert stats["link"] == "up" and stats["version_lag"] == 37 and stats["parameters_age_s"] == 12.0
    learner_store.publish(learner)
    assert host.inbox.apply(broadcaster.make(msg()))
    assert host.stats()["parameters_age_s"] == 0.0


def test_outbox_counts_a_batch_while_another_thread_sends_it():
    # test_rl_across_hosts... failed once in CI with 110 random steps for a warm-up of 100: while the ROS link's
    # timer was sending a batch (slow on a loaded machine), its rows were neither pending nor sent, so the
    # actor host's warm-up undercounted by a batch and acted at random for one batch too long.
    outbox = ExperienceOutbox(FIELDS, batch_rows=10, batch_period_s=0.0, tag=lambda: ("run", 1), clock=Clock())
    sending, release = threading.Event(), threading.Event()

    def slow_send(part, run_id, version):
        sending.set()
        assert release.wait(10)

    for row in random_rows(5):
        outbox.try_add_many([row])
    outbox.send = slow_send
    link = threading.Thread(target=outbox.flush)
    link.start()
    try:
        assert sending.wait(10)
        assert len(outbox) == 0 and outbox.rows_sent == 0
        assert outbox.inserted == 5  # on its way, still stored by this host's actors
    finally:
        release.set()
        link.join(10)
    assert outbox.rows_sent == 5 and outbox.inserted == 5


def test_inbox_applies_new_versions_keeps_its_snapshot_on_a_refusal_and_restarts_with_a_new_run():
    learner, actor = model(seed=1), model(seed=2)
    learner_store, actor_store = ParameterStore(learner), ParameterStore(actor)
    lag = LagClock(wall=lambda: 10.25)
    inbox = ParameterInbox(actor_store, actor, lag)
    client = TimedParameterClient(actor_store, clone_model(actor), lag=lag)
    broadcaster = Broadcaster(RemoteConfig(publish_every_versions=1), learner_store, learner, "run-a")
    learner_store.publish(learner)
    packed = broadcaster.make(msg())
    packed.published_wall = 10.0
    assert inbox.apply(packed) and actor_store.version == 1 and inbox.run_id == "run-a"
    assert client.maybe_refresh() and lag.median_ms() == pytest.approx(250.0)
    assert not inbox.apply(packed) and inbox.stale == 1  # the latched copy again
    wrong = Broadcaster(RemoteConfig(), ParameterStore(model((8, 9))), model((8, 9)), "run-a")
    wrong.store.set_version(5)
    with pytest.raises(codec.ParametersRefused, match="tensor"):
        inbox.apply(wrong.make(msg()))
    assert actor_store.version == 1 and inbox.refused == 1 and "tensor" in inbox.last_refusal
    restarted = Broadcaster(RemoteConfig(), ParameterStore(learner), learner, "run-b")
    assert inbox.apply(restarted.make(msg())) and actor_store.version == 0 and inbox.run_id == "run-b"
    inbox.heard_version(12)
    assert inbox.version_lag == 12


def test_broadcast_every_k_versions_or_after_t_seconds():
    clock, net = Clock(), model()
    store = ParameterStore(net)
    broadcaster = Broadcaster(RemoteConfig(publish_every_versions=3, publish_period_s=1.0), store, net, "r",
                              clock=clock)
    assert broadcaster.due()  # the first, at version 0
    broadcaster.make(msg())
    assert not broadcaster.due()
    store.publish(net)
    store.publish(net)
    assert not broadcaster.due()  # 2 versions, 0 s
    store.publish(net)
    assert broadcaster.due()  # 3 versions
    broadcaster.make(msg())
    store.publish(net)
    clock.now = 1.5
    assert broadcaster.due()  # 1 version, 1.5 s


# -- learner host ----------------------------------------------------------------------------------------------
def test_ingest_counts_rows_by_host_and_drops_by_host_and_reason():
    net = model()
    store = ParameterStore(net)
    store.publish(net)
    replay = ReplayMemory.with_fields(FIELDS, 100)
    warnings = []
    ingest = ExperienceIngest(replay, store, "run", warn=warnings.append)
    layout = codec.RowLayout.of(FIELDS)

    def batch(host, count=5, run_id="run", version=1):
        return codec.pack_rows(layout, random_rows(count), msg(host=host, run_id=run_id, parameter_version=version))

    assert ingest.accept(batch("a")) == 5 and ingest.accept(batch("b", 3)) == 3
    assert ingest.accept(batch("c", 2, run_id="", version=0)) == 2  # the initial parameters
    nan = batch("b")
    nan.data[0] = np.nan
    short = batch("a")
    short.rows = 6
    for bad in (nan, short, batch("a", version=2), batch("b", run_id="old-run"), batch("b", run_id="old-run")):
        assert ingest.accept(bad) == 0
    totals = ingest.totals()
    assert totals["rows"] == {"a": 5, "b": 3, "c": 2} and len(replay) == 10
    assert totals["dropped"] == {"a unknown_version": 1, "a wrong_shape": 1, "b not_finite": 1,
                                 "b unknown_version": 2}
    assert totals["rows_dropped"] == 26
    assert len(warnings) == 4 and any("b" in w and "old-run" in w for w in warnings)


def test_a_group_member_that_has_not_heard_the_run_yet_waits_for_it_before_judging_a_batch():
    # Seen in CI: rank 1 of a learner group dropped its actor host's first batch as "unknown_version" (run ''),
    # because the actor host had heard rank 0's latched run id before rank 1 did.
    net = model()
    store = ParameterStore(net)
    layout = codec.RowLayout.of(FIELDS)
    batch = codec.pack_rows(layout, random_rows(5), msg(host="h3", run_id="rank0-run", parameter_version=0))
    impatient = ExperienceIngest(ReplayMemory.with_fields(FIELDS, 100), store, "")
    assert impatient.accept(batch) == 0 and impatient.totals()["dropped"] == {"h3 unknown_version": 1}
    member = ExperienceIngest(ReplayMemory.with_fields(FIELDS, 100), store, "", run_wait_s=10.0)
    accepted = []
    waiting = threading.Thread(target=lambda: accepted.append(member.accept(batch)))
    waiting.start()
    waiting.join(0.3)
    assert waiting.is_alive() and not accepted  # held for the run id ...
    member.run_id = "rank0-run"
    waiting.join(10)
    assert accepted == [5] and member.totals()["dropped"] == {}  # ... then judged by it
    stale = codec.pack_rows(layout, random_rows(2), msg(host="h3", run_id="old-run", parameter_version=3))
    assert member.accept(stale) == 0  # known by now: another run's batch is dropped at once, as before
    # With no rank 0 at all, the wait is once: the batches after it are dropped and counted at once.
    alone = ExperienceIngest(ReplayMemory.with_fields(FIELDS, 100), store, "", run_wait_s=0.5)
    started = time.monotonic()
    assert [alone.accept(batch) for _ in range(20)] == [0] * 20
    # a wait per batch would take 10 s
    assert time.monotonic() - started < 5.0 and alone.totals()["dropped"] == {"h3 unknown_version": 20}


def test_a_pace_report_never_reads_a_batch_in_the_replay_but_not_in_its_hosts_rows():
    # Under load the tiny RL-across-hosts test ran 3-20 random steps past min_size: a report made while a batch
    # was being inserted had it in the replay's count and not in the host's rows, or the other way round, and
    # the actor host's rows in flight (its rows sent less those counted there) were off by the batch.
    net = model()
    store = ParameterStore(net)
    replay = ReplayMemory.with_fields(FIELDS, 100)
    ingest = ExperienceIngest(replay, store, "run")
    inside, go_on = threading.Event(), threading.Event()
    add_block = replay.add_block

    def slow_add_block(columns):  # the batch is in the replay, its host's rows not yet counted
        count = add_block(columns)
        inside.set()
        go_on.wait(10)
        return count
    replay.add_block = slow_add_block
    packed = codec.pack_rows(codec.RowLayout.of(FIELDS), random_rows(5), msg(host="h1", run_id="", parameter_version=0))
    accepting = threading.Thread(target=ingest.accept, args=(packed,))
    accepting.start()
    assert inside.wait(10)
    reports = []
    progress = Progress(RemoteConfig(), replay, store, ingest, lambda: 0, lambda: True, 1.0)
    reporting = threading.Thread(target=lambda: reports.append(progress.make(msg())))
    reporting.start()
    reporting.join(0.3)
    assert reporting.is_alive() and not reports  # it waits for the batch's count ...
    go_on.set()
    accepting.join(10)
    reporting.join(10)
    assert (reports[0].inserted, reports[0].senders, reports[0].rows_received) == (5, ["h1"], [5])  # ... then both


# -- RL transitions ----------------------------------------------------------------------------------------------
RL_FIELDS = [("obs_0", (5,)), ("action", (2,)), ("reward", (1,)), ("next_obs_0", (5,)), ("terminal", (1,))]


def rl_rows(count, seed=0):
    g = torch.Generator().manual_seed(seed)
    return [(torch.randn(5, generator=g), torch.rand(2, generator=g) * 2 - 1, torch.randn(1, generator=g),
             torch.randn(5, generator=g), torch.tensor([float(i % 7 == 0)])) for i in range(count)]


def test_rl_transitions_arrive_as_they_left_and_bad_ones_are_dropped_by_host_and_reason():
    from tf_node.algorithms import build_algorithm, policy_model_config

    config = load_config({"algorithm": {"name": "td3", "critic_hidden": [8]},
                          "model": {"input_shapes": [[5]], "output_shape": [2], "hidden": [8]}})
    fields = build_algorithm(config, MLP([[5]], [2], [8])).replay_fields()
    assert [(name, tuple(shape)) for name, shape in fields] == RL_FIELDS  # the columns the rule lays out
    net = model()
    store = ParameterStore(net)
    store.publish(net)
    replay = ReplayMemory.with_fields(RL_FIELDS, 100)
    warnings = []
    ingest = ExperienceIngest(replay, store, "run", warn=warnings.append)
    layout = codec.RowLayout.of(RL_FIELDS)

    def batch(rows, host="h1", version=1, fields=RL_FIELDS):
        return codec.pack_rows(codec.RowLayout.of(fields), rows, msg(host=host, run_id="run", parameter_version=version))

    rows = rl_rows(12)
    assert ingest.accept(batch(rows)) == 12
    stored = replay.state_dict()
    for i, (name, _) in enumerate(RL_FIELDS):
        torch.testing.assert_close(stored[name][:12], torch.stack([row[i] for row in rows]), msg=name)
    scaled = [(o, a * 1.5, r, n, t) for o, a, r, n, t in rl_rows(3)]  # bounds-scaled actions, not [-1, 1]
    half = [(o, a, r, n, t * 0 + 0.5) for o, a, r, n, t in rl_rows(3)]
    nan = batch(rl_rows(3))
    nan.data[7] = np.nan
    wide = [("obs_0", (6,))] + RL_FIELDS[1:]
    bad = {"scaled": batch(scaled, "h2"), "half": batch(half, "h3"), "nan": nan, "version": batch(rl_rows(2), version=9),
           "shape": batch([(torch.zeros(6),) + row[1:] for row in rl_rows(2)], fields=wide),
           "fields": batch(rl_rows(2), fields=[(n.replace("terminal", "done"), s) for n, s in RL_FIELDS])}
    for name, message in bad.items():
        assert ingest.accept(message) == 0, name
    assert ingest.totals()["dropped"] == {"h1 not_finite": 1, "h1 unknown_version": 1, "h1 wrong_fields": 1,
                                          "h1 wrong_shape": 1, "h2 out_of_range": 1, "h3 out_of_range": 1}
    assert len(replay) == 12 and any("action spans" in w for w in warnings)
    assert any("terminal holds" in w for w in warnings)


def report(updates, inserted, rows=(), min_size=10, ratio=1.0, learning=True, run_id="run"):
    return msg(run_id=run_id, updates=updates, inserted=inserted, min_size=min_size, updates_per_sample=ratio,
               learning=learning, senders=[h for h, _ in rows], rows_received=[n for _, n in rows])


def test_learner_host_reports_its_pace_every_period_whether_or_not_the_version_moved():
    clock, net = Clock(), model()
    store = ParameterStore(net)
    replay = ReplayMemory.with_fields(RL_FIELDS, 100, min_size=10)
    ingest = ExperienceIngest(replay, store, "run-7")
    updates = [0]
    progress = Progress(RemoteConfig(progress_period_s=0.5), replay, store, ingest, lambda: updates[0],
                        lambda: True, 1.0, clock=clock)
    assert progress.due()
    first = progress.make(msg())
    assert (first.inserted, first.updates, first.min_size, first.senders, first.run_id) == (0, 0, 10, [], "run-7")
    assert not progress.due()
    ingest.accept(codec.pack_rows(codec.RowLayout.of(RL_FIELDS), rl_rows(6), msg(host="h1", run_id="",
                                                                                 parameter_version=0)))
    clock.now = 0.5
    assert progress.due()  # the version did not move; the pace goes out anyway
    second = progress.make(msg())
    assert (second.inserted, second.senders, second.rows_received, second.parameter_version) == (6, ["h1"], [6], 0)


def test_actor_host_pace_counts_its_rows_in_flight_for_the_warm_up_and_the_learners_lag_as_reported():
    clock, stored = Clock(), [0]
    pace = LearnerPace("h1", lambda: stored[0], timeout_s=1.0, clock=clock)
    assert pace.warming_up(-1) and pace.warming_up(0) and not pace.ready and not pace.learning()
    stored[0] = 8
    pace.report(report(0, 6, [("h1", 5), ("h2", 1)]))
    assert pace.inserted == 6 + 3 and pace.warming_up(-1) and not pace.ready  # 3 of this host's rows in flight
    stored[0] = 12
    assert pace.inserted == 13 and not pace.warming_up(-1) and pace.warming_up(20)
    assert pace.learning() and pace.lag() == (6 - 10) * 1.0 - 0
    clock.now = 0.5
    pace.report(report(3, 25, [("h1", 12), ("h2", 13)]))
    assert pace.ready and pace.lag() == 12.0 and pace.in_flight() == 0
    clock.now = 1.2  # no report for 0.7 s: still fresh
    assert pace.learning()
    clock.now = 1.6
    assert not pace.learning(), "a stale pace must not hold the actors"
    # Rows lost on the way (a link down, a restarted learner host) stop counting once they are older than
    # timeout_s: only the rows stored within it are taken as in flight.
    pace.report(report(3, 25, [("h1", 12)]))
    stored[0] = 112
    clock.now = 2.0
    pace.report(report(3, 25, [("h1", 12)]))
    assert pace.in_flight() == 100
    clock.now = 3.1
    pace.report(report(3, 25, [("h1", 12)]))
    assert pace.in_flight() == 0
    pace.report(report(20, 25, ratio=0.0))
    assert not pace.learning()  # no ratio on the learner host: nothing to wait for


def test_remote_rate_limiter_waits_until_a_report_shows_the_learners_caught_up():
    pace = LearnerPace("h1", lambda: 0, timeout_s=5.0)
    limiter = RemoteRateLimiter(pace, max_lag=4, max_wait_s=2.0)
    limiter.wait()  # nothing heard yet: no wait
    pace.report(report(10, 20, min_size=10))  # lag 0
    limiter.wait()
    assert limiter.waits == 0
    pace.report(report(10, 40, min_size=10))  # lag 20 > 4
    later = threading.Timer(0.2, lambda: pace.report(report(28, 40, min_size=10)))  # lag 2
    started = time.monotonic()
    later.start()
    limiter.wait()
    waited = time.monotonic() - started
    assert limiter.waits == 1 and limiter.timeouts == 0 and 0.15 < waited < 1.5
    assert 0.15 < limiter.wait_s <= waited  # the seconds it waited, summed
    pace.report(report(10, 40, min_size=10))
    short = RemoteRateLimiter(pace, max_lag=4, max_wait_s=0.1)
    short.wait()
    assert short.timeouts == 1  # a learner that does not catch up does not stop the actor
    pace.report(report(10, 40, min_size=10, learning=False))
    short.wait()
    assert short.waits == 1  # learning stopped on the learner host: no wait


# -- two Systems through the codec --------------------------------------------------------------------------------
def node_config(tmp_path, role, **overrides):
    values = {
        "seed": 0,
        "model": {"input_shapes": [[3]], "output_shape": [3], "hidden": [16, 16]},
        "learners": {"count": 0 if role == "actor" else 1, "mode": "thread" if role == "learner" else "serial",
                     "batch_size": 8, "learning_rate": 3e-3},
        "replay": {"capacity": 500, "min_size": 20},
        "actors": {"namespaces": [""] if role == "actor" else []},
        "transfer": {"files": ["demo_linear.py"] if role == "actor" else [], "watch": False},
        "remote": {"role": role, "host": f"{role}-host", "batch_rows": 10, "publish_every_versions": 5},
        "checkpoint_path": str(tmp_path / f"{role}.pt"),
    }
    values.update(overrides)
    return load_config(values)


def test_an_actor_host_and_a_learner_host_joined_through_the_messages(tmp_path):
    from geometry_msgs.msg import Vector3, Vector3Stamped

    from tf_node.remote.learner_host import Broadcaster as LearnerBroadcaster

    learner = System(node_config(tmp_path, "learner"), FakeAdapter(), log=lambda line: None)
    actor = System(node_config(tmp_path, "actor"), FakeAdapter(), log=lambda line: None)
    learner.start()
    actor.start()
    try:
        ingest = ExperienceIngest(learner.replay, learner.store, "run-1")
        broadcaster = LearnerBroadcaster(learner.config.remote, learner.store, learner.model, "run-1")
        outbox, inbox = actor.remote.outbox, actor.remote.inbox
        outbox.send = lambda rows, run_id, version: ingest.accept(codec.pack_rows(
            outbox.layout, rows, msg(host=actor.remote.host, run_id=run_id, parameter_version=version)))
        a = torch.tensor([[0.5, -0.3, 0.2], [0.1, 0.8, -0.4], [-0.6, 0.2, 0.3]])
        g = torch.Generator().manual_seed(0)
        deadline = time.monotonic() + 60
        stamp = 0
        while learner.store.version < 50 and time.monotonic() < deadline:
            for _ in range(10):
                stamp += 1
                x = torch.rand(3, generator=g) * 2 - 1
                for topic, value in (("/demo/state", x), ("/demo/target", a @ x)):
                    m = Vector3Stamped(vector=Vector3(*(float(v) for v in value)))
                    m.header.stamp.secs = stamp
                    actor.adapter.deliver(topic, m)
            if broadcaster.due():
                inbox.apply(broadcaster.make(msg()))
            time.sleep(0.01)
        assert learner.store.version >= 50, "the learner host did not learn from the actor host's rows"
        assert ingest.totals()["rows"][actor.remote.host] == outbox.rows_sent > 0
        assert ingest.totals()["dropped"] == {}
        assert actor.status()["learner_updates"] == 0  # no learner on the actor host
        m = Vector3Stamped(vector=Vector3(0.1, 0.2, 0.3))
        m.header.stamp.secs = stamp + 1
        actor.adapter.deliver("/demo/state", m)  # the next step acts on the last broadcast version
        assert actor.actors[0].parameters.version == actor.store.version > 0
        assert len(actor.remote.lag.lags_ms) > 0
        assert actor.remote.stats()["run_id"] == "run-1"
    finally:
        actor.shutdown()
        learner.shutdown()


@pytest.mark.parametrize("role, overrides, key", [
    ("sideways", {}, "remote.role"),
    ("actor", {"learners": {"count": 1}}, "learners.count"),
    ("actor", {"algorithm": {"name": "td3"}, "learners": {"count": 0}, "actors": {"namespaces": [""]},
               "remote": {"role": "actor", "progress_timeout_s": 0.1}}, "remote.progress_timeout_s"),
    ("learner", {"learners": {"count": 1, "mode": "serial"}}, "learners.mode"),
])
def test_remote_config_errors_name_the_key(tmp_path, role, overrides, key):
    values = {"remote": {"role": role}, "actors": {"namespaces": []}}
    values.update(overrides)
    with pytest.raises(ConfigError, match=key):
        load_config(values)


def test_without_local_actors_only_a_learner_host_may_run():
    with pytest.raises(ConfigError, match="actors.namespaces"):
        load_config({"actors": {"namespaces": []}})
    load_config({"actors": {"namespaces": []}, "remote": {"role": "learner"}, "learners": {"mode": "process"}})


def test_rl_across_hosts_an_actor_host_and_a_learner_host_keep_the_ratio_and_the_warm_up(tmp_path):
    """TD3 on the point task (test_rl_system's) with its world on an actor host and a thread learner on the
    learner host, joined through the codec and the pace reports as the ROS link joins them: the warm-up ends
    at the learner host's min_size, the ratio holds within max_lag plus what a report period lets through,
    the actor host runs its evaluations and counts the learner host's updates in them."""
    from test_rl_system import POINT_TF, PointWorlds

    common = {"seed": 3, "algorithm": {"name": "td3", "critic_hidden": [32, 32]},
              "model": {"input_shapes": [[1]], "output_shape": [1], "hidden": [32, 32]},
              "replay": {"capacity": 5000, "min_size": 100}, "checkpoint_every_s": 0}
    remote = {"batch_rows": 10, "batch_period_s": 0.02, "publish_every_versions": 5, "publish_period_s": 0.02,
              "progress_period_s": 0.02}
    learner = System(load_config(dict(common, learners={"mode": "thread", "batch_size": 32, "learning_rate": 3e-3,
                                                        "updates_per_sample": 1.0},
                                      actors={"namespaces": []}, transfer={"files": []},
                                      remote=dict(remote, role="learner"), checkpoint_path=str(tmp_path / "l.pt"))),
                     FakeAdapter(), log=lambda line: None)
    actor = System(load_config(dict(common, learners={"count": 0, "mode": "thread", "max_update_lag": 4,
                                                      "max_wait_s": 2.0},
                                    actors={"namespaces": ["p0"], "exploration": [0.1]},
                                    episodes={"max_steps": 25, "eval_every_steps": 700, "eval_episodes": 2},
                                    transfer={"files": [POINT_TF], "watch": False},
                                    remote=dict(remote, role="actor", host="h1"),
                                    checkpoint_path=str(tmp_path / "a.pt"))),
                   FakeAdapter(), log=lambda line: None)
    learner.start()
    actor.start()
    stop, lags = threading.Event(), []
    try:
        ingest = ExperienceIngest(learner.replay, learner.store, "run-1")
        broadcaster = Broadcaster(learner.config.remote, learner.store, learner.model, "run-1")
        progress = Progress(learner.config.remote, learner.replay, learner.store, ingest,
                            lambda: sum(s["updates"] for s in learner.learner_stats()),
                            lambda: learner.learners.learning, 1.0)
        outbox, inbox, pace = actor.remote.outbox, actor.remote.inbox, actor.remote.pace
        outbox.send = lambda rows, run_id, version: ingest.accept(codec.pack_rows(
            outbox.layout, rows, msg(host="h1", run_id=run_id, parameter_version=version)))

        def link():  # the ROS link's timer, broadcast thread and subscribers
            while not stop.is_set():
                outbox.flush(False)
                if broadcaster.due():
                    inbox.apply(broadcaster.make(msg()))
                if progress.due():
                    pace.report(progress.make(msg()))
                    inserted = learner.replay.inserted
                    lags.append(inserted - 100 - sum(s["updates"] for s in learner.learner_stats()))
                time.sleep(0.002)
        pump = threading.Thread(target=link, daemon=True)
        pump.start()
        deadline = time.monotonic() + 10
        while not pace.reports and time.monotonic() < deadline:  # the actor host has heard the learner host
            time.sleep(0.01)
        worker = actor.actors[0]
        decided = []
        random_phase = worker.random_phase
        worker.random_phase = lambda: decided.append(random_phase()) or decided[-1]
        started = time.monotonic()
        PointWorlds(actor, ["p0"]).run(1500)
        seconds = time.monotonic() - started
        updates = sum(s["updates"] for s in learner.learner_stats())
        inserted = learner.replay.inserted
        print(f"rl across hosts: {actor.schedule.env_steps} env steps in {seconds:.1f} s, {inserted} transitions "
              f"in, {updates} updates, lag max {max(lags)}, waits {actor.rate_limiter.waits}, "
              f"evaluations {[(e.env_steps, e.success_rate, round(e.mean_return, 2)) for e in actor.episode_stats.evaluations]}")
        # The warm-up: random actions until the learner host's replay holds min_size transitions, as on one host.
        assert 100 <= sum(decided) <= 102 and not any(decided[sum(decided) + 1:])
        # The ratio from both sides: the learner never runs ahead of the transitions; the actor host holds back
        # when the reported lag passes max_lag, seen a report and a batch period late.
        assert updates <= inserted - 100 + 1
        # Unheld, the actor makes ~3 steps per update here (a lag of ~700 by the end); held, the lag stays within
        # max_lag (4) plus the steps of a report and a batch period (0.02 s each) and a batch (10 rows).
        assert max(lags) <= 100, max(lags)
        assert actor.rate_limiter.waits > 0 and actor.rate_limiter.timeouts == 0
        assert ingest.totals()["dropped"] == {} and inserted == outbox.rows_sent
        assert all(np.isfinite(s["loss"]) for s in learner.learner_stats())
        evaluations = actor.episode_stats.evaluations
        assert evaluations and actor.learner_updates() > 0
        # Loose but failable: untrained (or unheld: ~70 updates by then) the held-out return is about -5.
        assert evaluations[-1].mean_return > -3.0, evaluations
        assert actor.status()["episodes"]["actor_waits"] == actor.rate_limiter.waits
    finally:
        stop.set()
        actor.shutdown()
        learner.shutdown()
