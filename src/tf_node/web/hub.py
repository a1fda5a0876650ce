"""What the page shows, gathered from tf_node's topics: plot series, TF errors, status, log, the world.

ROS-free: the ROS side (:mod:`tf_node.web.node`) calls the ``on_*`` methods from rospy's callback threads;
each websocket asks :meth:`Hub.since` for what changed after the last event it sent. Every change is one
numbered event in a bounded list, so the rospy threads never wait on a slow browser and a browser that
fell behind gets a fresh snapshot instead.
"""
from __future__ import annotations

import collections
import dataclasses
import os
import re
import threading
import time
from typing import Any, Callable, Deque, Dict, Iterable, List, Optional, Tuple

SERIES = ("loss", "test_loss", "replay_size", "parameter_version", "loop_median_ms", "loop_p99_ms",
          "updates_per_s", "episode_return", "success_rate")
"""The plots: tf_node's ~loss, ~test_loss, ~replay_size, ~parameter_version, actor 0's ~actor_timing loop
median and p99, the learners' summed ~learner_stats updates/s, and with an RL rule ~episode_return and
~success_rate (the last evaluation's)."""


def flawed_label(file: str, function: str, line: int, kind: str, message: str) -> str:
    """The text tf_node lists in ``NodeStatus.flawed`` for a record: ``str(FlawedRecord)``, rebuilt here so
    that this module needs no torch (test_web_hub checks the two agree)."""
    where = os.path.basename(file) + (f":{line}" if line else "")
    name = f" {function}()" if function else ""
    return f"{where}{name}: {kind} error: {message}"


@dataclasses.dataclass
class TfErrorEntry:
    name: str
    """The file's entry in transfer.files."""
    function: str
    line: int
    offset: int
    kind: str
    severity: str
    message: str
    label: str
    received: float
    """Wall time it arrived (monotonic)."""
    confirmed: bool = False
    """Listed by a ~status since it arrived."""

    def public(self) -> Dict[str, Any]:
        return {"file": self.name, "function": self.function, "line": self.line, "offset": self.offset,
                "kind": self.kind, "severity": self.severity, "message": self.message}


LABEL = re.compile(r"^(?P<base>[^:]+)(?::(?P<line>\d+))?(?: (?P<function>\w+)\(\))?: (?P<kind>\w+) error: "
                   r"(?P<message>.*)$", re.DOTALL)
"""A :func:`flawed_label` taken apart."""


class Hub:
    UNCONFIRMED_GRACE_S = 3.0
    """A TF error that no ~status has listed yet survives statuses for this long: ~status and ~tf_errors
    come over two connections, so a status computed before the error was recorded may arrive after it."""

    def __init__(self, name_of: Callable[[str], str], max_points: int = 600, max_events: int = 4000,
                 max_log: int = 400, max_path: int = 3000, clock: Callable[[], float] = time.monotonic,
                 wall: Callable[[], float] = time.time,
                 names_by_base: Callable[[str], List[str]] = lambda base: []):
        """``name_of(path)``: the page's name of a file tf_node reports ('' if not the page's);
        ``names_by_base(base name)``: the page's files of that base name (``~status`` lists only those)."""
        self._name_of = name_of
        self._names_by_base = names_by_base
        self._clock, self._wall = clock, wall
        self._lock = threading.Lock()
        self._seq = 0
        self._events: Deque[Tuple[int, Dict[str, Any]]] = collections.deque(maxlen=max_events)
        self._series: Dict[str, Deque[Tuple[float, float]]] = {
            name: collections.deque(maxlen=max_points) for name in SERIES}
        self._errors: Dict[Tuple[str, str, str], TfErrorEntry] = {}
        self._log: Deque[Dict[str, Any]] = collections.deque(maxlen=max_log)
        self._path: Deque[Tuple[float, float]] = collections.deque(maxlen=max_path)
        self._status: Dict[str, Any] = {}
        self._camera: Optional[Tuple[int, int, bytes]] = None
        self._camera_stamp = 0.0
        self.world: Dict[str, Any] = {}
        """Static facts of the page: which panels exist, the limit cycle's points (set by the node)."""
        self._ros: Dict[str, Any] = {"alive": True, "reason": ""}

    # -- the ROS side ----------------------------------------------------------------------------------------
    def _emit(self, event: Dict[str, Any]) -> None:  # with the lock held
        self._seq += 1
        self._events.append((self._seq, event))

    def on_value(self, series: str, value: float) -> None:
        if series not in self._series:
            raise KeyError(f"unknown series {series!r} (known: {', '.join(SERIES)})")
        point = (round(self._wall(), 3), float(value))
        with self._lock:
            self._series[series].append(point)
            self._emit({"type": "point", "series": series, "t": point[0], "v": point[1]})

    def on_tf_error(self, file: str, function: str, line: int, offset: int, kind: str, severity: str,
                    message: str) -> None:
        name = self._name_of(file)
        if not name:
            return  # a file the page does not edit (not in transfer.files): the log still shows it
        entry = TfErrorEntry(name, function, line, offset, kind, severity, message,
                             flawed_label(file, function, line, kind, message), self._clock())
        with self._lock:
            self._errors[(name, function, kind)] = entry
            self._emit_errors()

    def on_status(self, status: Dict[str, Any]) -> None:
        """``status``: NodeStatus's fields as a dict. Its ``flawed`` decides which markers stay: a confirmed
        error no longer listed has been fixed (or replaced by the file's next error). A listed error the hub
        has no record of (it failed before the page started: ``~tf_errors`` latches only the last record)
        becomes a marker from the listed text."""
        listed = set(status.get("flawed", []))
        now = self._clock()
        with self._lock:
            changed = False
            for key, entry in list(self._errors.items()):
                if entry.label in listed:
                    entry.confirmed = True
                elif entry.confirmed or now - entry.received > self.UNCONFIRMED_GRACE_S:
                    del self._errors[key]
                    changed = True
            known = {entry.label for entry in self._errors.values()}
            for label in listed - known:
                entry = self._entry_from_label(label, now)
                if entry is not None and (entry.name, entry.function, entry.kind) not in self._errors:
                    self._errors[(entry.name, entry.function, entry.kind)] = entry
                    changed = True
            if changed:
                self._emit_errors()
            if status != self._status:
                self._status = dict(status)
                self._emit({"type": "status", "status": self._status})

    def _entry_from_label(self, label: str, now: float) -> Optional[TfErrorEntry]:
        """Parse a :func:`flawed_label`; None when it names no file of the page, or two (same base name)."""
        match = LABEL.match(label)
        if match is None:
            return None
        names = self._names_by_base(match["base"])
        if len(names) != 1:
            return None
        return TfErrorEntry(names[0], match["function"] or "", int(match["line"] or 0), 0, match["kind"], "error",
                            match["message"], label, now, confirmed=True)

    def _emit_errors(self) -> None:  # with the lock held
        self._emit({"type": "errors", "errors": self._error_list()})

    def _error_list(self) -> List[Dict[str, Any]]:
        return [e.public() for e in sorted(self._errors.values(), key=lambda e: (e.name, e.line))]

    def on_log(self, level: str, node: str, text: str, stamp: float) -> None:
        line = {"level": level, "node": node, "text": text, "t": round(stamp, 3)}
        with self._lock:
            self._log.append(line)
            self._emit({"type": "log", "line": line})

    PATH_STEP_M = 0.02
    """The top view keeps a new point only this far from the last: a 50 Hz odometry needs far fewer."""

    def on_pose(self, x: float, y: float) -> None:
        with self._lock:
            if self._path:
                last = self._path[-1]
                if (x - last[0]) ** 2 + (y - last[1]) ** 2 < self.PATH_STEP_M ** 2:
                    return
            point = (round(x, 4), round(y, 4))
            self._path.append(point)
            self._emit({"type": "pose", "p": point})

    def on_ros_down(self, reason: str) -> None:
        """The page's ROS side has shut down (rospy's shutdown: the master gave its node name to another node,
        ``rosnode kill``, the end): what the page shows is frozen from now on, and the page says so."""
        with self._lock:
            if self._ros["alive"]:
                self._ros = {"alive": False, "reason": reason or "rospy shut down"}
                self._emit({"type": "ros", "ros": dict(self._ros)})

    def ros(self) -> Dict[str, Any]:
        with self._lock:
            return dict(self._ros)

    def on_camera(self, width: int, height: int, rgb: bytes) -> None:
        """The newest camera frame (rgb8 rows); encoded only when the page asks for it."""
        with self._lock:
            self._camera = (width, height, rgb)
            self._camera_stamp = self._wall()

    # -- the page's side ---------------------------------------------------------------------------------------
    def camera(self) -> Optional[Tuple[int, int, bytes]]:
        with self._lock:
            return self._camera

    def errors(self) -> List[Dict[str, Any]]:
        with self._lock:
            return self._error_list()

    def snapshot(self) -> Tuple[int, Dict[str, Any]]:
        with self._lock:
            return self._seq, {
                "type": "snapshot",
                "series": {name: [[p[0] for p in points], [p[1] for p in points]]
                           for name, points in self._series.items()},
                "errors": self._error_list(), "status": self._status, "log": list(self._log),
                "path": list(self._path), "world": self.world, "ros": dict(self._ros)}

    def since(self, seq: int) -> Tuple[int, List[Dict[str, Any]]]:
        """The events after ``seq`` and the new cursor; a snapshot when some of them were dropped."""
        with self._lock:
            if seq == self._seq:
                return seq, []
            oldest = self._events[0][0] if self._events else self._seq + 1
            if seq + 1 >= oldest:
                return self._seq, [event for number, event in self._events if number > seq]
        latest, snapshot = self.snapshot()
        return latest, [snapshot]


def status_dict(fields: Iterable[Tuple[str, Any]]) -> Dict[str, Any]:
    """A NodeStatus's slots as plain JSON values (lists for arrays)."""
    return {k: (list(v) if isinstance(v, (list, tuple)) else v) for k, v in fields}
