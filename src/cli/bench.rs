//! `activepi bench`: wall time of the paper-scale experiments, measured side by side in one run
//! (docs/chain-walk.md §2, docs/batting-scene.md §3; issues 2 and 4). Each experiment runs `--repeats` times on all cores; the minimum
//! and median are reported, since the machine is shared and noisy.

use std::time::{Duration, Instant};

use clap::Args;

use super::CliError;
use crate::environments::batting::bench as physics_bench;
use std::sync::Arc;

use crate::environments::batting::Batting;
use crate::experiments::api_runner::{run_jobs, NoStore, Point, Shard};
use crate::experiments::batting_fig6::Fig6Config;
use crate::experiments::chain_fig23::{self, Fig23Config};
use crate::experiments::chain_fig4::{self, Fig4Config};
use crate::report::progress::Progress;

/// `activepi bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Runs of each chain experiment (>= 1).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u64).range(1..=1000), allow_negative_numbers = true)]
    repeats: u64,
    /// Also run Figure 6 at paper scale once (about a minute or more) and relate its wall time
    /// to the physics floor: ODE steps × the single-step cost measured just before ÷ cores.
    #[arg(long)]
    fig6: bool,
}

fn timed(repeats: u64, mut job: impl FnMut()) -> (Duration, Duration) {
    let mut times: Vec<Duration> = (0..repeats)
        .map(|_| {
            let t = Instant::now();
            job();
            t.elapsed()
        })
        .collect();
    times.sort();
    (times[0], times[times.len() / 2])
}

/// Runs `activepi bench`.
pub fn run(args: BenchArgs) -> Result<(), CliError> {
    let quiet = Progress::hidden();
    let cores = rayon::current_num_threads();
    println!("activepi bench: paper scale, {cores} worker threads, {} repeats (min / median wall time)", args.repeats);
    let fig23 = Fig23Config::default();
    let (min, median) = timed(args.repeats, || {
        chain_fig23::run(&fig23, &quiet);
    });
    println!("chain fig23 (3 bases x 10 candidates x {} trials): {:8.3} s / {:8.3} s", fig23.trials, min.as_secs_f64(), median.as_secs_f64());
    let fig4 = Fig4Config::default();
    let (min, median) = timed(args.repeats, || {
        chain_fig4::run(&fig4, &quiet);
    });
    println!("chain fig4  (3 strategies x {} trials x {} iterations): {:8.3} s / {:8.3} s", fig4.trials, fig4.iterations, min.as_secs_f64(), median.as_secs_f64());
    if args.fig6 {
        let cfg = Fig6Config::default();
        let floor = physics_bench(&cfg.scene, 2000, cfg.steps).map_err(|e| CliError::Invalid(e.to_string()))?;
        let step_cost = floor.tabulated.serial.wall.as_secs_f64() / floor.tabulated.serial.substeps as f64;
        let scene = cfg.scene.clone();
        let point = Point {
            make_env: Arc::new(move || {
                let mut env = Batting::new(scene.clone()).expect("the default scene is valid");
                env.enable_step_timing();
                env
            }),
            ..cfg.point()
        };
        let t = Instant::now();
        let rows = run_jobs(&[point], cfg.seed, cfg.trials, Shard::ALL, &NoStore, &quiet).expect("a store that keeps nothing never fails");
        let wall = t.elapsed().as_secs_f64();
        let last: Vec<_> = rows.iter().filter(|r| r.iteration == cfg.iterations).collect();
        let steps: u64 = last.iter().map(|r| r.physics_steps).sum();
        let in_step: f64 = last.iter().map(|r| r.physics_time.as_secs_f64()).sum();
        let physics_floor = steps as f64 * step_cost / cores as f64;
        println!("batting fig6 (4 strategies x {} trials x {} iterations): {wall:.3} s wall", cfg.trials, cfg.iterations);
        println!("  ODE steps: {steps}; {:.3} us per step of the run's own dWorldStep time", 1e6 * in_step / steps as f64);
        println!(
            "  share of wall time inside dWorldStep: {:.1} % ({in_step:.1} s over {cores} threads)",
            100.0 * in_step / (wall * cores as f64)
        );
        println!(
            "  single-step cost measured just before: {:.3} us (serial, random-action episodes); physics floor = steps x cost / cores = {physics_floor:.3} s; wall / floor = {:.3}",
            step_cost * 1e6,
            wall / physics_floor
        );
    }
    Ok(())
}
