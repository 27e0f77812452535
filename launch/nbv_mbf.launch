<launch>
  <!-- Move Base Flex with the NBV planner as a native MBF planner, on a
       Jackal with a ZED 2, mapping the point cloud into a full OctoMap
       (nbv_mapper, the paper's range-aware clamping). The counterpart of
       nbv_move_base.launch, with the same arguments and configuration;
       MBF's actions are move_base_flex/get_path, exe_path and move_base,
       and move_base_flex's planner topics (~NBVPlanner/plan, ...) are the
       move_base plugin's. An executive picks the planner and the local
       planner per goal (GetPath.planner, MoveBase.planner/.controller:
       NBVPlanner or ThresholdPlanner; TrajectoryPlannerROS or
       DWAPlannerROS). Wired as nbv_move_base.launch: cmd_vel (twist_mux)
       and odometry/filtered. -->
  <arg name="cloud_topic" default="/zed2/zed_node/point_cloud/cloud_registered"/>
  <arg name="cmd_vel_topic" default="cmd_vel"/>
  <arg name="odom_topic" default="odometry/filtered"/>
  <arg name="map_frame" default="map"/>
  <arg name="odom_frame" default="odom"/>
  <arg name="base_frame" default="base_link"/>
  <arg name="mapper_respawn" default="false"/>
  <!-- 7 m for NBV and B7, 3.5 m for B3.5. -->
  <arg name="max_range" default="7.0"/>
  <!-- NBVPlanner's variant: paper (Sec. IV) or opt (nbv-opt). -->
  <arg name="variant" default="paper"/>
  <!-- Map updates per second (see nbv_move_base.launch). -->
  <arg name="map_rate" default="4.0"/>
  <node pkg="nbv_planner" type="nbv_mapper" name="nbv_mapper" output="screen" respawn="$(arg mapper_respawn)">
    <remap from="cloud_in" to="$(arg cloud_topic)"/>
    <param name="frame_id" value="$(arg map_frame)"/>
    <param name="max_range" value="$(arg max_range)"/>
    <param name="reliable_range" value="3.5"/>
    <param name="resolution" value="0.25"/>
    <param name="rate" value="$(arg map_rate)"/>
  </node>

  <node pkg="mbf_costmap_nav" type="mbf_costmap_nav" name="move_base_flex" output="screen">
    <remap from="cmd_vel" to="$(arg cmd_vel_topic)"/>
    <remap from="odom" to="$(arg odom_topic)"/>
    <rosparam file="$(find nbv_planner)/config/mbf.yaml" command="load"/>
    <param name="global_frame" value="$(arg map_frame)"/>
    <param name="robot_frame" value="$(arg base_frame)"/>
    <!-- The local planners' sections (TrajectoryPlannerROS, DWAPlannerROS). -->
    <rosparam file="$(find nbv_planner)/config/move_base.yaml" command="load"/>
    <rosparam file="$(find nbv_planner)/config/dwa_local_planner.yaml" command="load"/>
    <rosparam file="$(find nbv_planner)/config/nbv_planner.yaml" command="load" ns="NBVPlanner"/>
    <rosparam file="$(find nbv_planner)/config/nbv_planner.yaml" command="load" ns="ThresholdPlanner"/>
    <param name="NBVPlanner/robot_base_frame" value="$(arg base_frame)"/>
    <param name="NBVPlanner/variant" value="$(arg variant)"/>
    <param name="ThresholdPlanner/robot_base_frame" value="$(arg base_frame)"/>
    <rosparam file="$(find nbv_planner)/config/costmap_common.yaml" command="load" ns="global_costmap"/>
    <rosparam file="$(find nbv_planner)/config/costmap_common.yaml" command="load" ns="local_costmap"/>
    <rosparam file="$(find nbv_planner)/config/global_costmap.yaml" command="load"/>
    <rosparam file="$(find nbv_planner)/config/local_costmap.yaml" command="load"/>
    <param name="global_costmap/global_frame" value="$(arg map_frame)"/>
    <param name="global_costmap/robot_base_frame" value="$(arg base_frame)"/>
    <param name="local_costmap/global_frame" value="$(arg odom_frame)"/>
    <param name="local_costmap/robot_base_frame" value="$(arg base_frame)"/>
    <param name="global_costmap/obstacles/cloud/topic" value="$(arg cloud_topic)"/>
    <param name="local_costmap/obstacles/cloud/topic" value="$(arg cloud_topic)"/>
  </node>
</launch>
