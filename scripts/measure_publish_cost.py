#!/usr/bin/env python3
"""What publishing for rviz costs a planning call inside the real move_base.

Run by scripts/measure-publish-cost.sh, which starts move_base with the
planner (launch/nbv_move_base.launch, no mapper). This script publishes the
map -> odom -> base_link transforms (the robot standing at the start), a
saved full OctoMap (.ot) as
the planner's octomap_full, sets the planning window to the map
(window_margin_m through the standard dynamic_reconfigure client), and calls
move_base's make_plan service (which runs the plugin's makePlan) N times
with nobody listening to the planner's topics, then N times with a
subscriber on every one. The plugin's outcome message says, for each call,
how long the core took (core_ms), building and publishing the topics
(publish_ms) and the whole makePlan (call_ms). Prints a Markdown table
(medians, and the 90th percentile of call_ms).

Usage: measure_publish_cost.py MAP.ot --planner NBVPlanner --calls 20
"""
import argparse
import json
import statistics
import struct
import sys
import time

import rospy
import tf2_ros
from dynamic_reconfigure.client import Client
from geometry_msgs.msg import PoseStamped, TransformStamped
from nav_msgs.srv import GetPlan
from std_msgs.msg import String

TOPICS = ["plan", "nbv_segment", "hypothesis_1", "hypothesis_2", "candidates", "nbv_pose", "rrt", "cells",
          "stage", "stage_marker", "outcome", "effective_params"]


class Octomap(rospy.Message):
    """An octomap_msgs/Octomap written by hand: Debian ships no
    octomap_msgs for Python."""

    _type = "octomap_msgs/Octomap"
    _md5sum = "9a45536b45c5e409cd49f04bb2d9999f"
    _has_header = True
    _full_text = ""
    __slots__ = ["header", "binary", "id", "resolution", "data"]

    def __init__(self, frame, binary, tree_id, resolution, data):
        self.header = rospy.Header(frame_id=frame, stamp=rospy.Time.now())
        self.binary, self.id, self.resolution, self.data = binary, tree_id, resolution, data

    def serialize(self, buff):
        h = self.header
        frame = h.frame_id.encode()
        buff.write(struct.pack("<3I", h.seq, h.stamp.secs, h.stamp.nsecs))
        buff.write(struct.pack("<I", len(frame)) + frame)
        tree_id = self.id.encode()
        buff.write(struct.pack("<B", 1 if self.binary else 0))
        buff.write(struct.pack("<I", len(tree_id)) + tree_id)
        buff.write(struct.pack("<d", self.resolution))
        # int8[]: the length, then the bytes as they are.
        buff.write(struct.pack("<I", len(self.data)) + self.data)


def read_ot(path):
    """(id, resolution, data) of a full OctoMap file (.ot): a text header
    ending in a "data" line, then the tree's bytes."""
    raw = open(path, "rb").read()
    marker = raw.index(b"\ndata\n") + len(b"\ndata\n")
    header = raw[:marker].decode().split("\n")
    fields = dict(line.split(" ", 1) for line in header if " " in line and not line.startswith("#"))
    return fields["id"], float(fields["res"]), raw[marker:]


def stand_robot_at(x, y):
    """Static map -> odom (identity) -> base_link at (x, y): a robot that
    stands still, without a simulator. Keep the broadcaster returned."""
    frames = tf2_ros.StaticTransformBroadcaster()
    transforms = []
    for parent, child, (tx, ty) in (("map", "odom", (0.0, 0.0)), ("odom", "base_link", (x, y))):
        t = TransformStamped()
        t.header.stamp = rospy.Time.now()
        t.header.frame_id, t.child_frame_id = parent, child
        t.transform.translation.x, t.transform.translation.y = tx, ty
        t.transform.rotation.w = 1.0
        transforms.append(t)
    frames.sendTransform(transforms)
    return frames


def pose(x, y):
    p = PoseStamped()
    p.header.frame_id = "map"
    p.pose.position.x, p.pose.position.y = x, y
    p.pose.orientation.w = 1.0
    return p


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("map")
    ap.add_argument("--planner", default="NBVPlanner")
    ap.add_argument("--calls", type=int, default=20)
    ap.add_argument("--side-m", type=float, default=50.0, help="the map's side (m), from the origin")
    a = ap.parse_args(rospy.myargv()[1:])
    rospy.init_node("measure_publish_cost")
    ns = "/move_base/" + a.planner
    frames = stand_robot_at(1.0, 1.0)  # noqa: F841 (kept: it latches the transforms)
    tree_id, res, data = read_ot(a.map)
    map_pub = rospy.Publisher("/octomap_full", Octomap, queue_size=1, latch=True)
    map_pub.publish(Octomap("map", False, tree_id, res, data))
    # The planning window: the map itself (start and goal 1 m inside it).
    Client(ns, timeout=30).update_configuration({"window_margin_m": 1.0})
    outcomes = []
    rospy.Subscriber(ns + "/outcome", String, lambda m: outcomes.append(json.loads(m.data)))
    rospy.wait_for_service("/move_base/make_plan", 30)
    make_plan = rospy.ServiceProxy("/move_base/make_plan", GetPlan)
    side = a.side_m
    # Two goals in turn, so that every call of the NBV planner is a new
    # goal's first (Stage 1) call.
    goals = [(side - 1.0, side - 1.5), (side - 1.5, side - 1.5)]
    rows = []
    for listening in (False, True):
        subs = [rospy.Subscriber(ns + "/" + t, rospy.AnyMsg, lambda m: None) for t in TOPICS if listening]
        time.sleep(2.0)
        # A first call to wait for the map (not counted).
        for _ in range(30):
            if make_plan(start=pose(1.0, 1.0), goal=pose(*goals[1]), tolerance=0.0).plan.poses or outcomes:
                break
            time.sleep(1.0)
        del outcomes[:]
        ok = 0
        for k in range(a.calls):
            got = make_plan(start=pose(1.0, 1.0), goal=pose(*goals[k % 2]), tolerance=0.0)
            ok += bool(got.plan.poses)
        time.sleep(1.0)
        calls = [o for o in outcomes if "core_ms" in o][-a.calls:]
        if not calls:
            sys.exit("no outcome messages: is the planner publishing?")
        med = lambda key: statistics.median(o[key] for o in calls)
        p90 = sorted(o["call_ms"] for o in calls)[int(0.9 * (len(calls) - 1))]
        rows.append((("every topic (%d)" % len(subs)) if listening else "none", len(calls), ok,
                     med("core_ms"), med("publish_ms"), med("call_ms"), p90))
        for s in subs:
            s.unregister()
    print("| %s, subscribers | calls | with a plan | core ms | publish ms | makePlan ms | makePlan p90 ms |"
          " publish / core |" % a.planner)
    print("|---|---|---|---|---|---|---|---|")
    for name, n, ok, core, pub, call, p90 in rows:
        print("| %s | %d | %d | %.2f | %.2f | %.2f | %.2f | %.1f %% |" % (name, n, ok, core, pub, call, p90,
                                                                     100.0 * pub / core if core else 0.0))


if __name__ == "__main__":
    main()
