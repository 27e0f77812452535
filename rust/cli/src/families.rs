//! Benchmark maps in families, for `make bench-navfn`: 1000 × 1000 cells
//! at 0.05 m each, written as map_server maps (PGM and YAML) that navfn's
//! side of the comparison reads too, so both plan on the same cells.
//!
//! One map of a family says little about another (a jump-point search pays
//! on sparse maps and much less where forced neighbours are everywhere), so
//! the families span what robots meet: random 5 × 5 blocks on 2, 5 and 10 %
//! of the cells with a way carved through them, a maze of one-cell walls,
//! offices (rooms joined by doors a little wider than the robot) and a map
//! with large unknown regions. Every map comes with the same map after an
//! update that a mapper's next view could make — a 100 × 100 window at the
//! centre (1 % of the cells) seen free — for the first call after an
//! update. Everything is drawn from a seed: the same seed, the same maps.

use anyhow::{bail, Context};
use clap::Args;
use nbv_core::budget::Deadline;
use nbv_core::snapshot::{Buffers, Snapshot};
use nbv_core::{ClassGrid, DenseGrid, GridGeometry, OccupancyMap, Thresholds};
use nbv_core::{GlobalPlanner, Goal, Params, PlanRequest, Pose2, ThresholdPlanner};
use rand::{Rng, RngExt};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Cells per side.
pub const SIDE: usize = 1000;
/// Cell size (m).
pub const RESOLUTION: f64 = 0.05;
const FREE: f32 = 0.05;
const OCCUPIED: f32 = 0.97;
/// Half the width of the way carved through the block maps (cells): 0.5 m,
/// room for the Jackal's 0.34 m footprint radius.
const CARVE_CELLS: f64 = 10.0;

/// One map of a family, row-major from the bottom row (NaN = unknown).
pub struct Family {
    pub name: &'static str,
    pub cells: Vec<f32>,
    /// The same map after the update.
    pub updated: Vec<f32>,
    pub start: (usize, usize),
    pub goal: (usize, usize),
}

/// Every family, drawn from `seed`.
pub fn all(seed: u64) -> Vec<Family> {
    let start = (10, 10);
    let goal = (SIDE - 11, SIDE - 11);
    let mut out = Vec::new();
    for (k, (name, per)) in [("blocks2", 50), ("blocks5", 20), ("blocks10", 10)]
        .into_iter()
        .enumerate()
    {
        let mut rng = nbv_core::rrt::rng_for(seed, k as u64);
        let mut cells = blocks(&mut rng, per);
        carve(&mut rng, &mut cells, start, goal);
        out.push(family(name, cells, start, goal));
    }
    let mut rng = nbv_core::rrt::rng_for(seed, 10);
    out.push(family(
        "maze",
        maze(&mut rng),
        (10, 10),
        (SIDE - 11, SIDE - 11),
    ));
    let mut rng = nbv_core::rrt::rng_for(seed, 11);
    out.push(family(
        "office",
        office(&mut rng),
        (50, 50),
        (SIDE - 51, SIDE - 51),
    ));
    let mut rng = nbv_core::rrt::rng_for(seed, 12);
    let mut cells = blocks(&mut rng, 50);
    carve(&mut rng, &mut cells, start, goal);
    unknown_regions(&mut rng, &mut cells, &[start, goal]);
    out.push(family("unknown", cells, start, goal));
    out
}

/// The families' grid: `SIDE` × `SIDE` cells of `RESOLUTION` at the origin.
fn geometry() -> GridGeometry {
    GridGeometry {
        origin_x: 0.0,
        origin_y: 0.0,
        resolution: RESOLUTION,
        width: SIDE,
        height: SIDE,
    }
}

/// The request from cell `start` to cell `goal`.
fn request(start: (usize, usize), goal: (usize, usize)) -> PlanRequest {
    let g = geometry();
    let (s, t) = (g.center(start.0, start.1), g.center(goal.0, goal.1));
    PlanRequest {
        start: Pose2::new(s.0, s.1, 0.0),
        goal: Goal {
            x: t.0,
            y: t.1,
            yaw: None,
        },
        map_stamp: 0,
        tolerance_m: 0.0,
    }
}

fn family(
    name: &'static str,
    cells: Vec<f32>,
    start: (usize, usize),
    goal: (usize, usize),
) -> Family {
    let mut updated = cells.clone();
    let (lo, hi) = (SIDE / 2 - 50, SIDE / 2 + 50);
    for iy in lo..hi {
        for ix in lo..hi {
            updated[iy * SIDE + ix] = FREE;
        }
    }
    Family {
        name,
        cells,
        updated,
        start,
        goal,
    }
}

/// Random 5 × 5 blocks until `1/per` of the cells are blocked.
fn blocks(rng: &mut impl Rng, per: usize) -> Vec<f32> {
    let mut cells = vec![FREE; SIDE * SIDE];
    let target = SIDE * SIDE / per;
    let mut blocked = 0;
    while blocked < target {
        let x0 = rng.random_range(0..SIDE - 5);
        let y0 = rng.random_range(0..SIDE - 5);
        for y in y0..y0 + 5 {
            for x in x0..x0 + 5 {
                if cells[y * SIDE + x] != OCCUPIED {
                    cells[y * SIDE + x] = OCCUPIED;
                    blocked += 1;
                }
            }
        }
    }
    cells
}

/// Clears a way from `start` to `goal` through four random waypoints.
fn carve(rng: &mut impl Rng, cells: &mut [f32], start: (usize, usize), goal: (usize, usize)) {
    let mut points = vec![(start.0 as f64, start.1 as f64)];
    for _ in 0..4 {
        points.push((
            rng.random_range(50.0..(SIDE - 50) as f64),
            rng.random_range(50.0..(SIDE - 50) as f64),
        ));
    }
    points.push((goal.0 as f64, goal.1 as f64));
    for w in points.windows(2) {
        let ((x0, y0), (x1, y1)) = (w[0], w[1]);
        let n = ((x1 - x0).hypot(y1 - y0) / 2.0).ceil() as usize + 1;
        for k in 0..=n {
            let t = k as f64 / n as f64;
            disc(
                cells,
                x0 + t * (x1 - x0),
                y0 + t * (y1 - y0),
                CARVE_CELLS,
                FREE,
            );
        }
    }
}

fn disc(cells: &mut [f32], cx: f64, cy: f64, r: f64, value: f32) {
    let (lo_x, hi_x) = ((cx - r).floor().max(0.0) as usize, (cx + r).ceil() as usize);
    let (lo_y, hi_y) = ((cy - r).floor().max(0.0) as usize, (cy + r).ceil() as usize);
    for y in lo_y..=hi_y.min(SIDE - 1) {
        for x in lo_x..=hi_x.min(SIDE - 1) {
            if (x as f64 - cx).hypot(y as f64 - cy) <= r {
                cells[y * SIDE + x] = value;
            }
        }
    }
}

/// A perfect maze (depth-first, from a random stack order) of 1 m
/// corridors between walls one cell thick.
fn maze(rng: &mut impl Rng) -> Vec<f32> {
    const ROOM: usize = 20;
    let n = SIDE / ROOM;
    let mut cells = vec![FREE; SIDE * SIDE];
    // Every wall first, then the passages the search opens.
    for i in 0..SIDE {
        for k in (0..SIDE).step_by(ROOM) {
            cells[i * SIDE + k] = OCCUPIED;
            cells[k * SIDE + i] = OCCUPIED;
        }
        cells[i * SIDE + SIDE - 1] = OCCUPIED;
        cells[(SIDE - 1) * SIDE + i] = OCCUPIED;
    }
    let mut seen = vec![false; n * n];
    let mut stack = vec![(0usize, 0usize)];
    seen[0] = true;
    while let Some(&(x, y)) = stack.last() {
        let mut next: Vec<(usize, usize)> = [(1i64, 0i64), (-1, 0), (0, 1), (0, -1)]
            .iter()
            .map(|&(dx, dy)| (x as i64 + dx, y as i64 + dy))
            .filter(|&(a, b)| a >= 0 && b >= 0 && (a as usize) < n && (b as usize) < n)
            .map(|(a, b)| (a as usize, b as usize))
            .filter(|&(a, b)| !seen[b * n + a])
            .collect();
        if next.is_empty() {
            stack.pop();
            continue;
        }
        let (a, b) = next.swap_remove(rng.random_range(0..next.len()));
        seen[b * n + a] = true;
        // Open the wall between the two rooms (its corners stay).
        if a != x {
            let wx = x.max(a) * ROOM;
            for wy in y * ROOM + 1..(y + 1) * ROOM {
                cells[wy * SIDE + wx] = FREE;
            }
        } else {
            let wy = y.max(b) * ROOM;
            for wx in x * ROOM + 1..(x + 1) * ROOM {
                cells[wy * SIDE + wx] = FREE;
            }
        }
        stack.push((a, b));
    }
    cells
}

/// Ten by ten rooms of 5 m, walls 0.1 m thick, a 0.8 m door at a random
/// place in every wall between two rooms.
fn office(rng: &mut impl Rng) -> Vec<f32> {
    const ROOM: usize = 100;
    const WALL: usize = 2;
    const DOOR: usize = 16;
    let mut cells = vec![FREE; SIDE * SIDE];
    for i in 0..SIDE {
        for k in (0..=SIDE).step_by(ROOM) {
            for t in 0..WALL {
                let w = (k + t).min(SIDE - 1);
                let w = if k == SIDE { SIDE - 1 - t } else { w };
                cells[i * SIDE + w] = OCCUPIED;
                cells[w * SIDE + i] = OCCUPIED;
            }
        }
    }
    let n = SIDE / ROOM;
    for r in 0..n {
        for k in 1..n {
            // A door in the vertical wall at x = k·ROOM in row r, and one
            // in the horizontal wall at y = k·ROOM in column r.
            let along = r * ROOM + rng.random_range(WALL + 4..ROOM - DOOR - 4);
            for d in along..along + DOOR {
                for t in 0..WALL {
                    cells[d * SIDE + k * ROOM + t] = FREE;
                }
            }
            let along = r * ROOM + rng.random_range(WALL + 4..ROOM - DOOR - 4);
            for d in along..along + DOOR {
                for t in 0..WALL {
                    cells[(k * ROOM + t) * SIDE + d] = FREE;
                }
            }
        }
    }
    cells
}

/// Six rectangles of 7.5–15 m unknown, away from `keep`.
fn unknown_regions(rng: &mut impl Rng, cells: &mut [f32], keep: &[(usize, usize)]) {
    let mut placed = 0;
    while placed < 6 {
        let (w, h) = (rng.random_range(150..300), rng.random_range(150..300));
        let (x0, y0) = (rng.random_range(0..SIDE - w), rng.random_range(0..SIDE - h));
        let near = keep
            .iter()
            .any(|&(x, y)| x + 30 >= x0 && x <= x0 + w + 30 && y + 30 >= y0 && y <= y0 + h + 30);
        if near {
            continue;
        }
        for y in y0..y0 + h {
            for x in x0..x0 + w {
                cells[y * SIDE + x] = f32::NAN;
            }
        }
        placed += 1;
    }
}

/// map_server's trinary PGM: 0 occupied, 254 free, 205 unknown, the top
/// row first.
fn pgm(cells: &[f32]) -> Vec<u8> {
    let mut out = format!("P5\n{SIDE} {SIDE}\n255\n").into_bytes();
    for r in 0..SIDE {
        let iy = SIDE - 1 - r;
        out.extend(cells[iy * SIDE..(iy + 1) * SIDE].iter().map(|&p| {
            if p.is_nan() {
                205
            } else if p >= 0.5 {
                0
            } else {
                254
            }
        }));
    }
    out
}

/// Reads a PGM written by [`write`] back into cells.
pub fn read_pgm(path: &Path) -> anyhow::Result<Vec<f32>> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    let header = format!("P5\n{SIDE} {SIDE}\n255\n");
    let Some(body) = bytes.strip_prefix(header.as_bytes()) else {
        bail!(
            "{}: not a {SIDE} × {SIDE} map of this generator",
            path.display()
        );
    };
    if body.len() != SIDE * SIDE {
        bail!(
            "{}: {} bytes of cells, expected {}",
            path.display(),
            body.len(),
            SIDE * SIDE
        );
    }
    let mut cells = vec![FREE; SIDE * SIDE];
    for (r, row) in body.chunks(SIDE).enumerate() {
        let iy = SIDE - 1 - r;
        for (ix, &v) in row.iter().enumerate() {
            cells[iy * SIDE + ix] = match v {
                0 => OCCUPIED,
                205 => f32::NAN,
                _ => FREE,
            };
        }
    }
    Ok(cells)
}

/// Writes every family into `dir`: `NAME.pgm` and `NAME.yaml` (map_server),
/// `NAME_updated.pgm` and `.yaml`, and `families.tsv` (name, start and goal
/// cells, and the robot's footprint radius in cells: the planner's default,
/// so that navfn's costmap is inflated by the radius ours plans with).
pub fn write(dir: &Path, families: &[Family]) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let radius_cells = Params::default().footprint_radius_m / RESOLUTION;
    let mut tsv = String::from("name\tstart_x\tstart_y\tgoal_x\tgoal_y\tradius_cells\n");
    for f in families {
        for (stem, cells) in [
            (f.name.to_string(), &f.cells),
            (format!("{}_updated", f.name), &f.updated),
        ] {
            std::fs::write(dir.join(format!("{stem}.pgm")), pgm(cells))?;
            std::fs::write(
                dir.join(format!("{stem}.yaml")),
                format!(
                    "image: {stem}.pgm\nresolution: {RESOLUTION}\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"
                ),
            )?;
        }
        let _ = writeln!(
            tsv,
            "{}\t{}\t{}\t{}\t{}\t{radius_cells}",
            f.name, f.start.0, f.start.1, f.goal.0, f.goal.1
        );
    }
    std::fs::write(dir.join("families.tsv"), tsv)?;
    Ok(())
}

#[derive(Args, Debug)]
pub struct FamiliesArgs {
    /// Where the maps go.
    #[arg(long)]
    out: PathBuf,
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

/// `nbv families`.
pub fn families(a: &FamiliesArgs) -> anyhow::Result<()> {
    let f = all(a.seed);
    write(&a.out, &f)?;
    println!("wrote {} families to {}", f.len(), a.out.display());
    Ok(())
}

#[derive(Args, Debug)]
pub struct BenchFamiliesArgs {
    /// The maps of `nbv families`.
    #[arg(long)]
    maps: PathBuf,
    /// navfn's times on the same maps (the lines of `navfn_compare`), for
    /// the ratios. Times taken minutes apart on a shared machine can
    /// differ by half: prefer `--navfn-bin`.
    #[arg(long, conflicts_with = "navfn_bin")]
    navfn: Option<PathBuf>,
    /// The `navfn_compare` program: run on each family just before the
    /// planner is timed on it, every round, so that each ratio compares
    /// times taken seconds apart.
    #[arg(long)]
    navfn_bin: Option<PathBuf>,
    /// Calls timed per case.
    #[arg(long, default_value_t = 11, value_parser = clap::value_parser!(u32).range(1..=1000))]
    calls: u32,
    /// Rounds over the families (navfn, then the planner, on each in
    /// turn); the table gives the median of the rounds and the range of
    /// the ratios.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=100))]
    rounds: u32,
    /// Planner parameters (TOML, as `nbv plan --params`); the paper's
    /// without. `make bench-navfn` also runs the families with the shipped
    /// move_base configuration's `plan_clearance_m` and `time_budget_ms`.
    #[arg(long)]
    params: Option<PathBuf>,
}

/// A cell (column, row).
type Cell = (usize, usize);

/// A line of families.tsv: the family's name, start and goal cells (the
/// last column, the footprint radius in cells, is navfn's).
fn tsv_line(line: &str) -> anyhow::Result<(&str, Cell, Cell)> {
    let w: Vec<&str> = line.split('\t').collect();
    let [name, sx, sy, gx, gy, _radius] = w.as_slice() else {
        bail!("families.tsv: bad line {line:?}");
    };
    Ok((name, (sx.parse()?, sy.parse()?), (gx.parse()?, gy.parse()?)))
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn elapsed_ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// Calls on the map after a planner's first and before the update's.
const WARM_CALLS: usize = 2;

/// The planner's times on one family (medians of the calls).
struct Ours {
    first: f64,
    repeated: f64,
    /// A call with the robot a cell over from the last call's start, on
    /// the same map: a new question, so it searches (a repeated call gets
    /// the last search's kept answer).
    moved: f64,
    after: f64,
    /// The call after the update: snapshot and A\* (its report's timings).
    parts: (f64, f64),
    found: bool,
}

/// A fresh planner's first call on `map`, the first call on `updated` of
/// a planner that planned on `map` (three times), a repeated call on
/// `map`, and calls on `map` with the robot a cell over from one call to
/// the next.
fn time_ours(
    params: &Params,
    map: &DenseGrid,
    updated: &DenseGrid,
    req: PlanRequest,
    calls: usize,
) -> anyhow::Result<Ours> {
    let fresh = || ThresholdPlanner::new(params.clone()).map_err(anyhow::Error::msg);
    let mut first = Vec::new();
    let mut after = Vec::new();
    let mut parts = Vec::new();
    let mut found = true;
    for _ in 0..calls {
        let mut p = fresh()?;
        let t = Instant::now();
        found &= p.plan(map, &req).is_ok();
        first.push(elapsed_ms(t));
        // In move_base the planner has made many calls when a map update
        // arrives; a planner's second call still allocates (it keeps two
        // class grids, the newest shared with the last report), so the
        // call after the update is its fourth, as in the steady state.
        for _ in 0..WARM_CALLS {
            found &= p.plan(map, &req).is_ok();
        }
        let t = Instant::now();
        found &= p
            .plan(
                updated,
                &PlanRequest {
                    map_stamp: 1,
                    ..req
                },
            )
            .is_ok();
        after.push(elapsed_ms(t));
        if let Some(r) = p.last_report() {
            parts.push((r.timings.snapshot_ms, r.timings.astar_ms));
        }
    }
    let mut p = fresh()?;
    found &= p.plan(map, &req).is_ok();
    let repeated: Vec<f64> = (0..calls)
        .map(|_| {
            let t = Instant::now();
            let _ = p.plan(map, &req);
            elapsed_ms(t)
        })
        .collect();
    let over = PlanRequest {
        start: Pose2::new(req.start.x + RESOLUTION, req.start.y, req.start.yaw),
        ..req
    };
    let moved: Vec<f64> = (0..calls)
        .map(|k| {
            let r = if k % 2 == 0 { &over } else { &req };
            let t = Instant::now();
            found &= p.plan(map, r).is_ok();
            elapsed_ms(t)
        })
        .collect();
    Ok(Ours {
        first: median(first),
        repeated: median(repeated),
        moved: median(moved),
        after: median(after),
        parts: (
            median(parts.iter().map(|p| p.0).collect()),
            median(parts.iter().map(|p| p.1).collect()),
        ),
        found,
    })
}

/// navfn's lines ("navfn NAME astar|dijkstra MS found|none") by name and
/// method.
fn navfn_lines(text: &str) -> anyhow::Result<BTreeMap<(String, String), f64>> {
    let mut out = BTreeMap::new();
    for line in text.lines() {
        let w: Vec<&str> = line.split_whitespace().collect();
        if let ["navfn", name, how, ms, _] = w.as_slice() {
            out.insert((name.to_string(), how.to_string()), ms.parse()?);
        }
    }
    Ok(out)
}

/// `nbv bench-families`: the baseline planner's whole call on every family
/// — a fresh planner's first call, a repeated call on the same map, a
/// call with the robot a cell over (which searches), and the first call
/// on the updated map of a planner that planned on the
/// map before (three calls: in the steady state of move_base) — beside navfn's times, with the ratios; then
/// [`change_costs`].
pub fn bench(a: &BenchFamiliesArgs) -> anyhow::Result<()> {
    let tsv = std::fs::read_to_string(a.maps.join("families.tsv")).with_context(|| {
        format!(
            "reading {}/families.tsv (run `nbv families` first)",
            a.maps.display()
        )
    })?;
    let fixed = match &a.navfn {
        Some(path) => navfn_lines(
            &std::fs::read_to_string(path)
                .with_context(|| format!("reading {}", path.display()))?,
        )?,
        None => BTreeMap::new(),
    };
    let params = crate::load_config(&a.params)?.params;
    let g = geometry();
    let calls = a.calls as usize;
    let rounds = a.rounds as usize;
    if a.params.is_some() {
        println!(
            "(parameters of {}: plan_clearance_m {}, time_budget_ms {})",
            a.params
                .as_ref()
                .map_or(String::new(), |p| p.display().to_string()),
            params.plan_clearance_m,
            params.time_budget_ms
        );
    }
    println!(
        "| family | ours: first call | repeated | the robot a cell over | first after an update (snapshot + A*) | navfn A* | navfn Dijkstra | navfn A* / ours after update | navfn A* / ours repeated |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for line in tsv.lines().skip(1) {
        let (name, start, goal) = tsv_line(line)?;
        let req = request(start, goal);
        let map = DenseGrid::from_cells(g, read_pgm(&a.maps.join(format!("{name}.pgm")))?)
            .map_err(anyhow::Error::msg)?;
        let updated =
            DenseGrid::from_cells(g, read_pgm(&a.maps.join(format!("{name}_updated.pgm")))?)
                .map_err(anyhow::Error::msg)?;
        let mut ours = Vec::new();
        let mut navfn = Vec::new();
        for _ in 0..rounds {
            let lines = match &a.navfn_bin {
                Some(bin) => {
                    let out = std::process::Command::new(bin)
                        .arg(&a.maps)
                        .arg(calls.to_string())
                        .arg(name)
                        .output()
                        .with_context(|| format!("running {}", bin.display()))?;
                    if !out.status.success() {
                        bail!(
                            "{} failed on {name}: {}",
                            bin.display(),
                            String::from_utf8_lossy(&out.stderr).trim()
                        );
                    }
                    navfn_lines(&String::from_utf8_lossy(&out.stdout))?
                }
                None => fixed.clone(),
            };
            let get = |how: &str| lines.get(&(name.to_string(), how.to_string())).copied();
            navfn.push((get("astar"), get("dijkstra")));
            ours.push(time_ours(&params, &map, &updated, req, calls)?);
        }
        let mid = |f: &dyn Fn(&Ours) -> f64| median(ours.iter().map(f).collect());
        let found = ours.iter().all(|o| o.found);
        let astar: Option<Vec<f64>> = navfn.iter().map(|n| n.0).collect();
        let dijkstra: Option<Vec<f64>> = navfn.iter().map(|n| n.1).collect();
        let ms = |v: &Option<Vec<f64>>| {
            v.as_ref().map_or("—".to_string(), |v| {
                format!("{:.1} ms", median(v.clone()))
            })
        };
        // Each round's ratio from times taken seconds apart; the median,
        // and the range when there are several rounds.
        let ratio = |ours_ms: &dyn Fn(&Ours) -> f64| {
            let Some(astar) = &astar else {
                return "—".to_string();
            };
            let r: Vec<f64> = astar
                .iter()
                .zip(&ours)
                .map(|(n, o)| n / ours_ms(o))
                .collect();
            let (lo, hi) = r
                .iter()
                .fold((f64::MAX, f64::MIN), |(l, h), &x| (l.min(x), h.max(x)));
            if r.len() > 1 {
                format!("{:.1}× ({lo:.1}–{hi:.1})", median(r))
            } else {
                format!("{:.1}×", r[0])
            }
        };
        println!(
            "| {name}{} | {:.1} ms | {:.1} ms | {:.1} ms | {:.1} ms ({:.1} + {:.1}) | {} | {} | {} | {} |",
            if found { "" } else { " (no path!)" },
            mid(&|o| o.first),
            mid(&|o| o.repeated),
            mid(&|o| o.moved),
            mid(&|o| o.after),
            mid(&|o| o.parts.0),
            mid(&|o| o.parts.1),
            ms(&astar),
            ms(&dijkstra),
            ratio(&|o| o.after),
            ratio(&|o| o.repeated),
        );
    }
    println!(
        "(medians of {calls} calls each{}; after an update: the call of a planner that made {} on the map before; navfn: setCostmap, propagation and path, on the map inflated as costmap_2d would{})",
        if rounds > 1 {
            format!(", then of {rounds} rounds; ratios: the rounds' median (range)")
        } else {
            String::new()
        },
        WARM_CALLS + 1,
        if a.navfn_bin.is_some() {
            ", timed on each family just before the planner"
        } else {
            ""
        }
    );
    change_costs(&a.maps, &tsv, calls)
}

/// What carrying over an update saves. The map arrives whole
/// (octomap_server sends whole maps), so carried classes would need the
/// changed rows found by reading the new map and comparing it with the
/// last one: timed beside classifying the whole new map on warm buffers.
/// And the snapshot of the updated map (the baseline's, the Jackal at the
/// start) with the last map's configuration space carried, beside the same
/// with it forgotten (every row recomputed), on the same warm buffers.
fn change_costs(maps: &Path, tsv: &str, calls: usize) -> anyhow::Result<()> {
    let g = geometry();
    let params = Params::default();
    let thresholds = Thresholds::Single {
        threshold: params.baseline_threshold,
    };
    println!();
    println!("| family | classify the updated map (warm buffers) | find the changed rows (read + compare with the last map) | rows changed | snapshot after the update: configuration space carried | recomputed |");
    println!("|---|---|---|---|---|---|");
    for line in tsv.lines().skip(1) {
        let (name, start, _) = tsv_line(line)?;
        let robot = Some(g.center(start.0, start.1));
        let last = read_pgm(&maps.join(format!("{name}.pgm")))?;
        let updated =
            DenseGrid::from_cells(g, read_pgm(&maps.join(format!("{name}_updated.pgm")))?)
                .map_err(anyhow::Error::msg)?;
        let mut classify = Vec::new();
        let mut find = Vec::new();
        let mut changed = 0;
        let (mut classes, mut probs) = (Vec::new(), Vec::new());
        let mut row = vec![0.0f32; g.width];
        for _ in 0..calls {
            let t = Instant::now();
            let grid = ClassGrid::classify_into(&updated, thresholds, classes, probs)
                .map_err(anyhow::Error::msg)?;
            classify.push(elapsed_ms(t));
            let (c, p) = grid.into_buffers();
            classes = std::sync::Arc::try_unwrap(c).unwrap_or_default();
            probs = p;
            let t = Instant::now();
            changed = 0;
            for iy in 0..g.height {
                updated.read_row(iy, &mut row);
                let before = &last[iy * g.width..(iy + 1) * g.width];
                // Bit for bit, so that unknown (NaN) equals unknown.
                if row
                    .iter()
                    .zip(before)
                    .any(|(a, b)| a.to_bits() != b.to_bits())
                {
                    changed += 1;
                }
            }
            find.push(elapsed_ms(t));
        }
        let before = DenseGrid::from_cells(g, last).map_err(anyhow::Error::msg)?;
        let snapshot = |m: &DenseGrid, buffers: &mut Buffers| -> anyhow::Result<f64> {
            let t = Instant::now();
            let s = Snapshot::with_buffers(
                m,
                thresholds,
                params.footprint_radius_m,
                params.c_n,
                robot,
                &Deadline::none(),
                buffers,
            )
            .map_err(|e| anyhow::anyhow!("{e:?}"))?;
            let ms = elapsed_ms(t);
            buffers.recycle(s);
            Ok(ms)
        };
        let mut buffers = Buffers::default();
        let (mut carried, mut recomputed) = (Vec::new(), Vec::new());
        for _ in 0..calls {
            snapshot(&before, &mut buffers)?;
            carried.push(snapshot(&updated, &mut buffers)?);
            snapshot(&before, &mut buffers)?;
            buffers.forget_space();
            recomputed.push(snapshot(&updated, &mut buffers)?);
        }
        println!(
            "| {name} | {:.2} ms | {:.2} ms | {changed} of {} | {:.2} ms | {:.2} ms |",
            median(classify),
            median(find),
            g.height,
            median(carried),
            median(recomputed),
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_same_seed_draws_the_same_maps_and_the_files_read_back() {
        let a = all(7);
        let b = all(7);
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(x.name, y.name);
            assert!(x
                .cells
                .iter()
                .zip(&y.cells)
                .all(|(p, q)| p.to_bits() == q.to_bits()));
        }
        let dir = std::env::temp_dir().join(format!("nbv-families-{}", std::process::id()));
        write(&dir, &a[5..]).unwrap();
        let back = read_pgm(&dir.join("unknown.pgm")).unwrap();
        assert!(back
            .iter()
            .zip(&a[5].cells)
            .all(|(p, q)| p.to_bits() == q.to_bits()));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn every_family_has_a_way_for_the_jackal_before_and_after_its_update() {
        for f in all(1) {
            let req = request(f.start, f.goal);
            for cells in [&f.cells, &f.updated] {
                let map = DenseGrid::from_cells(geometry(), cells.clone()).unwrap();
                let mut p = ThresholdPlanner::new(Params::default()).unwrap();
                let plan = p.plan(&map, &req);
                assert!(plan.is_ok(), "{}: {:?}", f.name, plan.err());
            }
        }
    }

    #[test]
    fn an_update_changes_at_most_one_percent_of_the_cells() {
        for f in all(1) {
            let changed = f
                .cells
                .iter()
                .zip(&f.updated)
                .filter(|(p, q)| p.to_bits() != q.to_bits())
                .count();
            assert!(changed > 0, "{}: nothing changed", f.name);
            assert!(changed <= SIDE * SIDE / 100, "{}: {changed} cells", f.name);
        }
    }
}
