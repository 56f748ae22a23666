//! `activepi chain fig23` and `activepi chain fig4`: the chain-walk reproduction (docs/chain-walk.md §2).

use std::time::Instant;

use clap::{Args, Subcommand};

use super::output::{RunDir, RunInfo, RunOptions};
use super::CliError;
use crate::experiments::learning_config::{IterationFlags, LearningFlags};
use crate::experiments::{chain_fig23, chain_fig4, Experiment, RunOutput};
use crate::report::progress::Progress;

/// The chain-walk experiments.
#[derive(Debug, Subcommand)]
pub enum ChainCommand {
    /// Figures 2 and 3: true generalisation error G and its estimate J̄ for the ten candidate
    /// sampling policies of Table 1, for three base policies.
    Fig23(Fig23Args),
    /// Figure 4: active policy iteration against fixed sampling policies.
    Fig4(Fig4Args),
}

/// `activepi chain fig23`.
#[derive(Debug, Args)]
pub struct Fig23Args {
    #[command(flatten)]
    flags: LearningFlags,
    #[command(flatten)]
    run: RunOptions,
}

/// `activepi chain fig4`.
#[derive(Debug, Args)]
pub struct Fig4Args {
    #[command(flatten)]
    flags: LearningFlags,
    #[command(flatten)]
    iteration: IterationFlags,
    #[command(flatten)]
    run: RunOptions,
}

/// Runs a chain-walk command.
pub fn run(command: ChainCommand) -> Result<(), CliError> {
    let started = Instant::now();
    match command {
        ChainCommand::Fig23(args) => {
            let mut cfg: chain_fig23::Fig23Config = args.run.load_config()?;
            args.flags.apply(&mut cfg.learning);
            cfg.validate().map_err(|e| CliError::Invalid(e.to_string()))?;
            let jobs = cfg.learning.trials * cfg.base_policies.len();
            run_into_dir(Experiment::ChainFig23, &args.run, started, &cfg, cfg.learning.seed, jobs, chain_fig23::run)
        }
        ChainCommand::Fig4(args) => {
            let mut cfg: chain_fig4::Fig4Config = args.run.load_config()?;
            args.flags.apply(&mut cfg.learning);
            args.iteration.apply(&mut cfg.iteration);
            cfg.validate().map_err(|e| CliError::Invalid(e.to_string()))?;
            let jobs = cfg.learning.trials;
            run_into_dir(Experiment::ChainFig4, &args.run, started, &cfg, cfg.learning.seed, jobs, chain_fig4::run)
        }
    }
}

/// Runs a validated chain experiment (`jobs` progress units) and writes its result directory.
fn run_into_dir<C: serde::Serialize + Sync>(
    experiment: Experiment,
    run: &RunOptions,
    started: Instant,
    cfg: &C,
    seed: u64,
    jobs: usize,
    body: fn(&C, &Progress) -> RunOutput,
) -> Result<(), CliError> {
    let info = RunInfo { experiment, seed, threads: run.thread_count(), started, quiet: run.quiet };
    let dir = RunDir::fresh(&run.out_dir(experiment), &info, cfg, Vec::new(), run.force)?;
    let progress = Progress::new(experiment.name(), jobs as u64, run.quiet);
    let output = run.in_pool(|| body(cfg, &progress))?;
    progress.finish();
    dir.finish(&info, &output.files, Some(&output.summary))
}
