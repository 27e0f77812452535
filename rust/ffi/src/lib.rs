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
//! [`nbv_planner_plan`] holds the map lock only while it extracts the
//! planning grid, then plans under the planner lock. The read-back functions
//! take the planner lock and return what the last [`nbv_planner_plan`]
//! produced. The string of [`nbv_planner_reason`] stays valid until the next
//! plan call on the handle. [`nbv_last_error`] is per thread: read it on the
//! thread whose call failed. [`nbv_planner_free`] must not race with any
//! other call on the same handle.

use nbv_core::cells::CellClass;
use nbv_core::params::FieldKind;
use nbv_core::OccupancyMap;
use nbv_core::{
    GlobalPlanner, Goal, MapView, NbvPlanner, Params, PlanError, PlanRequest, Pose2, Report,
    ThresholdPlanner,
};
use nbv_octomap::grid::extract;
use nbv_octomap::{GridExtraction, OcTree, OctomapError};
use std::cell::RefCell;
use std::ffi::{c_char, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Mutex;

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
    /// No path to the goal even with unknown space free.
    Unreachable = 6,
    /// A bug: a panic was caught. The handle stays usable.
    Internal = 7,
    /// The time budget (time_budget_ms) ran out before a step without which
    /// there is no plan; nbv_last_error() names the step.
    TimeBudget = 8,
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

/// The class of a grid cell, for nbv_planner_cells().
#[repr(C)]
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

/// A point in the map frame.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct NbvPoint {
    pub x: f64,
    pub y: f64,
}

struct MapState {
    tree: OcTree,
    stamp: u64,
}

struct Inner {
    planner: Box<dyn GlobalPlanner>,
    extraction: GridExtraction,
    /// Points (map frame) whose planning-grid cells count as obstacles on
    /// top of the OctoMap: a costmap's lethal cells, when the plugin is
    /// asked to honour them.
    extra_obstacles: Vec<(f64, f64)>,
    plan: Vec<Pose2>,
    report: Option<Report>,
    reason: CString,
    /// Whether the last plan call's time budget bit (see nbv_planner_budget_hit()).
    budget_hit: bool,
}

/// An opaque planner handle.
pub struct NbvPlannerHandle {
    map: Mutex<Option<MapState>>,
    /// Viewpoints of the maps set since the last plan call, oldest first.
    views: Mutex<Vec<MapView>>,
    inner: Mutex<Inner>,
}

/// Viewpoints kept between two plan calls: at 1 Hz planning and a map rate
/// of a few Hz a handful arrive; a caller that stops planning must not make
/// the list grow without bound.
const MAX_PENDING_VIEWS: usize = 64;

thread_local! {
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

fn set_error(msg: impl Into<String>) {
    let s = msg.into().replace('\0', " ");
    LAST_ERROR.with(|e| *e.borrow_mut() = CString::new(s).unwrap_or_default());
}

/// Runs `f` behind a panic barrier; a panic becomes `Internal`. Public for
/// the simulator's C ABI (`nbv-sim-ffi`), which shares this error channel.
#[doc(hidden)]
pub fn guarded(f: impl FnOnce() -> NbvStatus) -> NbvStatus {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(s) => s,
        Err(p) => {
            let what = p
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            set_error(format!("internal error (caught panic): {what}"));
            NbvStatus::Internal
        }
    }
}

/// Records `msg` for nbv_last_error() and returns `status`.
#[doc(hidden)]
pub fn fail(status: NbvStatus, msg: impl Into<String>) -> NbvStatus {
    set_error(msg);
    status
}

/// # Safety
/// `s` must be null or a NUL-terminated string.
#[doc(hidden)]
pub unsafe fn opt_str<'a>(s: *const c_char) -> Result<Option<&'a str>, NbvStatus> {
    if s.is_null() {
        return Ok(None);
    }
    // SAFETY: the caller passes a NUL-terminated string.
    unsafe { CStr::from_ptr(s) }
        .to_str()
        .map(Some)
        .map_err(|_| fail(NbvStatus::InvalidArgument, "string is not UTF-8"))
}

/// The `n` items at `ptr` as a slice; NULL is allowed only with `n` 0.
///
/// # Safety
/// `ptr` must be NULL or point to `n` readable, initialised items that
/// outlive the returned slice.
unsafe fn slice_arg<'a, T>(ptr: *const T, n: usize, what: &str) -> Result<&'a [T], NbvStatus> {
    if n == 0 {
        Ok(&[])
    } else if ptr.is_null() {
        Err(fail(
            NbvStatus::InvalidArgument,
            format!("null {what} with a non-zero length"),
        ))
    } else {
        // SAFETY: forwarded from the caller.
        Ok(unsafe { std::slice::from_raw_parts(ptr, n) })
    }
}

#[doc(hidden)]
pub fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    // A panic inside a guarded call may poison the lock; the state it
    // protects is replaced wholesale by every call, so carry on.
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// The message of the last failed call on this thread ("" if none). Valid
/// until the next failing call on this thread.
#[no_mangle]
pub extern "C" fn nbv_last_error() -> *const c_char {
    LAST_ERROR.with(|e| e.borrow().as_ptr())
}

/// A new planner. `params_toml` may be NULL (the paper's parameters) or a
/// TOML document with any subset of them. NULL on failure, with the
/// offending parameter named in nbv_last_error().
///
/// # Safety
/// `params_toml` must be NULL or a NUL-terminated string.
#[no_mangle]
pub unsafe extern "C" fn nbv_planner_new(
    kind: NbvPlannerKind,
    params_toml: *const c_char,
) -> *mut NbvPlannerHandle {
    let mut out: *mut NbvPlannerHandle = std::ptr::null_mut();
    let status = guarded(|| {
        // SAFETY: forwarded from the caller.
        let toml = match unsafe { opt_str(params_toml) } {
            Ok(t) => t,
            Err(s) => return s,
        };
        let params = match toml
            .map(Params::from_toml)
            .unwrap_or_else(|| Ok(Params::default()))
        {
            Ok(p) => p,
            Err(e) => return fail(NbvStatus::InvalidArgument, e.to_string()),
        };
        let planner: Box<dyn GlobalPlanner> = match kind {
            NbvPlannerKind::Nbv => match NbvPlanner::new(params) {
                Ok(p) => Box::new(p),
                Err(e) => return fail(NbvStatus::InvalidArgument, e.to_string()),
            },
            NbvPlannerKind::Threshold => match ThresholdPlanner::new(params) {
                Ok(p) => Box::new(p),
                Err(e) => return fail(NbvStatus::InvalidArgument, e.to_string()),
            },
        };
        let inner = Inner {
            planner,
            extraction: GridExtraction::default(),
            extra_obstacles: Vec::new(),
            plan: Vec::new(),
            report: None,
            reason: CString::default(),
            budget_hit: false,
        };
        out = Box::into_raw(Box::new(NbvPlannerHandle {
            map: Mutex::new(None),
            views: Mutex::new(Vec::new()),
            inner: Mutex::new(inner),
        }));
        NbvStatus::Ok
    });
    if status == NbvStatus::Ok {
        out
    } else {
        std::ptr::null_mut()
    }
}

/// Destroys a planner (NULL is ignored).
///
/// # Safety
/// `h` must be NULL or a handle from nbv_planner_new(), not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn nbv_planner_free(h: *mut NbvPlannerHandle) {
    if !h.is_null() {
        // SAFETY: the caller owns the handle and gives it up.
        let _ = catch_unwind(AssertUnwindSafe(|| drop(unsafe { Box::from_raw(h) })));
    }
}

/// # Safety
/// `h` must be NULL or a live handle.
unsafe fn handle<'a>(h: *const NbvPlannerHandle) -> Result<&'a NbvPlannerHandle, NbvStatus> {
    // SAFETY: the caller passes a live handle or NULL.
    unsafe { h.as_ref() }.ok_or_else(|| fail(NbvStatus::InvalidArgument, "null planner handle"))
}

/// The type of a planner parameter's value.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NbvParamKind {
    Number = 0,
    Integer = 1,
    Boolean = 2,
    String = 3,
}

/// One planner parameter: its name on the parameter server (`c_n`,
/// `camera/range_m`), the type of its value and its default as TOML text
/// (`2`, `7.0`, `"paper"`). The strings are static.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct NbvParamInfo {
    pub name: *const c_char,
    pub kind: NbvParamKind,
    pub default_toml: *const c_char,
}

/// The core's parameter list (`Params::fields`) as C strings, made once.
fn param_list() -> &'static [(CString, NbvParamKind, CString)] {
    static LIST: std::sync::OnceLock<Vec<(CString, NbvParamKind, CString)>> =
        std::sync::OnceLock::new();
    LIST.get_or_init(|| {
        nbv_core::Params::fields()
            .into_iter()
            .filter_map(|f| {
                let kind = match f.kind {
                    FieldKind::Number => NbvParamKind::Number,
                    FieldKind::Integer => NbvParamKind::Integer,
                    FieldKind::Boolean => NbvParamKind::Boolean,
                    FieldKind::String => NbvParamKind::String,
                };
                Some((
                    CString::new(f.name.replace('.', "/")).ok()?,
                    kind,
                    CString::new(f.default).ok()?,
                ))
            })
            .collect()
    })
}

/// How many planner parameters there are: every field of the core's
/// parameter struct, so a caller that reads them all by this list never
/// misses a new one.
#[no_mangle]
pub extern "C" fn nbv_param_count() -> usize {
    catch_unwind(|| param_list().len()).unwrap_or(0)
}

/// Parameter `index` (0 ≤ index < nbv_param_count()).
///
/// # Safety
/// `info` must be writable.
#[no_mangle]
pub unsafe extern "C" fn nbv_param_info(index: usize, info: *mut NbvParamInfo) -> NbvStatus {
    guarded(|| {
        // SAFETY: the caller passes a writable pointer or NULL.
        let Some(info) = (unsafe { info.as_mut() }) else {
            return fail(NbvStatus::InvalidArgument, "null output pointer");
        };
        let list = param_list();
        let Some((name, kind, default)) = list.get(index) else {
            return fail(
                NbvStatus::InvalidArgument,
                format!("parameter index {index} out of range (0..{})", list.len()),
            );
        };
        *info = NbvParamInfo {
            name: name.as_ptr(),
            kind: *kind,
            default_toml: default.as_ptr(),
        };
        NbvStatus::Ok
    })
}

/// How the 2-D planning grid is read off the OctoMap (metres): the ground
/// height, the obstacle band above it, the margin of the planning window
/// around robot and goal, and the window's largest side.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NbvGridSettings {
    pub ground_z_m: f64,
    pub band_min_z_m: f64,
    pub band_max_z_m: f64,
    pub window_margin_m: f64,
    pub max_window_m: f64,
}

impl From<GridExtraction> for NbvGridSettings {
    fn from(g: GridExtraction) -> Self {
        Self {
            ground_z_m: g.ground_z_m,
            band_min_z_m: g.band_min_z_m,
            band_max_z_m: g.band_max_z_m,
            window_margin_m: g.window_margin_m,
            max_window_m: g.max_window_m,
        }
    }
}

/// The default grid settings: callers read their overrides on top of these,
/// so the defaults live in one place.
#[no_mangle]
pub extern "C" fn nbv_grid_defaults() -> NbvGridSettings {
    GridExtraction::default().into()
}

/// Sets how the planning grid is read off the map. Invalid settings are
/// refused (status and nbv_last_error()) and the previous ones kept.
///
/// # Safety
/// `h` must be a live handle.
#[no_mangle]
pub unsafe extern "C" fn nbv_planner_set_grid(
    h: *mut NbvPlannerHandle,
    settings: NbvGridSettings,
) -> NbvStatus {
    guarded(|| {
        // SAFETY: forwarded from the caller.
        let h = match unsafe { handle(h) } {
            Ok(h) => h,
            Err(s) => return s,
        };
        let cfg = GridExtraction {
            ground_z_m: settings.ground_z_m,
            band_min_z_m: settings.band_min_z_m,
            band_max_z_m: settings.band_max_z_m,
            window_margin_m: settings.window_margin_m,
            max_window_m: settings.max_window_m,
        };
        if let Err(e) = cfg.validate() {
            return fail(NbvStatus::InvalidArgument, e.to_string());
        }
        lock(&h.inner).extraction = cfg;
        NbvStatus::Ok
    })
}

/// Replaces the map with an `octomap_msgs/Octomap` message's fields: `id`,
/// `resolution`, `binary` and the `len` bytes of `data`. `stamp` must grow
/// with every new map (e.g. the message's sequence number). `view` is the
/// robot's pose in the map frame when the map's latest measurements were
/// taken (NULL when unknown): Stage 2 of the NBV planner decides on the
/// first map taken within the NBV tolerances. On error nothing changes.
///
/// # Safety
/// `h` must be a live handle, `id` a NUL-terminated string, `data` NULL
/// (with `len` 0) or `len` readable bytes, `view` NULL or readable.
#[no_mangle]
pub unsafe extern "C" fn nbv_planner_set_map(
    h: *mut NbvPlannerHandle,
    id: *const c_char,
    resolution: f64,
    binary: bool,
    data: *const u8,
    len: usize,
    stamp: u64,
    view: *const NbvPose,
) -> NbvStatus {
    guarded(|| {
        // SAFETY: forwarded from the caller.
        let h = match unsafe { handle(h) } {
            Ok(h) => h,
            Err(s) => return s,
        };
        // SAFETY: the caller passes NULL or a readable pose.
        let view = unsafe { view.as_ref() }.map(|v| Pose2::new(v.x, v.y, v.yaw));
        if view.is_some_and(|v| !v.is_finite()) {
            return fail(
                NbvStatus::InvalidArgument,
                format!("map viewpoint {view:?} is not finite"),
            );
        }
        // SAFETY: forwarded from the caller.
        let id = match unsafe { opt_str(id) } {
            Ok(Some(id)) => id,
            Ok(None) => return fail(NbvStatus::InvalidArgument, "null map id"),
            Err(s) => return s,
        };
        // SAFETY: the caller passes `len` readable bytes or NULL with 0.
        let bytes = match unsafe { slice_arg(data, len, "map data") } {
            Ok(b) => b,
            Err(s) => return s,
        };
        let tree = match OcTree::from_message(id, resolution, binary, bytes, None) {
            Ok(t) => t,
            Err(e @ OctomapError::BinaryMap) => return fail(NbvStatus::BinaryMap, e.to_string()),
            Err(e) => return fail(NbvStatus::InvalidMap, e.to_string()),
        };
        *lock(&h.map) = Some(MapState { tree, stamp });
        if let Some(pose) = view {
            let mut views = lock(&h.views);
            if views.len() >= MAX_PENDING_VIEWS {
                views.remove(0);
            }
            views.push(MapView { stamp, pose });
        }
        NbvStatus::Ok
    })
}

fn to_pose(p: &Pose2) -> NbvPose {
    NbvPose {
        x: p.x,
        y: p.y,
        yaw: p.yaw,
    }
}

/// Sets the points (map frame, `n` of them; NULL with 0 clears them) whose
/// planning-grid cells count as obstacle cells in the following plan calls,
/// on top of the OctoMap — e.g. the lethal cells of move_base's costmap, so
/// that obstacles seen by another sensor are not planned through. On error
/// nothing changes.
///
/// # Safety
/// `h` a live handle; `points` NULL (with `n` 0) or `n` readable points.
#[no_mangle]
pub unsafe extern "C" fn nbv_planner_set_obstacles(
    h: *mut NbvPlannerHandle,
    points: *const NbvPoint,
    n: usize,
) -> NbvStatus {
    guarded(|| {
        // SAFETY: forwarded from the caller.
        let h = match unsafe { handle(h) } {
            Ok(h) => h,
            Err(s) => return s,
        };
        // SAFETY: the caller passes `n` readable points or NULL with 0.
        let pts = match unsafe { slice_arg(points, n, "obstacle points") } {
            Ok(p) => p,
            Err(s) => return s,
        };
        if let Some(p) = pts.iter().find(|p| !(p.x.is_finite() && p.y.is_finite())) {
            return fail(
                NbvStatus::InvalidArgument,
                format!("obstacle point ({}, {}) is not finite", p.x, p.y),
            );
        }
        lock(&h.inner).extra_obstacles = pts.iter().map(|p| (p.x, p.y)).collect();
        NbvStatus::Ok
    })
}

/// Plans from `start` to `goal` (its yaw is used when `use_goal_yaw`) on the
/// current map. Read the result back with the functions below.
///
/// # Safety
/// `h` must be a live handle.
#[no_mangle]
pub unsafe extern "C" fn nbv_planner_plan(
    h: *mut NbvPlannerHandle,
    start: NbvPose,
    goal: NbvPose,
    use_goal_yaw: bool,
) -> NbvStatus {
    guarded(|| {
        // SAFETY: forwarded from the caller.
        let h = match unsafe { handle(h) } {
            Ok(h) => h,
            Err(s) => return s,
        };
        let start = Pose2::new(start.x, start.y, start.yaw);
        let goal = Goal {
            x: goal.x,
            y: goal.y,
            yaw: use_goal_yaw.then_some(goal.yaw),
        };
        if !start.is_finite()
            || !goal.x.is_finite()
            || !goal.y.is_finite()
            || !goal.yaw.is_none_or(f64::is_finite)
        {
            return fail(
                NbvStatus::InvalidArgument,
                format!("start {start:?} or goal {goal:?} is not finite"),
            );
        }
        let mut inner = lock(&h.inner);
        let window = match inner
            .extraction
            .window_around(&[(start.x, start.y), (goal.x, goal.y)])
        {
            Ok(w) => w,
            Err(e) => return fail(NbvStatus::InvalidArgument, e.to_string()),
        };
        let (mut grid, stamp) = {
            let map = lock(&h.map);
            let Some(map) = map.as_ref() else {
                return fail(NbvStatus::NoMap, "no map received yet");
            };
            match extract(&map.tree, window, &inner.extraction) {
                Ok(g) => (g, map.stamp),
                Err(e) => return fail(NbvStatus::InvalidArgument, e.to_string()),
            }
        };
        // Extra obstacles: certainly occupied, for both planners' thresholds.
        let g = grid.geometry();
        for &(x, y) in &inner.extra_obstacles {
            if let Some((ix, iy)) = g.cell_of(x, y) {
                grid.set(ix, iy, 1.0);
            }
        }
        for view in std::mem::take(&mut *lock(&h.views)) {
            inner.planner.observe(view);
        }
        let result = inner.planner.plan(
            &grid,
            &PlanRequest {
                start,
                goal,
                map_stamp: stamp,
            },
        );
        inner.report = inner.planner.last_report().cloned();
        let reason = inner
            .report
            .as_ref()
            .map(|r| r.reason.clone())
            .unwrap_or_default();
        inner.reason = CString::new(reason.replace('\0', " ")).unwrap_or_default();
        inner.budget_hit = match &result {
            Err(PlanError::TimeBudget(_)) => true,
            Ok(_) => inner.report.as_ref().is_some_and(|r| r.budget_hit()),
            Err(_) => false,
        };
        match result {
            Ok(p) => {
                inner.plan = p.plan;
                NbvStatus::Ok
            }
            Err(e) => {
                inner.plan.clear();
                let status = match &e {
                    PlanError::InvalidInput(_) => NbvStatus::InvalidArgument,
                    PlanError::InvalidMap(_) => NbvStatus::InvalidMap,
                    PlanError::GoalBlocked(_) => NbvStatus::GoalBlocked,
                    PlanError::Unreachable(_) => NbvStatus::Unreachable,
                    PlanError::TimeBudget(_) => NbvStatus::TimeBudget,
                };
                fail(status, e.to_string())
            }
        }
    })
}

/// Forgets the current goal and its stage.
///
/// # Safety
/// `h` must be a live handle.
#[no_mangle]
pub unsafe extern "C" fn nbv_planner_reset(h: *mut NbvPlannerHandle) -> NbvStatus {
    guarded(|| {
        // SAFETY: forwarded from the caller.
        match unsafe { handle(h) } {
            Ok(h) => {
                let mut inner = lock(&h.inner);
                inner.planner.reset();
                inner.plan.clear();
                inner.report = None;
                NbvStatus::Ok
            }
            Err(s) => s,
        }
    })
}

/// Copies up to `capacity` items into `out` (may be NULL when `capacity`
/// is 0) and returns how many there are.
fn copy_out<T: Copy>(items: &[T], out: *mut T, capacity: usize) -> usize {
    if !out.is_null() {
        for (k, item) in items.iter().take(capacity).enumerate() {
            // SAFETY: the caller provides `capacity` writable slots.
            unsafe { out.add(k).write(*item) };
        }
    }
    items.len()
}

/// Reads the last call's products under the planner lock; 0 / nothing on
/// a null handle or a caught panic.
fn read<R: Default>(h: *const NbvPlannerHandle, f: impl FnOnce(&Inner) -> R) -> R {
    catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the caller passes a live handle or NULL.
        match unsafe { h.as_ref() } {
            Some(h) => f(&lock(&h.inner)),
            None => R::default(),
        }
    }))
    .unwrap_or_default()
}

/// The last plan: poses from the robot on. Returns the pose count.
///
/// # Safety
/// `h` a live handle; `out` NULL or `capacity` writable poses.
#[no_mangle]
pub unsafe extern "C" fn nbv_planner_plan_poses(
    h: *const NbvPlannerHandle,
    out: *mut NbvPose,
    capacity: usize,
) -> usize {
    read(h, |i| {
        copy_out(
            &i.plan.iter().map(to_pose).collect::<Vec<_>>(),
            out,
            capacity,
        )
    })
}

/// The stage after the last call: 1, 2 or 3 (0 before any call).
///
/// # Safety
/// `h` a live handle.
#[no_mangle]
pub unsafe extern "C" fn nbv_planner_stage(h: *const NbvPlannerHandle) -> u8 {
    read(h, |i| i.report.as_ref().map_or(0, |r| r.stage.number()))
}

/// One line saying what the last call decided and why.
///
/// # Safety
/// `h` a live handle. The string lives until the next plan call.
#[no_mangle]
pub unsafe extern "C" fn nbv_planner_reason(h: *const NbvPlannerHandle) -> *const c_char {
    static EMPTY: &CStr = c"";
    read(h, |i| Some(i.reason.as_ptr())).unwrap_or(EMPTY.as_ptr())
}

/// Whether the time budget bit in the last planning call: a step was cut
/// short (the reason names it) or the call failed with
/// NBV_STATUS_TIME_BUDGET. Callers decide on this, not on the reason text.
///
/// # Safety
/// `h` a live handle.
#[no_mangle]
pub unsafe extern "C" fn nbv_planner_budget_hit(h: *const NbvPlannerHandle) -> bool {
    read(h, |i| i.budget_hit)
}

/// Wall-clock time of the last planning call (ms), grid extraction excluded.
///
/// # Safety
/// `h` a live handle.
#[no_mangle]
pub unsafe extern "C" fn nbv_planner_time_ms(h: *const NbvPlannerHandle) -> f64 {
    read(h, |i| i.report.as_ref().map_or(0.0, |r| r.timings.total_ms))
}

/// Number of current hypotheses (in Stage 3: the path followed).
///
/// # Safety
/// `h` a live handle.
#[no_mangle]
pub unsafe extern "C" fn nbv_planner_hypothesis_count(h: *const NbvPlannerHandle) -> usize {
    read(h, |i| i.report.as_ref().map_or(0, |r| r.hypotheses.len()))
}

/// The poses of hypothesis `k` (shortest first). Returns the pose count.
///
/// # Safety
/// `h` a live handle; `out` NULL or `capacity` writable poses.
#[no_mangle]
pub unsafe extern "C" fn nbv_planner_hypothesis(
    h: *const NbvPlannerHandle,
    k: usize,
    out: *mut NbvPose,
    capacity: usize,
) -> usize {
    read(h, |i| {
        let poses: Vec<NbvPose> = i
            .report
            .as_ref()
            .and_then(|r| r.hypotheses.get(k))
            .map(|hy| hy.poses.iter().map(to_pose).collect())
            .unwrap_or_default();
        copy_out(&poses, out, capacity)
    })
}

/// The scored candidate NBV poses, best first. Returns their count.
///
/// # Safety
/// `h` a live handle; `out` NULL or `capacity` writable candidates.
#[no_mangle]
pub unsafe extern "C" fn nbv_planner_candidates(
    h: *const NbvPlannerHandle,
    out: *mut NbvCandidate,
    capacity: usize,
) -> usize {
    read(h, |i| {
        let c: Vec<NbvCandidate> = i
            .report
            .as_ref()
            .map(|r| {
                r.candidates
                    .iter()
                    .map(|c| NbvCandidate {
                        pose: to_pose(&c.pose),
                        j: c.j,
                        j_h: c.j_h,
                        j_d: c.j_d,
                    })
                    .collect()
            })
            .unwrap_or_default();
        copy_out(&c, out, capacity)
    })
}

/// The chosen NBV pose and its score; false when there is none.
///
/// # Safety
/// `h` a live handle; `pose` and `score` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn nbv_planner_nbv(
    h: *const NbvPlannerHandle,
    pose: *mut NbvPose,
    score: *mut f64,
) -> bool {
    read(h, |i| {
        match i.report.as_ref().and_then(|r| r.nbv.as_ref()) {
            Some(n) => {
                // SAFETY: the caller passes writable pointers or NULL.
                unsafe {
                    if let Some(p) = pose.as_mut() {
                        *p = to_pose(&n.pose);
                    }
                    if let Some(s) = score.as_mut() {
                        *s = n.score.j;
                    }
                }
                true
            }
            None => false,
        }
    })
}

/// The common segment from the robot to the NBV pose (the first part of
/// the plan while Stage 2 runs). Returns the pose count; copies at most
/// `capacity` poses into `out`.
///
/// # Safety
/// `h` a live handle; `out` NULL or `capacity` writable poses.
#[no_mangle]
pub unsafe extern "C" fn nbv_planner_nbv_segment(
    h: *const NbvPlannerHandle,
    out: *mut NbvPose,
    capacity: usize,
) -> usize {
    read(h, |i| {
        let poses: Vec<NbvPose> = i
            .report
            .as_ref()
            .and_then(|r| r.nbv.as_ref())
            .map(|n| n.segment.iter().map(to_pose).collect())
            .unwrap_or_default();
        copy_out(&poses, out, capacity)
    })
}

/// Edges of the candidate RRT (`relink` false) or of the relinking RRT
/// (`relink` true). Returns their count.
///
/// # Safety
/// `h` a live handle; `out` NULL or `capacity` writable edges.
#[no_mangle]
pub unsafe extern "C" fn nbv_planner_rrt_edges(
    h: *const NbvPlannerHandle,
    relink: bool,
    out: *mut NbvEdge,
    capacity: usize,
) -> usize {
    read(h, |i| {
        let e: Vec<NbvEdge> = i
            .report
            .as_ref()
            .map(|r| {
                if relink {
                    &r.relink_edges
                } else {
                    &r.rrt_edges
                }
                .iter()
                .map(|e| NbvEdge {
                    x0: e[0],
                    y0: e[1],
                    x1: e[2],
                    y1: e[3],
                })
                .collect()
            })
            .unwrap_or_default();
        copy_out(&e, out, capacity)
    })
}

/// Centres of the planning grid's cells of one class, and the grid's
/// resolution in `resolution` (if not NULL). Returns their count.
///
/// # Safety
/// `h` a live handle; `out` NULL or `capacity` writable points;
/// `resolution` NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn nbv_planner_cells(
    h: *const NbvPlannerHandle,
    class: NbvCellClass,
    out: *mut NbvPoint,
    capacity: usize,
    resolution: *mut f64,
) -> usize {
    read(h, |i| {
        let Some(cells) = i.report.as_ref().and_then(|r| r.cells.as_ref()) else {
            return 0;
        };
        let want = match class {
            NbvCellClass::Unknown => CellClass::Unknown,
            NbvCellClass::Obstacle => CellClass::Obstacle,
            NbvCellClass::Free => CellClass::Free,
            NbvCellClass::Uncertain => CellClass::Uncertain,
        };
        // SAFETY: the caller passes a writable pointer or NULL.
        if let Some(r) = unsafe { resolution.as_mut() } {
            *r = cells.geometry.resolution;
        }
        let pts: Vec<NbvPoint> = cells
            .classes
            .iter()
            .enumerate()
            .filter(|(_, c)| **c == want)
            .map(|(k, _)| {
                let (x, y) = cells.geometry.center_of_index(k);
                NbvPoint { x, y }
            })
            .collect();
        copy_out(&pts, out, capacity)
    })
}

/// An OctoMap built with the paper's range-aware insertion, for the
/// `nbv_mapper` node: the same function the simulator maps with.
pub struct NbvMapperHandle {
    mapper: nbv_octomap::RangeAwareMapper,
    tree: Mutex<OcTree>,
    data: Mutex<Vec<u8>>,
}

/// A new, empty map: resolution (m), mapping range (m; 7 for NBV and B7,
/// 3.5 for B3.5), reliable range (m, 3.5), ground height (m). NULL on bad
/// parameters (see nbv_last_error()).
#[no_mangle]
pub extern "C" fn nbv_mapper_new(
    resolution_m: f64,
    max_range_m: f64,
    reliable_range_m: f64,
    ground_z_m: f64,
) -> *mut NbvMapperHandle {
    let mut out: *mut NbvMapperHandle = std::ptr::null_mut();
    guarded(|| {
        let mapper = nbv_octomap::RangeAwareMapper {
            resolution_m,
            max_range_m,
            reliable_range_m,
            ground_z_m,
            ..Default::default()
        };
        match mapper.new_tree() {
            Ok(tree) => {
                out = Box::into_raw(Box::new(NbvMapperHandle {
                    mapper,
                    tree: Mutex::new(tree),
                    data: Mutex::new(Vec::new()),
                }));
                NbvStatus::Ok
            }
            Err(e) => fail(NbvStatus::InvalidArgument, e.to_string()),
        }
    });
    out
}

/// Destroys a map (NULL is ignored).
///
/// # Safety
/// `h` must be NULL or a handle from nbv_mapper_new(), not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn nbv_mapper_free(h: *mut NbvMapperHandle) {
    if !h.is_null() {
        // SAFETY: the caller owns the handle and gives it up.
        let _ = catch_unwind(AssertUnwindSafe(|| drop(unsafe { Box::from_raw(h) })));
    }
}

/// Inserts a cloud of `n` points (x, y, z triples in the map frame) seen
/// from `origin` (x, y, z of the sensor). On error the map is unchanged.
///
/// # Safety
/// `h` a live handle, `origin` 3 readable doubles, `xyz` NULL (with `n` 0)
/// or 3·n readable floats.
#[no_mangle]
pub unsafe extern "C" fn nbv_mapper_insert(
    h: *mut NbvMapperHandle,
    origin: *const f64,
    xyz: *const f32,
    n: usize,
) -> NbvStatus {
    guarded(|| {
        // SAFETY: the caller passes a live handle or NULL.
        let Some(h) = (unsafe { h.as_ref() }) else {
            return fail(NbvStatus::InvalidArgument, "null mapper handle");
        };
        if origin.is_null() || (xyz.is_null() && n > 0) {
            return fail(NbvStatus::InvalidArgument, "null origin or points");
        }
        // SAFETY: 3 doubles at origin, 3·n floats at xyz.
        let o = unsafe { [*origin, *origin.add(1), *origin.add(2)] };
        let pts: &[[f32; 3]] = if n == 0 {
            &[]
        } else {
            unsafe { std::slice::from_raw_parts(xyz.cast::<[f32; 3]>(), n) }
        };
        let mut tree = lock(&h.tree);
        match h.mapper.insert(&mut tree, o, pts) {
            Ok(_) => NbvStatus::Ok,
            Err(e) => fail(NbvStatus::InvalidArgument, e.to_string()),
        }
    })
}

/// The map as the `data` of a full octomap_msgs/Octomap (id "OcTree"):
/// `*bytes` stays valid until the next call on the handle.
///
/// # Safety
/// `h` a live handle, `bytes` and `len` writable.
#[no_mangle]
pub unsafe extern "C" fn nbv_mapper_full_data(
    h: *mut NbvMapperHandle,
    bytes: *mut *const u8,
    len: *mut usize,
) -> NbvStatus {
    guarded(|| {
        // SAFETY: the caller passes a live handle or NULL.
        let Some(h) = (unsafe { h.as_ref() }) else {
            return fail(NbvStatus::InvalidArgument, "null mapper handle");
        };
        if bytes.is_null() || len.is_null() {
            return fail(NbvStatus::InvalidArgument, "null output pointers");
        }
        let data = match lock(&h.tree).full_data() {
            Ok(d) => d,
            Err(e) => return fail(NbvStatus::Internal, e.to_string()),
        };
        let mut buf = lock(&h.data);
        *buf = data;
        // SAFETY: writable out pointers; the buffer lives in the handle.
        unsafe {
            *bytes = buf.as_ptr();
            *len = buf.len();
        }
        NbvStatus::Ok
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// nbv_planner_set_map() of a 0.25 m map without a viewpoint.
    unsafe fn set_map(
        h: *mut NbvPlannerHandle,
        id: *const c_char,
        binary: bool,
        data: *const u8,
        len: usize,
    ) -> NbvStatus {
        unsafe { nbv_planner_set_map(h, id, 0.25, binary, data, len, 1, std::ptr::null()) }
    }

    fn err() -> String {
        // SAFETY: nbv_last_error returns a valid NUL-terminated string.
        unsafe { CStr::from_ptr(nbv_last_error()) }
            .to_string_lossy()
            .into_owned()
    }

    #[test]
    fn bad_arguments_are_statuses_not_crashes() {
        unsafe {
            let bad = c"alpha = 7.0";
            assert!(nbv_planner_new(NbvPlannerKind::Nbv, bad.as_ptr()).is_null());
            assert!(err().contains("alpha"), "{}", err());
            // The parameter list is the core's, every field of it.
            let n = nbv_param_count();
            assert_eq!(n, nbv_core::Params::fields().len());
            let mut info = NbvParamInfo {
                name: std::ptr::null(),
                kind: NbvParamKind::Number,
                default_toml: std::ptr::null(),
            };
            let names: Vec<String> = (0..n)
                .map(|i| {
                    assert_eq!(nbv_param_info(i, &mut info), NbvStatus::Ok);
                    CStr::from_ptr(info.name).to_string_lossy().into_owned()
                })
                .collect();
            assert!(names.iter().any(|n| n == "camera/range_m"), "{names:?}");
            assert!(names.iter().any(|n| n == "variant"), "{names:?}");
            assert_eq!(nbv_param_info(n, &mut info), NbvStatus::InvalidArgument);
            assert_eq!(
                nbv_param_info(0, std::ptr::null_mut()),
                NbvStatus::InvalidArgument
            );
            // The variant is a parameter like the others.
            let unknown = c"variant = \"fastest\"";
            assert!(nbv_planner_new(NbvPlannerKind::Nbv, unknown.as_ptr()).is_null());
            assert!(err().contains("variant"), "{}", err());
            let opt = nbv_planner_new(NbvPlannerKind::Nbv, c"variant = \"opt\"".as_ptr());
            assert!(!opt.is_null());
            nbv_planner_free(opt);
            let h = nbv_planner_new(NbvPlannerKind::Nbv, std::ptr::null());
            assert!(!h.is_null());
            let p = NbvPose {
                x: 0.0,
                y: 0.0,
                yaw: 0.0,
            };
            assert_eq!(
                nbv_planner_plan(h, p, NbvPose { x: 1.0, ..p }, false),
                NbvStatus::NoMap
            );
            assert_eq!(
                nbv_planner_plan(h, NbvPose { x: f64::NAN, ..p }, p, false),
                NbvStatus::InvalidArgument
            );
            assert_eq!(
                set_map(h, c"OcTree".as_ptr(), true, std::ptr::null(), 0),
                NbvStatus::BinaryMap
            );
            assert!(err().contains("octomap_full"));
            assert_eq!(
                nbv_planner_set_map(
                    h,
                    c"OcTree".as_ptr(),
                    0.25,
                    false,
                    [1u8, 2, 3].as_ptr(),
                    3,
                    1,
                    std::ptr::null()
                ),
                NbvStatus::InvalidMap
            );
            assert_eq!(
                set_map(h, c"ColorOcTree".as_ptr(), false, std::ptr::null(), 0),
                NbvStatus::InvalidMap
            );
            assert_eq!(
                set_map(h, std::ptr::null(), false, std::ptr::null(), 0),
                NbvStatus::InvalidArgument
            );
            assert_eq!(
                set_map(h, c"OcTree".as_ptr(), false, std::ptr::null(), 4),
                NbvStatus::InvalidArgument
            );
            assert_eq!(
                nbv_planner_plan(std::ptr::null_mut(), p, p, false),
                NbvStatus::InvalidArgument
            );
            // A NaN viewpoint is refused before the map is even parsed.
            let nan = NbvPose { x: f64::NAN, ..p };
            assert_eq!(
                nbv_planner_set_map(
                    h,
                    c"OcTree".as_ptr(),
                    0.25,
                    false,
                    std::ptr::null(),
                    0,
                    1,
                    &nan
                ),
                NbvStatus::InvalidArgument
            );
            assert!(err().contains("viewpoint"), "{}", err());
            assert_eq!(
                nbv_planner_plan(h, p, NbvPose { x: 1.0, ..p }, false),
                NbvStatus::NoMap
            );
            assert_eq!(
                nbv_planner_plan_poses(std::ptr::null(), std::ptr::null_mut(), 0),
                0
            );
            assert_eq!(nbv_planner_stage(h), 0);
            nbv_planner_free(h);
            nbv_planner_free(std::ptr::null_mut());
        }
    }

    #[test]
    fn plans_on_a_full_octomap_message() {
        // A map of one free view of an empty world: straight to Stage 3.
        let mapper = nbv_octomap::RangeAwareMapper::default();
        let mut tree = mapper.new_tree().unwrap();
        let mut cloud = Vec::new();
        for i in 0..60 {
            for k in 0..8 {
                let a = -0.9 + 1.8 * f64::from(i) / 59.0;
                let z = -0.35 + 0.05 * f64::from(k);
                cloud.push([
                    (6.0 * a.cos()) as f32,
                    (6.0 * a.sin()) as f32,
                    (0.4 + z * 6.0).max(0.0) as f32,
                ]);
            }
        }
        for _ in 0..3 {
            mapper.insert(&mut tree, [0.0, 0.0, 0.4], &cloud).unwrap();
        }
        let data = tree.full_data().unwrap();
        unsafe {
            let h = nbv_planner_new(NbvPlannerKind::Nbv, std::ptr::null());
            assert_eq!(
                set_map(h, c"OcTree".as_ptr(), false, data.as_ptr(), data.len()),
                NbvStatus::Ok
            );
            let start = NbvPose {
                x: 0.0,
                y: 0.0,
                yaw: 0.0,
            };
            let goal = NbvPose {
                x: 3.0,
                y: 0.0,
                yaw: 0.5,
            };
            assert_eq!(
                nbv_planner_plan(h, start, goal, true),
                NbvStatus::Ok,
                "{}",
                err()
            );
            // No budget in the planner's own defaults: nothing cut short.
            assert!(!nbv_planner_budget_hit(h));
            assert!(!nbv_planner_budget_hit(std::ptr::null()));
            let n = nbv_planner_plan_poses(h, std::ptr::null_mut(), 0);
            assert!(n > 5);
            let mut poses = vec![NbvPose::default(); n];
            assert_eq!(nbv_planner_plan_poses(h, poses.as_mut_ptr(), n), n);
            assert_eq!((poses[0].x, poses[0].y), (0.0, 0.0));
            let mut nbv = NbvPose::default();
            match nbv_planner_stage(h) {
                // Stage 2: the plan runs through the NBV pose to the goal.
                2 => {
                    assert!(nbv_planner_nbv(h, &mut nbv, std::ptr::null_mut()));
                    let k = nbv_planner_nbv_segment(h, std::ptr::null_mut(), 0);
                    let mut segment = vec![NbvPose::default(); k];
                    assert_eq!(nbv_planner_nbv_segment(h, segment.as_mut_ptr(), k), k);
                    assert_eq!(segment[k - 1], nbv);
                    assert_eq!(poses[..k], segment[..]);
                    assert!((poses[n - 1].x - 3.0).abs() < 1e-9 && poses[n - 1].yaw == 0.5);
                    assert_eq!(nbv_planner_hypothesis_count(h), 2);
                    assert!(nbv_planner_candidates(h, std::ptr::null_mut(), 0) > 0);
                    assert!(nbv_planner_rrt_edges(h, false, std::ptr::null_mut(), 0) > 0);
                }
                // Stage 3: to the goal, with its heading.
                3 => assert!((poses[n - 1].x - 3.0).abs() < 0.5 && poses[n - 1].yaw == 0.5),
                s => panic!("stage {s}"),
            }
            assert!(!CStr::from_ptr(nbv_planner_reason(h)).to_bytes().is_empty());
            // Obstacles from elsewhere (a costmap's lethal cells): a wall
            // across the way at x = 1.5 with a gap at y > 1.5 only.
            let wall: Vec<NbvPoint> = (-40..=6)
                .map(|k| NbvPoint {
                    x: 1.5,
                    y: 0.25 * f64::from(k),
                })
                .collect();
            assert_eq!(
                nbv_planner_set_obstacles(h, wall.as_ptr(), wall.len()),
                NbvStatus::Ok
            );
            let bad = [NbvPoint {
                x: f64::NAN,
                y: 0.0,
            }];
            assert_eq!(
                nbv_planner_set_obstacles(h, bad.as_ptr(), 1),
                NbvStatus::InvalidArgument
            );
            nbv_planner_reset(h);
            assert_eq!(
                nbv_planner_plan(h, start, goal, true),
                NbvStatus::Ok,
                "{}",
                err()
            );
            let n = nbv_planner_plan_poses(h, std::ptr::null_mut(), 0);
            let mut poses = vec![NbvPose::default(); n];
            nbv_planner_plan_poses(h, poses.as_mut_ptr(), n);
            assert!(
                poses.iter().any(|p| p.y > 1.5),
                "the plan goes round the extra wall"
            );
            assert_eq!(
                nbv_planner_set_obstacles(h, std::ptr::null(), 0),
                NbvStatus::Ok
            );
            assert!(
                nbv_planner_cells(
                    h,
                    NbvCellClass::Free,
                    std::ptr::null_mut(),
                    0,
                    std::ptr::null_mut()
                ) > 10
            );
            nbv_planner_free(h);
        }
    }

    #[test]
    fn the_mapper_builds_full_maps_the_planner_reads() {
        unsafe {
            assert!(nbv_mapper_new(0.25, f64::NAN, 3.5, 0.0).is_null());
            let m = nbv_mapper_new(0.25, 7.0, 3.5, 0.0);
            assert!(!m.is_null());
            let origin = [0.0, 0.0, 0.4];
            let pts: Vec<f32> = (0..200)
                .flat_map(|k| [2.0f32, -1.0 + 0.01 * k as f32, 0.5])
                .collect();
            assert_eq!(
                nbv_mapper_insert(m, origin.as_ptr(), pts.as_ptr(), 200),
                NbvStatus::Ok
            );
            let bad = [f32::NAN, 0.0, 0.0];
            assert_eq!(
                nbv_mapper_insert(m, origin.as_ptr(), bad.as_ptr(), 1),
                NbvStatus::InvalidArgument
            );
            let (mut p, mut n) = (std::ptr::null(), 0usize);
            assert_eq!(nbv_mapper_full_data(m, &mut p, &mut n), NbvStatus::Ok);
            assert!(n > 10);
            let h = nbv_planner_new(NbvPlannerKind::Threshold, std::ptr::null());
            assert_eq!(set_map(h, c"OcTree".as_ptr(), false, p, n), NbvStatus::Ok);
            nbv_planner_free(h);
            nbv_mapper_free(m);
        }
    }
}
