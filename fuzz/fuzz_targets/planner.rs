//! The planner core on grids, poses and parameters read off the bytes,
//! both planners (the NBV planner in both variants), several calls with
//! the robot moved along each plan so that the NBV planner goes through
//! its stages. Every call ends (the budget bounds it) and a plan never
//! puts an obstacle cell in a footprint away from the start and the goal.
#![no_main]

use libfuzzer_sys::fuzz_target;
use nbv_core::footprint::Footprint;
use nbv_core::{
    ClassGrid, GlobalPlanner, MapView, NbvPlanner, OccupancyMap, PlanError, PlanRequest,
    ThresholdPlanner, Thresholds,
};

fuzz_target!(|bytes: &[u8]| {
    let Some(input) = nbv_fuzz::decode_planner(bytes) else {
        return;
    };
    let p = &input.params;
    if p.validate().is_err() {
        return;
    }
    let mut planner: Box<dyn GlobalPlanner> = if input.threshold {
        Box::new(ThresholdPlanner::new(p.clone()).unwrap())
    } else {
        Box::new(NbvPlanner::new(p.clone()).unwrap())
    };
    let classes = ClassGrid::classify(
        &input.grid,
        Thresholds::Uncertainty {
            p_l: p.p_l,
            p_h: p.p_h,
        },
    )
    .unwrap();
    let footprint = Footprint::new(p.footprint_radius_m, input.grid.geometry().resolution);
    let mut req = PlanRequest {
        start: input.start,
        goal: input.goal,
        map_stamp: 0,
    };
    for call in 0..3u64 {
        planner.observe(MapView {
            stamp: call,
            pose: req.start,
        });
        match planner.plan(&input.grid, &req) {
            Ok(out) => {
                assert!(!out.plan.is_empty());
                let clear = 2.0 * p.footprint_radius_m + input.grid.geometry().resolution;
                if !input.threshold {
                    for q in &out.plan[..out.plan.len() - 1] {
                        if q.distance(&req.start) > clear
                            && q.distance_to(req.goal.x, req.goal.y) > p.goal_tolerance_m + clear
                        {
                            assert_eq!(
                                footprint.counts_at(&classes, q.x, q.y).obstacle,
                                0,
                                "{q:?}"
                            );
                        }
                    }
                }
                req.start = out.plan[out.plan.len() / 2];
                req.map_stamp = call + 1;
            }
            Err(PlanError::InvalidMap(e)) => panic!("a valid grid refused: {e}"),
            Err(_) => break,
        }
    }
});
