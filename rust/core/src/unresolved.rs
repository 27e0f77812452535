//! Uncertain cells that looks from near do not resolve (not in the paper;
//! docs/DESIGN.md §38).
//!
//! The planner treats an N cell as something a view resolves (§36): when
//! no path exists under the usual rule, it searches again with uncertain
//! cells tolerated, so that "unreachable" rests on obstacle cells alone.
//! Some N cells never resolve. A 0.25 m cell that straddles an obstacle's
//! face holds part of the face and part of the free space in front of it:
//! every look gives it hits and misses, and it stays N however near the
//! sensor comes. A box whose faces hold a run of such cells then always
//! keeps a tolerated way in, a goal inside it is never declared
//! unreachable, and move_base, whose local planner sees the face in its
//! own costmap and stops short of it, never aborts the goal.
//!
//! So the planner counts, per cell, the looks taken from within
//! `opt_resolve_range_m` (the sensor's reliable range: within it one look
//! settles a free or an occupied cell) with the cell in the camera's field
//! of view and unoccluded (V(c, p) ≥ ½ on the planning grid) that left the
//! cell N. After `unresolved_looks` of them the cell is *unresolved*, and
//! no plan pose may stand on it, under either search rule. A footprint may
//! still overlap it: a doorway's jambs straddle cells too, and the robot
//! passes between them, not through them. A cell seen free forgets its
//! count (it was being resolved); one seen occupied keeps it (a straddling
//! cell flips between N and O, and O blocks anyway).
//!
//! What is counted is the map, not the goal: the counts outlive goals and
//! [`crate::GlobalPlanner::reset`]. Cells are keyed by their position on
//! the world's grid, so that a map that grows (its origin moves by whole
//! cells) keeps them; a change of resolution forgets them all.

use crate::cells::{CellClass, ClassGrid, Thresholds};
use crate::geometry::Pose2;
use crate::map::{GridGeometry, OccupancyMap};
use crate::params::Params;
use crate::planner::MapView;
use crate::snapshot::Snapshot;
use crate::visibility::{visibility, Camera};
use std::collections::BTreeMap;

/// Views waiting for the map that holds them; a caller reporting views
/// faster than it plans keeps the newest (older ones saw the same cells).
const MAX_PENDING_VIEWS: usize = 64;

/// A look counts when V(c, p) of the cell from the view is at least this:
/// the cells in between are more likely free than not.
const MIN_VISIBILITY: f64 = 0.5;

/// The per-cell counts of unresolving looks.
#[derive(Debug, Clone, Default)]
pub struct Unresolved {
    resolution: f64,
    counts: BTreeMap<(i64, i64), u32>,
    /// The map stamp whose looks were counted last.
    counted_stamp: Option<u64>,
    pending: Vec<MapView>,
    /// Whether the caller reports its views ([`Unresolved::observe`]);
    /// without, each new map counts one look from the robot's pose at the
    /// call.
    views_reported: bool,
}

/// A cell's key: its position on the world's grid of `g`'s resolution.
fn key(g: &GridGeometry, ix: usize, iy: usize) -> (i64, i64) {
    let (x, y) = g.center(ix, iy);
    (
        (x / g.resolution).floor() as i64,
        (y / g.resolution).floor() as i64,
    )
}

/// The cell of `g` a key stands for, if on the grid.
fn cell(g: &GridGeometry, (kx, ky): (i64, i64)) -> Option<(usize, usize)> {
    g.cell_of(
        (kx as f64 + 0.5) * g.resolution,
        (ky as f64 + 0.5) * g.resolution,
    )
}

/// The class of cell (ix, iy) in the map itself (the snapshot's classes
/// have the robot's own footprint cleared).
fn raw_class(map: &dyn OccupancyMap, params: &Params, ix: usize, iy: usize) -> CellClass {
    Thresholds::Uncertainty {
        p_l: params.p_l,
        p_h: params.p_h,
    }
    .class_of(map.occupancy(ix, iy))
}

impl Unresolved {
    /// Notes a map update and where it was taken from.
    pub fn observe(&mut self, view: MapView) {
        self.views_reported = true;
        if self.pending.len() == MAX_PENDING_VIEWS {
            self.pending.remove(0);
        }
        self.pending.push(view);
    }

    /// Counts the looks that `map` (stamp `map_stamp`) holds and not yet
    /// counted; `robot` is the robot's pose at the call.
    pub fn update(
        &mut self,
        map: &dyn OccupancyMap,
        grid: &ClassGrid,
        map_stamp: u64,
        robot: Pose2,
        params: &Params,
    ) {
        if self.counted_stamp == Some(map_stamp) {
            return;
        }
        self.counted_stamp = Some(map_stamp);
        let g = *grid.geometry();
        if self.resolution != g.resolution {
            self.counts.clear();
            self.resolution = g.resolution;
        }
        let looks: Vec<Pose2> = if self.views_reported {
            let (held, later): (Vec<MapView>, Vec<MapView>) =
                self.pending.iter().partition(|v| v.stamp <= map_stamp);
            self.pending = later;
            held.into_iter().map(|v| v.pose).collect()
        } else {
            vec![robot]
        };
        let range = params.opt_resolve_range_m.min(params.camera.range_m);
        let reach = (range / g.resolution).ceil() as i64 + 1;
        for look in looks.iter().filter(|p| p.is_finite()) {
            let camera = Camera::at(look, &params.camera);
            let (cx, cy) = g.cell_of_signed(look.x, look.y);
            for iy in (cy - reach).max(0)..=(cy + reach).min(g.height as i64 - 1) {
                for ix in (cx - reach).max(0)..=(cx + reach).min(g.width as i64 - 1) {
                    let (ix, iy) = (ix as usize, iy as usize);
                    let (x, y) = g.center(ix, iy);
                    // The column at the camera's own height: the ground
                    // below a face a few decimetres away is under the
                    // image's lower edge, the face itself is not.
                    if (x - look.x).hypot(y - look.y) > range
                        || raw_class(map, params, ix, iy) != CellClass::Uncertain
                        || camera.project(x, y, params.camera.height_m).is_none()
                        || visibility(grid, look.x, look.y, g.index(ix, iy), MIN_VISIBILITY)
                            < MIN_VISIBILITY
                    {
                        continue;
                    }
                    *self.counts.entry(key(&g, ix, iy)).or_insert(0) += 1;
                }
            }
        }
        // Cells now free (or unknown, or off the grid) were being resolved.
        self.counts.retain(|&k, _| {
            cell(&g, k).is_some_and(|(ix, iy)| {
                matches!(
                    raw_class(map, params, ix, iy),
                    CellClass::Uncertain | CellClass::Obstacle
                )
            })
        });
    }

    /// The unresolved cells of `snap`'s grid that are N there, except those
    /// the robot's disc at `robot` covers (the robot plans its way out of
    /// where it stands).
    pub fn cells(&self, snap: &Snapshot, robot: Pose2, params: &Params) -> Vec<(usize, usize)> {
        let g = snap.geometry();
        if self.resolution != g.resolution {
            return Vec::new();
        }
        self.counts
            .iter()
            .filter(|&(_, &n)| n >= params.unresolved_looks)
            .filter_map(|(&k, _)| cell(g, k))
            .filter(|&(ix, iy)| {
                let (x, y) = g.center(ix, iy);
                snap.classes.class(g.index(ix, iy)) == CellClass::Uncertain
                    && (x - robot.x).hypot(y - robot.y) > params.footprint_radius_m
            })
            .collect()
    }

    /// How many cells have at least one unresolving look counted.
    pub fn tracked(&self) -> usize {
        self.counts.len()
    }
}
