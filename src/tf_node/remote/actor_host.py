"""An actor host's side of remote actors (``remote.role: actor``), ROS-free.

* :class:`ExperienceOutbox` stands where the replay memory stands on one host: the actors store their rows
  into it exactly as they would into :class:`~tf_node.core.replay.ReplayMemory`, and it hands them on in
  batches (``remote.batch_rows`` rows or ``remote.batch_period_s``) to a ``send`` callable (the ROS link's
  publisher). It never blocks the actor's thread: rows wait in a bounded hold until a learner host listens
  and while the link has no room; what the hold cannot keep is counted by reason.
* :class:`ParameterInbox` checks a received parameter version against this host's model and writes it into
  the local :class:`~tf_node.core.parameters.ParameterStore`; the actors' clients refresh from it as from a
  learner. A message that does not fit is refused (naming the tensor) and the snapshot stays.
* :class:`LagClock` and :class:`TimedParameterClient`: the time from a learner host's publish of a version to
  this host's first use of it (the first actor step on it). :class:`LinkWatch`: how long ago the learner host
  was last heard and its newest parameters arrived, as a link state (up, stale, down).
* RL rules: :class:`LearnerPace` keeps what the learner host last reported of its pace (tf_node/LearnerProgress:
  updates, transitions taken, learning on or off); :class:`RemoteRateLimiter` holds the actors back while
  the learners lag by more than ``learners.max_update_lag`` updates as reported, and the random-action
  warm-up ends when the learner host's replay (with this host's rows in flight) holds ``random_steps``.
"""
from __future__ import annotations

import collections
import os
import socket
import threading
import time
import warnings
from typing import Any, Callable, Deque, Dict, List, Optional, Sequence, Tuple

import numpy as np
import torch
from torch import nn

from tf_node.config import RemoteConfig
from tf_node.core.parameters import ParameterClient, ParameterStore
from tf_node.core.rl_actor import RateLimiter
from tf_node.remote.codec import ParametersRefused, RowLayout, tensor_layout, unpack_parameters

Row = Sequence[torch.Tensor]


def host_name(remote: RemoteConfig) -> str:
    """``remote.host``, else ``ROS_IP`` (what tells the hosts apart in one ROS graph), else the hostname."""
    return remote.host or os.environ.get("ROS_IP", "") or socket.gethostname()


NO_LEARNER_HOST = "no_learner_host"
"""Dropped while no learner host listened (its subscriber not connected yet, or gone) and the hold was full."""
LINK_FULL = "link_full"
"""Dropped while the link took no more (rospy's publisher queue full: a stalled link) and the hold was full."""


class ExperienceOutbox:
    """The replay memory's interface for the actors of an actor host; rows leave in batches.

    Rows are handed to ``send`` only while ``listening()`` (a learner host's subscriber is connected: rospy
    sends a message to the subscribers connected at that moment and to no later one, so rows published before
    the learner host listens are lost) and only as many batches as ``room()`` says the link takes without
    dropping (rospy's queued publisher drops its oldest batch when full). Until then they are held, the newest
    ``capacity`` rows (about ``HOLD_BYTES`` of memory, at least ``HOLD_BATCHES`` batches); older ones are
    dropped and counted by reason (``dropped``, ``rows_dropped``) and ``warn`` is told. The actor's thread never
    waits."""

    HOLD_BATCHES = 20
    """The least that is held while nothing can send, in batches ..."""
    HOLD_BYTES = 64 << 20
    """... and the memory held rows may take (about: a row's tensors as Python objects cost ``TENSOR_BYTES``
    each beside their floats), which sets ``capacity``: 55,000 VDP rows, ~500 RL rows of 64 x 64 RGB-D images."""
    TENSOR_BYTES = 600
    """What one row tensor costs beside its data (the object, its storage; measured 1.2 kB for a 2 x 2-float row)."""

    def __init__(self, fields: Sequence[Tuple[str, Sequence[int]]], batch_rows: int, batch_period_s: float,
                 tag: Callable[[], Tuple[str, int]], clock: Callable[[], float] = time.monotonic,
                 hold_rows: int = 0, warn: Callable[[str], None] = lambda text: None):
        self.fields = [(name, tuple(shape)) for name, shape in fields]
        self.layout = RowLayout.of(self.fields)
        self.batch_rows = int(batch_rows)
        self.batch_period_s = float(batch_period_s)
        row_bytes = self.TENSOR_BYTES * len(self.fields) + 4 * self.layout.width
        self.capacity = int(hold_rows) or max(self.batch_rows * self.HOLD_BATCHES, self.HOLD_BYTES // row_bytes)
        """Rows held at most while they cannot leave (``hold_rows``, else by ``HOLD_BYTES``)."""
        self.min_size = 0
        self.tag = tag
        """() -> (run_id, parameter version) the rows were acted on: the inbox's current snapshot, when they leave."""
        self.send: Optional[Callable[[List[Row], str, int], None]] = None
        self.listening: Callable[[], bool] = lambda: True
        """Whether a learner host listens (the ROS link: the experience publisher has a subscriber)."""
        self.hold_while_unheard = True
        """Hold rows while no learner host listens (False: drop them at once, counted as no_learner_host). An RL
        actor host sets False: its rate limiter paces the world by the learner it hears, and rows held for an
        absent learner reach it as one burst when it connects, which runs it past the lag the limiter keeps
        (remote_three_hosts.test's RL phase saw a lag of 246 against 200, and a rate-limiter timeout)."""
        self.room: Callable[[], int] = lambda: 1 << 30
        """Batches the link takes now without dropping one (the ROS link: its publisher queue's free places)."""
        self.warn = warn
        self.clock = clock
        self._pending: List[Row] = []
        self._since = clock()
        self._lock = threading.Lock()
        self._send_lock = threading.Lock()
        self.rows_sent = 0
        self.batches_sent = 0
        self.rows_dropped = 0
        self.dropped: Dict[str, int] = collections.Counter()
        """Rows dropped, by reason (``no_learner_host``, ``link_full``)."""
        self._accepted = 0
        """Rows the actors have handed in: with the dropped ones, what ``inserted`` counts at any moment, rows on
        their way through ``send`` included."""

    # -- what the actors call (ReplayMemory's interface) -----------------------------------------------
    def add_row(self, row: Row) -> None:
        self.try_add_many([row])

    def add(self, inputs: Sequence[torch.Tensor], target: torch.Tensor) -> None:
        self.add_row((*inputs, target))

    def try_add_many(self, rows: Sequence[Row]) -> bool:
        with self._lock:
            self._pending.extend(rows)
            self._accepted += len(rows)
            batch = self._take(force=False)
        if batch:
            self._send(batch)
        return True  # never "locked": the actor's backlog stays empty

    def flush(self, force: bool = True) -> int:
        """Send what waits (``force``) or what is due by ``batch_period_s``; the ROS link calls this on a timer.
        Returns the rows taken to send (those the link had no room for are held again)."""
        with self._lock:
            batch = self._take(force=force)
        if batch:
            self._send(batch)
        return len(batch)

    @property
    def held(self) -> int:
        """Rows waiting: for a learner host to listen, for room on the link, or for their batch to fill."""
        return len(self._pending)

    def _take(self, force: bool) -> List[Row]:
        if not self._pending:
            return []
        if self.send is None or not self.listening():  # nobody would get them: hold the newest, or drop
            if self.hold_while_unheard:
                self._bound(NO_LEARNER_HOST)
            else:
                self._drop_all(NO_LEARNER_HOST)
            return []
        due = len(self._pending) >= self.batch_rows or self.clock() - self._since >= self.batch_period_s
        if not (force or due):
            return []
        batch, self._pending = self._pending, []
        self._since = self.clock()
        return batch

    def _drop_all(self, reason: str) -> None:
        """Drop every waiting row, counted under ``reason`` (warned about once)."""
        count = len(self._pending)
        if not count:
            return
        self._pending = []
        self.rows_dropped += count
        first = not self.dropped[reason]
        self.dropped[reason] += count
        if first:
            self.warn(f"tf_node.remote: no learner host listens on the experience topic: dropping its rows "
                      f"(counted in ~remote_stats as {reason}; an RL actor host does not hold them)")

    def _bound(self, reason: str) -> None:
        over = len(self._pending) - self.capacity
        if over <= 0:
            return
        del self._pending[:over]
        self.rows_dropped += over
        first = not self.dropped[reason]
        self.dropped[reason] += over
        if first:
            why = ("no learner host listens on the experience topic" if reason == NO_LEARNER_HOST
                   else "the link takes no more (its publisher queue is full)")
            self.warn(f"tf_node.remote: {why}: holding the newest {self.capacity:,} rows, dropping older ones "
                      f"(counted in ~remote_stats as {reason})")

    def _send(self, batch: List[Row]) -> None:
        run_id, version = self.tag()
        with self._send_lock:  # the actor's thread and the ROS link's timer both flush
            start = 0
            while start < len(batch) and self.room() > 0:
                part = batch[start:start + self.batch_rows]
                self.send(part, run_id, version)
                self.rows_sent += len(part)
                self.batches_sent += 1
                start += len(part)
        if start < len(batch):  # no room on the link (or nobody listens now): back to the front, the oldest first
            reason = LINK_FULL if self.listening() else NO_LEARNER_HOST
            with self._lock:
                self._pending[:0] = batch[start:]
                self._bound(reason)

    # -- what the System reads -------------------------------------------------------------------------
    def __len__(self) -> int:
        return len(self._pending)

    @property
    def ready(self) -> bool:
        return False  # no learner samples here

    @property
    def inserted(self) -> int:
        # Not rows_sent + pending: a batch another thread is sending is in neither for as long as its send takes,
        # and the warm-up (RemotePace.in_flight) then undercounted by a batch and ran a batch too long.
        with self._lock:
            return self._accepted - self.rows_dropped

    def counts(self) -> Dict[str, int]:
        return {"size": len(self._pending), "capacity": self.capacity, "inserted": self.inserted,
                "sampled": 0, "dropped": self.rows_dropped}

    def state_dict(self) -> Dict[str, torch.Tensor]:
        """A checkpoint of an actor host holds no experience: it lives in the learner host's replay."""
        state = {name: torch.zeros((0, *shape)) for name, shape in self.fields}
        state["counters"] = torch.zeros(5, dtype=torch.int64)
        return state

    def load_state_dict(self, state: Dict[str, torch.Tensor]) -> None:
        """Experience in a checkpoint belongs to the learner host's replay; an actor host keeps none."""


class LagClock:
    """Publish-to-first-use lag of parameter versions on this host (ms), over the last ``keep`` versions."""

    def __init__(self, keep: int = 200, wall: Callable[[], float] = time.time):
        self.wall = wall
        self._published: Dict[int, float] = {}
        self._used: set = set()
        self.lags_ms: Deque[float] = collections.deque(maxlen=keep)
        self.version_lags: Deque[int] = collections.deque(maxlen=keep)
        self._lock = threading.Lock()

    def published(self, version: int, wall: float) -> None:
        with self._lock:
            self._published[version] = wall
            if len(self._published) > 4 * self.lags_ms.maxlen:
                for old in sorted(self._published)[:len(self._published) // 2]:
                    self._published.pop(old, None)
                    self._used.discard(old)

    def first_use(self, version: int) -> None:
        with self._lock:
            if version in self._used or version not in self._published:
                return
            self._used.add(version)
            self.lags_ms.append(1000.0 * (self.wall() - self._published[version]))

    def reset(self) -> None:
        """A new learner run: its versions start again, so the old ones' times no longer apply."""
        with self._lock:
            self._published.clear()
            self._used.clear()

    def median_ms(self) -> float:
        with self._lock:
            return float(np.median(self.lags_ms)) if self.lags_ms else 0.0

    def last_ms(self) -> float:
        with self._lock:
            return self.lags_ms[-1] if self.lags_ms else 0.0


class LinkWatch:
    """What this actor host last heard from the learner host, and when, as a link state for ``~remote_stats``.

    The version lag is computed from the version last heard, so a link that is down reads as lag 0 for as long
    as it is down; the ages tell. The learner host sends its ``~parameter_version`` at its ``stats_rate_hz``
    (2 Hz by default) whether or not it learns, a broadcast whenever the version moves, and (RL) its pace every
    ``remote.progress_period_s``: with nothing of these heard for ``stale_s`` the link is ``stale``, for
    ``down_s`` ``down``; ``waiting`` until the first is heard."""

    STALE_S = 2.0
    """Four ``~parameter_version`` periods at the default 2 Hz."""
    DOWN_S = 5.0

    def __init__(self, clock: Callable[[], float] = time.monotonic, stale_s: float = STALE_S,
                 down_s: float = DOWN_S):
        self.clock = clock
        self.stale_s = float(stale_s)
        self.down_s = float(down_s)
        self.heard_at: Optional[float] = None
        self.parameters_at: Optional[float] = None

    def heard(self) -> None:
        """Any message of the learner host (a version, a refused or re-sent broadcast, a pace report)."""
        self.heard_at = self.clock()

    def parameters(self) -> None:
        """A new parameter version arrived (and was stored)."""
        self.parameters_at = self.heard_at = self.clock()

    def ages(self) -> Tuple[float, float]:
        """(seconds since the newest parameters arrived, since anything was heard); -1 for never."""
        now = self.clock()
        return (now - self.parameters_at if self.parameters_at is not None else -1.0,
                now - self.heard_at if self.heard_at is not None else -1.0)

    def state(self) -> str:
        if self.heard_at is None:
            return "waiting"
        age = self.clock() - self.heard_at
        return "down" if age >= self.down_s else "stale" if age >= self.stale_s else "up"


class TimedParameterClient(ParameterClient):
    """An actor host's ParameterClient: a refresh is the first use of a version (the next forward runs on it),
    so it tells the lag clock. Only actor hosts build it; a one-host actor keeps the plain client."""

    def __init__(self, store: ParameterStore, model: nn.Module, update_period_steps: int = 1,
                 update_period_s: float = 0.0, clock=time.monotonic, lag: Optional[LagClock] = None):
        super().__init__(store, model, update_period_steps, update_period_s, clock)
        self.lag = lag

    def maybe_refresh(self) -> bool:
        refreshed = super().maybe_refresh()
        if refreshed and self.lag is not None:
            self.lag.first_use(self.version)
        return refreshed


class ParameterInbox:
    """Received parameter versions into this host's store, checked against its model."""

    def __init__(self, store: ParameterStore, model: nn.Module, lag: LagClock, link: Optional[LinkWatch] = None):
        self.store = store
        self.layout = tensor_layout(model)
        self.lag = lag
        self.link = link or LinkWatch()
        """When the learner host was last heard and its newest parameters arrived."""
        self.run_id = ""
        """The learner run whose snapshot the store holds ("" = this host's own initial parameters)."""
        self.received = 0
        self.refused = 0
        self.stale = 0
        self.last_refusal = ""
        self.learner_version = 0
        """The learner host's newest version as last heard (its ``~parameter_version`` or a broadcast)."""
        self._lock = threading.Lock()

    def tag(self) -> Tuple[str, int]:
        return self.run_id, self.store.version

    def apply(self, msg: Any) -> bool:
        """Store ``msg``'s version; False for a re-sent old one of the same run (a latched copy on reconnect).
        Raises :class:`ParametersRefused` (counted, the snapshot unchanged) when it does not fit the model."""
        with self._lock:
            self.received += 1
            self.link.heard()
            if msg.run_id == self.run_id and int(msg.version) <= self.store.version:
                self.stale += 1
                return False
            try:
                flat = unpack_parameters(self.layout, msg)
            except ParametersRefused as error:
                self.refused += 1
                self.last_refusal = str(error)
                raise
            if msg.run_id != self.run_id:
                self.lag.reset()
                self.learner_version = 0
            self.lag.published(int(msg.version), float(msg.published_wall))
            with warnings.catch_warnings():  # a read-only buffer of the message: publish_flat only reads it
                warnings.simplefilter("ignore", UserWarning)
                snapshot = torch.from_numpy(flat)
            self.store.publish_flat(snapshot, int(msg.version))
            self.run_id = msg.run_id
            self.learner_version = max(self.learner_version, int(msg.version))
            self.link.parameters()
            return True

    def heard_version(self, version: int) -> None:
        """The learner host's ``~parameter_version``; after its restart the counter starts again."""
        self.learner_version = int(version)
        self.link.heard()

    @property
    def version_lag(self) -> int:
        return max(0, self.learner_version - self.store.version)


class LearnerPace:
    """The learner host's pace as this actor host last heard it (its tf_node/LearnerProgress reports).

    The rate limiter reads the learners' lag *as reported*: ``(inserted - min_size) * ratio - updates`` of one
    report, all of it counted on the learner host, so a learner that keeps up never reads as lagging however
    late its report comes. This host's rows in flight (stored here, not yet counted there) are added only to
    the transition count of the warm-up, capped at the rows of the last ``timeout_s``: rows lost on the way (a
    link down, a restarted learner host) do not count for ever."""

    def __init__(self, host: str, stored: Callable[[], int], timeout_s: float,
                 clock: Callable[[], float] = time.monotonic):
        self.host = host
        self.stored = stored
        """() -> rows this host's actors have stored (the outbox's ``inserted``)."""
        self.timeout_s = float(timeout_s)
        self.clock = clock
        self.heard_at: Optional[float] = None
        self.run_id = ""
        self.updates = 0
        self.inserted_there = 0
        self.min_size: Optional[int] = None
        """The learner host's ``replay.min_size``; None until its first report."""
        self.ratio = 0.0
        self.learner_learning = False
        self.reports = 0
        self._own_counted = 0
        self._stored_history: Deque[Tuple[float, int]] = collections.deque()
        self._lock = threading.Lock()
        self.changed = threading.Condition(self._lock)
        """Notified at each report: a waiting actor looks again then, not in a poll loop beside rospy's thread."""

    def report(self, msg: Any) -> None:
        now = self.clock()
        own = dict(zip(msg.senders, msg.rows_received)).get(self.host, 0)
        with self.changed:
            self.heard_at = now
            self.run_id = msg.run_id
            self.updates = int(msg.updates)
            self.inserted_there = int(msg.inserted)
            self.min_size = int(msg.min_size)
            self.ratio = float(msg.updates_per_sample)
            self.learner_learning = bool(msg.learning)
            self._own_counted = int(own)
            self._stored_history.append((now, self.stored()))
            while len(self._stored_history) > 1 and self._stored_history[1][0] <= now - self.timeout_s:
                self._stored_history.popleft()
            self.reports += 1
            self.changed.notify_all()

    def fresh(self) -> bool:
        return self.heard_at is not None and self.clock() - self.heard_at <= self.timeout_s

    def learning(self) -> bool:
        """The actors may wait for the learners: heard lately, learning on, paced by a ratio."""
        return self.fresh() and self.learner_learning and self.ratio > 0

    def in_flight(self) -> int:
        """This host's rows not yet counted by the learner host, at most those stored within ``timeout_s``."""
        stored = self.stored()
        with self._lock:
            recent = stored
            now = self.clock()
            for when, count in self._stored_history:  # the newest count from before the window
                if when <= now - self.timeout_s:
                    recent = stored - count
            return max(0, min(stored - self._own_counted, recent))

    @property
    def inserted(self) -> int:
        """Transitions of the learner host's replay by now, as far as this host can tell."""
        return self.inserted_there + self.in_flight()

    @property
    def ready(self) -> bool:
        """The learner host's replay holds ``replay.min_size`` transitions (as reported): learning has started."""
        return self.min_size is not None and self.inserted_there >= max(1, self.min_size)

    def lag(self) -> float:
        """Updates the learner host's ratio allowed at its last report, minus the updates it had done."""
        if self.min_size is None:
            return 0.0
        return (self.inserted_there - self.min_size) * self.ratio - self.updates

    def warming_up(self, random_steps: int) -> bool:
        """Random actions while the learner host's replay holds fewer than ``random_steps`` transitions (-1: its
        ``replay.min_size``, as ``episodes.random_steps: -1`` means on one host); before its first report too."""
        if self.min_size is None:
            return True
        threshold = random_steps if random_steps >= 0 else self.min_size
        return self.inserted < threshold


class RemoteRateLimiter(RateLimiter):
    """The one-host rate limiter on an actor host: the lag is the learner host's as last reported, and a waiting
    actor wakes at the next report (or after ``max_wait_s``, counted in ``timeouts``)."""

    def __init__(self, pace: LearnerPace, max_lag: int, max_wait_s: float = 1.0):
        super().__init__(pace, lambda: pace.updates, pace.learning, pace.ratio, max_lag, max_wait_s)
        self.pace = pace

    def lag(self, pending: int = 0) -> float:
        return self.pace.lag()

    def wait(self, pending: int = 0, store_pending: Optional[Callable[[], None]] = None) -> None:
        # An actor host's replay is its outbox, which never holds a row back: nothing is pending.
        pace = self.pace
        if not self.max_lag or not pace.learning() or not pace.ready or pace.lag() <= self.max_lag:
            return
        self.waits += 1
        started = time.monotonic()
        deadline = started + self.max_wait_s
        try:
            with pace.changed:
                while pace.lag() > self.max_lag and pace.learning():
                    left = deadline - time.monotonic()
                    if left <= 0:
                        self.timeouts += 1
                        return
                    pace.changed.wait(left)
        finally:
            self.wait_s += time.monotonic() - started


class ActorHost:
    """What System builds on an actor host: the outbox the actors store into, the inbox, the lag clock."""

    def __init__(self, remote: RemoteConfig, store: ParameterStore, model: nn.Module,
                 fields: Sequence[Tuple[str, Sequence[int]]], clock: Callable[[], float] = time.monotonic):
        self.remote = remote
        self.host = host_name(remote)
        self.lag = LagClock()
        self.link = LinkWatch(clock)
        self.inbox = ParameterInbox(store, model, self.lag, self.link)
        self.outbox = ExperienceOutbox(fields, remote.batch_rows, remote.batch_period_s, self.inbox.tag, clock)
        self.pace = LearnerPace(self.host, lambda: self.outbox.inserted, remote.progress_timeout_s, clock)
        """RL rules: the learner host's pace, for the rate limiter and the warm-up (unused by supervised ones)."""
        self.rate_limiter: Optional[RemoteRateLimiter] = None

    def client(self, store: ParameterStore, model: nn.Module, update_period_steps: int,
               update_period_s: float) -> TimedParameterClient:
        return TimedParameterClient(store, model, update_period_steps, update_period_s, lag=self.lag)

    def stats(self) -> Dict[str, Any]:
        inbox, outbox = self.inbox, self.outbox
        parameters_age, heard_age = self.link.ages()
        return {"host": self.host, "role": "actor", "parameter_version": inbox.store.version,
                "learner_version": inbox.learner_version, "version_lag": inbox.version_lag,
                "lag_ms_median": self.lag.median_ms(), "lag_ms_last": self.lag.last_ms(),
                "rows_sent": outbox.rows_sent, "batches_sent": outbox.batches_sent,
                "parameters_received": inbox.received, "parameters_refused": inbox.refused,
                "last_refusal": inbox.last_refusal, "run_id": inbox.run_id,
                "learner_updates": self.pace.updates, "learner_inserted": self.pace.inserted_there,
                "update_lag": self.pace.lag(),
                "rate_waits": self.rate_limiter.waits if self.rate_limiter else 0,
                "rate_timeouts": self.rate_limiter.timeouts if self.rate_limiter else 0,
                "parameters_age_s": parameters_age, "learner_heard_age_s": heard_age, "link": self.link.state(),
                "link_stale_s": self.link.stale_s, "link_down_s": self.link.down_s,
                "rows_held": outbox.held, "rows_dropped": outbox.rows_dropped,
                "dropped": {reason: count for reason, count in sorted(outbox.dropped.items()) if count}}
