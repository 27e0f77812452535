//! Path hypotheses (Sec. IV-A): hypothesis 1 by A\* with U free, and
//! hypothesis 2 by A\* on a copy of the map where the cells near path 1's
//! U and N cells are marked as obstacles (the D_HYP mask). Further
//! hypotheses (the paper's footnote; K = `num_hypotheses`) follow the same
//! rule: hypothesis k + 1 is planned with the U and N cells of hypotheses
//! 1 … k all masked, so each is a way round every uncertain stretch of the
//! ones before it.

use crate::astar::{AStar, GoalRegion, GridPath, Passable, SearchFailure};
use crate::bitgrid::BitGrid;
use crate::budget::{Deadline, OutOfTime};
use crate::cells::CellClass;
use crate::geometry::{path_length, Pose2};
use crate::snapshot::Snapshot;
use serde::Serialize;

/// One path hypothesis π: poses from the robot to the goal region, with
/// the U and N cells its footprints cross.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Hypothesis {
    /// Poses from the robot to the goal region.
    pub poses: Vec<Pose2>,
    /// Travelled distance along the poses (m).
    pub length_m: f64,
    /// Distinct U cells in the footprints c(p_i) of the poses.
    pub unknown_cells: usize,
    /// Distinct N cells in the footprints c(p_i) of the poses.
    pub uncertain_cells: usize,
}

impl Hypothesis {
    /// A hypothesis through `poses`, with its U/N counts read off `snap`.
    pub fn from_poses(snap: &Snapshot, poses: Vec<Pose2>) -> Self {
        let cells = unsure_cells_along(snap, &poses);
        let unknown_cells = cells
            .iter()
            .filter(|&&c| snap.classes.class(c) == CellClass::Unknown)
            .count();
        Self {
            length_m: path_length(&poses),
            uncertain_cells: cells.len() - unknown_cells,
            unknown_cells,
            poses,
        }
    }

    /// U + N cells crossed (the quantity Stage 2 compares, docs/DESIGN.md §11).
    pub fn unsure_cells(&self) -> usize {
        self.unknown_cells + self.uncertain_cells
    }

    /// True when the hypothesis crosses no U or N cell.
    pub fn is_certain(&self) -> bool {
        self.unsure_cells() == 0
    }
}

/// Turns an A\* cell path into poses: the first pose is the robot's own
/// position, the others the cell centres; each heading points to the next
/// pose and the last one keeps the final direction of travel (or
/// `final_yaw` when given).
pub fn poses_from_cells(
    snap: &Snapshot,
    path: &GridPath,
    start: Pose2,
    goal: &GoalRegion,
    final_yaw: Option<f64>,
) -> Vec<Pose2> {
    let g = snap.geometry();
    let mut pts: Vec<(f64, f64)> = Vec::with_capacity(path.cells.len() + 1);
    pts.push((start.x, start.y));
    let goal_cell = g.cell_of(goal.x, goal.y).map(|(ix, iy)| g.index(ix, iy));
    let last = path.cells.len().saturating_sub(1);
    for (k, &c) in path.cells.iter().enumerate() {
        // The first cell is the one the robot stands in: its centre would
        // send the robot sideways before it sets off.
        if k == 0 {
            continue;
        }
        // A path that ends in the goal's own cell ends on the goal itself.
        if k == last && goal_cell == Some(c) {
            pts.push((goal.x, goal.y));
        } else {
            pts.push(g.center_of_index(c));
        }
    }
    with_headings(&pts, start.yaw, final_yaw)
}

/// Poses through points with headings along the polyline.
pub fn with_headings(pts: &[(f64, f64)], first_yaw: f64, final_yaw: Option<f64>) -> Vec<Pose2> {
    let mut poses = Vec::with_capacity(pts.len());
    let mut last_yaw = first_yaw;
    for (k, &(x, y)) in pts.iter().enumerate() {
        let yaw = match pts.get(k + 1) {
            Some(&(nx, ny)) if (nx - x).hypot(ny - y) > 1e-9 => (ny - y).atan2(nx - x),
            _ => last_yaw,
        };
        last_yaw = yaw;
        poses.push(Pose2::new(x, y, yaw));
    }
    if let (Some(last), Some(yaw)) = (poses.last_mut(), final_yaw) {
        last.yaw = yaw;
    }
    poses
}

/// Distinct U and N cells in the footprints of `poses`, sorted. Marked in
/// a bit grid and read back in order: a long path over unknown space
/// touches hundreds of thousands of footprint cells, and sorting them took
/// longer than the search that found the path. The footprints are walked
/// step by step ([`crate::footprint::Footprint::for_each_along`]), and only
/// where a pose's footprint spans a grid row holding a U or N cell: on the
/// maze family's 1000 × 1000 map (no such cell) walking every footprint
/// was a quarter of the baseline's call; the rows' scan that replaces it
/// there, under a twentieth (perf's share of the function).
pub fn unsure_cells_along(snap: &Snapshot, poses: &[Pose2]) -> Vec<usize> {
    let g = snap.geometry();
    let classes = snap.classes.classes();
    let r = snap.footprint.radius_m();
    // The rows a pose's disc may touch (a superset: its bounding box and a
    // row more each way, for a disc that reaches a row's edge within
    // rounding), clamped to the grid; cells off the grid are not counted.
    let rows = |p: &Pose2| {
        let lo = (g.cell_of_signed(p.x, p.y - r).1 - 1).max(0);
        let hi = (g.cell_of_signed(p.x, p.y + r).1 + 1).min(g.height as i64 - 1);
        (lo, hi)
    };
    let (lo, hi) = poses
        .iter()
        .map(rows)
        .fold((i64::MAX, i64::MIN), |(a, b), (l, h)| (a.min(l), b.max(h)));
    if lo > hi {
        return Vec::new();
    }
    // unsure_rows[k] = rows lo .. lo + k holding a U or N cell. U is code
    // 0 and N code 3: (code + 1) & 2 is zero for exactly those, so the
    // bytes' (code + 1) & 2 ^ 2 or-ed together are non-zero iff the row
    // holds one (a scan without branches, in vector registers).
    let mut unsure_rows = vec![0u32; (hi - lo + 2) as usize];
    for (k, y) in (lo..=hi).enumerate() {
        let row = &classes[y as usize * g.width..(y as usize + 1) * g.width];
        let unsure = row
            .iter()
            .fold(0u8, |a, &c| a | (((c as u8).wrapping_add(1) & 2) ^ 2));
        unsure_rows[k + 1] = unsure_rows[k] + u32::from(unsure != 0);
    }
    if unsure_rows[unsure_rows.len() - 1] == 0 {
        return Vec::new();
    }
    let touches_unsure = |p: &Pose2| {
        let (l, h) = rows(p);
        l <= h && unsure_rows[(h - lo + 1) as usize] > unsure_rows[(l - lo) as usize]
    };
    let mut seen = BitGrid::new(g.width, g.height);
    let mut any = false;
    // Runs of poses that may touch such a cell, each walked on its own: a
    // pose left out has none in its footprint, so the next pose's step
    // misses none either.
    for run in poses
        .split(|p| !touches_unsure(p))
        .filter(|r| !r.is_empty())
    {
        snap.footprint
            .for_each_along(g, run.iter().map(|p| (p.x, p.y)), |c| {
                if let Some(i) = c {
                    if matches!(classes[i], CellClass::Unknown | CellClass::Uncertain) {
                        let (x, y) = g.coords(i);
                        seen.set(x, y, true);
                        any = true;
                    }
                }
            });
    }
    if !any {
        return Vec::new();
    }
    seen.ones()
        .map(|p| {
            let (x, y) = seen.unpad(p);
            g.index(x, y)
        })
        .collect()
}

/// The D_HYP mask (docs/DESIGN.md §4): cells within Manhattan
/// distance `d_hyp` of any seed cell, except those whose centres lie within
/// `protect_radius_m` of one of the `protected` points (start and goal).
///
/// Seeds inside a protected disc are ignored too. Sparing only the masked
/// cells is not enough: with D_HYP = 4 cells and the default radius
/// (footprint + 2 cells), the mask around path 1's last unknown cells would
/// close a ring round the protected disc of a goal that lies in unknown
/// space, and no second hypothesis could ever reach it.
pub fn mask_cells(
    snap: &Snapshot,
    seeds: &[usize],
    d_hyp: u32,
    protected: &[(f64, f64)],
    protect_radius_m: f64,
    deadline: &Deadline,
) -> Result<Vec<usize>, OutOfTime> {
    let g = snap.geometry();
    let protects = |i: usize| {
        let (x, y) = g.center_of_index(i);
        protected
            .iter()
            .any(|&(px, py)| (x - px).hypot(y - py) <= protect_radius_m)
    };
    // A breadth-first search in 4-connectivity from all seeds at once
    // reaches each cell of the (convex) grid at its Manhattan distance from
    // the nearest seed, and visits every cell at most once: O(|M|) however
    // large D_HYP is.
    let mut dist = vec![u32::MAX; g.len()];
    let mut queue = std::collections::VecDeque::new();
    for &s in seeds.iter().filter(|&&s| !protects(s)) {
        if dist[s] == u32::MAX {
            dist[s] = 0;
            queue.push_back(s);
        }
    }
    let mut visited = 0usize;
    while let Some(i) = queue.pop_front() {
        visited += 1;
        if visited.is_multiple_of(4096) && deadline.expired() {
            return Err(OutOfTime("D_HYP mask"));
        }
        let d = dist[i];
        if d >= d_hyp {
            continue;
        }
        let (x, y) = g.coords(i);
        let mut visit = |j: usize| {
            if dist[j] == u32::MAX {
                dist[j] = d + 1;
                queue.push_back(j);
            }
        };
        if x > 0 {
            visit(i - 1);
        }
        if x + 1 < g.width {
            visit(i + 1);
        }
        if y > 0 {
            visit(i - g.width);
        }
        if y + 1 < g.height {
            visit(i + g.width);
        }
    }
    if deadline.expired() {
        return Err(OutOfTime("D_HYP mask"));
    }
    // Spare the protected discs by visiting their bounding boxes, not by a
    // distance test per masked cell (a mask can hold the whole map).
    for &(px, py) in protected {
        let (lx, ly) = g.cell_of_signed(px - protect_radius_m, py - protect_radius_m);
        let (hx, hy) = g.cell_of_signed(px + protect_radius_m, py + protect_radius_m);
        let clamp = |v: i64, n: usize| v.clamp(0, n as i64 - 1) as usize;
        for y in clamp(ly, g.height)..=clamp(hy, g.height) {
            for x in clamp(lx, g.width)..=clamp(hx, g.width) {
                let i = g.index(x, y);
                if protects(i) {
                    dist[i] = u32::MAX;
                }
            }
        }
    }
    Ok((0..g.len()).filter(|&i| dist[i] != u32::MAX).collect())
}

/// The outcome of hypothesis generation.
#[derive(Debug, Clone)]
pub struct HypothesisSet {
    /// Hypothesis 1: A\* with U free.
    pub first: Hypothesis,
    /// Hypotheses 2 … K in the order they were planned; empty when
    /// hypothesis 1 is certain or no way round its mask exists.
    pub others: Vec<Hypothesis>,
    /// The cells the D_HYP mask round hypothesis 1 marked as obstacles
    /// (empty when no second hypothesis was attempted).
    pub mask: Vec<usize>,
    /// The hypothesis (its number, from 2) the time budget ran out before
    /// finding or ruling out; the ones before it stand.
    pub cut_short: Option<usize>,
}

impl HypothesisSet {
    /// The hypotheses sorted by length: index 0 has rank k = 1.
    pub fn ranked(&self) -> Vec<&Hypothesis> {
        let mut v: Vec<&Hypothesis> = std::iter::once(&self.first).chain(&self.others).collect();
        v.sort_by(|a, b| a.length_m.total_cmp(&b.length_m));
        v
    }

    /// Every hypothesis, hypothesis 1 first.
    pub fn into_vec(self) -> Vec<Hypothesis> {
        std::iter::once(self.first).chain(self.others).collect()
    }
}

/// Settings of hypothesis generation, from [`crate::Params`].
#[derive(Debug, Clone, Copy)]
pub struct HypothesisSettings {
    /// D_HYP (cells).
    pub d_hyp: u32,
    /// Radius (m) round start and goal that the mask spares.
    pub protect_radius_m: f64,
    /// K: at most this many hypotheses.
    pub count: u32,
}

impl HypothesisSettings {
    /// The settings `params` holds.
    pub fn from_params(p: &crate::Params) -> Self {
        Self {
            d_hyp: p.d_hyp,
            protect_radius_m: p.mask_protect_radius_m,
            count: p.num_hypotheses,
        }
    }
}

/// Plans hypothesis 1 and, while the last one crosses U or N cells and
/// fewer than K exist, the next one round the masked U and N cells of all
/// so far.
pub fn generate(
    snap: &Snapshot,
    astar: &mut AStar,
    start: Pose2,
    goal: &GoalRegion,
    settings: HypothesisSettings,
    deadline: &Deadline,
) -> Result<HypothesisSet, SearchFailure> {
    let g = snap.geometry();
    let start_cell = g
        .cell_of(start.x, start.y)
        .map(|(ix, iy)| g.index(ix, iy))
        .ok_or(SearchFailure::StartOffGrid)?;
    // Uncertain cells alone never make the goal unreachable
    // (Snapshot::search); the further hypotheses are planned under the
    // validity the first was found under.
    let (path1, passable) = snap.search(astar, start_cell, goal)?;
    let passable = passable.as_ref();
    let first = Hypothesis::from_poses(snap, poses_from_cells(snap, &path1, start, goal, None));
    let mut set = HypothesisSet {
        first,
        others: Vec::new(),
        mask: Vec::new(),
        cut_short: None,
    };
    if set.first.is_certain() {
        return Ok(set);
    }
    let mut seeds = unsure_cells_along(snap, &set.first.poses);
    let protected = [(start.x, start.y), (goal.x, goal.y)];
    while set.others.len() + 1 < settings.count as usize {
        // The hypotheses so far are plans already: when the budget runs
        // out on the way to the next, the call goes on without it and says
        // so.
        let next = mask_cells(
            snap,
            &seeds,
            settings.d_hyp,
            &protected,
            settings.protect_radius_m,
            deadline,
        )
        .and_then(|mask| {
            let masked = masked_passable(snap, passable, &mask, deadline)?;
            match astar.search(g, &masked, start_cell, goal) {
                Ok(p) => Ok((mask, Some(p))),
                Err(SearchFailure::OutOfTime) => Err(OutOfTime("a further hypothesis")),
                Err(_) => Ok((mask, None)),
            }
        });
        let (mask, path) = match next {
            Ok(found) => found,
            Err(_) => {
                set.cut_short = Some(set.others.len() + 2);
                break;
            }
        };
        if set.others.is_empty() {
            set.mask = mask;
        }
        let Some(path) = path else { break };
        let h = Hypothesis::from_poses(snap, poses_from_cells(snap, &path, start, goal, None));
        // A certain way round masks nothing new: the next search would
        // find it again.
        let certain = h.is_certain();
        seeds.extend(unsure_cells_along(snap, &h.poses));
        set.others.push(h);
        if certain {
            break;
        }
    }
    Ok(set)
}

/// The A\* validity of the map copy with the masked cells as obstacles: a
/// pose is blocked when its footprint holds a masked cell.
pub(crate) fn masked_passable(
    snap: &Snapshot,
    base: &Passable,
    mask: &[usize],
    deadline: &Deadline,
) -> Result<Passable, OutOfTime> {
    let g = snap.geometry();
    if deadline.expired() {
        return Err(OutOfTime("hypothesis 2"));
    }
    let mut masked = BitGrid::new(g.width, g.height);
    for &m in mask {
        let (x, y) = g.coords(m);
        masked.set(x, y, true);
    }
    let mut passable = base.clone();
    passable.block_all(&masked.dilate(&snap.footprint, deadline)?);
    Ok(passable)
}
