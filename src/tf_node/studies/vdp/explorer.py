"""Exploration and trajectory recording for the VDP study: a relay between tf_node and the Husky world.

tf_node's action TF publishes ``cmd_vel``; the world listens on ``cmd_vel_applied`` (remapped in the
launch file); this node forwards each command and, on a schedule, first respawns the Husky through the
world's ``set_model_state`` service. Doing the respawn *before* forwarding the command keeps lockstep runs
exactly repeatable: the world advances only after the relay has answered.

Schedules (ROS-free, :class:`RespawnSchedule`):

* ``random``: every ``every_steps`` commands, a pose uniform in the 5 m x 5 m area with a uniform heading
  (online learning's exploration; the thesis's online run had none);
* ``starts``: the given start poses one after the other, ``steps_per_start`` commands each (the
  network-driven trajectories of figure 16). The relay records the pose each command answered and writes
  them to ``~record_csv`` (columns segment, step, sim_time, x, y, yaw) when the last start is done.

With ``~max_steps`` > 0 the relay forwards that many commands and then no more (``~done`` becomes true): a
lockstep world with ``lockstep_timeout: 0`` stops there, so an online trial ends after exactly so many actor
steps and learner updates whatever the wall clock does (the study used to stop tf_node by polling its update
count, which let a timing-dependent number of extra updates into the checkpoint). ``starts`` ends after the
last start the same way.

Private parameters: ``~mode`` (random | starts | none), ``~every_steps``, ``~half_width``, ``~seed``,
``~starts`` (list of [x, y, yaw]), ``~steps_per_start``, ``~record_csv``, ``~model_name`` (husky),
``~spawn_z`` (0.15 m, the world's start height), ``~max_steps`` (0 = no limit).
"""
from __future__ import annotations

import csv
import math
import os
import threading
from typing import List, Optional, Sequence, Tuple

import numpy as np

Pose2D = Tuple[float, float, float]


class RespawnSchedule:
    """Which pose (if any) the Husky is put at before command number ``step`` (0-based) is forwarded."""

    def __init__(self, mode: str = "none", every_steps: int = 10, half_width: float = 2.5, seed: int = 0,
                 starts: Sequence[Sequence[float]] = (), steps_per_start: int = 1000):
        if mode not in ("none", "random", "starts"):
            raise ValueError(f"mode: none, random or starts, got {mode!r}")
        if mode == "random" and every_steps < 1:
            raise ValueError(f"every_steps: must be >= 1, got {every_steps}")
        if mode == "starts" and (not starts or steps_per_start < 1):
            raise ValueError("starts: need at least one start and steps_per_start >= 1")
        self.mode, self.every_steps, self.half_width = mode, int(every_steps), float(half_width)
        self.starts = [tuple(float(v) for v in s) for s in starts]
        self.steps_per_start = int(steps_per_start)
        self.rng = np.random.default_rng(seed)

    def segment(self, step: int) -> int:
        """Index of the start (``starts``) or respawn (``random``) that command ``step`` belongs to."""
        if self.mode == "starts":
            return step // self.steps_per_start
        if self.mode == "random":
            return step // self.every_steps
        return 0

    def done(self, step: int) -> bool:
        """``starts``: every start has had its steps; the others never finish."""
        return self.mode == "starts" and step >= len(self.starts) * self.steps_per_start

    def respawn(self, step: int) -> Optional[Pose2D]:
        """The pose to teleport to before command ``step``, or ``None``. Call once per step, in order."""
        if self.mode == "random" and step % self.every_steps == 0:
            x, y = self.rng.uniform(-self.half_width, self.half_width, size=2)
            return float(x), float(y), float(self.rng.uniform(-math.pi, math.pi))
        if self.mode == "starts" and step % self.steps_per_start == 0 and not self.done(step):
            return self.starts[step // self.steps_per_start]
        return None


def write_record(path: str, rows: List[Tuple[int, int, float, float, float, float]]) -> None:
    """The recorded poses as CSV (segment, step, sim_time, x, y, yaw), written atomically."""
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    temporary = path + ".tmp"
    with open(temporary, "w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(["segment", "step", "sim_time", "x", "y", "yaw"])
        writer.writerows(rows)
    os.replace(temporary, path)


def main(argv=None) -> None:
    """Entry point of scripts/vdp_explorer (the only ROS-aware code of this module)."""
    import rospy
    from geometry_msgs.msg import Pose, Twist
    from nav_msgs.msg import Odometry

    from tf_node.srv import SetModelState, SetModelStateRequest
    from tf_node.studies.vdp.steering import yaw_from_quaternion

    rospy.init_node("vdp_explorer")
    schedule = RespawnSchedule(rospy.get_param("~mode", "random"), rospy.get_param("~every_steps", 10),
                               rospy.get_param("~half_width", 2.5), rospy.get_param("~seed", 0),
                               rospy.get_param("~starts", []), rospy.get_param("~steps_per_start", 1000))
    record_csv = rospy.get_param("~record_csv", "")
    model_name = rospy.get_param("~model_name", "husky")
    spawn_z = float(rospy.get_param("~spawn_z", 0.15))
    max_steps = int(rospy.get_param("~max_steps", 0))
    rospy.wait_for_service("set_model_state")
    set_state = rospy.ServiceProxy("set_model_state", SetModelState, persistent=True)
    out = rospy.Publisher("cmd_vel_applied", Twist, queue_size=10)
    latest = {"odom": None}
    odom_arrived = threading.Condition()
    rows: List[Tuple[int, int, float, float, float, float]] = []
    state = {"step": 0, "recorded_stamp": None, "finished": False}

    def on_odom(msg: Odometry) -> None:
        with odom_arrived:
            latest["odom"] = msg
            odom_arrived.notify_all()

    def on_command(msg: Twist) -> None:
        step = state["step"]
        if state["finished"]:
            return
        if schedule.mode == "starts":
            # the pose this command answered: the newest odom (lockstep: published just before the command). It
            # comes on another connection than the command and may be late under load: wait for it, or a run
            # would record a stale pose now and then (a long wait only means that the world is not lockstep)
            with odom_arrived:
                if not odom_arrived.wait_for(lambda: latest["odom"] is not None
                                             and latest["odom"].header.stamp != state["recorded_stamp"], timeout=5.0):
                    rospy.logwarn("vdp_explorer: no new odom for command %d within 5 s", step)
                odom = latest["odom"]
            if odom is not None and step > 0:
                p, q = odom.pose.pose.position, odom.pose.pose.orientation
                state["recorded_stamp"] = odom.header.stamp
                rows.append((schedule.segment(step - 1), step - 1, odom.header.stamp.to_sec(), p.x, p.y,
                             yaw_from_quaternion(q.x, q.y, q.z, q.w)))
            if schedule.done(step):
                state["finished"] = True
                if record_csv:
                    write_record(record_csv, rows)
                rospy.set_param("~done", True)
                rospy.loginfo("vdp_explorer: %d starts driven, poses in %s", len(schedule.starts), record_csv)
                return
        if 0 < max_steps <= step:
            if not state["finished"]:
                state["finished"] = True
                rospy.set_param("~done", True)
                rospy.loginfo("vdp_explorer: %d commands forwarded, no more (max_steps)", step)
            return
        pose = schedule.respawn(step)
        if pose is not None:
            request = SetModelStateRequest(model_name=model_name, reference_frame="world")
            request.pose = Pose()
            request.pose.position.x, request.pose.position.y, request.pose.position.z = pose[0], pose[1], spawn_z
            request.pose.orientation.z, request.pose.orientation.w = math.sin(pose[2] / 2), math.cos(pose[2] / 2)
            response = set_state(request)
            if not response.success:
                rospy.logwarn("vdp_explorer: set_model_state failed: %s", response.status_message)
        state["step"] = step + 1
        out.publish(msg)

    rospy.Subscriber("odom", Odometry, on_odom, queue_size=10)
    rospy.Subscriber("cmd_vel", Twist, on_command, queue_size=10)
    rospy.set_param("~done", False)
    rospy.spin()
