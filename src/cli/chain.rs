//! `activepi chain fig23` and `activepi chain fig4`: the chain-walk reproduction (docs/chain-walk.md §2).

use clap::{Args, Subcommand};

use super::flags::{IterationFlags, LearningFlags};
use super::output::{report, RunOptions};
use super::CliError;
use activepi::experiments::chain::fig23::{Fig23, Fig23Config};
use activepi::experiments::chain::fig4::{Fig4, Fig4Config};
use activepi::experiments::config::checked::Checked;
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
    match command {
        ChainCommand::Fig23(args) => {
            let cfg: Fig23Config = args.run.layered(Fig23Config::default(), args.flags.table(), &[], &[])?;
            run_fig23(&args.run, &Checked::new(cfg)?)
        }
        ChainCommand::Fig4(args) => {
            let mut keys = args.flags.table();
            keys.extend(args.iteration.table());
            let cfg: Fig4Config = args.run.layered(Fig4Config::default(), keys, &[], &[])?;
            args.run.run_protocol::<Fig4>(&Checked::new(cfg)?, None, false)
        }
    }
}

/// Runs Figures 2 and 3 (a one-step design, run in one piece) into its result directory.
fn run_fig23(run: &RunOptions, cfg: &Checked<Fig23Config>) -> Result<(), CliError> {
    let target = run.target(&Fig23::EXPERIMENT, None, false);
    let quiet = run.quiet;
    let outcome = run.in_pool(|| {
        Fig23::run_into(cfg, &target, &|experiment, jobs| Progress::new(experiment.name(), jobs as u64, quiet))
    })??;
    report(&Fig23::EXPERIMENT, &target.dir, &outcome, quiet);
    Ok(())
}
