# DWAPlannerROS (dwa_local_planner) for a Jackal: a differential drive, so
# no sideways velocity; the same speed limits and goal tolerances as the
# TrajectoryPlannerROS section of move_base.yaml. Loaded by the launch files
# whatever the local planner (local_planner:=dwa_local_planner/DWAPlannerROS
# selects it).
DWAPlannerROS:
  max_vel_trans: 0.8
  min_vel_trans: 0.1
  max_vel_x: 0.8
  # DWA may back up a little (the Jackal can), which it needs to get out of
  # a corner it drove into.
  min_vel_x: -0.2
  max_vel_y: 0.0
  min_vel_y: 0.0
  max_vel_theta: 1.5
  min_vel_theta: 0.4
  acc_lim_x: 1.5
  acc_lim_y: 0.0
  acc_lim_theta: 3.0
  acc_lim_trans: 1.5
  vy_samples: 1
  vx_samples: 8
  vth_samples: 20
  sim_time: 1.7
  # The goal ends within these of the plan's last pose, which the planners
  # put on the goal itself whenever a pose there is collision-free.
  xy_goal_tolerance: 0.2
  yaw_goal_tolerance: 0.3
  # The scoring is per metre (unlike TrajectoryPlannerROS without
  # meter_scoring). DWAPlannerROS's dynamic_reconfigure ranges have no upper
  # end, so these are read as written (TrajectoryPlannerROS's cap both
  # biases at 5). The obstacle cost (0-254 under the footprint) at 0.02:
  # light enough for 1.0 m doorways (docs/DESIGN.md §29).
  path_distance_bias: 32.0
  goal_distance_bias: 24.0
  occdist_scale: 0.02
  forward_point_distance: 0.325
  # Through Stage 2 the robot must follow the plan to the NBV pose: the plan
  # behind the robot is pruned as it goes.
  prune_plan: true
  publish_traj_pc: false
  publish_cost_grid_pc: false
