//! Built-in scenes: the paper's Open world as 2-D boxes, and a synthetic
//! first view of it from a start pose. They give the demo, the benchmarks
//! and the tests a realistic map without the simulator.
//!
//! The first view is what a camera on the robot would map at start-up on a
//! 2-D grid: cells along unobstructed rays within the FOV and the range are
//! free; the first obstacle cell a ray meets is occupied — 0.97 within the
//! reliable range, 0.7 beyond it (the paper's far clamp); everything else
//! stays unknown.

use crate::geometry::Pose2;
use crate::map::{DenseGrid, GridGeometry};

/// An axis-aligned obstacle footprint: [x_min, y_min, x_max, y_max] (m).
pub type Rect = [f64; 4];

/// The Open world (Sec. V-D, rebuilt from the text; the same boxes as
/// `config/worlds/open.toml`, which a test keeps in step): scattered boxes
/// and a pocket on the right of the goal (1, 1) that is closed at the top
/// and towards the goal — the dead end a right start drives into.
pub const OPEN_WORLD: &[Rect] = &[
    // The pocket: west wall next to the goal, east wall, north wall.
    [1.5, -4.0, 2.0, 3.0],
    [5.0, -4.0, 5.5, 3.5],
    [1.5, 3.0, 5.5, 3.5],
    // Clutter inside the pocket.
    [3.0, -2.0, 3.5, -1.5],
    // Scattered obstacles.
    [-1.0, -2.0, 0.0, -1.0],
    [-4.5, -1.0, -3.5, 0.0],
    [-2.5, 2.0, -1.5, 3.0],
    [0.0, 2.5, 1.0, 3.0],
    [-3.0, -3.5, -2.5, -3.0],
];

/// The Open world's goal.
pub const OPEN_GOAL: (f64, f64) = (1.0, 1.0);

/// Whether a point lies in one of the boxes.
pub fn occupied(boxes: &[Rect], x: f64, y: f64) -> bool {
    boxes
        .iter()
        .any(|b| x >= b[0] && x <= b[2] && y >= b[1] && y <= b[3])
}

/// The synthetic first view of `boxes` from `pose` on `geometry`.
pub fn first_view(
    boxes: &[Rect],
    geometry: GridGeometry,
    pose: Pose2,
    hfov_deg: f64,
    range_m: f64,
    reliable_m: f64,
) -> DenseGrid {
    let mut grid = DenseGrid::unknown(geometry);
    let g = geometry;
    let truth: Vec<bool> = (0..g.len())
        .map(|i| {
            let (x, y) = g.center_of_index(i);
            occupied(boxes, x, y)
        })
        .collect();
    let half = 0.5 * hfov_deg.to_radians();
    let rays = ((2.0 * half * range_m) / (0.25 * g.resolution)).ceil() as usize;
    let step = 0.25 * g.resolution;
    for r in 0..=rays {
        let a = pose.yaw - half + 2.0 * half * r as f64 / rays as f64;
        let (c, s) = (a.cos(), a.sin());
        let mut d = 0.0;
        while d <= range_m {
            let (x, y) = (pose.x + d * c, pose.y + d * s);
            let Some((ix, iy)) = g.cell_of(x, y) else {
                break;
            };
            let i = g.index(ix, iy);
            if truth[i] {
                grid.set(ix, iy, if d <= reliable_m { 0.97 } else { 0.7 });
                break;
            }
            if grid.occupancy_raw(i).is_nan() {
                grid.set(ix, iy, 0.12);
            }
            d += step;
        }
    }
    grid
}

/// The benchmark map: 80 × 80 cells (20 m × 20 m at 0.25 m)
/// around the Open world, as first seen from the right start (3, −6, 90°).
pub fn open_world_right_start() -> (DenseGrid, Pose2, (f64, f64)) {
    let g = GridGeometry {
        origin_x: -10.0,
        origin_y: -10.0,
        resolution: 0.25,
        width: 80,
        height: 80,
    };
    let start = Pose2::new(3.0, -6.0, std::f64::consts::FRAC_PI_2);
    (
        first_view(OPEN_WORLD, g, start, 107.0, 7.0, 3.5),
        start,
        OPEN_GOAL,
    )
}
