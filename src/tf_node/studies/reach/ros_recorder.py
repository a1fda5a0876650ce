"""The reaching data set recorded over ROS, against a running bullet node (``ur10_world.launch paused:=true``).

:func:`.dataset.record` drives a world through six calls: place the sphere, put the arm at a pose, step,
render, read the joints. :class:`RosUr10` answers those over ROS — ``set_model_state``,
``set_model_configuration``, ``step_world`` and the ``camera/image_raw``, ``camera/depth/image_raw`` and
``joint_states`` the node publishes after the step — and everything else (IK, forward kinematics, limits, the
workspace: the planner's own model of the arm, as MoveIt! has one) from a local :class:`.world.ReachWorld` that is never
stepped. ``make reach`` records this way (``recorder: ros``, about 17-20 trajectories/s here); ``recorder: direct``
drives the simulation itself, about 3 times faster, and ``test/rostest/reach_recorder_ros.test`` checks that both give
the same samples.

    roslaunch tf_node ur10_world.launch paused:=true &
    python -m tf_node.studies.reach.ros_recorder --out data/reach/ros --mode uniform --trajectories 50
"""
from __future__ import annotations

import json
import threading
from typing import Optional, Sequence, Tuple

import numpy as np
import rospy
from geometry_msgs.msg import Pose, Twist
from sensor_msgs.msg import Image, JointState

from tf_node.sim.thesis_ur10 import JOINT_NAMES, MODEL, SPHERE
from tf_node.srv import SetModelConfiguration, SetModelState, StepWorld

from .dataset import depth_from_msg, joints_from_msg, make_world, parse_recorder_args, record, rgb_from_msg


class RosUr10:
    """The world interface :func:`.dataset.record` uses, over ROS; see the module text."""

    def __init__(self, timeout_s: float = 10.0):
        self._model = make_world()  # planning model only
        self.timeout = timeout_s
        for name in ("set_model_state", "set_model_configuration", "step_world"):
            rospy.wait_for_service(name, timeout=30.0)
        self._set_state = rospy.ServiceProxy("set_model_state", SetModelState)
        self._set_joints = rospy.ServiceProxy("set_model_configuration", SetModelConfiguration)
        self._step = rospy.ServiceProxy("step_world", StepWorld)
        self._cond = threading.Condition()
        self._latest = {"rgb": None, "depth": None, "joints": None}
        self._subscribers = [rospy.Subscriber("camera/image_raw", Image, self._keep, "rgb", queue_size=5),
                             rospy.Subscriber("camera/depth/image_raw", Image, self._keep, "depth", queue_size=5),
                             rospy.Subscriber("joint_states", JointState, self._keep, "joints", queue_size=5)]
        self._sim_time: Optional[float] = None

    def close(self) -> None:
        """Unsubscribe and drop the service connections (a process may record several data sets)."""
        for subscriber in self._subscribers:
            subscriber.unregister()
        for proxy in (self._set_state, self._set_joints, self._step):
            proxy.close()

    def __getattr__(self, name):  # IK, FK, limits, workspace, config: the planning model's
        if name.startswith("_"):
            raise AttributeError(name)
        return getattr(self._model, name)

    def _keep(self, msg, key: str) -> None:
        with self._cond:
            self._latest[key] = msg
            self._cond.notify_all()

    def set_sphere_position(self, xyz: Sequence[float]) -> None:
        pose = Pose()
        pose.position.x, pose.position.y, pose.position.z = (float(v) for v in xyz)
        pose.orientation.w = 1.0
        reply = self._set_state(SPHERE, pose, Twist(), "world")
        if not reply.success:
            raise RuntimeError(f"set_model_state: {reply.status_message}")

    def set_joint_positions(self, q: Sequence[float]) -> None:
        reply = self._set_joints(MODEL, list(JOINT_NAMES), [float(v) for v in q])
        if not reply.success:
            raise RuntimeError(f"set_model_configuration: {reply.status_message}")

    def step(self, steps: int = 1) -> None:
        reply = self._step(int(steps))
        if not reply.success:
            raise RuntimeError(f"step_world: {reply.status_message}")
        self._sim_time = reply.sim_time

    def _observation(self) -> Tuple[Image, Image, JointState]:
        """The images and joint states the node published after the last step (stamped with its sim time)."""
        def fresh(msg):
            return msg is not None and self._sim_time is not None and \
                abs(msg.header.stamp.to_sec() - self._sim_time) < 1e-6
        with self._cond:
            if not self._cond.wait_for(lambda: all(fresh(m) for m in self._latest.values()), self.timeout):
                raise TimeoutError(f"no camera image, depth and joint states stamped {self._sim_time} within "
                                   f"{self.timeout} s: is the bullet node running the UR10 world, paused?")
            return self._latest["rgb"], self._latest["depth"], self._latest["joints"]

    def camera_rgbd(self) -> Tuple[np.ndarray, np.ndarray]:
        rgb, depth, _ = self._observation()
        return rgb_from_msg(rgb), depth_from_msg(depth)

    def joint_positions(self) -> np.ndarray:
        return joints_from_msg(self._observation()[2], JOINT_NAMES)


def main(argv=None) -> None:
    out, config = parse_recorder_args(rospy.myargv()[1:] if argv is None else argv,
                                      "Record the UR10 reaching data set over ROS (resumable).")
    rospy.init_node("reach_recorder", anonymous=True)
    summary = record(out, config, world=RosUr10())
    print(json.dumps(summary, indent=2))


if __name__ == "__main__":
    main()
