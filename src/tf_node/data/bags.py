"""Bags as data sets: rosbag recordings read through the node's own transfer functions.

``offline.dataset``, ``offline.test_dataset`` and ``evaluation.dataset`` may name a ``.bag``, a folder of bags
or a list of bags. :func:`load_bags` turns them into the arrays an ``.npz`` data set holds (``input_0``..,
``target``), by the rules of the online node, so that a recording trains the network the way the robot
would have online:

* the node's TF files are loaded by a :class:`~tf_node.transfer.loader.TransferManager`, as
  :meth:`tf_node.system.System.start` loads them, through an adapter that only records the subscriptions:
  the topics the TFs read, resolved in each actor's namespace by the node's own name resolution
  (``bags.remap`` maps a recording's other names onto them);
* the messages of those topics are read in the order they were recorded (record time, across every bag),
  deserialized into the classes the TFs declare, and handed to the same callbacks a subscriber would call:
  ``@latest`` bindings keep their latest message, world states go through ``to_input``, supervising signals
  through ``to_target``, with the same shape and finiteness checks as online;
* a state pairs with its target in the core's :class:`~tf_node.core.pairing.Pairer` with the record time as
  its clock: by header stamp, else by arrival within ``actors.pairing_window_s``; a supervisor on the
  world-state topic reads the same message;
* a sample a TF rejects (it raises, returns the wrong shape or NaN) is dropped and counted by reason; a
  recording without one usable sample is an error before training starts;
* a bag that does not open, or whose data cannot be read past some point (damaged inside its data, its index
  intact), is a :class:`BagDamaged` naming the bag and where reading stopped (the message, its record time,
  its byte), from either reader; one of a folder's bags is left out instead, named and counted in the report.

With an RL rule (``algorithm.name`` td3, ddpg, sac) the same reading gives transitions (``obs_i``, ``action``,
``reward``, ``next_obs_i``, ``terminal``), by the rules of :class:`~tf_node.core.rl_actor.RlActor`:

* the ``@recorded_action`` TF turns the recorded command (the node's own ``cmd_vel``, a teleoperator's) into
  the action in the declared bounds, scaled to [-1, 1] as the replay stores it. A stamped command answers
  the state of its stamp (tf_node's action TFs copy the state's header); an unstamped one (a Twist) is the
  action of a step if it is the latest recorded before the next state, no older than
  ``actors.pairing_window_s`` (a world holds its last command). rosbag writes each topic from its own
  connection, so a state and the command answering it can be recorded in either order a moment apart:
  commands up to ``bags.reorder_s`` before a state count as its own. At fast-lockstep rates (a few ms per
  step) that cannot tell them apart: record such runs in real time, or stamp the commands;
* the ``@reward`` and ``@episode_end`` TFs (and ``episodes.max_steps``) read each state as online;
* episodes start where a recording of the node's ``~episode_starts`` says (the ``@episode_reset`` TF runs
  again there, with the actor's own ``episode.rng`` stream, the recorded evaluation flag and held-out index
  and as many calls as it took online: the goals online are drawn again), or, in a recording without them,
  at the first state and after each end. The reset TF's ``world.call`` reaches no world here: it answers
  with the service's default response, ``success`` set. States stamped up to a reset are from before it;
  evaluation episodes give no transitions, as online.

The result is cached (``bags.cache``, one folder of ``.npy`` files per entry) under a key of the bags (path,
size, modification time), the contents of the TF files and of the modules they import of their own, and
everything else the conversion depends on, so a second run starts at once and an edited TF
file or changed ``transfer.params`` converts again. Two readers: ``rosbags`` (pure Python, from PyPI) and
Debian's ``rosbag`` Python API; ``bags.reader: auto`` takes rosbags, measured faster
(``python -m tf_node.data.bench``, ``results/rosbag/read.json``). Either way tf_node deserializes the raw
bytes itself into the TFs' declared classes: rosbag's own messages are classes generated from the bag's
definitions, which a TF's ``isinstance`` check (and ``ActorFunctions``' type check) would reject.

Nothing here needs a ROS master.
"""
from __future__ import annotations

import collections
import dataclasses
import gc
import hashlib
import heapq
import itertools
import json
import operator
import os
import re
import shutil
import struct
import tempfile
import time
from typing import Any, Callable, Deque, Dict, Iterator, List, Optional, Sequence, Tuple, Union

import numpy as np
import torch

from tf_node.core.actor import RejectCounter, SampleRejected, stamp_of
from tf_node.core.episodes import from_bounds, to_bounds
from tf_node.core.pairing import Pairer
from tf_node.core.world_clock import WorldClock
from tf_node.testing.fakes import resolve_name
from tf_node.transfer.errors import FlawedRecord
from tf_node.transfer.loader import TransferManager

CACHE_FORMAT = 4  # 3: states recorded late are placed at their stamps (real-time worlds); 4: real time judged
#                  by the quickest states of each half of the window (core/world_clock.py)
"""Bumped when the conversion's rules or the cache's layout change: old entries are then never read."""
READERS = ("auto", "rosbags", "rosbag")
STAMP_SLACK_S = 1e-6
"""A recorded episode start's stamp may have gone through ``rospy.Time.from_sec``, which truncates to the
nanosecond below (6.3 s -> 6.299999998 s): the state it names is still the one at the reset."""
PROGRESS_EVERY = 2048
"""Messages between two progress-bar updates (an update per message would cost more than a TF call)."""

DatasetSpec = Union[str, Sequence[str]]


class DatasetError(ValueError):
    """A data set that cannot be trained on; the message names the file, topic or function at fault."""


class BagDamaged(DatasetError):
    """A bag that cannot be opened, or whose data cannot be read past some point (a bag damaged inside its
    data can have an intact index, so opening it succeeds): names the bag and where reading stopped. A bag
    named by itself stops the conversion with it; one of a folder's bags is skipped, counted and logged."""

    def __init__(self, path: str, where: str, error: BaseException):
        self.path = path
        self.where = where
        """``opening``, or the message and the byte where reading stopped."""
        self.error = error
        detail = f"{type(error).__name__}: {error}" if str(error) else type(error).__name__
        text = (f"{path}: not a readable bag: {error}" if where == "opening"
                else f"{path}: damaged bag, reading stopped at {where}: {detail}")
        super().__init__(text)


# -- which files -------------------------------------------------------------------------------------------
def is_bag_spec(spec: DatasetSpec, resolve: Callable[[str], str] = os.path.abspath) -> bool:
    """Whether a data-set value names bags (a list, a folder, a ``.bag``) rather than one ``.npz``."""
    if isinstance(spec, (list, tuple)):
        return True
    return spec.endswith(".bag") or os.path.isdir(resolve(spec))


def expand(spec: DatasetSpec, resolve: Callable[[str], str] = os.path.abspath, key: str = "dataset") -> List[str]:
    """The bag files a data-set value names, in order (a folder: its ``*.bag`` files sorted by name)."""
    return expand_sources(spec, resolve, key)[0]


def expand_sources(spec: DatasetSpec, resolve: Callable[[str], str] = os.path.abspath,
                   key: str = "dataset") -> Tuple[List[str], List[str]]:
    """:func:`expand`'s bags, and those of them found in a folder: a damaged one of those is skipped (counted,
    logged), while a bag named by itself is an error."""
    items = [spec] if isinstance(spec, str) else list(spec)
    if not items:
        raise DatasetError(f"{key}: an empty list of bags")
    paths: List[str] = []
    in_folders: List[str] = []
    named: set = set()
    for item in items:
        path = resolve(item)
        if os.path.isdir(path):
            found = sorted(os.path.join(path, name) for name in os.listdir(path) if name.endswith(".bag"))
            if not found:
                raise DatasetError(f"{key}: folder {path} holds no .bag file")
            paths += found
            in_folders += found
        elif not path.endswith(".bag"):
            raise DatasetError(f"{key}: {path} is not a .bag file (a list or folder names bags only)")
        elif not os.path.isfile(path):
            raise DatasetError(f"{key}: bag not found: {path}")
        else:
            paths.append(path)
            named.add(path)
    return paths, [path for path in in_folders if path not in named]


# -- readers -----------------------------------------------------------------------------------------------
Connection = Tuple[str, str, str, int]
"""(topic, message type as ``pkg/Name``, md5 sum, message count) of one connection in a bag."""


def _place(index: int, total: int, stamp_ns: Optional[int], byte: str) -> str:
    """Where reading stopped: the message (1-based, of those on the TFs' topics), its record time, its byte."""
    text = f"message {index + 1:,} of {total:,} on the transfer functions' topics"
    if stamp_ns is not None:
        text += f" (record time {stamp_ns * 1e-9:.3f} s"
        text += f", {byte})" if byte else ")"
    return text


class RosbagsReader:
    """A bag through ``rosbags.rosbag1`` (pure Python): raw message bytes in record order."""

    name = "rosbags"

    def __init__(self, path: str):
        from pathlib import Path

        from rosbags.rosbag1 import Reader
        self.path = path
        self._reader = Reader(Path(path))
        try:
            self._reader.open()
        except Exception as error:  # rosbags' ReaderError and whatever a truncated file raises
            raise BagDamaged(path, "opening", error) from error

    def connections(self) -> List[Connection]:
        # rosbags names ROS 1 types the ROS 2 way (nav_msgs/msg/Odometry)
        return [(c.topic, c.msgtype.replace("/msg/", "/"), c.digest, c.msgcount) for c in self._reader.connections]

    def messages(self, topics: Sequence[str]) -> Iterator[Tuple[float, str, bytes]]:
        wanted = [c for c in self._reader.connections if c.topic in set(topics)]
        count = 0
        # The try around the loop: an error the consumer raises never reaches a generator (only GeneratorExit at
        # a close, which is no Exception), so what is caught here is the reader's.
        try:
            for connection, stamp_ns, raw in self._reader.messages(connections=wanted):
                yield stamp_ns * 1e-9, connection.topic, raw
                count += 1
        except Exception as error:  # ReaderError, a short read, the record's time not the index's (an assert)
            raise BagDamaged(self.path, self._where(wanted, count), error) from error

    def _where(self, wanted: Sequence[Any], index: int) -> str:
        total = sum(len(self._reader.indexes.get(c.id, ())) for c in wanted)
        try:
            from rosbags.rosbag1.reader import decompressors
            entry = next(itertools.islice(heapq.merge(*[self._reader.indexes[c.id] for c in wanted]), index, None))
            chunk = self._reader.chunks[entry.chunk_pos]
            if chunk.decompressor is decompressors["none"]:
                byte = f"record at byte {chunk.datapos + entry.offset:,}"
            else:
                byte = f"compressed chunk at byte {chunk.datapos:,}, record at {entry.offset:,} in it"
            return _place(index, total, entry.time, byte)
        except Exception:  # noqa: BLE001 - the index entry is a detail: the message number stands without it
            return _place(index, total, None, "")

    def close(self) -> None:
        self._reader.close()


class RosbagReader:
    """A bag through Debian's ``rosbag`` Python API, raw mode (tf_node deserializes)."""

    name = "rosbag"

    def __init__(self, path: str):
        import rosbag
        self.path = path
        try:
            self._bag = rosbag.Bag(path)
        except Exception as error:  # ROSBagException, ROSBagUnindexedException, OSError
            raise BagDamaged(path, "opening", error) from error

    def connections(self) -> List[Connection]:
        topics = self._bag.get_type_and_topic_info().topics
        # The public API gives types and counts; the md5 sums are on the bag's connection records.
        md5 = {c.topic: c.md5sum for c in self._bag._connections.values()}
        return [(topic, info.msg_type, md5.get(topic, "*"), info.message_count) for topic, info in topics.items()]

    def messages(self, topics: Sequence[str]) -> Iterator[Tuple[float, str, bytes]]:
        count = 0
        try:
            for topic, raw, stamp in self._bag.read_messages(topics=list(topics), raw=True):
                yield stamp.to_sec(), topic, raw[1]
                count += 1
        except Exception as error:  # ROSBagFormatException, a short read, a chunk that does not decompress
            raise BagDamaged(self.path, self._where(topics, count), error) from error

    def _where(self, topics: Sequence[str], index: int) -> str:
        # rosbag's own order of reading (Bag._get_entries), so the index-th entry is the record that failed
        try:
            connections = list(self._bag._get_connections(list(topics)))
            total = sum(len(index_) for index_ in self._bag._get_indexes(connections))
        except Exception:  # noqa: BLE001
            return f"message {index + 1:,} on the transfer functions' topics"
        try:
            entry = next(itertools.islice(self._bag._get_entries(connections), index, None))
            header = self._bag._chunk_headers[entry.chunk_pos]
            if header.compression == "none":
                byte = f"record at byte {header.data_pos + entry.offset:,}"
            else:
                byte = f"compressed chunk at byte {header.data_pos:,}, record at {entry.offset:,} in it"
            return _place(index, total, entry.time.to_nsec(), byte)
        except Exception:  # noqa: BLE001 - the index entry is a detail: the message number stands without it
            return _place(index, total, None, "")

    def close(self) -> None:
        self._bag.close()


def reader_class(name: str) -> type:
    """The reader ``bags.reader`` names; ``auto``: rosbags where it is installed, else Debian's rosbag."""
    if name not in READERS:
        raise DatasetError(f"bags.reader: one of {', '.join(READERS)}, got {name!r}")
    if name == "auto":
        try:
            import rosbags.rosbag1  # noqa: F401
            return RosbagsReader
        except ImportError:
            return RosbagReader
    return RosbagsReader if name == "rosbags" else RosbagReader


# -- the conversion ------------------------------------------------------------------------------------------
@dataclasses.dataclass
class Conversion:
    """What turns a recording into samples: the node's TFs and the config keys they depend on."""

    transfer_files: List[str]
    namespaces: List[str]
    input_shapes: List[List[int]]
    output_shape: List[int]
    params: Dict[str, Any] = dataclasses.field(default_factory=dict)
    pairing_slop_s: float = 0.0
    pairing_window_s: float = 1.0
    remap: Dict[str, str] = dataclasses.field(default_factory=dict)
    """Bag topic -> the topic the node's TFs read."""
    reinforcement: bool = False
    """An RL rule: transitions through the reward, episode and recorded-action TFs."""
    action_low: List[float] = dataclasses.field(default_factory=list)
    action_high: List[float] = dataclasses.field(default_factory=list)
    max_steps: int = 0
    """``episodes.max_steps``: the time limit, as online."""
    seed: int = 0
    """The experiment's seed: each actor's ``episode.rng`` stream (:func:`tf_node.core.episodes.episode_rng`)."""
    episode_starts: str = ""
    """``bags.episode_starts``."""
    reorder_s: float = 0.01
    """``bags.reorder_s``."""

    @classmethod
    def of(cls, config: Any, transfer_files: Sequence[str]) -> "Conversion":
        """From a :class:`tf_node.config.NodeConfig` and its resolved TF files."""
        from tf_node.config import action_bounds
        rl = config.algorithm.name != "supervised"
        low, high = action_bounds(config) if rl else ([], [])
        return cls(list(transfer_files), list(config.actors.namespaces), [list(s) for s in config.model.input_shapes],
                   list(config.model.output_shape), dict(config.transfer.params), config.actors.pairing_slop_s,
                   config.actors.pairing_window_s, dict(config.bags.remap), rl, [float(v) for v in low],
                   [float(v) for v in high], int(config.episodes.max_steps), int(config.seed),
                   config.bags.episode_starts, float(config.bags.reorder_s))

    def fields(self) -> List[Tuple[str, Tuple[int, ...]]]:
        """The arrays a conversion gives, in order: ``input_i``, ``target``, or an RL rule's transitions."""
        if self.reinforcement:
            from tf_node.algorithms.td3 import transition_fields
            return transition_fields(self.input_shapes, len(self.action_low))
        return ([(f"input_{i}", tuple(s)) for i, s in enumerate(self.input_shapes)]
                + [("target", tuple(self.output_shape))])


@dataclasses.dataclass
class BagReport:
    """What a conversion did (logged; kept in the cache entry)."""

    bags: List[str]
    reader: str
    messages: int = 0
    """Messages of the TFs' topics handed to the TFs."""
    samples: int = 0
    rejected: Dict[str, int] = dataclasses.field(default_factory=dict)
    """Dropped samples by reason (``transfer_function_error``, ``wrong_shape``, ``not_finite``, ...)."""
    skipped: int = 0
    """Messages a TF returned None for (skipped on purpose, as online)."""
    unpaired: int = 0
    """World states whose supervising signal never came (or targets without their state)."""
    seconds: float = 0.0
    cached: bool = False
    key: str = ""
    errors: List[str] = dataclasses.field(default_factory=list)
    """The first run-time errors of the TFs, with file and line."""
    episodes: int = 0
    """RL: episodes started (training and evaluation)."""
    actions_clipped: int = 0
    """RL: recorded commands outside the declared action bounds, clipped into them."""
    damaged: Dict[str, str] = dataclasses.field(default_factory=dict)
    """Damaged bags of a folder, left out: path -> where reading stopped and the reader's error."""

    def summary(self) -> str:
        source = f"{len(self.bags)} bag{'s' if len(self.bags) != 1 else ''} ({os.path.basename(self.bags[0])}" + \
                 (", ...)" if len(self.bags) > 1 else ")")
        text = f"{self.samples} samples from {self.messages} messages of {source}"
        if self.cached:
            text += f", from the cache ({self.seconds:.2f} s)"
        else:
            rate = self.messages / self.seconds if self.seconds > 0 else float("inf")
            text += f" in {self.seconds:.2f} s ({rate:,.0f} messages/s, {self.reader})"
        if self.rejected:
            text += "; dropped " + ", ".join(f"{reason}: {count}" for reason, count in sorted(self.rejected.items()))
        if self.skipped:
            text += f"; {self.skipped} skipped by a TF"
        if self.unpaired:
            text += f"; {self.unpaired} unpaired"
        if self.episodes:
            text += f"; {self.episodes} episodes"
        if self.actions_clipped:
            text += f"; {self.actions_clipped} recorded actions clipped into the bounds"
        if self.damaged:
            count = len(self.damaged)
            text += (f"; {count} damaged bag{'s' if count != 1 else ''} skipped: "
                     + "; ".join(self.damaged.values()))
        return text


class _NoPublisher:
    """Action TFs are wired, but nothing acts on a recording: their messages go nowhere."""

    def publish(self, msg: Any) -> None:
        pass


class _RecordingAdapter:
    """The TransferManager's adapter while reading bags: records subscriptions, resolves names as the node."""

    def __init__(self, resolve: Callable[[str, str], str]):
        self._resolve = resolve
        self.subscriptions: Dict[int, Tuple[str, type, Callable[[Any], None]]] = {}
        self.calls: Dict[str, int] = {}

    def resolve(self, topic: str, namespace: str) -> str:
        return self._resolve(topic, namespace)

    def subscribe(self, topic: str, msg_type: type, callback: Callable[[Any], None]) -> int:
        handle = len(self.subscriptions) + 1
        self.subscriptions[handle] = (topic, msg_type, callback)
        return handle

    def unsubscribe(self, handle: int) -> None:
        self.subscriptions.pop(handle, None)

    def advertise(self, topic: str, msg_type: type) -> _NoPublisher:
        return _NoPublisher()

    def call_service(self, name: str, srv_type: type, args: tuple, fields: dict, timeout: float) -> Any:
        """No world behind a recording: a reset TF run again over it gets the service's default response, with
        ``success`` set where the response has one (what the reset did is in the recorded states)."""
        self.calls[name] = self.calls.get(name, 0) + 1
        response = srv_type._response_class()
        if hasattr(response, "success"):
            response.success = True
        return response


class _Collector:
    """One actor's saving half of a control step, as :class:`~tf_node.core.actor.Actor` does it (input,
    target, pairing), without the forward pass and the actions: a recording has its actions already."""

    def __init__(self, index: int, manager: TransferManager, pairer: Pairer, rejects: RejectCounter):
        self.index = index
        self.manager = manager
        self.pairer = pairer
        self.rejects = rejects
        self.rows: List[tuple] = []
        self.states = 0
        self.targets = 0
        self.paired = 0
        self.skipped = 0

    def on_world_state(self, msg: Any) -> None:
        functions = self.manager.functions(self.index)
        try:
            inputs = functions.to_input(msg)
            if inputs is None:
                self.skipped += 1
                return
            if functions.same_topic_supervisor:
                target = functions.to_target(msg)
                if target is None:
                    self.skipped += 1
                else:
                    self.rows.append((*inputs, target))
                return
        except SampleRejected as error:
            self.rejects.add(error.reason)
            return
        self.states += 1
        pair = self.pairer.add_state(stamp_of(msg), tuple(inputs))
        if pair is not None:
            self.paired += 1
            self.rows.append((*pair[0], pair[1]))

    def on_supervisor(self, msg: Any) -> None:
        try:
            target = self.manager.functions(self.index).to_target(msg)
        except SampleRejected as error:
            self.rejects.add(error.reason)
            return
        if target is None:
            self.skipped += 1
            return
        self.targets += 1
        pair = self.pairer.add_target(stamp_of(msg), target)
        if pair is not None:
            self.paired += 1
            self.rows.append((*pair[0], pair[1]))


class _RlCollector:
    """One actor's RL step over a recording, as :class:`~tf_node.core.rl_actor.RlActor` takes it, with the
    recorded command instead of the policy's action: a transition per pair of consecutive states."""

    PENDING = 64
    """States kept while waiting for a recorded episode start (more are counted as skipped)."""
    TIMELINE = 50
    """Stamped states over which a real-time world's recording delay is judged (5 s at 10 Hz)."""

    def __init__(self, index: int, manager: TransferManager, rejects: RejectCounter, conversion: Conversion,
                 clock: "_BagClock"):
        from tf_node.core.episodes import Episode, episode_rng
        self.index = index
        self.manager = manager
        self.rejects = rejects
        self.clock = clock
        self.window = conversion.pairing_window_s
        self.reorder = conversion.reorder_s
        self.max_steps = conversion.max_steps
        self.low = torch.tensor(conversion.action_low, dtype=torch.float32)
        self.high = torch.tensor(conversion.action_high, dtype=torch.float32)
        self.episode = Episode(index, episode_rng(conversion.seed, index))
        manager.episodes[index] = self.episode
        self.starts_recorded = False
        """Episodes start at the recording's tf_node/EpisodeStart messages (else: first state, after each end)."""
        self.rows: List[tuple] = []
        self.skipped = 0
        self.unpaired = 0
        self.actions_clipped = 0
        self.episodes = 0
        self._running = False
        self._last_stamp: Optional[float] = None
        self._previous: Optional[Tuple[Tuple[torch.Tensor, ...], float]] = None
        self._unstamped: Deque[Tuple[torch.Tensor, torch.Tensor, float]] = collections.deque(maxlen=self.PENDING)
        """The latest recorded unstamped commands: (in [-1, 1], in the bounds, record time)."""
        self._pending: List[Any] = []
        """States recorded while no episode runs, kept for a start message recorded after them."""
        self._stamped: Dict[float, Tuple[torch.Tensor, torch.Tensor, float]] = {}
        """Recorded stamped commands by the stamp of the state they answer."""
        self._commands_stamped = False
        """Commands of a type with a header: a state waits for the command of the state before it (set once
        the TFs are loaded, :meth:`wired`)."""
        self._held: List[Tuple[Any, float]] = []
        """States of a running episode waiting for the stamped command of the state before them (recorded
        after them), with their record times: the TFs see them in order once it comes, or the window passes."""
        self._world_clock = WorldClock(self.TIMELINE)
        """A real-time world's stamps on the record clock: how late each state was recorded (:meth:`_state_time`)."""

    def wired(self) -> None:
        recorded = self.manager.functions(self.index).recorded_action
        self._commands_stamped = recorded is not None and "header" in getattr(recorded.current.msg_type,
                                                                              "__slots__", ())

    def on_recorded_action(self, msg: Any) -> None:
        try:
            action = self.manager.functions(self.index).to_recorded_action(msg)
        except SampleRejected as error:
            self.rejects.add(error.reason)
            return
        if action is None:
            self.skipped += 1
            return
        unit = from_bounds(action, self.low, self.high)
        clipped = unit.clamp(-1.0, 1.0)
        if not torch.allclose(clipped, unit, atol=1e-6, rtol=0.0):
            self.actions_clipped += 1
        entry = (clipped, to_bounds(clipped, self.low, self.high), self.clock.now)
        stamp = stamp_of(msg)
        if stamp:
            # A stamped command carries the stamp of the state it answers (tf_node's action TFs copy the
            # state's header): paired by it, whatever order the recorder wrote the two topics in.
            self._stamped[stamp] = entry
            if len(self._stamped) > self.PENDING:
                self._stamped.pop(next(iter(self._stamped)))
        else:
            self._unstamped.append(entry)
        self._flush()

    def on_episode_start(self, msg: Any) -> None:
        """A recorded ``~episode_starts`` message of this actor."""
        self._flush(force=True)  # the last episode's states first
        stamp = msg.header.stamp.to_sec() if not msg.header.stamp.is_zero() else None
        # A recording that began after the node's first episodes: their resets drew from episode.rng too
        # (run again here as training episodes, which is what they were unless an evaluation came first).
        missed = int(msg.number) - 1 - self.episode.number
        self._start(bool(msg.evaluation), int(msg.eval_index), max(1, int(msg.attempts)) + max(0, missed), stamp,
                    missed=max(0, missed))
        # rosbag records each topic on its own connection: a state of the new episode can be recorded before
        # the start message that precedes it. Those waited here; the ones stamped after the reset are its.
        pending, self._pending = self._pending, []
        for state in pending:
            if stamp is None or (stamp_of(state) or 0.0) > stamp + STAMP_SLACK_S:
                self.on_world_state(state)
            else:
                self.skipped += 1

    def on_world_state(self, msg: Any) -> None:
        if self._commands_stamped and (self._running or self._held):
            self._held.append((msg, self.clock.now))
            self._flush()
        else:
            self._process(msg, self.clock.now)

    def _flush(self, force: bool = False) -> None:
        while self._held:
            msg, recorded = self._held[0]
            previous = self._previous
            if not (force or previous is None or not self._running or previous[1] in self._stamped
                    or self.clock.now - recorded > self.window):
                return
            self._held.pop(0)
            self._process(msg, recorded)

    def finish(self) -> None:
        """The end of the recording: the states still waiting for a command are taken without one."""
        self._flush(force=True)

    def _state_time(self, recorded: float, stamp: Optional[float]) -> float:
        """When a state was published, as near as the recording tells: its record time, or, from a real-time
        world, its stamp plus the smallest recording delay of the latest states. On a busy machine the recorder
        can take a state tens of ms late, after the node's answer to it; judged by its record time, that answer
        would look like the command in effect before it (the rule of ``bags.reorder_s``). A lockstep world's
        stamps do not follow the record clock: its record times are used as they are."""
        published = self._world_clock.published(stamp) if stamp is not None else None
        return recorded if published is None else min(recorded, published)

    def _process(self, msg: Any, recorded: float) -> None:
        """One state, recorded at ``recorded``: as :meth:`RlActor.on_world_state` takes it."""
        stamp = stamp_of(msg)
        self._world_clock.observe(recorded, stamp)
        if stamp is not None and self._last_stamp is not None and stamp <= self._last_stamp + STAMP_SLACK_S:
            self.skipped += 1  # taken before the reset took effect
            return
        if not self._running:
            if self.starts_recorded:
                self._pending.append(msg)  # between an end and the next recorded start (or recorded late)
                if len(self._pending) > self.PENDING:
                    self._pending.pop(0)
                    self.skipped += 1
            else:
                self._start(False, -1, 1, stamp)  # as online: the state at a reset is from before it
            return
        functions = self.manager.functions(self.index)
        try:
            observation = functions.to_input(msg)
        except SampleRejected as error:
            self.rejects.add(error.reason)
            self._previous = None  # no transition spans the dropped state
            return
        if observation is None:
            self.skipped += 1
            return
        if self._previous is not None and self._complete(functions, msg, observation, stamp, recorded):
            return
        self._previous = (observation, stamp)
        self.episode.step += 1

    def _complete(self, functions: Any, msg: Any, observation: Tuple[torch.Tensor, ...],
                  stamp: Optional[float], recorded: float) -> bool:
        """The transition of the previous state; True if this state ends the episode."""
        from tf_node.core.episodes import time_limit
        previous, previous_stamp = self._previous
        end = None
        try:
            end = functions.episode_end(msg)
        except SampleRejected as error:
            self.rejects.add(error.reason)
        if end is None and self.max_steps and self.episode.step >= self.max_steps:
            end = time_limit()
        action = self._stamped.pop(previous_stamp, None) if previous_stamp else None
        if action is None:
            # The command in effect: the latest recorded before this state, if recent. rosbag records each
            # topic from its own connection, so the answer to this very state can be recorded a moment before
            # it: commands within ``bags.reorder_s`` before it are its own, not the previous state's. A state
            # recorded late is placed back where its stamp says (:meth:`_state_time`).
            published = self._state_time(recorded, stamp)
            before = published - self.reorder
            action = next((entry for entry in reversed(self._unstamped)
                           if entry[2] <= before and published - entry[2] <= self.window), None)
        # The reward TF runs on every state, as online, known action or not: a TF may keep state between
        # calls (the Husky's progress reward keeps the last distance).
        try:
            reward = functions.to_reward(msg, action[1] if action is not None
                                         else to_bounds(torch.zeros_like(self.low), self.low, self.high))
        except SampleRejected as error:
            self.rejects.add(error.reason)
            reward = None
        if reward is not None:
            self.episode.episode_return += reward
        if action is None:
            self.unpaired += 1  # no command in effect: this step's action is unknown
        elif reward is not None:
            if not self.episode.evaluation:
                terminal = 1.0 if end is not None and end.terminal else 0.0
                self.rows.append((*previous, action[0], torch.tensor([reward]), *observation,
                                  torch.tensor([terminal])))
        if end is None:
            return False
        self._running = False
        self._previous = None
        if not self.starts_recorded:
            self._start(False, -1, 1, stamp)
        return True

    def _start(self, evaluation: bool, eval_index: int, attempts: int, stamp: Optional[float],
               missed: int = 0) -> None:
        episode = self.episode
        episode.evaluation, episode.eval_index = evaluation, eval_index if evaluation else -1
        episode.step, episode.episode_return = 0, 0.0
        functions = self.manager.functions(self.index)
        self._previous = None
        self._last_stamp = stamp
        episode.number += missed
        for attempt in range(attempts):
            if attempt == missed:  # the missed episodes' resets were training ones
                episode.evaluation, episode.eval_index = evaluation, eval_index if evaluation else -1
            elif attempt < missed:
                episode.evaluation, episode.eval_index = False, -1
            episode.data.clear()
            try:
                functions.reset()
            except SampleRejected as error:
                self.rejects.add(error.reason)
                self._running = False
                return
        episode.number += 1
        self.episodes += 1
        self._running = True


class _BagClock:
    """The record time of the message being converted: the Pairer's clock for arrival windows."""

    def __init__(self):
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def _is_hook(callback: Callable, name: str) -> bool:
    """Whether ``callback`` is a collector's bound method ``name`` (not a ``@latest`` cache setter)."""
    return isinstance(getattr(callback, "__self__", None), (_Collector, _RlCollector)) and \
        getattr(callback, "__name__", "") == name


class _Wiring:
    """The node's TFs loaded for a conversion: the topics they read and the callbacks to feed."""

    def __init__(self, conversion: Conversion, resolve: Callable[[str, str], str]):
        self.conversion = conversion
        self.adapter = _RecordingAdapter(resolve)
        self.runtime_errors: List[FlawedRecord] = []
        self.manager = TransferManager(conversion.transfer_files, self.adapter, conversion.namespaces,
                                       conversion.input_shapes, conversion.output_shape, conversion.params,
                                       self._report)
        self.clock = _BagClock()
        self.rejects = RejectCounter()
        if conversion.reinforcement:
            self.manager.reinforcement = self.manager.recorded_actions = True
            self.collectors: List[Any] = [_RlCollector(i, self.manager, self.rejects, conversion, self.clock)
                                          for i, _ in enumerate(conversion.namespaces)]
        else:
            self.collectors = [_Collector(i, self.manager, Pairer(conversion.pairing_slop_s,
                                                                  conversion.pairing_window_s, clock=self.clock),
                                          self.rejects)
                               for i, _ in enumerate(conversion.namespaces)]
        problems = self.manager.start(self.collectors)
        self.runtime_errors.clear()  # load problems are raised below, not kept as run-time errors
        if problems:
            raise DatasetError("transfer functions: " + "; ".join(str(record) for record in problems))
        files = ", ".join(map(os.path.basename, conversion.transfer_files))
        if conversion.reinforcement and self.manager.functions(0).recorded_action is None:
            raise DatasetError(f"transfer functions ({files}): an RL rule learns from a recording through a "
                               "@recorded_action function (the recorded command -> the action in the declared "
                               "bounds); there is none")
        for collector in self.collectors:
            if hasattr(collector, "wired"):
                collector.wired()
        if not conversion.reinforcement and self.manager.functions(0).supervisor is None:
            raise DatasetError(f"transfer functions ({', '.join(map(os.path.basename, conversion.transfer_files))}): "
                               "no @supervisor function, so a recording gives no learning targets")
        to_bag = {node: bag for bag, node in conversion.remap.items()}
        self.handlers: Dict[str, List[Tuple[type, Callable[[Any], None]]]] = {}
        self.world_state_topics: List[str] = []
        for topic, msg_type, callback in self.adapter.subscriptions.values():
            bag_topic = to_bag.get(topic, topic)
            self.handlers.setdefault(bag_topic, []).append((msg_type, callback))
            if _is_hook(callback, "on_world_state"):
                self.world_state_topics.append(bag_topic)

    def _report(self, record: FlawedRecord) -> None:
        if len(self.runtime_errors) < 5:
            self.runtime_errors.append(record)

    def add_episode_starts(self, topic: str) -> None:
        """Start the RL episodes at the recording's tf_node/EpisodeStart messages on ``topic``."""
        from tf_node.msg import EpisodeStart

        def dispatch(msg: Any) -> None:
            if msg.actor < len(self.collectors):
                self.collectors[msg.actor].on_episode_start(msg)
            else:
                self.rejects.add("unknown_actor")
        self.handlers[topic] = [(EpisodeStart, dispatch)]
        for collector in self.collectors:
            collector.starts_recorded = True

    def topics(self) -> List[Tuple[str, str]]:
        """(bag topic, message type) of every subscription: part of the cache key."""
        return sorted({(topic, msg_type._type) for topic, entries in self.handlers.items()
                       for msg_type, _ in entries})


def _check_connections(reader: Any, wiring: _Wiring) -> Dict[str, int]:
    """Message counts of the TFs' topics in one bag; a topic of another type is an error naming both."""
    counts: Dict[str, int] = {}
    for topic, datatype, md5, count in reader.connections():
        for msg_type, _ in wiring.handlers.get(topic, []):
            if datatype != msg_type._type or (md5 not in ("*", msg_type._md5sum)):
                raise DatasetError(f"{reader.path}: topic {topic} holds {datatype} (md5 {md5}); the transfer "
                                   f"functions read it as {msg_type._type} (md5 {msg_type._md5sum})")
        if topic in wiring.handlers:
            counts[topic] = counts.get(topic, 0) + count
    return counts


def read_bags(paths: Sequence[str], conversion: Conversion, reader: str = "auto",
              resolve: Callable[[str, str], str] = resolve_name, progress: bool = False,
              wiring: Optional[_Wiring] = None, keep_gc: bool = False,
              skippable: Sequence[str] = ()) -> Tuple[Dict[str, np.ndarray], BagReport]:
    """Convert the bags at ``paths`` through the TFs: the arrays of an ``.npz`` data set and a report
    (``keep_gc``: leave the garbage collector on, for the benchmark's comparison).

    A damaged bag (it does not open, or its data cannot be read past some point) is a :class:`BagDamaged`
    naming it and where; one of ``skippable`` (a folder's bags) is left out instead, and the conversion starts
    again without it (its messages up to the damage have been through the TFs, which may keep state), counted
    and named in the report (:attr:`BagReport.damaged`)."""
    cls = reader_class(reader)
    started = time.perf_counter()
    remaining = list(paths)
    damaged: Dict[str, str] = {}
    while True:
        try:
            arrays, report = _read(remaining, conversion, cls, resolve, progress, wiring, keep_gc, damaged)
            break
        except BagDamaged as error:
            if error.path not in skippable:
                raise
            damaged[error.path] = str(error)
            remaining = [path for path in remaining if path != error.path]
            if not remaining:
                raise DatasetError(f"every bag is damaged, none to read: {'; '.join(damaged.values())}") from error
            wiring = None  # fresh TFs for the rest: the damaged bag's first messages went through these
    report.seconds = time.perf_counter() - started
    return arrays, report


def _read(paths: Sequence[str], conversion: Conversion, cls: type, resolve: Callable[[str, str], str],
          progress: bool, wiring: Optional[_Wiring], keep_gc: bool,
          damaged: Dict[str, str]) -> Tuple[Dict[str, np.ndarray], BagReport]:
    wiring = wiring or _Wiring(conversion, resolve)
    started = time.perf_counter()
    report = BagReport(list(paths), cls.name, damaged=dict(damaged))
    readers: List[Any] = []
    try:
        for path in paths:
            readers.append(cls(path))
        if conversion.reinforcement:
            _find_episode_starts(readers, wiring, conversion.episode_starts)
        counts: Dict[str, int] = {}
        for bag in readers:
            for topic, count in _check_connections(bag, wiring).items():
                counts[topic] = counts.get(topic, 0) + count
        if not any(counts.get(topic) for topic in wiring.world_state_topics):
            found = sorted({c[0] for bag in readers for c in bag.connections()})
            raise DatasetError(f"{', '.join(paths)}: no message on the world-state topic "
                               f"{' or '.join(sorted(set(wiring.world_state_topics)))} (the bags hold "
                               f"{', '.join(found) or 'nothing'}; bags.remap maps other names)")
        topics = sorted(wiring.handlers)
        streams = [bag.messages(topics) for bag in readers]
        merged = streams[0] if len(streams) == 1 else heapq.merge(*streams, key=operator.itemgetter(0))
        bar = None
        if progress:
            from tqdm import tqdm
            bar = tqdm(total=sum(counts.values()), desc="reading bags", unit="msg", mininterval=0.5,
                       dynamic_ncols=True)
        # No cyclic garbage collection while feeding: a conversion allocates a few objects per message and
        # frees them at once (no cycles), while the rows it keeps grow, and each full collection walks them all
        # (15 % of the VDP odometry's time: vdp_odometry_gc_on in results/rosbag/read.json).
        collecting = gc.isenabled() and not keep_gc
        if collecting:
            gc.disable()
        try:
            report.messages = _feed(merged, wiring, bar)
            for collector in wiring.collectors:
                if hasattr(collector, "finish"):
                    collector.finish()
        finally:
            if collecting:
                gc.enable()
            if bar is not None:
                bar.close()
    finally:
        for bag in readers:
            bag.close()
    arrays = _stack(wiring, conversion)
    report.samples = len(next(iter(arrays.values())))
    report.rejected = wiring.rejects.counts()
    report.skipped = sum(c.skipped for c in wiring.collectors)
    if conversion.reinforcement:
        report.unpaired = sum(c.unpaired for c in wiring.collectors)
        report.episodes = sum(c.episodes for c in wiring.collectors)
        report.actions_clipped = sum(c.actions_clipped for c in wiring.collectors)
    else:
        report.unpaired = sum(c.states + c.targets - 2 * c.paired for c in wiring.collectors)
    report.errors = [str(record) for record in wiring.runtime_errors]
    report.seconds = time.perf_counter() - started
    if not report.samples:
        raise DatasetError(f"{', '.join(paths)}: no usable sample: {report.summary()}"
                           + (f"; first error: {report.errors[0]}" if report.errors else ""))
    return arrays, report


def _feed(messages: Iterator[Tuple[float, str, bytes]], wiring: _Wiring, bar: Any) -> int:
    """Deserialize each message into its subscribers' classes and call them, in record order."""
    handlers = wiring.handlers
    clock = wiring.clock
    rejects = wiring.rejects
    count = 0
    for stamp, topic, raw in messages:
        clock.now = stamp
        count += 1
        if bar is not None and count % PROGRESS_EVERY == 0:
            bar.update(PROGRESS_EVERY)
        for msg_type, callback in handlers[topic]:
            msg = msg_type()
            try:
                msg.deserialize(raw)
            except (struct.error, ValueError, UnicodeDecodeError, IndexError) as error:  # genpy's failures
                rejects.add("not_deserializable")
                if len(wiring.runtime_errors) < 5:
                    wiring.runtime_errors.append(FlawedRecord("", "", "conversion",
                                                              f"{topic} at {stamp:.3f} s: {error}"))
                continue
            callback(msg)
    if bar is not None:
        bar.update(count % PROGRESS_EVERY)
    return count


def _find_episode_starts(readers: Sequence[Any], wiring: _Wiring, topic: str) -> None:
    """Wire the recording's tf_node/EpisodeStart topic (``bags.episode_starts``, else the one such topic)."""
    typed = sorted({c[0] for bag in readers for c in bag.connections() if c[1] == "tf_node/EpisodeStart"})
    if topic:
        if topic not in typed:
            raise DatasetError(f"bags.episode_starts: {topic} holds no tf_node/EpisodeStart message in "
                               f"{', '.join(bag.path for bag in readers)} (found: {', '.join(typed) or 'none'})")
        typed = [topic]
    if len(typed) > 1:
        raise DatasetError(f"the bags hold tf_node/EpisodeStart on {', '.join(typed)}: name the node's in "
                           "bags.episode_starts")
    if typed:
        wiring.add_episode_starts(typed[0])


def _stack(wiring: _Wiring, conversion: Conversion) -> Dict[str, np.ndarray]:
    rows = [row for collector in wiring.collectors for row in collector.rows]
    arrays: Dict[str, np.ndarray] = {}
    fields = conversion.fields()
    for column, (name, shape) in enumerate(fields):
        array = np.empty((len(rows),) + shape, dtype=np.float32)
        for i, row in enumerate(rows):
            array[i] = row[column].numpy()
        arrays[name] = array
    return arrays


# -- the cache -----------------------------------------------------------------------------------------------
def default_cache_dir() -> str:
    """``$ROS_HOME/tf_node/bag_cache`` (ROS_HOME defaults to ~/.ros, where ROS keeps its own files)."""
    return os.path.join(os.environ.get("ROS_HOME") or os.path.expanduser("~/.ros"), "tf_node", "bag_cache")


def _file_digest(path: str) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _is_library(path: str) -> bool:
    """Installed code (the standard library, site- and dist-packages, ROS's): not the user's helpers."""
    return ("/site-packages/" in path or "/dist-packages/" in path or path.startswith(_STDLIB)
            or path.startswith("/opt/ros/"))


_STDLIB = os.path.dirname(os.path.realpath(os.__file__)) + os.sep


_IMPORT = re.compile(r"^[ \t]*(?:from[ \t]+(\.*[\w.]*)[ \t]+import[ \t]+(\([^)]*\)|[^#\n]+)|import[ \t]+([^#\n]+))",
                     re.MULTILINE)
"""An import statement (a regular expression: ``ast.parse`` costs ~50 ms a file here, more than a cache hit)."""


def helper_files(sources: Sequence[str]) -> List[str]:
    """The source files of the modules the files ``sources`` import of their own (``from
    tf_node.studies.vdp.oscillator import field``), followed through those modules' imports; installed
    libraries are left out. Read from the import statements (the TFs have run: what they import is loaded)."""
    import sys

    files: set = set()
    todo = [(os.path.realpath(path), "") for path in sources]
    seen = {path for path, _ in todo}
    while todo:
        path, package = todo.pop()
        try:
            with open(path) as stream:
                source = stream.read()
        except OSError:
            continue  # a TF file that cannot be read is reported by the loader
        names = []
        for base, imported, plain in _IMPORT.findall(source):
            if plain:
                names += [part.split()[0] for part in plain.split(",") if part.strip()]
                continue
            level = len(base) - len(base.lstrip("."))
            if level:  # relative: from the importing module's package
                parts = package.split(".") if package else []
                parts = parts[:len(parts) - level + 1]
                base = ".".join(p for p in parts + [base.lstrip(".")] if p)
            names.append(base)
            names += [f"{base}.{alias.split()[0]}" for alias in imported.strip("()").replace("\n", " ").split(",")
                      if alias.strip()]
        for name in names:
            module = sys.modules.get(name)
            file = getattr(module, "__file__", None)
            if not file or not file.endswith(".py"):
                continue
            file = os.path.realpath(file)
            if file in seen or _is_library(file):
                continue
            seen.add(file)
            files.add(file)
            is_package = os.path.basename(file) == "__init__.py"
            todo.append((file, name if is_package else name.rpartition(".")[0]))
    return sorted(files)


def cache_key(paths: Sequence[str], wiring: _Wiring, reader_name: str) -> str:
    """A digest of everything the conversion depends on. Bags by path, size and modification time (hashing
    gigabytes of recording would cost what the cache saves); TF files by content, so an edit converts again."""
    conversion = wiring.conversion
    bags = []
    for path in paths:
        status = os.stat(path)
        bags.append([os.path.abspath(path), status.st_size, status.st_mtime_ns])
    payload = {
        "format": CACHE_FORMAT,
        "bags": bags,
        "transfer": [[os.path.abspath(f), _file_digest(f)] for f in conversion.transfer_files],
        # what the TFs import of their own (a task module, a study's maths): an edit there converts again too
        "helpers": [[f, _file_digest(f)] for f in helper_files(conversion.transfer_files)],
        "params": conversion.params,
        "namespaces": conversion.namespaces,
        "shapes": [conversion.input_shapes, conversion.output_shape],
        "pairing": [conversion.pairing_slop_s, conversion.pairing_window_s],
        "remap": conversion.remap,
        "topics": wiring.topics(),
        "rl": [conversion.reinforcement, conversion.action_low, conversion.action_high, conversion.max_steps,
               conversion.seed, conversion.episode_starts, conversion.reorder_s],
    }
    text = json.dumps(payload, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def _write_cache(path: str, arrays: Dict[str, np.ndarray], report: BagReport) -> None:
    """One folder per key: an ``.npy`` per array (read back memory-mapped: a zip's CRC check would halve the
    speed of a large image entry) and ``meta.json``; written as a temp folder beside it and renamed (atomic)."""
    parent = os.path.dirname(path)
    os.makedirs(parent, exist_ok=True)
    temporary = tempfile.mkdtemp(prefix=".tmp-", dir=parent)
    try:
        for name, array in arrays.items():
            np.save(os.path.join(temporary, f"{name}.npy"), array)
        meta = dict(dataclasses.asdict(report), arrays=sorted(arrays))
        with open(os.path.join(temporary, "meta.json"), "w") as stream:
            json.dump(meta, stream)
        if os.path.isdir(path):
            shutil.rmtree(path)  # a damaged entry (a rename cannot replace a folder that holds files)
        os.replace(temporary, path)
    except BaseException:
        shutil.rmtree(temporary, ignore_errors=True)
        raise


def _read_cache(path: str, paths: Sequence[str]) -> Optional[Tuple[Dict[str, np.ndarray], BagReport]]:
    try:
        with open(os.path.join(path, "meta.json")) as stream:
            meta = json.load(stream)
        # copy-on-write maps: nothing is read until used, and a writer of the array never touches the file
        arrays = {name: np.load(os.path.join(path, f"{name}.npy"), mmap_mode="c") for name in meta.pop("arrays")}
        report = BagReport(**meta)
    except (OSError, ValueError, KeyError, TypeError):
        return None  # a damaged entry: convert again (and overwrite it)
    report.bags = [bag for bag in paths if bag not in report.damaged]
    report.cached = True
    return arrays, report


def load_bags(spec: DatasetSpec, conversion: Conversion, reader: str = "auto", cache: bool = True,
              cache_dir: str = "", resolve: Callable[[str, str], str] = resolve_name,
              resolve_path: Callable[[str], str] = os.path.abspath, progress: bool = False,
              key: str = "dataset") -> Tuple[Dict[str, np.ndarray], BagReport]:
    """The arrays of the bags ``spec`` names (a bag, a folder, a list), from the cache where it has them."""
    paths, skippable = expand_sources(spec, resolve_path, key)
    try:
        wiring = _Wiring(conversion, resolve)
        reader_name = reader_class(reader).name
        if not cache:
            return read_bags(paths, conversion, reader, resolve, progress, wiring, skippable=skippable)
        started = time.perf_counter()
        entry = os.path.join(cache_dir or default_cache_dir(), cache_key(paths, wiring, reader_name))
        if os.path.isdir(entry):
            hit = _read_cache(entry, paths)
            if hit is not None:
                hit[1].seconds = time.perf_counter() - started
                named = [text for bag, text in hit[1].damaged.items() if bag not in skippable]
                if named:  # the same bags, named by themselves now (the key holds paths, not how they were named)
                    raise DatasetError(named[0])
                return hit
        arrays, report = read_bags(paths, conversion, reader, resolve, progress, wiring, skippable=skippable)
        report.key = os.path.basename(entry)
        _write_cache(entry, arrays, report)
        return arrays, report
    except DatasetError as error:
        raise DatasetError(f"{key}: {error}") from error
