//! Cloud insertion with the paper's range-aware clamping (Sec. V-B).
//!
//! 1. Voxel-downsample the cloud at 0.25 m (one centroid per voxel).
//! 2. OctoMap's beam model (hit 0.7, miss 0.2, clamped to [0.12, 0.85]):
//!    free voxels along each ray, occupied voxels at the end points; rays
//!    longer than the max range (7 m) clear space up to it and mark nothing.
//! 3. The far clamp: voxels hit from beyond the reliable range (3.5 m) and
//!    above the ground may rise to 0.7 at most. The *increase* is capped,
//!    not the value: a voxel that near hits already raised above 0.7 keeps
//!    its value (docs/DESIGN.md §14), while plain clamping
//!    would lower it. Far measurements alone therefore never make a cell an
//!    obstacle for the NBV planner (p_h = 0.75): only a near look can.
//!
//! The simulator and the ROS mapping node both call [`RangeAwareMapper::insert`].

use crate::error::{OctomapError, Result};
use crate::scan::{floor_exact, KeyHasher};
use crate::tree::{log_odds, Key, OcTree, SensorModel};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::hash::BuildHasherDefault;

/// The mapping configuration; defaults are the paper's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RangeAwareMapper {
    pub resolution_m: f64,
    pub sensor: SensorModel,
    /// Mapping range (m): 7 for NBV and B7, 3.5 for B3.5.
    pub max_range_m: f64,
    /// Measurements within this range are reliable (m).
    pub reliable_range_m: f64,
    /// Upper probability a far hit may raise a voxel to.
    pub far_clamp: f64,
    /// Ground height (m); hits at most `ground_margin_m` above it are ground.
    pub ground_z_m: f64,
    pub ground_margin_m: f64,
    /// Voxel size of the cloud downsampling (m); 0 disables it.
    pub downsample_m: f64,
}

impl Default for RangeAwareMapper {
    fn default() -> Self {
        Self {
            resolution_m: 0.25,
            sensor: SensorModel::default(),
            max_range_m: 7.0,
            reliable_range_m: 3.5,
            far_clamp: 0.7,
            ground_z_m: 0.0,
            ground_margin_m: 0.15,
            downsample_m: 0.25,
        }
    }
}

/// What one insertion did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct InsertStats {
    pub points: usize,
    pub downsampled: usize,
    pub free_voxels: usize,
    pub occupied_voxels: usize,
    /// Occupied voxels that received the far clamp.
    pub far_voxels: usize,
}

/// `(floor(v · inv) + 2²⁰) mod 2²¹`: a voxel index on one axis, 21 bits
/// (±262 km at 0.25 m). Exact for |v · inv| < 2⁵⁰ (2.8·10¹⁴ m at
/// 0.25 m, beyond any tree); larger values are clamped there.
#[inline(always)]
fn voxel_key(v: f32, inv: f64) -> u64 {
    const LIMIT: f64 = 1.0e15;
    let y = (f64::from(v) * inv).clamp(-LIMIT, LIMIT);
    (floor_exact(y) + (1 << 20)) as u64 & 0x1f_ffff
}

/// One centroid per voxel of side `voxel`, in voxel order (deterministic).
pub fn downsample(points: &[[f32; 3]], voxel: f64) -> Vec<[f32; 3]> {
    if voxel <= 0.0 {
        return points.to_vec();
    }
    let inv = 1.0 / voxel;
    // Each voxel's sums, in the order the voxels are first met; every
    // point adds to its voxel in cloud order, so a centroid is the same
    // sum whatever the voxels' order. The current voxel's sums live in
    // locals while the points stay in it (neighbouring pixels share
    // voxels); on leaving a voxel they go back, and the next voxel is
    // found through a direct-mapped cache in front of the hash map. The
    // keys are computed a block at a time first, in a loop without
    // branches (the sums' loop branches on every change of voxel).
    const CACHE_BITS: u32 = 10;
    let mut cache = [(u64::MAX, 0u32); 1 << CACHE_BITS];
    let mut slot_of: HashMap<u64, u32, BuildHasherDefault<KeyHasher>> =
        HashMap::with_capacity_and_hasher(points.len() / 8, Default::default());
    let mut voxels: Vec<(u64, [f64; 3], u32)> = Vec::new();
    let (mut current, mut slot) = (u64::MAX, 0usize);
    let (mut sum, mut n) = ([0.0f64; 3], 0u32);
    let mut keys = [0u64; 256];
    for block in points.chunks(keys.len()) {
        for (k, p) in keys.iter_mut().zip(block) {
            *k = (voxel_key(p[0], inv) << 42) | (voxel_key(p[1], inv) << 21) | voxel_key(p[2], inv);
        }
        for (&k, p) in keys.iter().zip(block) {
            if k != current {
                if current != u64::MAX {
                    (voxels[slot].1, voxels[slot].2) = (sum, n);
                }
                let line = &mut cache
                    [(k.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> (64 - CACHE_BITS)) as usize];
                if line.0 != k {
                    let s = *slot_of.entry(k).or_insert_with(|| {
                        voxels.push((k, [0.0; 3], 0));
                        (voxels.len() - 1) as u32
                    });
                    *line = (k, s);
                }
                (current, slot) = (k, line.1 as usize);
                (sum, n) = (voxels[slot].1, voxels[slot].2);
            }
            for (s, c) in sum.iter_mut().zip(p) {
                *s += f64::from(*c);
            }
            n += 1;
        }
    }
    if current != u64::MAX {
        (voxels[slot].1, voxels[slot].2) = (sum, n);
    }
    voxels.sort_unstable_by_key(|v| v.0);
    voxels
        .iter()
        .map(|(_, sum, n)| {
            let n = f64::from(*n);
            [
                (sum[0] / n) as f32,
                (sum[1] / n) as f32,
                (sum[2] / n) as f32,
            ]
        })
        .collect()
}

impl RangeAwareMapper {
    pub fn validate(&self) -> Result<()> {
        self.sensor.validate()?;
        let pos = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(OctomapError::InvalidInput(format!(
                    "{name} must be > 0, got {v}"
                )))
            }
        };
        pos("resolution_m", self.resolution_m)?;
        pos("max_range_m", self.max_range_m)?;
        pos("reliable_range_m", self.reliable_range_m)?;
        if !(self.far_clamp > 0.0 && self.far_clamp < 1.0) {
            return Err(OctomapError::InvalidInput(format!(
                "far_clamp must lie in (0, 1), got {}",
                self.far_clamp
            )));
        }
        if !(self.ground_z_m.is_finite()
            && self.ground_margin_m.is_finite()
            && self.downsample_m.is_finite()
            && self.downsample_m >= 0.0)
        {
            return Err(OctomapError::InvalidInput(
                "ground and downsampling parameters must be finite".into(),
            ));
        }
        Ok(())
    }

    /// A new tree with this mapper's resolution and sensor model.
    pub fn new_tree(&self) -> Result<OcTree> {
        self.validate()?;
        let mut t = OcTree::new(self.resolution_m)?;
        t.set_sensor_model(&self.sensor)?;
        Ok(t)
    }

    /// Inserts one cloud (map frame) taken from `origin` (the camera's
    /// optical centre). On error the tree is unchanged.
    pub fn insert(
        &self,
        tree: &mut OcTree,
        origin: [f64; 3],
        cloud: &[[f32; 3]],
    ) -> Result<InsertStats> {
        self.validate()?;
        if let Some(bad) = cloud.iter().find(|p| !p.iter().all(|v| v.is_finite())) {
            return Err(OctomapError::InvalidInput(format!(
                "cloud point {bad:?} is not finite"
            )));
        }
        let points = downsample(cloud, self.downsample_m);
        let update = tree.compute_update(origin, &points, self.max_range_m)?;
        // Voxels hit from afar and above the ground, with their prior values.
        let far: Vec<(Key, Option<f32>)> = update
            .occupied
            .iter()
            .filter(|k| {
                let c = tree.key_center(k);
                let d = ((c[0] - origin[0]).powi(2)
                    + (c[1] - origin[1]).powi(2)
                    + (c[2] - origin[2]).powi(2))
                .sqrt();
                d > self.reliable_range_m && c[2] > self.ground_z_m + self.ground_margin_m
            })
            .map(|k| (*k, tree.search_key(k)))
            .collect();
        tree.update_keys_lazy(&update.free, false)?;
        tree.update_keys_lazy(&update.occupied, true)?;
        // The inner nodes are refreshed when the tree is next written
        // (nothing else reads them): octomap_server's updateInnerOccupancy
        // after every scan, deferred.
        let cap_far = log_odds(self.far_clamp);
        let (mut keys, mut values) = (Vec::new(), Vec::new());
        for (k, prior) in &far {
            let cap = prior.map_or(cap_far, |p| p.max(cap_far));
            if let Some(now) = tree.search_key(k) {
                if now > cap {
                    keys.push(*k);
                    values.push(cap);
                }
            }
        }
        tree.set_keys(&keys, &values)?;
        Ok(InsertStats {
            points: cloud.len(),
            downsampled: points.len(),
            free_voxels: update.free.len(),
            occupied_voxels: update.occupied.len(),
            far_voxels: far.len(),
        })
    }
}
