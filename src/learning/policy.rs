//! Policies π(a|s) (docs/method.md §1.1, §1.6): greedy with lowest-index ties, ε-greedy, softmax, uniform, and
//! the (ε, α, μ) candidate mixture used as sampling policies.

use std::fmt;
use std::sync::Arc;

use rand::Rng;

use super::basis::Basis;
use super::environment::MAX_ACTIONS;
use super::error::Fault;
use super::params::{in_range, invalid, InvalidParameter};

/// The linear model Q̂(s, a; θ) = θᵀφ(s, a) (docs/method.md §1.1).
pub struct LinearQ<S> {
    /// θ, one weight per basis function.
    pub theta: Vec<f64>,
    /// φ.
    pub basis: Arc<dyn Basis<S>>,
}

impl<S> Clone for LinearQ<S> {
    fn clone(&self) -> Self {
        Self { theta: self.theta.clone(), basis: Arc::clone(&self.basis) }
    }
}

impl<S> LinearQ<S> {
    /// Q̂(s, a) for every action, written into `q` (length |A|).
    pub fn values(&self, s: &S, q: &mut [f64]) {
        self.basis.q_values(s, &self.theta, q);
    }
}

/// How a policy picks its greedy action b(s).
pub enum Greedy<S> {
    /// argmax_a Q̂(s, a), ties to the lowest action index (docs/method.md §1.1, a choice).
    Linear(LinearQ<S>),
    /// argmax_a Q̂(s, a) with exact ties split: an ε-greedy policy shares its greedy mass 1 − ε
    /// equally among the actions of equal largest Q̂ (docs/method.md §1.1, `ties = "split"`);
    /// b(s) itself, for a deterministic rollout, is the lowest of them.
    LinearSplit(LinearQ<S>),
    /// A fixed deterministic rule, e.g. the chain walk's base policies of Figures 2 and 3.
    Fixed(Arc<dyn Fn(&S) -> usize + Send + Sync>),
}

impl<S> Clone for Greedy<S> {
    fn clone(&self) -> Self {
        match self {
            Greedy::Linear(q) => Greedy::Linear(q.clone()),
            Greedy::LinearSplit(q) => Greedy::LinearSplit(q.clone()),
            Greedy::Fixed(f) => Greedy::Fixed(Arc::clone(f)),
        }
    }
}

impl<S> Greedy<S> {
    /// b(s).
    pub fn action(&self, s: &S, num_actions: usize) -> usize {
        match self {
            Greedy::Linear(q) | Greedy::LinearSplit(q) => {
                let mut values = [0.0; MAX_ACTIONS];
                q.values(s, &mut values[..num_actions]);
                argmax_lowest(&values[..num_actions])
            }
            Greedy::Fixed(f) => f(s),
        }
    }

    /// The linear model this rule follows, if it follows one.
    pub fn linear(&self) -> Option<&LinearQ<S>> {
        match self {
            Greedy::Linear(q) | Greedy::LinearSplit(q) => Some(q),
            Greedy::Fixed(_) => None,
        }
    }
}

/// How ties between actions of equal largest Q̂ are broken (docs/method.md §1.1, a choice).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Ties {
    /// To the lowest action index (the default).
    #[default]
    Lowest,
    /// The greedy mass split equally among the tied actions.
    Split,
}

impl Ties {
    /// True for the default rule (so that configurations that keep it are written as before).
    pub fn is_lowest(&self) -> bool {
        *self == Ties::Lowest
    }

    /// The greedy rule of `q` under this tie rule.
    pub fn greedy<S>(self, q: LinearQ<S>) -> Greedy<S> {
        match self {
            Ties::Lowest => Greedy::Linear(q),
            Ties::Split => Greedy::LinearSplit(q),
        }
    }
}

/// Index of the largest value; ties go to the lowest index.
pub fn argmax_lowest(values: &[f64]) -> usize {
    let mut best = 0;
    for (i, &v) in values.iter().enumerate().skip(1) {
        if v > values[best] {
            best = i;
        }
    }
    best
}

/// A stochastic policy over `num_actions` discrete actions.
pub enum Policy<S> {
    /// π(a|s) = 1/|A|.
    Uniform {
        /// |A|.
        num_actions: usize,
    },
    /// π(a|s) = ε/|A| + (1−ε)·I(a = b(s)) (docs/method.md §1.1); ε = 0 is the greedy policy.
    EpsilonGreedy {
        /// The greedy action rule.
        greedy: Greedy<S>,
        /// ε ∈ [0, 1].
        epsilon: f64,
        /// |A|.
        num_actions: usize,
    },
    /// π(a|s) ∝ exp(Q̂(s, a)/τ) (docs/method.md §1.1).
    Softmax {
        /// The Q̂ the probabilities follow.
        q: LinearQ<S>,
        /// The temperature τ > 0.
        tau: f64,
        /// |A|.
        num_actions: usize,
    },
    /// π(a|s) = μ·I(a = α) + (1−μ)·rest(a|s): the candidate sampling policy of docs/method.md §1.6.
    Mixture {
        /// μ, the probability of the fixed action.
        mu: f64,
        /// α, the fixed action.
        alpha: usize,
        /// The policy followed otherwise.
        rest: Box<Policy<S>>,
    },
    /// Any fixed stochastic policy, given by a function that writes π(·|s) (for example a table);
    /// its greedy action is its most probable one.
    Fixed {
        /// Writes π(·|s) into its slice.
        probs: FixedProbs<S>,
        /// |A|.
        num_actions: usize,
    },
}

/// The probability function of [`Policy::Fixed`].
pub type FixedProbs<S> = Arc<dyn Fn(&S, &mut [f64]) + Send + Sync>;

impl<S> Clone for Policy<S> {
    fn clone(&self) -> Self {
        match self {
            Policy::Uniform { num_actions } => Policy::Uniform { num_actions: *num_actions },
            Policy::EpsilonGreedy { greedy, epsilon, num_actions } => {
                Policy::EpsilonGreedy { greedy: greedy.clone(), epsilon: *epsilon, num_actions: *num_actions }
            }
            Policy::Softmax { q, tau, num_actions } => {
                Policy::Softmax { q: q.clone(), tau: *tau, num_actions: *num_actions }
            }
            Policy::Mixture { mu, alpha, rest } => Policy::Mixture { mu: *mu, alpha: *alpha, rest: rest.clone() },
            Policy::Fixed { probs, num_actions } => {
                Policy::Fixed { probs: Arc::clone(probs), num_actions: *num_actions }
            }
        }
    }
}

impl<S> fmt::Debug for Policy<S> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Policy::Uniform { num_actions } => write!(f, "Uniform({num_actions})"),
            Policy::EpsilonGreedy { epsilon, .. } => write!(f, "EpsilonGreedy(ε = {epsilon})"),
            Policy::Softmax { tau, .. } => write!(f, "Softmax(τ = {tau})"),
            Policy::Mixture { mu, alpha, rest } => write!(f, "Mixture(μ = {mu}, α = {alpha}, {rest:?})"),
            Policy::Fixed { num_actions, .. } => write!(f, "Fixed({num_actions})"),
        }
    }
}

/// a ~ `probs` with one uniform number from `rng` (inverse CDF over action indices).
fn draw(probs: &[f64], rng: &mut impl Rng) -> usize {
    let u: f64 = rng.random();
    let mut acc = 0.0;
    for (a, p) in probs.iter().enumerate() {
        acc += p;
        if u < acc {
            return a;
        }
    }
    probs.iter().rposition(|&p| p > 0.0).unwrap_or(0)
}

/// A candidate sampling policy (ε_k, α_k, μ_k) of docs/method.md §1.6; `alpha = None` means μ must be 0
/// (the batting table's "–").
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CandidateSpec {
    /// ε_k of the ε-greedy part.
    pub epsilon: f64,
    /// α_k, the fixed action (0-based), if any.
    pub alpha: Option<usize>,
    /// μ_k, the probability of taking α_k.
    pub mu: f64,
}

impl From<(f64, Option<usize>, f64)> for CandidateSpec {
    /// The candidate (ε, α, μ).
    fn from((epsilon, alpha, mu): (f64, Option<usize>, f64)) -> Self {
        CandidateSpec { epsilon, alpha, mu }
    }
}

impl<S> Policy<S> {
    /// |A|.
    pub fn num_actions(&self) -> usize {
        match self {
            Policy::Uniform { num_actions }
            | Policy::EpsilonGreedy { num_actions, .. }
            | Policy::Softmax { num_actions, .. }
            | Policy::Fixed { num_actions, .. } => *num_actions,
            Policy::Mixture { rest, .. } => rest.num_actions(),
        }
    }

    /// The basis of the linear model this policy follows, if it follows one.
    pub fn basis(&self) -> Option<&Arc<dyn Basis<S>>> {
        match self {
            Policy::EpsilonGreedy { greedy: Greedy::Linear(q) | Greedy::LinearSplit(q), .. }
            | Policy::Softmax { q, .. } => Some(&q.basis),
            Policy::Mixture { rest, .. } => rest.basis(),
            _ => None,
        }
    }

    /// π(·|s) written into `probs` (length |A|).
    pub fn probs(&self, s: &S, probs: &mut [f64]) {
        match self {
            Policy::Uniform { num_actions } => probs.fill(1.0 / *num_actions as f64),
            Policy::EpsilonGreedy { greedy: Greedy::LinearSplit(q), epsilon, num_actions } => {
                q.values(s, probs);
                let max = probs.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                let tied = probs.iter().filter(|&&v| v == max).count();
                let share = if tied > 0 { (1.0 - epsilon) / tied as f64 } else { f64::NAN };
                for p in probs.iter_mut() {
                    *p = epsilon / *num_actions as f64 + if *p == max { share } else { 0.0 };
                }
            }
            Policy::EpsilonGreedy { greedy, epsilon, num_actions } => {
                let b = greedy.action(s, *num_actions);
                probs.fill(epsilon / *num_actions as f64);
                match probs.get_mut(b) {
                    Some(p) => *p += 1.0 - epsilon,
                    // A fixed greedy rule that names no action: no distribution, which
                    // `checked_probs` reports.
                    None => probs.fill(f64::NAN),
                }
            }
            Policy::Softmax { q, tau, .. } => {
                q.values(s, probs);
                let max = probs.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                let mut total = 0.0;
                for p in probs.iter_mut() {
                    *p = ((*p - max) / tau).exp();
                    total += *p;
                }
                probs.iter_mut().for_each(|p| *p /= total);
            }
            Policy::Mixture { mu, alpha, rest } => {
                rest.probs(s, probs);
                probs.iter_mut().for_each(|p| *p *= 1.0 - mu);
                match probs.get_mut(*alpha) {
                    Some(p) => *p += mu,
                    None => probs.fill(f64::NAN),
                }
            }
            Policy::Fixed { probs: f, .. } => f(s, probs),
        }
    }

    /// π(·|s) into `probs` (length |A|), checked to be a distribution: every entry finite and
    /// ≥ 0, summing to 1 within `1e-9` (docs/method.md §1.9). A user's fixed policy or greedy rule
    /// can break this only at run time, so the learning core checks every state it samples at.
    pub fn checked_probs(&self, s: &S, probs: &mut [f64]) -> Result<(), Fault> {
        self.probs(s, probs);
        let sum: f64 = probs.iter().sum();
        if probs.iter().all(|p| p.is_finite() && *p >= 0.0) && (sum - 1.0).abs() <= 1e-9 {
            Ok(())
        } else {
            Err(Fault::NotADistribution(format!("{probs:?}")))
        }
    }

    /// Draws a ~ π(·|s) as [`Policy::sample`] does (the same uniform number, the same action), after
    /// checking that π(·|s) is a distribution ([`Policy::checked_probs`]).
    pub fn checked_sample(&self, s: &S, rng: &mut impl Rng) -> Result<usize, Fault> {
        let mut buffer = [0.0; MAX_ACTIONS];
        let probs = &mut buffer[..self.num_actions()];
        self.checked_probs(s, probs)?;
        Ok(draw(probs, rng))
    }

    /// Checks what can be checked of the policy before it runs (docs/method.md §1.9): 1..=
    /// [`MAX_ACTIONS`] actions, ε, μ in [0, 1], τ finite and > 0, α an action, and a linear Q̂'s θ
    /// finite, of its basis's length, over a basis for the same actions. `param` names the policy
    /// in the error (`initial_policy`). A fixed policy's probabilities are checked where it is
    /// used ([`Policy::checked_probs`]).
    pub fn check(&self, param: &str) -> Result<(), InvalidParameter> {
        let num_actions = self.num_actions();
        if !(1..=MAX_ACTIONS).contains(&num_actions) {
            return Err(invalid(
                &format!("{param}.num_actions"),
                num_actions,
                &format!("an integer in 1..={MAX_ACTIONS}"),
            ));
        }
        let linear = |q: &LinearQ<S>| -> Result<(), InvalidParameter> {
            if q.theta.len() != q.basis.len() || q.basis.num_actions() != num_actions {
                let value = format!(
                    "θ of length {} over a basis of {} functions for {} actions",
                    q.theta.len(),
                    q.basis.len(),
                    q.basis.num_actions()
                );
                return Err(invalid(
                    &format!("{param}.theta"),
                    value,
                    &format!("θ of its basis's length, over a basis for {num_actions} actions"),
                ));
            }
            if let Some(bad) = q.theta.iter().find(|t| !t.is_finite()) {
                return Err(invalid(&format!("{param}.theta"), bad, "finite numbers"));
            }
            Ok(())
        };
        match self {
            Policy::Uniform { .. } | Policy::Fixed { .. } => Ok(()),
            Policy::EpsilonGreedy { greedy, epsilon, .. } => {
                super::params::in_range(&format!("{param}.epsilon"), *epsilon, 0.0, 1.0)?;
                greedy.linear().map_or(Ok(()), linear)
            }
            Policy::Softmax { q, tau, .. } => {
                if !(tau.is_finite() && *tau > 0.0) {
                    return Err(invalid(&format!("{param}.tau"), tau, "a finite number > 0"));
                }
                linear(q)
            }
            Policy::Mixture { mu, alpha, rest } => {
                super::params::in_range(&format!("{param}.mu"), *mu, 0.0, 1.0)?;
                if *alpha >= num_actions {
                    return Err(invalid(
                        &format!("{param}.alpha"),
                        alpha,
                        &format!("an action index in 0..{num_actions}"),
                    ));
                }
                rest.check(param)
            }
        }
    }

    /// θ of the linear Q̂ this policy follows (a learned policy's), if it follows one.
    pub fn theta(&self) -> Option<&[f64]> {
        match self {
            Policy::EpsilonGreedy { greedy: Greedy::Linear(q) | Greedy::LinearSplit(q), .. }
            | Policy::Softmax { q, .. } => Some(&q.theta),
            Policy::Mixture { rest, .. } => rest.theta(),
            _ => None,
        }
    }

    /// π(a|s).
    pub fn prob(&self, s: &S, a: usize) -> f64 {
        let mut probs = [0.0; MAX_ACTIONS];
        self.probs(s, &mut probs[..self.num_actions()]);
        probs[a]
    }

    /// Draws a ~ π(·|s) with one uniform number from `rng` (inverse CDF over action indices).
    pub fn sample(&self, s: &S, rng: &mut impl Rng) -> usize {
        let mut buffer = [0.0; MAX_ACTIONS];
        let probs = &mut buffer[..self.num_actions()];
        self.probs(s, probs);
        draw(probs, rng)
    }

    /// The greedy rule b(s) this policy follows, if it has one (uniform has none).
    pub fn greedy(&self) -> Option<Greedy<S>>
    where
        S: 'static,
    {
        match self {
            Policy::Uniform { .. } => None,
            Policy::EpsilonGreedy { greedy, .. } => Some(greedy.clone()),
            Policy::Softmax { q, .. } => Some(Greedy::Linear(q.clone())),
            Policy::Mixture { rest, .. } => rest.greedy(),
            Policy::Fixed { probs, num_actions } => {
                let (probs, na) = (Arc::clone(probs), *num_actions);
                Some(Greedy::Fixed(Arc::new(move |s: &S| {
                    let mut p = [0.0; MAX_ACTIONS];
                    probs(s, &mut p[..na]);
                    argmax_lowest(&p[..na])
                })))
            }
        }
    }

    /// The ε-greedy version of this policy's greedy rule; uniform when it has none (docs/method.md §1.6).
    pub fn epsilon_greedy_version(&self, epsilon: f64) -> Policy<S>
    where
        S: 'static,
    {
        let num_actions = self.num_actions();
        match self.greedy() {
            None => Policy::Uniform { num_actions },
            Some(greedy) => Policy::EpsilonGreedy { greedy, epsilon, num_actions },
        }
    }

    /// The candidate sampling policy π̃_k = μ_k·I(a = α_k) + (1−μ_k)·(ε_k-greedy in b) built on this
    /// evaluation policy (docs/method.md §1.6).
    pub fn candidate(&self, spec: &CandidateSpec) -> Policy<S>
    where
        S: 'static,
    {
        let rest = self.epsilon_greedy_version(spec.epsilon);
        match spec.alpha {
            Some(alpha) if spec.mu > 0.0 => Policy::Mixture { mu: spec.mu, alpha, rest: Box::new(rest) },
            _ => rest,
        }
    }
}

/// The default candidates of a task with `num_actions` actions (docs/bases.md §3, a choice):
/// ε-greedy around the current policy at ε = 0.05, 0.2 and 0.5, then, for each action a, the
/// policy that takes a with probability μ = 0.5 and is otherwise ε-greedy at ε = 0.1. Unlike
/// Figure 6's three triples, they favour no action over another.
///
/// ```
/// use activepi::learning::policy::task_candidates;
/// let c = task_candidates(3);
/// assert_eq!(c.len(), 3 + 3);
/// assert_eq!((c[4].alpha, c[4].mu), (Some(1), 0.5));
/// ```
pub fn task_candidates(num_actions: usize) -> Vec<CandidateSpec> {
    let greedy = [0.05, 0.2, 0.5].map(|epsilon| CandidateSpec { epsilon, alpha: None, mu: 0.0 });
    let biased = (0..num_actions).map(|a| CandidateSpec { epsilon: 0.1, alpha: Some(a), mu: 0.5 });
    greedy.into_iter().chain(biased).collect()
}

/// Candidates (ε, α, μ): at least one, ε and μ in [0, 1], α a valid action when μ > 0.
pub fn check_candidates(param: &str, specs: &[CandidateSpec], num_actions: usize) -> Result<(), InvalidParameter> {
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
