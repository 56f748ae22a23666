//! The command line (`activepi --help`). Every subcommand validates its input before it writes or
//! simulates anything: bad input exits with code 2 and a message naming the parameter, the value and
//! the allowed range (docs/choices.md §4).

mod batting;
mod batting_runs;
mod bench;
mod chain;
mod equivalence;
mod experiments;
mod flags;
mod merge;
mod output;
mod pendulum;
mod progress;
mod regress;

use std::process::ExitCode;

use activepi::experiments::config::checked::ConfigError;
use activepi::experiments::error::ExperimentError;
use activepi::experiments::runs::pool::PoolError;
use activepi::experiments::runs::store::{Role, StoreError};
use clap::{Parser, Subcommand};
use thiserror::Error;

/// A command-line failure, mapped to the process exit code.
#[derive(Debug, Error)]
pub enum CliError {
    /// Bad input: unknown option, out-of-range value, NaN, unreadable file. Exit code 2.
    #[error("{0}")]
    Invalid(String),
    /// The run itself failed (I/O while writing results, …). Exit code 1.
    #[error("{0}")]
    Failed(String),
}

/// The library's errors, each mapped to its exit code once: a refused configuration, value or
/// directory is bad input (2); a trial the learning core stopped, or I/O, is a failure (1).
impl From<ExperimentError> for CliError {
    fn from(e: ExperimentError) -> Self {
        match e {
            ExperimentError::Store(e) => e.into(),
            ExperimentError::Config(_)
            | ExperimentError::File(_)
            | ExperimentError::Sweep(_)
            | ExperimentError::Layer(_)
            | ExperimentError::Basis(_)
            | ExperimentError::Features(_)
            | ExperimentError::Parts(_) => CliError::Invalid(e.to_string()),
            ExperimentError::Trial { .. }
            | ExperimentError::Design { .. }
            | ExperimentError::Statistics { .. }
            | ExperimentError::Rows(_) => CliError::Failed(e.to_string()),
        }
    }
}

impl From<PoolError> for CliError {
    fn from(e: PoolError) -> Self {
        match e {
            PoolError::Threads(_) => CliError::Invalid(e.to_string()),
            PoolError::Start(_) | PoolError::Panicked { .. } => CliError::Failed(e.to_string()),
        }
    }
}

impl From<StoreError> for CliError {
    fn from(e: StoreError) -> Self {
        match e {
            StoreError::Refused { role, .. } => {
                let flag = match role {
                    Role::Out => "--out",
                    Role::Shard | Role::Input => "DIR",
                };
                CliError::Invalid(format!("invalid value for `{flag}`: {e}"))
            }
            StoreError::Io { .. } | StoreError::Serialise(_) | StoreError::Interrupted => {
                CliError::Failed(e.to_string())
            }
        }
    }
}

impl From<ConfigError> for CliError {
    fn from(e: ConfigError) -> Self {
        CliError::Invalid(e.to_string())
    }
}

impl CliError {
    fn exit_code(&self) -> ExitCode {
        match self {
            CliError::Invalid(_) => ExitCode::from(2),
            CliError::Failed(_) => ExitCode::from(1),
        }
    }
}

/// Active Policy Iteration (Akiyama, Hachiya & Sugiyama, IJCAI-09): reproduce the paper's
/// experiments and vary them.
#[derive(Debug, Parser)]
#[command(name = "activepi", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// The chain walk (docs/chain-walk.md §2): Figures 2, 3 and 4.
    Chain {
        #[command(subcommand)]
        command: chain::ChainCommand,
    },
    /// The ball-batting robot (docs/batting-scene.md §3): Figure 6, physics sweeps, replay, physics benchmark.
    Batting {
        #[command(subcommand)]
        command: batting::BattingCommand,
    },
    /// Lagoudakis & Parr's inverted pendulum (docs/pendulum.md): plain LSPI, the method this one
    /// extends.
    Pendulum {
        #[command(subcommand)]
        command: pendulum::PendulumCommand,
    },
    /// The experiments, each with the command that runs it, what it reproduces and its presets.
    Experiments,
    /// Wall time of the paper-scale experiments (`--fig6` adds Figure 6 and its physics floor).
    Bench(bench::BenchArgs),
    /// Rerun the CI-scale suite and compare it with the stored results (`--update` rewrites them).
    Regress(regress::RegressArgs),
    /// Combine the shards of a batting run (`--shard I/N`) into the files of the whole run, or
    /// recompute one whole run's files from its (possibly compressed) trials.
    Merge(merge::MergeArgs),
    /// The equivalence gate: whether two runs of one configuration, made by two builds, agree in
    /// every strategy and iteration (TOST) and in every claim's verdict.
    Equivalence(equivalence::EquivalenceArgs),
}

/// A reader that closes the output early (`activepi batting fig6 --set list | head -3`) makes the
/// next `println!` fail with a broken pipe, which Rust reports as a panic. Like any Unix filter,
/// the command then just stops: exit 0, no message. Every other panic keeps the default report.
fn quiet_on_broken_pipe() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let message = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if message.starts_with("failed printing to stdout") && message.contains("Broken pipe") {
            std::process::exit(0);
        }
        default(info);
    }));
}

/// Parses the command line, runs the command and returns the process exit code.
pub fn main() -> ExitCode {
    quiet_on_broken_pipe();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Chain { command } => chain::run(command),
        Command::Batting { command } => batting::run(command),
        Command::Pendulum { command } => pendulum::run(command),
        Command::Merge(args) => merge::run(args),
        Command::Equivalence(args) => equivalence::run(args),
        Command::Regress(args) => regress::run(args),
        Command::Bench(args) => bench::run(args),
        Command::Experiments => experiments::run(),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("activepi: error: {e}");
            e.exit_code()
        }
    }
}
