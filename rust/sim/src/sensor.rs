//! The depth camera as the mapper sees it — render, the paper's noise
//! model, stereo noise, points — written once for the episodes, for
//! noise-free map building and for the simulator's C ABI (`nbv_sim_node`).

use crate::camera::{CameraModel, DepthImage, Renderer};
use crate::noise::NoiseModel;
use crate::variation::StereoNoise;
use crate::world::World;
use nbv_core::Pose2;
use std::time::Instant;

/// Wall-clock time (s) of one frame's steps.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FrameTimes {
    pub render_s: f64,
    pub noise_s: f64,
}

/// A depth camera with its noise: every frame is rendered from the true
/// pose, then the paper's noise model (if any) and the stereo noise are
/// applied, in that order, each drawing from its own random stream.
#[derive(Debug)]
pub struct Sensor {
    renderer: Renderer,
    /// Each pixel's cosine to the optical axis (for both noises).
    cosines: Vec<f32>,
    noise: Option<NoiseModel>,
    noise_rng: rand_pcg::Pcg64Mcg,
    stereo: Option<StereoNoise>,
    /// Every `stride`-th pixel in both directions goes into a cloud.
    stride: usize,
    /// The rays of those pixels, in the cloud's order.
    cloud_rays: Vec<nalgebra::Vector3<f64>>,
}

impl Sensor {
    /// A sensor for `camera` with the paper's `noise` (None: exact depths)
    /// drawn from `noise_rng`, and `stereo` noise on top (None: none).
    pub fn new(
        camera: &CameraModel,
        noise: Option<NoiseModel>,
        noise_rng: rand_pcg::Pcg64Mcg,
        stereo: Option<StereoNoise>,
        stride: usize,
    ) -> Self {
        let renderer = camera.renderer();
        let stride = stride.max(1);
        Self {
            cosines: renderer.cosines(),
            cloud_rays: renderer.stride_rays(stride),
            renderer,
            noise,
            noise_rng,
            stereo,
            stride,
        }
    }

    /// A noise-free sensor.
    pub fn exact(camera: &CameraModel, stride: usize) -> Self {
        Self::new(camera, None, nbv_core::rrt::rng_for(0, 0), None, stride)
    }

    pub fn renderer(&self) -> &Renderer {
        &self.renderer
    }

    /// Reads every `stride`-th pixel in both directions from now on.
    pub fn set_stride(&mut self, stride: usize) {
        if stride.max(1) != self.stride {
            self.stride = stride.max(1);
            self.cloud_rays = self.renderer.stride_rays(self.stride);
        }
    }

    /// One frame seen from `pose` (the true pose): the range of every pixel
    /// (both noises act on the pixels a cloud of the sensor's stride reads;
    /// the others keep their noise-free range), the noise-free image, and
    /// the time each step took.
    pub fn frame(&mut self, world: &World, pose: &Pose2) -> (Vec<f32>, DepthImage, FrameTimes) {
        let t0 = Instant::now();
        let image = self.renderer.render(world, pose);
        let render_s = t0.elapsed().as_secs_f64();
        let t0 = Instant::now();
        let mut range = match &self.noise {
            Some(n) => n.apply(
                &image,
                self.renderer.model.background_m,
                &self.cosines,
                self.stride,
                &mut self.noise_rng,
            ),
            None => image.range_m.clone(),
        };
        if let Some(stereo) = &mut self.stereo {
            stereo.apply(&image, &mut range, &self.cosines, self.stride);
        }
        let noise_s = t0.elapsed().as_secs_f64();
        (range, image, FrameTimes { render_s, noise_s })
    }

    /// The points of `range` in the map frame, placed with `pose` (the pose
    /// the robot believes it has), and the camera's origin there.
    pub fn cloud_in_map(&self, range: &[f32], pose: &Pose2) -> ([f64; 3], Vec<[f32; 3]>) {
        self.renderer
            .cloud_with(&self.cloud_rays, range, pose, self.stride)
    }

    /// The points of `range` in the camera frame.
    pub fn cloud_in_camera(&self, range: &[f32]) -> Vec<[f32; 3]> {
        self.renderer.cloud_in_camera(range, self.stride)
    }
}
