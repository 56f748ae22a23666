//! `activepi merge DIR... --out DIR`: combines the shards of a batting run (`--shard I/N`) into
//! exactly the files the unsharded run writes (only the timing in `summary.json` differs).

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Args;

use super::output::{write_run, RunInfo, SHARD_FILE};
use super::CliError;
use crate::experiments::api_runner::{parse_trial_table, Shard, TrialRow};
use crate::experiments::batting_fig6::{self, Fig6Config, METRICS};
use crate::experiments::batting_sweep::{self, SweepConfig};
use crate::learning::iteration::Strategy;
use crate::report::files::Table;

/// `activepi merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The shard directories (each written by `--shard I/N --out DIR`), all N of them.
    #[arg(required = true, value_name = "DIR")]
    shards: Vec<PathBuf>,
    /// Output directory of the merged run.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// No progress output.
    #[arg(long)]
    quiet: bool,
}

struct ShardDir {
    experiment: String,
    seed: u64,
    shard: Shard,
    config: String,
    trials: Table,
}

fn read_shard(dir: &Path) -> Result<ShardDir, CliError> {
    let bad = |what: String| CliError::Invalid(format!("invalid value for `DIR`: {} ({what})", dir.display()));
    let text = |name: &str| std::fs::read_to_string(dir.join(name)).map_err(|e| bad(format!("cannot read {name}: {e}")));
    let info: serde_json::Value = serde_json::from_str(&text(SHARD_FILE)?).map_err(|e| bad(format!("{SHARD_FILE}: {e}")))?;
    let shard: Shard = serde_json::from_value(info["shard"].clone()).map_err(|e| bad(format!("{SHARD_FILE}: {e}")))?;
    Ok(ShardDir {
        experiment: info["experiment"].as_str().unwrap_or_default().to_string(),
        seed: info["seed"].as_u64().ok_or_else(|| bad(format!("{SHARD_FILE} has no seed")))?,
        shard,
        config: text("config.toml")?,
        trials: Table::read(&dir.join("trials.csv")).map_err(bad)?,
    })
}

/// Puts rows back into the order of the unsharded run: point, trial, strategy, iteration.
fn canonical_order(rows: &mut [TrialRow], strategies: &[Strategy]) {
    let index = |s: Strategy| strategies.iter().position(|&l| l == s).unwrap_or(usize::MAX);
    rows.sort_by_key(|r| (r.point, r.trial, index(r.strategy), r.iteration));
}

/// Runs `activepi merge`.
pub fn run(args: MergeArgs) -> Result<(), CliError> {
    let started = Instant::now();
    let shards = args.shards.iter().map(|d| read_shard(d)).collect::<Result<Vec<_>, _>>()?;
    let first = &shards[0];
    let count = first.shard.count;
    for s in &shards {
        if s.experiment != first.experiment || s.config != first.config || s.shard.count != count || s.seed != first.seed {
            return Err(CliError::Invalid(format!(
                "invalid value for `DIR`: shards disagree (experiment {:?} vs {:?}, shard count {} vs {count}, or config.toml differs); all must come from one run",
                s.experiment, first.experiment, s.shard.count
            )));
        }
    }
    let mut seen: Vec<usize> = shards.iter().map(|s| s.shard.index).collect();
    seen.sort_unstable();
    if seen != (1..=count).collect::<Vec<_>>() {
        return Err(CliError::Invalid(format!(
            "invalid value for `DIR`: got shards {seen:?}, need each of 1..={count} exactly once"
        )));
    }
    let parse = |cfg: &Fig6Config| -> Result<Vec<TrialRow>, CliError> {
        let mut rows = Vec::new();
        for s in &shards {
            rows.extend(parse_trial_table(&s.trials, &METRICS, cfg.candidates.len()).map_err(CliError::Invalid)?);
        }
        canonical_order(&mut rows, &cfg.strategies);
        Ok(rows)
    };
    let config_error = |e: toml::de::Error| CliError::Invalid(format!("invalid value for `config.toml` of the shards: {e}"));
    match first.experiment.as_str() {
        "batting-fig6" => {
            let cfg: Fig6Config = toml::from_str(&first.config).map_err(config_error)?;
            let rows = parse(&cfg)?;
            let info = RunInfo { experiment: "batting-fig6", seed: cfg.seed, threads: rayon::current_num_threads(), started, quiet: args.quiet };
            write_run(&args.out, &info, &cfg, &batting_fig6::output(&cfg, &rows))
        }
        "batting-sweep" => {
            let cfg: SweepConfig = toml::from_str(&first.config).map_err(config_error)?;
            let rows = parse(&cfg.base)?;
            let points = cfg.configs().map_err(|e| CliError::Invalid(format!("invalid value for `config.toml` of the shards: {e}")))?;
            let info = RunInfo { experiment: "batting-sweep", seed: cfg.base.seed, threads: rayon::current_num_threads(), started, quiet: args.quiet };
            write_run(&args.out, &info, &cfg, &batting_sweep::output(&cfg, &points, &rows))
        }
        other => Err(CliError::Invalid(format!(
            "invalid value for `DIR`: experiment {other:?} cannot be merged (allowed: batting-fig6, batting-sweep)"
        ))),
    }
}
