//! The code that made a result (docs/choices.md §4 "provenance"): the commit and whether the
//! sources differed from it, and the numerical path of the fits with its linear-algebra crates,
//! recorded in every `manifest.json` and `summary.json`. A result that disagrees with today's code
//! can be traced to the code that made it.

use serde::{Deserialize, Serialize};

use crate::learning::least_squares::NUMERICAL_PATH;

/// The build of activepi that wrote a result.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Provenance {
    /// The git commit the binary was built from (`unknown` outside a checkout).
    pub commit: String,
    /// Whether the sources (`src`, `build.rs`, `ode-wrapper`, `Cargo.toml`, `Cargo.lock`) differed
    /// from that commit; `None` when that could not be told.
    pub dirty: Option<bool>,
    /// How the fits are computed.
    pub numerical_path: NumericalPath,
}

/// The solver and the crates that compute it.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct NumericalPath {
    /// The factorisations of the fits.
    pub solver: String,
    /// The linear-algebra crates and their versions.
    pub linear_algebra: String,
}

impl Provenance {
    /// This binary's provenance, as its build recorded it.
    pub fn of_this_build() -> Self {
        Provenance {
            commit: env!("ACTIVEPI_COMMIT").to_string(),
            dirty: match env!("ACTIVEPI_DIRTY") {
                "true" => Some(true),
                "false" => Some(false),
                _ => None,
            },
            numerical_path: NumericalPath {
                solver: NUMERICAL_PATH.to_string(),
                linear_algebra: env!("ACTIVEPI_LINEAR_ALGEBRA").to_string(),
            },
        }
    }

    /// One line for messages: the commit, marked when the tree was dirty.
    pub fn short(&self) -> String {
        let commit: String = self.commit.chars().take(12).collect();
        match self.dirty {
            Some(true) => format!("{commit} (dirty)"),
            Some(false) => commit,
            None => format!("{commit} (dirty: unknown)"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn this_build_names_its_commit_and_its_linear_algebra() {
        let p = Provenance::of_this_build();
        assert!(p.commit == "unknown" || (p.commit.len() == 40 && p.commit.chars().all(|c| c.is_ascii_hexdigit())));
        assert!(p.numerical_path.linear_algebra.starts_with("nalgebra 0."), "{}", p.numerical_path.linear_algebra);
        assert!(!p.numerical_path.linear_algebra.contains("unknown"));
        // The products take one portable kernel on every CPU (`.cargo/config.toml`).
        assert!(p.numerical_path.linear_algebra.ends_with("kernels sse2 only)"), "{}", p.numerical_path.linear_algebra);
        assert!(p.numerical_path.solver.contains("QR") && p.numerical_path.solver.contains("SVD"));
    }
}
