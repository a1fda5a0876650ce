"""Reading bags through the node's TFs: the TFs loaded with an adapter that only records their subscriptions,
then every message of their topics, in record order, handed to the callbacks a subscriber would call."""
from __future__ import annotations

import gc
import heapq
import operator
import os
import struct
import time
from typing import Any, Callable, Dict, Iterator, List, Optional, Sequence, Tuple

import numpy as np

from tf_node.core.actor import RejectCounter
from tf_node.core.pairing import Pairer
from tf_node.data.conversion import BagReport, Conversion
from tf_node.data.readers import BagDamaged, reader_class
from tf_node.data.sources import DatasetError
from tf_node.data.supervised import SupervisedCollector
from tf_node.data.transitions import TransitionCollector
from tf_node.transfer.errors import FlawedRecord
from tf_node.transfer.inprocess import resolve_name
from tf_node.transfer.manager import TransferManager

PROGRESS_EVERY = 2048
"""Messages between two progress-bar updates (an update per message would cost more than a TF call)."""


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


class _BagClock:
    """The record time of the message being converted: the Pairer's clock for arrival windows."""

    def __init__(self):
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def _is_hook(callback: Callable, name: str) -> bool:
    """Whether ``callback`` is a collector's bound method ``name`` (not a ``@latest`` cache setter)."""
    return isinstance(getattr(callback, "__self__", None), (SupervisedCollector, TransitionCollector)) and \
        getattr(callback, "__name__", "") == name


class Wiring:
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
            self.collectors: List[Any] = [TransitionCollector(i, self.manager, self.rejects, conversion, self.clock)
                                          for i, _ in enumerate(conversion.namespaces)]
        else:
            self.collectors = [SupervisedCollector(i, self.manager, Pairer(conversion.pairing_slop_s,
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


def _check_connections(reader: Any, wiring: Wiring) -> Dict[str, int]:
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
              wiring: Optional[Wiring] = None, keep_gc: bool = False,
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
          progress: bool, wiring: Optional[Wiring], keep_gc: bool,
          damaged: Dict[str, str]) -> Tuple[Dict[str, np.ndarray], BagReport]:
    wiring = wiring or Wiring(conversion, resolve)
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


def _feed(messages: Iterator[Tuple[float, str, bytes]], wiring: Wiring, bar: Any) -> int:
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


def _find_episode_starts(readers: Sequence[Any], wiring: Wiring, topic: str) -> None:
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


def _stack(wiring: Wiring, conversion: Conversion) -> Dict[str, np.ndarray]:
    rows = [row for collector in wiring.collectors for row in collector.rows]
    arrays: Dict[str, np.ndarray] = {}
    fields = conversion.fields()
    for column, (name, shape) in enumerate(fields):
        array = np.empty((len(rows),) + shape, dtype=np.float32)
        for i, row in enumerate(rows):
            array[i] = row[column].numpy()
        arrays[name] = array
    return arrays
