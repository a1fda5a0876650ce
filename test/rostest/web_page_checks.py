#!/usr/bin/env python3
"""Checks of web_page.test: the page in Debian's headless chromium (Selenium with chromium-driver)."""
import os
import re
import socket
import stat
import subprocess
import sys
import time
import unittest

import rosnode
import rospkg
import rospy
import rostest
from rosgraph_msgs.msg import Log
from selenium.webdriver.common.by import By
from selenium.webdriver.common.keys import Keys

from nav_msgs.msg import Odometry

from tf_node.msg import NodeStatus
from tf_node.web.browser import headless_chromium
from tf_node.testing.waiting import wait_for

BROKEN = "def broken(:"
BODY_LINE = "    p = msg.pose.pose.position"  # a statement in a 4-space function body of vdp_husky.py
CLOCK = re.compile(r"^\d{1,2}:\d{2}:\d{2}$")


def port_open(url):
    host, port = url.split("//")[1].split("/")[0].split(":")
    try:
        with socket.create_connection((host, int(port)), timeout=0.5):
            return True
    except OSError:
        return False


class WebPage(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("web_page_checks")
        cls.url, cls.token = rospy.get_param("~url"), rospy.get_param("~token")
        cls.second_url, cls.second_token = rospy.get_param("~second_url"), rospy.get_param("~second_token")
        cls.shots = rospy.get_param("~screenshot_dir", "")
        cls.rosout = []
        rospy.Subscriber("/rosout", Log, cls.rosout.append, queue_size=1000)
        cls.statuses = []
        rospy.Subscriber("/tf_node/status", NodeStatus, cls.statuses.append, queue_size=100)
        cls.odom = []
        rospy.Subscriber("/husky/odom", Odometry, cls.odom.append, queue_size=100)
        wait_for(lambda: port_open(cls.url), 60, "the web node's port")
        wait_for(lambda: port_open(cls.second_url), 60, "the second web node's port")
        rospy.wait_for_service("/tf_node/stop_learning", 60)
        cls.driver = headless_chromium(1400, 1250)

    @classmethod
    def tearDownClass(cls):
        cls.driver.quit()

    def js(self, script):
        return self.driver.execute_script(script)

    def shot(self, name):
        if self.shots:
            os.makedirs(self.shots, exist_ok=True)
            self.driver.save_screenshot(os.path.join(self.shots, name))

    def test_page(self):
        driver = self.driver
        driver.get(f"{self.url}?token={self.token}")
        wait_for(lambda: self.js("return !!(window.tfPage && tfPage.ready && tfPage.connected())"), 15,
                 "the page to load and its websocket to connect")
        self.assertNotIn("token", driver.current_url, "the token URL redirects to a clean address")
        original = self.js("return tfPage.text()")
        self.assertIn("@world_state", original)
        self.assertEqual(self.js("return tfPage.badge()"), "live")

        # Enter in a 4-space function body indents 4 spaces (the indent unit follows the file, not CodeMirror's 2)
        self.assertEqual(self.js("return tfPage.indentUnit()"), "    ")
        body = original.split("\n").index(BODY_LINE) + 1
        self.js(f"const line = tfPage.view.state.doc.line({body}); "
                "tfPage.view.dispatch({selection: {anchor: line.to}}); tfPage.view.focus()")
        driver.switch_to.active_element.send_keys(Keys.ENTER, "q = 1")
        self.assertEqual(self.js("return tfPage.text()").split("\n")[body], "    q = 1",
                         "the line Enter opened in a 4-space body")
        driver.execute_script("tfPage.setText(arguments[0])", original)

        # the token URL: in a 0600 file, never in a ROS log (checked on /rosout at the end)
        url_file = os.path.join(rospkg.get_ros_home(), "tf_node_web", "page-8765.url")
        self.assertEqual(stat.S_IMODE(os.stat(url_file).st_mode), 0o600)
        with open(url_file) as stream:
            self.assertEqual(stream.read().strip(), f"{self.url}?token={self.token}")

        # the loss plot gains points (learning starts after the replay's 100 samples)
        first = wait_for(lambda: self.js("return tfPage.plottedPoints('loss')"), 30, "a first loss point")
        wait_for(lambda: self.js("return tfPage.plottedPoints('loss')") >= first + 3, 10, "more loss points")
        # the time axis reads as a clock (h:mm:ss, not ":00 :30"), both axes have titles
        x_axis, y_axis = self.js("return tfPage.axis('loss')")
        self.assertTrue(x_axis["ticks"] and all(CLOCK.match(t) for t in x_axis["ticks"]), x_axis)
        self.assertEqual((x_axis["label"], y_axis["label"]), ("time (h:mm:ss)", "loss"))
        # the actor loop's legend shows the newest median and p99 (it read "--" for good before)
        wait_for(lambda: self.js("return tfPage.plottedPoints('loop')"), 10, "actor-loop points")
        legend, newest = self.js("return [tfPage.legend('loop'), "
                                 "{median: tfPage.lastValue('loop_median_ms'), p99: tfPage.lastValue('loop_p99_ms')}]")
        self.assertTrue(CLOCK.match(legend["newest at"]), legend)
        for label in ("median", "p99"):
            self.assertNotEqual(legend[label], "--", legend)
            # the newest value, as the legend rounds it (3 significant digits, or 2 decimals from 1 on)
            self.assertLess(abs(float(legend[label]) - newest[label]), 0.006 + 0.006 * abs(newest[label]),
                            (legend, newest))
        # the top view has a scale: metre labels on its grid and a 1 m bar
        labels = self.js("return tfPage.topViewLabels()")
        for text in ("-3", "0", "3", "x (m)", "y (m)", "1 m"):
            self.assertIn(text, labels)

        # a syntax error typed at the end of the file, saved with the Save button
        driver.find_element(By.CSS_SELECTOR, "#editor .cm-content").click()
        editor = driver.switch_to.active_element
        editor.send_keys(Keys.CONTROL, Keys.END)
        editor.send_keys(Keys.ENTER, Keys.ENTER, BROKEN)
        typed = self.js("return tfPage.text()")
        line = next(i for i, text in enumerate(typed.split("\n"), 1) if text.startswith("def broken("))
        driver.find_element(By.ID, "save").click()
        saved = time.monotonic()
        wait_for(lambda: line in self.js("return tfPage.markedLines()"), 2.0, f"the error marker on line {line}")
        latency = time.monotonic() - saved
        diagnostics = self.js("return tfPage.diagnostics()")
        self.assertEqual([d["line"] for d in diagnostics], [line])
        self.assertIn("SyntaxError", diagnostics[0]["message"])
        items = driver.find_elements(By.CSS_SELECTOR, "#error-list li.tf-error")
        self.assertTrue(any(f":{line} " in item.text and "SyntaxError" in item.text for item in items))
        with open("/tmp/tf_node_web_test/vdp_husky.py") as stream:
            self.assertIn(BROKEN, stream.read(), "the save reached the file tf_node watches")
        rospy.loginfo(f"web_page: marker on line {line} {latency:.2f} s after Save")
        # tf_node's own log line about it reaches the page's log (rosout)
        wait_for(lambda: "SyntaxError" in driver.find_element(By.ID, "log").text, 5.0,
                 "tf_node's rosout line about the error in the page's log")
        driver.execute_script("document.querySelector('#editor .cm-scroller').scrollTop = 1e6")
        self.shot("page_error_marker.png")

        # fixed: the marker clears
        driver.execute_script("tfPage.setText(arguments[0])", original)
        driver.find_element(By.ID, "save").click()
        # (replacing the text alone drops the editor's diagnostics: the error list is the server's word)
        wait_for(lambda: not self.js("return document.querySelectorAll('#error-list li.tf-error').length"), 3.0,
                 "the error to clear after the fix")
        self.assertEqual(self.js("return tfPage.diagnostics().length + tfPage.markedLines().length"), 0)

        # stop learning: ~status says so, and so does the page
        driver.find_element(By.CSS_SELECTOR, "button[data-command=stop_learning]").click()
        count = len(self.statuses)
        wait_for(lambda: any(not s.learning for s in self.statuses[count:]), 5.0, "~status learning: false")
        wait_for(lambda: "learning: false" in driver.find_element(By.ID, "status-line").text, 3.0,
                 "the page's status line to say learning: false")
        self.assertIn("learning stopped", driver.find_element(By.ID, "command-result").text)
        driver.execute_script("window.scrollTo(0, 0)")
        self.shot("page.png")

        # save a checkpoint (empty name: the node's checkpoint_path)
        checkpoint = "/tmp/tf_node_web_test/checkpoint.pt"
        for stale in (checkpoint, "/tmp/tf_node_web_test/named.pt", "/tmp/escape.pt"):
            if os.path.exists(stale):
                os.unlink(stale)
        driver.find_element(By.CSS_SELECTOR, "button[data-command=save_checkpoint]").click()
        wait_for(lambda: "saved" in driver.find_element(By.ID, "command-result").text, 10, "save_checkpoint's answer")
        self.assertTrue(os.path.isfile(checkpoint))
        # by name, in checkpoint_path's folder; a path is refused; a file that is no checkpoint is named as such
        self.checkpoint_command("save_checkpoint", "named.pt", "save_checkpoint: saved /tmp/tf_node_web_test/named.pt")
        self.assertTrue(os.path.isfile("/tmp/tf_node_web_test/named.pt"))
        self.checkpoint_command("save_checkpoint", "../escape.pt", "save_checkpoint failed: checkpoint name "
                                "'../escape.pt': a file name in /tmp/tf_node_web_test, not a path")
        self.assertFalse(os.path.exists("/tmp/escape.pt"))
        self.checkpoint_command("load_checkpoint", "named.pt", "load_checkpoint: loaded /tmp/tf_node_web_test/named.pt")
        with open("/tmp/tf_node_web_test/bogus.pt", "w") as stream:
            stream.write("root:x:0:0:root:/root:/bin/bash\n")
        self.checkpoint_command("load_checkpoint", "bogus.pt", "load_checkpoint failed: /tmp/tf_node_web_test/bogus.pt "
                                "is not a tf_node checkpoint")
        # the field offers the folder's checkpoints (refreshed after each command)
        wait_for(lambda: {"named.pt", "checkpoint.pt"} <= set(self.js(
            "return [...document.querySelectorAll('#checkpoint-names option')].map((o) => o.value)")), 3,
            "the saved checkpoints offered by name")
        driver.find_element(By.ID, "checkpoint-name").clear()

        # pause the world: its odometry stops (lockstep: nothing advances); unpause: it goes on
        driver.find_element(By.CSS_SELECTOR, "button[data-command=pause]").click()
        wait_for(lambda: "pause_physics: done" in driver.find_element(By.ID, "command-result").text, 5, "pause")
        time.sleep(0.3)
        count = len(self.odom)
        time.sleep(1.0)
        self.assertLessEqual(len(self.odom) - count, 1, "odometry while paused")
        driver.find_element(By.CSS_SELECTOR, "button[data-command=unpause]").click()
        wait_for(lambda: len(self.odom) > count + 10, 5, "odometry after unpause")

        # a smaller window: the charts follow their column instead of overflowing it
        self.assertEqual(self.js("return tfPage.chartOverflow()"), [])
        wide = self.js("return tfPage.chartWidth('loss')")
        driver.set_window_size(900, 1000)
        wait_for(lambda: self.js("return tfPage.chartOverflow()") == [], 3, "the charts to fit after a resize")
        self.assertLess(self.js("return tfPage.chartWidth('loss')"), wide)
        driver.set_window_size(1400, 1250)

        self.second_page(driver)
        # the tokens of both pages never reached a ROS log: /rosout, and any file of this run's log folder (the
        # nodes' logs, rosout.log, roslaunch's captures of output="log")
        self.assertTrue(self.rosout)
        self.assertEqual([m.msg for m in self.rosout if self.token in m.msg or self.second_token in m.msg], [])
        run_logs = os.path.join(rospkg.get_log_dir(), rospy.get_param("/run_id"))
        logged = []
        for folder, _, names in os.walk(run_logs):
            for name in names:
                with open(os.path.join(folder, name), errors="replace") as stream:
                    text = stream.read()
                if self.token in text or self.second_token in text:
                    logged.append(name)
        self.assertEqual(logged, [], f"the token in {run_logs}")
        self.assertTrue(any(name.startswith("tf_node_web_8765") for name in os.listdir(run_logs)), run_logs)

    def checkpoint_command(self, command, name, answer):
        driver = self.driver
        field = driver.find_element(By.ID, "checkpoint-name")
        field.clear()
        field.send_keys(name)
        driver.find_element(By.CSS_SELECTOR, f"button[data-command={command}]").click()
        wait_for(lambda: not driver.find_element(By.ID, "command-result").text.endswith("..."), 10,
                 f"{command}'s answer")
        self.assertTrue(driver.find_element(By.ID, "command-result").text.startswith(answer),
                        driver.find_element(By.ID, "command-result").text)

    def page_ready(self):
        wait_for(lambda: self.js("return !!(window.tfPage && tfPage.ready && tfPage.connected())"), 15,
                 "the page to load and its websocket to connect")

    def second_page(self, driver):
        """Two pages (ports 8765 and 8766) in one browser: both logged in, both live; a second node of the
        second page's name is refused; the second page's ROS side shut down, and the page says so."""
        first = driver.current_window_handle
        driver.switch_to.new_window("tab")
        driver.get(f"{self.second_url}?token={self.second_token}")
        self.page_ready()
        wait_for(lambda: self.js("return tfPage.status().phase"), 5, "the second page's first ~status")
        driver.switch_to.window(first)
        driver.refresh()  # its shell cookie and its tab's token survived the second page's
        self.page_ready()
        self.assertEqual(self.js("return tfPage.badge()"), "live")
        cookies = sorted(c["name"] for c in driver.get_cookies())
        self.assertEqual(cookies, ["tf_node_web_8765", "tf_node_web_8766"])
        self.assertFalse(any(self.token in c["value"] or self.second_token in c["value"] for c in driver.get_cookies()))
        second = [h for h in driver.window_handles if h != first][0]

        # a node that would take the second page's name stops instead of shutting that page's ROS side down
        script = os.path.join(rospkg.RosPack().get_path("tf_node"), "scripts", "tf_node_web")
        duplicate = subprocess.run([sys.executable, script, "__name:=tf_node_web_8766"], capture_output=True,
                                   text=True, timeout=60)
        self.assertEqual(duplicate.returncode, 1, duplicate.stderr)
        self.assertIn("already runs", duplicate.stderr)
        self.assertIn("/tf_node_web_8766", rosnode.get_node_names())
        driver.switch_to.window(second)
        time.sleep(1.0)
        self.assertEqual(self.js("return tfPage.badge()"), "live")

        # its ROS side shut down (as the master does when another node takes the name): the page says so
        rosnode.kill_nodes(["/tf_node_web_8766"])
        wait_for(lambda: "ROS side stopped" in self.js("return tfPage.badge()"), 5, "the badge to say ROS is gone")
        driver.switch_to.window(first)
        self.assertEqual(self.js("return tfPage.badge()"), "live")


if __name__ == "__main__":
    rostest.rosrun("tf_node", "web_page", WebPage)
