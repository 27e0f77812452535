//! Seed corpora from the project's own maps and scenes:
//! `make_seeds OUT_DIR MAP.ot...` writes `OUT_DIR/<target>/<name>` for
//! every fuzz target: the `.ot` files as they are (ot_reader), as message
//! fields (octomap_message, c_abi with poses in front), and the core's
//! ASCII scenes as planner inputs.

use nbv_core::scenes;
use nbv_core::OccupancyMap;
use nbv_octomap::io::parse_ot;
use std::path::Path;

fn write(dir: &Path, target: &str, name: &str, bytes: &[u8]) {
    let d = dir.join(target);
    std::fs::create_dir_all(&d).expect("creating the corpus directory");
    std::fs::write(d.join(name), bytes).expect("writing a seed");
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some((out, maps)) = args.split_first() else {
        eprintln!("usage: make_seeds OUT_DIR MAP.ot...");
        std::process::exit(2);
    };
    let out = Path::new(out);
    for m in maps {
        let bytes = std::fs::read(m).expect("reading a map");
        let name = Path::new(m)
            .file_stem()
            .unwrap()
            .to_string_lossy()
            .into_owned();
        write(out, "ot_reader", &name, &bytes);
        let (header, data) = parse_ot(&bytes).expect("a valid .ot file");
        let msg = nbv_fuzz::encode_message(header.resolution, false, &header.id, data);
        write(out, "octomap_message", &name, &msg);
        // Start at the origin facing +x, goal 3 m ahead (0.25 m per unit).
        let mut abi = vec![0u8, 0, 0, 0, 12, 0, 0];
        abi.extend_from_slice(&msg);
        write(out, "c_abi", &name, &abi);
    }
    let (grid, start, goal) = scenes::open_world_right_start();
    let g = grid.geometry();
    let cells: Vec<f32> = (0..g.len())
        .map(|i| {
            let (ix, iy) = g.coords(i);
            grid.occupancy(ix, iy).unwrap_or(f32::NAN)
        })
        .collect();
    let [x0, y0, x1, y1] = g.bounds();
    let frac = |x: f64, y: f64| ((x - x0) / (x1 - x0), (y - y0) / (y1 - y0));
    for (name, threshold) in [("open_nbv", false), ("open_threshold", true)] {
        let bytes = nbv_fuzz::encode_planner(
            g.width,
            g.height,
            &cells,
            frac(start.x, start.y),
            frac(goal.0, goal.1),
            threshold,
        );
        write(out, "planner", name, &bytes);
    }
}
