//! Figure 6's configuration (docs/batting-scene.md §3): every learning parameter, the basis and
//! the scene, with the literal paper as the default; the presets start from it
//! ([`crate::experiments::batting::presets`]).

use serde::{Deserialize, Serialize};

use crate::environments::batting::{EPISODE_STEPS, NUM_ACTIONS};
use crate::experiments::batting::basis::BasisConfig;
use crate::experiments::config::checked::{self, Check, ConfigError};
use crate::experiments::config::file::Layered;
use crate::experiments::config::learning::{IterationConfig, LearningConfig};
use crate::learning::criterion::JMode;
use crate::learning::iteration::{ApiParams, Improvement, Strategy};
use crate::learning::policy::CandidateSpec;
use crate::physics::scene_config::SceneConfig;

pub use crate::experiments::runs::runner::TestPolicy;

/// Every learning parameter of the Figure 6 experiment (the scene is a separate
/// [`SceneConfig`]); defaults are docs/batting-scene.md §3, the literal paper.
///
/// ```
/// use activepi::experiments::runs::job::Shard;
/// use activepi::experiments::runs::store::NoStore;
/// use activepi::experiments::batting::fig6::{Fig6, Fig6Config};
/// use activepi::experiments::runs::protocol::Protocol;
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
/// let rows = Fig6::rows(&cfg, Shard::ALL, &NoStore, &Progress::hidden()).unwrap();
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
            improvement: Improvement::BATTING,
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

impl Layered for Fig6Config {}

impl Fig6Config {
    /// The loop's parameters (docs/batting-scene.md §3).
    pub fn api_params(&self) -> ApiParams {
        self.learning.api_params(&self.iteration, &self.candidates, self.improvement)
    }
}

impl Check for Fig6Config {
    type Derived = ();
    /// Every parameter, the scene included, against its allowed range.
    fn check(&self) -> Result<(), ConfigError> {
        self.learning.validate()?;
        self.api_params().check(NUM_ACTIONS)?;
        checked::count("test_episodes", self.test_episodes)?;
        checked::in_range("initial_epsilon", self.initial_epsilon, 0.0, 1.0)?;
        crate::learning::iteration::check_strategies("strategies", &self.strategies, self.candidates.len())?;
        self.basis.validate()?;
        Ok(self.scene.validate()?)
    }
}
