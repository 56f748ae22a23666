//! A comparison of sampling strategies on an environment of your own, in one call
//! (docs/method.md §1.7): every strategy runs the same trials on common random numbers, each
//! iteration's policy is measured by test episodes on the training environment's twin, and the
//! result holds per-strategy, per-iteration statistics and paired differences.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::experiments::config::learning::IterationConfig;
use crate::experiments::error::ExperimentError;
use crate::experiments::results::metric::{Metric, Metrics};
use crate::experiments::results::rows::{paired_differences, per_trial, TrialRow};
use crate::experiments::runs::job::Shard;
use crate::experiments::runs::runner::{run_jobs, Measurement, Point, TestPolicy, HELD_OUT};
use crate::experiments::runs::store::{JobStore, NoStore};
use crate::learning::basis::Basis;
use crate::learning::criterion::JForm;
use crate::learning::dataset::collect;
use crate::learning::environment::Environment;
use crate::learning::error::Stage;
use crate::learning::evaluation::FitParams;
use crate::learning::features::{FeatureKind, Normaliser, TaskBasis};
use crate::learning::iteration::ApiParams;
use crate::learning::iteration::{Improvement, Learner, Strategy};
use crate::learning::observation::{scaled_basis, Observation, Observations};
use crate::learning::params::count;
use crate::learning::policy::{CandidateSpec, Policy};
use crate::learning::rng::{stream, Purpose};
use crate::report::progress::Progress;
use crate::report::stats::Stats;

/// What [`compare`] runs: the strategies, the trials and the test episodes. `Default` gives AL
/// against the two passive baselines (they fit any learner), 10 trials of seed 1 and 20 test
/// episodes whose length and discount follow the learner's N and γ.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    /// The strategies, in the order the result lists them.
    pub strategies: Vec<Strategy>,
    /// Trials (≥ 1).
    pub trials: usize,
    /// The master seed.
    pub seed: u64,
    /// Test episodes per measurement.
    pub test_episodes: usize,
    /// Steps per test episode; `None`: the learner's N.
    pub test_steps: Option<usize>,
    /// γ of the test's discounted return; `None`: the learner's.
    pub test_gamma: Option<f64>,
    /// The policy the test episodes follow: the learned ε-greedy one (default) or its greedy version.
    pub test_policy: TestPolicy,
    /// Held-out episodes per measurement (0: none; the default is 10), on streams of their own,
    /// on which [`Compared::best`] chooses each trial's iteration.
    pub held_out_episodes: usize,
}

impl Default for Comparison {
    fn default() -> Self {
        Comparison {
            strategies: vec![Strategy::Active, Strategy::OnPolicy, Strategy::Random],
            trials: 10,
            seed: 1,
            test_episodes: 20,
            test_steps: None,
            test_gamma: None,
            test_policy: TestPolicy::Evaluation,
            held_out_episodes: 10,
        }
    }
}

/// The mean discounted return per test episode (the chain walk's measure).
pub const DISCOUNTED: Metric = Metric::named("discounted");
/// The total undiscounted reward of all test episodes (the batting measure).
pub const TOTAL: Metric = Metric::named("total");
/// The mean undiscounted return per test episode.
pub const UNDISCOUNTED: Metric = Metric::named("undiscounted");

/// The result of [`compare`]: the mean discounted return and the total reward of every strategy
/// after every iteration, over the trials.
#[derive(Clone, Debug)]
pub struct Compared {
    /// The strategies, as given.
    pub strategies: Vec<Strategy>,
    /// Per trial, strategy and iteration, every row ([`DISCOUNTED`], [`TOTAL`] and [`UNDISCOUNTED`]).
    pub rows: Vec<TrialRow>,
}

impl Compared {
    /// The statistics of `strategy`'s mean discounted return after iteration `iteration` (0: the
    /// initial policy). A strategy or iteration the comparison did not run is an error.
    pub fn stats(&self, strategy: Strategy, iteration: usize) -> Result<Stats, ExperimentError> {
        self.stats_of(DISCOUNTED, strategy, iteration)
    }

    /// The statistics of `metric` of `strategy` after iteration `iteration`.
    pub fn stats_of(&self, metric: Metric, strategy: Strategy, iteration: usize) -> Result<Stats, ExperimentError> {
        let values: Vec<f64> =
            per_trial(&self.rows, 0, strategy, iteration, metric).into_iter().map(|(_, v)| v).collect();
        Stats::of(&values).map_err(|source| ExperimentError::Statistics {
            what: format!("{} of {strategy} after iteration {iteration}", metric.column()),
            source,
        })
    }

    /// The initial policy's statistics (iteration 0, before any data), which every strategy of a
    /// trial shares.
    pub fn baseline(&self, metric: Metric) -> Result<Stats, ExperimentError> {
        let first = self.strategies.first().copied().unwrap_or(Strategy::Active);
        self.stats_of(metric, first, 0)
    }

    /// The paired difference of the mean discounted return `a − b` after `iteration`, over the
    /// trials both ran.
    pub fn paired(&self, a: Strategy, b: Strategy, iteration: usize) -> Result<Stats, ExperimentError> {
        self.paired_of(DISCOUNTED, a, b, iteration)
    }

    /// The paired difference of `metric`, `a − b`, after `iteration`.
    pub fn paired_of(
        &self,
        metric: Metric,
        a: Strategy,
        b: Strategy,
        iteration: usize,
    ) -> Result<Stats, ExperimentError> {
        Stats::of(&paired_differences(
            &per_trial(&self.rows, 0, a, iteration, metric),
            &per_trial(&self.rows, 0, b, iteration, metric),
        ))
        .map_err(|source| ExperimentError::Statistics {
            what: format!("{} of {a} − {b} after iteration {iteration}", metric.column()),
            source,
        })
    }

    /// Per trial of `strategy` (in trial order), the best iteration chosen on held-out rollouts:
    /// the iteration l ≥ 1 whose [`HELD_OUT`] return is highest (ties to the earliest), with
    /// `metric` there, as the test episodes (independent of the held-out ones) score it. Empty
    /// when the comparison ran no held-out episodes or no iteration.
    pub fn best(&self, strategy: Strategy, metric: Metric) -> Vec<(usize, f64)> {
        // Per trial, the best (held-out return, row) so far, in one pass over the rows.
        let mut best: std::collections::BTreeMap<usize, (f64, &TrialRow)> = std::collections::BTreeMap::new();
        for r in self.rows.iter().filter(|r| r.strategy == strategy && r.iteration > 0) {
            let Some(h) = r.metrics.get(HELD_OUT) else { return Vec::new() };
            let slot = best.entry(r.trial).or_insert((h, r));
            if h > slot.0 {
                *slot = (h, r);
            }
        }
        best.into_values().filter_map(|(_, r)| Some((r.iteration, r.metrics.get(metric)?))).collect()
    }

    /// L, the last iteration.
    pub fn last_iteration(&self) -> usize {
        self.rows.iter().map(|r| r.iteration).max().unwrap_or(0)
    }

    /// `value` of every row, indexed `[strategy][trial][iteration]` in the order of
    /// [`Compared::strategies`] (`T::default()` where no row is).
    pub fn cube<T: Clone + Default>(&self, value: impl Fn(&TrialRow) -> T) -> Vec<Vec<Vec<T>>> {
        let trials = self.rows.iter().map(|r| r.trial + 1).max().unwrap_or(0);
        let iterations = self.last_iteration() + 1;
        self.strategies
            .iter()
            .map(|&s| {
                let mut cube = vec![vec![T::default(); iterations]; trials];
                for r in self.rows.iter().filter(|r| r.strategy == s) {
                    cube[r.trial][r.iteration] = value(r);
                }
                cube
            })
            .collect()
    }

    /// `metric` of every row, indexed as [`Compared::cube`].
    pub fn metric_cube(&self, metric: Metric) -> Vec<Vec<Vec<f64>>> {
        self.cube(|r| r.metrics.get(metric).unwrap_or(f64::NAN))
    }

    /// The candidate each row's iteration sampled with (1-based; 0 at iteration 0 and where
    /// none chose, as `on-policy`), indexed as [`Compared::cube`].
    pub fn chosen_cube(&self) -> Vec<Vec<Vec<usize>>> {
        self.cube(|r| r.log.chosen.map_or(0, |k| k + 1))
    }

    /// The statistics of `metric` of every strategy after every iteration, `[strategy][iteration]`.
    pub fn stats_table(&self, metric: Metric) -> Result<Vec<Vec<Stats>>, ExperimentError> {
        self.strategies
            .iter()
            .map(|&s| (0..=self.last_iteration()).map(|l| self.stats_of(metric, s, l)).collect())
            .collect()
    }
}

/// The basis of a [`TaskComparison`] (docs/bases.md).
#[derive(Clone, Debug, PartialEq)]
pub enum BasisSpec {
    /// Gaussians `exp(−Σ_d (s_d − c_d)²/(2σ_d²))` at given centres (one row per centre) with
    /// per-coordinate widths σ_d, plus one constant per action ([`scaled_basis`]).
    Gaussian {
        /// The centres.
        centres: Vec<Vec<f64>>,
        /// σ_d per observation coordinate.
        widths: Vec<f64>,
    },
    /// State features built from the task ([`TaskBasis`]) on coordinates normalised by `bounds`.
    Task {
        /// The features.
        kind: FeatureKind,
        /// Where the normalisation's bounds come from.
        bounds: Bounds,
    },
}

/// Where a task basis takes the bounds of each coordinate from (docs/bases.md).
#[derive(Clone, Debug, PartialEq)]
pub enum Bounds {
    /// Given bounds (a Gymnasium `Box`'s `low` and `high`, where finite).
    Given {
        /// Lower bounds.
        lo: Vec<f64>,
        /// Upper bounds.
        hi: Vec<f64>,
    },
    /// From the states of `episodes` episodes of the uniform policy (N steps each, their own
    /// stream of the master seed), between their `quantile` and `1 − quantile` quantiles.
    Sampled {
        /// Episodes sampled (≥ 1).
        episodes: usize,
        /// q in [0, 0.5).
        quantile: f64,
    },
}

/// A comparison on an environment of real-vector [`Observations`], from the uniform policy, with
/// the batting improvement: what a front end of an outside environment gives (docs/python.md
/// §7.5). Every learning option is a field.
#[derive(Clone, Debug, PartialEq)]
pub struct TaskComparison {
    /// |A|.
    pub num_actions: usize,
    /// d, the observation's size.
    pub dim: usize,
    /// The basis.
    pub basis: BasisSpec,
    /// The sampling candidates (ε, α, μ) ([`task_candidates`](crate::learning::policy::task_candidates) gives defaults).
    pub candidates: Vec<CandidateSpec>,
    /// L and the J-mode.
    pub iteration: IterationConfig,
    /// M.
    pub episodes: usize,
    /// N.
    pub steps: usize,
    /// R_J.
    pub criterion_repeats: usize,
    /// How J is evaluated.
    pub j_form: JForm,
    /// γ, ridge, cut-off, ν, the estimator and the weight rule.
    pub fit: FitParams,
    /// The strategies, trials, seed and test episodes.
    pub comparison: Comparison,
}

/// The basis a comparison learned on, its bounds resolved (sampled ones included): what a
/// learned policy needs to act, and what [`LearnedPolicy`] saves.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "basis", rename_all = "kebab-case")]
pub enum LearnedBasis {
    /// [`BasisSpec::Gaussian`].
    Gaussian {
        /// The centres.
        centres: Vec<Vec<f64>>,
        /// σ_d per observation coordinate.
        widths: Vec<f64>,
        /// |A|.
        num_actions: usize,
    },
    /// [`BasisSpec::Task`] with its bounds.
    Task {
        /// The features.
        features: FeatureKind,
        /// Lower bounds.
        lo: Vec<f64>,
        /// Upper bounds.
        hi: Vec<f64>,
        /// |A|.
        num_actions: usize,
    },
}

impl LearnedBasis {
    /// The basis, checked.
    pub fn basis(&self) -> Result<Arc<dyn Basis<Observation>>, ExperimentError> {
        Ok(match self {
            LearnedBasis::Gaussian { centres, widths, num_actions } => {
                Arc::new(scaled_basis(centres, widths, *num_actions)?)
            }
            LearnedBasis::Task { features, lo, hi, num_actions } => {
                Arc::new(TaskBasis::new(*features, Normaliser::new(lo.clone(), hi.clone())?, *num_actions)?)
            }
        })
    }

    /// The observations of an environment, scaled as the basis expects them.
    pub fn observations(&self) -> Observations {
        match self {
            LearnedBasis::Gaussian { widths, .. } => Observations::new(widths.clone()),
            LearnedBasis::Task { lo, .. } => Observations::new(vec![1.0; lo.len()]),
        }
    }
}

/// A greedy policy learned by a comparison: θ̂ on its [`LearnedBasis`], acting by
/// `argmax_a θ̂ᵀφ(s, a)` (ties to the lowest action). Saved and loaded as JSON.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LearnedPolicy {
    /// The basis.
    pub basis: LearnedBasis,
    /// θ̂, one weight per basis function.
    pub theta: Vec<f64>,
}

impl LearnedPolicy {
    /// The policy ready to act: its basis built and θ̂ checked against it, once. Refuses a basis
    /// that cannot be built and a θ̂ of the wrong length or with a non-finite weight.
    pub fn actor(self) -> Result<Actor, ExperimentError> {
        let basis = self.basis.basis()?;
        if self.theta.len() != basis.len() || self.theta.iter().any(|t| !t.is_finite()) {
            let value = format!("{} weights", self.theta.len());
            let allowed = format!("{} finite weights, one per basis function", basis.len());
            return Err(crate::learning::params::invalid("theta", value, &allowed).into());
        }
        let observations = self.basis.observations();
        Ok(Actor { policy: self, basis, observations })
    }
}

/// A [`LearnedPolicy`] with its basis built ([`LearnedPolicy::actor`]): what acts, step after step.
pub struct Actor {
    policy: LearnedPolicy,
    basis: Arc<dyn Basis<Observation>>,
    observations: Observations,
}

impl Actor {
    /// The policy it acts by.
    pub fn policy(&self) -> &LearnedPolicy {
        &self.policy
    }

    /// Q̂(obs, a) for every action; refuses an observation of the wrong size or with a NaN.
    pub fn q_values(&self, obs: &[f64]) -> Result<Vec<f64>, ExperimentError> {
        let state = self
            .observations
            .evaluate(obs)
            .map_err(|e| crate::learning::params::invalid("obs", format!("{obs:?}"), &e.to_string()))?;
        let mut q = vec![0.0; self.basis.num_actions()];
        self.basis.q_values(&state, &self.policy.theta, &mut q);
        Ok(q)
    }

    /// The greedy action at `obs`.
    pub fn act(&self, obs: &[f64]) -> Result<usize, ExperimentError> {
        Ok(crate::learning::policy::argmax_lowest(&self.q_values(obs)?))
    }
}

impl TaskComparison {
    /// The checked learner: the basis (its bounds sampled on `env` where [`Bounds::Sampled`]
    /// asks), the uniform policy and the loop's parameters, every one checked; and the basis with
    /// its bounds resolved, for the learned policies.
    pub fn learner<E: Environment<State = Observation>>(
        &self,
        env: &mut E,
    ) -> Result<(Learner<Observation>, LearnedBasis), ExperimentError> {
        let learned = match &self.basis {
            BasisSpec::Gaussian { centres, widths } => LearnedBasis::Gaussian {
                centres: centres.clone(),
                widths: widths.clone(),
                num_actions: self.num_actions,
            },
            BasisSpec::Task { kind, bounds } => {
                let norm = self.normaliser(bounds, env)?;
                LearnedBasis::Task {
                    features: *kind,
                    lo: norm.lo().to_vec(),
                    hi: norm.hi().to_vec(),
                    num_actions: self.num_actions,
                }
            }
        };
        let basis = learned.basis()?;
        let params = ApiParams {
            iterations: self.iteration.iterations,
            episodes: self.episodes,
            steps: self.steps,
            criterion_repeats: self.criterion_repeats,
            j_mode: self.iteration.j_mode,
            j_form: self.j_form,
            fit: self.fit,
            candidates: self.candidates.clone(),
            improvement: Improvement::BATTING,
        };
        Ok((Learner::new(basis, Policy::Uniform { num_actions: self.num_actions }, params)?, learned))
    }

    fn normaliser<E: Environment<State = Observation>>(
        &self,
        bounds: &Bounds,
        env: &mut E,
    ) -> Result<Normaliser, ExperimentError> {
        match bounds {
            Bounds::Given { lo, hi } => {
                if lo.len() != self.dim || hi.len() != self.dim {
                    let value = format!("{} lower and {} upper bounds", lo.len(), hi.len());
                    let allowed = format!("{} of each, one per observation coordinate", self.dim);
                    return Err(crate::learning::params::invalid("basis.bounds", value, &allowed).into());
                }
                Ok(Normaliser::new(lo.clone(), hi.clone())?)
            }
            Bounds::Sampled { episodes, quantile } => {
                count("basis.episodes", *episodes)?;
                count("steps", self.steps)?;
                let mut rng = stream(self.comparison.seed, &[u64::MAX, Purpose::BasisBounds as u64]);
                let uniform = Policy::Uniform { num_actions: self.num_actions };
                let set = collect(env, &uniform, *episodes, self.steps, false, &mut rng)
                    .map_err(|f| f.at(Stage::Collect, 0))?;
                let states: Vec<&[f64]> = set.episodes.iter().flat_map(|e| &e.states).map(|s| s.as_ref()).collect();
                Ok(Normaliser::from_samples(&states, *quantile)?)
            }
        }
    }

    /// The observations of one environment, scaled as the basis of [`TaskComparison::learner`]
    /// expects them: by the Gaussian widths, or not at all (a task basis normalises them itself).
    pub fn observations(&self) -> Observations {
        match &self.basis {
            BasisSpec::Gaussian { widths, .. } => Observations::new(widths.clone()),
            BasisSpec::Task { .. } => Observations::new(vec![1.0; self.dim]),
        }
    }
}

/// Runs `cfg.strategies` × `cfg.trials` of `learner` on environments from `make_env`, on the
/// current rayon pool (the result does not depend on the thread count), measuring the mean
/// discounted return and the total reward of each iteration's policy. Every refusal comes back typed: zero trials,
/// a strategy that names no candidate, zero test episodes, an environment whose action count
/// is not the basis's, and any non-finite reward or state (with its trial, iteration, phase,
/// episode and step).
pub fn compare<E: Environment + 'static>(
    make_env: impl Fn() -> E + Send + Sync + 'static,
    learner: &Learner<E::State>,
    cfg: &Comparison,
) -> Result<Compared, ExperimentError>
where
    E::State: 'static,
{
    compare_in(make_env, learner, cfg, &NoStore, &Progress::hidden())
}

/// [`compare`] with a [`JobStore`] that sees every job as it finishes (it may keep the jobs), and
/// a [`Progress`] ticked once per job (one job is one trial of one strategy), whose
/// [`Cancel`](crate::report::progress::Cancel) stops the run: the Python package stops it so on
/// Ctrl-C or an exception in the environment (docs/python.md §7.5).
pub fn compare_in<E: Environment + 'static>(
    make_env: impl Fn() -> E + Send + Sync + 'static,
    learner: &Learner<E::State>,
    cfg: &Comparison,
    store: &dyn JobStore,
    progress: &Progress,
) -> Result<Compared, ExperimentError>
where
    E::State: 'static,
{
    if let Some(gamma) = cfg.test_gamma {
        crate::learning::params::discount("test_gamma", gamma)?;
    }
    if cfg.held_out_episodes > 0 {
        count("held_out_episodes", cfg.held_out_episodes)?;
    }
    let episodes = cfg.test_episodes as f64;
    let point = Point {
        make_env: Arc::new(make_env),
        learner: learner.clone(),
        strategies: cfg.strategies.clone(),
        measurement: Measurement {
            episodes: cfg.test_episodes,
            steps: cfg.test_steps.unwrap_or(learner.params().steps),
            gamma: cfg.test_gamma,
            metrics: Arc::new(move |perf, _| {
                Metrics::of([
                    (DISCOUNTED, perf.mean_discounted),
                    (TOTAL, perf.total),
                    (UNDISCOUNTED, perf.total / episodes),
                ])
            }),
            test_policy: cfg.test_policy.map(),
            rollout: None,
            held_out: cfg.held_out_episodes,
            keep_theta: true,
        },
    };
    let rows = run_jobs(&[point], cfg.seed, cfg.trials, Shard::ALL, store, progress)?;
    progress.finish();
    Ok(Compared { strategies: cfg.strategies.clone(), rows })
}
