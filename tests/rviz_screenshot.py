#!/usr/bin/env python3
"""rostest: rviz starts with config/nbv.rviz, subscribes to the planner's
topics, and a screenshot of it is written (parameter ~screenshot).

rviz runs on $DISPLAY, or, where there is none (CI, `catkin_make run_tests`
over ssh), on a virtual screen (Xvfb) that the test starts and stops."""
import os
import shutil
import socket
import subprocess
import time
import unittest

import rosgraph
import rospy
import rostest

TOPICS = [
    "/move_base/NBVPlanner/plan",
    "/move_base/NBVPlanner/hypothesis_1",
    "/move_base/NBVPlanner/hypothesis_2",
    "/move_base/NBVPlanner/candidates",
    "/move_base/NBVPlanner/nbv_pose",
    "/move_base/NBVPlanner/rrt",
    "/move_base/NBVPlanner/cells",
    "/move_base/NBVPlanner/stage_marker",
]


def start_display():
    """A display for rviz: $DISPLAY, or a new Xvfb. Returns (env, process)."""
    env = dict(os.environ)
    if env.get("DISPLAY"):
        return env, None
    if shutil.which("Xvfb") is None:
        raise unittest.SkipTest("no DISPLAY and no Xvfb")
    read, write = os.pipe()
    xvfb = subprocess.Popen(
        ["Xvfb", "-displayfd", str(write), "-screen", "0", "1280x800x24", "-nolisten", "tcp"],
        pass_fds=(write,),
        stderr=subprocess.DEVNULL,
    )
    os.close(write)
    number = os.read(read, 16).decode().strip()
    os.close(read)
    # Xvfb names its display before every client can reach it: a client
    # started at once sometimes fails with "could not connect to display".
    # Wait until its socket accepts a connection.
    path = "/tmp/.X11-unix/X" + number
    end = time.time() + 10.0
    while time.time() < end:
        try:
            with socket.socket(socket.AF_UNIX) as s:
                s.connect(path)
            break
        except OSError:
            time.sleep(0.1)
    time.sleep(0.5)
    env["DISPLAY"] = ":" + number
    env["LIBGL_ALWAYS_SOFTWARE"] = "1"
    return env, xvfb


class RvizScreenshot(unittest.TestCase):
    def setUp(self):
        self.env, self.xvfb = start_display()
        config = rospy.get_param("~config")
        self.rviz = subprocess.Popen(["rosrun", "rviz", "rviz", "-d", config, "__name:=rviz"], env=self.env)

    def tearDown(self):
        for p in (self.rviz, self.xvfb):
            if p is not None:
                p.terminate()
                try:
                    p.wait(10)
                except subprocess.TimeoutExpired:
                    p.kill()

    def test_rviz_subscribes_and_renders(self):
        master = rosgraph.Master("/rviz_screenshot_test")
        deadline = time.time() + 60.0
        missing = TOPICS
        while time.time() < deadline:
            _, subscribers, _ = master.getSystemState()
            subs = {topic: nodes for topic, nodes in subscribers}
            missing = [t for t in TOPICS if "/rviz" not in subs.get(t, [])]
            if not missing:
                break
            time.sleep(0.5)
        self.assertEqual(missing, [], "rviz does not subscribe to these topics")
        time.sleep(6.0)  # let rviz receive the latched messages and draw
        path = rospy.get_param("~screenshot")
        os.makedirs(os.path.dirname(path), exist_ok=True)
        subprocess.check_call(["import", "-window", "root", path], env=self.env)
        self.assertGreater(os.path.getsize(path), 10000)
        # Not a blank screen: the picture has more than a handful of colours.
        colours = int(subprocess.check_output(["identify", "-format", "%k", path], env=self.env).decode())
        self.assertGreater(colours, 20, "the screenshot looks blank")


if __name__ == "__main__":
    rospy.init_node("rviz_screenshot_test")
    rostest.rosrun("nbv_planner", "rviz_screenshot", RvizScreenshot)
