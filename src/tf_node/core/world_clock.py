"""Where a real-time world's stamps sit on a local clock: the node's ``time.perf_counter`` online, a bag's
record time offline.

A real-time world advances its sim time with the wall clock, so ``local - stamp`` of the states it publishes
is its offset plus how late each one came (the world's loop, the transport, a busy reader). The smallest
value over the latest states is the offset of a state that came at once: ``stamp + offset`` is when a state
was published, ``local - offset`` the world's time at a local moment. A lockstep or fast world's stamps do
not follow the local clock; there both answers are None and callers keep to what they had.

Two users, one rule each: the RL actor skips the states a real-time world published while an episode's reset
ran (:class:`~tf_node.core.rl_actor.RlActor`), and the bag conversion places a state recorded late back at
its stamp (:mod:`tf_node.data.bags`). Nothing here needs ROS.
"""
from __future__ import annotations

import collections
from typing import Deque, Optional, Tuple


class WorldClock:
    """The offset between a world's stamps and a local clock, judged over the latest ``window`` states."""

    def __init__(self, window: int = 50, min_states: int = 5, tolerance: float = 0.05):
        self.min_states = int(min_states)
        self.tolerance = float(tolerance)
        """Stamps that advance within this fraction of the local clock are a real-time world's."""
        self._timeline: Deque[Tuple[float, float]] = collections.deque(maxlen=int(window))

    def observe(self, local: float, stamp: Optional[float]) -> None:
        """A state stamped ``stamp`` seen at ``local``; repeats and states from before a reset are left out."""
        if stamp is not None and (not self._timeline or stamp > self._timeline[-1][1]):
            self._timeline.append((local, stamp))

    def offset(self) -> Optional[float]:
        """``local - stamp`` of the quickest of the latest states, or None if the stamps do not follow the
        local clock (too few states, a lockstep or fast world, a paused one).

        Judged by the quickest state of each half of the window: a real-time world's quickest states keep one
        offset, while any other world's drift by its speed against the clock. One state that came late (the
        first callback of a process, a busy reader) moves neither minimum, where it would tilt a slope taken
        from the first and last state."""
        timeline = self._timeline
        if len(timeline) < self.min_states:
            return None
        delays = [local - stamp for local, stamp in timeline]
        half = len(delays) // 2
        early, late = min(delays[:half]), min(delays[half:])
        between = timeline[-1][0] - timeline[0][0]
        if between <= 0.0 or abs(late - early) > self.tolerance * between / 2.0:
            return None
        return min(early, late)

    def published(self, stamp: float) -> Optional[float]:
        """When the state stamped ``stamp`` was published, on the local clock (None: not a real-time world)."""
        offset = self.offset()
        return None if offset is None else stamp + offset

    def stamp_at(self, local: float) -> Optional[float]:
        """The world's time at the local moment ``local`` (None: not a real-time world). A state stamped later
        was published after that moment, to within the quickest delivery."""
        offset = self.offset()
        return None if offset is None else local - offset
