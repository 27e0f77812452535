#!/usr/bin/env python3
"""Sends one goal to move_base and reports how the navigation went.

Parameters: ~goal ("x,y,yaw_deg" in the map frame, or "world": the goal
nbv_sim_node publishes on /world), ~frame (map), ~timeout (300 s).
Logs the outcome, the distance travelled (from odom) and the time taken,
then exits.
"""
import math
import threading

import actionlib
import rospy
from actionlib_msgs.msg import GoalStatus
from move_base_msgs.msg import MoveBaseAction, MoveBaseGoal
from nav_msgs.msg import Odometry
from visualization_msgs.msg import MarkerArray


class Odometer:
    """Distance travelled, integrated from odom."""

    def __init__(self):
        self.lock = threading.Lock()
        self.last = None
        self.distance = 0.0
        rospy.Subscriber("odom", Odometry, self.on_odom, queue_size=50)

    def on_odom(self, msg):
        p = msg.pose.pose.position
        with self.lock:
            if self.last is not None:
                self.distance += math.hypot(p.x - self.last[0], p.y - self.last[1])
            self.last = (p.x, p.y)


def world_goal(timeout):
    msg = rospy.wait_for_message("world", MarkerArray, timeout=timeout)
    for m in msg.markers:
        if m.ns == "goal":
            return m.pose.position.x, m.pose.position.y, 0.0
    raise RuntimeError("/world has no goal marker")


def main():
    rospy.init_node("nbv_send_goal")
    spec = rospy.get_param("~goal", "world")
    frame = rospy.get_param("~frame", "map")
    timeout = rospy.get_param("~timeout", 300.0)
    if spec == "world":
        x, y, yaw = world_goal(60.0)
    else:
        x, y, yaw_deg = (float(v) for v in spec.split(","))
        yaw = math.radians(yaw_deg)
    odometer = Odometer()
    # "move_base" (move_base_msgs), or Move Base Flex's mbf_msgs action
    # (e.g. move_base_flex/move_base) with the planner and controller by name.
    action = rospy.get_param("~action", "move_base")
    mbf = action != "move_base"
    if mbf:
        import mbf_msgs.msg  # only where MBF is used

        client = actionlib.SimpleActionClient(action, mbf_msgs.msg.MoveBaseAction)
        goal = mbf_msgs.msg.MoveBaseGoal()
        goal.planner = rospy.get_param("~planner", "NBVPlanner")
        goal.controller = rospy.get_param("~controller", "TrajectoryPlannerROS")
    else:
        client = actionlib.SimpleActionClient(action, MoveBaseAction)
        goal = MoveBaseGoal()
    if not client.wait_for_server(rospy.Duration(60.0)):
        rospy.logerr("nbv_send_goal: no %s action server", action)
        return
    goal.target_pose.header.frame_id = frame
    goal.target_pose.header.stamp = rospy.Time.now()
    goal.target_pose.pose.position.x = x
    goal.target_pose.pose.position.y = y
    goal.target_pose.pose.orientation.z = math.sin(yaw / 2)
    goal.target_pose.pose.orientation.w = math.cos(yaw / 2)
    start = rospy.Time.now()
    with odometer.lock:
        odometer.distance = 0.0
    rospy.loginfo("nbv_send_goal: goal (%.2f, %.2f) sent", x, y)
    client.send_goal(goal)
    client.wait_for_result(rospy.Duration(timeout))
    state = client.get_state()
    with odometer.lock:
        distance, last = odometer.distance, odometer.last
    names = {v: k for k, v in GoalStatus.__dict__.items() if k.isupper()}
    off = math.hypot(last[0] - x, last[1] - y) if last else float("nan")
    outcome = ""
    result = client.get_result() if mbf else None
    if result is not None:
        outcome = " (MBF outcome %d: %s)" % (result.outcome, result.message)
    rospy.loginfo(
        "nbv_send_goal: %s after %.1f s, %.2f m travelled, %.2f m from the goal%s",
        names.get(state, state),
        (rospy.Time.now() - start).to_sec(),
        distance,
        off,
        outcome,
    )


if __name__ == "__main__":
    main()
