#!/usr/bin/env python3
"""rostest: the faults of a real robot's inputs, each while a goal is
active, with the real move_base, the mapper and the planner on
nbv_sim_node in the wall world (tests/worlds/wall.toml). The cases run in
order in one launch, as they would hit one robot in service:

1. the camera's cloud stops for 5 s, then resumes;
2. tf's odom -> base_link stops for 2 s;
3. malformed inputs on every topic the mapper and the planner subscribe
   (an empty cloud, a cloud of NaN points; a binary OctoMap, one with another tree id, one whose resolution changed
   and whose bytes are truncated): each gets a throttled error naming its
   topic and nothing else changes;
4. a goal pre-emption storm: a new goal every 0.5 s (~storm_s, 60 s), then
   one final goal, which is reached;
5. a goal moved into a just-mapped obstacle (the wall): aborted, and the
   next goal reached;
6. the map -> odom correction jumps by 0.5 m and 20 degrees (a
   localisation fix) while a goal is active: the goal is still reached, in
   the map frame.

Every goal must end SUCCEEDED at the goal or ABORTED where that is right;
the robot's body never touches a box (the simulator's contacts); no node
dies (roslaunch's required nodes end the test otherwise).

Parameters: ~world, ~planner, ~storm_s, ~seed (the storm's goals).
"""
import math
import random
import struct
import time

import rospy
import rostest
import tf2_ros
from rosgraph_msgs.msg import Log
from sensor_msgs.msg import PointCloud2, PointField
from std_msgs.msg import Header, String

from move_base_test import WALL_GOAL, BinaryOctomap, MoveBaseTest, state_name

START = (0.0, 0.0)
# Free places in the wall world, away from the wall and the closed box.
FREE = [(-3.0, 1.0), (-3.0, 5.0), (2.0, 5.5), (2.0, 1.0), (-2.0, -2.0), (1.5, -2.5)]


class FullTreeWrongResolution(BinaryOctomap):
    """A full OctoMap whose resolution changed and whose tree is truncated."""

    BINARY, RESOLUTION, DATA = 0, 0.1, bytes(7)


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


class Faults(MoveBaseTest):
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

    def inject(self, fault):
        rospy.loginfo("faults_test: injecting %s", fault)
        self.fault.publish(String(data=fault))

    def logged(self, node, level, *words):
        return [t for n, lv, t in self.log if n == node and lv >= level and all(w in t for w in words)]

    def map_pose(self):
        t = self.tf.lookup_transform("map", "base_link", rospy.Time(0), rospy.Duration(2.0))
        return t.transform.translation.x, t.transform.translation.y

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
        self.assertTrue([t for t in maps if t > t_fault + 5.5], "no map after the camera resumed")

    def test_2_odom_to_base_link_stops_for_2_s(self):
        self.nav.send(*START)
        time.sleep(3.0)
        self.inject("tf_silence 2")
        self.reach(*START)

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
        for bad in (BinaryOctomap(), ColourTree(), FullTreeWrongResolution()):
            maps.publish(bad)
            time.sleep(0.3)
        self.reach(*WALL_GOAL)
        del self.log[:before]
        # The mapper named its topic for each bad cloud (throttled: the
        # first at least), the planner its map topic.
        self.assertTrue(self.logged("/nbv_mapper", Log.ERROR, "/cloud", "none finite"), self.log[-20:])
        self.assertTrue(self.logged("/move_base", Log.ERROR, "/octomap_full"), self.log[-20:])
        maps.unregister()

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

    def test_5_a_goal_in_the_just_mapped_wall_is_aborted(self):
        # From the start the wall 3 m ahead is mapped (certain cells).
        t0 = self.nav.send(-0.1, 3.35)
        state = self.nav.wait(330.0)
        _, stages, _ = self.nav.since(t0)
        self.assertEqual(state_name(state), "ABORTED", [s[1] for s in stages[-3:]])
        statuses = {o["status"] for o in self.nav.outcomes_since(t0)}
        self.assertTrue(statuses & {"goal_blocked", "unreachable"}, statuses)
        self.reach(*WALL_GOAL)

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


if __name__ == "__main__":
    rospy.init_node("faults_test")
    rostest.rosrun("nbv_planner", "move_base_faults", Faults)
