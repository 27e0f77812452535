<launch>
  <!-- rviz with every topic the planner publishes (config/nbv.rviz). -->
  <arg name="config" default="$(find nbv_planner)/config/nbv.rviz"/>
  <node pkg="rviz" type="rviz" name="rviz" args="-d $(arg config)"/>
</launch>
