# move_base as the paper ran it: the NBV planner as global planner,
# replanning at 1 Hz (the stages run across calls), the default local
# planner tracking the plan.
base_global_planner: nbv_planner/NBVPlanner
base_local_planner: base_local_planner/TrajectoryPlannerROS
planner_frequency: 1.0
planner_patience: 5.0
controller_frequency: 10.0
controller_patience: 15.0
recovery_behavior_enabled: true
clearing_rotation_allowed: false

TrajectoryPlannerROS:
  # A Jackal's limits.
  max_vel_x: 0.8
  min_vel_x: 0.1
  max_vel_theta: 1.5
  min_in_place_vel_theta: 0.4
  acc_lim_x: 1.5
  acc_lim_theta: 3.0
  holonomic_robot: false
  # The local planner ends the goal within these of the plan's last pose,
  # which the planners put on the goal itself whenever a pose there is
  # collision-free.
  xy_goal_tolerance: 0.2
  yaw_goal_tolerance: 0.3
  # Upstream defect: meter_scoring is never initialised (noetic); set it.
  meter_scoring: true
  # The three weights of the trajectory score; only their ratios matter.
  # TrajectoryPlannerROS passes its parameters through dynamic_reconfigure,
  # which clamps them to its ranges at start-up: path_distance_bias and
  # goal_distance_bias are capped at 5 there (the 32 and 24 written here
  # before were read as 5 and 5; these are the values in use). With
  # meter_scoring both are per metre (x 0.05 per cell here).
  path_distance_bias: 5.0
  goal_distance_bias: 5.0
  # occdist_scale multiplies the highest cell cost (0-254) under the
  # footprint; with the inflation of costmap_common.yaml, 0.1 keeps the
  # robot clear of walls and convex corners. It also keeps
  # TrajectoryPlannerROS out of 1.0 m doorways, and the lighter weights
  # that let it through wedge it against convex corners instead
  # (docs/DESIGN.md §29): for buildings with doors use DWAPlannerROS
  # (local_planner:=dwa_local_planner/DWAPlannerROS).
  occdist_scale: 0.1
