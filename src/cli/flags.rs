//! Flags shared by the experiment commands, and how they override a configuration file.

use clap::Args;

use super::output::{read_config, RunOptions};
use super::CliError;
use crate::learning::evaluation::{Estimator, IwcvTag, Nu};
use crate::learning::iteration::JMode;

/// Learning flags shared by every experiment; each overrides the configuration file.
#[derive(Debug, Clone, Args)]
pub struct LearningFlags {
    /// Master seed.
    #[arg(long, allow_negative_numbers = true)]
    pub seed: Option<u64>,
    /// Number of trials (>= 1).
    #[arg(long, allow_negative_numbers = true)]
    pub trials: Option<usize>,
    /// M: episodes per data set (>= 1).
    #[arg(long, short = 'M', allow_negative_numbers = true)]
    pub episodes: Option<usize>,
    /// N: steps per episode (>= 1).
    #[arg(long, short = 'N', allow_negative_numbers = true)]
    pub steps: Option<usize>,
    /// λ: ridge on the per-sample least-squares objective (>= 0; 0 is the literal paper).
    #[arg(long, allow_negative_numbers = true)]
    pub ridge: Option<f64>,
    /// R_J: reward-free draws averaged in J̄ (>= 1).
    #[arg(long, allow_negative_numbers = true)]
    pub criterion_repeats: Option<usize>,
    /// ν: flattening of the importance weights, a number in [0, 1] or `iwcv`.
    #[arg(long, value_parser = parse_nu, allow_negative_numbers = true)]
    pub nu: Option<Nu>,
    /// Estimator: `bellman` (the paper's) or `lstd-q`.
    #[arg(long, value_parser = parse_estimator)]
    pub estimator: Option<Estimator>,
    /// γ: discount factor in (0, 1).
    #[arg(long, allow_negative_numbers = true)]
    pub gamma: Option<f64>,
}

/// Flags of the policy-iteration experiments.
#[derive(Debug, Clone, Args)]
pub struct IterationFlags {
    /// L: policy-iteration steps (>= 1).
    #[arg(long, allow_negative_numbers = true)]
    pub iterations: Option<usize>,
    /// J-mode: `cumulative` (score the estimator actually fitted) or `candidate` (one-step).
    #[arg(long, value_parser = parse_j_mode)]
    pub j_mode: Option<JMode>,
}

/// Parses `--nu`: a number (checked later against [0, 1]) or `iwcv`.
pub fn parse_nu(s: &str) -> Result<Nu, String> {
    if s == "iwcv" {
        return Ok(Nu::Iwcv(IwcvTag::Iwcv));
    }
    s.parse::<f64>().map(Nu::Fixed).map_err(|_| format!("`{s}` is neither a number in [0, 1] nor `iwcv`"))
}

/// Parses `--estimator`: `bellman` or `lstd-q`.
pub fn parse_estimator(s: &str) -> Result<Estimator, String> {
    match s {
        "bellman" => Ok(Estimator::Bellman),
        "lstd-q" => Ok(Estimator::LstdQ),
        _ => Err(format!("`{s}` is not one of: bellman, lstd-q")),
    }
}

/// Parses `--j-mode`: `cumulative` or `candidate`.
pub fn parse_j_mode(s: &str) -> Result<JMode, String> {
    match s {
        "cumulative" => Ok(JMode::Cumulative),
        "candidate" => Ok(JMode::Candidate),
        _ => Err(format!("`{s}` is not one of: cumulative, candidate")),
    }
}

/// The configuration file of `--config`, or the defaults.
pub fn load<T: serde::de::DeserializeOwned + Default>(run: &RunOptions) -> Result<T, CliError> {
    run.config.as_deref().map_or_else(|| Ok(T::default()), read_config)
}

/// Copies every given flag over the configuration field of the same name.
#[macro_export]
macro_rules! set_flags {
    ($cfg:expr, $flags:expr, $($field:ident),*) => {
        $( if let Some(v) = $flags.$field.clone() { $cfg.$field = v; } )*
    };
}
