//! A comparison of sampling strategies on an environment of your own, in one call
//! (docs/method.md §1.7): every strategy runs the same trials on common random numbers, each
//! iteration's policy is measured by test episodes on the training environment's twin, and the
//! result holds per-strategy, per-iteration statistics and paired differences.

use std::sync::Arc;

use super::api_runner::{run_jobs, Measurement, NoStore, Point, Shard};
use super::error::ExperimentError;
use super::rows::{paired, per_trial, TrialRow};
use crate::learning::environment::Environment;
use crate::learning::iteration::{Learner, Strategy};
use crate::report::progress::Progress;
use crate::report::stats::Stats;

/// What [`compare`] runs: the strategies, the trials and the test episodes.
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
    /// Steps per test episode.
    pub test_steps: usize,
}

/// The result of [`compare`]: the mean discounted return of every strategy after every
/// iteration, over the trials.
#[derive(Clone, Debug)]
pub struct Compared {
    /// The strategies, as given.
    pub strategies: Vec<Strategy>,
    /// Per trial, strategy and iteration, every row.
    pub rows: Vec<TrialRow>,
}

impl Compared {
    /// The statistics of `strategy` after iteration `iteration` (0: the initial policy).
    pub fn stats(&self, strategy: Strategy, iteration: usize) -> Option<Stats> {
        let values: Vec<f64> = per_trial(&self.rows, 0, strategy, iteration, 0).into_iter().map(|(_, v)| v).collect();
        Stats::of(&values)
    }

    /// The paired difference `a − b` after `iteration`, over the trials both ran.
    pub fn paired(&self, a: Strategy, b: Strategy, iteration: usize) -> Option<Stats> {
        paired(&per_trial(&self.rows, 0, a, iteration, 0), &per_trial(&self.rows, 0, b, iteration, 0))
    }

    /// L, the last iteration.
    pub fn last_iteration(&self) -> usize {
        self.rows.iter().map(|r| r.iteration).max().unwrap_or(0)
    }
}

/// Runs `cfg.strategies` × `cfg.trials` of `learner` on environments from `make_env`, on the
/// current rayon pool (the result does not depend on the thread count), measuring the mean
/// discounted return of each iteration's policy. Every refusal comes back typed: zero trials,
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
    let point = Point {
        make_env: Arc::new(make_env),
        learner: learner.clone(),
        strategies: cfg.strategies.clone(),
        measurement: Measurement {
            episodes: cfg.test_episodes,
            steps: cfg.test_steps,
            names: vec!["return"],
            metrics: Arc::new(|perf, _| vec![perf.mean_discounted]),
            test_policy: None,
            rollout: None,
        },
    };
    let rows = run_jobs(&[point], cfg.seed, cfg.trials, Shard::ALL, &NoStore, &Progress::hidden())?;
    Ok(Compared { strategies: cfg.strategies.clone(), rows })
}
