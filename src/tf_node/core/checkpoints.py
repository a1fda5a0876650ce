"""Checkpoints: one file format, atomic writes, automatic rotation, the newest valid file, a writer process.

A checkpoint is one ``torch.save`` file (:func:`checkpoint_state` lays it out). Manual saves go to
``checkpoint_path``; automatic ones (``checkpoint_every_s``) next to it as ``<stem>-auto-<seq>-<crc32>.pt``,
the newest ``checkpoint_keep`` kept. The CRC-32 of the file's bytes is in its name because ``torch.load`` finds
a truncated file but not a flipped byte in the middle (its zip reader does not check the records' CRCs):
:func:`check_file` compares them, so ``load_checkpoint: auto`` can skip a corrupt newest file and use the
one before (:func:`newest_first`).

The automatic checkpoints are written off the actors' path by :func:`writer_loop`, a process of its own (forked
by the learners' forkserver) that holds the shared networks and the shared replay memory: the node's process
only asks it to snapshot (while the learners are held) and passes the learners' optimizer states; the copy,
the pickling and the disk writes happen in the writer, so they never hold the interpreter lock the actors
need. Its disk-writing thread runs at nice 10 on cores other than the actors', so a busy learner gives it
about a tenth of its core.
"""
from __future__ import annotations

import dataclasses
import glob
import os
import queue
import re
import signal
import tempfile
import threading
import time
import zlib
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

import torch

CHECKPOINT_FORMAT = 1
AUTO_PATTERN = re.compile(r"-auto-(\d+)-([0-9a-f]{8})\.pt$")


def checkpoint_state(algorithm_name: str, model_config: Dict[str, Any], model: torch.nn.Module,
                     networks: Optional[Dict[str, torch.Tensor]], learners: List[Dict[str, Any]],
                     replay: Dict[str, torch.Tensor], parameter_version: int, actor_steps: int) -> Dict[str, Any]:
    """What a checkpoint holds, in the format :meth:`tf_node.system.System.load` reads."""
    return {
        "format": CHECKPOINT_FORMAT,
        "algorithm": algorithm_name,
        "model_config": model_config,
        "model": {k: v.detach().cpu().clone() for k, v in model.state_dict().items()},
        # An RL rule's every network (policy, critics, targets, SAC's temperature); the policy also stands
        # alone under "model", so a policy can be loaded for acting without the rest.
        "networks": ({k: v.detach().cpu().clone() for k, v in networks.items()} if networks else {}),
        "learners": learners,
        "replay": replay,
        "parameter_version": parameter_version,
        "actor_steps": actor_steps,
    }


PACKED = "__packed_float32__"


def pack_state(state: Any) -> Tuple[torch.Tensor, Any]:
    """A snapshot of a (nested) learner state as one flat float32 tensor in shared memory and a skeleton
    that points into it. Sent between processes it is one file descriptor, where the plain state is one per
    tensor (an Adam state of a 20 x 500 MLP: 160 of them, each a socket round trip to the sender's
    resource sharer: hundreds of ms on a busy machine, with the learners held)."""
    tensors: List[torch.Tensor] = []
    shape = _skeleton(state, tensors)
    flat = torch.empty(max(1, sum(t.numel() for t in tensors)), dtype=torch.float32)
    flat.share_memory_()  # allocated there: no second copy when it is pickled to another process
    offset, places = 0, []
    for tensor in tensors:
        size = tensor.numel()
        flat[offset:offset + size].view_as(tensor).copy_(tensor)
        places.append(offset)
        offset += size
    return flat, _with_offsets(shape, places)


# The walks below are module functions, not closures: a recursive closure is a reference cycle (the function,
# its cell, itself) that holds what it captured until the garbage collector runs. Holding the flat tensor so,
# each checkpoint left one shared-memory file descriptor open until a collection (the soak's sawtooth).
def _skeleton(value: Any, tensors: List[torch.Tensor]) -> Any:
    if isinstance(value, torch.Tensor) and value.dtype == torch.float32 and value.device.type == "cpu":
        tensors.append(value.detach())
        return (PACKED, len(tensors) - 1, tuple(value.shape))
    if isinstance(value, torch.Tensor):
        return value.detach().clone()
    if isinstance(value, dict):
        return {key: _skeleton(item, tensors) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return type(value)(_skeleton(item, tensors) for item in value)
    return value


def _with_offsets(value: Any, places: List[int]) -> Any:
    if isinstance(value, tuple) and len(value) == 3 and value[0] == PACKED:
        return (PACKED, places[value[1]], value[2])
    if isinstance(value, dict):
        return {key: _with_offsets(item, places) for key, item in value.items()}
    if isinstance(value, list):
        return [_with_offsets(item, places) for item in value]
    if isinstance(value, tuple):
        return tuple(_with_offsets(item, places) for item in value)
    return value


def unpack_state(packed: Tuple[torch.Tensor, Any], clone: bool = False) -> Any:
    """The state :func:`pack_state` packed: views into the flat tensor, or (``clone``) tensors of their own
    (what a checkpoint file holds, so its layout does not depend on the packing)."""
    flat, shape = packed
    return _build(shape, flat, clone)


def _build(value: Any, flat: torch.Tensor, clone: bool) -> Any:
    if isinstance(value, tuple) and len(value) == 3 and value[0] == PACKED:
        _, offset, dims = value
        size = 1
        for d in dims:
            size *= d
        view = flat[offset:offset + size].view(dims)
        return view.clone() if clone else view
    if isinstance(value, dict):
        return {key: _build(item, flat, clone) for key, item in value.items()}
    if isinstance(value, list):
        return [_build(item, flat, clone) for item in value]
    if isinstance(value, tuple):
        return tuple(_build(item, flat, clone) for item in value)
    return value


def shared_copy(value: Any) -> Any:
    """A copy of a (nested) learner state whose tensors live in fresh shared memory: a snapshot, unlike the
    state a learner process sends (its live optimizer tensors, shared by handle, still being updated), and
    one that goes to the writer process as a handle, without another copy. ``copy_`` releases the
    interpreter lock, so the actors run during the memory copies."""
    if isinstance(value, torch.Tensor):
        copy = torch.empty_like(value, device="cpu")
        if copy.numel():
            copy.share_memory_()
        return copy.copy_(value.detach())
    if isinstance(value, dict):
        return {key: shared_copy(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return type(value)(shared_copy(item) for item in value)
    return value


class _Crc32Writer:
    """A file object that keeps the CRC-32 of what goes through it (torch.save writes sequentially)."""

    def __init__(self, stream):
        self.stream = stream
        self.crc = 0

    def write(self, data) -> int:
        self.crc = zlib.crc32(data, self.crc)
        return self.stream.write(data)

    def flush(self) -> None:
        self.stream.flush()


def write_atomically(state: Dict[str, Any], path: str) -> int:
    """``torch.save`` to a temp file in the same folder, fsync, rename: a reader never sees half a checkpoint.
    Returns the CRC-32 of the bytes written."""
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    handle, temporary = tempfile.mkstemp(prefix=".tmp-", suffix=".pt", dir=folder)
    try:
        with os.fdopen(handle, "wb") as stream:
            writer = _Crc32Writer(stream)
            # _use_new_zipfile_serialization writes through .write() of any file object
            torch.save(state, writer)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(temporary, path)
    except BaseException:
        if os.path.exists(temporary):
            os.unlink(temporary)
        raise
    return writer.crc & 0xFFFFFFFF


def file_crc32(path: str) -> int:
    crc = 0
    with open(path, "rb") as stream:
        while True:
            block = stream.read(1 << 20)
            if not block:
                return crc & 0xFFFFFFFF
            crc = zlib.crc32(block, crc)


def auto_glob(checkpoint_path: str) -> str:
    stem, _ = os.path.splitext(os.path.abspath(checkpoint_path))
    return glob.escape(stem) + "-auto-*.pt"


def auto_files(checkpoint_path: str) -> List[Tuple[int, str]]:
    """(sequence number, path) of the automatic checkpoints next to ``checkpoint_path``, oldest first."""
    found = []
    for path in glob.glob(auto_glob(checkpoint_path)):
        match = AUTO_PATTERN.search(path)
        if match:
            found.append((int(match.group(1)), path))
    return sorted(found)


def next_auto_sequence(checkpoint_path: str) -> int:
    files = auto_files(checkpoint_path)
    return files[-1][0] + 1 if files else 1


def auto_path(checkpoint_path: str, sequence: int, crc: int) -> str:
    stem, _ = os.path.splitext(os.path.abspath(checkpoint_path))
    return f"{stem}-auto-{sequence:06d}-{crc:08x}.pt"


def rotate(checkpoint_path: str, keep: int) -> List[str]:
    """Delete all but the newest ``keep`` automatic checkpoints; returns the paths removed."""
    removed = []
    files = auto_files(checkpoint_path)
    for _, path in files[:max(0, len(files) - max(1, keep))]:
        try:
            os.unlink(path)
            removed.append(path)
        except FileNotFoundError:
            pass
    return removed


def check_file(path: str) -> None:
    """Raise ``ValueError`` naming the problem if ``path`` is not a whole checkpoint: an automatic one whose
    bytes do not match the CRC-32 in its name, or any file ``torch.load`` cannot read (truncated)."""
    match = AUTO_PATTERN.search(path)
    if match:
        expected, actual = int(match.group(2), 16), file_crc32(path)
        if expected != actual:
            raise ValueError(f"{path}: corrupt (CRC-32 {actual:08x}, its name says {expected:08x})")


def newest_first(checkpoint_path: str) -> List[str]:
    """Candidates for ``load_checkpoint: auto``: the automatic checkpoints and ``checkpoint_path`` itself,
    newest first (automatic ones by sequence number, the manual file placed by its modification time)."""
    candidates = [(os.path.getmtime(path), path) for _, path in auto_files(checkpoint_path)]
    # Sequence order equals write order; modification times keep that order and place the manual file.
    candidates.sort()
    manual = os.path.abspath(checkpoint_path)
    if os.path.isfile(manual):
        candidates.append((os.path.getmtime(manual), manual))
        candidates.sort()
    return [path for _, path in reversed(candidates)]


def load_newest(checkpoint_path: str, load: Callable[[str], Any],
                warn: Callable[[str], None]) -> Tuple[Optional[str], Any, List[str]]:
    """Try the candidates newest first: (path loaded, what ``load`` returned, problems of the ones skipped).
    ``(None, None, problems)`` when none could be loaded (or there were none)."""
    problems = []
    for path in newest_first(checkpoint_path):
        try:
            check_file(path)
            return path, load(path), problems
        except Exception as error:  # noqa: BLE001 - any unreadable file: name it, try the one before
            problem = f"{path}: {type(error).__name__}: {error}"
            problems.append(problem)
            warn(f"load_checkpoint: auto: skipping {problem}")
    return None, None, problems


# -- the writer process ---------------------------------------------------------------------------------------
@dataclasses.dataclass
class WriterSpec:
    """What the writer process needs, besides the shared networks and replay memory."""
    checkpoint_path: str
    keep: int
    algorithm_name: str
    model_config: Dict[str, Any]
    reinforcement: bool
    avoid_cpus: Sequence[int] = ()
    """The actors' cores (``actors.cpus``): the writer is a child of the pinned node and would inherit them."""


def writer_loop(spec: WriterSpec, algorithm, replay, connection) -> None:
    """Body of the checkpoint writer process.

    Commands on ``connection``: ``("snapshot", meta)`` copies the networks and the replay memory now (the node
    holds the learners meanwhile) and answers ``("snapshotted", None)``; the file is then written by the
    disk thread, which answers ``("written", (path, seconds, bytes))`` or ``("failed", message)``.
    ``("stop", None)`` ends the process.
    """
    from tf_node.core.affinity import die_with_parent, online_cpus, pin_to_cpus

    die_with_parent()  # a writer whose node was killed with SIGKILL must not live on
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C reaches the group; the node stops us itself

    # Off the actors' cores: preempted there while holding the replay memory's lock, the writer would make an
    # actor wait for it once its backlog is full.
    others = sorted(online_cpus() - set(spec.avoid_cpus))
    pin_to_cpus(others or sorted(online_cpus()))
    torch.set_num_threads(1)
    jobs: "queue.Queue[Optional[Dict[str, Any]]]" = queue.Queue()
    send_lock = threading.Lock()

    def send(message) -> None:
        with send_lock:
            connection.send(message)

    def disk() -> None:
        try:
            os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), 10)
        except (OSError, AttributeError):
            pass
        sequence = next_auto_sequence(spec.checkpoint_path)
        while True:
            state = jobs.get()
            if state is None:
                return
            started = time.monotonic()
            try:
                folder = os.path.dirname(os.path.abspath(spec.checkpoint_path))
                temporary = os.path.join(folder, f".auto-{sequence:06d}.pt")
                crc = write_atomically(state, temporary)
                path = auto_path(spec.checkpoint_path, sequence, crc)
                os.replace(temporary, path)
                sequence += 1
                rotate(spec.checkpoint_path, spec.keep)
                send(("written", (path, time.monotonic() - started, os.path.getsize(path))))
            except Exception as error:  # noqa: BLE001 - a full disk: reported, the next period tries again
                send(("failed", f"{type(error).__name__}: {error}"))

    thread = threading.Thread(target=disk, name="tf_node-checkpoint-disk", daemon=True)
    thread.start()
    send(("ready", None))
    while True:
        try:
            command, meta = connection.recv()
        except EOFError:  # the node is gone (kill -9): stop quietly, a traceback read like a second fault
            break
        if command == "stop":
            break
        if command != "snapshot":
            send(("failed", f"unknown command {command!r}"))
            continue
        try:
            # Only the networks need the learners held; the learner states are packed snapshots already and
            # the replay memory has its own lock, so both are copied after the learners go on.
            networks = algorithm.state_dict() if spec.reinforcement else None
            state = checkpoint_state(spec.algorithm_name, spec.model_config, algorithm.policy, networks,
                                     [], {}, meta["parameter_version"], meta["actor_steps"])
        except Exception as error:  # noqa: BLE001
            send(("failed", f"snapshot: {type(error).__name__}: {error}"))
            continue
        send(("snapshotted", None))
        try:
            state["learners"] = [unpack_state(packed, clone=True) for packed in meta["learners"]]
            state["replay"] = replay.state_dict()
        except Exception as error:  # noqa: BLE001
            send(("failed", f"snapshot: {type(error).__name__}: {error}"))
            continue
        jobs.put(state)
    jobs.put(None)
    thread.join()


class AutoCheckpointer:
    """The node side of the automatic checkpoints: a thread that, every ``every_s`` seconds, holds the learners,
    collects their optimizer states, has the writer process snapshot, lets the learners go, and waits for the
    file. ``hold`` is a context manager (the learner pool's ``held``), ``learner_states()`` the optimizer
    states, ``meta()`` the parameter version and actor steps; ``on_written(path, states)`` gets each file.
    Starts the writer process at the first checkpoint, so a short run never pays for its spawn."""

    def __init__(self, spec: WriterSpec, every_s: float, algorithm, replay, context, hold, learner_states,
                 meta: Callable[[], Dict[str, int]], log: Callable[[str], None], warn: Callable[[str], None],
                 on_written: Callable[[str, List[Dict[str, Any]]], None], lock: Optional[threading.Lock] = None):
        self.spec = spec
        self.every_s = every_s
        self.algorithm = algorithm
        self.replay = replay
        self.context = context
        self.hold = hold
        self.learner_states = learner_states
        self.meta = meta
        self.log = log
        self.warn = warn
        self.on_written = on_written
        self.lock = lock or threading.Lock()
        self.written = 0
        self.failed = 0
        self.last_path = ""
        self.last_seconds = 0.0
        self.last_hold_s = 0.0
        self._process = None
        self._connection = None
        self._stop = threading.Event()
        self._now = threading.Event()
        self._thread = threading.Thread(target=self._run, name="tf_node-checkpoints", daemon=True)

    def start(self) -> None:
        self._thread.start()

    def request(self) -> None:
        """Write one now (the soak's and the tests' trigger); the period restarts from it."""
        self._now.set()

    def _spawn(self) -> None:
        from tf_node.core.forkserver import preloaded_context

        # From the learners' forkserver where there is one: its children ignore Ctrl-C from their first
        # instruction (the server does) and import nothing again. A spawned writer took SIGINT for the seconds
        # it imported torch, before writer_loop ignores it: roslaunch's SIGINT to the node's process group then
        # killed it with a traceback, and the node's stop waited 10 s for the dead writer's hello.
        for context in (preloaded_context(), self.context):
            if context is None:
                continue
            mine, theirs = context.Pipe()
            process = context.Process(target=writer_loop, args=(self.spec, self.algorithm, self.replay, theirs),
                                      name="tf_node-checkpoint-writer", daemon=True)
            try:
                process.start()
                break
            except Exception:  # noqa: BLE001 - no forkserver after all, or its server is gone: spawn
                if context is self.context:
                    raise
        self._process, self._connection = process, mine
        self._receive(("ready",), 120.0)  # ends early if the writer exits while starting, or the node stops

    def _receive(self, expected: Tuple[str, ...], timeout: float):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and not self._stop.is_set():
            if not self._process.is_alive():
                raise RuntimeError(f"the checkpoint writer process died (exit code {self._process.exitcode})")
            if self._connection.poll(0.2):
                kind, value = self._connection.recv()
                if kind in expected or kind == "failed":
                    return kind, value
        if self._stop.is_set():
            raise RuntimeError(f"the node stopped while waiting for the checkpoint writer's {'/'.join(expected)}")
        raise TimeoutError(f"no {'/'.join(expected)} from the checkpoint writer within {timeout:.0f} s")

    def checkpoint_once(self) -> Optional[str]:
        if self._process is None or not self._process.is_alive():
            self._spawn()
        with self.lock:
            started = time.monotonic()
            with self.hold():
                states = self.learner_states()  # packed snapshots (pack_state): one descriptor each
                self._connection.send(("snapshot", dict(self.meta(), learners=states)))
                kind, value = self._receive(("snapshotted",), 120.0)
            self.last_hold_s = time.monotonic() - started
        if kind == "failed":
            raise RuntimeError(value)
        kind, value = self._receive(("written",), 600.0)
        if kind == "failed":
            raise RuntimeError(value)
        path, seconds, size = value
        self.written += 1
        self.last_path, self.last_seconds = path, seconds
        self.on_written(path, [unpack_state(packed) for packed in states])
        return path

    def _run(self) -> None:
        while not self._stop.is_set():
            self._now.wait(self.every_s)
            if self._stop.is_set():
                break
            self._now.clear()
            try:
                path = self.checkpoint_once()
                self.log(f"checkpoint: {path} ({self.last_seconds:.2f} s, learners held {self.last_hold_s * 1000:.0f} ms)")
            except Exception as error:  # noqa: BLE001 - e.g. a learner restarting: the next period tries again
                self.failed += 1
                self.warn(f"checkpoint: automatic checkpoint failed: {type(error).__name__}: {error}")

    def stop(self, timeout: float = 10.0) -> None:
        self._stop.set()
        self._now.set()
        self._thread.join(timeout)
        if self._process is not None:
            try:
                self._connection.send(("stop", None))  # a writer still starting reads it after its hello
            except (OSError, ValueError):
                pass
            self._process.join(timeout)
            if self._process.is_alive():
                self._process.terminate()

    def stats(self) -> Dict[str, Any]:
        return {"written": self.written, "failed": self.failed, "last_path": self.last_path,
                "last_seconds": self.last_seconds, "last_hold_s": self.last_hold_s}
