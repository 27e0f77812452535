//! Criterion benchmarks of the planner core.
//!
//! * `astar/open80`: A* hypothesis 1 on the 80 × 80 Open-world first view,
//!   footprint checks included (classification, footprint counts, A*).
//! * `stage1/open80`: a full Stage 1 there (two hypotheses, RRT of 200
//!   candidates, objective, relinking), through the planner's public call.
//!   Calls differ (each reset draws a new random stream) and a few relink
//!   for long, so the median and the 90th percentile of 400 calls are
//!   printed beside criterion's mean. `stage1_opt/open80`: the same with
//!   `variant = "opt"` (nbv-opt), which also says how often it looks.
//! * `astar1000/*`: 1000 × 1000 cells at 0.05 m, random 5 × 5 blocks on 10 %
//!   of the cells, corner to corner, one-cell footprint: our A* against the
//!   `pathfinding` crate's `astar` on the same graph and heuristic (and our
//!   plain A*, to show what jump-point search buys).
//! * `stage1_candidates/N` and `stage1_map/W`: Stage 1 against |P| and
//!   against the map's side (cells); medians printed for `stage1_map`.
//! * `baseline1000/*`: the whole baseline planning call (classification,
//!   the configuration space of the Jackal's 0.34 m footprint, A\*) on a
//!   1000 × 1000 map at 0.05 m with random 5 × 5 blocks on 2 % of the
//!   cells, corner to corner: `first_call` with a new planner each time
//!   (every buffer allocated inside), `repeated` with one planner. (The
//!   10 % map of `astar1000` has no path for a robot of that size: its
//!   start is walled in.) A repeated call gets the last search's kept
//!   answer; `point_robot` is the whole call with a 0 m footprint on the
//!   10 % map, the start a cell over on every other call so that each
//!   call searches, beside `astar1000/ours`.
//! * `budget1000/*`: whole planning calls with `time_budget_ms` = 100 on a
//!   1000 × 1000 map at 0.05 m (blocks on 1 % of the cells, the far half unknown) with
//!   the largest valid sizes — 10^5 candidates and relinking nodes, 1000
//!   tries per node, D_HYP and R_RRT at their ceilings, the largest
//!   footprint the map takes — and prints each call's time against the
//!   budget (the aim: within 10 % of it); `_20ms` with a budget that bites.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use nbv_core::astar::{AStar, GoalRegion, Method, Passable};
use nbv_core::map::GridGeometry;
use nbv_core::scenes::{first_view, OPEN_GOAL, OPEN_WORLD};
use nbv_core::snapshot::Snapshot;
use nbv_core::{
    scenes, DenseGrid, GlobalPlanner, Goal, NbvPlanner, Params, PlanRequest, Pose2, Thresholds,
    Variant,
};
use std::hint::black_box;
use std::time::Duration;

/// Minimum, median, 90th percentile and maximum (ms) of `n` timed calls.
fn call_stats(n: usize, mut call: impl FnMut()) -> [f64; 4] {
    let mut t: Vec<f64> = (0..n)
        .map(|_| {
            let t0 = std::time::Instant::now();
            call();
            t0.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    t.sort_by(f64::total_cmp);
    [t[0], t[n / 2], t[n * 9 / 10], t[n - 1]]
}

fn print_stats(name: &str, [min, median, p90, max]: [f64; 4]) {
    println!("{name}: {min:.2} / {median:.2} / {p90:.2} / {max:.2} ms (min / median / p90 / max)");
}

fn nbv_thresholds(p: &Params) -> Thresholds {
    Thresholds::Uncertainty {
        p_l: p.p_l,
        p_h: p.p_h,
    }
}

fn open_request(start: Pose2) -> PlanRequest {
    PlanRequest {
        start,
        goal: Goal {
            x: OPEN_GOAL.0,
            y: OPEN_GOAL.1,
            yaw: None,
        },
        map_stamp: 0,
        tolerance_m: 0.0,
    }
}

fn bench_open80(c: &mut Criterion) {
    let (map, start, (gx, gy)) = scenes::open_world_right_start();
    let params = Params::default();
    let goal = GoalRegion {
        x: gx,
        y: gy,
        radius_m: params.goal_tolerance_m,
    };
    let mut astar = AStar::new();
    c.bench_function("astar/open80", |b| {
        b.iter(|| {
            let snap = Snapshot::new(
                &map,
                nbv_thresholds(&params),
                params.footprint_radius_m,
                params.c_n,
                Some((start.x, start.y)),
                &nbv_core::budget::Deadline::none(),
            )
            .unwrap();
            let g = snap.geometry();
            let (ix, iy) = g.cell_of(start.x, start.y).unwrap();
            black_box(
                astar
                    .search(g, &snap.passable, g.index(ix, iy), &goal)
                    .unwrap()
                    .length_m,
            )
        })
    });
    let req = open_request(start);
    for (name, variant) in [
        ("stage1/open80", Variant::Paper),
        ("stage1_opt/open80", Variant::Opt),
    ] {
        let mut planner = NbvPlanner::new(Params {
            variant,
            ..params.clone()
        })
        .unwrap();
        // Each reset starts a new goal epoch, hence a new random stream: count
        // how many of them end with an NBV pose (the rest fail to relink, or
        // for nbv-opt find no look that pays).
        let nbv = (0..100)
            .filter(|_| {
                planner.reset();
                planner.plan(&map, &req).unwrap().stage == nbv_core::Stage::NavigateToNbv
            })
            .count();
        println!("{name}: {nbv} of 100 Stage-1 runs end with an NBV pose");
        print_stats(
            name,
            call_stats(400, || {
                planner.reset();
                black_box(planner.plan(&map, &req).unwrap().plan.len());
            }),
        );
        c.bench_function(name, |b| {
            b.iter(|| {
                planner.reset();
                black_box(planner.plan(&map, &req).unwrap().plan.len())
            })
        });
    }
}

/// The 1000 × 1000 grid: random 5 × 5 blocks until `1/per` of the cells
/// are blocked, corners kept free.
fn random_blocks(side: usize, seed: u64, per: usize) -> Vec<bool> {
    let mut free = vec![true; side * side];
    let mut state = seed | 1;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let target = side * side / per;
    let mut blocked = 0;
    while blocked < target {
        let x0 = (next() % (side as u64 - 5)) as usize;
        let y0 = (next() % (side as u64 - 5)) as usize;
        for y in y0..y0 + 5 {
            for x in x0..x0 + 5 {
                if free[y * side + x] {
                    free[y * side + x] = false;
                    blocked += 1;
                }
            }
        }
    }
    for (x, y) in [(0, 0), (side - 1, side - 1)] {
        free[y * side + x] = true;
    }
    free
}

/// A `side` × `side` grid of 0.05 m cells at the origin.
fn grid_0_05(side: usize) -> GridGeometry {
    GridGeometry {
        origin_x: 0.0,
        origin_y: 0.0,
        resolution: 0.05,
        width: side,
        height: side,
    }
}

fn bench_astar1000(c: &mut Criterion) {
    const SIDE: usize = 1000;
    let free = random_blocks(SIDE, 42, 10);
    let g = grid_0_05(SIDE);
    let passable = Passable::from_fn(&g, |i| free[i]);
    let (gx, gy) = g.center(SIDE - 1, SIDE - 1);
    let goal = GoalRegion {
        x: gx,
        y: gy,
        radius_m: 0.0,
    };
    let mut astar = AStar::new();
    let ours = astar
        .search(&g, &passable, 0, &goal)
        .expect("corner to corner is connected");

    // The same graph for `pathfinding`: 8-connected, no corner cutting,
    // integer costs 1000 / 1414 and the octile heuristic in those units.
    let ok = |x: i64, y: i64| {
        x >= 0
            && y >= 0
            && (x as usize) < SIDE
            && (y as usize) < SIDE
            && free[y as usize * SIDE + x as usize]
    };
    let successors = |&(x, y): &(i64, i64)| {
        let mut v = Vec::with_capacity(8);
        for (dx, dy, cost) in [
            (1, 0, 1000u32),
            (-1, 0, 1000),
            (0, 1, 1000),
            (0, -1, 1000),
            (1, 1, 1414),
            (-1, 1, 1414),
            (1, -1, 1414),
            (-1, -1, 1414),
        ] {
            let (nx, ny) = (x + dx, y + dy);
            if ok(nx, ny) && (dx == 0 || dy == 0 || (ok(x + dx, y) && ok(x, y + dy))) {
                v.push(((nx, ny), cost));
            }
        }
        v
    };
    let target = (SIDE as i64 - 1, SIDE as i64 - 1);
    let heuristic = |&(x, y): &(i64, i64)| {
        let dx = (target.0 - x).unsigned_abs() as u32;
        let dy = (target.1 - y).unsigned_abs() as u32;
        1000 * dx.max(dy) + 414 * dx.min(dy)
    };
    let theirs =
        pathfinding::prelude::astar(&(0i64, 0i64), successors, heuristic, |p| *p == target)
            .unwrap();
    let their_len = f64::from(theirs.1) / 1000.0 * g.resolution;
    println!(
        "astar1000: ours {:.3} m ({} expansions), pathfinding {:.3} m — both optimal on this graph",
        ours.length_m,
        astar.expansions(),
        their_len
    );
    assert!((ours.length_m - their_len).abs() < 0.01 * their_len);

    let mut group = c.benchmark_group("astar1000");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(8));
    group.bench_function("ours", |b| {
        b.iter(|| black_box(astar.search(&g, &passable, 0, &goal).unwrap().length_m))
    });
    let mut plain = AStar::with_method(Method::Plain);
    group.bench_function("ours_plain_astar", |b| {
        b.iter(|| black_box(plain.search(&g, &passable, 0, &goal).unwrap().length_m))
    });
    group.bench_function("pathfinding", |b| {
        b.iter(|| {
            black_box(
                pathfinding::prelude::astar(&(0i64, 0i64), successors, heuristic, |p| *p == target)
                    .unwrap()
                    .1,
            )
        })
    });
    group.finish();
}

/// The Open world's first view on a square window of `side` cells.
fn open_window(side: usize) -> (DenseGrid, Pose2) {
    let half = side as f64 * 0.25 / 2.0;
    let g = GridGeometry {
        origin_x: -half,
        origin_y: -half,
        resolution: 0.25,
        width: side,
        height: side,
    };
    let start = Pose2::new(3.0, -6.0, std::f64::consts::FRAC_PI_2);
    (first_view(OPEN_WORLD, g, start, 107.0, 7.0, 3.5), start)
}

fn bench_scaling(c: &mut Criterion) {
    let (map, start) = open_window(80);
    let req = open_request(start);
    let mut group = c.benchmark_group("stage1_candidates");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(3));
    for n in [50u32, 200, 500, 1000, 2000] {
        let mut planner = NbvPlanner::new(Params {
            num_candidates: n,
            ..Params::default()
        })
        .unwrap();
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| {
                planner.reset();
                black_box(planner.plan(&map, &req).unwrap().plan.len())
            })
        });
    }
    group.finish();
    let mut group = c.benchmark_group("stage1_map");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(3));
    for side in [80usize, 160, 240, 400] {
        let (map, start) = open_window(side);
        let req = open_request(start);
        let mut planner = NbvPlanner::new(Params::default()).unwrap();
        print_stats(
            &format!("stage1_map/{side}"),
            call_stats(100, || {
                planner.reset();
                black_box(planner.plan(&map, &req).unwrap().plan.len());
            }),
        );
        group.bench_with_input(BenchmarkId::from_parameter(side), &side, |b, _| {
            b.iter(|| {
                planner.reset();
                black_box(planner.plan(&map, &req).unwrap().plan.len())
            })
        });
    }
    group.finish();
}

fn bench_budget(c: &mut Criterion) {
    const SIDE: usize = 1000;
    const BUDGET_MS: f64 = 100.0;
    // 1 % blocked: a robot of 0.34 m radius fits between the blocks.
    let free = random_blocks(SIDE, 7, 100);
    let g = grid_0_05(SIDE);
    // Observed free/occupied in the lower half, unknown above: Stage 1 has
    // two hypotheses to tell apart.
    let cells: Vec<f32> = (0..g.len())
        .map(|i| match (i / SIDE < SIDE / 2, free[i]) {
            (false, _) => f32::NAN,
            (true, true) => 0.05,
            (true, false) => 0.97,
        })
        .collect();
    let map = DenseGrid::from_cells(g, cells).unwrap();
    // The largest radius whose footprint the planner takes at 0.05 m.
    let radius = (1..200)
        .map(|k| f64::from(k) * 0.05)
        .take_while(|&r| {
            nbv_core::footprint::Footprint::new(r, 0.05).cells()
                <= nbv_core::footprint::MAX_FOOTPRINT_CELLS
        })
        .last()
        .unwrap();
    let worst = Params {
        num_candidates: 100_000,
        relink_max_nodes: 100_000,
        rrt_tries_per_node: 1000,
        n_rel: 100_000,
        d_hyp: 65_536,
        r_rrt_m: 1000.0,
        time_budget_ms: BUDGET_MS,
        ..Params::default()
    };
    let req = PlanRequest {
        start: Pose2::new(2.0, 2.0, 0.8),
        goal: Goal {
            x: 48.0,
            y: 48.0,
            yaw: None,
        },
        map_stamp: 0,
        tolerance_m: 0.0,
    };
    let mut group = c.benchmark_group("budget1000");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(10));
    for (name, params) in [
        ("worst_sizes_jackal", worst.clone()),
        (
            "worst_sizes_largest_footprint",
            Params {
                footprint_radius_m: radius,
                ..worst.clone()
            },
        ),
        // A budget that bites in every step it can.
        (
            "worst_sizes_jackal_20ms",
            Params {
                time_budget_ms: 20.0,
                ..worst.clone()
            },
        ),
    ] {
        let budget_ms = params.time_budget_ms;
        let mut planner = NbvPlanner::new(params).unwrap();
        let mut times = Vec::new();
        for _ in 0..10 {
            planner.reset();
            let t = std::time::Instant::now();
            let out = planner.plan(&map, &req);
            times.push(t.elapsed().as_secs_f64() * 1e3);
            black_box(out.map(|p| p.plan.len()).ok());
        }
        times.sort_by(f64::total_cmp);
        let reason = planner
            .last_report()
            .map_or(String::new(), |r| r.reason.clone());
        println!(
            "budget1000/{name}: {} ms budget, calls took {:.1} / {:.1} / {:.1} ms (min / median / max), \
             max {:.0} % of the budget; last: {reason}",
            budget_ms,
            times[0],
            times[times.len() / 2],
            times[times.len() - 1],
            100.0 * times[times.len() - 1] / budget_ms
        );
        group.bench_function(name, |b| {
            b.iter(|| {
                planner.reset();
                black_box(planner.plan(&map, &req).map(|p| p.plan.len()).ok())
            })
        });
    }
    println!("budget1000: largest footprint at 0.05 m: {radius:.2} m");
    group.finish();
}

fn bench_baseline1000(c: &mut Criterion) {
    const SIDE: usize = 1000;
    let free = random_blocks(SIDE, 42, 50);
    let g = grid_0_05(SIDE);
    // A fully observed map: free cells at 0.05, blocks at 0.97.
    let cells: Vec<f32> = free.iter().map(|&f| if f { 0.05 } else { 0.97 }).collect();
    let map = DenseGrid::from_cells(g, cells).unwrap();
    let (gx, gy) = g.center(SIDE - 1, SIDE - 1);
    let req = PlanRequest {
        start: Pose2::new(0.025, 0.025, 0.8),
        goal: Goal {
            x: gx,
            y: gy,
            yaw: None,
        },
        map_stamp: 0,
        tolerance_m: 0.0,
    };
    let mut planner = nbv_core::ThresholdPlanner::new(Params::default()).unwrap();
    let plan = planner
        .plan(&map, &req)
        .expect("the 0.34 m robot finds a way between the blocks");
    let part = |p: &nbv_core::ThresholdPlanner| {
        let t = p.last_report().unwrap().timings;
        (t.snapshot_ms, t.astar_ms)
    };
    let mut parts = Vec::new();
    let stats = call_stats(50, || {
        black_box(planner.plan(&map, &req).is_ok());
        parts.push(part(&planner));
    });
    parts.sort_by(|a, b| (a.0 + a.1).total_cmp(&(b.0 + b.1)));
    let (snap, astar) = parts[parts.len() / 2];
    println!(
        "baseline1000: a plan of {} poses; repeated calls: median snapshot {snap:.2} ms + \
         A* {astar:.2} ms",
        plan.plan.len()
    );
    print_stats("baseline1000/repeated", stats);
    // The same calls keeping the plugin's clearance: what the elastic band
    // adds to a call, beside the call without it, in one run.
    let mut roomy = nbv_core::ThresholdPlanner::new(Params {
        plan_clearance_m: 0.25,
        ..Params::default()
    })
    .unwrap();
    let kept = roomy.plan(&map, &req).expect("the same way, with room");
    let mut bands = Vec::new();
    let with = call_stats(50, || {
        black_box(roomy.plan(&map, &req).is_ok());
        bands.push(roomy.last_report().unwrap().timings.clearance_ms);
    });
    bands.sort_by(f64::total_cmp);
    println!(
        "baseline1000: plan_clearance_m 0.25: a plan of {} poses, median {:.2} ms of elastic band \
         per call",
        kept.plan.len(),
        bands[bands.len() / 2]
    );
    print_stats("baseline1000/repeated_with_clearance", with);
    print_stats(
        "baseline1000/first_call",
        call_stats(20, || {
            let mut fresh = nbv_core::ThresholdPlanner::new(Params::default()).unwrap();
            black_box(fresh.plan(&map, &req).is_ok());
        }),
    );
    let mut group = c.benchmark_group("baseline1000");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(8));
    group.bench_function("first_call", |b| {
        b.iter(|| {
            let mut fresh = nbv_core::ThresholdPlanner::new(Params::default()).unwrap();
            black_box(fresh.plan(&map, &req).is_ok())
        })
    });
    group.bench_function("repeated", |b| {
        b.iter(|| black_box(planner.plan(&map, &req).is_ok()))
    });
    let dense = random_blocks(SIDE, 42, 10);
    let cells: Vec<f32> = dense.iter().map(|&f| if f { 0.05 } else { 0.97 }).collect();
    let dense = DenseGrid::from_cells(g, cells).unwrap();
    let mut point = nbv_core::ThresholdPlanner::new(Params {
        footprint_radius_m: 0.0,
        ..Params::default()
    })
    .unwrap();
    point
        .plan(&dense, &req)
        .expect("corner to corner is connected");
    // The robot a cell over on every other call: each call asks a new
    // question and searches (a repeated one would get the kept answer).
    let moved = PlanRequest {
        start: Pose2::new(req.start.x + g.resolution, req.start.y, req.start.yaw),
        ..req
    };
    let mut turn = false;
    group.bench_function("point_robot", |b| {
        b.iter(|| {
            turn = !turn;
            black_box(point.plan(&dense, if turn { &moved } else { &req }).is_ok())
        })
    });
    group.finish();
}

criterion_group!(
    benches,
    bench_open80,
    bench_astar1000,
    bench_scaling,
    bench_baseline1000,
    bench_budget
);
criterion_main!(benches);
