//! The partition of the map cells M into U, O, F and N (Sec. III).
//!
//! U: no measurement yet; O: p(c) ≥ p_h; F: p(c) ≤ p_l; N: anything between.
//! The baseline uses one threshold instead: p(c) ≥ t is O, everything else —
//! unknown space included — is F.

use crate::map::{GridGeometry, OccupancyMap};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// The class of one cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[repr(u8)]
pub enum CellClass {
    /// U: unknown space, never measured.
    Unknown = 0,
    /// O: an obstacle.
    Obstacle = 1,
    /// F: free space.
    Free = 2,
    /// N: uncertain occupancy.
    Uncertain = 3,
}

impl From<CellClass> for u8 {
    fn from(c: CellClass) -> u8 {
        c as u8
    }
}

impl CellClass {
    /// The class with discriminant `code & 3`.
    #[inline]
    pub fn from_code(code: u8) -> Self {
        match code & 3 {
            0 => CellClass::Unknown,
            1 => CellClass::Obstacle,
            2 => CellClass::Free,
            _ => CellClass::Uncertain,
        }
    }

    /// One-letter name used in reports and ASCII dumps.
    pub fn letter(self) -> char {
        match self {
            CellClass::Unknown => 'U',
            CellClass::Obstacle => 'O',
            CellClass::Free => 'F',
            CellClass::Uncertain => 'N',
        }
    }
}

/// How probabilities become classes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Thresholds {
    /// The NBV planner's two thresholds p_l < p_h.
    Uncertainty {
        /// p(c) ≤ p_l is F.
        p_l: f64,
        /// p(c) ≥ p_h is O; between the two, N.
        p_h: f64,
    },
    /// The traditional planner's single threshold; unknown cells are free.
    Single {
        /// p(c) ≥ threshold is O, anything else F.
        threshold: f64,
    },
}

impl Thresholds {
    /// (low, high, two thresholds) as [`class_code`] takes them.
    fn limits(self) -> (f32, f32, bool) {
        match self {
            Thresholds::Uncertainty { p_l, p_h } => (p_l as f32, p_h as f32, true),
            Thresholds::Single { threshold } => (threshold as f32, threshold as f32, false),
        }
    }

    /// The class of one cell of occupancy `p` (None: unknown), by the rule
    /// [`ClassGrid::classify`] applies to every cell.
    pub fn class_of(self, p: Option<f32>) -> CellClass {
        let (low, high, two) = self.limits();
        CellClass::from_code(class_code(p.unwrap_or(f32::NAN), low, high, two))
    }
}

/// A cell's class code as arithmetic on two comparisons, so that the
/// classification loop has no branches and compiles to vector code (the
/// loop was most of a 1000 × 1000 call): with o = (p ≥ high), f = (p ≤
/// low), both false for NaN, the two-threshold class is known · (3 − 2o −
/// f) ∈ {U 0, O 1, F 2, N 3}, and the single threshold's 2 − o ∈ {O 1, F 2}
/// (unknown counts as free).
#[inline]
fn class_code(v: f32, low: f32, high: f32, two: bool) -> u8 {
    let known = u8::from(!v.is_nan());
    let o = u8::from(v >= high);
    if two {
        known * (3 - 2 * o - u8::from(v <= low))
    } else {
        2 - o
    }
}

/// A snapshot of the map: each cell's class and the probability used in
/// the entropy and visibility formulas (0.5 for unknown cells, Eq. 2).
///
/// The classes are shared (an [`Arc`]) with the call's report, which hands
/// them to rviz and the drawings without a copy.
#[derive(Debug, Clone)]
pub struct ClassGrid {
    geometry: GridGeometry,
    classes: Arc<Vec<CellClass>>,
    probs: Vec<f32>,
    /// Whether `probs` holds every cell's p(c): only under the two
    /// thresholds. The entropy and visibility formulas that read it are the
    /// NBV planner's; the baseline reads classes only, and writing 4 bytes
    /// a cell it never reads was about a third of its classification (the
    /// rest: reading the map and writing the class bytes).
    has_probs: bool,
}

/// Counts of each class over a set of cells.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ClassCounts {
    /// U cells.
    pub unknown: usize,
    /// O cells.
    pub obstacle: usize,
    /// F cells.
    pub free: usize,
    /// N cells.
    pub uncertain: usize,
}

impl ClassCounts {
    /// Counts one more cell of class `c`.
    pub fn add(&mut self, c: CellClass) {
        match c {
            CellClass::Unknown => self.unknown += 1,
            CellClass::Obstacle => self.obstacle += 1,
            CellClass::Free => self.free += 1,
            CellClass::Uncertain => self.uncertain += 1,
        }
    }
}

impl ClassGrid {
    /// Classifies every cell of `map`. Fails on a probability outside [0, 1]
    /// or a broken geometry, naming the cell.
    pub fn classify<M: OccupancyMap + ?Sized>(
        map: &M,
        thresholds: Thresholds,
    ) -> Result<Self, String> {
        Self::classify_into(map, thresholds, Vec::new(), Vec::new())
    }

    /// [`ClassGrid::classify`] into the given buffers, reused as they are
    /// when they have the map's size (every cell is overwritten).
    pub fn classify_into<M: OccupancyMap + ?Sized>(
        map: &M,
        thresholds: Thresholds,
        mut classes: Vec<CellClass>,
        mut probs: Vec<f32>,
    ) -> Result<Self, String> {
        let geometry = map.geometry();
        geometry.validate()?;
        let (w, n) = (geometry.width, geometry.len());
        // Classes by `class_code`, branch-free.
        let (low, high, two) = thresholds.limits();
        if classes.len() != n {
            classes = vec![CellClass::Unknown; n];
        }
        if probs.len() != n {
            probs = vec![0.0; n];
        }
        for iy in 0..geometry.height {
            let row = iy * w..(iy + 1) * w;
            let ps = &mut probs[row.clone()];
            // A dense map's row is read where it lies; any other map's is
            // copied into the probabilities first and rewritten in place.
            let dense = map.row(iy).filter(|src| src.len() == w);
            if dense.is_none() {
                map.read_row(iy, ps);
            }
            // Two comparisons, both false for NaN (unknown is valid), and no
            // early exit, so that the loops vectorise.
            #[allow(clippy::manual_range_contains)]
            let outside = |v: f32| (v < 0.0) | (v > 1.0);
            let refuse = |src: &[f32]| {
                let ix = src.iter().position(|&v| outside(v)).unwrap_or_default();
                Err(format!(
                    "cell ({ix}, {iy}) has occupancy {}, outside [0, 1]",
                    src[ix]
                ))
            };
            let cell = |v: f32| {
                (
                    CellClass::from_code(class_code(v, low, high, two)),
                    if v.is_nan() { 0.5 } else { v },
                )
            };
            let class_row = &mut classes[row];
            match dense {
                // The range check rides along in the one pass over the row
                // (a second pass for it was nearly half of classifying); a
                // refused map leaves only this call's scratch written.
                Some(src) => {
                    let mut bad = false;
                    if two {
                        for ((p, class), &v) in ps.iter_mut().zip(class_row).zip(src) {
                            bad |= outside(v);
                            (*class, *p) = cell(v);
                        }
                    } else {
                        for (class, &v) in class_row.iter_mut().zip(src) {
                            bad |= outside(v);
                            *class = CellClass::from_code(class_code(v, low, high, two));
                        }
                    }
                    if bad {
                        return refuse(src);
                    }
                }
                // Checked before the probabilities are rewritten in place.
                None => {
                    if ps.iter().fold(false, |bad, &v| bad | outside(v)) {
                        return refuse(ps);
                    }
                    for (p, class) in ps.iter_mut().zip(class_row) {
                        (*class, *p) = cell(*p);
                    }
                }
            }
        }
        Ok(Self {
            geometry,
            classes: Arc::new(classes),
            probs,
            has_probs: two,
        })
    }

    /// The classes, shared.
    pub fn shared_classes(&self) -> Arc<Vec<CellClass>> {
        Arc::clone(&self.classes)
    }

    /// The buffers back, for the next [`ClassGrid::classify_into`]; the
    /// classes only while nobody else shares them.
    pub fn into_buffers(self) -> (Arc<Vec<CellClass>>, Vec<f32>) {
        (self.classes, self.probs)
    }

    /// The grid's geometry.
    pub fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    /// Every cell's class, row-major.
    pub fn classes(&self) -> &[CellClass] {
        &self.classes
    }

    /// The class of cell `index` (row-major).
    pub fn class(&self, index: usize) -> CellClass {
        self.classes[index]
    }

    /// p(c), with 0.5 for unknown cells.
    ///
    /// # Panics
    ///
    /// On a grid classified by a single threshold, which keeps no
    /// probabilities (nothing that plans with one reads them).
    pub fn prob(&self, index: usize) -> f32 {
        assert!(
            self.has_probs,
            "a single threshold's class grid keeps no probabilities"
        );
        self.probs[index]
    }

    /// How many cells of each class the grid has.
    pub fn counts(&self) -> ClassCounts {
        let mut c = ClassCounts::default();
        for &k in self.classes.iter() {
            c.add(k);
        }
        c
    }

    /// Overrides one cell's class (used for the D_HYP mask, which marks
    /// cells as obstacles on a copy of the map).
    pub fn set_class(&mut self, index: usize, class: CellClass) {
        Arc::make_mut(&mut self.classes)[index] = class;
    }

    /// The grid as text, top row first, one letter per cell (U/O/F/N).
    pub fn to_ascii(&self) -> String {
        let g = self.geometry;
        let mut s = String::with_capacity((g.width + 1) * g.height);
        for iy in (0..g.height).rev() {
            for ix in 0..g.width {
                s.push(self.classes[g.index(ix, iy)].letter());
            }
            s.push('\n');
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::DenseGrid;

    #[test]
    fn thresholds_partition_cells() {
        let m = DenseGrid::from_ascii("#.~?o", 1.0).unwrap().grid;
        let nbv = ClassGrid::classify(
            &m,
            Thresholds::Uncertainty {
                p_l: 0.18,
                p_h: 0.75,
            },
        )
        .unwrap();
        assert_eq!(nbv.to_ascii(), "OFNUN\n");
        let base = ClassGrid::classify(&m, Thresholds::Single { threshold: 0.3 }).unwrap();
        assert_eq!(base.to_ascii(), "OFOFO\n");
        assert_eq!(nbv.prob(3), 0.5);
    }

    /// The baseline's classes are the same whether the map lends its rows
    /// or is read into the probability buffer; neither grid hands out a
    /// probability it did not keep.
    #[test]
    #[should_panic(expected = "keeps no probabilities")]
    fn a_single_thresholds_grid_keeps_classes_only() {
        let m = DenseGrid::from_ascii("#.~?o\n.?o#~\n", 0.5).unwrap().grid;
        let t = Thresholds::Single { threshold: 0.3 };
        let dense = ClassGrid::classify(&m, t).unwrap();
        let cells = ClassGrid::classify(&CellByCell(m.clone()), t).unwrap();
        assert_eq!(dense.classes(), cells.classes());
        assert_eq!(dense.to_ascii(), "OFOFO\nFFOOO\n");
        dense.prob(0);
    }

    /// A map that answers cell by cell only (no stored rows).
    struct CellByCell(DenseGrid);

    impl OccupancyMap for CellByCell {
        fn geometry(&self) -> crate::map::GridGeometry {
            self.0.geometry()
        }
        fn occupancy(&self, ix: usize, iy: usize) -> Option<f32> {
            self.0.occupancy(ix, iy)
        }
    }

    #[test]
    fn a_map_read_cell_by_cell_is_classed_as_its_stored_rows_are() {
        let m = DenseGrid::from_ascii("#.~?o\n.?o#~\n", 0.5).unwrap().grid;
        let t = Thresholds::Uncertainty {
            p_l: 0.18,
            p_h: 0.75,
        };
        let dense = ClassGrid::classify(&m, t).unwrap();
        let cells = ClassGrid::classify(&CellByCell(m.clone()), t).unwrap();
        assert_eq!(dense.classes(), cells.classes());
        assert_eq!(dense.probs, cells.probs);
        assert_eq!(dense.to_ascii(), "OFNUN\nFUNON\n");
        // The last call's buffers reused.
        let (classes, probs) = dense.into_buffers();
        let again = ClassGrid::classify_into(&m, t, Arc::unwrap_or_clone(classes), probs).unwrap();
        assert_eq!(again.classes(), cells.classes());
        let mut bad = m.clone();
        bad.set(3, 1, 1.5);
        let e = ClassGrid::classify(&bad, t).unwrap_err();
        assert_eq!(e, ClassGrid::classify(&CellByCell(bad), t).unwrap_err());
        assert!(e.contains("(3, 1)") && e.contains("1.5"), "{e}");
    }

    #[test]
    fn one_cell_is_classed_as_the_whole_grid_classes_it() {
        let values: Vec<f32> = (0..=100)
            .map(|k| k as f32 / 100.0)
            .chain([f32::NAN, 0.18, 0.75, 0.3])
            .collect();
        let g = crate::map::GridGeometry {
            origin_x: 0.0,
            origin_y: 0.0,
            resolution: 1.0,
            width: values.len(),
            height: 1,
        };
        let m = DenseGrid::from_cells(g, values.clone()).unwrap();
        for t in [
            Thresholds::Uncertainty {
                p_l: 0.18,
                p_h: 0.75,
            },
            Thresholds::Single { threshold: 0.3 },
        ] {
            let grid = ClassGrid::classify(&m, t).unwrap();
            for (i, &v) in values.iter().enumerate() {
                let p = (!v.is_nan()).then_some(v);
                assert_eq!(t.class_of(p), grid.class(i), "{t:?} at {v}");
            }
        }
    }

    #[test]
    fn boundaries_are_inclusive_as_in_the_paper() {
        // p ≥ p_h → O, p ≤ p_l → F (Sec. III).
        let g = GridGeometry {
            origin_x: 0.0,
            origin_y: 0.0,
            resolution: 1.0,
            width: 2,
            height: 1,
        };
        let m = DenseGrid::from_cells(g, vec![0.75, 0.18]).unwrap();
        let c = ClassGrid::classify(
            &m,
            Thresholds::Uncertainty {
                p_l: 0.18,
                p_h: 0.75,
            },
        )
        .unwrap();
        assert_eq!(c.to_ascii(), "OF\n");
    }

    #[test]
    fn bad_probabilities_are_errors() {
        let g = GridGeometry {
            origin_x: 0.0,
            origin_y: 0.0,
            resolution: 1.0,
            width: 1,
            height: 1,
        };
        let m = DenseGrid::from_cells(g, vec![1.5]).unwrap();
        assert!(ClassGrid::classify(&m, Thresholds::Single { threshold: 0.3 }).is_err());
    }
}
