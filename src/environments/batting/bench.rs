//! The batting benchmark (issue 3): ODE sub-steps per second, µs per sub-step and per episode,
//! and the share of wall time inside `dWorldStep`, on one thread and on all cores.

use std::time::{Duration, Instant};

use rand::Rng;
use rayon::prelude::*;

use super::{Batting, NUM_ACTIONS};
use crate::learning::environment::Environment;
use crate::learning::rng::stream;
use crate::physics::scene_config::{SceneConfig, SceneError};

/// The stream purpose word of the benchmark's random actions.
const BENCH_ACTIONS: u64 = 0xBE7C;

/// One benchmark run: totals over its episodes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BenchRun {
    /// Worker threads.
    pub threads: usize,
    /// Episodes run.
    pub episodes: usize,
    /// `dWorldStep` calls (sub-steps), flight included.
    pub substeps: u64,
    /// Wall time of the whole run.
    pub wall: Duration,
    /// Wall time of the episodes, summed over threads.
    pub episode_time: Duration,
    /// Time inside `dWorldStep`, summed over threads.
    pub step_time: Duration,
}

impl BenchRun {
    /// Sub-steps per second of wall time (all threads together).
    pub fn substeps_per_second(&self) -> f64 {
        self.substeps as f64 / self.wall.as_secs_f64()
    }
    /// µs of thread time per sub-step.
    pub fn us_per_substep(&self) -> f64 {
        self.episode_time.as_secs_f64() * 1e6 / self.substeps as f64
    }
    /// µs of thread time per episode.
    pub fn us_per_episode(&self) -> f64 {
        self.episode_time.as_secs_f64() * 1e6 / self.episodes as f64
    }
    /// Episodes per second of wall time.
    pub fn episodes_per_second(&self) -> f64 {
        self.episodes as f64 / self.wall.as_secs_f64()
    }
    /// The share of episode time spent inside `dWorldStep`.
    pub fn world_step_share(&self) -> f64 {
        self.step_time.as_secs_f64() / self.episode_time.as_secs_f64()
    }
}

/// The benchmark on one thread and on all of rayon's threads, side by side.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BenchReport {
    /// The serial run.
    pub serial: BenchRun,
    /// The parallel run.
    pub parallel: BenchRun,
}

/// One rewarded episode of `steps` uniformly random actions (episode seed `index`): its
/// sub-steps, wall time and time inside `dWorldStep`.
fn timed_episode(config: &SceneConfig, index: u64, steps: usize) -> (u64, Duration, Duration) {
    let start = Instant::now();
    let mut env = Batting::new(config.clone()).expect("validated by bench");
    env.enable_step_timing();
    let mut actions = stream(BENCH_ACTIONS, &[index]);
    env.reset(index, true);
    for _ in 0..steps {
        env.step(actions.random_range(0..NUM_ACTIONS));
    }
    env.settle_rewards(&mut vec![0.0; steps]);
    (env.physics_steps(), start.elapsed(), env.step_time().unwrap_or_default())
}

fn total(threads: usize, episodes: usize, wall: Duration, parts: Vec<(u64, Duration, Duration)>) -> BenchRun {
    BenchRun {
        threads,
        episodes,
        substeps: parts.iter().map(|p| p.0).sum(),
        wall,
        episode_time: parts.iter().map(|p| p.1).sum(),
        step_time: parts.iter().map(|p| p.2).sum(),
    }
}

/// Runs `episodes` rewarded episodes of `steps` random actions on `config`, first serially, then
/// on all rayon threads.
pub fn bench(config: &SceneConfig, episodes: usize, steps: usize) -> Result<BenchReport, SceneError> {
    config.validate()?;
    let start = Instant::now();
    let parts: Vec<_> = (0..episodes as u64).map(|i| timed_episode(config, i, steps)).collect();
    let serial = total(1, episodes, start.elapsed(), parts);
    let start = Instant::now();
    let parts: Vec<_> = (0..episodes as u64).into_par_iter().map(|i| timed_episode(config, i, steps)).collect();
    let parallel = total(rayon::current_num_threads(), episodes, start.elapsed(), parts);
    Ok(BenchReport { serial, parallel })
}
