//! The learning parameters every experiment shares (docs/choices.md §4.1), defined once: each is a
//! field of [`LearningConfig`] (or [`IterationConfig`] for the experiments that iterate), a key of
//! the experiment's `config.toml` at its top level, a dotted `--set` key, and a command-line flag that overrides the file,
//! all from one list of fields ([`crate::learning_fields`], [`crate::iteration_fields`]). The experiments embed these
//! structs with `#[serde(flatten)]` and give them their own defaults; [`crate::experiments::config::file`]
//! reads a file over those defaults and refuses unknown keys.

use serde::{Deserialize, Serialize};

use crate::experiments::config::checked::{count, seed, InvalidParameter};
use crate::learning::criterion::JForm;
use crate::learning::evaluation::{Estimator, FitParams, Nu};
use crate::learning::iteration::{ApiParams, Improvement};
use crate::learning::policy::CandidateSpec;
use crate::learning::weights::WeightRule;

/// Defines a configuration struct from one list of fields (docs/choices.md §4.1): each field with
/// its doc comment and the clap attributes of its command-line flag, which the command line's
/// flags (`src/cli/flags.rs`) read from the same list and this definition leaves out.
macro_rules! config_struct {
    (
        $(#[doc = $doc:expr])*
        pub struct $name:ident, flags $flags:ident {
            $(
                $(#[doc = $fdoc:expr])*
                $(#[serde($($serde:tt)*)])?
                #[arg($($arg:tt)*)]
                pub $field:ident: $ty:ty,
            )*
        }
    ) => {
        $(#[doc = $doc])*
        #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
        pub struct $name {
            $( $(#[doc = $fdoc])* $(#[serde($($serde)*)])? pub $field: $ty, )*
        }
    };
}

/// The fields of [`LearningConfig`](crate::experiments::config::learning::LearningConfig), given to the macro `$define`: the one
/// list from which the library defines the configuration and the command line its flags.
#[macro_export]
macro_rules! learning_fields {
    ($define:ident) => {
        $define! {
            /// The parameters of sample collection and of the fit, shared by every experiment
            /// (docs/method.md §1.4–§1.7). Each experiment starts from [`LearningConfig::paper`] and
            /// states what differs.
            pub struct LearningConfig, flags LearningFlags {
                /// Master seed (0 to 2^63 − 1, what a config.toml can hold).
                #[arg(long, allow_negative_numbers = true, value_parser = clap::value_parser!(u64).range(0..=i64::MAX as u64))]
                pub seed: u64,
                /// Number of trials (>= 1).
                #[arg(long, allow_negative_numbers = true)]
                pub trials: usize,
                /// M: episodes per data set (>= 1).
                #[arg(long, short = 'M', allow_negative_numbers = true)]
                pub episodes: usize,
                /// N: steps per episode (>= 1).
                #[arg(long, short = 'N', allow_negative_numbers = true)]
                pub steps: usize,
                /// γ: discount factor in (0, 1).
                #[arg(long, allow_negative_numbers = true)]
                pub gamma: f64,
                /// λ: ridge on the per-sample least-squares objective (in [0, 1e6]; 0 is the literal paper).
                #[arg(long, allow_negative_numbers = true)]
                pub ridge: f64,
                /// Multiple of the minimum-norm cut-off σ_max · (rows + B) · ε (in [1e-6, 1e12]; 1 is the default rule).
                #[arg(long, allow_negative_numbers = true)]
                pub cutoff: f64,
                /// R_J: reward-free draws averaged in J̄ (>= 1).
                #[arg(long, allow_negative_numbers = true)]
                pub criterion_repeats: usize,
                /// J-form (docs/method.md §1.5): `norm` (the weighted sum of squares `(1/n) Σ w ‖L̂ᵀψ̂‖²`, never negative) or
                /// `trace` (the elementwise trace `Σ Û ∘ L̂L̂ᵀ`, which can cancel below zero).
                #[arg(long)]
                pub j_form: $crate::learning::criterion::JForm,
                /// ν: flattening of the importance weights, a number in [0, 1] or `iwcv`.
                #[arg(long, allow_negative_numbers = true)]
                pub nu: $crate::learning::evaluation::Nu,
                /// Estimator: `bellman` (the paper's), `bellman-unpooled` (ψ̂ from each transition's own successor) or `lstd-q`.
                #[arg(long)]
                pub estimator: $crate::learning::evaluation::Estimator,
                /// Weights: what is done to the per-decision importance weights before ν (docs/method.md §1.4):
                /// `per-decision` (the paper's, unchanged), `truncated:C` (each capped at C >= 1) or
                /// `self-normalised` (divided by their data set's mean at the same step).
                #[serde(default, skip_serializing_if = "WeightRule::is_per_decision")]
                #[arg(long)]
                pub weights: $crate::learning::weights::WeightRule,
            }
        }
    };
}

learning_fields!(config_struct);

/// The fields of [`IterationConfig`](crate::experiments::config::learning::IterationConfig), given to the macro `$define`, as [`crate::learning_fields`].
#[macro_export]
macro_rules! iteration_fields {
    ($define:ident) => {
        $define! {
            /// The parameters of the policy-iteration loop itself, for the experiments that iterate
            /// (docs/method.md §1.7).
            pub struct IterationConfig, flags IterationFlags {
                /// L: policy-iteration steps (>= 1).
                #[arg(long, allow_negative_numbers = true)]
                pub iterations: usize,
                /// J-mode: `candidate` (the paper's one-step design at every iteration) or `cumulative`
                /// (score the estimator actually fitted, with the stored sets).
                #[arg(long)]
                pub j_mode: $crate::learning::iteration::JMode,
            }
        }
    };
}

iteration_fields!(config_struct);

impl LearningConfig {
    /// The paper's chain-walk values (docs/chain-walk.md §2.2, as [`ApiParams::paper`]): seed 1,
    /// 150 trials, M = N = 5, γ = 0.9, λ = 0, R_J = 5, ν = 1 and the Bellman-residual
    /// estimator. Each experiment changes what differs with struct update syntax, so a new field
    /// gets its default here, once.
    pub fn paper() -> Self {
        LearningConfig {
            seed: 1,
            trials: 150,
            episodes: 5,
            steps: 5,
            gamma: 0.9,
            ridge: 0.0,
            cutoff: 1.0,
            criterion_repeats: 5,
            j_form: JForm::Norm,
            nu: Nu::Fixed(1.0),
            estimator: Estimator::Bellman,
            weights: WeightRule::PerDecision,
        }
    }

    /// The fit's parameters.
    pub fn fit(&self) -> FitParams {
        FitParams {
            gamma: self.gamma,
            ridge: self.ridge,
            cutoff: self.cutoff,
            nu: self.nu,
            estimator: self.estimator,
            weights: self.weights,
        }
    }

    /// The loop's parameters with `iteration`, `candidates` and `improvement`.
    pub fn api_params(
        &self,
        iteration: &IterationConfig,
        candidates: &[CandidateSpec],
        improvement: Improvement,
    ) -> ApiParams {
        ApiParams {
            iterations: iteration.iterations,
            episodes: self.episodes,
            steps: self.steps,
            criterion_repeats: self.criterion_repeats,
            j_mode: iteration.j_mode,
            j_form: self.j_form,
            fit: self.fit(),
            candidates: candidates.to_vec(),
            improvement,
        }
    }

    /// Checks what [`ApiParams::check`] does not see: the seed and the trial count. The rest is
    /// checked on the [`ApiParams`] it builds.
    pub fn validate(&self) -> Result<(), InvalidParameter> {
        seed("seed", self.seed)?;
        count("trials", self.trials)
    }
}
