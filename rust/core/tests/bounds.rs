//! No parameter or map can hang, abort or exhaust a planning call: the
//! inputs that once did, as regression tests, and properties over random
//! valid parameters and random small grids.

mod common;

use common::*;
use nbv_core::astar::{AStar, GoalRegion};
use nbv_core::budget::Deadline;
use nbv_core::footprint::Footprint;
use nbv_core::snapshot::Snapshot;
use nbv_core::{
    ClassGrid, DenseGrid, GlobalPlanner, Goal, GridGeometry, NbvPlanner, OccupancyMap, Params,
    PlanError, PlanRequest, Pose2, ThresholdPlanner, Thresholds, Variant,
};
use proptest::prelude::*;
use std::borrow::Cow;

fn plan_gaps(params: Params) -> (Result<nbv_core::Planned, PlanError>, String) {
    let m = ascii(GAPS);
    let mut p = NbvPlanner::new(params).unwrap();
    let out = p.plan(&m.grid, &request(&m, 0));
    let reason = p
        .last_report()
        .map(|r| r.reason.clone())
        .unwrap_or_default();
    (out, reason)
}

#[test]
fn a_footprint_too_large_for_the_map_is_a_clear_error() {
    // 10 m at 0.05 m: about 126 000 cells per footprint.
    let g = GridGeometry {
        origin_x: 0.0,
        origin_y: 0.0,
        resolution: 0.05,
        width: 400,
        height: 400,
    };
    let map = DenseGrid::filled(g, 0.05);
    let params = Params {
        footprint_radius_m: 10.0,
        time_budget_ms: 100.0,
        ..Params::default()
    };
    let req = PlanRequest {
        start: Pose2::new(2.0, 2.0, 0.0),
        goal: Goal {
            x: 18.0,
            y: 18.0,
            yaw: None,
        },
        map_stamp: 0,
        tolerance_m: 0.0,
    };
    for planner in [
        &mut NbvPlanner::new(params.clone()).unwrap() as &mut dyn GlobalPlanner,
        &mut ThresholdPlanner::new(params.clone()).unwrap(),
    ] {
        let e = planner.plan(&map, &req).unwrap_err();
        let text = e.to_string();
        assert!(matches!(e, PlanError::InvalidInput(_)), "{text}");
        assert!(
            text.contains("footprint_radius_m") && text.contains("4096"),
            "{text}"
        );
    }
}

#[test]
fn the_largest_valid_sizes_end_in_bounded_calls() {
    // Each of these once hung, aborted or ran for tens of seconds: an RRT
    // radius whose index asked for terabytes, a D_HYP mask looping over
    // (2d + 1)² cells per seed, and trees of 10^5 nodes.
    let cases = [
        Params {
            r_rrt_m: 1000.0,
            ..Params::default()
        },
        Params {
            d_hyp: 65_536,
            ..Params::default()
        },
        Params {
            goal_tolerance_m: 1000.0,
            ..Params::default()
        },
        Params {
            num_candidates: 100_000,
            relink_max_nodes: 100_000,
            rrt_tries_per_node: 1000,
            n_rel: 100_000,
            ..Params::default()
        },
        Params {
            r_rrt_m: 1000.0,
            primitives: nbv_core::params::PrimitiveParams {
                length_m: 1000.0,
                ..Default::default()
            },
            ..Params::default()
        },
    ];
    for (mut params, variant) in cases
        .into_iter()
        .flat_map(|p| [(p.clone(), Variant::Paper), (p, Variant::Opt)])
    {
        params.time_budget_ms = 100.0;
        params.variant = variant;
        let label = format!("{params:?}");
        let (out, reason) = plan_gaps(params);
        match out {
            Ok(p) => assert!(!p.plan.is_empty(), "{label}: {reason}"),
            Err(e) => assert!(
                matches!(e, PlanError::TimeBudget(_) | PlanError::Unreachable(_)),
                "{label}: {e}"
            ),
        }
    }
}

/// A random grid of F, O, N and U cells.
fn grid_strategy() -> impl Strategy<Value = DenseGrid> {
    (6usize..20, 6usize..20).prop_flat_map(|(w, h)| {
        prop::collection::vec(
            prop_oneof![
                6 => Just(0.05f32),
                2 => Just(0.97f32),
                1 => Just(0.5f32),
                1 => Just(f32::NAN),
            ],
            w * h,
        )
        .prop_map(move |cells| {
            let g = GridGeometry {
                origin_x: 0.0,
                origin_y: 0.0,
                resolution: 0.25,
                width: w,
                height: h,
            };
            DenseGrid::from_cells(g, cells).unwrap()
        })
    })
}

/// Random valid parameters around the paper's, small enough to plan fast.
fn params_strategy() -> impl Strategy<Value = Params> {
    (
        0.05f64..0.4,
        0.55f64..0.95,
        0u32..5,
        0u32..12,
        1u32..60,
        0.5f64..6.0,
        1u32..8,
        0.0f64..0.8,
        0.0f64..1.0,
        0.0f64..4.0,
        any::<bool>(),
        (0u64..1000, any::<bool>(), 0.5f64..8.0),
    )
        .prop_map(
            |(
                p_l,
                p_h,
                c_n,
                d_hyp,
                n,
                r,
                n_rel,
                radius,
                alpha,
                beta,
                driving,
                (seed, opt, resolve),
            )| Params {
                p_l,
                p_h,
                c_n,
                d_hyp,
                num_candidates: n,
                r_rrt_m: r,
                n_rel: n_rel.min(n),
                relink_tolerance_m: 0.3f64.min(r),
                footprint_radius_m: radius,
                alpha,
                beta,
                nbv_reached_driving: driving,
                seed,
                variant: if opt { Variant::Opt } else { Variant::Paper },
                opt_resolve_range_m: resolve,
                primitives: nbv_core::params::PrimitiveParams {
                    length_m: 0.5f64.min(r),
                    ..Default::default()
                },
                time_budget_ms: 2000.0,
                ..Params::default()
            },
        )
}

fn uncertainty(params: &Params) -> Thresholds {
    Thresholds::Uncertainty {
        p_l: params.p_l,
        p_h: params.p_h,
    }
}

/// Whether A\*'s usual validity (no O cell, at most C_N N cells per
/// footprint) leaves a way from `start` to the goal region. Where it does,
/// every stage plans under it; where it does not, uncertain cells are
/// tolerated everywhere and only O cells close a way (docs/DESIGN.md §36).
fn usual_rule_leaves_a_way(
    map: &DenseGrid,
    params: &Params,
    start: &Pose2,
    goal: &GoalRegion,
) -> bool {
    let snap = Snapshot::new(
        map,
        uncertainty(params),
        params.footprint_radius_m,
        params.c_n,
        Some((start.x, start.y)),
        &Deadline::none(),
    )
    .unwrap();
    let g = *snap.geometry();
    let Some((ix, iy)) = g.cell_of(start.x, start.y) else {
        return false;
    };
    matches!(
        snap.search(&mut AStar::new(), g.index(ix, iy), goal),
        Ok((_, Cow::Borrowed(_)))
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn every_call_on_random_maps_and_parameters_ends_and_plans_by_the_rules(
        map in grid_strategy(),
        params in params_strategy(),
        sx in 0.0f64..1.0, sy in 0.0f64..1.0, gx in 0.0f64..1.0, gy in 0.0f64..1.0,
        threshold in any::<bool>(),
    ) {
        prop_assume!(params.validate().is_ok());
        let g = map.geometry();
        let [x0, y0, x1, y1] = g.bounds();
        let at = |u: f64, v: f64| (x0 + u * (x1 - x0), y0 + v * (y1 - y0));
        let (sx, sy) = at(sx, sy);
        let (gx, gy) = at(gx, gy);
        let mut planner: Box<dyn GlobalPlanner> = if threshold {
            Box::new(ThresholdPlanner::new(params.clone()).unwrap())
        } else {
            Box::new(NbvPlanner::new(params.clone()).unwrap())
        };
        let mut req = PlanRequest {
            start: Pose2::new(sx, sy, 0.3),
            goal: Goal { x: gx, y: gy, yaw: None },
            map_stamp: 0,
            tolerance_m: 0.0,
        };
        // A few calls, the robot jumping along the plan, so that the NBV
        // planner passes through its stages.
        let region = GoalRegion { x: gx, y: gy, radius_m: params.goal_tolerance_m };
        // The map's classes and the footprint, once per case.
        let classes = ClassGrid::classify(&map, uncertainty(&params)).unwrap();
        let footprint = Footprint::new(params.footprint_radius_m, g.resolution);
        for call in 0..4 {
            // Later calls may follow a way found in an earlier one (Stage 2
            // drives the hypothesis it chose), which may have needed the
            // tolerance; the first call's plan is made from its own start.
            let strict = call == 0 && usual_rule_leaves_a_way(&map, &params, &req.start, &region);
            match planner.plan(&map, &req) {
                Ok(p) => {
                    prop_assert!(!p.plan.is_empty());
                    let keep_clear = 2.0 * params.footprint_radius_m + g.resolution;
                    // Poses near the start may escape a footprint that
                    // touches an obstacle, the last pose is the goal
                    // itself, and the goal region tolerates N cells.
                    for q in &p.plan[..p.plan.len() - 1] {
                        if q.distance(&req.start) <= keep_clear
                            || q.distance_to(gx, gy) <= params.goal_tolerance_m + keep_clear
                            || threshold
                        {
                            continue;
                        }
                        let counts = footprint.counts_at(&classes, q.x, q.y);
                        prop_assert_eq!(counts.obstacle, 0, "call {}: pose {:?}", call, q);
                        if strict {
                            prop_assert!(counts.passable(params.c_n), "call {call}: pose {q:?}");
                        }
                    }
                    if let Some(next) = p.plan.get(p.plan.len() / 2) {
                        req.start = *next;
                    }
                    req.map_stamp += 1;
                }
                Err(e) => {
                    prop_assert!(
                        !matches!(e, PlanError::InvalidMap(_)),
                        "a valid map refused: {}", e
                    );
                    break;
                }
            }
        }
    }
}
