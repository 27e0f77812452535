//! Raw bindings to `wrapper/nbv_octomap.h`, a thin C interface over
//! OctoMap's `OcTree`. Use the safe `nbv-octomap` crate instead.
#![allow(non_camel_case_types, non_upper_case_globals, non_snake_case)]

include!(concat!(env!("OUT_DIR"), "/bindings.rs"));
