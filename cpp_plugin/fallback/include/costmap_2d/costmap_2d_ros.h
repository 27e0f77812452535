// Fallback for builds without costmap_2d: the planner never dereferences
// the costmap (the start pose and its frame arrive in makePlan), so a
// forward declaration is all nav_core's interface needs.
#ifndef COSTMAP_2D_COSTMAP_2D_ROS_H_
#define COSTMAP_2D_COSTMAP_2D_ROS_H_

namespace costmap_2d {
class Costmap2DROS;
}  // namespace costmap_2d

#endif  // COSTMAP_2D_COSTMAP_2D_ROS_H_
