// nbv_test_map_flood: a mapper gone wild, for the fault suite. It builds a
// full OctoMap of ~side_m x ~side_m at ~resolution from the origin (a free
// floor, 2 m-thick rows of blocks every 10 m with gaps to pass, so plans
// across it are long; several MB for 100 m at 0.05 m) and publishes it on octomap_full at ~rate Hz, each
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

// The map as a fine mapper leaves a mapped floor: leaves of 0.2 m (four
// cells of `res` across, the depth-14 nodes of a 0.05 m tree) from the
// ground to 0.8 m, their log-odds varying a little from leaf to leaf, as
// measured ones do, so the tree does not prune into a few large cubes (a
// real map's size). Built node by node at that depth: 64 times fewer
// updates than cell by cell.
std::string floodData(double side, double res) {
  octomap::OcTree tree(res);
  const unsigned depth = tree.getTreeDepth() - 2;  // leaves 4 cells wide
  const double leaf = 4 * res;
  const int n = static_cast<int>(std::lround(side / leaf));
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const double x = (i + 0.5) * leaf, y = (j + 0.5) * leaf;
      // A row of blocks every 10 m across y, with a 3 m gap every 10 m in x.
      const bool block = std::fmod(y, 10.0) > 8.0 && std::fmod(x + 5.0, 10.0) > 3.0;
      for (int k = 0; k < 4; ++k) {
        const octomap::point3d p(static_cast<float>(x), static_cast<float>(y), static_cast<float>((k + 0.5) * leaf));
        const float value = block ? 3.5f : -2.0f + 0.01f * static_cast<float>((i * 7 + j * 13 + k) % 5);
        tree.updateNode(p, value, true);  // creates the path down to a cell
        // Collapse the path below the 0.2 m node bottom up, as pruning
        // does: fill each level's missing children with the same value,
        // then prune it into a leaf.
        for (unsigned d = tree.getTreeDepth() - 1; d >= depth; --d) {
          octomap::OcTreeNode* node = tree.search(p, d);
          for (unsigned c = 0; c < 8; ++c) {
            if (!tree.nodeChildExists(node, c)) tree.createNodeChild(node, c)->setLogOdds(value);
            tree.getNodeChild(node, c)->setLogOdds(value);
          }
          tree.pruneNode(node);
        }
      }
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
  // Latched: the first map reaches move_base however late it subscribes.
  ros::Publisher pub =
      nbv_planner::encodeOctomap("map", 0, ros::Time(0), false, "OcTree", res, nullptr, 0).advertise(nh, "octomap_full", 1, true);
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
