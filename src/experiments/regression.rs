//! The CI-scale suite: small, fixed-seed runs of every experiment whose result files are stored
//! under `results/ci/` and compared to 1e-9 relative on every test run (`activepi regress`;
//! `activepi regress --update` regenerates them).

use std::path::Path;

use super::api_runner::{NoStore, Shard};
use super::batting_fig6::{self, Fig6Config};
use super::batting_sweep::{self, Axis, SweepConfig};
use super::chain_fig23::{self, Fig23Config};
use super::chain_fig4::{self, Fig4Config};
use super::RunOutput;
use crate::report::compare::{compare_tables, Difference};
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
pub fn run_suite() -> Vec<CiRun> {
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
    let axes = vec![Axis::parse(&base, "ball.distance=0.9,1.0").expect("a valid axis")];
    let sweep = SweepConfig { base, axes };
    let points = sweep.configs().expect("valid grid points");
    vec![
        CiRun { name: "chain-fig23", config: toml_of(&fig23), output: chain_fig23::run(&fig23, &quiet) },
        CiRun { name: "chain-fig4", config: toml_of(&fig4), output: chain_fig4::run(&fig4, &quiet) },
        CiRun {
            name: "batting-fig6",
            config: toml_of(&fig6),
            output: batting_fig6::output(
                &fig6,
                &batting_fig6::run_rows(&fig6, Shard::ALL, &NoStore, &quiet)
                    .expect("a store that keeps nothing never fails"),
            ),
        },
        CiRun {
            name: "batting-sweep",
            config: toml_of(&sweep),
            output: batting_sweep::output(
                &sweep,
                &points,
                &batting_sweep::run_rows(&sweep, &points, Shard::ALL, &NoStore, &quiet)
                    .expect("a store that keeps nothing never fails"),
            ),
        },
    ]
}

/// Compares every CSV file of `runs` with the stored copy under `dir`.
pub fn compare(dir: &Path, runs: &[CiRun]) -> Result<Vec<Difference>, String> {
    let mut differences = Vec::new();
    for run in runs {
        for (name, contents) in run.output.files.iter().filter(|(n, _)| n.ends_with(".csv")) {
            let path = dir.join(run.name).join(name);
            let stored = Table::read(&path)?;
            let text = std::str::from_utf8(contents).map_err(|e| format!("{}/{name}: {e}", run.name))?;
            let fresh = Table::parse(text).map_err(|e| format!("{}/{name}: {e}", run.name))?;
            differences.extend(compare_tables(&format!("{}/{name}", run.name), &stored, &fresh, TOLERANCE));
        }
    }
    Ok(differences)
}

/// Writes the suite's files (and each configuration) under `dir`.
pub fn store(dir: &Path, runs: &[CiRun]) -> std::io::Result<()> {
    for run in runs {
        let out = OutputDir::create(&dir.join(run.name))?;
        for (name, contents) in &run.output.files {
            out.write(name, contents)?;
        }
        out.write("config.toml", run.config.as_bytes())?;
    }
    Ok(())
}
