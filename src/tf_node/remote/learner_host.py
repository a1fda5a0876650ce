"""The learner host's side of remote actors (``remote.role: learner``), ROS-free.

* :class:`ExperienceIngest` takes experience batches from actor hosts into this host's replay memory (one
  block copy per batch), and drops a batch with other fields or shapes, NaN or inf, or a parameter version
  this run never published, counting each drop by reason and sending host.
* :class:`Progress` fills the learner host's pace for RL actor hosts (tf_node/LearnerProgress): updates done,
  transitions taken (the count the learners pace themselves by), rows by sending host, learning on or off.
* :class:`Broadcaster` decides when a new parameter version goes out (every ``remote.publish_every_versions``
  versions, or ``remote.publish_period_s`` after the last broadcast if the version moved) and packs it.
"""
from __future__ import annotations

import collections
import threading
import time
from typing import Any, Callable, Dict, Optional, Tuple

import numpy as np
import torch
from torch import nn

from tf_node.config import RemoteConfig
from tf_node.core.parameters import ParameterStore
from tf_node.core.replay import ReplayMemory
from tf_node.remote.codec import (RL_RANGES, UNKNOWN_VERSION, BatchRejected, RowLayout, check_ranges,
                                  pack_parameters, tensor_layout, unpack_rows)


class ExperienceIngest:
    def __init__(self, replay: ReplayMemory, store: ParameterStore, run_id: str,
                 warn: Callable[[str], None] = lambda text: None, version_slack: int = 0, run_wait_s: float = 0.0):
        self.replay = replay
        self.store = store
        self._run_known = threading.Event()
        self._run_wait_until: Optional[float] = None
        self.run_id = run_id
        self.run_wait_s = run_wait_s
        """While the run is unknown (""), how long a batch of some run waits for it before it is dropped as
        unknown: another member of a learner group learns rank 0's run from a latched topic, and an actor host
        that heard rank 0 first sends its first batch before the member has (seen in CI)."""
        self.version_slack = version_slack
        """How far an actor's version may be ahead of this store's: 0 where this host broadcasts; on another
        member of a learner group, whose versions follow rank 0's a step or a publish behind, a little more."""
        self.layout = RowLayout.of(replay.fields)
        self.ranged = any(name in RL_RANGES for name in self.layout.names)
        """An RL rule's replay: its action and terminal columns are range-checked too."""
        self.warn = warn
        self.rows: Dict[str, int] = collections.Counter()
        """Rows accepted, by sending host."""
        self.versions: Dict[str, int] = {}
        """The parameter version each host last acted on."""
        self.dropped: Dict[Tuple[str, str], int] = collections.Counter()
        """Batches dropped, by (host, reason)."""
        self.rows_dropped = 0
        self._lock = threading.Lock()
        """Over the counts, and over a batch's insert with its count in ``rows``: a pace report reads both at
        one moment (:meth:`inserted_and_rows`)."""

    def accept(self, msg: Any) -> int:
        """Insert one experience batch; returns its rows, or 0 when it was dropped (counted and warned about)."""
        host = msg.host or "?"
        try:
            self._check_version(msg)
            columns = unpack_rows(self.layout, msg)
            if self.ranged:
                check_ranges(self.layout, columns)
        except BatchRejected as error:
            with self._lock:
                self.dropped[(host, error.reason)] += 1
                self.rows_dropped += int(msg.rows)
                count = self.dropped[(host, error.reason)]
            if count == 1 or count % 100 == 0:
                self.warn(f"remote experience from {host} dropped ({count} so far for {error.reason}): {error.detail}")
            return 0
        with self._lock:
            inserted = self.replay.add_block(columns)
            self.rows[host] += inserted
            self.versions[host] = int(msg.parameter_version)
        return inserted

    def inserted_and_rows(self) -> Tuple[int, Dict[str, int]]:
        """The replay's transitions and the rows accepted by host, with no batch in one and not the other: an
        actor host's warm-up counts its rows in flight as its rows sent less those counted here, so a batch in the
        replay but not yet in ``rows`` is counted twice, and one the other way round not at all."""
        with self._lock:
            return int(self.replay.inserted), dict(self.rows)

    @property
    def run_id(self) -> str:
        """The run whose versions the actors act on: this host's, or the group's rank 0's on the others."""
        return self._run_id

    @run_id.setter
    def run_id(self, run_id: str) -> None:
        self._run_id = run_id
        if run_id:
            self._run_known.set()

    def _check_version(self, msg: Any) -> None:
        version = int(msg.parameter_version)
        if msg.run_id == "" and version == 0:
            return  # acted on the initial parameters, before the first broadcast reached the host
        if msg.run_id != self.run_id and not self._run_known.is_set() and self.run_wait_s > 0:
            # Once per run: the experience subscriber's queue holds what comes meanwhile, and with no rank 0 at
            # all the batches after the first wait are dropped and counted at once, not one per wait.
            if self._run_wait_until is None:
                self._run_wait_until = time.monotonic() + self.run_wait_s
            self._run_known.wait(max(0.0, self._run_wait_until - time.monotonic()))
        if msg.run_id != self.run_id:
            raise BatchRejected(UNKNOWN_VERSION, f"acted on version {version} of run {msg.run_id!r}, this learner "
                                                 f"run is {self.run_id!r} (restarted?)")
        if version > self.store.version + self.version_slack:
            raise BatchRejected(UNKNOWN_VERSION, f"acted on version {version}, this run has published only "
                                                 f"{self.store.version}")

    def totals(self) -> Dict[str, Any]:
        with self._lock:
            return {"rows": dict(self.rows), "versions": dict(self.versions),
                    "dropped": {f"{host} {reason}": count for (host, reason), count in sorted(self.dropped.items())},
                    "rows_dropped": self.rows_dropped}


class Broadcaster:
    """When to send a new parameter version, and the message for it."""

    def __init__(self, remote: RemoteConfig, store: ParameterStore, model: nn.Module, run_id: str,
                 clock: Callable[[], float] = time.monotonic, wall: Callable[[], float] = time.time):
        self.every_versions = remote.publish_every_versions
        self.period_s = remote.publish_period_s
        self.store = store
        self.layout = tensor_layout(model)
        self.run_id = run_id
        self.clock = clock
        self.wall = wall
        self.sent_version: Optional[int] = None
        self._sent_at = clock()
        self.broadcasts = 0

    def due(self) -> bool:
        version = self.store.version
        if self.sent_version is None:
            return True  # the first: actor hosts learn this run's id from it
        if version == self.sent_version:
            return False
        return (abs(version - self.sent_version) >= self.every_versions
                or self.clock() - self._sent_at >= self.period_s)

    def make(self, msg: Any) -> Any:
        """Read the snapshot (under the store's lock: never half a learner's publish) into ``msg``. A fresh
        buffer each time: rospy keeps the latched message object and serialises it again for a late subscriber."""
        flat = torch.empty(self.store.numel, dtype=torch.float32)
        version = self.store.read_flat(flat)
        self.sent_version = version
        self._sent_at = self.clock()
        self.broadcasts += 1
        return pack_parameters(self.layout, flat.numpy(), version, self.run_id, self.wall(), msg)


class Progress:
    """The learner host's pace, sent every ``remote.progress_period_s`` (RL actor hosts' rate limiter and
    warm-up read it; :class:`tf_node.remote.actor_host.LearnerPace`). Unlike a parameter broadcast it goes
    out when nothing moved too: before learning starts no version moves, and a stale report must be told
    from a learner that is not updating."""

    def __init__(self, remote: RemoteConfig, replay: ReplayMemory, store: ParameterStore, ingest: ExperienceIngest,
                 updates: Callable[[], int], learning: Callable[[], bool], updates_per_sample: float,
                 clock: Callable[[], float] = time.monotonic):
        self.period_s = remote.progress_period_s
        self.replay, self.store, self.ingest = replay, store, ingest
        self.updates, self.learning = updates, learning
        self.updates_per_sample = float(updates_per_sample)
        self.clock = clock
        self._sent_at: Optional[float] = None
        self.sent = 0

    def due(self) -> bool:
        return self._sent_at is None or self.clock() - self._sent_at >= self.period_s

    def make(self, msg: Any) -> Any:
        # The transitions first: read before the updates, the reported lag errs toward "caught up" (an update
        # landing between the two reads), so it never holds an actor back that should not wait.
        msg.inserted, rows = self.ingest.inserted_and_rows()
        msg.updates = int(self.updates())
        msg.run_id = self.ingest.run_id
        msg.parameter_version = int(self.store.version)
        msg.min_size = int(self.replay.min_size)
        msg.updates_per_sample = self.updates_per_sample
        msg.learning = bool(self.learning())
        msg.senders = sorted(rows)
        msg.rows_received = [int(rows[host]) for host in msg.senders]
        self._sent_at = self.clock()
        self.sent += 1
        return msg
