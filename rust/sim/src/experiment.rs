//! The paper's evaluation protocol (Sec. V-D, V-E): one episode per start ×
//! run × planner × noise level, in parallel, and the results table —
//! S / U / F, mean travelled distance over the successes ± 95 % confidence
//! interval, and Diff. % = (baseline − NBV) / NBV.
//!
//! Every episode's seed derives from the experiment seed, the start and the
//! run (not from the order of execution), and the same (start, run) pair
//! gets the same seed under every planner, so results do not depend on
//! `--jobs` and the planners face the same draws where they can.
//!
//! For the same reason a sweep splits across machines without changing
//! anything: a [`Shard`] runs every N-th episode of the same job list, and
//! [`merge`] puts the shards' episodes back in table order, so that the
//! files written from a merge are those of the whole run, byte for byte.

use crate::episode::{self, EpisodeConfig, EpisodeResult, EpisodeTrace, Outcome, PlannerKind};
use crate::variation::Variation;
use crate::world::World;
use nbv_core::Params;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// What to run. Serialised into each shard's record, so that a merge
/// rebuilds the table from exactly what the shards ran.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    pub noise: String,
    pub group: String,
    pub start_index: usize,
    pub run: u32,
    pub planner: PlannerKind,
    pub seed: u64,
}

impl Job {
    /// The file name of the job's picture (under `episodes/`).
    pub fn picture_name(&self) -> String {
        format!(
            "{}_{}_{}_start{}.png",
            self.noise,
            self.group,
            self.planner.name(),
            self.start_index
        )
    }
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

/// Share K of N of an experiment's episodes (`--shard K/N`, K from 1, as
/// a Slurm array index or GNU parallel's `{}` gives it).
///
/// Episodes are dealt round-robin over the table-ordered job list: each
/// share then holds a like mix of planners, starts and noise levels, so
/// shards take about the same time (a block split would give one shard
/// all the slow high-noise episodes).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: u32,
    pub count: u32,
}

impl Shard {
    /// The whole experiment as one share.
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// Parses `K/N` with 1 ≤ K ≤ N.
    pub fn parse(text: &str) -> Result<Self, String> {
        let bad = || format!("shard `{text}` is not K/N with 1 <= K <= N (e.g. 3/8)");
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let (k, n): (u32, u32) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if k == 0 || k > n {
            return Err(bad());
        }
        Ok(Self { index: k, count: n })
    }

    /// Whether job number `job` (its place in [`ExperimentConfig::jobs`]) is in this share.
    pub fn holds(&self, job: usize) -> bool {
        job % self.count as usize == (self.index - 1) as usize
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// What a shard writes beside its episodes (`shard.json`): which share it
/// ran of which experiment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShardRecord {
    pub shard: Shard,
    /// Episodes in the whole experiment.
    pub jobs: usize,
    pub config: ExperimentConfig,
}

/// One episode of a shard (a line of `shard.jsonl`): its place in the job
/// list and its result, timings included.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShardEpisode {
    pub job: usize,
    pub result: EpisodeResult,
}

/// The experiment and its episodes in table order from every shard of
/// one run. Refuses shards of different experiments or counts, a share
/// given twice or missing, and episodes that are not the share's own.
pub fn merge(
    shards: Vec<(ShardRecord, Vec<ShardEpisode>)>,
) -> Result<(ExperimentConfig, Vec<(Job, EpisodeResult)>), String> {
    let Some((first, _)) = shards.first() else {
        return Err("no shards to merge".into());
    };
    // A record is read from a file: its share is checked as `--shard` is.
    if let Some((r, _)) = shards
        .iter()
        .find(|(r, _)| r.shard.count == 0 || r.shard.index == 0 || r.shard.index > r.shard.count)
    {
        return Err(format!("shard {} is not K/N with 1 <= K <= N", r.shard));
    }
    let (config, count, first) = (first.config.clone(), first.shard.count, first.shard);
    let jobs = config.jobs();
    let mut seen = vec![false; count as usize];
    let mut results: Vec<Option<EpisodeResult>> = vec![None; jobs.len()];
    for (record, episodes) in shards {
        let k = record.shard;
        if record.config != config || k.count != count || record.jobs != jobs.len() {
            return Err(format!(
                "shard {k} is of another experiment or split than shard {first}"
            ));
        }
        if std::mem::replace(&mut seen[(k.index - 1) as usize], true) {
            return Err(format!("shard {k} is given twice"));
        }
        let mine = (0..jobs.len()).filter(|&j| k.holds(j)).count();
        if episodes.len() != mine {
            return Err(format!(
                "shard {k} holds {} episodes, its share is {mine} (cut short?)",
                episodes.len()
            ));
        }
        for e in episodes {
            let job = jobs.get(e.job).filter(|_| k.holds(e.job));
            let Some(job) = job else {
                return Err(format!(
                    "shard {k} holds episode {}, not of its share",
                    e.job
                ));
            };
            if e.result.seed != job.seed || e.result.planner != job.planner {
                return Err(format!(
                    "shard {k}: episode {} is not the experiment's (seed or planner differ)",
                    e.job
                ));
            }
            if results[e.job].replace(e.result).is_some() {
                return Err(format!("shard {k} holds episode {} twice", e.job));
            }
        }
    }
    if let Some(k) = seen.iter().position(|s| !s) {
        return Err(format!("shard {}/{count} is missing", k + 1));
    }
    let pairs = jobs
        .into_iter()
        .zip(results)
        .map(|(j, r)| (j, r.expect("every share was counted in full")))
        .collect();
    Ok((config, pairs))
}

/// An episode run by [`ExperimentConfig::run_share`]: its place in the
/// job list, the job, the result and, where asked for, the trace.
pub type RanEpisode = (usize, Job, EpisodeResult, Option<EpisodeTrace>);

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
        Ok(self
            .run_share(Shard::WHOLE, keep_trace, done)?
            .into_iter()
            .map(|(_, job, r, t)| (job, r, t))
            .collect())
    }

    /// Runs the jobs of one share, each with its place in the job list.
    pub fn run_share(
        &self,
        shard: Shard,
        keep_trace: impl Fn(&Job) -> bool + Sync,
        done: impl Fn() + Sync,
    ) -> Result<Vec<RanEpisode>, String> {
        let mine: Vec<(usize, Job)> = self
            .jobs()
            .into_iter()
            .enumerate()
            .filter(|(i, _)| shard.holds(*i))
            .collect();
        mine.into_par_iter()
            .map(|(i, job)| {
                let cfg = self.episode_config(&job)?;
                let (mut result, trace) = episode::run(&cfg)?;
                result.calls.clear();
                done();
                let trace = keep_trace(&job).then_some(trace);
                Ok((i, job, result, trace))
            })
            .collect()
    }

    /// Whether the experiment draws a job (the first run of each group's
    /// first start, per planner and noise).
    pub fn pictured(&self, job: &Job) -> bool {
        job.run == 0
            && self.world.starts.iter().position(|s| s.group == job.group) == Some(job.start_index)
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

    #[test]
    fn shares_deal_every_job_to_exactly_one_shard() {
        assert_eq!(Shard::parse("2/5"), Ok(Shard { index: 2, count: 5 }));
        for bad in ["0/5", "6/5", "5", "/5", "1/0", "-1/5", "x/y"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
        for n in 1..7u32 {
            for job in 0..50 {
                let holders = (1..=n)
                    .filter(|&k| Shard { index: k, count: n }.holds(job))
                    .count();
                assert_eq!(holders, 1);
            }
        }
    }

    /// What merge() checks, on made-up results (no episode runs).
    #[test]
    fn a_merge_takes_every_share_once_and_nothing_else() {
        let cfg = ExperimentConfig {
            world: World::open(),
            noises: vec!["low".into()],
            planners: vec![PlannerKind::Nbv, PlannerKind::B35],
            runs: 2,
            seed: 3,
            groups: vec!["right".into()],
            params: Params::default(),
            variation: Variation::default(),
            reading: "literal".into(),
        };
        let jobs = cfg.jobs();
        let result = |j: &Job| EpisodeResult {
            world: "open".into(),
            planner: j.planner,
            noise: j.noise.clone(),
            start: [0.0; 3],
            seed: j.seed,
            outcome: Outcome::S,
            reason: String::new(),
            distance_m: j.start_index as f64 + 0.1 * f64::from(j.run),
            time_s: 1.0,
            planning_calls: 1,
            stages_visited: vec![1],
            planner_timings: Default::default(),
            grid_offset_m: [0.0; 2],
            final_odometry_error_m: 0.0,
            wall: Default::default(),
            calls: Vec::new(),
        };
        let share = |k: u32, n: u32| {
            let shard = Shard { index: k, count: n };
            let episodes = (0..jobs.len())
                .filter(|&j| shard.holds(j))
                .map(|j| ShardEpisode {
                    job: j,
                    result: result(&jobs[j]),
                })
                .collect::<Vec<_>>();
            let record = ShardRecord {
                shard,
                jobs: jobs.len(),
                config: cfg.clone(),
            };
            (record, episodes)
        };
        let (merged_cfg, pairs) = merge(vec![share(3, 3), share(1, 3), share(2, 3)]).unwrap();
        assert_eq!(merged_cfg, cfg);
        assert_eq!(pairs.len(), jobs.len());
        for ((j, r), want) in pairs.iter().zip(&jobs) {
            assert_eq!(j, want);
            assert_eq!(r, &result(want));
        }
        let err = |shards| merge(shards).unwrap_err();
        assert!(err(vec![share(1, 3), share(3, 3)]).contains("shard 2/3 is missing"));
        assert!(err(vec![share(1, 2), share(1, 2), share(2, 2)]).contains("given twice"));
        assert!(err(vec![share(1, 2), share(2, 3)]).contains("another experiment or split"));
        let (record, mut episodes) = share(2, 2);
        episodes.pop();
        assert!(err(vec![share(1, 2), (record.clone(), episodes)]).contains("cut short"));
        let mut other = share(2, 2);
        other.0.config.seed = 4;
        assert!(err(vec![share(1, 2), other]).contains("another experiment"));
        let (_, mut episodes) = share(2, 2);
        episodes[0].job = 0;
        assert!(err(vec![share(1, 2), (record.clone(), episodes)]).contains("not of its share"));
        let (_, mut episodes) = share(2, 2);
        episodes[0].result.seed ^= 1;
        assert!(err(vec![share(1, 2), (record, episodes)]).contains("seed or planner"));
        assert!(err(vec![]).contains("no shards"));
        for (index, count) in [(0, 2), (3, 2), (1, 0)] {
            let (mut record, episodes) = share(1, 2);
            record.shard = Shard { index, count };
            assert!(err(vec![(record, episodes)]).contains("is not K/N"));
        }
    }
}
