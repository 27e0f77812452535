//! The OctoMap bridge against the real library.

use nbv_core::OccupancyMap;
use nbv_octomap::grid::extract;
use nbv_octomap::io::validate_full_data;
use nbv_octomap::{GridExtraction, OcTree, OctomapError, RangeAwareMapper};

const EYE: [f64; 3] = [0.0, 0.0, 0.5];

/// Points on the plane x = `x`, |y| ≤ half_width, z in [0.3, 0.7].
fn wall(x: f32, half_width: f32) -> Vec<[f32; 3]> {
    let mut v = Vec::new();
    let mut y = -half_width;
    while y <= half_width {
        let mut z = 0.3f32;
        while z <= 0.7 {
            v.push([x, y, z]);
            z += 0.05;
        }
        y += 0.05;
    }
    v
}

fn mapped(cloud: &[[f32; 3]], times: usize) -> OcTree {
    let m = RangeAwareMapper::default();
    let mut t = m.new_tree().unwrap();
    for _ in 0..times {
        m.insert(&mut t, EYE, cloud).unwrap();
    }
    t
}

fn sorted_leaves(t: &OcTree) -> Vec<(i64, i64, i64, i64, u32)> {
    let mut v: Vec<_> = t
        .leaves()
        .unwrap()
        .iter()
        .map(|l| {
            (
                (l.x * 1e3) as i64,
                (l.y * 1e3) as i64,
                (l.z * 1e3) as i64,
                (l.size * 1e3) as i64,
                l.log_odds.to_bits(),
            )
        })
        .collect();
    v.sort_unstable();
    v
}

#[test]
fn a_wall_gives_free_cells_in_front_occupied_at_it_unknown_behind() {
    let t = mapped(&wall(3.1, 1.0), 3);
    let grid = extract(&t, [-1.0, -2.0, 6.0, 2.0], &GridExtraction::default()).unwrap();
    let g = grid.geometry();
    let p = |x: f64, y: f64| {
        let (ix, iy) = g.cell_of(x, y).unwrap();
        grid.occupancy(ix, iy)
    };
    assert!(
        p(1.6, 0.1).unwrap() <= 0.18,
        "free in front: {:?}",
        p(1.6, 0.1)
    );
    assert!(
        p(3.1, 0.1).unwrap() >= 0.75,
        "occupied at the wall: {:?}",
        p(3.1, 0.1)
    );
    assert_eq!(p(4.6, 0.1), None, "unknown behind");
    assert_eq!(p(1.6, 1.9), None, "unknown outside the rays");
    // Columns line up with voxels: the origin is a multiple of the resolution.
    assert_eq!(g.origin_x % 0.25, 0.0);
}

#[test]
fn ot_bytes_and_message_data_round_trip_to_identical_queries() {
    let mut t = mapped(&wall(3.1, 1.0), 2);
    let leaves = sorted_leaves(&t);
    assert!(leaves.len() > 50);
    let back = OcTree::from_ot_bytes(&t.ot_bytes().unwrap(), Some(0.25)).unwrap();
    assert_eq!(sorted_leaves(&back), leaves);
    let data = t.full_data().unwrap();
    assert_eq!(validate_full_data(&data).unwrap(), t.size());
    let msg = OcTree::from_message("OcTree", 0.25, false, &data, None).unwrap();
    assert_eq!(sorted_leaves(&msg), leaves);
    for q in [[1.0, 0.0, 0.5], [3.1, 0.2, 0.5], [5.0, 0.0, 0.5]] {
        assert_eq!(msg.search(q).unwrap(), t.search(q).unwrap());
    }
    // Files too.
    let dir = std::env::temp_dir().join(format!("nbv-octomap-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("map.ot");
    t.write_file(&path, false).unwrap();
    assert_eq!(
        sorted_leaves(&OcTree::read_file(&path, None).unwrap()),
        leaves
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_inputs_give_their_errors() {
    let mut t = mapped(&wall(3.1, 1.0), 1);
    let data = t.full_data().unwrap();
    let ot = t.ot_bytes().unwrap();
    // Binary maps.
    assert_eq!(
        OcTree::from_ot_bytes(&t.bt_bytes().unwrap(), None).unwrap_err(),
        OctomapError::BinaryMap
    );
    assert_eq!(
        OcTree::from_message("OcTree", 0.25, true, &data, None).unwrap_err(),
        OctomapError::BinaryMap
    );
    assert!(OctomapError::BinaryMap.to_string().contains("octomap_full"));
    // Other tree types.
    assert!(matches!(
        OcTree::from_message("ColorOcTree", 0.25, false, &data, None),
        Err(OctomapError::UnsupportedTreeId(_))
    ));
    // Truncated data, at every cut.
    for cut in [1, 4, 5, data.len() / 2, data.len() - 1] {
        assert!(
            matches!(
                OcTree::from_message("OcTree", 0.25, false, &data[..cut], None),
                Err(OctomapError::Truncated(_))
            ),
            "cut {cut}"
        );
    }
    assert!(matches!(
        OcTree::from_ot_bytes(&ot[..ot.len() - 3], None),
        Err(OctomapError::Truncated(_))
    ));
    assert!(matches!(
        OcTree::from_ot_bytes(&ot[..20], None),
        Err(OctomapError::Truncated(_))
    ));
    // Corrupt data: trailing bytes, NaN log-odds, a wrong node count, garbage.
    let mut long = data.clone();
    long.extend_from_slice(&[0, 0, 0, 0, 0]);
    assert!(matches!(
        OcTree::from_message("OcTree", 0.25, false, &long, None),
        Err(OctomapError::Corrupt(_))
    ));
    let mut nan = data.clone();
    nan[..4].copy_from_slice(&f32::NAN.to_le_bytes());
    assert!(matches!(
        OcTree::from_message("OcTree", 0.25, false, &nan, None),
        Err(OctomapError::Corrupt(_))
    ));
    let text = String::from_utf8_lossy(&ot).into_owned();
    let size_line = text
        .lines()
        .find(|l| l.starts_with("size "))
        .unwrap()
        .to_owned();
    let wrong = String::from_utf8_lossy(&ot).replacen(&size_line, "size 3", 1);
    assert!(OcTree::from_ot_bytes(wrong.as_bytes(), None).is_err());
    assert!(matches!(
        OcTree::from_ot_bytes(b"hello\nworld\n", None),
        Err(OctomapError::Corrupt(_))
    ));
    let deep = [[0u8, 0, 0, 0, 1]; 20].concat();
    assert!(
        matches!(validate_full_data(&deep), Err(OctomapError::Corrupt(_))),
        "deeper than 16 levels"
    );
    // Resolutions.
    assert!(matches!(
        OcTree::from_message("OcTree", 0.1, false, &data, Some(0.25)),
        Err(OctomapError::Resolution(_))
    ));
    assert!(matches!(
        OcTree::from_message("OcTree", -1.0, false, &data, None),
        Err(OctomapError::Resolution(_))
    ));
    assert!(matches!(
        OcTree::from_message("OcTree", f64::NAN, false, &data, None),
        Err(OctomapError::Resolution(_))
    ));
    assert!(matches!(
        OcTree::from_ot_bytes(&ot, Some(0.1)),
        Err(OctomapError::Resolution(_))
    ));
    // NaN points change nothing.
    let size = t.size();
    let m = RangeAwareMapper::default();
    let mut cloud = wall(2.0, 0.5);
    cloud.push([f32::NAN, 0.0, 0.0]);
    assert!(matches!(
        m.insert(&mut t, EYE, &cloud),
        Err(OctomapError::InvalidInput(_))
    ));
    assert!(matches!(
        m.insert(&mut t, [f64::NAN, 0.0, 0.0], &wall(2.0, 0.5)),
        Err(OctomapError::InvalidInput(_))
    ));
    assert_eq!(t.size(), size);
    assert!(t.search([1e9, 0.0, 0.0]).is_err());
    assert!(t.cast_ray(EYE, [0.0, 0.0, 0.0], true, 5.0).is_err());
    // An empty message is an empty tree.
    assert_eq!(
        OcTree::from_message("OcTree", 0.25, false, &[], None)
            .unwrap()
            .size(),
        0
    );
}

#[test]
fn the_far_clamp_caps_far_hits_at_0_7_and_spares_near_ones() {
    // Sec. V-B: hits between 3.5 and 7 m above the ground rise to 0.7 at most.
    let far = mapped(&wall(5.1, 0.5), 10);
    let p_far = far.probability_at([5.1, 0.0, 0.5]).unwrap().unwrap();
    assert!(p_far <= 0.7 + 1e-4 && p_far > 0.6, "{p_far}");
    let near = mapped(&wall(2.1, 0.5), 10);
    let p_near = near.probability_at([2.1, 0.0, 0.5]).unwrap().unwrap();
    assert!((p_near - 0.85).abs() < 1e-3, "{p_near}");
    // A voxel raised by near hits keeps its value when later hit from afar
    // (the increase is capped, not the value).
    let m = RangeAwareMapper::default();
    let mut t = near;
    m.insert(&mut t, [-3.0, 0.0, 0.5], &wall(2.1, 0.5)).unwrap();
    let p_after = t.probability_at([2.1, 0.0, 0.5]).unwrap().unwrap();
    assert!((p_after - 0.85).abs() < 1e-3, "{p_after}");
}

#[test]
fn rays_beyond_the_max_range_clear_up_to_it_and_mark_nothing() {
    let t = mapped(&wall(9.1, 0.5), 2);
    assert!(
        t.probability_at([6.5, 0.0, 0.5]).unwrap().unwrap() < 0.2,
        "cleared within 7 m"
    );
    assert_eq!(
        t.search([9.1, 0.0, 0.5]).unwrap(),
        None,
        "no hit beyond the range"
    );
    assert_eq!(t.search([8.0, 0.0, 0.5]).unwrap(), None);
    // B3.5's mapper clears only 3.5 m.
    let m = RangeAwareMapper {
        max_range_m: 3.5,
        ..RangeAwareMapper::default()
    };
    let mut short = m.new_tree().unwrap();
    m.insert(&mut short, EYE, &wall(5.1, 0.5)).unwrap();
    assert!(short.search([3.0, 0.0, 0.5]).unwrap().is_some());
    assert_eq!(short.search([4.5, 0.0, 0.5]).unwrap(), None);
}

#[test]
fn downsampling_keeps_one_centroid_per_voxel() {
    let pts = vec![
        [0.01f32, 0.01, 0.01],
        [0.2, 0.2, 0.2],
        [0.3, 0.0, 0.0],
        [-0.01, 0.0, 0.0],
    ];
    let d = nbv_octomap::mapping::downsample(&pts, 0.25);
    assert_eq!(d.len(), 3);
    assert!(
        d.iter().any(|p| p.iter().all(|v| (v - 0.105).abs() < 1e-6)),
        "{d:?}"
    );
}

#[test]
fn cast_ray_finds_the_wall() {
    let t = mapped(&wall(3.1, 1.0), 3);
    let hit = t
        .cast_ray(EYE, [1.0, 0.0, 0.0], true, 10.0)
        .unwrap()
        .unwrap();
    assert!((hit[0] - 3.125).abs() < 1e-6, "{hit:?}");
    assert_eq!(t.cast_ray(EYE, [-1.0, 0.0, 0.0], true, 10.0).unwrap(), None);
}

#[test]
fn a_start_and_goal_too_far_apart_name_the_window_setting() {
    let cfg = GridExtraction::default();
    // 48 m apart fits a 60 m window once the margin is shrunk: both inside.
    let w = cfg.window_around(&[(0.0, 0.0), (48.0, 0.0)]).unwrap();
    assert!(w[0] <= 0.0 && w[2] >= 48.0, "{w:?}");
    assert!(w[2] - w[0] <= cfg.max_window_m + 1e-9);
    // 70 m apart fits none: an error that says what to raise.
    let e = cfg
        .window_around(&[(0.0, 0.0), (0.0, 70.0)])
        .unwrap_err()
        .to_string();
    assert!(e.contains("too far") && e.contains("max_window_m"), "{e}");
    let wide = GridExtraction {
        max_window_m: 100.0,
        ..cfg
    };
    let w = wide.window_around(&[(0.0, 0.0), (0.0, 70.0)]).unwrap();
    assert!(w[1] <= 0.0 && w[3] >= 70.0);
}

/// A tree of random voxels around the origin: scattered single voxels of
/// random log-odds and uniform 8 × 8 × 8 blocks (pruned into large leaves).
fn random_tree(res: f64, seed: u64) -> OcTree {
    let mut s = seed;
    let mut next = move || {
        s = s
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        s >> 33
    };
    let mut t = OcTree::new(res).unwrap();
    let mut keys = Vec::new();
    let mut vals = Vec::new();
    let at = |i: i64| (i as f64 + 0.5) * res;
    for _ in 0..400 {
        let (x, y, z) = (
            next() as i64 % 60 - 30,
            next() as i64 % 60 - 30,
            next() as i64 % 16 - 4,
        );
        keys.push(t.key([at(x), at(y), at(z)]).unwrap());
        vals.push((next() % 800) as f32 / 100.0 - 4.0);
    }
    for _ in 0..6 {
        let (bx, by, bz) = (
            (next() as i64 % 6 - 3) * 8,
            (next() as i64 % 6 - 3) * 8,
            (next() as i64 % 2) * 8,
        );
        let v = (next() % 800) as f32 / 100.0 - 4.0;
        for dx in 0..8 {
            for dy in 0..8 {
                for dz in 0..8 {
                    keys.push(t.key([at(bx + dx), at(by + dy), at(bz + dz)]).unwrap());
                    vals.push(v);
                }
            }
        }
    }
    t.set_keys(&keys, &vals).unwrap();
    t
}

#[test]
fn the_tree_walk_gives_the_grid_the_leaf_list_gives() {
    use nbv_octomap::grid::extract_by_leaves;
    let mut pruned = 0;
    for case in 0..40u64 {
        let res = if case % 2 == 0 { 0.05 } else { 0.25 };
        let t = random_tree(res, case + 1);
        pruned += usize::from(t.leaves().unwrap().iter().any(|l| l.size > 1.5 * res));
        let u = |k: u64| ((case * 7 + k) * 2_654_435_761 % 1000) as f64 / 1000.0;
        let span = 40.0 * res;
        let window = [
            -span + u(1) * span,
            -span + u(2) * span,
            u(3) * span + 0.3 * res,
            u(4) * span + 0.3 * res,
        ];
        // Bands at least a voxel thick, edges anywhere.
        let low = -2.0 * res + u(5) * 6.0 * res;
        let cfg = GridExtraction {
            ground_z_m: u(6) * res,
            band_min_z_m: low,
            // Every fifth case without an upper limit.
            band_max_z_m: if case % 5 == 0 {
                f64::INFINITY
            } else {
                low + res + u(7) * 8.0 * res
            },
            ..GridExtraction::default()
        };
        let a = extract(&t, window, &cfg).unwrap();
        let b = extract_by_leaves(&t, window, &cfg).unwrap();
        assert_eq!(a.geometry(), b.geometry(), "case {case}");
        let bits = |g: &nbv_core::DenseGrid| -> Vec<u32> {
            g.cells().iter().map(|c| c.to_bits()).collect()
        };
        assert_eq!(bits(&a), bits(&b), "case {case}: {window:?} {cfg:?}");
        assert!(
            a.cells().iter().any(|c| !c.is_nan()),
            "case {case}: nothing observed"
        );
    }
    assert!(pruned > 30, "only {pruned} trees had pruned leaves");
}

/// The grid of a map kept as its node stream is the tree's grid, bit for
/// bit, and where the tree's extraction refuses a window the stream's
/// refuses it with the same error: random trees with pruned leaves, windows
/// inside, across and beyond the map, bands of any thickness (none at all,
/// and without an upper limit), an empty map, and windows off the keys.
#[test]
fn the_node_stream_gives_the_grid_the_tree_gives() {
    use nbv_octomap::FullMap;
    let bits =
        |g: &nbv_core::DenseGrid| -> Vec<u32> { g.cells().iter().map(|c| c.to_bits()).collect() };
    let mut compared = 0;
    let mut observed = 0;
    let mut tiled = 0;
    for case in 0..60u64 {
        let res = [0.05, 0.25, 0.1][case as usize % 3];
        let mut t = random_tree(res, case + 101);
        let map =
            FullMap::from_message("OcTree", res, false, &t.full_data().unwrap(), None).unwrap();
        assert_eq!(map.node_count(), t.size(), "case {case}");
        assert_eq!(map.resolution(), res);
        let u = |k: u64| ((case * 13 + k) * 2_654_435_761 % 1000) as f64 / 1000.0;
        for w in 0..6u64 {
            let span = [10.0, 40.0, 80.0][w as usize % 3] * res;
            let window = [
                -span + u(w * 8 + 1) * span,
                -span + u(w * 8 + 2) * span,
                u(w * 8 + 3) * span + 0.3 * res,
                u(w * 8 + 4) * span + 0.3 * res,
            ];
            let low = -3.0 * res + u(w * 8 + 5) * 8.0 * res;
            let cfg = GridExtraction {
                ground_z_m: u(w * 8 + 6) * res - 0.5 * res,
                band_min_z_m: low,
                band_max_z_m: match (case + w) % 4 {
                    0 => f64::INFINITY,
                    // Thinner than a voxel: may hold no voxel centre at all.
                    1 => low + 0.3 * res,
                    _ => low + res + u(w * 8 + 7) * 8.0 * res,
                },
                ..GridExtraction::default()
            };
            let a = extract(&t, window, &cfg).unwrap();
            let b = map.extract(window, &cfg).unwrap();
            assert_eq!(a.geometry(), b.geometry(), "case {case}/{w}");
            assert_eq!(bits(&a), bits(&b), "case {case}/{w}: {window:?} {cfg:?}");
            // Prepared for this band: copied from the tiles. Prepared for
            // another: walked again.
            let mut prepared = map.clone();
            if prepared.prepare(&cfg).unwrap() {
                assert!(prepared.prepared_for(&cfg));
                tiled += 1;
            }
            let c = prepared.extract(window, &cfg).unwrap();
            assert_eq!(
                bits(&a),
                bits(&c),
                "case {case}/{w} prepared: {window:?} {cfg:?}"
            );
            let other = GridExtraction {
                band_min_z_m: cfg.band_min_z_m + 2.0 * res,
                band_max_z_m: cfg.band_min_z_m + 4.0 * res,
                ..cfg
            };
            prepared.prepare(&other).unwrap();
            assert!(!prepared.prepared_for(&cfg));
            let d = prepared.extract(window, &cfg).unwrap();
            assert_eq!(bits(&a), bits(&d), "case {case}/{w} other band");
            compared += 1;
            observed += usize::from(a.cells().iter().any(|c| !c.is_nan()));
        }
        // Off the keys: the same refusal.
        let far = res * 40000.0;
        for window in [[far, 0.0, far + 1.0, 1.0], [-1.0, -far - 1.0, 1.0, -far]] {
            let cfg = GridExtraction::default();
            assert_eq!(
                extract(&t, window, &cfg).unwrap_err(),
                map.extract(window, &cfg).unwrap_err(),
                "case {case}: {window:?}"
            );
        }
    }
    assert_eq!(compared, 360);
    assert!(observed > 200, "only {observed} windows saw a voxel");
    assert!(tiled > 250, "only {tiled} bands prepared");
    // A leaf wider than the tiles may hold (one node covering a quarter of
    // the tree above the ground): not prepared, walked, the same grid.
    let huge = [[0u8, 0, 0, 0, 0x10], [0, 0, 0, 0x40, 0]].concat();
    let t = OcTree::from_message("OcTree", 0.05, false, &huge, None).unwrap();
    let mut map = FullMap::from_message("OcTree", 0.05, false, &huge, None).unwrap();
    let cfg = GridExtraction::default();
    assert!(!map.prepare(&cfg).unwrap());
    let window = [-3.0, -3.0, 3.0, 3.0];
    let a = extract(&t, window, &cfg).unwrap();
    assert_eq!(bits(&a), bits(&map.extract(window, &cfg).unwrap()));
    assert_eq!(a.cells().iter().filter(|c| !c.is_nan()).count(), 60 * 60);
    // One leaf of 4 096 × 4 096 columns fills exactly the tiles a map may
    // keep; of two, the second finds none left.
    let node = |children: u8| [0u8, 0, 0, 0x40, children];
    let one = [node(0x10), node(0x01), node(0x01), node(0x01), node(0)].concat();
    let t = OcTree::from_message("OcTree", 0.05, false, &one, None).unwrap();
    let mut map = FullMap::from_message("OcTree", 0.05, false, &one, None).unwrap();
    assert!(map.prepare(&cfg).unwrap());
    // Across the leaf's edge at x = y = −1 433.6 m.
    let window = [-1630.0, -1630.0, -1420.0, -1420.0];
    let a = extract(&t, window, &cfg).unwrap();
    assert_eq!(bits(&a), bits(&map.extract(window, &cfg).unwrap()));
    assert_eq!(
        a.cells().iter().filter(|c| !c.is_nan()).count(),
        3928 * 3928
    );
    let two = [
        node(0x10),
        node(0x01),
        node(0x01),
        node(0x03),
        node(0),
        node(0),
    ]
    .concat();
    let t = OcTree::from_message("OcTree", 0.05, false, &two, None).unwrap();
    let mut map = FullMap::from_message("OcTree", 0.05, false, &two, None).unwrap();
    assert!(!map.prepare(&cfg).unwrap());
    for window in [
        [-1400.0, -1630.0, -1390.0, -1620.0],
        [-1630.0, -1630.0, -1620.0, -1620.0],
    ] {
        let a = extract(&t, window, &cfg).unwrap();
        assert_eq!(bits(&a), bits(&map.extract(window, &cfg).unwrap()));
        assert!(a.cells().iter().all(|c| !c.is_nan()));
    }
    // An empty map: every column unknown, as from an empty tree.
    let empty = FullMap::from_message("OcTree", 0.05, false, &[], None).unwrap();
    let tree = OcTree::new(0.05).unwrap();
    for max in [0.8, f64::INFINITY] {
        let cfg = GridExtraction {
            band_max_z_m: max,
            ..GridExtraction::default()
        };
        let a = extract(&tree, [-1.0, -1.0, 1.0, 1.0], &cfg).unwrap();
        let b = empty.extract([-1.0, -1.0, 1.0, 1.0], &cfg).unwrap();
        assert_eq!(bits(&a), bits(&b));
    }
}

/// The node-stream reader refuses every input the tree reader refuses,
/// with the same error, and reads `.ot` files as the tree reader does.
#[test]
fn the_node_stream_refuses_what_the_tree_refuses() {
    use nbv_octomap::FullMap;
    let mut t = mapped(&wall(3.1, 1.0), 1);
    let data = t.full_data().unwrap();
    let ot = t.ot_bytes().unwrap();
    let mut long = data.clone();
    long.extend_from_slice(&[0, 0, 0, 0, 0]);
    let mut nan = data.clone();
    nan[..4].copy_from_slice(&f32::NAN.to_le_bytes());
    let deep = [[0u8, 0, 0, 0, 1]; 20].concat();
    // id, resolution, binary, data, expected resolution.
    type Message<'a> = (&'a str, f64, bool, &'a [u8], Option<f64>);
    let messages: Vec<Message> = vec![
        ("OcTree", 0.25, true, &data, None),
        ("ColorOcTree", 0.25, false, &data, None),
        ("OcTree", 0.25, false, &data[..1], None),
        ("OcTree", 0.25, false, &data[..5], None),
        ("OcTree", 0.25, false, &data[..data.len() / 2], None),
        ("OcTree", 0.25, false, &data[..data.len() - 1], None),
        ("OcTree", 0.25, false, &long, None),
        ("OcTree", 0.25, false, &nan, None),
        ("OcTree", 0.25, false, &deep, None),
        ("OcTree", 0.1, false, &data, Some(0.25)),
        ("OcTree", -1.0, false, &data, None),
        ("OcTree", f64::NAN, false, &data, None),
    ];
    for (id, res, binary, bytes, expected) in messages {
        let tree = OcTree::from_message(id, res, binary, bytes, expected).unwrap_err();
        let stream = FullMap::from_message(id, res, binary, bytes, expected).unwrap_err();
        assert_eq!(tree, stream, "{id} {res} {binary} {} bytes", bytes.len());
    }
    let text = String::from_utf8_lossy(&ot).into_owned();
    let size_line = text
        .lines()
        .find(|l| l.starts_with("size "))
        .unwrap()
        .to_owned();
    let wrong = text.replacen(&size_line, "size 3", 1);
    for file in [
        t.bt_bytes().unwrap(),
        ot[..ot.len() - 3].to_vec(),
        ot[..20].to_vec(),
        wrong.into_bytes(),
        b"hello\nworld\n".to_vec(),
    ] {
        assert_eq!(
            OcTree::from_ot_bytes(&file, None).unwrap_err(),
            FullMap::from_ot_bytes(&file, None).unwrap_err()
        );
    }
    assert_eq!(
        OcTree::from_ot_bytes(&ot, Some(0.1)).unwrap_err(),
        FullMap::from_ot_bytes(&ot, Some(0.1)).unwrap_err()
    );
    let map = FullMap::from_ot_bytes(&ot, Some(0.25)).unwrap();
    assert_eq!(map.node_count(), t.size());
    let window = [-1.0, -2.0, 6.0, 2.0];
    let a = extract(&t, window, &GridExtraction::default()).unwrap();
    let b = map.extract(window, &GridExtraction::default()).unwrap();
    assert_eq!(a.cells().len(), b.cells().len());
    assert!(a
        .cells()
        .iter()
        .zip(b.cells())
        .all(|(x, y)| x.to_bits() == y.to_bits()));
}

/// Sorted copies, for comparing key sets whose order is unspecified.
fn sorted(mut keys: Vec<nbv_octomap::Key>) -> Vec<nbv_octomap::Key> {
    keys.sort_unstable();
    keys
}

#[test]
fn the_scan_update_frees_and_occupies_the_voxels_octomaps_does() {
    let mut s = 7u64;
    let mut uniform = move || {
        s = s
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    // Resolutions that are and are not powers of two; clouds around the
    // origin and far off it; points on voxel borders; max ranges cutting
    // rays, none at all (< 0), and a scan so wide its key box is too large
    // for the dense sets (the hashed path).
    let cases: [(f64, f64, f64, usize); 7] = [
        (0.25, 7.0, 12.0, 4000),
        (0.25, -1.0, 9.0, 2000),
        (0.1, 3.5, 6.0, 3000),
        (0.05, 2.0, 2.5, 2000),
        (0.3, 7.0, 20.0, 2000),
        (0.25, -1.0, 600.0, 300),
        (1.0 / 3.0, 5.0, 8.0, 2000),
    ];
    for (case, (res, max_range, spread, n)) in cases.into_iter().enumerate() {
        let mut t = OcTree::new(res).unwrap();
        let origin = [
            uniform() * 40.0 - 20.0,
            uniform() * 40.0 - 20.0,
            uniform() * 2.0,
        ];
        let cloud: Vec<[f32; 3]> = (0..n)
            .map(|i| {
                let p = [0, 1, 2].map(|a| (origin[a] + (uniform() * 2.0 - 1.0) * spread) as f32);
                if i % 10 == 0 {
                    // On a voxel border.
                    p.map(|v| ((f64::from(v) / res).round() * res) as f32)
                } else {
                    p
                }
            })
            .collect();
        let ours = t.compute_update(origin, &cloud, max_range).unwrap();
        let octomap = t.compute_update_octomap(origin, &cloud, max_range).unwrap();
        assert!(!ours.free.is_empty(), "case {case}");
        assert_eq!(sorted(ours.free), sorted(octomap.free), "free, case {case}");
        assert_eq!(
            sorted(ours.occupied),
            sorted(octomap.occupied),
            "occupied, case {case}"
        );
    }
}

#[test]
fn the_batched_update_gives_the_values_octomaps_update_node_gives() {
    // Trees with pruned blocks and scattered voxels; batches along lines
    // (neighbouring keys, as a scan's), repeated keys, keys in unknown
    // space and inside pruned blocks, and enough hits and misses to reach
    // both clamping thresholds (OctoMap's early abort).
    for case in 0..6u64 {
        let res = [0.25, 0.1, 0.05][case as usize % 3];
        let mut fast = random_tree(res, case + 11);
        let mut reference = random_tree(res, case + 11);
        let at = |i: i64| (i as f64 + 0.5) * res;
        let mut s = case * 7 + 1;
        let mut next = move || {
            s = s
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (s >> 33) as i64
        };
        let mut probe = Vec::new();
        for round in 0..12 {
            let mut keys = Vec::new();
            for _ in 0..40 {
                let (x, y, z) = (next() % 70 - 35, next() % 70 - 35, next() % 20 - 6);
                let (dx, dy) = (next() % 3 - 1, next() % 3 - 1);
                for k in 0..(next() % 12) {
                    keys.push(fast.key([at(x + k * dx), at(y + k * dy), at(z)]).unwrap());
                }
            }
            let occupied = round % 3 != 0;
            fast.update_keys_lazy(&keys, occupied).unwrap();
            reference.update_keys_octomap(&keys, occupied).unwrap();
            probe.extend(keys);
        }
        fast.update_inner().unwrap();
        probe.extend(
            random_tree(res, case + 11)
                .leaves()
                .unwrap()
                .iter()
                .map(|l| fast.key([l.x, l.y, l.z]).unwrap()),
        );
        for k in &probe {
            assert_eq!(
                fast.search_key(k),
                reference.search_key(k),
                "case {case}, key {k:?}"
            );
        }
        let clamped = probe
            .iter()
            .filter(|k| fast.search_key(k).is_some_and(|v| v >= 1.73 || v <= -1.99))
            .count();
        assert!(clamped > 100, "case {case}: thresholds reached ({clamped})");
    }
}

#[test]
fn inner_nodes_refreshed_at_the_write_give_the_file_refreshing_after_every_scan_gives() {
    let m = RangeAwareMapper::default();
    let (mut deferred, mut eager) = (m.new_tree().unwrap(), m.new_tree().unwrap());
    // Near and far walls (the far clamp's set_keys runs), seen repeatedly.
    let scans = [
        wall(2.0, 1.5),
        wall(5.0, 2.0),
        wall(1.2, 0.6),
        wall(5.0, 2.0),
    ];
    for (k, cloud) in scans.iter().cycle().take(10).enumerate() {
        let eye = [EYE[0] + 0.1 * k as f64, EYE[1] - 0.05 * k as f64, EYE[2]];
        m.insert(&mut deferred, eye, cloud).unwrap();
        m.insert(&mut eager, eye, cloud).unwrap();
        eager.update_inner().unwrap();
        if k == 4 {
            // A write in between refreshes too; later scans go on from it.
            assert_eq!(deferred.ot_bytes().unwrap(), eager.ot_bytes().unwrap());
        }
    }
    let bytes = deferred.ot_bytes().unwrap();
    assert!(bytes.len() > 1000);
    assert_eq!(bytes, eager.ot_bytes().unwrap());
    assert_eq!(deferred.full_data().unwrap(), eager.full_data().unwrap());
    assert_eq!(deferred.bt_bytes().unwrap(), eager.bt_bytes().unwrap());
}
