//! `nbv episode` and `nbv experiment`: the paper's simulations.

use anyhow::{bail, Context, Result};
use clap::Args;
use nbv_core::{Pose2, Thresholds};
use nbv_sim::episode::{self, EpisodeConfig, PlannerKind};
use nbv_sim::World;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct EpisodeArgs {
    /// `open`, `room`, or a world TOML file.
    #[arg(long, default_value = "open")]
    world: String,
    /// `nbv`, `nbv-opt`, `b3.5` or `b7`.
    #[arg(long, default_value = "nbv")]
    planner: String,
    /// `low`, `high` or `none`.
    #[arg(long, default_value = "high")]
    noise: String,
    /// Start X,Y,YAW_DEG (default: the world's first start).
    #[arg(long, allow_hyphen_values = true, value_parser = crate::maps::parse_pose)]
    start: Option<Pose2>,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Planner parameters (TOML); missing keys keep the paper's values.
    #[arg(long)]
    params: Option<PathBuf>,
    /// Output folder for episode.json and episode.png.
    #[arg(long, default_value = "out/episode")]
    out: PathBuf,
    /// Turn every source of run-to-run variation off (world offset against
    /// the map grid, clock phases, odometry, actuation and stereo noise):
    /// only the paper's noise model varies with the seed.
    #[arg(long)]
    deterministic: bool,
    /// How the noise model's update is read: `literal` (the paper's text as
    /// printed), `depth`, `additive`, `square`, `sigma-std` or `no-band-top`
    /// (docs/DESIGN.md §25).
    #[arg(long, default_value = "literal")]
    reading: String,
}

fn variation(deterministic: bool) -> nbv_sim::Variation {
    if deterministic {
        nbv_sim::Variation::off()
    } else {
        nbv_sim::Variation::default()
    }
}

pub(crate) fn planner_kind(s: &str) -> Result<PlannerKind> {
    PlannerKind::parse(s).with_context(|| format!("unknown planner `{s}` (nbv, nbv-opt, b3.5, b7)"))
}

pub(crate) fn load_world(s: &str, robot_radius: f64) -> Result<World> {
    World::load(s, robot_radius).map_err(|e| anyhow::anyhow!("{e}"))
}

/// The clearance a start needs for the experiments' robot (its disc).
fn robot_radius() -> f64 {
    nbv_sim::robot::RobotModel::default()
        .body
        .inscribed_radius_m()
}

pub fn episode(a: &EpisodeArgs) -> Result<()> {
    let params = crate::load_params(&a.params)?;
    let radius = robot_radius();
    let world = load_world(&a.world, radius)?;
    let start = match a.start {
        Some(s) => s,
        None => world
            .starts
            .first()
            .map(|s| s.pose)
            .context("the world has no start; give --start")?,
    };
    if world.collides(start.x, start.y, radius) {
        bail!(
            "start ({:.2}, {:.2}) is inside an obstacle or off the world",
            start.x,
            start.y
        );
    }
    let mut cfg = EpisodeConfig::new(
        world.clone(),
        planner_kind(&a.planner)?,
        &a.noise,
        start,
        a.seed,
    )
    .map_err(anyhow::Error::msg)?;
    cfg.params = params.clone();
    cfg.variation = variation(a.deterministic);
    let cfg = cfg.with_reading(&a.reading).map_err(anyhow::Error::msg)?;
    let (result, trace) = episode::run(&cfg).map_err(anyhow::Error::msg)?;
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let json = serde_json::to_string_pretty(&result)?;
    std::fs::write(a.out.join("episode.json"), &json)?;
    let picture = nbv_sim::draw::episode_picture(
        &world,
        &result,
        &trace,
        Thresholds::Uncertainty {
            p_l: params.p_l,
            p_h: params.p_h,
        },
    );
    picture
        .save(&a.out.join("episode.png"))
        .map_err(anyhow::Error::msg)?;
    println!("{json}");
    Ok(())
}

#[derive(Args, Debug)]
pub struct ExperimentArgs {
    /// `open`, `room`, or a world TOML file.
    #[arg(long, default_value = "open")]
    world: String,
    /// `low`, `high`, `both` or `none`.
    #[arg(long, default_value = "both")]
    noise: String,
    /// Comma-separated planners.
    #[arg(long, default_value = "nbv,b3.5,b7")]
    planners: String,
    /// Runs per start position.
    #[arg(long, default_value_t = 20)]
    runs: u32,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Parallel episodes (default: all cores). Results do not depend on it.
    #[arg(long)]
    jobs: Option<usize>,
    /// Only these start groups (comma-separated, e.g. `right`).
    #[arg(long)]
    groups: Option<String>,
    /// Planner parameters (TOML); missing keys keep the paper's values.
    #[arg(long)]
    params: Option<PathBuf>,
    /// Output folder: table.md, table.csv, results.json, episodes.jsonl,
    /// timings.jsonl (the wall-clock measurements), chart.png, episodes/*.png.
    #[arg(long, default_value = "out/experiment")]
    out: PathBuf,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Turn every source of run-to-run variation off: the runs from one
    /// start then differ only by the paper's noise model (near-replicas).
    #[arg(long)]
    deterministic: bool,
    /// How the noise model's update is read: `literal`, `depth`, `additive`,
    /// `square`, `sigma-std` or `no-band-top` (docs/DESIGN.md §25).
    #[arg(long, default_value = "literal")]
    reading: String,
    /// Run only share K of N of the episodes (K from 1): the same
    /// episodes with the same seeds as in the whole run, every N-th of them.
    /// Writes shard.json, shard.jsonl and its pictures; `nbv merge` joins
    /// the shards into the whole run's files.
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
}

pub fn experiment(a: &ExperimentArgs) -> Result<()> {
    use indicatif::{ProgressBar, ProgressStyle};
    use nbv_sim::experiment::{ExperimentConfig, Shard, ShardEpisode, ShardRecord};
    let params = crate::load_params(&a.params)?;
    let world = load_world(&a.world, robot_radius())?;
    let noises: Vec<String> = match a.noise.as_str() {
        "both" => vec!["low".into(), "high".into()],
        n if nbv_sim::noise::NoiseModel::preset(n).is_some() => vec![n.to_owned()],
        n => bail!("unknown noise `{n}` (low, high, both, none)"),
    };
    let planners = a
        .planners
        .split(',')
        .map(|p| planner_kind(p.trim()))
        .collect::<Result<Vec<_>>>()?;
    if a.runs == 0 {
        bail!("--runs must be at least 1");
    }
    let shard = a
        .shard
        .as_deref()
        .map(Shard::parse)
        .transpose()
        .map_err(anyhow::Error::msg)?;
    let groups: Vec<String> = a
        .groups
        .as_deref()
        .map(|g| g.split(',').map(|s| s.trim().to_owned()).collect())
        .unwrap_or_default();
    for g in &groups {
        if !world.starts.iter().any(|s| &s.group == g) {
            bail!("world `{}` has no start group `{g}`", world.name);
        }
    }
    let cfg = ExperimentConfig {
        world: world.clone(),
        noises,
        planners,
        runs: a.runs,
        seed: a.seed,
        groups,
        params: params.clone(),
        variation: variation(a.deterministic),
        reading: a.reading.clone(),
    };
    // An unknown reading is an error before any episode runs.
    if let Some(job) = cfg.jobs().first() {
        cfg.episode_config(job).map_err(anyhow::Error::msg)?;
    }
    let jobs = cfg.jobs().len();
    let share = shard.unwrap_or(Shard::WHOLE);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.jobs.unwrap_or(0))
        .build()?;
    let bar = if a.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new((0..jobs).filter(|&j| share.holds(j)).count() as u64)
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} episodes ({eta} left)",
        )
        .map_err(|e| anyhow::anyhow!("{e}"))?
        .progress_chars("=> "),
    );
    let t0 = std::time::Instant::now();
    let done = pool
        .install(|| cfg.run_share(share, |j| cfg.pictured(j), || bar.inc(1)))
        .map_err(anyhow::Error::msg)?;
    bar.finish_and_clear();
    let wall_s = t0.elapsed().as_secs_f64();
    std::fs::create_dir_all(a.out.join("episodes"))
        .with_context(|| format!("creating {}", a.out.display()))?;
    let mut sim_s = 0.0;
    let mut breakdown = nbv_sim::episode::Breakdown::default();
    for (_, job, r, trace) in &done {
        sim_s += r.time_s;
        let w = &r.wall;
        breakdown.render_s += w.render_s;
        breakdown.noise_s += w.noise_s;
        breakdown.mapping_s += w.mapping_s;
        breakdown.extract_s += w.extract_s;
        breakdown.planning_s += w.planning_s;
        breakdown.control_s += w.control_s;
        breakdown.total_s += w.total_s;
        if let Some(trace) = trace {
            let pic = nbv_sim::draw::episode_picture(
                &world,
                r,
                trace,
                Thresholds::Uncertainty {
                    p_l: params.p_l,
                    p_h: params.p_h,
                },
            );
            pic.save(&a.out.join("episodes").join(job.picture_name()))
                .map_err(anyhow::Error::msg)?;
        }
    }
    let episodes = done.len();
    let written = if let Some(shard) = shard {
        // A share writes no table (it would be a table of a part); the
        // record and the episodes are what `nbv merge` needs.
        let record = ShardRecord {
            shard,
            jobs,
            config: cfg,
        };
        std::fs::write(
            a.out.join(SHARD_RECORD),
            serde_json::to_string_pretty(&record)?,
        )?;
        let mut lines = String::new();
        for (job, _, result, _) in done {
            lines += &serde_json::to_string(&ShardEpisode { job, result })?;
            lines.push('\n');
        }
        std::fs::write(a.out.join(SHARD_EPISODES), lines)?;
        println!("shard {shard}: {episodes} of the experiment's {jobs} episodes");
        format!("{{{SHARD_RECORD}, {SHARD_EPISODES}, episodes/}}; `nbv merge` makes the table")
    } else {
        let pairs: Vec<(nbv_sim::experiment::Job, episode::EpisodeResult)> =
            done.into_iter().map(|(_, j, r, _)| (j, r)).collect();
        println!("{}", write_experiment(&a.out, &cfg, &pairs)?);
        format!("{{{}, episodes/}}", EXPERIMENT_FILES.join(", "))
    };
    let cores = a.jobs.unwrap_or_else(rayon::current_num_threads).max(1) as f64;
    println!(
        "{} episodes, {:.0} s simulated in {:.1} s wall on {} thread(s): {:.0}× real time per core (render {:.0}%, noise {:.0}%, mapping {:.0}%, grid {:.0}%, planning {:.0}%, control {:.0}%)",
        episodes,
        sim_s,
        wall_s,
        cores,
        sim_s / (wall_s * cores),
        100.0 * breakdown.render_s / breakdown.total_s,
        100.0 * breakdown.noise_s / breakdown.total_s,
        100.0 * breakdown.mapping_s / breakdown.total_s,
        100.0 * breakdown.extract_s / breakdown.total_s,
        100.0 * breakdown.planning_s / breakdown.total_s,
        100.0 * breakdown.control_s / breakdown.total_s,
    );
    println!("wrote {}/{written}", a.out.display());
    Ok(())
}

/// A shard's record of what it ran, and its episodes.
const SHARD_RECORD: &str = "shard.json";
const SHARD_EPISODES: &str = "shard.jsonl";

/// What an experiment writes besides its pictures.
const EXPERIMENT_FILES: [&str; 6] = [
    "table.md",
    "table.csv",
    "results.json",
    "episodes.jsonl",
    "timings.jsonl",
    "chart.png",
];

/// Writes the experiment's files (all of [`EXPERIMENT_FILES`]) from its
/// episodes in table order; returns the Markdown table.
///
/// Everything but `timings.jsonl` is a function of the arguments and the
/// seed — the same bytes from a rerun, on any number of threads, or from a
/// merge of shards. The wall-clock measurements of each episode differ in
/// every run, so they go to `timings.jsonl` alone, one line per episode.
fn write_experiment(
    out: &std::path::Path,
    cfg: &nbv_sim::experiment::ExperimentConfig,
    pairs: &[(nbv_sim::experiment::Job, episode::EpisodeResult)],
) -> Result<String> {
    use nbv_sim::experiment::{noise_label, table, table_csv, table_markdown, Results};
    #[derive(serde::Serialize)]
    struct Timing<'a> {
        noise: &'a str,
        group: &'a str,
        planner: PlannerKind,
        start_index: usize,
        run: u32,
        seed: u64,
        planner_timings: episode::PlannerTimings,
        wall: episode::Breakdown,
    }
    let results = Results {
        world: cfg.world.name.clone(),
        runs: cfg.runs,
        seed: cfg.seed,
        variation: cfg.variation,
        reading: cfg.reading.clone(),
        rows: table(cfg, pairs),
    };
    let (mut lines, mut timings) = (String::new(), String::new());
    for (job, r) in pairs {
        timings += &serde_json::to_string(&Timing {
            noise: &job.noise,
            group: &job.group,
            planner: job.planner,
            start_index: job.start_index,
            run: job.run,
            seed: job.seed,
            planner_timings: r.planner_timings,
            wall: r.wall,
        })?;
        timings.push('\n');
        let measured_apart = episode::EpisodeResult {
            planner_timings: Default::default(),
            wall: Default::default(),
            ..r.clone()
        };
        lines += &serde_json::to_string(&measured_apart)?;
        lines.push('\n');
    }
    let md = table_markdown(&results, &noise_label);
    let [md_file, csv_file, json_file, episodes_file, timings_file, chart_file] = EXPERIMENT_FILES;
    let write = |name: &str, bytes: &[u8]| {
        std::fs::write(out.join(name), bytes)
            .with_context(|| format!("writing {}", out.join(name).display()))
    };
    write(md_file, md.as_bytes())?;
    write(csv_file, table_csv(&results).as_bytes())?;
    write(
        json_file,
        serde_json::to_string_pretty(&results)?.as_bytes(),
    )?;
    write(episodes_file, lines.as_bytes())?;
    write(timings_file, timings.as_bytes())?;
    nbv_sim::draw::experiment_chart(&results)
        .save(&out.join(chart_file))
        .map_err(anyhow::Error::msg)?;
    Ok(md)
}

#[derive(Args, Debug)]
pub struct MergeArgs {
    /// Output folder: the files `nbv experiment` writes for the whole run.
    #[arg(long, default_value = "out/experiment")]
    out: PathBuf,
    /// The shards' output folders (each written by `nbv experiment --shard K/N`).
    #[arg(required = true)]
    shards: Vec<PathBuf>,
}

pub fn merge(a: &MergeArgs) -> Result<()> {
    use nbv_sim::experiment::{ShardEpisode, ShardRecord};
    let mut shards = Vec::new();
    let mut folders = std::collections::HashMap::new();
    for dir in &a.shards {
        if dir == &a.out {
            bail!("the output folder {} is one of the shards", a.out.display());
        }
        let path = dir.join(SHARD_RECORD);
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("reading {} (not a shard's folder?)", path.display()))?;
        let record: ShardRecord =
            serde_json::from_str(&text).with_context(|| format!("in {}", path.display()))?;
        let path = dir.join(SHARD_EPISODES);
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("reading {}", path.display()))?;
        let episodes = text
            .lines()
            .enumerate()
            .map(|(i, l)| {
                serde_json::from_str::<ShardEpisode>(l)
                    .with_context(|| format!("{}:{}", path.display(), i + 1))
            })
            .collect::<Result<Vec<_>>>()?;
        folders.insert(record.shard.index, dir.clone());
        shards.push((record, episodes));
    }
    let count = shards.len();
    let (cfg, pairs) = nbv_sim::experiment::merge(shards).map_err(anyhow::Error::msg)?;
    std::fs::create_dir_all(a.out.join("episodes"))
        .with_context(|| format!("creating {}", a.out.display()))?;
    // The pictures, from the shard that ran each pictured episode.
    let jobs = pairs.len();
    for (i, (job, _)) in pairs.iter().enumerate() {
        if !cfg.pictured(job) {
            continue;
        }
        let name = job.picture_name();
        // Job i is in share i mod N + 1 (Shard::holds); merge() checked
        // that all N shares are here.
        let from = folders[&((i % count) as u32 + 1)]
            .join("episodes")
            .join(&name);
        std::fs::copy(&from, a.out.join("episodes").join(&name))
            .with_context(|| format!("copying {}", from.display()))?;
    }
    println!("{}", write_experiment(&a.out, &cfg, &pairs)?);
    println!(
        "merged {count} shards ({jobs} episodes); wrote {}/{{{}, episodes/}}",
        a.out.display(),
        EXPERIMENT_FILES.join(", ")
    );
    Ok(())
}

#[derive(Args, Debug)]
pub struct WorldArgs {
    /// `open`, `room`, or a world TOML file.
    #[arg(long, default_value = "open")]
    world: String,
    /// Where to draw it.
    #[arg(long)]
    png: PathBuf,
}

pub fn world(a: &WorldArgs) -> Result<()> {
    let world = load_world(&a.world, robot_radius())?;
    nbv_sim::draw::world_picture(&world)
        .save(&a.png)
        .map_err(anyhow::Error::msg)?;
    println!(
        "{}: {} boxes, {} starts, goal ({}, {}) r = {} m; drawn to {}",
        world.name,
        world.boxes.len(),
        world.starts.len(),
        world.goal.0,
        world.goal.1,
        world.goal_radius_m,
        a.png.display()
    );
    Ok(())
}

#[derive(Args, Debug)]
pub struct SensitivityArgs {
    /// Comma-separated readings (default: all of them).
    #[arg(long)]
    readings: Option<String>,
    /// Runs per start for the outcomes.
    #[arg(long, default_value_t = 2)]
    runs: u32,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Parallel episodes (default: all cores). Results do not depend on it.
    #[arg(long)]
    jobs: Option<usize>,
    /// Planner parameters (TOML); missing keys keep the paper's values.
    #[arg(long)]
    params: Option<PathBuf>,
    /// Output folder.
    #[arg(long, default_value = "out/sensitivity")]
    out: PathBuf,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

pub fn sensitivity(a: &SensitivityArgs) -> Result<()> {
    use nbv_sim::episode::READINGS;
    use nbv_sim::sensitivity::{markdown, phantom_chart, SensitivityConfig};
    let params = crate::load_params(&a.params)?;
    let readings: Vec<String> = match &a.readings {
        Some(r) => r.split(',').map(|s| s.trim().to_owned()).collect(),
        None => READINGS.iter().map(|s| s.to_string()).collect(),
    };
    for r in &readings {
        if !READINGS.contains(&r.as_str()) {
            bail!("unknown reading `{r}` ({})", READINGS.join(", "));
        }
    }
    if a.runs == 0 {
        bail!("--runs must be at least 1");
    }
    let radius = robot_radius();
    let cfg = SensitivityConfig {
        worlds: vec![load_world("open", radius)?, load_world("room", radius)?],
        readings,
        noises: vec!["none".into(), "low".into(), "high".into()],
        runs: a.runs,
        seed: a.seed,
        params,
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.jobs.unwrap_or(0))
        .build()?;
    let bar = if a.quiet {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::new(cfg.episodes() as u64)
    };
    let t0 = std::time::Instant::now();
    let cases = pool
        .install(|| cfg.run(|| bar.inc(1)))
        .map_err(anyhow::Error::msg)?;
    bar.finish_and_clear();
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let md = markdown(&cases, a.runs, a.seed);
    std::fs::write(a.out.join("sensitivity.md"), &md)?;
    std::fs::write(
        a.out.join("sensitivity.json"),
        serde_json::to_string_pretty(&cases)?,
    )?;
    for noise in ["low", "high"] {
        phantom_chart(&cases, noise)
            .save(&a.out.join(format!("phantom_{noise}.png")))
            .map_err(anyhow::Error::msg)?;
    }
    println!("{md}");
    println!(
        "{} cases in {:.0} s; wrote {}/{{sensitivity.md, sensitivity.json, phantom_low.png, phantom_high.png}}",
        cases.len(),
        t0.elapsed().as_secs_f64(),
        a.out.display()
    );
    Ok(())
}
