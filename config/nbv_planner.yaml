# Parameters of nbv_planner/NBVPlanner and nbv_planner/ThresholdPlanner, as
# move_base reads them: load this file in the planner's namespace
# (~/NBVPlanner/ or ~/ThresholdPlanner/). Names are those of the Rust core
# (`nbv params` prints them all); every value here is the paper's. Invalid
# values are reported by name with ROS_ERROR and replaced by the default.

# Cell classes (Sec. III): p <= p_l is free, p >= p_h an obstacle, between uncertain.
p_l: 0.18
p_h: 0.75
# Uncertain cells one footprint may hold and still be collision-free.
c_n: 2
# Manhattan radius (cells) masked around hypothesis 1's unknown/uncertain cells.
d_hyp: 4
# Path hypotheses planned at most (the paper: 2); each further one is planned
# with the cells round the unknown/uncertain cells of all before it masked.
num_hypotheses: 2
# Radius (m) round start and goal that the mask spares (footprint + two cells).
mask_protect_radius_m: 0.84
# Candidate NBV poses, and the radius (m) of their RRT around the robot.
num_candidates: 200
r_rrt_m: 4.0
# Attempts to add one RRT node, per requested node, before growth stops.
rrt_tries_per_node: 20
# Best candidates tried for relinking to both hypotheses.
n_rel: 7
# Node budget of each relinking RRT, and how close (m) one of its nodes must
# come to a hypothesis pose to reach it.
relink_max_nodes: 300
relink_tolerance_m: 0.5
# NBV objective J = alpha·J_H/eta_H + (1 - alpha)·J_d/eta_d, rank weight 1/k^beta,
# visibility floor gamma for the distance term.
alpha: 0.5
beta: 2.0
gamma: 0.05
# Robot: circumscribed radius of the footprint (Jackal: 0.34 m).
footprint_radius_m: 0.34
# Goal region radius (m).
goal_tolerance_m: 0.3
# Stage 2: the plan runs through the NBV pose to the goal; the first map
# update taken with the robot within these tolerances of the NBV pose is
# the view Stage 2 decides on.
nbv_position_tolerance_m: 0.35
# In move_base the robot passes the NBV pose on a curve, and its heading
# lags the plan's by up to about 35 degrees there (measured with
# TrajectoryPlannerROS); 45 degrees still keeps the NBV's central view well
# inside the camera's 107-degree field. (The core's default is 30.)
nbv_yaw_tolerance_deg: 45.0
nbv_max_calls: 30
# Which NBV planner: paper (Sec. IV as published) or opt (nbv-opt, not in
# the paper: shortcut segments, and a look only where its expected saving
# exceeds its detour). Read by NBVPlanner only.
variant: paper
# nbv-opt: the range (m) within which one look settles a cell, the
# sensor's reliable range (beyond it far hits stay uncertain).
opt_resolve_range_m: 3.5
# Looks from within that range, with the cell in view, after which a cell
# still uncertain holds a surface (it straddles a face) and no plan pose
# stands on it: a goal inside a box ends unreachable.
unresolved_looks: 12
# The baseline's single occupancy threshold.
baseline_threshold: 0.3
seed: 1
# Room (m) the plan keeps between the footprint and walls where there is
# that room; through narrower passages it runs down the middle (the core's
# default, 0, is the paper's shortest paths, which graze every corner).
# TrajectoryPlannerROS weighs the cost under the robot the same at a
# grazed corner and at a door jamb; with this room the two differ.
plan_clearance_m: 0.25
# The camera the NBV objective assumes (a ZED 2 on a Jackal).
camera:
  hfov_deg: 107.0
  width_px: 672
  height_px: 376
  height_m: 0.4
  range_m: 7.0
# The motion primitives of both RRTs: forward arcs of one length and turning
# radius, and turns in place (0 disables them).
primitives:
  length_m: 0.5
  turn_radius_m: 1.0
  turn_in_place_deg: 45.0
# Only RRT nodes reached by a forward arc are candidate NBV poses: move_base's
# local planners follow a plan's positions and cannot turn on the spot in
# the middle of it, so an NBV pose reached by a turn in place would be passed
# facing the wrong way. (Not in the paper; the core's default is off.)
nbv_reached_driving: true

# Plugin-only parameters.
# Count the lethal cells of the costmap move_base hands the planner as
# obstacle cells too (e.g. a laser's obstacles). Off, as in the paper: the
# planner plans on the OctoMap alone.
use_costmap_obstacles: false
# Full OctoMap topic (octomap_server's or nbv_mapper's octomap_full).
map_topic: octomap_full
# The robot's frame: its pose at each map's time is the map's viewpoint.
robot_base_frame: base_link
# How the 2-D planning grid is read off the 3-D map: ground height and the
# obstacle band above it (m), and the margin of the planning window around
# robot and goal (m).
ground_z_m: 0.0
band_min_z_m: 0.2
band_max_z_m: 0.8
window_margin_m: 6.0
# The window's largest side (m): a goal farther than this from the robot is
# refused with an error saying to raise it.
max_window_m: 60.0
# makePlan runs while move_base holds the costmap lock: the whole call ends
# within this budget (ms). The RRT stops at half of it, the objective at
# three quarters, relinking at the end, and the reason (logged with
# ROS_WARN) says what was cut short; without footprint counts or a first
# hypothesis in time the call fails with a time-budget error. 0 disables
# it (results then repeat exactly under a seed).
time_budget_ms: 100.0
