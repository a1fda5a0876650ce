"""What the benchmark is judged against: the thesis's figures, the targets, and the key configuration's checks.

The key configuration (3x50, one process learner, no variant) is measured in the sweep and again, spread over
the run; :func:`repeat_checks` gives its verdict over all those measurements, :func:`fastest_floor_ratio` the
conservative reading reported beside it.
"""
from __future__ import annotations

from typing import Any, Dict, List

import numpy as np

# The thesis's figures (section 5, NVIDIA TITAN GPU, one actor and one learner).
THESIS = {"actor_loop_ms": {"mean": 1.0, "max": 5.0}, "min_iteration_ms": 1.0, "rate_hz": 500,
          "widths": [25, 500], "depths": [1, 20], "largest_params": 5e6}
TARGETS = {"actor_loop_median_ms": 0.25, "actor_loop_p99_ms": 1.0, "actor_loop_max_ms": 5.0,
           "roundtrip_ratio": 1.5, "learner_fraction": 0.70}


def key_of(result: Dict[str, Any]) -> Dict[str, Any]:
    """The sweep's measurement of the key configuration: 3x50, one process learner, no variant."""
    return next(c for c in result["configs"] if c["width"] == 50 and c["depth"] == 3
                and c["learner_mode"] == "process" and c.get("variant", "default") == "default")


def target_of(name: str, targets: Dict[str, float] = TARGETS) -> float:
    """The target of a key check (both round-trip ratios have the one ratio target)."""
    return targets["roundtrip_ratio" if name.startswith("roundtrip_ratio") else name]


def judged(name: str, value: float) -> List[Any]:
    """``[value, met]``: the learner fraction is a floor, every other figure a ceiling."""
    target = target_of(name)
    return [value, value >= target if name == "learner_fraction" else value <= target]


def key_figures(entry: Dict[str, Any]) -> Dict[str, float]:
    """The figures the targets judge, of one measurement of the key configuration."""
    loop = entry["actor_loop_ms"]
    return {"actor_loop_median_ms": loop["median"], "actor_loop_p99_ms": loop["p99"],
            "actor_loop_max_ms": loop["max"], "roundtrip_ratio": entry["roundtrip_ratio"],
            "roundtrip_ratio_placed": entry["roundtrip_ratio_placed"],
            "roundtrip_ratio_forward_echo": entry["roundtrip_ratio_forward_echo"],
            "learner_fraction": entry["learner_updates_per_s"] / entry["bare_learner_updates_per_s"]}


def key_checks(entry: Dict[str, Any]) -> Dict[str, Any]:
    return {name: judged(name, value) for name, value in key_figures(entry).items()}


def repeat_checks(entries: List[Dict[str, Any]]) -> Dict[str, Any]:
    """The key configuration's verdict over all its measurements in one run: the median of each figure, except
    the actor loop's maximum, which is the largest of them all."""
    per = [key_figures(e) for e in entries]
    checks = {}
    for name in per[0]:
        values = [p[name] for p in per]
        checks[name] = judged(name, float(np.max(values)) if name == "actor_loop_max_ms" else float(np.median(values)))
    checks["measurements"] = len(entries)
    return checks


def fastest_floor_ratio(keys: List[Dict[str, Any]], everything: List[Dict[str, Any]]) -> Dict[str, float]:
    """A conservative reading of the ratio, reported beside the check: the key configuration's round-trip
    median (median over its measurements) against the fastest rospy floor measured anywhere in the run, as if
    the machine had been in its fastest state throughout the key measurements."""
    roundtrip = float(np.median([k["roundtrip_ms"]["median"] for k in keys]))
    forward = float(np.median([k["floor_forward_ms"]["median"] for k in keys]))
    fastest = min(min(c["floor_rospy_roundtrip_ms"]["median"], c["floor_rospy_placed_roundtrip_ms"]["median"])
                  for c in everything)
    return {"roundtrip_median_ms": roundtrip, "fastest_rospy_floor_ms": fastest, "forward_floor_ms": forward,
            "ratio": roundtrip / (fastest + forward)}
