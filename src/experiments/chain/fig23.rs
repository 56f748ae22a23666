//! Figures 2 and 3: one-step sampling-policy selection on the chain walk (docs/chain-walk.md §2.1). For each
//! base policy the evaluation policy is its ε = 0.1 version; for each of the ten candidates of
//! Table 1 a rewarded set (M = 10, N = 5) gives θ̂ and its exact true error G (Figure 2), and five
//! independent reward-free draws give J̄ (Figure 3). The paper's claim: J̄ follows G across k.

use std::sync::Arc;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::environments::chain_walk::{
    parse_base_policy, ChainBasis, ChainModel, ChainState, ChainWalk, FailedMove, TrueErrorPsi, LEFT, NUM_ACTIONS,
    RIGHT,
};
use crate::experiments::config::checked::{self, invalid};
use crate::experiments::config::checked::{Check, Checked, ConfigError};
use crate::experiments::config::file::Layered;
use crate::experiments::config::learning::{IterationConfig, LearningConfig};
use crate::experiments::error::ExperimentError;
use crate::experiments::results::curves::{Band, Curves};
use crate::experiments::results::file::ResultFile;
use crate::experiments::results::metric::{Metric, Metrics};
use crate::experiments::results::summary::{Claims, DesignClaim, Summary};
use crate::experiments::runs::job::Shard;
use crate::experiments::runs::protocol::{Plan, Protocol};
use crate::experiments::runs::runner::run_each;
use crate::experiments::runs::store::JobStore;
use crate::experiments::{Experiment, RunOutput};
use crate::learning::criterion::{argmin_lowest, mean_criterion, JMode};
use crate::learning::dataset::collect;
use crate::learning::error::{LearningError, Stage};
use crate::learning::evaluation::evaluate_policy;
use crate::learning::iteration::{ApiParams, Improvement, IterationLog, Strategy};
use crate::learning::least_squares::Solver;
use crate::learning::policy::{CandidateSpec, Greedy, Policy, Ties};
use crate::learning::rng::{Purpose, TrialSeed};
use crate::report::columns::{Columns, Kind};
use crate::report::figure::figure_files;
use crate::report::progress::Progress;
use crate::report::stats::spearman;

/// The true generalisation error G of a candidate's fit (docs/chain-walk.md §2.1).
pub const G: Metric = Metric::named("G");
/// The criterion J̄ of the candidate, from reward-free samples.
pub const J: Metric = Metric::named("J");

/// Every parameter of the Figures 2–3 experiment; defaults are docs/chain-walk.md §2.1.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fig23Config {
    /// Seed, trials per base policy, M, N, γ, λ, R_J, ν (of the fit; J always uses ν = 1) and the
    /// estimator.
    #[serde(flatten)]
    pub learning: LearningConfig,
    /// Base policies, letter i = action at state i.
    pub base_policies: Vec<String>,
    /// ε of the evaluation policy built on each base policy.
    pub evaluation_epsilon: f64,
    /// Candidates (ε, α, μ); α is an action index (0 = L, 1 = R). Default: Table 1.
    pub candidates: Vec<CandidateSpec>,
    /// Which ψ the true error G uses.
    pub true_error_psi: TrueErrorPsi,
    /// Probability that the intended move succeeds.
    pub success: f64,
    /// Where a failed move goes.
    pub failed_move: FailedMove,
}

/// The paper's Table 1: ε_k = 0.1k, α_k = R for k ≤ 5 and L after, μ = 0.5 … 0.1, 0.1 … 0.5.
pub fn table1() -> Vec<CandidateSpec> {
    let mu = [0.5, 0.4, 0.3, 0.2, 0.1, 0.1, 0.2, 0.3, 0.4, 0.5];
    (1..=10)
        .map(|k| CandidateSpec {
            epsilon: k as f64 / 10.0,
            alpha: Some(if k <= 5 { RIGHT } else { LEFT }),
            mu: mu[k - 1],
        })
        .collect()
}

impl Default for Fig23Config {
    fn default() -> Self {
        Self {
            learning: LearningConfig { trials: 100, episodes: 10, ..LearningConfig::paper() },
            base_policies: ["RRRRRLLLLL", "RRRLLLRRRR", "LLLLLRRRRR"].map(String::from).to_vec(),
            evaluation_epsilon: 0.1,
            candidates: table1(),
            true_error_psi: TrueErrorPsi::Empirical,
            success: 0.9,
            failed_move: FailedMove::Opposite,
        }
    }
}

impl Layered for Fig23Config {}

impl Check for Fig23Config {
    type Derived = ();
    /// Every parameter against its allowed range.
    fn check(&self) -> Result<(), ConfigError> {
        self.learning.validate()?;
        self.api_params().check(NUM_ACTIONS)?;
        checked::in_range("evaluation_epsilon", self.evaluation_epsilon, 0.0, 1.0)?;
        checked::in_range("success", self.success, 0.0, 1.0)?;
        if self.base_policies.is_empty() {
            return Err(invalid("base_policies", "[]", "at least one policy of 10 letters L/R").into());
        }
        for p in &self.base_policies {
            parse_base_policy(p)?;
        }
        Ok(())
    }
}

impl Fig23Config {
    fn evaluation_policy(&self, base: &str) -> Policy<ChainState> {
        let table = parse_base_policy(base).expect("validated base policy");
        Policy::EpsilonGreedy {
            greedy: Greedy::Fixed(Arc::new(move |s: &ChainState| table[s.0])),
            epsilon: self.evaluation_epsilon,
            num_actions: NUM_ACTIONS,
        }
    }

    fn api_params(&self) -> ApiParams {
        let one_step = IterationConfig { iterations: 1, j_mode: JMode::Candidate };
        self.learning.api_params(
            &one_step,
            &self.candidates,
            Improvement::EpsilonGreedy { offset: 0, ties: Ties::Lowest },
        )
    }
}

/// One candidate's result in one trial of one base policy.
struct CandidateRow {
    base: usize,
    trial: usize,
    k: usize,
    g: f64,
    j: f64,
    solver: Solver,
}

impl CandidateRow {
    /// As a row of the runner (see [`run_rows`]).
    fn row(&self) -> crate::experiments::results::rows::TrialRow {
        crate::experiments::results::rows::TrialRow {
            point: self.base,
            trial: self.trial,
            strategy: Strategy::Active,
            iteration: self.k,
            metrics: Metrics::of([(G, self.g), (J, self.j)]),
            scoring_episodes: 0,
            rollout: None,
            log: IterationLog { solver: Some(self.solver), ..IterationLog::default() },
            theta: None,
            job_time: std::time::Duration::ZERO,
        }
    }

    /// Back from a row of the runner (written by [`CandidateRow::row`], or read from a shard).
    fn of(r: &crate::experiments::results::rows::TrialRow) -> Result<Self, ExperimentError> {
        let missing =
            |what: &str| invalid("trials.csv", format!("row of trial {}", r.trial), &format!("a row with {what}"));
        Ok(CandidateRow {
            base: r.point,
            trial: r.trial,
            k: r.iteration,
            g: r.metrics.get(G).ok_or_else(|| missing("G"))?,
            j: r.metrics.get(J).ok_or_else(|| missing("J"))?,
            solver: r.log.solver.ok_or_else(|| missing("a solver"))?,
        })
    }
}

fn run_one(
    cfg: &Fig23Config,
    model: &Arc<ChainModel>,
    basis: &ChainBasis,
    base: usize,
    trial: usize,
) -> Result<Vec<CandidateRow>, LearningError> {
    let params = cfg.api_params();
    let seed = TrialSeed { master: cfg.learning.seed, trial: trial as u64 };
    let pi = cfg.evaluation_policy(&cfg.base_policies[base]);
    let candidates: Vec<Policy<ChainState>> = cfg.candidates.iter().map(|c| pi.candidate(c)).collect();
    let mut env = ChainWalk::new(Arc::clone(model));
    let index = (base * cfg.learning.criterion_repeats) as u64;
    let (j, _) = mean_criterion(&mut env, basis, &pi, &candidates, &[], &params.criterion(), 1, |r| {
        seed.stream(Purpose::Criterion, index + r as u64)
    })?;
    candidates
        .iter()
        .enumerate()
        .map(|(k, cand)| {
            let mut rng = seed.stream(Purpose::Collect, base as u64);
            let data = collect(&mut env, cand, cfg.learning.episodes, cfg.learning.steps, true, &mut rng)
                .map_err(|f| f.at(Stage::Collect, 1))?;
            let (evaluation, psi) = evaluate_policy(basis, &pi, &[&data], &params.fit)
                .map_err(|fault| LearningError::Numerical { stage: Stage::Fit, iteration: 1, fault })?;
            let g = model.true_generalization_error(
                basis,
                &pi,
                cfg.learning.gamma,
                &psi,
                cfg.true_error_psi,
                &evaluation.fit.theta,
                cfg.learning.steps,
            );
            Ok(CandidateRow { base, trial, k, g, j: j[k], solver: evaluation.fit.solver })
        })
        .collect()
}

/// Figures 2 and 3 as a [`Protocol`] experiment: one job per base policy and trial, so a run
/// shards, resumes and merges like the others.
pub struct Fig23;

impl Protocol for Fig23 {
    type Config = Fig23Config;
    const EXPERIMENT: Experiment = Experiment::named("chain-fig23");
    const ABOUT: &'static str =
        "Figures 2 and 3: one-step sampling-policy selection on the chain walk (docs/chain-walk.md §2.1)";
    const COMMAND: &'static str = "chain fig23";
    fn ci_config() -> Fig23Config {
        let mut cfg = Fig23Config::default();
        (cfg.learning.seed, cfg.learning.trials) = (11, 10);
        cfg
    }
    fn plan(cfg: &Checked<Fig23Config>) -> Result<Plan, ExperimentError> {
        let bases = cfg.base_policies.len();
        Ok(Plan {
            seed: cfg.learning.seed,
            strategies: vec![vec![Strategy::Active]; bases],
            trials: cfg.learning.trials,
            iterations: vec![cfg.candidates.len().saturating_sub(1); bases],
            metrics: vec![G, J],
            candidates: 0,
        })
    }
    /// Runs the jobs of `shard` (one per base policy and trial) that `store` has not finished, on the
    /// current rayon pool (the result does not depend on the thread count). A job's rows are the
    /// runner's [`crate::experiments::results::rows::TrialRow`]s, one per candidate: the grid point is
    /// the base policy, the strategy `AL` (the design scores every candidate), the row's `iteration`
    /// the candidate index k − 1, and its metrics [`G`] and [`J`].
    fn rows(
        cfg: &Checked<Fig23Config>,
        shard: Shard,
        store: &dyn JobStore,
        progress: &Progress,
    ) -> Result<Vec<crate::experiments::results::rows::TrialRow>, ExperimentError> {
        let model = Arc::new(ChainModel::new(cfg.success, cfg.failed_move));
        let basis = ChainBasis::paper();
        run_each(&Fig23::plan(cfg)?.jobs(shard), store, progress, |job| {
            let started = Instant::now();
            let rows = run_one(cfg, &model, &basis, job.point, job.trial).map_err(|source| {
                ExperimentError::Design { base_policy: cfg.base_policies[job.point].clone(), trial: job.trial, source }
            })?;
            let mut rows: Vec<_> = rows.into_iter().map(|r| r.row()).collect();
            if let Some(last) = rows.last_mut() {
                last.job_time = started.elapsed();
            }
            Ok(rows)
        })
    }

    /// The result files of the whole run from all its rows (in any order).
    fn output(
        cfg: &Checked<Fig23Config>,
        rows: &[crate::experiments::results::rows::TrialRow],
    ) -> Result<RunOutput, ExperimentError> {
        let mut rows = rows.iter().map(CandidateRow::of).collect::<Result<Vec<_>, _>>()?;
        rows.sort_by_key(|r| (r.base, r.trial, r.k));
        let mut curves = Curves::default();
        // This experiment's `trials.csv`, k 1-based.
        let mut trials = Columns::new([
            ("trial", Kind::Int),
            ("base_policy", Kind::Text),
            ("k", Kind::Int),
            (G.column(), Kind::Float),
            (J.column(), Kind::Float),
            ("solver", Kind::Text),
        ])
        .expect("fixed column names");
        for r in &rows {
            let base = &cfg.base_policies[r.base];
            curves.add(base, r.k + 1, G, r.g);
            curves.add(base, r.k + 1, J, r.j);
            trials
                .push(vec![
                    r.trial.into(),
                    base.as_str().into(),
                    (r.k + 1).into(),
                    r.g.into(),
                    r.j.into(),
                    r.solver.name().into(),
                ])
                .expect("cells of the declared kinds");
        }
        let ks = 1..=cfg.candidates.len();
        let mut claims = std::collections::BTreeMap::new();
        for base in &cfg.base_policies {
            let stats = |metric: Metric| -> Vec<_> {
                ks.clone().map(|k| curves.stats(base, k, metric).expect("every k ran")).collect()
            };
            let (g, j) = (stats(G), stats(J));
            let claim = |centre: fn(&crate::report::stats::Stats) -> f64| {
                let g: Vec<f64> = g.iter().map(centre).collect();
                let j: Vec<f64> = j.iter().map(centre).collect();
                (spearman(&j, &g).unwrap_or(f64::NAN), argmin_lowest(&j), argmin_lowest(&g), g)
            };
            let (rho, chosen, best, g_mean) = claim(|s| s.mean);
            let (rho_median, chosen_median, best_median, g_median) = claim(|s| s.median);
            claims.insert(
                base.clone(),
                DesignClaim {
                    spearman_J_G: rho,
                    argmin_J: chosen + 1,
                    G_at_argmin_J: g_mean[chosen],
                    argmin_G: best + 1,
                    min_G: g_mean[best],
                    spearman_median_J_G: rho_median,
                    argmin_median_J: chosen_median + 1,
                    median_G_at_argmin_median_J: g_median[chosen_median],
                    argmin_median_G: best_median + 1,
                    min_median_G: g_median[best_median],
                },
            );
        }
        // At λ = 0 a few rank-deficient one-step fits make the mean explode; the median shows the
        // trend (docs/chain-walk.md §2.1). With a ridge the paper's mean ± std is drawn.
        let band = if cfg.learning.ridge == 0.0 { Band::Median } else { Band::MeanStd };
        let what = if band == Band::Median { "median over trials" } else { "mean ± std over trials" };
        let panels = |metric: Metric, label: &str| -> Vec<crate::report::plot::Panel> {
            cfg.base_policies
                .iter()
                .map(|b| {
                    curves.panel(&format!("'{b}'"), "sampling policy k", label, metric, &[(b.clone(), false)], band)
                })
                .collect()
        };

        let transitions =
            rows.len() * cfg.learning.episodes * cfg.learning.steps * (1 + cfg.learning.criterion_repeats);
        let mut out = RunOutput::new(Summary {
            reward_samples: rows.len() * cfg.learning.episodes * cfg.learning.steps,
            transitions,
            claims: Some(Claims::Design(claims)),
            ..Summary::default()
        });
        out.push_table(ResultFile::Curves, curves.table());
        out.push_table(ResultFile::Trials, trials);
        out.extend_files(figure_files(
            "figure2",
            &format!("True generalisation error G (Figure 2), {what}"),
            &panels(G, "G"),
        ));
        out.extend_files(figure_files(
            "figure3",
            &format!("Estimated generalisation error J (Figure 3), {what}"),
            &panels(J, "J"),
        ));
        Ok(out)
    }
}
