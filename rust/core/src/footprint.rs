//! The footprint c(p) of a pose (Sec. III) and the collision rules built on it.
//!
//! c(p) is the set of cells that the disc of the robot's circumscribed
//! radius around the pose's position touches (docs/DESIGN.md §2):
//! "the neighborhood shape and size are chosen in order to fully
//! contain the robot's footprint" (Sec. III). Counting only cells whose
//! *centres* lie in the disc would let a pose sit a quarter cell from an
//! obstacle cell's corner — closer than the robot's own radius.
//!
//! Three rules read the classes of c(p):
//! * **A\* validity** (Sec. IV-A): no O cell, at most C_N N cells; U is free.
//! * **RRT safety** (Sec. IV-A, "all poses along each path can be safely
//!   reached"): no O, no U, at most C_N N cells.
//! * **Stage-2 safety** (Sec. IV-B): every cell is F.
//!
//! Cells off the grid count as unknown.

use crate::cells::{CellClass, ClassGrid};
use crate::map::GridGeometry;

/// The most cells one footprint may cover. Every planning step costs a
/// multiple of |c(p)| — the footprint dilations of [`crate::bitgrid`]
/// O(|M|·√|c(p)|/64), the N counts near N cells O(√|c(p)|) each, each
/// collision check and each pose of a path O(|c(p)|) — so this bounds the work of a
/// call on a given map: 4 096 cells is a disc of about 36 cells radius
/// (9 m at 0.25 m, 1.8 m at 0.05 m), far more than a ground robot on a
/// map fine enough to plan for it needs.
pub const MAX_FOOTPRINT_CELLS: usize = 4096;

/// The cell offsets of a disc footprint.
#[derive(Debug, Clone)]
pub struct Footprint {
    radius_m: f64,
    offsets: Vec<(i32, i32)>,
    /// The same cells as one span per row, (dy, lowest dx, highest dx),
    /// widest first. A disc touches a contiguous run of squares in every row.
    rows_by_width: Vec<(i32, i32, i32)>,
    reach: i32,
    /// For each step (dx, dy) to one of the 8 neighbouring cells (index
    /// `(dx + 1) * 3 + dy + 1`), the offsets from the new pose of the cells
    /// its footprint holds and the old pose's does not: along a path of
    /// neighbouring cells only these are new, an edge of the disc instead
    /// of all of it (about 2·√|c(p)| cells of |c(p)|).
    entering: [Vec<(i32, i32)>; 9],
}

/// Per-class cell counts inside one footprint.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FootprintCounts {
    /// O cells in the footprint.
    pub obstacle: u32,
    /// N cells in the footprint.
    pub uncertain: u32,
    /// U cells in the footprint.
    pub unknown: u32,
    /// F cells in the footprint.
    pub free: u32,
}

impl FootprintCounts {
    /// A\* validity: no O, at most `c_n` N; U is free.
    pub fn passable(&self, c_n: u32) -> bool {
        self.obstacle == 0 && self.uncertain <= c_n
    }

    /// RRT safety: also no U.
    pub fn safe(&self, c_n: u32) -> bool {
        self.passable(c_n) && self.unknown == 0
    }

    /// Stage-2 safety: every cell free.
    pub fn all_free(&self) -> bool {
        self.obstacle == 0 && self.uncertain == 0 && self.unknown == 0
    }
}

impl Footprint {
    /// The footprint of a disc of `radius_m` on a grid of `resolution`.
    pub fn new(radius_m: f64, resolution: f64) -> Self {
        let reach = (radius_m / resolution).floor() as i32 + 1;
        let mut offsets = Vec::new();
        for dy in -reach..=reach {
            for dx in -reach..=reach {
                let gap = |d: i32| (f64::from(d.abs()) * resolution - 0.5 * resolution).max(0.0);
                if touches(gap(dx), gap(dy), radius_m) {
                    offsets.push((dx, dy));
                }
            }
        }
        let reach = offsets
            .iter()
            .map(|&(dx, dy)| dx.abs().max(dy.abs()))
            .max()
            .unwrap_or(0);
        let mut rows: Vec<(i32, i32, i32)> = Vec::new();
        for &(dx, dy) in &offsets {
            match rows.last_mut() {
                Some(r) if r.0 == dy => {
                    r.1 = r.1.min(dx);
                    r.2 = r.2.max(dx);
                }
                _ => rows.push((dy, dx, dx)),
            }
        }
        debug_assert_eq!(
            rows.iter().map(|r| (r.2 - r.1 + 1) as usize).sum::<usize>(),
            offsets.len()
        );
        debug_assert!(rows.iter().all(|r| r.1 == -r.2));
        rows.sort_by_key(|r| (-(r.2 - r.1), r.0.abs(), r.0));
        let side = 2 * reach + 1;
        let mut inside = vec![false; (side * side) as usize];
        for &(dx, dy) in &offsets {
            inside[((dy + reach) * side + dx + reach) as usize] = true;
        }
        let holds = |dx: i32, dy: i32| {
            dx.abs() <= reach
                && dy.abs() <= reach
                && inside[((dy + reach) * side + dx + reach) as usize]
        };
        let entering = std::array::from_fn(|k| {
            let (sx, sy) = (k as i32 / 3 - 1, k as i32 % 3 - 1);
            if (sx, sy) == (0, 0) {
                return Vec::new();
            }
            // Cell (new pose + o) lies in the old pose's footprint when
            // o + step is one of its offsets.
            offsets
                .iter()
                .copied()
                .filter(|&(dx, dy)| !holds(dx + sx, dy + sy))
                .collect()
        });
        Self {
            radius_m,
            offsets,
            rows_by_width: rows,
            reach,
            entering,
        }
    }

    /// The footprint's rows as (dy, lowest dx, highest dx), widest first.
    /// A disc around a cell centre is symmetric: lowest dx = −highest dx.
    pub fn row_spans(&self) -> &[(i32, i32, i32)] {
        &self.rows_by_width
    }

    /// Cells covered by one footprint, |c(p)|.
    pub fn cells(&self) -> usize {
        self.offsets.len()
    }

    /// The footprint of a disc of `radius_m` on a grid of `resolution`, or
    /// an error when it covers more than [`MAX_FOOTPRINT_CELLS`] cells
    /// (checked before the offsets are built, so no radius allocates more).
    pub fn bounded(radius_m: f64, resolution: f64) -> Result<Self, String> {
        let side = 2.0 * (radius_m / resolution).floor() + 3.0;
        // The disc holds at most its bounding square and at least ~π/4 of it.
        if !(side.is_finite() && side * side * 0.7 <= MAX_FOOTPRINT_CELLS as f64 * 1.1) {
            return Err(footprint_too_large(
                radius_m,
                resolution,
                side * side * 0.785,
            ));
        }
        let f = Self::new(radius_m, resolution);
        if f.cells() > MAX_FOOTPRINT_CELLS {
            return Err(footprint_too_large(radius_m, resolution, f.cells() as f64));
        }
        Ok(f)
    }

    /// The radius the footprint was made for (m).
    pub fn radius_m(&self) -> f64 {
        self.radius_m
    }

    /// Offsets (cells) of the footprint of a pose at a cell centre.
    pub fn offsets(&self) -> &[(i32, i32)] {
        &self.offsets
    }

    /// Largest offset along either axis (cells).
    pub fn reach(&self) -> i32 {
        self.reach
    }

    /// Calls `f` with every cell of the footprint of a pose at the centre of
    /// cell (ix, iy): `Some(index)` on the grid, `None` off it.
    pub fn for_each_at_cell(
        &self,
        g: &GridGeometry,
        ix: usize,
        iy: usize,
        mut f: impl FnMut(Option<usize>),
    ) {
        for &(dx, dy) in &self.offsets {
            let x = ix as i64 + i64::from(dx);
            let y = iy as i64 + i64::from(dy);
            if x >= 0 && y >= 0 && (x as usize) < g.width && (y as usize) < g.height {
                f(Some(g.index(x as usize, y as usize)));
            } else {
                f(None);
            }
        }
    }

    /// Calls `f` with every cell of the footprint of a pose at an arbitrary
    /// position: the cells whose squares the disc touches.
    pub fn for_each_at(&self, g: &GridGeometry, x: f64, y: f64, mut f: impl FnMut(Option<usize>)) {
        // Path poses stand on cell centres: the precomputed offsets are the
        // same cells in the same order, without a distance test per cell.
        if let Some((ix, iy)) = g.cell_of(x, y) {
            if g.center(ix, iy) == (x, y) {
                return self.for_each_at_cell(g, ix, iy, f);
            }
        }
        let r = self.radius_m;
        let (lx, ly) = g.cell_of_signed(x - r, y - r);
        let (hx, hy) = g.cell_of_signed(x + r, y + r);
        for iy in ly..=hy {
            for ix in lx..=hx {
                if !self.cell_touched(g, ix, iy, x, y) {
                    continue;
                }
                if ix >= 0 && iy >= 0 && (ix as usize) < g.width && (iy as usize) < g.height {
                    f(Some(g.index(ix as usize, iy as usize)));
                } else {
                    f(None);
                }
            }
        }
    }

    /// Calls `f` with every cell of the footprints of the poses at `points`
    /// (the cells [`Footprint::for_each_at`] gives for each), a cell once
    /// or more. Where a point is the centre of a cell next to the last
    /// point's cell, only the cells that step brings into the footprint
    /// are visited: the others were visited for the last point. A path of
    /// neighbouring cells thus costs an edge of the disc per pose, not the
    /// whole disc.
    pub fn for_each_along(
        &self,
        g: &GridGeometry,
        points: impl IntoIterator<Item = (f64, f64)>,
        mut f: impl FnMut(Option<usize>),
    ) {
        let mut last: Option<(usize, usize)> = None;
        for (x, y) in points {
            let here = g
                .cell_of(x, y)
                .filter(|&(ix, iy)| g.center(ix, iy) == (x, y));
            match (last, here) {
                (Some((lx, ly)), Some((ix, iy)))
                    if lx.abs_diff(ix) <= 1 && ly.abs_diff(iy) <= 1 =>
                {
                    let k = (ix as i64 - lx as i64 + 1) * 3 + (iy as i64 - ly as i64 + 1);
                    for &(dx, dy) in &self.entering[k as usize] {
                        let cx = ix as i64 + i64::from(dx);
                        let cy = iy as i64 + i64::from(dy);
                        if cx >= 0 && cy >= 0 && (cx as usize) < g.width && (cy as usize) < g.height
                        {
                            f(Some(g.index(cx as usize, cy as usize)));
                        } else {
                            f(None);
                        }
                    }
                }
                _ => self.for_each_at(g, x, y, &mut f),
            }
            last = here;
        }
    }

    /// RRT safety of a pose at an arbitrary position (no O, no U — cells off
    /// the grid count as U — and at most `c_n` N cells), stopping at the
    /// first O or U cell. Same cells as [`Footprint::for_each_at`], visited
    /// over the disc's bounding box only.
    pub fn safe_at(&self, grid: &ClassGrid, x: f64, y: f64, c_n: u32) -> bool {
        let g = grid.geometry();
        let r = self.radius_m;
        let (lx, ly) = g.cell_of_signed(x - r, y - r);
        let (hx, hy) = g.cell_of_signed(x + r, y + r);
        if lx < 0 || ly < 0 || hx >= g.width as i64 || hy >= g.height as i64 {
            // Some footprint cell may lie off the grid: take the general path.
            return self.counts_at(grid, x, y).safe(c_n);
        }
        let classes = grid.classes();
        let mut uncertain = 0;
        for iy in ly..=hy {
            let row = iy as usize * g.width;
            for ix in lx..=hx {
                if !self.cell_touched(g, ix, iy, x, y) {
                    continue;
                }
                match classes[row + ix as usize] {
                    CellClass::Obstacle | CellClass::Unknown => return false,
                    CellClass::Uncertain => uncertain += 1,
                    CellClass::Free => {}
                }
            }
        }
        uncertain <= c_n
    }

    /// Whether the disc around (x, y) touches the square of cell (ix, iy).
    #[inline]
    fn cell_touched(&self, g: &GridGeometry, ix: i64, iy: i64, x: f64, y: f64) -> bool {
        let half = 0.5 * g.resolution;
        let cx = g.origin_x + (ix as f64 + 0.5) * g.resolution;
        let cy = g.origin_y + (iy as f64 + 0.5) * g.resolution;
        touches(
            ((cx - x).abs() - half).max(0.0),
            ((cy - y).abs() - half).max(0.0),
            self.radius_m,
        )
    }

    /// Class counts of the footprint of a pose at an arbitrary position.
    pub fn counts_at(&self, grid: &ClassGrid, x: f64, y: f64) -> FootprintCounts {
        let mut c = FootprintCounts::default();
        self.for_each_at(grid.geometry(), x, y, |cell| {
            match cell.map(|i| grid.class(i)) {
                Some(CellClass::Obstacle) => c.obstacle += 1,
                Some(CellClass::Uncertain) => c.uncertain += 1,
                Some(CellClass::Free) => c.free += 1,
                Some(CellClass::Unknown) | None => c.unknown += 1,
            }
        });
        c
    }

    /// Class counts of the footprint of a pose at the centre of a cell.
    pub fn counts_at_cell(&self, grid: &ClassGrid, index: usize) -> FootprintCounts {
        let g = grid.geometry();
        let (ix, iy) = g.coords(index);
        let mut c = FootprintCounts::default();
        self.for_each_at_cell(g, ix, iy, |cell| match cell.map(|i| grid.class(i)) {
            Some(CellClass::Obstacle) => c.obstacle += 1,
            Some(CellClass::Uncertain) => c.uncertain += 1,
            Some(CellClass::Free) => c.free += 1,
            Some(CellClass::Unknown) | None => c.unknown += 1,
        });
        c
    }
}

/// Whether a disc of `radius` reaches a square whose nearest point lies
/// `gap_x`, `gap_y` away along the axes. A disc of radius 0 still touches
/// the square it stands in.
#[inline]
fn touches(gap_x: f64, gap_y: f64, radius: f64) -> bool {
    gap_x * gap_x + gap_y * gap_y <= radius * radius + 1e-9
}

fn footprint_too_large(radius_m: f64, resolution: f64, cells: f64) -> String {
    format!(
        "footprint_radius_m {radius_m} m covers about {cells:.0} cells of {resolution} m; \
         the planner takes footprints of at most {MAX_FOOTPRINT_CELLS} cells \
         (use a coarser map or a smaller radius)"
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cells::Thresholds;
    use crate::map::DenseGrid;

    fn classes(art: &str) -> ClassGrid {
        let m = DenseGrid::from_ascii(art, 0.25).unwrap().grid;
        ClassGrid::classify(
            &m,
            Thresholds::Uncertainty {
                p_l: 0.18,
                p_h: 0.75,
            },
        )
        .unwrap()
    }

    #[test]
    fn jackal_footprint_covers_the_cells_its_disc_touches() {
        // 0.34 m radius at 0.25 m: the 8 neighbours' nearest points lie 0.125 m
        // (sides) and 0.177 m (corners) away; the next ring 0.375 m: 9 cells.
        let f = Footprint::new(0.34, 0.25);
        assert_eq!(f.offsets().len(), 9);
        // 0.38 m reaches the next ring's four straight neighbours (0.375 m)
        // but not the others ((0.375² + 0.125²)^½ = 0.395 m).
        assert_eq!(Footprint::new(0.38, 0.25).offsets().len(), 13);
        assert_eq!(Footprint::new(0.13, 0.25).offsets().len(), 5);
        assert_eq!(Footprint::new(0.1, 0.25).offsets().len(), 1);
        assert_eq!(Footprint::new(0.0, 0.25).offsets(), &[(0, 0)]);
    }

    #[test]
    fn cell_centre_and_continuous_counts_agree() {
        let grid = classes(
            "
            ..~..?
            .#...?
            ...~~?
            ......
            ",
        );
        let f = Footprint::new(0.36, 0.25);
        for i in 0..grid.geometry().len() {
            let c = f.counts_at_cell(&grid, i);
            let (x, y) = grid.geometry().center_of_index(i);
            assert_eq!(f.counts_at(&grid, x, y), c, "continuous at centre of {i}");
            for (ox, oy) in [(0.0, 0.0), (0.07, -0.11), (-0.12, 0.03)] {
                let (px, py) = (x + ox, y + oy);
                assert_eq!(
                    f.safe_at(&grid, px, py, 1),
                    f.counts_at(&grid, px, py).safe(1),
                    "safe_at near {i}"
                );
            }
        }
    }

    #[test]
    fn validity_rules() {
        let c = FootprintCounts {
            obstacle: 0,
            uncertain: 2,
            unknown: 3,
            free: 4,
        };
        assert!(c.passable(2) && !c.passable(1));
        assert!(!c.safe(2));
        assert!(!c.all_free());
        let c = FootprintCounts {
            obstacle: 1,
            ..Default::default()
        };
        assert!(!c.passable(10));
    }
}
