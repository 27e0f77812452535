#!/usr/bin/env python3
"""rostest: rviz starts with config/nbv.rviz, subscribes to the planner's
topics, and a screenshot of it is written (parameter ~screenshot).

rviz runs on $DISPLAY, or, where there is none (CI, `catkin_make run_tests`
over ssh), on a virtual screen (Xvfb) that the test starts and stops."""
import os
import shutil
import tempfile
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
    """A display for rviz: $DISPLAY, or a new Xvfb that a real X client
    (ImageMagick's `import`) has reached. Returns (env, process)."""
    env = dict(os.environ)
    if env.get("DISPLAY"):
        return env, None
    if shutil.which("Xvfb") is None:
        raise unittest.SkipTest("no DISPLAY and no Xvfb")
    log = os.path.join(tempfile.gettempdir(), "nbv_rviz_xvfb.log")
    for attempt in range(3):
        read, write = os.pipe()
        with open(log, "a") as err:
            xvfb = subprocess.Popen(
                ["Xvfb", "-displayfd", str(write), "-screen", "0", "1280x800x24", "-nolisten", "tcp"],
                pass_fds=(write,),
                stdout=subprocess.DEVNULL,
                stderr=err,
            )
        os.close(write)
        # Read the whole line before closing the pipe: Xvfb may write the
        # number and the newline separately, and a pipe closed in between
        # kills it ("Cannot write display number to fd").
        line = b""
        while not line.endswith(b"\n"):
            chunk = os.read(read, 16)
            if not chunk:
                break
            line += chunk
        os.close(read)
        number = line.decode().strip()
        env["DISPLAY"] = ":" + number
        env["LIBGL_ALWAYS_SOFTWARE"] = "1"
        # Xvfb names its display before every client can use it: a client
        # started at once sometimes failed with "could not connect to
        # display". Wait until an X client gets a picture of the screen.
        probe = os.path.join(tempfile.gettempdir(), "nbv_rviz_probe.png")
        end = time.time() + 15.0
        while time.time() < end and xvfb.poll() is None:
            done = subprocess.run(
                ["import", "-window", "root", probe], env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
            )
            if done.returncode == 0:
                return env, xvfb
            time.sleep(0.3)
        rospy.logwarn("rviz test: Xvfb on :%s not reachable (attempt %d, see %s)", number, attempt + 1, log)
        xvfb.terminate()
        xvfb.wait(10)
    raise AssertionError("no usable Xvfb display (see %s)" % log)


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
