//! The simulator end to end: episodes in small worlds and the protocol's
//! independence from the number of threads.

use nbv_core::Pose2;
use nbv_octomap::grid::extract;
use nbv_octomap::{GridExtraction, RangeAwareMapper};
use nbv_sim::episode::{run, EpisodeConfig, EpisodeResult, PlannerKind};
use nbv_sim::experiment::ExperimentConfig;
use nbv_sim::{map_views, Aabb, CameraModel, Variation, World};

const UP: f64 = std::f64::consts::FRAC_PI_2;

/// The parts of a result that must repeat exactly (wall-clock times may not).
fn key(r: &EpisodeResult) -> (String, u64, u32, Vec<u8>, String) {
    (
        format!("{:?}", r.outcome),
        r.distance_m.to_bits(),
        r.planning_calls,
        r.stages_visited.clone(),
        r.reason.clone(),
    )
}

#[test]
fn a_free_world_gives_a_success_close_to_the_straight_line() {
    let world = World::empty([-8.0, -8.0, 8.0, 8.0], (0.0, 3.0));
    for planner in [PlannerKind::Nbv, PlannerKind::B35, PlannerKind::B7] {
        let cfg = EpisodeConfig::new(world.clone(), planner, "high", Pose2::new(0.0, -4.0, UP), 3)
            .unwrap();
        let (r, _) = run(&cfg).unwrap();
        assert_eq!(format!("{:?}", r.outcome), "S", "{planner:?}: {}", r.reason);
        // 7 m to the goal centre, minus the 0.5 m goal radius.
        assert!(
            r.distance_m > 6.3 && r.distance_m < 7.0,
            "{planner:?}: {}",
            r.distance_m
        );
        assert!(r.stages_visited.contains(&3));
    }
}

#[test]
fn an_episode_repeats_exactly_under_the_same_seed() {
    let world = World::open();
    let start = world
        .starts
        .iter()
        .find(|s| s.group == "right")
        .unwrap()
        .pose;
    let cfg = EpisodeConfig::new(world.clone(), PlannerKind::Nbv, "high", start, 11).unwrap();
    let (a, _) = run(&cfg).unwrap();
    let (b, _) = run(&cfg).unwrap();
    assert_eq!(key(&a), key(&b));
    assert_eq!(a.calls, b.calls);
    // Another seed draws other noise (and candidates).
    let (c, _) = run(&EpisodeConfig { seed: 12, ..cfg }).unwrap();
    assert_ne!(a.calls, c.calls);
}

#[test]
fn runs_from_one_start_differ_and_replicas_without_variation_do_not() {
    // B3.5 from the Open world's centre: with the paper's noise alone, runs
    // from one start were near-copies of each other.
    let world = World::open();
    let start = world
        .starts
        .iter()
        .find(|s| s.group == "center")
        .unwrap()
        .pose;
    let distances = |variation: Variation| -> Vec<u64> {
        (1..=3)
            .map(|seed| {
                let cfg = EpisodeConfig {
                    variation,
                    ..EpisodeConfig::new(world.clone(), PlannerKind::B35, "none", start, seed)
                        .unwrap()
                };
                let (r, _) = run(&cfg).unwrap();
                assert_eq!(format!("{:?}", r.outcome), "S", "{}", r.reason);
                r.distance_m.to_bits()
            })
            .collect()
    };
    let varied = distances(Variation::default());
    assert!(
        varied[0] != varied[1] && varied[1] != varied[2],
        "{varied:?}"
    );
    // Without noise and without variation, the seed changes nothing.
    let fixed = distances(Variation::off());
    assert!(fixed.iter().all(|&d| d == fixed[0]), "{fixed:?}");
}

/// Obstacle cells (p ≥ 0.3, the baseline's threshold) of a noise-free map
/// whose squares touch no box: hits placed in free space.
fn phantom_cells(world: &World, view: Pose2) -> usize {
    let mapper = RangeAwareMapper::default();
    let tree = map_views(world, &CameraModel::default(), &mapper, &[view, view], 2).unwrap();
    let grid = extract(&tree, world.bounds, &GridExtraction::default()).unwrap();
    let g = nbv_core::OccupancyMap::geometry(&grid);
    let half = 0.5 * g.resolution;
    let mut n = 0;
    for iy in 0..g.height {
        for ix in 0..g.width {
            if !nbv_core::OccupancyMap::occupancy(&grid, ix, iy).is_some_and(|p| p >= 0.3) {
                continue;
            }
            let (x, y) = g.center(ix, iy);
            let touches = world.boxes.iter().any(|b| {
                x + half > b.min[0]
                    && x - half < b.max[0]
                    && y + half > b.min[1]
                    && y - half < b.max[1]
            });
            n += usize::from(!touches);
        }
    }
    n
}

#[test]
fn noise_free_maps_put_no_obstacle_cell_in_free_space() {
    for name in ["open", "room"] {
        let world = World::load(name, 0.34).unwrap();
        // Box faces on cell boundaries (the worlds' own coordinates): each
        // hit on a +x or +y face rounds into the free cell beside it. The
        // episodes never place a world like that.
        let aligned: usize = world
            .starts
            .iter()
            .map(|s| phantom_cells(&world, s.pose))
            .sum();
        assert!(aligned > 0, "{name}: the aligned world shows no artefact");
        for (k, s) in world.starts.iter().enumerate() {
            for variation in [Variation::off(), Variation::default()] {
                let (dx, dy) = variation.grid_offset(k as u64 + 1, 0.25);
                let moved = world.translated(dx, dy);
                let view = Pose2::new(s.pose.x + dx, s.pose.y + dy, s.pose.yaw);
                assert_eq!(
                    phantom_cells(&moved, view),
                    0,
                    "{name} from ({}, {}) at offset ({dx:.3}, {dy:.3})",
                    s.pose.x,
                    s.pose.y
                );
            }
        }
    }
}

#[test]
fn experiment_results_do_not_depend_on_the_number_of_threads() {
    let cfg = ExperimentConfig {
        world: World::open(),
        noises: vec!["high".into()],
        planners: vec![PlannerKind::Nbv, PlannerKind::B7],
        runs: 1,
        seed: 4,
        groups: vec!["right".into()],
        params: nbv_core::Params::default(),
        variation: Variation::default(),
        reading: "literal".into(),
    };
    let with = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| cfg.run(|_| false, || {}))
            .unwrap()
            .into_iter()
            .map(|(_, r, _)| key(&r))
            .collect::<Vec<_>>()
    };
    let one = with(1);
    assert_eq!(one.len(), 12);
    assert_eq!(one, with(2));
}

#[test]
fn a_walled_off_goal_ends_unreachable() {
    // The goal sits in a closed 2 m box: once the robot has seen its sides,
    // no path exists even with unknown space free.
    let mut world = World::empty([-8.0, -8.0, 8.0, 8.0], (0.0, 2.0));
    for b in [
        Aabb {
            min: [-1.0, 0.75, 0.0],
            max: [1.0, 1.0, 1.0],
        },
        Aabb {
            min: [-1.0, 3.0, 0.0],
            max: [1.0, 3.25, 1.0],
        },
        Aabb {
            min: [-1.25, 0.75, 0.0],
            max: [-1.0, 3.25, 1.0],
        },
        Aabb {
            min: [1.0, 0.75, 0.0],
            max: [1.25, 3.25, 1.0],
        },
    ] {
        world.boxes.push(b);
    }
    for planner in [PlannerKind::Nbv, PlannerKind::B7] {
        let cfg = EpisodeConfig::new(world.clone(), planner, "none", Pose2::new(0.0, -2.0, UP), 2)
            .unwrap();
        let (r, _) = run(&cfg).unwrap();
        assert_eq!(
            format!("{:?}", r.outcome),
            "U",
            "{planner:?}: {} after {} s",
            r.reason,
            r.time_s
        );
    }
}

/// The downsampling as its definition reads: every point's voxel by
/// `floor`, each voxel's sums in cloud order, the centroids in key order.
fn downsample_by_definition(points: &[[f32; 3]], voxel: f64) -> Vec<[f32; 3]> {
    let mut voxels = std::collections::BTreeMap::<u64, ([f64; 3], u32)>::new();
    for p in points {
        let k = |v: f32| ((f64::from(v) / voxel).floor() as i64 + (1 << 20)) as u64 & 0x1f_ffff;
        let e = voxels
            .entry((k(p[0]) << 42) | (k(p[1]) << 21) | k(p[2]))
            .or_default();
        for (s, c) in e.0.iter_mut().zip(p) {
            *s += f64::from(*c);
        }
        e.1 += 1;
    }
    voxels
        .values()
        .map(|(s, n)| s.map(|v| (v / f64::from(*n)) as f32))
        .collect()
}

#[test]
fn the_downsampling_gives_each_voxel_the_centroid_of_its_points_bit_for_bit() {
    let camera = CameraModel::default();
    let renderer = camera.renderer();
    for name in ["open", "room"] {
        let world = World::load(name, 0.34).unwrap();
        for s in &world.starts {
            for stride in [1, 2] {
                let image = camera.render(&world, &s.pose);
                let (_, cloud) = renderer.cloud(&image.range_m, &s.pose, stride);
                let got = nbv_octomap::mapping::downsample(&cloud, 0.25);
                let want = downsample_by_definition(&cloud, 0.25);
                assert!(got.len() > 100, "{name}: {} voxels", got.len());
                assert_eq!(got.len(), want.len(), "{name}");
                for (g, w) in got.iter().zip(&want) {
                    assert_eq!(g.map(f32::to_bits), w.map(f32::to_bits), "{name}");
                }
            }
        }
    }
}

/// nbv-opt from the Room world's right start, on a run whose view from
/// 2.4 m off closes the near doorway (at this run's offset the free cell
/// beside the left wall's face lies 3 cm from it, and noise puts hits in
/// it): it keeps to the doorway until it sees it from near and drives in.
/// Taking A\*'s way round at once, as the paper's Stage 3 does, this run
/// went round the structure (23.0 m).
#[test]
fn nbv_opt_keeps_to_a_doorway_that_a_far_view_closes() {
    let world = World::load("room", 0.0).unwrap();
    let cfg = EpisodeConfig::new(
        world,
        PlannerKind::NbvOpt,
        "low",
        Pose2::new(3.0, -6.0, UP),
        18434816679151660392,
    )
    .unwrap();
    let (r, _) = run(&cfg).unwrap();
    let reasons: Vec<&str> = r.calls.iter().map(|c| c.reason.as_str()).collect();
    assert_eq!(format!("{:?}", r.outcome), "S", "{reasons:#?}");
    assert!(r.distance_m < 9.0, "{:.2} m: {reasons:#?}", r.distance_m);
    assert!(
        reasons.iter().any(|c| c.contains("keeping to the way")),
        "{reasons:#?}"
    );
}
