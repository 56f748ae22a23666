//! `activepi batting fig6` and `activepi batting sweep` (SPEC §3; issue 4), with `--shard I/N`
//! for splitting a run over machines and `activepi merge` to put the shards back together.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;

use super::batting::apply_sets;
use super::flags::{load, IterationFlags, LearningFlags};
use super::output::{read_config, write_run, write_shard, RunInfo, RunOptions};
use super::CliError;
use crate::experiments::api_runner::{job_count, trial_table, Shard};
use crate::experiments::batting_fig6::{self, Fig6Config};
use crate::experiments::batting_sweep::{self, parse_axis, SweepConfig};
use crate::report::progress::Progress;

/// Options of both batting experiments.
#[derive(Debug, Args)]
pub struct BattingRunFlags {
    #[command(flatten)]
    flags: LearningFlags,
    #[command(flatten)]
    iteration: IterationFlags,
    /// Test episodes per performance measurement (>= 1).
    #[arg(long, allow_negative_numbers = true)]
    test_episodes: Option<usize>,
    /// Run only shard I of N (1 <= I <= N): every N-th job; `activepi merge` combines the shards.
    #[arg(long, value_name = "I/N", value_parser = parse_shard)]
    shard: Option<Shard>,
    #[command(flatten)]
    run: RunOptions,
}

/// `activepi batting fig6`.
#[derive(Debug, Args)]
pub struct Fig6Args {
    /// Sets a scene parameter (repeatable), e.g. `--set ball.distance=0.9`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    #[command(flatten)]
    common: BattingRunFlags,
}

/// `activepi batting sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// A swept scene parameter and its values (repeatable; the first varies slowest), e.g.
    /// `--set ball.distance=0.85,0.95,1.05 --set noise.std=0.5,1`. With `--config` (a sweep's
    /// `config.toml`: `[base]` and `[[axes]]`), an axis given here replaces the file's axis of the
    /// same key, and other axes are appended.
    #[arg(long = "set", value_name = "KEY=V1,V2,...")]
    set: Vec<String>,
    #[command(flatten)]
    common: BattingRunFlags,
}

fn parse_shard(s: &str) -> Result<Shard, String> {
    let bad = || format!("`{s}` is not I/N with 1 <= I <= N");
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (index, count) = (i.trim().parse::<usize>().map_err(|_| bad())?, n.trim().parse::<usize>().map_err(|_| bad())?);
    if count == 0 || index == 0 || index > count {
        return Err(bad());
    }
    Ok(Shard { index, count })
}

fn resolve(base: Fig6Config, common: &BattingRunFlags) -> Fig6Config {
    let mut cfg = base;
    let f = &common.flags;
    crate::set_flags!(cfg, f, seed, trials, episodes, steps, ridge, criterion_repeats, nu, estimator, gamma);
    crate::set_flags!(cfg, common.iteration, iterations, j_mode);
    crate::set_flags!(cfg, common, test_episodes);
    cfg
}

/// Runs `activepi batting fig6`.
pub fn fig6(args: Fig6Args) -> Result<(), CliError> {
    let started = Instant::now();
    let common = &args.common;
    let mut cfg = resolve(load(&common.run)?, common);
    cfg.scene = apply_sets(cfg.scene, &args.set)?;
    cfg.validate().map_err(|e| CliError::Invalid(e.to_string()))?;
    let out = common.run.out.clone().unwrap_or_else(|| PathBuf::from("results/batting-fig6"));
    let shard = common.shard.unwrap_or(Shard::ALL);
    let jobs = job_count(&[cfg.candidates.len()], cfg.trials, shard);
    let progress = Progress::new("batting fig6", jobs as u64, common.run.quiet);
    let rows = common.run.in_pool(|| batting_fig6::run_rows(&cfg, shard, &progress))?;
    progress.finish();
    let info = RunInfo { experiment: "batting-fig6", seed: cfg.seed, threads: common.run.thread_count(), started, quiet: common.run.quiet };
    match common.shard {
        Some(shard) => write_shard(&out, &info, &cfg, shard, &trial_table(&rows, &batting_fig6::METRICS, cfg.candidates.len())),
        None => write_run(&out, &info, &cfg, &batting_fig6::output(&cfg, &rows)),
    }
}

/// Runs `activepi batting sweep`.
pub fn sweep(args: SweepArgs) -> Result<(), CliError> {
    let started = Instant::now();
    let common = &args.common;
    let file: SweepConfig = match &common.run.config {
        Some(path) => read_config(path)?,
        None => SweepConfig { base: Fig6Config::default(), axes: Vec::new() },
    };
    let base = resolve(file.base, common);
    base.validate().map_err(|e| CliError::Invalid(e.to_string()))?;
    let given = args
        .set
        .iter()
        .map(|s| parse_axis(s).map_err(|e| CliError::Invalid(format!("--set: {e}"))))
        .collect::<Result<Vec<_>, _>>()?;
    if let Some(key) = given.iter().enumerate().find_map(|(i, a)| given[..i].iter().any(|b| b.key == a.key).then(|| a.key.clone())) {
        return Err(CliError::Invalid(format!("--set: scene parameter {key} is swept twice; give its values once")));
    }
    let mut axes: Vec<_> = file.axes.into_iter().filter(|a| !given.iter().any(|g| g.key == a.key)).collect();
    axes.extend(given);
    if axes.is_empty() {
        return Err(CliError::Invalid(
            "invalid value for `--set`: none given (allowed: at least one KEY=V1,V2,... here or as [[axes]] in --config)".into(),
        ));
    }
    let cfg = SweepConfig { base, axes };
    let scenes = cfg.scenes().map_err(|e| CliError::Invalid(format!("--set: {e}")))?;
    let out = common.run.out.clone().unwrap_or_else(|| PathBuf::from("results/batting-sweep"));
    let shard = common.shard.unwrap_or(Shard::ALL);
    let per_point = vec![cfg.base.candidates.len(); scenes.len()];
    let progress = Progress::new("batting sweep", job_count(&per_point, cfg.base.trials, shard) as u64, common.run.quiet);
    let rows = common.run.in_pool(|| batting_sweep::run_rows(&cfg, &scenes, shard, &progress))?;
    progress.finish();
    let info = RunInfo { experiment: "batting-sweep", seed: cfg.base.seed, threads: common.run.thread_count(), started, quiet: common.run.quiet };
    match common.shard {
        Some(shard) => write_shard(&out, &info, &cfg, shard, &trial_table(&rows, &batting_fig6::METRICS, cfg.base.candidates.len())),
        None => write_run(&out, &info, &cfg, &batting_sweep::output(&cfg, &rows)),
    }
}
