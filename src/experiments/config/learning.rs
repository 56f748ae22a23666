//! The learning parameters every experiment shares (docs/choices.md §4.1), defined once: each is a
//! field of [`LearningConfig`] (or [`IterationConfig`] for the experiments that iterate), a key of
//! the experiment's `config.toml` at its top level, a dotted `--set` key, and an entry of
//! [`LEARNING_FIELDS`] (or [`ITERATION_FIELDS`]) from which a front end builds the flag that
//! overrides the file, all from one list of fields. The experiments embed these
//! structs with `#[serde(flatten)]` and give them their own defaults; [`crate::experiments::config::file`]
//! reads a file over those defaults and refuses unknown keys.

use serde::{Deserialize, Serialize};

use crate::experiments::config::checked::{count, seed, InvalidParameter};
use crate::learning::criterion::JForm;
use crate::learning::criterion::JMode;
use crate::learning::evaluation::{Estimator, FitParams, Nu};
use crate::learning::iteration::{ApiParams, Improvement};
use crate::learning::policy::CandidateSpec;
use crate::learning::weights::WeightRule;

/// One learning parameter as a front end offers it (docs/choices.md §4.1): its key (the flag is
/// `--key` with `-` for `_`), an optional one-letter flag, its documentation, and how the text of
/// a flag becomes the key's TOML value. The value's range is checked later, with the rest of the
/// configuration; `parse` refuses only what is no value of the key's type.
#[derive(Clone, Copy, Debug)]
pub struct Field {
    /// The configuration key.
    pub key: &'static str,
    /// The one-letter flag, if any.
    pub short: Option<char>,
    /// What the parameter is, with its range.
    pub doc: &'static str,
    /// The flag's text as the key's value.
    pub parse: fn(&str) -> Result<toml::Value, String>,
}

/// A flag's text as a master seed: an integer in 0..=2^63 − 1.
pub fn seed_value(s: &str) -> Result<toml::Value, String> {
    match s.trim().parse::<u64>() {
        Ok(v) if i64::try_from(v).is_ok() => Ok(toml::Value::Integer(v as i64)),
        _ => Err(format!("{s} is not in 0..={}", i64::MAX)),
    }
}

/// A flag's text as a count: a non-negative integer (its range is the key's check).
pub fn count_value(s: &str) -> Result<toml::Value, String> {
    let v: u64 = s.trim().parse().map_err(|e| format!("{e}"))?;
    i64::try_from(v).map(toml::Value::Integer).map_err(|_| format!("{s} is too large"))
}

/// A flag's text as a real number (NaN and infinities pass, for the key's check to name).
pub fn real_value(s: &str) -> Result<toml::Value, String> {
    s.trim().parse::<f64>().map(toml::Value::Float).map_err(|e| format!("{e}"))
}

/// A flag's text as a value of `T`, by `T`'s own parser, written as the configuration file writes it.
pub fn typed_value<T: std::str::FromStr + Serialize>(s: &str) -> Result<toml::Value, String>
where
    T::Err: std::fmt::Display,
{
    let v: T = s.parse().map_err(|e: T::Err| e.to_string())?;
    toml::Value::try_from(v).map_err(|e| e.to_string())
}

/// The first of `shorts` (a field's optional one-letter flag).
const fn first(shorts: &[char]) -> Option<char> {
    match shorts {
        [c, ..] => Some(*c),
        [] => None,
    }
}

/// Defines a configuration struct and the table of its [`Field`]s from one list (docs/choices.md
/// §4.1): each field with its doc comment, optional serde attributes, and `[parser]` or
/// `[parser, short 'X']`.
macro_rules! config_fields {
    (
        $(#[doc = $doc:literal])*
        pub struct $name:ident, fields $table:ident {
            $(
                $(#[doc = $fdoc:literal])*
                $(#[serde($($serde:tt)*)])?
                [$parse:expr $(, short $short:literal)?]
                pub $field:ident: $ty:ty,
            )*
        }
    ) => {
        $(#[doc = $doc])*
        #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
        pub struct $name {
            $( $(#[doc = $fdoc])* $(#[serde($($serde)*)])? pub $field: $ty, )*
        }

        #[doc = concat!("The fields of [`", stringify!($name), "`], in order, for front ends to offer as flags.")]
        pub const $table: &[Field] = &[
            $( Field {
                key: stringify!($field),
                short: first(&[$($short)?]),
                doc: concat!($($fdoc),*),
                parse: $parse,
            }, )*
        ];
    };
}

config_fields! {
    /// The parameters of sample collection and of the fit, shared by every experiment
    /// (docs/method.md §1.4–§1.7). Each experiment starts from [`LearningConfig::paper`] and
    /// states what differs.
    pub struct LearningConfig, fields LEARNING_FIELDS {
        /// Master seed (0 to 2^63 − 1, what a config.toml can hold).
        [seed_value]
        pub seed: u64,
        /// Number of trials (>= 1).
        [count_value]
        pub trials: usize,
        /// M: episodes per data set (>= 1).
        [count_value, short 'M']
        pub episodes: usize,
        /// N: steps per episode (>= 1).
        [count_value, short 'N']
        pub steps: usize,
        /// γ: discount factor in (0, 1).
        [real_value]
        pub gamma: f64,
        /// λ: ridge on the per-sample least-squares objective (in [0, 1e6]; 0 is the literal paper).
        [real_value]
        pub ridge: f64,
        /// Multiple of the minimum-norm cut-off σ_max · (rows + B) · ε (in [1e-6, 1e12]; 1 is the default rule).
        [real_value]
        pub cutoff: f64,
        /// R_J: reward-free draws averaged in J̄ (>= 1).
        [count_value]
        pub criterion_repeats: usize,
        /// J-form (docs/method.md §1.5): `norm` (the weighted sum of squares `(1/n) Σ w ‖L̂ᵀψ̂‖²`, never negative) or
        /// `trace` (the elementwise trace `Σ Û ∘ L̂L̂ᵀ`, which can cancel below zero).
        [typed_value::<JForm>]
        pub j_form: JForm,
        /// ν: flattening of the importance weights, a number in [0, 1] or `iwcv`.
        [typed_value::<Nu>]
        pub nu: Nu,
        /// Estimator: `bellman` (the paper's), `bellman-unpooled` (ψ̂ from each transition's own successor) or `lstd-q`.
        [typed_value::<Estimator>]
        pub estimator: Estimator,
        /// Weights: what is done to the per-decision importance weights before ν (docs/method.md §1.4):
        /// `per-decision` (the paper's, unchanged), `truncated:C` (each capped at C >= 1) or
        /// `self-normalised` (divided by their data set's mean at the same step).
        #[serde(default)]
        [typed_value::<WeightRule>]
        pub weights: WeightRule,
    }
}

config_fields! {
    /// The parameters of the policy-iteration loop itself, for the experiments that iterate
    /// (docs/method.md §1.7).
    pub struct IterationConfig, fields ITERATION_FIELDS {
        /// L: policy-iteration steps (>= 1).
        [count_value]
        pub iterations: usize,
        /// J-mode: `candidate` (the paper's one-step design at every iteration) or `cumulative`
        /// (score the estimator actually fitted, with the stored sets).
        [typed_value::<JMode>]
        pub j_mode: JMode,
    }
}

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
