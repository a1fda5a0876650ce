"""ParameterStore and ParameterClient: versions, refresh policy, whole snapshots, shared memory."""
import threading

import pytest
import torch
from torch import nn

from tf_node.core.parameters import ParameterClient, ParameterStore, clone_model


def _model(seed=0):
    torch.manual_seed(seed)
    # Several tensors of different sizes, and a floating buffer, so a torn copy would show.
    model = nn.Sequential(nn.Linear(8, 64), nn.ReLU(), nn.Linear(64, 64), nn.BatchNorm1d(64), nn.Linear(64, 3))
    return model


def _fill(model, value):
    with torch.no_grad():
        for tensor in list(model.parameters()) + list(model.buffers()):
            if tensor.is_floating_point():
                tensor.fill_(value)
    return model


def _values(model):
    return torch.cat([t.detach().reshape(-1) for t in list(model.parameters()) + list(model.buffers())
                      if t.is_floating_point()])


def test_publish_and_read_versions():
    source = _model()
    store = ParameterStore(source)
    assert store.version == 0
    reader = _fill(_model(1), 0.0)
    assert store.read_into(reader) == 0
    assert torch.equal(_values(reader), _values(source))
    _fill(source, 2.5)
    assert store.publish(source) == 1
    assert store.publish(source) == 2
    assert store.version == 2
    assert store.read_into(reader) == 2
    assert bool((_values(reader) == 2.5).all())
    store.set_version(40)
    assert store.version == 40
    assert store.publish(source) == 41


def test_client_refreshes_only_on_a_new_version():
    source = _model()
    store = ParameterStore(source)
    client = ParameterClient(store, clone_model(source))
    assert client.version == 0
    assert not client.maybe_refresh()
    _fill(source, 1.0)
    store.publish(source)
    assert bool((_values(client.model) != 1.0).any())  # nothing changes until the actor refreshes
    assert client.maybe_refresh()
    assert client.version == 1 and bool((_values(client.model) == 1.0).all())
    assert not client.maybe_refresh()


def test_client_checks_every_update_period_steps():
    source = _model()
    store = ParameterStore(source)
    client = ParameterClient(store, clone_model(source), update_period_steps=3)
    _fill(source, 1.0)
    store.publish(source)
    assert [client.maybe_refresh() for _ in range(3)] == [False, False, True]
    assert client.version == 1
    _fill(source, 2.0)
    store.publish(source)
    assert [client.maybe_refresh() for _ in range(3)] == [False, False, True]
    assert client.version == 2 and bool((_values(client.model) == 2.0).all())
    assert [client.maybe_refresh() for _ in range(3)] == [False, False, False]  # no new version


def test_clone_model_is_independent_and_frozen():
    source = _model()
    copy = clone_model(source)
    assert not copy.training and not any(p.requires_grad for p in copy.parameters())
    _fill(source, 3.0)
    assert bool((_values(copy) != 3.0).any())


def test_actor_copy_never_sees_a_half_written_snapshot():
    writer_model = _fill(_model(), 0.0)
    store = ParameterStore(writer_model)
    client = ParameterClient(store, clone_model(writer_model))
    done = threading.Event()

    def write():
        for k in range(1, 20001):
            if done.is_set():
                return
            _fill(writer_model, float(k))
            store.publish(writer_model)
        done.set()

    writer = threading.Thread(target=write)
    writer.start()
    torn, seen = [], set()
    try:
        while not done.is_set() and len(seen) < 100:
            if client.maybe_refresh():
                values = _values(client.model)
                seen.add(float(values[0]))
                if not bool((values == values[0]).all()):
                    torn.append(client.version)
    finally:
        done.set()
        writer.join()
    assert not torn, f"torn snapshots at versions {torn[:5]}"
    assert len(seen) > 1  # the reader really raced the writer


def _publish_in_child(store, value, done):
    model = _fill(_model(), value)
    store.publish(model)
    done.set()


def test_shared_store_works_across_a_spawned_process():
    context = torch.multiprocessing.get_context("spawn")
    source = _fill(_model(), 0.0)
    store = ParameterStore(source, shared=True, mp_context=context)
    client = ParameterClient(store, clone_model(source))
    done = context.Event()
    child = context.Process(target=_publish_in_child, args=(store, 7.0, done), daemon=True)
    child.start()
    child.join(60)
    assert child.exitcode == 0
    assert done.is_set()
    assert store.version == 1
    assert client.maybe_refresh()
    assert bool((_values(client.model) == 7.0).all())


def test_store_snapshot_size_matches_model():
    model = _model()
    store = ParameterStore(model)
    assert store.numel == _values(model).numel()
    with pytest.raises(RuntimeError):
        store.read_into(nn.Linear(100, 100))  # a model of another architecture cannot take the snapshot


def test_client_refreshes_at_most_every_update_period_s():
    from tf_node.core.parameters import ParameterClient, ParameterStore, clone_model
    from tf_node.models.mlp import MLP

    learner_model = MLP([[2]], [2], [4])
    store = ParameterStore(learner_model)
    now = [100.0]
    client = ParameterClient(store, clone_model(learner_model), update_period_s=1.0, clock=lambda: now[0])
    store.publish(learner_model)
    now[0] += 0.5
    assert not client.maybe_refresh()  # a new version, but too soon
    assert client.version == 0
    now[0] += 0.6
    assert client.maybe_refresh()
    assert client.version == 1
    store.publish(learner_model)
    now[0] += 0.1
    assert not client.maybe_refresh()


def test_client_skips_a_refresh_while_a_learner_holds_the_store():
    from tf_node.core.parameters import ParameterClient, ParameterStore, clone_model
    from tf_node.models.mlp import MLP

    learner_model = MLP([[2]], [2], [4])
    store = ParameterStore(learner_model)
    client = ParameterClient(store, clone_model(learner_model))
    store.publish(learner_model)
    store._lock.acquire()  # a learner publishing right now
    try:
        assert not client.maybe_refresh()
        assert client.version == 0
    finally:
        store._lock.release()
    assert client.maybe_refresh()
    assert client.version == 1
