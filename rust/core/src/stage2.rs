//! Stage 2 (Sec. IV-B): once the NBV pose is reached and the map updated
//! from there, commit to a hypothesis.
//!
//! 1. A hypothesis all of whose footprint cells are F is safe: commit to it
//!    (the shortest, if several are).
//! 2. Otherwise drop the hypotheses with an O cell in some footprint.
//! 3. None left: check that the goal is reachable (A\* with U free, point
//!    12); if not, abort; if so, follow the new path (Stage 3).
//! 4. Some left: compute one or two new hypotheses from the NBV pose. They
//!    replace the old ones only if they cross fewer U and N cells (docs/DESIGN.md §11;
//!    totals over each set), then commit to the only one or the shortest.
//!
//! The hypotheses are examined from the robot's position on: each is the
//! route from the NBV pose that relinking found (link branch, then the rest
//! of the hypothesis).

use crate::astar::{AStar, GoalRegion, SearchFailure};
use crate::budget::Deadline;
use crate::geometry::Pose2;
use crate::hypotheses::{generate, poses_from_cells, Hypothesis, HypothesisSettings};
use crate::snapshot::Snapshot;

/// What Stage 2 decided.
#[derive(Debug, Clone)]
pub enum Commitment {
    /// Hypothesis `index` (of those given) is safe and is followed.
    Safe { index: usize, route: Hypothesis },
    /// Some hypotheses survived; `route` is the one committed to.
    Kept {
        route: Hypothesis,
        replaced: bool,
        survivors: usize,
    },
    /// Every hypothesis collides; the goal is still reachable along `route`.
    NewPath { route: Hypothesis },
    /// Every hypothesis collides and the goal is unreachable.
    Unreachable { failure: SearchFailure },
}

impl Commitment {
    /// One line for logs and rviz.
    pub fn reason(&self, dropped: usize) -> String {
        match self {
            Commitment::Safe { index, route } => format!(
                "NBV reached: hypothesis {} is all free ({:.2} m), committed",
                index + 1,
                route.length_m
            ),
            Commitment::Kept { route, replaced, survivors } => format!(
                "NBV reached: {dropped} hypothesis(es) blocked, {survivors} kept{}; committed to the shortest ({:.2} m, {} U/N cells)",
                if *replaced { ", replaced by new ones crossing fewer U/N cells" } else { "" },
                route.length_m,
                route.unsure_cells()
            ),
            Commitment::NewPath { route } => format!(
                "NBV reached: every hypothesis blocked; goal still reachable, new path ({:.2} m)",
                route.length_m
            ),
            Commitment::Unreachable { failure } => format!(
                "NBV reached: every hypothesis blocked and the goal is unreachable ({failure:?})"
            ),
        }
    }
}

/// The decision and how many hypotheses were dropped as colliding.
#[derive(Debug, Clone)]
pub struct Decision {
    pub commitment: Commitment,
    pub dropped: usize,
}

/// Decides at the NBV pose. `routes[k]` starts at the NBV pose; its first
/// pose is replaced by the robot's actual pose.
pub fn decide(
    snap: &Snapshot,
    astar: &mut AStar,
    robot: Pose2,
    goal: &GoalRegion,
    routes: &[Vec<Pose2>],
    settings: HypothesisSettings,
    deadline: &Deadline,
) -> Decision {
    let hyps: Vec<Hypothesis> = routes
        .iter()
        .map(|r| {
            let mut poses = r.clone();
            if let Some(first) = poses.first_mut() {
                *first = robot;
            }
            Hypothesis::from_poses(snap, poses)
        })
        .collect();
    let counts = |h: &Hypothesis| -> (bool, bool) {
        let mut all_free = true;
        let mut collides = false;
        for p in &h.poses {
            let c = snap.footprint.counts_at(&snap.classes, p.x, p.y);
            all_free &= c.all_free();
            collides |= c.obstacle > 0;
        }
        (all_free, collides)
    };
    let status: Vec<(bool, bool)> = hyps.iter().map(counts).collect();

    // 1. A safe hypothesis.
    if let Some((index, h)) = hyps
        .iter()
        .enumerate()
        .filter(|(k, _)| status[*k].0)
        .min_by(|a, b| a.1.length_m.total_cmp(&b.1.length_m))
    {
        return Decision {
            commitment: Commitment::Safe {
                index,
                route: h.clone(),
            },
            dropped: 0,
        };
    }

    // 2. Drop the colliding ones.
    let survivors: Vec<Hypothesis> = hyps
        .iter()
        .zip(&status)
        .filter(|(_, s)| !s.1)
        .map(|(h, _)| h.clone())
        .collect();
    let dropped = hyps.len() - survivors.len();

    // 3. None left: reachability check.
    let g = snap.geometry();
    if survivors.is_empty() {
        let start_cell = g.cell_of(robot.x, robot.y).map(|(ix, iy)| g.index(ix, iy));
        let commitment = match start_cell.map(|s| astar.search(g, &snap.passable, s, goal)) {
            Some(Ok(path)) => Commitment::NewPath {
                route: Hypothesis::from_poses(
                    snap,
                    poses_from_cells(snap, &path, robot, goal, None),
                ),
            },
            Some(Err(failure)) => Commitment::Unreachable { failure },
            None => Commitment::Unreachable {
                failure: SearchFailure::StartOffGrid,
            },
        };
        return Decision {
            commitment,
            dropped,
        };
    }

    // 4. New hypotheses from here; replace only if they cross fewer U/N cells.
    let old_unsure: usize = survivors.iter().map(Hypothesis::unsure_cells).sum();
    let mut set = survivors.clone();
    let mut replaced = false;
    if let Ok(new) = generate(snap, astar, robot, goal, settings, deadline) {
        let fresh: Vec<Hypothesis> = std::iter::once(new.first).chain(new.second).collect();
        let new_unsure: usize = fresh.iter().map(Hypothesis::unsure_cells).sum();
        if new_unsure < old_unsure {
            set = fresh;
            replaced = true;
        }
    }
    let count = set.len();
    let route = set
        .into_iter()
        .min_by(|a, b| a.length_m.total_cmp(&b.length_m))
        .unwrap_or_else(|| survivors[0].clone());
    Decision {
        commitment: Commitment::Kept {
            route,
            replaced,
            survivors: count,
        },
        dropped,
    }
}
