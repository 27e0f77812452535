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
# move_base ignores a failed global plan while its local planner still finds
# commands: it keeps tracking the last plan. For a goal the planner has
# found unreachable (inside a box) that last plan leads into the box, and
# TrajectoryPlannerROS, stopped at the face, keeps turning on the spot
# without ever failing, so the goal would stay active for ever. A robot
# that has not moved 0.5 m (oscillation_distance) in this long runs the
# recovery behaviours and plans again; when the planner still fails,
# move_base aborts. Driving, passing an NBV pose and turning at a goal all
# move or end well within it.
oscillation_timeout: 20.0
oscillation_distance: 0.5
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
  # collision-free. 0.25 m, inside the planners' goal region (0.3 m): with
  # 0.2 the robot sometimes passed the goal at 0.21-0.23 m and then turned
  # in place for minutes, its arcs too tight to close the last centimetres.
  xy_goal_tolerance: 0.25
  yaw_goal_tolerance: 0.3
  # Upstream defect: meter_scoring is never initialised (noetic); set it.
  meter_scoring: true
  # The three weights of the trajectory score; only their ratios matter.
  # TrajectoryPlannerROS passes its parameters through dynamic_reconfigure,
  # which clamps them to its ranges at start-up: path_distance_bias and
  # goal_distance_bias are capped at 5 there, so set the ratios with
  # values at or below 5. With meter_scoring both are per metre.
  path_distance_bias: 5.0
  goal_distance_bias: 3.0
  # occdist_scale multiplies the highest cell cost (0-254) under the
  # footprint. Between the jambs of a 1.0 m door that cost is ~190-253,
  # so a heavier weight (0.1) turns the robot away from every door; this
  # one lets it through, and the planners' plan_clearance_m keeps it off
  # walls and corners where there is room (docs/DESIGN.md §29, §31).
  occdist_scale: 0.012
