"""The page with the UR10's camera (``make web-screenshots``, beside the browser test's VDP shots):
results/web/page_reach.png.

The reaching closed loop runs through ``reach_closed_loop.launch web:=true`` on a private master with the
rostest's trained net (test/rostest/reach_closed_loop.pt), this script moves the sphere, and Debian's
headless chromium shows the page (camera image, plots, log) once the camera and the actor-loop chart are live.

    python -m tf_node.web.screenshot --out results/web
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from typing import List, Optional

from tf_node.ros.master import PrivateMaster, free_port
from tf_node.studies.vdp.launcher import Launch, package_path
from tf_node.viz.screenshot import move_sphere
from tf_node.web.browser import headless_chromium

TOKEN = "screenshot"


def main(argv: Optional[List[str]] = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default="results/web")
    args = parser.parse_args(argv)
    out_dir = os.path.abspath(args.out)
    work_dir = os.path.join(out_dir, "tmp")
    master = PrivateMaster(work_dir)
    port = free_port()
    launch = Launch("reach_closed_loop.launch",
                    {"checkpoint": package_path("test", "rostest", "reach_closed_loop.pt"), "web": True,
                     "web_port": port, "web_token": TOKEN}, os.path.join(work_dir, "reach_web.log"), master.env)
    driver = None
    try:
        import rospy

        rospy.init_node("web_screenshot", anonymous=True, disable_signals=True)
        move_sphere([[0.6, 0.35, 0.45]], 1.0)  # waits for the world
        driver = headless_chromium(1400, 1250)
        deadline = time.monotonic() + 60
        while True:
            try:
                driver.get(f"http://127.0.0.1:{port}/?token={TOKEN}")
                break
            except Exception:  # noqa: BLE001 - the web node is not listening yet
                if time.monotonic() > deadline or not launch.alive():
                    raise
                time.sleep(1.0)

        def live() -> bool:
            return bool(driver.execute_script(
                "return !!(window.tfPage && tfPage.ready && tfPage.connected()) && tfPage.plottedPoints('loop') > 3"
                " && document.getElementById('camera').naturalWidth > 0"))

        move_sphere([[0.8, -0.3, 0.35], [0.55, -0.1, 0.6]], 3.0)
        while not live():
            if time.monotonic() > deadline or not launch.alive():
                raise RuntimeError(f"the page did not come live ({launch.log_path}):\n{launch.tail()}")
            time.sleep(0.5)
        path = os.path.join(out_dir, "page_reach.png")
        driver.save_screenshot(path)
        print(f"web screenshot: {path}")
    finally:
        if driver is not None:
            driver.quit()
        launch.stop()
        master.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
