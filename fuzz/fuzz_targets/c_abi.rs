//! The C ABI as the plugin drives it: a handle, a map message, plans from
//! poses read off the bytes, and every read-back function. Nothing may
//! panic across the ABI (a caught panic is NBV_STATUS_INTERNAL, a bug).
#![no_main]

use libfuzzer_sys::fuzz_target;
use nbv_planner_ffi::*;
use std::ffi::CString;

fn pose(b: &[u8]) -> NbvPose {
    let f = |i: usize| f64::from(b.get(i).copied().unwrap_or(0) as i8) * 0.25;
    NbvPose {
        x: f(0),
        y: f(1),
        yaw: f(2),
    }
}

fuzz_target!(|bytes: &[u8]| {
    let Some((head, rest)) = bytes.split_at_checked(7) else {
        return;
    };
    let Some(m) = nbv_fuzz::decode_message(rest) else {
        return;
    };
    let kind = if head[0] & 1 == 0 {
        NbvPlannerKind::Nbv
    } else {
        NbvPlannerKind::Threshold
    };
    let params = CString::new("time_budget_ms = 50.0\n").unwrap();
    let id = CString::new(m.id.replace('\0', "")).unwrap();
    // SAFETY: a fresh handle, live until freed below; every buffer is
    // sized as passed.
    unsafe {
        let h = nbv_planner_new(kind, params.as_ptr());
        assert!(!h.is_null());
        let view = pose(&head[1..4]);
        let s = nbv_planner_set_map(
            h,
            id.as_ptr(),
            m.resolution,
            m.binary,
            m.data.as_ptr(),
            m.data.len(),
            1,
            if head[0] & 2 == 0 {
                &view
            } else {
                std::ptr::null()
            },
        );
        assert_ne!(s, NbvStatus::Internal);
        for _ in 0..2 {
            let st = nbv_planner_plan(h, pose(&head[1..4]), pose(&head[4..7]), head[0] & 4 != 0, 0.0);
            assert_ne!(
                st,
                NbvStatus::Internal,
                "{:?}",
                std::ffi::CStr::from_ptr(nbv_last_error())
            );
            let n = nbv_planner_plan_poses(h, std::ptr::null_mut(), 0);
            let mut poses = vec![
                NbvPose {
                    x: 0.0,
                    y: 0.0,
                    yaw: 0.0
                };
                n
            ];
            nbv_planner_plan_poses(h, poses.as_mut_ptr(), n);
            let _ = nbv_planner_stage(h);
            let _ = nbv_planner_reason(h);
            let mut cands = vec![
                NbvCandidate {
                    pose: poses.first().copied().unwrap_or(NbvPose {
                        x: 0.0,
                        y: 0.0,
                        yaw: 0.0
                    }),
                    j: 0.0,
                    j_h: 0.0,
                    j_d: 0.0
                };
                4
            ];
            nbv_planner_candidates(h, cands.as_mut_ptr(), cands.len());
            let mut res = 0.0;
            nbv_planner_cells(h, NbvCellClass::Obstacle, std::ptr::null_mut(), 0, &mut res);
        }
        nbv_planner_free(h);
    }
});
