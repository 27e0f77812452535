//! The traditional planner of Sec. III and V-C, the paper's baseline: one
//! threshold (0.3) turns every measured cell into O or F, unknown space is
//! free, and A\* with the same footprint replans from scratch every call.
//! B3.5 and B7 are this planner on maps built with 3.5 m and 7 m ranges.

use crate::astar::AStar;
use crate::astar::GoalRegion;
use crate::budget::{elapsed_ms, CancelToken, Deadline};
use crate::cells::Thresholds;
use crate::clearance::keep_clearance;
use crate::map::OccupancyMap;
use crate::params::{ParamError, Params};
use crate::planner::{
    cells_report, check_finite, end_on_goal, search_error, snapshot, timings, GlobalPlanner,
    PlanError, PlanRequest, Planned,
};
use crate::report::{HypothesisReport, Outcome, Report, Stage};
use crate::snapshot::Buffers;
use crate::stage3;
use std::time::Instant;

/// The single-threshold A\* planner.
#[derive(Debug)]
pub struct ThresholdPlanner {
    params: Params,
    astar: AStar,
    /// Allocations reused from call to call.
    buffers: Buffers,
    report: Option<Report>,
    cancel: Option<CancelToken>,
}

impl ThresholdPlanner {
    /// A baseline planner; the parameters are validated first.
    ///
    /// It treats unknown cells as free and anything at or above the
    /// threshold (0.3) as an obstacle, so it goes straight through the
    /// unknown gap:
    ///
    /// ```
    /// use nbv_core::{DenseGrid, GlobalPlanner, Goal, Params, PlanRequest, Pose2, ThresholdPlanner};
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
    /// let mut planner = ThresholdPlanner::new(Params::default()).unwrap();
    /// let plan = planner.plan(&map.grid, &req).unwrap().plan;
    /// let length: f64 = plan.windows(2).map(|w| w[0].distance(&w[1])).sum();
    /// assert!(length < 4.0, "{length}"); // up through the gap, not round by the right
    /// ```
    pub fn new(params: Params) -> Result<Self, ParamError> {
        params.validate()?;
        Ok(Self {
            params,
            astar: AStar::new(),
            buffers: Buffers::default(),
            report: None,
            cancel: None,
        })
    }
}

impl ThresholdPlanner {
    fn plan_within(
        &mut self,
        map: &dyn OccupancyMap,
        req: &PlanRequest,
        deadline: &Deadline,
    ) -> Result<Planned, PlanError> {
        let t0 = Instant::now();
        self.astar.limit(deadline.until(1.0));
        check_finite(req)?;
        // With one threshold there are no N cells, so C_N plays no part.
        let thresholds = Thresholds::Single {
            threshold: self.params.baseline_threshold,
        };
        let snap = snapshot(
            map,
            thresholds,
            &self.params,
            0,
            req,
            deadline,
            &mut self.buffers,
        )?;
        let snapshot_ms = elapsed_ms(t0);
        let region = GoalRegion {
            x: req.goal.x,
            y: req.goal.y,
            radius_m: req.goal_radius_m(&self.params),
        };
        let t = Instant::now();
        let path = stage3::replan(&snap, &mut self.astar, req.start, &region, req.goal.yaw);
        let astar_ms = elapsed_ms(t);
        let mut report = Report::new(Stage::Replanning, "");
        report.cells = Some(cells_report(&snap));
        let mut clearance_ms = 0.0;
        let result = match path {
            Ok(h) => {
                report.outcome = Outcome::Replanned;
                report.reason = format!(
                    "threshold {}: A* path of {:.2} m",
                    self.params.baseline_threshold, h.length_m
                );
                report.hypotheses = vec![HypothesisReport::from(&h)];
                let plan = end_on_goal(&snap, h.poses, &req.goal, region.radius_m);
                let t = Instant::now();
                let plan = keep_clearance(
                    &snap,
                    plan,
                    &[],
                    self.params.plan_clearance_m,
                    &deadline.until(1.0),
                );
                clearance_ms = elapsed_ms(t);
                Ok(Planned {
                    plan,
                    stage: Stage::Replanning,
                })
            }
            Err(f) => {
                let e = search_error(f, &req.goal);
                report.reason = e.to_string();
                if let PlanError::TimeBudget(step) = &e {
                    report.cut_short.push(step.clone());
                }
                Err(e)
            }
        };
        report.timings = timings(snapshot_ms, astar_ms, elapsed_ms(t0));
        report.timings.clearance_ms = clearance_ms;
        self.report = Some(report);
        self.buffers.recycle(snap);
        result
    }
}

impl GlobalPlanner for ThresholdPlanner {
    fn plan(&mut self, map: &dyn OccupancyMap, req: &PlanRequest) -> Result<Planned, PlanError> {
        let deadline =
            Deadline::after_ms(self.params.time_budget_ms).cancellable(self.cancel.clone());
        // The report is the only state a call changes.
        let before = self.cancel.as_ref().map(|_| self.report.clone());
        let result = self.plan_within(map, req, &deadline);
        if deadline.cancelled() {
            if let Some(report) = before {
                self.report = report;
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
        self.report = None;
    }

    fn params(&self) -> &Params {
        &self.params
    }
}
