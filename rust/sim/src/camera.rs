//! A depth camera rendering ground-truth depth by ray casting (Sec. V-A:
//! 672 × 376 pixels, 107° horizontal FOV), and its point cloud.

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
    /// Rays that meet nothing within this distance return a point at it:
    /// the paper's "wall of points" beyond the mapping range, which lets
    /// OctoMap clear the free space inside the FOV.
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

/// A range image: metres along each pixel's ray, row-major, top row first.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthImage {
    pub width: usize,
    pub height: usize,
    pub range_m: Vec<f32>,
}

impl CameraModel {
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

    /// The ray direction of pixel (u, v) in the camera frame (unit).
    pub fn ray(&self, u: f64, v: f64) -> Vector3<f64> {
        let f = self.focal_px();
        let cx = 0.5 * f64::from(self.width_px);
        let cy = 0.5 * f64::from(self.height_px);
        Vector3::new(f, cx - u, cy - v).normalize()
    }

    /// Renders the range of every pixel (at pixel centres).
    pub fn render(&self, world: &World, pose: &Pose2) -> DepthImage {
        let (w, h) = (self.width_px as usize, self.height_px as usize);
        let world_from_camera = self.world_from_camera(pose);
        let origin = world_from_camera * Point3::origin();
        let mut range_m = Vec::with_capacity(w * h);
        for v in 0..h {
            for u in 0..w {
                let dir = world_from_camera * self.ray(u as f64 + 0.5, v as f64 + 0.5);
                let t = world
                    .ray_cast(&origin, &dir, self.background_m)
                    .unwrap_or(self.background_m);
                range_m.push(t as f32);
            }
        }
        DepthImage {
            width: w,
            height: h,
            range_m,
        }
    }

    /// The image's points in the world frame, every `stride`-th pixel in
    /// both directions; returns them with the camera's optical centre.
    pub fn cloud(
        &self,
        image: &DepthImage,
        pose: &Pose2,
        stride: usize,
    ) -> ([f64; 3], Vec<[f32; 3]>) {
        let stride = stride.max(1);
        let world_from_camera = self.world_from_camera(pose);
        let origin = world_from_camera * Point3::origin();
        let mut pts = Vec::with_capacity(image.range_m.len() / (stride * stride) + 1);
        for v in (0..image.height).step_by(stride) {
            for u in (0..image.width).step_by(stride) {
                let r = f64::from(image.range_m[v * image.width + u]);
                let p = origin + (world_from_camera * self.ray(u as f64 + 0.5, v as f64 + 0.5)) * r;
                pts.push([p.x as f32, p.y as f32, p.z as f32]);
            }
        }
        ([origin.x, origin.y, origin.z], pts)
    }
}
