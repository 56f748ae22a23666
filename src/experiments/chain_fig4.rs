//! Figure 4: active policy iteration on the chain walk (SPEC §2.2). Strategies fixed k = 1,
//! fixed k = 2 and AL, 150 trials of L = 5 iterations from the uniform policy, each iteration
//! M = N = 5 rewarded samples, ε-greedy improvement with ε = 2^−l; performance is the mean
//! discounted return of 50 test episodes of 50 steps, with the exact expected value beside it.

use std::sync::Arc;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::curves::Curves;
use super::validate::{self, InvalidParameter};
use super::RunOutput;
use crate::environments::chain_walk::{ChainBasis, ChainModel, ChainWalk, FailedMove, LEFT, NUM_ACTIONS, RIGHT};
use crate::learning::evaluation::{Estimator, FitParams, Nu};
use crate::learning::least_squares::Solver;
use crate::learning::iteration::{run_trial, ApiParams, Improvement, JMode, Strategy};
use crate::learning::performance::measure;
use crate::learning::policy::{CandidateSpec, Policy};
use crate::learning::rng::{trial_stream, Purpose};
use crate::report::files::{num, Table};
use crate::report::progress::Progress;

/// Every parameter of the Figure 4 experiment; defaults are SPEC §2.2.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Fig4Config {
    /// Master seed.
    pub seed: u64,
    /// Trials.
    pub trials: usize,
    /// L, policy-iteration steps.
    pub iterations: usize,
    /// M, episodes per data set.
    pub episodes: usize,
    /// N, steps per episode.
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
}

impl Default for Fig4Config {
    fn default() -> Self {
        Self {
            seed: 1,
            trials: 150,
            iterations: 5,
            episodes: 5,
            steps: 5,
            gamma: 0.9,
            ridge: 1e-3,
            criterion_repeats: 5,
            j_mode: JMode::Cumulative,
            nu: Nu::Fixed(1.0),
            estimator: Estimator::Bellman,
            candidates: vec![
                CandidateSpec { epsilon: 0.4, alpha: Some(RIGHT), mu: 0.8 },
                CandidateSpec { epsilon: 0.4, alpha: Some(LEFT), mu: 0.8 },
            ],
            test_episodes: 50,
            test_steps: 50,
            success: 0.9,
            failed_move: FailedMove::Opposite,
        }
    }
}

impl Fig4Config {
    /// Checks every parameter against its allowed range.
    pub fn validate(&self) -> Result<(), InvalidParameter> {
        for (name, v) in [
            ("trials", self.trials),
            ("iterations", self.iterations),
            ("episodes", self.episodes),
            ("steps", self.steps),
            ("criterion-repeats", self.criterion_repeats),
            ("test-episodes", self.test_episodes),
            ("test-steps", self.test_steps),
        ] {
            validate::count(name, v)?;
        }
        validate::discount("gamma", self.gamma)?;
        validate::non_negative("ridge", self.ridge)?;
        validate::nu("nu", self.nu)?;
        validate::in_range("success", self.success, 0.0, 1.0)?;
        validate::candidates("candidates", &self.candidates, NUM_ACTIONS)
    }

    /// The strategies in output order: each fixed candidate, then AL.
    pub fn strategies(&self) -> Vec<Strategy> {
        (0..self.candidates.len()).map(Strategy::Fixed).chain([Strategy::Active]).collect()
    }

    fn api_params(&self) -> ApiParams {
        ApiParams {
            iterations: self.iterations,
            episodes: self.episodes,
            steps: self.steps,
            criterion_repeats: self.criterion_repeats,
            j_mode: self.j_mode,
            fit: FitParams { gamma: self.gamma, ridge: self.ridge, nu: self.nu, estimator: self.estimator },
            candidates: self.candidates.clone(),
            improvement: Improvement::EpsilonGreedy { offset: 0 },
        }
    }
}

/// One row of `trials.csv`.
#[derive(Clone, Debug, PartialEq)]
struct TrialRow {
    trial: usize,
    strategy: String,
    iteration: usize,
    performance: f64,
    exact: f64,
    chosen: Option<usize>,
    criterion: Vec<f64>,
    solver: Option<&'static str>,
    nu: Option<f64>,
    reward_samples: usize,
    transitions: usize,
}

fn run_one_trial(cfg: &Fig4Config, model: &Arc<ChainModel>, basis: &Arc<ChainBasis>, trial: usize) -> Vec<TrialRow> {
    let params = cfg.api_params();
    let mut rows = Vec::new();
    for strategy in cfg.strategies() {
        let mut env = ChainWalk::new(Arc::clone(model));
        let mut test_env = ChainWalk::new(Arc::clone(model));
        let initial = Policy::Uniform { num_actions: NUM_ACTIONS };
        run_trial(&mut env, basis.clone(), initial, &params, strategy, cfg.seed, trial as u64, |rec, pi| {
            let mut rng = trial_stream(cfg.seed, trial as u64, Purpose::Test, rec.iteration as u64);
            let table = ChainModel::tabulated(pi);
            let perf = measure(&mut test_env, &table, cfg.test_episodes, cfg.test_steps, cfg.gamma, &mut rng);
            rows.push(TrialRow {
                trial,
                strategy: strategy.label(),
                iteration: rec.iteration,
                performance: perf.mean_discounted,
                exact: model.expected_performance(&table, cfg.test_steps, cfg.gamma),
                chosen: rec.chosen,
                criterion: rec.criterion.clone(),
                solver: rec.solver.map(Solver::name),
                nu: rec.nu,
                reward_samples: rec.reward_samples,
                transitions: rec.transitions,
            });
        });
    }
    rows
}

/// Runs the experiment on the current rayon pool (trials in parallel; the result does not depend
/// on the thread count).
pub fn run(cfg: &Fig4Config, progress: &Progress) -> RunOutput {
    let model = Arc::new(ChainModel::new(cfg.success, cfg.failed_move));
    let basis = Arc::new(ChainBasis::paper());
    let per_trial: Vec<Vec<TrialRow>> = (0..cfg.trials)
        .into_par_iter()
        .map(|t| {
            let rows = run_one_trial(cfg, &model, &basis, t);
            progress.tick();
            rows
        })
        .collect();
    let rows: Vec<TrialRow> = per_trial.into_iter().flatten().collect();

    let k = cfg.candidates.len();
    let mut header = vec!["trial", "strategy", "iteration", "performance", "exact_performance", "chosen_k"];
    let j_cols: Vec<String> = (1..=k).map(|i| format!("J_{i}")).collect();
    header.extend(j_cols.iter().map(String::as_str));
    header.extend(["solver", "nu", "reward_samples", "transitions"]);
    let mut trials = Table::new(&header);
    let mut curves = Curves::default();
    let opt = |x: Option<String>| x.unwrap_or_default();
    for r in &rows {
        curves.add(&r.strategy, r.iteration, "performance", r.performance);
        curves.add(&r.strategy, r.iteration, "exact_performance", r.exact);
        let mut cells = vec![
            r.trial.to_string(),
            r.strategy.clone(),
            r.iteration.to_string(),
            num(r.performance),
            num(r.exact),
            opt(r.chosen.map(|c| (c + 1).to_string())),
        ];
        cells.extend((0..k).map(|i| opt(r.criterion.get(i).map(|&j| num(j)))));
        cells.extend([
            opt(r.solver.map(String::from)),
            opt(r.nu.map(num)),
            r.reward_samples.to_string(),
            r.transitions.to_string(),
        ]);
        trials.push(cells);
    }
    let labels: Vec<String> = cfg.strategies().iter().map(Strategy::label).collect();
    let last = cfg.iterations;
    let reward_samples: usize = rows.iter().filter(|r| r.iteration == last).map(|r| r.reward_samples).sum();
    let transitions: usize = rows.iter().filter(|r| r.iteration == last).map(|r| r.transitions).sum();
    let final_means: serde_json::Map<String, serde_json::Value> = labels
        .iter()
        .map(|l| {
            let s = curves.stats(l, last, "performance").expect("every strategy has a last iteration");
            (l.clone(), serde_json::json!({"mean": s.mean, "se": s.se, "n": s.n}))
        })
        .collect();
    let figure = crate::report::plot::render_svg(
        "Chain walk: active policy iteration (Figure 4)",
        &[
            curves.panel("Performance (50 test episodes)", "iteration", "performance", "performance", &labels, false, "AL"),
            curves.panel("Exact expected performance", "iteration", "performance", "exact_performance", &labels, false, "AL"),
        ],
    )
    .expect("an SVG renders into memory");
    RunOutput {
        curves: curves.table(),
        trials,
        figures: vec![("figure4.svg".to_string(), figure)],
        summary: serde_json::json!({
            "reward_samples": reward_samples,
            "transitions": transitions,
            "final_performance": final_means,
        }),
    }
}
