//! The footprints of a path walked step by step
//! (`Footprint::for_each_along`, which visits only the cells a step to a
//! neighbouring cell brings in) must reach exactly the cells the whole
//! footprint at every pose reaches (`Footprint::for_each_at`), on random
//! grids, radii and paths: neighbour steps in all eight directions, pauses,
//! jumps, poses off cell centres, and paths along and beyond the grid's
//! edges. And the U and N cells a path's footprints cross
//! (`unsure_cells_along`, which also leaves out poses whose rows hold no
//! such cell) must be those of the whole footprint at every pose.

use nbv_core::budget::Deadline;
use nbv_core::cells::CellClass;
use nbv_core::footprint::Footprint;
use nbv_core::geometry::Pose2;
use nbv_core::hypotheses::unsure_cells_along;
use nbv_core::map::GridGeometry;
use nbv_core::snapshot::Snapshot;
use nbv_core::{DenseGrid, Thresholds};
use proptest::prelude::*;
use std::collections::BTreeSet;

/// One move of a generated path.
#[derive(Debug, Clone)]
enum Move {
    /// To a neighbouring cell's centre (dx, dy in −1..=1; (0, 0) stays).
    Step(i64, i64),
    /// To the centre of a cell anywhere near the grid.
    Jump(i64, i64),
    /// To a point off every cell centre (fractions of a cell).
    Off(f64, f64),
}

fn moves() -> impl Strategy<Value = Vec<Move>> {
    let m = prop_oneof![
        8 => (-1i64..=1, -1i64..=1).prop_map(|(x, y)| Move::Step(x, y)),
        1 => (-3i64..23, -3i64..23).prop_map(|(x, y)| Move::Jump(x, y)),
        1 => (-0.4f64..0.4, -0.4f64..0.4).prop_map(|(x, y)| Move::Off(x, y)),
    ];
    proptest::collection::vec(m, 1..80)
}

fn cells_reached(
    g: &GridGeometry,
    fp: &Footprint,
    pts: &[(f64, f64)],
    along: bool,
) -> BTreeSet<usize> {
    let mut out = BTreeSet::new();
    let mut add = |c: Option<usize>| {
        if let Some(i) = c {
            out.insert(i);
        }
    };
    if along {
        fp.for_each_along(g, pts.iter().copied(), &mut add);
    } else {
        for &(x, y) in pts {
            fp.for_each_at(g, x, y, &mut add);
        }
    }
    out
}

/// The points of a path of `moves` from cell `start` on `g`.
fn points(g: &GridGeometry, start: (i64, i64), path: &[Move]) -> Vec<(f64, f64)> {
    let res = g.resolution;
    let centre = |ix: i64, iy: i64| {
        (
            g.origin_x + (ix as f64 + 0.5) * res,
            g.origin_y + (iy as f64 + 0.5) * res,
        )
    };
    let mut at = start;
    let mut pts = vec![centre(at.0, at.1)];
    for m in path {
        match *m {
            Move::Step(dx, dy) => {
                at = (at.0 + dx, at.1 + dy);
                pts.push(centre(at.0, at.1));
            }
            Move::Jump(x, y) => {
                at = (x, y);
                pts.push(centre(x, y));
            }
            Move::Off(fx, fy) => {
                let (x, y) = centre(at.0, at.1);
                pts.push((x + fx * res, y + fy * res));
            }
        }
    }
    pts
}

fn geometry(res: f64, origin: (f64, f64), size: (usize, usize)) -> GridGeometry {
    GridGeometry {
        origin_x: origin.0,
        origin_y: origin.1,
        resolution: res,
        width: size.0,
        height: size.1,
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]
    #[test]
    fn a_path_walked_step_by_step_reaches_the_cells_of_every_whole_footprint(
        res in prop_oneof![Just(0.05f64), Just(0.1), Just(0.25), 0.03f64..0.4],
        origin in (-3.0f64..3.0, -3.0f64..3.0),
        size in (1usize..21, 1usize..21),
        radius_cells in 0.0f64..6.0,
        start in (-2i64..22, -2i64..22),
        path in moves(),
    ) {
        let g = geometry(res, origin, size);
        let fp = Footprint::new(radius_cells * res, res);
        let pts = points(&g, start, &path);
        prop_assert_eq!(
            cells_reached(&g, &fp, &pts, true),
            cells_reached(&g, &fp, &pts, false)
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]
    #[test]
    fn the_unsure_cells_along_a_path_are_those_of_every_whole_footprint(
        res in prop_oneof![Just(0.05f64), Just(0.25), 0.03f64..0.4],
        origin in (-3.0f64..3.0, -3.0f64..3.0),
        size in (1usize..31, 1usize..31),
        radius_cells in 0.0f64..5.0,
        // A few U and N cells, so that most rows hold none.
        unsure in proptest::collection::vec((0usize..31, 0usize..31, any::<bool>()), 0..6),
        start in (-2i64..32, -2i64..32),
        path in moves(),
    ) {
        let g = geometry(res, origin, size);
        let mut cells = vec![0.05f32; g.len()];
        for &(x, y, u) in &unsure {
            if x < g.width && y < g.height {
                cells[g.index(x, y)] = if u { f32::NAN } else { 0.5 };
            }
        }
        let map = DenseGrid::from_cells(g, cells).unwrap();
        let snap = Snapshot::new(
            &map,
            Thresholds::Uncertainty { p_l: 0.18, p_h: 0.75 },
            radius_cells * res,
            0,
            None,
            &Deadline::none(),
        )
        .unwrap();
        let poses: Vec<Pose2> = points(&g, start, &path)
            .into_iter()
            .map(|(x, y)| Pose2::new(x, y, 0.0))
            .collect();
        let mut expected = BTreeSet::new();
        for p in &poses {
            snap.footprint.for_each_at(&g, p.x, p.y, |c| {
                if let Some(i) = c {
                    if matches!(snap.classes.class(i), CellClass::Unknown | CellClass::Uncertain) {
                        expected.insert(i);
                    }
                }
            });
        }
        prop_assert_eq!(
            unsure_cells_along(&snap, &poses),
            expected.into_iter().collect::<Vec<_>>()
        );
    }
}
