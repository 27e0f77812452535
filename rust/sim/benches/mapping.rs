//! Benchmarks of the OctoMap bridge on Open-world maps made by
//! the simulator's camera.
//!
//! * `extract/20m`: the 2-D planning grid of a 20 m × 20 m window at 0.25 m
//!   from a map of several views.
//! * `insert/frame`: one camera frame (672 × 376, every 2nd pixel,
//!   voxel-downsampled at 0.25 m) into a map, with the far clamp.
//! * `insert/downsample`: the downsampling alone, for the breakdown.

use criterion::{criterion_group, criterion_main, Criterion};
use nbv_core::{OccupancyMap, Pose2};
use nbv_octomap::grid::extract;
use nbv_octomap::mapping::downsample;
use nbv_octomap::{GridExtraction, RangeAwareMapper};
use nbv_sim::{map_views, CameraModel, World};
use std::hint::black_box;

fn views() -> Vec<Pose2> {
    let d = std::f64::consts::FRAC_PI_2;
    vec![
        Pose2::new(3.0, -6.0, d),
        Pose2::new(3.0, -3.0, d),
        Pose2::new(-2.0, -6.0, d),
        Pose2::new(-2.0, -2.0, 0.5 * d),
        Pose2::new(0.0, 2.0, -d),
        Pose2::new(4.0, 0.0, 2.0 * d),
    ]
}

fn bench(c: &mut Criterion) {
    let world = World::open();
    let camera = CameraModel::default();
    let mapper = RangeAwareMapper::default();
    let tree = map_views(&world, &camera, &mapper, &views(), 2).unwrap();
    let cfg = GridExtraction::default();
    let grid = extract(&tree, [-10.0, -10.0, 10.0, 10.0], &cfg).unwrap();
    println!(
        "map: {} leaves; grid {} × {}",
        tree.leaf_count(),
        grid.geometry().width,
        grid.geometry().height
    );
    c.bench_function("extract/20m", |b| {
        b.iter(|| black_box(extract(&tree, [-10.0, -10.0, 10.0, 10.0], &cfg).unwrap()))
    });

    let pose = Pose2::new(-2.0, -4.0, 1.2);
    let image = camera.render(&world, &pose);
    let (origin, cloud) = camera.renderer().cloud(&image.range_m, &pose, 2);
    println!(
        "frame: {} points, {} after downsampling",
        cloud.len(),
        downsample(&cloud, 0.25).len()
    );
    c.bench_function("insert/downsample", |b| {
        b.iter(|| black_box(downsample(&cloud, 0.25).len()))
    });
    c.bench_function("insert/frame", |b| {
        b.iter_batched(
            || tree_clone(&world, &camera, &mapper),
            |mut t| black_box(mapper.insert(&mut t, origin, &cloud).unwrap()),
            criterion::BatchSize::LargeInput,
        )
    });
    c.bench_function("render/frame", |b| {
        b.iter(|| black_box(camera.render(&world, &pose).range_m.len()))
    });
}

/// A fresh copy of a two-view map (trees are not Clone: rebuilt from bytes).
fn tree_clone(
    world: &World,
    camera: &CameraModel,
    mapper: &RangeAwareMapper,
) -> nbv_octomap::OcTree {
    thread_local! {
        static BYTES: std::cell::RefCell<Option<Vec<u8>>> = const { std::cell::RefCell::new(None) };
    }
    BYTES.with(|b| {
        let mut b = b.borrow_mut();
        let bytes = b.get_or_insert_with(|| {
            map_views(world, camera, mapper, &views()[..2], 2)
                .unwrap()
                .ot_bytes()
                .unwrap()
        });
        nbv_octomap::OcTree::from_ot_bytes(bytes, None).unwrap()
    })
}

criterion_group!(benches, bench);
criterion_main!(benches);
