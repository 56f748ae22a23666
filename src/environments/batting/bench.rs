//! The batting benchmark: ODE sub-steps per second, µs per sub-step and per
//! episode, the share of wall time inside `dWorldStep`, and µs per sub-step of each [`Phase`], on
//! one thread and on all cores, for the full simulation, the pre-hit track and the track with
//! detachment side by side. All three run the same episodes (Figure 6's mix: 5 of every 8
//! reward-free) in alternating blocks, so a change in the machine's load affects them alike, and
//! their results are compared bit for bit.

use std::time::{Duration, Instant};

use rand::Rng;
use rayon::prelude::*;

use super::{Batting, PostHit, PreHit, NUM_ACTIONS};
use crate::learning::environment::Environment;
use crate::learning::rng::stream;
use crate::physics::phases::PhaseLog;
use crate::physics::scene::{PreHitTrack, TrackError};
use crate::physics::scene_config::{SceneConfig, SceneError};

/// The stream purpose word of the benchmark's random actions.
const BENCH_ACTIONS: u64 = 0xBE7C;

/// Episodes per block; the paths alternate block by block.
const BLOCK: usize = 100;

/// Of every [`MIX`] benchmark episodes, the first [`REWARD_FREE`] are reward-free (Figure 6 runs
/// 1,200 reward-free and 720 rewarded episodes per trial).
const MIX: u64 = 8;
const REWARD_FREE: u64 = 5;

/// A way to simulate an episode.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SimulationPath {
    /// Before the first touch.
    pub pre_hit: PreHit,
    /// After the first hit.
    pub post_hit: PostHit,
}

impl SimulationPath {
    /// docs/batting-scene.md §3.1 as built.
    pub const SIMULATED: SimulationPath = SimulationPath { pre_hit: PreHit::Simulated, post_hit: PostHit::Attached };
    /// The pre-hit track, ball and pin attached after the hit.
    pub const TABULATED: SimulationPath = SimulationPath { pre_hit: PreHit::Tabulated, post_hit: PostHit::Attached };
    /// The pre-hit track and detachment, the default.
    pub const DETACHED: SimulationPath = SimulationPath { pre_hit: PreHit::Tabulated, post_hit: PostHit::Detached };

    /// Its name in reports.
    pub fn name(&self) -> &'static str {
        match (self.pre_hit, self.post_hit) {
            (PreHit::Simulated, PostHit::Attached) => "simulated",
            (PreHit::Tabulated, PostHit::Attached) => "tabulated",
            (PreHit::Tabulated, PostHit::Detached) => "detached",
            (PreHit::Simulated, PostHit::Detached) => "simulated+detached",
        }
    }

    /// A batting environment on `config` that simulates this way.
    pub fn environment(&self, config: &SceneConfig) -> Result<Batting, SceneError> {
        Batting::with_paths(config.clone(), self.pre_hit, self.post_hit)
    }
}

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
    /// Sub-steps and their time per phase, summed over threads.
    pub phases: PhaseLog,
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

/// One path's runs on one thread and on all of rayon's threads.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathRuns {
    /// The path the episodes used (its pre-hit part `Simulated` when the configuration has no
    /// exact track).
    pub path: SimulationPath,
    /// The serial run.
    pub serial: BenchRun,
    /// The parallel run.
    pub parallel: BenchRun,
}

/// The benchmark of the three paths, side by side.
#[derive(Clone, Debug, PartialEq)]
pub struct BenchReport {
    /// [`SimulationPath::SIMULATED`], [`SimulationPath::TABULATED`] and [`SimulationPath::DETACHED`], in that order.
    pub paths: [PathRuns; 3],
    /// Whether every episode's states, rewards, hit and `dWorldStep` count agreed bit for bit.
    pub identical: bool,
    /// `dWorldStep` calls and wall time of building the configuration's track (once per process).
    pub track_build: Option<(u64, Duration)>,
}

/// What one benchmark episode did: sub-steps, wall time, time inside `dWorldStep`, phases, and
/// its results as bits (states, rewards, hit sub-step).
struct EpisodeRun {
    substeps: u64,
    time: Duration,
    step_time: Duration,
    phases: PhaseLog,
    results: Vec<u64>,
}

/// One episode of `steps` uniformly random actions (episode seed `index`; reward-free for
/// [`REWARD_FREE`] of every [`MIX`] indices).
fn timed_episode(config: &SceneConfig, path: SimulationPath, index: u64, steps: usize) -> EpisodeRun {
    let start = Instant::now();
    let mut env = path.environment(config).expect("validated by bench");
    env.enable_step_timing();
    let rewarded = index % MIX >= REWARD_FREE;
    let mut actions = stream(BENCH_ACTIONS, &[index]);
    let mut results: Vec<u64> = env.reset(index, rewarded).0.map(f64::to_bits).to_vec();
    for _ in 0..steps {
        results.extend(env.step(actions.random_range(0..NUM_ACTIONS)).state.0.map(f64::to_bits));
    }
    let mut rewards = vec![0.0; steps];
    if rewarded {
        env.settle_rewards(&mut rewards);
    }
    results.extend(rewards.iter().map(|r| r.to_bits()));
    results.push(env.first_hit().map_or(0, |h| u64::from(h.substep)));
    let time = start.elapsed();
    EpisodeRun {
        substeps: env.physics_steps(),
        time,
        step_time: env.step_time().unwrap_or_default(),
        phases: env.phases(),
        results,
    }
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
        phases: parts.iter().fold(PhaseLog::default(), |mut log, p| {
            log += p.phases;
            log
        }),
    }
}

/// The paths the benchmark compares, in [`BenchReport::paths`] order.
const PATHS: [SimulationPath; 3] = [SimulationPath::SIMULATED, SimulationPath::TABULATED, SimulationPath::DETACHED];

/// Runs episodes `0..episodes` for every path in alternating blocks of [`BLOCK`], serially or on
/// all rayon threads; returns each path's run and its episodes.
fn run_all(config: &SceneConfig, episodes: usize, steps: usize, parallel: bool) -> Vec<(BenchRun, Vec<EpisodeRun>)> {
    let mut walls = [Duration::ZERO; 3];
    let mut runs: [Vec<EpisodeRun>; 3] = std::array::from_fn(|_| Vec::with_capacity(episodes));
    for block in (0..episodes).step_by(BLOCK) {
        let indices = block as u64..(block + BLOCK).min(episodes) as u64;
        for (p, &path) in PATHS.iter().enumerate() {
            let start = Instant::now();
            let one = |i| timed_episode(config, path, i, steps);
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
    runs.into_iter().zip(walls).map(|(parts, wall)| (total(threads, wall, &parts), parts)).collect()
}

/// Whether every path's episodes agree with the first path's bit for bit.
fn same_results(runs: &[(BenchRun, Vec<EpisodeRun>)]) -> bool {
    let (_, first) = &runs[0];
    runs[1..]
        .iter()
        .all(|(_, other)| first.iter().zip(other).all(|(x, y)| x.results == y.results && x.substeps == y.substeps))
}

/// Builds `config`'s pre-hit track once, timed (`None` when it has no exact track).
fn time_track_build(config: &SceneConfig) -> Result<Option<(u64, Duration)>, SceneError> {
    let start = Instant::now();
    match PreHitTrack::new(config) {
        Ok(track) => Ok(Some((track.world_steps(), start.elapsed()))),
        Err(TrackError::InexactRestore { .. } | TrackError::QuickStep) => Ok(None),
        Err(TrackError::Scene(e)) => Err(e),
    }
}

/// Runs `episodes` episodes of `steps` random actions on `config` on each path, first serially,
/// then on all rayon threads, and checks that all agree.
pub fn bench(config: &SceneConfig, episodes: usize, steps: usize) -> Result<BenchReport, SceneError> {
    config.validate()?;
    let track_build = time_track_build(config)?;
    let effective = Batting::new(config.clone())?.pre_hit();
    let serial = run_all(config, episodes, steps, false);
    let parallel = run_all(config, episodes, steps, true);
    let identical = same_results(&serial) && same_results(&parallel);
    let paths = std::array::from_fn(|p| {
        let path = match PATHS[p].pre_hit {
            PreHit::Tabulated => SimulationPath { pre_hit: effective, ..PATHS[p] },
            PreHit::Simulated => PATHS[p],
        };
        PathRuns { path, serial: serial[p].0, parallel: parallel[p].0 }
    });
    Ok(BenchReport { paths, identical, track_build })
}
