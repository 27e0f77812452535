<launch>
  <!-- scripts/soak.sh: the real move_base on nbv_sim_node (sim_demo.launch,
       no goal of its own, the mapper respawned if it dies); soak.sh runs
       nbv_soak.py beside it. -->
  <arg name="world" default="open"/>
  <arg name="start" default="3,-6,90"/>
  <arg name="planner" default="NBVPlanner"/>
  <arg name="variant" default="paper"/>
  <arg name="noise" default="high"/>
  <arg name="seed" default="1"/>
  <arg name="max_range" default="7.0"/>
  <include file="$(find nbv_planner)/launch/sim_demo.launch">
    <arg name="world" value="$(arg world)"/>
    <arg name="start" value="$(arg start)"/>
    <arg name="planner" value="$(arg planner)"/>
    <arg name="variant" value="$(arg variant)"/>
    <arg name="noise" value="$(arg noise)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="max_range" value="$(arg max_range)"/>
    <arg name="goal" value="none"/>
    <arg name="rviz" value="false"/>
    <arg name="mapper_respawn" value="true"/>
    <!-- An hour of goals: a robot in service is localised; odometry alone
         would drift by metres and the map with it. -->
    <arg name="odometry_drift" value="false"/>
  </include>
</launch>
