"""{position,velocity,effort}_controllers/JointTrajectoryController, ROS-free, as ros_control's.

    arm_controller:
      type: effort_controllers/JointTrajectoryController
      joints: [lbr_iiwa_joint_1, lbr_iiwa_joint_2]
      gains:                              # velocity and effort interfaces: a PID per joint (p required)
        lbr_iiwa_joint_1: {p: 800.0, i: 100.0, d: 40.0, i_clamp: 50.0}
        lbr_iiwa_joint_2: {p: 800.0, i: 100.0, d: 40.0, i_clamp: 50.0}
      velocity_ff: {lbr_iiwa_joint_1: 1.0}    # velocity interface: feed-forward of the desired velocity
      constraints:
        goal_time: 0.5                    # seconds after the last point to get inside the goal tolerances
        stopped_velocity_tolerance: 0.01  # rad/s at the goal (0: unchecked)
        lbr_iiwa_joint_1: {trajectory: 0.2, goal: 0.02}   # rad, 0 = unchecked
      stop_trajectory_duration: 0.0       # an empty trajectory stops in this time
      state_publish_rate: 50              # <name>/state
      allow_partial_joints_goal: false

Commands arrive on ``<name>/command`` (trajectory_msgs/JointTrajectory) and replace what runs as ros_control's
``updateTrajectoryCommand`` does:

* no points: stop (hold where the joints are, or come to rest over ``stop_trajectory_duration``);
* the new trajectory takes over at ``max(start time, now)``: a start in the future lets the current one run
  until then; the new one begins from the current plan's desired state at that time;
* points before now are dropped; if every point is, the command is rejected;
* joint names in any order; a subset only with ``allow_partial_joints_goal`` (the others hold their desired
  position); a position outside a bounded joint's URDF limits rejects the command.

Each physics step the desired state at the end of the step (``now + dt``) is sent: on the position interface as
the joint's target (with the desired velocity), on velocity as ``velocity_ff * desired velocity + pid``, on
effort as ``pid`` of the position and velocity errors (ros_control's HardwareInterfaceAdapter; no gravity
compensation there either, so an effort arm needs an integral term against gravity).

**Tolerances.** ros_control checks them for action goals only; this simulator takes topic commands, so every
accepted trajectory is checked as a goal: while it runs, a position error beyond ``constraints/<joint>/
trajectory`` aborts it and holds the joints where they are (``aborted``); from its last point on, being inside
``constraints/<joint>/goal`` and ``stopped_velocity_tolerance`` counts as ``goals_reached``, still outside after
``goal_time`` as ``goals_missed``. What went wrong is appended to ``events`` for the node to log.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, List, Optional

import numpy as np

from ..outputs import Output, TrajectoryState
from ..trajectory import (JointState, Trajectory, TrajectoryCommand, TrajectoryError, TrajectoryPoint,
                          stopping_trajectory)
from .base import CommandError, Controller, register
from .pid import Pid
from .rate import PublishRate


@dataclass
class _Scheduled:
    """From sim time ``start`` on (until the next one's start) the plan follows ``trajectory``."""

    start: float
    trajectory: Trajectory


@dataclass
class _Goal:
    """The trajectory of the last accepted command, watched for the tolerances from ``start`` on."""

    start: float
    trajectory: Trajectory


@register("position_controllers/JointTrajectoryController", "velocity_controllers/JointTrajectoryController",
          "effort_controllers/JointTrajectoryController")
class JointTrajectoryController(Controller):
    """Follows joint trajectories on one interface; see the module docstring for the parameters."""

    commands = {"command": "joint_trajectory"}

    def __init__(self, name, type_name, params, robot):
        super().__init__(name, type_name, params, robot)
        self.joints = self.check_joints(params.get("joints", list))
        self.pids: List[Pid] = []
        if self.interface in ("velocity", "effort"):
            gains = params.sub("gains")
            self.pids = [Pid.from_params(gains.sub(joint)) for joint in self.joints]
        feed_forward = params.sub("velocity_ff")
        self.velocity_ff = np.array([feed_forward.get(j, float, 0.0) for j in self.joints]) \
            if self.interface == "velocity" else np.zeros(len(self.joints))
        constraints = params.sub("constraints")
        self.goal_time = self._non_negative(constraints, "goal_time", 0.0)
        self.stopped_velocity_tolerance = self._non_negative(constraints, "stopped_velocity_tolerance", 0.01)
        self.path_tolerance = np.array([self._non_negative(constraints.sub(j), "trajectory", 0.0)
                                        for j in self.joints])
        self.goal_tolerance = np.array([self._non_negative(constraints.sub(j), "goal", 0.0) for j in self.joints])
        self.stop_trajectory_duration = self._non_negative(params, "stop_trajectory_duration", 0.0)
        self.state_rate = PublishRate(params.get("state_publish_rate", float, 50.0), "state_publish_rate", params)
        self.allow_partial_joints_goal = params.get("allow_partial_joints_goal", bool, False)
        self._continuous = np.array([robot.joint(j).type == "continuous" for j in self.joints])
        self._plan: List[_Scheduled] = []
        self._goal: Optional[_Goal] = None
        self.events: List[str] = []
        """Warnings for the node to log (aborted trajectories, missed goals), oldest first, without the
        controller's name (the logger adds it); see take_events."""
        self.aborted = 0
        """Trajectories aborted for a path error beyond constraints/<joint>/trajectory."""
        self.goals_reached = 0
        self.goals_missed = 0

    @staticmethod
    def _non_negative(params, key: str, default: float) -> float:
        value = params.get(key, float, default)
        if not value >= 0.0:
            raise params.error(key, f"must be >= 0, got {value!r}")
        return value

    # ------------------------------------------------------------------------------------------ lifecycle
    def start(self, now: float) -> None:
        for pid in self.pids:
            pid.reset()
        self.state_rate.start(now)
        self._hold(now)

    def stop(self) -> None:
        self._plan, self._goal = [], None

    @property
    def running(self) -> bool:
        return bool(self._plan)

    @property
    def end_time(self) -> float:
        """Sim time at which the plan's last trajectory ends (its last point's time); -inf when stopped."""
        return self._plan[-1].trajectory.end_time if self._plan else -math.inf

    def take_events(self) -> List[str]:
        """The events since the last call (and forget them)."""
        events, self.events = self.events, []
        return events

    # --------------------------------------------------------------------------------------------- plan
    def desired(self, t: float) -> JointState:
        """The desired state at sim time ``t`` of what is planned now (controller joint order)."""
        chosen = self._plan[0]
        for scheduled in self._plan[1:]:
            if scheduled.start > t:
                break
            chosen = scheduled
        return chosen.trajectory.sample(t)

    def _hold(self, now: float) -> None:
        """Stop where the joints are (ros_control's setHoldPosition); cancels the goal."""
        positions, velocities, _ = self.robot.joint_states(self.joints)
        trajectory = stopping_trajectory(now, positions, velocities, self.stop_trajectory_duration)
        self._plan, self._goal = [_Scheduled(now, trajectory)], None

    def command(self, topic: str, value: Any, now: float) -> None:
        if topic not in self.commands:
            raise CommandError(f"{self.name}: no command topic {topic!r} (topics: {', '.join(self.commands)})")
        if not self.running:
            raise CommandError(f"{self.name}: not running, cannot accept a trajectory")
        if not isinstance(value, TrajectoryCommand):
            raise CommandError(f"{self.name}: expected a TrajectoryCommand, got {type(value).__name__}")
        if not list(value.points):
            self._hold(now)
            return
        start, trajectory = self._trajectory(value, now)
        self._plan = [s for s in self._plan if s.start < start]
        current = max((i for i, s in enumerate(self._plan) if s.start <= now), default=0)
        self._plan = self._plan[current:] + [_Scheduled(start, trajectory)]
        self._goal = _Goal(start, trajectory)

    def _trajectory(self, command: TrajectoryCommand, now: float):
        """(takeover time, trajectory) for a command with points, or CommandError naming what is wrong."""
        names = list(command.joint_names)
        unknown = [n for n in names if n not in self.joints]
        if unknown:
            raise CommandError(f"{self.name}: unknown joint(s) {unknown} (controller joints: {self.joints})")
        missing = [j for j in self.joints if j not in names]
        if missing and not self.allow_partial_joints_goal:
            raise CommandError(f"{self.name}: joint(s) {missing} missing from the trajectory "
                               "(allow_partial_joints_goal is false)")
        commanded = [j for j in self.joints if j in names]
        try:  # validates the points (lengths, NaN, times) in the command's own terms
            Trajectory.build(command, commanded, now, JointState(*[np.zeros(len(commanded))] * 3))
        except TrajectoryError as exc:
            raise CommandError(f"{self.name}: {exc}") from None
        self._check_limits(names, command.points)
        start = now if command.start_time is None else float(command.start_time)
        takeover = max(start, now)
        points = [p for p in command.points if start + float(p.time_from_start) >= now]
        if not points:
            late = now - (start + float(command.points[-1].time_from_start))
            raise CommandError(f"{self.name}: all {len(command.points)} point(s) lie before now (the last one "
                               f"{late:.3f} s ago); trajectory rejected")
        current = self.desired(takeover)
        points = [replace(p, time_from_start=start + float(p.time_from_start) - takeover) for p in points]
        if missing:
            names, points = self._fill(names, points, missing, current)
        rebased = TrajectoryCommand(names, points, takeover)
        try:
            return takeover, Trajectory.build(rebased, self.joints, now, current)
        except TrajectoryError as exc:  # not expected after the checks above
            raise CommandError(f"{self.name}: {exc}") from None

    def _check_limits(self, names: List[str], points) -> None:
        for i, point in enumerate(points):
            for joint, position in zip(names, point.positions):
                spec = self.robot.joint(joint)
                if spec.bounded and not spec.lower <= float(position) <= spec.upper:
                    raise CommandError(f"{self.name}: point {i}: position {float(position)} of joint {joint!r} "
                                       f"is outside its URDF limits [{spec.lower}, {spec.upper}]")

    def _fill(self, names: List[str], points: List[TrajectoryPoint], missing: List[str], current: JointState):
        """A partial goal made whole: the missing joints stay at their desired position at the takeover."""
        held = [float(current.positions[self.joints.index(j)]) for j in missing]
        zeros = [0.0] * len(missing)
        filled = [TrajectoryPoint(list(p.positions) + held,
                                  list(p.velocities) + zeros if len(p.velocities) else [],
                                  list(p.accelerations) + zeros if len(p.accelerations) else [],
                                  p.time_from_start) for p in points]
        return names + missing, filled

    # ------------------------------------------------------------------------------------------- update
    def _wrapped(self, error: np.ndarray) -> np.ndarray:
        """Position errors, the short way round on continuous joints."""
        if not self._continuous.any():
            return error
        return np.where(self._continuous, error - 2.0 * math.pi * np.round(error / (2.0 * math.pi)), error)

    def update(self, now: float, dt: float) -> None:
        if not self.running:
            return
        goal = self._goal
        # The joints are read only when something uses them: the tolerances while they apply (a path
        # tolerance while the trajectory runs, the goal's after its end) and the PID of the other interfaces.
        # A position controller without path tolerances then costs one spline sample per step.
        checking = goal is not None and now >= goal.start and (
            now >= goal.trajectory.end_time or bool(np.any(self.path_tolerance > 0.0)))
        if checking or self.interface != "position":
            positions, velocities, _ = self.robot.joint_states(self.joints)
            q, qd = np.asarray(positions), np.asarray(velocities)
            if checking:
                self._check_tolerances(now, q, qd)
        target = self.desired(now + dt)
        if self.interface == "position":
            self.robot.set_commands(self.joints, target.positions, target.velocities)
            return
        error, velocity_error = self._wrapped(target.positions - q), target.velocities - qd
        for k, joint in enumerate(self.joints):
            value = self.pids[k].compute(float(error[k]), float(velocity_error[k]), dt)
            if self.interface == "velocity":
                value += self.velocity_ff[k] * float(target.velocities[k])
            self.robot.set_command(joint, value)

    def _check_tolerances(self, now: float, q: np.ndarray, qd: np.ndarray) -> None:
        goal = self._goal
        if now < goal.start:  # the previous trajectory runs until the new one takes over
            return
        desired = goal.trajectory.sample(now)
        error = self._wrapped(desired.positions - q)
        if now < goal.trajectory.end_time:
            beyond = (self.path_tolerance > 0.0) & (np.abs(error) > self.path_tolerance)
            if beyond.any():
                self.aborted += 1
                self.events.append(f"trajectory aborted at t={now:.3f} s, holding position: "
                                   + self._describe(error, beyond, "trajectory"))
                self._hold(now)
            return
        velocity_error = desired.velocities - qd
        outside = ((self.goal_tolerance > 0.0) & (np.abs(error) > self.goal_tolerance)) | \
            ((self.stopped_velocity_tolerance > 0.0) & (np.abs(velocity_error) > self.stopped_velocity_tolerance))
        if not outside.any():
            self.goals_reached += 1
            self._goal = None
        elif now >= goal.trajectory.end_time + self.goal_time:
            self.goals_missed += 1
            self.events.append(f"goal missed at t={now:.3f} s ({self.goal_time} s after the last "
                               f"point): " + self._describe(error, outside, "goal", velocity_error))
            self._goal = None

    def _describe(self, error: np.ndarray, which: np.ndarray, key: str,
                  velocity_error: Optional[np.ndarray] = None) -> str:
        tolerance = self.path_tolerance if key == "trajectory" else self.goal_tolerance
        parts = []
        for k in np.flatnonzero(which):
            part = f"joint {self.joints[k]!r} position error {error[k]:.4f} (constraints/{self.joints[k]}/{key} " \
                   f"{tolerance[k]})"
            if velocity_error is not None:
                part += f", velocity error {velocity_error[k]:.4f} (stopped_velocity_tolerance " \
                        f"{self.stopped_velocity_tolerance})"
            parts.append(part)
        return "; ".join(parts)

    def outputs(self, now: float, force: bool = False) -> List[Output]:
        if not self.running or not (self.state_rate.due(now) or force):
            return []
        desired = self.desired(now)
        positions, velocities, _ = self.robot.joint_states(self.joints)
        return [TrajectoryState(topic=f"{self.name}/state", stamp=now, joint_names=list(self.joints),
                                desired_positions=[float(v) for v in desired.positions],
                                desired_velocities=[float(v) for v in desired.velocities],
                                actual_positions=list(positions), actual_velocities=list(velocities))]
