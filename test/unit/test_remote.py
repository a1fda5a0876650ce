"""tf_node.remote without ROS: the message codec, the outbox and inbox of an actor host, the learner host's
ingest and broadcast rule, and two Systems (an actor host and a learner host) joined through the codec the
way the ROS link joins them."""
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
from tf_node.remote.actor_host import ExperienceOutbox, LagClock, ParameterInbox, TimedParameterClient
from tf_node.remote.learner_host import Broadcaster, ExperienceIngest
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
    outbox = ExperienceOutbox(FIELDS, batch_rows=4, batch_period_s=0.5, tag=lambda: ("run", 3), clock=clock)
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
    assert len(outbox) == outbox.capacity and outbox.rows_dropped == 200 - outbox.capacity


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
    ("actor", {"algorithm": {"name": "td3"}}, "remote.role"),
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
