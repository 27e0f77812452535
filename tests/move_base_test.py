#!/usr/bin/env python3
"""rostest: the real move_base, or Move Base Flex (MBF) with the native MBF
planners (TrajectoryPlannerROS or DWAPlannerROS as local planner), with the
shipped launch and config files, on nbv_sim_node, with the planner under
test. Each scenario sends goals through the move_base action interface (or
MBF's) and checks what a user sees: the outcome, where the robot stopped,
the stages the planner went through and whether the robot passed by the NBV
pose. The mbf_outcomes scenario asks MBF's get_path action for a plan in
situations made for each outcome code.

Parameters: ~world (the world's TOML file, for the robot's clearance from
its boxes), ~scenario (nbv_open | nbv_opt_open | threshold_open | wall_nbv | wall_box |
wall_new_goal | wall_mapper_restart | doorway | doorway_closed | box_sides | mbf_outcomes), ~planner
(NBVPlanner | ThresholdPlanner, or another global planner as pkg/Class:
navfn/NavfnROS), ~navigation (move_base | mbf), ~controller (MBF's local
planner by name), ~test_name (the result's name; move_base_SCENARIO).
"""
import json
import math
import os
import struct
import subprocess
import sys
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
from std_msgs.msg import String, UInt64

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))
from nbv_soak import world_offset  # noqa: E402

try:  # MBF's messages, where MBF is installed (the mbf scenarios)
    import mbf_msgs.msg as mbf_msgs
except ImportError:
    mbf_msgs = None


# The planners' goal region (goal_tolerance_m in config/nbv_planner.yaml).
PLANNER_GOAL_REGION_M = 0.3 + 1e-6

# Plans published this soon after a goal was sent may still be answers to
# the previous goal (move_base's planner thread was mid-call).
PLAN_GRACE_S = 1.5
# How close the robot passes the NBV pose (m); ~nbv_pass_m per test.
NBV_PASS_M = 0.3


class Navigation:
    """Watches the robot and the planner while goals are sent."""

    def __init__(self, planner, navigation="move_base", controller="TrajectoryPlannerROS"):
        # A planner's topics live under its class name (navfn/NavfnROS:
        # NavfnROS), in the navigation node's namespace.
        planner = planner.split("/")[-1]
        self.mbf = navigation == "mbf"
        self.planner, self.controller = planner, controller
        self.offset = world_offset()
        node = "/move_base_flex" if self.mbf else "/move_base"
        self.lock = threading.Lock()
        self.poses = []  # (t, x, y, yaw)
        self.stages = []  # (t, text): the reasons, for the failure messages
        self.outcomes = []  # (t, dict): the decisions as fields
        self.nbv = []  # (t, x, y)
        self.maps = []  # t
        self.plans = []  # (t, x, y, first x, first y, poses) of each plan: its last pose, its first
        # The simulator's bumper: steps it refused because the Jackal's
        # rectangle would have touched a box (latched, counted from start).
        self.contacts = None
        rospy.Subscriber("contacts", UInt64, self.on_contacts, queue_size=10)
        rospy.Subscriber(node + "/%s/plan" % planner, Path, self.on_plan, queue_size=100)
        rospy.Subscriber("odom", Odometry, self.on_odom, queue_size=100)
        rospy.Subscriber(node + "/%s/stage" % planner, String, self.on_stage, queue_size=100)
        rospy.Subscriber(node + "/%s/outcome" % planner, String, self.on_outcome, queue_size=100)
        rospy.Subscriber(node + "/%s/nbv_pose" % planner, PoseStamped, self.on_nbv, queue_size=10)
        rospy.Subscriber("octomap_full", rospy.AnyMsg, self.on_map, queue_size=1)
        if self.mbf:
            self.client = actionlib.SimpleActionClient("move_base_flex/move_base", mbf_msgs.MoveBaseAction)
        else:
            self.client = actionlib.SimpleActionClient("move_base", MoveBaseAction)
        assert self.client.wait_for_server(rospy.Duration(90.0)), "no %s action server" % navigation

    # Goals and poses here are in the world file's frame (the tests' boxes
    # and goals); the map frame has the world at the run's offset.
    def to_world(self, x, y):
        return x - self.offset[0], y - self.offset[1]

    def on_odom(self, m):
        p, q = m.pose.pose.position, m.pose.pose.orientation
        yaw = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
        with self.lock:
            self.poses.append((time.time(),) + self.to_world(p.x, p.y) + (yaw,))

    def on_contacts(self, m):
        with self.lock:
            self.contacts = m.data

    def touches_since(self, before):
        """Contacts since the count `before` (asserts the bumper was heard)."""
        with self.lock:
            now = self.contacts
        assert now is not None and before is not None, "no contacts from the simulator"
        return now - before

    def on_stage(self, m):
        with self.lock:
            self.stages.append((time.time(), m.data))

    def on_outcome(self, m):
        with self.lock:
            self.outcomes.append((time.time(), json.loads(m.data)))

    def on_nbv(self, m):
        if m.header.frame_id:
            with self.lock:
                self.nbv.append((time.time(),) + self.to_world(m.pose.position.x, m.pose.position.y))

    def on_plan(self, m):
        if m.poses:
            p, q = m.poses[-1].pose.position, m.poses[0].pose.position
            with self.lock:
                self.plans.append((time.time(),) + self.to_world(p.x, p.y) + self.to_world(q.x, q.y) + (len(m.poses),))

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
        if self.mbf:
            g = mbf_msgs.MoveBaseGoal(planner=self.planner, controller=self.controller)
        else:
            g = MoveBaseGoal()
        g.target_pose.header.frame_id = "map"
        g.target_pose.header.stamp = rospy.Time.now()
        g.target_pose.pose.position.x = x + self.offset[0]
        g.target_pose.pose.position.y = y + self.offset[1]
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
    "replanned": 3, "kept_way": 3,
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
        # Where move_base may end a goal: the planners' goal region (0.3 m),
        # which holds the local planners' xy_goal_tolerance (0.25 m,
        # TrajectoryPlannerROS; 0.2 m, DWAPlannerROS) and a control step
        # (~goal_tolerance, where a test needs another).
        cls.goal_tolerance = rospy.get_param("~goal_tolerance", PLANNER_GOAL_REGION_M)
        with open(rospy.get_param("~world"), encoding="utf-8") as f:
            cls.boxes = toml.load(f).get("box", [])
        cls.nav = Navigation(
            cls.planner,
            rospy.get_param("~navigation", "move_base"),
            rospy.get_param("~controller", "TrajectoryPlannerROS"),
        )
        cls.nav.wait_for_map()

    def reach(self, x, y, timeout=150.0):
        """Sends a goal; asserts move_base succeeds with the robot at the goal."""
        contacts = self.nav.contacts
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
            "centre closest to a box %.2f m",
            x, y, time.time() - t0, travelled, off, clearance,
        )
        self.assertEqual(self.nav.touches_since(contacts), 0, "the robot's body touched a box")
        self.travelled, self.reached_s = travelled, time.time() - t0
        # Every plan move_base got ends in the goal region, so the local
        # planner can only end the goal at the goal.
        with self.nav.lock:
            plans = [p for p in self.nav.plans if p[0] >= t0 + PLAN_GRACE_S]
        self.assertTrue(plans, "no plan was published")
        t, px, py, fx, fy, n = max(plans, key=lambda p: math.hypot(p[1] - x, p[2] - y))
        off = math.hypot(px - x, py - y)
        self.assertLessEqual(
            off, PLANNER_GOAL_REGION_M,
            "a plan ended %.2f m from the goal: published %.1f s after the goal, %d poses from (%.2f, %.2f) to "
            "(%.2f, %.2f); stages: %s" % (off, t - t0, n, fx, fy, px, py, [s[1] for s in stages[-5:]]))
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
        bound = rospy.get_param("~nbv_pass_m", NBV_PASS_M)
        self.assertLessEqual(closest, bound, "the robot passed %.2f m from the NBV pose" % closest)
        # Stage 2 decided on the view taken there, or (the paper's other
        # Stage-2 rule) earlier, when a map update showed the rest of the
        # segment blocked.
        # With ~nbv_pass_m beyond the NBV tolerance (0.35 m), also once the
        # robot has passed the pose without a map update taken within it.
        triggers = ("view", "segment_collides") + (("passed",) if bound > 0.35 else ())
        self.assertIn(decided[0]["trigger"], triggers, reasons[:1])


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


# Goals inside two of the Open world's small boxes, one after the other:
# each box's faces are first mapped as the robot drives up to them.
OPEN_BOXES = [(-0.5, -1.5), (-2.75, -3.25)]
# How long a goal inside a box may stay active before the test cancels it.
BOX_GOAL_S = 200.0


class BoxSides(MoveBaseTest):
    def free_goal_beside(self, rx, ry, bx, by):
        """A free goal 2 m from the robot, off to one side of the way away
        from the box, so that the robot turns beside it."""
        away = math.atan2(ry - by, rx - bx)
        for turn in (1.2, -1.2, 0.6, -0.6, 0.0, 2.0, -2.0):
            x, y = rx + 2.0 * math.cos(away + turn), ry + 2.0 * math.sin(away + turn)
            if -7.0 < x < 7.0 and -7.0 < y < 7.0 and min(box_distance(b, x, y) for b in self.boxes) >= 0.8:
                return x, y
        return -0.5, -4.0

    def test_beside_a_box_the_body_never_touches_it_and_the_next_goal_is_reached(self):
        # A goal in the middle of a box: the robot drives up to the face it
        # approached, beside which it turns while the goal is given up; the
        # next goal lies off to its side, so it turns there again. Its
        # rectangle's corners reach further than its sides, and the faces
        # it no longer sees must stay in the local costmap: the body never
        # touches the box, and the next goal is reached.
        for bx, by in OPEN_BOXES:
            contacts = self.nav.contacts
            t0 = self.nav.send(bx, by)
            state = self.nav.wait(BOX_GOAL_S)
            _, stages, _ = self.nav.since(t0)
            if state_name(state) == "ACTIVE":
                # A face seen at a grazing angle can read free in the
                # OctoMap, and the planner then finds a way in again
                # (docs/DESIGN.md §38); not this test's concern.
                self.nav.client.cancel_goal()
                self.nav.wait(10.0)
            _, rx, ry, ryaw = self.nav.robot()
            # The planner's answers in runs ("ok x12, unreachable x5, ..."):
            # move_base aborts only once the planner keeps failing.
            runs = []
            for o in self.nav.outcomes_since(t0):
                if runs and runs[-1][0] == o["status"]:
                    runs[-1][1] += 1
                else:
                    runs.append([o["status"], 1])
            rospy.loginfo("move_base_test: box goal %s after %.1f s, robot at (%.2f, %.2f, %.0f deg), %.2f m from the box; "
                          "planner: %s", state_name(state), time.time() - t0, rx, ry, math.degrees(ryaw),
                          min(box_distance(b, rx, ry) for b in self.boxes),
                          ", ".join("%s x%d" % (k, n) for k, n in runs))
            self.assertIn(state_name(state), ("ABORTED", "ACTIVE"), [s[1] for s in stages[-3:]])
            self.assertEqual(self.nav.touches_since(contacts), 0, "the robot's body touched a box")
            self.reach(*self.free_goal_beside(rx, ry, bx, by), timeout=180.0)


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
        contacts = self.nav.contacts
        t0 = self.nav.send(*DOOR_GOAL)
        state = self.nav.wait(300.0)
        poses, stages, _ = self.nav.since(t0)
        self.assertIn(state_name(state), ("SUCCEEDED", "ABORTED"), [s[1] for s in stages[-3:]])
        self.assertEqual(self.nav.touches_since(contacts), 0, "the robot's body touched the wall")
        travelled = sum(math.hypot(b[1] - a[1], b[2] - a[2]) for a, b in zip(poses, poses[1:]))
        _, rx, ry, _ = self.nav.robot()
        rospy.loginfo("move_base_test: closed doorway: %s after %.1f s, %.2f m travelled, at (%.2f, %.2f)",
                      state_name(state), time.time() - t0, travelled, rx, ry)
        if state_name(state) == "SUCCEEDED":
            self.assertLessEqual(math.hypot(rx - DOOR_GOAL[0], ry - DOOR_GOAL[1]), self.goal_tolerance)
            self.assertGreater(travelled, DOOR_WAY_MAX_M, "reached the goal without going round the wall")


class BinaryOctomap(rospy.Message):
    """An octomap_msgs/Octomap with binary = true, written by hand: Debian
    ships no octomap_msgs for Python, and the planner is to refuse it."""

    _type = "octomap_msgs/Octomap"
    _md5sum = "9a45536b45c5e409cd49f04bb2d9999f"
    _has_header = False  # serialize() writes the header itself
    _full_text = """Header header
bool binary
string id
float64 resolution
int8[] data

================================================================================
MSG: std_msgs/Header
uint32 seq
time stamp
string frame_id
"""
    __slots__ = []
    # What it carries; a subclass changes these to be refused for another reason.
    BINARY, ID, RESOLUTION, DATA = 1, b"OcTree", 0.25, bytes(64)

    def serialize(self, buff):
        frame, ident, data = b"map", self.ID, self.DATA
        buff.write(struct.pack("<3I", 0, 0, 0) + struct.pack("<I", len(frame)) + frame)
        buff.write(struct.pack("<B", self.BINARY) + struct.pack("<I", len(ident)) + ident)
        buff.write(struct.pack("<d", self.RESOLUTION) + struct.pack("<I", len(data)) + data)


class MbfOutcomes(unittest.TestCase):
    """MBF's get_path action with the native planners, one situation per
    outcome code, in tests/worlds/doorway_closed.toml from its start: a wall
    3.1 m ahead, seen as certain obstacle cells within 1.4 m either side
    (farther out the oblique view leaves them uncertain). The planners
    (tests/move_base_mbf_outcomes.test): NBVPlanner as shipped; WindowNBV,
    whose planning window ends 1 m beside start and goal, so the wall closes
    it; TightNBV with a 1 us budget; NoMapNBV and BinaryNBV, whose map
    topics carry nothing and a binary OctoMap; SlowNBV, unbounded and slow."""

    @classmethod
    def setUpClass(cls):
        cls.client = actionlib.SimpleActionClient("move_base_flex/get_path", mbf_msgs.GetPathAction)
        assert cls.client.wait_for_server(rospy.Duration(90.0)), "no move_base_flex/get_path action server"
        cls.binary = rospy.Publisher("/nbv_test_binary_map", BinaryOctomap, queue_size=1, latch=True)
        cls.binary.publish(BinaryOctomap())
        maps = []
        rospy.Subscriber("octomap_full", rospy.AnyMsg, lambda _: maps.append(1), queue_size=1)
        end = time.time() + 60.0
        while time.time() < end and len(maps) < 3:
            time.sleep(0.2)
        assert len(maps) >= 3, "no octomap_full"
        time.sleep(1.0)  # the binary map has reached BinaryNBV
        cls.offset = world_offset()

    def get_path(self, x, y, planner="NBVPlanner", tolerance=0.0, start=None, timeout=60.0):
        goal = mbf_msgs.GetPathGoal(planner=planner, tolerance=tolerance)
        goal.target_pose.header.frame_id = "map"
        # In the world file's frame, as the tests' goals are.
        goal.target_pose.pose.position.x = x + self.offset[0]
        goal.target_pose.pose.position.y = y + self.offset[1]
        goal.target_pose.pose.orientation.w = 1.0
        if start is not None:
            goal.use_start_pose = True
            goal.start_pose.header.frame_id = "map"
            goal.start_pose.pose.position.x = start[0] + self.offset[0]
            goal.start_pose.pose.position.y = start[1] + self.offset[1]
            goal.start_pose.pose.orientation.w = 1.0
        self.client.send_goal(goal)
        self.assertTrue(self.client.wait_for_result(rospy.Duration(timeout)), "get_path did not return")
        result = self.client.get_result()
        rospy.loginfo("mbf_outcomes: %s to (%s, %s): outcome %d, cost %.2f: %s",
                      planner, x, y, result.outcome, result.cost, result.message)
        return result

    def assertOutcome(self, result, code, says=""):
        self.assertEqual(result.outcome, code, result.message)
        self.assertIn(says, result.message)

    def test_a_plan_succeeds_with_its_length_as_cost(self):
        r = self.get_path(0.0, 2.0)
        self.assertOutcome(r, mbf_msgs.GetPathResult.SUCCESS, "Stage")
        poses = [(p.pose.position.x, p.pose.position.y) for p in r.path.poses]
        length = sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(poses, poses[1:]))
        self.assertGreater(length, 1.5)
        self.assertAlmostEqual(r.cost, length, delta=1e-3)
        self.assertLessEqual(math.hypot(poses[-1][0], poses[-1][1] - 2.0), PLANNER_GOAL_REGION_M)

    def test_a_goal_on_the_wall_is_an_invalid_goal_unless_the_tolerance_reaches_past_it(self):
        self.assertOutcome(self.get_path(0.0, 3.2), mbf_msgs.GetPathResult.INVALID_GOAL, "goal blocked")
        r = self.get_path(0.0, 3.2, tolerance=1.0)
        self.assertOutcome(r, mbf_msgs.GetPathResult.SUCCESS)
        end = r.path.poses[-1].pose.position
        self.assertLessEqual(math.hypot(end.x, end.y - 3.2), 1.0 + 1e-6)

    def test_no_way_through_the_window_is_no_path_found(self):
        self.assertOutcome(self.get_path(0.0, 6.1, planner="WindowNBV"), mbf_msgs.GetPathResult.NO_PATH_FOUND,
                           "goal unreachable")

    def test_a_goal_beyond_the_planning_window_is_out_of_map(self):
        self.assertOutcome(self.get_path(100.0, 0.0), mbf_msgs.GetPathResult.OUT_OF_MAP, "max_window_m")

    def test_poses_that_are_not_finite_are_invalid(self):
        nan = float("nan")
        self.assertOutcome(self.get_path(0.0, 2.0, start=(nan, 0.0)), mbf_msgs.GetPathResult.INVALID_START)
        self.assertOutcome(self.get_path(nan, 2.0), mbf_msgs.GetPathResult.INVALID_GOAL)
        self.assertOutcome(self.get_path(0.0, 2.0, tolerance=-1.0), mbf_msgs.GetPathResult.INVALID_GOAL, "tolerance")

    def test_the_standard_reconfigure_client_sets_checks_and_writes_back(self):
        # dynamic_reconfigure's own client (what rqt_reconfigure uses) checks
        # names and types against the planner's description before sending.
        from dynamic_reconfigure.client import Client

        ns = "/move_base_flex/NBVPlanner"
        client = Client(ns, timeout=30)
        description = {p["name"]: p for p in client.get_parameter_descriptions()}
        self.assertIn("window_margin_m", description)
        self.assertEqual(description["alpha"]["min"], 0.0)
        self.assertEqual(description["alpha"]["max"], 1.0)
        try:
            config = client.update_configuration({"alpha": 0.4, "window_margin_m": 5.0})
            self.assertAlmostEqual(config["alpha"], 0.4)
            self.assertAlmostEqual(config["window_margin_m"], 5.0)
            self.assertAlmostEqual(rospy.get_param(ns + "/window_margin_m"), 5.0)
            self.assertOutcome(self.get_path(0.0, 2.0), mbf_msgs.GetPathResult.SUCCESS)
            # An obstacle band above its own top: refused, nothing changes.
            config = client.update_configuration({"band_min_z_m": 5.0, "alpha": 0.3})
            self.assertAlmostEqual(config["band_min_z_m"], 0.2)
            self.assertAlmostEqual(config["alpha"], 0.4)
        finally:
            client.update_configuration({"alpha": 0.5, "window_margin_m": 6.0})

    def test_the_time_budget_is_patience_exceeded(self):
        self.assertOutcome(self.get_path(0.0, 2.0, planner="TightNBV"), mbf_msgs.GetPathResult.PAT_EXCEEDED,
                           "time budget")

    def test_no_map_is_not_initialized_and_a_binary_map_a_map_error(self):
        self.assertOutcome(self.get_path(0.0, 2.0, planner="NoMapNBV"), mbf_msgs.GetPathResult.NOT_INITIALIZED,
                           "no full OctoMap")
        self.assertOutcome(self.get_path(0.0, 2.0, planner="BinaryNBV"), mbf_msgs.GetPathResult.MAP_ERROR,
                           "binary")

    def test_a_cancel_stops_a_running_call_promptly(self):
        # How long SlowNBV's Stage 1 takes when left alone (MBF's planner
        # patience, 5 s, ends it otherwise: MBF then cancels it itself).
        t0 = time.time()
        full = self.get_path(-0.5, 6.1, planner="SlowNBV")
        t_full = time.time() - t0
        self.assertIn(full.outcome, (mbf_msgs.GetPathResult.SUCCESS, mbf_msgs.GetPathResult.PAT_EXCEEDED),
                      full.message)
        self.assertGreater(t_full, 1.0, "SlowNBV is not slow enough to cancel")
        goal = mbf_msgs.GetPathGoal(planner="SlowNBV")
        goal.target_pose.header.frame_id = "map"
        # Another goal: a fresh Stage 1.
        goal.target_pose.pose.position.x = 0.5 + self.offset[0]
        goal.target_pose.pose.position.y = 6.1 + self.offset[1]
        goal.target_pose.pose.orientation.w = 1.0
        self.client.send_goal(goal)
        time.sleep(0.3 * t_full)
        t_cancel = time.time()
        self.client.cancel_goal()
        self.assertTrue(self.client.wait_for_result(rospy.Duration(60.0)))
        latency = time.time() - t_cancel
        result = self.client.get_result()
        rospy.loginfo("mbf_outcomes: uncancelled %.2f s; cancelled after %.2f s, returned %.3f s later",
                      t_full, 0.3 * t_full, latency)
        self.assertEqual(state_name(self.client.get_state()), "PREEMPTED")
        self.assertOutcome(result, mbf_msgs.GetPathResult.CANCELED)
        # A ratio of one run's own times: the call stopped, it did not run out.
        self.assertLess(latency, 0.25 * t_full, "the call was not stopped")
        # The planner carries on: a call that is let run returns a plan.
        self.assertOutcome(self.get_path(0.0, 2.0, planner="SlowNBV"), mbf_msgs.GetPathResult.SUCCESS)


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
        "box_sides": BoxSides,
        "mbf_outcomes": MbfOutcomes,
    }
    scenario = rospy.get_param("~scenario")
    rostest.rosrun("nbv_planner", rospy.get_param("~test_name", "move_base_" + scenario), cases[scenario])
