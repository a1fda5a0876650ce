"""Publishing at a rate in sim time, as ros_control's controllers do: due one period after the last publication.

    rate = PublishRate(params.get("publish_rate", float, 50.0), "publish_rate", params)
    rate.start(now)
    if rate.due(now): ...publish

``due`` is asked once per control period, not every physics step, and sim times are sums of steps: a rate
equal to the control rate must be due on every call, so "due" forgives a nanosecond of rounding (ros_control's
strict ``last + period < time`` would skip every other one). When the calls come slower than the rate it is due
on every call, without a burst to catch up.
"""
from __future__ import annotations

from typing import Optional

from ..params import Params

_ROUNDING = 1e-9
"""Seconds of sim-time rounding forgiven (sums of 1 ms steps drift by about 1e-15 s per step)."""


class PublishRate:
    """Due every 1 / ``hz`` seconds of sim time; ``hz`` = 0 is never."""

    def __init__(self, hz: float, key: str = "publish_rate", params: Optional[Params] = None):
        if not hz >= 0.0:
            problem = f"must be >= 0 Hz (0: do not publish), got {hz!r}"
            raise params.error(key, problem) if params is not None else ValueError(f"{key}: {problem}")
        self.hz = float(hz)
        self.last = 0.0

    def start(self, now: float) -> None:
        self.last = now

    def due(self, now: float) -> bool:
        if self.hz <= 0.0:
            return False
        period = 1.0 / self.hz
        if now + _ROUNDING < self.last + period:
            return False
        self.last += period
        if self.last + period <= now:  # called slower than the rate: no burst of catching up
            self.last = now
        return True
