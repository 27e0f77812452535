//! nbv-opt: what a view is worth, and distance-optimised segments
//! (docs/DESIGN.md §26). Not in the paper; the paper's planner
//! ([`crate::params::Variant::Paper`]) never calls this module.
//!
//! The paper's planner looks whenever two hypotheses exist. A look costs
//! the detour to the NBV pose and back onto hypothesis 1, and it saves
//! something only if hypothesis 1 is blocked, the view shows the block,
//! and seeing it from there beats finding it on the way. With
//!
//! * q — the probability that hypothesis 1 is blocked ([`Prior::blocked`]),
//! * W — the distance wasted by following hypothesis 1 blind until the
//!   block comes into view and then going round by the best other way
//!   ([`Prior::waste_m`]),
//! * v(p) — the probability that the view from p shows the block, given
//!   there is one,
//! * Δ(p) = |segment to p| + |route 1 from p| − L1, the detour of the look,
//! * G(p) = |route 2 from p| − |route 1 from p|, the price of the other way
//!   once the view has shown the block,
//!
//! the expected travelled distances are
//!
//! ```text
//! E[go]        = L1 + q·W
//! E[look at p] = L1 + Δ(p) + q·v(p)·G(p) + q·(1 − v(p))·W
//! ```
//!
//! so a look at p pays iff its margin q·v(p)·(W − G(p)) − Δ(p) is positive.
//! nbv-opt looks from the candidate with the largest margin, and not at all
//! when none exceeds one cell (the precision of the lengths compared). No threshold is tuned: q, W and v come from the
//! map, the hypotheses and the sensor's resolve range.

use crate::astar::{AStar, GoalRegion, Passable};
use crate::budget::Until;
use crate::cells::CellClass;
use crate::geometry::{path_length, Pose2};
use crate::hypotheses::{with_headings, Hypothesis};
use crate::params::CameraParams;
use crate::snapshot::Snapshot;
use crate::visibility::Camera;
use rayon::prelude::*;
use serde::Serialize;

/// One U or N cell of hypothesis 1 that may block it.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Blocker {
    x: f64,
    y: f64,
    cell: usize,
    /// The first pose of hypothesis 1 whose footprint holds the cell.
    pose: usize,
    /// P(this is the first blocked cell along hypothesis 1 | it is blocked).
    weight: f64,
}

/// What the map says about hypothesis 1 before any look.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Prior {
    /// q: the probability that hypothesis 1 is blocked.
    pub blocked: f64,
    /// λ: blockers per metre of path through unknown space, as the known
    /// part of the map has them.
    pub unknown_rate_per_m: f64,
    /// Expected distance along hypothesis 1 at which a block comes into view
    /// within the resolve range, given there is one (m).
    pub discovery_m: f64,
    /// W (m).
    pub waste_m: f64,
    blockers: Vec<Blocker>,
}

/// What a look from one candidate is worth (all lengths in m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Worth {
    /// q.
    pub blocked: f64,
    /// v(p).
    pub shows: f64,
    /// W.
    pub waste_m: f64,
    /// G(p).
    pub other_way_m: f64,
    /// Δ(p).
    pub detour_m: f64,
    /// q·v(p)·(W − G(p)) − Δ(p): positive when the look pays.
    pub margin_m: f64,
}

impl Worth {
    /// What a look is worth with `prior`, the view's v(p), G(p) and Δ(p).
    pub fn new(prior: &Prior, shows: f64, other_way_m: f64, detour_m: f64) -> Self {
        Self {
            blocked: prior.blocked,
            shows,
            waste_m: prior.waste_m,
            other_way_m,
            detour_m,
            margin_m: prior.blocked * shows * (prior.waste_m - other_way_m) - detour_m,
        }
    }

    /// The expected saving of the look before its detour (m).
    pub fn saving_m(&self) -> f64 {
        self.margin_m + self.detour_m
    }
}

/// λ from the known part of the map, by stereology: a straight line
/// through a field of walls crosses (2/π)·L_A of them per metre, L_A being
/// the wall length per unit area. The O–F cell faces measure the walls'
/// two sides, over-measuring an isotropic wall's length by 4/π, so
/// λ = (2/π)·(π/4)·(faces·r)/(2·N·r²) = faces / (4·r·N) with N the known
/// (O or F) cells and r the resolution. The unknown is assumed to be like
/// the known: no constant of this function depends on a world.
pub fn unknown_blocker_rate(snap: &Snapshot) -> f64 {
    let g = snap.geometry();
    let c = snap.classes.classes();
    let w = g.width;
    let (mut known, mut faces) = (0usize, 0usize);
    let face = |a: CellClass, b: CellClass| {
        usize::from(matches!(
            (a, b),
            (CellClass::Obstacle, CellClass::Free) | (CellClass::Free, CellClass::Obstacle)
        ))
    };
    for (i, &a) in c.iter().enumerate() {
        known += usize::from(matches!(a, CellClass::Free | CellClass::Obstacle));
        if i % w + 1 < w {
            faces += face(a, c[i + 1]);
        }
        if let Some(&b) = c.get(i + w) {
            faces += face(a, b);
        }
    }
    if known == 0 {
        0.0
    } else {
        faces as f64 / (4.0 * g.resolution * known as f64)
    }
}

/// Whether no O cell lies on the segment from (x0, y0) to the centre of
/// `cell`, the cells of both ends excluded: the line of sight of a look.
/// U cells do not occlude — a look is wanted precisely where the map is
/// unknown, and the unknown is presumed free.
fn in_sight(snap: &Snapshot, x0: f64, y0: f64, cell: usize) -> bool {
    let g = snap.geometry();
    let (x1, y1) = g.center_of_index(cell);
    let len = (x1 - x0).hypot(y1 - y0);
    let n = (len / (0.5 * g.resolution)).ceil() as usize;
    let from = g.cell_of(x0, y0).map(|(ix, iy)| g.index(ix, iy));
    (1..n).all(|k| {
        let t = k as f64 / n as f64;
        match g.cell_of(x0 + t * (x1 - x0), y0 + t * (y1 - y0)) {
            Some((ix, iy)) => {
                let i = g.index(ix, iy);
                i == cell || Some(i) == from || snap.classes.class(i) != CellClass::Obstacle
            }
            None => false,
        }
    })
}

/// Whether a look from `pose` settles `b`: in the image, within the
/// resolve range, and in sight.
fn settles(snap: &Snapshot, cam: &Camera, pose: &Pose2, b: &Blocker) -> bool {
    settles_cell(snap, cam, pose, b.x, b.y, b.cell)
}

/// The same for any cell, its centre at (x, y).
fn settles_cell(snap: &Snapshot, cam: &Camera, pose: &Pose2, x: f64, y: f64, cell: usize) -> bool {
    cam.sees_ground(x, y) && in_sight(snap, pose.x, pose.y, cell)
}

/// The camera model with its range cut to the resolve range.
fn resolving(camera: &CameraParams, resolve_range_m: f64) -> CameraParams {
    CameraParams {
        range_m: camera.range_m.min(resolve_range_m),
        ..camera.clone()
    }
}

/// Arc length of every pose of `poses` from the first.
fn arcs(poses: &[Pose2]) -> Vec<f64> {
    let mut s = 0.0;
    let mut out = Vec::with_capacity(poses.len());
    for (k, p) in poses.iter().enumerate() {
        if k > 0 {
            s += poses[k - 1].distance(p);
        }
        out.push(s);
    }
    out
}

/// q, W and the blockers of hypothesis 1 (`first`, the shorter), with
/// `second` the other hypothesis and `masked` the A\* map on which it was
/// planned (hypothesis 1's uncertain cells masked out).
///
/// Every U or N cell in the footprints along hypothesis 1 carries a hazard,
/// taken in order along the path: an N cell of occupancy p the share
/// r/(2·R) of −ln(1 − p) (a wall of such cells across the footprint's
/// width 2R blocks with probability p), a U cell the same share of λ·r (a
/// stretch of length ℓ through unknown space then blocks with probability
/// 1 − e^(−λℓ)). A block is found once the robot, driving along hypothesis
/// 1, has it in its image within the resolve range and in sight; W is the
/// distance out to where that happens (in expectation) plus A\* from there
/// to the goal on the masked map, less L1.
#[allow(clippy::too_many_arguments)]
pub fn prior(
    snap: &Snapshot,
    astar: &mut AStar,
    first: &Hypothesis,
    second: &Hypothesis,
    masked: &Passable,
    goal: &GoalRegion,
    camera: &CameraParams,
    resolve_range_m: f64,
    until: &Until,
) -> Option<Prior> {
    let g = snap.geometry();
    let out_of_time = || until.reached();
    let lambda = unknown_blocker_rate(snap);
    let share = if snap.footprint.radius_m() > 0.0 {
        (g.resolution / (2.0 * snap.footprint.radius_m())).min(1.0)
    } else {
        1.0
    };
    let along = arcs(&first.poses);
    // Cells in order of first appearance along the path, with the pose
    // index they first appear at.
    let mut seen = vec![false; g.len()];
    let mut cells: Vec<(usize, usize, f64)> = Vec::new();
    for (k, p) in first.poses.iter().enumerate() {
        snap.footprint.for_each_at(g, p.x, p.y, |c| {
            let Some(c) = c else { return };
            if seen[c] {
                return;
            }
            seen[c] = true;
            let hazard = match snap.classes.class(c) {
                CellClass::Unknown => share * lambda * g.resolution,
                CellClass::Uncertain => {
                    share * -(1.0 - f64::from(snap.classes.prob(c)).min(0.999)).ln()
                }
                _ => return,
            };
            cells.push((c, k, hazard));
        });
    }
    let cam_model = resolving(camera, resolve_range_m);
    let cams: Vec<Camera> = first
        .poses
        .iter()
        .map(|p| Camera::at(p, &cam_model))
        .collect();
    let mut blockers = Vec::with_capacity(cells.len());
    let mut survive = 1.0f64;
    let mut discovery = 0.0;
    for (n, &(cell, k, hazard)) in cells.iter().enumerate() {
        // Each cell costs up to one projection and line of sight per pose
        // before it: look at the clock every 64.
        if n % 64 == 0 && out_of_time() {
            return None;
        }
        let (x, y) = g.center_of_index(cell);
        let p_first = survive * (1.0 - (-hazard).exp());
        survive *= (-hazard).exp();
        let b = Blocker {
            x,
            y,
            cell,
            pose: k,
            weight: p_first,
        };
        // The first pose up to the cell's own from which it is settled;
        // none: found on arrival.
        let d = (0..=k)
            .find(|&j| settles(snap, &cams[j], &first.poses[j], &b))
            .map_or(along[k], |j| along[j]);
        discovery += p_first * d;
        blockers.push(b);
    }
    let blocked = 1.0 - survive;
    if blocked <= 0.0 {
        return Some(Prior {
            unknown_rate_per_m: lambda,
            ..Prior::default()
        });
    }
    for b in &mut blockers {
        b.weight /= blocked;
    }
    let discovery_m = discovery / blocked;
    let l1 = first.length_m;
    let waste_m = if discovery_m < g.resolution {
        second.length_m - l1
    } else {
        // Where the robot is when it sees the block, and the way from there.
        let k = along
            .iter()
            .position(|&s| s >= discovery_m)
            .unwrap_or(along.len() - 1);
        let p = first.poses[k];
        let round = g
            .cell_of(p.x, p.y)
            .and_then(|(ix, iy)| astar.search(g, masked, g.index(ix, iy), goal).ok())
            .map(|path| path.length_m)
            // No way round from there: back to the start, then hypothesis 2.
            .unwrap_or(along[k] + second.length_m);
        along[k] + round - l1
    }
    .max(0.0);
    Some(Prior {
        blocked,
        unknown_rate_per_m: lambda,
        discovery_m,
        waste_m,
        blockers,
    })
}

/// Going blind along hypothesis 1 as [`prior`] prices it: the index of the
/// pose from which the robot, driving along it, settles the block it most
/// likely meets first (the median of the first block's position), from as
/// near as the camera sees the cell's ground. None when no pose before
/// the cell settles it, or only the first (the robot is there already).
pub fn decision_pose(
    snap: &Snapshot,
    prior: &Prior,
    first: &Hypothesis,
    camera: &CameraParams,
    resolve_range_m: f64,
) -> Option<usize> {
    let mut acc = 0.0;
    let b = prior.blockers.iter().find(|b| {
        acc += b.weight;
        acc >= 0.5
    })?;
    let model = resolving(camera, resolve_range_m);
    (1..=b.pose.min(first.poses.len() - 1)).rev().find(|&j| {
        let p = &first.poses[j];
        settles(snap, &Camera::at(p, &model), p, b)
    })
}

/// The last pose of `poses[from..upto]` from which a look settles every
/// one of `cells` (in the image within the resolve range, and in sight):
/// where a robot driving along `poses` sees them from as near as it will
/// before it reaches them. None when no pose in the range does.
pub fn nearest_view(
    snap: &Snapshot,
    poses: &[Pose2],
    from: usize,
    upto: usize,
    cells: &[usize],
    camera: &CameraParams,
    resolve_range_m: f64,
) -> Option<usize> {
    let model = resolving(camera, resolve_range_m);
    let g = snap.geometry();
    (from..upto.min(poses.len())).rev().find(|&j| {
        let p = &poses[j];
        let cam = Camera::at(p, &model);
        cells.iter().all(|&c| {
            let (x, y) = g.center_of_index(c);
            settles_cell(snap, &cam, p, x, y, c)
        })
    })
}

/// v(p) for every candidate pose: the weight of the blockers a look from
/// it settles. Order = input order; a candidate not reached by `until`
/// (the call's time budget) shows nothing.
pub fn shows(
    snap: &Snapshot,
    prior: &Prior,
    poses: &[Pose2],
    camera: &CameraParams,
    resolve_range_m: f64,
    until: &Until,
) -> Vec<f64> {
    let model = resolving(camera, resolve_range_m);
    poses
        .par_iter()
        .map(|p| {
            if until.reached() {
                return 0.0;
            }
            let cam = Camera::at(p, &model);
            prior
                .blockers
                .iter()
                .filter(|b| settles(snap, &cam, p, b))
                .map(|b| b.weight)
                .sum::<f64>()
                .min(1.0)
        })
        .collect()
}

/// The shortest way from `p` onto `h` and along it to its end, as the crow
/// flies to the pose joined: the estimate candidates are ranked by before
/// any of them is relinked.
pub fn join_estimate(p: &Pose2, h: &Hypothesis) -> f64 {
    let along = arcs(&h.poses);
    h.poses
        .iter()
        .zip(&along)
        .map(|(q, s)| p.distance(q) + h.length_m - s)
        .fold(f64::INFINITY, f64::min)
}

/// Whether every point of the straight drive from `a` to `b`, checked every
/// half cell with `b` included, passes `ok`.
fn line_ok(step: f64, a: &Pose2, b: &Pose2, ok: &impl Fn(f64, f64) -> bool) -> bool {
    let n = (a.distance(b) / step).ceil().max(1.0) as usize;
    (1..=n).all(|k| {
        let t = k as f64 / n as f64;
        ok(a.x + t * (b.x - a.x), a.y + t * (b.y - a.y))
    })
}

/// How many poses ahead string pulling looks for a straight shortcut:
/// 16 m of an A\* path, 8 m of a densified RRT branch. Bounds the work on
/// long paths; nothing farther is needed to straighten a zig-zag.
const PULL_WINDOW: usize = 64;

/// Distance-optimised version of `poses` under the rule `ok` (where a
/// footprint centre may go): `poses[..=keep]` stay as they are (the motion
/// primitive that sets a heading), `poses[keep..=end]` are shortcut by
/// greedy string pulling — from each kept pose straight on to the farthest
/// later pose (up to `end`, at most 64 poses ahead) the drive to
/// which passes `ok` — and the poses after `end` follow unchanged.
/// Consecutive poses stay joined as they were, so the result is never
/// longer than the input. Past `until` the rest is left as it is.
pub fn shortcut(
    snap: &Snapshot,
    poses: &[Pose2],
    (keep, end): (usize, usize),
    ok: impl Fn(f64, f64) -> bool,
    until: &Until,
) -> Vec<Pose2> {
    let end = end.min(poses.len().saturating_sub(1));
    if keep >= end {
        return poses.to_vec();
    }
    let step = 0.5 * snap.geometry().resolution;
    let mut out: Vec<(f64, f64)> = poses[..=keep].iter().map(|p| (p.x, p.y)).collect();
    let mut i = keep;
    while i < end {
        let pull = !until.reached();
        let j = (i + 2..=end.min(i + PULL_WINDOW))
            .filter(|_| pull)
            .rev()
            .find(|&j| line_ok(step, &poses[i], &poses[j], &ok))
            .unwrap_or(i + 1);
        let (a, b) = (poses[i], poses[j]);
        let n = (a.distance(&b) / step).ceil().max(1.0) as usize;
        out.extend((1..=n).map(|k| {
            let t = k as f64 / n as f64;
            (a.x + t * (b.x - a.x), a.y + t * (b.y - a.y))
        }));
        i = j;
    }
    let mut result = with_headings(&out, poses[0].yaw, None);
    // The kept head keeps its own headings (a turn in place is a heading
    // change at one position).
    for (r, p) in result.iter_mut().zip(&poses[..=keep]) {
        r.yaw = p.yaw;
    }
    result.extend_from_slice(&poses[end + 1..]);
    result
}

/// [`shortcut`] under the RRTs' safety rule (no O, no U, at most C_N N
/// cells in the footprint): what the segment and the relinking routes are
/// optimised under.
pub fn shortcut_safe(
    snap: &Snapshot,
    poses: &[Pose2],
    keep: usize,
    end: usize,
    until: &Until,
) -> Vec<Pose2> {
    shortcut(snap, poses, (keep, end), |x, y| snap.safe_at(x, y), until)
}

/// The length of `h` string-pulled under A\*'s own rule (the passable
/// grid, U free): what following it under a local planner travels, and
/// so the L1 a look's detour is measured against — a shortcut segment
/// compared with the raw 8-connected path would look shorter than the
/// path it leaves.
pub fn pulled_length(snap: &Snapshot, h: &Hypothesis, until: &Until) -> f64 {
    let g = snap.geometry();
    let ok = |x: f64, y: f64| {
        g.cell_of(x, y)
            .is_some_and(|(ix, iy)| snap.passable.get(ix, iy))
    };
    path_length(&shortcut(snap, &h.poses, (0, h.poses.len()), ok, until))
}

/// The index of the last pose of `poses` within `arc_m` of path length from
/// pose `from`.
pub fn index_within(poses: &[Pose2], from: usize, arc_m: f64) -> usize {
    let mut s = 0.0;
    let mut k = from;
    while k + 1 < poses.len() {
        s += poses[k].distance(&poses[k + 1]);
        if s > arc_m {
            break;
        }
        k += 1;
    }
    k
}
