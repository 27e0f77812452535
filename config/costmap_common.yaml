# The costmaps move_base needs for its local planner and recoveries. The
# NBV planner does not read them: it plans on the full OctoMap.
footprint: [[-0.255, -0.215], [-0.255, 0.215], [0.255, 0.215], [0.255, -0.215]]
obstacle_range: 3.0
raytrace_range: 3.5
inflation_radius: 0.3
observation_sources: cloud
cloud: {sensor_frame: "", data_type: PointCloud2, topic: cloud_in, marking: true, clearing: true, min_obstacle_height: 0.15, max_obstacle_height: 1.0}
