//! Uncertain cells that looks from near do not resolve: a goal inside a
//! box whose face straddles its cells ends unreachable, once the robot has
//! looked at the face from near often enough (docs/DESIGN.md §38).

mod common;

use common::*;
use nbv_core::{GlobalPlanner, MapView, NbvPlanner, Params, PlanError, Pose2};

/// A closed box round G, its interior never seen. Three cells of its lower
/// face straddle the face (~): uncertain, and no footprint fits between its
/// obstacle cells without holding more than C_N of them. The robot S stands
/// half a metre below the face, facing it (+y).
const BOX: &str = "
        ##################
        #................#
        #................#
        #.....######.....#
        #.....#????#.....#
        #.....#??G?#.....#
        #.....#????#.....#
        #.....##~~~#.....#
        #................#
        #........S.......#
        #................#
        #................#
        ##################
        ";

/// A planner that leaves Stage 2 after one call: the robot here stands
/// still instead of driving to the NBV pose, and Stage 2 follows the plan
/// it made rather than searching again.
fn searching_planner() -> NbvPlanner {
    NbvPlanner::new(Params {
        nbv_max_calls: 1,
        ..Params::default()
    })
    .unwrap()
}

/// `n` looks from `pose`, each in its own map update, each followed by a
/// call; the last call's result.
fn look(
    p: &mut NbvPlanner,
    m: &nbv_core::map::AsciiMap,
    pose: Pose2,
    first_stamp: u64,
    n: u64,
) -> Result<nbv_core::Planned, PlanError> {
    let mut last = None;
    for stamp in first_stamp..first_stamp + n {
        p.observe(MapView { stamp, pose });
        let mut req = request(m, stamp);
        req.start = pose;
        last = Some(p.plan(&m.grid, &req));
    }
    last.expect("n > 0")
}

fn start(m: &nbv_core::map::AsciiMap, dy: f64, yaw: f64) -> Pose2 {
    let (sx, sy) = m.marks[&'S'];
    Pose2::new(sx, sy + dy, yaw)
}

#[test]
fn a_face_that_stays_uncertain_under_near_looks_closes_the_goal() {
    let m = ascii(BOX);
    let looks = u64::from(Params::default().unresolved_looks);
    let facing = start(&m, 0.0, std::f64::consts::FRAC_PI_2);
    let mut p = searching_planner();
    // Uncertain cells are what a look resolves: at first the face's
    // straddling cells are a way in, and still after one look short of the
    // count (the first from a call before any view was reported: the
    // robot's own pose then stands for one).
    let first = p.plan(&m.grid, &request(&m, 0)).unwrap();
    assert!(first.plan.len() > 1);
    let r = look(&mut p, &m, facing, 1, looks - 2);
    assert!(r.is_ok(), "{r:?} {}", p.last_report().unwrap().reason);
    // The last look settles it: the face holds a surface, and the goal
    // behind it is unreachable.
    let e = look(&mut p, &m, facing, looks - 1, 1).unwrap_err();
    assert!(matches!(e, PlanError::Unreachable(_)), "{e}");
    assert!(e.to_string().contains("looks from near"), "{e}");
    // The counts are the map's: a new goal does not forget them.
    p.reset();
    assert!(p.plan(&m.grid, &request(&m, looks + 1)).is_err());
    // A face that opens (its cells seen free) forgets them.
    let open = ascii(&BOX.replace("~~~", "..."));
    let mut req = request(&open, looks + 2);
    req.start = facing;
    p.observe(MapView {
        stamp: looks + 2,
        pose: facing,
    });
    assert!(p.plan(&open.grid, &req).is_ok());
    assert!(look(&mut p, &m, facing, looks + 3, 1).is_ok());
}

#[test]
fn only_near_looks_with_the_face_in_view_count() {
    let m = ascii(BOX);
    let looks = u64::from(Params::default().unresolved_looks);
    // Facing away: the face is behind the camera.
    let away = start(&m, 0.0, -std::f64::consts::FRAC_PI_2);
    let mut p = searching_planner();
    assert!(look(&mut p, &m, away, 1, 3 * looks).is_ok());
    // Beyond the reliable range: a far look leaves cells uncertain anyway.
    let far_scene = BOX.replace(
        "        #................#\n        ##################",
        &format!(
            "{}        ##################",
            "        #................#\n".repeat(16)
        ),
    );
    let far = ascii(&far_scene);
    let (sx, sy) = far.marks[&'S'];
    let distant = Pose2::new(sx, sy - 4.0, std::f64::consts::FRAC_PI_2);
    let mut p = searching_planner();
    assert!(look(&mut p, &far, distant, 1, 3 * looks).is_ok());
}

#[test]
fn a_doorway_between_straddling_jambs_stays_open() {
    // The robot passes between unresolved cells, not through them: a
    // doorway whose jambs straddle cells (~) and whose middle is free.
    let m = ascii(
        "
        ##################
        #................#
        #........G.......#
        #................#
        ######~...~#######
        #................#
        #........S.......#
        #................#
        ##################
        ",
    );
    let looks = u64::from(Params::default().unresolved_looks);
    let facing = start(&m, 0.0, std::f64::consts::FRAC_PI_2);
    let mut p = searching_planner();
    let out = look(&mut p, &m, facing, 1, 3 * looks).unwrap();
    let door_y = 4.5 * RES;
    assert!(
        out.plan.iter().any(|q| q.y > door_y + RES),
        "through the doorway"
    );
}
