//! Compiles the C++ wrapper against the system OctoMap and generates the
//! bindings of its C header.

use std::env;
use std::path::PathBuf;

fn main() {
    println!("cargo:rerun-if-changed=wrapper/nbv_octomap.h");
    println!("cargo:rerun-if-changed=wrapper/nbv_octomap.cpp");
    // Probe without emitting link lines yet: they must follow the wrapper's
    // own static library on the link line, or its OctoMap symbols stay
    // unresolved.
    let octomap = pkg_config::Config::new()
        .cargo_metadata(false)
        .probe("octomap")
        .unwrap_or_else(|e| {
            panic!("OctoMap not found through pkg-config ({e}); install it with: apt-get install liboctomap-dev")
        });
    let mut build = cc::Build::new();
    build
        .cpp(true)
        .file("wrapper/nbv_octomap.cpp")
        .flag_if_supported("-std=c++14");
    // OctoMap's templates are instantiated here: optimise even in debug
    // builds, or map insertion runs about three times slower.
    build.opt_level(2).debug(false).warnings(true);
    for p in &octomap.include_paths {
        build.include(p);
    }
    build.compile("nbv_octomap_wrapper");
    for p in &octomap.link_paths {
        println!("cargo:rustc-link-search=native={}", p.display());
    }
    for lib in &octomap.libs {
        println!("cargo:rustc-link-lib={lib}");
    }
    println!("cargo:rustc-link-lib=stdc++");

    let bindings = bindgen::Builder::default()
        .header("wrapper/nbv_octomap.h")
        .allowlist_function("nbv_.*")
        .allowlist_type("nbv_.*")
        .allowlist_var("NBV_.*")
        .derive_default(true)
        .generate()
        .expect("bindgen failed on wrapper/nbv_octomap.h (is libclang-dev installed?)");
    let out = PathBuf::from(env::var("OUT_DIR").expect("OUT_DIR is set by cargo"));
    bindings
        .write_to_file(out.join("bindings.rs"))
        .expect("writing bindings.rs");
}
