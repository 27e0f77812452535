//! Hand-drawn maps shared by the integration tests (0.25 m cells).
#![allow(dead_code)]

use nbv_core::astar::GoalRegion;
use nbv_core::map::AsciiMap;
use nbv_core::snapshot::Snapshot;
use nbv_core::{DenseGrid, Goal, Params, PlanRequest, Pose2, Thresholds};

pub const RES: f64 = 0.25;

/// A wall across the map between the start S (below) and the goal G
/// (above) with two gaps: a short way through unknown cells right above S,
/// and a long detour through a known-free gap on the far right.
pub const GAPS: &str = "
    ################################
    #..............................#
    #..............................#
    #..............................#
    #..........G...................#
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
    #########?????############....##
    #########?????############....##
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
";

pub fn ascii(art: &str) -> AsciiMap {
    DenseGrid::from_ascii(art, RES).expect("valid test map")
}

/// GAPS with the unknown gap revealed: `fill` replaces its `?` cells.
pub fn gaps_revealed(fill: char) -> AsciiMap {
    ascii(&GAPS.replace('?', &fill.to_string()))
}

/// A request from mark S (facing +y) to mark G.
pub fn request(m: &AsciiMap, stamp: u64) -> PlanRequest {
    let (sx, sy) = m.marks[&'S'];
    let (gx, gy) = m.marks[&'G'];
    PlanRequest {
        start: Pose2::new(sx, sy, std::f64::consts::FRAC_PI_2),
        goal: Goal {
            x: gx,
            y: gy,
            yaw: None,
        },
        map_stamp: stamp,
        tolerance_m: 0.0,
    }
}

/// The NBV planner's view of a map with the robot at the request's start.
pub fn snapshot(m: &AsciiMap, params: &Params, req: &PlanRequest) -> Snapshot {
    Snapshot::new(
        &m.grid,
        Thresholds::Uncertainty {
            p_l: params.p_l,
            p_h: params.p_h,
        },
        params.footprint_radius_m,
        params.c_n,
        Some((req.start.x, req.start.y)),
        &nbv_core::budget::Deadline::none(),
    )
    .expect("valid test map")
}

/// The goal region of a request under the parameters' tolerance.
pub fn goal_region(req: &PlanRequest, params: &Params) -> GoalRegion {
    GoalRegion {
        x: req.goal.x,
        y: req.goal.y,
        radius_m: params.goal_tolerance_m,
    }
}
