//! The per-trial rows of the policy-iteration experiments (`trials.csv`, docs/choices.md §4) and
//! the per-trial views the statistics are computed from: one strategy's values over the trials,
//! and paired differences between two strategies on common random numbers.

use std::time::Duration;

use crate::experiments::results::curves::Curves;
use crate::experiments::results::metric::{Metric, Metrics};
use crate::learning::iteration::{IterationLog, Strategy};
use crate::learning::performance::Rollout;
use crate::report::stats::Stats;

/// One row of `trials.csv`: a strategy's state after one iteration of one trial.
#[derive(Clone, Debug, PartialEq)]
pub struct TrialRow {
    /// Grid point index.
    pub point: usize,
    /// Trial index.
    pub trial: usize,
    /// The strategy.
    pub strategy: Strategy,
    /// l (0: the initial policy).
    pub iteration: usize,
    /// The measurement's metrics.
    pub metrics: Metrics,
    /// Test episodes with a non-zero reward (batting: episodes with a hit).
    pub scoring_episodes: usize,
    /// The greedy policy's zero-noise rollout, where the measurement records one.
    pub rollout: Option<Rollout>,
    /// The choice, the fit and the running cost, as the learner logged them (`chosen` 0-based;
    /// `trials.csv` writes it 1-based as `chosen_k`), except that `physics_steps` also counts the
    /// test environment's steps: this job's steps so far.
    pub log: IterationLog,
    /// θ̂ of the row's policy, where the measurement keeps it (`None` at iteration 0, whose
    /// policy is the initial one, and in every result file).
    pub theta: Option<Vec<f64>>,
    /// Wall time of the whole job on its thread, on its last row (zero on the others and on rows
    /// read back from a file): for benchmarks, never written, since it is not deterministic.
    pub job_time: Duration,
}

/// Σ job time over `rows` (each job's time sits on its last row).
pub fn job_time(rows: &[TrialRow]) -> Duration {
    rows.iter().map(|r| r.job_time).sum()
}

/// The curves of one grid point: series = strategy, x = iteration, one curve per metric.
pub fn point_curves(rows: &[TrialRow], point: usize) -> Curves {
    let mut curves = Curves::default();
    for r in rows.iter().filter(|r| r.point == point) {
        for (metric, value) in r.metrics.iter() {
            curves.add(&r.strategy.label(), r.iteration, metric, value);
        }
    }
    curves
}

/// Per trial, `metric` of `strategy` at `point` after `iteration`, in row order.
pub fn per_trial(
    rows: &[TrialRow],
    point: usize,
    strategy: Strategy,
    iteration: usize,
    metric: Metric,
) -> Vec<(usize, f64)> {
    rows.iter()
        .filter(|r| r.point == point && r.strategy == strategy && r.iteration == iteration)
        .filter_map(|r| Some((r.trial, r.metrics.get(metric)?)))
        .collect()
}

/// Statistics of the per-trial differences a − b over the trials both have (in `a`'s order);
/// `None` when they share no trial.
pub fn paired(a: &[(usize, f64)], b: &[(usize, f64)]) -> Option<Stats> {
    Stats::of(&paired_differences(a, b)).ok()
}

/// The per-trial differences a − b over the trials both have, in `a`'s order.
pub fn paired_differences(a: &[(usize, f64)], b: &[(usize, f64)]) -> Vec<f64> {
    a.iter().filter_map(|(t, x)| b.iter().find(|(u, _)| u == t).map(|(_, y)| x - y)).collect()
}
