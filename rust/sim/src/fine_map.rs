//! A large synthetic full OctoMap at 0.05 m, the kind of map a fine
//! mapper leaves of a cluttered floor: 16 voxel layers, 5 × 5-cell
//! obstacle columns on 2 % of the cells, free space in blocks (4 voxels
//! wide, or 2 in every other band of four rows), pruned as a mapped scene
//! is. For the benchmarks and for measuring the plugin on a map of
//! 1000 × 1000 cells; the same side, seed and style give the same map.

use nbv_octomap::{OcTree, Result};

/// Cell side (m).
pub const RESOLUTION_M: f64 = 0.05;

/// How the free space of [`fine_map`] is measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FreeSpace {
    /// Blocks of 4 × 4 × 4 voxels at four log-odds levels (p = 0.12, 0.20,
    /// 0.29, 0.40): many columns hold a voxel above the free threshold, so
    /// the map is mostly uncertain — work for the grid extraction, not a
    /// floor to plan on.
    Mixed,
    /// Whole columns at one level per block: free (p = 0.12), and one block
    /// in a hundred uncertain (p = 0.40), as a floor seen a few times is.
    Floor,
}

/// The fine map of `side` × `side` cells with its lower-left corner at the
/// origin; the obstacles' places follow from `seed`.
pub fn fine_map(side: usize, seed: u64, free: FreeSpace) -> Result<OcTree> {
    let side = side.max(6);
    let mut state = seed.max(1);
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let mut blocked = vec![false; side * side];
    let mut count = 0;
    while count < side * side / 50 {
        let x0 = (next() % (side as u64 - 5)) as usize;
        let y0 = (next() % (side as u64 - 5)) as usize;
        for y in y0..y0 + 5 {
            for x in x0..x0 + 5 {
                count += usize::from(!blocked[y * side + x]);
                blocked[y * side + x] = true;
            }
        }
    }
    let mut tree = OcTree::new(RESOLUTION_M)?;
    let (mut keys, mut values) = (Vec::new(), Vec::new());
    for iy in 0..side {
        // Free voxels share their log-odds within blocks: 4 voxels wide, or
        // 2 in every other band of four rows.
        let bx = if (iy / 4) % 2 == 0 { 2 } else { 4 };
        for ix in 0..side {
            for iz in 0..16 {
                let at = |i: usize| (i as f64 + 0.5) * RESOLUTION_M;
                keys.push(tree.key([at(ix), at(iy), at(iz)])?);
                let layer = if free == FreeSpace::Mixed { iz / 4 } else { 0 };
                let block = ((ix / bx) * 7919 + (iy / 4) * 104_729 + layer * 31) as u64;
                let h = block ^ 0x9e37;
                values.push(if iz >= 1 && blocked[iy * side + ix] {
                    3.5
                } else if free == FreeSpace::Floor {
                    if h % 100 == 7 {
                        -0.4
                    } else {
                        -2.0
                    }
                } else if h.is_multiple_of(4) {
                    -2.0
                } else {
                    -0.4 - (h % 3) as f32 * 0.5
                });
            }
        }
        if keys.len() > 4_000_000 {
            tree.set_keys(&keys, &values)?;
            keys.clear();
            values.clear();
        }
    }
    tree.set_keys(&keys, &values)?;
    Ok(tree)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nbv_core::OccupancyMap;
    use nbv_octomap::grid::extract;
    use nbv_octomap::GridExtraction;

    #[test]
    fn the_fine_map_is_the_same_for_a_seed_and_has_obstacles_on_about_2_percent() {
        let mut a = fine_map(100, 7, FreeSpace::Floor).unwrap();
        let mut b = fine_map(100, 7, FreeSpace::Floor).unwrap();
        assert_eq!(a.ot_bytes().unwrap(), b.ot_bytes().unwrap());
        let side = 100.0 * RESOLUTION_M;
        let grid = extract(&a, [0.0, 0.0, side, side], &GridExtraction::default()).unwrap();
        let g = grid.geometry();
        assert_eq!((g.width, g.height), (100, 100));
        let obstacles = (0..g.len())
            .filter(|&k| {
                let (ix, iy) = g.coords(k);
                grid.occupancy(ix, iy).is_some_and(|p| p > 0.8)
            })
            .count();
        // 2 % of the cells, the last block overshooting by at most 24.
        assert!((200..=224).contains(&obstacles), "{obstacles}");
        assert_ne!(
            fine_map(100, 8, FreeSpace::Floor)
                .unwrap()
                .ot_bytes()
                .unwrap(),
            a.ot_bytes().unwrap()
        );
        // A floor: free but for the obstacles and one block in a hundred.
        let free = (0..g.len())
            .filter(|&k| {
                let (ix, iy) = g.coords(k);
                grid.occupancy(ix, iy).is_some_and(|p| p < 0.15)
            })
            .count();
        assert!(
            free > g.len() * 85 / 100 && free < g.len() * 97 / 100,
            "{free}"
        );
    }
}
