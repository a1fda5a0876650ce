"""When a world advances: real-time pacing or lockstep with the controller. ROS-free (the node plugs in callbacks).

Real time (``mode: realtime``): each turn applies the commands that arrived, advances one control period and
publishes what is due, then sleeps until the wall clock catches up (``fast``: no sleep, as fast as it can).
Commands are applied at control-period boundaries in the loop's thread: however many arrive in a period, the
world advances once, in arrival order (so the newest Twist is in force), and a command never cuts the sleep
short. Sim time thus follows the wall clock whatever the command rate, as in Gazebo; only lockstep advances
per answer.

Lockstep (``mode: lockstep``): publish the observation, then wait until a command arrives after that publish
(``notify_command``), or ``lockstep_timeout`` wall seconds pass (if > 0), or ``step_now`` is called; then apply
the commands, advance exactly one control period, publish again. Until the first command ever arrives, a
timeout publishes the first observation again instead of advancing: a controller that connects late (its
subscriber not yet up when the world first published) still starts from the same state. After that a timeout
advances without an answer, so only ``lockstep_timeout: 0`` (wait forever) makes a run repeat exactly whatever the
CPU load. Without ``fast`` an advance also waits until one control period of wall time has passed since the
previous one (never faster than real time). A paused world does not advance in either mode; ``step_now`` steps
it anyway (like Gazebo's step while paused).

``paused: true`` starts the world paused (Gazebo's ``paused:=true``). In lockstep the first observation is then
published only on unpause: a supervisor unpauses once every controller is connected, so that nothing is
published into a connection that is not up yet, nothing needs republishing, and with ``lockstep_timeout: 0``
the world never advances without an answer (the VDP study does this: docs/vdp.md).

Everything that touches the world runs under ``lock`` so that services (other threads) can use it safely.
"""
from __future__ import annotations

import threading
import time
from typing import Callable

from .world import World


class SimLoop:
    """Drives ``world`` in the configured mode.

    ``publish(observation)`` is called after every advance (observation=True: publish everything now, as
    lockstep and the step service need; False: only what is due at the configured rates).
    ``apply_commands()`` applies the commands received since the last call (called just before advancing).
    """

    def __init__(self, world: World, publish: Callable[[bool], None], apply_commands: Callable[[], None],
                 lock: threading.RLock = None, wall_clock: Callable[[], float] = time.monotonic,
                 command_connections: Callable[[], frozenset] = frozenset):
        self.world = world
        self.publish = publish
        self.apply_commands = apply_commands
        self.lock = lock if lock is not None else threading.RLock()
        self.wall_clock = wall_clock
        self.command_connections = command_connections
        """Lockstep: the identities of the command topic's connections. A new one while the world waits for an
        answer is a controller that (re)started: its answer to the observation out there would have been lost
        while its command connection was not up, so the observation goes out again. Identities, not a count:
        a node killed with SIGKILL never unregisters, and the master replaces the old connection with its
        successor's in one update, so the count stays the same."""
        self.republished_for_newcomers = 0
        self.resent = 0
        """Lockstep: observations published again after ``lockstep_resend_s`` without an answer."""
        self.unanswered_advances = 0
        """Lockstep: periods advanced because ``lockstep_timeout`` ran out (the controller's answer, when it
        comes, then answers the next observation: a learning controller's transition is wrong there)."""
        self._cond = threading.Condition()
        self._answered = False
        self._ever_answered = False
        self._stop = False
        if world.config.paused:
            world.paused = True
        self.advances = 0
        """Number of control periods advanced by the loop (not counting step_now)."""
        self._observed = False
        """Lockstep: an observation is out (the first publish happened)."""

    @property
    def awaiting_answer(self) -> bool:
        """Lockstep: an observation is out and no command has answered it yet. A controller that connects now
        (it restarted, or this world did and it reconnected) missed that observation: the node hands it the
        latest one, so neither side waits for the other forever (issue #14). Only once the loop has run: a first
        controller gets its first state from the usual start (paused start, step_world, lockstep_timeout,
        lockstep_resend_s), and a state handed to it on connecting could reach it after it began counting."""
        return (self.world.config.mode == "lockstep" and self._observed and self._ever_answered
                and not self._answered and not self.world.paused)

    # -------------------------------------------------------------------------------- other threads
    def notify_command(self) -> None:
        """A command message arrived (call from the subscriber thread after queueing it)."""
        with self._cond:
            self._answered = True
            self._ever_answered = True
            self._cond.notify_all()

    def request_stop(self) -> None:
        """Make ``run`` return soon."""
        with self._cond:
            self._stop = True
            self._cond.notify_all()

    def step_now(self, steps: int) -> float:
        """Apply pending commands, advance ``steps`` physics steps, publish the observation; returns sim time."""
        with self.lock:
            self.apply_commands()
            self.world.step(steps)
            self._clear_answer()
            self.publish(True)
            return self.world.sim_time

    def republish(self) -> None:
        """Publish the observation again (after a reset) and wait for an answer to it in lockstep."""
        with self.lock:
            self._clear_answer()
            self.publish(True)
        self.wake()

    def wake(self) -> None:
        """Wake a waiting loop (after unpause or reset)."""
        with self._cond:
            self._cond.notify_all()

    # ------------------------------------------------------------------------------------------ loop
    def run(self, should_stop: Callable[[], bool] = lambda: False) -> None:
        """Run until ``request_stop`` or ``should_stop()``."""
        if self.world.config.mode == "lockstep":
            self._run_lockstep(should_stop)
        else:
            self._run_realtime(should_stop)

    def _stopped(self, should_stop: Callable[[], bool]) -> bool:
        return self._stop or should_stop()

    def _sleep(self, seconds: float) -> None:
        if seconds > 0:
            with self._cond:
                if not self._stop:
                    self._cond.wait(seconds)

    def _sleep_until(self, deadline: float) -> None:
        """Sleep until ``wall_clock() >= deadline`` or a stop request. The real-time pacing uses this: a
        notification (a command, a wake) must not end the sleep early, or each command would advance the
        world by another period and sim time would run ahead of the wall clock (issue #14)."""
        with self._cond:
            while not self._stop:
                remaining = deadline - self.wall_clock()
                if remaining <= 0:
                    return
                self._cond.wait(remaining)

    def _clear_answer(self) -> None:
        with self._cond:
            self._answered = False

    def _advance(self, observation: bool) -> None:
        with self.lock:
            self.apply_commands()
            self.world.advance()
            self.advances += 1
            if observation:
                self._clear_answer()  # before publishing: only answers to this observation count
            self.publish(observation)

    def _run_realtime(self, should_stop: Callable[[], bool]) -> None:
        config = self.world.config
        with self.lock:
            self.publish(True)
        next_wall = self.wall_clock()
        while not self._stopped(should_stop):
            if self.world.paused:
                self._sleep(0.02)
                next_wall = self.wall_clock()
                continue
            self._advance(False)
            if config.fast:
                continue
            next_wall += config.control_period
            delay = next_wall - self.wall_clock()
            if delay > 0:
                self._sleep_until(next_wall)
            elif delay < -0.25:  # far behind (slow machine, debugger): do not burst to catch up
                next_wall = self.wall_clock()

    def _run_lockstep(self, should_stop: Callable[[], bool]) -> None:
        config = self.world.config
        with self._cond:  # started paused: the first observation waits for unpause (wake) as well
            while self.world.paused and not self._stop:
                self._cond.wait(0.05)
                if should_stop():
                    return
        if self._stopped(should_stop):
            return
        with self.lock:
            self._clear_answer()
            self.publish(True)
            self._observed = True
        last_advance = self.wall_clock()
        connections = self.command_connections()
        while not self._stopped(should_stop):
            with self._cond:
                waited_since = resent_since = self.wall_clock()
                while not (self._answered or self._stop):
                    now_connected = self.command_connections()
                    # Only once the loop has run (a restart): a controller connecting for the first time gets
                    # its first state from the node's newcomer hand-over or its own step_world.
                    if now_connected - connections and self._ever_answered and not self.world.paused:
                        with self.lock:
                            self.publish(True)
                        self.republished_for_newcomers += 1
                    connections = now_connected
                    if (config.lockstep_resend_s > 0 and not self.world.paused
                            and self.wall_clock() - resent_since >= config.lockstep_resend_s):
                        with self.lock:  # a lost answer (a restart on either side): the same state once more
                            self.publish(True)
                        self.resent += 1
                        resent_since = self.wall_clock()
                    start_timeout = config.lockstep_start_timeout
                    if (start_timeout > 0 and not self._ever_answered
                            and self.wall_clock() - waited_since >= start_timeout):
                        with self.lock:  # nobody has answered yet: say it again, never advance
                            self.publish(True)
                        waited_since = self.wall_clock()
                    if config.lockstep_timeout > 0 and self.wall_clock() - waited_since >= config.lockstep_timeout:
                        if self._ever_answered:
                            self.unanswered_advances += 1
                            break
                        with self.lock:  # nobody has answered yet: say it again, do not advance
                            self.publish(True)
                        waited_since = self.wall_clock()
                    self._cond.wait(0.05)
                    if should_stop():
                        return
            if self._stopped(should_stop):
                return
            if self.world.paused:
                self._sleep(0.02)
                continue
            if not config.fast:
                self._sleep(last_advance + config.control_period - self.wall_clock())
            self._advance(True)
            last_advance = self.wall_clock()
