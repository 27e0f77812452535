//! What the planner sees of a map: a small trait over a 2-D grid of
//! occupancy probabilities, and a dense implementation with ASCII-art
//! constructors for tests.
//!
//! The planner never touches OctoMap: the OctoMap bridge extracts a 2-D
//! planning grid (docs/DESIGN.md §1) and hands it over through
//! [`OccupancyMap`].

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Placement and size of a grid. Cell (ix, iy) covers
/// `[origin_x + ix·res, origin_x + (ix+1)·res) × [origin_y + iy·res, ...)`;
/// row-major index `iy · width + ix`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GridGeometry {
    /// x of the grid's lower-left corner (m).
    pub origin_x: f64,
    /// y of the grid's lower-left corner (m).
    pub origin_y: f64,
    /// Side of a cell (m).
    pub resolution: f64,
    /// Cells along x.
    pub width: usize,
    /// Cells along y.
    pub height: usize,
}

impl GridGeometry {
    /// Number of cells.
    pub fn len(&self) -> usize {
        self.width * self.height
    }

    /// Whether the grid has no cells.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// `[x_min, y_min, x_max, y_max]` in metres.
    pub fn bounds(&self) -> [f64; 4] {
        [
            self.origin_x,
            self.origin_y,
            self.origin_x + self.width as f64 * self.resolution,
            self.origin_y + self.height as f64 * self.resolution,
        ]
    }

    /// The cell containing a point, if it lies on the grid.
    pub fn cell_of(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        let fx = ((x - self.origin_x) / self.resolution).floor();
        let fy = ((y - self.origin_y) / self.resolution).floor();
        if fx >= 0.0 && fy >= 0.0 && (fx as usize) < self.width && (fy as usize) < self.height {
            Some((fx as usize, fy as usize))
        } else {
            None
        }
    }

    /// Signed cell coordinates of a point (may lie off the grid).
    pub fn cell_of_signed(&self, x: f64, y: f64) -> (i64, i64) {
        (
            ((x - self.origin_x) / self.resolution).floor() as i64,
            ((y - self.origin_y) / self.resolution).floor() as i64,
        )
    }

    /// Row-major index of cell (ix, iy).
    pub fn index(&self, ix: usize, iy: usize) -> usize {
        iy * self.width + ix
    }

    /// Cell (ix, iy) of a row-major index.
    pub fn coords(&self, index: usize) -> (usize, usize) {
        (index % self.width, index / self.width)
    }

    /// Centre of a cell (m).
    pub fn center(&self, ix: usize, iy: usize) -> (f64, f64) {
        (
            self.origin_x + (ix as f64 + 0.5) * self.resolution,
            self.origin_y + (iy as f64 + 0.5) * self.resolution,
        )
    }

    /// Centre (m) of the cell with row-major index `index`.
    pub fn center_of_index(&self, index: usize) -> (f64, f64) {
        let (ix, iy) = self.coords(index);
        self.center(ix, iy)
    }

    /// Whether the point (x, y) lies on the grid.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        self.cell_of(x, y).is_some()
    }

    /// Checks that the geometry is usable; the message says what is wrong.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.resolution.is_finite() && self.resolution > 0.0) {
            return Err(format!(
                "map resolution must be > 0, got {}",
                self.resolution
            ));
        }
        if !(self.origin_x.is_finite() && self.origin_y.is_finite()) {
            return Err("map origin is not finite".into());
        }
        if self.width == 0 || self.height == 0 {
            return Err(format!(
                "map is empty ({} × {} cells)",
                self.width, self.height
            ));
        }
        if self.width > 1 << 15 || self.height > 1 << 15 || self.len() > 1 << 27 {
            return Err(format!(
                "map too large ({} × {} cells)",
                self.width, self.height
            ));
        }
        Ok(())
    }
}

/// A 2-D occupancy grid as the planner reads it.
///
/// `occupancy` returns `None` for a cell that never received a measurement
/// (class U) and the occupancy probability p(c) ∈ [0, 1] otherwise.
pub trait OccupancyMap {
    /// The grid's geometry.
    fn geometry(&self) -> GridGeometry;
    /// Occupancy probability of cell (ix, iy); None for unknown.
    fn occupancy(&self, ix: usize, iy: usize) -> Option<f32>;

    /// Row `iy` into `out` (one value per column, NaN for unknown): how a
    /// planning call reads the whole map. Maps stored densely override it
    /// with a copy; the default asks cell by cell.
    fn read_row(&self, iy: usize, out: &mut [f32]) {
        for (ix, o) in out.iter_mut().enumerate() {
            *o = self.occupancy(ix, iy).unwrap_or(f32::NAN);
        }
    }

    /// Row `iy` where it is stored, for maps stored densely: a planning
    /// call then reads it without copying it first (on a 1000 × 1000 map
    /// the copy was a fifth of the classification). None (the default)
    /// means "read it with [`OccupancyMap::read_row`]".
    fn row(&self, _iy: usize) -> Option<&[f32]> {
        None
    }
}

/// A dense grid of probabilities; NaN marks unknown cells.
#[derive(Debug, Clone, PartialEq)]
pub struct DenseGrid {
    geometry: GridGeometry,
    cells: Vec<f32>,
}

/// Probability an ASCII `#` stands for: a cell seen occupied from close by.
pub const ASCII_OCCUPIED: f32 = 0.97;
/// Probability of `.`: OctoMap's lower clamping bound, a cell seen free.
pub const ASCII_FREE: f32 = 0.12;
/// Probability of `~`: an uncertain cell.
pub const ASCII_UNCERTAIN: f32 = 0.5;
/// Probability of `o`: an obstacle seen only from afar, capped by the far
/// clamp at 0.7 (uncertain for the NBV planner, an obstacle for the baseline).
pub const ASCII_FAR_OCCUPIED: f32 = 0.7;

/// A grid drawn as ASCII art plus the positions of its letter marks.
#[derive(Debug, Clone)]
pub struct AsciiMap {
    /// The grid.
    pub grid: DenseGrid,
    /// Centre of each cell marked with an upper-case letter (e.g. `S`, `G`);
    /// marked cells are free.
    pub marks: BTreeMap<char, (f64, f64)>,
}

impl DenseGrid {
    /// A grid of unknown cells.
    pub fn unknown(geometry: GridGeometry) -> Self {
        Self {
            geometry,
            cells: vec![f32::NAN; geometry.len()],
        }
    }

    /// A grid with every cell at probability `p`.
    pub fn filled(geometry: GridGeometry, p: f32) -> Self {
        Self {
            geometry,
            cells: vec![p; geometry.len()],
        }
    }

    /// A grid from row-major cell probabilities (NaN for unknown); an error when the count or a value is wrong.
    pub fn from_cells(geometry: GridGeometry, cells: Vec<f32>) -> Result<Self, String> {
        geometry.validate()?;
        if cells.len() != geometry.len() {
            return Err(format!(
                "{} cells given for a {} × {} grid",
                cells.len(),
                geometry.width,
                geometry.height
            ));
        }
        Ok(Self { geometry, cells })
    }

    /// Parses ASCII art, first line = top row (largest y), origin at (0, 0):
    /// `#` occupied, `.` free, `?` unknown, `~` uncertain, `o` far-clamped
    /// obstacle, upper-case letters free cells whose centres are reported in
    /// `marks`. Leading and trailing blank lines and common indentation are
    /// ignored, so maps can be written inline in tests.
    pub fn from_ascii(art: &str, resolution: f64) -> Result<AsciiMap, String> {
        let lines: Vec<&str> = art.lines().filter(|l| !l.trim().is_empty()).collect();
        let indent = lines
            .iter()
            .map(|l| l.len() - l.trim_start().len())
            .min()
            .unwrap_or(0);
        let rows: Vec<Vec<char>> = lines
            .iter()
            .map(|l| l[indent..].trim_end().chars().collect())
            .collect();
        let height = rows.len();
        let width = rows.first().map_or(0, Vec::len);
        if let Some((i, r)) = rows.iter().enumerate().find(|(_, r)| r.len() != width) {
            return Err(format!(
                "row {} has {} columns, expected {width}",
                i + 1,
                r.len()
            ));
        }
        let geometry = GridGeometry {
            origin_x: 0.0,
            origin_y: 0.0,
            resolution,
            width,
            height,
        };
        geometry.validate()?;
        let mut grid = DenseGrid::unknown(geometry);
        let mut marks = BTreeMap::new();
        for (row, chars) in rows.iter().enumerate() {
            let iy = height - 1 - row;
            for (ix, &ch) in chars.iter().enumerate() {
                let p = match ch {
                    '#' => ASCII_OCCUPIED,
                    '.' => ASCII_FREE,
                    '~' => ASCII_UNCERTAIN,
                    'o' => ASCII_FAR_OCCUPIED,
                    '?' => f32::NAN,
                    c if c.is_ascii_uppercase() => {
                        if marks.insert(c, geometry.center(ix, iy)).is_some() {
                            return Err(format!("mark `{c}` appears twice"));
                        }
                        ASCII_FREE
                    }
                    c => return Err(format!("unknown map character `{c}` at row {}", row + 1)),
                };
                grid.set(ix, iy, p);
            }
        }
        Ok(AsciiMap { grid, marks })
    }

    /// Sets a cell's probability (NaN = unknown). Out-of-grid writes are ignored.
    pub fn set(&mut self, ix: usize, iy: usize, p: f32) {
        if ix < self.geometry.width && iy < self.geometry.height {
            let i = self.geometry.index(ix, iy);
            self.cells[i] = p;
        }
    }

    /// Sets every cell whose centre lies in the axis-aligned box.
    pub fn fill_box(&mut self, min: (f64, f64), max: (f64, f64), p: f32) {
        let g = self.geometry;
        for iy in 0..g.height {
            for ix in 0..g.width {
                let (x, y) = g.center(ix, iy);
                if x >= min.0 && x <= max.0 && y >= min.1 && y <= max.1 {
                    self.set(ix, iy, p);
                }
            }
        }
    }

    /// Every cell's probability, row-major (NaN for unknown).
    pub fn cells(&self) -> &[f32] {
        &self.cells
    }

    /// The stored value of a cell by row-major index (NaN = unknown).
    pub fn occupancy_raw(&self, index: usize) -> f32 {
        self.cells[index]
    }
}

impl OccupancyMap for DenseGrid {
    fn geometry(&self) -> GridGeometry {
        self.geometry
    }

    fn occupancy(&self, ix: usize, iy: usize) -> Option<f32> {
        let p = *self.cells.get(self.geometry.index(ix, iy))?;
        (!p.is_nan()).then_some(p)
    }

    fn read_row(&self, iy: usize, out: &mut [f32]) {
        let start = iy * self.geometry.width;
        out.copy_from_slice(&self.cells[start..start + out.len()]);
    }

    fn row(&self, iy: usize) -> Option<&[f32]> {
        let w = self.geometry.width;
        self.cells.get(iy * w..(iy + 1) * w)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ascii_rows_run_top_down() {
        let m = DenseGrid::from_ascii(
            "
            #?
            .S
            ",
            0.5,
        )
        .unwrap();
        let g = &m.grid;
        assert_eq!(g.occupancy(0, 1), Some(ASCII_OCCUPIED));
        assert_eq!(g.occupancy(1, 1), None);
        assert_eq!(g.occupancy(0, 0), Some(ASCII_FREE));
        assert_eq!(m.marks[&'S'], (0.75, 0.25));
        assert!(DenseGrid::from_ascii("#x", 1.0).is_err());
        assert!(DenseGrid::from_ascii("##\n#", 1.0).is_err());
    }

    #[test]
    fn geometry_lookups() {
        let g = GridGeometry {
            origin_x: -1.0,
            origin_y: -2.0,
            resolution: 0.25,
            width: 8,
            height: 16,
        };
        assert_eq!(g.cell_of(-1.0, -2.0), Some((0, 0)));
        assert_eq!(g.cell_of(0.99, 1.99), Some((7, 15)));
        assert_eq!(g.cell_of(1.0, 0.0), None);
        assert_eq!(g.cell_of(-1.01, 0.0), None);
        assert_eq!(g.center(0, 0), (-0.875, -1.875));
        assert_eq!(g.bounds(), [-1.0, -2.0, 1.0, 2.0]);
    }
}
