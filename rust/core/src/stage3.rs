//! Stage 3 (Sec. IV-C): a typical online planner. Every call plans a new
//! shortest path with A\* under the assumption that unknown cells are free,
//! until the goal region is reached or proven unreachable (no path with
//! unknown and uncertain cells free: [`Snapshot::search`]).

use crate::astar::{AStar, GoalRegion, SearchFailure};
use crate::geometry::Pose2;
use crate::hypotheses::{poses_from_cells, Hypothesis};
use crate::snapshot::Snapshot;

/// One Stage-3 replanning step.
pub fn replan(
    snap: &Snapshot,
    astar: &mut AStar,
    robot: Pose2,
    goal: &GoalRegion,
    final_yaw: Option<f64>,
) -> Result<Hypothesis, SearchFailure> {
    let g = snap.geometry();
    let (ix, iy) = g
        .cell_of(robot.x, robot.y)
        .ok_or(SearchFailure::StartOffGrid)?;
    let start = g.index(ix, iy);
    let (path, _) = snap.search(astar, start, goal)?;
    Ok(Hypothesis::from_poses(
        snap,
        poses_from_cells(snap, &path, robot, goal, final_yaw),
    ))
}
