//! The C ABI exercised as C callers use it.

use super::*;

/// nbv_planner_set_map() of a 0.25 m map without a viewpoint.
unsafe fn set_map(
    h: *mut NbvPlannerHandle,
    id: *const c_char,
    binary: bool,
    data: *const u8,
    len: usize,
) -> NbvStatus {
    unsafe { nbv_planner_set_map(h, id, 0.25, binary, data, len, 1, std::ptr::null()) }
}

fn err() -> String {
    // SAFETY: nbv_last_error returns a valid NUL-terminated string.
    unsafe { CStr::from_ptr(nbv_last_error()) }
        .to_string_lossy()
        .into_owned()
}

#[test]
fn bad_arguments_are_statuses_not_crashes() {
    unsafe {
        let bad = c"alpha = 7.0";
        assert!(nbv_planner_new(NbvPlannerKind::Nbv, bad.as_ptr()).is_null());
        assert!(err().contains("alpha"), "{}", err());
        // The parameter list is the core's, every field of it.
        let n = nbv_param_count();
        assert_eq!(n, nbv_core::Params::fields().len());
        let mut info = NbvParamInfo {
            name: std::ptr::null(),
            kind: NbvParamKind::Number,
            default_toml: std::ptr::null(),
            range: std::ptr::null(),
            doc: std::ptr::null(),
            min: 0.0,
            max: 0.0,
        };
        let names: Vec<String> = (0..n)
            .map(|i| {
                assert_eq!(nbv_param_info(i, &mut info), NbvStatus::Ok);
                CStr::from_ptr(info.name).to_string_lossy().into_owned()
            })
            .collect();
        assert!(names.iter().any(|n| n == "camera/range_m"), "{names:?}");
        assert!(names.iter().any(|n| n == "variant"), "{names:?}");
        // With its range and doc.
        let k = names.iter().position(|n| n == "alpha").unwrap();
        assert_eq!(nbv_param_info(k, &mut info), NbvStatus::Ok);
        assert_eq!(CStr::from_ptr(info.range).to_str().unwrap(), "[0, 1]");
        assert_eq!((info.min, info.max), (0.0, 1.0));
        assert!(CStr::from_ptr(info.doc)
            .to_bytes()
            .starts_with(b"\xce\xb1 in the paper"));
        assert_eq!(nbv_param_info(n, &mut info), NbvStatus::InvalidArgument);
        assert_eq!(
            nbv_param_info(0, std::ptr::null_mut()),
            NbvStatus::InvalidArgument
        );
        // The variant is a parameter like the others.
        let unknown = c"variant = \"fastest\"";
        assert!(nbv_planner_new(NbvPlannerKind::Nbv, unknown.as_ptr()).is_null());
        assert!(err().contains("variant"), "{}", err());
        let opt = nbv_planner_new(NbvPlannerKind::Nbv, c"variant = \"opt\"".as_ptr());
        assert!(!opt.is_null());
        nbv_planner_free(opt);
        let h = nbv_planner_new(NbvPlannerKind::Nbv, std::ptr::null());
        assert!(!h.is_null());
        let p = NbvPose {
            x: 0.0,
            y: 0.0,
            yaw: 0.0,
        };
        assert_eq!(
            nbv_planner_plan(h, p, NbvPose { x: 1.0, ..p }, false, 0.0),
            NbvStatus::NoMap
        );
        assert_eq!(
            nbv_planner_plan(h, NbvPose { x: f64::NAN, ..p }, p, false, 0.0),
            NbvStatus::InvalidArgument
        );
        assert_eq!(
            set_map(h, c"OcTree".as_ptr(), true, std::ptr::null(), 0),
            NbvStatus::BinaryMap
        );
        assert!(err().contains("octomap_full"));
        assert_eq!(
            nbv_planner_set_map(
                h,
                c"OcTree".as_ptr(),
                0.25,
                false,
                [1u8, 2, 3].as_ptr(),
                3,
                1,
                std::ptr::null()
            ),
            NbvStatus::InvalidMap
        );
        assert_eq!(
            set_map(h, c"ColorOcTree".as_ptr(), false, std::ptr::null(), 0),
            NbvStatus::InvalidMap
        );
        assert_eq!(
            set_map(h, std::ptr::null(), false, std::ptr::null(), 0),
            NbvStatus::InvalidArgument
        );
        assert_eq!(
            set_map(h, c"OcTree".as_ptr(), false, std::ptr::null(), 4),
            NbvStatus::InvalidArgument
        );
        assert_eq!(
            nbv_planner_plan(std::ptr::null_mut(), p, p, false, 0.0),
            NbvStatus::InvalidArgument
        );
        // A NaN viewpoint is refused before the map is even parsed.
        let nan = NbvPose { x: f64::NAN, ..p };
        assert_eq!(
            nbv_planner_set_map(
                h,
                c"OcTree".as_ptr(),
                0.25,
                false,
                std::ptr::null(),
                0,
                1,
                &nan
            ),
            NbvStatus::InvalidArgument
        );
        assert!(err().contains("viewpoint"), "{}", err());
        assert_eq!(
            nbv_planner_plan(h, p, NbvPose { x: 1.0, ..p }, false, 0.0),
            NbvStatus::NoMap
        );
        assert_eq!(
            nbv_planner_plan_poses(std::ptr::null(), std::ptr::null_mut(), 0),
            0
        );
        assert_eq!(nbv_planner_stage(h), 0);
        nbv_planner_free(h);
        nbv_planner_free(std::ptr::null_mut());
    }
}

#[test]
fn plans_on_a_full_octomap_message() {
    // A map of one free view of an empty world: straight to Stage 3.
    let mapper = nbv_octomap::RangeAwareMapper::default();
    let mut tree = mapper.new_tree().unwrap();
    let mut cloud = Vec::new();
    for i in 0..60 {
        for k in 0..8 {
            let a = -0.9 + 1.8 * f64::from(i) / 59.0;
            let z = -0.35 + 0.05 * f64::from(k);
            cloud.push([
                (6.0 * a.cos()) as f32,
                (6.0 * a.sin()) as f32,
                (0.4 + z * 6.0).max(0.0) as f32,
            ]);
        }
    }
    for _ in 0..3 {
        mapper.insert(&mut tree, [0.0, 0.0, 0.4], &cloud).unwrap();
    }
    let data = tree.full_data().unwrap();
    unsafe {
        let h = nbv_planner_new(NbvPlannerKind::Nbv, std::ptr::null());
        assert_eq!(
            set_map(h, c"OcTree".as_ptr(), false, data.as_ptr(), data.len()),
            NbvStatus::Ok
        );
        let start = NbvPose {
            x: 0.0,
            y: 0.0,
            yaw: 0.0,
        };
        let goal = NbvPose {
            x: 3.0,
            y: 0.0,
            yaw: 0.5,
        };
        assert_eq!(
            nbv_planner_plan(h, start, goal, true, 0.0),
            NbvStatus::Ok,
            "{}",
            err()
        );
        // No budget in the planner's own defaults: nothing cut short.
        assert!(!nbv_planner_budget_hit(h));
        assert!(!nbv_planner_budget_hit(std::ptr::null()));
        // What it decided, as codes.
        let outcome = nbv_planner_outcome(h);
        assert!(
            matches!(outcome, NbvOutcome::Certain | NbvOutcome::Nbv),
            "{outcome:?}"
        );
        let name = CStr::from_ptr(nbv_planner_outcome_name(h))
            .to_str()
            .unwrap();
        assert!(name == "certain" || name == "nbv", "{name}");
        assert_eq!(nbv_planner_trigger(h), NbvTrigger::None);
        assert_eq!(nbv_planner_outcome(std::ptr::null()), NbvOutcome::Failed);
        let n = nbv_planner_plan_poses(h, std::ptr::null_mut(), 0);
        assert!(n > 5);
        let mut poses = vec![NbvPose::default(); n];
        assert_eq!(nbv_planner_plan_poses(h, poses.as_mut_ptr(), n), n);
        assert_eq!((poses[0].x, poses[0].y), (0.0, 0.0));
        let mut nbv = NbvPose::default();
        match nbv_planner_stage(h) {
            // Stage 2: the plan runs through the NBV pose to the goal.
            2 => {
                assert!(nbv_planner_nbv(h, &mut nbv, std::ptr::null_mut()));
                let k = nbv_planner_nbv_segment(h, std::ptr::null_mut(), 0);
                let mut segment = vec![NbvPose::default(); k];
                assert_eq!(nbv_planner_nbv_segment(h, segment.as_mut_ptr(), k), k);
                assert_eq!(segment[k - 1], nbv);
                assert_eq!(poses[..k], segment[..]);
                assert!((poses[n - 1].x - 3.0).abs() < 1e-9 && poses[n - 1].yaw == 0.5);
                assert_eq!(nbv_planner_hypothesis_count(h), 2);
                assert!(nbv_planner_candidates(h, std::ptr::null_mut(), 0) > 0);
                assert!(nbv_planner_rrt_edges(h, false, std::ptr::null_mut(), 0) > 0);
            }
            // Stage 3: to the goal, with its heading.
            3 => assert!((poses[n - 1].x - 3.0).abs() < 0.5 && poses[n - 1].yaw == 0.5),
            s => panic!("stage {s}"),
        }
        assert!(!CStr::from_ptr(nbv_planner_reason(h)).to_bytes().is_empty());
        // Obstacles from elsewhere (a costmap's lethal cells): a wall
        // across the way at x = 1.5 with a gap at y > 1.5 only.
        let wall: Vec<NbvPoint> = (-40..=6)
            .map(|k| NbvPoint {
                x: 1.5,
                y: 0.25 * f64::from(k),
            })
            .collect();
        assert_eq!(
            nbv_planner_set_obstacles(h, wall.as_ptr(), wall.len()),
            NbvStatus::Ok
        );
        let bad = [NbvPoint {
            x: f64::NAN,
            y: 0.0,
        }];
        assert_eq!(
            nbv_planner_set_obstacles(h, bad.as_ptr(), 1),
            NbvStatus::InvalidArgument
        );
        nbv_planner_reset(h);
        assert_eq!(
            nbv_planner_plan(h, start, goal, true, 0.0),
            NbvStatus::Ok,
            "{}",
            err()
        );
        let n = nbv_planner_plan_poses(h, std::ptr::null_mut(), 0);
        let mut poses = vec![NbvPose::default(); n];
        nbv_planner_plan_poses(h, poses.as_mut_ptr(), n);
        assert!(
            poses.iter().any(|p| p.y > 1.5),
            "the plan goes round the extra wall"
        );
        assert_eq!(
            nbv_planner_set_obstacles(h, std::ptr::null(), 0),
            NbvStatus::Ok
        );
        let mut info = NbvGridInfo::default();
        let n = nbv_planner_class_grid(h, std::ptr::null_mut(), 0, &mut info);
        assert_eq!(n, info.width * info.height);
        assert!(info.resolution > 0.0 && n > 10);
        let mut codes = vec![NbvCellClass::Unknown; n];
        assert_eq!(
            nbv_planner_class_grid(h, codes.as_mut_ptr(), n, std::ptr::null_mut()),
            n
        );
        // The extra wall's cells are obstacle cells, at its place in the grid.
        let at = |x: f64, y: f64| {
            let ix = ((x - info.origin_x) / info.resolution).floor() as usize;
            let iy = ((y - info.origin_y) / info.resolution).floor() as usize;
            codes[iy * info.width + ix]
        };
        assert_eq!(at(1.5, 0.0), NbvCellClass::Obstacle);
        assert_eq!(at(0.0, 0.0), NbvCellClass::Free);
        nbv_planner_free(h);
    }
}

/// The classes of the last plan call's grid.
unsafe fn class_codes(h: *mut NbvPlannerHandle) -> Vec<NbvCellClass> {
    // SAFETY: forwarded from the caller.
    unsafe {
        let n = nbv_planner_class_grid(h, std::ptr::null_mut(), 0, std::ptr::null_mut());
        let mut codes = vec![NbvCellClass::Unknown; n];
        nbv_planner_class_grid(h, codes.as_mut_ptr(), n, std::ptr::null_mut());
        codes
    }
}

/// A map is prepared for the band of the grid settings it arrives under;
/// settings changed after it still read it with their own band, and the
/// next map is prepared for them.
#[test]
fn grid_settings_changed_after_a_map_read_it_with_their_band() {
    let mut tree = OcTree::new(0.25).unwrap();
    let mapper = nbv_octomap::RangeAwareMapper::default();
    let cloud: Vec<[f32; 3]> = (0..40).map(|k| [3.0, -2.0 + 0.1 * k as f32, 0.4]).collect();
    for _ in 0..3 {
        mapper.insert(&mut tree, [0.0, 0.0, 0.4], &cloud).unwrap();
    }
    let data = tree.full_data().unwrap();
    let start = NbvPose::default();
    let goal = NbvPose {
        x: 2.0,
        y: 0.0,
        yaw: 0.0,
    };
    unsafe {
        let h = nbv_planner_new(NbvPlannerKind::Threshold, std::ptr::null());
        let set = |h| set_map(h, c"OcTree".as_ptr(), false, data.as_ptr(), data.len());
        let plan = |h| {
            nbv_planner_reset(h);
            nbv_planner_plan(h, start, goal, true, 0.0)
        };
        assert_eq!(set(h), NbvStatus::Ok);
        assert_eq!(plan(h), NbvStatus::Ok, "{}", err());
        let seen = class_codes(h);
        let walls = |codes: &[NbvCellClass]| {
            codes
                .iter()
                .filter(|c| **c == NbvCellClass::Obstacle)
                .count()
        };
        assert!(walls(&seen) > 10);
        // A band above everything the map holds: no wall, before and after
        // the next map.
        let mut high = nbv_grid_defaults();
        nbv_grid_settings_set(&mut high, c"band_min_z_m".as_ptr(), 5.0);
        nbv_grid_settings_set(&mut high, c"band_max_z_m".as_ptr(), 6.0);
        assert_eq!(nbv_planner_set_grid(h, high), NbvStatus::Ok);
        for _ in 0..2 {
            assert_eq!(plan(h), NbvStatus::Ok, "{}", err());
            assert_eq!(walls(&class_codes(h)), 0);
            assert_eq!(set(h), NbvStatus::Ok);
        }
        // Back to the defaults on the map prepared for the high band.
        assert_eq!(nbv_planner_set_grid(h, nbv_grid_defaults()), NbvStatus::Ok);
        assert_eq!(plan(h), NbvStatus::Ok, "{}", err());
        assert_eq!(class_codes(h), seen);
        nbv_planner_free(h);
    }
}

#[test]
fn the_mapper_builds_full_maps_the_planner_reads() {
    unsafe {
        assert!(nbv_mapper_new(0.25, f64::NAN, 3.5, 0.0).is_null());
        let m = nbv_mapper_new(0.25, 7.0, 3.5, 0.0);
        assert!(!m.is_null());
        let origin = [0.0, 0.0, 0.4];
        let pts: Vec<f32> = (0..200)
            .flat_map(|k| [2.0f32, -1.0 + 0.01 * k as f32, 0.5])
            .collect();
        assert_eq!(
            nbv_mapper_insert(m, origin.as_ptr(), pts.as_ptr(), 200),
            NbvStatus::Ok
        );
        let bad = [f32::NAN, 0.0, 0.0];
        assert_eq!(
            nbv_mapper_insert(m, origin.as_ptr(), bad.as_ptr(), 1),
            NbvStatus::InvalidArgument
        );
        let (mut p, mut n) = (std::ptr::null(), 0usize);
        assert_eq!(nbv_mapper_full_data(m, &mut p, &mut n), NbvStatus::Ok);
        assert!(n > 10);
        let h = nbv_planner_new(NbvPlannerKind::Threshold, std::ptr::null());
        assert_eq!(set_map(h, c"OcTree".as_ptr(), false, p, n), NbvStatus::Ok);
        nbv_planner_free(h);
        nbv_mapper_free(m);
    }
}

#[test]
fn a_cancel_from_another_thread_stops_the_call_and_changes_nothing() {
    let mut tree = OcTree::new(0.25).unwrap();
    let mapper = nbv_octomap::RangeAwareMapper::default();
    // A wall at x = 3 with a few returns only, so the way to the goal
    // behind it is uncertain and Stage 1 has work to do.
    let cloud: Vec<[f32; 3]> = (0..40).map(|k| [3.0, -2.0 + 0.1 * k as f32, 0.4]).collect();
    mapper.insert(&mut tree, [0.0, 0.0, 0.4], &cloud).unwrap();
    let data = tree.full_data().unwrap();
    let start = NbvPose::default();
    let goal = NbvPose {
        x: 6.0,
        ..NbvPose::default()
    };
    struct Shared(*mut NbvPlannerHandle);
    // SAFETY: the handle is thread-safe (its state is behind mutexes);
    // the test frees it only after the thread has ended.
    unsafe impl Send for Shared {}
    unsafe impl Sync for Shared {}
    let plan_of = |h: *mut NbvPlannerHandle| unsafe {
        let n = nbv_planner_plan_poses(h, std::ptr::null_mut(), 0);
        let mut poses = vec![NbvPose::default(); n];
        nbv_planner_plan_poses(h, poses.as_mut_ptr(), n);
        poses
    };
    unsafe {
        let new = || {
            let h = nbv_planner_new(NbvPlannerKind::Nbv, std::ptr::null());
            assert_eq!(
                set_map(h, c"OcTree".as_ptr(), false, data.as_ptr(), data.len()),
                NbvStatus::Ok
            );
            h
        };
        let reference = new();
        assert_eq!(
            nbv_planner_plan(reference, start, goal, false, 0.0),
            NbvStatus::Ok,
            "{}",
            err()
        );
        let h = new();
        assert_eq!(nbv_planner_set_cancellable(h, true), NbvStatus::Ok);
        let done = std::sync::atomic::AtomicBool::new(false);
        let shared = Shared(h);
        let status = std::thread::scope(|s| {
            s.spawn(|| {
                let shared = &shared;
                // Keeps cancelling until the call has returned: the call
                // lowers the flag when it starts, so a cancel lands in it.
                while !done.load(std::sync::atomic::Ordering::SeqCst) {
                    assert_eq!(nbv_planner_cancel(shared.0), NbvStatus::Ok);
                    std::thread::sleep(std::time::Duration::from_micros(200));
                }
            });
            std::thread::sleep(std::time::Duration::from_millis(1));
            let status = nbv_planner_plan(h, start, goal, false, 0.0);
            done.store(true, std::sync::atomic::Ordering::SeqCst);
            status
        });
        assert_eq!(status, NbvStatus::Cancelled, "{}", err());
        assert_eq!(
            CStr::from_ptr(nbv_status_name(status)).to_str().unwrap(),
            "cancelled"
        );
        assert_eq!(nbv_planner_plan_poses(h, std::ptr::null_mut(), 0), 0);
        // Not cancelled again: the same plan as a planner never cancelled.
        assert_eq!(
            nbv_planner_plan(h, start, goal, false, 0.0),
            NbvStatus::Ok,
            "{}",
            err()
        );
        assert_eq!(plan_of(h), plan_of(reference));
        assert_eq!(nbv_planner_stage(h), nbv_planner_stage(reference));
        // Not cancellable: a cancel is ignored.
        assert_eq!(nbv_planner_set_cancellable(h, false), NbvStatus::Ok);
        nbv_planner_reset(h);
        nbv_planner_reset(reference);
        assert_eq!(nbv_planner_cancel(h), NbvStatus::Ok);
        assert_eq!(nbv_planner_plan(h, start, goal, false, 0.0), NbvStatus::Ok);
        assert_eq!(
            nbv_planner_cancel(std::ptr::null()),
            NbvStatus::InvalidArgument
        );
        // Planning windows that cannot hold start and goal: off the map.
        let far = NbvPose {
            x: 1e4,
            ..NbvPose::default()
        };
        assert_eq!(
            nbv_planner_plan(h, start, far, false, 0.0),
            NbvStatus::OffMap
        );
        assert!(err().contains("max_window_m"), "{}", err());
        nbv_planner_free(h);
        nbv_planner_free(reference);
    }
}

#[test]
fn parameter_sets_are_checked_as_a_whole() {
    unsafe {
        let problems = |s: *mut NbvParamSet| -> Vec<(String, String)> {
            let n = nbv_param_set_resolve(s);
            (0..n)
                .map(|i| {
                    let (mut name, mut reason) = (std::ptr::null(), std::ptr::null());
                    assert_eq!(
                        nbv_param_set_problem(s, i, &mut name, &mut reason),
                        NbvStatus::Ok
                    );
                    (
                        CStr::from_ptr(name).to_string_lossy().into_owned(),
                        CStr::from_ptr(reason).to_string_lossy().into_owned(),
                    )
                })
                .collect()
        };
        let s = nbv_param_set_new();
        assert_eq!(
            nbv_param_set_integer(s, c"num_candidates".as_ptr(), 500),
            NbvStatus::Ok
        );
        assert_eq!(
            nbv_param_set_integer(s, c"n_rel".as_ptr(), 300),
            NbvStatus::Ok
        );
        assert_eq!(
            nbv_param_set_integer(s, c"camera/range_m".as_ptr(), 5),
            NbvStatus::Ok
        );
        assert_eq!(
            nbv_param_set_string(s, c"seed".as_ptr(), c"18446744073709551615".as_ptr()),
            NbvStatus::Ok
        );
        assert!(problems(s).is_empty());
        let toml = CStr::from_ptr(nbv_param_set_toml(s))
            .to_str()
            .unwrap()
            .to_owned();
        let p = nbv_core::Params::from_toml(&toml.replace("18446744073709551615", "1")).unwrap();
        assert_eq!(
            (p.num_candidates, p.n_rel, p.camera.range_m),
            (500, 300, 5.0)
        );
        let h = nbv_planner_new_from_set(NbvPlannerKind::Nbv, s);
        assert!(!h.is_null());
        nbv_planner_free(h);
        // n_rel alone: refused with the bound named; a wrong type and an
        // unknown name refused when set; the rest applied.
        let t = nbv_param_set_new();
        assert_eq!(
            nbv_param_set_integer(t, c"n_rel".as_ptr(), 300),
            NbvStatus::Ok
        );
        assert_eq!(
            nbv_param_set_number(t, c"alpha".as_ptr(), 0.7),
            NbvStatus::Ok
        );
        assert_eq!(
            nbv_param_set_boolean(t, c"c_n".as_ptr(), true),
            NbvStatus::InvalidArgument
        );
        assert_eq!(
            nbv_param_set_number(t, c"alpah".as_ptr(), 0.7),
            NbvStatus::InvalidArgument
        );
        let found = problems(t);
        let names: Vec<&str> = found.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, ["c_n", "alpah", "n_rel"], "{found:?}");
        assert!(found[2].1.contains("num_candidates = 200"), "{found:?}");
        let toml = CStr::from_ptr(nbv_param_set_toml(t)).to_str().unwrap();
        let p = nbv_core::Params::from_toml(toml).unwrap();
        assert_eq!((p.n_rel, p.alpha), (nbv_core::Params::default().n_rel, 0.7));
        // Copies are independent.
        let u = nbv_param_set_clone(t);
        assert_eq!(
            nbv_param_set_integer(u, c"num_candidates".as_ptr(), 400),
            NbvStatus::Ok
        );
        assert_eq!(problems(u).len(), 2);
        assert_eq!(problems(t).len(), 3);
        assert!(nbv_planner_new_from_set(NbvPlannerKind::Nbv, std::ptr::null_mut()).is_null());
        assert_eq!(nbv_param_set_resolve(std::ptr::null_mut()), 0);
        for x in [s, t, u] {
            nbv_param_set_free(x);
        }
    }
}

#[test]
fn a_map_at_another_resolution_replaces_the_map_only_once_it_persists() {
    // The same view mapped at 0.25 m and at 0.1 m.
    let data_at = |res: f64| {
        let mut tree = OcTree::new(res).unwrap();
        let cloud: Vec<[f32; 3]> = (0..40).map(|k| [3.0, -2.0 + 0.1 * k as f32, 0.4]).collect();
        nbv_octomap::RangeAwareMapper::default()
            .insert(&mut tree, [0.0, 0.0, 0.4], &cloud)
            .unwrap();
        tree.full_data().unwrap()
    };
    let (coarse, fine) = (data_at(0.25), data_at(0.1));
    let set = |h, res: f64, data: &[u8], stamp| unsafe {
        nbv_planner_set_map(
            h,
            c"OcTree".as_ptr(),
            res,
            false,
            data.as_ptr(),
            data.len(),
            stamp,
            std::ptr::null(),
        )
    };
    unsafe {
        let h = nbv_planner_new(NbvPlannerKind::Threshold, std::ptr::null());
        // The first map may have any resolution.
        assert_eq!(set(h, 0.25, &coarse, 1), NbvStatus::Ok);
        // One stray map at 0.1 m is refused, and a good one resets the count.
        assert_eq!(set(h, 0.1, &fine, 2), NbvStatus::InvalidMap);
        assert!(
            err().contains("resolution changed from 0.25 m to 0.1 m"),
            "{}",
            err()
        );
        assert_eq!(set(h, 0.25, &coarse, 3), NbvStatus::Ok);
        for k in 1..RESOLUTION_CHANGE_MAPS {
            assert_eq!(
                set(h, 0.1, &fine, 3 + u64::from(k)),
                NbvStatus::InvalidMap,
                "{k}"
            );
        }
        // The planner still plans on the 0.25 m map meanwhile.
        let goal = NbvPose {
            x: 2.0,
            ..NbvPose::default()
        };
        assert_eq!(
            nbv_planner_plan(h, NbvPose::default(), goal, false, 0.0),
            NbvStatus::Ok,
            "{}",
            err()
        );
        // The fifth in a row is taken: a mapper restarted at 0.1 m.
        assert_eq!(set(h, 0.1, &fine, 10), NbvStatus::Ok, "{}", err());
        nbv_planner_free(h);
    }
}
