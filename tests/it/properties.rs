//! The property-based suite of docs/method.md §1.9: numeric inputs drawn from the whole `f64`
//! range (NaN, ±∞, huge, tiny, negative, zero), action counts, policies, bases and environments
//! that misbehave (NaN or huge rewards and states, changing action counts, early termination).
//! Every call returns a typed error or a finite `Ok`, never panics, and returns within a deadline:
//! each case runs on a thread of its own, and a case that has not returned in time fails the test
//! instead of stalling it.

use std::sync::mpsc;
use std::sync::Arc;
use std::time::Duration;

use activepi::environments::batting::Batting;
use activepi::learning::criterion::{generalization_error_estimate, JForm, SecondMoment};
use activepi::learning::least_squares::{iw_least_squares, lstd_q, Regularisation, WeightedBlock};
use activepi::physics::scene_config::SceneConfig;
use activepi::prelude::*;
use nalgebra::DMatrix;
use proptest::prelude::{any, prop, Just};
use proptest::strategy::Strategy as Gen;
use proptest::test_runner::{Config, RngSeed};
use proptest::{prop_assert, prop_assert_eq, prop_oneof, proptest};

use activepi::learning::iteration::Strategy;

/// How long one case may take: the slowest case here runs in milliseconds.
const DEADLINE: Duration = Duration::from_secs(20);

/// Runs `f` on a thread of its own and returns its value; fails the test when `f` panics or has
/// not returned within [`DEADLINE`] (a hang, which would otherwise stall the suite).
fn within_deadline<T: Send + 'static>(what: &str, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    match rx.recv_timeout(DEADLINE) {
        Ok(value) => value,
        Err(mpsc::RecvTimeoutError::Timeout) => panic!("{what} did not return within {DEADLINE:?}"),
        Err(mpsc::RecvTimeoutError::Disconnected) => panic!("{what} panicked"),
    }
}

/// The suite's configuration: `cases` cases from a fixed seed, so that a run is reproducible and
/// CI's verdict depends on the code only; `PROPTEST_RNG_SEED=<n>` draws another sample (explore
/// with several before a change lands), and failures are not written into the source tree.
fn config(cases: u32) -> Config {
    let mut config = Config { cases, failure_persistence: None, ..Config::default() };
    if config.rng_seed == RngSeed::Random {
        config.rng_seed = RngSeed::Fixed(20_091_117);
    }
    config
}

/// Any double, with the values that break numerical code drawn often.
fn any_number() -> impl Gen<Value = f64> {
    prop_oneof![
        3 => -10.0..10.0f64,
        1 => prop::sample::select(vec![
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            0.0,
            -0.0,
            f64::MAX,
            -f64::MAX,
            f64::MIN_POSITIVE,
            1e308,
            -1e308,
            1e-308,
            1e154,
            1e-154,
            5e-324,
        ]),
        1 => any::<f64>(),
    ]
}

/// Mostly finite values, sometimes anything: designs that are nearly always factorisable, so
/// that the factorisations themselves are exercised.
fn mostly_finite() -> impl Gen<Value = f64> {
    prop_oneof![12 => -3.0..3.0f64, 1 => any_number()]
}

fn matrix(rows: usize, cols: usize, entry: impl Gen<Value = f64>) -> impl Gen<Value = DMatrix<f64>> {
    prop::collection::vec(entry, rows * cols).prop_map(move |v| DMatrix::from_vec(rows, cols, v))
}

/// A weighted regression problem: a design, weights, rewards and a regularisation.
fn regression() -> impl Gen<Value = (DMatrix<f64>, Vec<f64>, Vec<f64>, f64, f64)> {
    (1usize..10, 1usize..6).prop_flat_map(|(rows, cols)| {
        (
            matrix(rows, cols, mostly_finite()),
            prop::collection::vec(prop_oneof![8 => 0.0..3.0f64, 1 => any_number()], rows),
            prop::collection::vec(prop_oneof![8 => -5.0..5.0f64, 1 => any_number()], rows),
            prop_oneof![2 => Just(0.0), 1 => 0.0..1.0f64, 1 => any_number()],
            prop_oneof![3 => Just(1.0), 1 => any_number()],
        )
    })
}

proptest! {
    #![proptest_config(config(400))]

    /// The importance-weighted least squares, its criterion J and LSTD-Q, on any design: a typed
    /// error or a finite θ̂ (and J), in time.
    #[test]
    fn least_squares_and_j_are_finite_or_refused((x, w, r, ridge, cutoff) in regression()) {
        let (fit, j, lstd) = within_deadline("a fit", move || {
            let reg = Regularisation { ridge, cutoff };
            let block = WeightedBlock::new(x.clone(), w.clone());
            let fit = iw_least_squares(&[&block], &r, reg);
            let j = JForm::ALL.map(|form| generalization_error_estimate(&SecondMoment::new(&[&block], form), &[&block], reg));
            let next = x.map(|v| 0.5 * v);
            let lstd = lstd_q(&x, &next, &w, &r, 0.9, ridge.abs().min(1e6));
            (fit, j, lstd)
        });
        if let Ok(fit) = fit {
            prop_assert!(fit.theta.iter().all(|t| t.is_finite()), "θ̂ {:?}", fit.theta);
            prop_assert!(fit.rank >= 1);
        }
        for (form, j) in JForm::ALL.iter().zip(&j) {
            if let Ok((j, _)) = j {
                prop_assert!(j.is_finite(), "{form:?}: {j}");
            }
        }
        // The default form is a sum of squares: never negative, whatever the design.
        if let Ok((j, _)) = &j[0] {
            prop_assert!(*j >= 0.0, "J = {j}");
        }
        if let Ok(fit) = lstd {
            prop_assert!(fit.theta.iter().all(|t| t.is_finite()));
        }
    }

    /// Statistics refuse non-finite and empty samples and are finite otherwise; one value has no
    /// spread.
    #[test]
    fn statistics_are_finite_or_refused(values in prop::collection::vec(any_number(), 0..12)) {
        match Stats::of(&values) {
            Ok(s) => {
                prop_assert!(values.iter().all(|v| v.is_finite()));
                prop_assert!(s.mean.is_finite() && s.median.is_finite() && s.n == values.len());
                let (lo, hi) = values.iter().fold((f64::MAX, -f64::MAX), |(l, h), &v| (l.min(v), h.max(v)));
                prop_assert!(lo <= s.mean && s.mean <= hi && lo <= s.median && s.median <= hi);
                prop_assert_eq!(s.has_spread(), values.len() >= 2);
                if s.has_spread() {
                    prop_assert!(s.std.is_finite() && s.se.is_finite() && s.std >= 0.0);
                } else {
                    prop_assert!(s.std.is_nan() && s.se.is_nan());
                }
            }
            Err(StatsError::Overflow { .. }) => {
                prop_assert!(values.iter().all(|v| v.is_finite()) && values.len() >= 2);
            }
            Err(_) => prop_assert!(values.is_empty() || values.iter().any(|v| !v.is_finite())),
        }
    }
}

/// A point on a line whose dynamics, rewards, states and action count misbehave as drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Point([f64; 1]);

impl State for Point {
    type Key = u64;
    fn key(&self) -> u64 {
        self.0[0].to_bits()
    }
}

impl AsRef<[f64]> for Point {
    fn as_ref(&self) -> &[f64] {
        &self.0
    }
}

#[derive(Clone, Debug)]
struct Misbehaving {
    /// Values the rewards are drawn from, cyclically.
    rewards: Vec<f64>,
    /// A state coordinate returned at every `every`-th step (1-based), else the drift's.
    odd_state: f64,
    every: usize,
    /// The episode terminates after this many steps (0: never).
    terminate_after: usize,
    /// Actions reported before and after `switch_at` resets.
    actions: (usize, usize),
    switch_at: usize,
    x: f64,
    steps: usize,
    resets: usize,
    rng: Stream,
}

impl Environment for Misbehaving {
    type State = Point;
    fn num_actions(&self) -> usize {
        if self.resets < self.switch_at {
            self.actions.0
        } else {
            self.actions.1
        }
    }
    fn reset(&mut self, seed: u64, _: bool) -> Point {
        self.rng = episode_stream(seed);
        self.resets += 1;
        self.steps = 0;
        self.x = self.rng.random_range(-1.0..1.0);
        Point([self.x])
    }
    fn step(&mut self, action: usize) -> Step<Point> {
        self.steps += 1;
        self.x += if action == 0 { -0.3 } else { 0.3 } + 0.1 * self.rng.random_range(-1.0..1.0);
        let reward = self.rewards[self.steps % self.rewards.len()];
        let x = if self.every > 0 && self.steps.is_multiple_of(self.every) { self.odd_state } else { self.x };
        Step { state: Point([x]), reward, terminated: self.terminate_after > 0 && self.steps >= self.terminate_after }
    }
}

fn environment() -> impl Gen<Value = Misbehaving> {
    (
        prop::collection::vec(prop_oneof![6 => 0.0..1.0f64, 1 => any_number()], 1..4),
        any_number(),
        prop_oneof![3 => Just(0usize), 1 => 1usize..8],
        prop_oneof![3 => Just(0usize), 1 => 1usize..4],
        prop_oneof![6 => Just((2usize, 2usize)), 1 => (1usize..4, 1usize..4)],
        0usize..60,
    )
        .prop_map(|(rewards, odd_state, every, terminate_after, actions, switch_at)| Misbehaving {
            rewards,
            odd_state,
            every,
            terminate_after,
            actions,
            switch_at,
            x: 0.0,
            steps: 0,
            resets: 0,
            rng: episode_stream(0),
        })
}

/// What a learner is built from: centres, width, the loop's numbers and the initial policy's ε.
#[derive(Clone, Debug)]
struct Parts {
    centres: Vec<f64>,
    sigma: f64,
    ridge: f64,
    cutoff: f64,
    offset: i32,
    initial_epsilon: f64,
    gamma: f64,
    candidate_epsilon: f64,
    strategy: usize,
}

fn parts() -> impl Gen<Value = Parts> {
    (
        prop::collection::vec(prop_oneof![6 => -2.0..2.0f64, 1 => any_number()], 1..4),
        prop_oneof![4 => 0.3..3.0f64, 1 => any_number()],
        prop_oneof![3 => Just(0.0), 1 => 0.0..1.0f64, 1 => any_number()],
        prop_oneof![4 => Just(1.0), 1 => any_number()],
        prop_oneof![4 => -1i32..3, 1 => any::<i32>()],
        prop_oneof![4 => 0.0..1.0f64, 1 => any_number()],
        prop_oneof![4 => 0.5..0.99f64, 1 => any_number()],
        prop_oneof![4 => 0.0..1.0f64, 1 => any_number()],
        0usize..5,
    )
        .prop_map(
            |(centres, sigma, ridge, cutoff, offset, initial_epsilon, gamma, candidate_epsilon, strategy)| Parts {
                centres,
                sigma,
                ridge,
                cutoff,
                offset,
                initial_epsilon,
                gamma,
                candidate_epsilon,
                strategy,
            },
        )
}

/// The outcome of building a learner and running one trial of it, with every θ̂ and J it produced
/// and the measured returns.
type TrialOutcome = Result<(Vec<Vec<f64>>, Vec<f64>, Vec<f64>), String>;

fn run(parts: Parts, mut env: Misbehaving) -> TrialOutcome {
    let basis = GaussianBasis::new(parts.centres.iter().map(|&c| vec![c]).collect(), parts.sigma, 2)
        .map_err(|e| e.to_string())?;
    let basis: Arc<dyn Basis<Point>> = Arc::new(basis);
    let candidates = vec![
        CandidateSpec { epsilon: parts.candidate_epsilon, alpha: Some(0), mu: 0.5 },
        CandidateSpec { epsilon: 0.2, alpha: Some(1), mu: 0.5 },
    ];
    let params = ApiParams {
        iterations: 3,
        episodes: 3,
        steps: 4,
        criterion_repeats: 2,
        fit: FitParams { ridge: parts.ridge, cutoff: parts.cutoff, gamma: parts.gamma, ..FitParams::paper(0.9) },
        improvement: Improvement::EpsilonGreedy { offset: parts.offset, ties: Ties::Lowest },
        ..ApiParams::paper(candidates)
    };
    let greedy = Greedy::Linear(LinearQ { theta: vec![0.1; basis.len()], basis: Arc::clone(&basis) });
    let initial = Policy::EpsilonGreedy { greedy, epsilon: parts.initial_epsilon, num_actions: 2 };
    let learner = Learner::new(basis, initial, params).map_err(|e| e.to_string())?;
    let strategy = [Strategy::Active, Strategy::Fixed(0), Strategy::Fixed(1), Strategy::OnPolicy, Strategy::Random]
        [parts.strategy];
    let seed = TrialSeed { master: 5, trial: 2 };
    let test = TestEpisodes { episodes: 2, steps: 4, gamma: 0.9 };
    let mut returns = Vec::new();
    let records = learner
        .run_trial(&mut env, strategy, seed, |rec, env| {
            let perf = test.measure(env, &rec.policy, seed, rec.iteration)?;
            returns.extend([perf.mean_discounted, perf.total, perf.total_discounted]);
            Ok(())
        })
        .map_err(|e| e.to_string())?;
    let thetas = records.iter().filter_map(|r| r.policy.theta().map(<[f64]>::to_vec)).collect();
    let js = records.iter().flat_map(|r| r.log.criterion.clone()).collect();
    Ok((thetas, js, returns))
}

proptest! {
    #![proptest_config(config(300))]

    /// Active policy iteration end to end, with misbehaving parts: every trial ends with a typed
    /// error or with finite θ̂, J and test returns, in time; every error message names something.
    #[test]
    fn a_trial_is_finite_or_refused(parts in parts(), env in environment()) {
        let outcome = within_deadline("a trial", move || run(parts, env));
        match outcome {
            Ok((thetas, js, returns)) => {
                prop_assert!(thetas.iter().flatten().all(|t| t.is_finite()), "θ̂ {:?}", thetas);
                prop_assert!(js.iter().all(|j| j.is_finite()), "J {:?}", js);
                prop_assert!(returns.iter().all(|r| r.is_finite()), "returns {:?}", returns);
            }
            Err(message) => prop_assert!(!message.is_empty()),
        }
    }

    /// The free measurement checks what `TestEpisodes::measure` checks: counts, γ, the policy and
    /// its action count; it never panics, even for a policy wider than the action limit.
    #[test]
    fn a_free_measurement_is_finite_or_refused(
        episodes in 0usize..4,
        steps in 0usize..5,
        gamma in any_number(),
        actions in 0usize..20,
        epsilon in any_number(),
        env in environment(),
    ) {
        let result = within_deadline("a measurement", move || {
            let mut env = env;
            let basis: Arc<dyn Basis<Point>> = Arc::new(GaussianBasis::new(vec![vec![0.0]], 1.0, actions.max(1)).unwrap());
            let greedy = Greedy::Linear(LinearQ { theta: vec![0.5; basis.len()], basis });
            let pi = Policy::EpsilonGreedy { greedy, epsilon, num_actions: actions };
            measure(&mut env, &pi, episodes, steps, gamma, &mut episode_stream(3)).map_err(|e| e.to_string())
        });
        if let Ok(perf) = result {
            prop_assert!(perf.total.is_finite() && perf.mean_discounted.is_finite());
        }
    }
}

/// A scene value drawn from the whole `f64` range or from inside its own allowed range, its ends
/// included (the ends are where an unstable simulation would show).
fn scene_value(key: &'static str) -> impl Gen<Value = (&'static str, f64)> {
    let (lo, hi) = SceneConfig::range(key).expect("a scene key");
    prop_oneof![
        1 => any_number(),
        1 => prop::sample::select(vec![lo, hi]),
        2 => lo..=hi,
    ]
    .prop_map(move |v| (key, v))
}

fn scene_keys() -> Vec<&'static str> {
    SceneConfig::keys().into_iter().map(|k| &*Box::leak(k.into_boxed_str())).collect()
}

proptest! {
    #![proptest_config(config(250))]

    /// No scene value ends the process: each is refused by `set` or `validate`, or the scene runs
    /// a rewarded episode whose states and reward are finite, or are reported as a divergence
    /// (docs/batting-scene.md §3.1 "ranges"). An ODE assertion would abort this test binary.
    #[test]
    fn no_scene_value_aborts(
        values in prop::collection::vec(prop::sample::select(scene_keys()).prop_flat_map(scene_value), 1..6),
        actions in prop::collection::vec(0usize..2, 12),
        seed in any::<u64>(),
    ) {
        let outcome = within_deadline("a batting episode", move || -> Result<(Vec<[f64; 4]>, f64), String> {
            let mut config = SceneConfig::default();
            for (key, value) in &values {
                config.set(key, &format!("{value:?}")).map_err(|e| e.to_string())?;
            }
            config.validate().map_err(|e| e.to_string())?;
            let mut env = Batting::new(config).map_err(|e| e.to_string())?;
            let mut states = vec![env.reset(seed, true).0];
            let mut rewards = vec![0.0; actions.len()];
            for &a in &actions {
                states.push(env.step(a).state.0);
            }
            env.settle_rewards(&mut rewards);
            Ok((states, rewards.iter().sum()))
        });
        if let Ok((states, carry)) = outcome {
            let diverged = states.iter().flatten().any(|x| x.is_nan());
            prop_assert!(diverged || states.iter().flatten().all(|x| x.is_finite()));
            prop_assert!(diverged || carry.is_finite());
        }
    }
}
