"""Learner (one update, serial learning) and OfflineTrainer (stop conditions, CSV, n learners, data sets)."""
import csv

import numpy as np
import pytest
import torch

from tf_node.config import LearnerConfig, OfflineConfig
from tf_node.core.learner import (IDLE_S, LEARNING, LOOP_S, LOSS, MAX_CONSECUTIVE_FAILURES, PACED_S, PUBLISH_S,
                                  SAMPLE_S, SKIPPED, STATS_COLUMNS, STOP, UPDATE_S, UPDATES, VERSION, Evaluator, Learner, dataset_tensors, learner_loop, load_dataset, make_loss,
                                  make_optimizer)
from tf_node.core.offline import OfflineTrainer
from tf_node.core.parameters import ParameterStore
from tf_node.core.replay import ReplayMemory
from tf_node.models.mlp import MLP

A = torch.tensor([[0.5, -1.0, 0.25], [1.5, 0.0, -0.5]])


def _linear_data(count, seed=0, matrix=A):
    generator = torch.Generator().manual_seed(seed)
    x = torch.randn(count, 3, generator=generator)
    return [x], x @ matrix.T


def _model(seed=0, hidden=(32,)):
    torch.manual_seed(seed)
    return MLP([[3]], [2], hidden=list(hidden))


def _full_mse(model, inputs, target):
    with torch.no_grad():
        return float(((model(*inputs) - target) ** 2).mean())


def _filled_replay(count, min_size=0, seed=0):
    replay = ReplayMemory([[3]], [2], capacity=max(count, 1), min_size=min_size)
    (x,), y = _linear_data(count, seed)
    for i in range(count):
        replay.add([x[i]], y[i])
    return replay


# -- Learner ------------------------------------------------------------------------------------------------
def test_step_returns_none_below_min_size():
    model = _model()
    replay = ReplayMemory([[3]], [2], capacity=10, min_size=4)
    store = ParameterStore(model)
    learner = Learner(0, model, replay, store, LearnerConfig(batch_size=2), seed=0)
    before = [p.clone() for p in model.parameters()]
    (x,), y = _linear_data(4)
    for i in range(3):
        replay.add([x[i]], y[i])
        assert learner.step() is None
    assert all(torch.equal(a, b) for a, b in zip(before, model.parameters()))
    assert store.version == 0 and learner.updates == 0 and replay.counts()["sampled"] == 0
    replay.add([x[3]], y[3])
    assert isinstance(learner.step(), float)
    assert learner.updates == 1 and store.version == 1


def test_a_non_finite_loss_is_skipped_and_counted_not_applied():
    model = _model()
    with torch.no_grad():
        model.layers[-1].bias[0] = float("inf")
    replay = _filled_replay(16)
    store = ParameterStore(model)
    learner = Learner(0, model, replay, store, LearnerConfig(batch_size=4), seed=0)
    before = [p.clone() for p in model.parameters()]
    assert learner.step() is None
    assert all(torch.equal(a, b) for a, b in zip(before, model.parameters()))
    assert learner.updates == 0 and int(learner.stats[0, SKIPPED]) == 1 and store.version == 0


class _FailingModel(torch.nn.Module):
    """An MLP whose forward raises for the first ``failures`` training calls (a passing fault, e.g. an OOM)."""

    def __init__(self, failures):
        super().__init__()
        self.inner = _model()
        self.failures = failures

    def forward(self, x):
        if self.training and self.failures > 0:
            self.failures -= 1
            raise RuntimeError("out of memory (simulated)")
        return self.inner(x)


def _run_loop(model, until, timeout=20.0, replay=None, config=None):
    import multiprocessing
    import threading
    import time

    replay = replay if replay is not None else _filled_replay(32)
    stats = torch.zeros(1, STATS_COLUMNS, dtype=torch.float64)
    control = torch.zeros(2, dtype=torch.int64)
    control[LEARNING] = 1
    ours, theirs = multiprocessing.Pipe()
    errors = []

    def body():
        try:
            learner_loop(0, model, replay, ParameterStore(model), config or LearnerConfig(batch_size=4), 0, stats,
                         control, theirs)
        except Exception as error:  # noqa: BLE001 - the test looks at it
            errors.append(error)

    thread = threading.Thread(target=body, daemon=True)
    thread.start()
    deadline = time.monotonic() + timeout
    while thread.is_alive() and not until(stats) and time.monotonic() < deadline:
        time.sleep(0.01)
    control[STOP] = 1
    thread.join(5.0)
    ours.close()
    return stats, errors


def test_learner_loop_skips_updates_that_raise_and_goes_on():
    stats, errors = _run_loop(_FailingModel(3), until=lambda s: s[0, UPDATES] >= 20)
    assert not errors
    assert int(stats[0, SKIPPED]) == 3 and int(stats[0, UPDATES]) >= 20


def test_learner_loop_stops_when_every_update_raises():
    stats, errors = _run_loop(_FailingModel(10 ** 9), until=lambda s: False, timeout=20.0)
    assert len(errors) == 1 and "out of memory" in str(errors[0])
    assert int(stats[0, SKIPPED]) == MAX_CONSECUTIVE_FAILURES and int(stats[0, UPDATES]) == 0


def test_a_step_sums_its_sampling_update_and_publish_times():
    model = _model()
    learner = Learner(0, model, _filled_replay(16), ParameterStore(model), LearnerConfig(batch_size=4, publish_every=2),
                      seed=0)
    row = learner.stats[0]
    learner.step()
    assert row[SAMPLE_S] > 0 and row[UPDATE_S] > 0 and row[PUBLISH_S] == 0  # not published at update 1
    sample_s, update_s = float(row[SAMPLE_S]), float(row[UPDATE_S])
    learner.step()
    assert row[SAMPLE_S] > sample_s and row[UPDATE_S] > update_s and row[PUBLISH_S] > 0
    assert row[PACED_S] == row[IDLE_S] == row[LOOP_S] == 0  # the loop's columns: no loop ran


def test_the_loop_counts_paced_and_idle_time_apart():
    """updates_per_sample 1 on a replay that stops growing: after its allowance the learner only waits (paced);
    a replay below min_size is idle time, not paced."""
    stats, errors = _run_loop(_model(), until=lambda s: s[0, PACED_S] > 0.05, config=LearnerConfig(
        batch_size=4, updates_per_sample=1.0))
    assert not errors
    assert int(stats[0, UPDATES]) == 33  # (inserted 32 - min_size 0 + 1) x ratio 1: then paced
    assert stats[0, PACED_S] > 0.05 and stats[0, IDLE_S] == 0
    parts = stats[0, SAMPLE_S] + stats[0, UPDATE_S] + stats[0, PUBLISH_S] + stats[0, PACED_S] + stats[0, IDLE_S]
    assert stats[0, LOOP_S] >= parts  # the loop has ended: its last turn is in LOOP_S too
    stats, errors = _run_loop(_model(), until=lambda s: s[0, IDLE_S] > 0.05, replay=_filled_replay(8, min_size=9))
    assert not errors and stats[0, IDLE_S] > 0.05 and stats[0, PACED_S] == 0 and int(stats[0, UPDATES]) == 0


def test_loss_falls_on_a_learnable_linear_problem():
    model = _model()
    replay = _filled_replay(256)
    store = ParameterStore(model)
    learner = Learner(0, model, replay, store, LearnerConfig(batch_size=16, learning_rate=1e-2), seed=0)
    inputs, target = _linear_data(256)
    start = _full_mse(model, inputs, target)
    for _ in range(400):
        learner.step()
    end = _full_mse(model, inputs, target)
    assert end < start / 10
    assert int(learner.stats[0, UPDATES]) == 400 and int(learner.stats[0, VERSION]) == store.version == 400


def test_one_step_mse_and_sgd_update_match_a_plain_computation():
    model = _model(hidden=(4,))
    replay = _filled_replay(20)
    store = ParameterStore(model)
    config = LearnerConfig(optimizer="sgd", learning_rate=0.1, batch_size=5, publish_every=2)
    learner = Learner(0, model, replay, store, config, seed=3)
    # The learner's generator is seeded from (seed, index): draw the same batch with a copy of it.
    generator = torch.Generator()
    generator.set_state(learner.generator.get_state())
    (x,), y = replay.sample(5, generator)
    before = [p.detach().clone() for p in model.parameters()]
    model.zero_grad()
    expected = ((model(x) - y) ** 2).sum() / y.numel()
    expected.backward()
    grads = [p.grad.clone() for p in model.parameters()]
    value = learner.step()
    assert value == pytest.approx(expected.item(), rel=1e-6)
    assert float(learner.stats[0, LOSS]) == pytest.approx(value)
    for p, b, g in zip(model.parameters(), before, grads):
        assert torch.allclose(p.detach(), b - 0.1 * g, atol=1e-6)
    assert store.version == 0  # publish_every=2
    learner.step()
    assert store.version == 1


def test_learner_state_dict_round_trip():
    model = _model()
    replay = _filled_replay(20)
    learner = Learner(0, model, replay, ParameterStore(model), LearnerConfig(batch_size=4), seed=0)
    for _ in range(3):
        learner.step()
    state = learner.state_dict()
    other = Learner(0, model, replay, ParameterStore(model), LearnerConfig(batch_size=4), seed=0)
    other.load_state_dict(state)
    assert other.updates == 3 and int(other.stats[0, UPDATES]) == 3
    assert other.optimizer.state_dict()["state"][0]["step"] == state["optimizers"]["model"]["state"][0]["step"]


@pytest.mark.parametrize("name", ["mse", "l1", "huber"])
def test_make_loss_known(name):
    assert isinstance(make_loss(name), torch.nn.Module)


def test_make_loss_and_optimizer_reject_unknown_names():
    with pytest.raises(ValueError, match="learners.loss: unknown 'hinge'"):
        make_loss("hinge")
    with pytest.raises(ValueError, match="learners.optimizer: unknown 'adagrad'"):
        make_optimizer("adagrad", _model().parameters(), 1e-3)
    for name in ("adam", "sgd", "rmsprop"):
        assert isinstance(make_optimizer(name, _model().parameters(), 1e-3), torch.optim.Optimizer)


def test_evaluator_full_set_matches_plain_mse():
    inputs, target = _linear_data(30)
    model = _model()
    evaluator = Evaluator(inputs, target, batch=100)
    assert evaluator.evaluate(model) == pytest.approx(_full_mse(model, inputs, target), rel=1e-6)


# -- OfflineTrainer -------------------------------------------------------------------------------------------
def _trainer(model=None, learners=1, train=None, test=None, **overrides):
    values = dict(batch_size=8, max_epochs=0.0, eval_every=10, test_batch=1000)
    values.update(overrides)
    config = OfflineConfig(**values)
    learner_config = LearnerConfig(learning_rate=1e-2)
    return OfflineTrainer(model or _model(), config, learner_config, train or _linear_data(200, seed=0),
                          test or _linear_data(100, seed=1), seed=0, learners=learners)


def test_offline_max_updates():
    report = _trainer(max_updates=35).run()
    assert report.stop_reason == "max_updates" and report.updates == 35
    assert report.history[-1][0] == 35


def test_offline_max_epochs():
    report = _trainer(max_epochs=2.0).run()  # 200 samples / batch 8 = 25 updates per epoch
    assert report.stop_reason == "max_epochs" and report.updates == 50
    assert report.epochs == pytest.approx(2.0)


def test_offline_max_updates_below_the_epoch_limit():
    report = _trainer(max_epochs=2.0, max_updates=30).run()
    assert report.stop_reason == "max_updates" and report.updates == 30


def test_offline_loss_threshold_and_learning():
    model = _model()
    test = _linear_data(100, seed=1)
    start = _full_mse(model, *test)
    report = _trainer(model=model, test=test, loss_threshold=0.02, max_epochs=500.0).run()
    assert report.stop_reason == "loss_threshold"
    assert report.final_test_loss < 0.02 < start
    assert _full_mse(model, *test) == pytest.approx(report.final_test_loss, rel=1e-5)
    assert report.updates < 500 * 25


def test_offline_max_seconds():
    report = _trainer(max_seconds=0.3).run()
    assert report.stop_reason == "max_seconds"
    assert report.history[-1][2] >= 0.3 and report.seconds >= 0.3


def test_offline_early_stopping_restores_best_parameters():
    # The test set wants the opposite map: the test loss grows while the model learns the training set.
    model = _model()
    test = _linear_data(100, seed=1, matrix=-A)
    report = _trainer(model=model, test=test, early_stopping_patience=3, max_epochs=100.0).run()
    assert report.stop_reason == "early_stopping"
    losses = [row[-1] for row in report.history]
    best = min(losses)
    assert losses.index(best) == len(losses) - 4  # three evaluations without improvement after the best
    assert report.best_test_loss == pytest.approx(best)
    assert losses[-1] > best
    assert _full_mse(model, *test) == pytest.approx(best, rel=1e-5)


def test_offline_csv_has_the_documented_columns(tmp_path):
    path = tmp_path / "logs" / "offline.csv"
    report = _trainer(max_updates=40, log_csv=str(path)).run()
    with open(path) as stream:
        rows = list(csv.reader(stream))
    assert rows[0] == ["update", "epoch", "seconds", "train_loss", "test_loss"]
    assert len(rows) - 1 == len(report.history) == 4
    assert [int(r[0]) for r in rows[1:]] == [10, 20, 30, 40]
    assert [float(r[1]) for r in rows[1:]] == [0.4, 0.8, 1.2, 1.6]
    for row, logged in zip(report.history, rows[1:]):
        assert float(logged[3]) == pytest.approx(row[3]) and float(logged[4]) == pytest.approx(row[4])


def test_offline_slices_for_two_learners_are_disjoint_and_cover_the_data():
    trainer = _trainer(max_updates=1, learners=2)
    slices = trainer._slices()
    assert len(slices) == 2
    joined = torch.cat(slices)
    assert sorted(joined.tolist()) == list(range(200))
    assert abs(len(slices[0]) - len(slices[1])) <= 1


@pytest.mark.filterwarnings("error::pytest.PytestUnhandledThreadExceptionWarning")
def test_offline_two_learner_threads_learn():
    model = _model()
    test = _linear_data(100, seed=1)
    start = _full_mse(model, *test)
    report = _trainer(model=model, test=test, learners=2, max_updates=600, eval_every=50).run()
    assert report.stop_reason == "max_updates"
    assert report.updates >= 600
    assert _full_mse(model, *test) < start / 10


def test_offline_without_stop_condition_raises():
    with pytest.raises(ValueError, match="no stop condition"):
        _trainer().run()


# -- data sets ------------------------------------------------------------------------------------------------
def _save(tmp_path, name, **arrays):
    path = tmp_path / name
    np.savez(path, **arrays)
    return str(path)


def test_load_dataset_round_trip(tmp_path):
    x = np.random.default_rng(0).normal(size=(10, 3)).astype(np.float32)
    path = _save(tmp_path, "good.npz", input_0=x, target=x[:, :2])
    inputs, target = dataset_tensors(load_dataset(path), [[3]], [2], path)
    assert torch.equal(inputs[0], torch.as_tensor(x)) and tuple(target.shape) == (10, 2)


def test_load_dataset_errors_name_the_culprit(tmp_path):
    with pytest.raises(FileNotFoundError, match="missing.npz"):
        load_dataset(str(tmp_path / "missing.npz"))
    path = _save(tmp_path, "no_target.npz", input_0=np.zeros((4, 3)))
    with pytest.raises(ValueError, match="no_target.npz.*target"):
        load_dataset(path)
    path = _save(tmp_path, "lengths.npz", input_0=np.zeros((4, 3)), target=np.zeros((5, 2)))
    with pytest.raises(ValueError, match="differ in length"):
        load_dataset(path)


@pytest.mark.parametrize("arrays, shapes, message", [
    ({"input_0": np.zeros((4, 3)), "target": np.zeros((4, 2))}, [[3], [1]], "missing input_1"),
    ({"input_0": np.zeros((4, 4)), "target": np.zeros((4, 2))}, [[3]], "input_0 has shape"),
    ({"input_0": np.zeros((4, 3)), "target": np.zeros((4, 3))}, [[3]], "target has shape"),
    ({"input_0": np.zeros((4, 3)), "target": np.array([[0.0, np.nan]] * 4)}, [[3]], "target holds NaN"),
    ({"input_0": np.array([[0.0, np.inf, 0.0]] * 4), "target": np.zeros((4, 2))}, [[3]], "input_0 holds NaN"),
])
def test_dataset_tensors_errors_name_the_culprit(arrays, shapes, message):
    with pytest.raises(ValueError, match="set.npz") as info:
        dataset_tensors(arrays, shapes, [2], "set.npz")
    assert message in str(info.value)


def test_all_finite_against_the_plain_elementwise_check():
    from tf_node.core.learner import all_finite
    rng = np.random.default_rng(0)
    for trial in range(200):
        array = rng.normal(size=(int(rng.integers(1, 50)), 3)).astype(np.float32) * 10.0 ** rng.integers(-30, 39)
        if trial % 3:
            flat = array.reshape(-1)
            flat[rng.integers(flat.size)] = rng.choice([np.nan, np.inf, -np.inf])
            if trial % 5 == 0:  # +inf and -inf together (their sum is NaN)
                flat[0], flat[-1] = np.inf, -np.inf
        assert all_finite(array) == bool(np.isfinite(array).all())
    assert all_finite(np.full((1000, 3), np.finfo(np.float32).max, dtype=np.float32))  # no overflow
