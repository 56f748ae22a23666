//! `activepi chain fig23` and `activepi chain fig4`: the chain-walk reproduction (SPEC §2).

use std::path::PathBuf;
use std::time::Instant;

use clap::{Args, Subcommand};

use super::output::{read_config, write_run, RunOptions};
use super::CliError;
use crate::experiments::{chain_fig23, chain_fig4};
use crate::learning::evaluation::{Estimator, IwcvTag, Nu};
use crate::learning::iteration::JMode;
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

/// Flags shared by both chain experiments; each overrides the configuration file.
#[derive(Debug, Clone, Args)]
pub struct ChainFlags {
    /// Master seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Number of trials (>= 1).
    #[arg(long)]
    pub trials: Option<usize>,
    /// M: episodes per data set (>= 1).
    #[arg(long, short = 'M')]
    pub episodes: Option<usize>,
    /// N: steps per episode (>= 1).
    #[arg(long, short = 'N')]
    pub steps: Option<usize>,
    /// λ: ridge on the per-sample least-squares objective (>= 0; 0 is the literal paper).
    #[arg(long)]
    pub ridge: Option<f64>,
    /// R_J: reward-free draws averaged in J̄ (>= 1).
    #[arg(long)]
    pub criterion_repeats: Option<usize>,
    /// ν: flattening of the importance weights, a number in [0, 1] or `iwcv`.
    #[arg(long, value_parser = parse_nu)]
    pub nu: Option<Nu>,
    /// Estimator: `bellman` (the paper's) or `lstd-q`.
    #[arg(long, value_parser = parse_estimator)]
    pub estimator: Option<Estimator>,
    /// γ: discount factor in (0, 1).
    #[arg(long)]
    pub gamma: Option<f64>,
}

/// `activepi chain fig23`.
#[derive(Debug, Args)]
pub struct Fig23Args {
    #[command(flatten)]
    flags: ChainFlags,
    #[command(flatten)]
    run: RunOptions,
}

/// `activepi chain fig4`.
#[derive(Debug, Args)]
pub struct Fig4Args {
    #[command(flatten)]
    flags: ChainFlags,
    /// L: policy-iteration steps (>= 1).
    #[arg(long)]
    iterations: Option<usize>,
    /// J-mode: `cumulative` (score the estimator actually fitted) or `candidate` (one-step).
    #[arg(long, value_parser = parse_j_mode)]
    j_mode: Option<JMode>,
    #[command(flatten)]
    run: RunOptions,
}

fn parse_nu(s: &str) -> Result<Nu, String> {
    if s == "iwcv" {
        return Ok(Nu::Iwcv(IwcvTag::Iwcv));
    }
    s.parse::<f64>().map(Nu::Fixed).map_err(|_| format!("`{s}` is neither a number in [0, 1] nor `iwcv`"))
}

fn parse_estimator(s: &str) -> Result<Estimator, String> {
    match s {
        "bellman" => Ok(Estimator::Bellman),
        "lstd-q" => Ok(Estimator::LstdQ),
        _ => Err(format!("`{s}` is not one of: bellman, lstd-q")),
    }
}

fn parse_j_mode(s: &str) -> Result<JMode, String> {
    match s {
        "cumulative" => Ok(JMode::Cumulative),
        "candidate" => Ok(JMode::Candidate),
        _ => Err(format!("`{s}` is not one of: cumulative, candidate")),
    }
}

fn load<T: serde::de::DeserializeOwned + Default>(run: &RunOptions) -> Result<T, CliError> {
    run.config.as_deref().map_or_else(|| Ok(T::default()), read_config)
}

macro_rules! set_flags {
    ($cfg:expr, $flags:expr, $($field:ident),*) => {
        $( if let Some(v) = $flags.$field.clone() { $cfg.$field = v; } )*
    };
}

/// Runs a chain-walk command.
pub fn run(command: ChainCommand) -> Result<(), CliError> {
    let started = Instant::now();
    match command {
        ChainCommand::Fig23(args) => {
            let mut cfg: chain_fig23::Fig23Config = load(&args.run)?;
            let f = &args.flags;
            set_flags!(cfg, f, seed, trials, episodes, steps, ridge, criterion_repeats, nu, estimator, gamma);
            cfg.validate().map_err(|e| CliError::Invalid(e.to_string()))?;
            let out = args.run.out.clone().unwrap_or_else(|| PathBuf::from("results/chain-fig23"));
            let progress = Progress::new("chain fig23", (cfg.trials * cfg.base_policies.len()) as u64, args.run.quiet);
            let output = args.run.in_pool(|| chain_fig23::run(&cfg, &progress))?;
            progress.finish();
            write_run(&out, "chain-fig23", &cfg, cfg.seed, args.run.thread_count(), started, &output, args.run.quiet)
        }
        ChainCommand::Fig4(args) => {
            let mut cfg: chain_fig4::Fig4Config = load(&args.run)?;
            let f = &args.flags;
            set_flags!(cfg, f, seed, trials, episodes, steps, ridge, criterion_repeats, nu, estimator, gamma);
            set_flags!(cfg, args, iterations, j_mode);
            cfg.validate().map_err(|e| CliError::Invalid(e.to_string()))?;
            let out = args.run.out.clone().unwrap_or_else(|| PathBuf::from("results/chain-fig4"));
            let progress = Progress::new("chain fig4", cfg.trials as u64, args.run.quiet);
            let output = args.run.in_pool(|| chain_fig4::run(&cfg, &progress))?;
            progress.finish();
            write_run(&out, "chain-fig4", &cfg, cfg.seed, args.run.thread_count(), started, &output, args.run.quiet)
        }
    }
}
