//! The stateful NBV planner that move_base drives (docs/DESIGN.md §15):
//! each call takes the current map, the robot pose and the goal
//! and returns a plan; the three stages are a state machine across calls,
//! reset by a new goal.
//!
//! | state        | on a call                                                        |
//! |--------------|------------------------------------------------------------------|
//! | fresh goal   | Stage 1; → Stage 2 with an NBV pose (nbv-opt: or a pose on       |
//! |              | hypothesis 1 where no look pays), else → Stage 3                 |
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
use crate::budget::{elapsed_ms, CancelToken, Deadline, OutOfTime};
use crate::cells::{CellClass, Thresholds};
use crate::clearance::keep_clearance;
use crate::geometry::{path_length, Pose2};
use crate::hypotheses::{Hypothesis, HypothesisSettings};
use crate::map::OccupancyMap;
use crate::params::{ParamError, Params, Variant};
use crate::report::{
    edges, CandidateReport, CellsReport, HypothesisReport, NbvReport, Outcome, Report, Stage,
    Timings,
};
use crate::snapshot::{Buffers, Snapshot, SnapshotError};
use crate::stage1::{self, Stage1, Stage1Result};
use crate::stage2::{self, Approach, Commitment, Step, Tolerances};
use crate::stage3::{self, Way};
use crate::unresolved::Unresolved;
use std::sync::Arc;
use std::time::Instant;

/// The goal of a planning request.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Goal {
    /// Goal position, x (m).
    pub x: f64,
    /// Goal position, y (m).
    pub y: f64,
    /// Heading wanted at the goal, if any (the last plan pose gets it).
    pub yaw: Option<f64>,
}

/// One planning call's inputs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanRequest {
    /// The robot's current pose, in the map's frame.
    pub start: Pose2,
    /// The goal.
    pub goal: Goal,
    /// Increases whenever the map has been updated with new measurements
    /// (e.g. the map message's sequence number). Stage 2 waits for an
    /// update after arriving at the NBV pose.
    pub map_stamp: u64,
    /// The caller's goal tolerance (m): the goal region's radius is the
    /// larger of this and the parameter `goal_tolerance_m`, so a caller
    /// that accepts ending farther from an obstructed goal (Move Base
    /// Flex's `tolerance`) gets a plan where the parameter alone would
    /// give `GoalBlocked`. 0: the parameter's.
    pub tolerance_m: f64,
}

impl PlanRequest {
    /// The radius of the goal region for this request (m).
    pub fn goal_radius_m(&self, params: &Params) -> f64 {
        params.goal_tolerance_m.max(self.tolerance_m)
    }
}

/// A map update and where the robot was when its measurements were taken
/// (the pose of the robot's base in the map frame at the update's time).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapView {
    /// The [`PlanRequest::map_stamp`] of the first map that includes the update.
    pub stamp: u64,
    /// The pose.
    pub pose: Pose2,
}

/// A successful call.
#[derive(Debug, Clone, PartialEq)]
pub struct Planned {
    /// Poses with headings, from the robot's position on.
    pub plan: Vec<Pose2>,
    /// The stage the planner is in after the call.
    pub stage: Stage,
}

/// A failed call. Nothing in the planner's state changes on `InvalidInput`
/// or `InvalidMap`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    #[error("invalid input: {0}")]
    /// A malformed request (a pose or a tolerance not finite).
    InvalidInput(String),
    /// The start or the goal lies outside the map.
    #[error("off the map: {0}")]
    OffMap(String),
    #[error("invalid map: {0}")]
    /// The map cannot be planned on.
    InvalidMap(String),
    #[error("goal blocked: {0}")]
    /// No valid pose in the goal region.
    GoalBlocked(String),
    #[error("goal unreachable: {0}")]
    /// No path to the goal, even with unknown and uncertain space free.
    Unreachable(String),
    /// The call's `time_budget_ms` ran out before a step without which
    /// there is no plan (named) was done.
    #[error("time budget reached: {0}")]
    TimeBudget(String),
    /// The call's [`CancelToken`] was raised while it ran. The planner's
    /// state (goal, stage, report) is as it was before the call.
    #[error("cancelled")]
    Cancelled,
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
    /// From now on a call stops as soon as `token` is raised (None: calls
    /// cannot be cancelled). The caller lowers the token before a call.
    fn set_cancel(&mut self, token: Option<CancelToken>);
    /// Notes that the map was updated from `view` (see [`MapView`]). Call it
    /// for every update, before the plan call that uses the updated map.
    fn observe(&mut self, _view: MapView) {}
    /// The parameters the planner runs with.
    fn params(&self) -> &Params;
}

/// Checks a request against the map; shared by both planners.
pub(crate) fn check_request(snap: &Snapshot, req: &PlanRequest) -> Result<(), PlanError> {
    let g = snap.geometry();
    let [x0, y0, x1, y1] = g.bounds();
    if !g.contains(req.start.x, req.start.y) {
        return Err(PlanError::OffMap(format!(
            "start ({:.2}, {:.2}) is off the map [{x0:.2}, {y0:.2}] – [{x1:.2}, {y1:.2}]",
            req.start.x, req.start.y
        )));
    }
    if !g.contains(req.goal.x, req.goal.y) {
        return Err(PlanError::OffMap(format!(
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
    if !(req.tolerance_m.is_finite() && req.tolerance_m >= 0.0) {
        return Err(PlanError::InvalidInput(format!(
            "goal tolerance is not a finite length >= 0: {}",
            req.tolerance_m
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
            "no path to ({:.2}, {:.2}) even with unknown and uncertain space free",
            goal.x, goal.y
        )),
        SearchFailure::StartOffGrid => PlanError::OffMap("start is off the map".into()),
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

#[derive(Debug, Clone)]
enum State {
    /// A goal without a Stage 1 yet.
    Fresh,
    ToNbv(Box<Approach>),
    /// Stage 3; the Stage-1 results are kept for display.
    Replanning(Option<Box<Stage1>>),
}

impl State {
    /// What the budget cut short in the Stage 1 this state holds.
    fn cut_short(&self) -> Vec<String> {
        match self {
            State::ToNbv(n) => n.stage1.cut_short.clone(),
            State::Replanning(Some(s1)) => s1.cut_short.clone(),
            _ => Vec::new(),
        }
    }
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
    cancel: Option<CancelToken>,
    /// The cells no look resolves (kept across goals: they are the map's).
    unresolved: Unresolved,
    /// nbv-opt: the way Stage 3 keeps to until its block is seen from near.
    way: Option<Way>,
}

impl NbvPlanner {
    /// An NBV planner; the parameters are validated first.
    ///
    /// A wall between the robot (S) and the goal (G) with a way through
    /// unknown cells (`?`) right above the robot and a known-free one far to
    /// the right: the paper's planner takes a look at the unknown gap
    /// (Stage 2); nbv-opt, which sees the gap in plain sight of the robot,
    /// pays for no detour: it heads for the gap along hypothesis 1 and
    /// decides on the way, where the gap comes into view from near (Stage
    /// 2 with a pose on hypothesis 1, outcome `not_worth`).
    ///
    /// ```
    /// use nbv_core::{DenseGrid, GlobalPlanner, Goal, NbvPlanner, Outcome, Params, PlanRequest, Pose2, Stage, Variant};
    /// let rows = [
    ///     "########################",
    ///     "#..........G...........#",
    ///     "#......................#",
    ///     "#......................#",
    ///     "#......................#",
    ///     "#......................#",
    ///     "########???#########...#",
    ///     "#......................#",
    ///     "#......................#",
    ///     "#......................#",
    ///     "#......................#",
    ///     "#......................#",
    ///     "#..........S...........#",
    ///     "#......................#",
    ///     "########################",
    /// ];
    /// let map = DenseGrid::from_ascii(&rows.join("\n"), 0.25).unwrap();
    /// let (sx, sy) = map.marks[&'S'];
    /// let (gx, gy) = map.marks[&'G'];
    /// let req = PlanRequest {
    ///     start: Pose2::new(sx, sy, std::f64::consts::FRAC_PI_2),
    ///     goal: Goal { x: gx, y: gy, yaw: None },
    ///     map_stamp: 0,
    ///     tolerance_m: 0.0,
    /// };
    /// let mut paper = NbvPlanner::new(Params::default()).unwrap();
    /// assert_eq!(paper.plan(&map.grid, &req).unwrap().stage, Stage::NavigateToNbv);
    /// let mut opt = NbvPlanner::new(Params { variant: Variant::Opt, ..Params::default() }).unwrap();
    /// assert_eq!(opt.plan(&map.grid, &req).unwrap().stage, Stage::NavigateToNbv);
    /// assert_eq!(opt.last_report().unwrap().outcome, Outcome::NotWorth);
    /// // Both report what they decided, with the fields behind the reason.
    /// assert!(opt.last_report().unwrap().hypotheses.len() == 2);
    /// ```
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
            cancel: None,
            unresolved: Unresolved::default(),
            way: None,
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
        HypothesisSettings::from_params(&self.params)
    }

    fn region(&self, req: &PlanRequest) -> GoalRegion {
        GoalRegion {
            x: req.goal.x,
            y: req.goal.y,
            radius_m: req.goal_radius_m(&self.params),
        }
    }

    fn run_stage1(
        &mut self,
        snap: &Snapshot,
        req: &PlanRequest,
        report: &mut Report,
        deadline: &Deadline,
    ) -> Result<Vec<Pose2>, PlanError> {
        let region = self.region(req);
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
        let outcome = match &s1.result {
            // No look off the way pays, and hypothesis 1 is driven blind
            // to where it comes into view from near.
            Stage1Result::Nbv(c) if c.on_route => Outcome::NotWorth,
            Stage1Result::Nbv(_) => Outcome::Nbv,
            Stage1Result::Certain => Outcome::Certain,
            Stage1Result::SingleHypothesis => Outcome::SingleHypothesis,
            Stage1Result::NoRelink => Outcome::NoRelink,
            Stage1Result::NotWorth(_) => Outcome::NotWorth,
        };
        let (state, plan, reason) = match &s1.result {
            Stage1Result::Nbv(choice) => {
                let reason = if choice.on_route {
                    let best = match &choice.worth {
                        Some(w) => best_look(w),
                        None => "no candidate shows hypothesis 1's uncertain cells".to_owned(),
                    };
                    format!(
                        "Stage 1: no look off the way pays ({best}); along hypothesis 1 ({:.2} m) to where it comes into view from near, {:.2} m ahead, and decide there",
                        shortest.length_m,
                        path_length(&choice.segment)
                    )
                } else {
                    let why = match &choice.worth {
                        None => format!("NBV J = {:.3}", choice.score.j),
                        Some(w) => format!(
                            "the look pays: expected saving {:.2} m > detour {:.2} m",
                            w.saving_m(),
                            w.detour_m
                        ),
                    };
                    let lengths: Vec<String> = s1
                        .ranked()
                        .iter()
                        .map(|h| format!("{:.2} m", h.length_m))
                        .collect();
                    format!(
                        "Stage 1: {} hypotheses ({}), {why} (candidate #{} of {}), through the NBV pose to the goal",
                        count_word(lengths.len()),
                        lengths.join(", "),
                        choice.rank + 1,
                        s1.candidates.len()
                    )
                };
                let choice = (**choice).clone();
                let to_nbv = Approach::new(s1, choice, req.goal.yaw, self.params.nbv_reached_driving);
                let plan = to_nbv.plan().to_vec();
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
                        "Stage 1: no look pays ({}), Stage 3 on hypothesis 1 ({:.2} m)",
                        best_look(w),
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
            self.way = self.keeps_way().then(|| Way::new(plan.clone()));
            // Heading to the goal: the plan ends with the goal's yaw, if any.
            if let (Some(last), Some(yaw)) = (plan.last_mut(), req.goal.yaw) {
                last.yaw = yaw;
            }
        }
        report.reason = reason;
        report.outcome = outcome;
        report.cut_short = state.cut_short();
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
        let mut approach = match std::mem::replace(&mut self.state, State::Fresh) {
            State::ToNbv(a) => a,
            other => {
                self.state = other;
                return Ok(None);
            }
        };
        describe_stage1(&approach.stage1, report);
        let robot = req.start;
        let tolerances = self.tolerances();
        let trigger = match approach.step(
            snap,
            robot,
            req.map_stamp,
            &tolerances,
            self.params.nbv_max_calls,
        ) {
            Step::Follow { plan, at_nbv } => {
                report.outcome = if at_nbv {
                    Outcome::AtNbv
                } else {
                    Outcome::ToNbv
                };
                report.reason = if at_nbv {
                    "Stage 2: at the NBV pose, waiting for a map update taken from it".to_owned()
                } else {
                    format!(
                        "Stage 2: through the NBV pose ({:.2} m away) to the goal",
                        robot.distance(&approach.choice.pose)
                    )
                };
                self.state = State::ToNbv(approach);
                return Ok(Some(plan));
            }
            Step::Decide(trigger) => trigger,
        };
        let t = Instant::now();
        let region = self.region(req);
        let settings = self.settings();
        // nbv-opt moves a colliding route within its way before dropping
        // it, by at most the distance within which a pose counts as on a
        // hypothesis; the paper's planner drops it.
        let keep_way =
            (self.params.variant == Variant::Opt).then_some(self.params.relink_tolerance_m);
        let routes = approach.routes_from(&robot);
        let decision = stage2::decide(
            snap,
            &mut self.astar,
            robot,
            &region,
            &routes,
            settings,
            keep_way,
            deadline,
        );
        report.timings.decision_ms = elapsed_ms(t);
        report.outcome = Outcome::Committed;
        report.trigger = Some(trigger);
        let reason = format!(
            "Stage 2 ({}{}): {}",
            trigger.text(),
            approach.nearest_view_note(),
            decision.commitment.reason(decision.dropped)
        );
        self.state = State::Replanning(Some(Box::new(approach.stage1)));
        report.stage = Stage::Replanning;
        // nbv-opt: a hypothesis dropped on cells seen only from afar is
        // kept as Stage 3 keeps its way, until they are seen from near.
        let held = match &decision.commitment {
            Commitment::Kept { route, .. } | Commitment::NewPath { route } if self.keeps_way() => {
                routes
                    .iter()
                    .filter_map(|r| {
                        let mut way = Way::new(r.clone());
                        let hold = way.hold(snap, robot, route.length_m, &self.params)?;
                        Some((way, hold, route.length_m))
                    })
                    .min_by(|a, b| a.1.way_m.total_cmp(&b.1.way_m))
            }
            _ => None,
        };
        if let Some((way, hold, alternative_m)) = held {
            report.reason = format!("{reason}; {}", hold.reason(alternative_m));
            report.hypotheses = vec![HypothesisReport::from(&Hypothesis::from_poses(
                snap,
                hold.plan.clone(),
            ))];
            self.way = Some(way);
            return Ok(Some(hold.plan));
        }
        report.reason = reason.clone();
        let route = match decision.commitment {
            Commitment::Safe { route, .. }
            | Commitment::Kept { route, .. }
            | Commitment::NewPath { route } => route,
            // Out of time is not proof of anything: say which it was.
            Commitment::Unreachable {
                failure: SearchFailure::OutOfTime,
            } => return Err(PlanError::TimeBudget(reason)),
            Commitment::Unreachable { .. } => return Err(PlanError::Unreachable(reason)),
        };
        report.hypotheses = vec![HypothesisReport::from(&route)];
        self.way = self.keeps_way().then(|| Way::new(route.poses.clone()));
        let mut plan = route.poses;
        if let (Some(last), Some(yaw)) = (plan.last_mut(), req.goal.yaw) {
            last.yaw = yaw;
        }
        Ok(Some(plan))
    }

    /// Whether Stage 3 keeps to its way until it sees a block from near
    /// (nbv-opt; the paper's Stage 3 takes A\*'s path every call).
    fn keeps_way(&self) -> bool {
        self.params.variant == Variant::Opt
    }

    fn tolerances(&self) -> Tolerances {
        Tolerances {
            position_m: self.params.nbv_position_tolerance_m,
            yaw_rad: self.params.nbv_yaw_tolerance_rad(),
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
        let region = self.region(req);
        let path = stage3::replan(snap, &mut self.astar, req.start, &region, req.goal.yaw);
        report.timings.astar_ms = elapsed_ms(t);
        let path = path.map_err(|f| search_error(f, &req.goal))?;
        report.outcome = Outcome::Replanned;
        if let Some(hold) = self
            .way
            .as_mut()
            .and_then(|w| w.hold(snap, req.start, path.length_m, &self.params))
        {
            report.outcome = Outcome::KeptWay;
            report.reason = format!("Stage 3: {}", hold.reason(path.length_m));
            report.hypotheses = vec![HypothesisReport::from(&Hypothesis::from_poses(
                snap,
                hold.plan.clone(),
            ))];
            return Ok(hold.plan);
        }
        if self.keeps_way() {
            self.way = Some(Way::new(path.poses.clone()));
        }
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
/// (docs/DESIGN.md §17). "In the goal region" is A\*'s own test, by the
/// cell the last pose stands in: a robot already in a region cell gets a
/// plan of its own pose alone, which can lie just outside the radius.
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
    let region = GoalRegion {
        x: goal.x,
        y: goal.y,
        radius_m,
    };
    let in_region = off <= radius_m
        || g.cell_of(last.x, last.y).is_some_and(|(ix, iy)| {
            let (cx, cy) = g.center(ix, iy);
            region.contains(cx, cy) || goal_cell == Some(g.index(ix, iy))
        });
    if off > 1e-9 && in_region && goal_free {
        let yaw = goal
            .yaw
            .unwrap_or_else(|| (goal.y - last.y).atan2(goal.x - last.x));
        plan.push(Pose2::new(goal.x, goal.y, yaw));
    }
    plan
}

/// nbv-opt's best look when none pays, as the reasons spell it.
fn best_look(w: &crate::worth::Worth) -> String {
    format!(
        "best: expected saving {:.2} m, detour {:.2} m; P(hypothesis 1 blocked) = {:.2}",
        w.saving_m(),
        w.detour_m,
        w.blocked
    )
}

/// A small count as a word, as the reasons spell them.
fn count_word(n: usize) -> String {
    ["zero", "one", "two", "three", "four", "five", "six"]
        .get(n)
        .map_or_else(|| n.to_string(), |w| (*w).to_string())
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

impl NbvPlanner {
    fn plan_within(
        &mut self,
        map: &dyn OccupancyMap,
        req: &PlanRequest,
        deadline: &Deadline,
    ) -> Result<Planned, PlanError> {
        let t0 = Instant::now();
        self.astar.limit(deadline.until(1.0));
        check_finite(req)?;
        let thresholds = Thresholds::Uncertainty {
            p_l: self.params.p_l,
            p_h: self.params.p_h,
        };
        let mut snap = snapshot(
            map,
            thresholds,
            &self.params,
            self.params.c_n,
            req,
            deadline,
            &mut self.buffers,
        )?;
        self.unresolved
            .update(map, &snap.classes, req.map_stamp, req.start, &self.params);
        let unresolved = self.unresolved.cells(&snap, req.start, &self.params);
        snap.forbid_centres(&unresolved);
        let snapshot_ms = elapsed_ms(t0);
        if self.goal != Some(req.goal) {
            self.goal = Some(req.goal);
            self.state = State::Fresh;
            self.way = None;
            self.epoch += 1;
        }
        let mut report = Report::new(self.stage(), "");
        report.cells = Some(cells_report(&snap));
        let region = self.region(req);
        let result = if region.contains(req.start.x, req.start.y) {
            report.reason = "goal region reached".into();
            report.outcome = Outcome::GoalReached;
            let yaw = req.goal.yaw.unwrap_or(req.start.yaw);
            Ok(vec![req.start, Pose2::new(req.goal.x, req.goal.y, yaw)])
        } else {
            match self.state {
                State::Fresh => self.run_stage1(&snap, req, &mut report, deadline),
                State::ToNbv(_) => match self.stage2(&snap, req, &mut report, deadline) {
                    Ok(Some(plan)) => Ok(plan),
                    Ok(None) => self.stage3(&snap, req, &mut report),
                    Err(e) => Err(e),
                },
                State::Replanning(_) => self.stage3(&snap, req, &mut report),
            }
        };
        // Say so when cells no look resolves closed a way (§38): the map
        // shows them uncertain, and "unreachable" would otherwise seem to
        // contradict §36's rule.
        let result = result.map_err(|e| match e {
            PlanError::Unreachable(m) if !unresolved.is_empty() => PlanError::Unreachable(format!(
                "{m}; {} uncertain cell(s) that {} looks from near left uncertain hold a surface",
                unresolved.len(),
                self.params.unresolved_looks
            )),
            e => e,
        });
        report.stage = self.stage();
        report.timings.snapshot_ms = snapshot_ms;
        report.timings.total_ms = elapsed_ms(t0);
        if let Err(e) = &result {
            report.outcome = Outcome::Failed;
            report.reason = e.to_string();
            if let PlanError::TimeBudget(step) = e {
                report.cut_short.push(step.clone());
            }
        }
        // The NBV pose is where the view was scored from: the plan passes
        // it exactly, whatever clearance it keeps elsewhere.
        let fixed: Vec<Pose2> = match &self.state {
            State::ToNbv(approach) => vec![approach.choice.pose],
            _ => Vec::new(),
        };
        let t = Instant::now();
        let planned = result.map(|plan| {
            let plan = end_on_goal(&snap, plan, &req.goal, req.goal_radius_m(&self.params));
            Planned {
                plan: keep_clearance(
                    &snap,
                    plan,
                    &fixed,
                    self.params.plan_clearance_m,
                    &deadline.until(1.0),
                ),
                stage: self.stage(),
            }
        });
        report.timings.clearance_ms = elapsed_ms(t);
        report.timings.total_ms = elapsed_ms(t0);
        self.report = Some(report);
        self.buffers.recycle(snap);
        planned
    }
}

impl GlobalPlanner for NbvPlanner {
    fn plan(&mut self, map: &dyn OccupancyMap, req: &PlanRequest) -> Result<Planned, PlanError> {
        let deadline =
            Deadline::after_ms(self.params.time_budget_ms).cancellable(self.cancel.clone());
        // A cancellable call may have to be undone: keep what it can change.
        // (A copy of the stage's state per call, paid only by callers that
        // can cancel.)
        let before = self.cancel.as_ref().map(|_| {
            (
                self.goal,
                self.state.clone(),
                self.epoch,
                self.report.clone(),
                self.way.clone(),
            )
        });
        let result = self.plan_within(map, req, &deadline);
        if deadline.cancelled() {
            if let Some((goal, state, epoch, report, way)) = before {
                (self.goal, self.state, self.epoch, self.report, self.way) =
                    (goal, state, epoch, report, way);
            }
            return Err(PlanError::Cancelled);
        }
        result
    }

    fn set_cancel(&mut self, token: Option<CancelToken>) {
        self.cancel = token;
    }

    fn last_report(&self) -> Option<&Report> {
        self.report.as_ref()
    }

    fn reset(&mut self) {
        self.goal = None;
        self.state = State::Fresh;
        self.way = None;
        self.report = None;
    }

    fn params(&self) -> &Params {
        &self.params
    }

    fn observe(&mut self, view: MapView) {
        self.unresolved.observe(view);
        let tolerances = self.tolerances();
        if let State::ToNbv(approach) = &mut self.state {
            approach.observe(view, &tolerances);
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
