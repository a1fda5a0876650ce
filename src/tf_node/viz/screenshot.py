"""rviz screenshots of the studies under Xvfb (``make rviz-screenshots``): results/rviz/{vdp,reach}.png.

Each study runs for real through its launch file with ``rviz:=true`` on a private master: the VDP world with
the Husky driven by the exact field (config/vdp_record.yaml, no respawns, so its path winds onto the cycle),
and the reaching closed loop with the rostest's trained net (test/rostest/reach_closed_loop.pt) reaching for
spheres this script moves. rviz renders with Mesa's software GL into an Xvfb screen, grabbed with Pillow.

    python -m tf_node.viz.screenshot --out results/rviz [--study vdp|reach|all] [--seconds 45]
"""
from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import time
from typing import List, Optional

from tf_node.ros.master import PrivateMaster
from tf_node.studies.vdp.launcher import Launch, package_path

SCREEN = (1200, 800)


class Xvfb:
    """A virtual X screen on the first free display number from 90."""

    def __init__(self, size=SCREEN):
        if not shutil.which("Xvfb"):
            raise RuntimeError("Xvfb is not installed (tools/setup.sh installs xvfb)")
        self.display = next(n for n in range(90, 200) if not os.path.exists(f"/tmp/.X{n}-lock"))
        self.name = f":{self.display}"
        self.process = subprocess.Popen(["Xvfb", self.name, "-screen", "0", f"{size[0]}x{size[1]}x24", "-nolisten",
                                         "tcp"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        deadline = time.monotonic() + 10
        while not os.path.exists(f"/tmp/.X11-unix/X{self.display}"):
            if self.process.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f"Xvfb {self.name} did not start")
            time.sleep(0.1)

    def grab(self, path: str) -> None:
        from PIL import ImageGrab  # Pillow's wheels grab X screens through XCB

        ImageGrab.grab(xdisplay=self.name).save(path)

    def close(self) -> None:
        self.process.terminate()
        self.process.wait(10)


def move_sphere(positions: List[List[float]], pause_s: float) -> None:
    """Teleport the reaching sphere through ``positions`` (the bullet node's set_model_state)."""
    import rospy
    from geometry_msgs.msg import Pose, Twist

    from tf_node.srv import SetModelState

    rospy.wait_for_service("/set_model_state", 30)
    call = rospy.ServiceProxy("/set_model_state", SetModelState)
    for x, y, z in positions:
        pose = Pose()
        pose.position.x, pose.position.y, pose.position.z = x, y, z
        pose.orientation.w = 1.0
        call(model_name="sphere", pose=pose, twist=Twist(), reference_frame="world")
        time.sleep(pause_s)


def shoot(study: str, out_dir: str, seconds: float, work_dir: str) -> str:
    master = PrivateMaster(os.path.join(work_dir, study))
    screen = Xvfb()
    env = dict(master.env, DISPLAY=screen.name, LIBGL_ALWAYS_SOFTWARE="1")
    if study == "vdp":
        launch = Launch("vdp_online.launch", {"config": package_path("config", "vdp_record.yaml"),
                                              "explore": False, "rviz": True},
                        os.path.join(work_dir, "vdp.log"), env)
    else:
        launch = Launch("reach_closed_loop.launch",
                        {"checkpoint": package_path("test", "rostest", "reach_closed_loop.pt"), "rviz": True},
                        os.path.join(work_dir, "reach.log"), env)
    path = os.path.join(out_dir, f"{study}.png")
    try:
        if study == "reach":
            import rospy

            rospy.init_node("rviz_screenshot", anonymous=True, disable_signals=True)
            time.sleep(8)  # tf_node and rviz up
            # spheres inside the workspace (thesis_ur10.WORKSPACE_LOW/HIGH: x 0.45..0.95, y -0.5..0.5, z 0.2..0.7)
            move_sphere([[0.6, 0.35, 0.45], [0.8, -0.3, 0.35], [0.55, -0.1, 0.6], [0.75, 0.2, 0.3]],
                        max(2.0, (seconds - 8) / 4))
        else:
            time.sleep(seconds)
        if not launch.alive():
            raise RuntimeError(f"roslaunch exited early ({launch.log_path}):\n{launch.tail()}")
        screen.grab(path)
    finally:
        launch.stop()
        screen.close()
        master.close()
    return path


def main(argv: Optional[List[str]] = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default="results/rviz")
    parser.add_argument("--study", choices=("vdp", "reach", "all"), default="all")
    parser.add_argument("--seconds", type=float, default=40.0, help="how long each study runs before the shot")
    args = parser.parse_args(argv)
    out_dir = os.path.abspath(args.out)
    work_dir = os.path.join(out_dir, "tmp")
    os.makedirs(work_dir, exist_ok=True)
    for study in (("vdp", "reach") if args.study == "all" else (args.study,)):
        print(f"rviz screenshot: {shoot(study, out_dir, args.seconds, work_dir)}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
