// The small scene the ROS tests plan in.
#ifndef NBV_PLANNER_TESTS_TEST_SCENE_H
#define NBV_PLANNER_TESTS_TEST_SCENE_H

#include <octomap/OcTree.h>

#include <cmath>
#include <sstream>
#include <string>

namespace nbv_planner_test {

// Scenes seen from the origin, facing +x, mapped with the paper's sensor
// model; each returns OcTree::writeData bytes, the `data` of a full
// octomap_msgs/Octomap.

// Three frames of a camera at (0, 0, 0.4) looking along +x over ±0.9 rad,
// its rays ending at range(angle) (m).
template <typename Range>
std::string viewData(Range range) {
  octomap::OcTree tree(0.25);
  tree.setProbHit(0.7);
  tree.setProbMiss(0.2);
  tree.setClampingThresMax(0.85);
  octomap::Pointcloud cloud;
  for (double a = -0.9; a <= 0.9; a += 0.01) {
    for (double z = 0.25; z <= 0.75; z += 0.1) {
      const double r = range(a);
      cloud.push_back(static_cast<float>(r * std::cos(a)), static_cast<float>(r * std::sin(a)), static_cast<float>(z));
    }
  }
  for (int k = 0; k < 3; ++k) tree.insertPointCloud(cloud, octomap::point3d(0, 0, 0.4));
  std::ostringstream os;
  tree.writeData(os);
  return os.str();
}

// Free space, and a 2 m wide wall 3 m ahead (seen from close by:
// occupied), with unknown space behind it.
inline std::string wallSceneData() {
  return viewData([](double a) { return std::fabs(std::tan(a) * 3.1) <= 1.0 ? 3.1 / std::cos(a) : 6.5; });
}

// The same view with the wall gone: free ground out to 6.5 m.
inline std::string openSceneData() {
  return viewData([](double) { return 6.5; });
}

}  // namespace nbv_planner_test

#endif  // NBV_PLANNER_TESTS_TEST_SCENE_H
