# move_base's local costmap, for the local planner. Its size is also the
# local planner's look-ahead: TrajectoryPlannerROS aims at the last pose of
# the global plan's first stretch inside the window (half its width from the
# robot), and cuts across whatever the plan does within it. At 3 m the robot
# follows the plan's bends — in Stage 2 it must pass through the NBV pose —
# instead of cutting across them.
local_costmap:
  global_frame: odom
  robot_base_frame: base_link
  update_frequency: 5.0
  publish_frequency: 2.0
  rolling_window: true
  width: 3.0
  height: 3.0
  resolution: 0.05
  plugins:
    - {name: obstacles, type: "costmap_2d::ObstacleLayer"}
    - {name: inflation, type: "costmap_2d::InflationLayer"}
