//! Per-decision importance weights, the rule that tames them on long horizons, and their
//! flattening (docs/method.md §1.4, §1.7):
//! `w_{m,n} = Π_{n'≤n} π(a_{m,n'}|s_{m,n'}) / π̃(a_{m,n'}|s_{m,n'})`, then the [`WeightRule`]
//! (the paper's weights unchanged by default), then optionally raised to ν ∈ [0, 1].

use serde::{Deserialize, Serialize};

use super::dataset::Dataset;
use super::params::{invalid, InvalidParameter};
use super::policy::Policy;

/// What is done to the per-decision weights before ν flattens them (docs/method.md §1.4, a
/// choice): over 100–500 steps a product of ratios degenerates, a few samples carrying almost all
/// the weight. Written `per-decision`, `truncated:C` and `self-normalised`.
///
/// ```
/// use activepi::learning::weights::WeightRule;
/// assert_eq!("truncated:10".parse::<WeightRule>(), Ok(WeightRule::Truncated(10.0)));
/// assert_eq!(WeightRule::SelfNormalised.to_string(), "self-normalised");
/// assert!("truncated:0.5".parse::<WeightRule>().is_err()); // C >= 1: a cap below 1 would cut on-policy weights
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum WeightRule {
    /// The paper's per-decision weights, unchanged (default).
    #[default]
    PerDecision,
    /// Each weight capped at C ≥ 1: `min(w, C)`.
    Truncated(f64),
    /// Each weight divided by the mean weight of its data set's episodes at the same step,
    /// `w_{m,n} / ((1/M_n) Σ_{m'} w_{m',n})` over the M_n episodes that reach step n: the weights
    /// of every step then average 1.
    SelfNormalised,
}

impl WeightRule {
    /// The largest cap C a truncated rule takes.
    pub const MAX_CAP: f64 = 1e12;

    /// Checks C of a truncated rule: a finite number in [1, [`WeightRule::MAX_CAP`]].
    pub fn check(&self, param: &str) -> Result<(), InvalidParameter> {
        match *self {
            WeightRule::Truncated(c) if !(c.is_finite() && (1.0..=Self::MAX_CAP).contains(&c)) => {
                Err(invalid(param, self, &Self::allowed()))
            }
            _ => Ok(()),
        }
    }

    fn allowed() -> String {
        format!("per-decision, truncated:C (C a number in [1, {:e}]) or self-normalised", Self::MAX_CAP)
    }

    /// Applies the rule to `weights`, the per-decision weights of `set` (episode-major, as
    /// [`importance_weights`] gives them); refuses weights that are not one per transition of `set`.
    pub fn apply<S>(&self, set: &Dataset<S>, weights: &mut [f64]) -> Result<(), InvalidParameter> {
        if weights.len() != set.transitions() {
            let allowed = format!("{} weights, one per transition of the data set", set.transitions());
            return Err(invalid("weights", format!("{} weights", weights.len()), &allowed));
        }
        match *self {
            WeightRule::PerDecision => {}
            WeightRule::Truncated(c) => weights.iter_mut().for_each(|w| *w = w.min(c)),
            WeightRule::SelfNormalised => {
                // Per step n: the largest weight, how many reach n, how many are infinite, and
                // the sum of the weights divided by the largest (so that the sum cannot overflow).
                let longest = set.episodes.iter().map(|e| e.actions.len()).max().unwrap_or(0);
                let mut largest = vec![0.0f64; longest];
                let (mut count, mut infinite) = (vec![0usize; longest], vec![0usize; longest]);
                for_each_step(set, weights, |n, w| {
                    largest[n] = largest[n].max(*w);
                    count[n] += 1;
                    infinite[n] += usize::from(w.is_infinite());
                });
                let mut scaled_sum = vec![0.0; longest];
                for_each_step(set, weights, |n, w| {
                    if largest[n].is_finite() && largest[n] > 0.0 {
                        scaled_sum[n] += *w / largest[n];
                    }
                });
                for_each_step(set, weights, |n, w| {
                    let m = count[n] as f64;
                    *w = if infinite[n] > 0 {
                        // The limit of the normalised weights: the infinite ones share the mass.
                        if w.is_infinite() {
                            m / infinite[n] as f64
                        } else {
                            0.0
                        }
                    } else if largest[n] > 0.0 {
                        *w / largest[n] * (m / scaled_sum[n])
                    } else {
                        // A step whose weights are all 0 keeps them 0.
                        0.0
                    };
                });
            }
        }
        Ok(())
    }
}

impl std::fmt::Display for WeightRule {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            WeightRule::PerDecision => write!(f, "per-decision"),
            WeightRule::Truncated(c) => write!(f, "truncated:{c}"),
            WeightRule::SelfNormalised => write!(f, "self-normalised"),
        }
    }
}

impl std::str::FromStr for WeightRule {
    type Err = InvalidParameter;
    fn from_str(s: &str) -> Result<Self, InvalidParameter> {
        let rule = match s.trim() {
            "per-decision" => WeightRule::PerDecision,
            "self-normalised" => WeightRule::SelfNormalised,
            other => match other.strip_prefix("truncated:").map(|c| c.trim().parse::<f64>()) {
                Some(Ok(c)) => WeightRule::Truncated(c),
                _ => return Err(invalid("weights", s, &Self::allowed())),
            },
        };
        rule.check("weights")?;
        Ok(rule)
    }
}

impl From<WeightRule> for String {
    fn from(rule: WeightRule) -> String {
        rule.to_string()
    }
}

impl TryFrom<String> for WeightRule {
    type Error = InvalidParameter;
    fn try_from(s: String) -> Result<Self, InvalidParameter> {
        s.parse()
    }
}

/// Calls `f(n, w)` for every weight of `weights` (episode-major over `set`) with its step n.
fn for_each_step<S>(set: &Dataset<S>, weights: &mut [f64], mut f: impl FnMut(usize, &mut f64)) {
    let mut offset = 0;
    for e in &set.episodes {
        for (n, w) in weights[offset..offset + e.actions.len()].iter_mut().enumerate() {
            f(n, w);
        }
        offset += e.actions.len();
    }
}

/// The per-decision importance weights of every transition of `set` (episode-major), with the
/// evaluation policy `pi` in the numerator and the set's own behaviour policy in the denominator.
pub fn importance_weights<S>(set: &Dataset<S>, pi: &Policy<S>) -> Vec<f64> {
    let na = pi.num_actions();
    let mut p_eval = [0.0; super::environment::MAX_ACTIONS];
    let mut p_behaviour = [0.0; super::environment::MAX_ACTIONS];
    let (p_eval, p_behaviour) = (&mut p_eval[..na], &mut p_behaviour[..na]);
    let mut weights = Vec::with_capacity(set.transitions());
    for episode in &set.episodes {
        let mut w = 1.0;
        for (s, &a) in episode.states.iter().zip(&episode.actions) {
            pi.probs(s, p_eval);
            set.behaviour.probs(s, p_behaviour);
            w *= p_eval[a] / p_behaviour[a];
            weights.push(w);
        }
    }
    weights
}

/// The weights of `set` under `rule`: [`importance_weights`], then [`WeightRule::apply`].
pub fn ruled_weights<S>(set: &Dataset<S>, pi: &Policy<S>, rule: WeightRule) -> Vec<f64> {
    let mut weights = importance_weights(set, pi);
    rule.apply(set, &mut weights).expect("importance_weights gives one weight per transition");
    weights
}

/// Flattened weights `w^ν` (ν = 1 leaves them unchanged, ν = 0 makes them all one).
pub fn flatten(weights: &[f64], nu: f64) -> Vec<f64> {
    if nu == 1.0 {
        weights.to_vec()
    } else {
        weights.iter().map(|w| w.powf(nu)).collect()
    }
}

/// Kish's effective sample size `(Σ w)² / Σ w²` of `weights` (docs/method.md §1.4): n for equal
/// weights, 1 when one sample carries them all, 0 when every weight is 0.
///
/// ```
/// use activepi::learning::weights::effective_sample_size;
/// assert_eq!(effective_sample_size(&[2.0; 8]), 8.0);
/// assert_eq!(effective_sample_size(&[0.0, 5.0, 0.0]), 1.0);
/// assert_eq!(effective_sample_size(&[0.0, 0.0]), 0.0);
/// ```
pub fn effective_sample_size(weights: &[f64]) -> f64 {
    // Scaled by the largest weight, so that weights near f64::MAX do not overflow the squares.
    let largest = weights.iter().fold(0.0f64, |m, w| m.max(*w));
    if !(largest > 0.0 && largest.is_finite()) {
        return 0.0;
    }
    let (sum, squares) = weights.iter().map(|w| w / largest).fold((0.0, 0.0), |(s, q), w| (s + w, q + w * w));
    if squares > 0.0 {
        sum * sum / squares
    } else {
        0.0
    }
}
