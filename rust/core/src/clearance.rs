//! Clearance: a plan that keeps off obstacles where the map leaves room
//! (docs/DESIGN.md §31). Not in the paper, whose plans are shortest paths;
//! off unless `plan_clearance_m` is set.
//!
//! A shortest path touches every convex corner it turns round at the
//! footprint's radius, and a string-pulled one runs straight from corner to
//! corner. A local planner that scores the cost under the robot's true
//! shape cannot tell such a corner from a door jamb: both lie in the
//! costmap's inscribed band. Pushing the plan away from obstacle cells, up
//! to `plan_clearance_m` beyond the footprint where that room exists,
//! separates the two: past a wall or a corner the plan keeps its distance,
//! and in a doorway narrower than that the pushes from both jambs cancel and
//! the plan runs down the middle.
//!
//! The push is an elastic band on the plan's poses: each movable pose is
//! pushed away from the obstacle cells nearer than the wanted distance
//! (their weighted mean direction, by half the largest shortfall) and
//! pulled towards the midpoint of its neighbours, for a fixed number of
//! rounds. A move is taken only if it leaves the pose no nearer an
//! obstacle than it was (short of the wanted distance) and the pose stays
//! as valid as it was (no
//! obstacle cell under the footprint, no more uncertain cells than C_N or
//! than before, and no unknown cell where there was none: a segment that
//! had to keep to known space still does). No pose moves farther than
//! `plan_clearance_m` from where it was, and the moves fade out towards the
//! poses that must stay (the robot's position, the goal, the NBV pose), so
//! the plan still starts, looks and ends where the planner decided. Only the
//! plan handed to the local planner changes: every length the planner
//! compares (hypotheses, the objective, nbv-opt's worth) is that of the
//! shortest path.

use crate::budget::Until;
use crate::cells::CellClass;
use crate::footprint::FootprintCounts;
use crate::geometry::Pose2;
use crate::snapshot::Snapshot;
use rayon::prelude::*;

/// Rounds of the elastic band. Each moves a pose by at most half its
/// shortfall, so after 16 rounds a pose that can reach its distance has
/// closed all but 2^-16 of the gap (a few cells' worth in the first six).
const ROUNDS: usize = 16;

/// How strongly a pose is pulled towards the midpoint of its neighbours
/// each round: enough to keep a pushed stretch smooth, weaker than the push,
/// so that corners are still rounded away from the obstacle.
const SMOOTHING: f64 = 0.25;

/// A move shorter than this (m) is not a move: no validity check, and the
/// pose keeps its heading.
const NO_MOVE_M: f64 = 1e-6;

/// The plan `plan`, pushed away from obstacle cells to keep `clearance_m`
/// beyond the footprint where the map has the room (see the module text).
/// The first and last poses and those at `fixed` stay where they are. Past
/// `until` the rounds stop; every intermediate plan is valid, so the
/// result is too.
pub fn keep_clearance(
    snap: &Snapshot,
    plan: Vec<Pose2>,
    fixed: &[Pose2],
    clearance_m: f64,
    until: &Until,
) -> Vec<Pose2> {
    // A NaN clearance is refused by validation; `<= 0` keeps it inert anyway.
    if clearance_m.is_nan() || clearance_m <= 0.0 || plan.len() < 3 || until.reached() {
        return plan;
    }
    let g = snap.geometry();
    let res = g.resolution;
    // Centre to the centre of an obstacle cell: the footprint touches a
    // cell whose nearest point is within its radius, so half a cell more.
    let wanted = snap.footprint.radius_m() + clearance_m + 0.5 * res;
    // A position farther than this from every uncertain or unknown cell
    // centre (or the grid's edge) has none in its footprint: with no
    // obstacle cell in it either, nothing to count. (A cell's square
    // reaches half a diagonal beyond its centre.)
    let untouched = snap.footprint.radius_m() + 0.5 * std::f64::consts::SQRT_2 * res + 1e-6;
    let around = surroundings(snap, &plan, wanted + clearance_m);
    let weight = fade(&plan, fixed, wanted);
    let before: Vec<FootprintCounts> = plan
        .iter()
        .zip(&weight)
        .zip(&around)
        .map(|((p, &w), a)| {
            if w > 0.0 && a.unsure_m <= untouched {
                snap.footprint.counts_at(&snap.classes, p.x, p.y)
            } else {
                FootprintCounts::default()
            }
        })
        .collect();
    let origin: Vec<(f64, f64)> = plan.iter().map(|p| (p.x, p.y)).collect();
    // Smoothing pulls a pose at a bend towards the corner inside it; no
    // pose may end nearer an obstacle than it was, short of the wanted
    // distance.
    let floor: Vec<f64> = origin
        .iter()
        .zip(&around)
        .map(|(&o, a)| nearest(&a.obstacles, o).min(wanted))
        .collect();
    let mut at = origin.clone();
    // Only a pose that moved, or whose neighbour moved, can move again.
    let mut moved = vec![true; at.len()];
    for _ in 0..ROUNDS {
        if until.reached() {
            break;
        }
        // Each pose's move reads only the last round's positions, so the
        // poses are moved in parallel and the plan is the same on any
        // number of threads: on a long plan past many obstacle cells (a
        // maze's 14 000 poses, 50 cells each) the rounds are most of a
        // call, and rayon's threads are already the core's for scoring.
        let step = |i: usize| -> Option<(f64, f64)> {
            if i == 0 || i + 1 == at.len() {
                return None;
            }
            if weight[i] <= 0.0 || !(moved[i - 1] || moved[i] || moved[i + 1]) {
                return None;
            }
            let (x, y) = at[i];
            let obstacles = &around[i].obstacles;
            let (px, py) = push(obstacles, (x, y), wanted);
            let (mx, my) = (
                0.5 * (at[i - 1].0 + at[i + 1].0),
                0.5 * (at[i - 1].1 + at[i + 1].1),
            );
            let (mut nx, mut ny) = (x + px + SMOOTHING * (mx - x), y + py + SMOOTHING * (my - y));
            // No farther from where the planner put it than the clearance,
            // less near a pose that stays.
            let (ox, oy) = origin[i];
            let (off, most) = ((nx - ox).hypot(ny - oy), weight[i] * clearance_m);
            if off > most {
                nx = ox + (nx - ox) * most / off;
                ny = oy + (ny - oy) * most / off;
            }
            if (nx - x).hypot(ny - y) <= NO_MOVE_M {
                return None;
            }
            // The nearest obstacle cell and whether the footprint touches
            // one, in one pass over the list; uncertain and unknown cells
            // need counting only where some lie near.
            let (near2, touches) = obstacles.iter().fold((f64::INFINITY, false), |(m, t), &c| {
                (m.min(squared(c, (nx, ny))), t || touched(snap, c, (nx, ny)))
            });
            (near2.sqrt() >= floor[i]
                && !touches
                && (around[i].unsure_m - (nx - ox).hypot(ny - oy) > untouched
                    || still_valid(snap, &before[i], nx, ny)))
            .then_some((nx, ny))
        };
        let moves: Vec<Option<(f64, f64)>> = (0..at.len()).into_par_iter().map(step).collect();
        let mut any = false;
        for ((p, m), now) in at.iter_mut().zip(&mut moved).zip(&moves) {
            *m = now.is_some();
            if let Some(q) = now {
                *p = *q;
                any = true;
            }
        }
        if !any {
            break;
        }
    }
    let mut out = Vec::with_capacity(plan.len());
    for (i, p) in plan.iter().enumerate() {
        let (x, y) = at[i];
        let shifted = (x - origin[i].0).hypot(y - origin[i].1) > NO_MOVE_M;
        let yaw = if shifted {
            let (a, b) = if i + 1 < at.len() {
                (at[i], at[i + 1])
            } else {
                (at[i - 1], at[i])
            };
            (b.1 - a.1).atan2(b.0 - a.0)
        } else {
            p.yaw
        };
        out.push(Pose2::new(x, y, yaw));
    }
    out
}

/// The push on a pose at `(x, y)` away from the obstacle cell centres
/// `cells` nearer than `wanted`: their mean direction weighted by each
/// cell's shortfall, times half the largest shortfall. Between two jambs
/// the directions cancel, so the push centres the pose instead of
/// bouncing it from one to the other.
fn push(cells: &[(f64, f64)], (x, y): (f64, f64), wanted: f64) -> (f64, f64) {
    let (mut vx, mut vy, mut total, mut worst) = (0.0, 0.0, 0.0, 0.0f64);
    let wanted2 = wanted * wanted;
    for &(cx, cy) in cells {
        // Squared first: most cells of the list are farther than wanted.
        let d2 = (x - cx) * (x - cx) + (y - cy) * (y - cy);
        if d2 >= wanted2 || d2 < 1e-18 {
            continue;
        }
        let d = d2.sqrt();
        let short = wanted - d;
        vx += short * (x - cx) / d;
        vy += short * (y - cy) / d;
        total += short;
        worst = worst.max(short);
    }
    if total <= 0.0 {
        return (0.0, 0.0);
    }
    let scale = 0.5 * worst / total;
    (vx * scale, vy * scale)
}

/// Whether the footprint at `(x, y)` touches the square of the cell
/// centred at `c`: the rule of [`crate::footprint::Footprint::for_each_at`].
fn touched(snap: &Snapshot, (cx, cy): (f64, f64), (x, y): (f64, f64)) -> bool {
    let half = 0.5 * snap.geometry().resolution;
    let r = snap.footprint.radius_m();
    let (gx, gy) = (
        ((cx - x).abs() - half).max(0.0),
        ((cy - y).abs() - half).max(0.0),
    );
    gx * gx + gy * gy <= r * r + 1e-9
}

/// Distance from `(x, y)` to the nearest of the cell centres `cells`.
fn nearest(cells: &[(f64, f64)], p: (f64, f64)) -> f64 {
    cells
        .iter()
        .map(|&c| squared(c, p))
        .fold(f64::INFINITY, f64::min)
        .sqrt()
}

/// Squared distance between two points.
#[inline]
fn squared((cx, cy): (f64, f64), (x, y): (f64, f64)) -> f64 {
    (x - cx) * (x - cx) + (y - cy) * (y - cy)
}

/// Whether a pose moved to `(x, y)` is as valid as it was with the
/// footprint counts `before`: no obstacle cell, no more uncertain cells
/// than C_N (or than before, in an uncertain goal region), and no unknown
/// cell if there was none.
fn still_valid(snap: &Snapshot, before: &FootprintCounts, x: f64, y: f64) -> bool {
    let now = snap.footprint.counts_at(&snap.classes, x, y);
    now.obstacle == 0
        && now.uncertain <= snap.c_n.max(before.uncertain)
        && (before.unknown > 0 || now.unknown == 0)
}

/// What lies round one pose of the plan.
struct Surroundings {
    /// Centres of the obstacle cells within the radius asked for.
    obstacles: Vec<(f64, f64)>,
    /// Distance to the nearest centre of an uncertain or unknown cell, or
    /// of a cell off the grid (unknown), up to the radius asked for.
    unsure_m: f64,
}

/// Poses that share one read of the grid: at most four half-cell steps
/// apart, so the read is a little wider than one pose's and four times
/// fewer.
const SHARED: usize = 4;

/// For each pose, what lies within `radius_m` of it. Read once, for
/// [`SHARED`] consecutive poses at a time: a pose never moves farther than
/// the clearance, and the radius covers that.
fn surroundings(snap: &Snapshot, plan: &[Pose2], radius_m: f64) -> Vec<Surroundings> {
    let g = snap.geometry();
    let classes = snap.classes.classes();
    let [x0, y0, x1, y1] = g.bounds();
    let r2 = radius_m * radius_m;
    // Each group reads the grid by itself: in parallel, in order.
    let groups: Vec<Vec<Surroundings>> = plan
        .par_chunks(SHARED)
        .map(|group| {
            let (lo_x, hi_x, lo_y, hi_y) = group.iter().fold(
                (
                    f64::INFINITY,
                    f64::NEG_INFINITY,
                    f64::INFINITY,
                    f64::NEG_INFINITY,
                ),
                |(a, b, c, d), p| (a.min(p.x), b.max(p.x), c.min(p.y), d.max(p.y)),
            );
            let (lx, ly) = g.cell_of_signed(lo_x - radius_m, lo_y - radius_m);
            let (hx, hy) = g.cell_of_signed(hi_x + radius_m, hi_y + radius_m);
            let mut here: Vec<Surroundings> = group
                .iter()
                .map(|p| {
                    // The cells just off the grid are unknown.
                    let edge =
                        (p.x - x0).min(x1 - p.x).min(p.y - y0).min(y1 - p.y) + 0.5 * g.resolution;
                    Surroundings {
                        obstacles: Vec::new(),
                        unsure_m: edge.min(radius_m),
                    }
                })
                .collect();
            let mut unsure2: Vec<f64> = here.iter().map(|h| h.unsure_m * h.unsure_m).collect();
            for iy in ly.max(0)..=hy.min(g.height as i64 - 1) {
                let row = iy as usize * g.width;
                for ix in lx.max(0)..=hx.min(g.width as i64 - 1) {
                    let class = classes[row + ix as usize];
                    if class == CellClass::Free {
                        continue;
                    }
                    let (cx, cy) = g.center(ix as usize, iy as usize);
                    for ((p, h), u2) in group.iter().zip(&mut here).zip(&mut unsure2) {
                        let d2 = (cx - p.x) * (cx - p.x) + (cy - p.y) * (cy - p.y);
                        if class != CellClass::Obstacle {
                            *u2 = u2.min(d2);
                        } else if d2 <= r2 {
                            h.obstacles.push((cx, cy));
                        }
                    }
                }
            }
            for (h, u2) in here.iter_mut().zip(unsure2) {
                h.unsure_m = u2.sqrt();
            }
            here
        })
        .collect();
    groups.into_iter().flatten().collect()
}

/// How far each pose may move, as a fraction of the clearance: 0 at the
/// first and last poses and at the poses standing on one of `fixed`,
/// rising linearly with the distance along the plan to the nearest of
/// them, 1 from `span_m` on. A pose next
/// to a fixed one barely moves, so the plan still leaves the start, passes
/// the NBV pose and arrives at the goal with the planner's own headings.
fn fade(plan: &[Pose2], fixed: &[Pose2], span_m: f64) -> Vec<f64> {
    let n = plan.len();
    let pinned = |i: usize| {
        i == 0
            || i + 1 == n
            || fixed
                .iter()
                .any(|f| f.distance_to(plan[i].x, plan[i].y) < NO_MOVE_M)
    };
    let mut along = vec![f64::INFINITY; n];
    let mut s = f64::INFINITY;
    for i in 0..n {
        if pinned(i) {
            s = 0.0;
        } else {
            s += plan[i].distance(&plan[i - 1]);
        }
        along[i] = s;
    }
    s = f64::INFINITY;
    for i in (0..n).rev() {
        if pinned(i) {
            s = 0.0;
        } else {
            s += plan[i].distance(&plan[i + 1]);
        }
        along[i] = along[i].min(s);
    }
    along.iter().map(|&a| (a / span_m).min(1.0)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::budget::Deadline;
    use crate::cells::Thresholds;
    use crate::geometry::path_length;
    use crate::hypotheses::with_headings;
    use crate::map::DenseGrid;
    use crate::params::Params;
    use crate::snapshot::Snapshot;
    use std::collections::BTreeMap;

    /// A snapshot of an ASCII map (0.1 m cells) with the paper's classes
    /// and C_N, footprint radius `radius_m`.
    fn snap(art: &str, radius_m: f64) -> (Snapshot, BTreeMap<char, (f64, f64)>) {
        let map = DenseGrid::from_ascii(art, 0.1).unwrap();
        let p = Params::default();
        let thresholds = Thresholds::Uncertainty {
            p_l: p.p_l,
            p_h: p.p_h,
        };
        let s = Snapshot::new(
            &map.grid,
            thresholds,
            radius_m,
            p.c_n,
            None,
            &Deadline::none(),
        );
        (s.unwrap(), map.marks)
    }

    /// Poses every 0.05 m on the straight line from `a` to `b`.
    fn line(a: (f64, f64), b: (f64, f64)) -> Vec<Pose2> {
        let n = ((b.0 - a.0).hypot(b.1 - a.1) / 0.05).ceil() as usize;
        let pts: Vec<(f64, f64)> = (0..=n)
            .map(|k| {
                let t = k as f64 / n as f64;
                (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1))
            })
            .collect();
        with_headings(&pts, 0.0, None)
    }

    /// Distance from `(x, y)` to the nearest obstacle cell centre.
    fn nearest(snap: &Snapshot, x: f64, y: f64) -> f64 {
        let g = snap.geometry();
        (0..g.len())
            .filter(|&i| snap.classes.class(i) == CellClass::Obstacle)
            .map(|i| {
                let (cx, cy) = g.center_of_index(i);
                (cx - x).hypot(cy - y)
            })
            .fold(f64::INFINITY, f64::min)
    }

    // A wall along the top, a plan 0.3 m below it (just clear of a 0.2 m
    // footprint). Four metres long, so the middle is far from both ends.
    const WALL: &str = "
        ##########################################
        ..........................................
        ..........................................
        A........................................B
        ..........................................
        ..........................................
        ..........................................
        ..........................................
        ..........................................";

    #[test]
    fn a_plan_along_a_wall_keeps_its_distance_in_the_middle_and_its_ends() {
        let (s, m) = snap(WALL, 0.2);
        let plan = line(m[&'A'], m[&'B']);
        let kept = keep_clearance(&s, plan.clone(), &[], 0.15, &Until::never());
        assert_eq!(kept.len(), plan.len());
        assert_eq!(kept[0], plan[0]);
        assert_eq!(kept.last(), plan.last());
        let mid = kept.len() / 2;
        let before = nearest(&s, plan[mid].x, plan[mid].y);
        let after = nearest(&s, kept[mid].x, kept[mid].y);
        // Wanted: 0.2 + 0.15 + 0.05 centre to cell centre; reached to
        // within a few millimetres, and never beyond the clearance.
        assert!((before - 0.3).abs() < 0.01, "{before}");
        assert!((after - 0.4).abs() < 0.01, "{after}");
        for (k, p) in kept.iter().zip(&plan) {
            assert!(k.distance(p) <= 0.15 + 1e-9);
            assert!(s.footprint.counts_at(&s.classes, k.x, k.y).obstacle == 0);
        }
        // Away from the wall, so still heading along it in the middle.
        assert!(kept[mid].yaw.abs() < 0.05, "{}", kept[mid].yaw);
    }

    #[test]
    fn the_band_moves_the_plan_alike_on_one_thread_and_on_four() {
        // A 30 m corridor with jambs on both sides every metre or so, so
        // that most of its 600 poses move in most rounds and the rounds
        // are long enough to be shared among threads.
        let w = 300;
        let jambs = |row: usize| -> String {
            (0..w)
                .map(|x| {
                    if (x + 7 * row).is_multiple_of(11) {
                        '#'
                    } else {
                        '.'
                    }
                })
                .collect()
        };
        let wall = "#".repeat(w);
        let mid: String = (0..w)
            .map(|x| match x {
                0 => 'A',
                _ if x == w - 1 => 'B',
                _ => '.',
            })
            .collect();
        let art = [
            wall.clone(),
            jambs(1),
            ".".repeat(w),
            mid,
            ".".repeat(w),
            jambs(5),
            wall,
        ]
        .join("\n");
        let (s, m) = snap(&art, 0.15);
        let plan = line(m[&'A'], m[&'B']);
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| keep_clearance(&s, plan.clone(), &[], 0.1, &Until::never()))
        };
        let one = run(1);
        assert_ne!(one, plan, "the band moved nothing: no test");
        for _ in 0..3 {
            assert_eq!(one, run(4));
        }
    }

    #[test]
    fn nothing_moves_without_a_clearance_or_without_an_obstacle_near() {
        let (s, m) = snap(WALL, 0.2);
        let plan = line(m[&'A'], m[&'B']);
        assert_eq!(
            keep_clearance(&s, plan.clone(), &[], 0.0, &Until::never()),
            plan
        );
        // 0.05 m clearance: wanted 0.3, and the plan is 0.3 away already.
        assert_eq!(
            keep_clearance(&s, plan.clone(), &[], 0.05, &Until::never()),
            plan
        );
    }

    // A door two cells wider than a 0.25 m footprint's diameter, and a plan
    // through it off the centre line.
    const DOOR: &str = "
        ..........A..........
        .....................
        .....................
        .....................
        .....................
        .....................
        .....................
        #########...#########
        #########...#########
        .....................
        .....................
        .....................
        .....................
        .....................
        .....................
        ..........B..........";

    #[test]
    fn a_plan_through_a_door_narrower_than_the_clearance_runs_down_its_middle() {
        let (s, m) = snap(DOOR, 0.1);
        let (a, b) = (m[&'A'], m[&'B']);
        // Off the door's centre line by 0.04 m, as a grid path may be.
        let plan = line((a.0 - 0.04, a.1), (b.0 - 0.04, b.1));
        let kept = keep_clearance(&s, plan.clone(), &[], 0.3, &Until::never());
        let in_door = kept
            .iter()
            .filter(|p| (p.y - 0.8).abs() < 0.1)
            .collect::<Vec<_>>();
        assert!(!in_door.is_empty());
        for p in in_door {
            assert!((p.x - a.0).abs() < 0.02, "{p:?} vs centre {}", a.0);
        }
        assert!(path_length(&kept) < path_length(&plan) + 0.1);
    }

    // A convex corner the plan turns round at the footprint's radius.
    const CORNER: &str = "
        ..................
        ..................
        ..................
        ..................
        ..................
        ..........########
        ..........########
        ..........########
        ..........########
        ..........########";

    #[test]
    fn a_plan_round_a_corner_keeps_off_it_and_pinned_poses_stay() {
        let (s, _) = snap(CORNER, 0.2);
        // From below-left of the corner up past it and right along its top,
        // through the point diagonally off the corner cell at 0.25 m.
        let corner = s.geometry().center(10, 4);
        let bend = (corner.0 - 0.05 - 0.18, corner.1 + 0.05 + 0.18);
        let mut plan = line((bend.0, 0.05), bend);
        plan.extend(line(bend, (1.75, bend.1)).into_iter().skip(1));
        let close = nearest(&s, bend.0, bend.1);
        let at = plan
            .iter()
            .position(|p| p.distance_to(bend.0, bend.1) < 1e-9)
            .unwrap();
        let kept = keep_clearance(&s, plan.clone(), &[], 0.15, &Until::never());
        let clear = kept[at];
        // Wanted: 0.2 + 0.15 + 0.05 from the corner cell's centre.
        let after = nearest(&s, clear.x, clear.y);
        assert!(close < 0.33 && after > 0.39, "{close} -> {after}");
        // Pinned at the bend: it stays, and so nearly do its neighbours.
        let pinned = keep_clearance(&s, plan.clone(), &[plan[at]], 0.15, &Until::never());
        assert_eq!(pinned[at], plan[at]);
        assert!(pinned[at + 1].distance(&plan[at + 1]) < 0.02);
    }

    #[test]
    fn a_plan_through_unknown_space_is_not_pushed_into_it_from_known_space() {
        // The plan runs in known free space 0.3 m under a wall, unknown
        // space 0.3 m below it. Its footprints held no unknown cell, so
        // they may not come to hold one.
        let art = "
            ##########################################
            ..........................................
            ..........................................
            A........................................B
            ..........................................
            ..........................................
            ??????????????????????????????????????????
            ??????????????????????????????????????????";
        let (s, m) = snap(art, 0.2);
        let plan = line(m[&'A'], m[&'B']);
        let kept = keep_clearance(&s, plan.clone(), &[], 0.15, &Until::never());
        let unknown = |p: &Pose2| s.footprint.counts_at(&s.classes, p.x, p.y).unknown;
        let mut moved = 0;
        for (k, p) in kept.iter().zip(&plan) {
            // At the ends the footprint reaches off the map (unknown).
            if unknown(p) == 0 {
                assert_eq!(unknown(k), 0, "{p:?} -> {k:?}");
            }
            moved += usize::from(k.distance(p) > 0.01);
        }
        // It did move, away from the wall, as far as the unknown allows.
        assert!(moved > plan.len() / 2, "{moved} of {}", plan.len());
    }
}
