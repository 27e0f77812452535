#!/usr/bin/env python3
"""rostest: a short endurance run (scripts/nbv_soak.py's, for ~seconds and
until ~min_goals goals have ended) on the real move_base and nbv_sim_node,
judged as `make soak` judges its hour (scripts/soak_report.py): every goal
reached or, when really unreachable, aborted; memory flat after warm-up;
call times steady."""
import os
import sys
import unittest

import rospy
import rostest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))
import nbv_soak  # noqa: E402
import soak_report  # noqa: E402


class ShortSoak(unittest.TestCase):
    def test_every_goal_is_accounted_for(self):
        report = nbv_soak.run()
        self.assertGreaterEqual(report["goals"], 3, "too few goals ended to judge the run")
        self.assertEqual(soak_report.verdicts(report), [], report)


if __name__ == "__main__":
    rospy.init_node("soak_test")
    rostest.rosrun("nbv_planner", rospy.get_param("~test_name"), ShortSoak)
