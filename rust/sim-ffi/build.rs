//! Generates `nbv_sim_ffi.h` with cbindgen (the planner ABI's header.rs).

include!("../ffi/header.rs");

fn main() {
    println!("cargo:rerun-if-changed=../ffi/header.rs");
    generate_header("nbv_sim_ffi.h");
}
