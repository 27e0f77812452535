//! The paper's evaluation protocol (Sec. V-D, V-E): one episode per start ×
//! run × planner × noise level, in parallel, and the results table —
//! S / U / F, mean travelled distance over the successes ± 95 % confidence
//! interval, and Diff. % = (baseline − NBV) / NBV.
//!
//! Every episode's seed derives from the experiment seed, the start and the
//! run (not from the order of execution), and the same (start, run) pair
//! gets the same seed under every planner, so results do not depend on
//! `--jobs` and the planners face the same draws where they can.

use crate::episode::{self, EpisodeConfig, EpisodeResult, EpisodeTrace, Outcome, PlannerKind};
use crate::variation::Variation;
use crate::world::World;
use nbv_core::Params;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// What to run.
#[derive(Debug, Clone)]
pub struct ExperimentConfig {
    pub world: World,
    /// Noise presets in table order (`low`, `high`, `none`).
    pub noises: Vec<String>,
    pub planners: Vec<PlannerKind>,
    pub runs: u32,
    pub seed: u64,
    /// Only these start groups (all when empty).
    pub groups: Vec<String>,
    pub params: Params,
    /// Run-to-run variation ([`Variation::off`] for exact replicas).
    pub variation: Variation,
    /// The noise model's reading (one of [`episode::READINGS`]).
    pub reading: String,
}

/// One row of the table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    pub noise: String,
    pub group: String,
    pub planner: PlannerKind,
    pub success: u32,
    pub unreachable: u32,
    pub failure: u32,
    pub distance_mean_m: Option<f64>,
    /// Standard deviation of the successes' distances: zero means the runs
    /// were replicas.
    pub distance_sd_m: Option<f64>,
    pub distance_ci95_m: Option<f64>,
    /// (this planner − NBV) / NBV in %, null for NBV itself or without successes.
    pub diff_pct: Option<f64>,
}

/// `results.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Results {
    pub world: String,
    pub runs: u32,
    pub seed: u64,
    pub variation: Variation,
    pub reading: String,
    pub rows: Vec<Row>,
}

/// One planned episode of the protocol.
#[derive(Debug, Clone)]
pub struct Job {
    pub noise: String,
    pub group: String,
    pub start_index: usize,
    pub run: u32,
    pub planner: PlannerKind,
    pub seed: u64,
}

/// The episode seed of (start, run): independent of planner and order.
pub fn episode_seed(seed: u64, start_index: usize, run: u32, noise: &str) -> u64 {
    use rand::Rng;
    let noise_code = noise
        .bytes()
        .fold(0u64, |h, b| h.wrapping_mul(131).wrapping_add(u64::from(b)));
    let stream = (start_index as u64) << 32 | u64::from(run);
    nbv_core::rrt::rng_for(seed ^ noise_code.rotate_left(17), stream).next_u64()
}

/// Groups in the paper's row order, then any others in file order.
pub fn group_order(world: &World) -> Vec<String> {
    let mut out: Vec<String> = ["left", "center", "right"]
        .iter()
        .filter(|g| world.starts.iter().any(|s| s.group == **g))
        .map(|g| g.to_string())
        .collect();
    for s in &world.starts {
        if !out.contains(&s.group) {
            out.push(s.group.clone());
        }
    }
    out
}

impl ExperimentConfig {
    /// Every episode, in table order.
    pub fn jobs(&self) -> Vec<Job> {
        let mut jobs = Vec::new();
        for noise in &self.noises {
            for group in group_order(&self.world) {
                if !self.groups.is_empty() && !self.groups.contains(&group) {
                    continue;
                }
                for (start_index, s) in self.world.starts.iter().enumerate() {
                    if s.group != group {
                        continue;
                    }
                    for run in 0..self.runs {
                        for &planner in &self.planners {
                            let seed = episode_seed(self.seed, start_index, run, noise);
                            jobs.push(Job {
                                noise: noise.clone(),
                                group: group.clone(),
                                start_index,
                                run,
                                planner,
                                seed,
                            });
                        }
                    }
                }
            }
        }
        jobs
    }

    pub fn episode_config(&self, job: &Job) -> Result<EpisodeConfig, String> {
        let start = self.world.starts[job.start_index].pose;
        let mut cfg =
            EpisodeConfig::new(self.world.clone(), job.planner, &job.noise, start, job.seed)?;
        cfg.params = self.params.clone();
        cfg.variation = self.variation;
        cfg.with_reading(&self.reading)
    }

    /// Runs every job on the current rayon pool. `keep_trace(job)` says
    /// which episodes' traces to return (for pictures); `done` is called
    /// after each episode.
    pub fn run(
        &self,
        keep_trace: impl Fn(&Job) -> bool + Sync,
        done: impl Fn() + Sync,
    ) -> Result<Vec<(Job, EpisodeResult, Option<EpisodeTrace>)>, String> {
        self.jobs()
            .into_par_iter()
            .map(|job| {
                let cfg = self.episode_config(&job)?;
                let (mut result, trace) = episode::run(&cfg)?;
                result.calls.clear();
                done();
                let trace = keep_trace(&job).then_some(trace);
                Ok((job, result, trace))
            })
            .collect()
    }
}

/// Two-sided 95 % Student-t quantile for `df` degrees of freedom.
pub fn t95(df: usize) -> f64 {
    const T: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
        2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
        2.052, 2.048, 2.045, 2.042,
    ];
    match df {
        0 => f64::NAN,
        1..=30 => T[df - 1],
        31..=60 => 2.0,
        61..=120 => 1.98,
        _ => 1.96,
    }
}

/// Sample standard deviation (None for fewer than two samples).
pub fn sd(v: &[f64]) -> Option<f64> {
    if v.len() < 2 {
        return None;
    }
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    Some((v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt())
}

/// Mean and 95 % CI half-width (None for fewer than two samples' CI).
pub fn mean_ci(v: &[f64]) -> (Option<f64>, Option<f64>) {
    if v.is_empty() {
        return (None, None);
    }
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    match sd(v) {
        None => (Some(mean), None),
        Some(s) => (Some(mean), Some(t95(v.len() - 1) * s / n.sqrt())),
    }
}

/// The table rows from the episodes.
pub fn table(cfg: &ExperimentConfig, episodes: &[(Job, EpisodeResult)]) -> Vec<Row> {
    let mut rows = Vec::new();
    for noise in &cfg.noises {
        for group in group_order(&cfg.world) {
            if !cfg.groups.is_empty() && !cfg.groups.contains(&group) {
                continue;
            }
            let mut group_rows: Vec<Row> = Vec::new();
            for &planner in &cfg.planners {
                let mine: Vec<&EpisodeResult> = episodes
                    .iter()
                    .filter(|(j, _)| &j.noise == noise && j.group == group && j.planner == planner)
                    .map(|(_, r)| r)
                    .collect();
                let count = |o: Outcome| mine.iter().filter(|r| r.outcome == o).count() as u32;
                let dists: Vec<f64> = mine
                    .iter()
                    .filter(|r| r.outcome == Outcome::S)
                    .map(|r| r.distance_m)
                    .collect();
                let (distance_mean_m, distance_ci95_m) = mean_ci(&dists);
                group_rows.push(Row {
                    noise: noise.clone(),
                    group: group.clone(),
                    planner,
                    success: count(Outcome::S),
                    unreachable: count(Outcome::U),
                    failure: count(Outcome::F),
                    distance_mean_m,
                    distance_sd_m: sd(&dists),
                    distance_ci95_m,
                    diff_pct: None,
                });
            }
            let nbv = group_rows
                .iter()
                .find(|r| r.planner == PlannerKind::Nbv)
                .and_then(|r| r.distance_mean_m);
            for r in &mut group_rows {
                if r.planner != PlannerKind::Nbv {
                    r.diff_pct = match (r.distance_mean_m, nbv) {
                        (Some(b), Some(n)) if n > 0.0 => Some(100.0 * (b - n) / n),
                        _ => None,
                    };
                }
            }
            rows.extend(group_rows);
        }
    }
    rows
}

fn capitalised(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map(|f| f.to_uppercase().collect::<String>() + c.as_str())
        .unwrap_or_default()
}

/// The table in the paper's layout (Markdown).
pub fn table_markdown(results: &Results, noise_labels: &dyn Fn(&str) -> String) -> String {
    let mut s = format!(
        "### {} world — {} runs per start, seed {}\n",
        capitalised(&results.world),
        results.runs,
        results.seed
    );
    let mut noise = String::new();
    for r in &results.rows {
        if r.noise != noise {
            noise = r.noise.clone();
            s += &format!("\n**{}**\n\n| Start | Planner | S / U / F | Dist. ± 95% C.I. (m) | S.D. (m) | Diff. |\n|---|---|---|---|---|---|\n", noise_labels(&noise));
        }
        let dist = match (r.distance_mean_m, r.distance_ci95_m) {
            (Some(m), Some(c)) => format!("{m:.2} ± {c:.2}"),
            (Some(m), None) => format!("{m:.2}"),
            _ => "–".into(),
        };
        let diff = match (r.planner, r.diff_pct) {
            (PlannerKind::Nbv, _) => "N.A.".into(),
            (_, Some(d)) if d.abs() < 1.0 => format!("{}1%", if d >= 0.0 { "< +" } else { "> -" }),
            (_, Some(d)) => format!("{d:+.0}%"),
            (_, None) => "–".into(),
        };
        let sd = r.distance_sd_m.map_or("–".into(), |v| format!("{v:.2}"));
        s += &format!(
            "| {} | {} | {} / {} / {} | {} | {} | {} |\n",
            capitalised(&r.group),
            r.planner.label(),
            r.success,
            r.unreachable,
            r.failure,
            dist,
            sd,
            diff
        );
    }
    s
}

/// The table as CSV.
pub fn table_csv(results: &Results) -> String {
    let mut s = String::from("world,noise,group,planner,success,unreachable,failure,distance_mean_m,distance_sd_m,distance_ci95_m,diff_pct\n");
    let f = |v: Option<f64>| v.map_or(String::new(), |x| format!("{x:.4}"));
    for r in &results.rows {
        s += &format!(
            "{},{},{},{},{},{},{},{},{},{},{}\n",
            results.world,
            r.noise,
            r.group,
            r.planner.name(),
            r.success,
            r.unreachable,
            r.failure,
            f(r.distance_mean_m),
            f(r.distance_sd_m),
            f(r.distance_ci95_m),
            f(r.diff_pct)
        );
    }
    s
}

/// The label of a noise preset, with its parameters as in the paper.
pub fn noise_label(name: &str) -> String {
    match crate::noise::NoiseModel::preset(name) {
        Some(Some(m)) => format!(
            "{} noise (ρ = {}, a = {}, b = {})",
            capitalised(name),
            m.rho,
            m.a,
            m.b
        ),
        _ => format!("{} noise", capitalised(name)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn confidence_intervals_and_diffs() {
        let (m, c) = mean_ci(&[10.0, 12.0, 14.0]);
        assert_eq!(m, Some(12.0));
        // sd = 2, n = 3: t(2) · 2/√3 = 4.303 · 1.1547 = 4.969
        assert!((c.unwrap() - 4.969).abs() < 1e-3);
        assert_eq!(mean_ci(&[]), (None, None));
        assert_eq!(mean_ci(&[5.0]), (Some(5.0), None));
        assert!((t95(200) - 1.96).abs() < 1e-12);
    }

    #[test]
    fn seeds_do_not_depend_on_the_planner_or_order() {
        let cfg = ExperimentConfig {
            world: World::open(),
            noises: vec!["high".into()],
            planners: vec![PlannerKind::Nbv, PlannerKind::B35],
            runs: 2,
            seed: 5,
            groups: vec!["right".into()],
            params: Params::default(),
            variation: Variation::default(),
            reading: "literal".into(),
        };
        let jobs = cfg.jobs();
        assert_eq!(jobs.len(), 6 * 2 * 2);
        for pair in jobs.chunks(2) {
            assert_eq!(pair[0].seed, pair[1].seed);
            assert_ne!(pair[0].planner, pair[1].planner);
        }
        assert_ne!(jobs[0].seed, jobs[2].seed);
        assert_ne!(episode_seed(5, 0, 0, "high"), episode_seed(5, 0, 0, "low"));
    }
}
