"""The page's world and RL views in Debian's headless chromium, checked from a study's own checker (a test
method of its own, in the same launch: rostest starts the launch afresh for each <test>):

- :func:`check_camera` (reach_closed_loop_checks): the UR10's camera panel shows the world's frames, of the
  image topic's size, not blank, and refreshed;
- :func:`check_rl_plots` (rl_small_checks): the evaluations' return and success rate plots hold points, gain the
  next evaluation's, and show the values tf_node published.

The page's URL and token are the checker's private parameters ``~web_url`` and ``~web_token``;
``~screenshot_dir`` keeps a PNG (make web-screenshots).
"""
import contextlib
import os

import rospy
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


@contextlib.contextmanager
def opened_page():
    """The page of ``~web_url`` with ``~web_token``, loaded and connected; yields (driver, js, shot)."""
    url, token = rospy.get_param("~web_url"), rospy.get_param("~web_token")
    shots = rospy.get_param("~screenshot_dir", "")
    driver = headless_chromium(1400, 1250)
    try:
        driver.get(f"{url}?token={token}")
        js = driver.execute_script

        def shot(name):
            if shots:
                os.makedirs(shots, exist_ok=True)
                driver.save_screenshot(os.path.join(shots, name))

        wait_for(lambda: js("return !!(window.tfPage && tfPage.ready && tfPage.connected())"), 20,
                 "the page to load and its websocket to connect")
        yield driver, js, shot
    finally:
        driver.quit()


SHOWN = "return getComputedStyle(document.getElementById('%s')).display !== 'none'"
"""What the page shows, not what the element's ``hidden`` says: a display rule in the CSS can override it."""


def check_camera(test):
    images = []
    rospy.Subscriber("camera/image_raw", Image, images.append, queue_size=2)
    with opened_page() as (_, js, shot):
        js("window.cameraFrames = 0; document.getElementById('camera')"
           ".addEventListener('load', () => { window.cameraFrames += 1; })")
        width, height, spread = wait_for(lambda: js(PIXEL_SPREAD), 10, "a camera frame in the page")
        image = wait_for(lambda: images[-1] if images else None, 10, "an image on camera/image_raw")
        test.assertEqual((width, height), (image.width, image.height), "the frame is not the camera topic's size")
        test.assertGreater(spread, 20, "a blank frame: the world is not rendered in it")
        # The page asks for the newest frame 200 ms after each one loads: at least a few more within 3 s.
        wait_for(lambda: js("return window.cameraFrames") >= 3, 3.0, "the camera panel to refresh")
        test.assertEqual(js(SHOWN % "world-panel"), True, "the World panel is not shown")
        shot("page_camera.png")


def check_rl_plots(test):
    returns, successes = [], []
    rospy.Subscriber("/tf_node/episode_return", Float32, returns.append, queue_size=100)
    rospy.Subscriber("/tf_node/success_rate", Float32, successes.append, queue_size=100)
    with opened_page() as (_, js, shot):
        # tf_node publishes each evaluation's mean return and success rate (every 1,000 env steps here, ~5 s);
        # the page has them from its start (its snapshot), and the next evaluation adds a point to both, live.
        points = wait_for(lambda: js("return tfPage.plottedPoints('episode_return')"), 40,
                          "an evaluation's point in the episode return plot")
        successes_plotted = js("return tfPage.plottedPoints('success_rate')")
        test.assertGreaterEqual(successes_plotted, 1)
        wait_for(lambda: js("return tfPage.plottedPoints('episode_return')") > points
                 and js("return tfPage.plottedPoints('success_rate')") > successes_plotted, 30,
                 "the next evaluation's points in both plots")
        wait_for(lambda: returns and successes, 5, "episode_return and success_rate on ROS")
        # The plotted values are the published ones (float32 on the wire, JSON in between).
        last_success = float(js("return tfPage.lastValue('success_rate')"))
        test.assertTrue(any(abs(last_success - m.data) < 1e-4 for m in successes), last_success)
        last_return = float(js("return tfPage.lastValue('episode_return')"))
        test.assertTrue(any(abs(last_return - m.data) < 1e-3 for m in returns),
                        f"the page's last return {last_return} was not published")
        for chart in ("episode_return", "success_rate"):
            test.assertEqual(js(SHOWN % f"plot-{chart}"), True, f"{chart} hidden")
        # rl_small's page has no camera and no odometry: no empty "World" panel (a CSS display rule once
        # overrode the hidden attribute, so the element said hidden while the page showed it)
        test.assertEqual(js(SHOWN % "world-panel"), False, "an empty World panel is shown")
        shot("page_rl.png")
