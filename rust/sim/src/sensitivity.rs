//! How much the results depend on the reading of the paper's noise model
//! (`nbv sensitivity`, docs/RESULTS.md "Noise sensitivity").
//!
//! For each reading ([`crate::episode::READINGS`]) and noise level:
//!
//! * **where moved pixels land** — every pixel of the start views that the
//!   noise moved, by where its point ends up: beyond the mapping range (its
//!   ray only clears), in range but above or below the height band the
//!   planning grid is read from, or in the band (where it can make an
//!   obstacle cell);
//! * **phantom obstacles** — obstacle cells (p ≥ 0.3, the baseline's
//!   threshold) of the map made at each start view (two frames, as before
//!   the first planning call) that lie at least two cells from every true
//!   obstacle, by their distance from the camera;
//! * **outcomes** — the protocol's S / U / F and distances of the three
//!   planners in both worlds, with fewer runs.

use crate::camera::{CameraModel, Hit};
use crate::episode::{EpisodeConfig, PlannerKind};
use crate::experiment::{table, ExperimentConfig, Row};
use crate::variation::Variation;
use crate::world::World;
use nbv_core::{OccupancyMap, Params, Pose2};
use nbv_octomap::grid::extract;
use nbv_octomap::RangeAwareMapper;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Distance bins of the phantom profile (m): [0, 1), [1, 2), … [9, ∞).
pub const PHANTOM_BINS: usize = 10;

/// Where the points of moved pixels land, counted over the views.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Landing {
    pub beyond_range: u64,
    pub above_band: u64,
    pub below_band: u64,
    pub in_band: u64,
}

impl Landing {
    pub fn total(&self) -> u64 {
        self.beyond_range + self.above_band + self.below_band + self.in_band
    }
}

/// One reading at one noise level.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Case {
    pub reading: String,
    pub noise: String,
    pub landing: Landing,
    /// Phantom obstacle cells per view, by distance bin from the camera.
    pub phantom_per_view: Vec<f64>,
    /// The outcome rows, per world.
    pub outcomes: Vec<(String, Vec<Row>)>,
}

/// What to run.
#[derive(Debug, Clone)]
pub struct SensitivityConfig {
    pub worlds: Vec<World>,
    pub readings: Vec<String>,
    pub noises: Vec<String>,
    pub runs: u32,
    pub seed: u64,
    pub params: Params,
}

impl SensitivityConfig {
    /// The (reading, noise) pairs worth running: without noise only the
    /// band's top changes anything, so `none` runs with `literal` and
    /// `no-band-top` alone.
    pub fn cases(&self) -> Vec<(String, String)> {
        let mut v = Vec::new();
        for noise in &self.noises {
            for reading in &self.readings {
                if noise == "none" && reading != "literal" && reading != "no-band-top" {
                    continue;
                }
                v.push((reading.clone(), noise.clone()));
            }
        }
        v
    }

    /// Runs every case (episodes on the current rayon pool).
    pub fn run(&self, done: impl Fn() + Sync) -> Result<Vec<Case>, String> {
        self.cases()
            .into_iter()
            .map(|(reading, noise)| {
                let mut views = Vec::new();
                for w in &self.worlds {
                    views.extend(w.starts.iter().map(|s| (w, s.pose)));
                }
                let probe = |world: &World, view: Pose2| {
                    // The world half a cell off the grid: the artefact of
                    // aligned faces is not what is measured here.
                    let cfg = EpisodeConfig::new(
                        world.clone(),
                        PlannerKind::B7,
                        &noise,
                        view,
                        self.seed,
                    )?
                    .with_reading(&reading)?;
                    Ok::<_, String>(probe_view(&cfg))
                };
                let probes: Vec<(Landing, Vec<u64>)> = views
                    .par_iter()
                    .map(|&(w, v)| probe(w, v))
                    .collect::<Result<_, _>>()?;
                let mut landing = Landing::default();
                let mut phantom = vec![0.0; PHANTOM_BINS];
                for (l, p) in &probes {
                    landing.beyond_range += l.beyond_range;
                    landing.above_band += l.above_band;
                    landing.below_band += l.below_band;
                    landing.in_band += l.in_band;
                    for (a, b) in phantom.iter_mut().zip(p) {
                        *a += *b as f64 / probes.len() as f64;
                    }
                }
                let mut outcomes = Vec::new();
                for world in &self.worlds {
                    let exp = ExperimentConfig {
                        world: world.clone(),
                        noises: vec![noise.clone()],
                        planners: vec![PlannerKind::Nbv, PlannerKind::B35, PlannerKind::B7],
                        runs: self.runs,
                        seed: self.seed,
                        groups: Vec::new(),
                        params: self.params.clone(),
                        variation: Variation::default(),
                        reading: reading.clone(),
                    };
                    let episodes: Vec<_> = exp
                        .run(|_| false, &done)?
                        .into_iter()
                        .map(|(j, r, _)| (j, r))
                        .collect();
                    outcomes.push((world.name.clone(), table(&exp, &episodes)));
                }
                Ok(Case {
                    reading,
                    noise,
                    landing,
                    phantom_per_view: phantom,
                    outcomes,
                })
            })
            .collect()
    }

    /// Episodes the run takes (for a progress bar).
    pub fn episodes(&self) -> usize {
        let starts: usize = self.worlds.iter().map(|w| w.starts.len()).sum();
        self.cases().len() * starts * self.runs as usize * 3
    }
}

/// The landing of moved pixels and the phantom profile of one start view,
/// under `cfg`'s noise and reading, without run-to-run variation.
pub fn probe_view(cfg: &EpisodeConfig) -> (Landing, Vec<u64>) {
    let mapper = RangeAwareMapper {
        max_range_m: cfg.planner.mapping_range_m(),
        ..RangeAwareMapper::default()
    };
    let offset = Variation::off().grid_offset(cfg.seed, mapper.resolution_m);
    let world = cfg.world.translated(offset.0, offset.1);
    let view = Pose2::new(
        cfg.start.x + offset.0,
        cfg.start.y + offset.1,
        cfg.start.yaw,
    );
    let camera: &CameraModel = &cfg.camera;
    let renderer = camera.renderer();
    let cosines = renderer.cosines();
    let mut rng = nbv_core::rrt::rng_for(cfg.seed, 0x5EED);
    let ex = &cfg.extraction;
    let band = (
        ex.ground_z_m + ex.band_min_z_m,
        ex.ground_z_m + ex.band_max_z_m,
    );
    let mut landing = Landing::default();
    let mut tree = mapper.new_tree().expect("valid mapper");
    for _ in 0..2 {
        let image = renderer.render(&world, &view);
        let range = match &cfg.noise {
            Some(n) => n.apply(
                &image,
                camera.background_m,
                &cosines,
                cfg.cloud_stride,
                &mut rng,
            ),
            None => image.range_m.clone(),
        };
        let (origin, cloud) = renderer.cloud(&range, &view, cfg.cloud_stride);
        let (w, h) = (image.width, image.height);
        let stride = cfg.cloud_stride.max(1);
        let pixels = (0..h)
            .step_by(stride)
            .flat_map(|v| (0..w).step_by(stride).map(move |u| v * w + u));
        for (i, p) in pixels.zip(&cloud) {
            if range[i] == image.range_m[i] || image.hit[i] == Hit::Background {
                continue;
            }
            let z = f64::from(p[2]);
            if f64::from(range[i]) > mapper.max_range_m {
                landing.beyond_range += 1;
            } else if z > band.1 {
                landing.above_band += 1;
            } else if z < band.0 {
                landing.below_band += 1;
            } else {
                landing.in_band += 1;
            }
        }
        mapper
            .insert(&mut tree, origin, &cloud)
            .expect("finite cloud");
    }
    let b = world.bounds;
    let mut phantom = vec![0u64; PHANTOM_BINS];
    let Ok(grid) = extract(&tree, b, ex) else {
        return (landing, phantom);
    };
    let g = grid.geometry();
    for iy in 0..g.height {
        for ix in 0..g.width {
            if !grid.occupancy(ix, iy).is_some_and(|p| p >= 0.3) {
                continue;
            }
            let (x, y) = g.center(ix, iy);
            let near = world
                .boxes
                .iter()
                .map(|bx| bx.distance_xy(x, y))
                .fold(f64::INFINITY, f64::min);
            if near < 2.0 * g.resolution {
                continue;
            }
            let d = view.distance_to(x, y);
            phantom[(d as usize).min(PHANTOM_BINS - 1)] += 1;
        }
    }
    (landing, phantom)
}

/// The study as Markdown: landing, phantom profile and outcome tables.
pub fn markdown(cases: &[Case], runs: u32, seed: u64) -> String {
    let mut s = String::new();
    s += "#### Where moved pixels land (start views of both worlds, two frames each)\n\n";
    s += "| Reading | Noise | moved | beyond range | above band | below band | in band |\n|---|---|---|---|---|---|---|\n";
    for c in cases {
        let l = &c.landing;
        let pct = |n: u64| {
            if l.total() == 0 {
                "–".to_string()
            } else {
                format!("{:.1} %", 100.0 * n as f64 / l.total() as f64)
            }
        };
        s += &format!(
            "| {} | {} | {} | {} | {} | {} | {} |\n",
            c.reading,
            c.noise,
            l.total(),
            pct(l.beyond_range),
            pct(l.above_band),
            pct(l.below_band),
            pct(l.in_band)
        );
    }
    s += "\n#### Phantom obstacle cells per view, by distance from the camera\n\n";
    s += "| Reading | Noise |";
    for b in 0..PHANTOM_BINS {
        if b + 1 == PHANTOM_BINS {
            s += &format!(" ≥ {b} m |");
        } else {
            s += &format!(" {b}–{} m |", b + 1);
        }
    }
    s += " total |\n|---|---|";
    s += &"---|".repeat(PHANTOM_BINS + 1);
    s += "\n";
    for c in cases {
        s += &format!("| {} | {} |", c.reading, c.noise);
        for v in &c.phantom_per_view {
            s += &format!(" {v:.1} |");
        }
        s += &format!(" {:.1} |\n", c.phantom_per_view.iter().sum::<f64>());
    }
    let mut worlds: Vec<&String> = Vec::new();
    for c in cases {
        for (w, _) in &c.outcomes {
            if !worlds.contains(&w) {
                worlds.push(w);
            }
        }
    }
    for w in worlds {
        s += &format!(
            "\n#### {w} world: S / U / F and mean distance (m), {runs} runs per start, seed {seed}\n\n"
        );
        s += "| Reading | Noise | Start | NBV | B3.5 | B7 |\n|---|---|---|---|---|---|\n";
        for c in cases {
            let Some((_, rows)) = c.outcomes.iter().find(|(name, _)| name == w) else {
                continue;
            };
            let mut groups: Vec<&String> = Vec::new();
            for r in rows {
                if !groups.contains(&&r.group) {
                    groups.push(&r.group);
                }
            }
            for g in groups {
                let cell = |p: PlannerKind| {
                    rows.iter()
                        .find(|r| &r.group == g && r.planner == p)
                        .map_or("–".to_string(), |r| {
                            format!(
                                "{}/{}/{} {}",
                                r.success,
                                r.unreachable,
                                r.failure,
                                r.distance_mean_m.map_or("–".into(), |d| format!("{d:.2}"))
                            )
                        })
                };
                s += &format!(
                    "| {} | {} | {} | {} | {} | {} |\n",
                    c.reading,
                    c.noise,
                    g,
                    cell(PlannerKind::Nbv),
                    cell(PlannerKind::B35),
                    cell(PlannerKind::B7)
                );
            }
        }
    }
    s
}

/// The phantom profiles at one noise level as a chart: one bar per reading
/// in each distance bin.
pub fn phantom_chart(cases: &[Case], noise: &str) -> crate::draw::Canvas {
    use crate::draw::{colors, Canvas};
    use embedded_graphics::pixelcolor::Rgb888;
    use embedded_graphics::prelude::Point;
    let mine: Vec<&Case> = cases.iter().filter(|c| c.noise == noise).collect();
    let palette = [
        colors::NBV,
        colors::HYPOTHESIS,
        colors::RRT,
        Rgb888::new(120, 120, 120),
        Rgb888::new(200, 160, 0),
        Rgb888::new(160, 60, 160),
    ];
    let ymax = mine
        .iter()
        .flat_map(|c| c.phantom_per_view.iter().copied())
        .fold(1.0, f64::max)
        * 1.15;
    let per_bin = mine.len() as f64 + 1.0;
    let width = PHANTOM_BINS as f64 * per_bin;
    let k = 0.5 * width / ymax;
    let mut c = Canvas::new([0.0, -0.1 * ymax * k, width, ymax * k], 900.0 / width);
    c.scale_bar = false;
    for b in 0..PHANTOM_BINS {
        let x0 = b as f64 * per_bin + 0.5;
        let at = c.px(x0, 0.0) + Point::new(0, 4);
        c.text(at, &format!("{b} m"), colors::TEXT);
        for (i, case) in mine.iter().enumerate() {
            let v = case.phantom_per_view[b];
            if v > 0.0 {
                let x = x0 + i as f64;
                c.fill_rect((x, 0.0), (x + 0.9, v * k), palette[i % palette.len()]);
            }
        }
    }
    let at = c.px(0.0, ymax * k) + Point::new(2, 2);
    c.text(
        at,
        &format!("phantom obstacle cells per view, {noise} noise (max {ymax:.1})"),
        colors::TEXT,
    );
    for (i, case) in mine.iter().enumerate() {
        c.legend(palette[i % palette.len()], case.reading.clone());
    }
    c
}
