//! The shared runner of the policy-iteration experiments (Figures 4 and 6, and batting sweeps):
//! every (grid point, trial, strategy) is one job of docs/method.md §1.7's loop on common random numbers,
//! measured after every iteration by test episodes. Jobs run in parallel and come back in job
//! order, so results do not depend on the thread count; a shard runs every N-th trial (all the
//! strategies of a trial together, so every shard gets the same mix of cheap and costly jobs), a
//! [`JobStore`] keeps each finished job so an interrupted run can resume, and the tables are a
//! pure function of the per-trial rows, so merged or resumed runs equal the uninterrupted one.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, PoisonError};

use rayon::prelude::*;

use crate::experiments::error::ExperimentError;
use crate::experiments::results::metric::{Metric, Metrics};
use crate::experiments::results::rows::TrialRow;
use crate::experiments::runs::job::{shard_jobs, Job, Shard};
use crate::experiments::runs::store::{JobStore, StoreError};
use crate::learning::environment::Environment;
use crate::learning::iteration::{IterationLog, Learner, Strategy};
use crate::learning::performance::{Performance, Rollout, TestEpisodes};
use crate::learning::policy::Policy;
use crate::learning::rng::{Purpose, TrialSeed};
use crate::report::progress::Progress;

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
    /// γ of the discounted totals; `None`: the learner's.
    pub gamma: Option<f64>,
    /// The metric values of a measured policy.
    pub metrics: MetricsFn<S>,
    /// The policy the test episodes follow instead of the learned one: an equivalent, cheaper
    /// form (the chain walk tabulates it) or its greedy version; `None` tests the policy as it is.
    pub test_policy: Option<PolicyMap<S>>,
    /// What the learned policy's greedy actions do from the initial state without noise
    /// (`policies.csv`); `None` records nothing.
    pub rollout: Option<RolloutFn<S>>,
    /// Held-out test episodes per measurement (0: none), on streams of their own: their mean
    /// undiscounted return is the metric [`HELD_OUT`], on which a front end chooses the best
    /// iteration for the test episodes to score.
    pub held_out: usize,
    /// Whether each row keeps the θ̂ of its policy ([`TrialRow::theta`]): for a front end that
    /// returns the learned policies; result files never hold it.
    pub keep_theta: bool,
}

impl<S> Measurement<S> {
    /// The test episodes of one measurement, discounted by its own γ or else the learner's `gamma`.
    pub fn test(&self, gamma: f64) -> TestEpisodes {
        TestEpisodes { episodes: self.episodes, steps: self.steps, gamma: self.gamma.unwrap_or(gamma) }
    }
}

/// The metric values of a measured policy, from its test episodes' performance.
pub type MetricsFn<S> = Arc<dyn Fn(&Performance, &Policy<S>) -> Metrics + Send + Sync>;

/// The policy the test episodes follow.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TestPolicy {
    /// The learned ε-greedy policy itself (the paper's measure, the default).
    #[default]
    Evaluation,
    /// Its greedy version (ε = 0).
    Greedy,
}

impl TestPolicy {
    /// The map from the learned policy to the tested one (`None`: the learned policy itself).
    pub fn map<S: 'static>(self) -> Option<PolicyMap<S>> {
        match self {
            TestPolicy::Evaluation => None,
            TestPolicy::Greedy => Some(Arc::new(|pi: &Policy<S>| pi.epsilon_greedy_version(0.0))),
        }
    }
}

impl std::str::FromStr for TestPolicy {
    type Err = crate::learning::params::InvalidParameter;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        crate::learning::params::parse_variant("test_policy", s)
    }
}

/// The mean undiscounted return of a measurement's held-out episodes ([`Measurement::held_out`]).
pub const HELD_OUT: Metric = Metric::named("held_out");

/// A policy built from another (the form the test episodes follow).
pub type PolicyMap<S> = Arc<dyn Fn(&Policy<S>) -> Policy<S> + Send + Sync>;

/// A policy's greedy zero-noise rollout.
pub type RolloutFn<S> = Arc<dyn Fn(&Policy<S>) -> Rollout + Send + Sync>;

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
        crate::learning::iteration::check_strategies("strategies", &p.strategies, p.learner.params().candidates.len())?;
        p.measurement.test(p.learner.params().fit.gamma).check()?;
    }
    let strategies: Vec<Vec<Strategy>> = points.iter().map(|p| p.strategies.clone()).collect();
    let jobs = shard_jobs(&strategies, trials, shard);
    let initial: Vec<InitialSlot> = (0..points.len() * trials).map(|_| Mutex::new(None)).collect();
    run_each(&jobs, store, progress, |job| {
        run_job(&points[job.point], seed, job, &initial[job.point * trials + job.trial]).map_err(|source| {
            ExperimentError::Trial { point: job.point, trial: job.trial, strategy: job.strategy, source }
        })
    })
}

/// Runs `jobs` in parallel, each by `run` (its rows, the last carrying the job's wall time), except
/// those `store` has finished; records each job as it finishes and ticks `progress` once per job.
/// The rows come back in job order. On a failure the error reported is the one of the first
/// failing job in job order, whatever the thread count: jobs after the first failure found so
/// far are skipped, jobs before it run.
pub fn run_each(
    jobs: &[Job],
    store: &dyn JobStore,
    progress: &Progress,
    run: impl Fn(&Job) -> Result<Vec<TrialRow>, ExperimentError> + Sync,
) -> Result<Vec<TrialRow>, ExperimentError> {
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
                    let rows = interrupted(progress).and_then(|()| run(job)).and_then(|rows| {
                        interrupted(progress)?;
                        let seconds = crate::experiments::results::rows::job_time(&rows).as_secs_f64();
                        store.record(job, &rows, seconds)?;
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

/// A cancelled run's error ([`StoreError::Interrupted`]): no job starts, and no finished one is
/// kept, once the run's [`Progress`] is cancelled.
fn interrupted(progress: &Progress) -> Result<(), ExperimentError> {
    if progress.cancelled() {
        Err(StoreError::Interrupted.into())
    } else {
        Ok(())
    }
}

/// What one measurement of a policy gave, for its row.
#[derive(Clone)]
struct Measured {
    metrics: Metrics,
    scoring_episodes: usize,
    rollout: Option<Rollout>,
    /// The test environment's physics steps for it.
    test_steps: u64,
}

/// The iteration-0 measurement of one (point, trial). Every strategy's job of the trial starts
/// from the same initial policy and tests it on the same streams with the same measurement, so
/// within one [`run_jobs`] the point and the trial determine it: the first job to reach it
/// simulates it while the others of the trial wait, then take it (docs/choices.md §4).
type InitialSlot = Mutex<Option<Measured>>;

fn run_job<E: Environment + 'static>(
    point: &Point<E>,
    seed: u64,
    job: &Job,
    initial: &InitialSlot,
) -> Result<Vec<TrialRow>, crate::learning::error::LearningError>
where
    E::State: 'static,
{
    let start = std::time::Instant::now();
    let measurement = &point.measurement;
    let test = measurement.test(point.learner.params().fit.gamma);
    let trial_seed = TrialSeed { master: seed, trial: job.trial as u64 };
    let mut env = (point.make_env)();
    let mut test_env = (point.make_env)();
    // Steps of a shared iteration-0 measurement this job's test environment did not simulate:
    // each job's rows count the steps its results rest on, as if it had simulated them.
    let mut borrowed_steps = 0;
    let mut rows = Vec::new();
    point.learner.run_trial(&mut env, job.strategy, trial_seed, |rec, _| {
        let measure = |test_env: &mut E| -> Result<Measured, crate::learning::error::LearningError> {
            let before = test_env.physics_steps();
            let rollout = measurement.rollout.as_ref().map(|f| f(&rec.policy));
            let tested = measurement.test_policy.as_ref().map(|f| f(&rec.policy));
            let pi = tested.as_ref().unwrap_or(&rec.policy);
            let perf = test.measure(test_env, pi, trial_seed, rec.iteration)?;
            let mut metrics = (measurement.metrics)(&perf, pi);
            if measurement.held_out > 0 {
                let held_out = TestEpisodes { episodes: measurement.held_out, ..test };
                let perf = held_out.measure_on(test_env, pi, trial_seed, rec.iteration, Purpose::HeldOut)?;
                metrics = Metrics::of(metrics.iter().chain([(HELD_OUT, perf.total / measurement.held_out as f64)]));
            }
            Ok(Measured {
                metrics,
                scoring_episodes: perf.scoring_episodes,
                rollout,
                test_steps: test_env.physics_steps() - before,
            })
        };
        let measured = if rec.iteration == 0 {
            let mut slot = initial.lock().unwrap_or_else(PoisonError::into_inner);
            match &*slot {
                Some(shared) => {
                    borrowed_steps = shared.test_steps;
                    shared.clone()
                }
                None => slot.insert(measure(&mut test_env)?).clone(),
            }
        } else {
            measure(&mut test_env)?
        };
        rows.push(TrialRow {
            point: job.point,
            trial: job.trial,
            strategy: job.strategy,
            iteration: rec.iteration,
            metrics: measured.metrics,
            scoring_episodes: measured.scoring_episodes,
            rollout: measured.rollout,
            log: IterationLog {
                physics_steps: rec.log.physics_steps + test_env.physics_steps() + borrowed_steps,
                ..rec.log.clone()
            },
            theta: point.measurement.keep_theta.then(|| rec.policy.theta().map(<[f64]>::to_vec)).flatten(),
            job_time: std::time::Duration::ZERO,
        });
        Ok(())
    })?;
    if let Some(last) = rows.last_mut() {
        last.job_time = start.elapsed();
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use std::sync::atomic::AtomicU64;

    use super::*;
    use crate::environments::chain_walk::{ChainBasis, ChainModel, ChainState, ChainWalk, NUM_ACTIONS};
    use crate::experiments::runs::store::NoStore;
    use crate::learning::environment::Step;
    use crate::learning::iteration::ApiParams;
    use crate::learning::policy::CandidateSpec;

    /// The chain walk, counting its steps as physics steps, also into a counter all its copies share.
    struct Counted {
        env: ChainWalk,
        steps: u64,
        all: Arc<AtomicU64>,
    }

    impl Environment for Counted {
        type State = ChainState;
        fn num_actions(&self) -> usize {
            self.env.num_actions()
        }
        fn reset(&mut self, seed: u64, observe_rewards: bool) -> ChainState {
            self.env.reset(seed, observe_rewards)
        }
        fn step(&mut self, action: usize) -> Step<ChainState> {
            self.steps += 1;
            self.all.fetch_add(1, Ordering::Relaxed);
            self.env.step(action)
        }
        fn physics_steps(&self) -> u64 {
            self.steps
        }
    }

    fn point(strategies: Vec<Strategy>, all: &Arc<AtomicU64>) -> Point<Counted> {
        let model = Arc::new(ChainModel::paper());
        let all = Arc::clone(all);
        let candidates = vec![
            CandidateSpec { epsilon: 0.2, alpha: Some(0), mu: 0.9 },
            CandidateSpec { epsilon: 0.2, alpha: Some(1), mu: 0.9 },
        ];
        let params = ApiParams { iterations: 2, ..ApiParams::paper(candidates) };
        Point {
            make_env: Arc::new(move || Counted {
                env: ChainWalk::new(Arc::clone(&model)),
                steps: 0,
                all: Arc::clone(&all),
            }),
            learner: Learner::new(Arc::new(ChainBasis::paper()), Policy::Uniform { num_actions: NUM_ACTIONS }, params)
                .unwrap(),
            strategies,
            measurement: Measurement {
                episodes: 7,
                steps: 9,
                gamma: None,
                metrics: Arc::new(|perf, _| {
                    Metrics::of([(crate::experiments::results::metric::Metric::named("return"), perf.mean_discounted)])
                }),
                test_policy: None,
                rollout: None,
                held_out: 0,
                keep_theta: false,
            },
        }
    }

    fn run(strategies: Vec<Strategy>, all: &Arc<AtomicU64>) -> Vec<TrialRow> {
        let rows = run_jobs(&[point(strategies, all)], 5, 3, Shard::ALL, &NoStore, &Progress::hidden()).unwrap();
        rows.into_iter().map(|r| TrialRow { job_time: std::time::Duration::ZERO, ..r }).collect()
    }

    #[test]
    fn the_shared_iteration_0_test_gives_every_job_the_rows_it_gives_alone_and_is_simulated_once() {
        let strategies = vec![Strategy::Fixed(0), Strategy::Fixed(1), Strategy::Active];
        let together = Arc::new(AtomicU64::new(0));
        let rows = run(strategies.clone(), &together);
        let alone = Arc::new(AtomicU64::new(0));
        let mut separate: Vec<TrialRow> = Vec::new();
        for &s in &strategies {
            separate.extend(run(vec![s], &alone));
        }
        let key = |r: &TrialRow| (r.trial, r.strategy.label(), r.iteration);
        let (mut rows_sorted, mut separate) = (rows.clone(), separate);
        rows_sorted.sort_by_key(key);
        separate.sort_by_key(key);
        assert_eq!(rows_sorted, separate, "the same rows, physics steps included");
        // Alone, each strategy simulates its own iteration-0 test: 7 episodes of 9 steps per trial
        // (the chain walk has no terminal state), twice more per trial than together.
        let initial_test: u64 = rows
            .iter()
            .filter(|r| r.iteration == 0 && r.strategy == Strategy::Fixed(0))
            .map(|r| r.log.physics_steps)
            .sum();
        assert_eq!(initial_test, 3 * 7 * 9);
        assert_eq!(alone.load(Ordering::Relaxed) - together.load(Ordering::Relaxed), 2 * initial_test);
    }
}
