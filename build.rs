//! Finds Debian's Open Dynamics Engine, generates its raw bindings and links it (docs/batting-scene.md §3).
//!
//! The ladder: `ODE_INCLUDE_DIR` and `ODE_LIB_DIR` together override the search (required, and the
//! only way, when `ODE_NO_PKG_CONFIG` is set) → pkg-config probe (ODE ≥ 0.16, double precision)
//! → one clear line naming the Debian packages to install. Without the `physics` feature there is
//! nothing to find: the learning core needs no system package.

use std::process::Command;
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
    provenance();
    #[cfg(feature = "physics")]
    bind_ode();
}

/// The paths whose contents make the binary (a change in any makes the tree dirty).
const SOURCES: [&str; 5] = ["src", "build.rs", "ode-wrapper", "Cargo.toml", "Cargo.lock"];

/// Records the code the binary is built from (docs/choices.md §4 "provenance"): the commit, whether
/// the sources differed from it, and the versions of the linear-algebra crates, from git and
/// `Cargo.lock`. `ACTIVEPI_COMMIT` names the commit where there is no git checkout.
fn provenance() {
    let root = PathBuf::from(env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let git = |args: &[&str]| {
        Command::new("git")
            .arg("-C")
            .arg(&root)
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    println!("cargo:rerun-if-env-changed=ACTIVEPI_COMMIT");
    let commit = env::var("ACTIVEPI_COMMIT").ok().or_else(|| git(&["rev-parse", "HEAD"]));
    let mut status = vec!["status", "--porcelain", "--"];
    status.extend(SOURCES);
    let dirty = match (&commit, git(&status)) {
        (Some(_), Some(changes)) => {
            if changes.is_empty() {
                "false"
            } else {
                "true"
            }
        }
        _ => "unknown",
    };
    println!("cargo:rustc-env=ACTIVEPI_COMMIT={}", commit.as_deref().unwrap_or("unknown"));
    println!("cargo:rustc-env=ACTIVEPI_DIRTY={dirty}");
    for source in SOURCES {
        println!("cargo:rerun-if-changed={source}");
    }
    if let Some(dir) = git(&["rev-parse", "--git-common-dir"]) {
        let dir = root.join(dir);
        for name in ["HEAD", "index", "refs/heads", "packed-refs"] {
            if dir.join(name).exists() {
                println!("cargo:rerun-if-changed={}", dir.join(name).display());
            }
        }
    }
    if let Some(dir) = git(&["rev-parse", "--git-dir"]) {
        for name in ["HEAD", "index"] {
            if root.join(&dir).join(name).exists() {
                println!("cargo:rerun-if-changed={}", root.join(&dir).join(name).display());
            }
        }
    }
    let lock = std::fs::read_to_string(root.join("Cargo.lock")).unwrap_or_default();
    let version = |name: &str| {
        let entry = format!("name = \"{name}\"\nversion = \"");
        lock.find(&entry)
            .and_then(|i| lock[i + entry.len()..].split('"').next().map(str::to_string))
            .unwrap_or_else(|| "unknown".to_string())
    };
    // The matrix-product kernels matrixmultiply may take (`.cargo/config.toml` pins them).
    println!("cargo:rerun-if-env-changed=MMTEST_FEATURE");
    let kernels = match std::env::var("MMTEST_FEATURE") {
        Ok(features) if !features.is_empty() => format!("kernels {features} only"),
        _ => "kernels chosen at run time by the CPU".to_string(),
    };
    println!(
        "cargo:rustc-env=ACTIVEPI_LINEAR_ALGEBRA=nalgebra {} (matrixmultiply {}, {kernels})",
        version("nalgebra"),
        version("matrixmultiply")
    );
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
