"""Pairing a world state with its supervising signal, the two arriving on different topics.

Stamped messages pair by header stamp (within ``slop`` seconds), like message_filters'
ApproximateTimeSynchronizer; either may arrive first. Messages without a header pair by arrival: a target
goes with the latest unpaired world state that arrived at most ``window`` seconds earlier, or, if it came
first (the two topics have their own receive threads), with the next world state within ``window``.
"""
from __future__ import annotations

import collections
import threading
import time
from typing import Any, Deque, Optional, Tuple

Inputs = Tuple[Any, ...]


class Pairer:
    def __init__(self, slop: float = 0.0, window: float = 1.0, depth: int = 64, clock=time.monotonic):
        self.slop = slop
        self.window = window
        self.clock = clock
        self._states: Deque[list] = collections.deque(maxlen=depth)   # [stamp, arrival, inputs]
        self._targets: Deque[list] = collections.deque(maxlen=depth)  # [stamp, arrival, target]
        self._lock = threading.Lock()

    def add_state(self, stamp: Optional[float], inputs: Inputs) -> Optional[Tuple[Inputs, Any]]:
        """Register a world state; returns (inputs, target) if its target was already waiting."""
        with self._lock:
            now = self.clock()
            for i, (target_stamp, arrival, target) in enumerate(self._targets):
                if stamp is None and target_stamp is None and now - arrival <= self.window:
                    self._targets.clear()
                    return inputs, target
                if stamp is not None and target_stamp is not None and abs(target_stamp - stamp) <= self.slop:
                    del self._targets[i]
                    return inputs, target
            self._states.append([stamp, now, inputs])
            return None

    def add_target(self, stamp: Optional[float], target: Any) -> Optional[Tuple[Inputs, Any]]:
        """Register a supervising signal; returns (inputs, target) when it found its world state."""
        with self._lock:
            now = self.clock()
            if stamp is None:
                while self._states:
                    state_stamp, arrival, inputs = self._states.pop()
                    if state_stamp is None and now - arrival <= self.window:
                        self._states.clear()  # older unpaired states can no longer be matched
                        return inputs, target
                self._targets.append([None, now, target])
                return None
            for i, (state_stamp, _, inputs) in enumerate(self._states):
                if state_stamp is not None and abs(state_stamp - stamp) <= self.slop:
                    del self._states[i]
                    return inputs, target
            self._targets.append([stamp, now, target])
            return None
