// The global-planner plugins: nbv_planner::NBVPlanner (the paper's
// next-best-view planner) and nbv_planner::ThresholdPlanner (its
// single-threshold baseline), for move_base (nav_core) and, where Move Base
// Flex is installed, natively for MBF (mbf_costmap_core, see mbf_planner.h).
// A thin shim: it converts ROS messages, calls the Rust core through its C
// ABI (nbv_planner_ffi.h) and publishes what the core decided for rviz. No
// planning logic lives here. Both front-ends run the same PlannerShim, so
// they read the same parameters and publish on the same topics.
#ifndef NBV_PLANNER_PLANNER_SHIM_H
#define NBV_PLANNER_PLANNER_SHIM_H

#include <nav_core/base_global_planner.h>
#include <dynamic_reconfigure/Reconfigure.h>
#include <nav_msgs/GetPlan.h>
#include <nbv_planner/nbv_planner_ffi.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <ros/spinner.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <topic_tools/shape_shifter.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace nbv_planner {

// Why a planning call failed before or after the core ran: the front-ends
// turn this (and the core's status) into their own result.
enum class PlanProblem {
  None,            // the core ran; its status says how it went
  NotInitialized,  // called before initialize()
  InvalidStart,    // a start pose with NaN/inf or a zero quaternion
  InvalidGoal,     // the same for the goal, or a negative or NaN tolerance
  Transform,       // no transform between the poses' frames and the map's
};

struct PlanResult {
  PlanProblem problem = PlanProblem::None;
  NbvStatus status = NBV_STATUS_OK;
  std::string message;  // the core's reason, or what went wrong
  double length_m = 0.0;
  bool ok() const { return problem == PlanProblem::None && status == NBV_STATUS_OK; }
};

// The plugin proper, for both front-ends.
//
// Threads: plan() runs on the navigation's planner thread (move_base's or
// MBF's); cancel() on MBF's action thread; onMap on a thread of its own
// (map_spinner_), onMakePlan and onReconfigure on the node's spinner
// threads (possibly at once). The
// planner handle is swapped whole (std::atomic_load/store), so a call in
// progress keeps the one it started with; service_mutex_ orders the swap
// with onMap and guards the ~make_plan planner and the latest map;
// reconfigure_mutex_ serialises reconfigurations and guards applied_;
// frame_mutex_ the map frame and the last refusal; log_mutex_ the
// repeated-failure log. Counters and the budget are atomics. The core's
// handle is itself thread-safe. scripts/tsan-test.sh checks this model
// under ThreadSanitizer (tests/plugin_test.cpp drives every entry at once).
class PlannerShim {
 public:
  PlannerShim(NbvPlannerKind kind, const char* class_name);
  ~PlannerShim();
  PlannerShim(const PlannerShim&) = delete;
  PlannerShim& operator=(const PlannerShim&) = delete;
  // `cancellable`: calls can be stopped by cancel() (MBF); the core then
  // keeps a copy of its state per call to restore.
  void initialize(const std::string& name, costmap_2d::Costmap2DROS* costmap_ros, bool cancellable);
  // One planning call; `tolerance` (m) widens the goal region (0: the
  // goal_tolerance_m parameter's).
  PlanResult plan(const geometry_msgs::PoseStamped& start, const geometry_msgs::PoseStamped& goal, double tolerance,
                  std::vector<geometry_msgs::PoseStamped>& plan);
  // Stops the call in progress (from another thread); never blocks.
  bool cancel();

 private:
  void onMap(const topic_tools::ShapeShifter::ConstPtr& msg);
  std::string readParams(const ros::NodeHandle& nh);
  bool toMapFrame(const geometry_msgs::PoseStamped& in, geometry_msgs::PoseStamped& out) const;
  // `started`: when plan() was entered; `core_ms`: how long the core's call
  // took (both for the outcome message).
  void publish(NbvPlannerHandle* handle, const std::string& frame, const ros::Time& stamp, NbvStatus status,
               std::chrono::steady_clock::time_point started, double core_ms);
  // With use_costmap_obstacles: hands the costmap's lethal cells to planner `h`.
  bool setCostmapObstacles(NbvPlannerHandle* h, const std::string& map_frame);
  // ~make_plan (nav_msgs/GetPlan), as navfn and global_planner offer: a
  // fresh Stage 1 from the request's start on the latest map, on a planner
  // of its own, so that a query never disturbs the stages move_base's
  // navigation is in.
  bool onMakePlan(nav_msgs::GetPlan::Request& req, nav_msgs::GetPlan::Response& res);
  // dynamic_reconfigure (rqt_reconfigure): every parameter of the core's
  // list, validated like the ROS parameters; an accepted change swaps in a
  // planner with the new parameters (and the latest map), so it applies
  // from the next planning call, which starts a fresh Stage 1.
  void advertiseReconfigure(ros::NodeHandle& pnh);
  bool onReconfigure(dynamic_reconfigure::Reconfigure::Request& req, dynamic_reconfigure::Reconfigure::Response& res);
  dynamic_reconfigure::Config currentConfig() const;

  // A failure repeated within this time is not logged again.
  static constexpr double kErrorRepeatS = 5.0;
  using ParamSetPtr = std::unique_ptr<NbvParamSet, decltype(&nbv_param_set_free)>;
  // time_budget_ms_ from the applied parameters.
  void updateBudget();
  // The grid settings from the parameter server over the core's defaults
  // (every one of the core's list, by name); the defaults if the core
  // refuses them.
  NbvGridSettings readGrid(const ros::NodeHandle& nh) const;

  const NbvPlannerKind kind_;
  const std::string class_name_;
  // Swapped whole by a reconfiguration (std::atomic_load/store): a call in
  // progress keeps the handle it started with.
  std::shared_ptr<NbvPlannerHandle> handle_;
  // The parameters applied, as the parameter server and reconfigurations
  // set them (resolved by the core), and the grid settings; written by
  // initialize() and onReconfigure() under reconfigure_mutex_.
  ParamSetPtr applied_{nullptr, nbv_param_set_free};
  NbvGridSettings grid_{};
  std::mutex reconfigure_mutex_;
  ros::ServiceServer reconfigure_srv_;
  ros::NodeHandle pnh_;  // the plugin's private namespace
  ros::Publisher descriptions_pub_, updates_pub_;
  std::atomic<bool> initialized_{false};
  bool cancellable_ = false;  // set once by initialize()
  // Written by a reconfiguration (a spinner thread), read by plan().
  std::atomic<double> time_budget_ms_{0.0};
  std::string base_frame_ = "base_link";
  // Repeated-failure logging: plan() may run on MBF's planner thread and
  // move_base's at once (one plugin instance each, but a test may share).
  std::mutex log_mutex_;
  std::string last_error_;
  std::atomic<int> last_stage_{-1};
  bool use_costmap_obstacles_ = false;
  costmap_2d::Costmap2DROS* costmap_ros_ = nullptr;
  ros::WallTime last_error_time_;

  // Written by the map callback (map_spinner_'s thread), read by makePlan.
  std::mutex frame_mutex_;
  std::string map_frame_;
  // Why the last map was refused (NBV_STATUS_OK: it was not), so that a
  // planner that never got a usable map says so rather than "no map yet".
  std::atomic<int> map_refused_{NBV_STATUS_OK};
  std::string map_error_;  // guarded by frame_mutex_
  std::atomic<uint64_t> map_count_{0};

  // Guards the handle swap of a reconfiguration against onMap, the
  // ~make_plan planner, and the latest map message (shared with the
  // subscription, not copied; read into the ~make_plan planner when a
  // query comes, map_pending_ until then).
  std::mutex service_mutex_;
  NbvPlannerHandle* service_handle_ = nullptr;
  topic_tools::ShapeShifter::ConstPtr latest_map_;
  uint64_t latest_stamp_ = 0;
  bool map_pending_ = false;
  // Reads latest_map_ into `h` (service_mutex_ held).
  NbvStatus setLatestMap(NbvPlannerHandle* h);
  ros::ServiceServer make_plan_srv_;

  std::unique_ptr<tf2_ros::Buffer> tf_;
  std::unique_ptr<tf2_ros::TransformListener> tf_listener_;
  // The map comes on a callback queue and thread of its own: reading a
  // large OctoMap takes ~0.1 s per 6 MB, and on the node's queue (move_base
  // spins one thread) a mapper publishing faster than that would hold up
  // every other callback of the node. With a queue of one message, a map
  // that arrives while one is read replaces the one waiting: the planner
  // reads the latest it can use and drops the rest.
  ros::CallbackQueue map_queue_;
  std::unique_ptr<ros::AsyncSpinner> map_spinner_;
  ros::Subscriber map_sub_;
  ros::Publisher plan_pub_, segment_pub_, hypotheses_pub_[2], candidates_pub_, nbv_pub_, rrt_pub_, cells_pub_, stage_pub_,
      stage_marker_pub_, params_pub_, outcome_pub_;
};

// The move_base front-end.
class NavCorePlanner : public nav_core::BaseGlobalPlanner {
 public:
  void initialize(std::string name, costmap_2d::Costmap2DROS* costmap_ros) override;
  bool makePlan(const geometry_msgs::PoseStamped& start, const geometry_msgs::PoseStamped& goal,
                std::vector<geometry_msgs::PoseStamped>& plan) override;

 protected:
  NavCorePlanner(NbvPlannerKind kind, const char* class_name) : shim_(kind, class_name) {}

 private:
  PlannerShim shim_;
};

class NBVPlanner : public NavCorePlanner {
 public:
  NBVPlanner();
};

class ThresholdPlanner : public NavCorePlanner {
 public:
  ThresholdPlanner();
};

}  // namespace nbv_planner

#endif  // NBV_PLANNER_PLANNER_SHIM_H
