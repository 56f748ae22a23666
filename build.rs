//! Finds Debian's Open Dynamics Engine, generates its raw bindings and links it (docs/batting-scene.md §3).
//!
//! The ladder: `ODE_INCLUDE_DIR` and `ODE_LIB_DIR` together override the search (required, and the
//! only way, when `ODE_NO_PKG_CONFIG` is set) → pkg-config probe (ODE ≥ 0.16, double precision)
//! → one clear line naming the Debian packages to install. Without the `physics` feature there is
//! nothing to find: the learning core needs no system package.

#[cfg(feature = "physics")]
use std::{env, path::PathBuf};

#[cfg(feature = "physics")]
const INSTALL_HINT: &str =
    "install the Debian packages with `apt-get install -y libode-dev libclang-dev pkg-config libfontconfig1-dev libfreetype-dev` (or run `make deps`)";

#[cfg(feature = "physics")]
fn fail(what: &str) -> ! {
    eprintln!("error: {what}; {INSTALL_HINT}");
    panic!("{what}; {INSTALL_HINT}");
}

fn main() {
    #[cfg(feature = "physics")]
    bind_ode();
}

/// Finds ODE, links it and writes its bindings to `OUT_DIR/ode_bindings.rs`.
#[cfg(feature = "physics")]
fn bind_ode() {
    println!("cargo:rerun-if-changed=ode-wrapper/wrapper.h");
    println!("cargo:rerun-if-changed=ode-wrapper/handlers.c");
    println!("cargo:rerun-if-env-changed=ODE_INCLUDE_DIR");
    println!("cargo:rerun-if-env-changed=ODE_LIB_DIR");
    println!("cargo:rerun-if-env-changed=ODE_NO_PKG_CONFIG");

    let no_pkg_config = env::var_os("ODE_NO_PKG_CONFIG").is_some();
    let include_paths: Vec<PathBuf> = match (env::var_os("ODE_INCLUDE_DIR"), env::var_os("ODE_LIB_DIR")) {
        (Some(inc), Some(lib)) => {
            println!("cargo:rustc-link-search=native={}", PathBuf::from(lib).display());
            println!("cargo:rustc-link-lib=dylib=ode");
            vec![PathBuf::from(inc)]
        }
        _ if no_pkg_config => fail(
            "ODE_NO_PKG_CONFIG is set, so ODE_INCLUDE_DIR and ODE_LIB_DIR must both name ODE's headers and library",
        ),
        _ => {
            let lib = pkg_config::Config::new()
                .atleast_version("0.16")
                .probe("ode")
                .unwrap_or_else(|e| fail(&format!("ODE >= 0.16 not found by pkg-config ({e})")));
            let precision = pkg_config::get_variable("ode", "precision").unwrap_or_default();
            if precision != "dDOUBLE" {
                fail(&format!("ODE is built with precision `{precision}`, activepi needs dDOUBLE"));
            }
            lib.include_paths
        }
    };

    let mut builder = bindgen::Builder::default()
        .header("ode-wrapper/wrapper.h")
        .clang_arg("-DdDOUBLE")
        .allowlist_function("d[A-Z].*")
        .allowlist_type("d[A-Zx].*")
        .allowlist_var("d[A-Z].*")
        .prepend_enum_name(false)
        .derive_default(true)
        .layout_tests(false)
        .parse_callbacks(Box::new(bindgen::CargoCallbacks::new()));
    for path in &include_paths {
        builder = builder.clang_arg(format!("-I{}", path.display()));
    }
    let bindings = std::panic::catch_unwind(std::panic::AssertUnwindSafe(move || builder.generate()))
        .unwrap_or_else(|_| fail("bindgen could not run (is libclang installed?)"))
        .unwrap_or_else(|e| fail(&format!("bindgen failed on ode/ode.h ({e})")));
    let out = PathBuf::from(env::var("OUT_DIR").expect("cargo sets OUT_DIR")).join("ode_bindings.rs");
    bindings.write_to_file(&out).unwrap_or_else(|e| fail(&format!("cannot write {} ({e})", out.display())));
    // ODE's handlers take a va_list: they are formatted in C and reported to Rust.
    let mut handlers = cc::Build::new();
    handlers.file("ode-wrapper/handlers.c").define("dDOUBLE", None).warnings(true);
    for path in &include_paths {
        handlers.include(path);
    }
    handlers.compile("activepi_ode_handlers");
}
