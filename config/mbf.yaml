# Move Base Flex (mbf_costmap_nav) with the NBV planner on a Jackal: the
# same rates as config/move_base.yaml, the same costmaps and local planner
# settings (loaded beside this file by launch/nbv_mbf.launch).
#
# Both planners load as native MBF plugins (mbf_costmap_core), so a get_path
# or move_base action that fails says why in its outcome code: NO_PATH_FOUND
# (unreachable), INVALID_GOAL (goal blocked), OUT_OF_MAP, NOT_INITIALIZED
# (no map yet), MAP_ERROR (the map is refused), PAT_EXCEEDED (the call's
# time budget), CANCELED.
planners:
  - {name: NBVPlanner, type: nbv_planner/NBVPlanner}
  - {name: ThresholdPlanner, type: nbv_planner/ThresholdPlanner}
# nav_core local planners, through MBF's wrapper. The names are the
# parameter namespaces of config/move_base.yaml and dwa_local_planner.yaml.
controllers:
  - {name: TrajectoryPlannerROS, type: base_local_planner/TrajectoryPlannerROS}
  - {name: DWAPlannerROS, type: dwa_local_planner/DWAPlannerROS}
recovery_behaviors:
  - {name: clear_costmaps, type: clear_costmap_recovery/ClearCostmapRecovery}

global_frame: map
robot_frame: base_link

# As move_base.yaml: the stages run across calls, replanning at 1 Hz.
planner_frequency: 1.0
planner_patience: 5.0
# A failure repeated on two retries (MBF retries at once, without waiting)
# ends the call with the planner's own outcome code (MAX_RETRIES passes it
# on); planner_patience, 5 s, bounds the whole.
planner_max_retries: 2
controller_frequency: 10.0
controller_patience: 15.0
controller_max_retries: -1
recovery_enabled: true
recovery_patience: 15.0
oscillation_timeout: 0.0
