<launch>
  <!-- move_base with the NBV planner on a Jackal with a ZED 2, mapping its
       point cloud into a full OctoMap with the paper's range-aware clamping
       (nbv_mapper) or with octomap_server (mapper:=octomap_server).
       Wired as jackal_navigation wires move_base: velocity commands go to
       cmd_vel, one of twist_mux's inputs (so teleop still overrides
       navigation and the e-stop lock applies), and the local planner reads
       the EKF's odometry/filtered. Other robots: cmd_vel_topic:=...,
       odom_topic:=.... -->
  <arg name="planner" default="nbv_planner/NBVPlanner"/>
  <!-- base_local_planner/TrajectoryPlannerROS or dwa_local_planner/DWAPlannerROS
       (both configured: config/move_base.yaml, config/dwa_local_planner.yaml). -->
  <arg name="local_planner" default="base_local_planner/TrajectoryPlannerROS"/>
  <arg name="cloud_topic" default="/zed2/zed_node/point_cloud/cloud_registered"/>
  <arg name="cmd_vel_topic" default="cmd_vel"/>
  <arg name="odom_topic" default="odometry/filtered"/>
  <arg name="map_frame" default="map"/>
  <arg name="odom_frame" default="odom"/>
  <arg name="base_frame" default="base_link"/>
  <arg name="mapper" default="nbv"/>
  <!-- Restart the mapping node when it dies (the planner resumes on its new map). -->
  <arg name="mapper_respawn" default="false"/>
  <!-- 7 m for NBV and B7, 3.5 m for B3.5. -->
  <arg name="max_range" default="7.0"/>
  <!-- NBVPlanner's variant: paper (Sec. IV) or opt (nbv-opt). -->
  <arg name="variant" default="paper"/>
  <!-- Map updates per second (nbv_mapper). The paper integrates at 2 Hz;
       under move_base the robot passes the NBV pose without stopping, and
       Stage 2 needs a map update taken inside the NBV tolerances (0.35 m):
       at 0.8 m/s, 4 Hz puts one every 0.2 m. 0 integrates every cloud, as
       octomap_server does. -->
  <arg name="map_rate" default="4.0"/>

  <node if="$(eval mapper == 'nbv')" pkg="nbv_planner" type="nbv_mapper" name="nbv_mapper" output="screen" respawn="$(arg mapper_respawn)">
    <remap from="cloud_in" to="$(arg cloud_topic)"/>
    <param name="frame_id" value="$(arg map_frame)"/>
    <param name="max_range" value="$(arg max_range)"/>
    <param name="reliable_range" value="3.5"/>
    <param name="resolution" value="0.25"/>
    <param name="rate" value="$(arg map_rate)"/>
  </node>
  <node if="$(eval mapper == 'octomap_server')" pkg="octomap_server" type="octomap_server_node" name="octomap_server" output="screen">
    <remap from="cloud_in" to="$(arg cloud_topic)"/>
    <param name="frame_id" value="$(arg map_frame)"/>
    <param name="resolution" value="0.25"/>
    <param name="sensor_model/max_range" value="$(arg max_range)"/>
    <param name="sensor_model/hit" value="0.7"/>
    <param name="sensor_model/miss" value="0.2"/>
    <param name="sensor_model/max" value="0.85"/>
  </node>

  <node pkg="move_base" type="move_base" name="move_base" output="screen">
    <remap from="cmd_vel" to="$(arg cmd_vel_topic)"/>
    <remap from="odom" to="$(arg odom_topic)"/>
    <rosparam file="$(find nbv_planner)/config/move_base.yaml" command="load"/>
    <param name="base_global_planner" value="$(arg planner)"/>
    <rosparam file="$(find nbv_planner)/config/dwa_local_planner.yaml" command="load"/>
    <param name="base_local_planner" value="$(arg local_planner)"/>
    <!-- Both planners' namespaces, so that switching base_global_planner at
         run time (dynamic reconfigure) keeps the configured parameters. -->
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
