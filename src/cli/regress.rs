//! `activepi regress [--update]`: reruns the CI-scale suite and compares it with the files stored
//! under `results/ci/` to 1e-9 relative; `--update` regenerates them.

use std::path::PathBuf;

use clap::Args;

use super::CliError;
use crate::experiments::regression::{compare, run_suite, store, TOLERANCE};
use crate::report::compare::render;

/// `activepi regress`.
#[derive(Debug, Args)]
pub struct RegressArgs {
    /// Rewrite the stored files from this run instead of comparing.
    #[arg(long)]
    update: bool,
    /// Directory of the stored CI-scale results.
    #[arg(long, value_name = "DIR", default_value = "results/ci")]
    dir: PathBuf,
}

/// Runs `activepi regress`.
pub fn run(args: RegressArgs) -> Result<(), CliError> {
    let runs = run_suite();
    if args.update {
        store(&args.dir, &runs).map_err(|e| CliError::Failed(format!("cannot write {}: {e}", args.dir.display())))?;
        eprintln!("regress: stored {} CI-scale runs under {}", runs.len(), args.dir.display());
        return Ok(());
    }
    let differences = compare(&args.dir, &runs).map_err(CliError::Failed)?;
    if differences.is_empty() {
        eprintln!("regress: {} CI-scale runs match {} to {TOLERANCE:e} relative", runs.len(), args.dir.display());
        return Ok(());
    }
    Err(CliError::Failed(format!(
        "{} values moved beyond {TOLERANCE:e} relative:\n{}regenerate the stored files with `activepi regress --update` (or `make results`) if the change is intended",
        differences.len(),
        render(&differences, 40)
    )))
}
