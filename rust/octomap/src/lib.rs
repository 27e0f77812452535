//! # nbv-octomap
//!
//! The map the paper's planner reads — a probabilistic OctoMap — through
//! the real OctoMap library (`liboctomap-dev`):
//!
//! * [`tree`]: a safe owner of an `OcTree` (create, sensor model, query,
//!   ray casts, leaves, scan updates, serialisation);
//! * [`io`]: `.ot` files and `octomap_msgs/Octomap` data, validated before
//!   OctoMap parses them;
//! * [`full_map`]: a full map kept as its node stream, from which the
//!   planning grid is read without building OctoMap's tree;
//! * [`grid`]: the 2-D planning grid the core plans on (docs/DESIGN.md §1),
//!   implementing `nbv_core::OccupancyMap`;
//! * `scan` (internal): OctoMap's scan update — the voxels a cloud frees
//!   and occupies — computed on the Rust side with OctoMap's own traversal;
//! * [`mapping`]: cloud insertion with the paper's range-aware clamping
//!   (Sec. V-B), shared by the simulator and the ROS mapping node.

pub mod error;
pub mod full_map;
pub mod grid;
pub mod io;
pub mod mapping;
mod scan;
pub mod tree;

pub use error::{OctomapError, Result};
pub use full_map::FullMap;
pub use grid::{GridExtraction, GridSetting, PlanningGrid, GRID_SETTINGS};
pub use mapping::{InsertStats, RangeAwareMapper};
pub use tree::{Key, Leaf, OcTree, SensorModel};
