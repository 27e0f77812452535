//! Stage 3 (Sec. IV-C): a typical online planner. Every call plans a new
//! shortest path with A\* under the assumption that unknown cells are free,
//! until the goal region is reached or proven unreachable (no path with
//! unknown and uncertain cells free: [`Snapshot::search`]). nbv-opt keeps
//! to the way it is on while the cells that close it are seen only from
//! afar ([`Way`]); the paper's planner takes A\*'s path every call.

use crate::astar::{AStar, GoalRegion, SearchFailure};
use crate::cells::CellClass;
use crate::geometry::{path_length, Pose2};
use crate::hypotheses::{poses_from_cells, Hypothesis};
use crate::params::Params;
use crate::snapshot::Snapshot;
use crate::stage2::advance;
use crate::worth::nearest_view;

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

/// nbv-opt: the way Stage 3 is on — the route Stage 2 committed to, or the
/// last one A\* gave — kept while the cells that now close it are seen only
/// from afar (docs/DESIGN.md §26, "A way is left where its block is seen
/// from near").
#[derive(Debug, Clone)]
pub struct Way {
    poses: Vec<Pose2>,
    /// The pose the robot was last nearest to.
    progress: usize,
}

/// A call on which Stage 3 keeps to its way rather than take A\*'s.
#[derive(Debug, Clone)]
pub struct Hold {
    /// The way from the robot on.
    pub plan: Vec<Pose2>,
    /// Its length (m).
    pub way_m: f64,
    /// Where the first footprint that the map now closes stands.
    pub block: Pose2,
    /// The pose on the way from which the robot sees that block's cells
    /// from as near as it will.
    pub near_view: Pose2,
    /// How far ahead along the way that pose is (m).
    pub near_view_m: f64,
}

impl Hold {
    /// One line for logs and rviz, with `alternative_m` the way round.
    pub fn reason(&self, alternative_m: f64) -> String {
        format!(
            "keeping to the way ({:.2} m): the footprint at ({:.2}, {:.2}) reads closed, but its cells come into view from near only {:.2} m ahead; the way round {:.2} m",
            self.way_m, self.block.x, self.block.y, self.near_view_m, alternative_m
        )
    }
}

impl Way {
    /// The way along `poses` (from the robot, as planned).
    pub fn new(poses: Vec<Pose2>) -> Self {
        Self { poses, progress: 0 }
    }

    /// Whether to keep to the way this call, with `alternative_m` the
    /// length of A\*'s path from the robot. The way is kept when a
    /// footprint ahead on it is no longer valid under A\*'s rule, A\*'s path
    /// is longer (by more than a cell: going round, not a shift within the
    /// way), the cells that close the footprint come into view from nearer
    /// further along the way, and the drive to that pose is shorter than
    /// what the switch adds. If the cells were misread from afar, switching
    /// loses at least that difference (A\* counts unknown cells free); if
    /// the block is real, keeping loses between nothing and twice the
    /// drive (as much of it as the way round does not reuse): the rule
    /// sets the first against the middle of the second, with no guess at
    /// how often a far view misreads (docs/DESIGN.md §26). From the near
    /// pose on (within `nbv_position_tolerance_m`), A\* decides as usual.
    pub fn hold(
        &mut self,
        snap: &Snapshot,
        robot: Pose2,
        alternative_m: f64,
        params: &Params,
    ) -> Option<Hold> {
        if self.poses.len() < 2 {
            return None;
        }
        let g = snap.geometry();
        self.progress = advance(&self.poses, self.progress, &robot);
        if robot.distance(&self.poses[self.progress]) > params.relink_tolerance_m {
            // Not near the way where it was: anywhere along it (or off it).
            self.progress = nearest(&self.poses, &robot);
        }
        let from = self.progress;
        let valid = |p: &Pose2| {
            g.cell_of(p.x, p.y)
                .is_some_and(|(ix, iy)| snap.passable.get(ix, iy))
        };
        let k = (from + 1..self.poses.len()).find(|&i| !valid(&self.poses[i]))?;
        let arc = |a: usize, b: usize| path_length(&self.poses[a..=b]);
        let way_m = robot.distance(&self.poses[from]) + arc(from, self.poses.len() - 1);
        let switch_m = alternative_m - way_m;
        if switch_m <= g.resolution {
            return None;
        }
        // The cells that close the footprint: its O cells, or, with none,
        // the N cells beyond C_N.
        let block = self.poses[k];
        let (mut obstacles, mut uncertain) = (Vec::new(), Vec::new());
        snap.footprint.for_each_at(g, block.x, block.y, |c| {
            if let Some(c) = c {
                match snap.classes.class(c) {
                    CellClass::Obstacle => obstacles.push(c),
                    CellClass::Uncertain => uncertain.push(c),
                    _ => {}
                }
            }
        });
        let cells = if obstacles.is_empty() {
            uncertain
        } else {
            obstacles
        };
        let j = nearest_view(
            snap,
            &self.poses,
            from + 1,
            k,
            &cells,
            &params.camera,
            params.opt_resolve_range_m,
        )?;
        if robot.distance(&self.poses[j]) <= params.nbv_position_tolerance_m {
            return None;
        }
        let near_view_m = robot.distance(&self.poses[from]) + arc(from, j);
        if near_view_m >= switch_m {
            return None;
        }
        let mut plan = Vec::with_capacity(self.poses.len() - from);
        plan.push(robot);
        plan.extend_from_slice(&self.poses[from + 1..]);
        Some(Hold {
            plan,
            way_m,
            block,
            near_view: self.poses[j],
            near_view_m,
        })
    }
}

/// The index of the pose of `poses` nearest to `p`.
fn nearest(poses: &[Pose2], p: &Pose2) -> usize {
    (0..poses.len())
        .min_by(|&a, &b| p.distance(&poses[a]).total_cmp(&p.distance(&poses[b])))
        .unwrap_or(0)
}
