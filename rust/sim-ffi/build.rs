//! Generates `nbv_sim_ffi.h` with cbindgen: into `$NBV_FFI_HEADER_DIR`
//! when set (CMake sets it to its include folder), and always into OUT_DIR.

use std::env;
use std::path::PathBuf;

fn main() {
    println!("cargo:rerun-if-changed=src/lib.rs");
    println!("cargo:rerun-if-changed=cbindgen.toml");
    println!("cargo:rerun-if-env-changed=NBV_FFI_HEADER_DIR");
    let crate_dir = PathBuf::from(env::var("CARGO_MANIFEST_DIR").expect("set by cargo"));
    let config = cbindgen::Config::from_file(crate_dir.join("cbindgen.toml"))
        .expect("cbindgen.toml is valid");
    let bindings = cbindgen::Builder::new()
        .with_crate(&crate_dir)
        .with_config(config)
        .generate()
        .expect("cbindgen could not read rust/sim-ffi/src/lib.rs");
    let out = PathBuf::from(env::var("OUT_DIR").expect("set by cargo"));
    bindings.write_to_file(out.join("nbv_sim_ffi.h"));
    if let Ok(dir) = env::var("NBV_FFI_HEADER_DIR") {
        let dir = PathBuf::from(dir);
        std::fs::create_dir_all(&dir).expect("creating NBV_FFI_HEADER_DIR");
        bindings.write_to_file(dir.join("nbv_sim_ffi.h"));
    }
}
