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
  # goal_distance_bias are capped at 5 there (32 and 24 were silently 5
  # and 5). With meter_scoring both are per metre (x 0.05 per cell here).
  # Following the plan weighs most, heading for the goal less: a goal
  # weight near the path's pulls the robot across convex corners (the
  # Open world's pocket) until it is wedged against them.
  path_distance_bias: 5.0
  goal_distance_bias: 3.0
  # occdist_scale multiplies the highest cell cost (0-254) under the
  # footprint. Between the door jambs of a 1.0 m doorway that cost is near
  # 253 (the inscribed band), so a weight much above ~0.02 turns the robot
  # away in front of every door (0.1 did: docs/DESIGN.md §29); below it the
  # costmap's padding, not this weight, keeps the robot off walls.
  occdist_scale: 0.012
