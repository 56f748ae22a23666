//! Figure 6: active policy iteration on the ball-batting robot (docs/batting-scene.md §3). Strategies fixed
//! k = 1, 2, 3 and AL, 100 trials of L = 4 iterations, each iteration M = 20 episodes of N = 12
//! steps, J over 5 reward-free draws, ε = 2^−(1+l); performance is the total reward of 20 test
//! episodes of 12 steps (undiscounted, with the discounted total beside it). Every row also
//! records the greedy policy's zero-noise rollout, and the figure carries the scene's reference
//! levels: the ceiling and a uniformly random policy (docs/batting-scene.md §3.2).

use std::sync::Arc;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::environments::batting::{
    ceiling, zero_noise_rollout, Batting, BattingState, Rollout, EPISODE_STEPS, NUM_ACTIONS,
};
use crate::experiments::batting::basis::BasisConfig;
use crate::experiments::config::checked::{self, Check, Checked, ConfigError};
use crate::experiments::config::file::Layered;
use crate::experiments::config::learning::{IterationConfig, LearningConfig};
use crate::experiments::error::ExperimentError;
use crate::experiments::results::file::ResultFile;
use crate::experiments::results::rows::TrialRow;
use crate::experiments::results::summary::{rollout_summary, single_point_output, FigureSpec};
use crate::experiments::results::trial_files::PolicyRow;
use crate::experiments::runs::job::Shard;
use crate::experiments::runs::protocol::{Plan, Protocol};
use crate::experiments::runs::runner::{run_jobs, Measurement, Point};
use crate::experiments::runs::store::JobStore;
use crate::experiments::Experiment;
use crate::experiments::RunOutput;
use crate::learning::basis::Basis;
use crate::learning::iteration::{ApiParams, Improvement, JMode, Learner, Strategy};
use crate::learning::performance::measure;
use crate::learning::policy::{CandidateSpec, LinearQ, Policy, Ties};
use crate::learning::rng::{Purpose, TrialSeed};
use crate::physics::scene_config::SceneConfig;
use crate::report::progress::Progress;

/// The policy the test episodes follow.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TestPolicy {
    /// The learned ε-greedy policy itself (the paper's measure).
    Evaluation,
    /// Its greedy version (ε = 0).
    Greedy,
}

impl std::str::FromStr for TestPolicy {
    type Err = checked::InvalidParameter;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        crate::learning::params::parse_variant("test_policy", s)
    }
}

/// Every learning parameter of the Figure 6 experiment (the scene is a separate
/// [`SceneConfig`]); defaults are docs/batting-scene.md §3, the literal paper.
///
/// ```
/// use activepi::experiments::runs::job::Shard;
/// use activepi::experiments::runs::store::NoStore;
/// use activepi::experiments::batting::fig6::{run_rows, Fig6Config};
/// use activepi::experiments::config::file::Layered;
/// use activepi::experiments::config::checked::Checked;
/// use activepi::report::progress::Progress;
///
/// // A file's keys over the paper's defaults, then a change in code, then the checks.
/// let mut cfg = Fig6Config::from_toml("trials = 2\niterations = 1\ntest_episodes = 2\n").unwrap();
/// cfg.strategies = vec!["k=2".parse().unwrap()];
/// cfg.learning.criterion_repeats = 1;
/// assert_eq!(cfg.learning.ridge, 0.0); // the paper's unregularised estimator
/// let cfg = Checked::new(cfg).unwrap();
/// let rows = run_rows(&cfg, Shard::ALL, &NoStore, &Progress::hidden()).unwrap();
/// assert_eq!(rows.len(), 2 * 2); // 2 trials × iterations 0 and 1
/// // A value out of range never reaches a run.
/// let mut bad = Fig6Config::default();
/// bad.scene.ball.distance = f64::NAN;
/// assert!(Checked::new(bad).is_err());
/// ```
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fig6Config {
    /// Seed, trials, M, N (decision steps per episode), γ, λ, R_J, ν and the estimator.
    #[serde(flatten)]
    pub learning: LearningConfig,
    /// L and the J-mode.
    #[serde(flatten)]
    pub iteration: IterationConfig,
    /// ε of the initial policy π₁ (built on the constant-Q greedy action a1).
    pub initial_epsilon: f64,
    /// Policy improvement: ε-greedy with `ε_l = 2^−(l + offset)` (the paper's schedule) or softmax
    /// with temperature τ (docs/method.md §1.1), e.g. `improvement = { kind = "softmax", tau = 0.5 }`.
    pub improvement: Improvement,
    /// Candidates (ε, α, μ); α is an action index (0 = a1, 1 = a2), omitted when μ = 0.
    pub candidates: Vec<CandidateSpec>,
    /// Test episodes per performance measurement.
    pub test_episodes: usize,
    /// The policy the test episodes follow: `evaluation` (the paper's) or `greedy`.
    pub test_policy: TestPolicy,
    /// The strategies each trial runs, e.g. `["k=1", "k=2", "k=3", "AL", "on-policy", "random"]`.
    pub strategies: Vec<Strategy>,
    /// The basis (docs/batting-scene.md §3 by default).
    pub basis: BasisConfig,
    /// The scene (docs/batting-scene.md §3.1); `--set KEY=VALUE` edits it.
    pub scene: SceneConfig,
}

impl Default for Fig6Config {
    fn default() -> Self {
        Self {
            learning: LearningConfig {
                trials: 100,
                episodes: 20,
                steps: EPISODE_STEPS,
                gamma: 0.95,
                ..LearningConfig::paper()
            },
            iteration: IterationConfig { iterations: 4, j_mode: JMode::Candidate },
            improvement: Improvement::EpsilonGreedy { offset: 1, ties: Ties::Lowest },
            initial_epsilon: 0.5,
            candidates: vec![
                CandidateSpec { epsilon: 0.1, alpha: Some(0), mu: 0.7 },
                CandidateSpec { epsilon: 0.4, alpha: None, mu: 0.0 },
                CandidateSpec { epsilon: 0.1, alpha: Some(1), mu: 0.25 },
            ],
            test_episodes: 20,
            test_policy: TestPolicy::Evaluation,
            strategies: Strategy::paper(3),
            basis: BasisConfig::default(),
            scene: SceneConfig::default(),
        }
    }
}

/// The range of the paper's Figure 6 curves (total carry of 20 test episodes), which its claims
/// test the final levels against (docs/batting-study.md §5).
pub const PAPER_RANGE: (f64, f64) = (30.0, 90.0);

/// The metrics of `trials.csv`: the paper's undiscounted total and the discounted total.
pub const METRICS: [&str; 2] = ["performance", "discounted_performance"];

impl Layered for Fig6Config {}

impl Fig6Config {
    /// Checks every parameter, the scene included, against its allowed range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.learning.validate()?;
        self.api_params().check(NUM_ACTIONS)?;
        checked::count("test_episodes", self.test_episodes)?;
        checked::in_range("initial_epsilon", self.initial_epsilon, 0.0, 1.0)?;
        crate::learning::iteration::check_strategies("strategies", &self.strategies, self.candidates.len())?;
        self.basis.validate()?;
        Ok(self.scene.validate()?)
    }

    /// The loop's parameters (docs/batting-scene.md §3).
    pub fn api_params(&self) -> ApiParams {
        self.learning.api_params(&self.iteration, &self.candidates, self.improvement)
    }
}

impl Check for Fig6Config {
    type Derived = ();
    fn check(&self) -> Result<(), ConfigError> {
        self.validate()
    }
}

/// Figure 6 (docs/batting-scene.md §3).
pub struct Fig6;

impl Protocol for Fig6 {
    type Config = Fig6Config;
    const EXPERIMENT: Experiment = Experiment::named("batting-fig6");
    const ABOUT: &'static str = "Figure 6: the ball-batting robot (docs/batting-scene.md §3)";
    fn ci_config() -> Fig6Config {
        let mut cfg = Fig6Config::default();
        (cfg.learning.seed, cfg.learning.trials, cfg.iteration.iterations) = (13, 8, 2);
        cfg
    }
    fn plan(cfg: &Checked<Fig6Config>) -> Result<Plan, ExperimentError> {
        Ok(Plan {
            seed: cfg.learning.seed,
            strategies: vec![cfg.strategies.clone()],
            trials: cfg.learning.trials,
            iterations: vec![cfg.iteration.iterations],
            metrics: METRICS.to_vec(),
            candidates: cfg.candidates.len(),
        })
    }
    fn rows(
        cfg: &Checked<Fig6Config>,
        shard: Shard,
        store: &dyn JobStore,
        progress: &Progress,
    ) -> Result<Vec<TrialRow>, ExperimentError> {
        run_rows(cfg, shard, store, progress)
    }
    fn output(cfg: &Checked<Fig6Config>, rows: &[TrialRow]) -> Result<RunOutput, ExperimentError> {
        output(cfg, rows)
    }
}

impl Checked<Fig6Config> {
    /// This configuration's grid point: its scene, basis, strategies and measurement.
    pub fn point(&self) -> Result<Point<Batting>, ExperimentError> {
        let basis: Arc<dyn Basis<BattingState>> = Arc::new(self.basis.basis()?);
        let (scene, rollout_scene) = (self.scene.clone(), self.scene.clone());
        let steps = self.learning.steps;
        // A checked scene builds: `Batting::new` refuses only what `SceneConfig::validate` refuses.
        Batting::new(self.scene.clone()).map_err(ConfigError::from)?;
        Ok(Point {
            make_env: Arc::new(move || Batting::new(scene.clone()).expect("a checked scene builds")),
            learner: Learner::new(
                Arc::clone(&basis),
                initial_policy(&basis, self.initial_epsilon, self.improvement.ties()),
                self.api_params(),
            )?,
            strategies: self.strategies.clone(),
            measurement: Measurement {
                episodes: self.test_episodes,
                steps: self.learning.steps,
                gamma: None,
                names: METRICS.to_vec(),
                metrics: Arc::new(|perf, _| vec![perf.total, perf.total_discounted]),
                test_policy: match self.test_policy {
                    TestPolicy::Evaluation => None,
                    TestPolicy::Greedy => Some(Arc::new(|pi: &Policy<BattingState>| pi.epsilon_greedy_version(0.0))),
                },
                rollout: Some(Arc::new(move |pi: &Policy<BattingState>| {
                    let mut env = Batting::new(rollout_scene.clone()).expect("a checked scene builds");
                    let greedy = pi.greedy();
                    zero_noise_rollout(&mut env, steps, |s| greedy.as_ref().map_or(0, |g| g.action(s, NUM_ACTIONS)))
                })),
            },
        })
    }
}

/// Test episodes of a uniformly random policy behind [`References::random_policy`].
pub const REFERENCE_EPISODES: usize = 1000;

/// Runs with at most this many steps per episode search their ceiling (2^14 zero-noise episodes,
/// a few seconds); longer ones report none (`activepi batting ceiling` searches up to
/// [`MAX_CEILING_STEPS`](crate::environments::batting::MAX_CEILING_STEPS)).
pub const REFERENCE_CEILING_STEPS: usize = 14;

/// A scene's reference levels for its performance measure (docs/batting-scene.md §3.2).
#[derive(Clone, Debug, PartialEq)]
pub struct References {
    /// The best zero-noise open-loop sequence of N actions (`None` when N exceeds
    /// [`REFERENCE_CEILING_STEPS`]).
    pub ceiling: Option<Rollout>,
    /// The ceiling's carry × test episodes: the highest total the measure reaches without noise.
    pub ceiling_performance: Option<f64>,
    /// A uniformly random policy's mean total over `test_episodes` episodes (measured on
    /// [`REFERENCE_EPISODES`] episodes).
    pub random_policy: f64,
}

impl References {
    /// The reference levels of `cfg`'s scene, on the current rayon pool.
    pub fn of(cfg: &Checked<Fig6Config>) -> Result<References, ExperimentError> {
        let ceiling = match cfg.learning.steps <= REFERENCE_CEILING_STEPS {
            true => Some(ceiling(&cfg.scene, cfg.learning.steps).map_err(ConfigError::from)?.swap_remove(0)),
            false => None,
        };
        const CHUNKS: usize = 10;
        let totals: Vec<f64> = (0..CHUNKS)
            .into_par_iter()
            .map(|c| {
                let mut env = Batting::new(cfg.scene.clone()).expect("a checked scene builds");
                let mut rng = TrialSeed { master: cfg.learning.seed, trial: 0 }.stream(Purpose::Reference, c as u64);
                let uniform = Policy::Uniform { num_actions: NUM_ACTIONS };
                let perf = measure(
                    &mut env,
                    &uniform,
                    REFERENCE_EPISODES / CHUNKS,
                    cfg.learning.steps,
                    cfg.learning.gamma,
                    &mut rng,
                );
                // The batting scene's carry is always finite: a fault here is a bug of the scene.
                perf.map(|p| p.total).unwrap_or(f64::NAN)
            })
            .collect();
        Ok(References {
            ceiling_performance: ceiling.as_ref().map(|c| c.carry * cfg.test_episodes as f64),
            ceiling,
            random_policy: totals.iter().sum::<f64>() / REFERENCE_EPISODES as f64 * cfg.test_episodes as f64,
        })
    }

    /// The levels as (label, value) lines for a figure.
    pub fn lines(&self) -> Vec<(String, f64)> {
        let mut lines: Vec<(String, f64)> =
            self.ceiling_performance.map(|c| ("ceiling".to_string(), c)).into_iter().collect();
        lines.push(("uniform random".to_string(), self.random_policy));
        lines
    }

    /// The levels for `summary.json`.
    pub fn json(&self) -> serde_json::Value {
        serde_json::json!({
            "ceiling": self.ceiling.as_ref().map(|c| serde_json::json!({
                "actions": c.action_string(),
                "hit_step": c.hit_step,
                "carry": c.carry,
                "performance": self.ceiling_performance,
            })),
            "random_policy_performance": self.random_policy,
            "random_policy_episodes": REFERENCE_EPISODES,
        })
    }
}

/// π₁ (docs/batting-scene.md §3): the ε-greedy version of the greedy policy for a constant Q (θᵢ = 0.5); both
/// actions tie, so by the default tie rule its greedy action is a1 (with `ties = "split"`, π₁ is
/// uniform).
pub fn initial_policy(basis: &Arc<dyn Basis<BattingState>>, epsilon: f64, ties: Ties) -> Policy<BattingState> {
    let q = LinearQ { theta: vec![0.5; basis.len()], basis: Arc::clone(basis) };
    Policy::EpsilonGreedy { greedy: ties.greedy(q), epsilon, num_actions: NUM_ACTIONS }
}

/// The figure: total reward against iteration, one line per strategy, standard-error bars, and
/// the reference levels.
pub fn figure(references: &References, test_episodes: usize) -> FigureSpec {
    FigureSpec {
        file: "figure6",
        title: "Ball batting: active policy iteration (Figure 6)",
        panels: vec![
            ("performance", format!("Total carry of {test_episodes} test episodes"), "performance"),
            ("discounted_performance", "Discounted total".to_string(), "discounted performance"),
        ],
        references: references.lines(),
    }
}

/// Runs the jobs of `shard` that `store` has not finished on the current rayon pool and returns
/// the shard's per-trial rows.
pub fn run_rows(
    cfg: &Checked<Fig6Config>,
    shard: Shard,
    store: &dyn JobStore,
    progress: &Progress,
) -> Result<Vec<TrialRow>, ExperimentError> {
    run_jobs(&[cfg.point()?], cfg.learning.seed, cfg.learning.trials, shard, store, progress)
}

/// The files of a whole run from its rows (also used to merge shards): those of every
/// single-point experiment plus `policies.csv`, with the rollouts and reference levels in the
/// summary. Computes the reference levels on the current rayon pool.
pub fn output(cfg: &Checked<Fig6Config>, rows: &[TrialRow]) -> Result<RunOutput, ExperimentError> {
    let references = References::of(cfg)?;
    let mut out = single_point_output(
        rows,
        &METRICS,
        cfg.candidates.len(),
        &cfg.strategies,
        &figure(&references, cfg.test_episodes),
    );
    out.files.push((
        ResultFile::Policies.name().to_string(),
        PolicyRow::write(&PolicyRow::of(rows, |_| cfg.test_episodes)).into_bytes(),
    ));
    let claims = crate::experiments::results::claims::figure6(rows, 0, &cfg.strategies, PAPER_RANGE);
    out.files.push((ResultFile::Claims.name().to_string(), crate::experiments::results::claims::table(&claims)));
    out.summary["claims"] = crate::experiments::results::claims::json(&claims);
    out.summary["greedy_rollouts_final"] = rollout_summary(rows, 0);
    out.summary["reference"] = references.json();
    Ok(out)
}
