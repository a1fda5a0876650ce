"""Episodes of an RL actor: what a transfer function learns about the episode it runs in, how one ends,
and the statistics of finished episodes and evaluations.

An :class:`Episode` is handed to every transfer function that has a parameter named ``episode``: the reset
TF stores the episode's goal in ``episode.data``, and the world-state and reward TFs read it there. An
``@episode_end`` TF returns :func:`terminal` (the episode's last state: no bootstrap from it), :func:`time_limit`
(the episode is cut, the state is not terminal: the learner bootstraps), or None to go on. A TF file imports
both with the decorators: ``from tf_node.transfer import episode_end, terminal, time_limit``.

The order on one world-state message (:meth:`tf_node.core.rl_actor.RlActor.on_world_state`), which is what
state kept in ``episode.data`` sees:

1. ``@world_state`` (the observation o');
2. unless the message is the episode's first: ``@episode_end``, then the ``episodes.max_steps`` check (only if
   ``@episode_end`` returned None: ``time_limit()``, so ``success=False``), then ``@reward`` with the action
   that led here; the transition goes to the replay memory;
3. if the episode ended: ``@episode_reset`` on the same message (``episode.data`` emptied just before it, and
   ``episode.step`` set to 0), then the neutral action through the ``@action`` TFs with ``msg=None``;
   otherwise the policy's action through the ``@action`` TFs, and ``episode.step`` grows by one.

The first message a node gets, and the one after a reset failed, only run ``@episode_reset``: its
``@world_state`` is not called. The first state of an episode (the message after the reset) runs
``@world_state`` and the ``@action`` TFs only. So inside ``@world_state``, ``@episode_end`` and ``@reward``,
``episode.step`` is the number of actions taken in this episode before ``msg`` (1 at the first
``@episode_end`` call; ``episodes.max_steps`` ends the episode at the call where it reaches that number).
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
    """The episode is cut by a time limit: the state is not terminal, the learner bootstraps from it.
    ``episodes.max_steps`` ends episodes with ``time_limit()``, so as failures: a task that counts reaching the
    limit as a success returns ``time_limit(success=True)`` from its ``@episode_end`` at that step (it runs
    before the limit is checked)."""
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
    """Actions taken in this episode before the current message: 0 in ``@episode_reset`` and on an episode's
    first state, 1 at the first ``@episode_end`` and ``@reward`` call (see the module docstring)."""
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
    """Environment steps of all actors when it started: the x of its learning-curve point."""
    episodes: int
    success_rate: float
    mean_return: float
    std_return: float
    mean_steps: float
    learner_updates: int = 0
    """The learners' updates when it started, with ``env_steps``: the evaluated policy is the one of that moment
    (actor 0 holds its snapshot through the evaluation while the learners go on)."""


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


def evaluation_result(env_steps: int, records: List[EpisodeRecord], learner_updates: int = 0) -> EvaluationResult:
    returns = [r.episode_return for r in records]
    return EvaluationResult(env_steps, len(records), float(np.mean([r.success for r in records])),
                            float(np.mean(returns)), float(np.std(returns)),
                            float(np.mean([r.steps for r in records])), int(learner_updates))
