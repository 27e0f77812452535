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
    let settings = HypothesisSettings::from_params(&params);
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
    let second = set
        .others
        .first()
        .cloned()
        .expect("a way round the mask exists");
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
    // A solid line puts 3 in every footprint that crosses it: more than
    // C_N = 2. With no other way it is still no proof of a wall (seen only
    // from afar, docs/DESIGN.md §36): the plan crosses it as an uncertain
    // way, which C_N = 3 takes as a valid one.
    let solid = ascii(&art.replace("#o.o.o.o#", "#ooooooo#"));
    let params = Params::default();
    use nbv_core::GlobalPlanner;
    let mut p = nbv_core::NbvPlanner::new(params.clone()).unwrap();
    assert!(p.plan(&sparse.grid, &request(&sparse, 0)).is_ok());
    let uncertain_of =
        |p: &nbv_core::NbvPlanner| p.last_report().unwrap().hypotheses[0].uncertain_cells;
    let sparse_n = uncertain_of(&p);
    let mut p = nbv_core::NbvPlanner::new(params.clone()).unwrap();
    assert!(p.plan(&solid.grid, &request(&solid, 0)).is_ok());
    assert!(
        uncertain_of(&p) > sparse_n,
        "the crossing counts the line's N cells"
    );
    let mut p = nbv_core::NbvPlanner::new(Params {
        c_n: 3,
        ..params.clone()
    })
    .unwrap();
    assert!(p.plan(&solid.grid, &request(&solid, 0)).is_ok());
    // A line of obstacle cells is a wall.
    let wall = ascii(&art.replace("#o.o.o.o#", "#########"));
    let mut p = nbv_core::NbvPlanner::new(params.clone()).unwrap();
    assert!(p
        .plan(&wall.grid, &request(&wall, 0))
        .unwrap_err()
        .is_unreachable());
    // The baseline treats 0.7 ≥ 0.3 as an obstacle whatever C_N.
    let mut b = nbv_core::ThresholdPlanner::new(params).unwrap();
    assert!(b
        .plan(&sparse.grid, &request(&sparse, 0))
        .unwrap_err()
        .is_unreachable());
}

/// A wall between S and G with three gaps of unknown cells, left, middle
/// and right, each more than D_HYP from the next.
const THREE_WAYS: &str = "
    #########################################
    #.......................................#
    #.......................................#
    #.......................................#
    #...................G...................#
    #.......................................#
    #.......................................#
    #.......................................#
    #.......................................#
    #.......................................#
    #####?????#########?????#########?????###
    #####?????#########?????#########?????###
    #.......................................#
    #.......................................#
    #.......................................#
    #.......................................#
    #.......................................#
    #...................S...................#
    #.......................................#
    #.......................................#
    #.......................................#
    #########################################
";

/// Which gap (0 left, 1 middle, 2 right) a hypothesis crosses the wall by.
fn gap_of(m: &nbv_core::map::AsciiMap, h: &nbv_core::hypotheses::Hypothesis) -> usize {
    let wall_y = m.marks[&'S'].1 + 1.6;
    let p = h
        .poses
        .iter()
        .min_by(|a, b| (a.y - wall_y).abs().total_cmp(&(b.y - wall_y).abs()))
        .unwrap();
    let third = m.marks[&'S'].0 * 2.0 / 3.0;
    ((p.x / third) as usize).min(2)
}

#[test]
fn a_third_hypothesis_goes_round_the_masks_of_the_first_two() {
    let m = ascii(THREE_WAYS);
    let req = request(&m, 0);
    let with = |k: u32| {
        let params = Params {
            num_hypotheses: k,
            ..Params::default()
        };
        let snap = snapshot(&m, &params, &req);
        generate(
            &snap,
            &mut AStar::new(),
            req.start,
            &goal_region(&req, &params),
            HypothesisSettings::from_params(&params),
            &nbv_core::budget::Deadline::none(),
        )
        .unwrap()
    };
    let two = with(2);
    assert_eq!(two.others.len(), 1);
    // Straight through the middle first, then one side.
    assert_eq!(gap_of(&m, &two.first), 1);
    let side = gap_of(&m, &two.others[0]);
    assert_ne!(side, 1);
    let three = with(3);
    assert_eq!(three.others.len(), 2);
    // The first two as with K = 2 (the default plans exactly as before),
    // the third through the gap neither of them takes.
    assert_eq!(three.first, two.first);
    assert_eq!(three.others[0], two.others[0]);
    let gaps: Vec<usize> = three.ranked().iter().map(|h| gap_of(&m, h)).collect();
    let mut sorted = gaps.clone();
    sorted.sort_unstable();
    assert_eq!(sorted, vec![0, 1, 2], "{gaps:?}");
    // There is no fourth way: K = 4 finds the same three.
    assert_eq!(with(4).others.len(), 2);
    // Out of range.
    for k in [0, 1, 7] {
        assert!(Params {
            num_hypotheses: k,
            ..Params::default()
        }
        .validate()
        .is_err());
    }
}

#[test]
fn with_three_hypotheses_a_look_relinks_to_all_three() {
    use nbv_core::GlobalPlanner;
    let m = ascii(THREE_WAYS);
    let req = request(&m, 0);
    let mut p = nbv_core::NbvPlanner::new(Params {
        num_hypotheses: 3,
        ..Params::default()
    })
    .unwrap();
    let plan = p.plan(&m.grid, &req).expect("a plan");
    let report = p.last_report().unwrap();
    assert_eq!(report.hypotheses.len(), 3, "{}", report.reason);
    let nbv = report.nbv.as_ref().expect("an NBV pose");
    assert!(
        report.reason.contains("three hypotheses"),
        "{}",
        report.reason
    );
    // The plan runs through the NBV pose to the goal.
    assert!(plan
        .plan
        .iter()
        .any(|q| (q.x - nbv.pose.x).hypot(q.y - nbv.pose.y) < 0.3));
}
