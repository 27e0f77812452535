//! The planner handle: parameters, the map (an OctoMap message, kept as
//! its node stream: see nbv_octomap::full_map), the grid settings,
//! planning calls and the read-back of what the last call produced, for
//! the plugin and rviz.

use super::*;

struct MapState {
    map: FullMap,
    stamp: u64,
}

struct Inner {
    planner: Box<dyn GlobalPlanner>,
    /// Points (map frame) whose planning-grid cells count as obstacles on
    /// top of the OctoMap: a costmap's lethal cells, when the plugin is
    /// asked to honour them.
    extra_obstacles: Vec<(f64, f64)>,
    plan: Vec<Pose2>,
    report: Option<Report>,
    reason: CString,
    /// Whether the last plan call's time budget bit (see nbv_planner_budget_hit()).
    budget_hit: bool,
    /// What the last plan call decided: the report's codes when it planned,
    /// `Failed` when it did not (the report may then be an older call's).
    outcome: Option<(Outcome, Option<Trigger>)>,
}

/// An opaque planner handle.
pub struct NbvPlannerHandle {
    /// Shared with the plan call that reads it, so that a map arriving
    /// meanwhile waits for nothing.
    map: Mutex<Option<Arc<MapState>>>,
    /// How the planning grid is read off the map. Not under the planner
    /// lock, which a plan call holds throughout: a map arriving meanwhile
    /// is prepared for these settings without waiting for the call.
    grid: Mutex<GridExtraction>,
    /// Viewpoints of the maps set since the last plan call, oldest first.
    views: Mutex<Vec<MapView>>,
    inner: Mutex<Inner>,
    /// A resolution other than the map's in use, and how many maps in a
    /// row have come with it (see [`RESOLUTION_CHANGE_MAPS`]).
    resolution_change: Mutex<(f64, u32)>,
    /// Raised by nbv_planner_cancel(), from any thread, while a plan call
    /// holds `inner`: outside that lock so that the cancel is not stuck
    /// behind the call it cancels.
    cancel: CancelToken,
}

/// A map whose resolution differs from the one in use is refused until
/// this many have come in a row with the new one. One stray message (a
/// second mapper on the topic, a misconfigured tool) must not replace the
/// map the robot is navigating on — planning goes on with the last good
/// one — while a mapper restarted at another resolution is followed within
/// a few of its maps (2.5 s at the mapper's 2 Hz).
pub(crate) const RESOLUTION_CHANGE_MAPS: u32 = 5;

/// Viewpoints kept between two plan calls: at 1 Hz planning and a map rate
/// of a few Hz a handful arrive; a caller that stops planning must not make
/// the list grow without bound.
const MAX_PENDING_VIEWS: usize = 64;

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
    new_handle(
        || {
            // SAFETY: forwarded from the caller.
            let toml = unsafe { opt_str(params_toml) }?;
            toml.map(Params::from_toml)
                .unwrap_or_else(|| Ok(Params::default()))
                .map_err(|e| fail(NbvStatus::InvalidArgument, e.to_string()))
        },
        kind,
    )
}

/// A new planner with the parameters of `set`, resolved as
/// nbv_param_set_resolve() does (the entries it refuses keep their
/// defaults; resolve first to report them). NULL on a NULL set.
///
/// # Safety
/// `set` must be NULL or a live parameter set.
#[no_mangle]
pub unsafe extern "C" fn nbv_planner_new_from_set(
    kind: NbvPlannerKind,
    set: *mut NbvParamSet,
) -> *mut NbvPlannerHandle {
    new_handle(
        || {
            // SAFETY: forwarded from the caller.
            let set = unsafe { handle_mut(set, "parameter set") }?;
            Ok(resolved(set))
        },
        kind,
    )
}

/// A planner handle with the parameters `params` gives (behind the panic
/// barrier), or NULL with the error recorded.
fn new_handle(
    params: impl FnOnce() -> Result<Params, NbvStatus>,
    kind: NbvPlannerKind,
) -> *mut NbvPlannerHandle {
    let mut out: *mut NbvPlannerHandle = std::ptr::null_mut();
    let status = guarded(|| {
        let params = match params() {
            Ok(p) => p,
            Err(s) => return s,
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
            extra_obstacles: Vec::new(),
            plan: Vec::new(),
            report: None,
            reason: CString::default(),
            budget_hit: false,
            outcome: None,
        };
        out = Box::into_raw(Box::new(NbvPlannerHandle {
            map: Mutex::new(None),
            grid: Mutex::new(GridExtraction::default()),
            views: Mutex::new(Vec::new()),
            resolution_change: Mutex::new((0.0, 0)),
            inner: Mutex::new(inner),
            cancel: CancelToken::new(),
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
    // SAFETY: forwarded from the caller.
    unsafe { free_handle(h) }
}

/// # Safety
/// `h` must be NULL or a live handle.
unsafe fn handle<'a>(h: *const NbvPlannerHandle) -> Result<&'a NbvPlannerHandle, NbvStatus> {
    // SAFETY: forwarded from the caller.
    unsafe { handle_ref(h, "planner") }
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

impl From<NbvGridSettings> for GridExtraction {
    fn from(g: NbvGridSettings) -> Self {
        Self {
            ground_z_m: g.ground_z_m,
            band_min_z_m: g.band_min_z_m,
            band_max_z_m: g.band_max_z_m,
            window_margin_m: g.window_margin_m,
            max_window_m: g.max_window_m,
        }
    }
}

/// One grid setting: its name (the ROS parameter's), what it is, its
/// default, and the range the planner accepts (infinite ends where open).
/// The strings are static.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct NbvGridSettingInfo {
    pub name: *const c_char,
    pub doc: *const c_char,
    pub default_value: f64,
    pub min: f64,
    pub max: f64,
}

/// The grid settings' names and docs as C strings, made once.
fn grid_setting_strings() -> &'static [(CString, CString)] {
    static LIST: std::sync::OnceLock<Vec<(CString, CString)>> = std::sync::OnceLock::new();
    LIST.get_or_init(|| {
        GRID_SETTINGS
            .iter()
            .filter_map(|s| Some((CString::new(s.name).ok()?, CString::new(s.doc).ok()?)))
            .collect()
    })
}

/// Number of grid settings (see nbv_grid_setting_info()).
#[no_mangle]
pub extern "C" fn nbv_grid_setting_count() -> usize {
    catch_unwind(|| grid_setting_strings().len()).unwrap_or(0)
}

/// Grid setting `index` (0 ≤ index < nbv_grid_setting_count()).
///
/// # Safety
/// `info` must be writable.
#[no_mangle]
pub unsafe extern "C" fn nbv_grid_setting_info(
    index: usize,
    info: *mut NbvGridSettingInfo,
) -> NbvStatus {
    guarded(|| {
        // SAFETY: the caller passes a writable pointer or NULL.
        let Some(info) = (unsafe { info.as_mut() }) else {
            return fail(NbvStatus::InvalidArgument, "null output pointer");
        };
        let (Some((name, doc)), Some(s)) =
            (grid_setting_strings().get(index), GRID_SETTINGS.get(index))
        else {
            return fail(
                NbvStatus::InvalidArgument,
                format!(
                    "grid setting index {index} out of range (0..{})",
                    GRID_SETTINGS.len()
                ),
            );
        };
        *info = NbvGridSettingInfo {
            name: name.as_ptr(),
            doc: doc.as_ptr(),
            default_value: GridExtraction::default().get(s.name).unwrap_or(f64::NAN),
            min: s.min,
            max: s.max,
        };
        NbvStatus::Ok
    })
}

/// Sets the grid setting `name` in `settings` (unchecked: nbv_grid_check()
/// and nbv_planner_set_grid() check the whole). InvalidArgument for a name
/// that is no grid setting.
///
/// # Safety
/// `settings` writable; `name` a NUL-terminated string.
#[no_mangle]
pub unsafe extern "C" fn nbv_grid_settings_set(
    settings: *mut NbvGridSettings,
    name: *const c_char,
    value: f64,
) -> NbvStatus {
    guarded(|| {
        // SAFETY: the caller passes a writable pointer or NULL, and a C string.
        let (Some(out), Ok(Some(name))) = (unsafe { settings.as_mut() }, unsafe { opt_str(name) })
        else {
            return fail(NbvStatus::InvalidArgument, "null settings or name");
        };
        let mut g = GridExtraction::from(*out);
        if !g.set(name, value) {
            return fail(
                NbvStatus::InvalidArgument,
                format!("no grid setting {name}"),
            );
        }
        *out = g.into();
        NbvStatus::Ok
    })
}

/// The value of grid setting `name` in `settings`, or NaN when there is no
/// such setting.
///
/// # Safety
/// `settings` readable; `name` a NUL-terminated string.
#[no_mangle]
pub unsafe extern "C" fn nbv_grid_settings_get(
    settings: *const NbvGridSettings,
    name: *const c_char,
) -> f64 {
    catch_unwind(|| {
        // SAFETY: the caller passes a readable pointer or NULL, and a C string.
        let (Some(g), Ok(Some(name))) = (unsafe { settings.as_ref() }, unsafe { opt_str(name) })
        else {
            return f64::NAN;
        };
        GridExtraction::from(*g).get(name).unwrap_or(f64::NAN)
    })
    .unwrap_or(f64::NAN)
}

/// Checks grid settings as a whole: Ok, or InvalidArgument with the
/// offending setting and its rule in nbv_last_error().
#[no_mangle]
pub extern "C" fn nbv_grid_check(settings: NbvGridSettings) -> NbvStatus {
    guarded(|| match GridExtraction::from(settings).validate() {
        Ok(()) => NbvStatus::Ok,
        Err(e) => fail(NbvStatus::InvalidArgument, e.to_string()),
    })
}

/// The default grid settings: callers read their overrides on top of these,
/// so the defaults live in one place.
#[no_mangle]
pub extern "C" fn nbv_grid_defaults() -> NbvGridSettings {
    GridExtraction::default().into()
}

/// Sets how the planning grid is read off the map. Invalid settings are
/// refused (status and nbv_last_error()) and the previous ones kept. Each
/// map set afterwards is prepared for these settings' obstacle band; a map
/// set before, prepared for another band, gives the same grids, read more
/// slowly (walked at every plan call) until the next map.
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
        let cfg = GridExtraction::from(settings);
        if let Err(e) = cfg.validate() {
            return fail(NbvStatus::InvalidArgument, e.to_string());
        }
        *lock(&h.grid) = cfg;
        NbvStatus::Ok
    })
}

/// Replaces the map with an `octomap_msgs/Octomap` message's fields: `id`,
/// `resolution`, `binary` and the `len` bytes of `data`. `stamp` must grow
/// with every new map (e.g. the message's sequence number). `view` is the
/// robot's pose in the map frame when the map's latest measurements were
/// taken (NULL when unknown): Stage 2 of the NBV planner decides on the
/// first map taken within the NBV tolerances. A map at a resolution other
/// than the one in use is refused until it persists (5 maps in a row). On
/// error the map in use does not change. The map is kept as its node
/// stream, and the columns of the grid settings' band are read off it here
/// once (docs/DESIGN.md §23) rather than at each plan call: the
/// work of a map lands on the thread that sets it.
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
        let mut map = match FullMap::from_message(id, resolution, binary, bytes, None) {
            Ok(m) => m,
            Err(e @ OctomapError::BinaryMap) => return fail(NbvStatus::BinaryMap, e.to_string()),
            Err(e) => return fail(NbvStatus::InvalidMap, e.to_string()),
        };
        let in_use = lock(&h.map).as_ref().map(|m| m.map.resolution());
        {
            let mut change = lock(&h.resolution_change);
            match in_use {
                Some(r) if (r - resolution).abs() > 1e-9 => {
                    *change = if change.0 == resolution {
                        (resolution, change.1 + 1)
                    } else {
                        (resolution, 1)
                    };
                    if change.1 < RESOLUTION_CHANGE_MAPS {
                        return fail(
                            NbvStatus::InvalidMap,
                            format!(
                                "the map's resolution changed from {r} m to {resolution} m: \
                                 refused until {RESOLUTION_CHANGE_MAPS} maps in a row have it \
                                 ({} so far); planning goes on with the last map",
                                change.1
                            ),
                        );
                    }
                    *change = (0.0, 0);
                }
                _ => *change = (0.0, 0),
            }
        }
        // The band's columns read once here, on the map's thread, rather
        // than at every plan call. Settings a plan call would refuse leave
        // the map unprepared: that call then says what is wrong with them.
        let grid = *lock(&h.grid);
        let _ = map.prepare(&grid);
        *lock(&h.map) = Some(Arc::new(MapState { map, stamp }));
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
/// current map. The goal region's radius is the larger of `tolerance_m`
/// and the parameter goal_tolerance_m (pass 0 for the parameter's). Read
/// the result back with the functions below.
///
/// # Safety
/// `h` must be a live handle.
#[no_mangle]
pub unsafe extern "C" fn nbv_planner_plan(
    h: *mut NbvPlannerHandle,
    start: NbvPose,
    goal: NbvPose,
    use_goal_yaw: bool,
    tolerance_m: f64,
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
        let extraction = *lock(&h.grid);
        let window = match extraction.window_around(&[(start.x, start.y), (goal.x, goal.y)]) {
            Ok(w) => w,
            Err(e) => return fail(NbvStatus::OffMap, e.to_string()),
        };
        // The map is shared only while its grid is copied out: a map
        // replaced meanwhile is freed before the planning starts.
        let (mut grid, stamp) = {
            let Some(map) = lock(&h.map).clone() else {
                return fail(NbvStatus::NoMap, "no map received yet");
            };
            match map.map.extract(window, &extraction) {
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
        // A cancel counts from the start of this call on.
        h.cancel.clear();
        let result = inner.planner.plan(
            &grid,
            &PlanRequest {
                start,
                goal,
                map_stamp: stamp,
                tolerance_m,
            },
        );
        inner.report = inner.planner.last_report().cloned();
        let reason = inner
            .report
            .as_ref()
            .map(|r| r.reason.clone())
            .unwrap_or_default();
        inner.reason = CString::new(reason.replace('\0', " ")).unwrap_or_default();
        inner.outcome = match &result {
            Ok(_) => inner.report.as_ref().map(|r| (r.outcome, r.trigger)),
            Err(_) => None,
        };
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
                    PlanError::OffMap(_) => NbvStatus::OffMap,
                    PlanError::Cancelled => NbvStatus::Cancelled,
                };
                fail(status, e.to_string())
            }
        }
    })
}

/// Makes the following plan calls cancellable by nbv_planner_cancel() (or
/// not). A cancellable call keeps a copy of the planner's state to restore
/// on a cancel, which a caller that never cancels need not pay for.
///
/// # Safety
/// `h` must be a live handle.
#[no_mangle]
pub unsafe extern "C" fn nbv_planner_set_cancellable(
    h: *mut NbvPlannerHandle,
    cancellable: bool,
) -> NbvStatus {
    guarded(|| {
        // SAFETY: forwarded from the caller.
        match unsafe { handle(h) } {
            Ok(h) => {
                let token = cancellable.then(|| h.cancel.clone());
                lock(&h.inner).planner.set_cancel(token);
                NbvStatus::Ok
            }
            Err(s) => s,
        }
    })
}

/// Asks the plan call running on `h` (on another thread) to stop: it
/// returns `NBV_STATUS_CANCELLED` promptly and leaves the planner's state
/// as it was. Has no effect unless nbv_planner_set_cancellable() was set,
/// and none on a call that starts afterwards. Never blocks.
///
/// # Safety
/// `h` must be a live handle.
#[no_mangle]
pub unsafe extern "C" fn nbv_planner_cancel(h: *const NbvPlannerHandle) -> NbvStatus {
    guarded(|| {
        // SAFETY: forwarded from the caller.
        match unsafe { handle(h) } {
            Ok(h) => {
                h.cancel.cancel();
                NbvStatus::Ok
            }
            Err(s) => s,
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

/// What the last planning call decided (the codes of the core's report).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NbvOutcome {
    /// The call failed (see the status and nbv_last_error()).
    #[default]
    Failed = 0,
    /// The robot is in the goal region.
    GoalReached = 1,
    /// Stage 1: hypothesis 1 crosses no unknown or uncertain cell.
    Certain = 2,
    /// Stage 1: no second hypothesis.
    SingleHypothesis = 3,
    /// Stage 1: no candidate relinked.
    NoRelink = 4,
    /// Stage 1, nbv-opt: no look pays for its detour.
    NotWorth = 5,
    /// Stage 1: an NBV pose.
    Nbv = 6,
    /// Stage 2: on the way through the NBV pose.
    ToNbv = 7,
    /// Stage 2: at the NBV pose, waiting for a view.
    AtNbv = 8,
    /// Stage 2 decided (see nbv_planner_trigger()) and committed.
    Committed = 9,
    /// Stage 3 or the baseline: A* replanned.
    Replanned = 10,
    /// Stage 3, nbv-opt: the way kept until its block is seen from near.
    KeptWay = 11,
}

/// What made Stage 2 decide (with NBV_OUTCOME_COMMITTED).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NbvTrigger {
    /// Not a Stage-2 decision.
    #[default]
    None = 0,
    /// A map update taken within the NBV tolerances.
    View = 1,
    /// The robot at the NBV pose at a call, the map updated since.
    Arrived = 2,
    /// The NBV pose passed without such an update.
    Passed = 3,
    /// The rest of the segment collides.
    SegmentCollides = 4,
    /// nbv_max_calls calls without reaching the NBV pose.
    MaxCalls = 5,
}

impl From<Outcome> for NbvOutcome {
    fn from(o: Outcome) -> Self {
        match o {
            Outcome::Failed => NbvOutcome::Failed,
            Outcome::GoalReached => NbvOutcome::GoalReached,
            Outcome::Certain => NbvOutcome::Certain,
            Outcome::SingleHypothesis => NbvOutcome::SingleHypothesis,
            Outcome::NoRelink => NbvOutcome::NoRelink,
            Outcome::NotWorth => NbvOutcome::NotWorth,
            Outcome::Nbv => NbvOutcome::Nbv,
            Outcome::ToNbv => NbvOutcome::ToNbv,
            Outcome::AtNbv => NbvOutcome::AtNbv,
            Outcome::Committed => NbvOutcome::Committed,
            Outcome::Replanned => NbvOutcome::Replanned,
            Outcome::KeptWay => NbvOutcome::KeptWay,
        }
    }
}

impl From<Option<Trigger>> for NbvTrigger {
    fn from(t: Option<Trigger>) -> Self {
        match t {
            None => NbvTrigger::None,
            Some(Trigger::View) => NbvTrigger::View,
            Some(Trigger::Arrived) => NbvTrigger::Arrived,
            Some(Trigger::Passed) => NbvTrigger::Passed,
            Some(Trigger::SegmentCollides) => NbvTrigger::SegmentCollides,
            Some(Trigger::MaxCalls) => NbvTrigger::MaxCalls,
        }
    }
}

/// What the last planning call decided.
///
/// # Safety
/// `h` a live handle.
#[no_mangle]
pub unsafe extern "C" fn nbv_planner_outcome(h: *const NbvPlannerHandle) -> NbvOutcome {
    read(h, |i| {
        i.outcome.map_or(NbvOutcome::Failed, |(o, _)| o.into())
    })
}

/// What made Stage 2 decide in the last call (NBV_TRIGGER_NONE otherwise).
///
/// # Safety
/// `h` a live handle.
#[no_mangle]
pub unsafe extern "C" fn nbv_planner_trigger(h: *const NbvPlannerHandle) -> NbvTrigger {
    read(h, |i| i.outcome.map_or(NbvTrigger::None, |(_, t)| t.into()))
}

/// A name as a static C string, made once per name.
fn c_name(name: &'static str) -> *const c_char {
    static NAMES: Mutex<Vec<(&'static str, CString)>> = Mutex::new(Vec::new());
    let mut names = lock(&NAMES);
    if let Some((_, c)) = names.iter().find(|(n, _)| *n == name) {
        return c.as_ptr();
    }
    // A CString's bytes stay where they are when the list grows.
    names.push((name, CString::new(name).unwrap_or_default()));
    names.last().map_or(std::ptr::null(), |(_, c)| c.as_ptr())
}

/// The name of the last call's outcome (`nbv`, `committed`, `replanned`,
/// `failed`, …): static, for logs and topics.
///
/// # Safety
/// `h` a live handle.
#[no_mangle]
pub unsafe extern "C" fn nbv_planner_outcome_name(h: *const NbvPlannerHandle) -> *const c_char {
    let o = read(h, |i| i.outcome.map(|(o, _)| o));
    c_name(o.map_or(Outcome::Failed.name(), Outcome::name))
}

/// The name of what made Stage 2 decide in the last call (`view`,
/// `passed`, …; "" when it was not a Stage-2 decision): static.
///
/// # Safety
/// `h` a live handle.
#[no_mangle]
pub unsafe extern "C" fn nbv_planner_trigger_name(h: *const NbvPlannerHandle) -> *const c_char {
    let t = read(h, |i| i.outcome.and_then(|(_, t)| t));
    c_name(t.map_or("", Trigger::name))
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

/// The grid the last call planned on: its geometry in `info` (if not
/// NULL; zeros before the first call) and, in `out`, one `NbvCellClass`
/// code per cell (a byte), row by row from the lower-left corner with x running
/// fastest (the layout of a `nav_msgs/OccupancyGrid`). Returns the number
/// of cells; copies at most `capacity`. The grid is shared with the
/// planner's last report, so asking costs one copy of the codes.
///
/// # Safety
/// `h` a live handle; `out` NULL or `capacity` writable codes; `info` NULL
/// or writable.
#[no_mangle]
pub unsafe extern "C" fn nbv_planner_class_grid(
    h: *const NbvPlannerHandle,
    out: *mut NbvCellClass,
    capacity: usize,
    info: *mut NbvGridInfo,
) -> usize {
    read(h, |i| {
        let cells = i.report.as_ref().and_then(|r| r.cells.as_ref());
        let geometry = cells.map(|c| NbvGridInfo {
            origin_x: c.geometry.origin_x,
            origin_y: c.geometry.origin_y,
            resolution: c.geometry.resolution,
            width: c.geometry.width,
            height: c.geometry.height,
        });
        // SAFETY: the caller passes a writable pointer or NULL.
        if let Some(g) = unsafe { info.as_mut() } {
            *g = geometry.unwrap_or_default();
        }
        let Some(cells) = cells else {
            return 0;
        };
        if !out.is_null() {
            let n = cells.classes.len().min(capacity);
            // SAFETY: the caller provides `capacity` writable codes.
            let dst = unsafe { std::slice::from_raw_parts_mut(out, n) };
            for (d, c) in dst.iter_mut().zip(cells.classes.iter()) {
                *d = NbvCellClass::from(*c);
            }
        }
        cells.classes.len()
    })
}
