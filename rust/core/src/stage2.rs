//! Stage 2 (Sec. IV-B): the approach to the NBV pose ([`Approach::step`]:
//! follow the plan through it, or decide), and, once the map is updated from
//! there, the commitment to a hypothesis ([`decide`]):
//!
//! 1. A hypothesis all of whose footprint cells are F is safe: commit to it
//!    (the shortest, if several are).
//! 2. Otherwise drop the hypotheses with an O cell in some footprint
//!    (nbv-opt: only when no route within `relink_tolerance_m` of it has
//!    none; one that has replaces it).
//! 3. None left: check that the goal is reachable (A\* with U free, point
//!    12); if not, abort; if so, follow the new path (Stage 3).
//! 4. Some left: compute one or two new hypotheses from the NBV pose. They
//!    replace the old ones only if they cross fewer U and N cells (docs/DESIGN.md §11;
//!    totals over each set), then commit to the only one or the shortest.
//!
//! The hypotheses are examined from the robot's position on: each is the
//! route from the NBV pose that relinking found (link branch, then the rest
//! of the hypothesis).

use crate::astar::{AStar, GoalRegion, Passable, SearchFailure};
use crate::bitgrid::BitGrid;
use crate::budget::Deadline;
use crate::geometry::angle_diff;
use crate::geometry::Pose2;
use crate::hypotheses::{generate, poses_from_cells, Hypothesis, HypothesisSettings};
use crate::planner::MapView;
use crate::report::Trigger;
use crate::snapshot::Snapshot;
use crate::stage1::{NbvChoice, Stage1};

/// What Stage 2 decided.
#[derive(Debug, Clone)]
pub enum Commitment {
    /// Hypothesis `index` (of those given) is safe and is followed.
    Safe {
        /// Which hypothesis (0 = the shortest).
        index: usize,
        /// Its route from the robot.
        route: Hypothesis,
    },
    /// Some hypotheses survived; `route` is the one committed to.
    Kept {
        /// The route committed to.
        route: Hypothesis,
        /// Whether new hypotheses from here replaced the survivors.
        replaced: bool,
        /// How many hypotheses were left to choose from.
        survivors: usize,
    },
    /// Every hypothesis collides; the goal is still reachable along `route`.
    NewPath {
        /// A\* from the robot with U free.
        route: Hypothesis,
    },
    /// Every hypothesis collides and the goal is unreachable.
    Unreachable {
        /// Why A\* found no path.
        failure: SearchFailure,
    },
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

/// What the map now says about one hypothesis.
#[derive(Debug, Clone, Copy)]
struct Status {
    /// Every footprint cell along it is F: safe.
    all_free: bool,
    /// Some footprint along it holds an O cell.
    collides: bool,
}

impl Status {
    fn of(snap: &Snapshot, h: &Hypothesis) -> Self {
        let mut s = Status {
            all_free: true,
            collides: false,
        };
        for p in &h.poses {
            let c = snap.footprint.counts_at(&snap.classes, p.x, p.y);
            s.all_free &= c.all_free();
            s.collides |= c.obstacle > 0;
        }
        s
    }
}

/// The decision and how many hypotheses were dropped as colliding.
#[derive(Debug, Clone)]
pub struct Decision {
    /// What was decided.
    pub commitment: Commitment,
    /// Hypotheses dropped as colliding.
    pub dropped: usize,
}

/// Decides at the NBV pose. `routes[k]` starts at the NBV pose; its first
/// pose is replaced by the robot's actual pose. With `keep_way` (nbv-opt),
/// a hypothesis whose route collides is first replanned within that
/// distance of it (`within_way`): an obstacle cell the
/// view shows at a doorway's jamb moves the route within the doorway, and
/// only obstacle cells that close the way drop it (docs/DESIGN.md §26).
#[allow(clippy::too_many_arguments)]
pub fn decide(
    snap: &Snapshot,
    astar: &mut AStar,
    robot: Pose2,
    goal: &GoalRegion,
    routes: &[Vec<Pose2>],
    settings: HypothesisSettings,
    keep_way: Option<f64>,
    deadline: &Deadline,
) -> Decision {
    let mut hyps: Vec<Hypothesis> = routes
        .iter()
        .map(|r| {
            let mut poses = r.clone();
            if let Some(first) = poses.first_mut() {
                *first = robot;
            }
            Hypothesis::from_poses(snap, poses)
        })
        .collect();
    let mut status: Vec<Status> = hyps.iter().map(|h| Status::of(snap, h)).collect();
    if let Some(half_width_m) = keep_way {
        for (h, s) in hyps.iter_mut().zip(&mut status) {
            if !s.collides {
                continue;
            }
            if let Some(moved) = within_way(snap, astar, robot, goal, &h.poses, half_width_m) {
                *s = Status::of(snap, &moved);
                *h = moved;
            }
        }
    }

    // 1. A safe hypothesis.
    if let Some((index, h)) = hyps
        .iter()
        .enumerate()
        .filter(|(k, _)| status[*k].all_free)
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
        .filter(|(_, s)| !s.collides)
        .map(|(h, _)| h.clone())
        .collect();
    let dropped = hyps.len() - survivors.len();

    // 3. None left: reachability check.
    let g = snap.geometry();
    if survivors.is_empty() {
        let start_cell = g.cell_of(robot.x, robot.y).map(|(ix, iy)| g.index(ix, iy));
        // As Stage 3 searches: the goal is unreachable only when obstacle
        // cells close every way.
        let search = |astar: &mut AStar, s: usize| snap.search(astar, s, goal).map(|(p, _)| p);
        let commitment = match start_cell.map(|s| search(astar, s)) {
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
        let fresh: Vec<Hypothesis> = new.into_vec();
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

/// The NBV tolerances: a pose within `position_m` of the NBV pose (and
/// within `yaw_rad` of its heading, where the heading counts) is there.
#[derive(Debug, Clone, Copy)]
pub struct Tolerances {
    /// Position tolerance (m).
    pub position_m: f64,
    /// Heading tolerance (rad).
    pub yaw_rad: f64,
}

impl Tolerances {
    /// Whether `p` is within the tolerances of `target` (position, and
    /// heading when `heading` is set).
    pub fn within(&self, target: &Pose2, p: &Pose2, heading: bool) -> bool {
        p.distance(target) <= self.position_m
            && (!heading || angle_diff(p.yaw, target.yaw) <= self.yaw_rad)
    }
}

/// What one Stage-2 call does.
#[derive(Debug, Clone, PartialEq)]
pub enum Step {
    /// Hand out `plan` (from the robot through the NBV pose to the goal);
    /// `at_nbv` once the robot is at the NBV pose, waiting for a view.
    Follow {
        /// The plan, from the robot's pose on.
        plan: Vec<Pose2>,
        /// The robot is at the NBV pose.
        at_nbv: bool,
    },
    /// Decide now, for this reason.
    Decide(Trigger),
}

/// Stage 2's progress through the NBV pose.
#[derive(Debug, Clone)]
pub struct Approach {
    /// The Stage 1 that chose the NBV pose (kept for display).
    pub stage1: Stage1,
    /// The chosen NBV pose and its routes.
    pub choice: NbvChoice,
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
    /// Whether the caller reports map viewpoints
    /// ([`crate::GlobalPlanner::observe`]).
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

impl Approach {
    /// The approach to `choice`'s NBV pose; the plan ends with `goal_yaw`
    /// if given, and `driving` picks the continuation a robot passing the
    /// NBV pose driving can follow.
    pub fn new(stage1: Stage1, choice: NbvChoice, goal_yaw: Option<f64>, driving: bool) -> Self {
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

    /// The plan handed out: the common segment to the NBV pose, then the
    /// route on to the goal.
    pub fn plan(&self) -> &[Pose2] {
        &self.plan
    }

    /// Notes a map update and where it was taken from.
    pub fn observe(&mut self, view: MapView, tolerances: &Tolerances) {
        self.views_reported = true;
        let target = self.choice.pose;
        let off = (
            view.pose.distance(&target),
            angle_diff(view.pose.yaw, target.yaw),
        );
        if self.nearest_view.is_none_or(|(d, _)| off.0 < d) {
            self.nearest_view = Some(off);
        }
        self.near |= off.0 <= 2.0 * tolerances.position_m;
        if self.seen_stamp.is_none() && tolerances.within(&target, &view.pose, true) {
            self.seen_stamp = Some(view.stamp);
        }
    }

    /// One planning call in Stage 2 with the robot at `robot` on a map of
    /// `map_stamp`: follow the plan on, or decide now (and why). Stage 2
    /// decides on the first map update taken within the NBV tolerances;
    /// early when the robot has passed the NBV pose without one, when the
    /// rest of the segment collides, or after `max_calls` calls.
    pub fn step(
        &mut self,
        snap: &Snapshot,
        robot: Pose2,
        map_stamp: u64,
        tolerances: &Tolerances,
        max_calls: u32,
    ) -> Step {
        self.calls += 1;
        let target = self.choice.pose;
        self.near |= robot.distance(&target) <= 2.0 * tolerances.position_m;
        let reach = if self.near {
            self.plan.len()
        } else {
            self.nbv_index + 1
        };
        self.progress = advance(&self.plan[..reach], self.progress, &robot);
        let progress = self.progress;
        let passed =
            self.near && progress > self.nbv_index && !tolerances.within(&target, &robot, false);
        let blocked = self.plan[progress.min(self.nbv_index)..=self.nbv_index]
            .iter()
            .any(|p| snap.footprint.counts_at(&snap.classes, p.x, p.y).obstacle > 0);
        let why = if self.seen_stamp.is_some_and(|s| map_stamp >= s) {
            Some(Trigger::View)
        } else if !self.views_reported && tolerances.within(&target, &robot, true) {
            match self.arrived_stamp {
                None => {
                    self.arrived_stamp = Some(map_stamp);
                    None
                }
                Some(s) if map_stamp > s => Some(Trigger::Arrived),
                Some(_) => None,
            }
        } else if passed {
            Some(Trigger::Passed)
        } else if blocked {
            Some(Trigger::SegmentCollides)
        } else if self.calls > max_calls {
            Some(Trigger::MaxCalls)
        } else {
            None
        };
        match why {
            Some(why) => Step::Decide(why),
            None => {
                let mut plan = vec![robot];
                plan.extend_from_slice(&self.plan[(progress + 1).min(self.plan.len() - 1)..]);
                Step::Follow {
                    plan,
                    at_nbv: progress >= self.nbv_index,
                }
            }
        }
    }

    /// The routes along the hypotheses from the robot on: each starts at
    /// the NBV pose, and the robot may be past it.
    pub fn routes_from(&self, robot: &Pose2) -> Vec<Vec<Pose2>> {
        self.choice
            .routes
            .iter()
            .map(|r| r[advance(r, 0, robot)..].to_vec())
            .collect()
    }

    /// For the reason when no view qualified: how near the nearest came.
    pub fn nearest_view_note(&self) -> String {
        match self.nearest_view {
            Some((d, yaw)) if self.seen_stamp.is_none() => {
                format!("; nearest view {d:.2} m and {:.0}° off", yaw.to_degrees())
            }
            _ => String::new(),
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
pub(crate) fn advance(path: &[Pose2], from: usize, robot: &Pose2) -> usize {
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

/// nbv-opt: the shortest path from the robot to the goal that keeps to
/// `way` — every pose within `half_width_m` of one of its poses (or of the
/// robot) — with no obstacle cell in any footprint and uncertain cells
/// tolerated, the rule Stage 2 judges a hypothesis by (docs/DESIGN.md
/// §26). None when obstacle cells close that way.
fn within_way(
    snap: &Snapshot,
    astar: &mut AStar,
    robot: Pose2,
    goal: &GoalRegion,
    way: &[Pose2],
    half_width_m: f64,
) -> Option<Hypothesis> {
    let g = snap.geometry();
    let (rx, ry) = g.cell_of(robot.x, robot.y)?;
    let mut near = BitGrid::new(g.width, g.height);
    let reach = (half_width_m / g.resolution).ceil() as i64;
    for p in way.iter().chain(std::iter::once(&robot)) {
        let (cx, cy) = g.cell_of_signed(p.x, p.y);
        for iy in (cy - reach).max(0)..=(cy + reach).min(g.height as i64 - 1) {
            for ix in (cx - reach).max(0)..=(cx + reach).min(g.width as i64 - 1) {
                let (x, y) = g.center(ix as usize, iy as usize);
                if (x - p.x).hypot(y - p.y) <= half_width_m {
                    near.set(ix as usize, iy as usize, true);
                }
            }
        }
    }
    let mut rows = snap.passable_tolerating_uncertain().rows().clone();
    rows.intersect(&near);
    let path = astar
        .search(g, &Passable::from_rows(rows), g.index(rx, ry), goal)
        .ok()?;
    Some(Hypothesis::from_poses(
        snap,
        poses_from_cells(snap, &path, robot, goal, None),
    ))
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
