//! A depth camera rendering ground-truth range by ray casting (Sec. V-A:
//! 672 × 376 pixels, 107° horizontal FOV), and its point cloud.
//!
//! The camera is level, at `height_m` above the ground, looking along the
//! robot's heading. Rays that meet nothing within `background_m` return a
//! point at that distance: the paper's "wall of points" beyond the mapping
//! range, which lets OctoMap clear the free space inside the FOV.
//!
//! Rendering first fills every pixel from the ground plane (analytic), then
//! tests each box only over the pixels of its projected bounding rectangle,
//! so the cost is one plane per pixel plus the boxes' screen areas.

use crate::world::World;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use nbv_core::Pose2;
use serde::{Deserialize, Serialize};

/// Camera intrinsics and placement on the robot.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraModel {
    pub width_px: u32,
    pub height_px: u32,
    pub hfov_deg: f64,
    /// Optical centre above the ground (m).
    pub height_m: f64,
    /// Range returned by rays that meet nothing (m).
    pub background_m: f64,
}

impl Default for CameraModel {
    fn default() -> Self {
        Self {
            width_px: 672,
            height_px: 376,
            hfov_deg: 107.0,
            height_m: 0.4,
            background_m: 12.0,
        }
    }
}

/// What a pixel's ray met.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Hit {
    Background,
    Ground,
    Obstacle,
}

/// A range image: metres along each pixel's ray, row-major, top row first.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthImage {
    pub width: usize,
    pub height: usize,
    pub range_m: Vec<f32>,
    pub hit: Vec<Hit>,
}

impl CameraModel {
    pub fn validate(&self) -> Result<(), String> {
        if self.width_px == 0
            || self.height_px == 0
            || !(self.hfov_deg > 0.0 && self.hfov_deg < 180.0)
        {
            return Err("camera: width, height > 0 and 0 < hfov < 180° required".into());
        }
        if !(self.height_m.is_finite()
            && self.height_m > 0.0
            && self.background_m.is_finite()
            && self.background_m > 0.0)
        {
            return Err("camera: height_m and background_m must be > 0".into());
        }
        Ok(())
    }

    pub fn focal_px(&self) -> f64 {
        0.5 * f64::from(self.width_px) / (0.5 * self.hfov_deg.to_radians()).tan()
    }

    /// `world_from_camera` for a robot pose; camera axes x forward, y left, z up.
    pub fn world_from_camera(&self, pose: &Pose2) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(pose.x, pose.y, self.height_m),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), pose.yaw),
        )
    }

    /// The ray of pixel (u, v) in the camera frame (unit length).
    pub fn ray(&self, u: f64, v: f64) -> Vector3<f64> {
        let f = self.focal_px();
        Vector3::new(
            f,
            0.5 * f64::from(self.width_px) - u,
            0.5 * f64::from(self.height_px) - v,
        )
        .normalize()
    }

    /// Pixel of a camera-frame point in front of the camera.
    fn project(&self, p: &Point3<f64>) -> Option<(f64, f64)> {
        (p.x > 1e-6).then(|| {
            let f = self.focal_px();
            (
                0.5 * f64::from(self.width_px) - f * p.y / p.x,
                0.5 * f64::from(self.height_px) - f * p.z / p.x,
            )
        })
    }

    /// Renders the range of every pixel (at pixel centres).
    pub fn render(&self, world: &World, pose: &Pose2) -> DepthImage {
        self.renderer().render(world, pose)
    }

    /// A renderer with this camera's pixel rays computed once.
    pub fn renderer(&self) -> Renderer {
        let (w, h) = (self.width_px as usize, self.height_px as usize);
        let rays = (0..w * h)
            .map(|i| self.ray((i % w) as f64 + 0.5, (i / w) as f64 + 0.5))
            .collect();
        Renderer { model: *self, rays }
    }
}

/// Renders frames of one camera model; holds the camera-frame ray of every
/// pixel, so a frame costs one rotation per pixel instead of a projection.
#[derive(Debug, Clone)]
pub struct Renderer {
    pub model: CameraModel,
    rays: Vec<Vector3<f64>>,
}

impl Renderer {
    /// Renders the range of every pixel (at pixel centres).
    pub fn render(&self, world: &World, pose: &Pose2) -> DepthImage {
        let m = &self.model;
        let (w, h) = (m.width_px as usize, m.height_px as usize);
        let world_from_camera = m.world_from_camera(pose);
        let camera_from_world = world_from_camera.inverse();
        let origin = world_from_camera * Point3::origin();
        let bg = m.background_m;
        let mut range_m = vec![bg as f32; w * h];
        let mut hit = vec![Hit::Background; w * h];
        // The camera turns about the vertical only: a ray's z is the same
        // in both frames, and the world ray of a pixel is its camera ray
        // rotated by the yaw — done per pixel a box covers, not for the
        // whole image up front.
        let (sin, cos) = pose.yaw.sin_cos();
        let world_ray =
            |r: &Vector3<f64>| Vector3::new(cos * r.x - sin * r.y, sin * r.x + cos * r.y, r.z);
        // The ground.
        for (i, d) in self.rays.iter().enumerate() {
            if d.z < -1e-12 {
                let t = -origin.z / d.z;
                if t <= bg {
                    range_m[i] = t as f32;
                    hit[i] = Hit::Ground;
                }
            }
        }
        // Each box over its projected rectangle.
        for b in &world.boxes {
            let corners = (0..8).map(|k| {
                Point3::new(
                    if k & 1 == 0 { b.min[0] } else { b.max[0] },
                    if k & 2 == 0 { b.min[1] } else { b.max[1] },
                    if k & 4 == 0 { b.min[2] } else { b.max[2] },
                )
            });
            let cam: Vec<Point3<f64>> = corners.map(|c| camera_from_world * c).collect();
            if cam.iter().all(|c| c.x <= 1e-6) {
                continue; // behind the camera
            }
            let (mut u0, mut u1, mut v0, mut v1) = (0.0, w as f64, 0.0, h as f64);
            if cam.iter().all(|c| c.x > 1e-6) {
                let px: Vec<(f64, f64)> = cam.iter().filter_map(|c| m.project(c)).collect();
                u0 = px
                    .iter()
                    .map(|p| p.0)
                    .fold(f64::INFINITY, f64::min)
                    .floor()
                    .max(0.0);
                u1 = px
                    .iter()
                    .map(|p| p.0)
                    .fold(f64::NEG_INFINITY, f64::max)
                    .ceil()
                    .min(w as f64);
                v0 = px
                    .iter()
                    .map(|p| p.1)
                    .fold(f64::INFINITY, f64::min)
                    .floor()
                    .max(0.0);
                v1 = px
                    .iter()
                    .map(|p| p.1)
                    .fold(f64::NEG_INFINITY, f64::max)
                    .ceil()
                    .min(h as f64);
            }
            for v in v0 as usize..v1 as usize {
                for u in u0 as usize..u1 as usize {
                    let i = v * w + u;
                    let ray = world_ray(&self.rays[i]);
                    if let Some(t) = b.ray_hit(&origin, &ray, f64::from(range_m[i])) {
                        range_m[i] = t as f32;
                        hit[i] = Hit::Obstacle;
                    }
                }
            }
        }
        DepthImage {
            width: w,
            height: h,
            range_m,
            hit,
        }
    }

    /// Each pixel's cosine to the optical axis: depth = range · cosine.
    pub fn cosines(&self) -> Vec<f32> {
        self.rays.iter().map(|r| r.x as f32).collect()
    }

    /// The points of a range image in the camera frame (x forward, y left,
    /// z up), every `stride`-th pixel in both directions: what a ROS
    /// driver publishes, for tf to place in the world.
    pub fn cloud_in_camera(&self, range_m: &[f32], stride: usize) -> Vec<[f32; 3]> {
        let (w, h) = (self.model.width_px as usize, self.model.height_px as usize);
        let stride = stride.max(1);
        (0..h)
            .step_by(stride)
            .flat_map(|v| (0..w).step_by(stride).map(move |u| v * w + u))
            .map(|i| {
                let p = self.rays[i] * f64::from(range_m[i]);
                [p.x as f32, p.y as f32, p.z as f32]
            })
            .collect()
    }

    /// The points of a range image in the world frame, every `stride`-th
    /// pixel in both directions, and the camera's optical centre.
    pub fn cloud(&self, range_m: &[f32], pose: &Pose2, stride: usize) -> ([f64; 3], Vec<[f32; 3]>) {
        let m = &self.model;
        let (w, h) = (m.width_px as usize, m.height_px as usize);
        let stride = stride.max(1);
        let origin = m.world_from_camera(pose) * Point3::origin();
        let (sin, cos) = pose.yaw.sin_cos();
        let mut pts = Vec::with_capacity(w * h / (stride * stride) + 1);
        for v in (0..h).step_by(stride) {
            for u in (0..w).step_by(stride) {
                let i = v * w + u;
                let (r, d) = (f64::from(range_m[i]), &self.rays[i]);
                let dir = Vector3::new(cos * d.x - sin * d.y, sin * d.x + cos * d.y, d.z);
                let p = origin + dir * r;
                pts.push([p.x as f32, p.y as f32, p.z as f32]);
            }
        }
        ([origin.x, origin.y, origin.z], pts)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::Aabb;

    #[test]
    fn rendered_range_matches_analytic_distances() {
        let cam = CameraModel::default();
        let mut world = World::empty([-20.0, -20.0, 20.0, 20.0], (0.0, 0.0));
        world.boxes.push(Aabb {
            min: [3.0, -1.0, 0.0],
            max: [3.5, 1.0, 1.0],
        });
        let img = cam.render(&world, &Pose2::new(0.0, 0.0, 0.0));
        let (w, h) = (img.width, img.height);
        // The centre pixel looks straight at the box face 3 m ahead.
        let c = (h / 2) * w + w / 2;
        assert_eq!(img.hit[c], Hit::Obstacle);
        let ray = cam.ray(w as f64 / 2.0 + 0.5, h as f64 / 2.0 + 0.5);
        assert!(
            (f64::from(img.range_m[c]) - 3.0 / ray.x).abs() < 1e-4,
            "{}",
            img.range_m[c]
        );
        // The bottom row sees the ground: range = height / sin(depression).
        let b = (h - 1) * w + 5;
        let ray = cam.ray(5.5, h as f64 - 0.5);
        assert_eq!(img.hit[b], Hit::Ground);
        assert!((f64::from(img.range_m[b]) - 0.4 / -ray.z).abs() < 1e-4);
        // The top row sees nothing: the background wall.
        assert_eq!(img.hit[w / 2], Hit::Background);
        assert_eq!(img.range_m[w / 2], 12.0);
        // The same box behind the camera is not rendered.
        let img = cam.render(&world, &Pose2::new(0.0, 0.0, std::f64::consts::PI));
        assert!(img.hit.iter().all(|h| *h != Hit::Obstacle));
    }
}
