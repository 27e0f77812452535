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
    /// `nbv`, `b3.5` or `b7`.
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
    /// Output folder: table.md, table.csv, results.json, episodes.jsonl, chart.png, episodes/*.png.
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
}

pub fn experiment(a: &ExperimentArgs) -> Result<()> {
    use indicatif::{ProgressBar, ProgressStyle};
    use nbv_sim::experiment::{
        noise_label, table, table_csv, table_markdown, ExperimentConfig, Results,
    };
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
    let jobs = cfg.jobs();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.jobs.unwrap_or(0))
        .build()?;
    let bar = if a.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(jobs.len() as u64)
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{elapsed_precise} [{bar:40}] {pos}/{len} episodes ({eta} left)",
        )
        .map_err(|e| anyhow::anyhow!("{e}"))?
        .progress_chars("=> "),
    );
    let t0 = std::time::Instant::now();
    // Pictures of the first run of each group's first start, per planner and noise.
    let picture_starts: Vec<usize> = nbv_sim::experiment::group_order(&world)
        .iter()
        .filter_map(|g| world.starts.iter().position(|s| &s.group == g))
        .collect();
    let done = pool
        .install(|| {
            cfg.run(
                |j| j.run == 0 && picture_starts.contains(&j.start_index),
                || bar.inc(1),
            )
        })
        .map_err(anyhow::Error::msg)?;
    bar.finish_and_clear();
    let wall_s = t0.elapsed().as_secs_f64();
    std::fs::create_dir_all(a.out.join("episodes"))
        .with_context(|| format!("creating {}", a.out.display()))?;
    let mut lines = String::new();
    let mut sim_s = 0.0;
    let mut breakdown = nbv_sim::episode::Breakdown::default();
    for (job, r, trace) in &done {
        lines += &serde_json::to_string(r)?;
        lines.push('\n');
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
            let name = format!(
                "{}_{}_{}_start{}.png",
                job.noise,
                job.group,
                job.planner.name(),
                job.start_index
            );
            pic.save(&a.out.join("episodes").join(name))
                .map_err(anyhow::Error::msg)?;
        }
    }
    let pairs: Vec<(nbv_sim::experiment::Job, episode::EpisodeResult)> =
        done.into_iter().map(|(j, r, _)| (j, r)).collect();
    let results = Results {
        world: world.name.clone(),
        runs: a.runs,
        seed: a.seed,
        variation: cfg.variation,
        reading: cfg.reading.clone(),
        rows: table(&cfg, &pairs),
    };
    let md = table_markdown(&results, &noise_label);
    std::fs::write(a.out.join("table.md"), &md)?;
    std::fs::write(a.out.join("table.csv"), table_csv(&results))?;
    std::fs::write(
        a.out.join("results.json"),
        serde_json::to_string_pretty(&results)?,
    )?;
    std::fs::write(a.out.join("episodes.jsonl"), lines)?;
    nbv_sim::draw::experiment_chart(&results)
        .save(&a.out.join("chart.png"))
        .map_err(anyhow::Error::msg)?;
    println!("{md}");
    let cores = a.jobs.unwrap_or_else(rayon::current_num_threads).max(1) as f64;
    println!(
        "{} episodes, {:.0} s simulated in {:.1} s wall on {} thread(s): {:.0}× real time per core (render {:.0}%, noise {:.0}%, mapping {:.0}%, grid {:.0}%, planning {:.0}%, control {:.0}%)",
        pairs.len(),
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
    println!(
        "wrote {}/{{table.md, table.csv, results.json, episodes.jsonl, chart.png, episodes/}}",
        a.out.display()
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
