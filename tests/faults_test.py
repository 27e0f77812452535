#!/usr/bin/env python3
"""rostest: the faults of a real robot's inputs, each while a goal is
active, with the real move_base, the mapper and the planner on
nbv_sim_node in the wall world (tests/worlds/wall.toml). The cases run in
order in one launch, as they would hit one robot in service:

1. the camera's cloud stops for 5 s, then resumes;
2. tf's odom -> base_link stops for 2 s;
3. malformed inputs on every topic the mapper and the planner subscribe
   (an empty cloud, a cloud of NaN points; a binary OctoMap, one with
   another tree id, one at another resolution, one cut short): each gets a
   throttled error naming its topic and nothing else changes;
4. a goal pre-emption storm: a new goal every 0.5 s (~storm_s, 60 s), then
   one final goal, which is reached;
5. a goal moved into a just-mapped obstacle (the wall): aborted, and the
   next goal reached;
6. the map -> odom correction jumps by 0.5 m and 20 degrees (a
   localisation fix) while a goal is active: the goal is still reached, in
   the map frame;
7. a localisation jump puts the robot inside the mapped wall: the planner
   answers the next goal (a plan out, or the goal aborted), and once the
   localisation is put right the goal after is reached.

With ~suite clock (tests/move_base_faults_clock.test, every node on the
simulator's /clock): ROS time jumps 30 s back while a goal is active, as
when a simulator restarts or a bag loops; the mapper keeps mapping, the
planner keeps planning, the goal is reached, and so is the next once
move_base takes goals again (its action server recalls goals stamped
before the last one's, that is for as long as time went back).

Every goal must end SUCCEEDED at the goal or ABORTED where that is right;
the robot's body never touches a box (the simulator's contacts); no node
dies (roslaunch's required nodes end the test otherwise).

With ~suite map_flood (tests/move_base_faults_map_flood.test): a full
OctoMap of 100 m x 100 m at 0.05 m, 9 MB, at 10 Hz while move_base plans
across it: the planner keeps its call times and its rate.

Parameters: ~world, ~planner, ~storm_s, ~seed (the storm's goals), ~suite
(faults | clock | map_flood).
"""
import json
import math
import os
import random
import statistics
import struct
import sys
import time
import unittest

import actionlib
import rospy
from actionlib_msgs.msg import GoalStatus
import rostest
import tf2_ros
from rosgraph_msgs.msg import Log
from sensor_msgs.msg import PointCloud2, PointField
from move_base_msgs.msg import MoveBaseAction, MoveBaseGoal
from std_msgs.msg import Float64, Header, String

from move_base_test import WALL_GOAL, BinaryOctomap, MoveBaseTest, state_name

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))
from measure_publish_cost import stand_robot_at  # noqa: E402
from nbv_soak import node_pid, rss_kib  # noqa: E402

START = (0.0, 0.0)
# Free places in the wall world, away from the wall and the closed box.
FREE = [(-3.0, 1.0), (-3.0, 5.0), (2.0, 5.5), (2.0, 1.0), (-2.0, -2.0), (1.5, -2.5)]


class OtherResolution(BinaryOctomap):
    """A full OctoMap at another resolution (a one-node tree): one such
    message is refused, the map in use kept."""

    BINARY, RESOLUTION, DATA = 0, 0.1, bytes(6)


class Truncated(BinaryOctomap):
    """A full OctoMap whose tree is cut short."""

    BINARY, DATA = 0, bytes(3)


class ColourTree(BinaryOctomap):
    """A full OctoMap of another tree type."""

    BINARY, ID = 0, b"ColorOcTree"


def cloud(points):
    """A PointCloud2 of float32 x y z in the camera frame (NaN allowed)."""
    m = PointCloud2(header=Header(stamp=rospy.Time.now(), frame_id="camera"))
    m.fields = [PointField(name=f, offset=4 * i, datatype=PointField.FLOAT32, count=1) for i, f in enumerate("xyz")]
    m.point_step, m.height, m.width = 12, 1, len(points)
    m.row_step = m.point_step * m.width
    m.data = b"".join(struct.pack("<3f", *p) for p in points)
    m.is_dense = False
    return m


def account(fault, did, reached, aborted, outcomes):
    out = rospy.get_param("~out", "")
    if not out:
        return
    memory = {n: rss_kib(node_pid(n)) if node_pid(n) else None for n in ("/move_base", "/nbv_mapper")}
    row = {"fault": fault, "did": did, "reached": reached, "aborted": aborted, "lost": 0,
           "worst_call_ms": round(max((o["call_ms"] for o in outcomes), default=0.0), 1), "memory_kib": memory}
    with open(out, "a") as f:
        f.write(json.dumps(row) + "\n")


class FaultSuite(MoveBaseTest):
    """The fault channel, the logs and tf, beside MoveBaseTest's watch."""

    @classmethod
    def setUpClass(cls):
        super().setUpClass()
        cls.fault = rospy.Publisher("/nbv_sim/fault", String, queue_size=10)
        cls.clouds = rospy.Publisher("/cloud", PointCloud2, queue_size=10)
        cls.log = []  # (name, level, text)
        rospy.Subscriber("/rosout", Log, lambda m: cls.log.append((m.name, m.level, m.msg)), queue_size=1000)
        cls.tf = tf2_ros.Buffer()
        cls.tf_listener = tf2_ros.TransformListener(cls.tf)
        time.sleep(1.0)  # the subscribers connect

    def setUp(self):
        self.t_case = time.time()

    def account(self, fault, did, reached=0, aborted=0):
        """One row of make soak's fault table (to ~out, when given): the
        case passed, so nothing was lost; the worst planning call and the
        memory of move_base and the mapper at its end."""
        account(fault, did, reached, aborted, [o for t, o in self.nav.outcomes if t >= self.t_case])

    def inject(self, fault):
        rospy.loginfo("faults_test: injecting %s", fault)
        self.fault.publish(String(data=fault))

    def logged(self, node, level, *words):
        return [t for n, lv, t in self.log if n == node and lv >= level and all(w in t for w in words)]

    def map_pose(self):
        """Where the robot is in the map, in the world file's frame."""
        t = self.tf.lookup_transform("map", "base_link", rospy.Time(0), rospy.Duration(2.0))
        return self.nav.to_world(t.transform.translation.x, t.transform.translation.y)



class Faults(FaultSuite):
    def test_1_the_cloud_stops_for_5_s(self):
        self.nav.send(*WALL_GOAL)
        time.sleep(3.0)
        self.inject("cloud_silence 5")
        t_fault = time.time()
        self.reach(*WALL_GOAL)
        with self.nav.lock:
            maps = list(self.nav.maps)
        during = [t for t in maps if t_fault + 1.0 < t < t_fault + 4.5]
        self.assertFalse(during, "maps came while the camera was silent: the fault was not injected")
        after = [t for t in maps if t > t_fault + 5.0]
        self.assertTrue(after, "no map after the camera resumed")
        self.account("camera cloud silent for 5 s", "mapping resumed %.1f s after the cloud did; goal reached after %.0f s"
                     % (after[0] - t_fault - 5.0, self.reached_s), reached=1)

    def test_2_odom_to_base_link_stops_for_2_s(self):
        self.nav.send(*START)
        time.sleep(3.0)
        self.inject("tf_silence 2")
        self.reach(*START)
        self.account("odom -> base_link silent for 2 s", "goal reached after %.0f s" % self.reached_s, reached=1)

    def test_3_malformed_inputs_are_refused_and_change_nothing(self):
        maps = rospy.Publisher("/octomap_full", BinaryOctomap, queue_size=5)
        time.sleep(1.0)
        before = len(self.log)
        self.nav.send(*WALL_GOAL)
        time.sleep(2.0)
        self.clouds.publish(cloud([]))
        time.sleep(0.6)
        self.clouds.publish(cloud([(float("nan"),) * 3] * 50))
        # (A cloud without x y z fields is not sent: move_base's own
        # costmaps subscribe to the same topic, and costmap_2d's obstacle
        # layer throws on one, which ends move_base.)
        for bad in (BinaryOctomap(), ColourTree(), OtherResolution(), Truncated()):
            maps.publish(bad)
            time.sleep(0.3)
        self.reach(*WALL_GOAL)
        del self.log[:before]
        # The mapper named its topic for each bad cloud (throttled: the
        # first at least), the planner its map topic.
        self.assertTrue(self.logged("/nbv_mapper", Log.ERROR, "/cloud", "none finite"), self.log[-20:])
        self.assertTrue(self.logged("/move_base", Log.ERROR, "/octomap_full"), self.log[-20:])
        maps.unregister()
        self.account("malformed clouds and maps", "each refused with an error naming its topic; goal reached after %.0f s"
                     % self.reached_s, reached=1)

    def test_4_a_goal_storm_then_the_final_goal_is_reached(self):
        rng = random.Random(rospy.get_param("~seed", 1))
        storm_s = rospy.get_param("~storm_s", 60.0)
        states = []
        end = time.time() + storm_s
        while time.time() < end:
            self.nav.send(*rng.choice(FREE))
            time.sleep(0.5)
            states.append(self.nav.client.get_state())
        rospy.loginfo("faults_test: %d goals in %.0f s", len(states), storm_s)
        self.reach(*START, timeout=180.0)
        self.account("a new goal every 0.5 s for %.0f s" % storm_s,
                     "%d goals pre-empted in turn; the final goal reached after %.0f s" % (len(states), self.reached_s),
                     reached=1)

    def test_5_a_goal_in_the_just_mapped_wall_is_aborted(self):
        # From the start the wall 3 m ahead is mapped (certain cells).
        t0 = self.nav.send(-0.1, 3.35)
        state = self.nav.wait(330.0)
        _, stages, _ = self.nav.since(t0)
        self.assertEqual(state_name(state), "ABORTED", [s[1] for s in stages[-3:]])
        statuses = {o["status"] for o in self.nav.outcomes_since(t0)}
        self.assertTrue(statuses & {"goal_blocked", "unreachable"}, statuses)
        aborted_s = time.time() - t0
        self.reach(*WALL_GOAL)
        self.account("goal in the just-mapped wall", "aborted after %.0f s (%s); the next goal reached"
                     % (aborted_s, "/".join(sorted(statuses & {"goal_blocked", "unreachable"}))), reached=1, aborted=1)

    def test_6_a_localisation_jump_while_driving(self):
        contacts = self.nav.contacts
        self.nav.send(*START)
        time.sleep(3.0)
        self.inject("localisation_jump 0.5 0.0 20")
        state = self.nav.wait(180.0)
        self.assertEqual(state_name(state), "SUCCEEDED")
        x, y = self.map_pose()
        # At the goal in the map frame, which the robot now believes.
        self.assertLessEqual(math.hypot(x - START[0], y - START[1]), self.goal_tolerance)
        _, rx, ry, _ = self.nav.robot()
        self.assertGreater(math.hypot(rx - x, ry - y), 0.3, "the jump did not move map -> odom")
        self.assertEqual(self.nav.touches_since(contacts), 0, "the robot's body touched a box")
        self.account("localisation jump of 0.5 m and 20 deg", "goal reached in the map frame", reached=1)

    def test_7_a_localisation_jump_into_the_wall(self):
        # The robot, standing at the start, now believes itself inside the
        # wall's mapped cells 3.35 m ahead: the planner must answer (a plan
        # out of the wall, or the goal aborted), never hang or die.
        contacts = self.nav.contacts
        self.inject("localisation_jump 0.0 3.35 0")
        time.sleep(1.0)
        t0 = self.nav.send(*FREE[3])
        state = self.nav.wait(330.0)
        self.assertIn(state_name(state), ("SUCCEEDED", "ABORTED"))
        statuses = [o["status"] for o in self.nav.outcomes_since(t0)]
        rospy.loginfo("faults_test: from inside the wall: %s; planner said %s", state_name(state), statuses[:5])
        self.assertTrue(statuses, "the planner never answered")
        self.assertEqual(self.nav.touches_since(contacts), 0, "the robot's body touched a box")
        # The localisation put right, the next goal is reached.
        self.inject("localisation_jump 0.0 -3.35 0")
        time.sleep(1.0)
        t1 = self.nav.send(*START)
        state = self.nav.wait(180.0)
        self.assertEqual(state_name(state), "SUCCEEDED", [o["status"] for o in self.nav.outcomes_since(t1)][-5:])
        self.account("localisation jump into the wall", "the goal from inside it %s; after the fix the next reached"
                     % state_name(state).lower(), reached=1 + (state == GoalStatus.SUCCEEDED),
                     aborted=int(state != GoalStatus.SUCCEEDED))


class ClockFaults(FaultSuite):
    def test_1_time_jumps_back_30_s(self):
        self.nav.send(*WALL_GOAL)
        time.sleep(3.0)
        with self.nav.lock:
            n_maps, n_out = len(self.nav.maps), len(self.nav.outcomes)
        self.assertGreater(n_maps, 0)
        self.inject("clock_back 30")
        t_jump = time.time()
        self.reach(*WALL_GOAL)
        with self.nav.lock:
            maps = [t for t in self.nav.maps if t > t_jump]
            outcomes = [t for t, _ in self.nav.outcomes if t > t_jump]
        # Mapping and planning went on at once, not 30 s later.
        self.assertTrue(maps and maps[0] < t_jump + 3.0, "no map within 3 s of the jump: %s" % maps[:3])
        self.assertTrue(outcomes and outcomes[0] < t_jump + 3.0, "no plan within 3 s of the jump")
        self.assertTrue(self.logged("/nbv_mapper", Log.WARN, "time went back"), self.log[-10:])
        self.account("ROS time 30 s back", "first map %.1f s, first plan %.1f s after the jump; goal reached"
                     % (maps[0] - t_jump, outcomes[0] - t_jump), reached=1)

    def test_2_and_the_next_goal_is_reached(self):
        # move_base's action server (actionlib's SimpleActionServer) takes a
        # goal only if it is stamped no earlier than the last goal it took:
        # for as long as time has gone back, it recalls new goals. That is
        # upstream's; what is ours is that the goal is reached once taken.
        t0 = time.time()
        while time.time() < t0 + 60.0:
            self.nav.send(*START)
            time.sleep(1.0)
            if state_name(self.nav.client.get_state()) != "RECALLED":
                break
        recalled_s = time.time() - t0
        rospy.loginfo("faults_test: move_base recalled new goals for %.0f s after the jump", recalled_s)
        self.reach(*START)
        self.account("the goal after the time jump", "move_base recalled new goals for %.0f s (actionlib), then reached"
                     % recalled_s, reached=1)


class MapFlood(unittest.TestCase):
    """A 100 m x 100 m full OctoMap at 0.05 m (9 MB) on octomap_full at
    10 Hz while move_base plans a goal across it, beside the same goal with
    one map: the planner's calls keep their budget and their time (the
    map callback neither blocks makePlan nor starves it), and the goal is
    still being planned (tests/move_base_faults_map_flood.test)."""

    PHASE_S = 20.0

    def setUp(self):
        # The robot stands at (5, 5): map -> odom -> base_link, static.
        self.frames = stand_robot_at(5.0, 5.0)
        self.outcomes = []  # (t, fields)
        ns = "/move_base/" + rospy.get_param("~planner", "NBVPlanner")
        rospy.Subscriber(ns + "/outcome", String, lambda m: self.outcomes.append((time.time(), json.loads(m.data))))
        self.rate = rospy.Publisher("/map_flood/rate", Float64, queue_size=1, latch=True)
        self.client = actionlib.SimpleActionClient("move_base", MoveBaseAction)
        self.assertTrue(self.client.wait_for_server(rospy.Duration(120.0)), "no move_base action server")

    def goal(self):
        g = MoveBaseGoal()
        g.target_pose.header.frame_id = "map"
        g.target_pose.header.stamp = rospy.Time.now()
        # 40 m across the blocks' rows (within the 60 m planning window).
        g.target_pose.pose.position.x, g.target_pose.pose.position.y = 45.0, 45.0
        g.target_pose.pose.orientation.w = 1.0
        self.client.send_goal(g)

    def phase(self, rate):
        """The planner's calls over one phase at `rate` maps a second, and
        how long move_base took to take each new goal: its action server
        runs on the callback queue the map used to arrive on."""
        self.rate.publish(Float64(data=rate))
        time.sleep(2.0)
        t0 = time.time()
        takes = []
        while time.time() < t0 + self.PHASE_S:
            # The robot cannot move (no simulator): a new goal each second
            # keeps the planner called.
            t = time.time()
            self.goal()
            while state_name(self.client.get_state()) != "ACTIVE" and time.time() < t + 5.0:
                time.sleep(0.002)
            takes.append(1000.0 * (time.time() - t))
            time.sleep(max(0.0, t + 1.0 - time.time()))
        return [o for t, o in self.outcomes if t >= t0], takes

    def test_planning_keeps_its_time_under_a_map_flood(self):
        # Until the planner has the map (building it takes the flood node
        # a while).
        end = time.time() + 240.0
        while time.time() < end and not any(o["status"] in ("ok", "time_budget") for _, o in self.outcomes):
            self.goal()
            time.sleep(3.0)
        self.assertTrue(self.outcomes, "the planner never answered")
        sizes = []
        probe = rospy.Subscriber("/octomap_full", rospy.AnyMsg, lambda m: sizes.append(len(m._buff)), queue_size=1)
        while not sizes and time.time() < end:
            time.sleep(0.2)
        probe.unregister()
        self.map_bytes = sizes[0] if sizes else 0
        (calm, calm_takes), (flood, flood_takes) = self.phase(0.0), self.phase(10.0)
        self.rate.publish(Float64(data=0.0))
        med = lambda calls, key: statistics.median(o[key] for o in calls)
        for name, calls in (("one map", calm), ("10 Hz", flood)):
            rospy.loginfo(
                "faults_test: map flood, %s: %d calls, core %.1f ms, call %.1f ms (median), %d over budget, statuses %s",
                name, len(calls), med(calls, "core_ms"), med(calls, "call_ms"),
                sum(o["budget_hit"] for o in calls), sorted({o["status"] for o in calls}))
        rospy.loginfo("faults_test: map flood: a goal taken in %.1f ms with one map, %.1f ms at 10 Hz (medians)",
                      statistics.median(calm_takes), statistics.median(flood_takes))
        # Planning went on at its rate, and took the time it takes with one
        # map (a ratio within one run: the machine is shared); and the map
        # callback did not hold up move_base's own callbacks.
        self.assertGreaterEqual(len(flood), 0.7 * len(calm), "the planner was called less under the flood")
        # (Reading the flood takes one core; on two cores planning then
        # shares the other: 14 -> 28 ms once here, 22 -> 23 ms another time.)
        self.assertLessEqual(med(flood, "call_ms"), 2.0 * med(calm, "call_ms") + 15.0)
        self.assertLessEqual(med(flood, "core_ms"), 2.0 * med(calm, "core_ms") + 15.0)
        # (move_base takes a new goal at its next control cycle: up to
        # 100 ms at 10 Hz, whatever the map does.)
        self.assertLessEqual(statistics.median(flood_takes), 1.5 * statistics.median(calm_takes) + 100.0,
                             "move_base's callbacks waited behind the maps")
        account("100 m x 100 m map (%.1f MB) at 10 Hz" % (self.map_bytes / 1e6),
                "median call %.1f ms (%.1f ms with one map), %d calls in %.0f s; a goal taken in %.0f ms (%.0f)" % (
                    med(flood, "call_ms"), med(calm, "call_ms"), len(flood), self.PHASE_S,
                    statistics.median(flood_takes), statistics.median(calm_takes)), 0, 0, flood)


if __name__ == "__main__":
    rospy.init_node("faults_test")
    # On the simulator's /clock, time is 0 until its first tick; a timeout
    # counted from 0 would have expired by then.
    while rospy.Time.now().is_zero() and not rospy.is_shutdown():
        time.sleep(0.1)
    suite = rospy.get_param("~suite", "faults")
    cases = {"faults": Faults, "clock": ClockFaults, "map_flood": MapFlood}
    rostest.rosrun("nbv_planner", "move_base_faults" + ("" if suite == "faults" else "_" + suite), cases[suite])
