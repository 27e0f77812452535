// The Move Base Flex front-end: NBVPlanner and ThresholdPlanner as native
// mbf_costmap_core::CostmapPlanner plugins. The same PlannerShim as the
// move_base plugins (parameters, topics, core), plus what MBF asks for: an
// outcome code and a message for every call, the caller's goal tolerance,
// and cancel(). Built only where mbf_costmap_core is found.
#ifndef NBV_PLANNER_MBF_PLANNER_H
#define NBV_PLANNER_MBF_PLANNER_H

#include <mbf_costmap_core/costmap_planner.h>
#include <nbv_planner/planner_shim.h>

#include <cstdint>
#include <string>
#include <vector>

namespace nbv_planner {
namespace mbf {

// The mbf_msgs/GetPath outcome code of a planning call's result.
uint32_t outcomeCode(const PlanResult& result, bool empty_plan);

class CostmapPlanner : public mbf_costmap_core::CostmapPlanner {
 public:
  void initialize(std::string name, costmap_2d::Costmap2DROS* costmap_ros) override;
  uint32_t makePlan(const geometry_msgs::PoseStamped& start, const geometry_msgs::PoseStamped& goal, double tolerance,
                    std::vector<geometry_msgs::PoseStamped>& plan, double& cost, std::string& message) override;
  bool cancel() override;

 protected:
  CostmapPlanner(NbvPlannerKind kind, const char* class_name) : shim_(kind, class_name) {}

 private:
  PlannerShim shim_;
};

class NBVPlanner : public CostmapPlanner {
 public:
  NBVPlanner();
};

class ThresholdPlanner : public CostmapPlanner {
 public:
  ThresholdPlanner();
};

}  // namespace mbf
}  // namespace nbv_planner

#endif  // NBV_PLANNER_MBF_PLANNER_H
