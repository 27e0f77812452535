#![warn(missing_docs)]
//! # nbv-core
//!
//! The next-best-view (NBV) path planner of Banfi, Woo and Campbell, "Is it
//! Worth to Reason about Uncertainty in Occupancy Grid Maps during Path
//! Planning?", and its traditional single-threshold baseline — pure Rust,
//! deterministic, and free of ROS, OctoMap and the simulator.
//!
//! The modules follow the paper:
//!
//! | paper | module |
//! |---|---|
//! | parameters (Sec. V-C) | [`params`] |
//! | the map M and its cells U/O/F/N (Sec. III) | [`map`], [`cells`] |
//! | footprints c(p) (Sec. III) | [`footprint`] |
//! | the poses A\* may use, for every cell at once (Sec. IV-A) | [`bitgrid`], [`snapshot`] |
//! | A\* (Sec. IV-A) | [`astar`] |
//! | the two path hypotheses and the D_HYP mask (Sec. IV-A) | [`hypotheses`] |
//! | the RRT of motion primitives (Sec. IV-A) | [`rrt`] |
//! | camera-plane test and V(c, p) (Eq. 3) | [`visibility`] |
//! | the objective J, J_H, J_d (Eqs. 1–5) | [`objective`] |
//! | relinking (Sec. IV-A) | [`relink`] |
//! | Stage 1, Stage 2, Stage 3 (Sec. IV-A–C) | [`stage1`], [`stage2`], [`stage3`] |
//! | the state machine move_base drives | [`planner`] |
//! | nbv-opt: what a view is worth, shortcut segments (not in the paper) | [`worth`] |
//! | the traditional planner (Sec. V-C) | [`baseline`] |
//! | clearance where the map has room (not in the paper) | [`clearance`] |
//! | uncertain cells no look resolves (not in the paper) | [`unresolved`] |
//! | the time budget of a call (move_base holds its costmap lock) | [`budget`] |
//!
//! ```
//! use nbv_core::{DenseGrid, GlobalPlanner, Goal, NbvPlanner, Params, PlanRequest, Pose2};
//! let map = DenseGrid::from_ascii("
//!     ..........
//!     S........G
//!     ..........", 0.25).unwrap();
//! let (sx, sy) = map.marks[&'S'];
//! let (gx, gy) = map.marks[&'G'];
//! let mut planner = NbvPlanner::new(Params::default()).unwrap();
//! let req = PlanRequest { start: Pose2::new(sx, sy, 0.0), goal: Goal { x: gx, y: gy, yaw: None }, map_stamp: 0, tolerance_m: 0.0 };
//! let planned = planner.plan(&map.grid, &req).unwrap();
//! assert_eq!(planned.stage, nbv_core::Stage::Replanning); // a known-free map needs no NBV
//! ```

pub mod astar;
pub mod baseline;
pub mod bitgrid;
pub mod budget;
pub mod cells;
pub mod clearance;
pub mod footprint;
pub mod geometry;
pub mod hypotheses;
pub mod map;
pub mod objective;
pub mod params;
pub mod planner;
pub mod relink;
pub mod report;
pub mod rrt;
#[cfg(feature = "scenes")]
pub mod scenes;
pub mod snapshot;
pub mod stage1;
pub mod stage2;
pub mod stage3;
pub mod unresolved;
pub mod visibility;
pub mod worth;

pub use baseline::ThresholdPlanner;
pub use budget::CancelToken;
pub use cells::{CellClass, ClassGrid, Thresholds};
pub use geometry::Pose2;
pub use map::{DenseGrid, GridGeometry, OccupancyMap};
pub use params::{ParamError, ParamSet, ParamValue, Params, Variant};
pub use planner::{GlobalPlanner, Goal, MapView, NbvPlanner, PlanError, PlanRequest, Planned};
pub use report::{Outcome, Report, Stage, Trigger};
