#!/usr/bin/env python3
"""Checks of web_page.test: the page in Debian's headless chromium (Selenium with chromium-driver)."""
import os
import socket
import time
import unittest

import rospy
import rostest
from selenium.webdriver.common.by import By
from selenium.webdriver.common.keys import Keys

from nav_msgs.msg import Odometry

from tf_node.msg import NodeStatus
from tf_node.web.browser import headless_chromium
from tf_node.testing.waiting import wait_for

BROKEN = "def broken(:"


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
        cls.shots = rospy.get_param("~screenshot_dir", "")
        cls.statuses = []
        rospy.Subscriber("/tf_node/status", NodeStatus, cls.statuses.append, queue_size=100)
        cls.odom = []
        rospy.Subscriber("/husky/odom", Odometry, cls.odom.append, queue_size=100)
        wait_for(lambda: port_open(cls.url), 60, "the web node's port")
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

        # the loss plot gains points (learning starts after the replay's 100 samples)
        first = wait_for(lambda: self.js("return tfPage.plottedPoints('loss')"), 30, "a first loss point")
        wait_for(lambda: self.js("return tfPage.plottedPoints('loss')") >= first + 3, 10, "more loss points")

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

        # save a checkpoint (empty path: the node's checkpoint_path)
        checkpoint = "/tmp/tf_node_web_test/checkpoint.pt"
        if os.path.exists(checkpoint):
            os.unlink(checkpoint)
        driver.find_element(By.CSS_SELECTOR, "button[data-command=save_checkpoint]").click()
        wait_for(lambda: "saved" in driver.find_element(By.ID, "command-result").text, 10, "save_checkpoint's answer")
        self.assertTrue(os.path.isfile(checkpoint))

        # pause the world: its odometry stops (lockstep: nothing advances); unpause: it goes on
        driver.find_element(By.CSS_SELECTOR, "button[data-command=pause]").click()
        wait_for(lambda: "pause_physics: done" in driver.find_element(By.ID, "command-result").text, 5, "pause")
        time.sleep(0.3)
        count = len(self.odom)
        time.sleep(1.0)
        self.assertLessEqual(len(self.odom) - count, 1, "odometry while paused")
        driver.find_element(By.CSS_SELECTOR, "button[data-command=unpause]").click()
        wait_for(lambda: len(self.odom) > count + 10, 5, "odometry after unpause")


if __name__ == "__main__":
    rostest.rosrun("tf_node", "web_page", WebPage)
