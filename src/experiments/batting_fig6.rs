//! Figure 6: active policy iteration on the ball-batting robot (SPEC §3). Strategies fixed
//! k = 1, 2, 3 and AL, 100 trials of L = 4 iterations, each iteration M = 20 episodes of N = 12
//! steps, J over 5 reward-free draws, ε = 2^−(1+l); performance is the total reward of 20 test
//! episodes of 12 steps (undiscounted, with the discounted total beside it).

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::api_runner::{run_jobs, single_point_output, FigureSpec, Measurement, Point, Shard, TrialRow};
use super::validate::{self, ConfigError};
use super::RunOutput;
use crate::environments::batting::{batting_basis, Batting, BattingState, NUM_ACTIONS};
use crate::learning::basis::Basis;
use crate::learning::evaluation::{Estimator, FitParams, Nu};
use crate::learning::iteration::{ApiParams, Improvement, JMode};
use crate::learning::policy::{CandidateSpec, Greedy, LinearQ, Policy};
use crate::physics::scene_config::SceneConfig;
use crate::report::progress::Progress;

/// Every learning parameter of the Figure 6 experiment (the scene is a separate
/// [`SceneConfig`]); defaults are SPEC §3.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Fig6Config {
    /// Master seed.
    pub seed: u64,
    /// Trials.
    pub trials: usize,
    /// L, policy-iteration steps.
    pub iterations: usize,
    /// M, episodes per data set.
    pub episodes: usize,
    /// N, decision steps per episode.
    pub steps: usize,
    /// γ.
    pub gamma: f64,
    /// Ridge λ.
    pub ridge: f64,
    /// R_J, reward-free draws per J̄.
    pub criterion_repeats: usize,
    /// J-mode.
    pub j_mode: JMode,
    /// Flattening ν (a number in [0, 1] or "iwcv").
    pub nu: Nu,
    /// Estimator.
    pub estimator: Estimator,
    /// ε of the initial policy π₁ (built on the constant-Q greedy action a1).
    pub initial_epsilon: f64,
    /// Policy improvement: ε-greedy with `ε_l = 2^−(l + offset)` (SPEC's schedule) or softmax
    /// with temperature τ (SPEC §1.1), e.g. `improvement = { kind = "softmax", tau = 0.5 }`.
    pub improvement: Improvement,
    /// Candidates (ε, α, μ); α is an action index (0 = a1, 1 = a2), omitted when μ = 0.
    pub candidates: Vec<CandidateSpec>,
    /// Test episodes per performance measurement.
    pub test_episodes: usize,
    /// The scene (SPEC §3.1); `--set KEY=VALUE` edits it.
    pub scene: SceneConfig,
}

impl Default for Fig6Config {
    fn default() -> Self {
        Self {
            seed: 1,
            trials: 100,
            iterations: 4,
            episodes: 20,
            steps: 12,
            gamma: 0.95,
            ridge: 1e-3,
            criterion_repeats: 5,
            j_mode: JMode::Cumulative,
            nu: Nu::Fixed(1.0),
            estimator: Estimator::Bellman,
            improvement: Improvement::EpsilonGreedy { offset: 1 },
            initial_epsilon: 0.5,
            candidates: vec![
                CandidateSpec { epsilon: 0.1, alpha: Some(0), mu: 0.7 },
                CandidateSpec { epsilon: 0.4, alpha: None, mu: 0.0 },
                CandidateSpec { epsilon: 0.1, alpha: Some(1), mu: 0.25 },
            ],
            test_episodes: 20,
            scene: SceneConfig::default(),
        }
    }
}

/// The metrics of `trials.csv`: the paper's undiscounted total and the discounted total.
pub const METRICS: [&str; 2] = ["performance", "discounted_performance"];

impl Fig6Config {
    /// Checks every parameter, the scene included, against its allowed range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        validate::api_params(&self.api_params(), self.trials, NUM_ACTIONS)?;
        validate::improvement(self.improvement)?;
        validate::count("test-episodes", self.test_episodes)?;
        validate::in_range("initial-epsilon", self.initial_epsilon, 0.0, 1.0)?;
        Ok(self.scene.validate()?)
    }

    /// The loop's parameters (SPEC §3).
    pub fn api_params(&self) -> ApiParams {
        ApiParams {
            iterations: self.iterations,
            episodes: self.episodes,
            steps: self.steps,
            criterion_repeats: self.criterion_repeats,
            j_mode: self.j_mode,
            fit: FitParams { gamma: self.gamma, ridge: self.ridge, nu: self.nu, estimator: self.estimator },
            candidates: self.candidates.clone(),
            improvement: self.improvement,
        }
    }

    /// One grid point on `scene` with these learning parameters.
    pub fn point(&self, scene: &SceneConfig) -> Point<Batting> {
        let basis: Arc<dyn Basis<BattingState>> = Arc::new(batting_basis());
        let scene = scene.clone();
        Point {
            make_env: Arc::new(move || Batting::new(scene.clone()).expect("the scene was validated")),
            initial: initial_policy(&basis, self.initial_epsilon),
            basis,
            params: self.api_params(),
        }
    }

    /// What the test episodes measure.
    pub fn measurement(&self) -> Measurement<BattingState> {
        Measurement {
            episodes: self.test_episodes,
            steps: self.steps,
            names: METRICS.to_vec(),
            metrics: Arc::new(|perf, _| vec![perf.total, perf.total_discounted]),
            equivalent: None,
        }
    }
}

/// π₁ (SPEC §3): the ε-greedy version of the greedy policy for a constant Q (θᵢ = 0.5); both
/// actions tie, so by the tie rule its greedy action is a1.
pub fn initial_policy(basis: &Arc<dyn Basis<BattingState>>, epsilon: f64) -> Policy<BattingState> {
    let q = LinearQ { theta: vec![0.5; basis.len()], basis: Arc::clone(basis) };
    Policy::EpsilonGreedy { greedy: Greedy::Linear(q), epsilon, num_actions: NUM_ACTIONS }
}

/// The figure: total reward against iteration, one line per strategy, standard-error bars.
pub fn figure() -> FigureSpec {
    FigureSpec {
        file: "figure6",
        title: "Ball batting: active policy iteration (Figure 6)",
        panels: vec![
            ("performance", "Total carry of 20 test episodes", "performance"),
            ("discounted_performance", "Discounted total", "discounted performance"),
        ],
    }
}

/// Runs `shard` of the experiment on the current rayon pool and returns its per-trial rows.
pub fn run_rows(cfg: &Fig6Config, shard: Shard, progress: &Progress) -> Vec<TrialRow> {
    run_jobs(&[cfg.point(&cfg.scene)], &cfg.measurement(), cfg.seed, cfg.trials, shard, progress)
}

/// The files of a whole run from its rows (also used to merge shards).
pub fn output(cfg: &Fig6Config, rows: &[TrialRow]) -> RunOutput {
    single_point_output(rows, &METRICS, cfg.candidates.len(), &figure())
}
