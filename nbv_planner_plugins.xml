<library path="lib/libnbv_planner_plugins">
  <class name="nbv_planner/NBVPlanner" type="nbv_planner::NBVPlanner" base_class_type="nav_core::BaseGlobalPlanner">
    <description>
      The next-best-view planner of Banfi, Woo and Campbell: plans two path hypotheses through the uncertain
      occupancy of a full OctoMap, looks from a next-best-view pose, then commits.
    </description>
  </class>
  <class name="nbv_planner/ThresholdPlanner" type="nbv_planner::ThresholdPlanner" base_class_type="nav_core::BaseGlobalPlanner">
    <description>
      The paper's baseline: one occupancy threshold (0.3), unknown space free, A* replanning every call.
    </description>
  </class>
</library>
