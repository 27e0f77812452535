//! The Canny edge detector of `imageproc::edges::canny` (imageproc 0.27),
//! reproduced step for step for speed.
//!
//! The noise model runs Canny on every frame, over tens of thousands of
//! pixels, and imageproc's generic filters made it the simulator's largest
//! single cost (about 65 ns a pixel). The edges are those of imageproc —
//! its Canny defines them, and the tests compare the two on rendered
//! frames and on random images, pixel for pixel — so the same arithmetic is
//! done in the same order and precision: a 7-tap Gaussian (σ = 1.4) in
//! f32, horizontally then vertically, each pass truncated to 8 bits; Sobel
//! gradients in integers; `hypot` magnitudes and `atan2` directions binned
//! to four; non-maximum suppression; hysteresis over imageproc's six
//! neighbours. What is saved is only work whose result cannot matter: a
//! pixel whose magnitude is below the low threshold is never an edge, so
//! its direction, suppression and exact magnitude are not computed.

/// σ of imageproc's Canny smoothing.
const SIGMA: f32 = 1.4;

/// imageproc's `gaussian_kernel_f32(σ)`: radius ⌈2σ⌉, normalised in f32.
fn gaussian_kernel(sigma: f32) -> Vec<f32> {
    let radius = (2.0 * sigma).ceil() as usize;
    let pdf = |x: f32| {
        (sigma * (2.0 * std::f32::consts::PI).sqrt()).recip()
            * (-x.powi(2) / (2.0 * sigma.powi(2))).exp()
    };
    let mut k = vec![0.0f32; 2 * radius + 1];
    for i in 0..=radius {
        let v = pdf(i as f32);
        k[radius + i] = v;
        k[radius - i] = v;
    }
    let sum: f32 = k.iter().sum();
    k.iter_mut().for_each(|x| *x /= sum);
    k
}

/// imageproc's `Clamp<f32> for u8` — 0 up to 0, truncation inside, 255
/// from 255 — which for numbers is Rust's saturating `as u8` (the sums here
/// are never NaN); written so, the passes vectorise.
fn clamp_u8(x: f32) -> u8 {
    x as u8
}

/// imageproc's separable blur: rows, then columns, each pass summing
/// `k[t] · pixel` in tap order from 0 in f32 with the border repeated, and
/// truncated to 8 bits. Both passes run tap by tap over a whole row of
/// accumulators, which gives each pixel the same sum in the same order and
/// lets the compiler vectorise them.
fn blur(
    src: &[u8],
    width: usize,
    height: usize,
    k: &[f32],
    Scratch { acc, rows, out, .. }: &mut Scratch,
) {
    let r = k.len() / 2;
    acc.resize(width.max(height), 0.0);
    // Every pixel of both passes is written before it is read.
    rows.resize(src.len(), 0);
    out.resize(src.len(), 0);
    for (row, out) in src.chunks_exact(width).zip(rows.chunks_exact_mut(width)) {
        let acc = &mut acc[..width];
        acc.fill(0.0);
        for (t, w) in k.iter().enumerate() {
            // Pixel x reads row[x + t − r], clamped to the row.
            for (x, a) in acc
                .iter_mut()
                .enumerate()
                .take(r.saturating_sub(t).min(width))
            {
                *a += f32::from(row[(x + t).saturating_sub(r).min(width - 1)]) * w;
            }
            let lo = r.saturating_sub(t).min(width);
            let hi = (width + r).saturating_sub(t).min(width).max(lo);
            for (a, p) in acc[lo..hi].iter_mut().zip(&row[lo + t - r..hi + t - r]) {
                *a += f32::from(*p) * w;
            }
            for (x, a) in acc.iter_mut().enumerate().skip(hi) {
                *a += f32::from(row[(x + t - r).min(width - 1)]) * w;
            }
        }
        for (o, a) in out.iter_mut().zip(acc.iter()) {
            *o = clamp_u8(*a);
        }
    }
    let acc = &mut acc[..width];
    for y in 0..height {
        acc.fill(0.0);
        for (t, w) in k.iter().enumerate() {
            let sy = (y + t).saturating_sub(r).min(height - 1);
            for (a, p) in acc.iter_mut().zip(&rows[sy * width..(sy + 1) * width]) {
                *a += f32::from(*p) * w;
            }
        }
        for (o, a) in out[y * width..(y + 1) * width].iter_mut().zip(acc.iter()) {
            *o = clamp_u8(*a);
        }
    }
}

/// imageproc's 3 × 3 Sobel gradients (`filter_clamped` over i32, the
/// border repeated): (gx, gy) of every pixel. Integer sums, so the
/// interior's plain reads and the border's clamped ones agree.
/// `width` ≥ 2.
/// Every pixel of `gx` and `gy` is written.
fn sobel(b: &[u8], width: usize, height: usize, gx: &mut Vec<i32>, gy: &mut Vec<i32>) {
    gx.resize(b.len(), 0);
    gy.resize(b.len(), 0);
    let px = |x: isize, y: isize| {
        let x = x.clamp(0, width as isize - 1) as usize;
        let y = y.clamp(0, height as isize - 1) as usize;
        i32::from(b[y * width + x])
    };
    for y in 0..height {
        let (up, down) = (y.saturating_sub(1), (y + 1).min(height - 1));
        let (ru, rc, rd) = (
            &b[up * width..(up + 1) * width],
            &b[y * width..(y + 1) * width],
            &b[down * width..(down + 1) * width],
        );
        // The interior of the row, in slices of one length (vectorised).
        let n = width - 2;
        let row = y * width + 1..y * width + 1 + n;
        let (ul, uc, ur) = (&ru[..n], &ru[1..=n], &ru[2..n + 2]);
        let (cl, cr) = (&rc[..n], &rc[2..n + 2]);
        let (dl, dc, dr) = (&rd[..n], &rd[1..=n], &rd[2..n + 2]);
        let v = |r: &[u8], k: usize| i32::from(r[k]);
        for (k, g) in gx[row.clone()].iter_mut().enumerate() {
            *g = -v(ul, k) + v(ur, k) - 2 * v(cl, k) + 2 * v(cr, k) - v(dl, k) + v(dr, k);
        }
        for (k, g) in gy[row].iter_mut().enumerate() {
            *g = -v(ul, k) - 2 * v(uc, k) - v(ur, k) + v(dl, k) + 2 * v(dc, k) + v(dr, k);
        }
        // The first and last columns, clamped.
        for x in [0, width - 1] {
            let (xi, yi) = (x as isize, y as isize);
            let i = y * width + x;
            gx[i] = -px(xi - 1, yi - 1) + px(xi + 1, yi - 1) - 2 * px(xi - 1, yi)
                + 2 * px(xi + 1, yi)
                - px(xi - 1, yi + 1)
                + px(xi + 1, yi + 1);
            gy[i] = -px(xi - 1, yi - 1) - 2 * px(xi, yi - 1) - px(xi + 1, yi - 1)
                + px(xi - 1, yi + 1)
                + 2 * px(xi, yi + 1)
                + px(xi + 1, yi + 1);
        }
    }
}

/// The working images of [`canny_into`], kept from call to call: the noise
/// model runs Canny on every frame, and allocating these few megabytes anew
/// each time had the allocator fault their pages in again every frame
/// (docs/DESIGN.md §27).
#[derive(Debug, Default, Clone)]
pub struct Scratch {
    acc: Vec<f32>,
    rows: Vec<u8>,
    out: Vec<u8>,
    gx: Vec<i32>,
    gy: Vec<i32>,
    magnitude: Vec<f32>,
    thinned: Vec<f32>,
    stack: Vec<usize>,
    edges: Vec<bool>,
}

/// The edge map of an 8-bit image (`width × height`, row-major): `true`
/// where imageproc's `canny(image, low, high)` gives 255.
pub fn canny(gray: &[u8], width: usize, height: usize, low: f32, high: f32) -> Vec<bool> {
    canny_into(&mut Scratch::default(), gray, width, height, low, high).to_vec()
}

/// [`canny`] in the buffers of `scratch`; the edge map lives there until
/// the next call.
pub fn canny_into<'a>(
    scratch: &'a mut Scratch,
    gray: &[u8],
    width: usize,
    height: usize,
    low: f32,
    high: f32,
) -> &'a [bool] {
    assert!(high >= low, "canny: high threshold below the low one");
    assert_eq!(gray.len(), width * height, "canny: image size");
    scratch.edges.clear();
    scratch.edges.resize(gray.len(), false);
    if width < 3 || height < 3 {
        return &scratch.edges; // no interior pixel: imageproc marks none either
    }
    let k = gaussian_kernel(SIGMA);
    blur(gray, width, height, &k, scratch);
    let Scratch {
        out: blurred,
        gx,
        gy,
        magnitude,
        thinned,
        stack,
        edges,
        ..
    } = scratch;
    sobel(blurred, width, height, gx, gy);
    // The magnitude, hypot in f32 as imageproc takes it — but only where
    // it can reach the low threshold. A pixel below it is never an edge and
    // never suppresses one (its neighbour at the threshold or above is
    // larger), so it is marked −1 instead. hypot is within an ulp of the
    // exact root, so a squared magnitude clearly below low² rules a pixel
    // out without the call.
    let low_sq = f64::from(low.max(0.0)).powi(2) * (1.0 - 1e-5);
    // The squared magnitudes first, in a pass of its own that vectorises:
    // |gx|, |gy| ≤ 4·255, so x² + y² < 2²⁴ is exact in f32 (the branch and
    // the call of the second pass kept the one loop scalar, at 7 % of a
    // whole episode).
    magnitude.clear();
    magnitude.extend(gx.iter().zip(gy.iter()).map(|(&x, &y)| {
        let (x, y) = (x as f32, y as f32);
        x * x + y * y
    }));
    for (m, (&x, &y)) in magnitude.iter_mut().zip(gx.iter().zip(gy.iter())) {
        if f64::from(*m) < low_sq {
            *m = -1.0;
            continue;
        }
        let g = (x as f32).hypot(y as f32);
        *m = if g >= low { g } else { -1.0 };
    }

    // Non-maximum suppression, on the interior as imageproc does it.
    const RAD_TO_DEG: f32 = 180.0 / std::f32::consts::PI;
    thinned.clear();
    thinned.resize(gray.len(), 0.0);
    for y in 1..height - 1 {
        for x in 1..width - 1 {
            let i = y * width + x;
            let g = magnitude[i];
            if g < 0.0 {
                continue; // thinned stays 0, below the low threshold
            }
            let mut angle = (gy[i] as f32).atan2(gx[i] as f32) * RAD_TO_DEG;
            if angle < 0.0 {
                angle += 180.0;
            }
            let (n1, n2) = if !(22.5..157.5).contains(&angle) {
                (i - 1, i + 1)
            } else if (22.5..67.5).contains(&angle) {
                (i + width + 1, i - width - 1)
            } else if (67.5..112.5).contains(&angle) {
                (i - width, i + width)
            } else {
                (i + width - 1, i - width + 1)
            };
            if !(g < magnitude[n1] || g < magnitude[n2]) {
                thinned[i] = g;
            }
        }
    }

    // Hysteresis: from each strong pixel, in scan order, through pixels at
    // or above the low threshold, over the six neighbours imageproc visits.
    stack.clear();
    for y in 1..height - 1 {
        for x in 1..width - 1 {
            let i = y * width + x;
            if thinned[i] < high || edges[i] {
                continue;
            }
            edges[i] = true;
            stack.push(i);
            while let Some(n) = stack.pop() {
                for m in [
                    n + 1,
                    n + width + 1,
                    n + width,
                    n - width - 1,
                    n - 1,
                    n + width - 1,
                ] {
                    if thinned[m] >= low && !edges[m] {
                        edges[m] = true;
                        stack.push(m);
                    }
                }
            }
        }
    }
    edges
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    fn reference(gray: &[u8], width: usize, height: usize, low: f32, high: f32) -> Vec<bool> {
        let img = image::GrayImage::from_raw(width as u32, height as u32, gray.to_vec()).unwrap();
        imageproc::edges::canny(&img, low, high)
            .into_raw()
            .into_iter()
            .map(|v| v == 255)
            .collect()
    }

    #[test]
    fn gives_imageprocs_edges_on_random_images() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(3);
        for case in 0..60 {
            let (width, height) = (rng.random_range(3..60), rng.random_range(3..40));
            // Blocks of random levels with noise: edges of every direction
            // and strength, plateaus, and ties.
            let levels: Vec<u8> = (0..16).map(|_| rng.random_range(0..=255)).collect();
            let noise = rng.random_range(0..40u8);
            let gray: Vec<u8> = (0..width * height)
                .map(|i| {
                    let (x, y) = (i % width, i / width);
                    let base = levels[(x / 7 + 3 * (y / 5)) % 16];
                    base.saturating_add(rng.random_range(0..=noise))
                })
                .collect();
            let (low, high) = [(20.0, 40.0), (1.0, 10.0), (5.0, 5.0), (60.0, 200.0)][case % 4];
            assert_eq!(
                canny(&gray, width, height, low, high),
                reference(&gray, width, height, low, high),
                "case {case}: {width} × {height}, thresholds {low}/{high}"
            );
        }
    }

    #[test]
    fn gives_imageprocs_edges_on_rendered_frames() {
        use crate::{CameraModel, World};
        use nbv_core::Pose2;
        let camera = CameraModel::default();
        let renderer = camera.renderer();
        let mut edges = 0;
        for (name, poses) in [
            (
                "open",
                [(-2.0, -4.0, 1.2), (3.0, -6.0, 1.57), (0.0, 2.0, -1.0)],
            ),
            (
                "room",
                [(-3.0, 0.0, 0.0), (0.0, -2.5, 0.8), (1.0, 1.0, 3.0)],
            ),
        ] {
            let world = World::load(name, 0.3).unwrap();
            for (x, y, yaw) in poses {
                let image = renderer.render(&world, &Pose2::new(x, y, yaw));
                let scale = 255.0 / camera.background_m;
                let gray: Vec<u8> = image
                    .range_m
                    .iter()
                    .map(|r| (f64::from(*r) * scale).round().clamp(0.0, 255.0) as u8)
                    .collect();
                let ours = canny(&gray, image.width, image.height, 20.0, 40.0);
                assert_eq!(
                    ours,
                    reference(&gray, image.width, image.height, 20.0, 40.0)
                );
                edges += ours.iter().filter(|e| **e).count();
            }
        }
        assert!(edges > 1000, "the frames have edges to compare ({edges})");
    }

    #[test]
    fn buffers_kept_from_call_to_call_change_no_edge() {
        // Larger, smaller and larger images through one scratch: nothing
        // of a former call may leak into the next.
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(5);
        let mut scratch = Scratch::default();
        for (width, height) in [(50, 30), (9, 7), (2, 2), (40, 35), (3, 3), (50, 30)] {
            let gray: Vec<u8> = (0..width * height)
                .map(|i| {
                    if (i % width) * 3 > width + i / width {
                        200
                    } else {
                        rng.random_range(0..30)
                    }
                })
                .collect();
            assert_eq!(
                canny_into(&mut scratch, &gray, width, height, 20.0, 40.0),
                &reference(&gray, width, height, 20.0, 40.0)[..],
                "{width} × {height}"
            );
        }
    }

    #[test]
    fn tiny_images_have_no_edges() {
        assert!(canny(&[0, 255, 0, 255], 2, 2, 1.0, 2.0).iter().all(|e| !e));
        assert_eq!(
            canny(&[0, 255, 0, 255, 0, 255, 0, 255, 0], 3, 3, 1.0, 2.0),
            reference(&[0, 255, 0, 255, 0, 255, 0, 255, 0], 3, 3, 1.0, 2.0)
        );
    }
}
