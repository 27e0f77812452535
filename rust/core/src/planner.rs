//! The stateful NBV planner that move_base drives (docs/DESIGN.md §15):
//! each call takes the current map, the robot pose and the goal
//! and returns a plan; the three stages are a state machine across calls,
//! reset by a new goal.
//!
//! | state        | on a call                                                        |
//! |--------------|------------------------------------------------------------------|
//! | fresh goal   | Stage 1; → Stage 2 with an NBV pose, else → Stage 3              |
//! | Stage 2      | follow the plan through the NBV pose; once a map update taken    |
//! |              | within the NBV tolerances is in the map, commit (Stage 2 rule)   |
//! |              | → Stage 3                                                         |
//! | Stage 3      | A\* with U free, every call                                       |
//!
//! # Plans that a local planner can execute
//!
//! move_base's local planner ends the navigation when the robot reaches the
//! *last* pose of the global plan, so every plan handed out here ends in the
//! goal region. In Stage 2 that is the common segment to the NBV pose
//! followed by the relinked route along the shortest hypothesis to the goal
//! (docs/DESIGN.md §16). The robot therefore does not
//! stop at the NBV pose: it passes through it, and the view that Stage 2
//! needs is the first map update whose measurements were taken with the
//! robot within the NBV tolerances (position and heading). Callers report
//! each map update's viewpoint with [`GlobalPlanner::observe`]; a caller
//! that reports none gets the older rule (robot within the tolerances at a
//! call, then a newer map stamp).
//!
//! Stage 2 also decides early when the remaining segment to the NBV pose
//! collides with a newly seen obstacle, when the robot has passed the NBV
//! pose without such a view (the local planner cut the corner), or after
//! `nbv_max_calls` calls.

use crate::astar::{AStar, GoalRegion, SearchFailure};
use crate::budget::{Deadline, OutOfTime};
use crate::cells::{CellClass, Thresholds};
use crate::geometry::{angle_diff, Pose2};
use crate::hypotheses::HypothesisSettings;
use crate::map::OccupancyMap;
use crate::params::{ParamError, Params};
use crate::report::{
    edges, CandidateReport, CellsReport, HypothesisReport, NbvReport, Report, Stage, Timings,
};
use crate::snapshot::{Buffers, Snapshot, SnapshotError};
use crate::stage1::{self, NbvChoice, Stage1, Stage1Result};
use crate::stage2::{self, Commitment};
use crate::stage3;
use std::sync::Arc;
use std::time::Instant;

/// The goal of a planning request.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Goal {
    pub x: f64,
    pub y: f64,
    /// Heading wanted at the goal, if any (the last plan pose gets it).
    pub yaw: Option<f64>,
}

/// One planning call's inputs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanRequest {
    /// The robot's current pose, in the map's frame.
    pub start: Pose2,
    pub goal: Goal,
    /// Increases whenever the map has been updated with new measurements
    /// (e.g. the map message's sequence number). Stage 2 waits for an
    /// update after arriving at the NBV pose.
    pub map_stamp: u64,
}

/// A map update and where the robot was when its measurements were taken
/// (the pose of the robot's base in the map frame at the update's time).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapView {
    /// The [`PlanRequest::map_stamp`] of the first map that includes the update.
    pub stamp: u64,
    pub pose: Pose2,
}

/// A successful call.
#[derive(Debug, Clone, PartialEq)]
pub struct Planned {
    /// Poses with headings, from the robot's position on.
    pub plan: Vec<Pose2>,
    pub stage: Stage,
}

/// A failed call. Nothing in the planner's state changes on `InvalidInput`
/// or `InvalidMap`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    #[error("invalid input: {0}")]
    InvalidInput(String),
    #[error("invalid map: {0}")]
    InvalidMap(String),
    #[error("goal blocked: {0}")]
    GoalBlocked(String),
    #[error("goal unreachable: {0}")]
    Unreachable(String),
    /// The call's `time_budget_ms` ran out before a step without which
    /// there is no plan (named) was done.
    #[error("time budget reached: {0}")]
    TimeBudget(String),
}

impl PlanError {
    /// True for the failures that mean "this goal cannot be reached" (as
    /// opposed to a malformed request).
    pub fn is_unreachable(&self) -> bool {
        matches!(self, PlanError::GoalBlocked(_) | PlanError::Unreachable(_))
    }
}

/// The interface both planners offer to move_base, the simulator and the CLI.
pub trait GlobalPlanner: Send {
    /// Plans from `req.start` to `req.goal` on `map`.
    fn plan(&mut self, map: &dyn OccupancyMap, req: &PlanRequest) -> Result<Planned, PlanError>;
    /// The report of the last call that got past input validation.
    fn last_report(&self) -> Option<&Report>;
    /// Forgets the current goal and its state.
    fn reset(&mut self);
    /// Notes that the map was updated from `view` (see [`MapView`]). Call it
    /// for every update, before the plan call that uses the updated map.
    fn observe(&mut self, _view: MapView) {}
    fn params(&self) -> &Params;
}

/// Checks a request against the map; shared by both planners.
pub(crate) fn check_request(snap: &Snapshot, req: &PlanRequest) -> Result<(), PlanError> {
    let g = snap.geometry();
    let [x0, y0, x1, y1] = g.bounds();
    if !g.contains(req.start.x, req.start.y) {
        return Err(PlanError::InvalidInput(format!(
            "start ({:.2}, {:.2}) is off the map [{x0:.2}, {y0:.2}] – [{x1:.2}, {y1:.2}]",
            req.start.x, req.start.y
        )));
    }
    if !g.contains(req.goal.x, req.goal.y) {
        return Err(PlanError::InvalidInput(format!(
            "goal ({:.2}, {:.2}) is off the map [{x0:.2}, {y0:.2}] – [{x1:.2}, {y1:.2}]",
            req.goal.x, req.goal.y
        )));
    }
    Ok(())
}

pub(crate) fn check_finite(req: &PlanRequest) -> Result<(), PlanError> {
    if !req.start.is_finite() {
        return Err(PlanError::InvalidInput(format!(
            "start pose is not finite: {:?}",
            req.start
        )));
    }
    if !(req.goal.x.is_finite()
        && req.goal.y.is_finite()
        && req.goal.yaw.is_none_or(f64::is_finite))
    {
        return Err(PlanError::InvalidInput(format!(
            "goal is not finite: {:?}",
            req.goal
        )));
    }
    Ok(())
}

pub(crate) fn search_error(f: SearchFailure, goal: &Goal) -> PlanError {
    match f {
        SearchFailure::GoalBlocked => PlanError::GoalBlocked(format!(
            "no collision-free pose within the goal region around ({:.2}, {:.2})",
            goal.x, goal.y
        )),
        SearchFailure::NoPath => PlanError::Unreachable(format!(
            "no path to ({:.2}, {:.2}) even with unknown space free",
            goal.x, goal.y
        )),
        SearchFailure::StartOffGrid => PlanError::InvalidInput("start is off the map".into()),
        SearchFailure::OutOfTime => PlanError::TimeBudget(format!(
            "A* towards ({:.2}, {:.2}) cut short",
            goal.x, goal.y
        )),
    }
}

/// The call's snapshot, with the request checked against it (on a bad
/// request the buffers go back at once and the call changes nothing).
pub(crate) fn snapshot(
    map: &dyn OccupancyMap,
    thresholds: Thresholds,
    params: &Params,
    c_n: u32,
    req: &PlanRequest,
    deadline: &Deadline,
    buffers: &mut Buffers,
) -> Result<Snapshot, PlanError> {
    let snap = Snapshot::with_buffers(
        map,
        thresholds,
        params.footprint_radius_m,
        c_n,
        Some((req.start.x, req.start.y)),
        deadline,
        buffers,
    )
    .map_err(|e| match e {
        SnapshotError::Map(m) => PlanError::InvalidMap(m),
        SnapshotError::Footprint(m) => PlanError::InvalidInput(m),
        SnapshotError::Budget(OutOfTime(step)) => PlanError::TimeBudget(format!(
            "{step} cut short ({} ms budget)",
            params.time_budget_ms
        )),
    })?;
    match check_request(&snap, req) {
        Ok(()) => Ok(snap),
        Err(e) => {
            buffers.recycle(snap);
            Err(e)
        }
    }
}

pub(crate) fn cells_report(snap: &Snapshot) -> Arc<CellsReport> {
    Arc::new(CellsReport {
        geometry: *snap.geometry(),
        classes: snap.classes.shared_classes(),
    })
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// Stage 2's progress through the NBV pose.
#[derive(Debug, Clone)]
struct ToNbv {
    stage1: Stage1,
    choice: NbvChoice,
    /// The plan handed out: the common segment, then the route along the
    /// shortest hypothesis to the goal.
    plan: Vec<Pose2>,
    /// Index of the NBV pose in `plan` (the segment's last pose).
    nbv_index: usize,
    calls: u32,
    /// Index of the plan pose the robot was last closest to.
    progress: usize,
    /// The robot has come within twice the position tolerance of the NBV
    /// pose (at a call or in a reported view). Until then progress stops at
    /// the NBV pose: a route that doubles back past the robot must not make
    /// the NBV pose look passed.
    near: bool,
    /// Whether the caller reports map viewpoints ([`GlobalPlanner::observe`]).
    views_reported: bool,
    /// Stamp of the first map update taken within the NBV tolerances.
    seen_stamp: Option<u64>,
    /// The reported viewpoint nearest to the NBV pose: distance (m) and
    /// heading difference (rad), for the reason given when none qualified.
    nearest_view: Option<(f64, f64)>,
    /// Without reported viewpoints: the map stamp on the first call made
    /// within the NBV tolerances.
    arrived_stamp: Option<u64>,
}

impl ToNbv {
    fn new(stage1: Stage1, choice: NbvChoice, goal_yaw: Option<f64>, driving: bool) -> Self {
        let mut plan = choice.segment.clone();
        let nbv_index = plan.len() - 1;
        if let Some(route) = continuation(&choice.routes, &choice.pose, driving) {
            plan.extend_from_slice(route.get(1..).unwrap_or_default());
        }
        if let (Some(last), Some(yaw)) = (plan.last_mut(), goal_yaw) {
            last.yaw = yaw;
        }
        Self {
            stage1,
            choice,
            plan,
            nbv_index,
            calls: 0,
            progress: 0,
            near: false,
            views_reported: false,
            seen_stamp: None,
            nearest_view: None,
            arrived_stamp: None,
        }
    }
}

/// Path length (m) over which a route must move away from the NBV pose in
/// the NBV heading's half-plane to count as driven into forward.
const FORWARD_CHECK_M: f64 = 1.0;

/// The route the plan follows after the NBV pose (docs/DESIGN.md §16).
/// It only keeps the plan ending at the goal — Stage 2
/// decides on the view, not on the route — so it is the shortest
/// hypothesis's, unless the robot passes NBV poses driving (`driving`):
/// then it is the shortest route the robot can drive into forward from the
/// NBV pose. A local planner that cannot turn on the spot mid-plan cuts
/// across a route that doubles back at the NBV pose and never gets there.
/// `routes` are shortest first and start at `nbv`.
fn continuation<'a>(
    routes: &'a [Vec<Pose2>],
    nbv: &Pose2,
    driving: bool,
) -> Option<&'a Vec<Pose2>> {
    if driving {
        if let Some(route) = routes.iter().find(|r| leaves_forward(r, nbv)) {
            return Some(route);
        }
    }
    routes.first()
}

/// Whether `route` (starting at `from`) stays in front of `from`'s heading
/// for its first [`FORWARD_CHECK_M`] of length.
fn leaves_forward(route: &[Pose2], from: &Pose2) -> bool {
    let (c, s) = (from.yaw.cos(), from.yaw.sin());
    let mut along = 0.0;
    for w in route.windows(2) {
        along += w[0].distance(&w[1]);
        let ahead = (w[1].x - from.x) * c + (w[1].y - from.y) * s;
        if ahead < -1e-9 {
            return false;
        }
        if along >= FORWARD_CHECK_M {
            break;
        }
    }
    true
}

/// How far ahead of the last progress index the robot is looked for (m of
/// path): far enough for a second of driving, short enough that a route
/// passing near its own start again is not mistaken for progress.
const PROGRESS_WINDOW_M: f64 = 2.0;

/// The index of the pose of `path` nearest to `robot`, among those from
/// `from` on within [`PROGRESS_WINDOW_M`] of path length.
fn advance(path: &[Pose2], from: usize, robot: &Pose2) -> usize {
    let mut best = (from, f64::INFINITY);
    let mut along = 0.0;
    for i in from..path.len() {
        if i > from {
            along += path[i - 1].distance(&path[i]);
            if along > PROGRESS_WINDOW_M {
                break;
            }
        }
        let d = robot.distance(&path[i]);
        if d < best.1 {
            best = (i, d);
        }
    }
    best.0
}

#[derive(Debug, Clone)]
enum State {
    /// A goal without a Stage 1 yet.
    Fresh,
    ToNbv(Box<ToNbv>),
    /// Stage 3; the Stage-1 results are kept for display.
    Replanning(Option<Box<Stage1>>),
}

/// The NBV planner of Sec. IV.
#[derive(Debug)]
pub struct NbvPlanner {
    params: Params,
    goal: Option<Goal>,
    state: State,
    /// Counts goals, so successive Stage-1 runs draw different random streams.
    epoch: u64,
    astar: AStar,
    /// Allocations reused from call to call.
    buffers: Buffers,
    report: Option<Report>,
}

impl NbvPlanner {
    pub fn new(params: Params) -> Result<Self, ParamError> {
        params.validate()?;
        Ok(Self {
            params,
            goal: None,
            state: State::Fresh,
            epoch: 0,
            astar: AStar::new(),
            buffers: Buffers::default(),
            report: None,
        })
    }

    /// The stage the planner is in.
    pub fn stage(&self) -> Stage {
        match self.state {
            State::Fresh => Stage::Hypotheses,
            State::ToNbv(_) => Stage::NavigateToNbv,
            State::Replanning(_) => Stage::Replanning,
        }
    }

    fn settings(&self) -> HypothesisSettings {
        HypothesisSettings {
            d_hyp: self.params.d_hyp,
            protect_radius_m: self.params.mask_protect_radius_m,
        }
    }

    fn region(&self, goal: &Goal) -> GoalRegion {
        GoalRegion {
            x: goal.x,
            y: goal.y,
            radius_m: self.params.goal_tolerance_m,
        }
    }

    fn run_stage1(
        &mut self,
        snap: &Snapshot,
        req: &PlanRequest,
        report: &mut Report,
        deadline: &Deadline,
    ) -> Result<Vec<Pose2>, PlanError> {
        let region = self.region(&req.goal);
        let s1 = stage1::run(
            snap,
            &mut self.astar,
            req.start,
            &region,
            &self.params,
            self.epoch,
            deadline,
        )
        .map_err(|f| search_error(f, &req.goal))?;
        let t = &s1.timings;
        report.timings.hypotheses_ms = t.hypotheses_ms;
        report.timings.rrt_ms = t.rrt_ms;
        report.timings.objective_ms = t.objective_ms;
        report.timings.relink_ms = t.relink_ms;
        describe_stage1(&s1, report);
        let shortest = s1.ranked()[0].clone();
        let cut_short = s1.cut_short.join(", ");
        let (state, plan, reason) = match &s1.result {
            Stage1Result::Nbv(choice) => {
                let why = match &choice.worth {
                    None => format!("NBV J = {:.3}", choice.score.j),
                    Some(w) => format!(
                        "the look pays: expected saving {:.2} m > detour {:.2} m",
                        w.saving_m(),
                        w.detour_m
                    ),
                };
                let reason = format!(
                    "Stage 1: two hypotheses ({:.2} m, {:.2} m), {why} (candidate #{} of {}), through the NBV pose to the goal",
                    s1.ranked()[0].length_m,
                    s1.ranked()[1].length_m,
                    choice.rank + 1,
                    s1.candidates.len()
                );
                let choice = (**choice).clone();
                let to_nbv = ToNbv::new(s1, choice, req.goal.yaw, self.params.nbv_reached_driving);
                let plan = to_nbv.plan.clone();
                (State::ToNbv(Box::new(to_nbv)), plan, reason)
            }
            Stage1Result::Certain => (
                State::Replanning(Some(Box::new(s1))),
                shortest.poses.clone(),
                format!("Stage 1: hypothesis 1 ({:.2} m) crosses no unknown or uncertain cell, Stage 3", shortest.length_m),
            ),
            Stage1Result::SingleHypothesis => (
                State::Replanning(Some(Box::new(s1))),
                shortest.poses.clone(),
                format!("Stage 1: no second hypothesis exists, Stage 3 on hypothesis 1 ({:.2} m)", shortest.length_m),
            ),
            Stage1Result::NotWorth(w) => {
                let reason = match w {
                    Some(w) => format!(
                        "Stage 1: no look pays (best: expected saving {:.2} m, detour {:.2} m; P(hypothesis 1 blocked) = {:.2}), Stage 3 on hypothesis 1 ({:.2} m)",
                        w.saving_m(),
                        w.detour_m,
                        w.blocked,
                        shortest.length_m
                    ),
                    None => format!(
                        "Stage 1: no candidate shows hypothesis 1's uncertain cells, Stage 3 on hypothesis 1 ({:.2} m)",
                        shortest.length_m
                    ),
                };
                (
                    State::Replanning(Some(Box::new(s1))),
                    shortest.poses.clone(),
                    reason,
                )
            }
            Stage1Result::NoRelink => (
                State::Replanning(Some(Box::new(s1))),
                shortest.poses.clone(),
                "Stage 1: no candidate NBV pose relinks to both hypotheses, Stage 3 on the shortest".to_owned(),
            ),
        };
        let mut plan = plan;
        let reason = if cut_short.is_empty() {
            reason
        } else {
            format!(
                "{reason} (time budget of {} ms reached, cut short: {cut_short})",
                self.params.time_budget_ms
            )
        };
        if matches!(state, State::Replanning(_)) {
            // Heading to the goal: the plan ends with the goal's yaw, if any.
            if let (Some(last), Some(yaw)) = (plan.last_mut(), req.goal.yaw) {
                last.yaw = yaw;
            }
        }
        report.reason = reason;
        report.cut_short = self.state_cut_short(&state);
        self.state = state;
        Ok(plan)
    }

    fn stage2(
        &mut self,
        snap: &Snapshot,
        req: &PlanRequest,
        report: &mut Report,
        deadline: &Deadline,
    ) -> Result<Option<Vec<Pose2>>, PlanError> {
        let region = self.region(&req.goal);
        let settings = self.settings();
        let max_calls = self.params.nbv_max_calls;
        let position_tol = self.params.nbv_position_tolerance_m;
        let within = self.nbv_tolerances();
        let State::ToNbv(nbv) = &mut self.state else {
            return Ok(None);
        };
        nbv.calls += 1;
        describe_stage1(&nbv.stage1, report);
        let target = nbv.choice.pose;
        let robot = req.start;
        nbv.near |= robot.distance(&target) <= 2.0 * position_tol;
        let reach = if nbv.near {
            nbv.plan.len()
        } else {
            nbv.nbv_index + 1
        };
        nbv.progress = advance(&nbv.plan[..reach], nbv.progress, &robot);
        let progress = nbv.progress;
        let passed = nbv.near && progress > nbv.nbv_index && !within(&target, &robot, false);
        let blocked = nbv.plan[progress.min(nbv.nbv_index)..=nbv.nbv_index]
            .iter()
            .any(|p| snap.footprint.counts_at(&snap.classes, p.x, p.y).obstacle > 0);
        let why = if nbv.seen_stamp.is_some_and(|s| req.map_stamp >= s) {
            Some("map updated from within the NBV tolerances")
        } else if !nbv.views_reported && within(&target, &robot, true) {
            match nbv.arrived_stamp {
                None => {
                    nbv.arrived_stamp = Some(req.map_stamp);
                    None
                }
                Some(s) if req.map_stamp > s => Some("NBV reached and the map updated from it"),
                Some(_) => None,
            }
        } else if passed {
            Some("NBV pose passed without a map update within its tolerances")
        } else if blocked {
            Some("the common segment now collides")
        } else if nbv.calls > max_calls {
            Some("NBV not reached within nbv_max_calls")
        } else {
            None
        };
        let Some(why) = why else {
            let mut plan = vec![robot];
            plan.extend_from_slice(&nbv.plan[(progress + 1).min(nbv.plan.len() - 1)..]);
            report.reason = if progress >= nbv.nbv_index {
                "Stage 2: at the NBV pose, waiting for a map update taken from it".to_owned()
            } else {
                format!(
                    "Stage 2: through the NBV pose ({:.2} m away) to the goal",
                    robot.distance(&target)
                )
            };
            return Ok(Some(plan));
        };
        let t = Instant::now();
        // Each route starts at the NBV pose; the robot may be past it.
        let routes: Vec<Vec<Pose2>> = nbv
            .choice
            .routes
            .iter()
            .map(|r| r[advance(r, 0, &robot)..].to_vec())
            .collect();
        let decision = stage2::decide(
            snap,
            &mut self.astar,
            robot,
            &region,
            &routes,
            settings,
            deadline,
        );
        report.timings.decision_ms = ms(t);
        let nearest = match nbv.nearest_view {
            Some((d, yaw)) if nbv.seen_stamp.is_none() => {
                format!("; nearest view {d:.2} m and {:.0}° off", yaw.to_degrees())
            }
            _ => String::new(),
        };
        let reason = format!(
            "Stage 2 ({why}{nearest}): {}",
            decision.commitment.reason(decision.dropped)
        );
        let State::ToNbv(nbv) = std::mem::replace(&mut self.state, State::Fresh) else {
            return Ok(None);
        };
        self.state = State::Replanning(Some(Box::new(nbv.stage1)));
        report.stage = Stage::Replanning;
        report.reason = reason.clone();
        let route = match decision.commitment {
            Commitment::Safe { route, .. }
            | Commitment::Kept { route, .. }
            | Commitment::NewPath { route } => route,
            Commitment::Unreachable { .. } => return Err(PlanError::Unreachable(reason)),
        };
        report.hypotheses = vec![HypothesisReport::from(&route)];
        let mut plan = route.poses;
        if let (Some(last), Some(yaw)) = (plan.last_mut(), req.goal.yaw) {
            last.yaw = yaw;
        }
        Ok(Some(plan))
    }

    /// What the budget cut short in the Stage 1 now held in `state`.
    fn state_cut_short(&self, state: &State) -> Vec<String> {
        match state {
            State::ToNbv(n) => n.stage1.cut_short.clone(),
            State::Replanning(Some(s1)) => s1.cut_short.clone(),
            _ => Vec::new(),
        }
    }

    /// Whether pose `p` is within the NBV tolerances of `target` (position,
    /// and heading when `heading` is set).
    fn nbv_tolerances(&self) -> impl Fn(&Pose2, &Pose2, bool) -> bool {
        let (position, yaw) = (
            self.params.nbv_position_tolerance_m,
            self.params.nbv_yaw_tolerance_rad(),
        );
        move |target, p, heading| {
            p.distance(target) <= position && (!heading || angle_diff(p.yaw, target.yaw) <= yaw)
        }
    }

    fn stage3(
        &mut self,
        snap: &Snapshot,
        req: &PlanRequest,
        report: &mut Report,
    ) -> Result<Vec<Pose2>, PlanError> {
        if let State::Replanning(Some(s1)) = &self.state {
            describe_stage1(s1, report);
        }
        let t = Instant::now();
        let region = self.region(&req.goal);
        let path = stage3::replan(snap, &mut self.astar, req.start, &region, req.goal.yaw);
        report.timings.astar_ms = ms(t);
        let path = path.map_err(|f| search_error(f, &req.goal))?;
        report.reason = format!(
            "Stage 3: A* replanned ({:.2} m, {} U/N cells)",
            path.length_m,
            path.unsure_cells()
        );
        report.hypotheses = vec![HypothesisReport::from(&path)];
        Ok(path.poses)
    }
}

/// Ends a plan that stops in the goal region but short of the goal with the
/// goal pose itself, unless the goal's cell is an obstacle cell. A\* ends
/// on the goal whenever a pose there is valid; when it is not (the planning
/// footprint covers every cell the robot's disc touches, so a goal half a
/// metre from a wall can be one cell short of valid), the plan would end on
/// the region's rim and move_base's local planner would add its own goal
/// tolerance on top. The local planner, which checks the robot's true
/// shape against its costmap, takes the last few centimetres
/// (docs/DESIGN.md §17).
pub(crate) fn end_on_goal(
    snap: &Snapshot,
    mut plan: Vec<Pose2>,
    goal: &Goal,
    radius_m: f64,
) -> Vec<Pose2> {
    let Some(last) = plan.last().copied() else {
        return plan;
    };
    let off = last.distance_to(goal.x, goal.y);
    let g = snap.geometry();
    let goal_cell = g.cell_of(goal.x, goal.y).map(|(ix, iy)| g.index(ix, iy));
    let goal_free = goal_cell.is_some_and(|c| snap.classes.class(c) != CellClass::Obstacle);
    if off > 1e-9 && off <= radius_m && goal_free {
        let yaw = goal
            .yaw
            .unwrap_or_else(|| (goal.y - last.y).atan2(goal.x - last.x));
        plan.push(Pose2::new(goal.x, goal.y, yaw));
    }
    plan
}

/// Fills a report with what Stage 1 found.
fn describe_stage1(s1: &Stage1, report: &mut Report) {
    report.hypotheses = s1
        .ranked()
        .into_iter()
        .map(HypothesisReport::from)
        .collect();
    report.candidates = s1.candidates.iter().map(CandidateReport::from).collect();
    report.rrt_edges = s1
        .tree
        .as_ref()
        .map(|t| edges(&t.edges()))
        .unwrap_or_default();
    report.mask_cells = s1.hypotheses.mask.clone();
    if let Stage1Result::Nbv(c) = &s1.result {
        report.nbv = Some(NbvReport {
            pose: c.pose,
            score: c.score,
            rank: c.rank,
            segment: c.segment.clone(),
            worth: c.worth,
        });
        report.relink_edges = edges(&c.relinked.tree.edges());
    }
}

impl GlobalPlanner for NbvPlanner {
    fn plan(&mut self, map: &dyn OccupancyMap, req: &PlanRequest) -> Result<Planned, PlanError> {
        let t0 = Instant::now();
        let deadline = Deadline::after_ms(self.params.time_budget_ms);
        self.astar.limit(deadline.at(1.0));
        check_finite(req)?;
        let thresholds = Thresholds::Uncertainty {
            p_l: self.params.p_l,
            p_h: self.params.p_h,
        };
        let snap = snapshot(
            map,
            thresholds,
            &self.params,
            self.params.c_n,
            req,
            &deadline,
            &mut self.buffers,
        )?;
        let snapshot_ms = ms(t0);
        if self.goal != Some(req.goal) {
            self.goal = Some(req.goal);
            self.state = State::Fresh;
            self.epoch += 1;
        }
        let mut report = Report::new(self.stage(), "");
        report.cells = Some(cells_report(&snap));
        let region = self.region(&req.goal);
        let result = if region.contains(req.start.x, req.start.y) {
            report.reason = "goal region reached".into();
            let yaw = req.goal.yaw.unwrap_or(req.start.yaw);
            Ok(vec![req.start, Pose2::new(req.goal.x, req.goal.y, yaw)])
        } else {
            match self.state {
                State::Fresh => self.run_stage1(&snap, req, &mut report, &deadline),
                State::ToNbv(_) => match self.stage2(&snap, req, &mut report, &deadline) {
                    Ok(Some(plan)) => Ok(plan),
                    Ok(None) => self.stage3(&snap, req, &mut report),
                    Err(e) => Err(e),
                },
                State::Replanning(_) => self.stage3(&snap, req, &mut report),
            }
        };
        report.stage = self.stage();
        report.timings.snapshot_ms = snapshot_ms;
        report.timings.total_ms = ms(t0);
        if let Err(e) = &result {
            report.reason = e.to_string();
            if let PlanError::TimeBudget(step) = e {
                report.cut_short.push(step.clone());
            }
        }
        self.report = Some(report);
        let planned = result.map(|plan| Planned {
            plan: end_on_goal(&snap, plan, &req.goal, self.params.goal_tolerance_m),
            stage: self.stage(),
        });
        self.buffers.recycle(snap);
        planned
    }

    fn last_report(&self) -> Option<&Report> {
        self.report.as_ref()
    }

    fn reset(&mut self) {
        self.goal = None;
        self.state = State::Fresh;
        self.report = None;
    }

    fn params(&self) -> &Params {
        &self.params
    }

    fn observe(&mut self, view: MapView) {
        let within = self.nbv_tolerances();
        if let State::ToNbv(nbv) = &mut self.state {
            nbv.views_reported = true;
            let target = nbv.choice.pose;
            let off = (
                view.pose.distance(&target),
                angle_diff(view.pose.yaw, target.yaw),
            );
            if nbv.nearest_view.is_none_or(|(d, _)| off.0 < d) {
                nbv.nearest_view = Some(off);
            }
            nbv.near |= off.0 <= 2.0 * self.params.nbv_position_tolerance_m;
            if nbv.seen_stamp.is_none() && within(&nbv.choice.pose, &view.pose, true) {
                nbv.seen_stamp = Some(view.stamp);
            }
        }
    }
}

/// Timings helper for other planners.
pub(crate) fn timings(snapshot_ms: f64, astar_ms: f64, total_ms: f64) -> Timings {
    Timings {
        snapshot_ms,
        astar_ms,
        total_ms,
        ..Timings::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(from: (f64, f64), to: (f64, f64), n: usize) -> Vec<Pose2> {
        let yaw = (to.1 - from.1).atan2(to.0 - from.0);
        (0..=n)
            .map(|i| {
                let t = i as f64 / n as f64;
                Pose2::new(
                    from.0 + t * (to.0 - from.0),
                    from.1 + t * (to.1 - from.1),
                    yaw,
                )
            })
            .collect()
    }

    #[test]
    fn a_driving_robot_continues_along_the_route_in_front_of_the_nbv_pose() {
        // NBV pose at the origin facing +y; the shorter route doubles back
        // (a dead end seen from its mouth), the longer one carries on.
        let nbv = Pose2::new(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        let mut back = line((0.0, 0.0), (0.0, 0.2), 2);
        back.extend(line((0.0, 0.2), (1.0, -2.0), 10).into_iter().skip(1));
        let ahead = line((0.0, 0.0), (0.5, 6.0), 30);
        let routes = vec![back, ahead];
        assert!(!leaves_forward(&routes[0], &nbv));
        assert!(leaves_forward(&routes[1], &nbv));
        assert_eq!(continuation(&routes, &nbv, true), Some(&routes[1]));
        // As in the paper, the plan follows the shortest hypothesis.
        assert_eq!(continuation(&routes, &nbv, false), Some(&routes[0]));
        // With no route in front, the shortest it is.
        assert_eq!(continuation(&routes[..1], &nbv, true), Some(&routes[0]));
        // A turn on the spot at the NBV pose is not doubling back.
        let mut turn = vec![nbv, Pose2::new(0.0, 0.0, 1.0)];
        turn.extend(line((0.0, 0.0), (2.0, 2.0), 10).into_iter().skip(1));
        assert!(leaves_forward(&turn, &nbv));
    }
}
