//! How the fuzz targets read their bytes, and the inverse, with which
//! `make_seeds` turns the project's own maps and scenes into seed corpora.
//!
//! * An octomap message: `resolution` (f64, little endian), `binary` (one
//!   byte, odd = true), the tree id's length (one byte) and the id, then
//!   the message's data — what octomap_server publishes, field by field.
//! * A planner input: a header of [`HEADER`] bytes (planner, resolution,
//!   width, height, start, goal and one byte per parameter, each mapped
//!   into its valid range), then one byte per cell, row by row: 255 is
//!   unknown, any other b is the probability b / 254.

use nbv_core::params::PrimitiveParams;
use nbv_core::{DenseGrid, Goal, GridGeometry, Params, Pose2, Variant};

/// The fields of an `octomap_msgs/Octomap` message.
pub struct Message<'a> {
    pub resolution: f64,
    pub binary: bool,
    pub id: String,
    pub data: &'a [u8],
}

pub fn decode_message(bytes: &[u8]) -> Option<Message<'_>> {
    let resolution = f64::from_le_bytes(bytes.get(..8)?.try_into().ok()?);
    let binary = bytes.get(8)? % 2 == 1;
    let n = *bytes.get(9)? as usize;
    let id = String::from_utf8_lossy(bytes.get(10..10 + n)?).into_owned();
    Some(Message {
        resolution,
        binary,
        id,
        data: &bytes[10 + n..],
    })
}

pub fn encode_message(resolution: f64, binary: bool, id: &str, data: &[u8]) -> Vec<u8> {
    let mut out = resolution.to_le_bytes().to_vec();
    out.push(u8::from(binary));
    out.push(id.len() as u8);
    out.extend_from_slice(id.as_bytes());
    out.extend_from_slice(data);
    out
}

/// One planning problem.
pub struct PlannerInput {
    pub threshold: bool,
    pub grid: DenseGrid,
    pub start: Pose2,
    pub goal: Goal,
    pub params: Params,
}

/// Header length of a planner input.
pub const HEADER: usize = 24;

const RESOLUTIONS: [f64; 4] = [0.05, 0.1, 0.25, 0.5];

fn unit(b: u8) -> f64 {
    f64::from(b) / 255.0
}

pub fn decode_planner(bytes: &[u8]) -> Option<PlannerInput> {
    let h = bytes.get(..HEADER)?;
    let cells = &bytes[HEADER..];
    let width = 2 + usize::from(h[1] % 80);
    let height = 2 + usize::from(h[2] % 80);
    let resolution = RESOLUTIONS[usize::from(h[0] >> 1) % 4];
    let geometry = GridGeometry {
        origin_x: -1.0,
        origin_y: -1.0,
        resolution,
        width,
        height,
    };
    let probs: Vec<f32> = (0..width * height)
        .map(|i| match cells.get(i).copied().unwrap_or(0) {
            255 => f32::NAN,
            b => f32::from(b) / 254.0,
        })
        .collect();
    let grid = DenseGrid::from_cells(geometry, probs).ok()?;
    let [x0, y0, x1, y1] = geometry.bounds();
    // Start and goal may lie a little off the map: that is an input error
    // the planner must report.
    let at = |u: u8, v: u8| {
        (
            x0 - 0.5 + unit(u) * (x1 - x0 + 1.0),
            y0 - 0.5 + unit(v) * (y1 - y0 + 1.0),
        )
    };
    let (sx, sy) = at(h[3], h[4]);
    let (gx, gy) = at(h[5], h[6]);
    let yaw = (unit(h[7]) - 0.5) * 7.0;
    let p_l = 0.01 + unit(h[8]) * 0.48;
    let r = 0.25 + unit(h[12]) * 7.75;
    let n = 1 + u32::from(h[11]) * 2;
    let params = Params {
        p_l,
        p_h: p_l + 0.01 + unit(h[9]) * (0.99 - p_l - 0.01),
        c_n: u32::from(h[10] % 8),
        num_candidates: n,
        r_rrt_m: r,
        n_rel: 1 + u32::from(h[13] % 16).min(n - 1),
        d_hyp: u32::from(h[14]),
        footprint_radius_m: unit(h[15]) * 1.2,
        alpha: unit(h[16]),
        beta: unit(h[17]) * 8.0,
        gamma: unit(h[18]),
        goal_tolerance_m: unit(h[19]) * 2.0,
        nbv_reached_driving: h[0] & 0x10 != 0,
        relink_max_nodes: 1 + u32::from(h[20]) * 4,
        relink_tolerance_m: (0.05 + unit(h[21])).min(r),
        primitives: PrimitiveParams {
            length_m: (0.1 + unit(h[22])).min(r),
            turn_radius_m: 0.2 + unit(h[23]) * 3.0,
            turn_in_place_deg: f64::from(h[23] % 4) * 45.0,
        },
        seed: u64::from(h[1]) << 8 | u64::from(h[2]),
        // Both NBV planners: the paper's and nbv-opt.
        variant: if h[0] & 0x40 != 0 {
            Variant::Opt
        } else {
            Variant::Paper
        },
        opt_resolve_range_m: 0.5 + unit(h[22]) * 7.5,
        // Bounded calls keep the fuzzer fast; the budget is part of what
        // is tested.
        time_budget_ms: 20.0,
        // Half the inputs keep a clearance; up to the parameter's ceiling.
        plan_clearance_m: if h[0] & 0x80 != 0 {
            unit(h[21]) * 2.0
        } else {
            0.0
        },
        ..Params::default()
    };
    Some(PlannerInput {
        threshold: h[0] & 1 == 1,
        grid,
        start: Pose2::new(sx, sy, yaw),
        goal: Goal {
            x: gx,
            y: gy,
            yaw: (h[0] & 0x20 != 0).then_some(-yaw),
        },
        params,
    })
}

/// A planner input for a grid of probabilities (NaN unknown) at 0.25 m,
/// start and goal given as fractions of the map's extent, paper parameters.
pub fn encode_planner(
    width: usize,
    height: usize,
    cells: &[f32],
    start: (f64, f64),
    goal: (f64, f64),
    threshold: bool,
) -> Vec<u8> {
    let to = |f: f64| (f.clamp(0.0, 1.0) * 255.0).round() as u8;
    // Inverse of the map from fractions of the extent to `at`'s bytes.
    let frac = |f: f64, n: usize| {
        let extent = n as f64 * 0.25;
        to((f * extent + 0.5) / (extent + 1.0))
    };
    let mut h = [0u8; HEADER];
    h[0] = u8::from(threshold) | (2 << 1);
    h[1] = (width.clamp(2, 81) - 2) as u8;
    h[2] = (height.clamp(2, 81) - 2) as u8;
    h[3] = frac(start.0, width);
    h[4] = frac(start.1, height);
    h[5] = frac(goal.0, width);
    h[6] = frac(goal.1, height);
    h[7] = 128;
    h[8] = to((0.18 - 0.01) / 0.48);
    h[9] = 190;
    h[10] = 2;
    h[11] = 99;
    h[12] = to((4.0 - 0.25) / 7.75);
    h[13] = 6;
    h[14] = 4;
    h[15] = to(0.34 / 1.2);
    h[16] = 128;
    h[17] = 64;
    h[18] = 13;
    h[19] = to(0.3 / 2.0);
    h[20] = 100;
    h[21] = 64;
    h[22] = 102;
    h[23] = 85;
    let mut out = h.to_vec();
    out.extend(cells.iter().map(|&p| {
        if p.is_nan() {
            255
        } else {
            (p.clamp(0.0, 1.0) * 254.0).round() as u8
        }
    }));
    out
}
