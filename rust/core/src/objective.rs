//! The NBV objective J (Sec. IV-A, Eqs. 1–5).
//!
//! J(p) = α·J_H(p)/η_H + (1 − α)·J_d(p)/η_d                        (Eq. 1)
//! H(c) = −p ln p − (1 − p) ln(1 − p), p = 0.5 for U               (Eq. 2)
//! V(c, p) = Π (1 − p(c_l))                                        (Eq. 3)
//! J_H(p) = Σ_{c ∈ C(p)} V(c, p)·H(c) / k(c)^β                      (Eq. 4)
//! J_d(p) = Σ_{c ∈ C′(p)} max(0, d(c) − d(c, p)) / k(c)^β           (Eq. 5)
//!
//! C(p): the U and N cells in the footprints of the hypotheses' poses that
//! pass the camera-plane test at p; C′(p): those with V > γ. k(c) = 1 for
//! cells on the shorter hypothesis, 2 for cells only on the longer one
//! (docs/DESIGN.md §8). η_H, η_d: each term's maximum over the candidates, so J ∈ [0, 1];
//! a term that is zero everywhere contributes zero (docs/DESIGN.md §7).
//!
//! Candidates are scored in parallel with rayon. Each candidate's sums are
//! computed sequentially in a fixed cell order, so the result does not
//! depend on the number of threads.

use crate::budget::Until;
use crate::cells::CellClass;
use crate::geometry::Pose2;
use crate::hypotheses::{unsure_cells_along, Hypothesis};
use crate::params::CameraParams;
use crate::snapshot::Snapshot;
use crate::visibility::{visibility, Camera};
use rayon::prelude::*;
use serde::Serialize;

/// A cell the NBV should look at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetCell {
    /// Row-major index of the cell.
    pub index: usize,
    /// Centre of the cell, x (m).
    pub x: f64,
    /// Centre of the cell, y (m).
    pub y: f64,
    /// H(c), Eq. 2.
    pub entropy: f64,
    /// 1 / k(c)^β.
    pub rank_weight: f64,
    /// d(c): distance from the robot's current position (m).
    pub robot_distance_m: f64,
    /// k(c).
    pub rank: u32,
}

/// Eq. 2.
pub fn entropy(p: f64) -> f64 {
    let term = |q: f64| if q <= 0.0 { 0.0 } else { -q * q.ln() };
    term(p) + term(1.0 - p)
}

/// The union of the U and N cells along the hypotheses, with their ranks.
/// `ranked` must be sorted by length (shortest first).
pub fn target_cells(
    snap: &Snapshot,
    ranked: &[&Hypothesis],
    robot: &Pose2,
    beta: f64,
) -> Vec<TargetCell> {
    let g = snap.geometry();
    let mut rank_of: Vec<(usize, u32)> = Vec::new();
    for (k, h) in ranked.iter().enumerate() {
        for c in unsure_cells_along(snap, &h.poses) {
            rank_of.push((c, k as u32 + 1));
        }
    }
    // Keep the best (smallest) rank of each cell, in cell order.
    rank_of.sort_unstable();
    rank_of.dedup_by_key(|e| e.0);
    rank_of
        .into_iter()
        .map(|(index, rank)| {
            let (x, y) = g.center_of_index(index);
            let p = match snap.classes.class(index) {
                CellClass::Unknown => 0.5,
                _ => f64::from(snap.classes.prob(index)),
            };
            TargetCell {
                index,
                x,
                y,
                entropy: entropy(p),
                rank_weight: 1.0 / f64::from(rank).powf(beta),
                robot_distance_m: robot.distance_to(x, y),
                rank,
            }
        })
        .collect()
}

/// The value of J and its two raw terms for one candidate.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Score {
    /// J (Eq. 1), normalised over the candidates.
    pub j: f64,
    /// J_H (Eq. 4), raw.
    pub j_h: f64,
    /// J_d (Eq. 5), raw.
    pub j_d: f64,
    /// |C(p)|: target cells inside the camera plane.
    pub cells_in_view: u32,
}

/// Scores every candidate (Eqs. 1, 3–5). Output order = input order; a
/// candidate not scored by `until` (the call's time budget) is None, and
/// η_H, η_d are taken over the scored ones.
pub fn evaluate(
    snap: &Snapshot,
    targets: &[TargetCell],
    candidates: &[Pose2],
    camera: &CameraParams,
    alpha: f64,
    gamma: f64,
    until: &Until,
) -> Vec<Option<Score>> {
    let mut scores: Vec<Option<Score>> = candidates
        .par_iter()
        .map(|pose| raw_terms(snap, targets, pose, camera, gamma, until))
        .collect();
    let eta_h = scores.iter().flatten().map(|s| s.j_h).fold(0.0, f64::max);
    let eta_d = scores.iter().flatten().map(|s| s.j_d).fold(0.0, f64::max);
    for s in scores.iter_mut().flatten() {
        let h = if eta_h > 0.0 { s.j_h / eta_h } else { 0.0 };
        let d = if eta_d > 0.0 { s.j_d / eta_d } else { 0.0 };
        s.j = alpha * h + (1.0 - alpha) * d;
    }
    scores
}

fn raw_terms(
    snap: &Snapshot,
    targets: &[TargetCell],
    pose: &Pose2,
    model: &CameraParams,
    gamma: f64,
    until: &Until,
) -> Option<Score> {
    let cam = Camera::at(pose, model);
    let mut s = Score::default();
    for (k, c) in targets.iter().enumerate() {
        // Each target costs one ray cast: look at the clock every 64.
        if k % 64 == 0 && until.reached() {
            return None;
        }
        if !cam.sees_ground(c.x, c.y) {
            continue;
        }
        s.cells_in_view += 1;
        // V only shrinks along the ray: once it is below γ/1000 the cell adds
        // nothing to J_d and less than γ·ln 2/1000 to J_H, so the cast stops.
        let v = visibility(&snap.classes, pose.x, pose.y, c.index, gamma * 1e-3);
        s.j_h += v * c.entropy * c.rank_weight;
        if v > gamma {
            s.j_d += (c.robot_distance_m - pose.distance_to(c.x, c.y)).max(0.0) * c.rank_weight;
        }
    }
    Some(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entropy_of_eq2() {
        assert!((entropy(0.5) - std::f64::consts::LN_2).abs() < 1e-12);
        assert_eq!(entropy(0.0), 0.0);
        assert_eq!(entropy(1.0), 0.0);
        assert!(entropy(0.7) < entropy(0.6));
    }
}
