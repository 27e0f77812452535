// The cbindgen step shared by the build scripts of both C ABIs (`include!`d
// by rust/ffi/build.rs and rust/sim-ffi/build.rs): generates the crate's
// header into OUT_DIR and, when set, into `$NBV_FFI_HEADER_DIR` (CMake sets it
// to its include folder).

fn generate_header(name: &str) {
    use std::env;
    use std::path::PathBuf;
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
        .expect("cbindgen could not read the crate's src/lib.rs");
    let out = PathBuf::from(env::var("OUT_DIR").expect("set by cargo"));
    bindings.write_to_file(out.join(name));
    if let Ok(dir) = env::var("NBV_FFI_HEADER_DIR") {
        let dir = PathBuf::from(dir);
        std::fs::create_dir_all(&dir).expect("creating NBV_FFI_HEADER_DIR");
        bindings.write_to_file(dir.join(name));
    }
}
