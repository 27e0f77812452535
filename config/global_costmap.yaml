global_costmap:
  global_frame: map
  robot_base_frame: base_link
  update_frequency: 1.0
  publish_frequency: 0.5
  rolling_window: true
  width: 30.0
  height: 30.0
  resolution: 0.25
