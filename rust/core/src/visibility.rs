//! What a camera at a candidate NBV pose would see (Sec. IV-A).
//!
//! * The **camera-plane test**: a cell counts for a candidate when the
//!   projection of its centroid falls inside the image of a level pinhole
//!   camera at the candidate pose, within the mapping range. The centroid is
//!   taken on the ground (z = 0): a column is classified by looking at its
//!   base, and the lower edge of the vertical FOV hides the ground within
//!   h / tan(vfov/2) of the camera (≈ 0.53 m for the defaults).
//! * The **visibility** V(c, p) = Π_l (1 − p(c_l)) (Eq. 3) over the cells
//!   c_l a ray from the camera to the cell's centroid traverses, excluding
//!   the cell the camera stands in and the target cell itself; unknown
//!   cells count with p = 0.5. Rays are cast on the 2-D planning grid
//!   (docs/DESIGN.md §6) with an exact grid traversal
//!   (Amanatides & Woo), so every traversed cell counts once.

use crate::cells::ClassGrid;
use crate::geometry::Pose2;
use crate::params::CameraParams;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

/// A level pinhole camera placed at a planar pose.
#[derive(Debug, Clone)]
pub struct Camera {
    /// `camera_from_world`, camera axes x forward, y left, z up.
    camera_from_world: Isometry3<f64>,
    focal_px: f64,
    width_px: f64,
    height_px: f64,
    range_m: f64,
}

impl Camera {
    /// The camera `model` at `pose`.
    pub fn at(pose: &Pose2, model: &CameraParams) -> Self {
        let world_from_camera = Isometry3::from_parts(
            Translation3::new(pose.x, pose.y, model.height_m),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), pose.yaw),
        );
        Self {
            camera_from_world: world_from_camera.inverse(),
            focal_px: 0.5 * f64::from(model.width_px) / model.half_hfov_rad().tan(),
            width_px: f64::from(model.width_px),
            height_px: f64::from(model.height_px),
            range_m: model.range_m,
        }
    }

    /// Pixel coordinates (u right, v down) of a world point, if it lies in
    /// front of the camera, inside the image and within range.
    pub fn project(&self, x: f64, y: f64, z: f64) -> Option<(f64, f64)> {
        let p = self.camera_from_world * Point3::new(x, y, z);
        if p.x <= 1e-6 || p.coords.norm() > self.range_m {
            return None;
        }
        let u = 0.5 * self.width_px - self.focal_px * p.y / p.x;
        let v = 0.5 * self.height_px - self.focal_px * p.z / p.x;
        ((0.0..=self.width_px).contains(&u) && (0.0..=self.height_px).contains(&v))
            .then_some((u, v))
    }

    /// The camera-plane test for a ground point.
    pub fn sees_ground(&self, x: f64, y: f64) -> bool {
        self.project(x, y, 0.0).is_some()
    }
}

/// V(c, p) of Eq. 3 for the cell `target` seen from (x0, y0). Stops early
/// once the product drops below `floor` (it can only shrink).
pub fn visibility(grid: &ClassGrid, x0: f64, y0: f64, target: usize, floor: f64) -> f64 {
    let g = grid.geometry();
    let (tx, ty) = g.coords(target);
    let (x1, y1) = g.center(tx, ty);
    let (mut ix, mut iy) = g.cell_of_signed(x0, y0);
    let (tx, ty) = (tx as i64, ty as i64);
    let dx = x1 - x0;
    let dy = y1 - y0;
    let step_x: i64 = if dx > 0.0 { 1 } else { -1 };
    let step_y: i64 = if dy > 0.0 { 1 } else { -1 };
    let res = g.resolution;
    let next_boundary =
        |i: i64, origin: f64, step: i64| origin + (i + i64::from(step > 0)) as f64 * res;
    let mut t_max_x = if dx.abs() < 1e-12 {
        f64::INFINITY
    } else {
        (next_boundary(ix, g.origin_x, step_x) - x0) / dx
    };
    let mut t_max_y = if dy.abs() < 1e-12 {
        f64::INFINITY
    } else {
        (next_boundary(iy, g.origin_y, step_y) - y0) / dy
    };
    let t_delta_x = if dx.abs() < 1e-12 {
        f64::INFINITY
    } else {
        res / dx.abs()
    };
    let t_delta_y = if dy.abs() < 1e-12 {
        f64::INFINITY
    } else {
        res / dy.abs()
    };
    let mut v = 1.0;
    let max_steps = (ix - tx).abs() + (iy - ty).abs() + 2;
    for _ in 0..max_steps {
        if ix == tx && iy == ty {
            break;
        }
        if t_max_x < t_max_y {
            ix += step_x;
            t_max_x += t_delta_x;
        } else {
            iy += step_y;
            t_max_y += t_delta_y;
        }
        if ix == tx && iy == ty {
            break;
        }
        let p = if ix >= 0 && iy >= 0 && (ix as usize) < g.width && (iy as usize) < g.height {
            f64::from(grid.prob(g.index(ix as usize, iy as usize)))
        } else {
            0.5
        };
        v *= 1.0 - p;
        if v < floor {
            return v;
        }
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cells::Thresholds;
    use crate::map::DenseGrid;

    fn grid(art: &str) -> (ClassGrid, std::collections::BTreeMap<char, (f64, f64)>) {
        let m = DenseGrid::from_ascii(art, 0.25).unwrap();
        (
            ClassGrid::classify(
                &m.grid,
                Thresholds::Uncertainty {
                    p_l: 0.18,
                    p_h: 0.75,
                },
            )
            .unwrap(),
            m.marks,
        )
    }

    #[test]
    fn a_cell_behind_an_obstacle_is_nearly_invisible() {
        let (g, marks) = grid(
            "
            ..........
            S...#...T.
            ..........
            ",
        );
        let (sx, sy) = marks[&'S'];
        let t = g.geometry().cell_of(marks[&'T'].0, marks[&'T'].1).unwrap();
        let t = g.geometry().index(t.0, t.1);
        let v = visibility(&g, sx, sy, t, 0.0);
        // Six free cells (0.88 each) and one obstacle (0.03) on the way.
        assert!(v < 0.03, "{v}");
        // Without the obstacle, the same ray is clear up to the free cells' 0.88^7.
        let (g2, _) = grid(
            "
            ..........
            S.......T.
            ..........
            ",
        );
        let v2 = visibility(&g2, sx, sy, t, 0.0);
        assert!((v2 - 0.88f64.powi(7)).abs() < 1e-3, "{v2}");
    }

    #[test]
    fn unknown_cells_halve_visibility() {
        let (g, marks) = grid("S??T");
        let t = g.geometry().cell_of(marks[&'T'].0, marks[&'T'].1).unwrap();
        let v = visibility(
            &g,
            marks[&'S'].0,
            marks[&'S'].1,
            g.geometry().index(t.0, t.1),
            0.0,
        );
        assert!((v - 0.25).abs() < 1e-9, "{v}");
    }

    #[test]
    fn camera_plane_test() {
        let model = CameraParams::default();
        let cam = Camera::at(&Pose2::new(0.0, 0.0, 0.0), &model);
        assert!(cam.sees_ground(3.0, 0.0));
        assert!(cam.sees_ground(3.0, 3.0)); // 45° < 53.5°
        assert!(!cam.sees_ground(1.0, 2.0)); // 63° off axis
        assert!(!cam.sees_ground(-3.0, 0.0)); // behind
        assert!(!cam.sees_ground(0.3, 0.0)); // below the lower edge of the image
        assert!(!cam.sees_ground(7.5, 0.0)); // out of range
        let cam = Camera::at(&Pose2::new(1.0, 1.0, std::f64::consts::FRAC_PI_2), &model);
        assert!(cam.sees_ground(1.0, 4.0));
        assert!(!cam.sees_ground(4.0, 1.0));
    }
}
