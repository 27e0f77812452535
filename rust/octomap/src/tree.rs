//! A safe owner of an OctoMap `OcTree`.

use crate::error::{OctomapError, Result};
use crate::scan::{self, ScanScratch};
use nbv_octomap_sys as sys;
use std::ffi::CStr;
use std::ptr::NonNull;

/// OctoMap's voxel key: three 16-bit indices.
pub type Key = [u16; 3];

/// Probability of a log-odds value.
pub fn probability(log_odds: f32) -> f32 {
    1.0 / (1.0 + (-log_odds).exp())
}

/// Log-odds of a probability.
pub fn log_odds(p: f64) -> f32 {
    (p / (1.0 - p)).ln() as f32
}

/// The beam model and thresholds of a tree (probabilities).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorModel {
    pub prob_hit: f64,
    pub prob_miss: f64,
    pub clamp_min: f64,
    pub clamp_max: f64,
    pub occupancy_threshold: f64,
}

impl Default for SensorModel {
    /// The paper's mapping (Sec. V-B): hit 0.7, miss 0.2, upper clamp 0.85
    /// (near range); OctoMap's default lower clamp 0.1192 and threshold 0.5.
    fn default() -> Self {
        Self {
            prob_hit: 0.7,
            prob_miss: 0.2,
            clamp_min: 0.1192,
            clamp_max: 0.85,
            occupancy_threshold: 0.5,
        }
    }
}

impl SensorModel {
    pub fn validate(&self) -> Result<()> {
        let open = |name: &str, v: f64| {
            if v > 0.0 && v < 1.0 {
                Ok(())
            } else {
                Err(OctomapError::InvalidInput(format!(
                    "{name} must lie in (0, 1), got {v}"
                )))
            }
        };
        open("prob_hit", self.prob_hit)?;
        open("prob_miss", self.prob_miss)?;
        open("clamp_min", self.clamp_min)?;
        open("clamp_max", self.clamp_max)?;
        open("occupancy_threshold", self.occupancy_threshold)?;
        if self.prob_hit <= 0.5 || self.prob_miss >= 0.5 {
            return Err(OctomapError::InvalidInput(
                "prob_hit must exceed 0.5 and prob_miss be below it".into(),
            ));
        }
        if self.clamp_min >= self.clamp_max {
            return Err(OctomapError::InvalidInput(
                "clamp_min must be below clamp_max".into(),
            ));
        }
        Ok(())
    }
}

/// A leaf of the tree.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Leaf {
    pub x: f64,
    pub y: f64,
    pub z: f64,
    /// Side length (m): the resolution, or more for a pruned leaf.
    pub size: f64,
    pub log_odds: f32,
}

/// The voxels one scan updates (OctoMap's computeUpdate).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ScanUpdate {
    pub free: Vec<Key>,
    pub occupied: Vec<Key>,
}

/// An owned OctoMap occupancy tree.
///
/// `OcTree` is not thread-safe: a tree may move between threads but not be
/// shared (`Send`, not `Sync`).
#[derive(Debug)]
pub struct OcTree {
    raw: NonNull<sys::nbv_octree>,
    /// The scan update's sets, reused from scan to scan.
    scratch: ScanScratch,
    /// Lazy updates have left inner nodes stale. Only serialisation reads
    /// inner nodes (searches, ray casts, leaf lists and the grid walk read
    /// leaves), so they are refreshed before a write rather than after
    /// every scan: the written maps are the same, and a scan does not pay
    /// a walk of the whole tree.
    inner_stale: bool,
}

// SAFETY: the wrapper's tree has no thread affinity; exclusive access is
// enforced by &mut for every mutating call, and `OcTree` is not `Sync`.
unsafe impl Send for OcTree {}

pub(crate) fn last_error() -> String {
    // SAFETY: returns a pointer to a thread-local NUL-terminated string.
    unsafe { CStr::from_ptr(sys::nbv_octomap_last_error()) }
        .to_string_lossy()
        .into_owned()
}

fn check(rc: i32) -> Result<i32> {
    if rc == sys::NBV_ERROR {
        Err(OctomapError::Octomap(last_error()))
    } else {
        Ok(rc)
    }
}

/// Largest coordinate magnitude a tree of `resolution` can hold (16-bit keys).
fn range_limit(resolution: f64) -> f64 {
    resolution * 32767.0
}

/// The key of point `p` in a tree of `resolution`, computed as
/// [`OcTree::key`] does (the same range check, then OctoMap's
/// `coordToKeyChecked` on the point's single-precision coordinates), for
/// maps kept without a tree.
pub(crate) fn key_at(resolution: f64, p: [f64; 3]) -> Result<Key> {
    check_point(resolution, p)?;
    let keys = crate::scan::Keys::new(resolution);
    match (
        keys.key(p[0] as f32),
        keys.key(p[1] as f32),
        keys.key(p[2] as f32),
    ) {
        (Some(x), Some(y), Some(z)) => Ok([x, y, z]),
        _ => Err(OctomapError::InvalidInput(format!(
            "point {p:?} is outside the tree's key range"
        ))),
    }
}

fn check_point(resolution: f64, p: [f64; 3]) -> Result<()> {
    let limit = range_limit(resolution);
    if p.iter().all(|v| v.is_finite() && v.abs() < limit) {
        Ok(())
    } else {
        Err(OctomapError::InvalidInput(format!(
            "point {p:?} is not finite or outside the tree's ±{limit:.0} m range"
        )))
    }
}

impl OcTree {
    /// An empty tree with the paper's sensor model.
    pub fn new(resolution: f64) -> Result<Self> {
        if !(resolution.is_finite() && resolution > 0.0) {
            return Err(OctomapError::Resolution(format!(
                "resolution must be a positive number, got {resolution}"
            )));
        }
        // SAFETY: plain constructor; NULL on failure.
        let raw = NonNull::new(unsafe { sys::nbv_octree_new(resolution) })
            .ok_or_else(|| OctomapError::Octomap(last_error()))?;
        let mut t = Self {
            raw,
            scratch: ScanScratch::default(),
            inner_stale: false,
        };
        t.set_sensor_model(&SensorModel::default())?;
        Ok(t)
    }

    pub(crate) fn from_raw(raw: *mut sys::nbv_octree) -> Result<Self> {
        NonNull::new(raw)
            .map(|raw| Self {
                raw,
                scratch: ScanScratch::default(),
                inner_stale: false,
            })
            .ok_or_else(|| OctomapError::Octomap(last_error()))
    }

    fn ptr(&self) -> *const sys::nbv_octree {
        self.raw.as_ptr()
    }

    fn ptr_mut(&mut self) -> *mut sys::nbv_octree {
        self.raw.as_ptr()
    }

    pub fn set_sensor_model(&mut self, m: &SensorModel) -> Result<()> {
        m.validate()?;
        // SAFETY: valid tree.
        check(unsafe {
            sys::nbv_octree_set_params(
                self.ptr_mut(),
                m.prob_hit,
                m.prob_miss,
                m.clamp_min,
                m.clamp_max,
                m.occupancy_threshold,
            )
        })?;
        Ok(())
    }

    pub fn sensor_model(&self) -> SensorModel {
        let mut m = SensorModel::default();
        // SAFETY: valid tree and out-pointers.
        let rc = unsafe {
            sys::nbv_octree_get_params(
                self.ptr(),
                &mut m.prob_hit,
                &mut m.prob_miss,
                &mut m.clamp_min,
                &mut m.clamp_max,
                &mut m.occupancy_threshold,
            )
        };
        debug_assert_eq!(rc, 0, "get_params cannot fail on a valid tree");
        m
    }

    pub fn resolution(&self) -> f64 {
        // SAFETY: valid tree.
        unsafe { sys::nbv_octree_resolution(self.ptr()) }
    }

    /// Number of nodes (inner and leaves).
    pub fn size(&self) -> usize {
        // SAFETY: valid tree.
        unsafe { sys::nbv_octree_size(self.ptr()) }
    }

    pub fn leaf_count(&self) -> usize {
        // SAFETY: valid tree.
        unsafe { sys::nbv_octree_leaf_count(self.ptr()) }
    }

    /// `([x, y, z] min, [x, y, z] max)` of the known space; zeros when empty.
    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        let (mut lo, mut hi) = ([0.0; 3], [0.0; 3]);
        if self.size() == 0 {
            return (lo, hi);
        }
        // SAFETY: valid tree, 3-element buffers.
        unsafe { sys::nbv_octree_bounds(self.ptr(), lo.as_mut_ptr(), hi.as_mut_ptr()) };
        (lo, hi)
    }

    fn check_point(&self, p: [f64; 3]) -> Result<()> {
        check_point(self.resolution(), p)
    }

    pub fn key(&self, p: [f64; 3]) -> Result<Key> {
        self.check_point(p)?;
        let mut k = [0u16; 3];
        // SAFETY: valid tree, 3-element buffer.
        check(unsafe {
            sys::nbv_octree_coord_to_key(self.ptr(), p[0], p[1], p[2], k.as_mut_ptr())
        })?;
        Ok(k)
    }

    /// Centre of a key's voxel.
    pub fn key_center(&self, k: &Key) -> [f64; 3] {
        let mut p = [0.0; 3];
        // SAFETY: valid tree, 3-element buffers.
        unsafe { sys::nbv_octree_key_to_coord(self.ptr(), k.as_ptr(), p.as_mut_ptr()) };
        p
    }

    /// Log-odds of the voxel at a key, `None` when unknown.
    pub fn search_key(&self, k: &Key) -> Option<f32> {
        let mut l = 0.0f32;
        // SAFETY: valid tree, 3-element key.
        let rc = unsafe { sys::nbv_octree_search_key(self.ptr(), k.as_ptr(), &mut l) };
        (rc == 1).then_some(l)
    }

    /// Log-odds of the voxel containing a point, `None` when unknown.
    pub fn search(&self, p: [f64; 3]) -> Result<Option<f32>> {
        self.check_point(p)?;
        let mut l = 0.0f32;
        // SAFETY: valid tree.
        let rc = check(unsafe { sys::nbv_octree_search(self.ptr(), p[0], p[1], p[2], &mut l) })?;
        Ok((rc == 1).then_some(l))
    }

    /// Occupancy probability of the voxel containing a point, `None` when unknown.
    pub fn probability_at(&self, p: [f64; 3]) -> Result<Option<f32>> {
        Ok(self.search(p)?.map(probability))
    }

    /// The voxels a scan from `origin` updates (free along each ray,
    /// occupied at end points); rays longer than `max_range_m` clear space
    /// up to it and mark nothing. `max_range_m < 0`: unlimited.
    ///
    /// The same voxels as OctoMap's `computeUpdate`
    /// ([`compute_update_octomap`](Self::compute_update_octomap)), found
    /// by the same traversal on the Rust side, about twice as fast
    /// (docs/DESIGN.md §27); the order of the keys is unspecified in both.
    pub fn compute_update(
        &mut self,
        origin: [f64; 3],
        points: &[[f32; 3]],
        max_range_m: f64,
    ) -> Result<ScanUpdate> {
        self.check_scan(origin, points, max_range_m)?;
        let resolution = self.resolution();
        let (free, occupied) =
            scan::compute_update(&mut self.scratch, resolution, origin, points, max_range_m);
        Ok(ScanUpdate { free, occupied })
    }

    fn check_scan(&self, origin: [f64; 3], points: &[[f32; 3]], max_range_m: f64) -> Result<()> {
        self.check_point(origin)?;
        let limit = range_limit(self.resolution()) as f32;
        if let Some(bad) = points
            .iter()
            .find(|p| !p.iter().all(|v| v.is_finite() && v.abs() < limit))
        {
            return Err(OctomapError::InvalidInput(format!(
                "cloud point {bad:?} is not finite or out of range"
            )));
        }
        if max_range_m.is_nan() {
            return Err(OctomapError::InvalidInput("max range is NaN".into()));
        }
        Ok(())
    }

    /// [`compute_update`](Self::compute_update) by OctoMap's own
    /// `computeUpdate`: the reference the Rust traversal is tested against.
    pub fn compute_update_octomap(
        &mut self,
        origin: [f64; 3],
        points: &[[f32; 3]],
        max_range_m: f64,
    ) -> Result<ScanUpdate> {
        self.check_scan(origin, points, max_range_m)?;
        let (mut fk, mut nf, mut ok, mut no) = (std::ptr::null(), 0usize, std::ptr::null(), 0usize);
        // SAFETY: `points` is a contiguous [f32; 3] slice, origin a 3-array;
        // the out pointers stay valid until the next call on this tree,
        // and are copied out before returning.
        check(unsafe {
            sys::nbv_octree_compute_update(
                self.ptr_mut(),
                origin.as_ptr(),
                points.as_ptr().cast(),
                points.len(),
                max_range_m,
                &mut fk,
                &mut nf,
                &mut ok,
                &mut no,
            )
        })?;
        let copy = |p: *const u16, n: usize| -> Vec<Key> {
            if n == 0 || p.is_null() {
                return Vec::new();
            }
            // SAFETY: the wrapper returned n keys of 3 u16 at p.
            unsafe { std::slice::from_raw_parts(p.cast::<Key>(), n) }.to_vec()
        };
        Ok(ScanUpdate {
            free: copy(fk, nf),
            occupied: copy(ok, no),
        })
    }

    /// Hit (`occupied`) or miss update of each key, clamped; inner nodes
    /// are refreshed at the end of the batch.
    pub fn update_keys(&mut self, keys: &[Key], occupied: bool) -> Result<()> {
        self.update_keys_lazy(keys, occupied)?;
        self.update_inner()
    }

    /// Like [`OcTree::update_keys`] without refreshing inner nodes (several
    /// batches, then one [`OcTree::update_inner`]: octomap_server's way).
    /// The wrapper walks the tree once per key, from where the previous
    /// key's path parts (the values are those of OctoMap's `updateNode`;
    /// [`update_keys_octomap`](Self::update_keys_octomap) is the reference).
    pub fn update_keys_lazy(&mut self, keys: &[Key], occupied: bool) -> Result<()> {
        self.inner_stale = true;
        self.update_keys_with(keys, occupied, true)
    }

    /// Refreshes the inner nodes if lazy updates left them stale (before a
    /// write; see `inner_stale`).
    pub(crate) fn refresh_inner(&mut self) -> Result<()> {
        if self.inner_stale {
            self.update_inner()?;
        }
        Ok(())
    }

    /// OctoMap's own `updateNode(key, occupied)` for each key, not lazy
    /// (inner nodes refreshed and pruned as it goes): the same leaf values
    /// as [`update_keys`](Self::update_keys), by OctoMap's own code.
    pub fn update_keys_octomap(&mut self, keys: &[Key], occupied: bool) -> Result<()> {
        self.update_keys_with(keys, occupied, false)
    }

    fn update_keys_with(&mut self, keys: &[Key], occupied: bool, lazy: bool) -> Result<()> {
        // SAFETY: contiguous keys.
        check(unsafe {
            sys::nbv_octree_update_keys(
                self.ptr_mut(),
                keys.as_ptr().cast(),
                keys.len(),
                i32::from(occupied),
                i32::from(lazy),
            )
        })?;
        Ok(())
    }

    /// Refreshes inner nodes after lazy updates.
    pub fn update_inner(&mut self) -> Result<()> {
        // SAFETY: valid tree.
        check(unsafe { sys::nbv_octree_update_inner(self.ptr_mut()) })?;
        self.inner_stale = false;
        Ok(())
    }

    /// Sets each key's log-odds (clamped by the tree).
    pub fn set_keys(&mut self, keys: &[Key], log_odds: &[f32]) -> Result<()> {
        if keys.len() != log_odds.len() {
            return Err(OctomapError::InvalidInput(
                "keys and values differ in length".into(),
            ));
        }
        if log_odds.iter().any(|v| !v.is_finite()) {
            return Err(OctomapError::InvalidInput("log-odds must be finite".into()));
        }
        // SAFETY: contiguous keys and values of equal length.
        check(unsafe {
            sys::nbv_octree_set_keys(
                self.ptr_mut(),
                keys.as_ptr().cast(),
                log_odds.as_ptr(),
                keys.len(),
            )
        })?;
        Ok(())
    }

    /// Casts a ray; `Some(centre of the occupied voxel hit)` or `None`.
    /// With `ignore_unknown == false` an unknown voxel stops the ray (None).
    pub fn cast_ray(
        &self,
        origin: [f64; 3],
        direction: [f64; 3],
        ignore_unknown: bool,
        max_range_m: f64,
    ) -> Result<Option<[f64; 3]>> {
        self.check_point(origin)?;
        if !direction.iter().all(|v| v.is_finite()) || direction.iter().all(|v| *v == 0.0) {
            return Err(OctomapError::InvalidInput(format!(
                "ray direction {direction:?} is zero or not finite"
            )));
        }
        // Keep the ray inside the key range, where OctoMap would abort it.
        let limit = range_limit(self.resolution());
        let reach = origin
            .iter()
            .map(|v| limit - v.abs())
            .fold(f64::INFINITY, f64::min);
        let max_range_m = if max_range_m < 0.0 || max_range_m > reach {
            reach
        } else {
            max_range_m
        };
        let mut end = [0.0; 3];
        // SAFETY: valid 3-arrays.
        let rc = check(unsafe {
            sys::nbv_octree_cast_ray(
                self.ptr(),
                origin.as_ptr(),
                direction.as_ptr(),
                i32::from(ignore_unknown),
                max_range_m,
                end.as_mut_ptr(),
            )
        })?;
        Ok((rc == 1).then_some(end))
    }

    fn collect(&self, f: impl Fn(*mut sys::nbv_leaf, usize) -> usize) -> Result<Vec<Leaf>> {
        let mut buf: Vec<sys::nbv_leaf> = Vec::new();
        loop {
            let n = f(buf.as_mut_ptr(), buf.capacity());
            if n == usize::MAX {
                return Err(OctomapError::Octomap(last_error()));
            }
            if n <= buf.capacity() {
                // SAFETY: the wrapper wrote n ≤ capacity leaves.
                unsafe { buf.set_len(n) };
                return Ok(buf
                    .iter()
                    .map(|l| Leaf {
                        x: l.x,
                        y: l.y,
                        z: l.z,
                        size: l.size,
                        log_odds: l.log_odds,
                    })
                    .collect());
            }
            buf.reserve_exact(n);
        }
    }

    /// Every leaf.
    pub fn leaves(&self) -> Result<Vec<Leaf>> {
        // SAFETY: buffer of `cap` leaves.
        self.collect(|out, cap| unsafe { sys::nbv_octree_leaves(self.ptr(), out, cap) })
    }

    /// Leaves intersecting the box.
    pub fn leaves_in_box(&self, min: [f64; 3], max: [f64; 3]) -> Result<Vec<Leaf>> {
        self.check_point(min)?;
        self.check_point(max)?;
        if (0..3).any(|i| min[i] > max[i]) {
            return Err(OctomapError::InvalidInput(format!(
                "empty box {min:?} – {max:?}"
            )));
        }
        // SAFETY: 3-arrays and a buffer of `cap` leaves.
        self.collect(|out, cap| unsafe {
            sys::nbv_octree_leaves_bbx(self.ptr(), min.as_ptr(), max.as_ptr(), out, cap)
        })
    }

    /// For each column (x0 + i, y0 + j), i < `width`, j < `height` (keys),
    /// the largest log-odds of its voxels with z keys in [`z0`, `z1`],
    /// into `out[j · width + i]` where that exceeds the value there (fill
    /// `out` with −∞ first: −∞ left means no observed voxel). One walk of
    /// the tree, skipping whatever lies outside the box.
    pub fn column_max(
        &self,
        (x0, y0): (u16, u16),
        (width, height): (usize, usize),
        (z0, z1): (u16, u16),
        out: &mut [f32],
    ) -> Result<()> {
        if out.len() != width * height
            || usize::from(x0) + width > 1 << 16
            || usize::from(y0) + height > 1 << 16
            || z0 > z1
        {
            return Err(OctomapError::InvalidInput(format!(
                "column box {width} × {height} at ({x0}, {y0}), z {z0}..={z1} does not fit \
                 the tree's keys or a buffer of {}",
                out.len()
            )));
        }
        // SAFETY: `out` holds width × height floats.
        check(unsafe {
            sys::nbv_octree_column_max(self.ptr(), x0, y0, width, height, z0, z1, out.as_mut_ptr())
        })?;
        Ok(())
    }

    fn write(&mut self, kind: i32) -> Result<Vec<u8>> {
        self.refresh_inner()?;
        let (mut p, mut n) = (std::ptr::null(), 0usize);
        // SAFETY: the buffer stays valid until the next call; copied at once.
        check(unsafe { sys::nbv_octree_write(self.ptr_mut(), kind, &mut p, &mut n) })?;
        if n == 0 || p.is_null() {
            return Ok(Vec::new());
        }
        // SAFETY: n bytes at p.
        Ok(unsafe { std::slice::from_raw_parts(p, n) }.to_vec())
    }

    /// The full data (`OcTree::writeData`): the `data` of an octomap_msgs/Octomap.
    pub fn full_data(&mut self) -> Result<Vec<u8>> {
        self.write(0)
    }

    /// A complete `.ot` file.
    pub fn ot_bytes(&mut self) -> Result<Vec<u8>> {
        self.write(1)
    }

    /// A complete `.bt` file (binary; max-likelihood, no probabilities).
    pub fn bt_bytes(&mut self) -> Result<Vec<u8>> {
        self.write(2)
    }
}

impl Drop for OcTree {
    fn drop(&mut self) {
        // SAFETY: we own the tree.
        unsafe { sys::nbv_octree_free(self.raw.as_ptr()) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `key_at` gives OctoMap's own keys, and refuses the points it refuses:
    /// voxel faces, points a hair off them, and the ends of the key range.
    #[test]
    fn keys_computed_without_a_tree_are_octomaps() {
        for res in [0.05, 0.1, 0.25, 0.08, 0.3] {
            let t = OcTree::new(res).unwrap();
            let mut s = 7u64;
            let mut points = Vec::new();
            for i in -40i32..40 {
                let face = f64::from(i) * res;
                points.extend([face, face + 1e-9, face - 1e-9, face + 0.5 * res]);
            }
            for _ in 0..2000 {
                s = s.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
                let v = ((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2.0 * 32770.0 * res;
                points.push(v);
            }
            let limit = range_limit(res);
            points.extend([limit, -limit, limit * (1.0 - 1e-12), -limit * (1.0 - 1e-12)]);
            points.extend([f64::NAN, f64::INFINITY]);
            for (n, &v) in points.iter().enumerate() {
                let p = [v, points[(n * 7) % points.len()], 0.5 * res];
                assert_eq!(t.key(p).ok(), key_at(res, p).ok(), "res {res}, {p:?}");
            }
        }
    }
}
