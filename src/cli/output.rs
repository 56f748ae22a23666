//! Writing a run's results (docs/choices.md §4): `curves.csv`, `trials.csv`, the resolved `config.toml`,
//! `summary.json` and the figures, each atomically, into the output directory.

use std::path::Path;
use std::time::Instant;

use serde::Serialize;

use super::CliError;
use crate::experiments::api_runner::Shard;
use crate::experiments::RunOutput;
use crate::report::files::{OutputDir, Table};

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

/// What every result directory records about the run that wrote it.
pub struct RunInfo<'a> {
    /// The experiment's name (`chain-fig4`, …).
    pub experiment: &'a str,
    /// The master seed.
    pub seed: u64,
    /// Worker threads (timing only: results do not depend on it).
    pub threads: usize,
    /// When the run started.
    pub started: Instant,
    /// No message on completion.
    pub quiet: bool,
}

impl RunInfo<'_> {
    fn header(&self) -> serde_json::Value {
        serde_json::json!({
            "experiment": self.experiment,
            "version": env!("CARGO_PKG_VERSION"),
            "seed": self.seed,
            "timing": {"threads": self.threads, "wall_time_s": self.started.elapsed().as_secs_f64()},
        })
    }
}

fn config_toml<C: Serialize>(config: &C) -> Result<String, CliError> {
    toml::to_string(config).map_err(|e| CliError::Failed(format!("cannot serialise the configuration: {e}")))
}

/// Writes every file of a finished run and prints where they went.
pub fn write_run<C: Serialize>(dir: &Path, info: &RunInfo, config: &C, output: &RunOutput) -> Result<(), CliError> {
    let io = |e: std::io::Error| CliError::Failed(format!("cannot write results to {}: {e}", dir.display()));
    let config_toml = config_toml(config)?;
    let mut summary = info.header();
    if let (Some(all), Some(extra)) = (summary.as_object_mut(), output.summary.as_object()) {
        all.extend(extra.clone());
    }
    let out = OutputDir::create(dir).map_err(io)?;
    for (name, contents) in &output.files {
        out.write(name, contents).map_err(io)?;
    }
    out.write("config.toml", config_toml.as_bytes()).map_err(io)?;
    let json = serde_json::to_string_pretty(&summary).expect("JSON of plain values");
    out.write("summary.json", format!("{json}\n").as_bytes()).map_err(io)?;
    if !info.quiet {
        eprintln!("{}: wrote {} in {:.2} s", info.experiment, out.path().display(), info.started.elapsed().as_secs_f64());
    }
    Ok(())
}

/// Writes one shard of a run: its `trials.csv`, the resolved `config.toml` and `shard.json`
/// (experiment, shard, seed, timing); `activepi merge` turns the shards into the run's files.
pub fn write_shard<C: Serialize>(dir: &Path, info: &RunInfo, config: &C, shard: Shard, trials: &Table) -> Result<(), CliError> {
    let io = |e: std::io::Error| CliError::Failed(format!("cannot write results to {}: {e}", dir.display()));
    let config_toml = config_toml(config)?;
    let mut header = info.header();
    header["shard"] = serde_json::json!(shard);
    let out = OutputDir::create(dir).map_err(io)?;
    out.write("trials.csv", trials.to_csv().as_bytes()).map_err(io)?;
    out.write("config.toml", config_toml.as_bytes()).map_err(io)?;
    let json = serde_json::to_string_pretty(&header).expect("JSON of plain values");
    out.write(SHARD_FILE, format!("{json}\n").as_bytes()).map_err(io)?;
    if !info.quiet {
        eprintln!("{}: wrote shard {}/{} to {}", info.experiment, shard.index, shard.count, out.path().display());
    }
    Ok(())
}

/// The file that marks a directory as one shard of a run.
pub const SHARD_FILE: &str = "shard.json";
