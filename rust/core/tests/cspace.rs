//! The configuration space A\* plans in — which poses are clear of O cells
//! and which are valid (no O, at most C_N N cells in c(p)) — computed with
//! bit-parallel dilations must equal the full-grid footprint counts it
//! replaced, on random grids, footprints and C_N. The reference below is
//! that computation: row prefix sums and a summed-area table giving every
//! cell's capped count.

use nbv_core::astar::Passable;
use nbv_core::bitgrid::BitGrid;
use nbv_core::budget::Deadline;
use nbv_core::cells::CellClass;
use nbv_core::footprint::Footprint;
use nbv_core::map::GridGeometry;
use nbv_core::snapshot::Snapshot;
use nbv_core::{ClassGrid, DenseGrid, OccupancyMap, Thresholds};
use proptest::prelude::*;

/// For every cell, how many marked cells the footprint of a pose at its
/// centre holds, capped at `cap + 1`: the full-grid computation.
fn reference_counts(
    g: &GridGeometry,
    footprint: &Footprint,
    marked: impl Fn(usize) -> bool,
    cap: u32,
) -> Vec<u32> {
    let (w, h) = (g.width, g.height);
    let stride = w + 1;
    let mut row = vec![0u32; h * stride];
    let mut sat = vec![0u32; (h + 1) * stride];
    for y in 0..h {
        let mut acc = 0u32;
        for x in 0..w {
            if marked(y * w + x) {
                acc += 1;
            }
            row[y * stride + x + 1] = acc;
            sat[(y + 1) * stride + x + 1] = sat[y * stride + x + 1] + acc;
        }
    }
    let reach = footprint.reach() as i64;
    let clamp_x = |x: i64| x.clamp(0, w as i64) as usize;
    let clamp_y = |y: i64| y.clamp(0, h as i64) as usize;
    let mut out = vec![0u32; w * h];
    for y in 0..h {
        let (y0, y1) = (clamp_y(y as i64 - reach), clamp_y(y as i64 + reach + 1));
        for x in 0..w {
            let (x0, x1) = (clamp_x(x as i64 - reach), clamp_x(x as i64 + reach + 1));
            let boxed = sat[y1 * stride + x1] + sat[y0 * stride + x0]
                - sat[y0 * stride + x1]
                - sat[y1 * stride + x0];
            if boxed == 0 {
                continue;
            }
            let mut n = 0u32;
            for &(dy, lo, hi) in footprint.row_spans() {
                let yy = y as i64 + i64::from(dy);
                if yy < 0 || yy >= h as i64 {
                    continue;
                }
                let base = yy as usize * stride;
                let a = clamp_x(x as i64 + i64::from(lo));
                let b = clamp_x(x as i64 + i64::from(hi) + 1);
                n += row[base + b] - row[base + a];
                if n > cap {
                    n = cap + 1;
                    break;
                }
            }
            out[y * w + x] = n;
        }
    }
    out
}

/// A random grid of F, O, N and U cells, some wider than a 64-bit word.
fn grid_strategy() -> impl Strategy<Value = (DenseGrid, f64)> {
    (1usize..140, 1usize..70, prop::bool::ANY).prop_flat_map(|(w, h, fine)| {
        prop::collection::vec(
            prop_oneof![
                12 => Just(0.05f32),
                2 => Just(0.97f32),
                2 => Just(0.5f32),
                1 => Just(f32::NAN),
            ],
            w * h,
        )
        .prop_map(move |cells| {
            let resolution = if fine { 0.05 } else { 0.25 };
            let g = GridGeometry {
                origin_x: -1.0,
                origin_y: 2.0,
                resolution,
                width: w,
                height: h,
            };
            (DenseGrid::from_cells(g, cells).unwrap(), resolution)
        })
    })
}

fn bits_to_vec(b: &BitGrid) -> Vec<bool> {
    (0..b.height())
        .flat_map(|y| (0..b.width()).map(move |x| b.get(x, y)))
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn dilated_validity_equals_the_full_grid_counts(
        (map, resolution) in grid_strategy(),
        radius_cells in 0.0f64..6.0,
        c_n in 0u32..6,
    ) {
        let radius = radius_cells * resolution;
        let thresholds = Thresholds::Uncertainty { p_l: 0.18, p_h: 0.75 };
        let snap = Snapshot::new(&map, thresholds, radius, c_n, None, &Deadline::none()).unwrap();
        let classes = ClassGrid::classify(&map, thresholds).unwrap();
        let g = classes.geometry();
        let f = Footprint::new(radius, resolution);
        let count = |class: CellClass, cap: u32| {
            reference_counts(g, &f, |i| classes.class(i) == class, cap)
        };
        let obstacle = count(CellClass::Obstacle, 0);
        let uncertain = count(CellClass::Uncertain, c_n);
        let clear: Vec<bool> = obstacle.iter().map(|&n| n == 0).collect();
        let valid: Vec<bool> = (0..g.len()).map(|i| clear[i] && uncertain[i] <= c_n).collect();
        prop_assert_eq!(bits_to_vec(&snap.clear), clear);
        prop_assert_eq!(&bits_to_vec(snap.passable.rows()), &valid);
        // The transposed copy the search scans columns on agrees.
        prop_assert_eq!(&snap.passable, &Passable::from_fn(g, |i| valid[i]));
    }

    #[test]
    fn dilating_a_mask_marks_every_pose_whose_footprint_holds_a_masked_cell(
        (map, resolution) in grid_strategy(),
        radius_cells in 0.0f64..6.0,
    ) {
        let g = &map.geometry();
        let f = Footprint::new(radius_cells * resolution, resolution);
        let marked = |i: usize| map.occupancy_raw(i).is_nan();
        let mask = BitGrid::from_fn(g.width, g.height, marked);
        let dilated = mask.dilate(&f, &Deadline::none()).unwrap();
        let reference: Vec<bool> =
            reference_counts(g, &f, marked, 0).iter().map(|&n| n > 0).collect();
        prop_assert_eq!(bits_to_vec(&dilated), reference);
    }
}
