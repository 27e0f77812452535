//! The stage machine of Sec. IV on hand-drawn maps. Expected behaviour is
//! taken from the paper's text.

mod common;

use common::*;
use nbv_core::cells::CellClass;
use nbv_core::footprint::Footprint;
use nbv_core::{
    CancelToken, ClassGrid, GlobalPlanner, Goal, MapView, NbvPlanner, OccupancyMap, Outcome,
    Params, PlanError, PlanRequest, Pose2, Stage, Thresholds, Trigger,
};

fn planner() -> NbvPlanner {
    NbvPlanner::new(Params::default()).unwrap()
}

/// No pose of the plan has an obstacle of `map` in its footprint.
fn collision_free(map: &dyn OccupancyMap, plan: &[Pose2]) -> bool {
    let classes = ClassGrid::classify(
        map,
        Thresholds::Uncertainty {
            p_l: 0.18,
            p_h: 0.75,
        },
    )
    .unwrap();
    let f = Footprint::new(Params::default().footprint_radius_m, RES);
    plan.iter()
        .all(|p| f.counts_at(&classes, p.x, p.y).obstacle == 0)
}

#[test]
fn known_free_map_gives_one_hypothesis_and_goes_to_stage_3() {
    // Sec. IV-A: "If the first hypothesis is not traversing any cells in U
    // or N, there is no need to compute a second one and the planner
    // directly proceeds to Stage 3."
    let m = gaps_revealed('.');
    let mut p = planner();
    let out = p.plan(&m.grid, &request(&m, 0)).unwrap();
    assert_eq!(out.stage, Stage::Replanning);
    let r = p.last_report().unwrap();
    assert_eq!(r.hypotheses.len(), 1);
    assert_eq!(
        r.hypotheses[0].unknown_cells + r.hypotheses[0].uncertain_cells,
        0
    );
    assert!(r.nbv.is_none() && r.candidates.is_empty());
    // The straight way through the (now free) near gap: 25 cells = 6.25 m.
    assert!(
        (r.hypotheses[0].length_m - 6.25).abs() < 0.3,
        "{}",
        r.hypotheses[0].length_m
    );
    assert!(collision_free(&m.grid, &out.plan));
}

#[test]
fn unknown_gap_gives_two_hypotheses_and_an_nbv_looking_at_it() {
    let m = ascii(GAPS);
    let mut p = planner();
    let out = p.plan(&m.grid, &request(&m, 0)).unwrap();
    assert_eq!(out.stage, Stage::NavigateToNbv);
    let r = p.last_report().unwrap();
    assert_eq!(r.hypotheses.len(), 2);
    let (short, long) = (&r.hypotheses[0], &r.hypotheses[1]);
    // Hypothesis 1 goes through the unknown gap, hypothesis 2 round the detour.
    assert!(short.unknown_cells > 0);
    assert!(
        short.length_m < 7.5 && long.length_m > 10.0,
        "{} {}",
        short.length_m,
        long.length_m
    );
    assert!(
        long.poses.iter().any(|q| q.x > 6.0),
        "hypothesis 2 takes the far gap"
    );
    assert_eq!(
        r.candidates.len(),
        Params::default().num_candidates as usize
    );
    assert!(
        r.candidates.windows(2).all(|w| w[0].j >= w[1].j),
        "sorted by decreasing J"
    );
    assert!(r
        .candidates
        .iter()
        .all(|c| (0.0..=1.0 + 1e-9).contains(&c.j)));

    // The NBV pose sees unknown cells of the shorter hypothesis: the gap.
    let nbv = r.nbv.as_ref().unwrap();
    let cam = nbv_core::visibility::Camera::at(&nbv.pose, &Params::default().camera);
    let g = m.grid.geometry();
    let sees_gap = (0..g.len()).any(|i| {
        let (ix, iy) = g.coords(i);
        let (x, y) = g.center(ix, iy);
        m.grid.occupancy(ix, iy).is_none() && (2.0..4.0).contains(&x) && cam.sees_ground(x, y)
    });
    assert!(sees_gap, "NBV {:?} does not look at the gap", nbv.pose);
    // The plan is the common segment, through the NBV pose (orientation
    // included), then on to the goal: a local planner that ends the goal at
    // the plan's last pose cannot end it at the NBV pose.
    assert_eq!(out.plan[..nbv.segment.len()], nbv.segment[..]);
    assert_eq!(*nbv.segment.last().unwrap(), nbv.pose);
    let (gx, gy) = m.marks[&'G'];
    assert!(out.plan.len() > nbv.segment.len());
    assert!(
        out.plan.last().unwrap().distance_to(gx, gy) < 1e-9,
        "the plan ends on the goal: {:?}",
        out.plan.last()
    );
    assert!(collision_free(&m.grid, &out.plan));
}

#[test]
fn a_pose_facing_the_unknown_scores_higher_than_one_facing_away() {
    use nbv_core::astar::AStar;
    use nbv_core::hypotheses::{generate, HypothesisSettings};
    use nbv_core::objective::{evaluate, target_cells};
    let m = ascii(GAPS);
    let params = Params::default();
    let req = request(&m, 0);
    let snap = snapshot(&m, &params, &req);
    let goal = goal_region(&req, &params);
    let set = generate(
        &snap,
        &mut AStar::new(),
        req.start,
        &goal,
        HypothesisSettings {
            d_hyp: 4,
            protect_radius_m: 0.84,
            count: 2,
        },
        &nbv_core::budget::Deadline::none(),
    )
    .unwrap();
    let ranked = set.ranked();
    let targets = target_cells(&snap, &ranked, &req.start, params.beta);
    assert!(targets
        .iter()
        .any(|t| t.rank == 1 && snap.classes.class(t.index) == CellClass::Unknown));
    let at = |yaw: f64| Pose2::new(req.start.x, req.start.y + 0.75, yaw);
    let scores = evaluate(
        &snap,
        &targets,
        &[
            at(std::f64::consts::FRAC_PI_2),
            at(-std::f64::consts::FRAC_PI_2),
        ],
        &params.camera,
        params.alpha,
        params.gamma,
        &nbv_core::budget::Until::never(),
    );
    let scores: Vec<_> = scores.into_iter().map(Option::unwrap).collect();
    assert!(scores[0].j > scores[1].j, "{:?}", scores);
    assert!(scores[0].j_h > 0.0);
    assert_eq!(
        scores[1].j_h, 0.0,
        "nothing of the hypotheses lies behind the robot"
    );
}

/// Runs Stage 1 on GAPS, then drives the robot to the NBV pose on `after`,
/// with a map update after arrival; returns the plan of the deciding call.
fn reveal(after: &nbv_core::map::AsciiMap) -> (NbvPlanner, Result<nbv_core::Planned, PlanError>) {
    let before = ascii(GAPS);
    let mut p = planner();
    let req = request(&before, 0);
    p.plan(&before.grid, &req).unwrap();
    let nbv = p.last_report().unwrap().nbv.as_ref().unwrap().pose;
    let at_nbv = PlanRequest {
        start: nbv,
        map_stamp: 1,
        ..req
    };
    let waiting = p.plan(&after.grid, &at_nbv).unwrap();
    // Sec. IV-B, docs/DESIGN.md §10: the decision waits for a map update from the NBV pose.
    assert_eq!(waiting.stage, Stage::NavigateToNbv);
    let decided = p.plan(
        &after.grid,
        &PlanRequest {
            map_stamp: 2,
            ..at_nbv
        },
    );
    (p, decided)
}

#[test]
fn a_hypothesis_revealed_blocked_is_dropped_and_the_other_committed() {
    let after = gaps_revealed('#');
    let (p, decided) = reveal(&after);
    let out = decided.unwrap();
    assert_eq!(out.stage, Stage::Replanning);
    assert!(
        out.plan.iter().any(|q| q.x > 6.0),
        "committed to the detour"
    );
    assert!(collision_free(&after.grid, &out.plan));
    let (gx, gy) = after.marks[&'G'];
    assert!(
        out.plan.last().unwrap().distance_to(gx, gy) <= Params::default().goal_tolerance_m + 1e-9
    );
    let r = p.last_report().unwrap();
    assert_eq!(r.outcome, Outcome::Committed, "{}", r.reason);
    assert!(r.trigger.is_some(), "{}", r.reason);
}

#[test]
fn a_hypothesis_revealed_free_is_committed() {
    let after = gaps_revealed('.');
    let (_, decided) = reveal(&after);
    let out = decided.unwrap();
    assert_eq!(out.stage, Stage::Replanning);
    // The short way through the near gap, now all free, is safe (Sec. IV-B).
    assert!(out.plan.iter().all(|q| q.x < 5.0), "took the near gap");
}

#[test]
fn every_way_blocked_is_unreachable() {
    // Both gaps closed: both hypotheses collide, and the reachability check fails.
    let after = ascii(
        &GAPS
            .replace('?', "#")
            .replace("############....##", "##################"),
    );
    let (mut p, decided) = reveal(&after);
    assert!(
        matches!(decided, Err(PlanError::Unreachable(_))),
        "{decided:?}"
    );
    // Stage 3 keeps reporting it.
    assert!(p
        .plan(&after.grid, &request(&after, 3))
        .unwrap_err()
        .is_unreachable());
}

/// The only way to G is a doorway seen from afar: its three cells are
/// uncertain (~), so every pose in it holds three N cells, more than C_N.
const DOORWAY_UNCERTAIN: &str = "
        ##############
        #............#
        #.....G......#
        #............#
        #............#
        #####~~~######
        #............#
        #............#
        #............#
        #......S.....#
        #............#
        ##############
        ";

#[test]
fn uncertain_cells_alone_never_make_the_goal_unreachable() {
    // Before, this goal was "unreachable" for every call: the C_N rule
    // closed the doorway, though nothing in it is known to be an obstacle.
    // A look, or coming near, is what resolves it.
    let m = ascii(DOORWAY_UNCERTAIN);
    let (gx, gy) = m.marks[&'G'];
    let door_y = 6.5 * RES;
    let mut p = planner();
    let out = p.plan(&m.grid, &request(&m, 0)).unwrap();
    assert!(out.plan.iter().any(|q| q.y > door_y), "through the doorway");
    assert!(out.plan.last().unwrap().distance_to(gx, gy) <= 0.3 + 1e-9);
    // The first hypothesis counts the doorway's uncertain cells: the
    // crossing is what the planner looks at, not a certainty.
    let r = p.last_report().unwrap();
    assert!(r.hypotheses[0].uncertain_cells >= 3, "{}", r.reason);
    for stamp in 1..=5 {
        let out = p.plan(&m.grid, &request(&m, stamp)).unwrap();
        assert!(out.plan.last().unwrap().distance_to(gx, gy) <= 0.3 + 1e-9);
    }
    // The doorway closed by obstacle cells is still unreachable, for both
    // planners.
    let closed = ascii(&DOORWAY_UNCERTAIN.replace("~~~", "###"));
    assert!(planner()
        .plan(&closed.grid, &request(&closed, 0))
        .unwrap_err()
        .is_unreachable());
    let mut b = nbv_core::ThresholdPlanner::new(Params::default()).unwrap();
    assert!(b
        .plan(&closed.grid, &request(&closed, 0))
        .unwrap_err()
        .is_unreachable());
}

#[test]
fn an_enclosed_goal_is_unreachable() {
    let m = ascii(
        "
        ####################
        #..................#
        #..S.......#####...#
        #..........#...#...#
        #..........#.G.#...#
        #..........#...#...#
        #..........#####...#
        #..................#
        ####################
        ",
    );
    let mut p = planner();
    let e = p.plan(&m.grid, &request(&m, 0)).unwrap_err();
    assert!(matches!(e, PlanError::Unreachable(_)), "{e}");
    let mut b = nbv_core::ThresholdPlanner::new(Params::default()).unwrap();
    assert!(b
        .plan(&m.grid, &request(&m, 0))
        .unwrap_err()
        .is_unreachable());
}

#[test]
fn the_same_seed_gives_the_same_plan_with_one_and_two_threads() {
    let m = ascii(GAPS);
    let run = |threads: usize, seed: u64| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut p = NbvPlanner::new(Params {
                seed,
                ..Params::default()
            })
            .unwrap();
            let out = p.plan(&m.grid, &request(&m, 0)).unwrap();
            let r = p.last_report().unwrap();
            (
                out.plan,
                r.candidates
                    .iter()
                    .map(|c| (c.pose, c.j))
                    .collect::<Vec<_>>(),
            )
        })
    };
    let one = run(1, 7);
    assert_eq!(one, run(2, 7));
    assert_eq!(one, run(1, 7));
    assert_ne!(one.1, run(2, 8).1, "another seed grows another tree");
}

#[test]
fn invalid_parameters_and_poses_are_errors_that_change_nothing() {
    assert_eq!(
        NbvPlanner::new(Params {
            c_n: 2,
            p_h: 0.1,
            ..Params::default()
        })
        .unwrap_err()
        .field,
        "p_l"
    );
    let m = ascii(GAPS);
    let mut p = planner();
    let good = request(&m, 0);
    for bad in [
        PlanRequest {
            start: Pose2::new(f64::NAN, 1.0, 0.0),
            ..good
        },
        PlanRequest {
            start: Pose2::new(1.0, 1.0, f64::INFINITY),
            ..good
        },
        PlanRequest {
            goal: Goal {
                x: 1.0,
                y: f64::NAN,
                yaw: None,
            },
            ..good
        },
        PlanRequest {
            goal: Goal {
                x: 1.0,
                y: 1.0,
                yaw: Some(f64::NAN),
            },
            ..good
        },
        PlanRequest {
            goal: Goal {
                x: 100.0,
                y: 1.0,
                yaw: None,
            },
            ..good
        },
        PlanRequest {
            start: Pose2::new(-3.0, 1.0, 0.0),
            ..good
        },
    ] {
        let e = p.plan(&m.grid, &bad).unwrap_err();
        assert!(
            matches!(e, PlanError::InvalidInput(_) | PlanError::OffMap(_)),
            "{e}"
        );
        // A pose off the map is told apart from a malformed one.
        assert_eq!(
            matches!(e, PlanError::OffMap(_)),
            bad.start.x == -3.0 || bad.goal.x == 100.0,
            "{e}"
        );
        assert!(p.last_report().is_none(), "a rejected call leaves no trace");
    }
    // After the rejected calls the planner behaves like a fresh one.
    let a = p.plan(&m.grid, &good).unwrap();
    let b = planner().plan(&m.grid, &good).unwrap();
    assert_eq!(a, b);
}

#[test]
fn a_goal_in_an_obstacle_is_reported_blocked() {
    let m = ascii(
        "
        ##########
        #S...####G
        #....#####
        ##########
        ",
    );
    let e = planner().plan(&m.grid, &request(&m, 0)).unwrap_err();
    assert!(matches!(e, PlanError::GoalBlocked(_)), "{e}");
}

#[test]
fn a_new_goal_resets_the_stages() {
    let m = ascii(GAPS);
    let mut p = planner();
    let req = request(&m, 0);
    assert_eq!(p.plan(&m.grid, &req).unwrap().stage, Stage::NavigateToNbv);
    // A goal on this side of the wall: known free, Stage 3 at once.
    let near = PlanRequest {
        goal: Goal {
            x: 6.0,
            y: 1.5,
            yaw: Some(0.0),
        },
        ..req
    };
    let out = p.plan(&m.grid, &near).unwrap();
    assert_eq!(out.stage, Stage::Replanning);
    assert_eq!(
        out.plan.last().unwrap().yaw,
        0.0,
        "the goal heading is kept"
    );
    // Back to the first goal: Stage 1 again.
    assert_eq!(p.plan(&m.grid, &req).unwrap().stage, Stage::NavigateToNbv);
}

#[test]
fn a_time_budget_cuts_stage_1_short_and_says_so() {
    let m = ascii(GAPS);
    // 100 000 candidates cannot be grown in half of 40 ms (each node costs
    // microseconds of collision checks), while the footprint dilations and the
    // hypotheses of this small map take well under a millisecond.
    let mut p = NbvPlanner::new(Params {
        time_budget_ms: 40.0,
        num_candidates: 100_000,
        ..Params::default()
    })
    .unwrap();
    let out = p.plan(&m.grid, &request(&m, 0)).unwrap();
    let r = p.last_report().unwrap();
    assert!(r.budget_hit());
    assert!(
        r.cut_short.iter().any(|c| c.starts_with("RRT (")),
        "{:?}",
        r.cut_short
    );
    assert!(r.candidates.len() < 100_000);
    assert!(collision_free(&m.grid, &out.plan));
    // Without a budget nothing is cut short.
    let mut p = planner();
    p.plan(&m.grid, &request(&m, 0)).unwrap();
    assert!(!p.last_report().unwrap().budget_hit());

    // A budget too small for the footprint dilations: an error that names the
    // step, and the call changes nothing.
    let mut p = NbvPlanner::new(Params {
        time_budget_ms: 1e-6,
        ..Params::default()
    })
    .unwrap();
    let e = p.plan(&m.grid, &request(&m, 0)).unwrap_err();
    assert!(
        matches!(&e, PlanError::TimeBudget(s) if s.contains("footprint dilation")),
        "{e}"
    );
    assert_eq!(p.stage(), Stage::Hypotheses);
    assert_eq!(
        NbvPlanner::new(Params {
            time_budget_ms: -1.0,
            ..Params::default()
        })
        .unwrap_err()
        .field,
        "time_budget_ms"
    );
}

/// Stage 1 on GAPS; returns the planner, the request, the NBV pose and the
/// plan handed out.
fn stage1_on_gaps() -> (NbvPlanner, PlanRequest, Pose2, Vec<Pose2>) {
    let m = ascii(GAPS);
    let mut p = planner();
    let req = request(&m, 0);
    let out = p.plan(&m.grid, &req).unwrap();
    assert_eq!(out.stage, Stage::NavigateToNbv);
    let nbv = p.last_report().unwrap().nbv.as_ref().unwrap().pose;
    (p, req, nbv, out.plan)
}

#[test]
fn stage_2_decides_on_the_first_map_update_taken_within_the_nbv_tolerances() {
    let after = gaps_revealed('#');
    let (mut p, req, nbv, plan) = stage1_on_gaps();
    let tol = Params::default().nbv_position_tolerance_m;
    // Driving along the plan towards the NBV pose: a far view, then one
    // taken at the NBV position but facing elsewhere, change nothing.
    let before_nbv = *plan.iter().find(|q| q.distance(&nbv) > 2.0 * tol).unwrap();
    p.observe(MapView {
        stamp: 1,
        pose: before_nbv,
    });
    p.observe(MapView {
        stamp: 2,
        pose: Pose2::new(nbv.x, nbv.y, nbv.yaw + 1.5),
    });
    let moving = PlanRequest {
        start: before_nbv,
        map_stamp: 2,
        ..req
    };
    let out = p.plan(&after.grid, &moving).unwrap();
    assert_eq!(out.stage, Stage::NavigateToNbv);
    let (gx, gy) = after.marks[&'G'];
    assert!(out.plan.last().unwrap().distance_to(gx, gy) < 1e-9);
    // A view taken while passing through the NBV pose: the next call
    // decides, wherever the robot has got to since.
    p.observe(MapView {
        stamp: 3,
        pose: Pose2::new(nbv.x + 0.2, nbv.y, nbv.yaw + 0.3),
    });
    let i = plan.iter().position(|q| *q == nbv).unwrap();
    let past = PlanRequest {
        start: *plan[i..].iter().find(|q| q.distance(&nbv) > 0.3).unwrap(),
        map_stamp: 3,
        ..req
    };
    let out = p.plan(&after.grid, &past).unwrap();
    assert_eq!(out.stage, Stage::Replanning);
    let r = p.last_report().unwrap();
    assert_eq!(r.trigger, Some(Trigger::View), "{}", r.reason);
    assert!(
        out.plan.iter().any(|q| q.x > 6.0),
        "committed to the detour"
    );
    // From the robot's pose on (it may stand where the gap was thought to be).
    assert!(collision_free(&after.grid, &out.plan[1..]));
}

#[test]
fn passing_the_nbv_pose_without_a_view_decides_on_the_map_as_it_is() {
    let after = gaps_revealed('#');
    let (mut p, req, nbv, plan) = stage1_on_gaps();
    // Views are reported, none from within the tolerances; the robot is
    // past the NBV pose along the plan.
    p.observe(MapView {
        stamp: 1,
        pose: req.start,
    });
    // The robot drives along the plan, a call every 0.5 m.
    let i = plan.iter().position(|q| *q == nbv).unwrap();
    let beyond = plan[i..]
        .iter()
        .position(|q| q.distance(&nbv) > 0.6)
        .expect("the plan goes on past the NBV pose")
        + i;
    let mut along = 0.0;
    let mut stage = Stage::NavigateToNbv;
    for k in 1..=beyond {
        along += plan[k - 1].distance(&plan[k]);
        if along < 0.5 && k < beyond {
            continue;
        }
        along = 0.0;
        let req = PlanRequest {
            start: plan[k],
            map_stamp: 1,
            ..req
        };
        stage = p.plan(&after.grid, &req).unwrap().stage;
        if k < i {
            assert_eq!(stage, Stage::NavigateToNbv, "decided before the NBV pose");
        }
        if stage == Stage::Replanning {
            let r = p.last_report().unwrap();
            assert_eq!(r.trigger, Some(Trigger::Passed), "{}", r.reason);
            break;
        }
    }
    assert_eq!(stage, Stage::Replanning);
}

#[test]
fn a_plan_to_a_free_goal_ends_on_it_with_its_heading() {
    let m = gaps_revealed('.');
    let mut p = planner();
    let mut req = request(&m, 0);
    req.goal.yaw = Some(0.7);
    let out = p.plan(&m.grid, &req).unwrap();
    let last = out.plan.last().unwrap();
    assert_eq!((last.x, last.y, last.yaw), (req.goal.x, req.goal.y, 0.7));
    let mut b = nbv_core::ThresholdPlanner::new(Params::default()).unwrap();
    let last = *b.plan(&m.grid, &req).unwrap().plan.last().unwrap();
    assert_eq!((last.x, last.y, last.yaw), (req.goal.x, req.goal.y, 0.7));
}

#[test]
fn a_start_whose_footprint_touches_an_obstacle_still_plans() {
    // The robot stands in a gap narrower than its planning footprint (its
    // local planner squeezed it there): its cell and every neighbouring
    // cell have a wall cell in their footprint.
    let m = ascii(
        "
        ############
        #..........#
        #....G.....#
        #..........#
        #..........#
        #####S.#####
        #..........#
        #..........#
        ############
        ",
    );
    let req = request(&m, 0);
    for mut planner in [
        Box::new(planner()) as Box<dyn GlobalPlanner>,
        Box::new(nbv_core::ThresholdPlanner::new(Params::default()).unwrap()),
    ] {
        let out = planner.plan(&m.grid, &req).unwrap();
        assert!(out.plan.len() > 2);
        // Out of the gap upwards, never through a wall cell.
        let g = m.grid.geometry();
        assert!(out.plan.iter().all(|q| {
            let (ix, iy) = g.cell_of(q.x, q.y).unwrap();
            m.grid.occupancy(ix, iy).is_none_or(|o| o < 0.5)
        }));
    }
}

#[test]
fn stage_3_heads_for_a_goal_region_that_is_only_uncertain() {
    // The goal stands between two short walls seen only from afar, hence
    // uncertain (~): every pose of the goal region holds more than C_N
    // uncertain cells, yet no obstacle; the way there holds at most C_N.
    let m = ascii(
        "
        ##############
        #............#
        #............#
        #.....~.~....#
        #.....~G~....#
        #.....~.~....#
        #............#
        #............#
        #............#
        #............#
        #......S.....#
        #............#
        ##############
        ",
    );
    let mut p = planner();
    let req = request(&m, 0);
    let (gx, gy) = m.marks[&'G'];
    // Stage 1 plans into the uncertain region (and looks at it); Stage 3,
    // after the view, keeps approaching it.
    let out = p.plan(&m.grid, &req).unwrap();
    assert!(out.plan.last().unwrap().distance_to(gx, gy) <= 0.3 + 1e-9);
    for stamp in 1..=40 {
        let out = p
            .plan(
                &m.grid,
                &PlanRequest {
                    map_stamp: stamp,
                    ..req
                },
            )
            .unwrap();
        assert!(out.plan.last().unwrap().distance_to(gx, gy) <= 0.3 + 1e-9);
    }
    assert_eq!(p.stage(), Stage::Replanning);
}

/// A goal one cell from a wall: no valid pose at G (the wall is in its
/// footprint).
const GOAL_BESIDE_A_WALL: &str = "
    ############
    #..........#
    #..........#
    #.......G###
    #..........#
    #..........#
    #....S.....#
    ############
    ";

#[test]
fn a_plan_to_a_goal_beside_a_wall_still_ends_on_the_goal() {
    // No valid pose at G (the wall is in its footprint): A* stops on the
    // goal region's rim, and the plan's last pose is the goal itself.
    let m = ascii(GOAL_BESIDE_A_WALL);
    let mut req = request(&m, 0);
    req.goal.yaw = Some(-0.4);
    for mut planner in [
        Box::new(planner()) as Box<dyn GlobalPlanner>,
        Box::new(nbv_core::ThresholdPlanner::new(Params::default()).unwrap()),
    ] {
        let out = planner.plan(&m.grid, &req).unwrap();
        let n = out.plan.len();
        assert_eq!(
            (out.plan[n - 1].x, out.plan[n - 1].y, out.plan[n - 1].yaw),
            (req.goal.x, req.goal.y, -0.4)
        );
        // From the start (beside the bottom wall) to the rim, every pose is collision-free.
        assert!(
            collision_free(&m.grid, &out.plan[1..n - 1]),
            "{:?}",
            out.plan
        );
        assert!(out.plan[n - 2].distance_to(req.goal.x, req.goal.y) <= 0.3 + 1e-9);
    }
}

#[test]
fn with_nbv_reached_driving_the_nbv_pose_is_reached_along_its_heading() {
    let m = ascii(GAPS);
    let params = Params {
        nbv_reached_driving: true,
        ..Params::default()
    };
    let mut p = NbvPlanner::new(params).unwrap();
    let out = p.plan(&m.grid, &request(&m, 0)).unwrap();
    assert_eq!(out.stage, Stage::NavigateToNbv);
    let nbv = p.last_report().unwrap().nbv.as_ref().unwrap();
    // The segment's last step moves, and along the NBV heading: a robot
    // driving the plan faces where the objective looked.
    let [.., a, b] = nbv.segment[..] else {
        panic!("short segment")
    };
    assert!(a.distance(&b) > 1e-6, "reached by a turn in place");
    let along = (b.y - a.y).atan2(b.x - a.x);
    assert!(nbv_core::geometry::angle_diff(along, nbv.pose.yaw) < 0.2);
}

#[test]
fn a_robot_that_never_came_near_the_nbv_pose_has_not_passed_it() {
    // The robot shows up beside the route beyond the NBV pose without ever
    // having been near the pose (a route that doubles back past the robot
    // looks like that): Stage 2 goes on.
    let (mut p, req, nbv, plan) = stage1_on_gaps();
    let i = plan.iter().position(|q| *q == nbv).unwrap();
    let tol = Params::default().nbv_position_tolerance_m;
    let beside = *plan[i..]
        .iter()
        .find(|q| q.distance(&nbv) > 3.0 * tol)
        .expect("the route goes on past the NBV pose");
    p.observe(MapView {
        stamp: 1,
        pose: req.start,
    });
    let m = ascii(GAPS);
    let out = p
        .plan(
            &m.grid,
            &PlanRequest {
                start: beside,
                map_stamp: 1,
                ..req
            },
        )
        .unwrap();
    assert_eq!(
        out.stage,
        Stage::NavigateToNbv,
        "{}",
        p.last_report().unwrap().reason
    );
}

#[test]
fn a_robot_in_a_goal_region_cell_but_outside_the_radius_gets_a_plan_ending_on_the_goal() {
    // No valid pose at G (the wall is in its footprint), and the robot
    // stands in a cell whose centre is within the goal region, itself just
    // outside its radius (a local planner's stop short of the rim): A*'s
    // path is that one cell, and the plan must still end on the goal, not
    // at the robot 0.3-odd metres from it.
    let m = ascii(GOAL_BESIDE_A_WALL);
    let (gx, gy) = m.marks[&'G'];
    let res = m.grid.geometry().resolution;
    let radius = Params::default().goal_tolerance_m;
    // The cell centre at (0, −radius) from the goal is in the region; the
    // robot stands near that cell's far edge.
    let cy = gy - (radius / res).floor() * res;
    let start = Pose2::new(gx, cy - 0.45 * res, 0.0);
    assert!(start.distance_to(gx, gy) > radius);
    let req = PlanRequest {
        start,
        goal: Goal {
            x: gx,
            y: gy,
            yaw: None,
        },
        map_stamp: 0,
        tolerance_m: 0.0,
    };
    for mut planner in [
        Box::new(planner()) as Box<dyn GlobalPlanner>,
        Box::new(nbv_core::ThresholdPlanner::new(Params::default()).unwrap()),
    ] {
        let plan = planner.plan(&m.grid, &req).unwrap().plan;
        let last = plan.last().unwrap();
        assert_eq!((last.x, last.y), (gx, gy), "{plan:?}");
    }
}

#[test]
fn a_cancelled_call_leaves_goal_stage_and_report_as_they_were() {
    let m = ascii(GAPS);
    let (mut p, req, _, _) = stage1_on_gaps();
    let (mut reference, ..) = stage1_on_gaps();
    let token = CancelToken::new();
    p.set_cancel(Some(token.clone()));
    let reason = p.last_report().unwrap().reason.clone();
    token.cancel();
    // A new goal (which would reset the stages) and the current one.
    let near = PlanRequest {
        goal: Goal {
            x: 6.0,
            y: 1.5,
            yaw: None,
        },
        ..req
    };
    assert_eq!(p.plan(&m.grid, &near), Err(PlanError::Cancelled));
    assert_eq!(p.plan(&m.grid, &req), Err(PlanError::Cancelled));
    assert_eq!(p.last_report().unwrap().reason, reason);
    // Lowered: the planner goes on from Stage 2 exactly as one that was
    // never cancelled.
    token.clear();
    let moved = PlanRequest {
        map_stamp: 1,
        ..req
    };
    let out = p.plan(&m.grid, &moved).unwrap();
    assert_eq!(out, reference.plan(&m.grid, &moved).unwrap());
    assert_eq!(out.stage, Stage::NavigateToNbv);
    assert_eq!(p.last_report().unwrap().outcome, Outcome::ToNbv);
    // Cancels landing anywhere in a call that changes the goal: whenever
    // the call reports the cancel, the planner is as it was. (Spread over
    // one uncancelled call's duration, so most land mid-call; no timing is
    // asserted.)
    let other = PlanRequest {
        goal: Goal {
            yaw: Some(0.0),
            ..req.goal
        },
        ..req
    };
    let t = std::time::Instant::now();
    stage1_on_gaps().0.plan(&m.grid, &other).unwrap();
    let full = t.elapsed();
    let mut cancelled = 0;
    // On a loaded machine the raiser thread can be scheduled after a whole
    // call: go on until a few cancels have landed (each attempt is one call).
    for attempt in 0..240 {
        if cancelled >= 3 && attempt >= 24 {
            break;
        }
        let k = attempt % 24;
        let (mut p, ..) = stage1_on_gaps();
        let token = CancelToken::new();
        p.set_cancel(Some(token.clone()));
        let raiser = {
            let token = token.clone();
            std::thread::spawn(move || {
                std::thread::sleep(full.mul_f64(k as f64 / 20.0));
                token.cancel();
            })
        };
        let result = p.plan(&m.grid, &other);
        raiser.join().unwrap();
        if result == Err(PlanError::Cancelled) {
            cancelled += 1;
            token.clear();
            let (mut reference, ..) = stage1_on_gaps();
            assert_eq!(
                p.plan(&m.grid, &moved).unwrap(),
                reference.plan(&m.grid, &moved).unwrap(),
                "cancel {k}/20 of the way"
            );
        }
    }
    assert!(cancelled > 0);
    // The baseline, too, reports the cancel and keeps its report.
    let mut b = nbv_core::ThresholdPlanner::new(Params::default()).unwrap();
    b.plan(&m.grid, &req).unwrap();
    let reason = b.last_report().unwrap().reason.clone();
    b.set_cancel(Some(token.clone()));
    token.cancel();
    assert_eq!(b.plan(&m.grid, &near), Err(PlanError::Cancelled));
    assert_eq!(b.last_report().unwrap().reason, reason);
}

#[test]
fn a_caller_tolerance_widens_the_goal_region_of_an_obstructed_goal() {
    // The goal G one cell inside a wall block: blocked under the default
    // 0.3 m region, reachable when the caller accepts 1 m.
    let m = ascii(
        "
        ################
        #..............#
        #.S.......###..#
        #.........#G#..#
        #.........###..#
        #..............#
        ################
        ",
    );
    let req = request(&m, 0);
    let e = planner().plan(&m.grid, &req).unwrap_err();
    assert!(matches!(e, PlanError::GoalBlocked(_)), "{e}");
    let tolerant = PlanRequest {
        tolerance_m: 1.0,
        ..req
    };
    let plan = planner().plan(&m.grid, &tolerant).unwrap().plan;
    let (gx, gy) = m.marks[&'G'];
    let end = plan.last().unwrap();
    assert!(end.distance_to(gx, gy) <= 1.0 + 1e-9, "{end:?}");
    let bad = PlanRequest {
        tolerance_m: f64::NAN,
        ..req
    };
    let e = planner().plan(&m.grid, &bad).unwrap_err();
    assert!(matches!(e, PlanError::InvalidInput(_)), "{e}");
}

#[test]
fn every_hypothesis_blocked_with_an_uncertain_goal_region_takes_the_new_way() {
    // GAPS after the look: both gaps closed, a third way open on the far
    // left, and the goal region seen only as uncertain (~ beside G: every
    // pose in the region holds more than C_N of them, the poses around it
    // no more).
    // Stage 2's reachability check heads for the region with its uncertain
    // cells tolerated, as Stage 3 does, rather than calling the goal
    // unreachable.
    let after = ascii(
        "
        ################################
        #..............................#
        #..............................#
        #..........~...................#
        #.........~G~..................#
        #..........~...................#
        #..............................#
        #..............................#
        #..............................#
        #..............................#
        #..............................#
        #..............................#
        #..............................#
        #..............................#
        #..............................#
        #..............................#
        #....###########################
        #....###########################
        #..............................#
        #..............................#
        #..............................#
        #..............................#
        #..............................#
        #..............................#
        #..............................#
        #..............................#
        #..............................#
        #..............................#
        #..............................#
        #..........S...................#
        #..............................#
        #..............................#
        #..............................#
        #..............................#
        #..............................#
        ################################
        ",
    );
    let (_, decided) = reveal(&after);
    let out = decided.unwrap();
    assert_eq!(out.stage, Stage::Replanning);
    assert!(
        out.plan.iter().any(|q| q.x < 1.5),
        "through the left way: {:?}",
        out.plan
    );
}

/// Distance from `(x, y)` to the centre of the nearest obstacle cell of `m`.
fn obstacle_distance(m: &nbv_core::map::AsciiMap, x: f64, y: f64) -> f64 {
    let g = m.grid.geometry();
    (0..g.len())
        .filter(|&i| {
            let (ix, iy) = g.coords(i);
            m.grid.occupancy(ix, iy).is_some_and(|p| p >= 0.75)
        })
        .map(|i| {
            let (cx, cy) = g.center_of_index(i);
            (cx - x).hypot(cy - y)
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn a_clearance_moves_the_plan_off_the_walls_but_not_the_decisions_or_the_nbv_pose() {
    let m = ascii(GAPS);
    let req = request(&m, 0);
    let mut shortest = planner();
    let plain = shortest.plan(&m.grid, &req).unwrap();
    let mut roomy = NbvPlanner::new(Params {
        plan_clearance_m: 0.5,
        ..Params::default()
    })
    .unwrap();
    let kept = roomy.plan(&m.grid, &req).unwrap();
    assert_eq!(kept.stage, Stage::NavigateToNbv);
    // The same hypotheses, candidates and NBV pose: the clearance is no
    // input of any decision.
    let (a, b) = (
        shortest.last_report().unwrap(),
        roomy.last_report().unwrap(),
    );
    assert_eq!(a.hypotheses, b.hypotheses);
    assert_eq!(a.candidates, b.candidates);
    let nbv = b.nbv.as_ref().unwrap().pose;
    assert_eq!(a.nbv.as_ref().unwrap().pose, nbv);
    // The plan still passes the NBV pose with its heading, starts at the
    // robot, ends on the goal and touches no obstacle.
    assert!(kept.plan.contains(&nbv), "{nbv:?} not in the plan");
    assert_eq!(kept.plan[0], plain.plan[0]);
    assert_eq!(kept.plan.last(), plain.plan.last());
    assert!(collision_free(&m.grid, &kept.plan));
    // No pose ends nearer a wall than it was (short of the wanted
    // distance: radius + clearance + half a cell, centre to cell centre),
    // and poses that were nearer than that are pushed off.
    let wanted = Params::default().footprint_radius_m + 0.5 + 0.5 * RES;
    let mut pushed = 0;
    for (p, k) in plain.plan.iter().zip(&kept.plan) {
        let (before, after) = (
            obstacle_distance(&m, p.x, p.y),
            obstacle_distance(&m, k.x, k.y),
        );
        assert!(
            after >= before.min(wanted) - 1e-9,
            "{p:?} {before} -> {k:?} {after}"
        );
        pushed += usize::from(before < wanted && after > before + 0.05);
    }
    assert!(pushed > 0, "nothing pushed off a wall");
}
