// What the shim's source files share (not installed).
#ifndef NBV_PLANNER_SHIM_COMMON_H
#define NBV_PLANNER_SHIM_COMMON_H

#include <geometry_msgs/PoseStamped.h>
#include <nbv_planner/nbv_planner_ffi.h>
#include <tf2/LinearMath/Quaternion.h>
#include <tf2_geometry_msgs/tf2_geometry_msgs.h>

#include <string>

namespace nbv_planner {

inline const char* lastError() { return nbv_last_error(); }

inline geometry_msgs::PoseStamped toMsg(const NbvPose& p, const std::string& frame, const ros::Time& stamp) {
  geometry_msgs::PoseStamped out;
  out.header.frame_id = frame;
  out.header.stamp = stamp;
  out.pose.position.x = p.x;
  out.pose.position.y = p.y;
  tf2::Quaternion q;
  q.setRPY(0, 0, p.yaw);
  out.pose.orientation = tf2::toMsg(q);
  return out;
}

}  // namespace nbv_planner

#endif  // NBV_PLANNER_SHIM_COMMON_H
