//! `nbv inspect`, `nbv plan` and `nbv map`: the planner on saved OctoMaps.

use anyhow::{bail, Context, Result};
use clap::Args;
use nbv_core::{
    GlobalPlanner, Goal, NbvPlanner, PlanError, PlanRequest, Planned, Pose2, Report,
    ThresholdPlanner,
};
use nbv_octomap::grid::extract;
use nbv_octomap::{GridExtraction, OcTree, RangeAwareMapper};
use nbv_sim::{CameraModel, World};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// How the planning grid is read off the 3-D map. Each flag overrides the
/// `[grid]` table of the `--params` file, which overrides the defaults
/// (`nbv params` prints them).
#[derive(Args, Debug, Clone)]
pub struct GridArgs {
    /// Height of the ground in the map frame (m) [default: 0].
    #[arg(long, allow_hyphen_values = true)]
    ground_z: Option<f64>,
    /// Obstacle band above the ground, MIN,MAX (m): voxel centres in it make a column's
    /// occupancy [default: 0.2,0.8].
    #[arg(long, value_parser = parse_pair)]
    band: Option<(f64, f64)>,
    /// Margin around start and goal of the planning window (m) [default: 6].
    #[arg(long)]
    margin: Option<f64>,
    /// Largest side of the planning window (m); start and goal farther apart are an
    /// error [default: 60].
    #[arg(long)]
    max_window: Option<f64>,
}

impl GridArgs {
    fn extraction(&self, base: Option<GridExtraction>) -> Result<GridExtraction> {
        let mut g = base.unwrap_or_default();
        if let Some(z) = self.ground_z {
            g.ground_z_m = z;
        }
        if let Some((lo, hi)) = self.band {
            (g.band_min_z_m, g.band_max_z_m) = (lo, hi);
        }
        if let Some(m) = self.margin {
            g.window_margin_m = m;
        }
        if let Some(w) = self.max_window {
            g.max_window_m = w;
        }
        g.validate()?;
        Ok(g)
    }
}

#[derive(Args, Debug)]
pub struct InspectArgs {
    /// A full OctoMap (.ot), e.g. from `octomap_saver -f map.ot`.
    #[arg(long)]
    map: PathBuf,
    #[command(flatten)]
    grid: GridArgs,
    /// Planner parameters (TOML) for the U/O/F/N thresholds.
    #[arg(long)]
    params: Option<PathBuf>,
}

#[derive(Args, Debug)]
pub struct PlanArgs {
    /// A full OctoMap (.ot), e.g. from `octomap_saver -f map.ot`.
    #[arg(long)]
    map: PathBuf,
    /// Robot pose X,Y,YAW_DEG in the map frame.
    #[arg(long, value_parser = parse_pose, allow_hyphen_values = true)]
    start: Pose2,
    /// Goal X,Y (or X,Y,YAW_DEG) in the map frame.
    #[arg(long, value_parser = parse_goal, allow_hyphen_values = true)]
    goal: Goal,
    /// Planner parameters (TOML); missing keys keep the paper's values.
    #[arg(long)]
    params: Option<PathBuf>,
    /// `nbv` (the paper's planner), `nbv-opt` (the NBV planner with
    /// `variant = "opt"`) or `baseline` (single threshold).
    #[arg(long, default_value = "nbv", value_parser = ["nbv", "nbv-opt", "baseline"])]
    planner: String,
    /// Time budget of the planning call (ms; 0 for none) [default: the params file's
    /// `time_budget_ms` if it sets one, else 1000].
    #[arg(long)]
    time_budget: Option<f64>,
    /// Also write the JSON to this file.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Draw the decision: classified grid, hypotheses, candidates, NBV, start, goal.
    #[arg(long)]
    png: Option<PathBuf>,
    #[command(flatten)]
    grid: GridArgs,
}

#[derive(Args, Debug)]
pub struct MapArgs {
    /// `open`, `room`, `empty` (flat ground, no obstacles) or a world TOML file.
    #[arg(long, default_value = "open")]
    world: String,
    /// A camera view X,Y,YAW_DEG (repeat for several).
    #[arg(long = "view", value_parser = parse_pose, allow_hyphen_values = true, required = true)]
    views: Vec<Pose2>,
    /// Mapping range (m): 7 as for NBV and B7, 3.5 as for B3.5.
    #[arg(long, default_value_t = 7.0)]
    range: f64,
    /// Use every STRIDE-th pixel of the 672 × 376 image (the cloud is
    /// voxel-downsampled at 0.25 m anyway).
    #[arg(long, default_value_t = 2)]
    stride: usize,
    /// Frames integrated at each view (mapping runs at 2 Hz: a robot that
    /// waited one second before planning has two). One frame leaves free
    /// space at p = 0.2, just above p_l.
    #[arg(long, default_value_t = 2)]
    frames: usize,
    /// Write a binary .bt instead of a full .ot (to try the planner's refusal).
    #[arg(long)]
    binary: bool,
    #[arg(long)]
    out: PathBuf,
}

#[derive(Args, Debug)]
pub struct FineMapArgs {
    /// Cells along each side (1000: a 50 m × 50 m map).
    #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u32).range(6..=4000))]
    side: u32,
    /// Where the obstacles fall.
    #[arg(long, default_value_t = 42)]
    seed: u64,
    /// Free space at four log-odds levels in 4-voxel cubes, mostly
    /// uncertain once projected (the grid-extraction benchmark's map);
    /// without it, a free floor with one block in a hundred uncertain.
    #[arg(long)]
    mixed: bool,
    #[arg(long)]
    out: PathBuf,
}

fn numbers(s: &str) -> Result<Vec<f64>, String> {
    s.split(',')
        .map(|v| {
            v.trim()
                .parse::<f64>()
                .map_err(|_| format!("`{v}` is not a number"))
        })
        .collect::<Result<Vec<f64>, String>>()
        .and_then(|v| {
            if v.iter().all(|x| x.is_finite()) {
                Ok(v)
            } else {
                Err("numbers must be finite".into())
            }
        })
}

fn parse_pair(s: &str) -> Result<(f64, f64), String> {
    match numbers(s)?.as_slice() {
        [a, b] => Ok((*a, *b)),
        _ => Err("expected MIN,MAX".into()),
    }
}

pub(crate) fn parse_pose(s: &str) -> Result<Pose2, String> {
    match numbers(s)?.as_slice() {
        [x, y, yaw] => Ok(Pose2::new(*x, *y, yaw.to_radians())),
        _ => Err("expected X,Y,YAW_DEG".into()),
    }
}

fn parse_goal(s: &str) -> Result<Goal, String> {
    match numbers(s)?.as_slice() {
        [x, y] => Ok(Goal {
            x: *x,
            y: *y,
            yaw: None,
        }),
        [x, y, yaw] => Ok(Goal {
            x: *x,
            y: *y,
            yaw: Some(yaw.to_radians()),
        }),
        _ => Err("expected X,Y or X,Y,YAW_DEG".into()),
    }
}

fn read_map(path: &Path) -> Result<OcTree> {
    OcTree::read_file(path, None).with_context(|| format!("cannot use {}", path.display()))
}

pub fn inspect(a: &InspectArgs) -> Result<()> {
    let config = crate::load_config(&a.params)?;
    let params = config.params;
    let tree = read_map(&a.map)?;
    let (lo, hi) = tree.bounds();
    println!("map:        {}", a.map.display());
    println!("resolution: {} m", tree.resolution());
    println!(
        "bounds:     [{:.2}, {:.2}, {:.2}] – [{:.2}, {:.2}, {:.2}] m",
        lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]
    );
    println!("nodes:      {}  leaves: {}", tree.size(), tree.leaf_count());
    if tree.size() == 0 {
        println!("grid:       (empty map)");
        return Ok(());
    }
    let cfg = a.grid.extraction(config.grid)?;
    let grid = extract(&tree, [lo[0], lo[1], hi[0], hi[1]], &cfg)?;
    let classes = nbv_core::ClassGrid::classify(
        &grid,
        nbv_core::Thresholds::Uncertainty {
            p_l: params.p_l,
            p_h: params.p_h,
        },
    )
    .map_err(anyhow::Error::msg)?;
    let g = classes.geometry();
    let c = classes.counts();
    println!(
        "grid:       {} × {} cells at {} m, band {:.2}–{:.2} m above z = {:.2}",
        g.width, g.height, g.resolution, cfg.band_min_z_m, cfg.band_max_z_m, cfg.ground_z_m
    );
    println!(
        "cells:      U {}  O {}  F {}  N {}   (p_l = {}, p_h = {})",
        c.unknown, c.obstacle, c.free, c.uncertain, params.p_l, params.p_h
    );
    Ok(())
}

/// The JSON of one planning decision (shared by `plan` and `demo`).
pub fn decision_json(result: &Result<Planned, PlanError>, report: Option<&Report>) -> Value {
    let status = match result {
        Ok(_) => "ok".to_string(),
        Err(e) if e.is_unreachable() => "unreachable".to_string(),
        Err(PlanError::TimeBudget(_)) => "time_budget".to_string(),
        Err(_) => "invalid".to_string(),
    };
    let plan: Vec<[f64; 3]> = result
        .as_ref()
        .map(|p| p.plan.iter().map(|q| [q.x, q.y, q.yaw]).collect())
        .unwrap_or_default();
    json!({
        "status": status,
        "error": result.as_ref().err().map(|e| e.to_string()),
        "stage": report.map(|r| r.stage.number()),
        "reason": report.map(|r| r.reason.clone()),
        "outcome": match result {
            Ok(_) => report.map_or("failed", |r| r.outcome.name()),
            Err(_) => "failed",
        },
        "trigger": report.filter(|_| result.is_ok()).and_then(|r| r.trigger).map(|t| t.name()),
        "cut_short": report.map(|r| r.cut_short.clone()).unwrap_or_default(),
        "nbv_worth": report.and_then(|r| r.nbv.as_ref()).and_then(|n| n.worth).map(|w| json!({
            "blocked": w.blocked, "shows": w.shows, "waste_m": w.waste_m,
            "other_way_m": w.other_way_m, "detour_m": w.detour_m, "margin_m": w.margin_m,
        })),
        "hypotheses": report.map(|r| r.hypotheses.iter().map(|h| json!({
            "length_m": h.length_m,
            "unknown_cells": h.unknown_cells,
            "uncertain_cells": h.uncertain_cells,
            "poses": h.poses.iter().map(|p| [p.x, p.y]).collect::<Vec<_>>(),
        })).collect::<Vec<_>>()).unwrap_or_default(),
        "nbv": report.and_then(|r| r.nbv.as_ref()).map(|n| json!({"pose": [n.pose.x, n.pose.y, n.pose.yaw], "score": n.score.j, "j_h": n.score.j_h, "j_d": n.score.j_d, "segment": n.segment.iter().map(|p| [p.x, p.y, p.yaw]).collect::<Vec<_>>()})),
        "plan": plan,
        "candidates": report.map_or(0, |r| r.candidates.len()),
        "timing_ms": report.map(|r| json!({
            "snapshot": r.timings.snapshot_ms,
            "hypotheses": r.timings.hypotheses_ms,
            "rrt": r.timings.rrt_ms,
            "objective": r.timings.objective_ms,
            "relink": r.timings.relink_ms,
            "astar": r.timings.astar_ms,
            "clearance": r.timings.clearance_ms,
            "total": r.timings.total_ms,
        })),
    })
}

/// `nbv plan`'s time budget when neither `--time-budget` nor the params
/// file sets one (ms): a call on a large map with extreme parameters ends
/// within a second and says what it cut short; the paper's settings on
/// its maps take a few milliseconds and are never cut.
const PLAN_BUDGET_MS: f64 = 1000.0;

pub fn plan(a: &PlanArgs) -> Result<ExitCode> {
    let config = crate::load_config(&a.params)?;
    let mut params = config.params;
    params.time_budget_ms = match a.time_budget {
        Some(ms) => ms,
        None if config.sets_budget => params.time_budget_ms,
        None => PLAN_BUDGET_MS,
    };
    // Read as the plugin reads a map message: kept as its node stream, the
    // band's columns prepared once, the planning window copied from them.
    let t = Instant::now();
    let mut map = nbv_octomap::FullMap::read_file(&a.map, None)
        .with_context(|| format!("cannot use {}", a.map.display()))?;
    let read_ms = nbv_core::budget::elapsed_ms(t);
    let cfg = a.grid.extraction(config.grid)?;
    let t = Instant::now();
    map.prepare(&cfg)?;
    let prepare_ms = nbv_core::budget::elapsed_ms(t);
    let t = Instant::now();
    let window = cfg.window_around(&[(a.start.x, a.start.y), (a.goal.x, a.goal.y)])?;
    let grid = map.extract(window, &cfg)?;
    let extract_ms = nbv_core::budget::elapsed_ms(t);
    let mut planner: Box<dyn GlobalPlanner> = match a.planner.as_str() {
        "baseline" => Box::new(ThresholdPlanner::new(params.clone())?),
        "nbv-opt" => Box::new(NbvPlanner::new(nbv_core::Params {
            variant: nbv_core::Variant::Opt,
            ..params.clone()
        })?),
        _ => Box::new(NbvPlanner::new(params.clone())?),
    };
    let req = PlanRequest {
        start: a.start,
        goal: a.goal,
        map_stamp: 0,
        tolerance_m: 0.0,
    };
    let result = planner.plan(&grid, &req);
    if let Err(e @ (PlanError::InvalidInput(_) | PlanError::InvalidMap(_))) = &result {
        bail!("{e}");
    }
    let report = planner.last_report();
    let mut out = decision_json(&result, report);
    out["planner"] = json!(a.planner);
    out["timing_ms"]["read_map"] = json!(read_ms);
    out["timing_ms"]["prepare_map"] = json!(prepare_ms);
    out["timing_ms"]["extract_grid"] = json!(extract_ms);
    let text = serde_json::to_string_pretty(&out)?;
    println!("{text}");
    if let Some(path) = &a.json {
        std::fs::write(path, &text).with_context(|| format!("writing {}", path.display()))?;
    }
    if let (Some(path), Some(report)) = (&a.png, report) {
        let canvas = nbv_sim::draw::report_picture(
            report,
            &a.start,
            (a.goal.x, a.goal.y),
            params.goal_tolerance_m,
        )
        .context("the report holds no grid to draw")?;
        canvas.save(path).map_err(anyhow::Error::msg)?;
    }
    Ok(if result.is_ok() {
        ExitCode::SUCCESS
    } else if matches!(result, Err(PlanError::TimeBudget(_))) {
        ExitCode::from(4)
    } else {
        ExitCode::from(3)
    })
}

pub fn map(a: &MapArgs) -> Result<()> {
    let world = match a.world.as_str() {
        "open" => World::open(),
        "empty" => World::empty([-20.0, -20.0, 20.0, 20.0], (0.0, 0.0)),
        other => crate::sim::load_world(other, 0.0)?,
    };
    let mapper = RangeAwareMapper {
        max_range_m: a.range,
        ..RangeAwareMapper::default()
    };
    let views: Vec<Pose2> = a
        .views
        .iter()
        .flat_map(|v| std::iter::repeat_n(*v, a.frames.max(1)))
        .collect();
    let mut tree = nbv_sim::map_views(&world, &CameraModel::default(), &mapper, &views, a.stride)?;
    tree.write_file(&a.out, a.binary)?;
    eprintln!(
        "nbv: wrote {} ({} nodes) from {} view(s) of `{}`",
        a.out.display(),
        tree.size(),
        a.views.len(),
        world.name
    );
    Ok(())
}

pub fn fine_map(a: &FineMapArgs) -> Result<()> {
    use nbv_sim::fine_map::{fine_map, FreeSpace};
    let free = if a.mixed {
        FreeSpace::Mixed
    } else {
        FreeSpace::Floor
    };
    let mut tree = fine_map(a.side as usize, a.seed, free)?;
    tree.write_file(&a.out, false)?;
    eprintln!(
        "nbv: wrote {} ({} × {} cells at {} m, {} nodes)",
        a.out.display(),
        a.side,
        a.side,
        nbv_sim::fine_map::RESOLUTION_M,
        tree.size()
    );
    Ok(())
}
