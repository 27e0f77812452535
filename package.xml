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

  <!-- Every dependency is declared here so that `rosdep install` brings it;
       scripts/check_package_deps.py cross-checks this list against what
       CMake finds, the Rust build scripts probe, the sources include and
       import, and the launch and config files start. The one exception is
       Rust itself: Ubuntu 20.04's cargo is too old, so users install it with
       rustup (README), and CMakeLists.txt checks its version. -->
  <buildtool_depend>catkin</buildtool_depend>
  <!-- The Rust core's build: bindgen needs libclang, the OctoMap wrapper
       finds OctoMap through pkg-config. -->
  <build_depend>libclang-dev</build_depend>
  <build_depend>pkg-config</build_depend>

  <depend>roscpp</depend>
  <depend>pluginlib</depend>
  <depend>nav_core</depend>
  <depend>costmap_2d</depend>
  <depend>octomap</depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_geometry_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>std_msgs</depend>
  <depend>rosgraph_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>topic_tools</depend>
  <depend>dynamic_reconfigure</depend>
  <!-- The native Move Base Flex planners (built where MBF is found). -->
  <depend>mbf_costmap_core</depend>
  <depend>mbf_msgs</depend>

  <!-- nbv_send_goal.py, the launch files and the shipped move_base
       configuration (its local planner, its costmap layers). -->
  <exec_depend>rospy</exec_depend>
  <exec_depend>actionlib</exec_depend>
  <exec_depend>actionlib_msgs</exec_depend>
  <exec_depend>move_base_msgs</exec_depend>
  <exec_depend>move_base</exec_depend>
  <exec_depend>base_local_planner</exec_depend>
  <!-- local_planner:=dwa_local_planner/DWAPlannerROS (config/dwa_local_planner.yaml). -->
  <exec_depend>dwa_local_planner</exec_depend>
  <exec_depend>rviz</exec_depend>
  <exec_depend>octomap_server</exec_depend>
  <!-- nbv_mbf.launch: MBF's costmap navigation server. -->
  <exec_depend>mbf_costmap_nav</exec_depend>

  <test_depend>rostest</test_depend>
  <!-- move_base's default global planner, through the doorway beside ours. -->
  <test_depend>navfn</test_depend>
  <test_depend>rosbash</test_depend>
  <test_depend>rosnode</test_depend>
  <test_depend>rosgraph</test_depend>
  <test_depend>boost</test_depend>
  <test_depend>python3-toml</test_depend>
  <!-- The rviz test: a virtual screen and its screenshot. -->
  <test_depend>xvfb</test_depend>
  <test_depend>imagemagick</test_depend>

  <export>
    <nav_core plugin="${prefix}/nbv_planner_plugins.xml"/>
    <mbf_costmap_core plugin="${prefix}/nbv_planner_mbf_plugins.xml"/>
  </export>
</package>
