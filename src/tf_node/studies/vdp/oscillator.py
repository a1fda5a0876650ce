"""The Van der Pol oscillator in Lienard form (thesis equation 3.1), its limit cycle and distances to it.

    x' = mu * (x - x**3 / 3 - y)
    y' = x / mu

All functions take and return numpy arrays; positions are metres in the world (odom) frame.
"""
from __future__ import annotations

import functools
from typing import Tuple

import numpy as np


def field(position: np.ndarray, mu: float = 1.0) -> np.ndarray:
    """Oscillator velocity (3.1) at ``position`` (shape ``[..., 2]``); same shape as the input."""
    position = np.asarray(position, dtype=np.float64)
    x, y = position[..., 0], position[..., 1]
    return np.stack([mu * (x - x ** 3 / 3.0 - y), x / mu], axis=-1)


def field_xy(x: float, y: float, mu: float = 1.0) -> Tuple[float, float]:
    """:func:`field` at one position, in plain floats: the supervisor TF's form, called once per message
    (2 us against numpy's 25 us for one position; reading a recording runs it for every sample)."""
    return mu * (x - x ** 3 / 3.0 - y), x / mu


def rk4_step(position: np.ndarray, dt: float, mu: float = 1.0) -> np.ndarray:
    """One classical Runge-Kutta step of the field from ``position``."""
    k1 = field(position, mu)
    k2 = field(position + 0.5 * dt * k1, mu)
    k3 = field(position + 0.5 * dt * k2, mu)
    k4 = field(position + dt * k3, mu)
    return position + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


def integrate(start: np.ndarray, duration: float, dt: float = 0.01, mu: float = 1.0) -> np.ndarray:
    """Trajectory of the exact field from ``start`` over ``duration`` seconds: ``[steps + 1, 2]``."""
    steps = int(round(duration / dt))
    trajectory = np.empty((steps + 1, 2))
    trajectory[0] = start
    for i in range(steps):
        trajectory[i + 1] = rk4_step(trajectory[i], dt, mu)
    return trajectory


@functools.lru_cache(maxsize=8)
def _limit_cycle(mu: float, dt: float, settle: float) -> np.ndarray:
    position = np.array([0.5, 0.0])
    for _ in range(int(settle / dt)):
        position = rk4_step(position, dt, mu)
    points = [position]
    crossed = 0
    for _ in range(int(200.0 / dt)):
        previous, position = position, rk4_step(position, dt, mu)
        points.append(position)
        if previous[1] < 0.0 <= position[1] and position[0] > 0.0:
            crossed += 1
            if crossed == 1:
                points = [position]
            else:
                break
    else:  # pragma: no cover - the cycle of any mu > 0 closes well within 200 s
        raise RuntimeError(f"no closed orbit found for mu={mu}")
    cycle = np.array(points)
    cycle[-1] = cycle[0]
    cycle.setflags(write=False)
    return cycle


def limit_cycle(mu: float = 1.0, dt: float = 0.002, settle: float = 40.0) -> np.ndarray:
    """The limit cycle as a closed polyline ``[n, 2]`` (first point repeated last), read-only and cached.

    Integrates (RK4, step ``dt``) from (0.5, 0) for ``settle`` seconds so that the transient has died out,
    then records one period between two crossings of the positive x half-axis (y turning positive).
    """
    return _limit_cycle(float(mu), float(dt), float(settle))


def distance_to_polyline(points: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """Shortest distance from each of ``points`` (``[..., 2]``) to the segments of ``polyline`` (``[n, 2]``)."""
    points = np.asarray(points, dtype=np.float64)
    flat = points.reshape(-1, 2)
    a, b = polyline[:-1], polyline[1:]
    ab = b - a
    length2 = np.maximum((ab ** 2).sum(axis=1), 1e-18)
    distances = np.empty(len(flat))
    for begin in range(0, len(flat), 256):  # chunks of points, vectorised over points and segments
        p = flat[begin:begin + 256, None, :]
        t = np.clip(((p - a) * ab).sum(axis=-1) / length2, 0.0, 1.0)
        nearest = a + t[..., None] * ab
        distances[begin:begin + 256] = np.sqrt(((nearest - p) ** 2).sum(axis=-1)).min(axis=1)
    return distances.reshape(points.shape[:-1])


def cycle_extent(cycle: np.ndarray) -> Tuple[float, float]:
    """Largest |x| and |y| on the cycle (for plots and tests)."""
    return float(np.abs(cycle[:, 0]).max()), float(np.abs(cycle[:, 1]).max())
