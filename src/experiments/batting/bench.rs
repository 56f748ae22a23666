//! The Figure 6 benchmark (`activepi bench --fig6`, docs/batting-scene.md §3): paper-scale Figure 6
//! on the old path (pre-hit track, ball and pin attached after the hit) and the new one (with
//! detachment), side by side in one run.
//! The two run in alternating quarters of the jobs, so a change in the machine's load affects
//! both alike; their rows must agree bit for bit. The physics work of each is Σ over phases of its
//! sub-steps × the µs per sub-step of that phase measured by the batting benchmark just before;
//! the floor is that work ÷ cores, and what the jobs spent beyond it is the time outside the
//! physics. Then Figure 6 at λ = 0 against λ = 1e-3, alternating the same way
//! ([`ridge_side_by_side`]).

use std::sync::{Arc, Mutex, PoisonError};
use std::time::Duration;

use crate::environments::batting::{bench, Batting, BattingState, SimulationPath};
use crate::experiments::batting::fig6::Fig6;
use crate::experiments::batting::fig6::Fig6Config;
use crate::experiments::config::checked::{Checked, ConfigError};
use crate::experiments::error::ExperimentError;
use crate::experiments::results::rows::{job_time, TrialRow};
use crate::experiments::runs::runner::{run_jobs, Measurement, Point};
use crate::experiments::runs::store::NoStore;
use crate::experiments::runs::timing::{alternate, alternate_protocol, Alternated};
use crate::learning::environment::{Environment, Step};
use crate::physics::phases::{Phase, PhaseLog};
use crate::report::progress::Progress;

/// Quarters of the jobs the two paths alternate over.
const PARTS: usize = 4;

/// What the environments of one path did: phases and episodes simulated again.
#[derive(Clone, Debug, Default)]
pub struct Tally {
    /// Sub-steps by phase.
    pub phases: PhaseLog,
    /// Episodes simulated again (new path only).
    pub simulated_again: u64,
}

/// A batting environment that adds what it did to a shared [`Tally`] when it is dropped.
struct Tallied {
    env: Batting,
    tally: Arc<Mutex<Tally>>,
}

impl Environment for Tallied {
    type State = BattingState;
    fn num_actions(&self) -> usize {
        self.env.num_actions()
    }
    fn reset(&mut self, seed: u64, observe_rewards: bool) -> BattingState {
        self.env.reset(seed, observe_rewards)
    }
    fn step(&mut self, action: usize) -> Step<BattingState> {
        self.env.step(action)
    }
    fn settle_rewards(&mut self, rewards: &mut [f64]) {
        self.env.settle_rewards(rewards)
    }
    fn physics_steps(&self) -> u64 {
        self.env.physics_steps()
    }
}

impl Drop for Tallied {
    fn drop(&mut self) {
        let mut tally = self.tally.lock().unwrap_or_else(PoisonError::into_inner);
        tally.phases += self.env.phases();
        tally.simulated_again += self.env.simulated_again();
    }
}

/// One path's Figure 6: rows (in job order), wall time and tally.
pub struct PathRun {
    /// The rows, in job order.
    pub rows: Vec<TrialRow>,
    /// Wall time over its quarters.
    pub wall: Duration,
    /// What its environments simulated.
    pub tally: Tally,
    /// Σ sub-steps × µs per sub-step over the phases, in seconds.
    pub work: f64,
}

impl PathRun {
    /// The physics floor: work ÷ `cores`, in seconds.
    pub fn floor(&self, cores: usize) -> f64 {
        self.work / cores as f64
    }

    /// The physics work of `phase` at `cost` µs per sub-step: its sub-steps × cost, in seconds.
    pub fn phase_work(&self, cost: &PhaseLog, phase: Phase) -> f64 {
        self.tally.phases.steps(phase) as f64 * cost.us_per_step(phase).unwrap_or(0.0) * 1e-6
    }

    /// The jobs' time outside the physics (the learning core, policies and bookkeeping): the
    /// jobs' summed wall time minus the physics work, in seconds.
    pub fn outside_physics(&self) -> f64 {
        job_time(&self.rows).as_secs_f64() - self.work
    }
}

/// The benchmark's outcome: the cost of a sub-step per phase and both paths' runs.
pub struct Fig6Bench {
    /// µs per sub-step by phase (the batting benchmark, serial, tabulated and detached runs pooled).
    pub cost: PhaseLog,
    /// The old path (pre-hit track, ball and pin attached after the hit).
    pub old: PathRun,
    /// The new path (with detachment).
    pub new: PathRun,
    /// Whether both paths' rows agree bit for bit (they must).
    pub identical: bool,
}

/// Runs the Figure 6 benchmark of `cfg` (the CLI uses the paper's): the batting benchmark for
/// the cost of each phase, then both paths in alternating quarters of the jobs.
pub fn bench_fig6(cfg: &Checked<Fig6Config>) -> Result<Fig6Bench, ExperimentError> {
    let report = bench(&cfg.scene, 2000, cfg.learning.steps).map_err(ConfigError::from)?;
    let mut cost = report.paths[1].serial.phases;
    cost += report.paths[2].serial.phases;
    let [old, new] = run_both(cfg, &cost)?;
    let identical = row_bits(&old.rows) == row_bits(&new.rows);
    Ok(Fig6Bench { cost, old, new, identical })
}

fn point(
    cfg: &Checked<Fig6Config>,
    path: SimulationPath,
    tally: &Arc<Mutex<Tally>>,
) -> Result<Point<Tallied>, ExperimentError> {
    let base = cfg.point()?;
    let (scene, tally) = (cfg.scene.clone(), Arc::clone(tally));
    Ok(Point {
        make_env: Arc::new(move || Tallied {
            env: path.environment(&scene).expect("a checked scene builds"),
            tally: Arc::clone(&tally),
        }),
        learner: base.learner,
        strategies: base.strategies,
        // The greedy rollouts of policies.csv simulate outside the tallied environments: left
        // out, so that wall time and physics work describe the same episodes.
        measurement: Measurement { rollout: None, ..base.measurement },
    })
}

/// Runs Figure 6 on both paths in alternating quarters of the jobs, pricing each path's physics
/// work at `cost` (µs per sub-step by phase).
fn run_both(cfg: &Checked<Fig6Config>, cost: &PhaseLog) -> Result<[PathRun; 2], ExperimentError> {
    let quiet = Progress::hidden();
    let tallies = [Arc::new(Mutex::new(Tally::default())), Arc::new(Mutex::new(Tally::default()))];
    let points =
        [point(cfg, SimulationPath::TABULATED, &tallies[0])?, point(cfg, SimulationPath::DETACHED, &tallies[1])?];
    let runs = alternate(2, PARTS, |p, shard| {
        run_jobs(std::slice::from_ref(&points[p]), cfg.learning.seed, cfg.learning.trials, shard, &NoStore, &quiet)
    })?;
    drop(points);
    let tallies = tallies.map(|t| std::mem::take(&mut *t.lock().unwrap_or_else(PoisonError::into_inner)));
    let mut paths = runs.into_iter().zip(tallies).map(|(run, tally)| PathRun {
        rows: run.rows,
        wall: run.wall,
        work: work(&tally.phases, cost),
        tally,
    });
    Ok([paths.next().expect("two paths"), paths.next().expect("two paths")])
}

/// Figure 6 at λ = 0 (the paper's estimator, the default) and at the project's former ridge
/// λ = 1e-3, side by side in alternating quarters of the jobs, on the configuration `cfg` with
/// only the ridge changed.
pub fn ridge_side_by_side(cfg: &Checked<Fig6Config>) -> Result<[Alternated; 2], ExperimentError> {
    let with_ridge = |ridge: f64| {
        let mut c = cfg.clone().into_inner();
        c.learning.ridge = ridge;
        Checked::new(c)
    };
    let (literal, ridged) = (with_ridge(0.0)?, with_ridge(RIDGE_COMPARED)?);
    let mut runs = alternate_protocol::<Fig6>(&[&literal, &ridged], PARTS)?.into_iter();
    Ok([runs.next().expect("two runs"), runs.next().expect("two runs")])
}

/// The ridge λ that [`ridge_side_by_side`] compares λ = 0 with (the former default).
pub const RIDGE_COMPARED: f64 = 1e-3;

/// The rows' results as bits (everything but the timing).
fn row_bits(rows: &[TrialRow]) -> Vec<Vec<u64>> {
    rows.iter()
        .map(|r| {
            let mut bits = vec![r.trial as u64, r.iteration as u64, r.log.physics_steps, r.log.reward_samples as u64];
            bits.extend(r.metrics.iter().map(|(_, x)| x).chain(r.log.criterion.iter().copied()).map(f64::to_bits));
            bits
        })
        .collect()
}

/// Σ sub-steps × µs per sub-step over the phases, in seconds.
fn work(steps: &PhaseLog, cost: &PhaseLog) -> f64 {
    Phase::ALL.iter().map(|&p| steps.steps(p) as f64 * cost.us_per_step(p).unwrap_or(0.0) * 1e-6).sum()
}
