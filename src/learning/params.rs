//! The primitive checks of the learning core's parameters (docs/choices.md §4: a bad value is
//! named with its allowed range before anything runs): counts, seeds, ranges, discounts and
//! labels. Each composite check sits beside its type and uses these:
//! [`super::iteration::ApiParams::check`] (which guards [`super::iteration::Learner::new`], so a
//! library user gets an [`InvalidParameter`] instead of a panic), the candidates' in
//! `policy`, ν's in `evaluation`; the experiments check their configurations with the same
//! functions.

use serde::de::{value::Error as ValueError, DeserializeOwned, IntoDeserializer};
use thiserror::Error;

/// A parameter outside its allowed range.
#[derive(Clone, Debug, Error, PartialEq)]
#[error("invalid value for `{param}`: {value} (allowed: {allowed})")]
pub struct InvalidParameter {
    /// The parameter's name as the user spells it.
    pub param: String,
    /// The offending value.
    pub value: String,
    /// The allowed range.
    pub allowed: String,
}

/// An [`InvalidParameter`] error.
pub fn invalid(param: &str, value: impl ToString, allowed: &str) -> InvalidParameter {
    InvalidParameter { param: param.to_string(), value: value.to_string(), allowed: allowed.to_string() }
}

/// The largest count (trials, episodes, steps, …) a run takes.
pub const MAX_COUNT: usize = 1_000_000;

/// The most transitions one data set holds (episodes × steps), so that a run fits in memory.
pub const MAX_TRANSITIONS: usize = 10_000_000;

/// The largest ridge λ: n·λ stays finite, and far beyond it θ̂ is 0 to every printed digit.
pub const MAX_RIDGE: f64 = 1e6;

/// The largest offset of the ε-greedy schedule: beyond it every ε_l rounds to 0 in any case.
pub const MAX_OFFSET: i32 = 1100;

/// A count in 1..=[`MAX_COUNT`].
pub fn count(param: &str, value: usize) -> Result<(), InvalidParameter> {
    if !(1..=MAX_COUNT).contains(&value) {
        return Err(invalid(param, value, &format!("an integer in 1..={MAX_COUNT}")));
    }
    Ok(())
}

/// A master seed: any integer a `config.toml` can hold, 0..=2^63 − 1.
pub fn seed(param: &str, value: u64) -> Result<(), InvalidParameter> {
    if i64::try_from(value).is_err() {
        return Err(invalid(param, value, &format!("an integer in 0..={}", i64::MAX)));
    }
    Ok(())
}

/// A finite number in `[lo, hi]`.
pub fn in_range(param: &str, value: f64, lo: f64, hi: f64) -> Result<(), InvalidParameter> {
    if !(value.is_finite() && value >= lo && value <= hi) {
        return Err(invalid(param, format!("{value:?}"), &format!("a number in [{lo}, {hi}]")));
    }
    Ok(())
}

/// γ ∈ (0, 1).
pub fn discount(param: &str, value: f64) -> Result<(), InvalidParameter> {
    if !(value.is_finite() && value > 0.0 && value < 1.0) {
        return Err(invalid(param, format!("{value:?}"), "a number in (0, 1)"));
    }
    Ok(())
}

/// Parses a unit variant of parameter `param` by the name configuration files give it (its serde
/// name), so that flags and files spell every label one way: `"lstd-q"` →
/// [`Estimator::LstdQ`](super::evaluation::Estimator). A name that is not a variant is an
/// [`InvalidParameter`] listing the variants.
pub fn parse_variant<T: DeserializeOwned>(param: &str, s: &str) -> Result<T, InvalidParameter> {
    T::deserialize(IntoDeserializer::<ValueError>::into_deserializer(s.trim())).map_err(|e| {
        let message = e.to_string();
        let allowed = message.split_once("expected ").map_or(message.as_str(), |(_, rest)| rest).to_string();
        invalid(param, s, &allowed)
    })
}
