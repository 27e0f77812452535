// The cbindgen step shared by the build scripts of both C ABIs (`include!`d
// by rust/ffi/build.rs and rust/sim-ffi/build.rs): generates the crate's
// header into OUT_DIR and into `include/` beside the built libraries
// (`<target>/<profile>/include/`), where CMake copies it from after every
// cargo run. CMake copying it, rather than cargo writing it into CMake's
// tree, keeps the header there when that tree is cleaned and rebuilt at the
// same path: cargo, seeing nothing changed, would not write it again.

fn generate_header(name: &str) {
    use std::env;
    use std::path::PathBuf;
    // Every source file of the crate: the ABI spans its modules.
    println!("cargo:rerun-if-changed=src");
    println!("cargo:rerun-if-changed=cbindgen.toml");
    let crate_dir = PathBuf::from(env::var("CARGO_MANIFEST_DIR").expect("set by cargo"));
    let config = cbindgen::Config::from_file(crate_dir.join("cbindgen.toml"))
        .expect("cbindgen.toml is valid");
    // The crate's root file (cbindgen follows its `mod`s), not the crate:
    // with_crate runs `cargo metadata`, a cargo of its own that sees neither
    // the vendored sources of an offline build (`--config`) nor `--offline`.
    let bindings = cbindgen::Builder::new()
        .with_src(crate_dir.join("src").join("lib.rs"))
        .with_config(config)
        .generate()
        .expect("cbindgen could not read the crate's src/lib.rs");
    let out = PathBuf::from(env::var("OUT_DIR").expect("set by cargo"));
    bindings.write_to_file(out.join(name));
    // OUT_DIR is <target>/<profile>/build/<package>-<hash>/out.
    if let Some(profile) = out.ancestors().nth(3) {
        let dir = profile.join("include");
        std::fs::create_dir_all(&dir).expect("creating <target>/<profile>/include");
        bindings.write_to_file(dir.join(name));
    }
}
