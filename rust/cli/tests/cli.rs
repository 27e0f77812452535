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
        "read_map",
        "prepare_map",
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

/// A small world for whole experiments in a test: two start groups, a box
/// between them and the goal, episodes of a few seconds.
const SMALL_WORLD: &str = r#"
name = "small"
bounds = [-3.0, -2.0, 3.0, 6.0]
goal = [0.0, 4.0]
[[start]]
group = "left"
pose = [-1.0, 0.0, 90.0]
[[start]]
group = "right"
pose = [1.0, 0.0, 90.0]
[[box]]
min = [-0.6, 1.9, 0.0]
max = [0.6, 2.3, 1.0]
"#;

fn experiment(world: &Path, out: &Path, extra: &[&str]) {
    let mut args = vec![
        "experiment",
        "--world",
        world.to_str().unwrap(),
        "--noise",
        "low",
        "--runs",
        "2",
        "--planners",
        "nbv,b3.5",
        "--seed",
        "7",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = nbv(&args);
    assert!(
        o.status.success(),
        "nbv experiment {extra:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Every file under `dir`, by its path below it.
fn files(dir: &Path) -> std::collections::BTreeMap<PathBuf, Vec<u8>> {
    let mut out = std::collections::BTreeMap::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                todo.push(p);
            } else {
                out.insert(
                    p.strip_prefix(dir).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap(),
                );
            }
        }
    }
    out
}

#[test]
fn shards_merge_into_the_whole_runs_files_byte_for_byte() {
    let world = tmp("small.toml");
    std::fs::write(&world, SMALL_WORLD).unwrap();
    let whole = tmp("whole");
    experiment(&world, &whole, &[]);
    let shards: Vec<PathBuf> = (1..=3).map(|k| tmp(&format!("shard{k}"))).collect();
    for (k, dir) in shards.iter().enumerate() {
        let share = format!("{}/3", k + 1);
        experiment(&world, dir, &["--shard", &share, "--jobs", "1"]);
    }
    let merged = tmp("merged");
    let mut args = vec!["merge", "--out", merged.to_str().unwrap()];
    // In any order.
    for dir in shards.iter().rev() {
        args.push(dir.to_str().unwrap());
    }
    let o = nbv(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

    let (mut a, mut b) = (files(&whole), files(&merged));
    // The wall-clock measurements differ in every run: the same episodes,
    // in the same order, with other numbers.
    let keys = |bytes: Vec<u8>| -> Vec<(String, String, String, u64, u64)> {
        String::from_utf8(bytes)
            .unwrap()
            .lines()
            .map(|l| {
                let v: Value = serde_json::from_str(l).unwrap();
                assert!(v["wall"]["total_s"].as_f64().unwrap() > 0.0);
                (
                    v["noise"].to_string(),
                    v["group"].to_string(),
                    v["planner"].to_string(),
                    v["start_index"].as_u64().unwrap(),
                    v["seed"].as_u64().unwrap(),
                )
            })
            .collect()
    };
    let timings = Path::new("timings.jsonl");
    let (ta, tb) = (
        keys(a.remove(timings).unwrap()),
        keys(b.remove(timings).unwrap()),
    );
    assert_eq!(ta.len(), 2 * 2 * 2);
    assert_eq!(ta, tb);
    let names: Vec<&PathBuf> = a.keys().collect();
    assert_eq!(names, b.keys().collect::<Vec<_>>());
    // Two pictures per group and planner: the first run of each group.
    assert_eq!(
        names.iter().filter(|n| n.starts_with("episodes")).count(),
        4
    );
    for (name, bytes) in &a {
        assert!(
            &b[name] == bytes,
            "{} differs after the merge",
            name.display()
        );
    }
    // The table holds every episode: 2 starts × 2 runs per planner.
    let results: Value = serde_json::from_slice(&a[Path::new("results.json")]).unwrap();
    for row in results["rows"].as_array().unwrap() {
        let n: u64 = ["success", "unreachable", "failure"]
            .iter()
            .map(|k| row[k].as_u64().unwrap())
            .sum();
        assert_eq!(n, 2, "{row}");
    }

    // What a merge refuses, writing nothing.
    let refused = tmp("refused");
    let o = nbv(&[
        "merge",
        "--out",
        refused.to_str().unwrap(),
        shards[0].to_str().unwrap(),
        shards[2].to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("shard 2/3 is missing"));
    let o = nbv(&[
        "merge",
        "--out",
        refused.to_str().unwrap(),
        shards[0].to_str().unwrap(),
        shards[0].to_str().unwrap(),
        shards[1].to_str().unwrap(),
    ]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("shard 1/3 is given twice"));
    let o = nbv(&[
        "merge",
        "--out",
        refused.to_str().unwrap(),
        whole.to_str().unwrap(),
    ]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("not a shard's folder"));
    assert!(!refused.exists());
    for bad in ["0/3", "4/3", "3", "a/b"] {
        let o = nbv(&["experiment", "--shard", bad, "--quiet"]);
        assert_eq!(o.status.code(), Some(2), "--shard {bad}");
        assert!(String::from_utf8_lossy(&o.stderr).contains("is not K/N"));
    }
}

/// A reader that closes the pipe early (`nbv … | head`) ends `nbv` by
/// SIGPIPE, as it ends any filter, not by a panic on the next print.
#[cfg(unix)]
#[test]
fn a_closed_pipe_ends_the_program_without_a_panic() {
    use std::os::unix::process::ExitStatusExt;
    use std::process::Stdio;
    let png = tmp("closed-pipe.png");
    let mut child = Command::new(env!("CARGO_BIN_EXE_nbv"))
        .args(["world", "--world", "open", "--png", png.to_str().unwrap()])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("nbv runs");
    // The read end closes before nbv prints its line.
    drop(child.stdout.take());
    let out = child.wait_with_output().expect("nbv ends");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "nbv panicked: {stderr}");
    assert_eq!(
        out.status.signal(),
        Some(libc::SIGPIPE),
        "{:?}, {stderr}",
        out.status
    );
}
