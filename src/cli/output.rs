//! Writing a run's results (SPEC §4): `curves.csv`, `trials.csv`, the resolved `config.toml`,
//! `summary.json` and the figures, each atomically, into the output directory.

use std::path::Path;
use std::time::Instant;

use serde::Serialize;

use super::CliError;
use crate::experiments::api_runner::{trial_table, Shard, TrialRow};
use crate::experiments::RunOutput;
use crate::report::files::OutputDir;

/// Options every experiment command shares.
#[derive(Debug, Clone, clap::Args)]
pub struct RunOptions {
    /// Worker threads for the trials (default: all cores); results do not depend on it.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=1024))]
    pub threads: Option<u64>,
    /// Output directory (default: results/<experiment>).
    #[arg(long, value_name = "DIR")]
    pub out: Option<std::path::PathBuf>,
    /// No progress output.
    #[arg(long)]
    pub quiet: bool,
    /// A TOML file of configuration values; flags given on the command line override it.
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<std::path::PathBuf>,
}

impl RunOptions {
    /// Runs `job` on a rayon pool of the requested size.
    pub fn in_pool<T: Send>(&self, job: impl FnOnce() -> T + Send) -> Result<T, CliError> {
        let mut builder = rayon::ThreadPoolBuilder::new();
        if let Some(n) = self.threads {
            builder = builder.num_threads(n as usize);
        }
        let pool = builder.build().map_err(|e| CliError::Failed(format!("cannot start worker threads: {e}")))?;
        Ok(pool.install(job))
    }

    /// The number of worker threads a run uses.
    pub fn thread_count(&self) -> usize {
        self.threads.map_or_else(rayon::current_num_threads, |n| n as usize)
    }
}

/// Reads a TOML configuration file into `T` (unknown keys are refused).
pub fn read_config<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, CliError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CliError::Invalid(format!("invalid value for `--config`: {} (cannot read it: {e})", path.display())))?;
    toml::from_str(&text).map_err(|e| {
        CliError::Invalid(format!("invalid value for `--config`: {} ({})", path.display(), e.to_string().trim()))
    })
}

/// Writes every file of a finished run and prints where they went.
pub fn write_run<C: Serialize>(
    dir: &Path,
    experiment: &str,
    config: &C,
    seed: u64,
    threads: usize,
    started: Instant,
    output: &RunOutput,
    quiet: bool,
) -> Result<(), CliError> {
    let io = |e: std::io::Error| CliError::Failed(format!("cannot write results to {}: {e}", dir.display()));
    let config_toml = toml::to_string(config).map_err(|e| CliError::Failed(format!("cannot serialise the configuration: {e}")))?;
    let mut summary = serde_json::json!({
        "experiment": experiment,
        "version": env!("CARGO_PKG_VERSION"),
        "seed": seed,
        "timing": {"threads": threads, "wall_time_s": started.elapsed().as_secs_f64()},
    });
    if let (Some(all), Some(extra)) = (summary.as_object_mut(), output.summary.as_object()) {
        all.extend(extra.clone());
    }
    let out = OutputDir::create(dir).map_err(io)?;
    for (name, contents) in &output.files {
        out.write(name, contents.as_bytes()).map_err(io)?;
    }
    out.write("config.toml", config_toml.as_bytes()).map_err(io)?;
    let json = serde_json::to_string_pretty(&summary).expect("JSON of plain values");
    out.write("summary.json", format!("{json}\n").as_bytes()).map_err(io)?;
    if !quiet {
        eprintln!("{experiment}: wrote {} in {:.2} s", out.path().display(), started.elapsed().as_secs_f64());
    }
    Ok(())
}

/// Writes one shard of a run: its `trials.csv`, the resolved `config.toml` and `shard.json`
/// (experiment, shard, seed, timing); `activepi merge` turns the shards into the run's files.
#[allow(clippy::too_many_arguments)]
pub fn write_shard<C: Serialize>(
    dir: &Path,
    experiment: &str,
    config: &C,
    seed: u64,
    threads: usize,
    started: Instant,
    shard: Shard,
    rows: &[TrialRow],
    metrics: &[&str],
    candidates: usize,
    quiet: bool,
) -> Result<(), CliError> {
    let io = |e: std::io::Error| CliError::Failed(format!("cannot write results to {}: {e}", dir.display()));
    let config_toml = toml::to_string(config).map_err(|e| CliError::Failed(format!("cannot serialise the configuration: {e}")))?;
    let info = serde_json::json!({
        "experiment": experiment,
        "version": env!("CARGO_PKG_VERSION"),
        "seed": seed,
        "shard": shard,
        "timing": {"threads": threads, "wall_time_s": started.elapsed().as_secs_f64()},
    });
    let out = OutputDir::create(dir).map_err(io)?;
    out.write("trials.csv", trial_table(rows, metrics, candidates).to_csv().as_bytes()).map_err(io)?;
    out.write("config.toml", config_toml.as_bytes()).map_err(io)?;
    let json = serde_json::to_string_pretty(&info).expect("JSON of plain values");
    out.write(SHARD_FILE, format!("{json}\n").as_bytes()).map_err(io)?;
    if !quiet {
        eprintln!("{experiment}: wrote shard {}/{} to {}", shard.index, shard.count, out.path().display());
    }
    Ok(())
}

/// The file that marks a directory as one shard of a run.
pub const SHARD_FILE: &str = "shard.json";
