//! A planner carries its allocations from one map to the next (the class
//! grid, the bit grids of the footprint's dilation, A\*'s arrays) and its
//! configuration space, redoing only the rows a change reaches: over a
//! sequence of map updates it must still give, on every map, exactly the
//! configuration space and the plan a fresh planner gives on that map.

use nbv_core::budget::Deadline;
use nbv_core::rrt::rng_for;
use nbv_core::snapshot::{Buffers, Snapshot};
use nbv_core::{
    DenseGrid, GlobalPlanner, Goal, GridGeometry, Params, PlanRequest, Pose2, ThresholdPlanner,
    Thresholds,
};
use rand::RngExt;

const SIDE: usize = 160;

fn geometry() -> GridGeometry {
    GridGeometry {
        origin_x: 0.0,
        origin_y: 0.0,
        resolution: 0.05,
        width: SIDE,
        height: SIDE,
    }
}

/// Random 3 × 3 blocks on about `share` of the cells, some of them
/// uncertain and a few unknown patches, the corners kept free.
fn random_map(rng: &mut impl rand::Rng, share: f64) -> Vec<f32> {
    let mut cells = vec![0.05f32; SIDE * SIDE];
    let blocks = (share * (SIDE * SIDE) as f64 / 9.0) as usize;
    for _ in 0..blocks {
        let (x0, y0) = (rng.random_range(0..SIDE - 3), rng.random_range(0..SIDE - 3));
        let p = if rng.random_range(0.0..1.0) < 0.2 {
            0.3
        } else {
            0.97
        };
        for y in y0..y0 + 3 {
            for x in x0..x0 + 3 {
                cells[y * SIDE + x] = p;
            }
        }
    }
    keep_corners(&mut cells);
    cells
}

fn keep_corners(cells: &mut [f32]) {
    for (cx, cy) in [(8, 8), (SIDE - 9, SIDE - 9)] {
        for y in cy - 8..=cy + 8 {
            for x in cx - 8..=cx + 8 {
                cells[y * SIDE + x] = 0.05;
            }
        }
    }
}

/// A mapper's update: a random window of at most 30 × 30 cells seen
/// again, each of its cells free, occupied, uncertain or unknown.
fn update(rng: &mut impl rand::Rng, cells: &mut [f32]) {
    let (w, h) = (rng.random_range(1..30), rng.random_range(1..30));
    let (x0, y0) = (rng.random_range(0..SIDE - w), rng.random_range(0..SIDE - h));
    for y in y0..y0 + h {
        for x in x0..x0 + w {
            cells[y * SIDE + x] = match rng.random_range(0..40) {
                0 => 0.97,
                1 => 0.4,
                2 => f32::NAN,
                _ => 0.05,
            };
        }
    }
    keep_corners(cells);
}

/// From `start` (heading 0.3) to `goal`.
fn request(start: (f64, f64), goal: (f64, f64), stamp: u64) -> PlanRequest {
    PlanRequest {
        start: Pose2::new(start.0, start.1, 0.3),
        goal: Goal {
            x: goal.0,
            y: goal.1,
            yaw: None,
        },
        map_stamp: stamp,
        tolerance_m: 0.0,
    }
}

/// Asserts that `carried` plans on `map` exactly as a fresh planner does
/// (the same plan, or the same error); whether there was a plan.
fn plans_as_a_fresh_planner(
    carried: &mut ThresholdPlanner,
    map: &DenseGrid,
    req: &PlanRequest,
    at: &str,
) -> bool {
    let ours = carried.plan(map, req);
    let fresh = ThresholdPlanner::new(Params::default())
        .unwrap()
        .plan(map, req);
    match (&ours, &fresh) {
        (Ok(a), Ok(b)) => {
            assert_eq!(a.plan, b.plan, "{at}");
            true
        }
        (Err(a), Err(b)) => {
            assert_eq!(a.to_string(), b.to_string(), "{at}");
            false
        }
        _ => panic!("{at}: {ours:?} against a fresh {fresh:?}"),
    }
}

#[test]
fn over_random_map_updates_a_planner_plans_as_a_fresh_one_would() {
    let g = geometry();
    let (sx, sy) = g.center(8, 8);
    let (gx, gy) = g.center(SIDE - 9, SIDE - 9);
    let mut compared = 0;
    let mut with_plan = 0;
    for seed in 0..12u64 {
        let mut rng = rng_for(seed, 0x3A9);
        let mut cells = random_map(&mut rng, [0.004, 0.008, 0.016][seed as usize % 3]);
        let mut carried = ThresholdPlanner::new(Params::default()).unwrap();
        for step in 0..10u64 {
            let map = DenseGrid::from_cells(g, cells.clone()).unwrap();
            // The robot moves on between maps, as in move_base.
            let req = request((sx + 0.01 * step as f64, sy), (gx, gy), step);
            if plans_as_a_fresh_planner(
                &mut carried,
                &map,
                &req,
                &format!("seed {seed}, map {step}"),
            ) {
                with_plan += 1;
            }
            compared += 1;
            update(&mut rng, &mut cells);
        }
    }
    assert_eq!(compared, 120);
    // The maps must leave most calls a way, or the test compares errors.
    assert!(with_plan >= 60, "{with_plan} of {compared} calls planned");
    println!("{with_plan} of {compared} calls planned, the same plan each time");
}

/// The same question again, or one with a single part changed: the usual
/// rule's search is answered from the last call's when the passable grid,
/// the start cell and the goal are the same, so a planner must still plan
/// as a fresh one when only the robot moves (within its cell, or to the
/// next), only the goal moves, only probabilities change within their
/// class, or the map changes.
#[test]
fn asked_again_a_planner_plans_as_a_fresh_one_would() {
    let g = geometry();
    let mut compared = 0;
    let mut repeated = 0;
    for seed in 0..10u64 {
        let mut rng = rng_for(seed, 0x7E1);
        let mut cells = random_map(&mut rng, [0.004, 0.012][seed as usize % 2]);
        let mut carried = ThresholdPlanner::new(Params::default()).unwrap();
        let (mut sx, mut sy) = g.center(8, 8);
        let (mut gx, gy) = g.center(SIDE - 9, SIDE - 9);
        for step in 0..16u64 {
            match rng.random_range(0..6) {
                0 => sx += 0.01,
                1 => sy += 0.05,
                2 => gx -= 0.05,
                3 => {
                    // Every probability nudged within its class.
                    for p in cells.iter_mut() {
                        *p = if *p < 0.3 { 0.25 - *p / 2.0 } else { *p };
                    }
                }
                4 => update(&mut rng, &mut cells),
                _ => repeated += 1,
            }
            let map = DenseGrid::from_cells(g, cells.clone()).unwrap();
            let req = request((sx, sy), (gx, gy), step);
            plans_as_a_fresh_planner(
                &mut carried,
                &map,
                &req,
                &format!("seed {seed}, step {step}"),
            );
            compared += 1;
        }
    }
    assert_eq!(compared, 160);
    assert!(repeated > 15, "{repeated} questions asked again");
}

/// The configuration space itself, bit for bit: with two thresholds (so
/// that N cells and C_N count), the robot somewhere new on every map (its
/// own disc changes the masks too), and now and then a second footprint
/// or C_N on the same buffers, which must not reuse the other's space.
#[test]
fn over_random_map_updates_the_carried_configuration_space_is_a_fresh_one() {
    let g = geometry();
    let thresholds = Thresholds::Uncertainty {
        p_l: 0.18,
        p_h: 0.75,
    };
    let mut compared = 0;
    for seed in 0..8u64 {
        let mut rng = rng_for(seed, 0x5C1);
        let mut cells = random_map(&mut rng, [0.01, 0.03][seed as usize % 2]);
        let mut buffers = Buffers::default();
        for step in 0..12u64 {
            let map = DenseGrid::from_cells(g, cells.clone()).unwrap();
            let robot = g.center(rng.random_range(5..SIDE - 5), rng.random_range(5..SIDE - 5));
            let (radius, c_n) = if step % 5 == 4 { (0.2, 0) } else { (0.34, 2) };
            let deadline = Deadline::none();
            let ours = Snapshot::with_buffers(
                &map,
                thresholds,
                radius,
                c_n,
                Some(robot),
                &deadline,
                &mut buffers,
            )
            .unwrap();
            let fresh =
                Snapshot::new(&map, thresholds, radius, c_n, Some(robot), &deadline).unwrap();
            assert_eq!(
                ours.classes.classes(),
                fresh.classes.classes(),
                "seed {seed}, map {step}"
            );
            assert!(
                ours.clear == fresh.clear,
                "seed {seed}, map {step}: clear poses differ"
            );
            assert!(
                ours.passable == fresh.passable,
                "seed {seed}, map {step}: A* validity differs"
            );
            buffers.recycle(ours);
            // A small update (one window), or now and then several.
            for _ in 0..[1, 1, 3][step as usize % 3] {
                update(&mut rng, &mut cells);
            }
            compared += 1;
        }
    }
    assert_eq!(compared, 96);
}
