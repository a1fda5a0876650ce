"""Offline training (thesis figure 6.a): a stored data set, before any actor runs.

The training data is sliced over the n learners; each learner runs mini-batch epochs over its own slice
with its own optimizer on the shared model (threads when n > 1; one loop when n = 1, which is seeded and
deterministic). The coordinator evaluates on ``test_batch`` random test samples every ``eval_every``
updates, logs a CSV row, and stops at the first stop condition: loss threshold, epochs, updates, time, or
early stopping (no improvement for ``early_stopping_patience`` evaluations; the best parameters return).

An RL rule trains offline on recorded transitions instead (:func:`offline_rl`): the same stage, the same
stop conditions but the test-loss ones, the rule's own update.
"""
from __future__ import annotations

import copy
import dataclasses
import os
import threading
import time
from typing import Callable, List, Optional

import torch
from torch import nn

from tf_node.config import LearnerConfig, OfflineConfig
from tf_node.core.learner import Evaluator, make_loss, make_optimizer, supervised_forward


@dataclasses.dataclass
class OfflineReport:
    updates: int
    epochs: float
    seconds: float
    stop_reason: str
    final_test_loss: float
    best_test_loss: float
    history: List[tuple]
    """(update, epoch, seconds, train_loss, test_loss) per evaluation."""


class OfflineTrainer:
    def __init__(self, model: nn.Module, config: OfflineConfig, learner_config: LearnerConfig,
                 train: tuple, test: tuple, seed: int, learners: int = 1):
        self.model = model
        self.config = config
        self.learner_config = learner_config
        device = next(model.parameters()).device
        self.train_inputs = [x.to(device) for x in train[0]]
        self.train_target = train[1].to(device)
        self.evaluator = Evaluator(*test, loss=learner_config.loss, batch=config.test_batch, seed=seed + 1,
                                   log_csv=config.log_csv,
                                   columns=("update", "epoch", "seconds", "train_loss", "test_loss"))
        self.seed = seed
        self.learners = max(1, learners)
        self.updates = 0
        self._lock = threading.Lock()
        self._stop = threading.Event()
        # Learner threads share the model's tensors (and their autograd version counters): one thread's
        # optimizer step between another's forward and backward pass makes that backward raise.
        self._update_lock = threading.Lock()

    def _slices(self) -> List[torch.Tensor]:
        order = torch.randperm(len(self.train_target), generator=torch.Generator().manual_seed(self.seed))
        return list(torch.chunk(order, self.learners))

    def run(self, progress: Optional[Callable[[int, float, float], None]] = None) -> OfflineReport:
        """Train until a stop condition; ``progress(update, train_loss, test_loss)`` after each evaluation."""
        config = self.config
        batch = config.batch_size
        samples = len(self.train_target)
        updates_per_epoch = max(1, samples // batch)
        limit = int(config.max_epochs * updates_per_epoch) if config.max_epochs > 0 else 0
        if config.max_updates > 0:
            limit = min(limit, config.max_updates) if limit else config.max_updates
        if not limit and config.max_seconds <= 0 and config.loss_threshold <= 0 and config.early_stopping_patience <= 0:
            raise ValueError("offline: no stop condition (set max_epochs, max_updates, max_seconds, "
                             "loss_threshold or early_stopping_patience)")
        history: List[tuple] = []
        best = (float("inf"), None)
        since_best = 0
        started = time.monotonic()
        train_losses: List[float] = []
        reason = "max_epochs" if config.max_epochs > 0 and (not config.max_updates or limit < config.max_updates) \
            else "max_updates"
        state = {"reason": None}

        def evaluate() -> bool:
            """Log one row; True when a stop condition is met."""
            nonlocal best, since_best
            with self._update_lock:  # not between another learner thread's forward and optimizer step
                test_loss = self.evaluator.evaluate(self.model)
                best_candidate = copy.deepcopy(self.model.state_dict()) if config.early_stopping_patience else None
            with self._lock:
                train_loss = sum(train_losses) / len(train_losses) if train_losses else float("nan")
                train_losses.clear()
            seconds = time.monotonic() - started
            row = (self.updates, round(self.updates * batch / samples, 4), round(seconds, 4), train_loss, test_loss)
            history.append(row)
            self.evaluator.log(*row)
            if progress is not None:
                progress(self.updates, train_loss, test_loss)
            if test_loss < best[0]:
                best = (test_loss, best_candidate)
                since_best = 0
            else:
                since_best += 1
            if config.loss_threshold > 0 and test_loss < config.loss_threshold:
                state["reason"] = "loss_threshold"
            elif config.early_stopping_patience and since_best >= config.early_stopping_patience:
                state["reason"] = "early_stopping"
            elif config.max_seconds > 0 and seconds >= config.max_seconds:
                state["reason"] = "max_seconds"
            elif limit and self.updates >= limit:
                state["reason"] = reason
            return state["reason"] is not None

        def work(index: int, rows: torch.Tensor) -> None:
            optimizer = make_optimizer(self.learner_config.optimizer, self.model.parameters(),
                                       self.learner_config.learning_rate)
            loss_fn = make_loss(self.learner_config.loss)
            forward = supervised_forward(self.model)
            generator = torch.Generator().manual_seed(self.seed + 104729 * (index + 1))
            self.model.train()
            while not self._stop.is_set():
                for chunk in rows[torch.randperm(len(rows), generator=generator)].split(batch):
                    if self._stop.is_set():
                        return
                    with self._update_lock:
                        optimizer.zero_grad(set_to_none=True)
                        loss = loss_fn(forward(*[x.index_select(0, chunk) for x in self.train_inputs]),
                                       self.train_target.index_select(0, chunk))
                        loss.backward()
                        optimizer.step()
                    with self._lock:
                        self.updates += 1
                        train_losses.append(float(loss.detach()))
                        due = self.updates % config.eval_every == 0 or (limit and self.updates >= limit)
                    if due and self.learners == 1 and evaluate():
                        return

        slices = self._slices()
        if self.learners == 1:
            work(0, slices[0])
        else:
            workers = [threading.Thread(target=work, args=(i, rows), daemon=True) for i, rows in enumerate(slices)]
            for worker in workers:
                worker.start()
            last = 0
            while any(w.is_alive() for w in workers):
                time.sleep(0.005)
                if self.updates - last >= config.eval_every or (limit and self.updates >= limit):
                    last = self.updates
                    if evaluate():
                        self._stop.set()
            self._stop.set()
            for worker in workers:
                worker.join()
        self._stop.set()
        if config.early_stopping_patience and best[1] is not None:
            self.model.load_state_dict(best[1])
        final = history[-1][-1] if history else self.evaluator.evaluate(self.model)
        return OfflineReport(self.updates, round(self.updates * batch / samples, 4), time.monotonic() - started,
                             state["reason"] or reason, final, min(best[0], final), history)


# -- RL rules: offline training on recorded transitions -------------------------------------------------
def load_transitions(path: str, fields) -> List[torch.Tensor]:
    """An ``.npz`` of transitions, one array per replay field of the rule (``obs_0``.., ``action`` in [-1, 1],
    ``reward``, ``next_obs_0``.., ``terminal``), as a checkpoint's replay holds them; shapes and values checked."""
    import numpy as np

    if not os.path.isfile(path):
        raise FileNotFoundError(f"transition data set not found: {path}")
    with np.load(path) as archive:
        arrays = {key: archive[key] for key in archive.files}
    return transition_columns(arrays, fields, path)


def transition_columns(arrays, fields, where: str) -> List[torch.Tensor]:
    """The columns of the rule's replay ``fields`` from named arrays (an ``.npz``, a bag conversion), checked:
    every field present with its shape, finite, of one non-empty length, actions in [-1, 1]."""
    missing = [name for name, _ in fields if name not in arrays]
    if missing:
        raise ValueError(f"{where}: needs arrays {', '.join(n for n, _ in fields)}; missing {', '.join(missing)}")
    columns = []
    for name, shape in fields:
        array = arrays[name]
        if tuple(array.shape[1:]) != tuple(shape):
            raise ValueError(f"{where}: {name} has shape {array.shape[1:]}, the rule needs {tuple(shape)}")
        tensor = torch.as_tensor(array, dtype=torch.float32)
        if not torch.isfinite(tensor).all():
            raise ValueError(f"{where}: {name} holds NaN or inf values")
        columns.append(tensor)
    lengths = {len(c) for c in columns}
    if len(lengths) != 1 or not lengths.pop():
        raise ValueError(f"{where}: the arrays must be non-empty and of one length, got "
                         f"{ {n: len(c) for (n, _), c in zip(fields, columns)} }")
    if "action" in arrays and (columns[[n for n, _ in fields].index("action")].abs() > 1.0 + 1e-6).any():
        raise ValueError(f"{where}: action values outside [-1, 1] (store the action scaled, as the replay does)")
    return columns


def offline_rl(algorithm, columns: List[torch.Tensor], config: OfflineConfig, learner_config: LearnerConfig,
               seed: int, progress: Optional[Callable[[int, float, float], None]] = None) -> OfflineReport:
    """Update an RL rule on recorded transitions (one serial learner, seeded) until ``max_updates``,
    ``max_epochs`` or ``max_seconds``; the CSV and the report hold the critic loss (no test loss)."""
    from tf_node.core.learner import Evaluator, Learner
    from tf_node.core.parameters import ParameterStore
    from tf_node.core.replay import ReplayMemory

    count = len(columns[0])
    replay = ReplayMemory.with_fields(algorithm.replay_fields(), capacity=count)
    for i in range(count):
        replay.add_row([column[i] for column in columns])
    updates_per_epoch = max(1, count // config.batch_size)
    limits = [int(config.max_epochs * updates_per_epoch) if config.max_epochs > 0 else 0, config.max_updates]
    limit = min([v for v in limits if v > 0], default=0)
    if not limit and config.max_seconds <= 0:
        raise ValueError("offline: an RL rule stops at max_epochs, max_updates or max_seconds; none is set")
    learner = Learner(0, algorithm, replay, ParameterStore(algorithm.policy),
                      dataclasses.replace(learner_config, batch_size=config.batch_size, updates_per_sample=0.0), seed)
    log = Evaluator([torch.zeros(1, 1)], torch.zeros(1, 1), log_csv=config.log_csv,
                    columns=("update", "epoch", "seconds", "train_loss", "test_loss")) if config.log_csv else None
    started, losses, history = time.monotonic(), [], []
    reason = "max_updates" if limit == config.max_updates else "max_epochs"
    while True:
        value = learner.step()
        if value is not None:
            losses.append(value)
        seconds = time.monotonic() - started
        done_by_time = config.max_seconds > 0 and seconds >= config.max_seconds
        if learner.updates % config.eval_every == 0 or (limit and learner.updates >= limit) or done_by_time:
            row = (learner.updates, round(learner.updates * config.batch_size / count, 4), round(seconds, 4),
                   sum(losses) / len(losses) if losses else float("nan"), float("nan"))
            losses.clear()
            history.append(row)
            if log is not None:
                log.log(*row)
            if progress is not None:
                progress(learner.updates, row[3], row[4])
        if done_by_time:
            reason = "max_seconds"
            break
        if limit and learner.updates >= limit:
            break
    return OfflineReport(learner.updates, round(learner.updates * config.batch_size / count, 4),
                         time.monotonic() - started, reason, float("nan"), float("nan"), history)
