//! Benchmarks of the OctoMap bridge on Open-world maps made by
//! the simulator's camera.
//!
//! * `extract/20m`: the 2-D planning grid of a 20 m × 20 m window at 0.25 m
//!   from a map of several views.
//! * `insert/frame`: one camera frame (672 × 376, every 2nd pixel,
//!   voxel-downsampled at 0.25 m) into a map, with the far clamp.
//! * `insert/downsample`: the downsampling alone, for the breakdown.
//! * `render/frame`: rendering that frame's range image (the renderer,
//!   with its pixel rays, built beforehand as an episode does).
//! * `scan/rust` vs `scan/octomap`, `canny/ours` vs `canny/imageproc`: each shortcut of docs/DESIGN.md §27
//!   beside the computation it replaces, on one frame (the same result;
//!   compare the ratios). `noise/frame`: the paper's noise model on a
//!   full-width frame with far obstacles (Canny and the windows) at the
//!   pixels an episode's cloud reads (stride 2); `noise/frame-all` at
//!   every pixel.
//! * `extract1000/*`: the planning grid of a 1000 × 1000 window at 0.05 m
//!   (50 m × 50 m, band 0.2–0.8 m) from a synthetic fine map: 16 voxel
//!   layers, 5 × 5-cell obstacles on 2 % of the columns, free space pruned
//!   as a mapped scene is — uniform blocks of 4 × 4 × 4 voxels, every other
//!   four rows split into blocks 2 voxels wide (1.25 M leaves, a 7.1 MB
//!   `.ot`). `walk` is [`extract`] on OctoMap's tree, `stream` the same
//!   grid from the map kept as its node stream ([`FullMap::extract`]),
//!   `tiles` from that map prepared for the band ([`FullMap::prepare`],
//!   timed as `prepare`), `leaves` the leaf-list reference
//!   [`extract_by_leaves`]; `read-tree` and `read-stream` read the `.ot`
//!   bytes into each form. The plugin reads and prepares every map it
//!   receives, then extracts at each plan call.

use criterion::{criterion_group, criterion_main, Criterion};
use nbv_core::{OccupancyMap, Pose2};
use nbv_octomap::grid::{extract, extract_by_leaves};
use nbv_octomap::mapping::downsample;
use nbv_octomap::{FullMap, GridExtraction, RangeAwareMapper};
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
    let renderer = camera.renderer();
    c.bench_function("render/frame", |b| {
        b.iter(|| black_box(renderer.render(&world, &pose).range_m.len()))
    });

    // The exact shortcuts beside the computations they replace, on the
    // same frame (docs/DESIGN.md §27): compare the pairs' ratios.
    let ds = downsample(&cloud, 0.25);
    let mut t = tree_clone(&world, &camera, &mapper);
    c.bench_function("scan/rust", |b| {
        b.iter(|| black_box(t.compute_update(origin, &ds, 7.0).unwrap().free.len()))
    });
    c.bench_function("scan/octomap", |b| {
        b.iter(|| {
            black_box(
                t.compute_update_octomap(origin, &ds, 7.0)
                    .unwrap()
                    .free
                    .len(),
            )
        })
    });
    let noise = nbv_sim::noise::NoiseModel::high();
    let far = camera.render(&world, &Pose2::new(-6.0, -6.0, 0.8));
    let scale = 255.0 / camera.background_m;
    let gray: Vec<u8> = far
        .range_m
        .iter()
        .map(|r| (f64::from(*r) * scale).round().clamp(0.0, 255.0) as u8)
        .collect();
    let (w, h) = (far.width, far.height);
    c.bench_function("canny/ours", |b| {
        b.iter(|| black_box(nbv_sim::canny::canny(&gray, w, h, 20.0, 40.0).len()))
    });
    let image = image::GrayImage::from_raw(w as u32, h as u32, gray.clone()).unwrap();
    c.bench_function("canny/imageproc", |b| {
        b.iter(|| black_box(imageproc::edges::canny(&image, 20.0, 40.0).len()))
    });
    let cosines = camera.renderer().cosines();
    let mut rng = nbv_core::rrt::rng_for(1, 2);
    for (name, stride) in [("noise/frame", 2), ("noise/frame-all", 1)] {
        c.bench_function(name, |b| {
            b.iter(|| {
                black_box(
                    noise
                        .apply(&far, camera.background_m, &cosines, stride, &mut rng)
                        .len(),
                )
            })
        });
    }
}

fn bench_fine(c: &mut Criterion) {
    let mut tree =
        nbv_sim::fine_map::fine_map(1000, 42, nbv_sim::fine_map::FreeSpace::Mixed).unwrap();
    let bytes = tree.ot_bytes().unwrap();
    let t = std::time::Instant::now();
    let tree = nbv_octomap::OcTree::from_ot_bytes(&bytes, None).unwrap();
    println!(
        "extract1000: {} leaves, {:.1} MB as .ot, read in {:.0} ms",
        tree.leaf_count(),
        bytes.len() as f64 / 1e6,
        t.elapsed().as_secs_f64() * 1e3
    );
    let window = [0.0, 0.0, 50.0, 50.0];
    let cfg = GridExtraction::default();
    let grid = extract(&tree, window, &cfg).unwrap();
    assert_eq!(grid.geometry().width, 1000);
    let mut group = c.benchmark_group("extract1000");
    group.sample_size(20);
    group.bench_function("walk", |b| {
        b.iter(|| black_box(extract(&tree, window, &cfg).unwrap()))
    });
    let map = FullMap::from_ot_bytes(&bytes, None).unwrap();
    assert_eq!(
        map.extract(window, &cfg).unwrap().cells().len(),
        grid.cells().len()
    );
    group.bench_function("stream", |b| {
        b.iter(|| black_box(map.extract(window, &cfg).unwrap()))
    });
    let mut prepared = map.clone();
    assert!(prepared.prepare(&cfg).unwrap());
    group.bench_function("tiles", |b| {
        b.iter(|| black_box(prepared.extract(window, &cfg).unwrap()))
    });
    group.bench_function("prepare", |b| {
        b.iter(|| black_box(prepared.prepare(&cfg).unwrap()))
    });
    group.bench_function("leaves", |b| {
        b.iter(|| black_box(extract_by_leaves(&tree, window, &cfg).unwrap()))
    });
    group.sample_size(10);
    group.bench_function("read-tree", |b| {
        b.iter(|| {
            black_box(
                nbv_octomap::OcTree::from_ot_bytes(&bytes, None)
                    .unwrap()
                    .size(),
            )
        })
    });
    group.bench_function("read-stream", |b| {
        b.iter(|| black_box(FullMap::from_ot_bytes(&bytes, None).unwrap().node_count()))
    });
    group.finish();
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

criterion_group!(benches, bench, bench_fine);
criterion_main!(benches);
