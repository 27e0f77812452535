//! The simulator end to end: episodes in small worlds and the protocol's
//! independence from the number of threads.

use nbv_core::Pose2;
use nbv_sim::episode::{run, EpisodeConfig, EpisodeResult, PlannerKind};
use nbv_sim::experiment::ExperimentConfig;
use nbv_sim::{Aabb, World};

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
fn experiment_results_do_not_depend_on_the_number_of_threads() {
    let cfg = ExperimentConfig {
        world: World::open(),
        noises: vec!["high".into()],
        planners: vec![PlannerKind::Nbv, PlannerKind::B7],
        runs: 1,
        seed: 4,
        groups: vec!["right".into()],
        params: nbv_core::Params::default(),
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
