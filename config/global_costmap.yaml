# move_base's global costmap: a rolling window round the robot (there is no
# static map: the map is built online into the OctoMap). Only the recovery
# behaviours and, with use_costmap_obstacles, the planner use it.
global_costmap:
  global_frame: map
  robot_base_frame: base_link
  update_frequency: 1.0
  publish_frequency: 0.5
  rolling_window: true
  width: 30.0
  height: 30.0
  resolution: 0.25
  plugins:
    - {name: obstacles, type: "costmap_2d::ObstacleLayer"}
    - {name: inflation, type: "costmap_2d::InflationLayer"}
