// A stand-in for move_base in tests: loads nbv_planner/NBVPlanner through
// pluginlib as "NBVPlanner" (run it as node "move_base", so its topics are
// /move_base/NBVPlanner/... as in a real stack), publishes a full OctoMap of
// a small scene on octomap_full, and calls makePlan at 1 Hz.
#include <nav_core/base_global_planner.h>
#include <nbv_planner/octomap_message.h>
#include <pluginlib/class_loader.hpp>
#include <ros/ros.h>
#include <tf2/LinearMath/Quaternion.h>

#include "test_scene.h"

int main(int argc, char** argv) {
  ros::init(argc, argv, "move_base");
  ros::NodeHandle nh;
  ros::AsyncSpinner spinner(1);
  spinner.start();
  const std::string data = nbv_planner_test::wallSceneData();
  auto msg = nbv_planner::encodeOctomap("map", 1, ros::Time::now(), false, "OcTree", 0.25,
                                        reinterpret_cast<const uint8_t*>(data.data()), data.size());
  ros::Publisher map_pub = msg.advertise(nh, "octomap_full", 1, true);
  map_pub.publish(msg);

  pluginlib::ClassLoader<nav_core::BaseGlobalPlanner> loader("nav_core", "nav_core::BaseGlobalPlanner");
  auto planner = loader.createInstance("nbv_planner/NBVPlanner");
  planner->initialize("NBVPlanner", nullptr);
  geometry_msgs::PoseStamped start, goal;
  start.header.frame_id = goal.header.frame_id = "map";
  start.pose.orientation.w = goal.pose.orientation.w = 1.0;
  goal.pose.position.x = 5.0;
  std::vector<geometry_msgs::PoseStamped> plan;
  ros::Rate rate(1.0);
  while (ros::ok()) {
    start.header.stamp = goal.header.stamp = ros::Time::now();
    planner->makePlan(start, goal, plan);
    rate.sleep();
  }
  return 0;
}
