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
#[derive(Debug, Clone, Default, PartialEq)]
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
        self.ray_with(self.focal_px(), u, v)
    }

    /// [`ray`](Self::ray) for the focal length `f` computed once.
    fn ray_with(&self, f: f64, u: f64, v: f64) -> Vector3<f64> {
        Vector3::new(
            f,
            0.5 * f64::from(self.width_px) - u,
            0.5 * f64::from(self.height_px) - v,
        )
        .normalize()
    }

    /// Pixel of a camera-frame point in front of the camera, for the focal
    /// length `f` (the caller's [`focal_px`](Self::focal_px), computed once:
    /// it costs a tangent).
    fn project(&self, f: f64, p: &Point3<f64>) -> Option<(f64, f64)> {
        (p.x > 1e-6).then(|| {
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

    /// The rows `[v0, v1)` of column `u` whose pixels can see box `b` from
    /// `origin` with the camera turned by `(sin, cos)` of its yaw: a superset,
    /// for culling before the exact test. The rays of a column share one
    /// direction in the plane; the footprint (widened by a micrometre) cuts
    /// it to horizontal distances [h0, h1], over which the box's heights
    /// span a range of slopes, and the rows with those slopes (a row of
    /// margin each side, for rounding) are the ones returned.
    fn column_rows(
        &self,
        b: &crate::world::Aabb,
        origin: &Point3<f64>,
        (sin, cos): (f64, f64),
        f: f64,
        u: usize,
    ) -> (usize, usize) {
        const GROW: f64 = 1e-6;
        let rows = self.height_px as usize;
        let a = 0.5 * f64::from(self.width_px) - (u as f64 + 0.5);
        let hyp = f.hypot(a);
        let d = [(cos * f - sin * a) / hyp, (sin * f + cos * a) / hyp];
        let o = [origin.x, origin.y];
        let (mut h0, mut h1) = (0.0f64, self.background_m);
        for k in 0..2 {
            let (lo, hi) = (b.min[k] - GROW - o[k], b.max[k] + GROW - o[k]);
            if d[k].abs() < 1e-12 {
                if lo > 0.0 || hi < 0.0 {
                    return (0, 0);
                }
                continue;
            }
            let (n, x) = (lo / d[k], hi / d[k]);
            h0 = h0.max(n.min(x));
            h1 = h1.min(n.max(x));
        }
        if h0 > h1 {
            return (0, 0);
        }
        if h0 < 1e-3 {
            return (0, rows); // at the box: any row
        }
        let (zlo, zhi) = (b.min[2] - GROW - origin.z, b.max[2] + GROW - origin.z);
        let (s_lo, s_hi) = ((zlo / h0).min(zlo / h1), (zhi / h0).max(zhi / h1));
        // Row v's slope is (cy − v − ½) / hyp.
        let cy = 0.5 * f64::from(self.height_px);
        let first = (cy - s_hi * hyp - 0.5).floor() - 1.0;
        let last = (cy - s_lo * hyp - 0.5).ceil() + 2.0;
        let clamp = |v: f64| v.clamp(0.0, rows as f64) as usize;
        (clamp(first), clamp(last))
    }

    /// The columns `[u0, u1)` that can see a box whose footprint (the
    /// camera-frame corners `quad`, in order round it) is partly behind the
    /// camera: the footprint is clipped to the half plane in front, and its
    /// vertices' columns taken with a margin of one.
    fn front_columns(&self, f: f64, quad: &[Point3<f64>; 4]) -> (f64, f64) {
        const NEAR: f64 = 1e-6;
        let w = f64::from(self.width_px);
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut column = |x: f64, y: f64| {
            let u = 0.5 * w - f * y / x;
            lo = lo.min(u);
            hi = hi.max(u);
        };
        for k in 0..4 {
            let (a, b) = (quad[k], quad[(k + 1) % 4]);
            if a.x > NEAR {
                column(a.x, a.y);
            }
            if (a.x > NEAR) != (b.x > NEAR) {
                let s = (NEAR - a.x) / (b.x - a.x);
                column(NEAR, a.y + s * (b.y - a.y));
            }
        }
        if lo > hi {
            return (0.0, 0.0);
        }
        (
            (lo.floor() - 1.0).clamp(0.0, w),
            (hi.ceil() + 1.0).clamp(0.0, w),
        )
    }

    /// A renderer with this camera's pixel rays computed once.
    pub fn renderer(&self) -> Renderer {
        let (w, h) = (self.width_px as usize, self.height_px as usize);
        let f = self.focal_px();
        let rays: Vec<Vector3<f64>> = (0..w * h)
            .map(|i| self.ray_with(f, (i % w) as f64 + 0.5, (i / w) as f64 + 0.5))
            .collect();
        // The ground: the camera is level at a fixed height, so where each
        // pixel meets the ground does not depend on the pose.
        let bg = self.background_m;
        let mut ground_range = vec![bg as f32; w * h];
        let mut ground_hit = vec![Hit::Background; w * h];
        for (i, d) in rays.iter().enumerate() {
            if d.z < -1e-12 {
                let t = -self.height_m / d.z;
                if t <= bg {
                    ground_range[i] = t as f32;
                    ground_hit[i] = Hit::Ground;
                }
            }
        }
        // |(f, a, b)| of each pixel: its unit ray times this is the ray
        // whose horizontal part is its column's and vertical part its row's.
        let norms = (0..w * h)
            .map(|i| {
                let a = 0.5 * self.width_px as f64 - ((i % w) as f64 + 0.5);
                let b = 0.5 * self.height_px as f64 - ((i / w) as f64 + 0.5);
                (f * f + a * a + b * b).sqrt()
            })
            .collect();
        Renderer {
            model: *self,
            rays,
            norms,
            ground_range,
            ground_hit,
        }
    }
}

/// Renders frames of one camera model. It holds what does not change with
/// the pose: the camera-frame ray of every pixel (for the clouds), the
/// length of its unnormalised ray (for the split slab test of `render`)
/// and the ground image.
#[derive(Debug, Clone)]
pub struct Renderer {
    pub model: CameraModel,
    rays: Vec<Vector3<f64>>,
    /// |(f, a, b)| of each pixel's unnormalised ray (see `render`).
    norms: Vec<f64>,
    ground_range: Vec<f32>,
    ground_hit: Vec<Hit>,
}

/// One slab of the slab test: the ray's parameter interval [t0, t1]
/// narrowed to where `o + t·d` lies in [lo, hi], given 1/d; None when it
/// empties. A NaN bound (the origin on a slab, d = 0) keeps the interval.
fn slab(lo: f64, hi: f64, o: f64, inv: f64, t0: f64, t1: f64) -> Option<(f64, f64)> {
    let (mut near, mut far) = ((lo - o) * inv, (hi - o) * inv);
    if near > far {
        std::mem::swap(&mut near, &mut far);
    }
    let t0 = if near > t0 { near } else { t0 };
    let t1 = if far < t1 { far } else { t1 };
    (t0 <= t1).then_some((t0, t1))
}

impl Renderer {
    /// Renders the range of every pixel (at pixel centres).
    pub fn render(&self, world: &World, pose: &Pose2) -> DepthImage {
        let mut image = DepthImage::default();
        self.render_into(world, pose, &mut image);
        image
    }

    /// [`render`](Self::render) into `image`, whose buffers are reused (a
    /// sensor renders every frame into the same image).
    pub fn render_into(&self, world: &World, pose: &Pose2, image: &mut DepthImage) {
        let m = &self.model;
        let (w, h) = (m.width_px as usize, m.height_px as usize);
        let world_from_camera = m.world_from_camera(pose);
        let camera_from_world = world_from_camera.inverse();
        let origin = world_from_camera * Point3::origin();
        // The ground first (the same for every pose), then the boxes.
        (image.width, image.height) = (w, h);
        image.range_m.clear();
        image.range_m.extend_from_slice(&self.ground_range);
        image.hit.clear();
        image.hit.extend_from_slice(&self.ground_hit);
        let DepthImage { range_m, hit, .. } = image;
        // The camera turns about the vertical only: a ray's z is the same
        // in both frames, and the world ray of a pixel is its camera ray
        // rotated by the yaw — done per pixel a box covers, not for the
        // whole image up front.
        let (sin, cos) = pose.yaw.sin_cos();
        let f = m.focal_px();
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
            let (u0, u1, v0, v1) = if cam.iter().any(|c| c.x <= 1e-6) {
                // Partly behind the camera: no bound on the rows, but the
                // columns are those of the footprint's part in front, one
                // column wider on each side for rounding.
                let (u0, u1) = m.front_columns(f, &[cam[0], cam[1], cam[3], cam[2]]);
                (u0, u1, 0.0, h as f64)
            } else {
                let px: Vec<(f64, f64)> = cam.iter().filter_map(|c| m.project(f, c)).collect();
                let lo = |f: fn(&(f64, f64)) -> f64| px.iter().map(f).fold(f64::INFINITY, f64::min);
                let hi =
                    |f: fn(&(f64, f64)) -> f64| px.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
                (
                    lo(|p| p.0).floor().max(0.0),
                    hi(|p| p.0).ceil().min(w as f64),
                    lo(|p| p.1).floor().max(0.0),
                    hi(|p| p.1).ceil().min(h as f64),
                )
            };
            // The slab test split by what it depends on. Pixel (u, v) looks
            // along (f, a_u, b_v) / n_uv: a column's rays share the
            // horizontal part (f, a_u), a row's the height b_v. With s = t /
            // n_uv the box's x and y slabs bound s per column and its z slab
            // per row, so a pixel costs a max, a min and a product instead
            // of three slabs and two divisions (docs/DESIGN.md §27).
            let (u0, u1) = (u0 as usize, u1 as usize);
            let columns: Vec<(usize, usize, f64, f64)> = (u0..u1)
                .map(|u| {
                    let (ra, rb) = m.column_rows(b, &origin, (sin, cos), f, u);
                    let (ra, rb) = (ra.max(v0 as usize), rb.min(v1 as usize));
                    let a = 0.5 * w as f64 - (u as f64 + 0.5);
                    let (dx, dy) = (cos * f - sin * a, sin * f + cos * a);
                    let xy = slab(b.min[0], b.max[0], origin.x, 1.0 / dx, 0.0, f64::INFINITY)
                        .and_then(|(s0, s1)| slab(b.min[1], b.max[1], origin.y, 1.0 / dy, s0, s1));
                    match xy {
                        Some((s0, s1)) => (ra, rb, s0, s1),
                        None => (0, 0, 0.0, 0.0),
                    }
                })
                .collect();
            let top = columns.iter().map(|c| c.0).min().unwrap_or(0);
            let bottom = columns.iter().map(|c| c.1).max().unwrap_or(0);
            for v in top..bottom {
                let bv = 0.5 * h as f64 - (v as f64 + 0.5);
                let z = slab(b.min[2], b.max[2], origin.z, 1.0 / bv, 0.0, f64::INFINITY);
                let Some((z0, z1)) = z else { continue };
                for (u, &(ra, rb, s0, s1)) in (u0..u1).zip(&columns) {
                    if v < ra || v >= rb {
                        continue;
                    }
                    // Entry and exit as in Aabb::ray_hit: the later of
                    // the slabs' entries, the earlier of their exits.
                    let near = if z0 > s0 { z0 } else { s0 };
                    let far = if z1 < s1 { z1 } else { s1 };
                    let i = v * w + u;
                    let t = near * self.norms[i];
                    if near <= far && near > 0.0 && t <= f64::from(range_m[i]) {
                        range_m[i] = t as f32;
                        hit[i] = Hit::Obstacle;
                    }
                }
            }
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
        self.stride_pixels(stride)
            .map(|i| {
                let p = self.rays[i] * f64::from(range_m[i]);
                [p.x as f32, p.y as f32, p.z as f32]
            })
            .collect()
    }

    /// The points of a range image in the world frame, every `stride`-th
    /// pixel in both directions, and the camera's optical centre.
    pub fn cloud(&self, range_m: &[f32], pose: &Pose2, stride: usize) -> ([f64; 3], Vec<[f32; 3]>) {
        self.cloud_with(&self.stride_rays(stride), range_m, pose, stride)
    }

    /// The rays of the pixels a cloud of `stride` reads, in its order.
    pub fn stride_rays(&self, stride: usize) -> Vec<Vector3<f64>> {
        self.stride_pixels(stride).map(|i| self.rays[i]).collect()
    }

    /// The pixels a cloud of `stride` reads, in its order.
    fn stride_pixels(&self, stride: usize) -> impl Iterator<Item = usize> {
        let (w, h) = (self.model.width_px as usize, self.model.height_px as usize);
        let stride = stride.max(1);
        (0..h)
            .step_by(stride)
            .flat_map(move |v| (0..w).step_by(stride).map(move |u| v * w + u))
    }

    /// [`cloud`](Self::cloud) with the rays of [`stride_rays`](Self::stride_rays)
    /// computed once (a sensor keeps them), read in order.
    pub fn cloud_with(
        &self,
        rays: &[Vector3<f64>],
        range_m: &[f32],
        pose: &Pose2,
        stride: usize,
    ) -> ([f64; 3], Vec<[f32; 3]>) {
        let mut pts = Vec::new();
        let origin = self.cloud_into(rays, range_m, pose, stride, &mut pts);
        (origin, pts)
    }

    /// [`cloud_with`](Self::cloud_with) into `pts` (reused); returns the
    /// camera's optical centre.
    pub fn cloud_into(
        &self,
        rays: &[Vector3<f64>],
        range_m: &[f32],
        pose: &Pose2,
        stride: usize,
        pts: &mut Vec<[f32; 3]>,
    ) -> [f64; 3] {
        let origin = self.model.world_from_camera(pose) * Point3::origin();
        let (sin, cos) = pose.yaw.sin_cos();
        let (w, h) = (self.model.width_px as usize, self.model.height_px as usize);
        let stride = stride.max(1);
        pts.clear();
        let mut rays = rays.iter();
        // Loops, not stride_pixels: its flat_map does not inline here.
        for v in (0..h).step_by(stride) {
            let row = &range_m[v * w..(v + 1) * w];
            for (r, d) in row.iter().step_by(stride).zip(rays.by_ref()) {
                let r = f64::from(*r);
                let dir = Vector3::new(cos * d.x - sin * d.y, sin * d.x + cos * d.y, d.z);
                let p = origin + dir * r;
                pts.push([p.x as f32, p.y as f32, p.z as f32]);
            }
        }
        [origin.x, origin.y, origin.z]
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

    #[test]
    fn every_pixel_sees_what_a_ray_cast_through_the_world_sees() {
        // The renderer's split slab test against World::ray_cast_labelled
        // (Aabb::ray_hit per box), pixel by pixel, from poses all over both
        // worlds: in the open, beside walls, facing corners, boxes behind.
        let cam = CameraModel::default();
        let renderer = cam.renderer();
        let (w, h) = (cam.width_px as usize, cam.height_px as usize);
        let mut checked = 0;
        for world in [World::open(), World::load("room", 0.0).unwrap()] {
            for k in 0..6 {
                let t = f64::from(k);
                let pose = Pose2::new(-4.0 + 1.7 * t, -5.0 + 1.9 * t, 0.3 + 1.1 * t);
                let img = renderer.render(&world, &pose);
                let wfc = cam.world_from_camera(&pose);
                let origin = wfc * Point3::origin();
                for v in (0..h).step_by(3) {
                    for u in (0..w).step_by(3) {
                        let i = v * w + u;
                        let dir = wfc * cam.ray(u as f64 + 0.5, v as f64 + 0.5);
                        let want = world.ray_cast_labelled(&origin, &dir, cam.background_m);
                        let (range, hit) = (f64::from(img.range_m[i]), img.hit[i]);
                        match want {
                            None => assert_eq!(hit, Hit::Background, "{pose:?} ({u}, {v})"),
                            Some((t, is_box)) => {
                                let class = if is_box { Hit::Obstacle } else { Hit::Ground };
                                assert_eq!(hit, class, "{pose:?} ({u}, {v})");
                                assert!(
                                    (range - t).abs() < 1e-5,
                                    "{pose:?} ({u}, {v}): {range} vs {t}"
                                );
                            }
                        }
                        checked += usize::from(hit == Hit::Obstacle);
                    }
                }
            }
        }
        assert!(checked > 10_000, "only {checked} obstacle pixels");
    }
}
