//! LSPI on Lagoudakis & Parr's inverted pendulum (docs/pendulum.md §2): the reproduction of the
//! method this crate extends. For each number of random training episodes and each run, LSPI
//! learns from that many episodes of uniformly random actions started near upright, and its
//! greedy policy is tested for up to `test_steps` steps. The runs of one count share nothing; the
//! counts of one run are nested (run r's first 50 episodes are the start of its first 100), so
//! the curve is paired across counts.
//!
//! Writes `runs.csv` (one row per count and run), `curve.csv` (per count: mean, standard error and
//! median of the balancing steps, and the share of runs that balanced every test step), the figure
//! `pendulum` and `config.toml`, with a manifest.

use std::f64::consts::FRAC_PI_4;
use std::path::Path;
use std::time::Instant;

use rand::Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::environments::inverted_pendulum::{InvertedPendulum, PoleState};
use crate::experiments::config::checked::{Check, Checked, ConfigError};
use crate::experiments::config::file::Layered;
use crate::experiments::error::ExperimentError;
use crate::experiments::runs::store::{Manifest, RunDir, RunInfo};
use crate::experiments::Experiment;
use crate::learning::basis::GaussianBasis;
use crate::learning::dataset::Episode;
use crate::learning::environment::Environment;
use crate::learning::lspi::{greedy_action, lspi, LspiParams};
use crate::learning::params::{count, invalid, MAX_COUNT};
use crate::learning::rng::stream;
use crate::report::columns::{Columns, Kind};
use crate::report::figure::figure_files;
use crate::report::plot::{Line, Panel};
use crate::report::progress::Progress;
use crate::report::stats::Stats;

/// The experiment's name in manifests and result directories.
pub const EXPERIMENT: Experiment = Experiment::named("pendulum-lspi");

/// The pendulum experiment's configuration (`config.toml`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PendulumConfig {
    /// The master seed.
    pub seed: u64,
    /// Runs per number of training episodes.
    pub runs: usize,
    /// The numbers of random training episodes, ascending.
    pub episodes: Vec<usize>,
    /// A training episode ends here if the pole has not fallen [choice: random episodes fall
    /// after about 6 steps, so the cap is never reached in practice].
    pub episode_cap: usize,
    /// A test ends after this many balanced steps (Lagoudakis & Parr: 3,000, five minutes).
    pub test_steps: usize,
    /// LSPI's γ, tolerance and iteration cap.
    pub lspi: LspiParams,
    /// The Gaussian centres along θ and θ̇ (Lagoudakis & Parr: {−π/4, 0, π/4} × {−1, 0, 1}).
    pub grid: Vec<Vec<f64>>,
    /// The Gaussians' width σ (Lagoudakis & Parr: 1).
    pub sigma: f64,
}

impl Default for PendulumConfig {
    /// Lagoudakis & Parr's experiment: 100 runs at 50, 100, …, 1,000 episodes, tests of 3,000
    /// steps, their basis (9 Gaussians and a constant per action: 30 functions).
    fn default() -> Self {
        PendulumConfig {
            seed: 1,
            runs: 100,
            episodes: (1..=20).map(|i| 50 * i).collect(),
            episode_cap: 3000,
            test_steps: 3000,
            lspi: LspiParams::default(),
            grid: vec![vec![-FRAC_PI_4, 0.0, FRAC_PI_4], vec![-1.0, 0.0, 1.0]],
            sigma: 1.0,
        }
    }
}

impl Layered for PendulumConfig {}

impl Check for PendulumConfig {
    type Derived = ();
    fn check(&self) -> Result<(), ConfigError> {
        count("runs", self.runs)?;
        count("episode_cap", self.episode_cap)?;
        count("test_steps", self.test_steps)?;
        if self.episodes.is_empty() {
            return Err(invalid("episodes", "[]", "a non-empty ascending list of counts").into());
        }
        for (i, &n) in self.episodes.iter().enumerate() {
            count(&format!("episodes.{}", i + 1), n)?;
            if i > 0 && n <= self.episodes[i - 1] {
                return Err(invalid(&format!("episodes.{}", i + 1), n, "counts in ascending order").into());
            }
        }
        if self.runs.saturating_mul(*self.episodes.last().expect("non-empty")) > MAX_COUNT {
            return Err(invalid("runs", self.runs, &format!("runs × the largest count at most {MAX_COUNT}")).into());
        }
        self.lspi.check()?;
        self.basis()?;
        Ok(())
    }
}

impl PendulumConfig {
    /// The basis of `grid` and `sigma` for the three actions.
    pub fn basis(&self) -> Result<GaussianBasis, ConfigError> {
        if self.grid.len() != 2 {
            return Err(invalid("grid", format!("{} axes", self.grid.len()), "2 axes (θ, θ̇)").into());
        }
        GaussianBasis::grid(&self.grid, self.sigma, 3)
            .map_err(|e| invalid("grid", e, "a grid of finite centres and σ > 0").into())
    }
}

/// One run at one number of training episodes.
#[derive(Clone, Debug, PartialEq)]
pub struct RunRow {
    /// Training episodes.
    pub episodes: usize,
    /// The run (0-based).
    pub run: usize,
    /// Training transitions.
    pub transitions: usize,
    /// LSPI's policy evaluations.
    pub iterations: usize,
    /// θ converged within the iteration cap.
    pub converged: bool,
    /// Steps the greedy policy balanced in the test (capped at `test_steps`).
    pub balanced: usize,
}

/// Stream purposes of a run.
const TRAINING: u64 = 0;
const TEST: u64 = 1;

/// The first `n` training episodes of run `run`: uniformly random actions from a start near
/// upright, until the pole falls or the cap.
fn training(cfg: &PendulumConfig, run: usize, n: usize) -> Vec<Episode<PoleState>> {
    let mut rng = stream(cfg.seed, &[TRAINING, run as u64]);
    let mut env = InvertedPendulum::default();
    (0..n)
        .map(|_| {
            let mut states = vec![env.reset(rng.random(), true)];
            let (mut actions, mut rewards, mut terminated) = (Vec::new(), Vec::new(), false);
            while !terminated && actions.len() < cfg.episode_cap {
                let action = rng.random_range(0..env.num_actions());
                let step = env.step(action);
                terminated = step.terminated;
                actions.push(action);
                rewards.push(step.reward);
                states.push(step.state);
            }
            Episode { states, actions, rewards: Some(rewards), terminated }
        })
        .collect()
}

/// Steps the greedy policy of θ balances in run `run`'s test (the same start and noise at every
/// count), at most `test_steps`.
fn test(cfg: &PendulumConfig, basis: &GaussianBasis, theta: &[f64], run: usize) -> usize {
    let mut env = InvertedPendulum::default();
    let mut s = env.reset(stream(cfg.seed, &[TEST, run as u64]).random(), true);
    for n in 0..cfg.test_steps {
        let step = env.step(greedy_action(basis, theta, &s));
        if step.terminated {
            return n;
        }
        s = step.state;
    }
    cfg.test_steps
}

/// Every count × run, in that order, on the current rayon pool, ticking `progress` once per row.
pub fn run_rows(cfg: &Checked<PendulumConfig>, progress: &Progress) -> Result<Vec<RunRow>, ExperimentError> {
    let basis = cfg.basis()?;
    let cells: Vec<(usize, usize)> =
        cfg.episodes.iter().flat_map(|&n| (0..cfg.runs).map(move |run| (n, run))).collect();
    let rows = cells
        .par_iter()
        .map(|&(episodes, run)| {
            let data = training(cfg, run, episodes);
            let outcome = lspi(&basis, &data, &cfg.lspi).map_err(ExperimentError::from)?;
            let balanced = test(cfg, &basis, &outcome.theta, run);
            progress.tick();
            Ok(RunRow {
                episodes,
                run,
                transitions: data.iter().map(Episode::len).sum(),
                iterations: outcome.iterations,
                converged: outcome.converged,
                balanced,
            })
        })
        .collect::<Result<Vec<_>, ExperimentError>>();
    progress.finish();
    rows
}

/// Per count: (episodes, the balancing steps' statistics, the share of runs that balanced every
/// step). A count without rows has no statistics.
fn curve(cfg: &PendulumConfig, rows: &[RunRow]) -> Result<Vec<(usize, Stats, f64)>, ExperimentError> {
    cfg.episodes
        .iter()
        .map(|&n| {
            let steps: Vec<f64> = rows.iter().filter(|r| r.episodes == n).map(|r| r.balanced as f64).collect();
            let stats = Stats::of(&steps)
                .map_err(|source| ExperimentError::Statistics { what: format!("{n} training episodes"), source })?;
            let all = steps.iter().filter(|&&s| s as usize == cfg.test_steps).count() as f64 / steps.len() as f64;
            Ok((n, stats, all))
        })
        .collect()
}

/// The result files of `rows`: `runs.csv`, `curve.csv` and the figure. Refuses rows that leave a
/// count of the configuration without a run.
pub fn files(cfg: &PendulumConfig, rows: &[RunRow]) -> Result<Vec<(String, Vec<u8>)>, ExperimentError> {
    let mut runs = Columns::new([
        ("episodes", Kind::Int),
        ("run", Kind::Int),
        ("transitions", Kind::Int),
        ("iterations", Kind::Int),
        ("converged", Kind::Int),
        ("balanced_steps", Kind::Int),
    ])
    .expect("fixed column names");
    for r in rows {
        let cells = vec![
            r.episodes.into(),
            r.run.into(),
            r.transitions.into(),
            r.iterations.into(),
            usize::from(r.converged).into(),
            r.balanced.into(),
        ];
        runs.push(cells).expect("cells of the declared kinds");
    }
    let mut table = Columns::new([
        ("episodes", Kind::Int),
        ("mean", Kind::Float),
        ("se", Kind::Float),
        ("median", Kind::Float),
        ("balanced_all", Kind::Float),
        ("n", Kind::Int),
    ])
    .expect("fixed column names");
    let points = curve(cfg, rows)?;
    for (n, stats, all) in &points {
        table
            .push(vec![
                (*n).into(),
                stats.mean.into(),
                stats.se.into(),
                stats.median.into(),
                (*all).into(),
                stats.n.into(),
            ])
            .expect("cells of the declared kinds");
    }
    let line = |label: &str, y: &dyn Fn(&Stats, f64) -> (f64, f64)| Line {
        label: label.to_string(),
        points: points
            .iter()
            .map(|(n, s, all)| {
                let (m, e) = y(s, *all);
                (*n as f64, m, e)
            })
            .collect(),
        dashed: false,
    };
    let panels = [
        Panel {
            title: "Balancing steps (mean ± se)".into(),
            x_label: "random training episodes".into(),
            y_label: "steps".into(),
            lines: vec![line("LSPI", &|s, _| (s.mean, s.se))],
            references: vec![(format!("cap {}", cfg.test_steps), cfg.test_steps as f64)],
        },
        Panel {
            title: "Runs that balanced every step".into(),
            x_label: "random training episodes".into(),
            y_label: "share of runs".into(),
            lines: vec![line("LSPI", &|_, all| (all, 0.0))],
            references: Vec::new(),
        },
    ];
    let mut out = vec![
        ("runs.csv".to_string(), runs.to_csv().into_bytes()),
        ("curve.csv".to_string(), table.to_csv().into_bytes()),
    ];
    out.extend(figure_files("pendulum", "LSPI on the inverted pendulum", &panels));
    Ok(out)
}

/// Runs the experiment into `dir` (new, empty, or with `force` a run directory whose results are
/// replaced) on the current rayon pool; `threads` is recorded. Returns the complete manifest.
pub fn run_into(
    cfg: &Checked<PendulumConfig>,
    dir: &Path,
    force: bool,
    threads: usize,
    progress: &Progress,
) -> Result<Manifest, ExperimentError> {
    let info = RunInfo::new(EXPERIMENT, cfg.seed, threads, Instant::now());
    let store = RunDir::fresh(dir, &info, cfg, Vec::new(), force)?;
    let rows = run_rows(cfg, progress)?;
    Ok(store.finish(&info, &files(cfg, &rows)?, None)?)
}
