//! Active policy iteration (docs/method.md §1.5–§1.7): sample-reuse policy iteration whose sampling policy is
//! chosen each iteration by the reward-free criterion J, and the fixed-strategy baselines that run
//! the same loop with a fixed candidate. The loop never prints: observers see each iteration.

use rand::Rng;
use serde::{Deserialize, Serialize};

use super::basis::Basis;
use super::criterion::{argmin_lowest, mean_criterion, CriterionParams, JForm, JMode};
use super::dataset::{collect, Dataset, Episode};
use super::environment::Environment;
use super::environment::MAX_ACTIONS;
use super::error::{LearningError, Part, Stage};
use super::evaluation::{check_nu, check_nu_for_estimator, evaluate_policy, Evaluation, FitParams};
use super::least_squares::Solver;
use super::lspi::{lspi, LspiParams};
use super::params::{count, discount, in_range, invalid, InvalidParameter, MAX_OFFSET, MAX_RIDGE, MAX_TRANSITIONS};
use super::policy::{argmax_lowest, check_candidates, CandidateSpec, LinearQ, Policy, Ties};
use super::rng::{Purpose, TrialSeed};

use std::sync::Arc;

/// How the next policy is built from θ̂ (docs/method.md §1.1).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum Improvement {
    /// ε_l-greedy with `ε_l = 2^−(l + offset)` after iteration l (chain walk: offset 0; batting: 1).
    EpsilonGreedy {
        /// The exponent offset: ε_l = 2^−(l + offset), in −1..=[`MAX_OFFSET`]
        /// so that every ε_l (l ≥ 1) lies in [0, 1].
        offset: i32,
        /// How ties of the greedy action are broken (`lowest`, the default, or `split`).
        #[serde(default, skip_serializing_if = "Ties::is_lowest")]
        ties: Ties,
    },
    /// Softmax with temperature τ.
    Softmax {
        /// The temperature τ > 0.
        tau: f64,
    },
}

impl Improvement {
    /// The batting experiment's improvement (docs/batting-scene.md §3): ε_l = 2^−(l + 1), ties
    /// to the lowest action.
    pub const BATTING: Improvement = Improvement::EpsilonGreedy { offset: 1, ties: Ties::Lowest };

    /// The tie rule of the greedy action (softmax has no ties to break: the default).
    pub fn ties(&self) -> Ties {
        match *self {
            Improvement::EpsilonGreedy { ties, .. } => ties,
            Improvement::Softmax { .. } => Ties::Lowest,
        }
    }

    /// π_{l+1} from Q̂ after iteration l (1-based).
    pub fn improve<S: 'static>(&self, q: LinearQ<S>, iteration: usize, num_actions: usize) -> Policy<S> {
        match *self {
            Improvement::EpsilonGreedy { offset, ties } => Policy::EpsilonGreedy {
                greedy: ties.greedy(q),
                epsilon: 2f64.powi(-(iteration as i32).saturating_add(offset)),
                num_actions,
            },
            Improvement::Softmax { tau } => Policy::Softmax { q, tau, num_actions },
        }
    }
}

/// A set of candidates (0-based indices below [`CandidateSet::MAX`]), for [`Strategy::RandomAmong`].
/// Written `k=2+k=3`, in increasing order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct CandidateSet(u64);

impl CandidateSet {
    /// The largest number of candidates a set can name.
    pub const MAX: usize = 64;

    /// The set of `indices` (0-based), or `None` when one is at least [`CandidateSet::MAX`].
    pub fn new(indices: impl IntoIterator<Item = usize>) -> Option<Self> {
        let mut bits = 0u64;
        for k in indices {
            bits |= 1u64.checked_shl(u32::try_from(k).ok()?)?;
        }
        Some(CandidateSet(bits))
    }

    /// Its members, in increasing order.
    pub fn members(self) -> impl Iterator<Item = usize> {
        (0..Self::MAX).filter(move |k| self.0 >> k & 1 == 1)
    }

    /// The number of members.
    pub fn len(self) -> usize {
        self.0.count_ones() as usize
    }

    /// True when it names no candidate.
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }
}

impl std::fmt::Display for CandidateSet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let labels: Vec<String> = self.members().map(|k| Strategy::Fixed(k).to_string()).collect();
        write!(f, "{}", labels.join("+"))
    }
}

/// A sampling strategy: active learning, a fixed candidate (docs/method.md §1.7), one of the passive
/// baselines of docs/batting-scene.md §3.2, or one of the controls of docs/method.md §1.7. Written
/// as `AL`, `k=<1-based index>`, `on-policy`, `random`, `random:k=2+k=3` and `anti-AL`.
///
/// ```
/// use activepi::learning::iteration::{CandidateSet, Strategy};
/// // Labels agree with indices: candidate 0 is written k=1.
/// assert_eq!(Strategy::Fixed(0).to_string(), "k=1");
/// assert_eq!("k=2".parse::<Strategy>(), Ok(Strategy::Fixed(1)));
/// assert_eq!(Strategy::paper(2), ["k=1", "k=2", "AL"].map(|s| s.parse().unwrap()));
/// assert!("k=0".parse::<Strategy>().is_err());
/// // The controls: random among a subset, and the argmax of J.
/// let mixed = Strategy::RandomAmong(CandidateSet::new([1, 2]).unwrap());
/// assert_eq!(("random:k=3+k=2".parse::<Strategy>(), mixed.to_string().as_str()), (Ok(mixed), "random:k=2+k=3"));
/// assert_eq!("anti-AL".parse::<Strategy>(), Ok(Strategy::AntiActive));
/// assert!("random:k=2".parse::<Strategy>().is_err());
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum Strategy {
    /// k* = argmin_k J̄_k each iteration.
    Active,
    /// Always candidate k (0-based; written 1-based, `k=1` is `Fixed(0)`).
    Fixed(usize),
    /// Sample with the current evaluation policy π_l itself: plain sample-reuse policy iteration.
    OnPolicy,
    /// A candidate drawn uniformly at random each iteration (from the trial's own stream).
    Random,
    /// A candidate drawn uniformly at random from a set of at least two, each iteration (the same
    /// stream as [`Strategy::Random`]): the control for "mixing candidates helps".
    RandomAmong(CandidateSet),
    /// k = argmax_k J̄_k each iteration (ties to the lowest k): the control for "J carries
    /// information", which should then do worse than random.
    AntiActive,
    /// Plain LSPI (docs/pendulum.md §1), the method this one extends, at the same rewarded
    /// samples: each iteration adds M episodes of the uniform policy to one batch, and LSPI
    /// (LSTD-Q, no weights, greedy improvement to convergence) learns θ on the whole batch; the
    /// iteration's policy is the loop's improvement of that θ.
    Lspi,
}

impl Strategy {
    /// The label used in result files: `AL`, `k=<1-based index>`, `on-policy`, `random`,
    /// `random:k=…+k=…` or `anti-AL`.
    pub fn label(&self) -> String {
        self.to_string()
    }

    /// True for the fixed-candidate strategies (drawn dashed, as in the paper's figures).
    pub fn is_fixed(&self) -> bool {
        matches!(self, Strategy::Fixed(_))
    }

    /// True for the strategies that compute J̄ each iteration (AL and anti-AL).
    pub fn uses_criterion(&self) -> bool {
        matches!(self, Strategy::Active | Strategy::AntiActive)
    }

    /// The paper's strategies for `candidates` candidates: each fixed candidate, then AL.
    pub fn paper(candidates: usize) -> Vec<Strategy> {
        (0..candidates).map(Strategy::Fixed).chain([Strategy::Active]).collect()
    }
}

impl std::fmt::Display for Strategy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Strategy::Active => write!(f, "AL"),
            Strategy::Fixed(k) => write!(f, "k={}", k + 1),
            Strategy::OnPolicy => write!(f, "on-policy"),
            Strategy::Random => write!(f, "random"),
            Strategy::RandomAmong(set) => write!(f, "random:{set}"),
            Strategy::AntiActive => write!(f, "anti-AL"),
            Strategy::Lspi => write!(f, "LSPI"),
        }
    }
}

impl From<Strategy> for String {
    fn from(s: Strategy) -> String {
        s.to_string()
    }
}

impl TryFrom<String> for Strategy {
    type Error = InvalidParameter;
    fn try_from(s: String) -> Result<Self, InvalidParameter> {
        s.parse()
    }
}

/// The 0-based index of a fixed candidate's label `k=<1-based index>`.
fn fixed_index(label: &str) -> Option<usize> {
    match label.trim().strip_prefix("k=").map(str::parse::<usize>) {
        Some(Ok(k)) if k >= 1 => Some(k - 1),
        _ => None,
    }
}

impl std::str::FromStr for Strategy {
    type Err = InvalidParameter;
    fn from_str(s: &str) -> Result<Self, InvalidParameter> {
        let bad = || {
            super::params::invalid(
                "strategy",
                s,
                "AL, k=1, k=2, ..., on-policy, random, random:k=I+k=J+... (two or more candidates), anti-AL, LSPI",
            )
        };
        match s.trim() {
            "AL" => Ok(Strategy::Active),
            "anti-AL" => Ok(Strategy::AntiActive),
            "LSPI" => Ok(Strategy::Lspi),
            "on-policy" => Ok(Strategy::OnPolicy),
            "random" => Ok(Strategy::Random),
            other => {
                if let Some(list) = other.strip_prefix("random:") {
                    let indices: Option<Vec<usize>> = list.split('+').map(fixed_index).collect();
                    let indices = indices.ok_or_else(bad)?;
                    let set = CandidateSet::new(indices.iter().copied()).ok_or_else(bad)?;
                    return if set.len() >= 2 && set.len() == indices.len() {
                        Ok(Strategy::RandomAmong(set))
                    } else {
                        Err(bad())
                    };
                }
                fixed_index(other).map(Strategy::Fixed).ok_or_else(bad)
            }
        }
    }
}

/// Everything one run of (active) policy iteration needs (docs/method.md §1.7).
#[derive(Clone, Debug, PartialEq)]
pub struct ApiParams {
    /// L, the number of iterations.
    pub iterations: usize,
    /// M, episodes per data set.
    pub episodes: usize,
    /// N, steps per episode.
    pub steps: usize,
    /// R_J, reward-free draws averaged in J̄.
    pub criterion_repeats: usize,
    /// J-mode.
    pub j_mode: JMode,
    /// How J is evaluated (the weighted sum of squares by default).
    pub j_form: JForm,
    /// γ, ridge, ν and the estimator.
    pub fit: FitParams,
    /// The candidates (ε_k, α_k, μ_k).
    pub candidates: Vec<CandidateSpec>,
    /// The policy-improvement rule.
    pub improvement: Improvement,
}

impl ApiParams {
    /// What J needs of the loop's parameters.
    pub fn criterion(&self) -> CriterionParams {
        CriterionParams {
            episodes: self.episodes,
            steps: self.steps,
            repeats: self.criterion_repeats,
            j_mode: self.j_mode,
            j_form: self.j_form,
            fit: self.fit,
        }
    }

    /// The paper's loop (docs/chain-walk.md §2.2) around `candidates`: L = 5 iterations of M = 5
    /// episodes × N = 5 steps, J averaged over 5 reward-free draws in candidate mode, the
    /// Bellman-residual fit with γ = 0.9, no ridge (λ = 0) and ν = 1, and ε_l = 2^−l. Change the rest
    /// with struct update syntax: `ApiParams { episodes: 20, ..ApiParams::paper(candidates) }`.
    pub fn paper(candidates: Vec<CandidateSpec>) -> Self {
        ApiParams {
            iterations: 5,
            episodes: 5,
            steps: 5,
            criterion_repeats: 5,
            j_mode: JMode::Candidate,
            j_form: JForm::Norm,
            fit: FitParams::paper(0.9),
            candidates,
            improvement: Improvement::EpsilonGreedy { offset: 0, ties: Ties::Lowest },
        }
    }
}

/// What one iteration did and the policy it produced, for observers (progress, result rows) and
/// as [`Learner::run_trial`]'s result.
#[derive(Clone, Debug)]
pub struct IterationRecord<S> {
    /// l (0 is the initial policy, before any data).
    pub iteration: usize,
    /// π_{l+1}, the policy this iteration produced (iteration 0: the initial policy).
    pub policy: Policy<S>,
    /// How the policy was produced and what it has cost so far.
    pub log: IterationLog,
}

/// How an iteration's policy was produced (the sampling choice, J̄, the fit) and the running
/// cost of the trial (reward samples, transitions, physics steps): the part of an
/// [`IterationRecord`] that result rows keep (docs/choices.md §4).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct IterationLog {
    /// The candidate that collected this iteration's rewarded set (0-based); `None` at iteration 0
    /// and when the evaluation policy itself sampled (`on-policy`).
    pub chosen: Option<usize>,
    /// J̄_k for every candidate (active strategy only; empty otherwise).
    pub criterion: Vec<f64>,
    /// The solver branch of the fit.
    pub solver: Option<Solver>,
    /// The numerical rank of the fit's (weighted) design: B for a full-rank fit, less where the
    /// minimum-norm cut-off dropped directions (docs/method.md §1.4); never 0, which is an error.
    pub rank: Option<usize>,
    /// ν used by the fit.
    pub nu: Option<f64>,
    /// Kish's effective sample size `(Σw)²/Σw²` of the fit's weights (after the weight rule and ν),
    /// out of its `reward_samples` (docs/method.md §1.4): near 1 where one sample carries the fit.
    pub ess: Option<f64>,
    /// Reward samples used so far.
    pub reward_samples: usize,
    /// Transitions simulated so far (rewarded and reward-free).
    pub transitions: usize,
    /// Physics steps the environment has simulated so far.
    pub physics_steps: u64,
}

/// True when every candidate `strategy` names (a fixed one, the members of a random set) is one of
/// `candidates`.
fn names_candidates(strategy: Strategy, candidates: usize) -> bool {
    match strategy {
        Strategy::Fixed(k) => k < candidates,
        Strategy::RandomAmong(set) => set.members().all(|k| k < candidates),
        _ => true,
    }
}

/// The checked parts of (active) policy iteration that every trial shares (docs/method.md §1.7):
/// the basis φ, the initial policy π₁ and the loop's parameters, checked once against each other
/// by [`Learner::new`]. [`Learner::run_trial`] runs one trial on an environment.
///
/// ```
/// use std::sync::Arc;
/// use activepi::environments::chain_walk::{ChainModel, ChainWalk, LEFT, RIGHT};
/// use activepi::learning::basis::TabularBasis;
/// use activepi::learning::iteration::{ApiParams, Learner, Strategy};
/// use activepi::learning::performance::TestEpisodes;
/// use activepi::learning::policy::{CandidateSpec, Policy};
/// use activepi::learning::rng::TrialSeed;
///
/// let mut env = ChainWalk::new(Arc::new(ChainModel::paper()));
/// let candidates = vec![
///     CandidateSpec { epsilon: 0.4, alpha: Some(RIGHT), mu: 0.8 },
///     CandidateSpec { epsilon: 0.4, alpha: Some(LEFT), mu: 0.8 },
/// ];
/// let params = ApiParams { iterations: 2, ..ApiParams::paper(candidates) };
/// let test = TestEpisodes { episodes: 20, steps: 20, gamma: params.fit.gamma };
/// let learner = Learner::new(Arc::new(TabularBasis::new(10, 2)), Policy::Uniform { num_actions: 2 }, params).unwrap();
/// let seed = TrialSeed { master: 1, trial: 0 };
/// let mut returns = Vec::new();
/// let records = learner
///     .run_trial(&mut env, Strategy::Active, seed, |rec, env| {
///         returns.push(test.measure(env, &rec.policy, seed, rec.iteration)?.mean_discounted);
///         Ok(())
///     })
///     .unwrap();
/// assert_eq!((records.len(), returns.len()), (3, 3));
/// assert_eq!(records[2].log.reward_samples, 2 * 5 * 5);
/// assert!(records[1].log.chosen.is_some() && records[1].log.criterion.len() == 2);
/// // A fixed strategy must name one of the candidates: k=3 of two is refused, not a panic.
/// let refused = learner.run_trial(&mut env, Strategy::Fixed(2), seed, |_, _| Ok(()));
/// assert!(refused.unwrap_err().to_string().contains("`strategy`"));
/// ```
pub struct Learner<S> {
    basis: Arc<dyn Basis<S>>,
    initial: Policy<S>,
    params: ApiParams,
}

impl<S> Clone for Learner<S> {
    fn clone(&self) -> Self {
        Self { basis: Arc::clone(&self.basis), initial: self.initial.clone(), params: self.params.clone() }
    }
}

impl<S: super::environment::State + 'static> Learner<S> {
    /// Checks the parts against each other: the parameters ([`ApiParams::check`]) for the basis's
    /// actions, a basis with at least one function, and an initial policy over the same actions
    /// whose own values are in range ([`Policy::check`]: ε, μ, α, τ, θ).
    pub fn new(basis: Arc<dyn Basis<S>>, initial: Policy<S>, params: ApiParams) -> Result<Self, LearningError> {
        params.check(basis.num_actions())?;
        if basis.is_empty() {
            return Err(super::params::invalid("basis", "0 functions", "a basis with at least one function").into());
        }
        initial.check("initial_policy")?;
        if initial.num_actions() != basis.num_actions() {
            return Err(LearningError::ActionCount {
                part: Part::InitialPolicy,
                found: initial.num_actions(),
                against: Part::Basis,
                expected: basis.num_actions(),
            });
        }
        Ok(Self { basis, initial, params })
    }

    /// The basis φ.
    pub fn basis(&self) -> &Arc<dyn Basis<S>> {
        &self.basis
    }

    /// The initial policy π₁.
    pub fn initial(&self) -> &Policy<S> {
        &self.initial
    }

    /// The loop's parameters.
    pub fn params(&self) -> &ApiParams {
        &self.params
    }

    /// Checks that `strategy` can run here: a fixed strategy, and every member of a random set,
    /// must name one of the candidates.
    pub fn check_strategy(&self, strategy: Strategy) -> Result<(), LearningError> {
        let n = self.params.candidates.len();
        if names_candidates(strategy, n) {
            Ok(())
        } else {
            Err(super::params::invalid("strategy", strategy, &format!("k=1..=k={n} (one of the {n} candidates)"))
                .into())
        }
    }

    /// One trial of (active) sample-reuse policy iteration (docs/method.md §1.7) on `env`, which must
    /// have the basis's number of actions. `observe` sees every iteration's record, with the policy
    /// it produced (iteration 0: the initial policy), and the environment itself, so that it can
    /// measure the policy there ([`TestEpisodes::measure`](super::performance::TestEpisodes::measure));
    /// its error ends the trial. The records are also returned, one per iteration from 0 to L. Test
    /// episodes an observer runs on `env` count in later records' `physics_steps`; nothing else of
    /// the trial depends on them. All random numbers come from the streams of `seed`, so every
    /// strategy of a trial shares them (common random numbers). Every state the environment
    /// returns is checked against the basis and every reward for being finite
    /// ([`LearningError::Environment`] names the iteration, stage, episode and step), every
    /// policy's probabilities for being a distribution where they are used, and every fit and J
    /// for being finite ([`LearningError::Numerical`]). The environment's number of actions is
    /// read once; an environment that changes it is [`LearningError::ActionsChanged`].
    pub fn run_trial<E: Environment<State = S>>(
        &self,
        env: &mut E,
        strategy: Strategy,
        seed: TrialSeed,
        mut observe: impl FnMut(&IterationRecord<S>, &mut E) -> Result<(), LearningError>,
    ) -> Result<Vec<IterationRecord<S>>, LearningError> {
        self.check_strategy(strategy)?;
        let num_actions = env.num_actions();
        if num_actions != self.basis.num_actions() {
            return Err(LearningError::ActionCount {
                part: Part::Basis,
                found: self.basis.num_actions(),
                against: Part::Environment,
                expected: env.num_actions(),
            });
        }
        let (params, basis) = (&self.params, &self.basis);
        let mut pi = self.initial.clone();
        let mut stored: Vec<Dataset<S>> = Vec::new();
        let mut record = IterationRecord {
            iteration: 0,
            policy: pi.clone(),
            log: IterationLog { physics_steps: env.physics_steps(), ..IterationLog::default() },
        };
        observe(&record, env)?;
        let mut records = vec![record.clone()];
        for l in 1..=params.iterations {
            if env.num_actions() != num_actions {
                return Err(LearningError::ActionsChanged {
                    iteration: l,
                    found: env.num_actions(),
                    expected: num_actions,
                });
            }
            let candidates: Vec<Policy<S>> = params.candidates.iter().map(|c| pi.candidate(c)).collect();
            let (chosen, criterion) = match strategy {
                Strategy::Fixed(k) => (Some(k), Vec::new()),
                Strategy::OnPolicy | Strategy::Lspi => (None, Vec::new()),
                Strategy::Random => {
                    let mut rng = seed.stream(Purpose::StrategyChoice, l as u64);
                    (Some(rng.random_range(0..candidates.len())), Vec::new())
                }
                Strategy::RandomAmong(set) => {
                    let mut rng = seed.stream(Purpose::StrategyChoice, l as u64);
                    (set.members().nth(rng.random_range(0..set.len())), Vec::new())
                }
                Strategy::Active | Strategy::AntiActive => {
                    let refs: Vec<&Dataset<S>> = stored.iter().collect();
                    let (j, transitions) =
                        mean_criterion(env, basis.as_ref(), &pi, &candidates, &refs, &params.criterion(), l, |r| {
                            seed.stream(Purpose::Criterion, (l * params.criterion_repeats + r) as u64)
                        })?;
                    record.log.transitions += transitions;
                    // Anti-AL: k = argmax_k J̄_k, ties to the lowest k.
                    let k = if strategy == Strategy::Active { argmin_lowest(&j) } else { argmax_lowest(&j) };
                    (Some(k), j)
                }
            };
            let mut rng = seed.stream(Purpose::Collect, l as u64);
            let uniform = Policy::Uniform { num_actions };
            let sampling = if strategy == Strategy::Lspi { &uniform } else { chosen.map_or(&pi, |k| &candidates[k]) };
            let data = collect(env, sampling, params.episodes, params.steps, true, &mut rng)
                .and_then(|data| data.check(basis.as_ref()).map(|()| data))
                .and_then(|data| data.check_policy(&pi).map(|()| data))
                .map_err(|f| f.at(Stage::Collect, l))?;
            record.log.reward_samples += data.reward_samples();
            record.log.transitions += data.transitions();
            stored.push(data);
            let theta = if strategy == Strategy::Lspi {
                let batch: Vec<Episode<S>> = stored.iter().flat_map(|d| d.episodes.iter().cloned()).collect();
                let lspi_params = LspiParams { gamma: params.fit.gamma, ..LspiParams::default() };
                let outcome = lspi(basis.as_ref(), &batch, &lspi_params).map_err(|e| match e {
                    LearningError::Numerical { stage, fault, .. } => {
                        LearningError::Numerical { stage, iteration: l, fault }
                    }
                    other => other,
                })?;
                // Unweighted: every sample counts once.
                (record.log.solver, record.log.rank, record.log.nu) = (None, None, None);
                record.log.ess = Some(record.log.reward_samples as f64);
                outcome.theta
            } else {
                let refs: Vec<&Dataset<S>> = stored.iter().collect();
                let (Evaluation { fit, nu, ess }, _) = evaluate_policy(basis.as_ref(), &pi, &refs, &params.fit)
                    .map_err(|fault| LearningError::Numerical { stage: Stage::Fit, iteration: l, fault })?;
                record.log.solver = Some(fit.solver);
                record.log.rank = Some(fit.rank);
                record.log.nu = Some(nu);
                record.log.ess = Some(ess);
                fit.theta
            };
            record.iteration = l;
            record.log.chosen = chosen;
            record.log.criterion = criterion;
            record.log.physics_steps = env.physics_steps();
            let q = LinearQ { theta, basis: Arc::clone(basis) };
            pi = params.improvement.improve(q, l, num_actions);
            record.policy = pi.clone();
            observe(&record, env)?;
            records.push(record.clone());
        }
        Ok(records)
    }
}

impl ApiParams {
    /// Checks every parameter of the policy-iteration loop (docs/method.md §1.4–§1.7) for an
    /// environment with `num_actions` actions: counts in 1..=[`MAX_COUNT`](super::params::MAX_COUNT), at most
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
        check_nu("nu", self.fit.nu)?;
        check_nu_for_estimator(self.fit.nu, self.fit.estimator)?;
        self.fit.weights.check("weights")?;
        check_candidates("candidates", &self.candidates, num_actions)?;
        check_improvement(self.improvement)
    }
}

/// A softmax improvement needs τ > 0; the ε schedule's offset lies in −1..=[`MAX_OFFSET`], so
/// that every ε_l = 2^−(l + offset) of l ≥ 1 lies in [0, 1].
pub fn check_improvement(rule: Improvement) -> Result<(), InvalidParameter> {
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

/// The strategies of a run: at least one, none twice, and every fixed one naming a candidate.
pub fn check_strategies(param: &str, list: &[Strategy], candidates: usize) -> Result<(), InvalidParameter> {
    let allowed = format!(
        "a non-empty list of distinct strategies from AL, k=1..k={candidates}, on-policy, random, \
         random:k=I+k=J+... (candidates among k=1..k={candidates}), anti-AL, LSPI"
    );
    if list.is_empty() {
        return Err(invalid(param, "[]", &allowed));
    }
    for (i, s) in list.iter().enumerate() {
        if !names_candidates(*s, candidates) || list[..i].contains(s) {
            return Err(invalid(param, s, &allowed));
        }
    }
    Ok(())
}
