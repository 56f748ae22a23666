//! The options every experiment command shares (`--threads`, `--out`, `--config`, `--force`,
//! `--quiet`); the result directory itself is the library's run store
//! ([`activepi::experiments::runs::store`], docs/choices.md §4).

use std::path::{Path, PathBuf};

use activepi::experiments::batting::fig6::Fig6Config;
use activepi::experiments::batting::sweep::SweepConfig;
use activepi::experiments::config::file::Layered;
use activepi::experiments::config::layers::{layered, LayerError, Layers};
use activepi::experiments::error::ExperimentError;
use activepi::experiments::runs::job::Shard;
use activepi::experiments::runs::protocol::{Outcome, Target};
use activepi::experiments::runs::store::{DirKind, Existing};
use activepi::experiments::standard;
use activepi::experiments::Experiment;

use super::CliError;
use activepi::experiments::runs::pool::{in_pool, MAX_THREADS};

/// Options every experiment command shares.
#[derive(Debug, Clone, clap::Args)]
pub struct RunOptions {
    /// Worker threads for the trials, 1 to 1024 (default: all cores); results do not depend on it.
    #[arg(long, value_parser = parse_threads, allow_negative_numbers = true)]
    pub threads: Option<u64>,
    /// Output directory (default: `results/<experiment>`).
    #[arg(long, value_name = "DIR")]
    pub out: Option<std::path::PathBuf>,
    /// No progress output.
    #[arg(long)]
    pub quiet: bool,
    /// A TOML file of configuration values; flags given on the command line override it.
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<std::path::PathBuf>,
    /// Replace the results in an existing, non-empty `--out` (the files its manifest lists).
    #[arg(long)]
    pub force: bool,
}

impl RunOptions {
    /// `base` with the `--config` file, then `keys` (what the flags set), then `sets` (`--set`
    /// pairs) layered over it by the library's one layering ([`layered`]); `short_forms` are the
    /// tables a `--set` key may drop.
    pub fn layered<T: Layered>(
        &self,
        base: T,
        keys: toml::Table,
        sets: &[(String, String)],
        short_forms: &[&str],
    ) -> Result<T, CliError> {
        let text = self.config_text()?;
        let layers = Layers { file: text.as_deref(), keys, sets };
        layered(base, &layers, short_forms).map_err(|e| self.layer_error(e))
    }

    /// The `--config` file's text, if given.
    pub fn config_text(&self) -> Result<Option<String>, CliError> {
        self.config
            .as_deref()
            .map(|path| {
                std::fs::read_to_string(path).map_err(|e| {
                    CliError::Invalid(format!("invalid value for `--config`: {} (cannot read it: {e})", path.display()))
                })
            })
            .transpose()
    }

    /// A refused layer as the command line names it: `--config FILE`, a flag's key, or `--set`.
    pub fn layer_error(&self, e: LayerError) -> CliError {
        match e {
            LayerError::File(e) => CliError::Invalid(format!(
                "invalid value for `--config`: {} ({e})",
                self.config.as_deref().unwrap_or(Path::new("")).display()
            )),
            LayerError::Keys(e) => CliError::Invalid(e.to_string()),
            LayerError::Set { key, value, source } => CliError::Invalid(format!("--set {key}={value}: {source}")),
        }
    }

    /// A sweep's `--config` read with its `[base]` over `base`, or `base` with no axes.
    pub fn load_sweep_config(&self, base: Fig6Config) -> Result<SweepConfig, CliError> {
        match self.config.as_deref() {
            None => Ok(SweepConfig { base, axes: Vec::new() }),
            Some(path) => read_config_with(path, |text| SweepConfig::from_toml_with_base(text, base)),
        }
    }

    /// `--out`, or `results/<experiment>`.
    pub fn out_dir(&self, experiment: &Experiment) -> PathBuf {
        self.out.clone().unwrap_or_else(|| Path::new("results").join(experiment.name()))
    }
}

/// `--shard I/N` and `--resume`, of every experiment that runs jobs.
#[derive(Debug, Default, clap::Args)]
pub struct ShardFlags {
    /// Run only shard I of N (1 <= I <= N): every N-th trial, all its strategies;
    /// `activepi merge` combines the shards.
    #[arg(long, value_name = "I/N", value_parser = parse_shard, allow_hyphen_values = true)]
    pub shard: Option<Shard>,
    /// Continue the run that `--out` holds: keep its finished jobs and run only the missing ones
    /// (an empty or missing `--out` starts the run).
    #[arg(long)]
    pub resume: bool,
}

fn parse_shard(s: &str) -> Result<Shard, String> {
    let bad = || format!("`{s}` is not I/N with 1 <= I <= N");
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (index, count) = (i.trim().parse::<usize>().map_err(|_| bad())?, n.trim().parse::<usize>().map_err(|_| bad())?);
    Shard::new(index, count).map_err(|_| bad())
}

/// Parses `--threads`: an integer in 1..=[`MAX_THREADS`].
pub fn parse_threads(s: &str) -> Result<u64, String> {
    if s.trim().is_empty() {
        return Err(format!("empty (allowed: an integer from 1 to {MAX_THREADS}; under Slurm, $SLURM_CPUS_PER_TASK is empty unless the job sets --cpus-per-task)"));
    }
    match s.trim().parse::<i128>() {
        Ok(n) if (1..=MAX_THREADS as i128).contains(&n) => Ok(n as u64),
        Ok(n) => Err(format!("{n} is outside 1..={MAX_THREADS}")),
        Err(_) => Err(format!("`{s}` is not an integer from 1 to {MAX_THREADS}")),
    }
}

impl RunOptions {
    /// Runs the registered experiment `experiment` through the library's registry (the path every
    /// front end takes, docs/adding-an-experiment.md): from `preset` (or its defaults) and
    /// `layers` (the `--config` file's text from [`RunOptions::config_text`], what the flags set,
    /// the `--set` pairs), checked once, into `--out` (or its `shard`; `resume`: keep the
    /// finished jobs of a stopped run) on a pool of the requested size, with progress; then says
    /// where the files went.
    pub fn run_registered(
        &self,
        experiment: &Experiment,
        preset: Option<&str>,
        layers: &Layers<'_>,
        shards: &ShardFlags,
    ) -> Result<(), CliError> {
        let registry = standard::registry();
        let entry = registry.named(experiment.name())?;
        let target = self.target(experiment, shards.shard, shards.resume);
        let quiet = self.quiet;
        let progress = |e: &Experiment, jobs: usize| super::progress::progress(e.name(), jobs as u64, quiet);
        let outcome = self.in_pool(|| entry.run_in(preset, layers, &target, &progress))?.map_err(|e| match e {
            ExperimentError::Layer(e) => self.layer_error(e),
            other => other.into(),
        })?;
        report(experiment, &target.dir, &outcome, quiet);
        Ok(())
    }

    /// Where a run of `experiment` writes: `--out` (or `results/<experiment>`), `shard`, what
    /// `--force` and `resume` say about results already there, and the worker threads.
    pub fn target(&self, experiment: &Experiment, shard: Option<Shard>, resume: bool) -> Target {
        Target {
            dir: self.out_dir(experiment),
            shard,
            existing: Existing::from_flags(self.force, resume),
            threads: self.thread_count(),
        }
    }

    /// Runs `job` on a rayon pool of the requested size.
    pub fn in_pool<T: Send>(&self, job: impl FnOnce() -> T + Send) -> Result<T, CliError> {
        Ok(in_pool(self.threads.map(|n| n as usize), job)?)
    }

    /// The number of worker threads a run uses.
    pub fn thread_count(&self) -> usize {
        self.threads.map_or_else(rayon::current_num_threads, |n| n as usize)
    }
}

/// Reads the TOML configuration file `path` with `parse` (which refuses unknown keys), naming the
/// file in every error.
fn read_config_with<T>(
    path: &Path,
    parse: impl FnOnce(&str) -> Result<T, activepi::experiments::config::file::ConfigFileError>,
) -> Result<T, CliError> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        CliError::Invalid(format!("invalid value for `--config`: {} (cannot read it: {e})", path.display()))
    })?;
    parse(&text).map_err(|e| CliError::Invalid(format!("invalid value for `--config`: {} ({e})", path.display())))
}

/// Says where a run's files went, unless `quiet`.
pub fn report(experiment: &Experiment, dir: &Path, outcome: &Outcome, quiet: bool) {
    // Damaged job files are said even when quiet: the run's results do not depend on them, but
    // whoever damaged them should know.
    if let Outcome::Finished { reran, .. } = outcome {
        if !reran.is_empty() {
            eprintln!(
                "{experiment}: --resume reran {} job(s) whose files in {} it did not trust:",
                reran.len(),
                dir.display()
            );
            for r in reran {
                eprintln!("  {r}");
            }
        }
    }
    if quiet {
        return;
    }
    match outcome {
        Outcome::AlreadyComplete => eprintln!("{experiment}: {} is already complete; nothing to resume", dir.display()),
        Outcome::Finished { manifest, .. } => {
            let what = match manifest.kind {
                DirKind::Run => String::new(),
                DirKind::Shard => format!("shard {}/{} ", manifest.shard.index(), manifest.shard.count()),
            };
            eprintln!("{experiment}: wrote {what}{} in {:.2} s", dir.display(), manifest.timing.wall_time_s);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn threads_name_the_flag_for_empty_negative_and_huge_values() {
        assert!(parse_threads("").unwrap_err().contains("SLURM_CPUS_PER_TASK"));
        assert_eq!(parse_threads("-2").unwrap_err(), "-2 is outside 1..=1024");
        assert_eq!(parse_threads("1025").unwrap_err(), "1025 is outside 1..=1024");
        assert_eq!(parse_threads("4"), Ok(4));
    }
}
