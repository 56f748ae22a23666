//! Figures 2 and 3: one-step sampling-policy selection on the chain walk (docs/chain-walk.md §2.1). For each
//! base policy the evaluation policy is its ε = 0.1 version; for each of the ten candidates of
//! Table 1 a rewarded set (M = 10, N = 5) gives θ̂ and its exact true error G (Figure 2), and five
//! independent reward-free draws give J̄ (Figure 3). The paper's claim: J̄ follows G across k.

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::environments::chain_walk::{
    parse_base_policy, ChainBasis, ChainModel, ChainState, ChainWalk, FailedMove, TrueErrorPsi, LEFT, NUM_ACTIONS,
    RIGHT,
};
use crate::experiments::config::checked::{self, invalid, InvalidParameter};
use crate::experiments::config::checked::{Check, Checked, ConfigError};
use crate::experiments::config::file::Layered;
use crate::experiments::config::layers::{layered, Layers};
use crate::experiments::config::learning::{IterationConfig, LearningConfig};
use crate::experiments::error::ExperimentError;
use crate::experiments::results::curves::{Band, Curves};
use crate::experiments::results::file::ResultFile;
use crate::experiments::runs::merge::Inputs;
use crate::experiments::runs::protocol::{Outcome, Target};
use crate::experiments::runs::registry::{Entry, InMemory, MakeProgress};
use crate::experiments::runs::regression::CiRun;
use crate::experiments::runs::store::JobStore;
use crate::experiments::runs::store::{config_toml, Manifest, Opened, Role, RunDir, RunInfo, StoreError};
use crate::experiments::{Experiment, RunOutput};
use crate::learning::dataset::collect;
use crate::learning::error::{LearningError, Stage};
use crate::learning::evaluation::evaluate_policy;
use crate::learning::iteration::{argmin_lowest, mean_criterion, ApiParams, Improvement, JMode};
use crate::learning::least_squares::Solver;
use crate::learning::policy::{CandidateSpec, Greedy, Policy, Ties};
use crate::learning::rng::{Purpose, TrialSeed};
use crate::report::figure::figure_files;
use crate::report::files::Num;
use crate::report::progress::Progress;
use crate::report::stats::spearman;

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
    fn check(&self) -> Result<(), ConfigError> {
        Ok(self.validate()?)
    }
}

impl Fig23Config {
    /// Checks every parameter against its allowed range.
    pub fn validate(&self) -> Result<(), InvalidParameter> {
        self.learning.validate()?;
        self.api_params().check(NUM_ACTIONS)?;
        checked::in_range("evaluation_epsilon", self.evaluation_epsilon, 0.0, 1.0)?;
        checked::in_range("success", self.success, 0.0, 1.0)?;
        if self.base_policies.is_empty() {
            return Err(invalid("base_policies", "[]", "at least one policy of 10 letters L/R"));
        }
        for p in &self.base_policies {
            parse_base_policy(p)?;
        }
        Ok(())
    }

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

struct TrialRow {
    base: usize,
    trial: usize,
    k: usize,
    g: f64,
    j: f64,
    solver: Solver,
}

/// One row of this experiment's `trials.csv` (k is 1-based).
#[derive(Serialize)]
struct TrialRecord<'a> {
    trial: usize,
    base_policy: &'a str,
    k: usize,
    #[serde(rename = "G")]
    g: Num,
    #[serde(rename = "J")]
    j: Num,
    solver: Solver,
}

fn run_one(
    cfg: &Fig23Config,
    model: &Arc<ChainModel>,
    basis: &ChainBasis,
    base: usize,
    trial: usize,
) -> Result<Vec<TrialRow>, LearningError> {
    let params = cfg.api_params();
    let seed = TrialSeed { master: cfg.learning.seed, trial: trial as u64 };
    let pi = cfg.evaluation_policy(&cfg.base_policies[base]);
    let candidates: Vec<Policy<ChainState>> = cfg.candidates.iter().map(|c| pi.candidate(c)).collect();
    let mut env = ChainWalk::new(Arc::clone(model));
    let index = (base * cfg.learning.criterion_repeats) as u64;
    let (j, _) = mean_criterion(&mut env, basis, &pi, &candidates, &[], &params, 1, |r| {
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
            Ok(TrialRow { base, trial, k, g, j: j[k], solver: evaluation.fit.solver })
        })
        .collect()
}

/// The jobs of a run (base policies × trials), one progress unit each.
pub fn jobs(cfg: &Fig23Config) -> usize {
    cfg.learning.trials * cfg.base_policies.len()
}

/// Runs the experiment on the current rayon pool (the result does not depend on the thread count).
pub fn run(cfg: &Checked<Fig23Config>, progress: &Progress) -> Result<RunOutput, ExperimentError> {
    let model = Arc::new(ChainModel::new(cfg.success, cfg.failed_move));
    let basis = ChainBasis::paper();
    let jobs: Vec<(usize, usize)> =
        (0..cfg.base_policies.len()).flat_map(|b| (0..cfg.learning.trials).map(move |t| (b, t))).collect();
    let rows: Vec<TrialRow> = jobs
        .par_iter()
        .map(|&(b, t)| {
            let rows = run_one(cfg, &model, &basis, b, t).map_err(|source| ExperimentError::Design {
                base_policy: cfg.base_policies[b].clone(),
                trial: t,
                source,
            })?;
            progress.tick();
            Ok(rows)
        })
        .collect::<Result<Vec<_>, ExperimentError>>()?
        .into_iter()
        .flatten()
        .collect();

    let mut curves = Curves::default();
    let mut trials = csv::Writer::from_writer(Vec::new());
    for r in &rows {
        let base = &cfg.base_policies[r.base];
        curves.add(base, r.k + 1, "G", r.g);
        curves.add(base, r.k + 1, "J", r.j);
        let record =
            TrialRecord { trial: r.trial, base_policy: base, k: r.k + 1, g: Num(r.g), j: Num(r.j), solver: r.solver };
        trials.serialize(record).expect("writing to memory");
    }
    let trials = trials.into_inner().expect("writing to memory");
    let ks = 1..=cfg.candidates.len();
    let mut claims = serde_json::Map::new();
    for base in &cfg.base_policies {
        let stats = |metric: &str| -> Vec<_> {
            ks.clone().map(|k| curves.stats(base, k, metric).expect("every k ran")).collect()
        };
        let (g, j) = (stats("G"), stats("J"));
        let claim = |centre: fn(&crate::report::stats::Stats) -> f64| {
            let g: Vec<f64> = g.iter().map(centre).collect();
            let j: Vec<f64> = j.iter().map(centre).collect();
            (spearman(&j, &g).unwrap_or(f64::NAN), argmin_lowest(&j), argmin_lowest(&g), g)
        };
        let (rho, chosen, best, g_mean) = claim(|s| s.mean);
        let (rho_median, chosen_median, best_median, g_median) = claim(|s| s.median);
        claims.insert(
            base.clone(),
            serde_json::json!({
                "spearman_J_G": rho,
                "argmin_J": chosen + 1,
                "G_at_argmin_J": g_mean[chosen],
                "argmin_G": best + 1,
                "min_G": g_mean[best],
                "spearman_median_J_G": rho_median,
                "argmin_median_J": chosen_median + 1,
                "median_G_at_argmin_median_J": g_median[chosen_median],
                "argmin_median_G": best_median + 1,
                "min_median_G": g_median[best_median],
            }),
        );
    }
    // At λ = 0 a few rank-deficient one-step fits make the mean explode; the median shows the
    // trend (docs/chain-walk.md §2.1). With a ridge the paper's mean ± std is drawn.
    let band = if cfg.learning.ridge == 0.0 { Band::Median } else { Band::MeanStd };
    let what = if band == Band::Median { "median over trials" } else { "mean ± std over trials" };
    let panels = |metric: &str, label: &str| -> Vec<crate::report::plot::Panel> {
        cfg.base_policies
            .iter()
            .map(|b| curves.panel(&format!("'{b}'"), "sampling policy k", label, metric, &[(b.clone(), false)], band))
            .collect()
    };

    let transitions = rows.len() * cfg.learning.episodes * cfg.learning.steps * (1 + cfg.learning.criterion_repeats);
    let mut files = vec![
        (ResultFile::Curves.name().to_string(), curves.table().to_csv().into_bytes()),
        (ResultFile::Trials.name().to_string(), trials),
    ];
    files.extend(figure_files(
        "figure2",
        &format!("True generalisation error G (Figure 2), {what}"),
        &panels("G", "G"),
    ));
    files.extend(figure_files(
        "figure3",
        &format!("Estimated generalisation error J (Figure 3), {what}"),
        &panels("J", "J"),
    ));
    Ok(RunOutput {
        files,
        summary: serde_json::json!({
            "reward_samples": rows.len() * cfg.learning.episodes * cfg.learning.steps,
            "transitions": transitions,
            "claims": claims,
        }),
    })
}

/// Figures 2 and 3 as a registered experiment: one design, run in one piece into its result
/// directory (no shards, so nothing to merge; a resumed run that is complete does nothing, one
/// that stopped runs again).
pub struct Fig23;

impl Fig23 {
    /// Its name in manifests and result directories.
    pub const EXPERIMENT: Experiment = Experiment::named("chain-fig23");

    /// The small, fixed-seed configuration of the CI regression suite.
    pub fn ci_config() -> Fig23Config {
        let mut cfg = Fig23Config::default();
        (cfg.learning.seed, cfg.learning.trials) = (11, 10);
        cfg
    }

    /// Runs `cfg` into `target` (which must name no shard) on the current rayon pool.
    pub fn run_into(
        cfg: &Checked<Fig23Config>,
        target: &Target,
        progress: MakeProgress<'_>,
    ) -> Result<Outcome, ExperimentError> {
        if let Some(shard) = target.shard {
            let given = format!("{}/{}", shard.index, shard.count);
            return Err(invalid("shard", given, "none: Figures 2-3 run in one piece").into());
        }
        let info = RunInfo::new(Self::EXPERIMENT, cfg.learning.seed, target.threads, Instant::now());
        let dir = match RunDir::open(&target.dir, &info, cfg, None, Vec::new(), None, target.existing)? {
            Opened::Run(dir) => dir,
            Opened::Complete => return Ok(Outcome::AlreadyComplete),
        };
        let progress = progress(&Self::EXPERIMENT, jobs(cfg));
        let output = run(cfg, &progress)?;
        progress.finish();
        Ok(Outcome::Finished(Box::new(dir.finish(&info, &output.files, Some(&output.summary))?)))
    }
}

impl Entry for Fig23 {
    fn experiment(&self) -> Experiment {
        Self::EXPERIMENT
    }
    fn about(&self) -> &'static str {
        "Figures 2 and 3: one-step sampling-policy selection on the chain walk (docs/chain-walk.md §2.1)"
    }
    fn run(&self, config: &str, target: &Target, progress: MakeProgress<'_>) -> Result<Outcome, ExperimentError> {
        Self::run_into(&Checked::new(Fig23Config::from_toml(config)?)?, target, progress)
    }
    /// Runs in one piece: `store` is not consulted, so nothing stops the run before its end.
    fn run_layered(
        &self,
        preset: Option<&str>,
        layers: &Layers<'_>,
        _: &dyn JobStore,
        progress: MakeProgress<'_>,
    ) -> Result<InMemory, ExperimentError> {
        if let Some(name) = preset {
            return Err(invalid("preset", name, &format!("none: {} has no presets", Self::EXPERIMENT)).into());
        }
        let cfg = Checked::new(layered(Fig23Config::default(), layers, &[])?)?;
        let progress = progress(&Self::EXPERIMENT, jobs(&cfg));
        let output = run(&cfg, &progress)?;
        progress.finish();
        Ok(InMemory { config_toml: config_toml(&cfg)?, output })
    }
    fn merge(&self, inputs: &Inputs, _: &Path, _: bool) -> Result<Manifest, ExperimentError> {
        let reason = format!("experiment {} runs in one piece and has no shards to merge", Self::EXPERIMENT);
        Err(StoreError::Refused { role: Role::Shard, dir: inputs.first_dir().to_path_buf(), reason }.into())
    }
    fn ci_run(&self) -> Result<CiRun, ExperimentError> {
        let cfg = Checked::new(Self::ci_config())?;
        let output = run(&cfg, &Progress::hidden())?;
        Ok(CiRun { name: Self::EXPERIMENT, config: config_toml(&cfg)?, output })
    }
}
