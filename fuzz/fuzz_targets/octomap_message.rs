//! The octomap message reader (what the plugin gets from octomap_server):
//! any fields give a tree or an error, and a tree gives a planning grid or
//! an error.
#![no_main]

use libfuzzer_sys::fuzz_target;
use nbv_octomap::grid::extract;
use nbv_octomap::{GridExtraction, OcTree};

fuzz_target!(|bytes: &[u8]| {
    let Some(m) = nbv_fuzz::decode_message(bytes) else {
        return;
    };
    if let Ok(tree) = OcTree::from_message(&m.id, m.resolution, m.binary, m.data, None) {
        let cfg = GridExtraction::default();
        let (lo, hi) = tree.bounds();
        if let Ok(window) = cfg.window_around(&[(lo[0], lo[1]), (hi[0], hi[1])]) {
            let _ = extract(&tree, window, &cfg);
        }
    }
});
