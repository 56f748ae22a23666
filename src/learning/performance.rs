//! The performance of a policy measured on test episodes that follow it (docs/chain-walk.md §2.2, docs/batting-scene.md §3).

use rand::Rng;
use thiserror::Error;

use super::dataset::run_episode;
use super::environment::Environment;
use super::error::{check_result, DataFault, LearningError, NumericalFault, Part, Quantity, Stage};
use super::params::{self, InvalidParameter};
use super::policy::Policy;
use super::rng::{Purpose, TrialSeed};

/// Why a measurement ([`measure`]) refused or failed.
#[derive(Clone, Debug, Error, PartialEq)]
pub enum MeasureError {
    /// A count or γ out of range, or a policy whose own values are ([`Policy::check`]).
    #[error(transparent)]
    Invalid(#[from] InvalidParameter),
    /// A policy over another number of actions than the environment's.
    #[error("the measured policy has {policy} actions, but the environment has {environment}")]
    ActionCount {
        /// The policy's.
        policy: usize,
        /// The environment's.
        environment: usize,
    },
    /// A non-finite reward or a state the policy's basis refuses, with its episode and step.
    #[error(transparent)]
    Environment(#[from] DataFault),
    /// Finite rewards whose total overflows.
    #[error(transparent)]
    Numerical(NumericalFault),
}

impl MeasureError {
    /// The learning core's error for this failure at iteration `iteration`'s test.
    pub fn at(self, iteration: usize) -> LearningError {
        match self {
            MeasureError::Invalid(e) => e.into(),
            MeasureError::ActionCount { policy, environment } => LearningError::ActionCount {
                part: Part::Policy,
                found: policy,
                against: Part::Environment,
                expected: environment,
            },
            MeasureError::Environment(f) => f.at(Stage::Test, iteration),
            MeasureError::Numerical(fault) => LearningError::Numerical { stage: Stage::Test, iteration, fault },
        }
    }
}

/// Returns of `episodes` test episodes of `steps` steps following a policy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Performance {
    /// `(1/M) Σ_m Σ_n γ^{n−1} r`: the mean discounted return (the chain walk's measure).
    pub mean_discounted: f64,
    /// `Σ_m Σ_n r`: the total undiscounted reward (the batting measure).
    pub total: f64,
    /// `Σ_m Σ_n γ^{n−1} r`: the total discounted reward.
    pub total_discounted: f64,
    /// Episodes with at least one non-zero reward (batting: episodes that hit the ball).
    pub scoring_episodes: usize,
}

/// Runs `episodes` × `steps` rewarded test episodes with `pi` and measures them, after the checks
/// of [`TestEpisodes::measure`]: counts in 1..=[`params::MAX_COUNT`], γ ∈ (0, 1), a policy in range
/// ([`Policy::check`]) over the environment's actions. The first non-finite reward, state the
/// policy's basis refuses or policy that is not a distribution comes back instead, and so do
/// totals that overflow.
pub fn measure<E: Environment>(
    env: &mut E,
    pi: &Policy<E::State>,
    episodes: usize,
    steps: usize,
    gamma: f64,
    rng: &mut impl Rng,
) -> Result<Performance, MeasureError> {
    TestEpisodes { episodes, steps, gamma }.check()?;
    pi.check("policy")?;
    if pi.num_actions() != env.num_actions() {
        return Err(MeasureError::ActionCount { policy: pi.num_actions(), environment: env.num_actions() });
    }
    let mut total = 0.0;
    let mut total_discounted = 0.0;
    let mut scoring_episodes = 0;
    for e in 0..episodes {
        let episode = run_episode(env, pi, steps, true, rng).map_err(|f| DataFault { episode: e + 1, ..f })?;
        let rewards = episode.rewards.unwrap_or_default();
        scoring_episodes += usize::from(rewards.iter().any(|&r| r != 0.0));
        let mut discount = 1.0;
        for r in rewards {
            total += r;
            total_discounted += discount * r;
            discount *= gamma;
        }
    }
    check_result(&[total, total_discounted], Quantity::TestTotal).map_err(MeasureError::Numerical)?;
    Ok(Performance { mean_discounted: total_discounted / episodes as f64, total, total_discounted, scoring_episodes })
}

/// The test measurement of one iteration: `episodes` × `steps` rewarded episodes, discounted by
/// `gamma`, drawn from the iteration's test stream (master, trial, [`Purpose::Test`], l), so
/// every strategy of a trial is tested on the same numbers (docs/choices.md §4, "Determinism").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TestEpisodes {
    /// Test episodes per measurement.
    pub episodes: usize,
    /// Steps per test episode.
    pub steps: usize,
    /// γ of the discounted totals.
    pub gamma: f64,
}

impl TestEpisodes {
    /// Checks the measurement: at least one episode of at least one step, γ ∈ (0, 1).
    pub fn check(&self) -> Result<(), InvalidParameter> {
        params::count("test_episodes", self.episodes)?;
        params::count("test_steps", self.steps)?;
        params::discount("gamma", self.gamma)?;
        Ok(())
    }

    /// Measures `pi` on `env` for iteration `iteration` of the trial `seed` with the checks of
    /// [`measure`]; a fault of the environment is named with its place.
    pub fn measure<E: Environment>(
        &self,
        env: &mut E,
        pi: &Policy<E::State>,
        seed: TrialSeed,
        iteration: usize,
    ) -> Result<Performance, LearningError> {
        self.measure_on(env, pi, seed, iteration, Purpose::Test)
    }

    /// [`TestEpisodes::measure`] on the streams of `purpose` (held-out episodes take
    /// [`Purpose::HeldOut`]).
    pub fn measure_on<E: Environment>(
        &self,
        env: &mut E,
        pi: &Policy<E::State>,
        seed: TrialSeed,
        iteration: usize,
        purpose: Purpose,
    ) -> Result<Performance, LearningError> {
        let mut rng = seed.stream(purpose, iteration as u64);
        measure(env, pi, self.episodes, self.steps, self.gamma, &mut rng).map_err(|e| e.at(iteration))
    }
}

/// One episode from the initial state without noise: its actions, the first rewarded decision
/// step and its return (batting: a greedy or open-loop swing, its hit step and carry;
/// docs/batting-scene.md §3.2).
#[derive(Clone, Debug, PartialEq)]
pub struct Rollout {
    /// Action indices (batting: 0 = a1, 1 = a2).
    pub actions: Vec<usize>,
    /// The decision step (0-based index) of the first non-zero reward (batting: the hit), if any.
    pub hit_step: Option<usize>,
    /// The episode's return (batting: the carry, m; 0 without a hit).
    pub carry: f64,
}

impl Rollout {
    /// The actions in the paper's numbering, one digit each: `222211111111`.
    pub fn action_string(&self) -> String {
        self.actions.iter().map(|a| char::from(b'1' + *a as u8)).collect()
    }

    /// The actions of an [`Rollout::action_string`] (`None` for a character that is not 1–9).
    pub fn parse_actions(text: &str) -> Option<Vec<usize>> {
        text.chars().map(|c| c.to_digit(10).filter(|&d| d >= 1).map(|d| d as usize - 1)).collect()
    }
}
