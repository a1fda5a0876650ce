"""Episodes of an RL actor: what a transfer function learns about the episode it runs in, how one ends,
and the statistics of finished episodes and evaluations.

An :class:`Episode` is handed to every transfer function that has a parameter named ``episode``: the reset
TF stores the episode's goal in ``episode.data``, and the world-state and reward TFs read it there. An
``@episode_end`` TF returns :func:`terminal` (the episode's last state: no bootstrap from it), :func:`time_limit`
(the episode is cut, the state is not terminal: the learner bootstraps), or None to go on.
"""
from __future__ import annotations

import collections
import dataclasses
import math
import threading
from typing import TYPE_CHECKING, Any, Deque, Dict, List, Optional

import numpy as np

if TYPE_CHECKING:
    import torch


@dataclasses.dataclass(frozen=True)
class EpisodeEnd:
    terminal: bool
    """True: the state is terminal, its value is 0 (no bootstrap). False: a time limit, bootstrap."""
    success: bool = False
    """Counted in the success rate of training and evaluation episodes."""


def terminal(success: bool = False) -> EpisodeEnd:
    """The episode ends in a terminal state (reached the goal, fell over): the learner does not bootstrap."""
    return EpisodeEnd(True, bool(success))


def time_limit(success: bool = False) -> EpisodeEnd:
    """The episode is cut by a time limit: the state is not terminal, the learner bootstraps from it."""
    return EpisodeEnd(False, bool(success))


def as_episode_end(value: Any) -> Optional[EpisodeEnd]:
    """What an ``@episode_end`` TF returned, normalised: None/False go on, True is :func:`terminal`, the
    strings ``"terminal"``, ``"success"`` and ``"time_limit"`` name the three ends."""
    if value is None or value is False:
        return None
    if value is True:
        return terminal()
    if isinstance(value, EpisodeEnd):
        return value
    if isinstance(value, str) and value in _NAMED:
        return _NAMED[value]
    raise TypeError(f"returned {value!r}; return terminal(...), time_limit(...), None, or one of {sorted(_NAMED)}")


_NAMED = {"terminal": terminal(), "success": terminal(success=True), "time_limit": time_limit()}


@dataclasses.dataclass
class Episode:
    """One actor's current episode, as its transfer functions see it."""

    actor: int
    """Index of the actor (its world)."""
    rng: np.random.Generator
    """Seeded per actor from the experiment's seed: draw goals and start poses from it."""
    number: int = 0
    """Episodes this actor has started (the first is 1)."""
    step: int = 0
    """Actor steps taken in this episode."""
    evaluation: bool = False
    """True in an evaluation episode (deterministic actions, transitions not stored)."""
    eval_index: int = -1
    """In an evaluation, which of its ``episodes.eval_episodes`` episodes this is: set up held-out goal i."""
    episode_return: float = 0.0
    """Sum of the rewards so far."""
    data: Dict[str, Any] = dataclasses.field(default_factory=dict)
    """The transfer functions' own state for this episode (the goal, say); emptied at each reset."""


def to_bounds(unit: torch.Tensor, low: torch.Tensor, high: torch.Tensor) -> torch.Tensor:
    """An action in [-1, 1] (as a policy gives it and the replay keeps it) -> the declared bounds."""
    return low + (unit + 1.0) * 0.5 * (high - low)


def from_bounds(action: torch.Tensor, low: torch.Tensor, high: torch.Tensor) -> torch.Tensor:
    """The inverse of :func:`to_bounds`: an action in the declared bounds (a recorded command) -> [-1, 1]."""
    return (action - low) / (high - low) * 2.0 - 1.0


def episode_rng(seed: int, actor: int) -> np.random.Generator:
    """Actor ``actor``'s ``episode.rng``: one stream per actor from the experiment's seed, so a reset TF run
    again over a recording (:mod:`tf_node.data.bags`) draws the goals the node drew online."""
    return np.random.default_rng(seed + 7 * (actor + 1))


@dataclasses.dataclass(frozen=True)
class EpisodeStartRecord:
    """An episode of one actor set up by its reset TF (published on ``~episode_starts``)."""

    actor: int
    number: int
    evaluation: bool
    eval_index: int
    stamp: Optional[float]
    """States stamped up to this came before the reset took effect: the stamp of the world state at which it ran,
    or, from a real-time world, the world's time when it returned (None for messages without a header)."""
    attempts: int
    """Reset TF calls it took, the successful one included."""


@dataclasses.dataclass(frozen=True)
class EpisodeRecord:
    actor: int
    evaluation: bool
    steps: int
    episode_return: float
    success: bool
    terminal: bool


@dataclasses.dataclass(frozen=True)
class EvaluationResult:
    env_steps: int
    episodes: int
    success_rate: float
    mean_return: float
    std_return: float
    mean_steps: float


class EpisodeStats:
    """Finished episodes of all actors (a node-wide, thread-safe tally) and the last evaluation."""

    WINDOW = 100

    def __init__(self):
        self._lock = threading.Lock()
        self.finished = 0
        self.recent: Deque[EpisodeRecord] = collections.deque(maxlen=self.WINDOW)
        self.evaluations: List[EvaluationResult] = []
        self.resets_failed = 0
        self.actions_clipped = 0
        self.world_restarts = 0
        """Worlds whose time went back (a respawned bullet_sim): each ended its actor's episode."""

    def add(self, record: EpisodeRecord) -> None:
        with self._lock:
            if not record.evaluation:
                self.finished += 1
                self.recent.append(record)

    def add_evaluation(self, result: EvaluationResult) -> None:
        with self._lock:
            self.evaluations.append(result)

    def summary(self) -> Dict[str, Any]:
        with self._lock:
            recent = list(self.recent)
            last = self.evaluations[-1] if self.evaluations else None
            return {
                "episodes": self.finished,
                "recent_return": float(np.mean([r.episode_return for r in recent])) if recent else math.nan,
                "recent_success_rate": float(np.mean([r.success for r in recent])) if recent else math.nan,
                "evaluations": len(self.evaluations),
                "eval_success_rate": last.success_rate if last else math.nan,
                "eval_return": last.mean_return if last else math.nan,
                "resets_failed": self.resets_failed,
                "actions_clipped": self.actions_clipped,
                "world_restarts": self.world_restarts,
            }


def evaluation_result(env_steps: int, records: List[EpisodeRecord]) -> EvaluationResult:
    returns = [r.episode_return for r in records]
    return EvaluationResult(env_steps, len(records), float(np.mean([r.success for r in records])),
                            float(np.mean(returns)), float(np.std(returns)),
                            float(np.mean([r.steps for r in records])))
