//! Sources of run-to-run variation that a real run has and the paper's
//! noise model alone does not give (docs/DESIGN.md §24).
//! Without them the runs from one start differ only by the
//! Gaussian term on far edge pixels, and twenty runs are twenty copies of
//! one: their confidence intervals say nothing about a robot.
//!
//! Each source is drawn per run from the episode seed, on a stream of its
//! own (switching one off leaves the others' draws unchanged), and
//! [`Variation::off`] turns them all off for tests that need one exact run.
//! They come on top of the paper's depth-noise model, which stays as it is.

use crate::camera::{DepthImage, Hit};
use crate::noise::standard_normal;
use nbv_core::geometry::wrap_angle;
use nbv_core::Pose2;
use rand::RngExt;
use serde::{Deserialize, Serialize};

/// The variation of one experiment; every field is a parameter of the run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Variation {
    /// Place the world at a uniformly random sub-cell offset against the
    /// map grid, in x and y. Off, it sits half a cell off (faces through
    /// cell centres): never on cell boundaries, where rounding would put
    /// every hit on a +x or +y face into the free cell beside it.
    pub grid_offset: bool,
    /// Start the mapper's 2 Hz frames and the planner's 1 Hz calls at
    /// random phases (they are asynchronous in ROS); off, both start with
    /// the run.
    pub clock_phase: bool,
    /// Odometry: σ of the run's scale error (fraction of the distance).
    /// The robot plans, maps and tracks with the pose it estimates;
    /// rendering, collisions and the goal use the true pose.
    pub odometry_scale_sigma: f64,
    /// Odometry: σ of the run's heading drift (degrees per metre travelled).
    pub odometry_heading_sigma_deg_per_m: f64,
    /// Actuation: σ of the multiplicative noise on the commanded speed and
    /// turn rate, drawn at every control step.
    pub actuation_sigma: f64,
    /// Stereo depth noise on every pixel with a return, on top of the
    /// paper's edge model: σ_z = σ_d · z² / (f · B), with σ_d the
    /// disparity noise (pixels), f the focal length (pixels) and B the
    /// baseline (m) — small near, growing with the square of the depth.
    pub disparity_sigma_px: f64,
    pub stereo_baseline_m: f64,
}

impl Default for Variation {
    /// Values for a ZED 2 on a Jackal: visual odometry whose drift is of
    /// the order of the 0.35 % of the distance its maker states (σ 0.5 %
    /// in scale, 0.1° per metre in heading); wheels that track commands
    /// within 5 %; 0.1 px of disparity noise on the 12 cm baseline
    /// (σ_z ≈ 3 cm at 3 m, 16 cm at 7 m with the default camera).
    fn default() -> Self {
        Self {
            grid_offset: true,
            clock_phase: true,
            odometry_scale_sigma: 0.005,
            odometry_heading_sigma_deg_per_m: 0.1,
            actuation_sigma: 0.05,
            disparity_sigma_px: 0.1,
            stereo_baseline_m: 0.12,
        }
    }
}

/// Random streams, one per source.
const OFFSET_STREAM: u64 = 0x0FF5E7;
const CLOCK_STREAM: u64 = 0xC10C;
const ODOMETRY_STREAM: u64 = 0x0D0;
const ACTUATION_STREAM: u64 = 0xAC7;
const STEREO_STREAM: u64 = 0x57E4E0;

impl Variation {
    /// Every source off: one exact run per seed.
    pub fn off() -> Self {
        Self {
            grid_offset: false,
            clock_phase: false,
            odometry_scale_sigma: 0.0,
            odometry_heading_sigma_deg_per_m: 0.0,
            actuation_sigma: 0.0,
            disparity_sigma_px: 0.0,
            stereo_baseline_m: 0.12,
        }
    }

    /// Checks the values; the error names the field.
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [
            ("odometry_scale_sigma", self.odometry_scale_sigma),
            (
                "odometry_heading_sigma_deg_per_m",
                self.odometry_heading_sigma_deg_per_m,
            ),
            ("actuation_sigma", self.actuation_sigma),
            ("disparity_sigma_px", self.disparity_sigma_px),
        ] {
            if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
                return Err(format!("variation `{name}` must be in [0, 1], got {v}"));
            }
        }
        if !(self.stereo_baseline_m.is_finite() && self.stereo_baseline_m > 0.0) {
            return Err(format!(
                "variation `stereo_baseline_m` must be > 0, got {}",
                self.stereo_baseline_m
            ));
        }
        Ok(())
    }

    /// The world's offset against the map grid (m) for a run.
    pub fn grid_offset(&self, seed: u64, resolution_m: f64) -> (f64, f64) {
        if !self.grid_offset {
            return (0.5 * resolution_m, 0.5 * resolution_m);
        }
        let mut rng = nbv_core::rrt::rng_for(seed, OFFSET_STREAM);
        (
            rng.random_range(0.0..resolution_m),
            rng.random_range(0.0..resolution_m),
        )
    }

    /// The steps (of `period_steps`) by which the mapper's and the
    /// planner's clocks lag the start of the run.
    pub fn clock_phases(&self, seed: u64, map_steps: u64, plan_steps: u64) -> (u64, u64) {
        if !self.clock_phase {
            return (0, 0);
        }
        let mut rng = nbv_core::rrt::rng_for(seed, CLOCK_STREAM);
        (
            rng.random_range(0..map_steps.max(1)),
            rng.random_range(0..plan_steps.max(1)),
        )
    }

    /// The run's odometry.
    pub fn odometry(&self, seed: u64, start: Pose2) -> Odometry {
        let mut rng = nbv_core::rrt::rng_for(seed, ODOMETRY_STREAM);
        let scale = self.odometry_scale_sigma * standard_normal(&mut rng);
        let heading =
            self.odometry_heading_sigma_deg_per_m.to_radians() * standard_normal(&mut rng);
        Odometry {
            scale_error: scale,
            heading_rate_rad_per_m: heading,
            estimate: start,
        }
    }

    /// The run's actuation noise.
    pub fn actuation(&self, seed: u64) -> Actuation {
        Actuation {
            sigma: self.actuation_sigma,
            rng: nbv_core::rrt::rng_for(seed, ACTUATION_STREAM),
        }
    }

    /// The run's stereo depth noise for a camera of focal length `focal_px`.
    pub fn stereo(&self, seed: u64, focal_px: f64) -> StereoNoise {
        StereoNoise {
            k_per_m: self.disparity_sigma_px / (focal_px * self.stereo_baseline_m),
            rng: nbv_core::rrt::rng_for(seed, STEREO_STREAM),
        }
    }
}

/// What a run draws from its seed before it starts. The episodes and the
/// ROS simulator node both take their run from here, so that one seed
/// puts the world at the same offset and gives the same noise in both.
#[derive(Debug, Clone)]
pub struct RunDraws {
    /// The world's offset against the map grid (m): the run's world is the
    /// world file's moved by it.
    pub offset: (f64, f64),
    /// Starts at the start moved by the offset.
    pub odometry: Odometry,
    pub actuation: Actuation,
    pub stereo: StereoNoise,
}

impl Variation {
    /// The draws of the run of `seed` on a map grid of `resolution_m`, from
    /// `start` (in the world file's frame), with a camera of `focal_px`.
    pub fn draws(&self, seed: u64, resolution_m: f64, start: Pose2, focal_px: f64) -> RunDraws {
        let offset = self.grid_offset(seed, resolution_m);
        let start = Pose2::new(start.x + offset.0, start.y + offset.1, start.yaw);
        RunDraws {
            offset,
            odometry: self.odometry(seed, start),
            actuation: self.actuation(seed),
            stereo: self.stereo(seed, focal_px),
        }
    }
}

/// What the robot believes its pose is: the true motion of each step with
/// the run's scale error and heading drift.
#[derive(Debug, Clone, Copy)]
pub struct Odometry {
    pub scale_error: f64,
    pub heading_rate_rad_per_m: f64,
    pub estimate: Pose2,
}

impl Odometry {
    /// Integrates the true motion from `before` to `after`.
    pub fn update(&mut self, before: &Pose2, after: &Pose2) {
        // The step in the robot's frame, as wheel and visual odometry see it.
        let (s, c) = before.yaw.sin_cos();
        let (dx, dy) = (after.x - before.x, after.y - before.y);
        let (fx, fy) = (c * dx + s * dy, -s * dx + c * dy);
        let turn = wrap_angle(after.yaw - before.yaw);
        let d = fx.hypot(fy);
        let k = 1.0 + self.scale_error;
        let e = self.estimate;
        let (se, ce) = e.yaw.sin_cos();
        self.estimate = Pose2::new(
            e.x + k * (ce * fx - se * fy),
            e.y + k * (se * fx + ce * fy),
            wrap_angle(e.yaw + turn + self.heading_rate_rad_per_m * d),
        );
    }
}

/// Multiplicative noise on velocity commands.
#[derive(Debug, Clone)]
pub struct Actuation {
    sigma: f64,
    rng: rand_pcg::Pcg64Mcg,
}

impl Actuation {
    /// The command the wheels carry out.
    pub fn apply(&mut self, (v, w): (f64, f64)) -> (f64, f64) {
        if self.sigma == 0.0 {
            return (v, w);
        }
        let a = 1.0 + self.sigma * standard_normal(&mut self.rng);
        let b = 1.0 + self.sigma * standard_normal(&mut self.rng);
        (v * a, w * b)
    }
}

/// Per-pixel stereo depth noise.
#[derive(Debug, Clone)]
pub struct StereoNoise {
    /// σ_z / z² (1/m).
    k_per_m: f64,
    rng: rand_pcg::Pcg64Mcg,
}

impl StereoNoise {
    /// Adds the noise to `range` (the image after the paper's model) at the
    /// pixels a cloud of `stride` reads — the only ones anything reads
    /// afterwards — where the ray met something. `cos` is each pixel's
    /// cosine to the optical axis (z = range · cos).
    pub fn apply(&mut self, image: &DepthImage, range: &mut [f32], cos: &[f32], stride: usize) {
        if self.k_per_m == 0.0 {
            return;
        }
        let (w, h) = (image.width, image.height);
        let stride = stride.max(1);
        for v in (0..h).step_by(stride) {
            let row = v * w..(v + 1) * w;
            let pixels = range[row.clone()]
                .iter_mut()
                .zip(&cos[row.clone()])
                .zip(&image.hit[row])
                .step_by(stride);
            for ((r, c), hit) in pixels {
                if *hit == Hit::Background {
                    continue;
                }
                let (r0, c) = (f64::from(*r), f64::from(*c).max(1e-3));
                // A depth error dz = k·z²·N(0, 1), z = r·cos, moves the
                // point by dz / cos along the ray: k·cos·r²·N(0, 1).
                let dr = self.k_per_m * c * r0 * r0 * standard_normal(&mut self.rng);
                *r = (r0 + dr).max(0.05) as f32;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn odometry_without_errors_follows_the_truth_and_with_them_drifts() {
        let start = Pose2::new(1.0, 2.0, 0.3);
        let path: Vec<Pose2> = (0..=100)
            .map(|k| {
                let t = f64::from(k) * 0.05;
                Pose2::new(
                    1.0 + t * 0.3f64.cos(),
                    2.0 + t * 0.3f64.sin(),
                    0.3 + 0.1 * t,
                )
            })
            .collect();
        let mut exact = Variation::off().odometry(1, start);
        let mut drifting = Variation {
            odometry_scale_sigma: 0.05,
            odometry_heading_sigma_deg_per_m: 2.0,
            ..Variation::off()
        }
        .odometry(1, start);
        for w in path.windows(2) {
            exact.update(&w[0], &w[1]);
            drifting.update(&w[0], &w[1]);
        }
        let end = path.last().unwrap();
        assert!(exact.estimate.distance(end) < 1e-9);
        assert!(drifting.estimate.distance(end) > 1e-3);
    }

    #[test]
    fn draws_repeat_per_seed_and_differ_between_seeds() {
        let v = Variation::default();
        assert_eq!(v.grid_offset(3, 0.25), v.grid_offset(3, 0.25));
        assert_ne!(v.grid_offset(3, 0.25), v.grid_offset(4, 0.25));
        let (x, y) = v.grid_offset(5, 0.25);
        assert!((0.0..0.25).contains(&x) && (0.0..0.25).contains(&y));
        assert_eq!(Variation::off().grid_offset(5, 0.25), (0.125, 0.125));
        assert_eq!(Variation::off().clock_phases(5, 10, 20), (0, 0));
        let (m, p) = v.clock_phases(5, 10, 20);
        assert!(m < 10 && p < 20);
        assert!(Variation {
            actuation_sigma: 2.0,
            ..v
        }
        .validate()
        .is_err());
    }
}
