//! The batting benchmark (issues 3 and 4): ODE sub-steps per second, µs per sub-step and per
//! episode, and the share of wall time inside `dWorldStep`, on one thread and on all cores, for
//! both pre-hit simulations side by side. The two run the same episodes in alternating blocks, so
//! a change in the machine's load affects both alike, and their results are compared bit for bit.

use std::time::{Duration, Instant};

use rand::Rng;
use rayon::prelude::*;

use super::{Batting, PreHit, NUM_ACTIONS};
use crate::learning::environment::Environment;
use crate::learning::rng::stream;
use crate::physics::scene::{PreHitTrack, TrackError};
use crate::physics::scene_config::{SceneConfig, SceneError};

/// The stream purpose word of the benchmark's random actions.
const BENCH_ACTIONS: u64 = 0xBE7C;

/// Episodes per block; the pre-hit simulations alternate block by block.
const BLOCK: usize = 100;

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

/// One pre-hit simulation's runs on one thread and on all of rayon's threads.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathRuns {
    /// The pre-hit simulation the episodes used.
    pub pre_hit: PreHit,
    /// The serial run.
    pub serial: BenchRun,
    /// The parallel run.
    pub parallel: BenchRun,
}

/// The benchmark of both pre-hit simulations, side by side.
#[derive(Clone, Debug, PartialEq)]
pub struct BenchReport {
    /// Ball and pin simulated from the first sub-step (docs/batting-scene.md §3.1 as built).
    pub simulated: PathRuns,
    /// Ball and pin on the pre-hit track (`Simulated` too when the configuration has no exact track).
    pub tabulated: PathRuns,
    /// Whether every episode's states, rewards, hit and `dWorldStep` count agreed bit for bit.
    pub identical: bool,
    /// `dWorldStep` calls and wall time of building the configuration's track (once per process).
    pub track_build: Option<(u64, Duration)>,
}

/// What one benchmark episode did: sub-steps, wall time, time inside `dWorldStep`, and its
/// results as bits (states, rewards, hit sub-step).
struct EpisodeRun {
    substeps: u64,
    time: Duration,
    step_time: Duration,
    results: Vec<u64>,
}

/// One rewarded episode of `steps` uniformly random actions (episode seed `index`).
fn timed_episode(config: &SceneConfig, pre_hit: PreHit, index: u64, steps: usize) -> EpisodeRun {
    let start = Instant::now();
    let mut env = Batting::with_pre_hit(config.clone(), pre_hit).expect("validated by bench");
    env.enable_step_timing();
    let mut actions = stream(BENCH_ACTIONS, &[index]);
    let mut results: Vec<u64> = env.reset(index, true).0.map(f64::to_bits).to_vec();
    for _ in 0..steps {
        results.extend(env.step(actions.random_range(0..NUM_ACTIONS)).state.0.map(f64::to_bits));
    }
    let mut rewards = vec![0.0; steps];
    env.settle_rewards(&mut rewards);
    results.extend(rewards.iter().map(|r| r.to_bits()));
    results.push(env.first_hit().map_or(0, |h| u64::from(h.substep)));
    let time = start.elapsed();
    EpisodeRun { substeps: env.physics_steps(), time, step_time: env.step_time().unwrap_or_default(), results }
}

/// Totals of one run.
fn total(threads: usize, wall: Duration, parts: &[EpisodeRun]) -> BenchRun {
    BenchRun {
        threads,
        episodes: parts.len(),
        substeps: parts.iter().map(|p| p.substeps).sum(),
        wall,
        episode_time: parts.iter().map(|p| p.time).sum(),
        step_time: parts.iter().map(|p| p.step_time).sum(),
    }
}

/// Runs episodes `0..episodes` for both pre-hit simulations in alternating blocks of [`BLOCK`],
/// serially or on all rayon threads; returns each simulation's run and its episodes.
fn run_both(
    config: &SceneConfig,
    episodes: usize,
    steps: usize,
    parallel: bool,
) -> [(BenchRun, Vec<EpisodeRun>); 2] {
    let paths = [PreHit::Simulated, PreHit::Tabulated];
    let mut walls = [Duration::ZERO; 2];
    let mut runs: [Vec<EpisodeRun>; 2] = [Vec::with_capacity(episodes), Vec::with_capacity(episodes)];
    for block in (0..episodes).step_by(BLOCK) {
        let indices = block as u64..(block + BLOCK).min(episodes) as u64;
        for (p, &pre_hit) in paths.iter().enumerate() {
            let start = Instant::now();
            let one = |i| timed_episode(config, pre_hit, i, steps);
            let parts: Vec<EpisodeRun> = if parallel {
                indices.clone().into_par_iter().map(one).collect()
            } else {
                indices.clone().map(one).collect()
            };
            walls[p] += start.elapsed();
            runs[p].extend(parts);
        }
    }
    let threads = if parallel { rayon::current_num_threads() } else { 1 };
    let [simulated, tabulated] = runs;
    [(total(threads, walls[0], &simulated), simulated), (total(threads, walls[1], &tabulated), tabulated)]
}

fn same_results(a: &[EpisodeRun], b: &[EpisodeRun]) -> bool {
    a.iter().zip(b).all(|(x, y)| x.results == y.results && x.substeps == y.substeps)
}

/// Builds `config`'s pre-hit track once, timed (`None` when it has no exact track).
fn time_track_build(config: &SceneConfig) -> Result<Option<(u64, Duration)>, SceneError> {
    let start = Instant::now();
    match PreHitTrack::new(config) {
        Ok(track) => Ok(Some((track.world_steps(), start.elapsed()))),
        Err(TrackError::InexactRestore { .. }) => Ok(None),
        Err(TrackError::Scene(e)) => Err(e),
    }
}

/// Runs `episodes` rewarded episodes of `steps` random actions on `config` with each pre-hit
/// simulation, first serially, then on all rayon threads, and checks that both agree.
pub fn bench(config: &SceneConfig, episodes: usize, steps: usize) -> Result<BenchReport, SceneError> {
    config.validate()?;
    let track_build = time_track_build(config)?;
    let effective = Batting::new(config.clone())?.pre_hit();
    let [(sim_serial, a), (tab_serial, b)] = run_both(config, episodes, steps, false);
    let mut identical = same_results(&a, &b);
    let [(sim_parallel, a), (tab_parallel, b)] = run_both(config, episodes, steps, true);
    identical &= same_results(&a, &b);
    Ok(BenchReport {
        simulated: PathRuns { pre_hit: PreHit::Simulated, serial: sim_serial, parallel: sim_parallel },
        tabulated: PathRuns { pre_hit: effective, serial: tab_serial, parallel: tab_parallel },
        identical,
        track_build,
    })
}
