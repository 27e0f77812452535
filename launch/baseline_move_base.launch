<launch>
  <!-- The paper's baseline in the same stack: B7 by default, B3.5 with max_range:=3.5. -->
  <arg name="max_range" default="7.0"/>
  <arg name="cloud_topic" default="/zed2/zed_node/point_cloud/cloud_registered"/>
  <include file="$(find nbv_planner)/launch/nbv_move_base.launch">
    <arg name="planner" value="nbv_planner/ThresholdPlanner"/>
    <arg name="max_range" value="$(arg max_range)"/>
    <arg name="cloud_topic" value="$(arg cloud_topic)"/>
  </include>
</launch>
