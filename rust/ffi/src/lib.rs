//! The C ABI of the planner, for the C++ `move_base` plugin.
//!
//! Thin by design: each function checks its arguments, converts, calls the
//! core or the OctoMap bridge inside `catch_unwind`, and returns a status.
//! No planning logic lives here.
//!
//! # Threads
//!
//! A handle may be used from several threads at once: map callbacks arrive
//! on ROS spinner threads while move_base calls `makePlan` on its planner
//! thread. [`nbv_planner_set_map`] parses and validates the new map without
//! holding any lock and then swaps it in under the map lock;
//! [`nbv_planner_plan`] holds the map lock only while it takes a shared
//! reference to the map, extracts the planning grid from it, then plans
//! under the planner lock. The read-back functions
//! take the planner lock and return what the last [`nbv_planner_plan`]
//! produced. The string of [`nbv_planner_reason`] stays valid until the next
//! plan call on the handle. [`nbv_last_error`] is per thread: read it on the
//! thread whose call failed. [`nbv_planner_free`] must not race with any
//! other call on the same handle.
//!
//! # Layout
//!
//! One module per handle — [`planner`] (the planner and its map),
//! [`mapper`] (the range-aware OctoMap of `nbv_mapper`) — beside
//! [`params`] (the parameter list) and `abi` (the error channel, the panic
//! barrier and the handle boilerplate, shared with the simulator's C ABI).

use nbv_core::cells::CellClass;
use nbv_core::params::FieldKind;
use nbv_core::OccupancyMap;
use nbv_core::{CancelToken, ParamError, ParamSet, ParamValue};
use nbv_core::{
    GlobalPlanner, Goal, MapView, NbvPlanner, Outcome, Params, PlanError, PlanRequest, Pose2,
    Report, ThresholdPlanner, Trigger,
};
use nbv_octomap::{FullMap, GridExtraction, OcTree, OctomapError, GRID_SETTINGS};
use std::cell::RefCell;
use std::ffi::{c_char, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{Arc, Mutex};

mod abi;
mod mapper;
mod params;
mod planner;

use abi::slice_arg;
pub use abi::{fail, free_handle, guarded, handle_mut, handle_ref, lock, nbv_last_error, opt_str};
pub use mapper::*;
pub use params::*;
pub use planner::*;

/// Status of a call.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NbvStatus {
    Ok = 0,
    /// A null pointer, a NaN, a wrong size; see nbv_last_error().
    InvalidArgument = 1,
    /// The map data is truncated, corrupt, or of an unsupported tree type.
    InvalidMap = 2,
    /// A binary map where a full one (octomap_full) is needed.
    BinaryMap = 3,
    /// No map has been set yet.
    NoMap = 4,
    /// No collision-free pose in the goal region.
    GoalBlocked = 5,
    /// No path to the goal even with unknown and uncertain space free.
    Unreachable = 6,
    /// A bug: a panic was caught. The handle stays usable.
    Internal = 7,
    /// The time budget (time_budget_ms) ran out before a step without which
    /// there is no plan; nbv_last_error() names the step.
    TimeBudget = 8,
    /// The start or the goal lies outside the map the planner can plan on
    /// (start and goal farther apart than the planning window allows).
    OffMap = 9,
    /// nbv_planner_cancel() stopped the call; the planner's state is as it
    /// was before the call.
    Cancelled = 10,
}

impl NbvStatus {
    /// The status's name: logs, the plugin's outcome topic, tests.
    pub fn name(self) -> &'static CStr {
        match self {
            NbvStatus::Ok => c"ok",
            NbvStatus::InvalidArgument => c"invalid_argument",
            NbvStatus::InvalidMap => c"invalid_map",
            NbvStatus::BinaryMap => c"binary_map",
            NbvStatus::NoMap => c"no_map",
            NbvStatus::GoalBlocked => c"goal_blocked",
            NbvStatus::Unreachable => c"unreachable",
            NbvStatus::Internal => c"internal",
            NbvStatus::TimeBudget => c"time_budget",
            NbvStatus::OffMap => c"off_map",
            NbvStatus::Cancelled => c"cancelled",
        }
    }
}

/// The name of a status ("ok", "goal_blocked", ...), a static string.
#[no_mangle]
pub extern "C" fn nbv_status_name(status: NbvStatus) -> *const c_char {
    status.name().as_ptr()
}

/// Which planner a handle runs.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NbvPlannerKind {
    /// The paper's next-best-view planner.
    Nbv = 0,
    /// The paper's baseline: one occupancy threshold, unknown space free.
    Threshold = 1,
}

/// The class of a grid cell, as nbv_planner_class_grid() writes it (one
/// byte each).
#[repr(u8)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NbvCellClass {
    Unknown = 0,
    Obstacle = 1,
    Free = 2,
    Uncertain = 3,
}

/// A planar pose in the map frame: metres and radians.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct NbvPose {
    pub x: f64,
    pub y: f64,
    pub yaw: f64,
}

/// A scored candidate NBV pose.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct NbvCandidate {
    pub pose: NbvPose,
    pub j: f64,
    pub j_h: f64,
    pub j_d: f64,
}

/// A segment of an RRT.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct NbvEdge {
    pub x0: f64,
    pub y0: f64,
    pub x1: f64,
    pub y1: f64,
}

impl From<CellClass> for NbvCellClass {
    fn from(c: CellClass) -> Self {
        match c {
            CellClass::Unknown => NbvCellClass::Unknown,
            CellClass::Obstacle => NbvCellClass::Obstacle,
            CellClass::Free => NbvCellClass::Free,
            CellClass::Uncertain => NbvCellClass::Uncertain,
        }
    }
}

/// Where the planning grid lies: the lower-left corner of its first cell
/// (map frame, m), the cell side (m) and its size in cells.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct NbvGridInfo {
    pub origin_x: f64,
    pub origin_y: f64,
    pub resolution: f64,
    pub width: usize,
    pub height: usize,
}

/// A point in the map frame.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct NbvPoint {
    pub x: f64,
    pub y: f64,
}

#[cfg(test)]
mod tests;
