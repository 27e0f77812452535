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
  # The obstacles in voxels (docs/DESIGN.md §37): the flat ObstacleLayer
  # clears, in 2-D, every cell a ray crosses, and a depth camera's rays to
  # a face seen at a grazing angle run inside the face's own cells, so the
  # face beside the robot is erased just as it turns there. The VoxelLayer
  # clears in 3-D and keeps a cell lethal while any voxel of its column is
  # marked (mark_threshold 0): 16 voxels of 6.25 cm, the ground to 1 m.
  plugins:
    - {name: obstacles, type: "costmap_2d::VoxelLayer"}
    - {name: inflation, type: "costmap_2d::InflationLayer"}
  obstacles:
    origin_z: 0.0
    z_resolution: 0.0625
    z_voxels: 16
    max_obstacle_height: 1.0
    mark_threshold: 0
    unknown_threshold: 16
