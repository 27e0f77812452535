//! Stage 3 (Sec. IV-C): a typical online planner. Every call plans a new
//! shortest path with A\* under the assumption that unknown cells are free,
//! until the goal region is reached or proven unreachable.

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
    let path = match astar.search(g, &snap.passable, start, goal) {
        // A goal region whose poses all hold more than C_N uncertain cells
        // is not proof that the goal is blocked: seen only from afar, a
        // region stays uncertain (the far clamp keeps it below p_h) until the
        // robot comes close. Head for it with the region's uncertain cells
        // tolerated; only obstacle cells block a pose there (docs/DESIGN.md §19).
        Err(SearchFailure::GoalBlocked) => {
            astar.search(g, &snap.passable_with_uncertain_goal(goal), start, goal)?
        }
        other => other?,
    };
    Ok(Hypothesis::from_poses(
        snap,
        poses_from_cells(snap, &path, robot, goal, final_yaw),
    ))
}
