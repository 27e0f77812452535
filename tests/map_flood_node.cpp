// nbv_test_map_flood: a mapper gone wild, for the fault suite. It builds a
// full OctoMap of ~side_m x ~side_m at ~resolution from the origin (a free
// floor, 2 m-thick rows of blocks every 10 m with gaps to pass, so plans
// across it are long) and publishes it on octomap_full at ~rate Hz, each
// message with a fresh stamp and sequence number, as a mapper of a large
// building would. ~rate (std_msgs/Float64) changes the rate while running
// (0: publish once more, then stop).
//
// Not installed; named nbv_test_* for catkin_lint, as the other test nodes.
#include <nbv_planner/octomap_message.h>
#include <octomap/OcTree.h>
#include <ros/ros.h>
#include <std_msgs/Float64.h>

#include <cmath>
#include <sstream>
#include <string>

namespace {

std::string floodData(double side, double res) {
  octomap::OcTree tree(res);
  const int n = static_cast<int>(std::lround(side / res));
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const double x = (i + 0.5) * res, y = (j + 0.5) * res;
      // A row of blocks every 10 m across y, with a 3 m gap every 10 m in x.
      const bool block = std::fmod(y, 10.0) > 8.0 && std::fmod(x + 5.0, 10.0) > 3.0;
      tree.updateNode(octomap::point3d(static_cast<float>(x), static_cast<float>(y), 0.5f), block, true);
      if (!block) tree.updateNode(octomap::point3d(static_cast<float>(x), static_cast<float>(y), 0.1f), false, true);
    }
  }
  tree.updateInnerOccupancy();
  std::ostringstream os;
  tree.writeData(os);
  return os.str();
}

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "nbv_test_map_flood");
  ros::NodeHandle nh, pnh("~");
  double side = 100.0, res = 0.05, rate = 10.0;
  pnh.param("side_m", side, side);
  pnh.param("resolution", res, res);
  pnh.param("rate", rate, rate);
  const ros::WallTime t0 = ros::WallTime::now();
  const std::string data = floodData(side, res);
  ROS_INFO("nbv_test_map_flood: %.0f m x %.0f m at %.2f m, %zu bytes, built in %.1f s", side, side, res, data.size(),
           (ros::WallTime::now() - t0).toSec());
  ros::Publisher pub =
      nbv_planner::encodeOctomap("map", 0, ros::Time(0), false, "OcTree", res, nullptr, 0).advertise(nh, "octomap_full", 1);
  uint32_t seq = 0;
  const auto* bytes = reinterpret_cast<const uint8_t*>(data.data());
  ros::WallTime next = ros::WallTime::now();
  bool once = true;  // the first map at once, and one at each rate change
  ros::Subscriber sub = pnh.subscribe<std_msgs::Float64>("rate", 1, [&](const std_msgs::Float64::ConstPtr& m) {
    if (std::isfinite(m->data) && m->data >= 0) rate = m->data, once = true;
  });
  while (ros::ok()) {
    ros::spinOnce();
    const ros::WallTime now = ros::WallTime::now();
    if (once || (rate > 0 && now >= next)) {
      pub.publish(nbv_planner::encodeOctomap("map", ++seq, ros::Time::now(), false, "OcTree", res, bytes, data.size()));
      once = false;
      next = now + ros::WallDuration(rate > 0 ? 1.0 / rate : 0.0);
    }
    ros::WallDuration(0.002).sleep();
  }
  return 0;
}
