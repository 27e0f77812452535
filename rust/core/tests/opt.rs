//! nbv-opt (the NBV planner with `variant = "opt"`) on hand-drawn maps:
//! where a look pays and where it does not, and the safety rules of its
//! shortcut segments. The paper's planner runs beside it as the reference.

mod common;

use common::*;
use nbv_core::budget::Until;
use nbv_core::footprint::Footprint;
use nbv_core::geometry::path_length;
use nbv_core::map::AsciiMap;
use nbv_core::worth;
use nbv_core::{
    ClassGrid, GlobalPlanner, Goal, NbvPlanner, Outcome, Params, PlanRequest, Pose2, Stage,
    Thresholds, Variant,
};

/// A corridor from S to G with a small unknown patch in plain sight of the
/// start (under 3 m ahead), and a parallel corridor below as the way round.
/// The patch is what the paper's planner spends a look on; nbv-opt sees
/// that the robot will see it on the way anyway.
const CORRIDOR: &str = "
    ##########################################
    #........................................#
    #........................................#
    #..S...........??.....................G..#
    #........................................#
    #........................................#
    #....################################....#
    #........................................#
    #........................................#
    #........................................#
    #........................................#
    #........................................#
    ##########################################
";

/// A dead end seen through a slit. The short way to G (hypothesis 1) runs
/// east round a screen, back west and up through a door that the map shows
/// half unknown, half far-clamped obstacle (`o`, N at 0.7): likely shut. A
/// robot following it sees the door only from the far side of the screen
/// and, finding it shut, must come all the way back to the opening on the
/// right. From just in front of the slit (too narrow to drive through) it
/// sees the door at once.
const SLIT: &str = "
    ################################################
    #..............................................#
    #..............................................#
    #..............................................#
    #.....G........................................#
    #..............................................#
    #..............................................#
    #..............................................#
    #..............................................#
    ###o?o?o?o################################.....#
    #..............................................#
    #..............................................#
    #..............................................#
    #..............................................#
    #..............................................#
    #######..######################................#
    #######..######################................#
    #..............................................#
    #..............................................#
    #..............................................#
    #..............................................#
    #..............................................#
    #..............................................#
    #..............................................#
    #..............................................#
    #.......S......................................#
    #..............................................#
    #..............................................#
    #..............................................#
    #..............................................#
    #..............................................#
    #..............................................#
    #..............................................#
    ################################################
";

fn planner(variant: Variant) -> NbvPlanner {
    NbvPlanner::new(Params {
        variant,
        ..Params::default()
    })
    .unwrap()
}

fn request_facing(m: &AsciiMap, yaw: f64) -> PlanRequest {
    PlanRequest {
        start: Pose2 {
            yaw,
            ..request(m, 0).start
        },
        ..request(m, 0)
    }
}

/// Every pose is safe under the RRTs' rule: no O, no U, at most C_N N.
fn all_safe(m: &AsciiMap, poses: &[Pose2]) -> bool {
    let p = Params::default();
    let classes = ClassGrid::classify(
        &m.grid,
        Thresholds::Uncertainty {
            p_l: p.p_l,
            p_h: p.p_h,
        },
    )
    .unwrap();
    let f = Footprint::new(p.footprint_radius_m, RES);
    poses
        .iter()
        .all(|q| f.counts_at(&classes, q.x, q.y).safe(p.c_n))
}

/// The first call of each variant on `m`: the paper's plan (asserted to
/// be a look, Stage 2) and nbv-opt's planner, with its plan.
fn both(m: &AsciiMap, req: &PlanRequest) -> (Vec<Pose2>, NbvPlanner, Vec<Pose2>) {
    let mut paper = planner(Variant::Paper);
    let out = paper.plan(&m.grid, req).unwrap();
    assert_eq!(
        out.stage,
        Stage::NavigateToNbv,
        "{}",
        paper.last_report().unwrap().reason
    );
    let mut opt = planner(Variant::Opt);
    let opt_plan = opt.plan(&m.grid, req).unwrap().plan;
    (out.plan, opt, opt_plan)
}

#[test]
fn a_patch_in_plain_sight_is_worth_no_detour() {
    let m = ascii(CORRIDOR);
    let req = request_facing(&m, 0.0);
    // The paper's planner looks at the patch.
    let (paper_plan, opt, plan) = both(&m, &req);
    let paper_len = path_length(&paper_plan);
    let r = opt.last_report().unwrap();
    assert_eq!(r.outcome, Outcome::NotWorth, "{}", r.reason);
    // Straight along hypothesis 1: no detour at all (string pulling may
    // only shorten it).
    let h1 = r
        .hypotheses
        .iter()
        .map(|h| h.length_m)
        .fold(f64::INFINITY, f64::min);
    let opt_len = path_length(&plan);
    assert!(opt_len <= h1 + 1e-6, "{opt_len} vs {h1}");
    assert!(paper_len > opt_len, "paper {paper_len} m, opt {opt_len} m");
    // Driven blind as the estimate assumed: the decision is taken on
    // hypothesis 1 itself, before the patch and in sight of it, not by
    // Stage 3's next A* on whatever a far view shows.
    assert_eq!(opt.stage(), Stage::NavigateToNbv, "{}", r.reason);
    let at = r.nbv.as_ref().expect("a decision pose").pose;
    // The patch starts twelve columns east of S, on S's row.
    let (patch_x, y) = (req.start.x + 12.0 * RES, req.start.y);
    assert!((at.y - y).abs() < 0.3, "{at:?}: off hypothesis 1");
    assert!(
        at.x < patch_x - 0.5,
        "{at:?}: not before the patch at x = {patch_x}"
    );
    assert!(at.x > req.start.x + 0.5, "{at:?}: at the start");
}

#[test]
fn a_dead_end_seen_through_a_slit_is_worth_a_look_to_both() {
    let m = ascii(SLIT);
    let req = request(&m, 0);
    let (_, opt, _) = both(&m, &req);
    let r = opt.last_report().unwrap();
    assert_eq!(opt.stage(), Stage::NavigateToNbv, "{}", r.reason);
    assert_eq!(r.outcome, Outcome::Nbv, "{}", r.reason);
    let nbv = r.nbv.as_ref().unwrap();
    let w = nbv.worth.unwrap();
    assert!(w.margin_m > 0.0 && w.saving_m() > w.detour_m, "{w:?}");
    // The door is likely shut, and the robot going round blind would waste
    // most of the way back from the far side of the screen.
    assert!(w.blocked > 0.5, "{w:?}");
    assert!(w.waste_m > w.other_way_m + 2.0, "{w:?}");
    // The look is taken from in front of the slit, below the screen.
    let (sx, _) = m.marks[&'S'];
    assert!((nbv.pose.x - sx).abs() < 1.5, "{:?}", nbv.pose);
    assert!(nbv.pose.y > req.start.y, "{:?}", nbv.pose);
}

#[test]
fn shortcut_segments_keep_the_safety_rules() {
    let m = ascii(SLIT);
    let req = request(&m, 0);
    let mut opt = planner(Variant::Opt);
    let out = opt.plan(&m.grid, &req).unwrap();
    let r = opt.last_report().unwrap();
    let nbv = r.nbv.as_ref().unwrap();
    // The segment to the NBV pose and the plan's poses up to it are safe,
    // and densely spaced: a local planner is handed no long straight jump
    // that could hide a wall between two poses.
    assert!(all_safe(&m, &nbv.segment));
    let k = out
        .plan
        .iter()
        .position(|p| p.distance(&nbv.pose) < 1e-9)
        .unwrap();
    assert!(all_safe(&m, &out.plan[1..=k]));
    for w in out.plan.windows(2) {
        assert!(w[0].distance(&w[1]) <= 2.0 * RES);
    }

    // A zig-zag across open floor beside the screen is pulled straight,
    // but never through the screen or the slit's jambs.
    let params = Params::default();
    let snap = snapshot(&m, &params, &req);
    let (sx, sy) = m.marks[&'S'];
    let zig: Vec<Pose2> = (0..=16)
        .map(|k| {
            let x = sx + 0.25 * k as f64;
            let y = sy + if k % 2 == 0 { 0.0 } else { 0.5 };
            Pose2::new(x, y, 0.0)
        })
        .collect();
    let pulled = worth::shortcut_safe(&snap, &zig, 0, zig.len() - 1, &Until::never());
    assert!(path_length(&pulled) < path_length(&zig) - 1.0);
    assert_eq!(
        pulled.last().map(|p| (p.x, p.y)),
        zig.last().map(|p| (p.x, p.y))
    );
    assert!(all_safe(&m, &pulled));
    // From below the screen to above it: the only straight line is through
    // the slit, which the footprint does not fit, so the path stays as it was.
    let around = vec![
        Pose2::new(sx, sy + 1.5, 0.0),
        Pose2::new(sx + 6.0, sy + 1.5, 0.0),
        Pose2::new(sx + 6.0, sy + 3.0, 0.0),
        Pose2::new(sx, sy + 3.0, 0.0),
    ];
    let kept = worth::shortcut_safe(&snap, &around, 0, around.len() - 1, &Until::never());
    assert!(all_safe(&m, &kept));
    assert!(kept.windows(2).all(|w| all_safe(&m, &[w[0], w[1]])));
    assert!((path_length(&kept) - path_length(&around)).abs() < 1e-6);
}

#[test]
fn the_blocker_rate_is_read_off_the_known_walls() {
    // One straight wall of length L in a known room of area A: λ = L/(2A)
    // per metre (its two faces over four times the known area).
    let m = ascii(
        "
        ..........
        ..........
        ####......
        ..........
        ..........",
    );
    let params = Params::default();
    let req = PlanRequest {
        start: Pose2::new(2.0, 0.2, 0.0),
        goal: Goal {
            x: 2.2,
            y: 1.1,
            yaw: None,
        },
        map_stamp: 0,
        tolerance_m: 0.0,
    };
    let snap = snapshot(&m, &params, &req);
    let lambda = worth::unknown_blocker_rate(&snap);
    // Faces: 4 cells × 2 sides + the end face = 9; known cells: 50.
    let expect = 9.0 / (4.0 * RES * 50.0);
    assert!((lambda - expect).abs() < 1e-12, "{lambda} vs {expect}");
    // Nothing known, nothing to go on.
    let unknown = ascii("??????\n??????");
    let snap = snapshot(
        &unknown,
        &params,
        &PlanRequest {
            start: Pose2::new(0.1, 0.1, 0.0),
            ..req
        },
    );
    assert_eq!(worth::unknown_blocker_rate(&snap), 0.0);
}

#[test]
fn nbv_opt_is_as_reproducible_as_the_paper() {
    let m = ascii(SLIT);
    let req = request(&m, 0);
    let plan = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| planner(Variant::Opt).plan(&m.grid, &req).unwrap().plan)
    };
    assert_eq!(plan(1), plan(2));
}

/// A doorway three cells wide (the footprint's width) whose left jamb the
/// view has just shown one cell further in than the map had it: the route
/// Stage 1 planned through the doorway's left half now collides, the doorway
/// does not. Far to the right, a way round.
const JAMB: &str = "
    ##################
    #................#
    #.....G..........#
    #................#
    #................#
    #####...######...#
    #................#
    #................#
    #.....S..........#
    #................#
    ##################
";

#[test]
fn stage_2_of_nbv_opt_moves_a_colliding_route_within_its_doorway() {
    use nbv_core::astar::AStar;
    use nbv_core::budget::Deadline;
    use nbv_core::hypotheses::HypothesisSettings;
    use nbv_core::stage2::{decide, Commitment};
    let m = ascii(JAMB);
    let params = Params::default();
    let req = request(&m, 0);
    let snap = snapshot(&m, &params, &req);
    let goal = goal_region(&req, &params);
    let (s, g) = (req.start, (req.goal.x, req.goal.y));
    // Poses every half cell along straight legs through the given corners.
    let route = |corners: &[(f64, f64)]| -> Vec<Pose2> {
        let mut poses = Vec::new();
        for w in corners.windows(2) {
            let ((x0, y0), (x1, y1)) = (w[0], w[1]);
            let n = ((x1 - x0).hypot(y1 - y0) / (0.5 * RES)).ceil() as usize;
            let yaw = (y1 - y0).atan2(x1 - x0);
            for k in 0..n {
                let t = k as f64 / n as f64;
                poses.push(Pose2::new(x0 + t * (x1 - x0), y0 + t * (y1 - y0), yaw));
            }
        }
        let last = corners[corners.len() - 1];
        poses.push(Pose2::new(last.0, last.1, 0.0));
        poses
    };
    // Through the doorway one cell left of its middle, and round the right.
    let left = s.x - RES;
    let through = route(&[(s.x, s.y), (left, s.y), (left, g.1), g]);
    let right = s.x + 9.0 * RES;
    let round = route(&[(s.x, s.y), (right, s.y), (right, g.1), g]);
    let decide_with = |keep_way| {
        decide(
            &snap,
            &mut AStar::new(),
            s,
            &goal,
            &[through.clone(), round.clone()],
            HypothesisSettings::from_params(&params),
            keep_way,
            &Deadline::none(),
        )
    };
    let route_of = |c: &Commitment| match c {
        Commitment::Safe { route, .. }
        | Commitment::Kept { route, .. }
        | Commitment::NewPath { route } => route.clone(),
        Commitment::Unreachable { failure } => panic!("unreachable: {failure:?}"),
    };
    // The paper's rule drops the route through the doorway: it goes round.
    let paper = decide_with(None);
    let paper_len = route_of(&paper.commitment).length_m;
    assert!(
        (paper_len - path_length(&round)).abs() < 0.5,
        "{}",
        paper.commitment.reason(paper.dropped)
    );
    // nbv-opt moves it within the doorway and keeps the short way.
    let opt = decide_with(Some(params.relink_tolerance_m));
    let kept = route_of(&opt.commitment);
    assert!(
        kept.length_m + 2.0 < paper_len,
        "{}: {:.2} m against the way round, {paper_len:.2} m",
        opt.commitment.reason(opt.dropped),
        kept.length_m
    );
    let f = Footprint::new(params.footprint_radius_m, RES);
    assert!(kept
        .poses
        .iter()
        .all(|p| f.counts_at(&snap.classes, p.x, p.y).obstacle == 0));
}

/// A wall with a doorway (five cells) 4 m ahead of S, and a gap far to the
/// right as the way round. `X` marks the doorway's middle cell, free or
/// misread as an obstacle from afar.
const DOOR: &str = "
    ##################################
    #................................#
    #.........G......................#
    #................................#
    #................................#
    ###########..X..###########.....##
    #................................#
    #................................#
    #................................#
    #................................#
    #................................#
    #................................#
    #................................#
    #................................#
    #................................#
    #................................#
    #................................#
    #................................#
    #................................#
    #................................#
    #................................#
    #..........S.....................#
    #................................#
    ##################################
";

#[test]
fn stage_3_of_nbv_opt_keeps_its_way_until_it_sees_the_block_from_near() {
    use nbv_core::stage3::Way;
    let open = ascii(&DOOR.replace('X', "."));
    // Two cells either side of the misread one: closed to the footprint.
    let shut = ascii(&DOOR.replace('X', "#"));
    let req = request(&open, 0);
    let later = |m: &AsciiMap, stamp: u64, at: Pose2| PlanRequest {
        start: at,
        ..request(m, stamp)
    };
    let mut opt = planner(Variant::Opt);
    let mut paper = planner(Variant::Paper);
    let first = opt.plan(&open.grid, &req).unwrap().plan;
    paper.plan(&open.grid, &req).unwrap();
    // A known map: straight to Stage 3, through the doorway.
    assert_eq!(opt.last_report().unwrap().outcome, Outcome::Certain);
    let through = path_length(&first);
    // The doorway now reads closed, 4 m off: the paper's Stage 3 goes round
    // at once; nbv-opt keeps to the doorway.
    let s = req.start;
    let round = paper.plan(&shut.grid, &later(&shut, 1, s)).unwrap().plan;
    assert!(
        path_length(&round) > through + 4.0,
        "{:.2} against {through:.2}",
        path_length(&round)
    );
    let kept = opt.plan(&shut.grid, &later(&shut, 1, s)).unwrap().plan;
    let reason = &opt.last_report().unwrap().reason;
    assert!(reason.contains("keeping to the way"), "{reason}");
    assert_eq!(opt.last_report().unwrap().outcome, Outcome::KeptWay);
    assert!((path_length(&kept) - through).abs() < 0.3, "{reason}");
    // At the pose from which it sees those cells from as near as it will,
    // A* decides, and goes round.
    let params = Params::default();
    let snap = snapshot(&shut, &params, &req);
    let hold = Way::new(first.clone()).hold(&snap, s, path_length(&round), &params);
    let hold = hold.expect("held");
    let decided = opt
        .plan(&shut.grid, &later(&shut, 2, hold.near_view))
        .unwrap()
        .plan;
    let reason = &opt.last_report().unwrap().reason;
    assert!(reason.starts_with("Stage 3: A* replanned"), "{reason}");
    assert!(path_length(&decided) > path_length(&kept) + 3.0, "{reason}");

    // The rule itself, on the shut map from S.
    let way_m = path_length(&first);
    assert!(
        hold.near_view_m > 1.5 && hold.near_view_m < 4.0,
        "{}",
        hold.near_view_m
    );
    // Not when A*'s way is no longer than the way by more than a cell (a
    // shift within it), nor when driving to the near view costs more than
    // the switch.
    let by = |extra: f64| {
        Way::new(first.clone())
            .hold(&snap, s, way_m + extra, &params)
            .is_some()
    };
    assert!(!by(0.5 * RES));
    assert!(!by(0.9 * hold.near_view_m));
    assert!(by(1.1 * hold.near_view_m));
    // Nor on a way the map leaves open.
    let snap_open = snapshot(&open, &params, &req);
    assert!(Way::new(first)
        .hold(&snap_open, s, way_m + 10.0, &params)
        .is_none());
}
