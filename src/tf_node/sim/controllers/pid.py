"""control_toolbox::Pid, ROS-free: the loop inside the effort and velocity controllers.

    pid = Pid.from_params(params.sub("gains").sub("joint1"))   # p required; i, d, i_clamp default 0
    effort = pid.compute(error, error_dot, dt)                  # p e + clamp(i * integral) + d e_dot

As control_toolbox (without antiwindup) the integral of the error grows unbounded and the *term* ``i * integral``
is clamped to [i_clamp_min, i_clamp_max]; so an ``i`` gain without an ``i_clamp`` does nothing, in ROS as here.
With ``antiwindup`` the integral itself is kept inside the bounds divided by |i|, so it unwinds at once when
the error changes sign.
"""
from __future__ import annotations

import math
from typing import Optional

from ..params import Params


class Pid:
    """One PID loop with control_toolbox's gains and integral clamp."""

    def __init__(self, p: float, i: float = 0.0, d: float = 0.0, i_clamp: float = 0.0,
                 i_clamp_min: Optional[float] = None, i_clamp_max: Optional[float] = None,
                 antiwindup: bool = False):
        self.p, self.i, self.d = float(p), float(i), float(d)
        self.i_max = abs(float(i_clamp)) if i_clamp_max is None else abs(float(i_clamp_max))
        """Upper bound of the integral term (>= 0, as control_toolbox makes it)."""
        self.i_min = -abs(float(i_clamp)) if i_clamp_min is None else -abs(float(i_clamp_min))
        """Lower bound of the integral term (<= 0)."""
        self.antiwindup = bool(antiwindup)
        self.reset()

    @classmethod
    def from_params(cls, params: Params) -> "Pid":
        """From a ``gains/<joint>`` (or ``pid``) mapping; a missing ``p`` is an error naming the key."""
        gains = {key: params.get(key, float, 0.0) for key in ("i", "d", "i_clamp")}
        bounds = {key: params.get(key, float) for key in ("i_clamp_min", "i_clamp_max") if params.has(key)}
        return cls(params.get("p", float), antiwindup=params.get("antiwindup", bool, False), **gains, **bounds)

    def reset(self) -> None:
        """Forget the integral and the last error (a controller starting)."""
        self.integral = 0.0
        """The integral of the error, error x seconds."""
        self.last_error = 0.0
        self.last_command = 0.0

    def compute(self, error: float, error_dot: float, dt: float) -> float:
        """The command for ``error`` (setpoint - measured) and its rate over a step of ``dt`` seconds. A zero
        step or a non-finite error gives 0 and leaves the state alone (control_toolbox's computeCommand)."""
        if dt <= 0.0 or not math.isfinite(error) or not math.isfinite(error_dot):
            return 0.0
        self.integral += dt * error
        if self.antiwindup and self.i != 0.0:
            self.integral = min(max(self.integral, self.i_min / abs(self.i)), self.i_max / abs(self.i))
        i_term = self.i * self.integral
        if not self.antiwindup:
            i_term = min(max(i_term, self.i_min), self.i_max)
        self.last_command = self.p * error + i_term + self.d * error_dot
        return self.last_command

    def compute_from_error(self, error: float, dt: float) -> float:
        """``compute`` with the error's rate taken as its change since the last call over ``dt`` (the
        single-joint controllers' loop, which has no desired velocity; the first call after ``reset`` counts
        from an error of 0, as control_toolbox does)."""
        if dt <= 0.0 or not math.isfinite(error):
            return 0.0
        error_dot = (error - self.last_error) / dt
        self.last_error = error
        return self.compute(error, error_dot, dt)
