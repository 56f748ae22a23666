//! The CI-scale suite: small, fixed-seed runs of every registered experiment (each its
//! [`Protocol::ci_config`]) whose result files are stored under `results/ci/NAME/` and compared to
//! 1e-9 relative on every test run (`activepi regress`; `activepi regress --update` regenerates
//! them). The registry runs the suite ([`crate::experiments::runs::registry::Registry::ci_runs`]).

use std::path::Path;

use crate::experiments::config::checked::Checked;
use crate::experiments::error::ExperimentError;
use crate::experiments::results::file::ResultFile;
use crate::experiments::runs::protocol::{self, Protocol};
use crate::experiments::runs::store::NoStore;
use crate::experiments::{Experiment, RunOutput};
use crate::report::diff::{compare_json, compare_tables, Difference};
use crate::report::error::ReportError;
use crate::report::files::{OutputDir, Table};
use crate::report::progress::Progress;

/// Relative tolerance of the comparison.
pub const TOLERANCE: f64 = 1e-9;

/// One CI-scale experiment: its directory name under `results/ci/`, its resolved configuration
/// (TOML) and its result files.
pub struct CiRun {
    /// The experiment, whose name is the directory's.
    pub name: Experiment,
    /// The resolved configuration, as `config.toml`.
    pub config: String,
    /// The result files.
    pub output: RunOutput,
}

impl CiRun {
    /// The CI-scale run of `P`: its [`Protocol::ci_config`], every job, then its result files,
    /// with no store and no progress.
    pub fn of<P: Protocol>() -> Result<CiRun, ExperimentError> {
        let run = protocol::in_memory::<P>(&Checked::new(P::ci_config())?, &NoStore, |_| Progress::hidden())?;
        Ok(CiRun { name: P::EXPERIMENT, config: run.config_toml, output: run.output })
    }
}

/// Compares every CSV file of `runs`, and every number of its `summary.json`, with the stored
/// copy under `dir`.
pub fn check(dir: &Path, runs: &[CiRun]) -> Result<Vec<Difference>, ReportError> {
    let mut differences = Vec::new();
    for run in runs {
        for (name, contents) in run.output.files().iter().filter(|(n, _)| n.ends_with(".csv")) {
            let path = dir.join(run.name.name()).join(name);
            let stored = Table::read(&path)?;
            let what = format!("{}/{name}", run.name);
            let text = std::str::from_utf8(contents).map_err(|e| ReportError::table(what.clone(), e))?;
            let fresh = Table::parse(text).map_err(|e| ReportError::table(what.clone(), e))?;
            differences.extend(compare_tables(&what, &stored, &fresh, TOLERANCE));
        }
        let path = dir.join(run.name.name()).join(ResultFile::Summary.name());
        let text = std::fs::read_to_string(&path)
            .map_err(|e| ReportError::Read { path: path.clone(), source: std::sync::Arc::new(e) })?;
        let stored: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| ReportError::table(path.display().to_string(), e))?;
        let what = format!("{}/{}", run.name, ResultFile::Summary);
        differences.extend(compare_json(&what, &stored, &run.output.summary.json(), TOLERANCE));
    }
    Ok(differences)
}

/// Writes the suite's files, its summary (the experiment's part of `summary.json`, with no
/// timing, so it is deterministic) and each configuration under `dir`.
pub fn update(dir: &Path, runs: &[CiRun]) -> std::io::Result<()> {
    for run in runs {
        let out = OutputDir::create(&dir.join(run.name.name()))?;
        for (name, contents) in run.output.files() {
            out.write(name, contents)?;
        }
        let summary = serde_json::to_string_pretty(&run.output.summary.json()).map_err(std::io::Error::other)?;
        out.write(ResultFile::Summary.name(), format!("{summary}\n").as_bytes())?;
        out.write(ResultFile::Config.name(), run.config.as_bytes())?;
    }
    Ok(())
}
