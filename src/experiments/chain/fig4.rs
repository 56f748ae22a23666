//! Figure 4: active policy iteration on the chain walk (docs/chain-walk.md §2.2). Strategies fixed k = 1,
//! fixed k = 2 and AL, 150 trials of L = 5 iterations from the uniform policy, each iteration
//! M = N = 5 rewarded samples, ε-greedy improvement with ε = 2^−l; performance is the mean
//! discounted return of 50 test episodes of 50 steps, with the exact expected value beside it.

use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::environments::chain_walk::{ChainBasis, ChainModel, ChainWalk, FailedMove, LEFT, NUM_ACTIONS, RIGHT};
use crate::experiments::config::checked::{self, Check, Checked, ConfigError};
use crate::experiments::config::file::Layered;
use crate::experiments::config::learning::{IterationConfig, LearningConfig};
use crate::experiments::error::ExperimentError;
use crate::experiments::results::file::ResultFile;
use crate::experiments::results::metric::{Metric, Metrics};
use crate::experiments::results::rows::TrialRow;
use crate::experiments::results::summary::{single_point_output, Claims, FigureSpec};
use crate::experiments::runs::job::Shard;
use crate::experiments::runs::protocol::{Plan, Protocol};
use crate::experiments::runs::runner::{run_jobs, Measurement, Point};
use crate::experiments::runs::store::JobStore;
use crate::experiments::Experiment;
use crate::experiments::RunOutput;
use crate::learning::criterion::JMode;
use crate::learning::iteration::{check_strategies, ApiParams, Improvement, Learner, Strategy};
use crate::learning::policy::{CandidateSpec, Policy, Ties};
use crate::report::progress::Progress;

/// Every parameter of the Figure 4 experiment; defaults are docs/chain-walk.md §2.2.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fig4Config {
    /// Seed, trials, M, N, γ, λ, R_J, ν and the estimator.
    #[serde(flatten)]
    pub learning: LearningConfig,
    /// L and the J-mode.
    #[serde(flatten)]
    pub iteration: IterationConfig,
    /// Policy improvement: ε-greedy with `ε_l = 2^−(l + offset)` (the paper's schedule) or softmax
    /// with temperature τ (docs/method.md §1.1), e.g. `improvement = { kind = "softmax", tau = 0.5 }`.
    pub improvement: Improvement,
    /// Candidates (ε, α, μ); α is an action index (0 = L, 1 = R).
    pub candidates: Vec<CandidateSpec>,
    /// Test episodes per performance measurement.
    pub test_episodes: usize,
    /// Steps per test episode.
    pub test_steps: usize,
    /// Probability that the intended move succeeds.
    pub success: f64,
    /// Where a failed move goes.
    pub failed_move: FailedMove,
    /// The strategies of every trial (default: each fixed candidate, then AL, the paper's).
    pub strategies: Vec<Strategy>,
}

impl Default for Fig4Config {
    fn default() -> Self {
        Self {
            learning: LearningConfig::paper(),
            iteration: IterationConfig { iterations: 5, j_mode: JMode::Candidate },
            improvement: Improvement::EpsilonGreedy { offset: 0, ties: Ties::Lowest },
            candidates: vec![
                CandidateSpec { epsilon: 0.4, alpha: Some(RIGHT), mu: 0.8 },
                CandidateSpec { epsilon: 0.4, alpha: Some(LEFT), mu: 0.8 },
            ],
            test_episodes: 50,
            test_steps: 50,
            success: 0.9,
            failed_move: FailedMove::Opposite,
            strategies: Strategy::paper(2),
        }
    }
}

impl Layered for Fig4Config {}

impl Check for Fig4Config {
    type Derived = ();
    /// Every parameter against its allowed range.
    fn check(&self) -> Result<(), ConfigError> {
        self.learning.validate()?;
        self.api_params().check(NUM_ACTIONS)?;
        checked::count("test_episodes", self.test_episodes)?;
        checked::count("test_steps", self.test_steps)?;
        check_strategies("strategies", &self.strategies, self.candidates.len())?;
        Ok(checked::in_range("success", self.success, 0.0, 1.0)?)
    }
}

impl Fig4Config {
    fn api_params(&self) -> ApiParams {
        self.learning.api_params(&self.iteration, &self.candidates, self.improvement)
    }
}

/// The Monte-Carlo performance: the mean discounted return of the test episodes.
pub const PERFORMANCE: Metric = Metric::named("performance");
/// Its exact expectation under the chain's model.
pub const EXACT_PERFORMANCE: Metric = Metric::named("exact_performance");

/// The metrics of `trials.csv`.
pub const METRICS: [Metric; 2] = [PERFORMANCE, EXACT_PERFORMANCE];

/// The figure: Monte-Carlo and exact performance against iteration, `test_episodes` per point.
pub fn figure(test_episodes: usize) -> FigureSpec {
    FigureSpec {
        file: "figure4",
        title: "Chain walk: active policy iteration (Figure 4)",
        panels: vec![
            (PERFORMANCE, format!("Performance ({test_episodes} test episodes)"), "performance"),
            (EXACT_PERFORMANCE, "Exact expected performance".to_string(), "performance"),
        ],
        references: Vec::new(),
    }
}

/// The strategies of every trial.
pub fn strategies(cfg: &Fig4Config) -> Vec<Strategy> {
    cfg.strategies.clone()
}

/// Figure 4 (docs/chain-walk.md §2.2).
pub struct Fig4;

impl Protocol for Fig4 {
    type Config = Fig4Config;
    const EXPERIMENT: Experiment = Experiment::named("chain-fig4");
    const ABOUT: &'static str = "Figure 4: active policy iteration on the chain walk (docs/chain-walk.md §2.2)";
    const COMMAND: &'static str = "chain fig4";
    fn ci_config() -> Fig4Config {
        let mut cfg = Fig4Config::default();
        (cfg.learning.seed, cfg.learning.trials) = (12, 12);
        cfg
    }
    fn plan(cfg: &Checked<Fig4Config>) -> Result<Plan, ExperimentError> {
        Ok(Plan {
            seed: cfg.learning.seed,
            strategies: vec![strategies(cfg)],
            trials: cfg.learning.trials,
            iterations: vec![cfg.iteration.iterations],
            metrics: METRICS.to_vec(),
            candidates: cfg.candidates.len(),
        })
    }
    fn rows(
        cfg: &Checked<Fig4Config>,
        shard: Shard,
        store: &dyn JobStore,
        progress: &Progress,
    ) -> Result<Vec<TrialRow>, ExperimentError> {
        let model = Arc::new(ChainModel::new(cfg.success, cfg.failed_move));
        let env_model = Arc::clone(&model);
        let (steps, gamma) = (cfg.test_steps, cfg.learning.gamma);
        let point = Point {
            make_env: Arc::new(move || ChainWalk::new(Arc::clone(&env_model))),
            learner: Learner::new(
                Arc::new(ChainBasis::paper()),
                Policy::Uniform { num_actions: NUM_ACTIONS },
                cfg.api_params(),
            )?,
            strategies: strategies(cfg),
            measurement: Measurement {
                episodes: cfg.test_episodes,
                steps: cfg.test_steps,
                gamma: None,
                metrics: Arc::new(move |perf, pi| {
                    Metrics::of([
                        (PERFORMANCE, perf.mean_discounted),
                        (EXACT_PERFORMANCE, model.expected_performance(pi, steps, gamma)),
                    ])
                }),
                test_policy: Some(Arc::new(ChainModel::tabulated)),
                rollout: None,
                held_out: 0,
                keep_theta: false,
            },
        };
        run_jobs(&[point], cfg.learning.seed, cfg.learning.trials, shard, store, progress)
    }
    /// The files of a whole run from its rows: curves, trials, the figure, the claims (tested on
    /// the exact expected performance, free of test-episode noise) and the summary.
    fn output(cfg: &Checked<Fig4Config>, rows: &[TrialRow]) -> Result<RunOutput, ExperimentError> {
        let strategies = strategies(cfg);
        let mut out =
            single_point_output(rows, &METRICS, cfg.candidates.len(), &strategies, &figure(cfg.test_episodes));
        let claims = crate::experiments::results::claims::figure4(rows, EXACT_PERFORMANCE, &strategies);
        out.push_table(ResultFile::Claims, crate::experiments::results::claims::table(&claims));
        out.summary.claims = Some(Claims::Paired(claims));
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiments::runs::store::NoStore;

    #[test]
    fn the_progress_total_counts_every_job_the_run_ticks() {
        // A total of trials alone showed `30/10 (300%)` for three strategies.
        let mut cfg = Fig4Config::default();
        (cfg.learning.trials, cfg.iteration.iterations) = (4, 1);
        let cfg = Checked::new(cfg).unwrap();
        let progress = Progress::hidden();
        Fig4::rows(&cfg, Shard::ALL, &NoStore, &progress).unwrap();
        // The total the command line's progress is made for: the protocol's jobs of the run.
        let jobs = Fig4::plan(&cfg).unwrap().jobs(Shard::ALL);
        assert_eq!(progress.done(), jobs.len() as u64);
        assert_eq!(jobs.len(), 4 * 3);
    }
}
