"""The transfer-function files of one node, kept running and wired to topics through an adapter.

:class:`TransferManager` loads a node's files (:func:`tf_node.transfer.loader.load_file`), reloads one when it
changes on disk or on demand, and keeps the last good version of every function running when a new version
fails to load or raises at run time. Subscribers and publishers are created through an :class:`Adapter`
(rospy in :mod:`tf_node.ros.adapter`, in-process in :mod:`tf_node.transfer.inprocess`); each actor calls its
functions through the :class:`~tf_node.transfer.calls.ActorFunctions` the wiring gives it.
"""
from __future__ import annotations

import dataclasses
import os
import threading
from typing import Any, Callable, Dict, List, Optional, Protocol, Sequence, Tuple

from tf_node.core.actor import SampleRejected
from tf_node.transfer import errors
from tf_node.transfer.calls import ActorFunctions, Slot
from tf_node.transfer.decorators import (ACTION, EPISODE_END, EPISODE_RESET, KINDS, RECORDED_ACTION, REWARD,
                                         SUPERVISOR, TOPICLESS, WORLD_STATE)
from tf_node.transfer.errors import FlawedRecord
from tf_node.transfer.loader import TransferFunction, load_file


class Adapter(Protocol):
    """How the framework reaches the middleware; rospy's or a fake."""

    def resolve(self, topic: str, namespace: str) -> str: ...
    def subscribe(self, topic: str, msg_type: type, callback: Callable[[Any], None]) -> Any: ...
    def unsubscribe(self, handle: Any) -> None: ...
    def advertise(self, topic: str, msg_type: type) -> Any: ...
    def call_service(self, name: str, srv_type: type, args: tuple, fields: dict, timeout: float) -> Any: ...


class TransferManager:
    """The loaded TF files of one node and their wiring to m actors.

    ``actor_hooks[i]`` receives the callbacks of actor i: ``on_world_state(msg)`` and ``on_supervisor(msg)``.
    ``report(record)`` is called for every flawed record (load or run time).
    """

    def __init__(self, files: Sequence[str], adapter: Adapter, namespaces: Sequence[str],
                 input_shapes: Sequence[Sequence[int]], output_shape: Sequence[int],
                 params: Optional[Dict[str, Any]] = None, report: Callable[[FlawedRecord], None] = lambda r: None,
                 reinforcement: bool = False, recorded_actions: bool = False):
        self.files = [os.path.abspath(f) for f in files]
        self.reinforcement = reinforcement
        self.recorded_actions = recorded_actions
        """Subscribe the ``@recorded_action`` TF (actor hook ``on_recorded_action``): reading bags only; online
        the node would hear its own commands back."""
        self.episodes: List[Any] = [None] * len(namespaces)
        """Actor i's current Episode (set by the RL actors), handed to TFs with an ``episode`` parameter."""
        self.adapter = adapter
        self.namespaces = list(namespaces)
        self.input_shapes = [tuple(s) for s in input_shapes]
        self.output_shape = tuple(output_shape)
        self.params = dict(params or {})
        self.report = report
        self.flawed: Dict[Tuple[str, str], FlawedRecord] = {}
        self._wiring_problems: List[FlawedRecord] = []
        self._by_file: Dict[str, List[TransferFunction]] = {}
        self._slots: Dict[str, Slot] = {}
        self._mtimes: Dict[str, float] = {}
        self._latest: Dict[str, Dict[Tuple[str, str], Any]] = {ns: {} for ns in self.namespaces}
        self._subscriptions: Dict[Tuple[str, type, str], Any] = {}
        self._publishers: Dict[Tuple[str, type], Any] = {}
        self._active: List[Optional[ActorFunctions]] = [None] * len(self.namespaces)
        self._hooks: List[Any] = []
        self._lock = threading.RLock()

    # -- public -------------------------------------------------------------------------------------------
    def start(self, actor_hooks: Sequence[Any]) -> List[FlawedRecord]:
        """Load every file and wire the actors; returns the flawed records of this load."""
        self._hooks = list(actor_hooks)
        found = []
        for path in self.files:
            found += self._load(path)
        found += self._rewire()
        return found

    def reload(self, path: Optional[str] = None) -> List[FlawedRecord]:
        """Reload one file (or all): a failed file keeps its previous functions running."""
        with self._lock:
            paths = [os.path.abspath(path)] if path else list(self.files)
            unknown = [p for p in paths if p not in self.files]
            if unknown:
                raise ValueError(f"not a transfer-function file of this node: {unknown[0]}")
            found = []
            for p in paths:
                found += self._load(p)
            found += self._rewire()
            return found

    def changed_files(self) -> List[str]:
        """The files whose modification time differs from the one last loaded."""
        return [path for path in self.files if _mtime(path) != self._mtimes.get(path)]

    def check_for_changes(self) -> List[FlawedRecord]:
        """Reload the files whose modification time changed (called periodically by the node)."""
        found = []
        for path in self.changed_files():
            found += self.reload(path)
        return found

    def labels_of(self, path: str) -> List[str]:
        """The loaded functions of one file (``file.py:name``), the ones running now."""
        with self._lock:
            return sorted(self._slots[f.name].current.label for f in self._by_file.get(os.path.abspath(path), [])
                          if f.name in self._slots)

    def functions(self, actor: int) -> ActorFunctions:
        active = self._active[actor]
        if active is None:
            raise SampleRejected("no_world_state_function", "no loaded world-state transfer function")
        return active

    def loaded(self) -> List[str]:
        with self._lock:
            return sorted(slot.current.label for slot in self._slots.values())

    def topics(self) -> Tuple[List[str], List[str]]:
        """(topics the loaded TFs read, topics they write), resolved: what a recording of this node needs."""
        with self._lock:
            return (sorted({key[0] for key in self._subscriptions}),
                    sorted({key[0] for key in self._publishers}))

    def flawed_records(self) -> List[FlawedRecord]:
        with self._lock:
            return list(self.flawed.values()) + list(self._wiring_problems)

    def resolve(self, topic: str, namespace: str) -> str:
        return self.adapter.resolve(topic, namespace)

    def latest_cache(self, namespace: str) -> Dict[Tuple[str, str], Any]:
        return self._latest[namespace]

    def runtime_error(self, slot: Slot, error: BaseException) -> None:
        """A function raised: record it; fall back to the last version that ran without raising."""
        function = slot.current
        record = errors.record_from_exception(function.file, function.name, errors.RUNTIME, error)
        slot.failures += 1
        with self._lock:
            self.flawed[(function.file, function.name)] = record
            if slot.good is not None and slot.good is not function:
                slot.current = slot.good
                record = dataclasses.replace(record, message=record.message + "; the previous version keeps running")
                if _wiring(slot.good) != _wiring(function):
                    self._rewire()  # the previous version reads or writes other topics: wire those again
        # Report the first failure and then every 100th, so a broken function does not flood the topic.
        if slot.failures == 1 or slot.failures % 100 == 0:
            self.report(record)

    def shutdown(self) -> None:
        with self._lock:
            for handle in self._subscriptions.values():
                self.adapter.unsubscribe(handle)
            self._subscriptions.clear()

    # -- internals ------------------------------------------------------------------------------------------
    def _load(self, path: str) -> List[FlawedRecord]:
        self._mtimes[path] = _mtime(path)
        functions, flawed = load_file(path)
        # Names must be unique across files too.
        others = {f.name: f for p, fs in self._by_file.items() if p != path for f in fs}
        for function in functions:
            if function.name in others:
                flawed.append(FlawedRecord(path, function.name, errors.DUPLICATE,
                                           f"Duplicate definition name {function.name!r} "
                                           f"(also in {os.path.basename(others[function.name].file)})",
                                           function.line))
        if flawed:
            with self._lock:
                for key in [k for k in self.flawed if k[0] == path]:
                    del self.flawed[key]
                for record in flawed:
                    self.flawed[(record.file, record.function)] = record
            for record in flawed:
                self.report(record)
            return flawed  # the previous version of this file, if any, stays
        with self._lock:
            old = {f.name for f in self._by_file.get(path, [])}
            self._by_file[path] = functions
            for name in old - {f.name for f in functions}:
                self._slots.pop(name, None)
            for function in functions:
                slot = self._slots.get(function.name)
                if slot is None:
                    self._slots[function.name] = Slot(function)
                else:
                    slot.good = slot.current if slot.good is None else slot.good
                    slot.current = function
                    slot.failures = 0
            for key in [k for k in self.flawed if k[0] == path]:
                del self.flawed[key]
        return []

    def _rewire(self) -> List[FlawedRecord]:
        with self._lock:
            by_kind: Dict[str, List[Slot]] = {kind: [] for kind in KINDS}
            for slot in self._slots.values():
                by_kind[slot.current.kind].append(slot)
            problems = []
            single = (WORLD_STATE, SUPERVISOR, REWARD, EPISODE_END, EPISODE_RESET, RECORDED_ACTION)
            for kind, most in ((kind, 1) for kind in single):
                if len(by_kind[kind]) > most:
                    labels = ", ".join(sorted(s.current.label for s in by_kind[kind]))
                    problems.append(FlawedRecord(by_kind[kind][-1].current.file, "", errors.DUPLICATE,
                                                 f"more than one @{kind} function: {labels}"))
            if not by_kind[WORLD_STATE]:
                problems.append(FlawedRecord(self.files[0] if self.files else "", "", errors.NO_DEFINITION,
                                             "no @world_state function in the loaded files; the actors are idle"))
            if self.reinforcement and not by_kind[REWARD]:
                problems.append(FlawedRecord(self.files[0] if self.files else "", "", errors.NO_DEFINITION,
                                             "no @reward function in the loaded files: the RL rule has nothing to "
                                             "learn from; transitions are dropped"))
            self._wiring_problems = problems
            for record in problems:
                self.report(record)
            if not by_kind[WORLD_STATE] or any(len(by_kind[kind]) > 1 for kind in single):
                return problems  # keep the previous wiring
            world_state = by_kind[WORLD_STATE][0]
            supervisor = by_kind[SUPERVISOR][0] if by_kind[SUPERVISOR] else None
            wanted: Dict[Tuple[str, type, str], Callable] = {}
            for i, namespace in enumerate(self.namespaces):
                hooks = self._hooks[i]
                ws_topic = self.resolve(world_state.current.topic, namespace)
                wanted[(ws_topic, world_state.current.msg_type, f"world_state/{i}")] = hooks.on_world_state
                if supervisor is not None:
                    sv_topic = self.resolve(supervisor.current.topic, namespace)
                    if sv_topic != ws_topic:
                        wanted[(sv_topic, supervisor.current.msg_type, f"supervisor/{i}")] = hooks.on_supervisor
                if self.recorded_actions and by_kind[RECORDED_ACTION]:
                    recorded = by_kind[RECORDED_ACTION][0].current
                    wanted[(self.resolve(recorded.topic, namespace), recorded.msg_type, f"recorded_action/{i}")] = \
                        hooks.on_recorded_action
                for slot in self._slots.values():
                    for binding in slot.current.bindings:
                        topic = self.resolve(binding.topic, namespace)
                        cache, key = self._latest[namespace], (binding.topic, namespace)
                        wanted[(topic, binding.msg_type, f"latest/{i}/{binding.topic}")] = \
                            (lambda msg, cache=cache, key=key: cache.__setitem__(key, msg))
            for key in [k for k in self._subscriptions if k not in wanted]:
                self.adapter.unsubscribe(self._subscriptions.pop(key))
            for key, callback in wanted.items():
                if key not in self._subscriptions:
                    self._subscriptions[key] = self.adapter.subscribe(key[0], key[1], callback)
            for i, namespace in enumerate(self.namespaces):
                actions = []
                for slot in by_kind[ACTION]:
                    topic = self.resolve(slot.current.topic, namespace)
                    pub_key = (topic, slot.current.msg_type)
                    if pub_key not in self._publishers:
                        self._publishers[pub_key] = self.adapter.advertise(topic, slot.current.msg_type)
                    actions.append((slot, self._publishers[pub_key]))
                first = {kind: (by_kind[kind][0] if by_kind[kind] else None)
                         for kind in TOPICLESS + (RECORDED_ACTION,)}
                self._active[i] = ActorFunctions(self, namespace, world_state, supervisor, actions, i,
                                                 first[REWARD], first[EPISODE_END], first[EPISODE_RESET],
                                                 first[RECORDED_ACTION])
            return problems


def _wiring(function: TransferFunction) -> tuple:
    return function.kind, function.topic, function.msg_type, function.bindings


def _mtime(path: str) -> float:
    try:
        return os.stat(path).st_mtime_ns / 1e9
    except OSError:
        return -1.0
