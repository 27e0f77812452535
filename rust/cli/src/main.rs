//! `nbv`: the project's command-line tool.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use nbv_core::{scenes, GlobalPlanner, Goal, NbvPlanner, Params, PlanRequest, ThresholdPlanner};
use serde_json::json;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "nbv",
    version,
    about = "Next-best-view path planning on uncertain occupancy maps (Banfi, Woo, Campbell)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Plan once on the built-in Open-world scene (first view from the right
    /// start (3, −6, 90°), goal (1, 1)) with the NBV planner and the baseline,
    /// and print both results as JSON.
    Demo {
        /// Planner parameters (TOML); missing keys keep the paper's values.
        #[arg(long)]
        params: Option<PathBuf>,
    },
    /// Print the paper's default parameters as TOML.
    Params,
}

fn load_params(path: &Option<PathBuf>) -> Result<Params> {
    match path {
        None => Ok(Params::default()),
        Some(p) => {
            let text =
                std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
            Ok(Params::from_toml(&text)?)
        }
    }
}

fn demo(params: Params) -> Result<serde_json::Value> {
    let (map, start, (gx, gy)) = scenes::open_world_right_start();
    let req = PlanRequest {
        start,
        goal: Goal {
            x: gx,
            y: gy,
            yaw: None,
        },
        map_stamp: 0,
    };
    let mut out = serde_json::Map::new();
    let mut planners: Vec<(&str, Box<dyn GlobalPlanner>)> = vec![
        ("nbv", Box::new(NbvPlanner::new(params.clone())?)),
        ("baseline", Box::new(ThresholdPlanner::new(params)?)),
    ];
    for (name, planner) in planners.iter_mut() {
        let result = planner.plan(&map, &req);
        let report = planner.last_report();
        let entry = json!({
            "status": match &result { Ok(_) => "ok".to_string(), Err(e) => e.to_string() },
            "stage": report.map(|r| r.stage.number()),
            "reason": report.map(|r| r.reason.clone()),
            "hypotheses": report.map(|r| r.hypotheses.iter().map(|h| json!({
                "length_m": h.length_m, "unknown_cells": h.unknown_cells, "uncertain_cells": h.uncertain_cells,
            })).collect::<Vec<_>>()),
            "candidates": report.map(|r| r.candidates.len()),
            "nbv": report.and_then(|r| r.nbv.as_ref()).map(|n| json!({"pose": [n.pose.x, n.pose.y, n.pose.yaw], "score": n.score.j})),
            "plan_poses": result.as_ref().map(|p| p.plan.len()).unwrap_or(0),
            "timing_ms": report.map(|r| r.timings),
        });
        out.insert(name.to_string(), entry);
    }
    Ok(serde_json::Value::Object(out))
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Demo { params } => load_params(&params).and_then(demo).map(|v| {
            println!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
        }),
        Command::Params => {
            print!("{}", Params::default().to_toml());
            Ok(())
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("nbv: {e:#}");
            ExitCode::from(2)
        }
    }
}
