//! One simulated run (Sec. V): a robot with a depth camera maps the world
//! into OctoMap at 2 Hz, a planner plans at 1 Hz of simulated time on the
//! planning grid extracted from the map, and a local controller tracks the
//! plan at 20 Hz, until the goal region is reached ("S"), the planner
//! declares the goal unreachable ("U"), or the robot makes no progress for
//! a bounded time or runs out of time ("F").
//!
//! Planners: `nbv` (the paper's, mapping range 7 m), `nbv-opt` (the same
//! core with `variant = "opt"`, 7 m), `b7` (the threshold
//! baseline with 7 m) and `b3.5` (the baseline with 3.5 m). The planner is
//! the same stateful object the ROS plugin wraps.

use crate::camera::CameraModel;
use crate::noise::NoiseModel;
use crate::robot::{ControllerParams, Robot, RobotModel};
use crate::sensor::Sensor;
use crate::variation::{RunDraws, Variation};
use crate::world::World;
use nbv_core::DenseGrid;
use nbv_core::{
    GlobalPlanner, Goal, MapView, NbvPlanner, Params, PlanError, PlanRequest, Pose2,
    ThresholdPlanner,
};
use nbv_octomap::grid::extract;
use nbv_octomap::{GridExtraction, OcTree, PlanningGrid, RangeAwareMapper};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// The three planners of the paper's evaluation, and nbv-opt.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum PlannerKind {
    #[serde(rename = "nbv")]
    Nbv,
    /// The NBV planner with `variant = "opt"` (not in the paper).
    #[serde(rename = "nbv-opt")]
    NbvOpt,
    #[serde(rename = "b3.5")]
    B35,
    #[serde(rename = "b7")]
    B7,
}

impl PlannerKind {
    pub fn name(self) -> &'static str {
        match self {
            PlannerKind::Nbv => "nbv",
            PlannerKind::NbvOpt => "nbv-opt",
            PlannerKind::B35 => "b3.5",
            PlannerKind::B7 => "b7",
        }
    }

    pub fn parse(s: &str) -> Option<Self> {
        match s.to_ascii_lowercase().as_str() {
            "nbv" => Some(PlannerKind::Nbv),
            "nbv-opt" | "nbvopt" => Some(PlannerKind::NbvOpt),
            "b3.5" | "b35" => Some(PlannerKind::B35),
            "b7" => Some(PlannerKind::B7),
            _ => None,
        }
    }

    /// Mapping range (m): the baselines differ only in it (Sec. V-C).
    pub fn mapping_range_m(self) -> f64 {
        match self {
            PlannerKind::B35 => 3.5,
            _ => 7.0,
        }
    }

    /// A table label as in the paper.
    pub fn label(self) -> &'static str {
        match self {
            PlannerKind::Nbv => "NBV",
            PlannerKind::NbvOpt => "NBV-opt",
            PlannerKind::B35 => "B3.5",
            PlannerKind::B7 => "B7",
        }
    }
}

/// Everything an episode needs.
#[derive(Debug, Clone)]
pub struct EpisodeConfig {
    pub world: World,
    pub planner: PlannerKind,
    /// The noise preset's name (`low`, `high`, `none`) and model.
    pub noise_name: String,
    pub noise: Option<NoiseModel>,
    pub start: Pose2,
    pub seed: u64,
    pub params: Params,
    pub camera: CameraModel,
    pub robot: RobotModel,
    pub controller: ControllerParams,
    pub extraction: GridExtraction,
    pub timeout_s: f64,
    /// "F" when the robot moved less than `stuck_progress_m` in this long.
    pub stuck_window_s: f64,
    pub stuck_progress_m: f64,
    /// Consecutive planning failures (goal unreachable or blocked) that
    /// make the episode "U" — move_base aborts after its planner patience.
    pub unreachable_patience: u32,
    /// Mapping before the first planning call (s): the robot receives its
    /// goal after the map has integrated a few frames.
    pub warmup_s: f64,
    /// Use every k-th pixel of the noisy image for the cloud (the cloud is
    /// voxel-downsampled at 0.25 m right after).
    pub cloud_stride: usize,
    pub dt_s: f64,
    pub map_period_s: f64,
    pub plan_period_s: f64,
    /// Run-to-run variation beyond the paper's noise model.
    pub variation: Variation,
}

impl EpisodeConfig {
    /// The paper's set-up for one planner, noise preset and start.
    pub fn new(
        world: World,
        planner: PlannerKind,
        noise_name: &str,
        start: Pose2,
        seed: u64,
    ) -> Result<Self, String> {
        let noise = NoiseModel::preset(noise_name)
            .ok_or_else(|| format!("unknown noise `{noise_name}` (low, high, none)"))?;
        Ok(Self {
            world,
            planner,
            noise_name: noise_name.to_owned(),
            noise,
            start,
            seed,
            params: Params::default(),
            camera: CameraModel::default(),
            robot: RobotModel::default(),
            controller: ControllerParams::default(),
            extraction: GridExtraction::default(),
            timeout_s: 120.0,
            stuck_window_s: 15.0,
            stuck_progress_m: 0.3,
            unreachable_patience: 3,
            warmup_s: 1.0,
            cloud_stride: 2,
            dt_s: 0.05,
            map_period_s: 0.5,
            plan_period_s: 1.0,
            variation: Variation::default(),
        })
    }
}

/// The readings of the noise model a run can use (docs/DESIGN.md §25):
/// `literal` (the default), the four alternatives of
/// [`crate::noise::Reading::named`], and `no-band-top`, the literal
/// reading with no upper limit on the height band the grid is read from.
pub const READINGS: [&str; 6] = [
    "literal",
    "depth",
    "additive",
    "square",
    "sigma-std",
    "no-band-top",
];

impl EpisodeConfig {
    /// This configuration with the reading `name` (one of [`READINGS`]).
    pub fn with_reading(mut self, name: &str) -> Result<Self, String> {
        if name == "no-band-top" {
            self.extraction.band_max_z_m = f64::INFINITY;
            return Ok(self);
        }
        let reading = crate::noise::Reading::named(name)
            .ok_or_else(|| format!("unknown noise reading `{name}` ({})", READINGS.join(", ")))?;
        if let Some(n) = &mut self.noise {
            n.reading = reading;
        }
        Ok(self)
    }
}

/// How an episode ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Outcome {
    /// The goal region was reached.
    S,
    /// The planner declared the goal unreachable.
    U,
    /// The robot got stuck or ran out of time.
    F,
}

/// Wall-clock seconds spent in each part of the simulation.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Breakdown {
    pub render_s: f64,
    pub noise_s: f64,
    pub mapping_s: f64,
    pub extract_s: f64,
    pub planning_s: f64,
    pub control_s: f64,
    pub total_s: f64,
}

/// Planner timing over the episode (ms).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct PlannerTimings {
    pub mean_ms: f64,
    pub max_ms: f64,
    /// Mean of the calls that ran Stage 1's NBV search.
    pub stage1_mean_ms: f64,
}

/// The summary of an episode (`episode.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeResult {
    pub world: String,
    pub planner: PlannerKind,
    pub noise: String,
    pub start: [f64; 3],
    pub seed: u64,
    pub outcome: Outcome,
    pub reason: String,
    pub distance_m: f64,
    pub time_s: f64,
    pub planning_calls: u32,
    pub stages_visited: Vec<u8>,
    /// Measured, so different in every run of the same seed: an
    /// experiment keeps it (and `wall`) apart, in `timings.jsonl`, and
    /// leaves both out of `episodes.jsonl` (zero: not written).
    #[serde(default, skip_serializing_if = "unmeasured")]
    pub planner_timings: PlannerTimings,
    /// The world's offset against the map grid in this run (m).
    pub grid_offset_m: [f64; 2],
    /// How far the robot's pose estimate was off at the end (m).
    pub final_odometry_error_m: f64,
    #[serde(default, skip_serializing_if = "unmeasured")]
    pub wall: Breakdown,
    /// One line per planning call: what the planner decided.
    pub calls: Vec<CallLog>,
}

/// Whether a measurement was left out (all zero).
fn unmeasured<T: Default + PartialEq>(t: &T) -> bool {
    *t == T::default()
}

/// One planning call as logged in `episode.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CallLog {
    pub t_s: f64,
    pub pose: [f64; 3],
    pub stage: u8,
    pub plan_poses: usize,
    pub plan_length_m: f64,
    pub reason: String,
}

/// What the picture of an episode needs.
#[derive(Debug)]
pub struct EpisodeTrace {
    pub trajectory: Vec<Pose2>,
    /// The hypotheses of each Stage 1 that produced an NBV pose.
    pub hypotheses: Vec<Vec<Vec<Pose2>>>,
    pub nbv_poses: Vec<Pose2>,
    pub final_map: Option<PlanningGrid>,
    pub tree: OcTree,
}

/// The random stream of the paper's noise model in an episode (and in the
/// simulator's C ABI, so that a seed gives the same noise in both).
pub const NOISE_STREAM: u64 = 0x5EED;

/// Seconds since `t` (the episode's wall-clock breakdown is in seconds).
fn elapsed_s(t: Instant) -> f64 {
    t.elapsed().as_secs_f64()
}

/// Runs one episode.
///
/// Positions in the result and the trace are in the world's own frame; the
/// run itself happens in a copy of the world moved by the run's offset
/// against the map grid ([`Variation::grid_offset`]).
pub fn run(cfg: &EpisodeConfig) -> Result<(EpisodeResult, EpisodeTrace), String> {
    cfg.params.validate().map_err(|e| e.to_string())?;
    cfg.camera.validate()?;
    cfg.variation.validate()?;
    if let Some(n) = &cfg.noise {
        n.validate()?;
    }
    let t_total = Instant::now();
    let mut wall = Breakdown::default();
    let params = Params {
        seed: rand::Rng::next_u64(&mut nbv_core::rrt::rng_for(cfg.seed, 0xA11CE)),
        ..cfg.params.clone()
    };
    let mut planner: Box<dyn GlobalPlanner> = match cfg.planner {
        PlannerKind::Nbv => Box::new(NbvPlanner::new(params).map_err(|e| e.to_string())?),
        PlannerKind::NbvOpt => Box::new(
            NbvPlanner::new(Params {
                variant: nbv_core::Variant::Opt,
                ..params
            })
            .map_err(|e| e.to_string())?,
        ),
        _ => Box::new(ThresholdPlanner::new(params).map_err(|e| e.to_string())?),
    };
    let mapper = RangeAwareMapper {
        max_range_m: cfg.planner.mapping_range_m(),
        ..RangeAwareMapper::default()
    };
    let mut tree = mapper.new_tree().map_err(|e| e.to_string())?;
    let v = &cfg.variation;
    let RunDraws {
        offset,
        mut odometry,
        mut actuation,
        stereo,
    } = v.draws(
        cfg.seed,
        mapper.resolution_m,
        cfg.start,
        cfg.camera.focal_px(),
    );
    let world = cfg.world.translated(offset.0, offset.1);
    let goal = Goal {
        x: world.goal.0,
        y: world.goal.1,
        yaw: None,
    };
    let mut sensor = Sensor::new(
        &cfg.camera,
        cfg.noise,
        nbv_core::rrt::rng_for(cfg.seed, NOISE_STREAM),
        Some(stereo),
        cfg.cloud_stride,
    );
    let mut robot = Robot::new(odometry.estimate);
    let mut trace = EpisodeTrace {
        trajectory: vec![cfg.start],
        hypotheses: Vec::new(),
        nbv_poses: Vec::new(),
        final_map: None,
        tree: mapper.new_tree().map_err(|e| e.to_string())?,
    };
    let mut plan: Vec<Pose2> = Vec::new();
    let (mut distance, mut calls, mut frames, mut failures) = (0.0, 0u32, 0u64, 0u32);
    let mut stages: Vec<u8> = Vec::new();
    let mut call_ms: Vec<f64> = Vec::new();
    let mut calls_log: Vec<CallLog> = Vec::new();
    let mut stage1_ms: Vec<f64> = Vec::new();
    let mut progress: Vec<(f64, Pose2)> = vec![(0.0, cfg.start)];
    let steps = (cfg.timeout_s / cfg.dt_s).round() as u64;
    let map_every = (cfg.map_period_s / cfg.dt_s).round().max(1.0) as u64;
    let plan_every = (cfg.plan_period_s / cfg.dt_s).round().max(1.0) as u64;
    let warmup = (cfg.warmup_s / cfg.dt_s).round() as u64;
    let (map_phase, plan_phase) = v.clock_phases(cfg.seed, map_every, plan_every);
    let mut outcome = (Outcome::F, format!("timeout after {} s", cfg.timeout_s));

    for step in 0..=steps + warmup {
        let t = step as f64 * cfg.dt_s;
        // Mapping at 2 Hz: the camera sees from the true pose; the cloud is
        // placed with the estimated one.
        let believed = odometry.estimate;
        if step % map_every == map_phase {
            let times = sensor.frame(&world, &robot.pose);
            wall.render_s += times.render_s;
            wall.noise_s += times.noise_s;
            let t0 = Instant::now();
            let (origin, cloud) = sensor.cloud_in_map(&believed);
            mapper
                .insert(&mut tree, origin, cloud)
                .map_err(|e| e.to_string())?;
            frames += 1;
            // The planner learns where each update was taken from: Stage 2
            // waits for one taken within the NBV tolerances.
            planner.observe(MapView {
                stamp: frames,
                pose: believed,
            });
            wall.mapping_s += elapsed_s(t0);
        }
        if step < warmup {
            continue;
        }
        let t_run = t - warmup as f64 * cfg.dt_s;
        if robot.pose.distance_to(goal.x, goal.y) <= world.goal_radius_m {
            outcome = (Outcome::S, "goal region reached".into());
            break;
        }
        // Planning at 1 Hz, from the estimated pose.
        if (step - warmup) % plan_every == plan_phase {
            let t0 = Instant::now();
            let window = cfg
                .extraction
                .window_around(&[(believed.x, believed.y), (goal.x, goal.y)])
                .map_err(|e| e.to_string())?;
            let grid = extract(&tree, window, &cfg.extraction).map_err(|e| e.to_string())?;
            wall.extract_s += elapsed_s(t0);
            let t0 = Instant::now();
            let req = PlanRequest {
                start: believed,
                goal,
                map_stamp: frames,
                tolerance_m: 0.0,
            };
            let result = planner.plan(&grid, &req);
            wall.planning_s += elapsed_s(t0);
            calls += 1;
            if let Some(r) = planner.last_report() {
                call_ms.push(r.timings.total_ms);
                let stage = r.stage.number();
                if !stages.contains(&stage) {
                    stages.push(stage);
                }
                if r.timings.rrt_ms > 0.0 {
                    stage1_ms.push(r.timings.total_ms);
                    if let Some(nbv) = &r.nbv {
                        trace.nbv_poses.push(nbv.pose);
                        trace
                            .hypotheses
                            .push(r.hypotheses.iter().map(|h| h.poses.clone()).collect());
                    }
                }
            }
            trace.final_map = Some(grid);
            calls_log.push(CallLog {
                t_s: t_run,
                pose: [
                    robot.pose.x - offset.0,
                    robot.pose.y - offset.1,
                    robot.pose.yaw,
                ],
                stage: planner.last_report().map_or(0, |r| r.stage.number()),
                plan_poses: result.as_ref().map_or(0, |p| p.plan.len()),
                plan_length_m: result
                    .as_ref()
                    .map_or(0.0, |p| nbv_core::geometry::path_length(&p.plan)),
                reason: match &result {
                    Ok(_) => planner
                        .last_report()
                        .map(|r| r.reason.clone())
                        .unwrap_or_default(),
                    Err(e) => e.to_string(),
                },
            });
            match result {
                Ok(p) => {
                    plan = p.plan;
                    failures = 0;
                }
                Err(e @ (PlanError::Unreachable(_) | PlanError::GoalBlocked(_))) => {
                    failures += 1;
                    plan.clear();
                    if failures >= cfg.unreachable_patience {
                        outcome = (Outcome::U, e.to_string());
                        break;
                    }
                }
                Err(e) => {
                    outcome = (Outcome::F, format!("planner error: {e}"));
                    break;
                }
            }
        }
        // Control at 20 Hz.
        let t0 = Instant::now();
        let before = robot.pose;
        let cmd = robot.command_from(&believed, &plan, &cfg.robot, &cfg.controller, &world);
        robot.step(actuation.apply(cmd), cfg.dt_s, &cfg.robot, &world);
        odometry.update(&before, &robot.pose);
        distance += before.distance(&robot.pose);
        if step % map_every == 0 {
            trace.trajectory.push(robot.pose);
        }
        wall.control_s += elapsed_s(t0);
        // Stuck: no progress within the window.
        progress.push((t_run, robot.pose));
        while progress.len() > 1 && progress[0].0 < t_run - cfg.stuck_window_s {
            progress.remove(0);
        }
        if t_run >= cfg.stuck_window_s
            && progress
                .iter()
                .all(|(_, p)| p.distance(&robot.pose) < cfg.stuck_progress_m)
        {
            outcome = (
                Outcome::F,
                format!("no progress for {} s", cfg.stuck_window_s),
            );
            break;
        }
    }
    trace.trajectory.push(robot.pose);
    let final_odometry_error_m = odometry.estimate.distance(&robot.pose);
    unshift(&mut trace, offset);
    let time_s = (progress.last().map_or(0.0, |p| p.0)).max(0.0);
    let mean = |v: &[f64]| {
        if v.is_empty() {
            0.0
        } else {
            v.iter().sum::<f64>() / v.len() as f64
        }
    };
    wall.total_s = elapsed_s(t_total);
    let result = EpisodeResult {
        world: cfg.world.name.clone(),
        planner: cfg.planner,
        noise: cfg.noise_name.clone(),
        start: [cfg.start.x, cfg.start.y, cfg.start.yaw.to_degrees()],
        seed: cfg.seed,
        outcome: outcome.0,
        reason: outcome.1,
        distance_m: distance,
        time_s,
        planning_calls: calls,
        stages_visited: stages,
        planner_timings: PlannerTimings {
            mean_ms: mean(&call_ms),
            max_ms: call_ms.iter().copied().fold(0.0, f64::max),
            stage1_mean_ms: mean(&stage1_ms),
        },
        grid_offset_m: [offset.0, offset.1],
        final_odometry_error_m,
        wall,
        calls: calls_log,
    };
    trace.tree = tree;
    Ok((result, trace))
}

/// Moves the trace back into the world's own frame.
fn unshift(trace: &mut EpisodeTrace, (dx, dy): (f64, f64)) {
    let back = |p: &mut Pose2| *p = Pose2::new(p.x - dx, p.y - dy, p.yaw);
    trace.trajectory.iter_mut().for_each(back);
    trace.nbv_poses.iter_mut().for_each(back);
    for set in &mut trace.hypotheses {
        for h in set {
            h.iter_mut().for_each(back);
        }
    }
    if let Some(grid) = trace.final_map.take() {
        let mut g = nbv_core::OccupancyMap::geometry(&grid);
        g.origin_x -= dx;
        g.origin_y -= dy;
        trace.final_map = DenseGrid::from_cells(g, grid.cells().to_vec()).ok();
    }
}
