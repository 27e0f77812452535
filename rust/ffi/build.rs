//! Generates `nbv_planner_ffi.h` with cbindgen (see header.rs).

include!("header.rs");

fn main() {
    println!("cargo:rerun-if-changed=header.rs");
    generate_header("nbv_planner_ffi.h");
}
