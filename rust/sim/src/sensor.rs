//! The depth camera as the mapper sees it — render, the paper's noise
//! model, stereo noise, points — written once for the episodes, for
//! noise-free map building and for the simulator's C ABI (`nbv_sim_node`).

use crate::camera::{CameraModel, DepthImage, Renderer};
use crate::noise::{NoiseModel, NoiseScratch};
use crate::variation::StereoNoise;
use crate::world::World;
use nbv_core::Pose2;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Instant;

/// Wall-clock time (s) of one frame's steps.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FrameTimes {
    pub render_s: f64,
    pub noise_s: f64,
}

/// What a sensor derives from its camera and stride alone: the renderer
/// (every pixel's ray, the ground image), each pixel's cosine to the
/// optical axis (for both noises) and the rays of the pixels a cloud
/// reads, in the cloud's order.
#[derive(Debug)]
struct Optics {
    renderer: Renderer,
    cosines: Vec<f32>,
    stride: usize,
    cloud_rays: Vec<nalgebra::Vector3<f64>>,
}

/// The optics of `camera` at `stride`, shared by every sensor of that
/// camera: an episode makes a sensor, and computing a quarter of a million
/// rays each time was about 3 % of an episode. The values are the same
/// however often they are computed; the last few cameras are kept.
fn optics(camera: &CameraModel, stride: usize) -> Arc<Optics> {
    const KEEP: usize = 4;
    static CACHE: Mutex<Vec<Arc<Optics>>> = Mutex::new(Vec::new());
    let mut cache = CACHE.lock().unwrap_or_else(PoisonError::into_inner);
    if let Some(o) = cache
        .iter()
        .find(|o| o.renderer.model == *camera && o.stride == stride)
    {
        return Arc::clone(o);
    }
    let renderer = camera.renderer();
    let o = Arc::new(Optics {
        cosines: renderer.cosines(),
        cloud_rays: renderer.stride_rays(stride),
        stride,
        renderer,
    });
    if cache.len() == KEEP {
        cache.remove(0);
    }
    cache.push(Arc::clone(&o));
    o
}

/// A depth camera with its noise: every frame is rendered from the true
/// pose, then the paper's noise model (if any) and the stereo noise are
/// applied, in that order, each drawing from its own random stream.
///
/// The sensor keeps the last frame — its noise-free image, its noisy
/// ranges, the cloud made of them — and reuses their buffers for the next
/// one: allocating a few megabytes per frame made glibc's allocator give
/// the pages back and fault them in again every frame (a tenth of an
/// episode's time, depending on what else the process had allocated).
#[derive(Debug)]
pub struct Sensor {
    optics: Arc<Optics>,
    noise: Option<NoiseModel>,
    noise_rng: rand_pcg::Pcg64Mcg,
    stereo: Option<StereoNoise>,
    image: DepthImage,
    range: Vec<f32>,
    noise_scratch: NoiseScratch,
    cloud: Vec<[f32; 3]>,
}

impl Sensor {
    /// A sensor for `camera` with the paper's `noise` (None: exact depths)
    /// drawn from `noise_rng`, and `stereo` noise on top (None: none),
    /// putting every `stride`-th pixel in both directions into a cloud.
    pub fn new(
        camera: &CameraModel,
        noise: Option<NoiseModel>,
        noise_rng: rand_pcg::Pcg64Mcg,
        stereo: Option<StereoNoise>,
        stride: usize,
    ) -> Self {
        Self {
            optics: optics(camera, stride.max(1)),
            noise,
            noise_rng,
            stereo,
            image: DepthImage::default(),
            range: Vec::new(),
            noise_scratch: NoiseScratch::default(),
            cloud: Vec::new(),
        }
    }

    /// A noise-free sensor.
    pub fn exact(camera: &CameraModel, stride: usize) -> Self {
        Self::new(camera, None, nbv_core::rrt::rng_for(0, 0), None, stride)
    }

    pub fn renderer(&self) -> &Renderer {
        &self.optics.renderer
    }

    /// Reads every `stride`-th pixel in both directions from now on.
    pub fn set_stride(&mut self, stride: usize) {
        if stride.max(1) != self.optics.stride {
            self.optics = optics(&self.optics.renderer.model, stride.max(1));
        }
    }

    /// Takes a frame from `pose` (the true pose) and returns the time each
    /// step took. Both noises act on the pixels a cloud of the sensor's
    /// stride reads; the others keep their noise-free range.
    pub fn frame(&mut self, world: &World, pose: &Pose2) -> FrameTimes {
        let t0 = Instant::now();
        let Optics {
            renderer,
            cosines,
            stride,
            ..
        } = &*self.optics;
        renderer.render_into(world, pose, &mut self.image);
        let render_s = t0.elapsed().as_secs_f64();
        let t0 = Instant::now();
        match &self.noise {
            Some(n) => n.apply_into(
                &self.image,
                renderer.model.background_m,
                cosines,
                *stride,
                &mut self.noise_rng,
                &mut self.range,
                &mut self.noise_scratch,
            ),
            None => {
                self.range.clear();
                self.range.extend_from_slice(&self.image.range_m);
            }
        }
        if let Some(stereo) = &mut self.stereo {
            stereo.apply(&self.image, &mut self.range, cosines, *stride);
        }
        let noise_s = t0.elapsed().as_secs_f64();
        FrameTimes { render_s, noise_s }
    }

    /// The last frame's noise-free image.
    pub fn image(&self) -> &DepthImage {
        &self.image
    }

    /// The last frame's range of every pixel, noise included.
    pub fn range(&self) -> &[f32] {
        &self.range
    }

    /// The last frame's points in the map frame, placed with `pose` (the
    /// pose the robot believes it has), and the camera's origin there.
    pub fn cloud_in_map(&mut self, pose: &Pose2) -> ([f64; 3], &[[f32; 3]]) {
        let o = &self.optics;
        let origin =
            o.renderer
                .cloud_into(&o.cloud_rays, &self.range, pose, o.stride, &mut self.cloud);
        (origin, &self.cloud)
    }

    /// The last frame's points in the camera frame.
    pub fn cloud_in_camera(&self) -> Vec<[f32; 3]> {
        self.optics
            .renderer
            .cloud_in_camera(&self.range, self.optics.stride)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sensors_of_one_camera_share_its_optics_and_a_new_stride_gets_its_own() {
        let camera = CameraModel {
            width_px: 64,
            height_px: 36,
            ..CameraModel::default()
        };
        let mut a = Sensor::exact(&camera, 2);
        let b = Sensor::exact(&camera, 2);
        assert!(Arc::ptr_eq(&a.optics, &b.optics));
        let other = Sensor::exact(
            &CameraModel {
                hfov_deg: 90.0,
                ..camera
            },
            2,
        );
        assert!(!Arc::ptr_eq(&a.optics, &other.optics));
        let world = World::load("open", 0.0).unwrap();
        let pose = world.starts[0].pose;
        a.frame(&world, &pose);
        assert_eq!(a.range(), &a.image().range_m[..]);
        assert_eq!(a.cloud_in_camera().len(), 32 * 18);
        a.set_stride(3);
        assert!(!Arc::ptr_eq(&a.optics, &b.optics));
        assert_eq!(a.cloud_in_camera().len(), 22 * 12);
        let want = camera.renderer().cloud(a.range(), &pose, 3);
        let (origin, cloud) = a.cloud_in_map(&pose);
        assert_eq!((origin, cloud.to_vec()), want);
        // The shared optics are the ones a sensor would compute itself.
        assert_eq!(a.optics.cosines, camera.renderer().cosines());
        assert_eq!(a.optics.cloud_rays, camera.renderer().stride_rays(3));
    }
}
