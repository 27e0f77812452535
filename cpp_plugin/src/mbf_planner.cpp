// See mbf_planner.h. The outcome table is the one fact this file adds.
#include <nbv_planner/mbf_planner.h>

#include <mbf_msgs/GetPathResult.h>
#include <pluginlib/class_list_macros.hpp>

PLUGINLIB_EXPORT_CLASS(nbv_planner::mbf::NBVPlanner, mbf_costmap_core::CostmapPlanner)
PLUGINLIB_EXPORT_CLASS(nbv_planner::mbf::ThresholdPlanner, mbf_costmap_core::CostmapPlanner)

namespace nbv_planner {
namespace mbf {

using mbf_msgs::GetPathResult;

uint32_t outcomeCode(const PlanResult& result, bool empty_plan) {
  switch (result.problem) {
    case PlanProblem::NotInitialized:
      return GetPathResult::NOT_INITIALIZED;
    case PlanProblem::InvalidStart:
      return GetPathResult::INVALID_START;
    case PlanProblem::InvalidGoal:
      return GetPathResult::INVALID_GOAL;
    case PlanProblem::Transform:
      return GetPathResult::TF_ERROR;
    case PlanProblem::None:
      break;
  }
  switch (result.status) {
    case NBV_STATUS_OK:
      return empty_plan ? GetPathResult::EMPTY_PATH : GetPathResult::SUCCESS;
    case NBV_STATUS_NO_MAP:
      return GetPathResult::NOT_INITIALIZED;
    case NBV_STATUS_INVALID_MAP:
    case NBV_STATUS_BINARY_MAP:
      return GetPathResult::MAP_ERROR;
    case NBV_STATUS_OFF_MAP:
      return GetPathResult::OUT_OF_MAP;
    case NBV_STATUS_GOAL_BLOCKED:
      return GetPathResult::INVALID_GOAL;
    case NBV_STATUS_UNREACHABLE:
      return GetPathResult::NO_PATH_FOUND;
    // The time budget is the planner's own patience for one call: MBF's
    // code for a planner out of patience.
    case NBV_STATUS_TIME_BUDGET:
      return GetPathResult::PAT_EXCEEDED;
    case NBV_STATUS_CANCELLED:
      return GetPathResult::CANCELED;
    case NBV_STATUS_INTERNAL:
      return GetPathResult::INTERNAL_ERROR;
    case NBV_STATUS_INVALID_ARGUMENT:
      return GetPathResult::FAILURE;
  }
  return GetPathResult::FAILURE;
}

NBVPlanner::NBVPlanner() : CostmapPlanner(NBV_PLANNER_KIND_NBV, "NBVPlanner") {}
ThresholdPlanner::ThresholdPlanner() : CostmapPlanner(NBV_PLANNER_KIND_THRESHOLD, "ThresholdPlanner") {}

void CostmapPlanner::initialize(std::string name, costmap_2d::Costmap2DROS* costmap_ros) {
  shim_.initialize(name, costmap_ros, true);
}

uint32_t CostmapPlanner::makePlan(const geometry_msgs::PoseStamped& start, const geometry_msgs::PoseStamped& goal,
                                  double tolerance, std::vector<geometry_msgs::PoseStamped>& plan, double& cost,
                                  std::string& message) {
  const PlanResult result = shim_.plan(start, goal, tolerance, plan);
  message = result.message;
  cost = result.ok() ? result.length_m : 0.0;
  return outcomeCode(result, plan.empty());
}

bool CostmapPlanner::cancel() { return shim_.cancel(); }

}  // namespace mbf
}  // namespace nbv_planner
