//! `activepi bench --fig6`: paper-scale Figure 6 on the old path (pre-hit track, ball and pin
//! attached after the hit) and the new one (with detachment), side by side in one run.
//! The two run in alternating quarters of the jobs, so a change in the machine's load affects
//! both alike; their rows must agree bit for bit. The physics work of each is Σ over phases of its
//! sub-steps × the µs per sub-step of that phase measured by the batting benchmark just before;
//! the floor is that work ÷ cores.

use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use super::CliError;
use crate::environments::batting::{bench, Batting, BattingState, Path};
use crate::experiments::api_runner::{run_jobs, Measurement, NoStore, Point, Shard, TrialRow};
use crate::experiments::batting_fig6::Fig6Config;
use crate::learning::environment::{Environment, Step};
use crate::physics::phases::{Phase, PhaseLog};
use crate::report::progress::Progress;

/// Quarters of the jobs the two paths alternate over.
const PARTS: usize = 4;

/// What the environments of one path did: phases and episodes simulated again.
#[derive(Default)]
struct Tally {
    phases: PhaseLog,
    simulated_again: u64,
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
    fn physics_time(&self) -> Duration {
        self.env.physics_time()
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
struct PathRun {
    rows: Vec<TrialRow>,
    wall: Duration,
    tally: Tally,
}

fn point(cfg: &Fig6Config, path: Path, tally: &Arc<Mutex<Tally>>) -> Point<Tallied> {
    let base = cfg.point();
    let (scene, tally) = (cfg.scene.clone(), Arc::clone(tally));
    Point {
        make_env: Arc::new(move || Tallied {
            env: path.environment(&scene).expect("the default scene is valid"),
            tally: Arc::clone(&tally),
        }),
        basis: base.basis,
        initial: base.initial,
        params: base.params,
        strategies: base.strategies,
        // The greedy rollouts of policies.csv simulate outside the tallied environments: left
        // out, so that wall time and physics work describe the same episodes.
        measurement: Measurement { rollout: None, ..base.measurement },
    }
}

/// Runs Figure 6 on both paths in alternating quarters of the jobs.
fn run_both(cfg: &Fig6Config) -> [PathRun; 2] {
    let quiet = Progress::hidden();
    let tallies = [Arc::new(Mutex::new(Tally::default())), Arc::new(Mutex::new(Tally::default()))];
    let points = [point(cfg, Path::TABULATED, &tallies[0]), point(cfg, Path::DETACHED, &tallies[1])];
    let mut rows: [Vec<Vec<TrialRow>>; 2] = [Vec::new(), Vec::new()];
    let mut walls = [Duration::ZERO; 2];
    for index in 1..=PARTS {
        let shard = Shard { index, count: PARTS };
        for (p, point) in points.iter().enumerate() {
            let start = Instant::now();
            let part =
                run_jobs(std::slice::from_ref(point), cfg.learning.seed, cfg.learning.trials, shard, &NoStore, &quiet);
            rows[p].push(part.expect("a store that keeps nothing never fails"));
            walls[p] += start.elapsed();
        }
    }
    drop(points);
    let [a, b] = rows;
    let [ta, tb] = tallies.map(|t| std::mem::take(&mut *t.lock().unwrap_or_else(PoisonError::into_inner)));
    [
        PathRun { rows: a.into_iter().flatten().collect(), wall: walls[0], tally: ta },
        PathRun { rows: b.into_iter().flatten().collect(), wall: walls[1], tally: tb },
    ]
}

/// The rows' results as bits (everything but the timing).
fn row_bits(rows: &[TrialRow]) -> Vec<Vec<u64>> {
    rows.iter()
        .map(|r| {
            let mut bits = vec![r.trial as u64, r.iteration as u64, r.physics_steps, r.reward_samples as u64];
            bits.extend(r.metrics.iter().chain(&r.criterion).map(|x| x.to_bits()));
            bits
        })
        .collect()
}

/// Σ sub-steps × µs per sub-step over the phases, in seconds.
fn work(steps: &PhaseLog, cost: &PhaseLog) -> f64 {
    Phase::ALL.iter().map(|&p| steps.steps(p) as f64 * cost.us_per_step(p).unwrap_or(0.0) * 1e-6).sum()
}

/// Runs the Figure 6 part of `activepi bench`.
pub fn run(cores: usize) -> Result<(), CliError> {
    let cfg = Fig6Config::default();
    let report = bench(&cfg.scene, 2000, cfg.learning.steps).map_err(|e| CliError::Invalid(e.to_string()))?;
    let mut cost = report.paths[1].serial.phases;
    cost += report.paths[2].serial.phases;
    let [old, new] = run_both(&cfg);
    let identical = row_bits(&old.rows) == row_bits(&new.rows);
    let (old_steps, new_steps) = (old.tally.phases, new.tally.phases);
    let (old_work, new_work) = (work(&old_steps, &cost), work(&new_steps, &cost));
    println!(
        "batting fig6 (4 strategies x {} trials x {} iterations), old path (pre-hit track) and new path (+ detachment), alternating quarters of the jobs:",
        cfg.learning.trials, cfg.iteration.iterations
    );
    println!(
        "phase                  us/sub-step  sub-steps old  sub-steps new  work old (s)  work new (s)  share of new"
    );
    for phase in Phase::ALL {
        let (o, n) = (old_steps.steps(phase), new_steps.steps(phase));
        let us = cost.us_per_step(phase).unwrap_or(0.0);
        println!(
            "{:<22} {us:>11.2}  {o:>13}  {n:>13}  {:>12.2}  {:>12.2}  {:>10.1} %",
            phase.name(),
            o as f64 * us * 1e-6,
            n as f64 * us * 1e-6,
            100.0 * n as f64 * us * 1e-6 / new_work
        );
    }
    println!(
        "total                               {:>13}  {:>13}  {old_work:>12.2}  {new_work:>12.2}",
        old_steps.total_steps(),
        new_steps.total_steps()
    );
    println!(
        "  (us per sub-step: batting bench just before, serial, tabulated and detached runs pooled; \
         episodes simulated again on the new path: {})",
        new.tally.simulated_again
    );
    println!("  physics work new / old = {:.3}", new_work / old_work);
    for (name, run, w) in [("old", &old, old_work), ("new", &new, new_work)] {
        let wall = run.wall.as_secs_f64();
        let floor = w / cores as f64;
        println!(
            "  {name}: {wall:.3} s wall; floor = work / {cores} cores = {floor:.3} s; wall / floor = {:.3}",
            wall / floor
        );
    }
    println!("  wall new / old = {:.3}", new.wall.as_secs_f64() / old.wall.as_secs_f64());
    println!("  rows bit-identical on both paths: {}", if identical { "yes" } else { "NO" });
    Ok(())
}
