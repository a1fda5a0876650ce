"""The closed-loop reaching evaluation over ROS: the bullet node, tf_node and its TFs, the end effector by tf2.

The ROS-free evaluation (:func:`.evaluate.closed_loop`) drives :class:`.world.ReachWorld` itself, for speed; this
node measures the real system instead. It runs next to ``launch/reach_closed_loop.launch`` (the bullet UR10
world in real time, tf_node acting only) and, per episode, draws the same sphere and start pose as the
ROS-free evaluation of the same seed, teleports the arm (``set_model_configuration``) and the sphere
(``set_model_state``), and then only watches: tf_node turns each camera image into a JointTrajectory, and
success is ``world -> ee_link`` over tf2 within ``tolerance`` of the sphere before ``timeout`` seconds of
sim time (``/clock``). With ``moving`` the evaluator also moves the sphere during the episode, as the ROS-free
evaluation does (:func:`.evaluate.sphere_at`), by ``set_model_state`` every ``move_period`` s of wall time.
The results go to a JSON file in the summary's format.

    roslaunch tf_node reach_eval_ros.launch episodes:=100 out:=$PWD/results/reach/closed_loop_ros.json
"""
from __future__ import annotations

import json
import os
import time
from typing import Dict, List

import numpy as np
import rospy
import tf2_ros
from geometry_msgs.msg import Pose, Twist
from trajectory_msgs.msg import JointTrajectory

from tf_node.sim.thesis_ur10 import JOINT_NAMES
from tf_node.srv import SetModelConfiguration, SetModelState

from .dataset import RecorderConfig, make_world, start_pose
from .evaluate import sphere_at
from .planner import Planner


class RosEpisodes:
    def __init__(self, tolerance_m: float, timeout_s: float, move_period: float = 0.05):
        self.tolerance, self.timeout = tolerance_m, timeout_s
        # a moving sphere is placed at 20 Hz (the ROS-free evaluation: once per 0.25 s step)
        self.move_period = move_period
        for name in ("set_model_configuration", "set_model_state"):
            rospy.wait_for_service(name, timeout=30.0)
        self.set_joints = rospy.ServiceProxy("set_model_configuration", SetModelConfiguration)
        self.set_state = rospy.ServiceProxy("set_model_state", SetModelState)
        self.buffer = tf2_ros.Buffer()
        self.listener = tf2_ros.TransformListener(self.buffer)
        self.commands = 0
        rospy.Subscriber("arm_controller/command", JointTrajectory, self._on_command, queue_size=10)

    def _on_command(self, _msg) -> None:
        self.commands += 1

    def wait_for_tf_node(self, timeout_s: float = 60.0) -> None:
        deadline = time.monotonic() + timeout_s
        while self.commands == 0 and time.monotonic() < deadline and not rospy.is_shutdown():
            time.sleep(0.1)
        if self.commands == 0:
            raise RuntimeError("tf_node sent no arm_controller/command: is it running with the reach TFs?")

    def ee(self, since: rospy.Time):
        """ee_link in the world from a transform stamped after ``since``, or None if there is none yet."""
        try:
            t = self.buffer.lookup_transform("world", "ee_link", rospy.Time(0))
        except (tf2_ros.LookupException, tf2_ros.ConnectivityException, tf2_ros.ExtrapolationException):
            return None
        if t.header.stamp <= since:
            return None
        p = t.transform.translation
        return np.array([p.x, p.y, p.z])

    def place_sphere(self, sphere: np.ndarray) -> None:
        pose = Pose()
        pose.position.x, pose.position.y, pose.position.z = (float(v) for v in sphere)
        pose.orientation.w = 1.0
        if not self.set_state("sphere", pose, Twist(), "world").success:
            raise RuntimeError("set_model_state refused the sphere")

    def episode(self, q0: np.ndarray, sphere0: np.ndarray, moving: bool = False, bounds=None) -> Dict:
        """One episode; ``moving``: the sphere follows :func:`.evaluate.sphere_at` within ``bounds`` (low, high),
        placed every ``move_period`` s, and the distance is to where it is now."""
        sphere = np.array(sphere0, dtype=float)
        self.place_sphere(sphere)
        reply = self.set_joints("ur10", list(JOINT_NAMES), [float(v) for v in q0])
        if not reply.success:
            raise RuntimeError(f"set_model_configuration: {reply.status_message}")
        start = rospy.get_rostime()
        closest, success, seconds = float("inf"), False, self.timeout
        while not rospy.is_shutdown():
            elapsed = (rospy.get_rostime() - start).to_sec()
            if elapsed >= self.timeout:
                break
            if moving:
                sphere = sphere_at(sphere0, elapsed, *bounds)
                self.place_sphere(sphere)
            ee = self.ee(start)
            if ee is not None:
                distance = float(np.linalg.norm(ee - sphere))
                closest = min(closest, distance)
                if distance < self.tolerance:
                    success, seconds = True, elapsed
                    break
            time.sleep(self.move_period if moving else 0.02)
        return {"success": success, "seconds": seconds, "closest_cm": closest * 100}


def run(episodes: int, seed: int, timeout_s: float, tolerance_m: float, out: str, moving: bool = False) -> Dict:
    """``episodes`` episodes with the spheres and start poses of ``evaluate.closed_loop(seed=seed, moving=...)``."""
    world = make_world()  # for the draws only (the IK of the start poses), never stepped
    planner = Planner(world)
    low, high = world.workspace_bounds()
    rng = np.random.default_rng([seed, 1000 + int(moving)])  # as evaluate.closed_loop
    recorder = RecorderConfig(mode="uniform")
    runner = RosEpisodes(tolerance_m, timeout_s)
    runner.wait_for_tf_node()
    results: List[Dict] = []
    started = time.monotonic()
    for i in range(episodes):
        sphere = rng.uniform(low, high)
        q0 = start_pose(world, planner, "uniform", rng, recorder)
        results.append(runner.episode(q0, sphere, moving, (low, high)))
        last = results[-1]
        rospy.loginfo(f"reach over ROS: episode {i + 1}/{episodes}: {'reached' if last['success'] else 'missed'}, "
                      f"closest {last['closest_cm']:.1f} cm")
    ok = [r for r in results if r["success"]]
    summary = {"episodes": episodes, "success_rate": len(ok) / max(1, episodes),
               "median_seconds": float(np.median([r["seconds"] for r in ok])) if ok else None,
               "closest_cm_median": float(np.median([r["closest_cm"] for r in results])),
               "timeout_s": timeout_s, "tolerance_cm": tolerance_m * 100, "start": "uniform", "moving": moving,
               "seed": seed, "over_ros": True, "wall_seconds": round(time.monotonic() - started, 1),
               "episode_results": results}
    if out:
        os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
        with open(out + ".tmp", "w") as stream:
            json.dump(summary, stream, indent=1)
        os.replace(out + ".tmp", out)
    return summary


def main() -> None:
    rospy.init_node("reach_eval_ros")
    summary = run(int(rospy.get_param("~episodes", 100)), int(rospy.get_param("~seed", 100)),
                  float(rospy.get_param("~timeout_s", 15.0)), float(rospy.get_param("~tolerance_m", 0.05)),
                  rospy.get_param("~out", ""), bool(rospy.get_param("~moving", False)))
    rospy.loginfo(f"reach over ROS: {summary['success_rate']:.0%} of {summary['episodes']} spheres within "
                  f"{summary['tolerance_cm']:.0f} cm; median {summary['median_seconds']} s")
    rospy.signal_shutdown("evaluation done")
