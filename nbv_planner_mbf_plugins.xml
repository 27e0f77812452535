<library path="lib/libnbv_planner_mbf_plugins">
  <class name="nbv_planner/NBVPlanner" type="nbv_planner::mbf::NBVPlanner" base_class_type="mbf_costmap_core::CostmapPlanner">
    <description>
      The next-best-view planner as a native Move Base Flex planner: the same core, parameters and rviz topics as the
      move_base plugin, with MBF's outcome codes, the goal tolerance and cancel().
    </description>
  </class>
  <class name="nbv_planner/ThresholdPlanner" type="nbv_planner::mbf::ThresholdPlanner" base_class_type="mbf_costmap_core::CostmapPlanner">
    <description>
      The single-threshold baseline as a native Move Base Flex planner.
    </description>
  </class>
</library>
