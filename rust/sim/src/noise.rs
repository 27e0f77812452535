//! The paper's depth-noise model (Sec. V-A), applied to a rendered range
//! image.
//!
//! 1. Canny edges on the range image (normalised to 8 bits over
//!    [0, background]), i.e. abrupt changes in depth.
//! 2. Edges on the horizon — where no obstacle is involved, only ground
//!    and background — are ignored; an edge pixel that fell on the
//!    ground or background next to an obstacle is relocated onto the
//!    adjacent obstacle pixel (the nearest one in its 3 × 3 neighbourhood).
//! 3. For each edge pixel p_e beyond the perfect-sensing distance s, every
//!    pixel p_w of the w × w window around it with pixel distance
//!    d(p_e, p_w) ≤ w gets
//!    i(p_w) ← max[i(p_w), ρ·i(p_w)·(w − d(p_e, p_w))·d(s, i(p_w))² + σ],
//!    σ ~ N(a·d(s, i), b·d(s, i)²), with d(s, i) = max(0, i − s) (no noise
//!    within s) and b·d² read as the variance. Every window reads the
//!    original range; the maximum over overlapping windows is kept. Only
//!    the pixels a cloud reads are computed (and drawn for); the others
//!    keep their noise-free range.
//!
//! Read literally, the update moves edge pixels *away*, by up to tens of
//! metres at long range: their points land behind the obstacle, and their
//! rays clear the obstacle's edge voxels. That is how the noise erodes far
//! obstacles into uncertain cells.
//!
//! The formula admits other readings; [`Reading`] makes the defensible ones
//! selectable (docs/DESIGN.md §25), today's literal one
//! being the default.

use crate::camera::{DepthImage, Hit};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// ρ, a, b, s and w of Sec. V-A, and the Canny thresholds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NoiseModel {
    pub rho: f64,
    pub a: f64,
    pub b: f64,
    /// Perfect-sensing distance s (m).
    pub perfect_m: f64,
    /// Window size w (pixels).
    pub window_px: u32,
    /// Canny hysteresis thresholds on the 8-bit image's gradient.
    pub canny_low: f32,
    pub canny_high: f32,
    /// How the update formula is read.
    pub reading: Reading,
}

/// The readings of the update formula that the paper's text admits.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Reading {
    pub image: NoiseImage,
    pub update: NoiseUpdate,
    pub window: NoiseWindow,
    pub sigma: SigmaReading,
}

/// Which image i(p) is: the range along the ray, or the depth along the
/// optical axis that a depth camera (Gazebo's among them) publishes.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum NoiseImage {
    #[default]
    Range,
    Depth,
}

/// `max`: i ← max[i, ρ·i·(w − d)·d(s, i)² + σ] as printed; `additive`:
/// i ← i + ρ·(w − d)·d(s, i)² + σ, a displacement added to the reading
/// (which σ can also shorten).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum NoiseUpdate {
    #[default]
    Max,
    Additive,
}

/// `disc`: the pixels within w of the edge pixel; `square`: the square
/// window of side w around it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum NoiseWindow {
    #[default]
    Disc,
    Square,
}

/// Whether b·d² in N(a·d, b·d²) is the variance or the standard deviation.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SigmaReading {
    #[default]
    Variance,
    Std,
}

impl Reading {
    /// A reading by name: `literal` (the default) or one alternative —
    /// `depth`, `additive`, `square`, `sigma-std`.
    pub fn named(name: &str) -> Option<Self> {
        let r = Self::default();
        Some(match name {
            "literal" => r,
            "depth" => Self {
                image: NoiseImage::Depth,
                ..r
            },
            "additive" => Self {
                update: NoiseUpdate::Additive,
                ..r
            },
            "square" => Self {
                window: NoiseWindow::Square,
                ..r
            },
            "sigma-std" => Self {
                sigma: SigmaReading::Std,
                ..r
            },
            _ => return None,
        })
    }
}

impl Default for NoiseModel {
    fn default() -> Self {
        Self::high()
    }
}

impl NoiseModel {
    /// ρ = 0.01, a = 0.05, b = 0.002.
    pub fn low() -> Self {
        Self {
            rho: 0.01,
            a: 0.05,
            b: 0.002,
            perfect_m: 3.0,
            window_px: 10,
            canny_low: 20.0,
            canny_high: 40.0,
            reading: Reading::default(),
        }
    }

    /// ρ = 0.05, a = 0.125, b = 0.005.
    pub fn high() -> Self {
        Self {
            rho: 0.05,
            a: 0.125,
            b: 0.005,
            ..Self::low()
        }
    }

    /// Checks the values; the error names the field. (Canny's thresholds
    /// must be positive with low ≤ high: imageproc's Canny, which the
    /// simulator's reproduces, requires it.)
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [
            ("rho", self.rho),
            ("a", self.a),
            ("b", self.b),
            ("perfect_m", self.perfect_m),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("noise `{name}` must be finite and ≥ 0, got {v}"));
            }
        }
        if !(self.canny_low.is_finite()
            && self.canny_low > 0.0
            && self.canny_high.is_finite()
            && self.canny_high >= self.canny_low)
        {
            return Err(format!(
                "noise Canny thresholds must satisfy 0 < low ≤ high, got {} and {}",
                self.canny_low, self.canny_high
            ));
        }
        Ok(())
    }

    /// A preset by name: `low`, `high` or `none`.
    pub fn preset(name: &str) -> Option<Option<Self>> {
        match name {
            "low" => Some(Some(Self::low())),
            "high" => Some(Some(Self::high())),
            "none" => Some(None),
            _ => None,
        }
    }

    /// The edge pixels the noise acts on (after the horizon rule and the
    /// relocation onto obstacles), sorted and distinct.
    pub fn edge_pixels(&self, image: &DepthImage, background_m: f64) -> Vec<usize> {
        let mut scratch = NoiseScratch::default();
        self.edge_pixels_into(image, background_m, &mut scratch);
        scratch.edges
    }

    /// [`edge_pixels`](Self::edge_pixels) into `scratch.edges`.
    fn edge_pixels_into(&self, image: &DepthImage, background_m: f64, scratch: &mut NoiseScratch) {
        let NoiseScratch {
            gray,
            canny,
            edges: out,
            ..
        } = scratch;
        out.clear();
        let (w, h) = (image.width, image.height);
        // Only edges on obstacle pixels beyond s can carry noise, and a kept
        // edge lies on or next to one. Canny runs on their bounding box with
        // a margin wider than its smoothing and gradient support, which
        // gives the same edges there at a fraction of the cost.
        const MARGIN: usize = 8;
        let (mut u0, mut u1, mut v0, mut v1) = (usize::MAX, 0, usize::MAX, 0);
        for v in 0..h {
            let row = v * w..(v + 1) * w;
            let far =
                |(r, hit): (&f32, &Hit)| *hit == Hit::Obstacle && f64::from(*r) > self.perfect_m;
            let cells = image.range_m[row.clone()].iter().zip(&image.hit[row]);
            if let Some(first) = cells.clone().position(far) {
                let last = w - 1 - cells.rev().position(far).unwrap_or(0);
                u0 = u0.min(first);
                u1 = u1.max(last);
                v0 = v0.min(v);
                v1 = v1.max(v);
            }
        }
        if u0 == usize::MAX {
            return;
        }
        let (u0, v0) = (u0.saturating_sub(MARGIN), v0.saturating_sub(MARGIN));
        let (u1, v1) = ((u1 + MARGIN).min(w - 1), (v1 + MARGIN).min(h - 1));
        let scale = 255.0 / background_m;
        let (bw, bh) = (u1 - u0 + 1, v1 - v0 + 1);
        gray.clear();
        for v in v0..=v1 {
            gray.extend(image.range_m[v * w + u0..=v * w + u1].iter().map(|r| {
                // round() without its libm call: the values are ≥ 0.
                let x = (f64::from(*r) * scale).clamp(0.0, 255.0);
                let t = x as u32;
                (t + u32::from(x - f64::from(t) >= 0.5)) as u8
            }));
        }
        let edges = crate::canny::canny_into(canny, gray, bw, bh, self.canny_low, self.canny_high);
        for v in v0..=v1 {
            for u in u0..=u1 {
                if !edges[(v - v0) * bw + (u - u0)] {
                    continue;
                }
                let i = v * w + u;
                if image.hit[i] == Hit::Obstacle {
                    out.push(i);
                    continue;
                }
                // Relocate onto the nearest adjacent obstacle pixel, if any.
                let mut best: Option<usize> = None;
                for dv in -1i64..=1 {
                    for du in -1i64..=1 {
                        let (uu, vv) = (u as i64 + du, v as i64 + dv);
                        if uu < 0 || vv < 0 || uu >= w as i64 || vv >= h as i64 {
                            continue;
                        }
                        let j = vv as usize * w + uu as usize;
                        if image.hit[j] == Hit::Obstacle
                            && best.is_none_or(|b| image.range_m[j] < image.range_m[b])
                        {
                            best = Some(j);
                        }
                    }
                }
                out.extend(best);
            }
        }
        out.sort_unstable();
        out.dedup();
    }

    /// The noisy range image at the pixels a cloud of `stride` reads
    /// (every `stride`-th pixel in both directions, the only ones anything
    /// reads afterwards); the other pixels keep their noise-free range.
    /// `cos` holds each pixel's cosine to the optical axis (depth = range ·
    /// cos), for the depth-image reading. Stride 1 is the whole image.
    pub fn apply<R: Rng>(
        &self,
        image: &DepthImage,
        background_m: f64,
        cos: &[f32],
        stride: usize,
        rng: &mut R,
    ) -> Vec<f32> {
        let mut out = Vec::new();
        let mut scratch = NoiseScratch::default();
        self.apply_into(
            image,
            background_m,
            cos,
            stride,
            rng,
            &mut out,
            &mut scratch,
        );
        out
    }

    /// [`apply`](Self::apply) into `out`, with the working buffers of
    /// `scratch` (a sensor keeps both from frame to frame).
    #[allow(clippy::too_many_arguments)]
    pub fn apply_into<R: Rng>(
        &self,
        image: &DepthImage,
        background_m: f64,
        cos: &[f32],
        stride: usize,
        rng: &mut R,
        out: &mut Vec<f32>,
        scratch: &mut NoiseScratch,
    ) {
        match self.reading.image {
            NoiseImage::Range => self.apply_to(image, background_m, stride, rng, out, scratch),
            NoiseImage::Depth => {
                let depth = DepthImage {
                    range_m: image.range_m.iter().zip(cos).map(|(r, c)| r * c).collect(),
                    ..image.clone()
                };
                // Back to ranges where the noise moved a depth; elsewhere the
                // range itself, not its round trip through z (which can move
                // the last bit and would count as noise).
                self.apply_to(&depth, background_m, stride, rng, out, scratch);
                for (((o, d), c), r) in out
                    .iter_mut()
                    .zip(&depth.range_m)
                    .zip(cos)
                    .zip(&image.range_m)
                {
                    *o = if o == d { *r } else { *o / c.max(1e-3) };
                }
            }
        }
    }

    /// The model on `image`, whatever its pixels hold, at the pixels of
    /// `stride`, into `out`.
    ///
    /// Each pixel's value depends only on the original image and its own
    /// draws, so leaving out the pixels nobody reads changes no read
    /// pixel's distribution; it leaves out three quarters of the window
    /// work and the random draws at stride 2 (docs/DESIGN.md §27).
    fn apply_to<R: Rng>(
        &self,
        image: &DepthImage,
        background_m: f64,
        stride: usize,
        rng: &mut R,
        out: &mut Vec<f32>,
        scratch: &mut NoiseScratch,
    ) {
        let (w, h) = (image.width as i64, image.height as i64);
        let stride = stride.max(1) as i64;
        let wf = f64::from(self.window_px);
        // Disc: |(du, dv)| ≤ w; square of side w: |du|, |dv| ≤ w / 2.
        let (reach, square) = match self.reading.window {
            NoiseWindow::Disc => (i64::from(self.window_px), false),
            NoiseWindow::Square => (i64::from(self.window_px / 2), true),
        };
        let s = self.perfect_m;
        let additive = self.reading.update == NoiseUpdate::Additive;
        out.clear();
        out.extend_from_slice(&image.range_m);
        self.edge_pixels_into(image, background_m, scratch);
        // Additive: the largest candidate over the windows replaces the
        // reading, even when σ makes it shorter.
        let touched = &mut scratch.touched;
        touched.clear();
        touched.resize(if additive { out.len() } else { 0 }, false);
        // The window by rows: (dv, first du, w − d for du, du + 1, …). A
        // disc's row is contiguous too (|du| up to a bound).
        let rows: Vec<(i64, i64, Vec<f64>)> = (-reach..=reach)
            .filter_map(|dv| {
                let row: Vec<(i64, f64)> = (-reach..=reach)
                    .map(|du| (du, ((du * du + dv * dv) as f64).sqrt()))
                    .filter(|&(_, d)| square || d <= wf)
                    .map(|(du, d)| (du, wf - d))
                    .collect();
                let first = row.first()?.0;
                Some((dv, first, row.into_iter().map(|(_, wd)| wd).collect()))
            })
            .collect();
        // σ's spread per metre of d(s, i) (Variance) or per square metre (Std).
        let (sqrt_b, std) = (self.b.sqrt(), self.reading.sigma == SigmaReading::Std);
        for &e in &scratch.edges {
            if f64::from(image.range_m[e]) <= s {
                continue;
            }
            let (eu, ev) = ((e as i64) % w, (e as i64) / w);
            // Every read pixel of the window inside the image, in scan
            // order: the order the random draws are taken in.
            for (dv, first, row) in &rows {
                let v = ev + dv;
                if v < 0 || v >= h || v % stride != 0 {
                    continue;
                }
                let base = (v * w) as usize;
                // The first column ≥ 0 of the window that is a multiple of
                // the stride, and the window's last column in the image.
                let lo = (eu + first).max(0);
                let lo = lo + (stride - lo % stride) % stride;
                let hi = (eu + first + row.len() as i64 - 1).min(w - 1);
                for u in (lo..=hi).step_by(stride as usize) {
                    let wd = row[(u - eu - first) as usize];
                    let j = base + u as usize;
                    let i = f64::from(image.range_m[j]);
                    let ds = (i - s).max(0.0);
                    if ds == 0.0 {
                        continue;
                    }
                    let spread = if std { self.b * ds * ds } else { sqrt_b * ds };
                    let sigma = self.a * ds + spread * standard_normal(rng);
                    if additive {
                        let push = self.rho * wd.max(0.0) * ds * ds;
                        let candidate = (i + push + sigma) as f32;
                        if !touched[j] || candidate > out[j] {
                            out[j] = candidate.max(0.05);
                            touched[j] = true;
                        }
                    } else {
                        let candidate = self.rho * i * wd * ds * ds + sigma;
                        // A select, not a branch: whether a window raises
                        // a pixel is a coin toss for the predictor.
                        let o = out[j];
                        out[j] = if candidate > f64::from(o) {
                            candidate as f32
                        } else {
                            o
                        };
                    }
                }
            }
        }
    }
}

/// The noise model's working buffers, kept from frame to frame: the gray
/// image Canny runs on, Canny's own, the edge pixels and the additive
/// reading's marks. Allocating them per frame made the allocator hand
/// pages back to the system and fault them in again every frame.
#[derive(Debug, Default, Clone)]
pub struct NoiseScratch {
    gray: Vec<u8>,
    canny: crate::canny::Scratch,
    edges: Vec<usize>,
    touched: Vec<bool>,
}

/// A standard normal draw (rand_distr's ziggurat: the noise model draws
/// one per pixel of every edge window, hundreds of thousands a frame).
pub fn standard_normal<R: Rng>(rng: &mut R) -> f64 {
    use rand_distr::Distribution;
    rand_distr::StandardNormal.sample(rng)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_values_are_refused_by_name() {
        assert!(NoiseModel::low().validate().is_ok() && NoiseModel::high().validate().is_ok());
        let bad = |m: NoiseModel| m.validate().unwrap_err();
        assert!(bad(NoiseModel {
            rho: f64::NAN,
            ..NoiseModel::high()
        })
        .contains("`rho`"));
        assert!(bad(NoiseModel {
            b: -1.0,
            ..NoiseModel::high()
        })
        .contains("`b`"));
        assert!(bad(NoiseModel {
            canny_low: 50.0,
            ..NoiseModel::high()
        })
        .contains("Canny"));
        assert!(bad(NoiseModel {
            canny_low: 0.0,
            ..NoiseModel::high()
        })
        .contains("Canny"));
    }
    use crate::camera::CameraModel;
    use crate::world::{Aabb, World};
    use nbv_core::Pose2;

    fn scene(distance: f64) -> (CameraModel, DepthImage) {
        let cam = CameraModel::default();
        let mut world = World::empty([-30.0, -30.0, 30.0, 30.0], (0.0, 0.0));
        world.boxes.push(Aabb {
            min: [distance, -0.5, 0.0],
            max: [distance + 0.5, 0.5, 1.0],
        });
        let img = cam.render(&world, &Pose2::new(0.0, 0.0, 0.0));
        (cam, img)
    }

    fn changed(cam: &CameraModel, img: &DepthImage, model: &NoiseModel, seed: u64) -> (usize, f64) {
        let mut rng = nbv_core::rrt::rng_for(seed, 0);
        let noisy = model.apply(
            img,
            cam.background_m,
            &cam.renderer().cosines(),
            1,
            &mut rng,
        );
        let n = noisy
            .iter()
            .zip(&img.range_m)
            .filter(|(a, b)| a != b)
            .count();
        // Largest change on the obstacle itself (background pixels beyond
        // the range move too, but nobody maps them).
        let max = noisy
            .iter()
            .zip(&img.range_m)
            .zip(&img.hit)
            .filter(|(_, h)| **h == Hit::Obstacle)
            .map(|((a, b), _)| f64::from(a - b))
            .fold(0.0, f64::max);
        (n, max)
    }

    #[test]
    fn edges_lie_on_the_obstacle_not_on_the_horizon() {
        let (cam, img) = scene(5.0);
        let edges = NoiseModel::high().edge_pixels(&img, cam.background_m);
        assert!(!edges.is_empty());
        assert!(edges.iter().all(|&e| img.hit[e] == Hit::Obstacle));
        // An empty world has a horizon but no obstacle: no edges at all.
        let empty = cam.render(
            &World::empty([-30.0, -30.0, 30.0, 30.0], (0.0, 0.0)),
            &Pose2::new(0.0, 0.0, 0.0),
        );
        assert!(NoiseModel::high()
            .edge_pixels(&empty, cam.background_m)
            .is_empty());
    }

    #[test]
    fn no_noise_within_s_or_away_from_edges_and_more_with_distance() {
        let high = NoiseModel::high();
        // The obstacle at 2 m lies within s = 3 m: nothing changes.
        let (cam, img) = scene(2.0);
        assert_eq!(changed(&cam, &img, &high, 1).0, 0);
        // At 5 m and 8 m: changes, only near the edges, larger farther away.
        let (cam, img5) = scene(5.0);
        let (n5, max5) = changed(&cam, &img5, &high, 1);
        let (_, img8) = scene(8.0);
        let (n8, max8) = changed(&cam, &img8, &high, 1);
        assert!(n5 > 0 && n8 > 0);
        assert!(max8 > max5, "{max8} vs {max5}");
        let edges = high.edge_pixels(&img5, cam.background_m);
        let mut rng = nbv_core::rrt::rng_for(1, 0);
        let noisy = high.apply(
            &img5,
            cam.background_m,
            &cam.renderer().cosines(),
            1,
            &mut rng,
        );
        let w = img5.width as i64;
        for (j, (a, b)) in noisy.iter().zip(&img5.range_m).enumerate() {
            if a != b {
                let (u, v) = (j as i64 % w, j as i64 / w);
                let near = edges.iter().any(|&e| {
                    let (eu, ev) = (e as i64 % w, e as i64 / w);
                    ((eu - u).pow(2) + (ev - v).pow(2)) as f64 <= 100.0
                });
                assert!(near, "pixel {j} changed far from every edge");
                assert!(a > b, "noise only pushes ranges out");
            }
        }
        // Low noise changes less than high noise.
        let (n_low, _) = changed(&cam, &img8, &NoiseModel::low(), 1);
        assert!(n_low < n8, "{n_low} vs {n8}");
        // Seeded: the same seed, the same image.
        let mut r1 = nbv_core::rrt::rng_for(9, 0);
        let mut r2 = nbv_core::rrt::rng_for(9, 0);
        assert_eq!(
            high.apply(
                &img8,
                cam.background_m,
                &cam.renderer().cosines(),
                1,
                &mut r1
            ),
            high.apply(
                &img8,
                cam.background_m,
                &cam.renderer().cosines(),
                1,
                &mut r2
            )
        );
    }

    #[test]
    fn each_reading_changes_the_image_in_its_own_way() {
        let (cam, img) = scene(8.0);
        let cos = cam.renderer().cosines();
        let run = |reading: Reading| {
            let model = NoiseModel {
                reading,
                ..NoiseModel::high()
            };
            model.apply(
                &img,
                cam.background_m,
                &cos,
                1,
                &mut nbv_core::rrt::rng_for(3, 0),
            )
        };
        let literal = run(Reading::default());
        let w = img.width as i64;
        let edges = NoiseModel::high().edge_pixels(&img, cam.background_m);
        // Square window of side 10: nothing changes more than 5 pixels
        // along an axis from an edge pixel.
        let square = run(Reading::named("square").unwrap());
        for (j, (a, b)) in square.iter().zip(&img.range_m).enumerate() {
            if a != b {
                let (u, v) = (j as i64 % w, j as i64 / w);
                assert!(edges.iter().any(|&e| {
                    ((e as i64 % w) - u).abs() <= 5 && ((e as i64 / w) - v).abs() <= 5
                }));
            }
        }
        // The additive reading moves pixels by the push itself, far less
        // than the literal product with the range — and σ can shorten.
        let additive = run(Reading::named("additive").unwrap());
        let moved = |out: &[f32]| -> f64 {
            out.iter()
                .zip(&img.range_m)
                .map(|(a, b)| f64::from((a - b).abs()))
                .fold(0.0, f64::max)
        };
        assert!(moved(&additive) > 0.0 && moved(&additive) < moved(&literal));
        assert!(additive.iter().zip(&img.range_m).any(|(a, b)| a < b));
        // σ's b·d² as a standard deviation instead of a variance, and the
        // depth image instead of the range: other images.
        for name in ["sigma-std", "depth"] {
            let other = run(Reading::named(name).unwrap());
            assert_ne!(other, literal, "{name}");
        }
        assert!(Reading::named("bogus").is_none());
    }

    #[test]
    fn buffers_kept_from_frame_to_frame_change_no_pixel() {
        // Every reading, near and far scenes, both strides, through one
        // output and one scratch: each as a fresh call gives it.
        let cam = CameraModel::default();
        let cos = cam.renderer().cosines();
        let (mut out, mut scratch) = (Vec::new(), NoiseScratch::default());
        let mut seed = 0;
        for distance in [8.0, 2.0, 5.0] {
            let (_, img) = scene(distance);
            for name in ["literal", "additive", "square", "depth", "sigma-std"] {
                for stride in [2, 1] {
                    let model = NoiseModel {
                        reading: Reading::named(name).unwrap(),
                        ..NoiseModel::high()
                    };
                    seed += 1;
                    let mut rng = nbv_core::rrt::rng_for(seed, 0);
                    let fresh = model.apply(&img, cam.background_m, &cos, stride, &mut rng);
                    let mut rng = nbv_core::rrt::rng_for(seed, 0);
                    model.apply_into(
                        &img,
                        cam.background_m,
                        &cos,
                        stride,
                        &mut rng,
                        &mut out,
                        &mut scratch,
                    );
                    assert_eq!(out, fresh, "{name} at {distance} m, stride {stride}");
                }
            }
        }
    }

    #[test]
    fn a_stride_moves_exactly_the_pixels_it_reads_as_every_pixel_would() {
        let (cam, img) = scene(8.0);
        let cos = cam.renderer().cosines();
        let w = img.width;
        let read = |j: usize| (j % w).is_multiple_of(2) && (j / w).is_multiple_of(2);
        for name in ["literal", "additive", "square", "depth"] {
            // Without σ the update is a function of the image alone: at the
            // read pixels, stride 2 must give what every pixel gives.
            let exact = NoiseModel {
                a: 0.0,
                b: 0.0,
                reading: Reading::named(name).unwrap(),
                ..NoiseModel::high()
            };
            let mut rng = nbv_core::rrt::rng_for(4, 0);
            let all = exact.apply(&img, cam.background_m, &cos, 1, &mut rng);
            let two = exact.apply(&img, cam.background_m, &cos, 2, &mut rng);
            let mut moved = 0;
            for (j, (a, t)) in all.iter().zip(&two).enumerate() {
                if read(j) {
                    assert_eq!(a, t, "{name}: pixel {j}");
                    moved += usize::from(*a != img.range_m[j]);
                } else {
                    assert_eq!(*t, img.range_m[j], "{name}: pixel {j} moved");
                }
            }
            assert!(moved > 0, "{name}");
        }
        // With σ, pixels are drawn only where read, so fewer draws are
        // taken: the same stream left further back.
        let high = NoiseModel::high();
        let (mut r1, mut r2) = (nbv_core::rrt::rng_for(5, 0), nbv_core::rrt::rng_for(5, 0));
        high.apply(&img, cam.background_m, &cos, 1, &mut r1);
        high.apply(&img, cam.background_m, &cos, 2, &mut r2);
        assert_ne!(r1.next_u64(), r2.next_u64());
    }
}
