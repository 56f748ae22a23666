//! Checked parameters of the learning core (docs/choices.md §4: a bad value is named with its
//! allowed range before anything runs). [`ApiParams::check`] guards [`super::iteration::Learner::new`],
//! so a library user gets an [`InvalidParameter`] instead of a panic; the experiments check their
//! configurations with the same functions.

use serde::de::{value::Error as ValueError, DeserializeOwned, IntoDeserializer};
use thiserror::Error;

use super::evaluation::Nu;
use super::iteration::{ApiParams, Improvement, Strategy};
use super::policy::{CandidateSpec, MAX_ACTIONS};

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

/// ν ∈ [0, 1] or `iwcv`.
pub fn nu(param: &str, value: Nu) -> Result<(), InvalidParameter> {
    match value {
        Nu::Fixed(v) => in_range(param, v, 0.0, 1.0),
        Nu::Iwcv(_) => Ok(()),
    }
}

/// IWCV chooses ν for the paper's estimator only: LSTD-Q takes a fixed ν.
pub fn nu_for_estimator(nu: Nu, estimator: crate::learning::evaluation::Estimator) -> Result<(), InvalidParameter> {
    if matches!(nu, Nu::Iwcv(_)) && estimator == crate::learning::evaluation::Estimator::LstdQ {
        return Err(invalid(
            "nu",
            "iwcv",
            "a number in [0, 1] with estimator = lstd-q (iwcv needs estimator = bellman)",
        ));
    }
    Ok(())
}

impl ApiParams {
    /// Checks every parameter of the policy-iteration loop (docs/method.md §1.4–§1.7) for an
    /// environment with `num_actions` actions: counts in 1..=[`MAX_COUNT`], at most
    /// [`MAX_TRANSITIONS`] per data set, γ ∈ (0, 1), λ ∈ [0, [`MAX_RIDGE`]], ν, IWCV only with the Bellman
    /// estimator, the candidates, the improvement rule, and 1..=[`MAX_ACTIONS`] actions.
    pub fn check(&self, num_actions: usize) -> Result<(), InvalidParameter> {
        if !(1..=MAX_ACTIONS).contains(&num_actions) {
            return Err(invalid("num_actions", num_actions, &format!("an integer in 1..={MAX_ACTIONS}")));
        }
        for (name, v) in [
            ("iterations", self.iterations),
            ("episodes", self.episodes),
            ("steps", self.steps),
            ("criterion_repeats", self.criterion_repeats),
        ] {
            count(name, v)?;
        }
        if self.episodes * self.steps > MAX_TRANSITIONS {
            let value = format!("{} episodes x {} steps", self.episodes, self.steps);
            return Err(invalid("episodes", value, &format!("episodes x steps <= {MAX_TRANSITIONS}")));
        }
        discount("gamma", self.fit.gamma)?;
        in_range("ridge", self.fit.ridge, 0.0, MAX_RIDGE)?;
        in_range("cutoff", self.fit.cutoff, 1e-6, 1e12)?;
        nu("nu", self.fit.nu)?;
        nu_for_estimator(self.fit.nu, self.fit.estimator)?;
        candidates("candidates", &self.candidates, num_actions)?;
        improvement(self.improvement)
    }
}

/// A softmax improvement needs τ > 0; the ε schedule's offset lies in −1..=[`MAX_OFFSET`], so
/// that every ε_l = 2^−(l + offset) of l ≥ 1 lies in [0, 1].
pub fn improvement(rule: Improvement) -> Result<(), InvalidParameter> {
    match rule {
        Improvement::Softmax { tau } if !(tau.is_finite() && tau > 0.0) => {
            Err(invalid("improvement.tau", tau, "a finite number > 0"))
        }
        Improvement::EpsilonGreedy { offset, .. } if !(-1..=MAX_OFFSET).contains(&offset) => Err(invalid(
            "improvement.offset",
            offset,
            &format!("an integer in -1..={MAX_OFFSET} (so that every epsilon 2^-(l + offset) lies in [0, 1])"),
        )),
        _ => Ok(()),
    }
}

/// Candidates (ε, α, μ): at least one, ε and μ in [0, 1], α a valid action when μ > 0.
pub fn candidates(param: &str, specs: &[CandidateSpec], num_actions: usize) -> Result<(), InvalidParameter> {
    if specs.is_empty() {
        return Err(invalid(param, "[]", "at least one candidate"));
    }
    for (k, c) in specs.iter().enumerate() {
        let key = |field: &str| format!("{param}.{}.{field}", k + 1);
        in_range(&key("epsilon"), c.epsilon, 0.0, 1.0)?;
        in_range(&key("mu"), c.mu, 0.0, 1.0)?;
        match c.alpha {
            Some(a) if a >= num_actions => {
                return Err(invalid(&key("alpha"), a, &format!("an action index in 0..{num_actions}")))
            }
            None if c.mu > 0.0 => return Err(invalid(&key("alpha"), "none", "an action index when mu > 0")),
            _ => {}
        }
    }
    Ok(())
}

/// The strategies of a run: at least one, none twice, and every fixed one naming a candidate.
pub fn strategies(param: &str, list: &[Strategy], candidates: usize) -> Result<(), InvalidParameter> {
    let allowed = format!("a non-empty list of distinct strategies from AL, k=1..k={candidates}, on-policy, random");
    if list.is_empty() {
        return Err(invalid(param, "[]", &allowed));
    }
    for (i, s) in list.iter().enumerate() {
        if matches!(s, Strategy::Fixed(k) if *k >= candidates) || list[..i].contains(s) {
            return Err(invalid(param, s, &allowed));
        }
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
