<launch>
  <!-- The whole move_base stack on the project's simulator, without Gazebo:
       nbv_sim_node plays a Jackal with a noisy depth camera in a world,
       nbv_mapper builds the full OctoMap, move_base plans with the chosen
       planner and tracks the plan with TrajectoryPlannerROS, and a goal is
       sent once everything is up. Example:
         roslaunch nbv_planner sim_demo.launch world:=open start:=3,-6,90 planner:=NBVPlanner -->
  <arg name="world" default="open"/>
  <arg name="start" default="3,-6,90"/>
  <!-- "x,y,yaw_deg" in the map frame; "world" sends the world's goal, "none" sends nothing. -->
  <arg name="goal" default="world"/>
  <arg name="noise" default="low"/>
  <!-- The seed draws the run as an episode of the same seed (nbv episode) draws it: the noise and
       the run-to-run variation (world offset against the map grid,
       odometry drift, actuation and stereo noise); deterministic:=true turns
       the variation off, as the episodes' deterministic switch does. odometry_drift:=false
       keeps the odometry exact, as a localised robot's map pose is (runs
       of many goals; the episodes have no localisation). -->
  <arg name="seed" default="1"/>
  <arg name="deterministic" default="false"/>
  <arg name="odometry_drift" default="true"/>
  <!-- NBVPlanner or ThresholdPlanner, or any global planner as pkg/Class
       (e.g. navfn/NavfnROS, move_base's default, to compare). -->
  <arg name="planner" default="NBVPlanner"/>
  <!-- base_local_planner/TrajectoryPlannerROS or dwa_local_planner/DWAPlannerROS. -->
  <arg name="local_planner" default="base_local_planner/TrajectoryPlannerROS"/>
  <!-- 7 m for NBV and B7, 3.5 m for B3.5. -->
  <arg name="max_range" default="7.0"/>
  <!-- NBVPlanner's variant: paper (Sec. IV) or opt (nbv-opt). -->
  <arg name="variant" default="paper"/>
  <!-- move_base, or mbf (Move Base Flex with the native MBF planners:
       launch/nbv_mbf.launch; the goal goes to its move_base action). -->
  <arg name="navigation" default="move_base"/>
  <arg name="rviz" default="true"/>
  <arg name="mapper_respawn" default="false"/>
  <!-- true: the simulator publishes /clock (its own time) and every node
       runs on it, as under Gazebo; the fault suite makes it jump back. -->
  <arg name="sim_time" default="false"/>
  <param name="/use_sim_time" value="$(arg sim_time)"/>

  <node pkg="nbv_planner" type="nbv_sim_node" name="nbv_sim" output="screen" required="true">
    <param name="world" value="$(arg world)"/>
    <param name="start" value="$(arg start)"/>
    <param name="noise" value="$(arg noise)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="deterministic" value="$(arg deterministic)"/>
    <param name="odometry_drift" value="$(arg odometry_drift)"/>
    <param name="clock" value="$(arg sim_time)"/>
  </node>

  <include if="$(eval navigation == 'move_base')" file="$(find nbv_planner)/launch/nbv_move_base.launch">
    <arg name="planner" value="$(eval planner if '/' in planner else 'nbv_planner/' + planner)"/>
    <arg name="local_planner" value="$(arg local_planner)"/>
    <arg name="cloud_topic" value="/cloud"/>
    <arg name="cmd_vel_topic" value="/cmd_vel"/>
    <arg name="odom_topic" value="/odom"/>
    <arg name="max_range" value="$(arg max_range)"/>
    <arg name="variant" value="$(arg variant)"/>
    <arg name="mapper_respawn" value="$(arg mapper_respawn)"/>
  </include>

  <include if="$(eval navigation == 'mbf')" file="$(find nbv_planner)/launch/nbv_mbf.launch">
    <arg name="cloud_topic" value="/cloud"/>
    <arg name="cmd_vel_topic" value="/cmd_vel"/>
    <arg name="odom_topic" value="/odom"/>
    <arg name="max_range" value="$(arg max_range)"/>
    <arg name="variant" value="$(arg variant)"/>
    <arg name="mapper_respawn" value="$(arg mapper_respawn)"/>
  </include>

  <node unless="$(eval goal == 'none')" pkg="nbv_planner" type="nbv_send_goal.py" name="nbv_send_goal" output="screen">
    <param name="goal" value="$(arg goal)"/>
    <param name="world" value="$(arg world)"/>
    <param if="$(eval navigation == 'mbf')" name="action" value="/move_base_flex/move_base"/>
    <!-- MBF names its plugins: NBVPlanner, ThresholdPlanner; TrajectoryPlannerROS, DWAPlannerROS. -->
    <param if="$(eval navigation == 'mbf')" name="planner" value="$(eval planner.split('/')[-1])"/>
    <param if="$(eval navigation == 'mbf')" name="controller" value="$(eval local_planner.split('/')[-1])"/>
  </node>

  <include if="$(arg rviz)" file="$(find nbv_planner)/launch/rviz.launch"/>
</launch>
