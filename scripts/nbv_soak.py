#!/usr/bin/env python3
"""Endurance run: random goals, one after another, to the real move_base on
nbv_sim_node, and an account of every one.

Goals are drawn from ~seed. Every ~unreachable_every-th goal lies in the
middle of one of the world's boxes (really unreachable: it must end
ABORTED); the others are free points at least ~margin from every box and
~min_leg from the robot (reachable: they must end SUCCEEDED within
~goal_tolerance). A goal that ends otherwise, or not within ~goal_timeout,
is "lost". Meanwhile the node samples the resident memory (VmRSS) of
~watch (move_base and the mapper, by node name: their pids come from the
nodes' own XML-RPC getPid) every ~memory_period s, and takes every planning
call's time from the planner's ~outcome topic (~outcome_topic).

After ~seconds (and the goal then active), and once at least ~min_goals
goals have ended (a run judged on its goals must have some, however long
one leg takes), it writes one JSON line to ~out:
goals reached / aborted / lost, the worst and the median planning call per
quarter of the run, and the memory of each watched node at the end of
warm-up (the first half: the map grows until the robot has seen the world)
and at the end, with the map's size (its octomap_full message's bytes) at
the same two times, so that a caller can check that memory stays flat —
beyond what the map's own growth explains — and call times do not drift.

Parameters: ~world (world TOML), ~seconds, ~min_goals (0), ~seed, ~label (for the
report), ~out, and those above. tests/soak_test.py runs the same (run())
for a few minutes as a rostest.
"""
import json
import math
import random
import statistics
import threading
import time
import xmlrpc.client

import actionlib
import rosgraph
import rosnode
import rospy
import toml
from actionlib_msgs.msg import GoalStatus
from move_base_msgs.msg import MoveBaseAction, MoveBaseGoal
from nav_msgs.msg import Odometry
from std_msgs.msg import String


# GoalStatus's constants by value: "SUCCEEDED", "ABORTED", ...
STATE_NAMES = {v: k for k, v in vars(GoalStatus).items() if k.isupper() and isinstance(v, int)}


def say(text):
    """Logs a line, and prints it at once (stdout is a file under soak.sh)."""
    rospy.loginfo(text)
    print(text, flush=True)


def world_offset(timeout=60.0):
    """nbv_sim_node's ~world_offset (dx, dy): the world lies at its run's
    offset against the map grid, so the world file's (x, y) is at
    (x + dx, y + dy) in the map frame."""
    end = time.time() + timeout
    while time.time() < end and not rospy.is_shutdown():
        if rospy.has_param("/nbv_sim/world_offset"):
            dx, dy = rospy.get_param("/nbv_sim/world_offset")
            return float(dx), float(dy)
        time.sleep(0.2)
    raise RuntimeError("nbv_sim_node set no ~world_offset within %.0f s" % timeout)


def box_distance(box, x, y):
    """Distance from (x, y) to an axis-aligned box's footprint (0 inside)."""
    (x0, y0, _), (x1, y1, _) = box["min"], box["max"]
    return math.hypot(max(x0 - x, 0.0, x - x1), max(y0 - y, 0.0, y - y1))


def rss_kib(pid):
    """Resident memory of a process (KiB), None if it is gone."""
    try:
        with open("/proc/%d/status" % pid) as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        return None
    return None


def node_pid(name):
    """The pid a node reports through its XML-RPC API, None if unreachable."""
    try:
        uri = rosnode.get_api_uri(rosgraph.Master("/nbv_soak"), name)
        if not uri:
            return None
        code, _, pid = xmlrpc.client.ServerProxy(uri).getPid("/nbv_soak")
        return pid if code == 1 else None
    except (OSError, rosnode.ROSNodeIOException, xmlrpc.client.Error):
        return None


class Soak:
    def __init__(self):
        self.lock = threading.Lock()
        # Poses in the world file's frame, as the goals are drawn.
        self.offset = world_offset()
        self.pose = None
        self.calls = []  # (wall time, call_ms)
        self.memory = {}  # node -> [(wall time, KiB)]
        rospy.Subscriber("odom", Odometry, self.on_odom, queue_size=10)
        rospy.Subscriber(rospy.get_param("~outcome_topic"), String, self.on_outcome, queue_size=50)
        # The map's size (its message's bytes): both watched nodes hold the
        # map, so their memory may grow with it while the robot still sees
        # new parts of the world.
        self.map_bytes = []  # (wall time, bytes)
        rospy.Subscriber("octomap_full", rospy.AnyMsg, self.on_map, queue_size=1)

    def on_odom(self, msg):
        p = msg.pose.pose.position
        with self.lock:
            self.pose = (p.x - self.offset[0], p.y - self.offset[1])

    def on_map(self, msg):
        with self.lock:
            self.map_bytes.append((time.time(), len(msg._buff)))

    def on_outcome(self, msg):
        try:
            ms = float(json.loads(msg.data)["call_ms"])
        except (ValueError, KeyError, TypeError):
            return
        with self.lock:
            self.calls.append((time.time(), ms))

    def robot(self):
        with self.lock:
            return self.pose

    def sample_memory(self, names, stop):
        pids = {}
        period = rospy.get_param("~memory_period", 5.0)
        while not stop.wait(period):
            for name in names:
                # A restarted node has a new pid: look it up again when the
                # old one is gone.
                kib = rss_kib(pids[name]) if name in pids else None
                if kib is None:
                    pids.pop(name, None)
                    pid = node_pid(name)
                    if pid is None:
                        continue
                    pids[name] = pid
                    kib = rss_kib(pid)
                if kib is not None:
                    with self.lock:
                        self.memory.setdefault(name, []).append((time.time(), kib))


def draw_goal(rng, world, robot, margin, min_leg, unreachable):
    """A goal (x, y, reachable)."""
    boxes = world.get("box", [])
    if unreachable and boxes:
        b = rng.choice(boxes)
        return (0.5 * (b["min"][0] + b["max"][0]), 0.5 * (b["min"][1] + b["max"][1]), False)
    x0, y0, x1, y1 = world["bounds"]
    for _ in range(10000):
        x = rng.uniform(x0 + margin, x1 - margin)
        y = rng.uniform(y0 + margin, y1 - margin)
        if all(box_distance(b, x, y) >= margin for b in boxes) and (
            robot is None or math.hypot(x - robot[0], y - robot[1]) >= min_leg
        ):
            return (x, y, True)
    raise RuntimeError("no free goal in the world")


def quarters(samples, t0, t1):
    """The samples' values in each quarter of [t0, t1]."""
    out = [[], [], [], []]
    span = max(t1 - t0, 1e-9)
    for t, v in samples:
        out[min(3, max(0, int(4 * (t - t0) / span)))].append(v)
    return out


def run():
    """The run, with the node's parameters; returns the report."""
    with open(rospy.get_param("~world")) as f:
        world = toml.load(f)
    seconds = rospy.get_param("~seconds", 300.0)
    min_goals = rospy.get_param("~min_goals", 0)
    rng = random.Random(rospy.get_param("~seed", 1))
    every = rospy.get_param("~unreachable_every", 5)
    margin = rospy.get_param("~margin", 0.8)
    min_leg = rospy.get_param("~min_leg", 2.0)
    tolerance = rospy.get_param("~goal_tolerance", 0.35)
    goal_timeout = rospy.get_param("~goal_timeout", 180.0)
    watch = rospy.get_param("~watch", ["/move_base", "/nbv_mapper"])
    soak = Soak()
    stop = threading.Event()
    sampler = threading.Thread(target=soak.sample_memory, args=(watch, stop), daemon=True)
    sampler.start()
    client = actionlib.SimpleActionClient("move_base", MoveBaseAction)
    if not client.wait_for_server(rospy.Duration(120.0)):
        raise RuntimeError("no move_base action server")
    while soak.robot() is None and not rospy.is_shutdown():
        rospy.sleep(0.2)
    goals = []
    t0 = time.time()
    n = 0
    while (time.time() - t0 < seconds or n < min_goals) and not rospy.is_shutdown():
        n += 1
        x, y, reachable = draw_goal(rng, world, soak.robot(), margin, min_leg, n % every == 0)
        goal = MoveBaseGoal()
        goal.target_pose.header.frame_id = "map"
        goal.target_pose.header.stamp = rospy.Time.now()
        goal.target_pose.pose.position.x = x + soak.offset[0]
        goal.target_pose.pose.position.y = y + soak.offset[1]
        goal.target_pose.pose.orientation.w = 1.0
        started = time.time()
        client.send_goal(goal)
        finished = client.wait_for_result(rospy.Duration(goal_timeout))
        state = client.get_state() if finished else GoalStatus.ACTIVE
        if not finished:
            client.cancel_goal()
            client.wait_for_result(rospy.Duration(10.0))
        rx, ry = soak.robot()
        off = math.hypot(rx - x, ry - y)
        if reachable and state == GoalStatus.SUCCEEDED and off <= tolerance:
            verdict = "reached"
        elif not reachable and state == GoalStatus.ABORTED:
            verdict = "aborted"
        else:
            verdict = "lost"
        goals.append({"goal": [round(x, 2), round(y, 2)], "reachable": reachable,
                      "state": STATE_NAMES.get(state, str(state)),
                      "verdict": verdict, "seconds": round(time.time() - started, 1), "off_m": round(off, 2)})
        say("nbv_soak: goal %d (%.2f, %.2f)%s: %s after %.1f s, %.2f m from it"
            % (n, x, y, "" if reachable else " (unreachable)", verdict, time.time() - started, off))
    t1 = time.time()
    stop.set()
    with soak.lock:
        calls = list(soak.calls)
        memory = {k: list(v) for k, v in soak.memory.items()}
        map_bytes = list(soak.map_bytes)
    by_quarter = quarters(calls, t0, t1)
    report = {
        "label": rospy.get_param("~label", ""),
        "seconds": round(t1 - t0, 1),
        "goals": len(goals),
        "reached": sum(g["verdict"] == "reached" for g in goals),
        "aborted": sum(g["verdict"] == "aborted" for g in goals),
        "lost": sum(g["verdict"] == "lost" for g in goals),
        "lost_goals": [g for g in goals if g["verdict"] == "lost"],
        "calls": len(calls),
        "worst_call_ms": round(max((ms for _, ms in calls), default=0.0), 1),
        "median_call_ms_by_quarter": [round(statistics.median(q), 2) if q else None for q in by_quarter],
        "memory_kib": {},
    }
    for name, samples in memory.items():
        # Warm-up is the first half: the mapper's map grows until the robot
        # has seen the world, and memory with it.
        q = quarters(samples, t0, t1)
        warm = q[1][-1] if q[1] else None
        report["memory_kib"][name] = {"after_warm_up": warm, "end": samples[-1][1] if samples else None,
                                      "max": max(v for _, v in samples)}
    q = quarters(map_bytes, t0, t1)
    report["map_kib"] = {"after_warm_up": round(q[1][-1] / 1024.0, 1) if q[1] else None,
                         "end": round(map_bytes[-1][1] / 1024.0, 1) if map_bytes else None}
    say("nbv_soak: %s" % json.dumps({k: v for k, v in report.items() if k != "lost_goals"}))
    return report


def main():
    rospy.init_node("nbv_soak")
    report = run()
    with open(rospy.get_param("~out"), "a") as f:
        f.write(json.dumps(report) + "\n")
    rospy.signal_shutdown("soak done")


if __name__ == "__main__":
    main()
