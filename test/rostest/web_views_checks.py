#!/usr/bin/env python3
"""The page's world and RL views in Debian's headless chromium, beside a study's launch (~views: camera or rl):

- camera (reach_closed_loop.test): the UR10's camera panel shows the world's frames, of the image topic's size,
  not blank, and refreshed;
- rl (rl_small.test): the evaluations' return and success rate plots hold points, gain the next evaluation's,
  and show the values tf_node published.
"""
import os
import unittest

import rospy
import rostest
from sensor_msgs.msg import Image
from std_msgs.msg import Float32

from tf_node.testing.waiting import wait_for
from tf_node.web.browser import headless_chromium

# The camera's pixels, sampled through a canvas: their spread (0-255) tells a rendered world from a blank frame.
PIXEL_SPREAD = """
const img = document.getElementById('camera');
if (!img || img.hidden || !img.complete || !img.naturalWidth) return null;
const canvas = document.createElement('canvas');
canvas.width = img.naturalWidth; canvas.height = img.naturalHeight;
const g = canvas.getContext('2d'); g.drawImage(img, 0, 0);
const data = g.getImageData(0, 0, canvas.width, canvas.height).data;
let low = 255, high = 0;
for (let i = 0; i < data.length; i += 4 * 97) { const v = data[i + 1]; low = Math.min(low, v); high = Math.max(high, v); }
return [img.naturalWidth, img.naturalHeight, high - low];
"""


class WebViews(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("web_views_checks")
        cls.url, cls.token = rospy.get_param("~url"), rospy.get_param("~token")
        cls.views = rospy.get_param("~views")
        cls.shots = rospy.get_param("~screenshot_dir", "")
        cls.images, cls.returns, cls.successes = [], [], []
        if cls.views == "camera":
            rospy.Subscriber("/camera/image_raw", Image, cls.images.append, queue_size=2)
        else:
            rospy.Subscriber("/tf_node/episode_return", Float32, cls.returns.append, queue_size=100)
            rospy.Subscriber("/tf_node/success_rate", Float32, cls.successes.append, queue_size=100)
        cls.driver = headless_chromium(1400, 1250)
        cls.driver.get(f"{cls.url}?token={cls.token}")
        wait_for(lambda: cls.js("return !!(window.tfPage && tfPage.ready && tfPage.connected())"), 20,
                 "the page to load and its websocket to connect")

    @classmethod
    def tearDownClass(cls):
        cls.driver.quit()

    @classmethod
    def js(cls, script):
        return cls.driver.execute_script(script)

    def shot(self, name):
        if self.shots:
            os.makedirs(self.shots, exist_ok=True)
            self.driver.save_screenshot(os.path.join(self.shots, name))

    def test_views(self):
        if self.views == "camera":
            self.check_camera()
        elif self.views == "rl":
            self.check_rl_plots()
        else:
            self.fail(f"~views: camera or rl, got {self.views!r}")

    def check_camera(self):
        self.js("window.cameraFrames = 0; document.getElementById('camera')"
                ".addEventListener('load', () => { window.cameraFrames += 1; })")
        first = wait_for(lambda: self.js(PIXEL_SPREAD), 10, "a camera frame in the page")
        image = wait_for(lambda: self.images[-1] if self.images else None, 10, "an image on /camera/image_raw")
        width, height, spread = first
        self.assertEqual((width, height), (image.width, image.height), "the frame is not the camera topic's size")
        self.assertGreater(spread, 20, "a blank frame: the world is not rendered in it")
        # The page asks for the newest frame 200 ms after each one loads: at least a few more within 3 s.
        wait_for(lambda: self.js("return window.cameraFrames") >= 3, 3.0, "the camera panel to refresh")
        self.assertTrue(self.js("return document.getElementById('world-panel').hidden === false"))
        self.shot("page_camera.png")

    def check_rl_plots(self):
        # tf_node publishes each evaluation's mean return and success rate (every 1,000 env steps here, ~5 s;
        # rostest starts the launch afresh for each test).
        returns = wait_for(lambda: self.js("return tfPage.plottedPoints('episode_return')"), 40,
                           "the first evaluation's point in the episode return plot")
        successes = self.js("return tfPage.plottedPoints('success_rate')")
        self.assertGreaterEqual(successes, 1)
        # The next evaluation: both plots gain its point, live.
        wait_for(lambda: self.js("return tfPage.plottedPoints('episode_return')") > returns
                 and self.js("return tfPage.plottedPoints('success_rate')") > successes, 30,
                 "the next evaluation's points in both plots")
        wait_for(lambda: self.returns and self.successes, 5, "episode_return and success_rate on ROS")
        # The plotted values are the published ones (float32 on the wire, JSON in between).
        published = {round(float(m.data), 4) for m in self.successes}
        self.assertIn(round(float(self.js("return tfPage.lastValue('success_rate')")), 4), published)
        last_return = float(self.js("return tfPage.lastValue('episode_return')"))
        self.assertTrue(any(abs(last_return - m.data) < 1e-3 for m in self.returns[-50:]),
                        f"the page's last return {last_return} was not published lately")
        for chart in ("episode_return", "success_rate"):
            hidden = self.js(f"return document.getElementById('plot-{chart}').hidden")
            self.assertFalse(hidden, f"the {chart} chart is hidden")
        self.shot("page_rl.png")


if __name__ == "__main__":
    rostest.rosrun("tf_node", "web_views", WebViews)
