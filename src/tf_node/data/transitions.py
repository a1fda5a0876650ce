"""RL transitions from a recording (``obs_i``, ``action``, ``reward``, ``next_obs_i``, ``terminal``), by the
rules of :class:`~tf_node.core.rl_actor.RlActor`: the recorded command as the action, episodes started where
the recording says, the reward and episode-end TFs on each state (see :mod:`tf_node.data.bags`)."""
from __future__ import annotations

import collections
from typing import Any, Callable, Deque, Dict, List, Optional, Tuple

import torch

from tf_node.core.actor import RejectCounter, SampleRejected, stamp_of
from tf_node.core.episodes import from_bounds, to_bounds
from tf_node.core.world_clock import WorldClock
from tf_node.data.conversion import Conversion
from tf_node.transfer.manager import TransferManager

STAMP_SLACK_S = 1e-6
"""A recorded episode start's stamp may have gone through ``rospy.Time.from_sec``, which truncates to the
nanosecond below (6.3 s -> 6.299999998 s): the state it names is still the one at the reset."""

class TransitionCollector:
    """One actor's RL step over a recording, as :class:`~tf_node.core.rl_actor.RlActor` takes it, with the
    recorded command instead of the policy's action: a transition per pair of consecutive states."""

    PENDING = 64
    """States kept while waiting for a recorded episode start (more are counted as skipped)."""
    TIMELINE = 50
    """Stamped states over which a real-time world's recording delay is judged (5 s at 10 Hz)."""

    def __init__(self, index: int, manager: TransferManager, rejects: RejectCounter, conversion: Conversion,
                 clock: Callable[[], float]):
        from tf_node.core.episodes import Episode, episode_rng
        self.index = index
        self.manager = manager
        self.rejects = rejects
        self.clock = clock
        self.window = conversion.pairing_window_s
        self.reorder = conversion.reorder_s
        self.max_steps = conversion.max_steps
        self.low = torch.tensor(conversion.action_low, dtype=torch.float32)
        self.high = torch.tensor(conversion.action_high, dtype=torch.float32)
        self.episode = Episode(index, episode_rng(conversion.seed, index))
        manager.episodes[index] = self.episode
        self.starts_recorded = False
        """Episodes start at the recording's tf_node/EpisodeStart messages (else: first state, after each end)."""
        self.rows: List[tuple] = []
        self.skipped = 0
        self.unpaired = 0
        self.actions_clipped = 0
        self.episodes = 0
        self._running = False
        self._last_stamp: Optional[float] = None
        self._previous: Optional[Tuple[Tuple[torch.Tensor, ...], float]] = None
        self._unstamped: Deque[Tuple[torch.Tensor, torch.Tensor, float]] = collections.deque(maxlen=self.PENDING)
        """The latest recorded unstamped commands: (in [-1, 1], in the bounds, record time)."""
        self._pending: List[Any] = []
        """States recorded while no episode runs, kept for a start message recorded after them."""
        self._stamped: Dict[float, Tuple[torch.Tensor, torch.Tensor, float]] = {}
        """Recorded stamped commands by the stamp of the state they answer."""
        self._commands_stamped = False
        """Commands of a type with a header: a state waits for the command of the state before it (set once
        the TFs are loaded, :meth:`wired`)."""
        self._held: List[Tuple[Any, float]] = []
        """States of a running episode waiting for the stamped command of the state before them (recorded
        after them), with their record times: the TFs see them in order once it comes, or the window passes."""
        self._world_clock = WorldClock(self.TIMELINE)
        """A real-time world's stamps on the record clock: how late each state was recorded (:meth:`_state_time`)."""

    def wired(self) -> None:
        recorded = self.manager.functions(self.index).recorded_action
        self._commands_stamped = recorded is not None and "header" in getattr(recorded.current.msg_type,
                                                                              "__slots__", ())

    def on_recorded_action(self, msg: Any) -> None:
        try:
            action = self.manager.functions(self.index).to_recorded_action(msg)
        except SampleRejected as error:
            self.rejects.add(error.reason)
            return
        if action is None:
            self.skipped += 1
            return
        unit = from_bounds(action, self.low, self.high)
        clipped = unit.clamp(-1.0, 1.0)
        if not torch.allclose(clipped, unit, atol=1e-6, rtol=0.0):
            self.actions_clipped += 1
        entry = (clipped, to_bounds(clipped, self.low, self.high), self.clock.now)
        stamp = stamp_of(msg)
        if stamp:
            # A stamped command carries the stamp of the state it answers (tf_node's action TFs copy the
            # state's header): paired by it, whatever order the recorder wrote the two topics in.
            self._stamped[stamp] = entry
            if len(self._stamped) > self.PENDING:
                self._stamped.pop(next(iter(self._stamped)))
        else:
            self._unstamped.append(entry)
        self._flush()

    def on_episode_start(self, msg: Any) -> None:
        """A recorded ``~episode_starts`` message of this actor."""
        self._flush(force=True)  # the last episode's states first
        stamp = msg.header.stamp.to_sec() if not msg.header.stamp.is_zero() else None
        # A recording that began after the node's first episodes: their resets drew from episode.rng too
        # (run again here as training episodes, which is what they were unless an evaluation came first).
        missed = int(msg.number) - 1 - self.episode.number
        self._start(bool(msg.evaluation), int(msg.eval_index), max(1, int(msg.attempts)) + max(0, missed), stamp,
                    missed=max(0, missed))
        # rosbag records each topic on its own connection: a state of the new episode can be recorded before
        # the start message that precedes it. Those waited here; the ones stamped after the reset are its.
        pending, self._pending = self._pending, []
        for state in pending:
            if stamp is None or (stamp_of(state) or 0.0) > stamp + STAMP_SLACK_S:
                self.on_world_state(state)
            else:
                self.skipped += 1

    def on_world_state(self, msg: Any) -> None:
        if self._commands_stamped and (self._running or self._held):
            self._held.append((msg, self.clock.now))
            self._flush()
        else:
            self._process(msg, self.clock.now)

    def _flush(self, force: bool = False) -> None:
        while self._held:
            msg, recorded = self._held[0]
            previous = self._previous
            if not (force or previous is None or not self._running or previous[1] in self._stamped
                    or self.clock.now - recorded > self.window):
                return
            self._held.pop(0)
            self._process(msg, recorded)

    def finish(self) -> None:
        """The end of the recording: the states still waiting for a command are taken without one."""
        self._flush(force=True)

    def _state_time(self, recorded: float, stamp: Optional[float]) -> float:
        """When a state was published, as near as the recording tells: its record time, or, from a real-time
        world, its stamp plus the smallest recording delay of the latest states. On a busy machine the recorder
        can take a state tens of ms late, after the node's answer to it; judged by its record time, that answer
        would look like the command in effect before it (the rule of ``bags.reorder_s``). A lockstep world's
        stamps do not follow the record clock: its record times are used as they are."""
        published = self._world_clock.published(stamp) if stamp is not None else None
        return recorded if published is None else min(recorded, published)

    def _process(self, msg: Any, recorded: float) -> None:
        """One state, recorded at ``recorded``: as :meth:`RlActor.on_world_state` takes it."""
        stamp = stamp_of(msg)
        self._world_clock.observe(recorded, stamp)
        if stamp is not None and self._last_stamp is not None and stamp <= self._last_stamp + STAMP_SLACK_S:
            self.skipped += 1  # taken before the reset took effect
            return
        if not self._running:
            if self.starts_recorded:
                self._pending.append(msg)  # between an end and the next recorded start (or recorded late)
                if len(self._pending) > self.PENDING:
                    self._pending.pop(0)
                    self.skipped += 1
            else:
                self._start(False, -1, 1, stamp)  # as online: the state at a reset is from before it
            return
        functions = self.manager.functions(self.index)
        try:
            observation = functions.to_input(msg)
        except SampleRejected as error:
            self.rejects.add(error.reason)
            self._previous = None  # no transition spans the dropped state
            return
        if observation is None:
            self.skipped += 1
            return
        if self._previous is not None and self._complete(functions, msg, observation, stamp, recorded):
            return
        self._previous = (observation, stamp)
        self.episode.step += 1

    def _complete(self, functions: Any, msg: Any, observation: Tuple[torch.Tensor, ...],
                  stamp: Optional[float], recorded: float) -> bool:
        """The transition of the previous state; True if this state ends the episode."""
        from tf_node.core.episodes import time_limit
        previous, previous_stamp = self._previous
        end = None
        try:
            end = functions.episode_end(msg)
        except SampleRejected as error:
            self.rejects.add(error.reason)
        if end is None and self.max_steps and self.episode.step >= self.max_steps:
            end = time_limit()
        action = self._stamped.pop(previous_stamp, None) if previous_stamp else None
        if action is None:
            # The command in effect: the latest recorded before this state, if recent. rosbag records each
            # topic from its own connection, so the answer to this very state can be recorded a moment before
            # it: commands within ``bags.reorder_s`` before it are its own, not the previous state's. A state
            # recorded late is placed back where its stamp says (:meth:`_state_time`).
            published = self._state_time(recorded, stamp)
            before = published - self.reorder
            action = next((entry for entry in reversed(self._unstamped)
                           if entry[2] <= before and published - entry[2] <= self.window), None)
        # The reward TF runs on every state, as online, known action or not: a TF may keep state between
        # calls (the Husky's progress reward keeps the last distance).
        try:
            reward = functions.to_reward(msg, action[1] if action is not None
                                         else to_bounds(torch.zeros_like(self.low), self.low, self.high))
        except SampleRejected as error:
            self.rejects.add(error.reason)
            reward = None
        if reward is not None:
            self.episode.episode_return += reward
        if action is None:
            self.unpaired += 1  # no command in effect: this step's action is unknown
        elif reward is not None:
            if not self.episode.evaluation:
                terminal = 1.0 if end is not None and end.terminal else 0.0
                self.rows.append((*previous, action[0], torch.tensor([reward]), *observation,
                                  torch.tensor([terminal])))
        if end is None:
            return False
        self._running = False
        self._previous = None
        if not self.starts_recorded:
            self._start(False, -1, 1, stamp)
        return True

    def _start(self, evaluation: bool, eval_index: int, attempts: int, stamp: Optional[float],
               missed: int = 0) -> None:
        episode = self.episode
        episode.evaluation, episode.eval_index = evaluation, eval_index if evaluation else -1
        episode.step, episode.episode_return = 0, 0.0
        functions = self.manager.functions(self.index)
        self._previous = None
        self._last_stamp = stamp
        episode.number += missed
        for attempt in range(attempts):
            if attempt == missed:  # the missed episodes' resets were training ones
                episode.evaluation, episode.eval_index = evaluation, eval_index if evaluation else -1
            elif attempt < missed:
                episode.evaluation, episode.eval_index = False, -1
            episode.data.clear()
            try:
                functions.reset()
            except SampleRejected as error:
                self.rejects.add(error.reason)
                self._running = False
                return
        episode.number += 1
        self.episodes += 1
        self._running = True
