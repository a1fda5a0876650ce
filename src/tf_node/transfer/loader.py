"""Loading transfer-function files, keeping them running, and wiring them to topics through an adapter.

:func:`load_file` executes one file in a fresh module and returns its declared functions, or flawed records
(compile error with line and offset, import error with its line, nothing declared, a duplicate name, two
kinds on one function). :class:`TransferManager` owns the files of a node: it loads them, reloads one when
it changes on disk or on demand, and keeps the last good version of every function running when a new
version fails to load or raises at run time. Subscribers and publishers are created through an
:class:`Adapter` (rospy in :mod:`tf_node.ros.adapter`, in-process in :mod:`tf_node.transfer.inprocess`).
"""
from __future__ import annotations

import dataclasses
import functools
import inspect
import itertools
import math
import os
import threading
import types
from typing import Any, Callable, Dict, List, Optional, Protocol, Sequence, Tuple

import numpy as np
import torch

from tf_node.core.actor import SampleRejected
from tf_node.core.episodes import EpisodeEnd, as_episode_end
from tf_node.core.replay import few_numbers
from tf_node.transfer import errors
from tf_node.transfer.decorators import (ACTION, EPISODE_END, EPISODE_RESET, KINDS, RECORDED_ACTION, REWARD,
                                         SUPERVISOR, TOPICLESS, WORLD_STATE, Binding, declaration_of)
from tf_node.transfer.errors import FlawedRecord
from tf_node.transfer.services import WorldServices

_module_ids = itertools.count()


class Adapter(Protocol):
    """How the framework reaches the middleware; rospy's or a fake."""

    def resolve(self, topic: str, namespace: str) -> str: ...
    def subscribe(self, topic: str, msg_type: type, callback: Callable[[Any], None]) -> Any: ...
    def unsubscribe(self, handle: Any) -> None: ...
    def advertise(self, topic: str, msg_type: type) -> Any: ...
    def call_service(self, name: str, srv_type: type, args: tuple, fields: dict, timeout: float) -> Any: ...


@dataclasses.dataclass(frozen=True)
class TransferFunction:
    name: str
    file: str
    kind: str
    topic: str
    msg_type: type
    bindings: Tuple[Binding, ...]
    function: Callable
    wants_params: bool
    line: int
    wants_episode: bool = False
    """Has a parameter named ``episode``: gets the actor's current Episode."""
    wants_world: bool = False
    """Has a parameter named ``world``: gets the actor's WorldServices (reset TFs)."""

    @functools.cached_property  # read on every call of the function (a basename per call before)
    def label(self) -> str:
        return f"{os.path.basename(self.file)}:{self.name}"

    @functools.cached_property
    def plain(self) -> bool:
        """Called with its positional arguments only: no ``@latest`` bindings, no ``params``."""
        return not self.bindings and not self.wants_params and not self.wants_episode and not self.wants_world


def load_file(path: str) -> Tuple[List[TransferFunction], List[FlawedRecord]]:
    """Execute ``path`` and collect its declared transfer functions; never raises for a bad file."""
    try:
        with open(path) as stream:
            source = stream.read()
    except OSError as error:
        return [], [FlawedRecord(path, "", errors.IMPORT, f"cannot read file: {error.strerror}")]
    try:
        code = compile(source, path, "exec")
    except SyntaxError as error:
        return [], [FlawedRecord(path, "", errors.COMPILE, f"{type(error).__name__}: {error.msg}",
                                 error.lineno or 0, error.offset or 0)]
    module = types.ModuleType(f"tf_node_user_{os.path.splitext(os.path.basename(path))[0]}_{next(_module_ids)}")
    module.__file__ = path
    try:
        exec(code, module.__dict__)  # noqa: S102 - running the user's TF file is the point
    except BaseException as error:  # noqa: BLE001 - any failure of user code is a flawed record
        if isinstance(error, (KeyboardInterrupt, SystemExit)):
            raise
        return [], [errors.record_from_exception(path, "", errors.IMPORT, error)]

    functions: List[TransferFunction] = []
    flawed: List[FlawedRecord] = []
    for name, value in list(module.__dict__.items()):
        declaration = declaration_of(value) if callable(value) else None
        if declaration is None or getattr(value, "__module__", module.__name__) != module.__name__:
            continue  # undecorated, or imported from elsewhere
        line = errors.first_line(value) or 0
        if declaration.kind is None:
            flawed.append(FlawedRecord(path, name, errors.NO_DEFINITION,
                                       "@latest without a kind (@world_state, @supervisor, @action, "
                                       "@reward, @episode_end, @episode_reset or @recorded_action)", line))
            continue
        if declaration.kind_conflict:
            flawed.append(FlawedRecord(path, name, errors.DUPLICATE,
                                       f"one function cannot be {declaration.kind_conflict}", line))
            continue
        parameters = inspect.signature(value).parameters
        functions.append(TransferFunction(value.__name__, path, declaration.kind, declaration.topic,
                                          declaration.msg_type, declaration.bindings, value, "params" in parameters,
                                          line, "episode" in parameters, "world" in parameters))
    names = [f.name for f in functions]
    for name in sorted({n for n in names if names.count(n) > 1}):
        flawed.append(FlawedRecord(path, name, errors.DUPLICATE, f"Duplicate definition name {name!r}"))
    if not functions and not flawed:
        flawed.append(FlawedRecord(path, "", errors.NO_DEFINITION,
                                   "no transfer function declared (use @world_state, @supervisor, @action, @reward, "
                                   "@episode_end, @episode_reset or @recorded_action)"))
    return functions, flawed


def _as_tensor(value: Any, what: str) -> torch.Tensor:
    if isinstance(value, torch.Tensor):
        # On the CPU: the replay memory stores through numpy views, and the actor moves inputs to the device.
        if value.is_cpu and not value.requires_grad and value.dtype == torch.float32:
            return value  # what detach().cpu() would return a view of: skip the two calls (0.5 us)
        tensor = value.detach().cpu()
        return tensor if tensor.dtype == torch.float32 else tensor.float()
    try:
        return torch.as_tensor(np.asarray(value, dtype=np.float32))
    except (TypeError, ValueError) as error:
        raise SampleRejected("not_a_tensor", f"{what} returned {type(value).__name__}, not a tensor: {error}")


_ZEROS: Dict[int, np.ndarray] = {}


def _all_finite(array: np.ndarray) -> bool:
    """No NaN and no inf in a float32 array: its dot product with zeros is 0 exactly when every element is
    finite (0 * inf and 0 * NaN are NaN), never overflows, and is one BLAS call: 0.3 us for 3 floats against
    1.2 us for ``np.isfinite(array).all()``."""
    flat = array.reshape(-1)
    zeros = _ZEROS.get(flat.size)
    if zeros is None:
        zeros = _ZEROS.setdefault(flat.size, np.zeros(flat.size, dtype=np.float32))
    return math.isfinite(flat.dot(zeros))


def _check(tensor: torch.Tensor, shape: Tuple[int, ...], label: str, what: str) -> torch.Tensor:
    """``tensor`` if it has ``shape`` and only finite values; ``label`` and ``what`` name it in the error (the
    message is built only then: this runs twice per actor step)."""
    if tensor.shape != shape:
        raise SampleRejected("wrong_shape", f"{label} {what} has shape {tuple(tensor.shape)}, the model needs {shape}")
    if not tensor.is_cpu:
        finite = bool(torch.isfinite(tensor).all())
    elif few_numbers(shape):
        # Python floats (inf and NaN survive tolist), 0.4 us
        finite = all(map(math.isfinite, tensor.tolist()))
    else:
        finite = _all_finite(tensor.numpy())
    if not finite:
        raise SampleRejected("not_finite", f"{label} {what} holds NaN or inf")
    return tensor


class _Slot:
    """The active version of one function name, and the last version that ran without raising."""

    def __init__(self, current: TransferFunction):
        self.current = current
        self.good: Optional[TransferFunction] = None
        self.failures = 0


class ActorFunctions:
    """The :class:`~tf_node.core.actor.StepFunctions` of one actor: calls, conversions and checks."""

    def __init__(self, manager: "TransferManager", namespace: str, world_state: _Slot,
                 supervisor: Optional[_Slot], actions: Sequence[Tuple[_Slot, Any]], index: int = 0,
                 reward: Optional[_Slot] = None, episode_end: Optional[_Slot] = None,
                 episode_reset: Optional[_Slot] = None, recorded_action: Optional[_Slot] = None):
        self.manager = manager
        self.namespace = namespace
        self.index = index
        self.world_state = world_state
        self.supervisor = supervisor
        self.actions = list(actions)
        self.reward = reward
        self.episode_end_function = episode_end
        self.episode_reset = episode_reset
        self.recorded_action = recorded_action
        self.world = WorldServices(manager.adapter, namespace)
        self.same_topic_supervisor = (supervisor is not None and
                                      manager.resolve(supervisor.current.topic, namespace) ==
                                      manager.resolve(world_state.current.topic, namespace))
        self.latest = manager.latest_cache(namespace)

    def _call(self, slot: _Slot, *args: Any) -> Any:
        function = slot.current
        try:
            if function.plain:
                result = function.function(*args)
            else:
                kwargs = {b.name: self.latest.get((b.topic, self.namespace)) for b in function.bindings}
                if function.wants_params:
                    kwargs["params"] = self.manager.params
                if function.wants_episode:
                    kwargs["episode"] = self.manager.episodes[self.index]
                if function.wants_world:
                    kwargs["world"] = self.world
                result = function.function(*args, **kwargs)
        except SampleRejected:
            raise
        except Exception as error:  # noqa: BLE001 - user code
            self.manager.runtime_error(slot, error)
            raise SampleRejected("transfer_function_error", f"{function.label} raised {errors.describe(error)}")
        if slot.good is not function:
            slot.good = function
        return result

    def _check_message(self, slot: _Slot, msg: Any) -> None:
        expected = slot.current.msg_type
        if not isinstance(msg, expected):
            raise SampleRejected("wrong_message_type", f"{slot.current.label} expects {expected._type}, "
                                 f"got {getattr(msg, '_type', type(msg).__name__)}")

    def to_input(self, msg: Any) -> Optional[Tuple[torch.Tensor, ...]]:
        self._check_message(self.world_state, msg)
        result = self._call(self.world_state, msg)
        if result is None:
            return None
        values = result if isinstance(result, (tuple, list)) and not _is_number_list(result) else (result,)
        shapes = self.manager.input_shapes
        if len(values) != len(shapes):
            raise SampleRejected("wrong_shape", f"{self.world_state.current.label} returned {len(values)} inputs, "
                                 f"the model takes {len(shapes)}")
        label = self.world_state.current.label
        if len(shapes) == 1:
            return (_check(_as_tensor(values[0], label), shapes[0], label, "input 0"),)
        return tuple(_check(_as_tensor(v, label), shape, label, f"input {i}")
                     for i, (v, shape) in enumerate(zip(values, shapes)))

    def to_target(self, msg: Any) -> Optional[torch.Tensor]:
        if self.supervisor is None:
            return None
        self._check_message(self.supervisor, msg)
        result = self._call(self.supervisor, msg)
        if result is None:
            return None
        label = self.supervisor.current.label
        return _check(_as_tensor(result, label), self.manager.output_shape, label, "target")

    def publish_actions(self, output: torch.Tensor, msg: Any) -> None:
        for slot, publisher in self.actions:
            message = self._call(slot, output, msg)
            if message is None:
                continue
            if not isinstance(message, slot.current.msg_type):
                raise SampleRejected("wrong_message_type", f"{slot.current.label} returned "
                                     f"{getattr(message, '_type', type(message).__name__)}, "
                                     f"declared {slot.current.msg_type._type}")
            publisher.publish(message)


    # -- RL ---------------------------------------------------------------------------------------------
    def to_reward(self, msg: Any, action: torch.Tensor) -> float:
        """The ``@reward`` TF's value for the step that led to ``msg``; rejected unless a finite number."""
        if self.reward is None:
            raise SampleRejected("no_reward_function", "no loaded @reward transfer function")
        result = self._call(self.reward, msg, action)
        label = self.reward.current.label
        try:
            value = float(result.item() if isinstance(result, (torch.Tensor, np.ndarray)) else result)
        except (TypeError, ValueError) as error:
            raise SampleRejected("not_a_number", f"{label} returned {type(result).__name__}, not a number: {error}")
        if not math.isfinite(value):
            raise SampleRejected("not_finite", f"{label} reward is {value}")
        return value

    def episode_end(self, msg: Any) -> Optional[EpisodeEnd]:
        """What the ``@episode_end`` TF says of ``msg`` (None without one: only the time limit ends episodes)."""
        if self.episode_end_function is None:
            return None
        result = self._call(self.episode_end_function, msg)
        try:
            return as_episode_end(result)
        except TypeError as error:
            raise SampleRejected("bad_episode_end", f"{self.episode_end_function.current.label} {error}")

    def reset(self) -> None:
        """Run the ``@episode_reset`` TF (none: episodes simply go on from where the last one ended)."""
        if self.episode_reset is not None:
            self._call(self.episode_reset)

    def to_recorded_action(self, msg: Any) -> Optional[torch.Tensor]:
        """The ``@recorded_action`` TF's action for a recorded command, in the declared bounds (bags only)."""
        if self.recorded_action is None:
            return None
        self._check_message(self.recorded_action, msg)
        result = self._call(self.recorded_action, msg)
        if result is None:
            return None
        label = self.recorded_action.current.label
        return _check(_as_tensor(result, label), self.manager.output_shape, label, "recorded action")


def _is_number_list(value: Any) -> bool:
    return isinstance(value, list) and all(isinstance(v, (int, float)) for v in value)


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
        self._slots: Dict[str, _Slot] = {}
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

    def runtime_error(self, slot: _Slot, error: BaseException) -> None:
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
                    self._slots[function.name] = _Slot(function)
                else:
                    slot.good = slot.current if slot.good is None else slot.good
                    slot.current = function
                    slot.failures = 0
            for key in [k for k in self.flawed if k[0] == path]:
                del self.flawed[key]
        return []

    def _rewire(self) -> List[FlawedRecord]:
        with self._lock:
            by_kind: Dict[str, List[_Slot]] = {kind: [] for kind in KINDS}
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
