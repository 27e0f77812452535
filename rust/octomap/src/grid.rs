//! The 2-D planning grid (docs/DESIGN.md §1).
//!
//! The robot drives on the ground, so it plans on a 2-D grid at the map's
//! resolution. A column's occupancy p(c) is the highest probability among
//! its *observed* voxels in the obstacle band — from `band_min_z_m` to
//! `band_max_z_m` above the ground: above the ground voxel, up to the
//! robot's height. A column with no observed voxel in the band is unknown
//! (U). Columns are aligned with OctoMap's voxels (boundaries at multiples
//! of the resolution), so each column is exactly one stack of voxels.

use crate::error::{OctomapError, Result};
use crate::tree::{key_at, probability, OcTree};
use nbv_core::map::{DenseGrid, GridGeometry};
use serde::{Deserialize, Serialize};

/// How columns are read off the tree.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GridExtraction {
    /// Height of the ground (m, map frame).
    pub ground_z_m: f64,
    /// Lowest voxel centre of the obstacle band, above the ground (m). At
    /// 0.25 m the default skips the voxel holding the ground hits.
    pub band_min_z_m: f64,
    /// Highest voxel centre of the band, above the ground (m): the robot's
    /// height (a Jackal with a ZED is about 0.5 m tall; margin included).
    /// `inf` for no upper limit, as octomap_server's own 2-D projection has
    /// by default (every voxel above `band_min_z_m` counts).
    pub band_max_z_m: f64,
    /// Margin added around robot and goal when choosing the window (m).
    pub window_margin_m: f64,
    /// Largest window side (m), a bound on the planner's work.
    pub max_window_m: f64,
}

impl Default for GridExtraction {
    fn default() -> Self {
        Self {
            ground_z_m: 0.0,
            band_min_z_m: 0.2,
            band_max_z_m: 0.8,
            window_margin_m: 6.0,
            max_window_m: 60.0,
        }
    }
}

/// One grid setting as the plugin and the tools name it: what it is and
/// the range [`GridExtraction::validate`] accepts (open ends infinite;
/// `band_min_z_m` must also lie below `band_max_z_m`, and `max_window_m`
/// above zero).
#[derive(Debug, Clone, Copy)]
pub struct GridSetting {
    pub name: &'static str,
    pub doc: &'static str,
    pub min: f64,
    pub max: f64,
    get: fn(&GridExtraction) -> f64,
    set: fn(&mut GridExtraction, f64),
}

/// Every grid setting, in the order of [`GridExtraction`]'s fields.
pub const GRID_SETTINGS: [GridSetting; 5] = [
    GridSetting {
        name: "ground_z_m",
        doc: "Height of the ground (m, map frame).",
        min: f64::NEG_INFINITY,
        max: f64::INFINITY,
        get: |g| g.ground_z_m,
        set: |g, v| g.ground_z_m = v,
    },
    GridSetting {
        name: "band_min_z_m",
        doc: "Lowest voxel centre of the obstacle band, above the ground (m).",
        min: f64::NEG_INFINITY,
        max: f64::INFINITY,
        get: |g| g.band_min_z_m,
        set: |g, v| g.band_min_z_m = v,
    },
    GridSetting {
        name: "band_max_z_m",
        doc: "Highest voxel centre of the obstacle band, above the ground (m); inf for no limit.",
        min: f64::NEG_INFINITY,
        max: f64::INFINITY,
        get: |g| g.band_max_z_m,
        set: |g, v| g.band_max_z_m = v,
    },
    GridSetting {
        name: "window_margin_m",
        doc: "Margin of the planning window around robot and goal (m).",
        min: 0.0,
        max: f64::INFINITY,
        get: |g| g.window_margin_m,
        set: |g, v| g.window_margin_m = v,
    },
    GridSetting {
        name: "max_window_m",
        doc: "Largest side of the planning window (m), a bound on the planner's work.",
        min: 0.0,
        max: f64::INFINITY,
        get: |g| g.max_window_m,
        set: |g, v| g.max_window_m = v,
    },
];

impl GridExtraction {
    /// The value of the setting `name`, if there is one.
    pub fn get(&self, name: &str) -> Option<f64> {
        GRID_SETTINGS
            .iter()
            .find(|s| s.name == name)
            .map(|s| (s.get)(self))
    }

    /// Sets the setting `name` (unchecked: see [`Self::validate`]); false
    /// when there is no such setting.
    pub fn set(&mut self, name: &str, value: f64) -> bool {
        match GRID_SETTINGS.iter().find(|s| s.name == name) {
            Some(s) => {
                (s.set)(self, value);
                true
            }
            None => false,
        }
    }
    /// Checks the settings; the error names the field, its value and what
    /// it must be.
    pub fn validate(&self) -> Result<()> {
        let bad = |field: &str, v: f64, want: &str| {
            Err(OctomapError::InvalidInput(format!(
                "invalid grid setting `{field}`: {want}, got {v}"
            )))
        };
        if self.band_max_z_m.is_nan() || self.band_max_z_m == f64::NEG_INFINITY {
            return bad(
                "band_max_z_m",
                self.band_max_z_m,
                "must be a number (inf for no upper limit)",
            );
        }
        for (field, v) in [
            ("ground_z_m", self.ground_z_m),
            ("band_min_z_m", self.band_min_z_m),
            ("window_margin_m", self.window_margin_m),
            ("max_window_m", self.max_window_m),
        ] {
            if !v.is_finite() {
                return bad(field, v, "must be a finite number");
            }
        }
        if self.band_min_z_m >= self.band_max_z_m {
            return bad(
                "band_min_z_m",
                self.band_min_z_m,
                &format!("must be below band_max_z_m ({})", self.band_max_z_m),
            );
        }
        if self.window_margin_m < 0.0 {
            return bad("window_margin_m", self.window_margin_m, "must be >= 0");
        }
        if self.max_window_m <= 0.0 {
            return bad("max_window_m", self.max_window_m, "must be > 0");
        }
        Ok(())
    }

    /// The window `[x_min, y_min, x_max, y_max]` around some points (robot
    /// and goal) with the margin, each side at most `max_window_m`
    /// (centred on the points, the margin shrunk, when it would be larger).
    /// Points farther apart than `max_window_m` along an axis do not fit in
    /// any window: that is an error naming the setting to raise, not a
    /// window that leaves one of them off the map.
    pub fn window_around(&self, points: &[(f64, f64)]) -> Result<[f64; 4]> {
        if points.is_empty() || !points.iter().all(|p| p.0.is_finite() && p.1.is_finite()) {
            return Err(OctomapError::InvalidInput(
                "window points must be finite".into(),
            ));
        }
        let span = |f: fn(&(f64, f64)) -> f64| {
            let lo = points.iter().map(f).fold(f64::INFINITY, f64::min);
            let hi = points.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
            hi - lo
        };
        let widest = span(|p| p.0).max(span(|p| p.1));
        if widest > self.max_window_m {
            return Err(OctomapError::InvalidInput(format!(
                "start and goal are {widest:.1} m apart along an axis, too far for the planning \
                 window of {} m; raise max_window_m",
                self.max_window_m
            )));
        }
        let lo_x = points.iter().map(|p| p.0).fold(f64::INFINITY, f64::min) - self.window_margin_m;
        let hi_x =
            points.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max) + self.window_margin_m;
        let lo_y = points.iter().map(|p| p.1).fold(f64::INFINITY, f64::min) - self.window_margin_m;
        let hi_y =
            points.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max) + self.window_margin_m;
        let clamp = |lo: f64, hi: f64| {
            if hi - lo <= self.max_window_m {
                (lo, hi)
            } else {
                let mid = 0.5 * (lo + hi);
                (mid - 0.5 * self.max_window_m, mid + 0.5 * self.max_window_m)
            }
        };
        let (x0, x1) = clamp(lo_x, hi_x);
        let (y0, y1) = clamp(lo_y, hi_y);
        Ok([x0, y0, x1, y1])
    }
}

/// The extracted grid: a dense grid the planner core reads.
pub type PlanningGrid = DenseGrid;

/// The band's top (m, map frame): `band_max_z_m` above the ground, or with
/// no upper limit the top of the map's known space (`known_top`, asked
/// only then).
fn band_top(known_top: impl FnOnce() -> f64, cfg: &GridExtraction) -> f64 {
    if cfg.band_max_z_m.is_finite() {
        cfg.ground_z_m + cfg.band_max_z_m
    } else {
        known_top().max(cfg.ground_z_m + cfg.band_min_z_m)
    }
}

/// The grid of columns covering `window`, aligned with the voxels of a map
/// at resolution `res`.
fn window_geometry(res: f64, window: [f64; 4], cfg: &GridExtraction) -> Result<GridGeometry> {
    cfg.validate()?;
    if !window.iter().all(|v| v.is_finite()) || window[0] >= window[2] || window[1] >= window[3] {
        return Err(OctomapError::InvalidInput(format!(
            "empty or non-finite window {window:?}"
        )));
    }
    let ix0 = (window[0] / res).floor();
    let iy0 = (window[1] / res).floor();
    let width = ((window[2] / res).ceil() - ix0).max(1.0) as usize;
    let height = ((window[3] / res).ceil() - iy0).max(1.0) as usize;
    let geometry = GridGeometry {
        origin_x: ix0 * res,
        origin_y: iy0 * res,
        resolution: res,
        width,
        height,
    };
    geometry.validate().map_err(OctomapError::InvalidInput)?;
    Ok(geometry)
}

/// Where a window's columns lie in a map's keys: the first column's x and
/// y keys, the grid's size, and the band's lowest and highest z keys.
pub(crate) struct ColumnBox {
    pub x0: u16,
    pub y0: u16,
    pub width: usize,
    pub height: usize,
    pub z0: u16,
    pub z1: u16,
}

/// What a column walk left in the cells.
pub(crate) enum Columns {
    /// Each column's largest log-odds, −∞ where no voxel was observed.
    LogOdds,
    /// The planning grid's values already: probabilities, NaN for unknown.
    Probabilities,
}

/// The band's voxels, as z keys (closed), of a map at resolution `res`
/// whose known space tops out at `known_top` (m): those whose centres
/// (k + ½)·res lie in the band; `None` when no voxel centre does.
pub(crate) fn band_keys(
    res: f64,
    known_top: impl FnOnce() -> f64,
    cfg: &GridExtraction,
) -> Result<Option<(u16, u16)>> {
    let zlo = cfg.ground_z_m + cfg.band_min_z_m;
    let zhi = band_top(known_top, cfg);
    let eps = 1e-6 * res;
    let iz0 = ((zlo - eps) / res - 0.5).ceil();
    let iz1 = ((zhi + eps) / res - 0.5).floor();
    if iz0 > iz1 {
        return Ok(None);
    }
    let k0 = key_at(res, [0.0, 0.0, (iz0 + 0.5) * res])?;
    let k1 = key_at(res, [0.0, 0.0, (iz1 + 0.5) * res])?;
    Ok(Some((k0[2], k1[2])))
}

/// The planning grid over `window` from a map at resolution `res`, whose
/// known space tops out at `known_top` (m), with `column_max` writing each
/// column's value into the cells of a [`ColumnBox`] (all −∞ on the call)
/// and saying which values it wrote. Both map forms share this, so they
/// share every rule about windows, bands and keys.
pub(crate) fn extract_columns(
    res: f64,
    known_top: impl FnOnce() -> f64,
    window: [f64; 4],
    cfg: &GridExtraction,
    column_max: impl FnOnce(&ColumnBox, &mut [f32]) -> Result<Columns>,
) -> Result<PlanningGrid> {
    let geometry = window_geometry(res, window, cfg)?;
    let (width, height) = (geometry.width, geometry.height);
    let mut cells = vec![f32::NEG_INFINITY; geometry.len()];
    let mut values = Columns::LogOdds;
    if let Some((z0, z1)) = band_keys(res, known_top, cfg)? {
        // The window's corners must be on the map's keys.
        let (cx, cy) = geometry.center(0, 0);
        let k0 = key_at(res, [cx, cy, 0.0])?;
        let (fx, fy) = geometry.center(width - 1, height - 1);
        key_at(res, [fx, fy, 0.0])?;
        let b = ColumnBox {
            x0: k0[0],
            y0: k0[1],
            width,
            height,
            z0,
            z1,
        };
        values = column_max(&b, &mut cells)?;
    }
    if let Columns::LogOdds = values {
        log_odds_to_probabilities(&mut cells);
    }
    DenseGrid::from_cells(geometry, cells).map_err(OctomapError::InvalidInput)
}

/// Column maxima of the log-odds to the planning grid's values, one
/// conversion per column: p(l) is increasing, so the largest log-odds gives
/// the largest p. No observed voxel (−∞): an unknown column, NaN for the
/// planner.
pub(crate) fn log_odds_to_probabilities(cells: &mut [f32]) {
    let mut last = (f32::NAN, f32::NAN);
    for c in cells {
        if *c == f32::NEG_INFINITY {
            *c = f32::NAN;
            continue;
        }
        // Neighbouring columns often share a (clamped) value.
        if *c != last.0 {
            last = (*c, probability(*c));
        }
        *c = last.1;
    }
}

/// Extracts the planning grid over `window` = `[x_min, y_min, x_max, y_max]`.
///
/// One walk of the tree in the wrapper writes each column's largest
/// log-odds straight into the grid, skipping every subtree outside the
/// window and the band; the probabilities follow, one per column. Reading
/// a leaf list first and rasterising it ([`extract_by_leaves`]) took about
/// seven times as long on a 1000 × 1000 window at 0.05 m. A map kept as
/// its node stream ([`crate::FullMap`]) gives the same grid faster.
pub fn extract(tree: &OcTree, window: [f64; 4], cfg: &GridExtraction) -> Result<PlanningGrid> {
    extract_columns(
        tree.resolution(),
        || tree.bounds().1[2],
        window,
        cfg,
        |b, cells| {
            tree.column_max((b.x0, b.y0), (b.width, b.height), (b.z0, b.z1), cells)?;
            Ok(Columns::LogOdds)
        },
    )
}

/// The same grid as [`extract`] read from the tree's leaf list (OctoMap's
/// bounding-box leaf iterator, each leaf rasterised in Rust): the first
/// implementation, several times slower, kept as the reference the tests
/// and the benchmark compare [`extract`] with. For bands at least one voxel
/// thick the two agree cell for cell (a thinner band can fall between two
/// voxel centres: this one then still takes the leaf around it).
pub fn extract_by_leaves(
    tree: &OcTree,
    window: [f64; 4],
    cfg: &GridExtraction,
) -> Result<PlanningGrid> {
    let geometry = window_geometry(tree.resolution(), window, cfg)?;
    let (res, width, height) = (geometry.resolution, geometry.width, geometry.height);
    let zlo = cfg.ground_z_m + cfg.band_min_z_m;
    let zhi = band_top(|| tree.bounds().1[2], cfg);
    let eps = 1e-6 * res;
    let [bx0, by0, bx1, by1] = geometry.bounds();
    let leaves = tree.leaves_in_box([bx0 + eps, by0 + eps, zlo], [bx1 - eps, by1 - eps, zhi])?;
    let mut cells = vec![f32::NAN; geometry.len()];
    for leaf in leaves {
        // The leaf's voxel centres in z: from z − s/2 + res/2 to z + s/2 − res/2.
        let half = 0.5 * (leaf.size - res);
        if leaf.z + half < zlo - eps || leaf.z - half > zhi + eps {
            continue;
        }
        let p = probability(leaf.log_odds);
        let h = 0.5 * leaf.size;
        let cx0 = (((leaf.x - h - geometry.origin_x) / res + 0.5)
            .floor()
            .max(0.0)) as usize;
        let cy0 = (((leaf.y - h - geometry.origin_y) / res + 0.5)
            .floor()
            .max(0.0)) as usize;
        let cx1 = (((leaf.x + h - geometry.origin_x) / res + 0.5).floor() as usize).min(width);
        let cy1 = (((leaf.y + h - geometry.origin_y) / res + 0.5).floor() as usize).min(height);
        for iy in cy0..cy1 {
            for ix in cx0..cx1 {
                let c = &mut cells[iy * width + ix];
                if c.is_nan() || p > *c {
                    *c = p;
                }
            }
        }
    }
    DenseGrid::from_cells(geometry, cells).map_err(OctomapError::InvalidInput)
}
