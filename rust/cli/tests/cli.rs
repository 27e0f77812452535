//! The `nbv` binary end to end: maps made with `nbv map` from the real
//! OctoMap library, then `nbv inspect` and `nbv plan` on them.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn nbv(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_nbv"))
        .args(args)
        .output()
        .expect("nbv runs")
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("nbv-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn make_map(path: &Path, world: &str, views: &[&str], extra: &[&str]) {
    let mut args = vec!["map", "--world", world, "--out", path.to_str().unwrap()];
    for v in views {
        args.push("--view");
        args.push(v);
    }
    args.extend_from_slice(extra);
    let out = nbv(&args);
    assert!(
        out.status.success(),
        "nbv map: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn plan(map: &Path, start: &str, goal: &str, extra: &[&str]) -> (i32, Value, String) {
    let mut args = vec![
        "plan",
        "--map",
        map.to_str().unwrap(),
        "--start",
        start,
        "--goal",
        goal,
    ];
    args.extend_from_slice(extra);
    let out = nbv(&args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let json = if out.stdout.is_empty() {
        Value::Null
    } else {
        serde_json::from_slice(&out.stdout).expect("stdout is JSON")
    };
    (out.status.code().unwrap_or(-1), json, stderr)
}

#[test]
fn the_open_world_from_the_right_gives_two_hypotheses_and_an_nbv() {
    let map = tmp("open_right.ot");
    make_map(&map, "open", &["3,-6,90"], &[]);
    let png = tmp("open_right.png");
    let (code, j, err) = plan(&map, "3,-6,90", "1,1", &["--png", png.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(j["status"], "ok");
    assert_eq!(j["stage"], 2);
    let hyps = j["hypotheses"].as_array().unwrap();
    assert_eq!(hyps.len(), 2);
    for h in hyps {
        assert!(h["length_m"].as_f64().unwrap() > 5.0);
        assert!(h["poses"][0].as_array().unwrap().len() == 2);
    }
    assert!(
        hyps[0]["unknown_cells"].as_u64().unwrap() + hyps[0]["uncertain_cells"].as_u64().unwrap()
            > 0
    );
    assert_eq!(j["nbv"]["pose"].as_array().unwrap().len(), 3);
    assert!(j["nbv"]["score"].as_f64().unwrap() > 0.0);
    assert!(j["candidates"].as_u64().unwrap() > 10);
    // The plan runs along the NBV segment, through the NBV pose, to the goal.
    let plan = j["plan"].as_array().unwrap();
    let segment = j["nbv"]["segment"].as_array().unwrap();
    assert_eq!(plan[..segment.len()], segment[..]);
    assert_eq!(*segment.last().unwrap(), j["nbv"]["pose"]);
    let last = plan.last().unwrap();
    assert_eq!((last[0].as_f64(), last[1].as_f64()), (Some(1.0), Some(1.0)));
    for k in [
        "snapshot",
        "hypotheses",
        "rrt",
        "objective",
        "relink",
        "total",
        "extract_grid",
    ] {
        assert!(j["timing_ms"][k].as_f64().is_some(), "timing {k}");
    }
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");

    let out = nbv(&["inspect", "--map", map.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success());
    assert!(
        text.contains("resolution: 0.25 m") && text.contains("cells:"),
        "{text}"
    );
}

#[test]
fn a_fully_known_free_scene_gives_one_hypothesis_and_no_nbv() {
    let map = tmp("empty.ot");
    make_map(
        &map,
        "empty",
        &["0,0,0", "0,0,90", "0,0,180", "0,0,270"],
        &[],
    );
    let (code, j, err) = plan(&map, "0,0,0", "2,0", &[]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(j["stage"], 3);
    assert_eq!(j["hypotheses"].as_array().unwrap().len(), 1);
    assert!(j["nbv"].is_null());
    assert_eq!(j["candidates"], 0);
    let plan = j["plan"].as_array().unwrap();
    let end = plan.last().unwrap();
    assert!((end[0].as_f64().unwrap() - 2.0).abs() < 0.5);
}

#[test]
fn bad_maps_and_requests_fail_cleanly() {
    let ot = tmp("bad_base.ot");
    make_map(&ot, "open", &["3,-6,90"], &[]);
    // A binary map.
    let bt = tmp("bad.bt");
    make_map(&bt, "open", &["3,-6,90"], &["--binary"]);
    let (code, j, err) = plan(&bt, "3,-6,90", "1,1", &[]);
    assert_eq!(code, 2);
    assert!(j.is_null(), "no JSON on stdout");
    assert!(
        err.contains("binary map") && err.contains("octomap_full"),
        "{err}"
    );
    // Truncated bytes.
    let bytes = std::fs::read(&ot).unwrap();
    let cut = tmp("cut.ot");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let (code, j, err) = plan(&cut, "3,-6,90", "1,1", &[]);
    assert_eq!(code, 2);
    assert!(j.is_null());
    assert!(err.contains("truncated"), "{err}");
    assert_eq!(
        err.lines().count(),
        1,
        "one line, nothing from OctoMap: {err}"
    );
    assert!(!err.contains("WARNING"));
    // A goal off the map window, NaN-like input, wrong parameters.
    let (code, _, err) = plan(&ot, "3,-6,90", "500,1", &[]);
    assert_eq!(code, 2, "{err}");
    let (code, _, _) = plan(&ot, "3,-6", "1,1", &[]);
    assert_eq!(code, 2);
    let (code, _, _) = plan(&ot, "nan,-6,90", "1,1", &[]);
    assert_eq!(code, 2);
    let params = tmp("bad.toml");
    std::fs::write(&params, "alpha = 3.0\n").unwrap();
    let (code, _, err) = plan(
        &ot,
        "3,-6,90",
        "1,1",
        &["--params", params.to_str().unwrap()],
    );
    assert_eq!(code, 2);
    assert!(err.contains("alpha"), "{err}");
    let missing = tmp("does-not-exist.ot");
    let (code, _, err) = plan(&missing, "3,-6,90", "1,1", &[]);
    assert_eq!(code, 2);
    assert!(err.contains("does-not-exist.ot"), "{err}");
}

#[test]
fn an_unreachable_goal_exits_3() {
    // The 1 m box at (−0.5, −1.5) seen from its four sides: its faces are
    // obstacles all round, so a goal inside it cannot be reached even with
    // unknown space free.
    let ot = tmp("unreach.ot");
    make_map(
        &ot,
        "open",
        &["-1,-4.5,90", "-1,-0.5,-90", "-3,-2.5,0", "1,-2.5,180"],
        &[],
    );
    for planner in ["nbv", "baseline"] {
        let (code, j, err) = plan(&ot, "-0.5,-3.5,90", "-0.5,-1.5", &["--planner", planner]);
        assert_eq!(code, 3, "{planner}: {err} {j}");
        assert_eq!(j["status"], "unreachable");
        assert!(j["plan"].as_array().unwrap().is_empty());
    }
}

#[test]
fn far_goals_name_the_window_and_huge_searches_end_within_the_default_budget() {
    let ot = tmp("bounds.ot");
    make_map(&ot, "open", &["3,-6,90"], &[]);
    // 70 m apart: more than the 60 m window.
    let (code, j, err) = plan(&ot, "3,-6,90", "3,64", &[]);
    assert_eq!(code, 2, "{err} {j}");
    assert!(err.contains("max_window_m"), "{err}");
    let (code, _, err) = plan(&ot, "3,-6,90", "3,64", &["--max-window", "90"]);
    assert_ne!(code, 2, "{err}");
    // The same setting from the params file's [grid] table, and an error
    // there names its key.
    let with_params = |toml: &str, goal: &str, extra: &[&str]| {
        let params = tmp("grid.toml");
        std::fs::write(&params, toml).unwrap();
        let mut args = vec!["--params", params.to_str().unwrap()];
        args.extend_from_slice(extra);
        plan(&ot, "3,-6,90", goal, &args)
    };
    let (code, _, err) = with_params("alpha = 0.5\n[grid]\nmax_window_m = 90.0\n", "3,64", &[]);
    assert_ne!(code, 2, "{err}");
    let (code, _, err) = with_params("[grid]\nmax_window = 90.0\n", "1,1", &[]);
    assert_eq!(code, 2);
    assert!(err.contains("max_window"), "{err}");
    // 10^5 candidates and relinking nodes: without a budget this ran for
    // tens of seconds; `nbv plan` bounds it by default and says so.
    let (code, j, err) = with_params(
        "num_candidates = 100000\nrelink_max_nodes = 100000\nrrt_tries_per_node = 1000\n",
        "1,1",
        &["--time-budget", "200"],
    );
    assert!(code == 0 || code == 4, "{err} {j}");
    if code == 0 {
        let cut = j["cut_short"].as_array().unwrap();
        assert!(!cut.is_empty(), "{j}");
    } else {
        assert_eq!(j["status"], "time_budget");
    }
}
