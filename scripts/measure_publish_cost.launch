<launch>
  <!-- scripts/measure-publish-cost.sh: the real move_base with the planner
       plugin, no mapper and no robot, and the script that publishes the
       robot's pose (static transforms) and a saved OctoMap and times
       makePlan calls. -->
  <arg name="map"/>
  <arg name="planner" default="NBVPlanner"/>
  <arg name="calls" default="20"/>
  <include file="$(find nbv_planner)/launch/nbv_move_base.launch">
    <arg name="planner" value="nbv_planner/$(arg planner)"/>
    <arg name="mapper" value="none"/>
    <arg name="cloud_topic" value="/cloud"/>
    <arg name="odom_topic" value="/odom"/>
  </include>
  <node pkg="nbv_planner" type="measure_publish_cost.py" name="measure_publish_cost" output="screen" required="true"
        args="$(arg map) --planner $(arg planner) --calls $(arg calls)"/>
</launch>
