//! The stateful NBV planner that move_base drives (READING-THE-PAPER.md,
//! point 15): each call takes the current map, the robot pose and the goal
//! and returns a plan; the three stages are a state machine across calls,
//! reset by a new goal.
//!
//! | state        | on a call                                                        |
//! |--------------|------------------------------------------------------------------|
//! | fresh goal   | Stage 1; → Stage 2 with an NBV pose, else → Stage 3              |
//! | Stage 2      | follow the common segment; at the NBV pose (tolerances) wait for  |
//! |              | a map update taken there, then commit (Stage 2 rule) → Stage 3   |
//! | Stage 3      | A\* with U free, every call                                       |
//!
//! Stage 2 also decides early when the remaining segment collides with a
//! newly seen obstacle, or after `nbv_max_calls` calls without arriving.

use crate::astar::{AStar, GoalRegion, SearchFailure};
use crate::cells::Thresholds;
use crate::geometry::{angle_diff, Pose2};
use crate::hypotheses::HypothesisSettings;
use crate::map::OccupancyMap;
use crate::params::{ParamError, Params};
use crate::report::{
    edges, CandidateReport, CellsReport, HypothesisReport, NbvReport, Report, Stage, Timings,
};
use crate::snapshot::Snapshot;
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
    }
}

pub(crate) fn cells_report(snap: &Snapshot) -> Arc<CellsReport> {
    Arc::new(CellsReport {
        geometry: *snap.geometry(),
        classes: snap.classes.classes().to_vec(),
    })
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// Stage 2's progress towards the NBV pose.
#[derive(Debug, Clone)]
struct ToNbv {
    stage1: Stage1,
    choice: NbvChoice,
    calls: u32,
    /// Index of the segment pose the robot was last closest to.
    progress: usize,
    /// Map stamp seen on the first call at the NBV pose.
    arrived_stamp: Option<u64>,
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
    ) -> Result<Vec<Pose2>, PlanError> {
        let region = self.region(&req.goal);
        let s1 = stage1::run(
            snap,
            &mut self.astar,
            req.start,
            &region,
            &self.params,
            self.epoch,
        )
        .map_err(|f| search_error(f, &req.goal))?;
        let t = &s1.timings;
        report.timings.hypotheses_ms = t.hypotheses_ms;
        report.timings.rrt_ms = t.rrt_ms;
        report.timings.objective_ms = t.objective_ms;
        report.timings.relink_ms = t.relink_ms;
        describe_stage1(&s1, report);
        let shortest = s1.ranked()[0].clone();
        let budget_hit = s1.budget_hit;
        let (state, plan, reason) = match &s1.result {
            Stage1Result::Nbv(choice) => {
                let plan = choice.segment.clone();
                let reason = format!(
                    "Stage 1: two hypotheses ({:.2} m, {:.2} m), NBV J = {:.3} (candidate #{} of {}), following the common segment",
                    s1.ranked()[0].length_m,
                    s1.ranked()[1].length_m,
                    choice.score.j,
                    choice.rank + 1,
                    s1.candidates.len()
                );
                let to_nbv = ToNbv { choice: (**choice).clone(), stage1: s1, calls: 0, progress: 0, arrived_stamp: None };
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
            Stage1Result::NoRelink => (
                State::Replanning(Some(Box::new(s1))),
                shortest.poses.clone(),
                "Stage 1: no candidate NBV pose relinks to both hypotheses, Stage 3 on the shortest".to_owned(),
            ),
        };
        let mut plan = plan;
        let reason = if budget_hit {
            format!(
                "{reason} (time budget of {} ms reached: search cut short)",
                self.params.time_budget_ms
            )
        } else {
            reason
        };
        if matches!(state, State::Replanning(_)) {
            // Heading to the goal: the plan ends with the goal's yaw, if any.
            if let (Some(last), Some(yaw)) = (plan.last_mut(), req.goal.yaw) {
                last.yaw = yaw;
            }
        }
        report.reason = reason;
        self.state = state;
        Ok(plan)
    }

    fn stage2(
        &mut self,
        snap: &Snapshot,
        req: &PlanRequest,
        report: &mut Report,
    ) -> Result<Option<Vec<Pose2>>, PlanError> {
        let region = self.region(&req.goal);
        let settings = self.settings();
        let (position_tol, yaw_tol, max_calls) = (
            self.params.nbv_position_tolerance_m,
            self.params.nbv_yaw_tolerance_rad(),
            self.params.nbv_max_calls,
        );
        let State::ToNbv(nbv) = &mut self.state else {
            return Ok(None);
        };
        nbv.calls += 1;
        describe_stage1(&nbv.stage1, report);
        let target = nbv.choice.pose;
        let robot = req.start;
        let arrived =
            robot.distance(&target) <= position_tol && angle_diff(robot.yaw, target.yaw) <= yaw_tol;
        // Progress along the segment: nearest pose at or after the last one.
        let seg = &nbv.choice.segment;
        let progress = (nbv.progress..seg.len())
            .min_by(|&a, &b| robot.distance(&seg[a]).total_cmp(&robot.distance(&seg[b])))
            .unwrap_or(nbv.progress);
        nbv.progress = progress;
        let blocked = seg[progress..]
            .iter()
            .any(|p| snap.footprint.counts_at(&snap.classes, p.x, p.y).obstacle > 0);
        let why = if arrived {
            match nbv.arrived_stamp {
                None => {
                    nbv.arrived_stamp = Some(req.map_stamp);
                    None
                }
                Some(s) if req.map_stamp > s => Some("NBV reached and the map updated from it"),
                Some(_) => None,
            }
        } else if blocked {
            Some("the common segment now collides")
        } else if nbv.calls > max_calls {
            Some("NBV not reached within nbv_max_calls")
        } else {
            None
        };
        let Some(why) = why else {
            let mut plan = vec![robot];
            if arrived {
                plan.push(target);
                report.reason =
                    "Stage 2: at the NBV pose, waiting for a map update taken from it".into();
            } else {
                plan.extend_from_slice(&seg[(progress + 1).min(seg.len() - 1)..]);
                report.reason = format!(
                    "Stage 2: following the common segment to the NBV pose ({:.2} m away)",
                    robot.distance(&target)
                );
            }
            return Ok(Some(plan));
        };
        let t = Instant::now();
        let decision = stage2::decide(
            snap,
            &mut self.astar,
            robot,
            &region,
            &nbv.choice.routes,
            settings,
        );
        report.timings.decision_ms = ms(t);
        let reason = format!(
            "Stage 2 ({why}): {}",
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
        });
        report.relink_edges = edges(&c.relinked.tree.edges());
    }
}

impl GlobalPlanner for NbvPlanner {
    fn plan(&mut self, map: &dyn OccupancyMap, req: &PlanRequest) -> Result<Planned, PlanError> {
        let t0 = Instant::now();
        check_finite(req)?;
        let snap = Snapshot::new(
            map,
            Thresholds::Uncertainty {
                p_l: self.params.p_l,
                p_h: self.params.p_h,
            },
            self.params.footprint_radius_m,
            self.params.c_n,
            Some((req.start.x, req.start.y)),
        )
        .map_err(PlanError::InvalidMap)?;
        check_request(&snap, req)?;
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
                State::Fresh => self.run_stage1(&snap, req, &mut report),
                State::ToNbv(_) => match self.stage2(&snap, req, &mut report) {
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
        }
        self.report = Some(report);
        result.map(|plan| Planned {
            plan,
            stage: self.stage(),
        })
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
