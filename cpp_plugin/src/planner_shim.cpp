// See planner_shim.h: the plugin entry points (initialize, the map, a
// planning call, cancel, ~make_plan). Parameters and dynamic_reconfigure
// are in shim_parameters.cpp, the rviz topics in shim_rviz.cpp.
#include <nbv_planner/octomap_message.h>
#include <nbv_planner/planner_shim.h>

#include "shim_common.h"

#include <geometry_msgs/PoseStamped.h>
#include <nav_msgs/OccupancyGrid.h>
#include <nav_msgs/Path.h>
#include <pluginlib/class_list_macros.hpp>
#include <std_msgs/String.h>
#include <tf2/utils.h>
#include <tf2_geometry_msgs/tf2_geometry_msgs.h>
#include <visualization_msgs/Marker.h>
#include <visualization_msgs/MarkerArray.h>

#ifdef NBV_HAVE_COSTMAP_2D
#include <costmap_2d/costmap_2d_ros.h>
#include <nbv_planner/costmap_obstacles.h>
#endif

#include <chrono>
#include <cmath>
#include <string>

PLUGINLIB_EXPORT_CLASS(nbv_planner::NBVPlanner, nav_core::BaseGlobalPlanner)
PLUGINLIB_EXPORT_CLASS(nbv_planner::ThresholdPlanner, nav_core::BaseGlobalPlanner)

namespace nbv_planner {

namespace {

bool finitePose(const geometry_msgs::PoseStamped& p) {
  const auto& a = p.pose.position;
  const auto& q = p.pose.orientation;
  return std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z) && std::isfinite(q.x) && std::isfinite(q.y) &&
         std::isfinite(q.z) && std::isfinite(q.w) && (q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w) > 1e-9;
}

}  // namespace

PlannerShim::PlannerShim(NbvPlannerKind kind, const char* class_name) : kind_(kind), class_name_(class_name) {}

PlannerShim::~PlannerShim() {
  map_sub_.shutdown();  // waits for a map callback in progress
  if (map_spinner_) map_spinner_->stop();
  make_plan_srv_.shutdown();
  reconfigure_srv_.shutdown();
  handle_.reset();
  nbv_planner_free(service_handle_);
}

NBVPlanner::NBVPlanner() : NavCorePlanner(NBV_PLANNER_KIND_NBV, "NBVPlanner") {}
ThresholdPlanner::ThresholdPlanner() : NavCorePlanner(NBV_PLANNER_KIND_THRESHOLD, "ThresholdPlanner") {}

void NavCorePlanner::initialize(std::string name, costmap_2d::Costmap2DROS* costmap_ros) {
  // move_base never cancels a call: no state copies for it.
  shim_.initialize(name, costmap_ros, false);
}

bool NavCorePlanner::makePlan(const geometry_msgs::PoseStamped& start, const geometry_msgs::PoseStamped& goal,
                              std::vector<geometry_msgs::PoseStamped>& plan) {
  return shim_.plan(start, goal, 0.0, plan).ok() && !plan.empty();
}

void PlannerShim::initialize(const std::string& name, costmap_2d::Costmap2DROS* costmap_ros, bool cancellable) {
  if (initialized_) {
    ROS_WARN("%s: initialize called twice; ignored", class_name_.c_str());
    return;
  }
  ros::NodeHandle pnh("~/" + name);
  pnh_ = pnh;
  const std::string params = readParams(pnh);
  handle_.reset(nbv_planner_new_from_set(kind_, applied_.get()), nbv_planner_free);
  cancellable_ = cancellable;
  if (cancellable) nbv_planner_set_cancellable(handle_.get(), true);
  const NbvGridSettings grid = readGrid(pnh);
  nbv_planner_set_grid(handle_.get(), grid);
  grid_ = grid;
  // The ~make_plan planner: the same parameters and grid settings.
  service_handle_ = nbv_planner_new_from_set(kind_, applied_.get());
  if (service_handle_) nbv_planner_set_grid(service_handle_, grid);
  std::string map_topic = "octomap_full";
  pnh.param("map_topic", map_topic, map_topic);
  pnh.param("robot_base_frame", base_frame_, base_frame_);
  // Off by default, as in the paper: the planner sees only the OctoMap.
  pnh.param("use_costmap_obstacles", use_costmap_obstacles_, false);
#ifdef NBV_HAVE_COSTMAP_2D
  costmap_ros_ = costmap_ros;
  if (use_costmap_obstacles_ && !costmap_ros_) {
    ROS_WARN("%s: use_costmap_obstacles is set but no costmap was given; ignored", class_name_.c_str());
    use_costmap_obstacles_ = false;
  }
#else
  (void)costmap_ros;
  if (use_costmap_obstacles_) {
    ROS_WARN("%s: use_costmap_obstacles is set but the plugin was built without costmap_2d; ignored",
             class_name_.c_str());
    use_costmap_obstacles_ = false;
  }
#endif

  tf_.reset(new tf2_ros::Buffer());
  tf_listener_.reset(new tf2_ros::TransformListener(*tf_));
  ros::NodeHandle nh, map_nh;
  map_nh.setCallbackQueue(&map_queue_);
  map_sub_ = map_nh.subscribe<topic_tools::ShapeShifter>(map_topic, 1, &PlannerShim::onMap, this);
  map_spinner_.reset(new ros::AsyncSpinner(1, &map_queue_));
  map_spinner_->start();
  plan_pub_ = pnh.advertise<nav_msgs::Path>("plan", 1, true);
  segment_pub_ = pnh.advertise<nav_msgs::Path>("nbv_segment", 1, true);
  hypotheses_pub_[0] = pnh.advertise<nav_msgs::Path>("hypothesis_1", 1, true);
  hypotheses_pub_[1] = pnh.advertise<nav_msgs::Path>("hypothesis_2", 1, true);
  candidates_pub_ = pnh.advertise<visualization_msgs::MarkerArray>("candidates", 1, true);
  nbv_pub_ = pnh.advertise<geometry_msgs::PoseStamped>("nbv_pose", 1, true);
  rrt_pub_ = pnh.advertise<visualization_msgs::Marker>("rrt", 1, true);
  cells_pub_ = pnh.advertise<nav_msgs::OccupancyGrid>("cells", 1, true);
  stage_pub_ = pnh.advertise<std_msgs::String>("stage", 1, true);
  outcome_pub_ = pnh.advertise<std_msgs::String>("outcome", 10, true);
  stage_marker_pub_ = pnh.advertise<visualization_msgs::Marker>("stage_marker", 1, true);
  params_pub_ = pnh.advertise<std_msgs::String>("effective_params", 1, true);
  if (service_handle_) make_plan_srv_ = pnh.advertiseService("make_plan", &PlannerShim::onMakePlan, this);
  advertiseReconfigure(pnh);
  std_msgs::String p;
  p.data = params;
  params_pub_.publish(p);
  initialized_ = true;
  ROS_INFO("%s: initialised; waiting for a full OctoMap on %s", class_name_.c_str(), map_sub_.getTopic().c_str());
}

void PlannerShim::onMap(const topic_tools::ShapeShifter::ConstPtr& msg) {
  std::vector<uint8_t> buffer;
  OctomapFields m;
  if (!decodeOctomap(*msg, buffer, m)) {
    ROS_ERROR_THROTTLE(10.0, "%s: %s carries %s; an octomap_msgs/Octomap is expected (or the message is malformed)",
                       class_name_.c_str(), map_sub_.getTopic().c_str(), msg->getDataType().c_str());
    return;
  }
  uint64_t stamp = map_count_.load() + 1;
  // Where the robot was when the map's latest measurements were taken (the
  // message's stamp is the cloud's): Stage 2 decides on the first map taken
  // within the NBV tolerances while the robot passes the NBV pose.
  NbvPose view{};
  bool has_view = false;
  try {
    auto t = tf_->lookupTransform(m.frame_id, base_frame_, m.stamp, ros::Duration(0.05));
    view = NbvPose{t.transform.translation.x, t.transform.translation.y, tf2::getYaw(t.transform.rotation)};
    has_view = true;
  } catch (const tf2::TransformException& e) {
    ROS_WARN_THROTTLE(10.0, "%s: no pose of %s in %s at the map's time (%s); Stage 2 falls back to the robot's pose at planning time",
                      class_name_.c_str(), base_frame_.c_str(), m.frame_id.c_str(), e.what());
  }
  // Under service_mutex_, which a reconfiguration holds while it swaps in a
  // new handle: this map reaches either the old handle before the swap
  // (and the new one from latest_map_) or the new one.
  std::lock_guard<std::mutex> lock(service_mutex_);
  NbvStatus s = nbv_planner_set_map(std::atomic_load(&handle_).get(), m.id.c_str(), m.resolution, m.binary, m.data,
                                    m.size, stamp, has_view ? &view : nullptr);
  if (s != NBV_STATUS_OK) {
    // One clear message, repeated at most every 10 s: a misconfigured topic
    // would otherwise flood the log at the map's rate.
    ROS_ERROR_THROTTLE(10.0, "%s: map on %s refused: %s", class_name_.c_str(), map_sub_.getTopic().c_str(),
                       lastError());
    {
      std::lock_guard<std::mutex> frame_lock(frame_mutex_);
      map_error_ = lastError();
    }
    map_refused_.store(s);
    return;
  }
  map_refused_.store(NBV_STATUS_OK);
  {
    std::lock_guard<std::mutex> frame_lock(frame_mutex_);
    map_frame_ = m.frame_id;
  }
  // The message itself (shared, not copied) for ~make_plan and for a
  // reconfiguration, decoded only when one of them needs it.
  latest_map_ = msg;
  latest_stamp_ = stamp;
  map_pending_ = true;
  map_count_.store(stamp);
}

bool PlannerShim::toMapFrame(const geometry_msgs::PoseStamped& in, geometry_msgs::PoseStamped& out) const {
  std::string frame;
  {
    std::lock_guard<std::mutex> lock(const_cast<std::mutex&>(frame_mutex_));
    frame = map_frame_;
  }
  if (in.header.frame_id.empty() || in.header.frame_id == frame) {
    out = in;
    out.header.frame_id = frame;
    return true;
  }
  try {
    auto t = tf_->lookupTransform(frame, in.header.frame_id, ros::Time(0), ros::Duration(0.05));
    tf2::doTransform(in, out, t);
    return true;
  } catch (const tf2::TransformException& e) {
    ROS_ERROR("%s: cannot transform a pose from %s to the map frame %s: %s", class_name_.c_str(),
              in.header.frame_id.c_str(), frame.c_str(), e.what());
    return false;
  }
}

bool PlannerShim::cancel() {
  const std::shared_ptr<NbvPlannerHandle> current = std::atomic_load(&handle_);
  return current && nbv_planner_cancel(current.get()) == NBV_STATUS_OK;
}

PlanResult PlannerShim::plan(const geometry_msgs::PoseStamped& start, const geometry_msgs::PoseStamped& goal,
                             double tolerance, std::vector<geometry_msgs::PoseStamped>& plan) {
  const auto started = std::chrono::steady_clock::now();
  plan.clear();
  PlanResult result;
  auto fail = [&](PlanProblem problem, NbvStatus status, const std::string& message) {
    result.problem = problem;
    result.status = status;
    result.message = message;
    ROS_ERROR_THROTTLE(kErrorRepeatS, "%s: %s", class_name_.c_str(), message.c_str());
    return result;
  };
  // The handle of this call: a reconfiguration may swap in a new one meanwhile.
  const std::shared_ptr<NbvPlannerHandle> current = std::atomic_load(&handle_);
  NbvPlannerHandle* handle = current.get();
  if (!initialized_ || !handle) return fail(PlanProblem::NotInitialized, NBV_STATUS_OK, "makePlan before initialize");
  if (!finitePose(start)) return fail(PlanProblem::InvalidStart, NBV_STATUS_INVALID_ARGUMENT, "the start pose is not finite");
  if (!finitePose(goal)) return fail(PlanProblem::InvalidGoal, NBV_STATUS_INVALID_ARGUMENT, "the goal pose is not finite");
  if (!(std::isfinite(tolerance) && tolerance >= 0.0)) {
    return fail(PlanProblem::InvalidGoal, NBV_STATUS_INVALID_ARGUMENT,
                "the goal tolerance " + std::to_string(tolerance) + " is not a finite length >= 0");
  }
  if (map_count_.load() == 0) {
    // Maps came but were refused (a binary OctoMap, truncated bytes): say why.
    const NbvStatus refused = static_cast<NbvStatus>(map_refused_.load());
    if (refused != NBV_STATUS_OK) {
      std::lock_guard<std::mutex> lock(frame_mutex_);
      return fail(PlanProblem::None, refused, "every map received on " + map_sub_.getTopic() + " was refused: " + map_error_);
    }
    return fail(PlanProblem::None, NBV_STATUS_NO_MAP, "no full OctoMap received yet on " + map_sub_.getTopic());
  }
  geometry_msgs::PoseStamped s, g;
  if (!toMapFrame(start, s) || !toMapFrame(goal, g)) {
    return fail(PlanProblem::Transform, NBV_STATUS_OK, "cannot transform the start or the goal into the map frame");
  }
  NbvPose sp{s.pose.position.x, s.pose.position.y, tf2::getYaw(s.pose.orientation)};
  NbvPose gp{g.pose.position.x, g.pose.position.y, tf2::getYaw(g.pose.orientation)};
  if (use_costmap_obstacles_ && !setCostmapObstacles(handle, s.header.frame_id)) {
    return fail(PlanProblem::Transform, NBV_STATUS_OK, "cannot place the costmap's obstacles in the map frame");
  }
  auto t0 = std::chrono::steady_clock::now();
  NbvStatus st = nbv_planner_plan(handle, sp, gp, true, tolerance);
  double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  result.status = st;
  if (st == NBV_STATUS_CANCELLED) {
    // The core left its state (and report) as before the call: nothing new to show.
    result.message = "cancelled";
    ROS_INFO("%s: planning cancelled after %.1f ms", class_name_.c_str(), ms);
    return result;
  }
  // The core bounds the whole call by the budget: steps that can be cut
  // (the RRT, the objective, relinking) stop and the reason says so; a step
  // without which there is no plan ends the call with
  // NBV_STATUS_TIME_BUDGET. Say also when the call still ran long.
  const std::string reason = nbv_planner_reason(handle);
  const double budget_ms = time_budget_ms_.load();
  if (nbv_planner_budget_hit(handle)) {
    ROS_WARN("%s: %s", class_name_.c_str(), reason.c_str());
  } else if (budget_ms > 0 && ms > budget_ms) {
    ROS_WARN("%s: planning took %.1f ms, over the %.0f ms budget (stage %d: %s)", class_name_.c_str(), ms, budget_ms,
             nbv_planner_stage(handle), reason.c_str());
  }
  bool ok = st == NBV_STATUS_OK;
  if (!ok) {
    // move_base retries a failed plan at its controller rate until
    // planner_patience runs out: say each new failure once, and a repeated
    // one at most every few seconds.
    const std::string error = lastError();
    result.message = error;
    const ros::WallTime now = ros::WallTime::now();
    std::lock_guard<std::mutex> lock(log_mutex_);
    if (error != last_error_ || (now - last_error_time_).toSec() >= kErrorRepeatS) {
      ROS_ERROR("%s: %s", class_name_.c_str(), error.c_str());
      last_error_ = error;
      last_error_time_ = now;
    }
  } else {
    {
      std::lock_guard<std::mutex> lock(log_mutex_);
      last_error_.clear();
    }
    result.message = reason;
    size_t n = nbv_planner_plan_poses(handle, nullptr, 0);
    std::vector<NbvPose> poses(n);
    nbv_planner_plan_poses(handle, poses.data(), n);
    for (size_t i = 1; i < n; ++i) result.length_m += std::hypot(poses[i].x - poses[i - 1].x, poses[i].y - poses[i - 1].y);
    // The plan comes back in the map frame; hand it over in the start's.
    const std::string& map_frame = s.header.frame_id;
    geometry_msgs::TransformStamped to_start;
    bool transform = !start.header.frame_id.empty() && start.header.frame_id != map_frame;
    if (transform) {
      try {
        to_start = tf_->lookupTransform(start.header.frame_id, map_frame, ros::Time(0), ros::Duration(0.05));
      } catch (const tf2::TransformException& e) {
        return fail(PlanProblem::Transform, st,
                    "cannot transform the plan into " + start.header.frame_id + ": " + e.what());
      }
    }
    for (const auto& p : poses) {
      geometry_msgs::PoseStamped m = toMsg(p, map_frame, start.header.stamp);
      if (transform) {
        geometry_msgs::PoseStamped t;
        tf2::doTransform(m, t, to_start);
        m = t;
      }
      plan.push_back(m);
    }
  }
  // A stage change (and what decided it) is worth a line in the log.
  const int stage = nbv_planner_stage(handle);
  if (ok && stage != last_stage_.exchange(stage)) ROS_INFO("%s: %s", class_name_.c_str(), reason.c_str());
  publish(handle, s.header.frame_id, start.header.stamp, st, started, ms);
  return result;
}

bool PlannerShim::setCostmapObstacles(NbvPlannerHandle* h, const std::string& map_frame) {
#ifdef NBV_HAVE_COSTMAP_2D
  // move_base holds the costmap's lock during makePlan.
  std::vector<NbvPoint> points = lethalCells(*costmap_ros_->getCostmap());
  const std::string& frame = costmap_ros_->getGlobalFrameID();
  if (frame != map_frame) {
    geometry_msgs::TransformStamped t;
    try {
      t = tf_->lookupTransform(map_frame, frame, ros::Time(0), ros::Duration(0.05));
    } catch (const tf2::TransformException& e) {
      ROS_ERROR_THROTTLE(5.0, "%s: cannot place the costmap (%s) in the map frame %s: %s", class_name_.c_str(),
                         frame.c_str(), map_frame.c_str(), e.what());
      return false;
    }
    tf2::Transform map_from_costmap;
    tf2::fromMsg(t.transform, map_from_costmap);
    for (auto& p : points) {
      tf2::Vector3 q = map_from_costmap * tf2::Vector3(p.x, p.y, 0.0);
      p.x = q.x();
      p.y = q.y();
    }
  }
  if (nbv_planner_set_obstacles(h, points.data(), points.size()) != NBV_STATUS_OK) {
    ROS_ERROR_THROTTLE(5.0, "%s: costmap obstacles refused: %s", class_name_.c_str(), lastError());
    return false;
  }
  return true;
#else
  (void)h;
  (void)map_frame;
  return true;
#endif
}

NbvStatus PlannerShim::setLatestMap(NbvPlannerHandle* h) {
  std::vector<uint8_t> buffer;
  OctomapFields m;
  if (!latest_map_ || !decodeOctomap(*latest_map_, buffer, m)) return NBV_STATUS_NO_MAP;
  return nbv_planner_set_map(h, m.id.c_str(), m.resolution, m.binary, m.data, m.size, latest_stamp_, nullptr);
}

bool PlannerShim::onMakePlan(nav_msgs::GetPlan::Request& req, nav_msgs::GetPlan::Response& res) {
  // As navfn and global_planner do: the call succeeds, and a plan that
  // cannot be made comes back empty (with the reason logged).
  res.plan.header.stamp = ros::Time::now();
  res.plan.poses.clear();
  std::lock_guard<std::mutex> lock(service_mutex_);
  if (map_pending_) {
    if (setLatestMap(service_handle_) != NBV_STATUS_OK) {
      ROS_ERROR("%s: make_plan: map refused: %s", class_name_.c_str(), lastError());
      return true;
    }
    map_pending_ = false;
  }
  if (map_count_.load() == 0) {
    ROS_ERROR("%s: make_plan: no full OctoMap received yet on %s", class_name_.c_str(), map_sub_.getTopic().c_str());
    return true;
  }
  if (!finitePose(req.start) || !finitePose(req.goal)) {
    ROS_ERROR("%s: make_plan: start or goal pose is not finite", class_name_.c_str());
    return true;
  }
  geometry_msgs::PoseStamped s, g;
  if (!toMapFrame(req.start, s) || !toMapFrame(req.goal, g)) return true;
  res.plan.header.frame_id = s.header.frame_id;
#ifdef NBV_HAVE_COSTMAP_2D
  if (use_costmap_obstacles_) {
    // Outside makePlan move_base does not hold the costmap's lock: take it.
    boost::unique_lock<costmap_2d::Costmap2D::mutex_t> costmap_lock(*costmap_ros_->getCostmap()->getMutex());
    if (!setCostmapObstacles(service_handle_, s.header.frame_id)) return true;
  }
#endif
  NbvPose sp{s.pose.position.x, s.pose.position.y, tf2::getYaw(s.pose.orientation)};
  NbvPose gp{g.pose.position.x, g.pose.position.y, tf2::getYaw(g.pose.orientation)};
  // Every query is a goal of its own: a fresh Stage 1. The request's
  // tolerance widens the goal region, as for MBF (navfn's meaning too).
  nbv_planner_reset(service_handle_);
  const double tolerance = std::isfinite(req.tolerance) && req.tolerance > 0.0 ? req.tolerance : 0.0;
  if (nbv_planner_plan(service_handle_, sp, gp, true, tolerance) != NBV_STATUS_OK) {
    ROS_ERROR("%s: make_plan: %s", class_name_.c_str(), lastError());
    return true;
  }
  std::vector<NbvPose> poses(nbv_planner_plan_poses(service_handle_, nullptr, 0));
  nbv_planner_plan_poses(service_handle_, poses.data(), poses.size());
  for (const auto& p : poses) res.plan.poses.push_back(toMsg(p, s.header.frame_id, res.plan.header.stamp));
  return true;
}

}  // namespace nbv_planner
