// A stand-in for move_base in tests: loads nbv_planner/NBVPlanner through
// pluginlib as "NBVPlanner" (run it as node "move_base", so its topics are
// /move_base/NBVPlanner/... as in a real stack), publishes a full OctoMap of
// a small scene on octomap_full, and calls makePlan at 1 Hz.
#include <nav_core/base_global_planner.h>
#include <nbv_planner/octomap_message.h>
#include <octomap/OcTree.h>
#include <pluginlib/class_loader.hpp>
#include <ros/ros.h>
#include <tf2/LinearMath/Quaternion.h>

#include <cmath>
#include <sstream>

int main(int argc, char** argv) {
  ros::init(argc, argv, "move_base");
  ros::NodeHandle nh;
  ros::AsyncSpinner spinner(1);
  spinner.start();
  // A wall 3 m ahead of the origin with unknown space behind it.
  octomap::OcTree tree(0.25);
  tree.setProbHit(0.7);
  tree.setProbMiss(0.2);
  tree.setClampingThresMax(0.85);
  octomap::Pointcloud cloud;
  for (double a = -0.9; a <= 0.9; a += 0.01) {
    for (double z = 0.25; z <= 0.75; z += 0.1) {
      double range = std::fabs(std::tan(a) * 3.1) <= 1.0 ? 3.1 / std::cos(a) : 6.5;
      cloud.push_back(static_cast<float>(range * std::cos(a)), static_cast<float>(range * std::sin(a)), static_cast<float>(z));
    }
  }
  for (int k = 0; k < 3; ++k) tree.insertPointCloud(cloud, octomap::point3d(0, 0, 0.4));
  std::ostringstream os;
  tree.writeData(os);
  const std::string data = os.str();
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
