//! The `.ot` reader: any bytes give a tree or an error, never a panic,
//! and a tree that was read answers queries and writes back.
#![no_main]

use libfuzzer_sys::fuzz_target;
use nbv_octomap::OcTree;

fuzz_target!(|bytes: &[u8]| {
    if let Ok(mut tree) = OcTree::from_ot_bytes(bytes, None) {
        let _ = tree.leaf_count();
        let (lo, hi) = tree.bounds();
        let _ = tree.leaves_in_box(lo, hi);
        let _ = tree.full_data();
    }
});
