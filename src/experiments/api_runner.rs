//! The shared runner of the policy-iteration experiments (Figures 4 and 6, and batting sweeps):
//! every (grid point, trial, strategy) is one job of docs/method.md §1.7's loop on common random numbers,
//! measured after every iteration by test episodes. Jobs run in parallel and come back in job
//! order, so results do not depend on the thread count; a shard runs every N-th trial (all the
//! strategies of a trial together, so every shard gets the same mix of cheap and costly jobs), a
//! [`JobStore`] keeps each finished job so an interrupted run can resume, and the tables are a
//! pure function of the per-trial rows, so merged or resumed runs equal the uninterrupted one.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

use rayon::prelude::*;

use super::curves::{Band, Curves};
use super::error::ExperimentError;
use super::store::StoreError;
use super::trial_files::TrialColumns;
use crate::learning::environment::Environment;
use crate::learning::iteration::{Learner, Strategy};
use crate::learning::least_squares::Solver;
use crate::learning::performance::{Performance, TestEpisodes};
use crate::learning::policy::Policy;
use crate::learning::rng::TrialSeed;
use crate::report::progress::Progress;

/// A shard `index` of `count` (1-based index, as `--shard I/N` spells it).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Shard {
    /// I, 1..=N.
    pub index: usize,
    /// N ≥ 1.
    pub count: usize,
}

impl Shard {
    /// The whole run.
    pub const ALL: Shard = Shard { index: 1, count: 1 };

    /// True when `job` belongs to this shard. Trials are dealt round-robin over (point × trial),
    /// point-major, with all the strategies of a trial in one shard: every shard holds the same
    /// mix of strategies (AL costs several fixed-strategy jobs), and when N divides the trials,
    /// the same number of trials of every point.
    pub fn owns(&self, job: &Job, trials: usize) -> bool {
        (job.point * trials + job.trial) % self.count == self.index - 1
    }
}

/// One job: a strategy's whole run of one trial at one grid point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Job {
    /// Its position in the whole run's job order (point, trial, strategy), whatever the shard.
    pub id: usize,
    /// Grid point index.
    pub point: usize,
    /// Trial index.
    pub trial: usize,
    /// The strategy.
    pub strategy: Strategy,
}

/// The jobs of `shard`, in job order, for `trials` trials at points running `strategies[p]`.
pub fn shard_jobs(strategies: &[Vec<Strategy>], trials: usize, shard: Shard) -> Vec<Job> {
    let mut jobs = Vec::new();
    for (point, list) in strategies.iter().enumerate() {
        for trial in 0..trials {
            for &strategy in list {
                jobs.push(Job { id: jobs.len(), point, trial, strategy });
            }
        }
    }
    jobs.retain(|j| shard.owns(j, trials));
    jobs
}

/// Where the jobs of a run are kept as they finish, so an interrupted run can resume.
pub trait JobStore: Sync {
    /// The rows of `job` if an earlier attempt finished it.
    fn finished(&self, job: &Job) -> Option<Vec<TrialRow>>;
    /// Keeps the rows of `job`, which took `seconds` of wall time.
    fn record(&self, job: &Job, rows: &[TrialRow], seconds: f64) -> Result<(), StoreError>;
}

/// A store that keeps nothing: every job runs.
pub struct NoStore;

impl JobStore for NoStore {
    fn finished(&self, _: &Job) -> Option<Vec<TrialRow>> {
        None
    }
    fn record(&self, _: &Job, _: &[TrialRow], _: f64) -> Result<(), StoreError> {
        Ok(())
    }
}

/// One grid point of an experiment: its environment factory, the checked learner (basis, initial
/// policy, parameters), strategies and measurement. Figures 4 and 6 have one point; a sweep has
/// one per grid cell.
pub struct Point<E: Environment> {
    /// Builds a fresh environment (one for training, one for testing, per job).
    pub make_env: Arc<dyn Fn() -> E + Send + Sync>,
    /// φ, π₁ and the loop's parameters.
    pub learner: Learner<E::State>,
    /// The strategies each trial runs, in job order.
    pub strategies: Vec<Strategy>,
    /// What the test episodes measure.
    pub measurement: Measurement<E::State>,
}

/// What the test episodes measure and how the experiment reports it.
pub struct Measurement<S> {
    /// Test episodes per measurement.
    pub episodes: usize,
    /// Steps per test episode.
    pub steps: usize,
    /// Metric names, in `trials.csv` column order; `metrics[0]` is the curve of the figure.
    pub names: Vec<&'static str>,
    /// The metric values of a measured policy.
    pub metrics: MetricsFn<S>,
    /// The policy the test episodes follow instead of the learned one: an equivalent, cheaper
    /// form (the chain walk tabulates it) or its greedy version; `None` tests the policy as it is.
    pub test_policy: Option<PolicyMap<S>>,
    /// What the learned policy's greedy actions do from the initial state without noise
    /// (`policies.csv`); `None` records nothing.
    pub rollout: Option<RolloutFn<S>>,
}

impl<S> Measurement<S> {
    /// The test episodes of one measurement, discounted by `gamma`.
    pub fn test(&self, gamma: f64) -> TestEpisodes {
        TestEpisodes { episodes: self.episodes, steps: self.steps, gamma }
    }
}

/// The metric values of a measured policy, from its test episodes' performance.
pub type MetricsFn<S> = Arc<dyn Fn(&Performance, &Policy<S>) -> Vec<f64> + Send + Sync>;

/// A policy built from another (the form the test episodes follow).
pub type PolicyMap<S> = Arc<dyn Fn(&Policy<S>) -> Policy<S> + Send + Sync>;

/// A policy's greedy zero-noise rollout.
pub type RolloutFn<S> = Arc<dyn Fn(&Policy<S>) -> GreedyRollout + Send + Sync>;

/// A learned policy's greedy zero-noise episode from the initial state (`policies.csv`).
#[derive(Clone, Debug, PartialEq)]
pub struct GreedyRollout {
    /// The actions in the paper's numbering, one digit each (`222211111111`).
    pub actions: String,
    /// The decision step of the first reward, if any (batting: the hit).
    pub hit_step: Option<usize>,
    /// The episode's return (batting: the carry).
    pub carry: f64,
}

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
    pub metrics: Vec<f64>,
    /// Test episodes with a non-zero reward (batting: episodes with a hit).
    pub scoring_episodes: usize,
    /// The greedy policy's zero-noise rollout, where the measurement records one.
    pub rollout: Option<GreedyRollout>,
    /// The chosen candidate (1-based), none at iteration 0.
    pub chosen: Option<usize>,
    /// J̄ per candidate (AL only).
    pub criterion: Vec<f64>,
    /// The fit's solver branch.
    pub solver: Option<Solver>,
    /// ν of the fit.
    pub nu: Option<f64>,
    /// Reward samples used so far.
    pub reward_samples: usize,
    /// Training transitions simulated so far (rewarded and reward-free).
    pub transitions: usize,
    /// Physics steps simulated so far by this job (training and test environments).
    pub physics_steps: u64,
    /// Wall time inside the physics step function so far, for benchmarks of environments that
    /// time it (never written: it is not deterministic).
    pub physics_time: std::time::Duration,
}

/// Runs every job of `shard` (`trials` trials × every strategy at every point) that `store` has
/// not finished yet, records each as it finishes, and ticks `progress` once per job; the rows
/// come back in job order. Refuses zero trials, a seed a configuration file cannot hold, and
/// strategies or a measurement that do not fit a point before any job runs; then fails with the
/// first job's error (a trial the learning core stopped, or the store).
pub fn run_jobs<E: Environment + 'static>(
    points: &[Point<E>],
    seed: u64,
    trials: usize,
    shard: Shard,
    store: &dyn JobStore,
    progress: &Progress,
) -> Result<Vec<TrialRow>, ExperimentError>
where
    E::State: 'static,
{
    crate::learning::params::count("trials", trials)?;
    crate::learning::params::seed("seed", seed)?;
    for p in points {
        crate::learning::params::strategies("strategies", &p.strategies, p.learner.params().candidates.len())?;
        p.measurement.test(p.learner.params().fit.gamma).check()?;
    }
    let strategies: Vec<Vec<Strategy>> = points.iter().map(|p| p.strategies.clone()).collect();
    let jobs = shard_jobs(&strategies, trials, shard);
    // On a failure, the error reported is the one of the first failing job in job order, whatever
    // the thread count: jobs after the first failure found so far are skipped, jobs before it run.
    let first_failure = AtomicUsize::new(usize::MAX);
    let per_job: Vec<Result<Option<Vec<TrialRow>>, ExperimentError>> = jobs
        .par_iter()
        .map(|job| {
            if job.id > first_failure.load(Ordering::Relaxed) {
                return Ok(None);
            }
            let rows = match store.finished(job) {
                Some(rows) => rows,
                None => {
                    let started = std::time::Instant::now();
                    let rows = run_job(&points[job.point], seed, job)
                        .map_err(|source| ExperimentError::Trial {
                            point: job.point,
                            trial: job.trial,
                            strategy: job.strategy,
                            source,
                        })
                        .and_then(|rows| {
                            store.record(job, &rows, started.elapsed().as_secs_f64())?;
                            Ok(rows)
                        });
                    if rows.is_err() {
                        first_failure.fetch_min(job.id, Ordering::Relaxed);
                    }
                    rows?
                }
            };
            progress.tick();
            Ok(Some(rows))
        })
        .collect();
    let mut all = Vec::new();
    for rows in per_job {
        all.extend(rows?.into_iter().flatten());
    }
    Ok(all)
}

fn run_job<E: Environment + 'static>(
    point: &Point<E>,
    seed: u64,
    job: &Job,
) -> Result<Vec<TrialRow>, crate::learning::error::LearningError>
where
    E::State: 'static,
{
    let measurement = &point.measurement;
    let test = measurement.test(point.learner.params().fit.gamma);
    let trial_seed = TrialSeed { master: seed, trial: job.trial as u64 };
    let mut env = (point.make_env)();
    let mut test_env = (point.make_env)();
    let mut rows = Vec::new();
    point.learner.run_trial(&mut env, job.strategy, trial_seed, |rec, _| {
        let rollout = measurement.rollout.as_ref().map(|f| f(&rec.policy));
        let tested = measurement.test_policy.as_ref().map(|f| f(&rec.policy));
        let pi = tested.as_ref().unwrap_or(&rec.policy);
        let perf = test.measure(&mut test_env, pi, trial_seed, rec.iteration)?;
        rows.push(TrialRow {
            point: job.point,
            trial: job.trial,
            strategy: job.strategy,
            iteration: rec.iteration,
            metrics: (measurement.metrics)(&perf, pi),
            scoring_episodes: perf.scoring_episodes,
            rollout,
            chosen: rec.chosen.map(|k| k + 1),
            criterion: rec.criterion.clone(),
            solver: rec.solver,
            nu: rec.nu,
            reward_samples: rec.reward_samples,
            transitions: rec.transitions,
            physics_steps: rec.physics_steps + test_env.physics_steps(),
            physics_time: std::time::Duration::ZERO,
        });
        Ok(())
    })?;
    if let Some(last) = rows.last_mut() {
        last.physics_time = env.physics_time() + test_env.physics_time();
    }
    Ok(rows)
}

/// The curves of one grid point: series = strategy, x = iteration, one metric per name.
pub fn point_curves(rows: &[TrialRow], point: usize, names: &[&str]) -> Curves {
    let mut curves = Curves::default();
    for r in rows.iter().filter(|r| r.point == point) {
        for (name, value) in names.iter().zip(&r.metrics) {
            curves.add(&r.strategy.label(), r.iteration, name, *value);
        }
    }
    curves
}

/// Totals over the last iteration of every job: reward samples, transitions, physics steps, and
/// scoring test episodes per strategy.
pub fn totals(rows: &[TrialRow]) -> serde_json::Value {
    // Each job's totals are those of its own last iteration: grid points may differ in L.
    let mut last: std::collections::BTreeMap<(usize, usize, Strategy), &TrialRow> = std::collections::BTreeMap::new();
    for r in rows {
        let entry = last.entry((r.point, r.trial, r.strategy)).or_insert(r);
        if r.iteration > entry.iteration {
            *entry = r;
        }
    }
    let finals: Vec<&TrialRow> = last.into_values().collect();
    let mut scoring = serde_json::Map::new();
    for r in rows {
        let entry = scoring.entry(r.strategy.label()).or_insert(serde_json::json!(0));
        *entry = serde_json::json!(entry.as_u64().unwrap_or(0) + r.scoring_episodes as u64);
    }
    serde_json::json!({
        "reward_samples": finals.iter().map(|r| r.reward_samples).sum::<usize>(),
        "transitions": finals.iter().map(|r| r.transitions).sum::<usize>(),
        "physics_steps": finals.iter().map(|r| r.physics_steps).sum::<u64>(),
        "scoring_test_episodes": scoring,
    })
}

/// How a single-point experiment draws its figure: file name, title, one panel per
/// (metric, panel title, y label), and horizontal reference levels on the first panel.
pub struct FigureSpec {
    /// File stem (`figure4`: `figure4.svg` and `figure4.png`).
    pub file: &'static str,
    /// Figure title.
    pub title: &'static str,
    /// Panels.
    pub panels: Vec<(&'static str, String, &'static str)>,
    /// Reference levels (label, value) drawn across the first panel.
    pub references: Vec<(String, f64)>,
}

/// How many rollouts [`rollout_summary`] lists per strategy.
const ROLLOUTS_LISTED: usize = 5;

/// The distribution of greedy rollouts per strategy at the last iteration of `point`: the most
/// common action strings with their share of trials, hit step and carry.
pub fn rollout_summary(rows: &[TrialRow], point: usize) -> serde_json::Value {
    let last = rows.iter().filter(|r| r.point == point).map(|r| r.iteration).max().unwrap_or(0);
    let finals: Vec<&TrialRow> =
        rows.iter().filter(|r| r.point == point && r.iteration == last && r.rollout.is_some()).collect();
    let mut out = serde_json::Map::new();
    let mut order: Vec<Strategy> = Vec::new();
    for r in &finals {
        if !order.contains(&r.strategy) {
            order.push(r.strategy);
        }
    }
    for strategy in order {
        let mine: Vec<&GreedyRollout> =
            finals.iter().filter(|r| r.strategy == strategy).filter_map(|r| r.rollout.as_ref()).collect();
        let mut kinds: Vec<(&GreedyRollout, usize)> = Vec::new();
        for g in &mine {
            match kinds.iter_mut().find(|(k, _)| k.actions == g.actions) {
                Some((_, n)) => *n += 1,
                None => kinds.push((g, 1)),
            }
        }
        kinds.sort_by(|a, b| b.1.cmp(&a.1).then_with(|| a.0.actions.cmp(&b.0.actions)));
        let listed: Vec<serde_json::Value> = kinds
            .iter()
            .take(ROLLOUTS_LISTED)
            .map(|(g, n)| {
                serde_json::json!({
                    "actions": g.actions,
                    "share": *n as f64 / mine.len() as f64,
                    "hit_step": g.hit_step,
                    "carry": g.carry,
                })
            })
            .collect();
        let hits = mine.iter().filter(|g| g.hit_step.is_some()).count();
        out.insert(
            strategy.label(),
            serde_json::json!({
                "trials": mine.len(),
                "distinct": kinds.len(),
                "hitting_share": hits as f64 / mine.len() as f64,
                "mean_carry": mine.iter().map(|g| g.carry).sum::<f64>() / mine.len() as f64,
                "most_common": listed,
            }),
        );
    }
    serde_json::Value::Object(out)
}

/// Paired comparison at the last iteration: for every other strategy, the mean and standard
/// error of the per-trial difference AL − strategy in `metric` (common random numbers make it
/// paired).
pub fn paired_final(rows: &[TrialRow], metric: usize, point: usize) -> serde_json::Value {
    let last = rows.iter().filter(|r| r.point == point).map(|r| r.iteration).max().unwrap_or(0);
    let mut others: Vec<Strategy> = Vec::new();
    for r in rows.iter().filter(|r| r.point == point && r.iteration == last && r.strategy != Strategy::Active) {
        if !others.contains(&r.strategy) {
            others.push(r.strategy);
        }
    }
    let active = per_trial(rows, point, Strategy::Active, last, metric);
    let mut out = serde_json::Map::new();
    for other in others {
        if let Some(s) = paired(&active, &per_trial(rows, point, other, last, metric)) {
            out.insert(format!("AL-{other}"), serde_json::json!({"mean": s.mean, "se": s.se, "n": s.n}));
        }
    }
    serde_json::Value::Object(out)
}

/// Per trial, `metric` of `strategy` at `point` after `iteration`, in row order.
pub fn per_trial(
    rows: &[TrialRow],
    point: usize,
    strategy: Strategy,
    iteration: usize,
    metric: usize,
) -> Vec<(usize, f64)> {
    rows.iter()
        .filter(|r| r.point == point && r.strategy == strategy && r.iteration == iteration)
        .map(|r| (r.trial, r.metrics[metric]))
        .collect()
}

/// Statistics of the per-trial differences a − b over the trials both have (in `a`'s order);
/// `None` when they share no trial.
pub fn paired(a: &[(usize, f64)], b: &[(usize, f64)]) -> Option<crate::report::stats::Stats> {
    crate::report::stats::Stats::of(&paired_differences(a, b))
}

/// The per-trial differences a − b over the trials both have, in `a`'s order.
pub fn paired_differences(a: &[(usize, f64)], b: &[(usize, f64)]) -> Vec<f64> {
    a.iter().filter_map(|(t, x)| b.iter().find(|(u, _)| u == t).map(|(_, y)| x - y)).collect()
}

/// The output files of a single-point experiment from its rows: curves, trials, figure and the
/// summary (totals, final means, paired comparisons). Also used by `merge`.
pub fn single_point_output(
    rows: &[TrialRow],
    names: &[&str],
    candidates: usize,
    strategies: &[Strategy],
    figure: &FigureSpec,
) -> super::RunOutput {
    let curves = point_curves(rows, 0, names);
    let labels: Vec<String> = strategies.iter().map(Strategy::label).collect();
    let series: Vec<(String, bool)> = strategies.iter().map(|s| (s.label(), s.is_fixed())).collect();
    let last = rows.iter().map(|r| r.iteration).max().unwrap_or(0);
    let final_means: serde_json::Map<String, serde_json::Value> = labels
        .iter()
        .filter_map(|l| {
            let s = curves.stats(l, last, names[0])?;
            Some((l.clone(), serde_json::json!({"mean": s.mean, "se": s.se, "n": s.n})))
        })
        .collect();
    let mut panels: Vec<_> = figure
        .panels
        .iter()
        .map(|(metric, title, y)| curves.panel(title, "iteration", y, metric, &series, Band::MeanSe))
        .collect();
    if let Some(first) = panels.first_mut() {
        first.references = figure.references.clone();
    }

    let mut summary = totals(rows);
    summary["final"] = serde_json::Value::Object(final_means);
    summary["paired_final_AL_minus_fixed"] = paired_final(rows, 0, 0);
    let rollouts = rows.iter().any(|r| r.rollout.is_some());
    let mut files = vec![
        ("curves.csv".to_string(), curves.table().to_csv().into_bytes()),
        ("trials.csv".to_string(), TrialColumns { names, candidates, rollouts }.write(rows).into_bytes()),
    ];
    files.extend(crate::report::plot::figure_files(figure.file, figure.title, &panels));
    super::RunOutput { files, summary }
}
