//! OctoMap's scan update (`OccupancyOcTreeBase::computeUpdate` without a
//! bounding box) computed on the Rust side.
//!
//! It was the mapper's largest cost: per frame some four thousand rays of
//! up to 28 voxels each, every voxel inserted into OctoMap's `KeySet` (a
//! node hash set). Here the traversal is the same Amanatides–Woo walk
//! (`computeRayKeys`), operation for operation in the same float and double
//! precision, so it yields the very same voxels; the sets are a byte per
//! voxel of the scan's key box, kept from scan to scan (flat hash sets of
//! packed keys for a scan whose box would be too large). The map is still
//! OctoMap's: only the list of keys to update is made here.
//! `OcTree::compute_update_octomap` is OctoMap's own, which the tests
//! compare against key for key (docs/DESIGN.md §27).

use crate::tree::Key;
use std::collections::HashSet;
use std::hash::{BuildHasherDefault, Hasher};

/// OctoMap's key offset (`tree_max_val` of a 16-level tree).
const MAX_VAL: i32 = 32768;

/// A key packed into 48 bits.
fn pack(k: Key) -> u64 {
    u64::from(k[0]) | (u64::from(k[1]) << 16) | (u64::from(k[2]) << 32)
}

fn unpack(p: u64) -> Key {
    [p as u16, (p >> 16) as u16, (p >> 32) as u16]
}

/// A multiplicative hash of a packed key: the keys of a scan are dense
/// integers, which need mixing into the high bits hashbrown probes with,
/// not the cost of SipHash.
#[derive(Default)]
pub(crate) struct KeyHasher(u64);

impl Hasher for KeyHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.write_u64(u64::from(*b));
        }
    }
    fn write_u64(&mut self, v: u64) {
        let h = (self.0 ^ v).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        self.0 = h ^ (h >> 29);
    }
}

type KeySet = HashSet<u64, BuildHasherDefault<KeyHasher>>;

/// The scan update's working sets, kept between scans.
#[derive(Debug, Default)]
pub(crate) struct ScanScratch {
    /// Each ray's end and whether it is a hit.
    rays: Vec<([f32; 3], bool)>,
    /// Dense sets: the state of every voxel of the scan's box, and the
    /// voxels met, in the order met.
    state: Vec<u8>,
    listed: Vec<u32>,
    /// Hash sets, for scans too large for a box.
    free: KeySet,
    occupied: KeySet,
}

/// The key conversions of a tree of one resolution, as OctoMap does them.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Keys {
    resolution: f64,
    factor: f64,
}

/// `floor(y)` for |y| < 2⁵⁰, exactly.
///
/// Without SSE4.1, baseline x86-64 makes a libm call of `f64::floor` (and
/// a branchy saturating conversion of `as i64`). Adding 1.5·2⁵² leaves the
/// nearest integer in the low mantissa bits; one less where that rounded
/// up. Four float and three integer operations, which vectorise.
#[inline(always)]
pub(crate) fn floor_exact(y: f64) -> i64 {
    const MAGIC: f64 = 6_755_399_441_055_744.0;
    let t = y + MAGIC;
    let nearest = (t.to_bits() & ((1 << 52) - 1)) as i64 - (1 << 51);
    nearest - i64::from(t - MAGIC > y)
}

impl Keys {
    pub(crate) fn new(resolution: f64) -> Self {
        Self {
            resolution,
            factor: 1.0 / resolution,
        }
    }

    /// `coordToKeyChecked(double)`: a float coordinate, promoted. A
    /// coordinate a key cannot hold (NaN among them) has none.
    pub(crate) fn key(&self, c: f32) -> Option<u16> {
        let y = self.factor * f64::from(c);
        // floor(y) + MAX_VAL in 0..2·MAX_VAL.
        let max = f64::from(MAX_VAL);
        (-max..max)
            .contains(&y)
            .then(|| (floor_exact(y) + i64::from(MAX_VAL)) as u16)
    }

    fn key3(&self, p: [f32; 3]) -> Option<Key> {
        Some([self.key(p[0])?, self.key(p[1])?, self.key(p[2])?])
    }

    /// `keyToCoord(key_type)`: the voxel centre.
    fn coord(&self, k: u16) -> f64 {
        (f64::from(i32::from(k) - MAX_VAL) + 0.5) * self.resolution
    }
}

/// `Vector3::norm()`: the squares summed in float, the root in double.
fn norm(v: [f32; 3]) -> f64 {
    f64::from(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// `computeRayKeys(origin, end)` in progress: the voxel reached, the ray
/// parameter at each axis' next voxel border, and where the walk ends.
#[derive(Debug, Clone, Copy)]
struct Walk {
    at: [i32; 3],
    t_max: [f64; 3],
    step: [i32; 3],
    t_delta: [f64; 3],
    end: [i32; 3],
    length: f64,
}

impl Walk {
    /// The first voxel of the segment and the walk on from it; None when
    /// the segment has no voxels (an end off the tree, or both ends in one
    /// voxel: OctoMap lists nothing then, not even the origin's).
    #[inline(always)]
    fn start(keys: &Keys, origin: [f32; 3], end: [f32; 3]) -> Option<(Key, Walk)> {
        let (key_origin, key_end) = (keys.key3(origin)?, keys.key3(end)?);
        if key_origin == key_end {
            return None;
        }
        let mut direction = sub(end, origin);
        let length = norm(direction) as f32;
        for d in &mut direction {
            *d /= length;
        }
        let mut step = [0i32; 3];
        let mut t_max = [f64::MAX; 3];
        let mut t_delta = [f64::MAX; 3];
        for i in 0..3 {
            step[i] = if direction[i] > 0.0 {
                1
            } else if direction[i] < 0.0 {
                -1
            } else {
                0
            };
            if step[i] != 0 {
                // The voxel's corner in the ray's direction; OctoMap rounds
                // the half step to float before adding it.
                let border = keys.coord(key_origin[i])
                    + f64::from((f64::from(step[i]) * keys.resolution * 0.5) as f32);
                t_max[i] = (border - f64::from(origin[i])) / f64::from(direction[i]);
                t_delta[i] = keys.resolution / f64::from(direction[i].abs());
            }
        }
        let walk = Walk {
            at: key_origin.map(i32::from),
            t_max,
            step,
            t_delta,
            end: key_end.map(i32::from),
            length: f64::from(length),
        };
        Some((key_origin, walk))
    }
}

/// `computeRayKeys(origin, end)`: every voxel the segment passes before
/// the one holding `end`, into `out`.
///
/// The axis with the nearest border steps, ties going to the later axis as
/// in OctoMap; the walk stops on reaching the end voxel (not listed) or —
/// discretisation errors can step past it — once the ray's length is used
/// up. The walk keeps each axis in a local (indexing arrays by the chosen
/// axis made every step wait on a store); branch-free axis selection and
/// interleaving several walks were both measured slower than this.
#[inline(always)]
fn ray_keys(keys: &Keys, origin: [f32; 3], end: [f32; 3], mut out: impl FnMut(Key)) {
    let Some((first, walk)) = Walk::start(keys, origin, end) else {
        return;
    };
    out(first);
    let Walk {
        at: [mut x, mut y, mut z],
        t_max: [mut tx, mut ty, mut tz],
        step,
        t_delta,
        end,
        length,
    } = walk;
    loop {
        if tx < ty {
            if tx < tz {
                x += step[0];
                tx += t_delta[0];
            } else {
                z += step[2];
                tz += t_delta[2];
            }
        } else if ty < tz {
            y += step[1];
            ty += t_delta[1];
        } else {
            z += step[2];
            tz += t_delta[2];
        }
        if [x, y, z] == end || tx.min(ty).min(tz) > length {
            return;
        }
        out([x as u16, y as u16, z as u16]);
    }
}

/// `computeUpdate(scan, origin, free, occupied, max_range)`: the free
/// voxels along every ray and the occupied voxel of every end point within
/// `max_range_m` (< 0: unlimited); a longer ray clears space up to
/// `max_range_m` and marks nothing. A voxel both free and occupied is
/// occupied. The points must lie on the tree (the caller checks).
pub(crate) fn compute_update(
    scratch: &mut ScanScratch,
    resolution: f64,
    origin: [f64; 3],
    points: &[[f32; 3]],
    max_range_m: f64,
) -> (Vec<Key>, Vec<Key>) {
    let keys = Keys::new(resolution);
    // OctoMap takes the origin as a float point3d.
    let origin = [origin[0] as f32, origin[1] as f32, origin[2] as f32];
    // Each ray's end: the point (marked occupied), or the point where a
    // ray longer than the range is cut (nothing marked).
    scratch.rays.clear();
    for &p in points {
        let ray = sub(p, origin);
        let len = norm(ray);
        if max_range_m < 0.0 || len <= max_range_m {
            scratch.rays.push((p, true));
        } else {
            // `(p - origin).normalized()`, then `origin + direction * (float) max_range`.
            let m = max_range_m as f32;
            let end = [0, 1, 2].map(|i| origin[i] + ray[i] / len as f32 * m);
            scratch.rays.push((end, false));
        }
    }
    match VoxelBox::around(&keys, origin, &scratch.rays) {
        Some(b) => dense_update(&keys, origin, b, scratch),
        None => hashed_update(&keys, origin, scratch),
    }
}

/// The keys a scan can touch: the box of its origin's and its ends'
/// keys, one voxel wider on every side (a walk may overstep its end voxel
/// by one before its length runs out).
#[derive(Debug, Clone, Copy)]
struct VoxelBox {
    lo: [i32; 3],
    size: [usize; 3],
}

impl VoxelBox {
    /// Boxes above this many voxels (a scan with unlimited range, say)
    /// use the hash sets instead.
    const MAX_VOXELS: usize = 1 << 24;

    fn around(keys: &Keys, origin: [f32; 3], rays: &[([f32; 3], bool)]) -> Option<Self> {
        let mut lo = [i32::MAX; 3];
        let mut hi = [i32::MIN; 3];
        for p in std::iter::once(origin).chain(rays.iter().map(|r| r.0)) {
            let k = keys.key3(p)?;
            for i in 0..3 {
                lo[i] = lo[i].min(i32::from(k[i]) - 1);
                hi[i] = hi[i].max(i32::from(k[i]) + 1);
            }
        }
        let size = [0, 1, 2].map(|i| (hi[i] - lo[i] + 1) as usize);
        (size[0] * size[1] * size[2] <= Self::MAX_VOXELS).then_some(Self { lo, size })
    }

    /// The index of a key inside the box, if it is.
    fn index(&self, k: Key) -> Option<usize> {
        let mut idx = 0;
        for i in (0..3).rev() {
            let d = usize::try_from(i32::from(k[i]) - self.lo[i]).ok()?;
            if d >= self.size[i] {
                return None;
            }
            idx = idx * self.size[i] + d;
        }
        Some(idx)
    }

    fn key(&self, mut idx: usize) -> Key {
        [0, 1, 2].map(|i| {
            let k = (self.lo[i] + (idx % self.size[i]) as i32) as u16;
            idx /= self.size[i];
            k
        })
    }
}

const UNSEEN: u8 = 0;
const FREE: u8 = 1;
const OCCUPIED: u8 = 2;

/// The update with a byte per voxel of the scan's box as the sets: a
/// voxel is listed the first time it is met, and occupied overrides free.
fn dense_update(
    keys: &Keys,
    origin: [f32; 3],
    b: VoxelBox,
    scratch: &mut ScanScratch,
) -> (Vec<Key>, Vec<Key>) {
    let ScanScratch {
        rays,
        state,
        listed,
        ..
    } = scratch;
    state.clear();
    state.resize(b.size[0] * b.size[1] * b.size[2], UNSEEN);
    listed.clear();
    let strides = [1, b.size[0], b.size[0] * b.size[1]];
    let mut overflow: Vec<Key> = Vec::new();
    for &(end, _) in rays.iter() {
        let Some((first, walk)) = Walk::start(keys, origin, end) else {
            continue;
        };
        // The walk in box indices: a step along an axis moves the index by
        // that axis' stride. It cannot leave the box — it oversteps the
        // end voxel by at most one voxel per axis (a border one voxel past
        // the end lies a whole voxel beyond the ray's length, far more than
        // the rounding of its parameter), and the box has that margin — so
        // equal indices are equal keys.
        let (Some(mut i), Some(end)) = (b.index(first), b.index(walk.end.map(|v| v as u16))) else {
            // Not reached: the box holds every ray's ends. Kept exact anyway.
            ray_keys(keys, origin, end, |k| overflow.push(k));
            continue;
        };
        let inc = [0, 1, 2].map(|a| walk.step[a] as isize * strides[a] as isize);
        let [mut tx, mut ty, mut tz] = walk.t_max;
        let (t_delta, length) = (walk.t_delta, walk.length);
        loop {
            if state[i] == UNSEEN {
                state[i] = FREE;
                listed.push(i as u32);
            }
            // As in ray_keys.
            let axis = if tx < ty {
                if tx < tz {
                    tx += t_delta[0];
                    0
                } else {
                    tz += t_delta[2];
                    2
                }
            } else if ty < tz {
                ty += t_delta[1];
                1
            } else {
                tz += t_delta[2];
                2
            };
            i = i.wrapping_add_signed(inc[axis]);
            if i == end || tx.min(ty).min(tz) > length {
                break;
            }
        }
    }
    // The end points, occupied (after every ray: occupied overrides free).
    for &(end, hit) in rays.iter() {
        if hit {
            if let Some(i) = keys.key3(end).and_then(|k| b.index(k)) {
                if state[i] != OCCUPIED {
                    if state[i] == UNSEEN {
                        listed.push(i as u32);
                    }
                    state[i] = OCCUPIED;
                }
            }
        }
    }
    let (mut free, mut occupied) = (Vec::new(), Vec::new());
    for &i in listed.iter() {
        let k = b.key(i as usize);
        if state[i as usize] == OCCUPIED {
            occupied.push(k);
        } else {
            free.push(k);
        }
    }
    overflow.sort_unstable();
    overflow.dedup();
    free.extend(overflow);
    (free, occupied)
}

/// The update with hash sets, for scans whose box is too large.
fn hashed_update(keys: &Keys, origin: [f32; 3], scratch: &mut ScanScratch) -> (Vec<Key>, Vec<Key>) {
    let ScanScratch {
        rays,
        free,
        occupied,
        ..
    } = scratch;
    free.clear();
    occupied.clear();
    for &(end, hit) in rays.iter() {
        ray_keys(keys, origin, end, |k| {
            free.insert(pack(k));
        });
        if hit {
            if let Some(k) = keys.key3(end) {
                occupied.insert(pack(k));
            }
        }
    }
    let free_keys = free
        .iter()
        .filter(|k| !occupied.contains(k))
        .map(|&k| unpack(k))
        .collect();
    let occupied_keys = occupied.iter().map(|&k| unpack(k)).collect();
    (free_keys, occupied_keys)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floor_exact_is_floor_wherever_it_is_used() {
        let mut values = vec![0.0, -0.0, 0.5, -0.5, 1.5, -1.5, 2.5, -2.5, 1e-300, -1e-300];
        for k in -40_i32..40 {
            let c = f64::from(k);
            values.extend([c, c.next_up(), c.next_down(), c + 0.5, c - 0.25]);
        }
        let big = 2f64.powi(49);
        values.extend([
            big,
            -big,
            big - 0.5,
            -big + 0.5,
            big.next_down(),
            -big.next_up(),
        ]);
        // Coordinates of a cloud, scaled as the keys scale them.
        let mut x = 0.123_456_789_f64;
        for _ in 0..10_000 {
            x = (x * 7919.0 + 0.618).fract();
            values.push((x - 0.5) * 4.0 * 40.0);
            values.push(f64::from(((x - 0.5) * 80.0) as f32) * 4.0);
        }
        for y in values {
            assert_eq!(floor_exact(y), y.floor() as i64, "{y:e}");
        }
    }

    #[test]
    fn keys_refuse_what_octomap_refuses() {
        let keys = Keys {
            resolution: 0.25,
            factor: 4.0,
        };
        assert_eq!(keys.key(0.0), Some(32768));
        assert_eq!(keys.key(-0.01), Some(32767));
        assert_eq!(keys.key(8191.99), Some(65535));
        assert_eq!(keys.key(8192.0), None);
        assert_eq!(keys.key(-8192.0), Some(0));
        assert_eq!(keys.key(-8192.01), None);
        for c in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 1e30, -1e30] {
            assert_eq!(keys.key(c), None, "{c}");
        }
    }
}
