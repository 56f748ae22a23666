//! The CI-scale suite: small, fixed-seed runs of every experiment whose result files are stored
//! under `results/ci/` and compared to 1e-9 relative on every test run (`activepi regress`;
//! `activepi regress --update` regenerates them).

use std::path::Path;

use super::api_runner::{NoStore, Shard};
use super::batting_fig6::Fig6Config;
use super::batting_sweep::{Axis, SweepConfig};
use super::chain_fig23::{self, Fig23Config};
use super::chain_fig4::Fig4Config;
use super::error::ExperimentError;
use super::protocol::{Fig4, Fig6, Protocol, Sweep};
use super::validate::Checked;
use super::RunOutput;
use crate::report::compare::{compare_json, compare_tables, Difference};
use crate::report::error::ReportError;
use crate::report::files::{OutputDir, Table};
use crate::report::progress::Progress;

/// Relative tolerance of the comparison.
pub const TOLERANCE: f64 = 1e-9;

/// One CI-scale experiment: its directory name under `results/ci/`, its resolved configuration
/// (TOML) and its result files.
pub struct CiRun {
    /// Directory name.
    pub name: &'static str,
    /// The resolved configuration, as `config.toml`.
    pub config: String,
    /// The result files.
    pub output: RunOutput,
}

fn toml_of<T: serde::Serialize>(cfg: &T) -> String {
    toml::to_string(cfg).expect("configurations serialise to TOML")
}

/// Runs the whole CI-scale suite (a few seconds of work on two cores).
pub fn run_suite() -> Result<Vec<CiRun>, ExperimentError> {
    let quiet = Progress::hidden();
    let mut fig23 = Fig23Config::default();
    (fig23.learning.seed, fig23.learning.trials) = (11, 10);
    let mut fig4 = Fig4Config::default();
    (fig4.learning.seed, fig4.learning.trials) = (12, 12);
    let mut fig6 = Fig6Config::default();
    (fig6.learning.seed, fig6.learning.trials, fig6.iteration.iterations) = (13, 8, 2);
    let mut base = Fig6Config::default();
    (base.learning.seed, base.learning.trials, base.iteration.iterations) = (14, 2, 1);
    base.learning.criterion_repeats = 2;
    let axes = vec![Axis::parse(&base, "ball.distance=0.9,1.0")?];
    let sweep = Checked::new(SweepConfig { base, axes })?;
    let (fig23, fig4, fig6) = (Checked::new(fig23)?, Checked::new(fig4)?, Checked::new(fig6)?);
    Ok(vec![
        CiRun { name: "chain-fig23", config: toml_of(&fig23), output: chain_fig23::run(&fig23, &quiet)? },
        CiRun { name: "chain-fig4", config: toml_of(&fig4), output: whole::<Fig4>(&fig4)? },
        CiRun { name: "batting-fig6", config: toml_of(&fig6), output: whole::<Fig6>(&fig6)? },
        CiRun { name: "batting-sweep", config: toml_of(&sweep), output: whole::<Sweep>(&sweep)? },
    ])
}

/// The files of a whole run of `P`, with no store and no progress.
fn whole<P: Protocol>(cfg: &Checked<P::Config>) -> Result<RunOutput, ExperimentError> {
    P::output(cfg, &P::rows(cfg, Shard::ALL, &NoStore, &Progress::hidden())?)
}

/// Compares every CSV file of `runs`, and every number of its `summary.json`, with the stored
/// copy under `dir`.
pub fn compare(dir: &Path, runs: &[CiRun]) -> Result<Vec<Difference>, ReportError> {
    let mut differences = Vec::new();
    for run in runs {
        for (name, contents) in run.output.files.iter().filter(|(n, _)| n.ends_with(".csv")) {
            let path = dir.join(run.name).join(name);
            let stored = Table::read(&path)?;
            let what = format!("{}/{name}", run.name);
            let text = std::str::from_utf8(contents).map_err(|e| ReportError::table(what.clone(), e))?;
            let fresh = Table::parse(text).map_err(|e| ReportError::table(what.clone(), e))?;
            differences.extend(compare_tables(&what, &stored, &fresh, TOLERANCE));
        }
        let path = dir.join(run.name).join(SUMMARY_FILE);
        let text = std::fs::read_to_string(&path)
            .map_err(|e| ReportError::Read { path: path.clone(), source: std::sync::Arc::new(e) })?;
        let stored: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| ReportError::table(path.display().to_string(), e))?;
        let what = format!("{}/{SUMMARY_FILE}", run.name);
        differences.extend(compare_json(&what, &stored, &run.output.summary, TOLERANCE));
    }
    Ok(differences)
}

/// The experiment's part of `summary.json` under `results/ci/` (no timing, so it is
/// deterministic).
pub const SUMMARY_FILE: &str = "summary.json";

/// Writes the suite's files, its summary and each configuration under `dir`.
pub fn store(dir: &Path, runs: &[CiRun]) -> std::io::Result<()> {
    for run in runs {
        let out = OutputDir::create(&dir.join(run.name))?;
        for (name, contents) in &run.output.files {
            out.write(name, contents)?;
        }
        let summary = serde_json::to_string_pretty(&run.output.summary).map_err(std::io::Error::other)?;
        out.write(SUMMARY_FILE, format!("{summary}\n").as_bytes())?;
        out.write("config.toml", run.config.as_bytes())?;
    }
    Ok(())
}
