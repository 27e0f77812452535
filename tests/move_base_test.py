#!/usr/bin/env python3
"""rostest: the real move_base (TrajectoryPlannerROS or DWAPlannerROS as
local planner) with the shipped launch and config files, on nbv_sim_node,
with the planner under test. Each scenario sends goals through move_base's action interface and
checks what a user sees: the outcome, where the robot stopped, the stages the
planner went through and whether the robot passed by the NBV pose.

Parameters: ~world (the world's TOML file, for the robot's clearance from
its boxes), ~scenario (nbv_open | nbv_opt_open | threshold_open | wall_nbv | wall_box |
wall_new_goal | wall_mapper_restart | doorway | doorway_closed), ~planner
(NBVPlanner | ThresholdPlanner, or another global planner as pkg/Class:
navfn/NavfnROS), ~test_name (the result's name; move_base_SCENARIO).
"""
import json
import math
import subprocess
import toml
import threading
import time
import unittest

import actionlib
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import PoseStamped
from move_base_msgs.msg import MoveBaseAction, MoveBaseGoal
from nav_msgs.msg import Odometry, Path
from std_msgs.msg import String

# The robot's body never comes closer to a box than this (centre to box
# edge, m): the Jackal's half width (0.215 m) plus a margin.
MIN_CLEARANCE_M = 0.25

# The planners' goal region (goal_tolerance_m in config/nbv_planner.yaml).
PLANNER_GOAL_REGION_M = 0.3 + 1e-6

# Plans published this soon after a goal was sent may still be answers to
# the previous goal (move_base's planner thread was mid-call).
PLAN_GRACE_S = 1.5
NBV_PASS_M = 0.3


class Navigation:
    """Watches the robot and the planner while goals are sent."""

    def __init__(self, planner):
        # A planner's topics live under its class name (navfn/NavfnROS: NavfnROS).
        planner = planner.split("/")[-1]
        self.lock = threading.Lock()
        self.poses = []  # (t, x, y, yaw)
        self.stages = []  # (t, text): the reasons, for the failure messages
        self.outcomes = []  # (t, dict): the decisions as fields
        self.nbv = []  # (t, x, y)
        self.maps = []  # t
        self.plans = []  # (t, x, y) of each plan's last pose
        rospy.Subscriber("/move_base/%s/plan" % planner, Path, self.on_plan, queue_size=100)
        rospy.Subscriber("odom", Odometry, self.on_odom, queue_size=100)
        rospy.Subscriber("/move_base/%s/stage" % planner, String, self.on_stage, queue_size=100)
        rospy.Subscriber("/move_base/%s/outcome" % planner, String, self.on_outcome, queue_size=100)
        rospy.Subscriber("/move_base/%s/nbv_pose" % planner, PoseStamped, self.on_nbv, queue_size=10)
        rospy.Subscriber("octomap_full", rospy.AnyMsg, self.on_map, queue_size=1)
        self.client = actionlib.SimpleActionClient("move_base", MoveBaseAction)
        assert self.client.wait_for_server(rospy.Duration(90.0)), "no move_base action server"

    def on_odom(self, m):
        p, q = m.pose.pose.position, m.pose.pose.orientation
        yaw = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
        with self.lock:
            self.poses.append((time.time(), p.x, p.y, yaw))

    def on_stage(self, m):
        with self.lock:
            self.stages.append((time.time(), m.data))

    def on_outcome(self, m):
        with self.lock:
            self.outcomes.append((time.time(), json.loads(m.data)))

    def on_nbv(self, m):
        if m.header.frame_id:
            with self.lock:
                self.nbv.append((time.time(), m.pose.position.x, m.pose.position.y))

    def on_plan(self, m):
        if m.poses:
            p = m.poses[-1].pose.position
            with self.lock:
                self.plans.append((time.time(), p.x, p.y))

    def on_map(self, _):
        with self.lock:
            self.maps.append(time.time())

    def wait_for_map(self, frames=3, timeout=60.0):
        """Until the robot has mapped a few frames where it stands, as a
        robot that has just been switched on has."""
        end = time.time() + timeout
        while time.time() < end and len(self.maps) < frames:
            time.sleep(0.2)
        assert len(self.maps) >= frames, "no octomap_full"

    def send(self, x, y):
        g = MoveBaseGoal()
        g.target_pose.header.frame_id = "map"
        g.target_pose.header.stamp = rospy.Time.now()
        g.target_pose.pose.position.x = x
        g.target_pose.pose.position.y = y
        g.target_pose.pose.orientation.w = 1.0
        self.client.send_goal(g)
        return time.time()

    def wait(self, timeout):
        self.client.wait_for_result(rospy.Duration(timeout))
        return self.client.get_state()

    def since(self, t0):
        """What happened from t0 on: poses, stage texts, NBV poses."""
        with self.lock:
            return (
                [p for p in self.poses if p[0] >= t0],
                [s for s in self.stages if s[0] >= t0],
                [n for n in self.nbv if n[0] >= t0],
            )

    def outcomes_since(self, t0):
        """The planner's decisions (as fields) from t0 on."""
        with self.lock:
            return [o for t, o in self.outcomes if t >= t0]

    def robot(self):
        with self.lock:
            return self.poses[-1]


def box_distance(box, x, y):
    """Distance from (x, y) to an axis-aligned box's footprint (0 inside)."""
    (x0, y0, _), (x1, y1, _) = box["min"], box["max"]
    dx = max(x0 - x, 0.0, x - x1)
    dy = max(y0 - y, 0.0, y - y1)
    return math.hypot(dx, dy)


# The stage whose step produced each outcome code.
STEP = {
    "certain": 1, "single_hypothesis": 1, "no_relink": 1, "not_worth": 1, "nbv": 1,
    "to_nbv": 2, "at_nbv": 2, "committed": 2,
    "replanned": 3,
}


def stage_numbers(outcomes):
    """The stage each planner decision was taken in, in order."""
    return [STEP[o["outcome"]] for o in outcomes if o["outcome"] in STEP]


def state_name(state):
    return {v: k for k, v in GoalStatus.__dict__.items() if k.isupper()}.get(state, str(state))


class MoveBaseTest(unittest.TestCase):
    nav = None

    @classmethod
    def setUpClass(cls):
        cls.planner = rospy.get_param("~planner", "NBVPlanner")
        # Where move_base may end a goal: TrajectoryPlannerROS's
        # xy_goal_tolerance (0.2 m) plus a control step when the plan ends on
        # the goal; more where the goal lies beside a wall (~goal_tolerance).
        cls.goal_tolerance = rospy.get_param("~goal_tolerance", 0.25)
        with open(rospy.get_param("~world"), encoding="utf-8") as f:
            cls.boxes = toml.load(f).get("box", [])
        cls.nav = Navigation(cls.planner)
        cls.nav.wait_for_map()

    def reach(self, x, y, timeout=150.0):
        """Sends a goal; asserts move_base succeeds with the robot at the goal."""
        t0 = self.nav.send(x, y)
        state = self.nav.wait(timeout)
        poses, stages, nbv = self.nav.since(t0)
        self.assertEqual(
            state_name(state), "SUCCEEDED", "goal (%.2f, %.2f); planner said: %s" % (x, y, [s[1] for s in stages[-5:]])
        )
        _, rx, ry, _ = self.nav.robot()
        off = math.hypot(rx - x, ry - y)
        self.assertLessEqual(off, self.goal_tolerance, "move_base ended the goal %.2f m from it" % off)
        travelled = sum(math.hypot(b[1] - a[1], b[2] - a[2]) for a, b in zip(poses, poses[1:]))
        clearance = min(box_distance(b, p[1], p[2]) for b in self.boxes for p in poses)
        rospy.loginfo(
            "move_base_test: (%.2f, %.2f) reached after %.1f s, %.2f m travelled, %.2f m from it, "
            "closest to a box %.2f m",
            x, y, time.time() - t0, travelled, off, clearance,
        )
        self.assertGreaterEqual(clearance, MIN_CLEARANCE_M, "the robot grazed a box")
        self.travelled = travelled
        # Every plan move_base got ends in the goal region, so the local
        # planner can only end the goal at the goal.
        with self.nav.lock:
            ends = [math.hypot(px - x, py - y) for t, px, py in self.nav.plans if t >= t0 + PLAN_GRACE_S]
        self.assertTrue(ends, "no plan was published")
        self.assertLessEqual(max(ends), PLANNER_GOAL_REGION_M, "a plan ended %.2f m from the goal" % max(ends))
        return poses, stages, nbv, self.nav.outcomes_since(t0)

    def check_nbv_run(self, poses, stages, nbv, outcomes):
        """Stages 1 -> 2 -> 3, the robot passed by the NBV pose, and Stage 2
        decided on a map update taken there."""
        numbers = stage_numbers(outcomes)
        self.assertIn(1, numbers, [s[1] for s in stages])
        first = {k: numbers.index(k) for k in (1, 2, 3) if k in numbers}
        self.assertEqual(sorted(first), [1, 2, 3], "stages seen: %s" % numbers)
        self.assertLess(first[1], first[2])
        self.assertLess(first[2], first[3])
        self.assertTrue(nbv, "no NBV pose was published")
        _, nx, ny = nbv[0]
        closest = min(math.hypot(p[1] - nx, p[2] - ny) for p in poses)
        decided = [o for o in outcomes if o["outcome"] == "committed"]
        self.assertTrue(decided, "no Stage-2 decision: %s" % [s[1] for s in stages[-5:]])
        reasons = [s[1] for s in stages if s[1].startswith("Stage 2 (")]
        rospy.loginfo("move_base_test: NBV pose passed at %.2f m; %s", closest, reasons[:1])
        self.assertLessEqual(closest, NBV_PASS_M, "the robot passed %.2f m from the NBV pose" % closest)
        # Stage 2 decided on the view taken there, or (the paper's other
        # Stage-2 rule) earlier, when a map update showed the rest of the
        # segment blocked.
        self.assertIn(decided[0]["trigger"], ("view", "segment_collides"), reasons[:1])


class NbvOpen(MoveBaseTest):
    def test_right_start_goes_through_the_stages_to_the_goal(self):
        # The NBV pose looks up the gap beside the pocket; the shortest
        # hypothesis at that time runs back into the pocket, so the plan
        # continues up the gap, where the robot can drive on from the pose.
        self.check_nbv_run(*self.reach(1.0, 1.0, timeout=240.0))


class NbvOptOpen(MoveBaseTest):
    def test_right_start_weighs_the_look_and_reaches_the_goal(self):
        poses, stages, nbv, outcomes = self.reach(1.0, 1.0, timeout=240.0)
        first = [o for o in outcomes if STEP.get(o["outcome"]) == 1]
        self.assertTrue(first, [s[1] for s in stages[:3]])
        # nbv-opt's Stage 1 weighs the look against its detour: it looks
        # (nbv), or no look pays (not_worth), or no view relinks.
        self.assertIn(first[0]["outcome"], ("nbv", "not_worth", "no_relink"), first[0])
        rospy.loginfo("move_base_test: nbv-opt: %s; %s", first[0], [s[1] for s in stages if s[1].startswith("Stage 1")][:1])
        if first[0]["outcome"] == "nbv":
            self.check_nbv_run(poses, stages, nbv, outcomes)


class ThresholdOpen(MoveBaseTest):
    def test_right_start_reaches_the_goal(self):
        _, stages, _, outcomes = self.reach(1.0, 1.0, timeout=240.0)
        # One threshold, A* every call: no stages, no NBV.
        self.assertTrue(outcomes)
        self.assertTrue(all(o["outcome"] in ("replanned", "goal_reached") for o in outcomes), stages[:3])


WALL_GOAL = (0.0, 6.6)


class WallNbv(MoveBaseTest):
    def test_the_nbv_pose_on_the_way_does_not_end_the_goal(self):
        self.check_nbv_run(*self.reach(*WALL_GOAL))


class WallBox(MoveBaseTest):
    def test_a_goal_in_a_closed_box_is_aborted_and_the_next_goal_reached(self):
        t0 = self.nav.send(4.85, 0.85)
        # move_base aborts only once its controller can no longer follow
        # the last valid plan (each valid velocity command resets its
        # recovery sequence), which takes 2-5 minutes here.
        state = self.nav.wait(330.0)
        _, stages, _ = self.nav.since(t0)
        self.assertEqual(state_name(state), "ABORTED", [s[1] for s in stages[-3:]])
        statuses = [o["status"] for o in self.nav.outcomes_since(t0)]
        self.assertIn("unreachable", statuses, [s[1] for s in stages[-3:]])
        # The plugin keeps answering: the next goal is planned and reached.
        self.reach(2.0, 4.0)


class WallNewGoal(MoveBaseTest):
    def test_a_new_goal_mid_run_starts_a_fresh_stage_1(self):
        self.nav.send(-3.0, 4.0)
        time.sleep(4.0)
        t1 = time.time()
        _, stages, _, outcomes = self.reach(*WALL_GOAL)
        # (A call for the old goal may still land just after the new goal is sent.)
        steps = stage_numbers(outcomes[:3])
        self.assertIn(1, steps, "no fresh Stage 1: %s" % [s[1] for s in stages[:3]])
        self.assertGreaterEqual(stages[0][0], t1)


class WallMapperRestart(MoveBaseTest):
    def test_the_plan_resumes_after_the_mapper_restarts(self):
        t0 = self.nav.send(*WALL_GOAL)
        time.sleep(3.0)
        subprocess.check_call(["rosnode", "kill", "/nbv_mapper"])
        t_kill = time.time()
        state = self.nav.wait(150.0)
        with self.nav.lock:
            after = [t for t in self.nav.maps if t > t_kill + 0.5]
        self.assertTrue(after, "the mapper did not come back")
        self.assertEqual(state_name(state), "SUCCEEDED")
        _, rx, ry, _ = self.nav.robot()
        self.assertLessEqual(math.hypot(rx - WALL_GOAL[0], ry - WALL_GOAL[1]), self.goal_tolerance)
        self.assertGreater(t_kill, t0)


DOOR_GOAL = (0.0, 6.1)
# Through the 1.0 m opening of tests/worlds/doorway.toml the way is about
# 6.2 m; round either end of the wall it is 11 m or more.
DOOR_WAY_MAX_M = 8.0


class Doorway(MoveBaseTest):
    def test_through_the_doorway_the_shortest_way(self):
        self.reach(*DOOR_GOAL, timeout=120.0)
        self.assertLessEqual(self.travelled, DOOR_WAY_MAX_M, "%.2f m: not through the doorway" % self.travelled)


class DoorwayClosed(MoveBaseTest):
    def test_a_closed_doorway_is_gone_round_or_the_goal_aborted(self):
        t0 = self.nav.send(*DOOR_GOAL)
        state = self.nav.wait(300.0)
        poses, stages, _ = self.nav.since(t0)
        self.assertIn(state_name(state), ("SUCCEEDED", "ABORTED"), [s[1] for s in stages[-3:]])
        clearance = min(box_distance(b, p[1], p[2]) for b in self.boxes for p in poses)
        self.assertGreaterEqual(clearance, MIN_CLEARANCE_M, "the robot grazed the wall")
        travelled = sum(math.hypot(b[1] - a[1], b[2] - a[2]) for a, b in zip(poses, poses[1:]))
        _, rx, ry, _ = self.nav.robot()
        rospy.loginfo("move_base_test: closed doorway: %s after %.1f s, %.2f m travelled, at (%.2f, %.2f)",
                      state_name(state), time.time() - t0, travelled, rx, ry)
        if state_name(state) == "SUCCEEDED":
            self.assertLessEqual(math.hypot(rx - DOOR_GOAL[0], ry - DOOR_GOAL[1]), self.goal_tolerance)
            self.assertGreater(travelled, DOOR_WAY_MAX_M, "reached the goal without going round the wall")


if __name__ == "__main__":
    rospy.init_node("move_base_test")
    cases = {
        "nbv_open": NbvOpen,
        "nbv_opt_open": NbvOptOpen,
        "threshold_open": ThresholdOpen,
        "wall_nbv": WallNbv,
        "wall_box": WallBox,
        "wall_new_goal": WallNewGoal,
        "wall_mapper_restart": WallMapperRestart,
        "doorway": Doorway,
        "doorway_closed": DoorwayClosed,
    }
    scenario = rospy.get_param("~scenario")
    rostest.rosrun("nbv_planner", rospy.get_param("~test_name", "move_base_" + scenario), cases[scenario])
