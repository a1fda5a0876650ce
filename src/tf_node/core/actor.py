"""The actor (thesis figure 6.c): world state in, action out, experience saved.

One :meth:`Actor.on_world_state` call is one control step, run in the thread that received the message
(in ROS, the topic's subscriber thread, so there is no hand-off between threads on the hot path):

    receive  the world-state transfer function turns the message into model inputs (checked)
    compute  refresh the parameter snapshot if a new version exists (unless a learner is publishing right
             now: next step then); forward pass without gradients
    publish  the action transfer functions turn the output into messages, which are published
    save     the inputs wait for their supervising signal; a complete pair goes into the replay memory,
             without waiting for a learner that holds its lock (the pair is kept for the next step then)
    others   from the end of one step to the start of the next (idle, interpreter lock, interrupts)

The actor knows nothing of ROS: the transfer layer hands it :class:`StepFunctions`.
"""
from __future__ import annotations

import collections
import resource
import threading
import time
from typing import Any, Callable, Dict, Optional, Protocol, Sequence, Tuple

import torch

from tf_node.core.affinity import set_realtime
from tf_node.core.pairing import Pairer
from tf_node.core.parameters import ParameterClient
from tf_node.core.replay import ReplayMemory
from tf_node.core.timing import TimingLog


class SampleRejected(Exception):
    """A message or tensor that cannot be used; ``reason`` is a short key for the status counters."""

    def __init__(self, reason: str, detail: str):
        super().__init__(f"{reason}: {detail}")
        self.reason = reason
        self.detail = detail


class StepFunctions(Protocol):
    """What the actor needs from the transfer layer for one step (the active transfer functions)."""

    same_topic_supervisor: bool
    """True when the supervisor reads the world-state message itself (no pairing needed)."""

    def to_input(self, msg: Any) -> Optional[Tuple[torch.Tensor, ...]]: ...
    def to_target(self, msg: Any) -> Optional[torch.Tensor]: ...
    def publish_actions(self, output: torch.Tensor, msg: Any) -> None: ...


class RejectCounter:
    """Counts dropped samples by reason; shared by all actors of a node."""

    def __init__(self):
        self._counts: Dict[str, int] = collections.Counter()
        self._lock = threading.Lock()

    def add(self, reason: str) -> int:
        with self._lock:
            self._counts[reason] += 1
            return self._counts[reason]

    def counts(self) -> Dict[str, int]:
        with self._lock:
            return dict(self._counts)

    @property
    def total(self) -> int:
        with self._lock:
            return sum(self._counts.values())


def stamp_of(msg: Any) -> Optional[float]:
    """The header stamp in seconds, or None for a message without a header (or an unset stamp)."""
    header = getattr(msg, "header", None)
    stamp = getattr(header, "stamp", None)
    if stamp is None:
        return None
    seconds = stamp.to_sec() if hasattr(stamp, "to_sec") else float(stamp)
    return seconds if seconds > 0 else None


def forward_sample(model: torch.nn.Module, inputs: Sequence[torch.Tensor]) -> torch.Tensor:
    """The model's output for one sample (inputs and output without a batch dimension), as the actor's step
    computes it (the benchmark's forward floor calls this too): the model's own ``forward_one`` where it has
    one (the MLP), else a batch of one."""
    forward_one = getattr(model, "forward_one", None)
    if forward_one is not None:
        return forward_one(*inputs)
    return (model(inputs[0].unsqueeze(0)) if len(inputs) == 1 else model(*[x.unsqueeze(0) for x in inputs]))[0]


class Actor:
    """One actor-world pair's control loop (m of them per node)."""

    MAX_BACKLOG = 64
    """Samples an actor holds back while the replay memory is locked before it waits for the lock."""

    def __init__(self, index: int, functions: Callable[[], StepFunctions], parameters: ParameterClient,
                 replay: ReplayMemory, rejects: RejectCounter, pairer: Optional[Pairer] = None,
                 timing: Optional[TimingLog] = None, on_reject: Optional[Callable[[SampleRejected], None]] = None,
                 after_step: Optional[Callable[[], None]] = None, device: str = "cpu",
                 realtime_priority: int = 0, log: Optional[Callable[[str], None]] = None):
        self.index = index
        self.functions = functions
        self.parameters = parameters
        self.replay = replay
        self.rejects = rejects
        self.pairer = pairer or Pairer()
        self.timing = timing or TimingLog()
        self.on_reject = on_reject
        self.after_step = after_step
        self.device = torch.device(device)
        self._on_cpu = self.device.type == "cpu"
        # actors.realtime_priority: each thread that runs this actor's steps (in ROS, the state topic's
        # subscriber thread: rospy makes it, so it can only be promoted from inside) enters SCHED_FIFO at its
        # first step. A refusal is logged once and the steps go on at the normal class.
        self.realtime_priority = int(realtime_priority)
        self._realtime_threads: set = set()
        self.realtime_refused = ""
        self.log = log or (lambda text: None)
        self._detail = self.timing.detail
        self.stored = 0
        # Samples waiting for the replay memory's lock (held by a learner when the actor came to save).
        self._backlog: list = []
        self._last_end: Optional[float] = None
        # One step at a time per actor: a world may publish faster than we compute.
        self._lock = threading.Lock()
        self.stopped = False
        """Set by :meth:`stop`: no step starts from then on (the node is shutting down)."""
        self._active = 0
        self._active_lock = threading.Lock()  # a plain lock, not a Condition: cheaper on every step

    def _reject(self, error: SampleRejected) -> None:
        self.rejects.add(error.reason)
        if self.on_reject is not None:
            self.on_reject(error)

    # -- the calls from subscriber threads, and the end of them ----------------------------------------------
    def on_world_state(self, msg: Any, received: Optional[float] = None) -> Optional[torch.Tensor]:
        """One control step; returns the model output (None when the sample was skipped or rejected, or the
        actor is stopped)."""
        with self._active_lock:  # inline, not _begin/_end: this is on every step's path (0.3 us in all)
            if self.stopped:
                return None
            self._active += 1
        try:
            return self._step(msg, received)
        finally:
            with self._active_lock:
                self._active -= 1

    def stop(self, timeout: float = 5.0) -> bool:
        """No step starts from now on; wait (at most ``timeout`` s) for the steps in progress to end, the serial
        learner's update after a step included. True when none is left.

        Why: the steps run in the subscribers' threads, which rospy makes daemon threads. One still inside a
        torch call when the interpreter finalizes is ended by CPython with ``pthread_exit``, whose forced
        unwinding through torch's C++ frames calls ``std::terminate``: the node aborted at exit ("terminate
        called without an active exception", exit code -6) after writing its checkpoint (issue #28, item 12)."""
        with self._active_lock:
            self.stopped = True
        deadline = time.monotonic() + timeout
        while True:
            with self._active_lock:
                if not self._active:
                    return True
            if time.monotonic() > deadline:
                return False
            time.sleep(0.005)

    def _begin(self) -> bool:
        with self._active_lock:
            if self.stopped:
                return False
            self._active += 1
            return True

    def _end(self) -> None:
        with self._active_lock:
            self._active -= 1

    def _step(self, msg: Any, received: Optional[float] = None) -> Optional[torch.Tensor]:
        with self._lock:
            start = received if received is not None else time.perf_counter()
            if self.realtime_priority and threading.get_ident() not in self._realtime_threads:
                self._promote_thread()
            if self._detail:
                before = resource.getrusage(resource.RUSAGE_THREAD)
            others = start - self._last_end if self._last_end is not None else 0.0
            functions = self.functions()
            try:
                inputs = functions.to_input(msg)
            except SampleRejected as error:
                self._reject(error)
                self._last_end = time.perf_counter()
                return None
            if inputs is None:
                self._last_end = time.perf_counter()
                return None
            t_received = time.perf_counter()

            self.parameters.maybe_refresh()
            with torch.inference_mode():
                if self._on_cpu:
                    output = forward_sample(self.parameters.model, inputs)
                else:
                    output = self.parameters.model(*[x.to(self.device).unsqueeze(0) for x in inputs])[0].cpu()
            t_computed = time.perf_counter()

            try:
                functions.publish_actions(output, msg)
            except SampleRejected as error:
                self._reject(error)
            t_published = time.perf_counter()

            self._save(functions, msg, inputs)
            end = time.perf_counter()
            self.timing.record(t_received - start, t_computed - t_received, t_published - t_computed,
                               end - t_published, others)
            if self._detail:
                after = resource.getrusage(resource.RUSAGE_THREAD)
                self.timing.record_detail(after.ru_nivcsw - before.ru_nivcsw, after.ru_nvcsw - before.ru_nvcsw)
            self._last_end = end
        if self.after_step is not None:
            self.after_step()  # serial mode: the learner steps here, outside the timed stages
        return output

    @property
    def scheduling(self) -> str:
        """The class this actor's steps run at: ``normal``, ``SCHED_FIFO <priority>``, or why that was refused."""
        if not self.realtime_priority:
            return "normal"
        return self.realtime_refused or f"SCHED_FIFO {self.realtime_priority}"

    def _promote_thread(self) -> None:
        self._realtime_threads.add(threading.get_ident())  # one try per thread, refused or not
        refused = set_realtime(self.realtime_priority)
        if refused and not self.realtime_refused:
            self.realtime_refused = refused
            self.log(f"actor {self.index}: actors.realtime_priority: {refused}; steps run at the normal class")

    def _save(self, functions: StepFunctions, msg: Any, inputs: Sequence[torch.Tensor]) -> None:
        if functions.same_topic_supervisor:
            try:
                target = functions.to_target(msg)
            except SampleRejected as error:
                self._reject(error)
                return
            pair = (inputs, target) if target is not None else None
        else:
            pair = self.pairer.add_state(stamp_of(msg), tuple(inputs))
        if pair is not None:
            self._backlog.append((*pair[0], pair[1]))  # a replay row: input_0.., target
            self.stored += 1
        self._store_backlog()

    def _store_backlog(self) -> None:
        """Move the backlog into the replay memory (caller holds ``self._lock``): without waiting if a learner
        holds the memory's lock; a long backlog (a learner stuck) waits after all."""
        if not self._backlog:
            return
        if len(self._backlog) >= self.MAX_BACKLOG:
            self._store_backlog_now()
        elif self.replay.try_add_many(self._backlog):
            self._backlog.clear()

    def _store_backlog_now(self) -> int:
        """Store the backlog, waiting for the replay's lock if need be (caller holds ``self._lock``)."""
        held = len(self._backlog)
        for row in self._backlog:
            self.replay.add_row(row)
        self._backlog.clear()
        return held

    def flush_backlog(self) -> int:
        """Store the samples still waiting for the replay lock (before a checkpoint, at shutdown)."""
        with self._lock:
            return self._store_backlog_now()

    def on_supervisor(self, msg: Any) -> None:
        """A supervising signal on its own topic: pair it with its world state, store the pair (through the
        backlog, as the control step does: this subscriber thread never waits on a learner's replay lock)."""
        if not self._begin():
            return
        try:
            self._on_supervisor(msg)
        finally:
            self._end()

    def _on_supervisor(self, msg: Any) -> None:
        try:
            target = self.functions().to_target(msg)
        except SampleRejected as error:
            self._reject(error)
            return
        if target is None:
            return
        with self._lock:  # the backlog is the actor's; a control step holds this lock for well under 1 ms
            pair = self.pairer.add_target(stamp_of(msg), target)
            if pair is not None:
                self._backlog.append((*pair[0], pair[1]))
                self.stored += 1
            self._store_backlog()
