//! `nbv`: the project's command-line tool.

mod maps;
mod sim;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use nbv_core::{scenes, GlobalPlanner, Goal, NbvPlanner, Params, PlanRequest, ThresholdPlanner};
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
    /// Describe a saved full OctoMap (.ot): resolution, bounds, leaves, and
    /// the U/O/F/N counts of its planning grid.
    Inspect(maps::InspectArgs),
    /// Run one first planning call on a saved full OctoMap (.ot) and print
    /// the decision as JSON. Exit status: 0 with a plan, 3 when the goal is
    /// unreachable (or blocked), 2 on invalid input (message on stderr).
    Plan(maps::PlanArgs),
    /// Simulate one run: the robot maps the world with a noisy depth camera
    /// at 2 Hz, plans at 1 Hz and follows the plan until S, U or F; writes
    /// episode.json and episode.png.
    Episode(sim::EpisodeArgs),
    /// Run the paper's protocol: one episode per start × run × planner ×
    /// noise, in parallel; writes the table (Markdown, CSV, JSON), a chart
    /// and pictures of the first run of each group.
    Experiment(sim::ExperimentArgs),
    /// Check a world file and draw it (boxes, starts, goal).
    World(sim::WorldArgs),
    /// Map noise-free camera views of a world (built in or TOML) into a full OctoMap
    /// and save it (.ot, or .bt with --binary).
    Map(maps::MapArgs),
}

pub(crate) fn load_params(path: &Option<PathBuf>) -> Result<Params> {
    match path {
        None => Ok(Params::default()),
        Some(p) => {
            let text =
                std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
            Params::from_toml(&text).with_context(|| format!("in {}", p.display()))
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
        out.insert(name.to_string(), maps::decision_json(&result, report));
    }
    Ok(serde_json::Value::Object(out))
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Demo { params } => load_params(&params).and_then(demo).map(|v| {
            println!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
            ExitCode::SUCCESS
        }),
        Command::Params => {
            print!("{}", Params::default().to_toml());
            Ok(ExitCode::SUCCESS)
        }
        Command::Inspect(a) => maps::inspect(&a).map(|()| ExitCode::SUCCESS),
        Command::Plan(a) => maps::plan(&a),
        Command::Map(a) => maps::map(&a).map(|()| ExitCode::SUCCESS),
        Command::Episode(a) => sim::episode(&a).map(|()| ExitCode::SUCCESS),
        Command::Experiment(a) => sim::experiment(&a).map(|()| ExitCode::SUCCESS),
        Command::World(a) => sim::world(&a).map(|()| ExitCode::SUCCESS),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("nbv: {e:#}");
            ExitCode::from(2)
        }
    }
}
