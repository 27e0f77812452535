//! Hypothesis generation and the D_HYP mask (Sec. IV-A) on hand-drawn maps.

mod common;

use common::*;
use nbv_core::astar::AStar;
use nbv_core::hypotheses::{generate, HypothesisSettings};
use nbv_core::Params;

#[test]
fn the_mask_spares_cells_near_start_and_goal() {
    // Unknown space right from the start to the goal: every cell of path 1
    // is U, so without protection the mask would wall in start and goal.
    let m = ascii(
        "
        ..........................
        ..........................
        ..........................
        ..........................
        ..........................
        ..........................
        ..........................
        ..........................
        ..????????????????????????
        ..S?????????????????????G?
        ..????????????????????????
        ..........................
        ..........................
        ..........................
        ..........................
        ..........................
        ..........................
        ..........................
        ..........................
        ",
    );
    let params = Params::default();
    let req = request(&m, 0);
    let snap = snapshot(&m, &params, &req);
    let goal = goal_region(&req, &params);
    let settings = HypothesisSettings {
        d_hyp: params.d_hyp,
        protect_radius_m: params.mask_protect_radius_m,
    };
    let set = generate(
        &snap,
        &mut AStar::new(),
        req.start,
        &goal,
        settings,
        &nbv_core::budget::Deadline::none(),
    )
    .unwrap();
    assert!(set.first.unknown_cells > 10);
    let g = snap.geometry();
    let dist = |i: usize, (x, y): (f64, f64)| {
        let (cx, cy) = g.center_of_index(i);
        (cx - x).hypot(cy - y)
    };
    let (s, gl) = ((req.start.x, req.start.y), (req.goal.x, req.goal.y));
    assert!(!set.mask.is_empty());
    for &c in &set.mask {
        assert!(
            dist(c, s) > params.mask_protect_radius_m && dist(c, gl) > params.mask_protect_radius_m
        );
    }
    // The mask reaches D_HYP = 4 cells (1 m) off path 1 and no further.
    let max_off = set
        .mask
        .iter()
        .map(|&c| (g.center_of_index(c).1 - req.start.y).abs())
        .fold(0.0, f64::max);
    assert!(max_off > 0.9 && max_off < 1.6, "{max_off}");
    // Hypothesis 2 leaves the protected start and reaches the protected goal.
    let second = set.second.expect("a way round the mask exists");
    assert!(
        second.poses.iter().any(|p| (p.y - req.start.y).abs() > 1.0),
        "it detours round the masked band"
    );
    assert!(second.length_m > set.first.length_m);
}

#[test]
fn uncertain_cells_are_tolerated_up_to_c_n() {
    // Sec. IV-A: a pose is not colliding if its footprint holds at most C_N
    // N cells. A sparse line of uncertain cells (far-clamped obstacles)
    // puts at most 2 of them in the 3 × 3 footprint: passable with C_N = 2.
    let art = "
        #.......#
        #.......#
        #...G...#
        #.......#
        #o.o.o.o#
        #.......#
        #...S...#
        #.......#
        ";
    let sparse = ascii(art);
    // A solid line puts 3 in every footprint that crosses it: a wall for C_N = 2.
    let solid = ascii(&art.replace("#o.o.o.o#", "#ooooooo#"));
    let params = Params::default();
    use nbv_core::GlobalPlanner;
    let mut p = nbv_core::NbvPlanner::new(params.clone()).unwrap();
    assert!(p.plan(&sparse.grid, &request(&sparse, 0)).is_ok());
    let mut p = nbv_core::NbvPlanner::new(params.clone()).unwrap();
    assert!(p
        .plan(&solid.grid, &request(&solid, 0))
        .unwrap_err()
        .is_unreachable());
    let mut p = nbv_core::NbvPlanner::new(Params {
        c_n: 3,
        ..params.clone()
    })
    .unwrap();
    assert!(p.plan(&solid.grid, &request(&solid, 0)).is_ok());
    // The baseline treats 0.7 ≥ 0.3 as an obstacle whatever C_N.
    let mut b = nbv_core::ThresholdPlanner::new(params).unwrap();
    assert!(b
        .plan(&sparse.grid, &request(&sparse, 0))
        .unwrap_err()
        .is_unreachable());
}
