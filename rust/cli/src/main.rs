//! `nbv`: the project's command-line tool.

mod families;
mod maps;
mod sim;

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use nbv_core::{scenes, GlobalPlanner, Goal, NbvPlanner, Params, PlanRequest, ThresholdPlanner};
use nbv_octomap::GridExtraction;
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
    /// start (3, −6, 90°), goal (1, 1)) with the NBV planner, nbv-opt and the
    /// baseline, and print the results as JSON.
    Demo {
        /// Planner parameters (TOML); missing keys keep the paper's values.
        #[arg(long)]
        params: Option<PathBuf>,
    },
    /// Print the paper's default parameters as TOML, each with its one-line
    /// doc and range as a comment.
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
    /// Join the output folders of `nbv experiment --shard K/N` (every K of
    /// one N) into the files the whole run writes, byte for byte (but
    /// timings.jsonl, which holds what each shard measured).
    Merge(sim::MergeArgs),
    /// Measure how the results depend on the reading of the noise model:
    /// where moved pixels land, phantom obstacle cells by distance, and the
    /// three planners' outcomes in both worlds, per reading and noise level;
    /// writes sensitivity.md, sensitivity.json and phantom_*.png.
    Sensitivity(sim::SensitivityArgs),
    /// Check a world file and draw it (boxes, starts, goal).
    World(sim::WorldArgs),
    /// Map noise-free camera views of a world (built in or TOML) into a full OctoMap
    /// and save it (.ot, or .bt with --binary).
    Map(maps::MapArgs),
    /// Write a large synthetic full OctoMap (.ot): SIDE × SIDE cells at 0.05 m
    /// from the origin, 16 voxel layers, random 5 × 5-cell obstacle columns on
    /// 2 % of the cells, a free floor (or, with --mixed, the grid-extraction
    /// benchmark's mixed free space); the same arguments give the same map.
    FineMap(maps::FineMapArgs),
    /// Write the benchmark map families (1000 × 1000 cells at 0.05 m:
    /// random blocks on 2, 5 and 10 % with a way through, a maze, offices,
    /// large unknown regions), each also after an update of 1 % of its
    /// cells, as map_server maps (PGM and YAML) and `families.tsv`.
    Families(families::FamiliesArgs),
    /// Time the baseline planner's whole call on the map families (first
    /// call, repeated, the robot a cell over, first after an update) and, given navfn's times on
    /// the same maps, print the ratios (`make bench-navfn`); then what
    /// finding an update's changed rows costs beside classifying the map,
    /// and the snapshot with the last configuration space carried beside
    /// the same recomputed.
    BenchFamilies(families::BenchFamiliesArgs),
}

/// What a `--params` TOML file holds.
pub(crate) struct Config {
    pub params: Params,
    /// Its `[grid]` table: how the planning grid is read off a saved map.
    pub grid: Option<GridExtraction>,
    /// Whether it sets `time_budget_ms` (else `nbv plan` applies its own default).
    pub sets_budget: bool,
}

/// The planner parameters of a TOML file (the paper's without one).
pub(crate) fn load_config(path: &Option<PathBuf>) -> Result<Config> {
    let Some(p) = path else {
        return Ok(Config {
            params: Params::default(),
            grid: None,
            sets_budget: false,
        });
    };
    let text = std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
    let context = || format!("in {}", p.display());
    let mut table: toml::Table = text.parse().with_context(context)?;
    let grid = match table.remove("grid") {
        None => None,
        Some(g) => {
            let g: GridExtraction = g
                .try_into()
                .with_context(|| format!("in the [grid] table of {}", p.display()))?;
            g.validate().with_context(context)?;
            Some(g)
        }
    };
    // Parsed again from the file's own text when there is no [grid] table,
    // so errors point at its lines.
    let params = if grid.is_none() {
        Params::from_toml(&text)
    } else {
        Params::from_toml(&toml::to_string(&table)?)
    }
    .with_context(context)?;
    Ok(Config {
        params,
        grid,
        sets_budget: table.contains_key("time_budget_ms"),
    })
}

/// The planner parameters of a TOML file, for the simulator's commands
/// (their grid is the simulated mapper's, so a `[grid]` table is refused
/// rather than silently ignored).
pub(crate) fn load_params(path: &Option<PathBuf>) -> Result<Params> {
    let c = load_config(path)?;
    if c.grid.is_some() {
        bail!("a [grid] table applies to `nbv plan` and `nbv inspect` only");
    }
    Ok(c.params)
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
        tolerance_m: 0.0,
    };
    let mut out = serde_json::Map::new();
    let mut planners: Vec<(&str, Box<dyn GlobalPlanner>)> = vec![
        ("nbv", Box::new(NbvPlanner::new(params.clone())?)),
        (
            "nbv-opt",
            Box::new(NbvPlanner::new(Params {
                variant: nbv_core::Variant::Opt,
                ..params.clone()
            })?),
        ),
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
    // A closed pipe (`nbv bench-families | head`) ends the program quietly,
    // as it ends any Unix filter: Rust ignores SIGPIPE, and every print to
    // a closed stdout would then panic instead.
    // SAFETY: done first, before any other thread exists; SIG_DFL is a
    // valid disposition for SIGPIPE.
    #[cfg(unix)]
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Demo { params } => load_params(&params).and_then(demo).map(|v| {
            println!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
            ExitCode::SUCCESS
        }),
        Command::Params => {
            // Each key with its one-line doc and range, from the core's list.
            // Written to a locked stdout, errors ignored (where SIGPIPE
            // does not end the program on a closed pipe, the output ends).
            use std::io::Write;
            let mut out = std::io::stdout().lock();
            let fields = Params::fields();
            let mut table = String::new();
            for line in Params::default().to_toml().lines() {
                if let Some(t) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
                    table = format!("{t}.");
                } else if let Some((key, _)) = line.split_once(" = ") {
                    let name = format!("{table}{key}");
                    if let Some(f) = fields.iter().find(|f| f.name == name) {
                        let range = f
                            .range
                            .as_ref()
                            .map(|r| format!(" Range {r}."))
                            .unwrap_or_default();
                        let _ = writeln!(out, "# {}{range}", f.doc);
                    }
                }
                let _ = writeln!(out, "{line}");
            }
            // The grid settings of `nbv plan` and `nbv inspect`, commented
            // out so that the output stays valid for the simulator's commands.
            let grid = toml::to_string(&GridExtraction::default()).unwrap_or_default();
            let _ = writeln!(
                out,
                "\n# How `nbv plan` and `nbv inspect` read the planning grid off a map:"
            );
            let _ = writeln!(out, "# [grid]");
            for line in grid.lines() {
                let _ = writeln!(out, "# {line}");
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Inspect(a) => maps::inspect(&a).map(|()| ExitCode::SUCCESS),
        Command::Plan(a) => maps::plan(&a),
        Command::Map(a) => maps::map(&a).map(|()| ExitCode::SUCCESS),
        Command::FineMap(a) => maps::fine_map(&a).map(|()| ExitCode::SUCCESS),
        Command::Families(a) => families::families(&a).map(|()| ExitCode::SUCCESS),
        Command::BenchFamilies(a) => families::bench(&a).map(|()| ExitCode::SUCCESS),
        Command::Episode(a) => sim::episode(&a).map(|()| ExitCode::SUCCESS),
        Command::Experiment(a) => sim::experiment(&a).map(|()| ExitCode::SUCCESS),
        Command::Merge(a) => sim::merge(&a).map(|()| ExitCode::SUCCESS),
        Command::Sensitivity(a) => sim::sensitivity(&a).map(|()| ExitCode::SUCCESS),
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
