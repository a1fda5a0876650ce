"""The learner (thesis figure 6.b): mini-batches from the replay memory, loss, optimizer step, publish.

:class:`Learner` is one optimizer over the shared working model. ``step()`` is a single update and is all
the serial mode calls; :func:`learner_loop` is the loop a learner thread or process runs, serving commands
(hold, resume, get/set optimizer state) between updates so checkpoints see a consistent state.
"""
from __future__ import annotations

import contextlib
import csv
import os
import signal
import time
from typing import Any, Dict, Optional, Sequence, Union

import numpy as np
import torch
from torch import nn

from tf_node.algorithms.base import Algorithm
from tf_node.algorithms.supervised import (LOSSES, OPTIMIZERS, Supervised, make_loss,  # noqa: F401
                                           make_optimizer, supervised_forward, supervised_output)
from tf_node.config import LearnerConfig
from tf_node.core.affinity import pin_to_cpus
from tf_node.core.parameters import ParameterStore
from tf_node.core.replay import ReplayMemory

# Columns of the shared stats tensor, one row per learner (shared memory in process mode).
UPDATES, LOSS, LOSS_EMA, TEST_LOSS, VERSION, EVALS, SKIPPED = range(7)
# Where a learner's time goes, seconds summed since its first start (time.perf_counter; a restart adds on):
# SAMPLE_S the mini-batches' sampling, UPDATE_S algorithm.update (its lock included), PUBLISH_S the parameter
# publish; in learner_loop, PACED_S idle because the rate limit allowed no update (learners.updates_per_sample,
# max_updates_per_s), IDLE_S idle for any other reason (held, not learning, the replay below min_size, a group
# not stepping), LOOP_S the loop's whole time. LOOP_S minus the others: commands, stats, the loop's own checks.
SAMPLE_S, UPDATE_S, PUBLISH_S, PACED_S, IDLE_S, LOOP_S = range(7, 13)
STATS_COLUMNS = 13
TIMING_COLUMNS = {"sample_s": SAMPLE_S, "update_s": UPDATE_S, "publish_s": PUBLISH_S, "paced_s": PACED_S,
                  "idle_s": IDLE_S, "loop_s": LOOP_S}
"""The timing columns by the names ``~learner_stats`` and :meth:`tf_node.system.System.learner_stats` give them."""
MAX_CONSECUTIVE_FAILURES = 100
"""A learner whose update raises this many times in a row stops (the node reports it); fewer are skipped."""
# Control flags, one shared int tensor for all learners.
STOP, LEARNING = range(2)


def load_dataset(path: str) -> Dict[str, np.ndarray]:
    """An ``.npz`` data set: ``input_0`` (``input_1``, ...) and ``target``, equal first dimensions."""
    if not os.path.isfile(path):
        raise FileNotFoundError(f"data set not found: {path}")
    with np.load(path) as archive:
        arrays = {key: archive[key] for key in archive.files}
    inputs = sorted(k for k in arrays if k.startswith("input_"))
    if not inputs or "target" not in arrays:
        raise ValueError(f"{path}: needs arrays input_0.. and target, has {sorted(arrays)}")
    lengths = {k: len(arrays[k]) for k in inputs + ["target"]}
    if len(set(lengths.values())) != 1:
        raise ValueError(f"{path}: arrays differ in length: {lengths}")
    return arrays


def dataset_tensors(arrays: Dict[str, np.ndarray], input_shapes: Sequence[Sequence[int]],
                    output_shape: Sequence[int], path: str = "data set"):
    """(list of input tensors, target tensor) checked against the model's declared shapes."""
    inputs = []
    for i, shape in enumerate(input_shapes):
        key = f"input_{i}"
        if key not in arrays:
            raise ValueError(f"{path}: missing {key} for model input {i}")
        if tuple(arrays[key].shape[1:]) != tuple(shape):
            raise ValueError(f"{path}: {key} has shape {arrays[key].shape[1:]}, model.input_shapes[{i}] is {shape}")
        inputs.append(torch.as_tensor(arrays[key], dtype=torch.float32))
    if tuple(arrays["target"].shape[1:]) != tuple(output_shape):
        raise ValueError(f"{path}: target has shape {arrays['target'].shape[1:]}, model.output_shape is {output_shape}")
    target = torch.as_tensor(arrays["target"], dtype=torch.float32)
    for name, tensor in [("target", target)] + [(f"input_{i}", x) for i, x in enumerate(inputs)]:
        if not all_finite(tensor.numpy()):
            raise ValueError(f"{path}: {name} holds NaN or inf values")
    return inputs, target


def all_finite(array: np.ndarray) -> bool:
    """No NaN and no inf in a float32 array: its float64 sum is finite exactly then (NaN and inf propagate, and
    float32 values cannot add up past float64's range). One pass without a mask the size of the data:
    12 ms for a 3,000-image data set against 300 ms for ``torch.isfinite(t).all()``."""
    with np.errstate(invalid="ignore", over="ignore"):  # inf + -inf is NaN: the answer, not a problem
        return bool(np.isfinite(np.sum(array, dtype=np.float64)))


class Evaluator:
    """Test loss on ``batch`` random samples of a fixed test set (the thesis: 100 of 2,000)."""

    def __init__(self, inputs: Sequence[torch.Tensor], target: torch.Tensor, loss: str = "mse",
                 batch: int = 100, seed: int = 0, log_csv: str = "", columns=("update", "seconds", "test_loss")):
        self.inputs = list(inputs)
        self.target = target
        self.loss = make_loss(loss)
        self.batch = batch
        self.generator = torch.Generator().manual_seed(seed)
        self.log_csv = log_csv
        self.columns = columns
        if log_csv:
            os.makedirs(os.path.dirname(os.path.abspath(log_csv)), exist_ok=True)
            with open(log_csv, "w", newline="") as stream:
                csv.writer(stream).writerow(columns)

    def evaluate(self, model: nn.Module) -> float:
        count = len(self.target)
        index = torch.randint(count, (min(self.batch, count),), generator=self.generator) \
            if self.batch < count else torch.arange(count)
        device = next(model.parameters()).device
        was_training = model.training
        model.eval()
        with torch.no_grad():
            output = supervised_output(model, [x.index_select(0, index).to(device) for x in self.inputs])
            value = float(self.loss(output, self.target.index_select(0, index).to(device)))
        model.train(was_training)
        return value

    def log(self, *row: Any) -> None:
        if self.log_csv:
            with open(self.log_csv, "a", newline="") as stream:
                csv.writer(stream).writerow(row)


class Learner:
    """One asynchronous learner: its own optimizers over the shared networks of the learning rule."""

    def __init__(self, index: int, algorithm: Union[Algorithm, nn.Module], replay: ReplayMemory, store: ParameterStore,
                 config: LearnerConfig, seed: int, stats: Optional[torch.Tensor] = None,
                 evaluator: Optional[Evaluator] = None, evaluate_every: int = 100,
                 update_lock: Optional[Any] = None, learners: int = 1):
        self.index = index
        # Thread learners share the networks' tensors and their autograd version counters: another thread's
        # optimizer step between this one's forward and backward pass would make the backward raise.
        # Process learners (separate tensor objects over shared storage) update Hogwild-style, unlocked.
        self.update_lock = update_lock if update_lock is not None else contextlib.nullcontext()
        if not isinstance(algorithm, Algorithm):  # a bare model learns supervised, with learners.loss
            algorithm = Supervised(algorithm, [], [], config.loss)
        self.algorithm = algorithm
        self.model = algorithm.policy
        self.replay = replay
        self.store = store
        self.config = config
        self.optimizers = algorithm.make_optimizers(config)
        self.generator = torch.Generator().manual_seed(seed + 7919 * (index + 1))
        self.stats = stats if stats is not None else torch.zeros(1, STATS_COLUMNS, dtype=torch.float64)
        self.row = index if stats is not None else 0
        # A numpy view of this learner's row (the same, possibly shared, memory): a store there costs 0.1 us
        # against 1-2 us for indexing the tensor, and step() makes four of them per update.
        self._row = self.stats[self.row].numpy()
        self.evaluator = evaluator
        self.evaluate_every = max(1, evaluate_every)
        self.updates = int(self.stats[self.row, UPDATES])
        self.device = next(algorithm.parameters()).device
        # learners.updates_per_sample: this learner's share of the updates allowed per inserted sample.
        self.updates_per_sample = config.updates_per_sample / max(1, learners)
        self._started = time.monotonic()

    @property
    def optimizer(self) -> torch.optim.Optimizer:
        """The first optimizer (supervised learning has one)."""
        return next(iter(self.optimizers.values()))

    @property
    def paced(self) -> bool:
        """True while ``learners.updates_per_sample`` allows no further update (wait for more samples). The
        allowance counts from the ``replay.min_size``-th sample on, as SB3's from ``learning_starts``: no burst of
        ``min_size`` updates when learning starts."""
        if not self.updates_per_sample:
            return False
        return self.updates >= (self.replay.inserted - self.replay.min_size + 1) * self.updates_per_sample

    def step(self) -> Optional[float]:
        """One update; None (and nothing changes) while the replay memory is below ``min_size``."""
        if not self.replay.ready:
            return None
        clock = time.perf_counter
        started = clock()
        columns = self.replay.sample_columns(self.config.batch_size, self.generator)
        if self.device.type != "cpu":
            columns = [x.to(self.device) for x in columns]
        sampled = clock()
        row = self._row
        row[SAMPLE_S] += sampled - started
        with self.update_lock:
            if not self.algorithm.training:  # train() visits every submodule: 15 us per update for a 3x50 MLP
                self.algorithm.train()
            value = self.algorithm.update(columns, self.optimizers, self.updates + 1, self.generator)
            row[UPDATE_S] += clock() - sampled
            if value is None:
                # A diverging batch must not write NaN into the shared weights every actor runs: skipped.
                row[SKIPPED] += 1
                return None
        self.updates += 1
        row[UPDATES] = self.updates
        row[LOSS] = value
        row[LOSS_EMA] = value if self.updates == 1 else 0.95 * float(row[LOSS_EMA]) + 0.05 * value
        if self.updates % max(1, self.config.publish_every) == 0:
            publishing = clock()
            with self.update_lock:  # a whole update of every thread learner, never half of one
                row[VERSION] = self.store.publish(self.model)
            row[PUBLISH_S] += clock() - publishing
        if self.evaluator is not None and self.updates % self.evaluate_every == 0:
            with self.update_lock:
                test_loss = self.evaluator.evaluate(self.model)
            row[TEST_LOSS] = test_loss
            row[EVALS] += 1
            self.evaluator.log(self.updates, round(time.monotonic() - self._started, 4), test_loss)
        return value

    def state_dict(self) -> Dict[str, Any]:
        return {"updates": self.updates,
                "optimizers": {name: optimizer.state_dict() for name, optimizer in self.optimizers.items()}}

    def load_state_dict(self, state: Dict[str, Any]) -> None:
        # Checkpoints written before the RL rules hold the one supervised optimizer as "optimizer".
        saved = state["optimizers"] if "optimizers" in state else {next(iter(self.optimizers)): state["optimizer"]}
        if set(saved) != set(self.optimizers):
            raise ValueError(f"learner state has optimizers {sorted(saved)}, this rule uses {sorted(self.optimizers)}")
        for name, optimizer in self.optimizers.items():
            optimizer.load_state_dict(saved[name])
        self.updates = int(state["updates"])
        self.stats[self.row, UPDATES] = self.updates


def learner_loop(index: int, algorithm: Algorithm, replay: ReplayMemory, store: ParameterStore,
                 config: LearnerConfig, seed: int, stats: torch.Tensor, control: torch.Tensor, connection,
                 evaluation: Optional[Dict[str, Any]] = None, threads: int = 1, in_process: bool = False,
                 update_lock: Optional[Any] = None, learners: int = 1) -> None:
    """Body of a learner thread or process: update until STOP, serving commands on ``connection``."""
    if in_process:
        from tf_node.core.affinity import die_with_parent

        die_with_parent()  # a node killed with SIGKILL takes its learners along (no orphan updating forever)
        # Ctrl-C reaches the whole process group: the node stops its learners itself (STOP, then terminate).
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        torch.set_num_threads(max(1, threads))
        pin_to_cpus(config.cpus)
    evaluator = Evaluator(**evaluation["evaluator"]) if evaluation else None
    learner = Learner(index, algorithm, replay, store, config, seed, stats, evaluator,
                      evaluation["every"] if evaluation else 100, update_lock, learners)
    group = None
    if config.group.world_size > 1:  # learners across hosts (tf_node.distributed): rendezvous, then all-reduce
        from tf_node.distributed.group import join
        group = join(learner, config.group)
    connection.send(("ready", None, 0))
    min_interval = 1.0 / config.max_updates_per_s if config.max_updates_per_s > 0 else 0.0
    held = False
    failures = 0
    next_time = time.monotonic()
    row, clock = learner._row, time.perf_counter
    loop_started = clock() - float(row[LOOP_S])  # a restarted learner's loop time adds on

    def idle(timeout: float, column: int) -> None:
        """Wait for a command at most ``timeout`` s (idle without spinning, but wake at once for a command)."""
        waiting = clock()
        connection.poll(timeout)
        row[column] += clock() - waiting

    while not int(control[STOP]):
        row[LOOP_S] = clock() - loop_started
        if connection.poll():
            # Each command carries a sequence number that the reply repeats, so the pool can tell a late
            # reply to an earlier, timed-out command from the answer it waits for.
            try:
                command, argument, sequence = connection.recv()
            except EOFError:
                # The node is gone (kill -9): nobody to learn for. Quietly, before the parent-death signal
                # comes: a traceback here read like a second fault in the fault tests' output.
                break
            try:
                if command == "hold":
                    held, value = True, None
                elif command == "resume":
                    held, value = False, None
                elif command == "get_state":
                    value = learner.state_dict()
                elif command == "get_packed_state":
                    from tf_node.core.checkpoints import pack_state

                    value = pack_state(learner.state_dict())
                elif command == "set_state":
                    learner.load_state_dict(argument)
                    value = None
                elif command == "stop":
                    connection.send(("ok", None, sequence))
                    break
                else:
                    raise ValueError(f"unknown learner command {command!r}")
            except Exception as error:  # noqa: BLE001 - reported to the pool, the learner goes on
                connection.send(("error", f"{type(error).__name__}: {error}", sequence))
            else:
                connection.send(("ok", value, sequence))
            continue
        if group is not None:  # a learner group steps together or not at all; every turn votes
            if not group.vote(not (held or not int(control[LEARNING]) or not replay.ready or learner.paced)):
                idle(0.002, IDLE_S)
                continue
        elif held or not int(control[LEARNING]) or not replay.ready:
            idle(0.002, IDLE_S)
            continue
        elif learner.paced:
            idle(0.002, PACED_S)
            continue
        if min_interval:
            now = time.monotonic()
            if now < next_time:
                idle(next_time - now, PACED_S)
                continue
            next_time = max(next_time + min_interval, now - min_interval)
        try:
            learner.step()
            if group is not None:
                group.after_step()
            failures = 0
        except Exception:  # noqa: BLE001 - e.g. a CUDA out-of-memory on one batch: skip it, count it
            failures += 1
            learner.stats[learner.row, SKIPPED] += 1
            if failures >= MAX_CONSECUTIVE_FAILURES:
                raise  # not a passing fault: stop, and the node reports the learner as stopped
    row[LOOP_S] = clock() - loop_started  # the last turn's time too
