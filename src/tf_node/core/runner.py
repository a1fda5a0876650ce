"""The n learners, wired serially, in threads or in processes; the components do not change.

``serial``   the actor steps each learner after its own step: one thread, seeded, deterministic (tests).
``thread``   the thesis's design: each learner is a thread of the node's process.
``process``  each learner is a ``torch.multiprocessing`` (spawn) process updating the shared-memory model
             (Hogwild-style) and publishing into the shared :class:`ParameterStore`. The actors then never
             wait for a learner's hold on the interpreter lock (see the README's benchmark for the figures).
"""
from __future__ import annotations

import collections
import contextlib
import threading
import time
from typing import Any, Callable, Deque, Dict, Iterator, List, Optional

import torch

from tf_node.algorithms.base import Algorithm
from tf_node.config import LearnerConfig
from tf_node.core.forkserver import preloaded_context
from tf_node.core.learner import LEARNING, STATS_COLUMNS, STOP, UPDATES, Learner, learner_loop
from tf_node.core.parameters import ParameterStore
from tf_node.core.replay import ReplayMemory

LOCK_PROBE_S = 0.5
"""After a learner died: a shared lock not free within this time was held by the dead process (a live holder
keeps one for microseconds), so it is released for the others."""
RESTART_WAIT_S = 10.0
"""How long a command (a checkpoint's hold, ``~status``' states) waits for a dead learner's restart before it
fails: a restart takes well under a second forked, a few seconds spawned."""


class LearnerPool:
    """The n learners, supervised: a learner thread or process that dies (SIGKILL, the OOM killer, an exception
    out of its loop) is started again (checked every ``learners.supervise_period_s``) from the current shared parameters,
    with its optimizer state from the last checkpoint (``checkpoint_states``); one that dies
    ``learners.max_restarts`` times within ``learners.restart_window_s`` is reported and left stopped."""

    def __init__(self, config: LearnerConfig, algorithm: Algorithm, replay: ReplayMemory, store: ParameterStore,
                 seed: int, evaluation: Optional[Dict[str, Any]] = None, threads: int = 1, mp_context=None,
                 log: Callable[[str], None] = print, warn: Optional[Callable[[str], None]] = None):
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
        self.log = log
        self.warn = warn or log
        self._args: List[tuple] = []
        self.restarts = [0] * max(1, self.count)
        """Restarts per learner so far (``~status``)."""
        self.given_up: List[int] = []
        """Learners that died too often and are left stopped (``~status``)."""
        self._deaths: List[Deque[float]] = [collections.deque() for _ in range(max(1, self.count))]
        self.restart_seconds: List[float] = []
        """Seconds from noticing each death to the new learner's ready (for the fault suite and the soak)."""
        self.checkpoint_states: Optional[List[Dict[str, Any]]] = None
        """The learners' optimizer states in the last checkpoint written or loaded: what a restart resumes from."""
        self._supervisor: Optional[threading.Thread] = None
        self._restart_context = None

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
            # A member of a learner group across hosts (learners.group) cannot rejoin a running group alone: its
            # death is for the group to handle, not restarted here.
            supervised = self.config.max_restarts > 0 and self.config.group.world_size == 1
            if self.mode == "process" and supervised:
                # Learners fork from a server that has imported torch and the learner once: a restart then takes
                # milliseconds, where a spawned learner imports torch again (seconds). The first learners come
                # from it too, so the start-up imports torch once, not once per learner plus once for the server.
                self._restart_context = preloaded_context()
            for i in range(self.count):
                self._args.append((i, self.algorithm, self.replay, self.store, self.config, self.seed, self.stats,
                                   self.control, None, self.evaluation if i == 0 else None, self.threads,
                                   self.mode == "process", update_lock, self.count))
                worker, mine = self._start_worker(i)
                self._workers.append(worker)
                self._connections.append(mine)
            # A learner imports torch first (seconds), or its server does: wait, so "running" means learning can
            # happen.
            for i, connection in enumerate(self._connections):
                if not connection.poll(120.0):
                    raise TimeoutError(f"learner {i} did not start within 120 s")
                connection.recv()
            if supervised:
                self._supervisor = threading.Thread(target=self._supervise, name="tf_node-learner-supervisor",
                                                    daemon=True)
                self._supervisor.start()
        self.started = True

    def _start_worker(self, i: int):
        """Learner ``i`` from the preloaded forkserver where there is one, else the plain way (from then on)."""
        if self._restart_context is not None:
            try:
                return self._launch(i, self._restart_context)
            except Exception:  # noqa: BLE001 - no forkserver after all, or its server is gone
                self._restart_context = None
        return self._launch(i, self.context)

    def _launch(self, i: int, context):
        mine, theirs = context.Pipe() if self.mode == "process" else self.context.Pipe()
        args = self._args[i][:8] + (theirs,) + self._args[i][9:]
        if self.mode == "process":
            worker = context.Process(target=learner_loop, args=args, name=f"tf_node-learner-{i}", daemon=True)
        else:
            worker = threading.Thread(target=learner_loop, args=args, name=f"tf_node-learner-{i}", daemon=True)
        worker.start()
        return worker, mine

    # -- supervision ----------------------------------------------------------------------------------
    def _supervise(self) -> None:
        period = max(0.01, self.config.supervise_period_s)
        while not int(self.control[STOP]):
            time.sleep(period)
            for i in range(self.count):
                if int(self.control[STOP]) or i in self.given_up or self._workers[i].is_alive():
                    continue
                try:
                    self._restart(i)
                except Exception as error:  # noqa: BLE001 - the next round tries again (and counts the death)
                    self.warn(f"learner {i}: restart failed: {type(error).__name__}: {error}")

    def _restart(self, i: int) -> None:
        noticed = time.monotonic()
        deaths = self._deaths[i]
        deaths.append(noticed)
        while deaths and noticed - deaths[0] > self.config.restart_window_s:
            deaths.popleft()
        exitcode = getattr(self._workers[i], "exitcode", None)
        why = f"exit code {exitcode}" if exitcode is not None else "its thread ended"
        if len(deaths) >= self.config.max_restarts:
            self.given_up.append(i)
            self.warn(f"learner {i} died {len(deaths)} times within {self.config.restart_window_s:.0f} s "
                      f"({why}); left stopped, the actors keep acting on the last parameters")
            return
        self._free_locks(i)
        with self._lock:  # no command exchange meanwhile: the pool's connection i is replaced
            worker, mine = self._start_worker(i)
            if not mine.poll(120.0):
                raise TimeoutError(f"learner {i} did not start again within 120 s")
            mine.recv()
            self._workers[i], self._connections[i] = worker, mine
            states = self.checkpoint_states
            if states and i < len(states) and states[i]:
                # The optimizer of the last checkpoint; the update count goes on from the live one.
                state = dict(states[i], updates=int(self.stats[i, UPDATES]))
                self._sequence += 1
                mine.send(("set_state", state, self._sequence))
                if not mine.poll(30.0):
                    raise TimeoutError(f"learner {i} did not take its optimizer state within 30 s")
                status, value, _ = mine.recv()
                if status != "ok":
                    self.warn(f"learner {i}: optimizer state from the checkpoint refused ({value}); it starts fresh")
        self.restarts[i] += 1
        seconds = time.monotonic() - noticed
        self.restart_seconds.append(seconds)
        self.warn(f"learner {i} died ({why}); restarted in {seconds:.2f} s from the current parameters"
                  f"{' and the last checkpoint optimizer state' if states else ' with a fresh optimizer'} "
                  f"(restart {self.restarts[i]})")

    def _free_locks(self, i: int) -> None:
        """A process killed inside ``with lock:`` leaves the lock taken for good: release it for the others."""
        if self.mode != "process":
            return  # a thread that raised left its ``with`` blocks, releasing them
        for name, lock in (("replay memory", self.replay._lock), ("parameter store", self.store._lock)):
            if lock.acquire(timeout=LOCK_PROBE_S):
                lock.release()
            else:
                lock.release()  # a multiprocessing.Lock may be released by another process
                self.warn(f"learner {i} died holding the {name}'s lock; released")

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
        self._await_restarts()
        replies = []
        with self._lock:
            self._sequence += 1
            live = [i for i in range(len(self._connections)) if i not in self.given_up]
            for i in live:
                self._connections[i].send((command, arguments[i] if arguments else None, self._sequence))
            for i in range(len(self._connections)):
                if i not in live:
                    replies.append(None)  # left stopped: nothing to hold, no state to give
                    continue
                connection = self._connections[i]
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

    def _await_restarts(self) -> None:
        """A learner that died and is not yet restarted would fail the command (its pipe is broken): wait for
        the supervisor to bring it back, as long as it will (not given up, no stop). Outside ``self._lock``,
        which the restart takes. A learner that dies after this is the command's error, as before."""
        if self._supervisor is None:
            return
        deadline = time.monotonic() + RESTART_WAIT_S
        while (time.monotonic() < deadline and not int(self.control[STOP]) and self._supervisor.is_alive()
               and any(not worker.is_alive() and i not in self.given_up for i, worker in enumerate(self._workers))):
            time.sleep(0.02)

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

    def get_packed_states(self) -> List[Any]:
        """Snapshots of the learners' states, each packed into one shared tensor (:func:`pack_state`): what
        the automatic checkpoints pass on to their writer process."""
        from tf_node.core.checkpoints import pack_state

        if self.mode == "serial":
            return [pack_state(learner.state_dict()) for learner in self._serial]
        return [pack_state(self._saved_state(i)) if state is None else state
                for i, state in enumerate(self._command("get_packed_state"))]

    def get_states(self) -> List[Dict[str, Any]]:
        if self.mode == "serial":
            return [learner.state_dict() for learner in self._serial]
        return [self._saved_state(i) if state is None else state for i, state in enumerate(self._command("get_state"))]

    def _saved_state(self, i: int) -> Dict[str, Any]:
        """A learner left stopped answers no command: its state of the last checkpoint, if any."""
        saved = self.checkpoint_states[i] if self.checkpoint_states else None
        if not saved:
            raise RuntimeError(f"learner {i} is stopped and no checkpoint holds its optimizer state")
        return saved

    def set_states(self, states: List[Dict[str, Any]]) -> None:
        if len(states) != self.count:
            raise ValueError(f"checkpoint has {len(states)} learner states, this node runs {self.count} learners")
        if self.mode == "serial":
            for learner, state in zip(self._serial, states):
                learner.load_state_dict(state)
            return
        self._command("set_state", list(states))

    def pids(self) -> List[int]:
        """Each learner process's pid (0 for threads and serial learners)."""
        if self.mode != "process":
            return [0] * self.count
        return [int(worker.pid or 0) for worker in self._workers]

    def alive(self) -> List[bool]:
        if self.mode == "serial":
            return [True] * self.count
        return [worker.is_alive() for worker in self._workers]

    def stop(self, timeout: float = 5.0) -> None:
        self.control[STOP] = 1
        if self._supervisor is not None:
            self._supervisor.join(timeout)
        for worker in self._workers:
            worker.join(timeout)
            if self.mode == "process" and worker.is_alive():
                worker.terminate()
        self._workers.clear()

