//! `activepi chain fig23` and `activepi chain fig4`: the chain-walk reproduction (docs/chain-walk.md §2).

use clap::{Args, Subcommand};

use super::flags::{IterationFlags, LearningFlags};
use super::output::{RunOptions, ShardFlags};
use super::CliError;
use activepi::experiments::chain::fig23::Fig23;
use activepi::experiments::chain::fig4::Fig4;
use activepi::experiments::config::layers::Layers;
use activepi::experiments::runs::protocol::Protocol;
use activepi::learning::iteration::Strategy;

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
    shards: ShardFlags,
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
    /// The strategies to run, comma-separated, from AL, k=1, k=2, on-policy, random,
    /// random:k=1+k=2, anti-AL and LSPI (default: the paper's k=1,k=2,AL).
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    strategies: Option<Vec<Strategy>>,
    #[command(flatten)]
    shards: ShardFlags,
    #[command(flatten)]
    run: RunOptions,
}

/// Runs a chain-walk command.
pub fn run(command: ChainCommand) -> Result<(), CliError> {
    match command {
        ChainCommand::Fig23(args) => {
            let text = args.run.config_text()?;
            let layers = Layers { file: text.as_deref(), keys: args.flags.table(), sets: &[] };
            args.run.run_registered(&Fig23::EXPERIMENT, None, &layers, &args.shards)
        }
        ChainCommand::Fig4(args) => {
            let mut keys = args.flags.table();
            keys.extend(args.iteration.table());
            if let Some(list) = &args.strategies {
                keys.insert("strategies".into(), toml::Value::try_from(list).expect("strategies are TOML"));
            }
            let text = args.run.config_text()?;
            let layers = Layers { file: text.as_deref(), keys, sets: &[] };
            args.run.run_registered(&Fig4::EXPERIMENT, None, &layers, &args.shards)
        }
    }
}
