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
}

pub(crate) fn planner_kind(s: &str) -> Result<PlannerKind> {
    PlannerKind::parse(s).with_context(|| format!("unknown planner `{s}` (nbv, b3.5, b7)"))
}

pub(crate) fn load_world(s: &str, robot_radius: f64) -> Result<World> {
    World::load(s, robot_radius).map_err(|e| anyhow::anyhow!("{e}"))
}

pub fn episode(a: &EpisodeArgs) -> Result<()> {
    let params = crate::load_params(&a.params)?;
    let radius = nbv_sim::robot::RobotModel::default().radius_m;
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
