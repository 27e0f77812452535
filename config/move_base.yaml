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
  # Doorways: with the defaults (1 s, 3 speeds) the robot turns away in
  # front of a 1.0 m opening and stops; looking 1.7 s ahead (DWAPlannerROS's
  # default) over 8 speeds it drives through (docs/DESIGN.md §29).
  sim_time: 1.7
  vx_samples: 8
  vtheta_samples: 20
  # The local planner ends the goal within these of the plan's last pose,
  # which the planners put on the goal itself whenever a pose there is
  # collision-free.
  xy_goal_tolerance: 0.2
  yaw_goal_tolerance: 0.3
  # Upstream defect: meter_scoring is never initialised (noetic); set it.
  meter_scoring: true
  # With meter_scoring the biases are per metre of the 0.05 m local costmap.
  path_distance_bias: 32.0
  goal_distance_bias: 24.0
  # occdist_scale multiplies the highest cell cost (0-254) under the
  # footprint. In a 1.0 m opening the footprint's sides pass 0.28 m from the
  # jambs, where the inflation of costmap_common.yaml costs ~190: at 0.1 that
  # outweighs 0.6 m of path distance and the robot will not enter; at 0.02
  # it still prefers the middle of a passage.
  occdist_scale: 0.02
