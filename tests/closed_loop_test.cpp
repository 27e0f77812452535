// rostest, closed loop: this node does what move_base does with a global
// planner — calls makePlan at 1 Hz with the robot's pose — while the
// project's simulator (through the C ABI) plays the robot: a depth camera
// with the paper's noise maps the Open world into OctoMap at 2 Hz, the map
// goes to the plugin on octomap_full, and the robot follows each plan. From
// the right start, the world's uncertain dead end must take the planner
// through Stages 1, 2 and 3 to the goal.
#include <gtest/gtest.h>
#include <nav_core/base_global_planner.h>
#include <nbv_planner/nbv_planner_ffi.h>
#include <nbv_planner/octomap_message.h>
#include <pluginlib/class_loader.hpp>
#include <ros/ros.h>
#include <std_msgs/String.h>
#include <tf2/LinearMath/Quaternion.h>
#include <tf2/utils.h>

#include <cmath>
#include <mutex>
#include <set>

namespace {

std::mutex stage_mutex;
std::set<char> stages_seen;
std::string last_stage;

void onStage(const std_msgs::String::ConstPtr& s) {
  std::lock_guard<std::mutex> lock(stage_mutex);
  last_stage = s->data;
  // "Stage N: ..." (the reason names the stage the call ran).
  auto at = s->data.find("Stage ");
  if (at != std::string::npos && at + 6 < s->data.size()) stages_seen.insert(s->data[at + 6]);
}

geometry_msgs::PoseStamped toPose(const NbvPose& p) {
  geometry_msgs::PoseStamped m;
  m.header.frame_id = "map";
  m.header.stamp = ros::Time::now();
  m.pose.position.x = p.x;
  m.pose.position.y = p.y;
  tf2::Quaternion q;
  q.setRPY(0, 0, p.yaw);
  m.pose.orientation.x = q.x();
  m.pose.orientation.y = q.y();
  m.pose.orientation.z = q.z();
  m.pose.orientation.w = q.w();
  return m;
}

}  // namespace

TEST(ClosedLoop, TheOpenWorldFromTheRightGoesThroughAllThreeStagesToTheGoal) {
  ros::NodeHandle nh;
  NbvPose robot{3.0, -6.0, M_PI / 2};
  NbvSimHandle* sim = nbv_sim_new("open", "low", 7, 7.0, robot);
  ASSERT_NE(sim, nullptr) << nbv_last_error();
  NbvPoint goal_xy;
  double goal_radius = 0;
  ASSERT_EQ(nbv_sim_goal(sim, &goal_xy, &goal_radius), NBV_STATUS_OK);

  auto first = nbv_planner::encodeOctomap("map", 0, ros::Time::now(), false, "OcTree", 0.25, nullptr, 0);
  ros::Publisher map_pub = first.advertise(nh, "octomap_full", 1, true);
  ros::Subscriber stage_sub = nh.subscribe(ros::this_node::getName() + "/NBVPlanner/stage", 10, onStage);
  pluginlib::ClassLoader<nav_core::BaseGlobalPlanner> loader("nav_core", "nav_core::BaseGlobalPlanner");
  auto planner = loader.createInstance("nbv_planner/NBVPlanner");
  planner->initialize("NBVPlanner", nullptr);

  auto observe = [&](uint32_t seq) {
    const uint8_t* data = nullptr;
    size_t len = 0;
    ASSERT_EQ(nbv_sim_observe(sim, &data, &len), NBV_STATUS_OK) << nbv_last_error();
    map_pub.publish(nbv_planner::encodeOctomap("map", seq, ros::Time::now(), false, "OcTree", 0.25, data, len));
  };
  // The robot waits one second (two frames) before it gets its goal.
  observe(1);
  observe(2);
  ros::Duration(0.3).sleep();

  geometry_msgs::PoseStamped goal = toPose(NbvPose{goal_xy.x, goal_xy.y, 0});
  std::vector<geometry_msgs::PoseStamped> plan;
  bool reached = false;
  uint32_t seq = 2;
  for (int second = 0; second < 120 && !reached; ++second) {
    // makePlan at 1 Hz from the robot's current pose, as move_base does.
    bool ok = planner->makePlan(toPose(robot), goal, plan);
    ASSERT_TRUE(ok || second > 0) << "the first call must plan";
    std::vector<NbvPose> poses;
    for (const auto& p : plan) poses.push_back(NbvPose{p.pose.position.x, p.pose.position.y, tf2::getYaw(p.pose.orientation)});
    // Half a second of driving, a frame, another half second, a frame.
    for (int half = 0; half < 2 && !reached; ++half) {
      ASSERT_EQ(nbv_sim_drive(sim, poses.data(), poses.size(), 0.5, &robot), NBV_STATUS_OK);
      observe(++seq);
      reached = std::hypot(robot.x - goal_xy.x, robot.y - goal_xy.y) <= goal_radius;
    }
    ros::Duration(0.05).sleep();  // let the map reach the plugin's callback
  }
  nbv_sim_free(sim);
  ros::Duration(0.3).sleep();
  std::lock_guard<std::mutex> lock(stage_mutex);
  EXPECT_TRUE(reached) << "robot at (" << robot.x << ", " << robot.y << "); last: " << last_stage;
  EXPECT_TRUE(stages_seen.count('1')) << "Stage 1 not seen";
  EXPECT_TRUE(stages_seen.count('2')) << "Stage 2 not seen";
  EXPECT_TRUE(stages_seen.count('3')) << "Stage 3 not seen";
}

int main(int argc, char** argv) {
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "nbv_closed_loop_test");
  ros::AsyncSpinner spinner(2);
  spinner.start();
  int rc = RUN_ALL_TESTS();
  spinner.stop();
  return rc;
}
