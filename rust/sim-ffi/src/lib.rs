//! The simulator's C ABI, for the `nbv_sim_node` ROS node: the project's
//! simulated robot (unicycle kinematics with a Jackal's limits, collisions
//! with the world's boxes) and its depth camera (the paper's noise model),
//! so that move_base, the mapper and the planner run against it without
//! Gazebo.
//!
//! A separate staticlib from the planner's (`nbv_planner_ffi`): the plugin
//! that move_base loads never carries the simulator. It shares the planner
//! ABI's status codes, pose types and error channel (`nbv_last_error()`).
//!
//! A handle is not thread-safe: the node drives it from one thread.

use nbv_core::Pose2;
use nbv_octomap::RangeAwareMapper;
use nbv_planner_ffi::{
    fail, free_handle, guarded, handle_mut, opt_str, NbvPoint, NbvPose, NbvStatus,
};
use nbv_sim::episode::NOISE_STREAM;
use nbv_sim::noise::NoiseModel;
use nbv_sim::robot::{Robot, RobotModel};
use nbv_sim::variation::{Actuation, Odometry, RunDraws};
use nbv_sim::{CameraModel, Sensor, Variation, World};
use std::ffi::c_char;

/// A simulated robot in a world, with its camera.
pub struct NbvSimHandle {
    /// The world file's world moved by the run's offset against the map
    /// grid: where its boxes lie in the map frame. Without its edge
    /// (`World::without_edge`): the mapper's map goes on past the world's
    /// bounds, and so does the floor the robot drives on.
    world: World,
    offset: (f64, f64),
    model: RobotModel,
    /// The depth camera with the paper's noise model and the run's stereo
    /// noise (the episodes' own).
    sensor: Sensor,
    /// The true pose; `odometry` holds what the robot believes.
    robot: Robot,
    odometry: Odometry,
    actuation: Actuation,
    /// The last cloud, x y z interleaved, in the camera frame.
    cloud: Vec<f32>,
}

/// Camera placement and intrinsics, for the node's tf and camera_info.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct NbvSimCamera {
    /// Optical centre above the ground (m); the camera looks along the robot's heading.
    pub height_m: f64,
    pub hfov_deg: f64,
    pub width_px: u32,
    pub height_px: u32,
}

/// A simulation of `world` (`open`, `room` or a TOML file) under `noise`
/// (`low`, `high` or `none`) with the robot at `start` (in the world
/// file's frame). `seed` draws the run as an episode of the same seed
/// draws it (`nbv episode --seed`): the paper's noise model and, unless
/// `deterministic`, the run-to-run variation — the world's offset against
/// the map grid (the mapper's default 0.25 m), odometry drift, actuation
/// and stereo noise. Deterministic, the world lies half a cell off the
/// grid, as in `--deterministic` episodes. Without `odometry_drift` the
/// robot's odometry is exact, as a localised robot's map pose is (the
/// episodes have no localisation; a long ROS run would drift by metres);
/// every other draw stays the episode's. NULL on error (see
/// nbv_last_error()).
///
/// # Safety
/// `world` and `noise` must be NUL-terminated strings.
#[no_mangle]
pub unsafe extern "C" fn nbv_sim_new(
    world: *const c_char,
    noise: *const c_char,
    seed: u64,
    start: NbvPose,
    deterministic: bool,
    odometry_drift: bool,
) -> *mut NbvSimHandle {
    let mut out: *mut NbvSimHandle = std::ptr::null_mut();
    guarded(|| {
        // SAFETY: forwarded from the caller.
        let (w, n) = match unsafe { (opt_str(world), opt_str(noise)) } {
            (Ok(Some(w)), Ok(Some(n))) => (w, n),
            _ => {
                return fail(
                    NbvStatus::InvalidArgument,
                    "world and noise names are required",
                )
            }
        };
        // The robot move_base's local planners drive: a Jackal's rectangle,
        // the shape of their footprint.
        let model = RobotModel::jackal();
        let world = match World::load(w, model.body.inscribed_radius_m()) {
            Ok(w) => w,
            Err(e) => return fail(NbvStatus::InvalidArgument, e.to_string()),
        };
        let Some(noise) = NoiseModel::preset(n) else {
            return fail(
                NbvStatus::InvalidArgument,
                format!("unknown noise `{n}` (low, high or none)"),
            );
        };
        let start = Pose2::new(start.x, start.y, start.yaw);
        if !start.is_finite() || model.body.touches(&start, &world) {
            return fail(
                NbvStatus::InvalidArgument,
                format!("start {start:?} is not finite or collides with the world"),
            );
        }
        let mut variation = if deterministic {
            Variation::off()
        } else {
            Variation::default()
        };
        if !odometry_drift {
            // Each source draws from its own stream: the others are unchanged.
            variation.odometry_scale_sigma = 0.0;
            variation.odometry_heading_sigma_deg_per_m = 0.0;
        }
        let camera = CameraModel::default();
        let RunDraws {
            offset,
            odometry,
            actuation,
            stereo,
        } = variation.draws(
            seed,
            RangeAwareMapper::default().resolution_m,
            start,
            camera.focal_px(),
        );
        out = Box::into_raw(Box::new(NbvSimHandle {
            world: world.translated(offset.0, offset.1).without_edge(),
            offset,
            model,
            sensor: Sensor::new(
                &camera,
                noise,
                nbv_core::rrt::rng_for(seed, NOISE_STREAM),
                Some(stereo),
                1,
            ),
            robot: Robot::new(odometry.estimate),
            odometry,
            actuation,
            cloud: Vec::new(),
        }));
        NbvStatus::Ok
    });
    out
}

/// Destroys a simulation (NULL is ignored).
///
/// # Safety
/// `h` must be NULL or a handle from nbv_sim_new(), not used afterwards.
#[no_mangle]
pub unsafe extern "C" fn nbv_sim_free(h: *mut NbvSimHandle) {
    // SAFETY: forwarded from the caller.
    unsafe { free_handle(h) }
}

/// # Safety
/// `h` must be NULL or a live handle used by this thread only.
unsafe fn sim<'a>(h: *mut NbvSimHandle) -> Result<&'a mut NbvSimHandle, NbvStatus> {
    // SAFETY: forwarded from the caller.
    unsafe { handle_mut(h, "sim") }
}

/// Advances the robot by `dt_s` under the velocity command (`v_mps`
/// forward, `w_rps` counter-clockwise) as the wheels carry it out (the
/// run's actuation noise), within the robot's speed and acceleration
/// limits; a step into a box is not taken (the robot may still turn on the
/// spot). Writes the pose the robot's odometry estimates (in the map
/// frame; what it publishes) and its velocities.
///
/// # Safety
/// `h` a live handle; `pose`, `v_out`, `w_out` writable.
#[no_mangle]
pub unsafe extern "C" fn nbv_sim_step(
    h: *mut NbvSimHandle,
    v_mps: f64,
    w_rps: f64,
    dt_s: f64,
    pose: *mut NbvPose,
    v_out: *mut f64,
    w_out: *mut f64,
) -> NbvStatus {
    guarded(|| {
        // SAFETY: forwarded from the caller.
        let h = match unsafe { sim(h) } {
            Ok(h) => h,
            Err(s) => return s,
        };
        if !(v_mps.is_finite() && w_rps.is_finite() && dt_s.is_finite() && dt_s >= 0.0) {
            return fail(
                NbvStatus::InvalidArgument,
                format!("command ({v_mps}, {w_rps}) over {dt_s} s is not finite"),
            );
        }
        // SAFETY: the caller passes writable pointers or NULL.
        let (Some(pose), Some(v_out), Some(w_out)) =
            (unsafe { (pose.as_mut(), v_out.as_mut(), w_out.as_mut()) })
        else {
            return fail(NbvStatus::InvalidArgument, "null output pointer");
        };
        if dt_s > 0.0 {
            let before = h.robot.pose;
            let command = h.actuation.apply((v_mps, w_rps));
            h.robot.step(command, dt_s, &h.model, &h.world);
            h.odometry.update(&before, &h.robot.pose);
        }
        let p = h.odometry.estimate;
        *pose = NbvPose {
            x: p.x,
            y: p.y,
            yaw: p.yaw,
        };
        *v_out = h.robot.v;
        *w_out = h.robot.w;
        NbvStatus::Ok
    })
}

/// Renders one depth frame at the robot's pose, applies the noise model and
/// writes its points (every `stride`-th pixel in both directions) in the
/// camera frame, x y z interleaved: `*xyz` holds `3 * *count` floats, valid
/// until the next call on the handle.
///
/// # Safety
/// `h` a live handle; `xyz`, `count` writable.
#[no_mangle]
pub unsafe extern "C" fn nbv_sim_cloud(
    h: *mut NbvSimHandle,
    stride: usize,
    xyz: *mut *const f32,
    count: *mut usize,
) -> NbvStatus {
    guarded(|| {
        // SAFETY: forwarded from the caller.
        let h = match unsafe { sim(h) } {
            Ok(h) => h,
            Err(s) => return s,
        };
        // SAFETY: the caller passes writable pointers or NULL.
        let (Some(xyz), Some(count)) = (unsafe { (xyz.as_mut(), count.as_mut()) }) else {
            return fail(NbvStatus::InvalidArgument, "null output pointer");
        };
        if stride == 0 {
            return fail(NbvStatus::InvalidArgument, "stride must be at least 1");
        }
        h.sensor.set_stride(stride);
        h.sensor.frame(&h.world, &h.robot.pose);
        let points = h.sensor.cloud_in_camera();
        h.cloud = points.into_iter().flatten().collect();
        *xyz = h.cloud.as_ptr();
        *count = h.cloud.len() / 3;
        NbvStatus::Ok
    })
}

/// The camera's placement and intrinsics.
///
/// # Safety
/// `h` a live handle; `camera` writable.
#[no_mangle]
pub unsafe extern "C" fn nbv_sim_camera(
    h: *mut NbvSimHandle,
    camera: *mut NbvSimCamera,
) -> NbvStatus {
    guarded(|| {
        // SAFETY: forwarded from the caller.
        let h = match unsafe { sim(h) } {
            Ok(h) => h,
            Err(s) => return s,
        };
        // SAFETY: the caller passes a writable pointer or NULL.
        let Some(camera) = (unsafe { camera.as_mut() }) else {
            return fail(NbvStatus::InvalidArgument, "null output pointer");
        };
        let m = &h.sensor.renderer().model;
        *camera = NbvSimCamera {
            height_m: m.height_m,
            hfov_deg: m.hfov_deg,
            width_px: m.width_px,
            height_px: m.height_px,
        };
        NbvStatus::Ok
    })
}

/// How many steps were refused so far because the robot's body would have
/// touched a box (a simulated bumper; the world's bounds are no wall here).
///
/// # Safety
/// `h` a live handle; `count` writable.
#[no_mangle]
pub unsafe extern "C" fn nbv_sim_contacts(h: *mut NbvSimHandle, count: *mut u64) -> NbvStatus {
    guarded(|| {
        // SAFETY: forwarded from the caller.
        let h = match unsafe { sim(h) } {
            Ok(h) => h,
            Err(s) => return s,
        };
        // SAFETY: the caller passes a writable pointer or NULL.
        let Some(count) = (unsafe { count.as_mut() }) else {
            return fail(NbvStatus::InvalidArgument, "null output pointer");
        };
        *count = h.robot.contacts;
        NbvStatus::Ok
    })
}

/// The run's offset of the world against the map grid (m): a point of the
/// world file at (x, y) lies at (x + dx, y + dy) in the map frame.
///
/// # Safety
/// `h` a live handle; `offset` writable.
#[no_mangle]
pub unsafe extern "C" fn nbv_sim_offset(h: *mut NbvSimHandle, offset: *mut NbvPoint) -> NbvStatus {
    guarded(|| {
        // SAFETY: forwarded from the caller.
        let h = match unsafe { sim(h) } {
            Ok(h) => h,
            Err(s) => return s,
        };
        // SAFETY: the caller passes a writable pointer or NULL.
        let Some(offset) = (unsafe { offset.as_mut() }) else {
            return fail(NbvStatus::InvalidArgument, "null output pointer");
        };
        *offset = NbvPoint {
            x: h.offset.0,
            y: h.offset.1,
        };
        NbvStatus::Ok
    })
}

/// The world's goal centre (in the map frame) and radius.
///
/// # Safety
/// `h` a live handle; `goal`, `radius_m` writable.
#[no_mangle]
pub unsafe extern "C" fn nbv_sim_goal(
    h: *mut NbvSimHandle,
    goal: *mut NbvPoint,
    radius_m: *mut f64,
) -> NbvStatus {
    guarded(|| {
        // SAFETY: forwarded from the caller.
        let h = match unsafe { sim(h) } {
            Ok(h) => h,
            Err(s) => return s,
        };
        // SAFETY: the caller passes writable pointers or NULL.
        match unsafe { (goal.as_mut(), radius_m.as_mut()) } {
            (Some(g), Some(r)) => {
                *g = NbvPoint {
                    x: h.world.goal.0,
                    y: h.world.goal.1,
                };
                *r = h.world.goal_radius_m;
                NbvStatus::Ok
            }
            _ => fail(NbvStatus::InvalidArgument, "null output pointer"),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drives_sees_and_refuses_bad_input() {
        unsafe {
            let start = NbvPose {
                x: 3.0,
                y: -6.0,
                yaw: std::f64::consts::FRAC_PI_2,
            };
            assert!(
                nbv_sim_new(c"open".as_ptr(), c"loud".as_ptr(), 1, start, true, true).is_null()
            );
            assert!(
                nbv_sim_new(c"nowhere".as_ptr(), c"low".as_ptr(), 1, start, true, true).is_null()
            );
            // Deterministic: exact kinematics, the world half a 0.25 m cell off.
            let h = nbv_sim_new(c"open".as_ptr(), c"high".as_ptr(), 1, start, true, true);
            assert!(!h.is_null());
            let mut off = NbvPoint::default();
            assert_eq!(nbv_sim_offset(h, &mut off), NbvStatus::Ok);
            assert_eq!((off.x, off.y), (0.125, 0.125));
            let (mut p, mut v, mut w) = (NbvPose::default(), 0.0, 0.0);
            for _ in 0..40 {
                assert_eq!(
                    nbv_sim_step(h, 0.5, 0.0, 0.05, &mut p, &mut v, &mut w),
                    NbvStatus::Ok
                );
            }
            // Two seconds at up to 0.5 m/s, accelerating at 1.5 m/s².
            assert!(
                p.y > -6.0 + 0.125 + 0.7 && p.y < -6.0 + 0.125 + 1.0,
                "{p:?}"
            );
            assert_eq!(p.x, 3.125);
            assert!((v - 0.5).abs() < 1e-9);
            assert_eq!(
                nbv_sim_step(h, f64::NAN, 0.0, 0.05, &mut p, &mut v, &mut w),
                NbvStatus::InvalidArgument
            );
            let (mut xyz, mut n) = (std::ptr::null(), 0usize);
            assert_eq!(nbv_sim_cloud(h, 4, &mut xyz, &mut n), NbvStatus::Ok);
            assert_eq!(n, (672 / 4) * (376 / 4));
            let pts = std::slice::from_raw_parts(xyz, 3 * n);
            // Camera frame: everything in front of the camera, the ground
            // about 0.4 m below it.
            assert!(pts.chunks(3).all(|q| q[0] > 0.0));
            assert!(pts.chunks(3).any(|q| (q[2] + 0.4).abs() < 0.05));
            assert_eq!(
                nbv_sim_cloud(h, 0, &mut xyz, &mut n),
                NbvStatus::InvalidArgument
            );
            let mut cam = NbvSimCamera::default();
            assert_eq!(nbv_sim_camera(h, &mut cam), NbvStatus::Ok);
            assert_eq!((cam.width_px, cam.height_px), (672, 376));
            let (mut g, mut r) = (NbvPoint::default(), 0.0);
            assert_eq!(nbv_sim_goal(h, &mut g, &mut r), NbvStatus::Ok);
            assert_eq!((g.x, g.y), (1.125, 1.125));
            let mut contacts = u64::MAX;
            assert_eq!(nbv_sim_contacts(h, &mut contacts), NbvStatus::Ok);
            assert_eq!(contacts, 0, "the way north is free");
            assert_eq!(
                nbv_sim_contacts(h, std::ptr::null_mut()),
                NbvStatus::InvalidArgument
            );
            nbv_sim_free(h);
            nbv_sim_free(std::ptr::null_mut());
        }
    }

    #[test]
    fn the_jackals_rectangle_stops_at_a_box_and_drives_on_past_the_worlds_edge() {
        unsafe {
            let (mut p, mut v, mut w) = (NbvPose::default(), 0.0, 0.0);
            let mut contacts = 0;
            // Facing the Open world's box [3, 3.5] × [-2, -1.5] from 0.8 m south.
            let start = NbvPose {
                x: 3.25,
                y: -2.8,
                yaw: std::f64::consts::FRAC_PI_2,
            };
            let h = nbv_sim_new(c"open".as_ptr(), c"none".as_ptr(), 1, start, true, true);
            assert!(!h.is_null());
            for _ in 0..60 {
                nbv_sim_step(h, 0.5, 0.0, 0.05, &mut p, &mut v, &mut w);
            }
            // The front edge (0.255 m ahead) stops short of the box's face
            // (moved with the world by half a cell): a disc of the
            // inscribed radius would have gone 0.04 m further.
            let face = -2.0 + 0.125 - 0.255;
            assert!(p.y < face && p.y > face - 0.05, "{p:?}");
            assert_eq!(nbv_sim_contacts(h, &mut contacts), NbvStatus::Ok);
            assert!(contacts > 10, "{contacts}");
            nbv_sim_free(h);
            // Facing the world's southern bound (y = -8), 0.5 m from it: the
            // camera sees ground beyond it, the mapper maps it free, and the
            // robot drives on.
            let start = NbvPose {
                x: 3.0,
                y: -7.5,
                yaw: -std::f64::consts::FRAC_PI_2,
            };
            let h = nbv_sim_new(c"open".as_ptr(), c"none".as_ptr(), 1, start, true, true);
            assert!(!h.is_null());
            for _ in 0..40 {
                nbv_sim_step(h, 0.5, 0.0, 0.05, &mut p, &mut v, &mut w);
            }
            assert!(p.y < -8.0 - 0.3, "{p:?}");
            assert_eq!(nbv_sim_contacts(h, &mut contacts), NbvStatus::Ok);
            assert_eq!(contacts, 0);
            nbv_sim_free(h);
        }
    }

    /// What one handle drove and saw: its offset, its poses (and speeds)
    /// and its first clouds.
    unsafe fn drive(
        seed: u64,
        deterministic: bool,
        drift: bool,
    ) -> (NbvPoint, Vec<NbvPose>, Vec<f32>) {
        let start = NbvPose {
            x: 3.0,
            y: -6.0,
            yaw: std::f64::consts::FRAC_PI_2,
        };
        unsafe {
            let h = nbv_sim_new(
                c"open".as_ptr(),
                c"high".as_ptr(),
                seed,
                start,
                deterministic,
                drift,
            );
            assert!(!h.is_null());
            let mut off = NbvPoint::default();
            assert_eq!(nbv_sim_offset(h, &mut off), NbvStatus::Ok);
            let (mut poses, mut clouds) = (Vec::new(), Vec::new());
            for k in 0..60 {
                let (mut p, mut v, mut w) = (NbvPose::default(), 0.0, 0.0);
                nbv_sim_step(h, 0.3, 0.3, 0.05, &mut p, &mut v, &mut w);
                // The speeds as the wheels carried the command out.
                poses.push(p);
                poses.push(NbvPose {
                    x: v,
                    y: w,
                    yaw: 0.0,
                });
                if k % 20 == 0 {
                    let (mut xyz, mut n) = (std::ptr::null(), 0usize);
                    assert_eq!(nbv_sim_cloud(h, 8, &mut xyz, &mut n), NbvStatus::Ok);
                    clouds.extend_from_slice(std::slice::from_raw_parts(xyz, 3 * n));
                }
            }
            nbv_sim_free(h);
            (off, poses, clouds)
        }
    }

    #[test]
    fn a_seed_draws_the_run_an_episode_of_that_seed_draws() {
        use nbv_sim::episode::{self, EpisodeConfig, PlannerKind};
        let (off, poses, clouds) = unsafe { drive(11, false, true) };
        // The episode of the same seed moves the world by the same offset.
        let mut cfg = EpisodeConfig::new(
            World::open(),
            PlannerKind::B35,
            "high",
            Pose2::new(3.0, -6.0, std::f64::consts::FRAC_PI_2),
            11,
        )
        .unwrap();
        cfg.timeout_s = 0.5;
        let (result, _) = episode::run(&cfg).unwrap();
        assert_eq!(result.grid_offset_m, [off.x, off.y]);
        assert_ne!((off.x, off.y), (0.125, 0.125));
        // One seed, one run; another seed, another; deterministic, none of
        // the variation (no odometry drift, actuation or stereo noise).
        let again = unsafe { drive(11, false, true) };
        assert_eq!((again.0.x, again.0.y), (off.x, off.y));
        assert_eq!(again.1, poses);
        assert_eq!(again.2, clouds);
        let other = unsafe { drive(12, false, true) };
        assert_ne!(other.1, poses);
        assert_ne!(other.2, clouds);
        let (d_off, d_poses, _) = unsafe { drive(11, true, true) };
        assert_eq!((d_off.x, d_off.y), (0.125, 0.125));
        let (d_off2, d_poses2, _) = unsafe { drive(12, true, true) };
        assert_eq!((d_off2.x, d_off2.y), (0.125, 0.125));
        // Without actuation noise or odometry errors the seed no longer
        // changes where the robot believes it drove, or its speeds.
        assert_eq!(d_poses, d_poses2);
        assert_ne!(d_poses, poses);
        let speeds = |p: &[NbvPose]| p.last().map(|s| (s.x, s.y)).unwrap();
        assert_eq!(speeds(&d_poses), (0.3, 0.3));
        let (v, w) = speeds(&poses);
        assert!(v != 0.3 && (v - 0.3).abs() < 0.1 && w != 0.3, "{v} {w}");
        // Without the drift, the same wheels (the same speeds) and another
        // belief of where they went.
        let (_, localised, _) = unsafe { drive(11, false, false) };
        assert_ne!(localised, poses);
        let every_speed = |p: &[NbvPose]| {
            p.iter()
                .skip(1)
                .step_by(2)
                .map(|s| (s.x, s.y))
                .collect::<Vec<_>>()
        };
        assert_eq!(every_speed(&localised), every_speed(&poses));
    }
}
