# Layers and robot shape shared by move_base's two costmaps (loaded into
# global_costmap/ and local_costmap/). The NBV planner does not read them: it
# plans on the full OctoMap (see use_costmap_obstacles in nbv_planner.yaml).
# The local planner and the recovery behaviours do.

# A Jackal: 0.51 m x 0.43 m; circumscribed radius 0.334 m.
footprint: [[-0.255, -0.215], [-0.255, 0.215], [0.255, 0.215], [0.255, -0.215]]
# 3 cm of padding (half-width 0.245 m): a margin for localisation error and
# the costmap's 5 cm cells. TrajectoryPlannerROS, with the light obstacle
# weight of move_base.yaml, drives the footprint this close to a wall it
# follows.
footprint_padding: 0.03

# The depth camera's cloud marks and clears obstacles between 0.15 m and 1 m
# above the ground (the ground itself and the far "wall of points" at the
# camera's background range never mark).
obstacles:
  observation_sources: cloud
  cloud:
    sensor_frame: ""
    data_type: PointCloud2
    topic: cloud_in
    marking: true
    clearing: true
    min_obstacle_height: 0.15
    max_obstacle_height: 1.0
    obstacle_range: 3.0
    raytrace_range: 3.5

# Inflation beyond the circumscribed radius (0.334 m), so the local planner
# pays for passing close to a wall instead of grazing it.
inflation:
  inflation_radius: 0.6
  cost_scaling_factor: 6.0
