// Interface-identical declaration of nav_core::BaseGlobalPlanner (ROS
// Noetic), used only where the real nav_core is not installed (Debian ships
// no navigation stack). Same include guard, same declaration order (which is
// the vtable order), so a plugin built against it loads into a real
// move_base. CMake picks the real header whenever it finds nav_core.
#ifndef NAV_CORE_BASE_GLOBAL_PLANNER_H
#define NAV_CORE_BASE_GLOBAL_PLANNER_H

#include <costmap_2d/costmap_2d_ros.h>
#include <geometry_msgs/PoseStamped.h>

#include <string>
#include <vector>

namespace nav_core {

class BaseGlobalPlanner {
 public:
  virtual bool makePlan(const geometry_msgs::PoseStamped& start, const geometry_msgs::PoseStamped& goal,
                        std::vector<geometry_msgs::PoseStamped>& plan) = 0;
  virtual bool makePlan(const geometry_msgs::PoseStamped& start, const geometry_msgs::PoseStamped& goal,
                        std::vector<geometry_msgs::PoseStamped>& plan, double& cost) {
    cost = 0;
    return makePlan(start, goal, plan);
  }
  virtual void initialize(std::string name, costmap_2d::Costmap2DROS* costmap_ros) = 0;
  virtual ~BaseGlobalPlanner() {}

 protected:
  BaseGlobalPlanner() {}
};

}  // namespace nav_core

#endif  // NAV_CORE_BASE_GLOBAL_PLANNER_H
