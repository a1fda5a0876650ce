"""The RL actor: one control step with exploration, the transition it completes, and episode ends and resets.

One :meth:`RlActor.on_world_state` call (:meth:`RlActor._step`), in the thread that received the world-state
message:

    receive  the world-state TF gives the observation o'
    save     if an episode is running, the reward TF and the episode-end TF read the same message, and the
             transition (o, a, r, o', terminal) of the previous step goes to the replay memory
             (not in evaluation episodes)
    reset    if the episode ended: the reset TF sets up the next one (through the world's services), and a
             neutral action (the middle of the bounds, with ``msg=None`` for the action TFs: it answers no
             state) is published so a lockstep world advances into it
    compute  otherwise: policy forward on the actor's parameter snapshot, then the algorithm's action
             selector (exploration scale of this actor; 0 in an evaluation episode); uniform random actions
             until the replay memory holds ``random_steps`` transitions
    publish  the action, clipped into [-1, 1] (counted when it had to be) and scaled to the declared bounds

Transitions are built here, from the TFs' results, and only flow toward the replay memory.
"""
from __future__ import annotations

import csv
import os
import threading
import time
from typing import Any, Callable, List, Optional, Protocol, Sequence, Tuple

import numpy as np
import torch

from tf_node.core.actor import Actor, SampleRejected, StepFunctions, forward_sample, stamp_of
from tf_node.core.episodes import (Episode, EpisodeEnd, EpisodeRecord, EpisodeStartRecord, EpisodeStats,
                                   EvaluationResult, episode_rng, evaluation_result, time_limit, to_bounds)
from tf_node.core.world_clock import WorldClock

RESET_MARGIN_S = 0.005
"""States a real-time world stamps up to this long after the moment a reset returned are skipped too: the
world clock's offset is that of the quickest delivery, so a state published just before the reset took effect
can carry a stamp a little after the estimated moment. It costs at most a fresh state, never a stale one."""
WORLD_RESTART_S = 5.0
"""A state stamped this much before the newest one is a new world's (a respawned bullet_sim starts at 0), not a
state from before a reset (those are at most a reset's duration old, and a subscriber keeps one of them)."""


class RlStepFunctions(StepFunctions, Protocol):
    def to_reward(self, msg: Any, action: torch.Tensor) -> float: ...
    def episode_end(self, msg: Any) -> Optional[EpisodeEnd]: ...
    def reset(self) -> None: ...


class Schedule:
    """What all actors of a node share: the count of environment steps (training steps of all actors), and
    when the next evaluation is due. Actor 0 runs the evaluations, at its next episode boundary.

    One evaluation is run for each multiple of ``eval_every_steps`` that actor 0 reaches a boundary after; the
    other actors train on while it evaluates, so an evaluation can last past the next multiple. Past one, the
    next evaluation starts at once, late; past two or more, those multiples have no point of their own (the
    learning curve's points stay where the evaluations started, as make rl's figures have them):
    ``skipped`` counts them, and the actor logs each."""

    def __init__(self, eval_every_steps: int = 0, eval_episodes: int = 10,
                 learner_updates: Optional[Callable[[], int]] = None):
        self.eval_every_steps = int(eval_every_steps)
        self.eval_episodes = int(eval_episodes)
        self.learner_updates = learner_updates or (lambda: 0)
        """() -> the learners' updates so far, read when an evaluation starts (its point's updates)."""
        self.env_steps = 0
        self._next_eval = self.eval_every_steps
        self.skipped = 0
        """Multiples of ``eval_every_steps`` passed during an evaluation beyond the one the next evaluation takes."""
        self.last_skipped: List[int] = []
        """The multiples the last due evaluation stands in for besides its own."""
        self._lock = threading.Lock()

    def count_step(self) -> int:
        with self._lock:
            self.env_steps += 1
            return self.env_steps

    def evaluation_due(self) -> bool:
        """True once per interval: the caller then runs one evaluation."""
        with self._lock:
            if not self.eval_every_steps or self.env_steps < self._next_eval:
                return False
            passed = []
            while self._next_eval <= self.env_steps:
                passed.append(self._next_eval)
                self._next_eval += self.eval_every_steps
            self.last_skipped = passed[:-1]
            self.skipped += len(self.last_skipped)
            return True


class RateLimiter:
    """Keeps the learners' updates near ``ratio`` per inserted transition from the actors' side (Acme's
    SampleToInsertRatio): :meth:`wait` returns at once unless the learners lag by more than ``max_lag``
    updates, and gives up after ``max_wait_s`` (counted in ``timeouts``).

    An actor's rows that the replay's lock held back (its backlog) go in at a later step all at once, so they
    count as inserted here: without them one actor's lag after a step could pass ``max_lag + 1`` by the
    backlog's length. With them, each actor adds at most one row beyond ``max_lag`` (m actors: ``max_lag + m``)."""

    def __init__(self, replay, updates: Callable[[], int], learning: Callable[[], bool], ratio: float,
                 max_lag: int, max_wait_s: float = 1.0):
        self.replay, self.updates, self.learning = replay, updates, learning
        self.ratio, self.max_lag, self.max_wait_s = float(ratio), int(max_lag), float(max_wait_s)
        self.waits = 0
        self.timeouts = 0
        self.wait_s = 0.0
        """Seconds the actors spent waiting here, all together."""
        self.stopped = False
        """Set when the node shuts down: a waiting actor goes on at once (its learners are stopping)."""

    def lag(self, pending: int = 0) -> float:
        """Updates the ratio allows by now (counted from the ``min_size``-th transition on, as SB3 counts from
        ``learning_starts``), ``pending`` rows not yet in the replay included, minus the updates done."""
        return (self.replay.inserted + pending - self.replay.min_size) * self.ratio - self.updates()

    def wait(self, pending: int = 0, store_pending: Optional[Callable[[], None]] = None) -> None:
        """Hold the calling actor while the learners lag by more than ``max_lag``, counting its ``pending``
        held-back rows; before it waits, ``store_pending()`` puts them in (waiting for the replay's lock is
        free then), so the learners can take them into account."""
        if self.stopped or not self.max_lag or not self.learning() or not self.replay.ready or \
                self.lag(pending) <= self.max_lag:
            return
        if pending and store_pending is not None:
            store_pending()
            if self.lag() <= self.max_lag:
                return
        self.waits += 1
        started = time.monotonic()
        deadline = started + self.max_wait_s
        try:
            while self.lag() > self.max_lag and not self.stopped:
                if time.monotonic() > deadline:
                    self.timeouts += 1
                    return
                time.sleep(0.0002)
        finally:
            self.wait_s += time.monotonic() - started  # actors wait one at a time or together: a sum of both


class EpisodeLog:
    """CSV rows of finished episodes and of evaluations, and TensorBoard scalars (both optional)."""

    EPISODE_COLUMNS = ("wall_s", "env_steps", "actor", "evaluation", "steps", "return", "success", "terminal")
    EVAL_COLUMNS = ("wall_s", "env_steps", "learner_updates", "episodes", "success_rate", "mean_return",
                    "std_return", "mean_steps")

    def __init__(self, episode_csv: str = "", eval_csv: str = "", tensorboard_dir: str = ""):
        self._lock = threading.Lock()
        self._started = time.monotonic()
        self.episode_csv = self._open(episode_csv, self.EPISODE_COLUMNS)
        self.eval_csv = self._open(eval_csv, self.EVAL_COLUMNS)
        self.writer = None
        if tensorboard_dir:
            from torch.utils.tensorboard import SummaryWriter  # needs the tensorboard package

            self.writer = SummaryWriter(tensorboard_dir)

    @staticmethod
    def _open(path: str, columns: Sequence[str]) -> str:
        if path:
            os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
            with open(path, "w", newline="") as stream:
                csv.writer(stream).writerow(columns)
        return path

    def _append(self, path: str, row: Sequence[Any]) -> None:
        with open(path, "a", newline="") as stream:
            csv.writer(stream).writerow(row)

    def episode(self, env_steps: int, record: EpisodeRecord) -> None:
        with self._lock:
            wall = round(time.monotonic() - self._started, 3)
            if self.episode_csv:
                self._append(self.episode_csv, (wall, env_steps, record.actor, int(record.evaluation), record.steps,
                                                round(record.episode_return, 5), int(record.success),
                                                int(record.terminal)))
            if self.writer is not None and not record.evaluation:
                self.writer.add_scalar("rollout/episode_return", record.episode_return, env_steps)
                self.writer.add_scalar("rollout/episode_success", float(record.success), env_steps)

    def evaluation(self, result: EvaluationResult) -> None:
        with self._lock:
            wall = round(time.monotonic() - self._started, 3)
            if self.eval_csv:
                self._append(self.eval_csv, (wall, result.env_steps, result.learner_updates, result.episodes,
                                             round(result.success_rate, 4), round(result.mean_return, 5),
                                             round(result.std_return, 5), round(result.mean_steps, 2)))
            if self.writer is not None:
                self.writer.add_scalar("eval/success_rate", result.success_rate, result.env_steps)
                self.writer.add_scalar("eval/mean_return", result.mean_return, result.env_steps)
                self.writer.flush()

    def close(self) -> None:
        if self.writer is not None:
            self.writer.close()


class RlActor(Actor):
    """One actor-world pair of an RL rule: explores, completes transitions, ends and resets episodes."""

    def __init__(self, index: int, functions: Callable[[], RlStepFunctions], parameters, replay, rejects,
                 selector, low: Sequence[float], high: Sequence[float], exploration: float, seed: int,
                 schedule: Schedule, episode_stats: EpisodeStats, max_steps: int = 0, random_steps: int = 0,
                 on_episode: Optional[Callable[[EpisodeRecord], None]] = None,
                 on_evaluation: Optional[Callable[[EvaluationResult], None]] = None,
                 rate_limiter: Optional[RateLimiter] = None,
                 on_episode_start: Optional[Callable[[EpisodeStartRecord], None]] = None,
                 random_phase: Optional[Callable[[], bool]] = None, **actor_options):
        super().__init__(index, functions, parameters, replay, rejects, **actor_options)
        self.selector = selector
        self.low = torch.tensor(low, dtype=torch.float32)
        self.high = torch.tensor(high, dtype=torch.float32)
        self.exploration = float(exploration)
        self.generator = torch.Generator().manual_seed(seed + 1000003 * (index + 1))
        self.episode = Episode(index, episode_rng(seed, index))
        self.schedule = schedule
        self.episode_stats = episode_stats
        self.max_steps = int(max_steps)
        self.random_steps = int(random_steps)
        self.random_phase = random_phase or (lambda: self.replay.inserted < self.random_steps)
        """() -> act at random (the warm-up); an actor host asks the learner host's count instead of its outbox's."""
        self.on_episode = on_episode
        self.on_evaluation = on_evaluation
        self.on_episode_start = on_episode_start
        self._reset_attempts = 0
        self.rate_limiter = rate_limiter
        self._previous: Optional[Tuple[Tuple[torch.Tensor, ...], torch.Tensor, torch.Tensor]] = None
        self._needs_reset = True  # the first episode starts with a reset too: it sets up the goal
        self._last_stamp: Optional[float] = None
        self._newest_stamp: Optional[float] = None
        self.world_clock = WorldClock()
        """The world's stamps on this process's clock: where a reset falls in a real-time world's time."""
        self._evaluation_left = 0
        self._evaluation_started_at = 0
        self._evaluation_updates = 0
        self._evaluation_records: List[EpisodeRecord] = []
        self.transitions = 0

    def scale(self, action: torch.Tensor) -> torch.Tensor:
        """[-1, 1] -> the declared bounds."""
        return to_bounds(action, self.low, self.high)

    def _step(self, msg: Any, received: Optional[float] = None) -> Optional[torch.Tensor]:
        """One RL step (:meth:`Actor.on_world_state` calls it; the module docstring has what it does)."""
        with self._lock:
            start = received if received is not None else time.perf_counter()
            others = start - self._last_end if self._last_end is not None else 0.0
            stamp = stamp_of(msg)
            if stamp is not None:
                if self._newest_stamp is not None and stamp < self._newest_stamp - WORLD_RESTART_S:
                    self._world_restarted(stamp)
                self._newest_stamp = stamp if self._newest_stamp is None else max(self._newest_stamp, stamp)
            self.world_clock.observe(start, stamp)
            if stamp is not None and self._last_stamp is not None and stamp <= self._last_stamp:
                return None  # a state from before the last reset (real-time worlds), or a repeat
            functions = self.functions()
            if self._needs_reset:
                self._reset(functions, msg, stamp)
                self._last_end = time.perf_counter()
                return None
            try:
                observation = functions.to_input(msg)
            except SampleRejected as error:
                self._reject(error)
                self._previous = None  # no transition spans the dropped state
                self._publish_neutral(functions)  # a lockstep world goes on
                self._last_end = time.perf_counter()
                return None
            if observation is None:
                self._last_end = time.perf_counter()
                return None
            t_received = time.perf_counter()
            if self._previous is not None and self._complete(functions, msg, observation):
                self._reset(functions, msg, stamp)
                self._last_end = time.perf_counter()
                return None
            if self.rate_limiter is not None and not self.episode.evaluation:
                # inside "save": the time this step waited for the learners
                self.rate_limiter.wait(len(self._backlog), self._store_backlog_now)
            t_saved = time.perf_counter()
            action = self._act(observation)
            t_computed = time.perf_counter()
            scaled = self.scale(action)
            try:
                functions.publish_actions(scaled, msg)
            except SampleRejected as error:
                self._reject(error)
            self._previous = (observation, action, scaled)
            self.episode.step += 1
            if not self.episode.evaluation:
                self.schedule.count_step()
            end = time.perf_counter()
            self.timing.record(t_received - start, t_computed - t_saved, end - t_computed, t_saved - t_received, others)
            self._last_end = end
        if self.after_step is not None and not self.episode.evaluation:
            self.after_step()  # serial mode: the learner steps here
        return scaled

    # -- one step's pieces (the caller holds self._lock) -------------------------------------------------
    def _act(self, observation: Sequence[torch.Tensor]) -> torch.Tensor:
        if not self.episode.evaluation and self.random_phase():
            shape = (len(self.low),)
            return torch.rand(shape, generator=self.generator) * 2.0 - 1.0
        if not self.episode.evaluation:
            # An evaluation judges the policy of its start: the snapshot stays as it was (SB3 and Acme's
            # evaluators do the same), while the other actors and the learners go on.
            self.parameters.maybe_refresh()
        with torch.inference_mode():
            if self._on_cpu:
                output = forward_sample(self.parameters.model, observation)
            else:
                output = self.parameters.model(*[x.to(self.device).unsqueeze(0) for x in observation])[0].cpu()
        scale = 0.0 if self.episode.evaluation else self.exploration
        action = self.selector.select(output, scale, self.generator)
        if not bool(torch.isfinite(action).all()):
            # A policy that diverged must not drive the robot with NaN: act in the middle and count it.
            self.rejects.add("action_not_finite")
            return torch.zeros_like(action)
        clipped = action.clamp(-1.0, 1.0)
        if not torch.equal(clipped, action):
            with self.episode_stats._lock:
                self.episode_stats.actions_clipped += 1
        return clipped

    def _complete(self, functions: RlStepFunctions, msg: Any, observation: Tuple[torch.Tensor, ...]) -> bool:
        """Store the previous step's transition; True if the episode ended with this state."""
        previous_observation, previous_action, previous_scaled = self._previous
        end: Optional[EpisodeEnd] = None
        try:
            end = functions.episode_end(msg)
        except SampleRejected as error:
            self._reject(error)  # a flawed episode TF: the episode goes on (the time limit still ends it)
        if end is None and self.max_steps and self.episode.step >= self.max_steps:
            end = time_limit()
        try:
            reward = functions.to_reward(msg, previous_scaled)
        except SampleRejected as error:
            self._reject(error)  # the transition is dropped; the episode and its return go on
            reward = None
        if reward is not None:
            self.episode.episode_return += reward
            if not self.episode.evaluation:
                terminal = 1.0 if end is not None and end.terminal else 0.0
                self._backlog.append((*previous_observation, previous_action, torch.tensor([reward]),
                                      *observation, torch.tensor([terminal])))
                self.stored += 1
                self.transitions += 1
                self._store_backlog()
        if end is None:
            return False
        self._finish(end)
        return True

    def _finish(self, end: EpisodeEnd) -> None:
        episode = self.episode
        record = EpisodeRecord(self.index, episode.evaluation, episode.step, episode.episode_return,
                               end.success, end.terminal)
        self.episode_stats.add(record)
        if self.on_episode is not None:
            self.on_episode(record)
        if episode.evaluation:
            self._evaluation_records.append(record)
            if len(self._evaluation_records) >= self.schedule.eval_episodes:
                result = evaluation_result(self._evaluation_started_at, self._evaluation_records,
                                           self._evaluation_updates)
                self._evaluation_records = []
                self.episode_stats.add_evaluation(result)
                if self.on_evaluation is not None:
                    self.on_evaluation(result)
        self._needs_reset = True

    def _reset(self, functions: RlStepFunctions, msg: Any, stamp: Optional[float]) -> None:
        """Set up the next episode through the reset TF; on failure it is tried again at the next state."""
        episode = self.episode
        if not self._evaluation_left:
            # Between episodes: start an evaluation if one is due (actor 0 runs them), else train on.
            if self.index == 0 and self.schedule.evaluation_due():
                self._evaluation_left = self.schedule.eval_episodes
                self._evaluation_started_at = self.schedule.env_steps  # the x of its learning-curve point
                self._evaluation_updates = self.schedule.learner_updates()  # the policy's, read at the same time
                self.parameters.refresh()  # the newest policy, then frozen for the evaluation
                if self.schedule.last_skipped:
                    self.log(f"actor 0: the last evaluation lasted past {len(self.schedule.last_skipped)} more "
                             f"multiple(s) of episodes.eval_every_steps ({self.schedule.last_skipped}): this one, "
                             f"at {self._evaluation_started_at} env steps, is their only point")
        evaluating = self._evaluation_left > 0
        episode.evaluation = evaluating
        episode.eval_index = self.schedule.eval_episodes - self._evaluation_left if evaluating else -1
        episode.step, episode.episode_return = 0, 0.0
        episode.data.clear()
        self._previous = None
        self._reset_attempts += 1
        refused: Optional[SampleRejected] = None
        try:
            functions.reset()
        except SampleRejected as error:
            refused = error
        stamp = self._reset_stamp(stamp)
        if refused is not None:
            self._reject(refused)
            with self.episode_stats._lock:
                self.episode_stats.resets_failed += 1
            self._needs_reset = True  # tried again with the next state
        else:
            self._needs_reset = False
            episode.number += 1
            if evaluating:
                self._evaluation_left -= 1
            if self.on_episode_start is not None:
                self.on_episode_start(EpisodeStartRecord(self.index, episode.number, evaluating, episode.eval_index,
                                                         stamp, self._reset_attempts))
            self._reset_attempts = 0
        # States stamped up to now were taken before the reset took effect.
        self._last_stamp = stamp
        self._publish_neutral(functions)

    def _world_restarted(self, stamp: float) -> None:
        """The world's time went back: a new world. Its states would all look older than the last reset's and be
        skipped (a lockstep world, never answered, would wait for good), and no transition may span the two
        worlds: the episode ends without one, and this state starts the next with a reset."""
        self.log(f"actor {self.index}: the world's time went back from {self._newest_stamp:.3f} s to {stamp:.3f} s "
                 f"(a restarted world): episode {self.episode.number} ends here, the next starts with a reset")
        with self.episode_stats._lock:
            self.episode_stats.world_restarts += 1
        self._previous = None
        self._last_stamp = self._newest_stamp = None
        self._needs_reset = True
        self.world_clock = WorldClock()

    def _reset_stamp(self, stamp: Optional[float]) -> Optional[float]:
        """The stamp up to which states came before the reset that just returned: that of the state it ran at,
        or, in a real-time world, the world's time when it returned. Such a world goes on stepping while the
        reset TF's service calls run, so a state published meanwhile (queued behind this call, stamped after
        ``stamp``) still shows the old episode: taken as the new one's first state, it would give a transition
        across the teleport."""
        now = self.world_clock.stamp_at(time.perf_counter())
        if stamp is None or now is None:
            return stamp  # a lockstep world stepped only for a command; unstamped states cannot be told apart
        return max(stamp, now + RESET_MARGIN_S)

    def _publish_neutral(self, functions: RlStepFunctions) -> None:
        """The middle of the bounds, so a lockstep world advances. It answers no state: the action TFs get
        ``msg=None`` (the last message is from before the reset; a command built on it would undo the reset)."""
        try:
            functions.publish_actions(self.scale(torch.zeros(len(self.low))), None)
        except SampleRejected as error:
            self._reject(error)
