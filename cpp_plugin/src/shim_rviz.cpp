// See planner_shim.h: what a planning call decided, for rviz and for
// programs (the outcome as JSON).
#include <nbv_planner/planner_shim.h>

#include "shim_common.h"

#include <nav_msgs/OccupancyGrid.h>
#include <nav_msgs/Path.h>
#include <std_msgs/String.h>
#include <visualization_msgs/Marker.h>
#include <visualization_msgs/MarkerArray.h>

#include <chrono>
#include <sstream>
#include <string>
#include <vector>

namespace nbv_planner {

namespace {

// A marker with its header, namespace, type and identity pose set.
visualization_msgs::Marker marker(const std::string& frame, const ros::Time& stamp, const char* ns, int type) {
  visualization_msgs::Marker m;
  m.header.frame_id = frame;
  m.header.stamp = stamp;
  m.ns = ns;
  m.type = type;
  m.pose.orientation.w = 1.0;
  return m;
}

}  // namespace

void PlannerShim::publish(NbvPlannerHandle* handle, const std::string& frame, const ros::Time& stamp,
                          NbvStatus status, std::chrono::steady_clock::time_point started, double core_ms) {
  const auto t0 = std::chrono::steady_clock::now();
  const bool ok = status == NBV_STATUS_OK;
  auto path = [&](const std::vector<NbvPose>& poses) {
    nav_msgs::Path p;
    p.header.frame_id = frame;
    p.header.stamp = stamp;
    for (const auto& q : poses) p.poses.push_back(toMsg(q, frame, stamp));
    return p;
  };
  // What only a viewer needs is built only when one listens: this runs in
  // the planner's thread, inside makePlan. (The plan, the NBV pose and the
  // decision are small and are always published: programs read them.)
  auto wanted = [](const ros::Publisher& p) { return p.getNumSubscribers() > 0; };
  std::vector<NbvPose> poses(nbv_planner_plan_poses(handle, nullptr, 0));
  nbv_planner_plan_poses(handle, poses.data(), poses.size());
  plan_pub_.publish(path(poses));
  // The common segment to the NBV pose: the first part of the plan in Stage 2.
  if (wanted(segment_pub_)) {
    std::vector<NbvPose> segment(nbv_planner_nbv_segment(handle, nullptr, 0));
    nbv_planner_nbv_segment(handle, segment.data(), segment.size());
    segment_pub_.publish(path(segment));
  }
  // Hypotheses: blue in the paper's figure 1; an empty path clears rviz.
  size_t count = nbv_planner_hypothesis_count(handle);
  for (size_t k = 0; k < 2; ++k) {
    if (!wanted(hypotheses_pub_[k])) continue;
    std::vector<NbvPose> h(k < count ? nbv_planner_hypothesis(handle, k, nullptr, 0) : 0);
    if (!h.empty()) nbv_planner_hypothesis(handle, k, h.data(), h.size());
    hypotheses_pub_[k].publish(path(h));
  }
  // Candidates coloured by J: purple, brighter for higher J.
  visualization_msgs::Marker clear;
  clear.action = visualization_msgs::Marker::DELETEALL;
  if (wanted(candidates_pub_)) {
    visualization_msgs::MarkerArray cands;
    cands.markers.push_back(clear);
    std::vector<NbvCandidate> c(nbv_planner_candidates(handle, nullptr, 0));
    nbv_planner_candidates(handle, c.data(), c.size());
    auto spheres = marker(frame, stamp, "candidates", visualization_msgs::Marker::SPHERE_LIST);
    spheres.scale.x = spheres.scale.y = spheres.scale.z = 0.12;
    for (const auto& k : c) {
      geometry_msgs::Point pt;
      pt.x = k.pose.x;
      pt.y = k.pose.y;
      pt.z = 0.05;
      spheres.points.push_back(pt);
      std_msgs::ColorRGBA col;
      col.r = static_cast<float>(0.35 + 0.6 * k.j);
      col.g = 0.15f;
      col.b = static_cast<float>(0.55 + 0.4 * k.j);
      col.a = 1.0f;
      spheres.colors.push_back(col);
    }
    if (!c.empty()) cands.markers.push_back(spheres);
    candidates_pub_.publish(cands);
  }
  // The NBV pose (red in figure 1); an empty frame when there is none.
  NbvPose nbv{};
  double score = 0;
  bool has_nbv = nbv_planner_nbv(handle, &nbv, &score);
  geometry_msgs::PoseStamped nbv_msg = toMsg(nbv, frame, stamp);
  if (!has_nbv) nbv_msg.header.frame_id.clear();
  nbv_pub_.publish(nbv_msg);
  // The candidate RRT (green) as a line list.
  if (wanted(rrt_pub_)) {
    auto rrt = marker(frame, stamp, "rrt", visualization_msgs::Marker::LINE_LIST);
    rrt.scale.x = 0.02;
    rrt.color.g = 0.7f;
    rrt.color.r = 0.15f;
    rrt.color.b = 0.25f;
    rrt.color.a = 1.0f;
    std::vector<NbvEdge> e(nbv_planner_rrt_edges(handle, false, nullptr, 0));
    nbv_planner_rrt_edges(handle, false, e.data(), e.size());
    for (const auto& k : e) {
      geometry_msgs::Point a, b;
      a.x = k.x0;
      a.y = k.y0;
      b.x = k.x1;
      b.y = k.y1;
      rrt.points.push_back(a);
      rrt.points.push_back(b);
    }
    if (e.empty()) rrt.action = visualization_msgs::Marker::DELETE;
    rrt_pub_.publish(rrt);
  }
  // The classified planning grid as an occupancy grid, which rviz's Map
  // display draws as one texture: a marker per cell was hundreds of
  // thousands of cubes a call on a large map. The values keep the message's
  // meaning for programs: free 0, obstacle 100, uncertain 50 (occupancy
  // neither believed nor ruled out), unknown -1.
  if (wanted(cells_pub_)) {
    NbvGridInfo info{};
    std::vector<NbvCellClass> codes(nbv_planner_class_grid(handle, nullptr, 0, &info));
    nbv_planner_class_grid(handle, codes.data(), codes.size(), nullptr);
    nav_msgs::OccupancyGrid grid;
    grid.header.frame_id = frame;
    grid.header.stamp = stamp;
    grid.info.map_load_time = stamp;
    grid.info.resolution = static_cast<float>(info.resolution);
    grid.info.width = static_cast<uint32_t>(info.width);
    grid.info.height = static_cast<uint32_t>(info.height);
    grid.info.origin.position.x = info.origin_x;
    grid.info.origin.position.y = info.origin_y;
    grid.info.origin.orientation.w = 1.0;
    int8_t value[4] = {};
    value[NBV_CELL_CLASS_UNKNOWN] = -1;
    value[NBV_CELL_CLASS_OBSTACLE] = 100;
    value[NBV_CELL_CLASS_FREE] = 0;
    value[NBV_CELL_CLASS_UNCERTAIN] = 50;
    grid.data.resize(codes.size());
    for (size_t k = 0; k < codes.size(); ++k) grid.data[k] = value[codes[k] & 3];
    cells_pub_.publish(grid);
  }
  std_msgs::String st;
  std::ostringstream os;
  // The core's reason already names the stage ("Stage 2: ...").
  os << (ok ? "" : "FAILED: ") << nbv_planner_reason(handle);
  st.data = os.str();
  stage_pub_.publish(st);
  // The same line as text above the robot, for rviz.
  auto text = marker(frame, stamp, "stage", visualization_msgs::Marker::TEXT_VIEW_FACING);
  if (!poses.empty()) {
    text.pose.position.x = poses.front().x;
    text.pose.position.y = poses.front().y - 0.8;
  }
  text.pose.position.z = 1.0;
  text.scale.z = 0.3;
  text.color.a = 1.0f;
  text.text = st.data;
  stage_marker_pub_.publish(text);
  // Last, with what this call cost: the core's call, building and
  // publishing everything above (for the topics someone listens to), and
  // the whole call so far.
  const auto now = std::chrono::steady_clock::now();
  const double publish_ms = std::chrono::duration<double, std::milli>(now - t0).count();
  const double call_ms = std::chrono::duration<double, std::milli>(now - started).count();
  // The same decision as fields (JSON), for programs: the reason is for people.
  std_msgs::String outcome;
  const std::string name = nbv_planner_outcome_name(handle);
  const std::string trigger_name = nbv_planner_trigger_name(handle);
  const std::string trigger = trigger_name.empty() ? "null" : "\"" + trigger_name + "\"";
  std::ostringstream js;
  js << "{\"stage\": " << static_cast<int>(nbv_planner_stage(handle)) << ", \"outcome\": \""
     << name << "\", \"trigger\": " << trigger << ", \"status\": \"" << nbv_status_name(status)
     << "\", \"budget_hit\": " << (nbv_planner_budget_hit(handle) ? "true" : "false") << ", \"core_ms\": " << core_ms
     << ", \"publish_ms\": " << publish_ms << ", \"call_ms\": " << call_ms << "}";
  outcome.data = js.str();
  outcome_pub_.publish(outcome);
}

}  // namespace nbv_planner
