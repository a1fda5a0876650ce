"""The n learners, wired serially, in threads or in processes; the components do not change.

``serial``   the actor steps each learner after its own step: one thread, seeded, deterministic (tests).
``thread``   the thesis's design: each learner is a thread of the node's process.
``process``  each learner is a ``torch.multiprocessing`` (spawn) process updating the shared-memory model
             (Hogwild-style) and publishing into the shared :class:`ParameterStore`. The actors then never
             wait for a learner's hold on the interpreter lock (see the README's benchmark for the figures).
"""
from __future__ import annotations

import contextlib
import threading
import time
from typing import Any, Dict, Iterator, List, Optional

import torch

from tf_node.algorithms.base import Algorithm
from tf_node.config import LearnerConfig
from tf_node.core.learner import LEARNING, STATS_COLUMNS, STOP, Learner, learner_loop
from tf_node.core.parameters import ParameterStore
from tf_node.core.replay import ReplayMemory


class LearnerPool:
    def __init__(self, config: LearnerConfig, algorithm: Algorithm, replay: ReplayMemory, store: ParameterStore,
                 seed: int, evaluation: Optional[Dict[str, Any]] = None, threads: int = 1, mp_context=None):
        self.config = config
        self.mode = config.mode
        self.count = config.count
        self.algorithm = algorithm
        self.replay = replay
        self.store = store
        self.seed = seed
        self.evaluation = evaluation
        self.threads = threads
        self.context = mp_context or torch.multiprocessing.get_context("spawn")
        shared = self.mode == "process"
        self.stats = torch.zeros(max(1, self.count), STATS_COLUMNS, dtype=torch.float64)
        self.control = torch.zeros(2, dtype=torch.int64)
        self.control[LEARNING] = int(config.start_learning)
        if shared:
            self.stats.share_memory_()
            self.control.share_memory_()
        self._serial: List[Learner] = []
        self._workers: List[Any] = []
        self._connections: List[Any] = []
        self._lock = threading.Lock()  # one command exchange at a time
        self._serial_lock = threading.RLock()  # serial mode: one learner update at a time, held() excludes them
        self._sequence = 0
        self.started = False

    def start(self) -> None:
        if self.started:
            return
        if self.mode == "serial":
            from tf_node.core.learner import Evaluator

            for i in range(self.count):
                evaluator = Evaluator(**self.evaluation["evaluator"]) if (self.evaluation and i == 0) else None
                self._serial.append(Learner(i, self.algorithm, self.replay, self.store, self.config, self.seed,
                                            self.stats, evaluator, self.evaluation["every"] if evaluator else 100,
                                            learners=self.count))
        else:
            if self.mode == "process":
                self.algorithm.share_memory()  # every network of the rule: policy, critics, targets
            update_lock = threading.Lock() if self.mode == "thread" else None
            for i in range(self.count):
                mine, theirs = self.context.Pipe()
                args = (i, self.algorithm, self.replay, self.store, self.config, self.seed, self.stats,
                        self.control, theirs, self.evaluation if i == 0 else None, self.threads,
                        self.mode == "process", update_lock, self.count)
                if self.mode == "process":
                    worker = self.context.Process(target=learner_loop, args=args, name=f"tf_node-learner-{i}",
                                                  daemon=True)
                else:
                    worker = threading.Thread(target=learner_loop, args=args, name=f"tf_node-learner-{i}",
                                              daemon=True)
                worker.start()
                self._workers.append(worker)
                self._connections.append(mine)
            # A spawned learner imports torch first (seconds): wait, so "running" means learning can happen.
            for i, connection in enumerate(self._connections):
                if not connection.poll(120.0):
                    raise TimeoutError(f"learner {i} did not start within 120 s")
                connection.recv()
        self.started = True

    # -- control --------------------------------------------------------------------------------------
    @property
    def learning(self) -> bool:
        return bool(int(self.control[LEARNING]))

    def set_learning(self, on: bool) -> None:
        self.control[LEARNING] = int(on)

    def step_serial(self) -> None:
        """Serial mode: ``updates_per_step`` updates of each learner (called after each actor step)."""
        if not self.learning:
            return
        # Several actors (subscriber threads) may call this at once: one update at a time on the shared model.
        with self._serial_lock:
            for learner in self._serial:
                for _ in range(self.config.updates_per_step):
                    learner.step()

    def _command(self, command: str, arguments: Optional[List[Any]] = None, timeout: float = 30.0) -> List[Any]:
        """Send ``command`` to every learner (``arguments[i]`` to learner i) and collect the replies."""
        replies = []
        with self._lock:
            self._sequence += 1
            for i, connection in enumerate(self._connections):
                connection.send((command, arguments[i] if arguments else None, self._sequence))
            for i, connection in enumerate(self._connections):
                deadline = time.monotonic() + timeout
                while True:
                    if int(self.control[STOP]) or not self._workers[i].is_alive():
                        raise RuntimeError(f"learner {i} is stopped; {command!r} not done")
                    if not connection.poll(min(0.5, max(0.0, deadline - time.monotonic()))):
                        if time.monotonic() >= deadline:
                            raise TimeoutError(f"learner {i} did not answer {command!r} within {timeout:.0f} s")
                        continue
                    status, value, sequence = connection.recv()
                    if sequence == self._sequence:
                        break  # older sequence numbers: late replies to timed-out commands
                if status != "ok":
                    raise RuntimeError(f"learner {i}: {value}")
                replies.append(value)
        return replies

    @contextlib.contextmanager
    def held(self) -> Iterator[None]:
        """No learner updates inside the block (each finishes its current step first)."""
        if self.mode == "serial" or not self._connections:
            with self._serial_lock:
                yield
            return
        try:
            self._command("hold")
            yield
        finally:
            # Also after a failed hold: the learners that did take it must not stay held.
            if not int(self.control[STOP]):
                self._command("resume")

    def get_states(self) -> List[Dict[str, Any]]:
        if self.mode == "serial":
            return [learner.state_dict() for learner in self._serial]
        return self._command("get_state")

    def set_states(self, states: List[Dict[str, Any]]) -> None:
        if len(states) != self.count:
            raise ValueError(f"checkpoint has {len(states)} learner states, this node runs {self.count} learners")
        if self.mode == "serial":
            for learner, state in zip(self._serial, states):
                learner.load_state_dict(state)
            return
        self._command("set_state", list(states))

    def alive(self) -> List[bool]:
        if self.mode == "serial":
            return [True] * self.count
        return [worker.is_alive() for worker in self._workers]

    def stop(self, timeout: float = 5.0) -> None:
        self.control[STOP] = 1
        for worker in self._workers:
            worker.join(timeout)
            if self.mode == "process" and worker.is_alive():
                worker.terminate()
        self._workers.clear()
