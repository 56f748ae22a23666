//! `activepi chain fig23` and `activepi chain fig4`: the chain-walk reproduction (docs/chain-walk.md §2).

use std::time::Instant;

use clap::{Args, Subcommand};

use super::output::{report, RunOptions};
use super::CliError;
use activepi::experiments::chain_fig23::{self, Fig23Config};
use activepi::experiments::learning_config::{IterationFlags, LearningFlags};
use activepi::experiments::protocol::{self, Outcome};
use activepi::experiments::store::RunDir;
use activepi::experiments::validate::Checked;
use activepi::experiments::{chain_fig4, Experiment};
use activepi::report::progress::Progress;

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
            run_fig23(&args.run, started, &Checked::new(cfg)?)
        }
        ChainCommand::Fig4(args) => {
            let mut cfg: chain_fig4::Fig4Config = args.run.load_config()?;
            args.flags.apply(&mut cfg.learning);
            args.iteration.apply(&mut cfg.iteration);
            args.run.run_protocol::<protocol::Fig4>(&Checked::new(cfg)?, None, false)
        }
    }
}

/// Runs Figures 2 and 3 (a one-step design, run in one piece) and writes its result directory.
fn run_fig23(run: &RunOptions, started: Instant, cfg: &Checked<Fig23Config>) -> Result<(), CliError> {
    let experiment = Experiment::ChainFig23;
    let info = run.info(experiment, cfg.learning.seed, started);
    let out = run.out_dir(experiment);
    let dir = RunDir::fresh(&out, &info, cfg, Vec::new(), run.force)?;
    let progress = Progress::new(experiment.name(), chain_fig23::jobs(cfg) as u64, run.quiet);
    let output = run.in_pool(|| chain_fig23::run(cfg, &progress))??;
    progress.finish();
    let manifest = dir.finish(&info, &output.files, Some(&output.summary))?;
    report(experiment, &out, &Outcome::Finished(Box::new(manifest)), run.quiet);
    Ok(())
}
