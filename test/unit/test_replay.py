"""ReplayMemory: capacity bound, uniform sampling, readiness, counts, checkpoints, concurrent use."""
import threading

import pytest
import torch

from tf_node.core.replay import ReplayMemory


def _memory(capacity=5, min_size=0):
    return ReplayMemory([[2], [1]], [1], capacity, min_size)


def _add(memory, value):
    memory.add([torch.full((2,), float(value)), torch.full((1,), -float(value))], torch.tensor([float(value)]))


def _targets(memory):
    return memory.state_dict()["target"].flatten().tolist()


def test_capacity_bound_drops_oldest_and_counts_dropped():
    memory = _memory(capacity=4)
    for value in range(7):
        _add(memory, value)
    assert len(memory) == 4
    assert _targets(memory) == [3.0, 4.0, 5.0, 6.0]
    assert memory.counts() == {"size": 4, "capacity": 4, "inserted": 7, "sampled": 0, "dropped": 3}
    # Every input tensor moves with its target.
    inputs, target = memory.sample(50, torch.Generator().manual_seed(0))
    assert torch.equal(inputs[0][:, 0], target[:, 0]) and torch.equal(inputs[0][:, 1], target[:, 0])
    assert torch.equal(inputs[1][:, 0], -target[:, 0])
    assert set(target.flatten().tolist()) <= {3.0, 4.0, 5.0, 6.0}


def test_uniform_sampling_covers_all_slots():
    capacity, draws = 10, 20000
    memory = _memory(capacity=capacity)
    for value in range(capacity):
        _add(memory, value)
    _, target = memory.sample(draws, torch.Generator().manual_seed(1))
    counts = torch.bincount(target.flatten().long(), minlength=capacity).double()
    assert len(counts) == capacity and bool((counts > 0).all())
    expected = draws / capacity
    chi2 = float(((counts - expected) ** 2 / expected).sum())
    assert chi2 < 30.0  # 9 degrees of freedom: p ~ 0.0004 for a uniform sampler


def test_sampling_is_seeded():
    memory = _memory(capacity=8)
    for value in range(8):
        _add(memory, value)
    first = memory.sample(20, torch.Generator().manual_seed(3))[1]
    second = memory.sample(20, torch.Generator().manual_seed(3))[1]
    assert torch.equal(first, second)


def test_sampling_a_partly_filled_memory_sees_only_stored_samples():
    memory = _memory(capacity=100)
    for value in range(1, 4):
        _add(memory, value)
    _, target = memory.sample(500, torch.Generator().manual_seed(0))
    assert set(target.flatten().tolist()) == {1.0, 2.0, 3.0}


def test_min_size_readiness():
    memory = _memory(capacity=10, min_size=3)
    assert not memory.ready
    _add(memory, 1)
    _add(memory, 2)
    assert not memory.ready
    _add(memory, 3)
    assert memory.ready
    empty_ok = _memory(capacity=10, min_size=0)
    assert not empty_ok.ready  # even with min_size 0, an empty memory cannot be sampled
    _add(empty_ok, 1)
    assert empty_ok.ready


def test_empty_sample_raises_and_bad_capacity_rejected():
    with pytest.raises(RuntimeError, match="empty"):
        _memory().sample(1)
    with pytest.raises(ValueError, match="capacity"):
        ReplayMemory([[1]], [1], 0)


def test_counts_track_samples():
    memory = _memory(capacity=3)
    for value in range(2):
        _add(memory, value)
    memory.sample(4)
    memory.sample(6)
    assert memory.counts() == {"size": 2, "capacity": 3, "inserted": 2, "sampled": 10, "dropped": 0}


@pytest.mark.parametrize("inserted", [3, 5, 12])
def test_state_dict_round_trip_preserves_order_and_continues_the_ring(inserted):
    capacity = 5
    memory = _memory(capacity=capacity)
    for value in range(inserted):
        _add(memory, value)
    state = memory.state_dict()
    restored = _memory(capacity=capacity)
    _add(restored, 99)  # whatever was there before is replaced
    restored.load_state_dict(state)
    assert _targets(restored) == _targets(memory) == [float(v) for v in range(max(0, inserted - capacity), inserted)]
    assert restored.counts() == memory.counts()
    for key in ("input_0", "input_1", "target"):
        assert torch.equal(restored.state_dict()[key], state[key])
    # The next insert continues the ring: it overwrites the oldest when full, fills a free slot otherwise.
    _add(memory, 100)
    _add(restored, 100)
    assert _targets(restored) == _targets(memory)
    assert restored.counts() == memory.counts()
    _add(memory, 101)
    _add(restored, 101)
    assert _targets(restored) == _targets(memory)
    assert _targets(restored)[-2:] == [100.0, 101.0]


def test_load_into_a_smaller_memory_keeps_the_newest():
    memory = _memory(capacity=6)
    for value in range(6):
        _add(memory, value)
    small = _memory(capacity=3)
    small.load_state_dict(memory.state_dict())
    assert _targets(small) == [3.0, 4.0, 5.0]
    _add(small, 6)
    assert _targets(small) == [4.0, 5.0, 6.0]


def test_load_rejects_wrong_shapes():
    memory = _memory()
    _add(memory, 1)
    other = ReplayMemory([[3], [1]], [1], 5)
    with pytest.raises(ValueError, match="input_0"):
        other.load_state_dict(memory.state_dict())
    other = ReplayMemory([[2], [1]], [2], 5)
    with pytest.raises(ValueError, match="target"):
        other.load_state_dict(memory.state_dict())


def test_concurrent_add_and_sample_keep_counts_consistent():
    capacity, writers, per_writer, samplers, per_sampler, batch = 64, 3, 400, 2, 300, 4
    memory = _memory(capacity=capacity, min_size=1)
    _add(memory, 0)
    errors = []

    def write(offset):
        try:
            for i in range(per_writer):
                _add(memory, offset + i)
        except Exception as error:  # pragma: no cover - reported below
            errors.append(error)

    def sample(seed):
        generator = torch.Generator().manual_seed(seed)
        try:
            for _ in range(per_sampler):
                inputs, target = memory.sample(batch, generator)
                # A sample is never torn: its inputs were written together with its target.
                assert torch.equal(inputs[0][:, 0], target[:, 0]) and torch.equal(inputs[1][:, 0], -target[:, 0])
        except Exception as error:
            errors.append(error)

    threads = [threading.Thread(target=write, args=(1000 * (i + 1),)) for i in range(writers)]
    threads += [threading.Thread(target=sample, args=(i,)) for i in range(samplers)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert not errors
    inserted = 1 + writers * per_writer
    assert memory.counts() == {"size": capacity, "capacity": capacity, "inserted": inserted,
                               "sampled": samplers * per_sampler * batch, "dropped": inserted - capacity}
    assert len(set(_targets(memory))) == capacity


def test_try_add_many_never_waits_for_a_held_lock():
    memory = ReplayMemory([[2]], [1], capacity=10)
    samples = [(torch.tensor([1.0, 2.0]), torch.tensor([3.0])), (torch.tensor([4.0, 5.0]), torch.tensor([6.0]))]
    memory._lock.acquire()  # a learner sampling right now
    try:
        assert memory.try_add_many(samples) is False
        assert len(memory) == 0
    finally:
        memory._lock.release()
    assert memory.try_add_many(samples) is True
    assert len(memory) == 2 and memory.counts()["inserted"] == 2
    assert memory.state_dict()["target"].flatten().tolist() == [3.0, 6.0]


def test_inserts_of_small_and_large_shapes_store_the_exact_values():
    # 1-D inputs of up to 64 numbers are stored from a list, the others through a numpy view.
    memory = ReplayMemory([[3], [2, 3], [100]], [70], capacity=4)
    samples = [([torch.randn(3), torch.randn(2, 3), torch.randn(100)], torch.randn(70)) for _ in range(6)]
    for inputs, target in samples[:3]:
        memory.add(inputs, target)
    assert memory.try_add_many([(*inputs, target) for inputs, target in samples[3:]])
    state = memory.state_dict()
    for i, (inputs, target) in enumerate(samples[2:]):
        for k, value in enumerate(inputs):
            assert torch.equal(state[f"input_{k}"][i], value)
        assert torch.equal(state["target"][i], target)
