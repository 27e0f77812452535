//! The octomap message reader (what the plugin gets from octomap_server):
//! any fields give a map or an error, and a map gives a planning grid or
//! an error. The node-stream reader the plugin uses and OctoMap's own tree
//! must agree: the same refusal, or the same grid bit for bit, walked and
//! copied from prepared columns alike.
#![no_main]

use libfuzzer_sys::fuzz_target;
use nbv_octomap::grid::extract;
use nbv_octomap::{FullMap, GridExtraction, OcTree};

fuzz_target!(|bytes: &[u8]| {
    let Some(m) = nbv_fuzz::decode_message(bytes) else {
        return;
    };
    let tree = OcTree::from_message(&m.id, m.resolution, m.binary, m.data, None);
    let map = FullMap::from_message(&m.id, m.resolution, m.binary, m.data, None);
    let (tree, mut map) = match (tree, map) {
        (Ok(t), Ok(s)) => (t, s),
        (Err(a), Err(b)) => {
            assert_eq!(a, b);
            return;
        }
        (a, b) => panic!("the readers disagree: {:?} / {:?}", a.err(), b.err()),
    };
    let cfg = GridExtraction::default();
    let (lo, hi) = tree.bounds();
    if let Ok(window) = cfg.window_around(&[(lo[0], lo[1]), (hi[0], hi[1])]) {
        let bits = |g: &nbv_octomap::PlanningGrid| -> Vec<u32> {
            g.cells().iter().map(|c| c.to_bits()).collect()
        };
        let a = extract(&tree, window, &cfg);
        let b = map.extract(window, &cfg);
        let _ = map.prepare(&cfg);
        let c = map.extract(window, &cfg);
        match (a, b, c) {
            (Ok(a), Ok(b), Ok(c)) => {
                assert_eq!(bits(&a), bits(&b));
                assert_eq!(bits(&a), bits(&c));
            }
            (Err(a), Err(b), Err(c)) => {
                assert_eq!(a, b);
                assert_eq!(a, c);
            }
            (a, b, c) => panic!("the extractions disagree: {a:?} / {b:?} / {c:?}"),
        }
    }
});
