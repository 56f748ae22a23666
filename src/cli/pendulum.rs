//! `activepi pendulum lspi`: plain LSPI on Lagoudakis & Parr's inverted pendulum (docs/pendulum.md).

use clap::{Args, Subcommand};

use super::output::RunOptions;
use super::CliError;
use activepi::experiments::config::checked::Checked;
use activepi::experiments::error::ExperimentError;
use activepi::experiments::pendulum::{run_into, PendulumConfig, EXPERIMENT};

/// The inverted pendulum.
#[derive(Debug, Subcommand)]
pub enum PendulumCommand {
    /// LSPI's balancing steps against the number of random training episodes (Lagoudakis & Parr
    /// 2003, §9.1): runs at every count, each tested for up to 3,000 steps.
    Lspi(LspiArgs),
}

/// `activepi pendulum lspi`.
#[derive(Debug, Args)]
pub struct LspiArgs {
    /// The master seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Runs per number of training episodes (>= 1; default 100).
    #[arg(long)]
    runs: Option<usize>,
    /// The numbers of random training episodes, ascending, comma-separated (default 50,100,...,1000).
    #[arg(long, value_name = "LIST", value_delimiter = ',')]
    episodes: Option<Vec<usize>>,
    /// Steps after which a test counts as balanced (>= 1; default 3000).
    #[arg(long)]
    test_steps: Option<usize>,
    #[command(flatten)]
    run: RunOptions,
}

/// Runs a pendulum command.
pub fn run(command: PendulumCommand) -> Result<(), CliError> {
    let PendulumCommand::Lspi(args) = command;
    let mut keys = toml::Table::new();
    let mut put = |key: &str, value: Option<toml::Value>| {
        if let Some(v) = value {
            keys.insert(key.into(), v);
        }
    };
    put("seed", args.seed.map(|s| toml::Value::Integer(s as i64)));
    put("runs", args.runs.map(|n| toml::Value::Integer(n as i64)));
    put("test_steps", args.test_steps.map(|n| toml::Value::Integer(n as i64)));
    put("episodes", args.episodes.map(|l| toml::Value::try_from(l).expect("counts are TOML")));
    let cfg = args.run.layered(PendulumConfig::default(), keys, &[], &[])?;
    let cfg = Checked::new(cfg).map_err(ExperimentError::from)?;
    let dir = args.run.out_dir(&EXPERIMENT);
    let progress = super::progress::progress(EXPERIMENT.name(), (cfg.runs * cfg.episodes.len()) as u64, args.run.quiet);
    let threads = args.run.thread_count();
    let manifest =
        args.run.in_pool(|| run_into(&cfg, &dir, args.run.force, threads, &progress))?.map_err(CliError::from)?;
    if !args.run.quiet {
        eprintln!("{EXPERIMENT}: wrote {} in {:.2} s", dir.display(), manifest.timing.wall_time_s);
    }
    Ok(())
}
