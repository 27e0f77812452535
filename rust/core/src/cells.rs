//! The partition of the map cells M into U, O, F and N (Sec. III).
//!
//! U: no measurement yet; O: p(c) ≥ p_h; F: p(c) ≤ p_l; N: anything between.
//! The baseline uses one threshold instead: p(c) ≥ t is O, everything else —
//! unknown space included — is F.

use crate::map::{GridGeometry, OccupancyMap};
use serde::{Deserialize, Serialize};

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

impl CellClass {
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
    Uncertainty { p_l: f64, p_h: f64 },
    /// The traditional planner's single threshold; unknown cells are free.
    Single { threshold: f64 },
}

/// A snapshot of the map: each cell's class and the probability used in
/// the entropy and visibility formulas (0.5 for unknown cells, Eq. 2).
#[derive(Debug, Clone)]
pub struct ClassGrid {
    geometry: GridGeometry,
    classes: Vec<CellClass>,
    probs: Vec<f32>,
}

/// Counts of each class over a set of cells.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct ClassCounts {
    pub unknown: usize,
    pub obstacle: usize,
    pub free: usize,
    pub uncertain: usize,
}

impl ClassCounts {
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
        let geometry = map.geometry();
        geometry.validate()?;
        let n = geometry.len();
        let mut classes = Vec::with_capacity(n);
        let mut probs = Vec::with_capacity(n);
        for iy in 0..geometry.height {
            for ix in 0..geometry.width {
                let (class, p) = match map.occupancy(ix, iy) {
                    None => {
                        let class = match thresholds {
                            Thresholds::Uncertainty { .. } => CellClass::Unknown,
                            Thresholds::Single { .. } => CellClass::Free,
                        };
                        (class, 0.5)
                    }
                    Some(p) if (0.0..=1.0).contains(&p) => {
                        // Compare in the map's own precision: 0.18 stored as
                        // f32 must meet p_l = 0.18 exactly (p ≤ p_l is F).
                        let class = match thresholds {
                            Thresholds::Uncertainty { p_l, p_h } => {
                                if p >= p_h as f32 {
                                    CellClass::Obstacle
                                } else if p <= p_l as f32 {
                                    CellClass::Free
                                } else {
                                    CellClass::Uncertain
                                }
                            }
                            Thresholds::Single { threshold } => {
                                if p >= threshold as f32 {
                                    CellClass::Obstacle
                                } else {
                                    CellClass::Free
                                }
                            }
                        };
                        (class, p)
                    }
                    Some(p) => {
                        return Err(format!(
                            "cell ({ix}, {iy}) has occupancy {p}, outside [0, 1]"
                        ))
                    }
                };
                classes.push(class);
                probs.push(p);
            }
        }
        Ok(Self {
            geometry,
            classes,
            probs,
        })
    }

    pub fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    pub fn classes(&self) -> &[CellClass] {
        &self.classes
    }

    pub fn class(&self, index: usize) -> CellClass {
        self.classes[index]
    }

    /// p(c), with 0.5 for unknown cells.
    pub fn prob(&self, index: usize) -> f32 {
        self.probs[index]
    }

    pub fn counts(&self) -> ClassCounts {
        let mut c = ClassCounts::default();
        for &k in &self.classes {
            c.add(k);
        }
        c
    }

    /// Overrides one cell's class (used for the D_HYP mask, which marks
    /// cells as obstacles on a copy of the map).
    pub fn set_class(&mut self, index: usize, class: CellClass) {
        self.classes[index] = class;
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
