//! `activepi regress [--update]`: reruns the CI-scale suite and compares it with the files stored
//! under `results/ci/` to 1e-9 relative; `--update` regenerates them.

use std::path::{Path, PathBuf};

use clap::Args;

use super::CliError;
use activepi::experiments::runs::regression::{check, update, TOLERANCE};
use activepi::experiments::standard;
use activepi::report::diff::render;

/// `activepi regress`.
#[derive(Debug, Args)]
pub struct RegressArgs {
    /// Rewrite the stored files from this run instead of comparing.
    #[arg(long)]
    update: bool,
    /// Directory of the stored CI-scale results (default: `results/ci` under the current
    /// directory, else under the source tree this binary was built from).
    #[arg(long, visible_alias = "dir", value_name = "DIR")]
    results: Option<PathBuf>,
}

/// The stored results `regress` compares with: `--results`, else `results/ci` here, else in the
/// source tree the binary was built from.
fn results_dir(given: Option<PathBuf>, update: bool) -> Result<PathBuf, CliError> {
    if let Some(dir) = given {
        if !update && !dir.is_dir() {
            return Err(CliError::Invalid(format!(
                "invalid value for `--results`: {} is not a directory of stored CI-scale results",
                dir.display()
            )));
        }
        return Ok(dir);
    }
    let here = PathBuf::from("results/ci");
    let source = Path::new(env!("CARGO_MANIFEST_DIR")).join("results/ci");
    [here.clone(), source].into_iter().find(|d| d.is_dir()).or(update.then_some(here)).ok_or_else(|| {
        CliError::Invalid(format!(
            "invalid value for `--results`: none given and no results/ci here ({}) or in the source tree; run from the repository root or give --results DIR",
            std::env::current_dir().map(|d| d.display().to_string()).unwrap_or_default()
        ))
    })
}

/// Runs `activepi regress`.
pub fn run(args: RegressArgs) -> Result<(), CliError> {
    let dir = results_dir(args.results, args.update)?;
    let runs = standard::registry().ci_runs()?;
    if args.update {
        update(&dir, &runs).map_err(|e| CliError::Failed(format!("cannot write {}: {e}", dir.display())))?;
        eprintln!("regress: stored {} CI-scale runs under {}", runs.len(), dir.display());
        return Ok(());
    }
    let differences = check(&dir, &runs).map_err(|e| CliError::Failed(e.to_string()))?;
    if differences.is_empty() {
        eprintln!("regress: {} CI-scale runs match {} to {TOLERANCE:e} relative", runs.len(), dir.display());
        return Ok(());
    }
    Err(CliError::Failed(format!(
        "{} values moved beyond {TOLERANCE:e} relative:\n{}regenerate the stored files with `activepi regress --update` (or `make results`) if the change is intended",
        differences.len(),
        render(&differences, 40)
    )))
}
