<?xml version="1.0"?>
<package format="2">
  <name>nbv_planner</name>
  <version>0.1.0</version>
  <description>
    A move_base global planner that reasons about the uncertain occupancy of an
    OctoMap: the next-best-view planner of Banfi, Woo and Campbell ("Is it Worth
    to Reason about Uncertainty in Occupancy Grid Maps during Path Planning?"),
    with its traditional threshold baseline. The planning core is Rust.
  </description>
  <maintainer email="maintainers@nbv-planner.invalid">nbv_planner maintainers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>roscpp</depend>
  <depend>pluginlib</depend>
  <depend>nav_core</depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_geometry_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>std_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>topic_tools</depend>
  <depend>dynamic_reconfigure</depend>
  <!-- nbv_send_goal.py and the sim demo. -->
  <exec_depend>actionlib</exec_depend>
  <exec_depend>move_base_msgs</exec_depend>
  <exec_depend>move_base</exec_depend>
  <exec_depend>base_local_planner</exec_depend>
  <test_depend>rostest</test_depend>
  <test_depend>rviz</test_depend>

  <export>
    <nav_core plugin="${prefix}/nbv_planner_plugins.xml"/>
  </export>
</package>
