//! Figure 6: active policy iteration on the ball-batting robot (docs/batting-scene.md §3). Strategies fixed
//! k = 1, 2, 3 and AL, 100 trials of L = 4 iterations, each iteration M = 20 episodes of N = 12
//! steps, J over 5 reward-free draws, ε = 2^−(1+l); performance is the total reward of 20 test
//! episodes of 12 steps (undiscounted, with the discounted total beside it). Every row also
//! records the greedy policy's zero-noise rollout, and the figure carries the scene's reference
//! levels: the ceiling and a uniformly random policy (docs/batting-scene.md §3.2).

use std::sync::Arc;

use rayon::prelude::*;

pub use crate::experiments::batting::config::{Fig6Config, TestPolicy};

use crate::environments::batting::{ceiling, zero_noise_rollout, Batting, BattingState, Rollout, NUM_ACTIONS};
use crate::experiments::batting::presets::Preset;
use crate::experiments::config::checked::{Checked, ConfigError};
use crate::experiments::error::ExperimentError;
use crate::experiments::results::file::ResultFile;
use crate::experiments::results::metric::{Metric, Metrics};
use crate::experiments::results::rows::TrialRow;
use crate::experiments::results::summary::{
    rollout_summary, single_point_output, Ceiling, Claims, FigureSpec, ReferenceLevels,
};
use crate::experiments::results::trial_files::PolicyRow;
use crate::experiments::runs::job::Shard;
use crate::experiments::runs::protocol::{Plan, Protocol};
use crate::experiments::runs::runner::{run_jobs, Measurement, Point};
use crate::experiments::runs::store::JobStore;
use crate::experiments::Experiment;
use crate::experiments::RunOutput;
use crate::learning::basis::Basis;
use crate::learning::iteration::Learner;
use crate::learning::performance::measure;
use crate::learning::policy::{LinearQ, Policy, Ties};
use crate::learning::rng::{Purpose, TrialSeed};
use crate::report::progress::Progress;

/// The range of the paper's Figure 6 curves (total carry of 20 test episodes), which its claims
/// test the final levels against (docs/batting-study.md §5).
pub const PAPER_RANGE: (f64, f64) = (30.0, 90.0);

/// Scene keys may drop their `scene.` prefix (`ball.distance`).
pub const SHORT_FORMS: [&str; 1] = ["scene"];

/// The paper's performance: the undiscounted total carry of the test episodes.
pub const PERFORMANCE: Metric = Metric::named("performance");
/// The discounted total beside it.
pub const DISCOUNTED_PERFORMANCE: Metric = Metric::named("discounted_performance");

/// The metrics of `trials.csv`.
pub const METRICS: [Metric; 2] = [PERFORMANCE, DISCOUNTED_PERFORMANCE];

/// Figure 6 (docs/batting-scene.md §3).
pub struct Fig6;

impl Protocol for Fig6 {
    type Config = Fig6Config;
    const EXPERIMENT: Experiment = Experiment::named("batting-fig6");
    const ABOUT: &'static str = "Figure 6: the ball-batting robot (docs/batting-scene.md §3)";
    const COMMAND: &'static str = "batting fig6";
    const SHORT_FORMS: &'static [&'static str] = &SHORT_FORMS;
    fn preset_names() -> Vec<&'static str> {
        Preset::ALL.iter().map(|p| p.name()).collect()
    }
    /// The preset of that name (`paper` without one).
    fn base(preset: Option<&str>) -> Result<Fig6Config, ExperimentError> {
        Ok(preset.map_or(Ok(Preset::Paper), str::parse::<Preset>)?.fig6())
    }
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
        run_jobs(&[cfg.point()?], cfg.learning.seed, cfg.learning.trials, shard, store, progress)
    }
    /// The files of a whole run from its rows (also used to merge shards): those of every
    /// single-point experiment plus `policies.csv`, with the rollouts and reference levels in the
    /// summary. Computes the reference levels on the current rayon pool.
    fn output(cfg: &Checked<Fig6Config>, rows: &[TrialRow]) -> Result<RunOutput, ExperimentError> {
        let references = References::of(cfg)?;
        let mut out = single_point_output(
            rows,
            &METRICS,
            cfg.candidates.len(),
            &cfg.strategies,
            &figure(&references, cfg.test_episodes),
        );
        out.push_table(ResultFile::Policies, PolicyRow::table(&PolicyRow::of(rows, |_| cfg.test_episodes)));
        let claims = crate::experiments::results::claims::figure6(rows, PERFORMANCE, &cfg.strategies, PAPER_RANGE);
        out.push_table(ResultFile::Claims, crate::experiments::results::claims::table(&claims));
        let discounted =
            crate::experiments::results::claims::figure6(rows, DISCOUNTED_PERFORMANCE, &cfg.strategies, PAPER_RANGE);
        out.push_table(ResultFile::DiscountedClaims, crate::experiments::results::claims::table(&discounted));
        out.summary.claims = Some(Claims::Paired(claims));
        out.summary.greedy_rollouts = Some(rollout_summary(rows, 0));
        out.summary.reference = Some(references.levels());
        Ok(out)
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
                metrics: Arc::new(|perf, _| {
                    Metrics::of([(PERFORMANCE, perf.total), (DISCOUNTED_PERFORMANCE, perf.total_discounted)])
                }),
                test_policy: self.test_policy.map(),
                rollout: Some(Arc::new(move |pi: &Policy<BattingState>| {
                    let mut env = Batting::new(rollout_scene.clone()).expect("a checked scene builds");
                    let greedy = pi.greedy();
                    zero_noise_rollout(&mut env, steps, |s| greedy.as_ref().map_or(0, |g| g.action(s, NUM_ACTIONS)))
                })),
                held_out: 0,
                keep_theta: false,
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
    pub fn levels(&self) -> ReferenceLevels {
        ReferenceLevels {
            ceiling: self.ceiling.as_ref().map(|c| Ceiling {
                actions: c.action_string(),
                hit_step: c.hit_step,
                carry: c.carry,
                performance: self.ceiling_performance,
            }),
            random_policy_performance: self.random_policy,
            random_policy_episodes: REFERENCE_EPISODES,
        }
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
            (PERFORMANCE, format!("Total carry of {test_episodes} test episodes"), "performance"),
            (DISCOUNTED_PERFORMANCE, "Discounted total".to_string(), "discounted performance"),
        ],
        references: references.lines(),
    }
}
