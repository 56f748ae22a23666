//! `activepi bench`: wall time of the paper-scale experiments, measured side by side in one run
//! (docs/chain-walk.md §2, docs/batting-scene.md §3). Each experiment runs `--repeats` times on all cores; the minimum
//! and median are reported, since the machine is shared and noisy.

use std::time::{Duration, Instant};

use clap::Args;

use super::CliError;
use crate::experiments::chain_fig23::{self, Fig23Config};
use crate::experiments::chain_fig4::{self, Fig4Config};
use crate::report::progress::Progress;

/// `activepi bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Runs of each chain experiment (>= 1).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u64).range(1..=1000), allow_negative_numbers = true)]
    repeats: u64,
    /// Also run Figure 6 at paper scale on the old and the new path (a few minutes) and relate
    /// each wall time to its physics floor: Σ sub-steps × µs per sub-step by phase ÷ cores.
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
    println!(
        "chain fig23 (3 bases x 10 candidates x {} trials): {:8.3} s / {:8.3} s",
        fig23.learning.trials,
        min.as_secs_f64(),
        median.as_secs_f64()
    );
    let fig4 = Fig4Config::default();
    let (min, median) = timed(args.repeats, || {
        chain_fig4::run(&fig4, &quiet);
    });
    println!(
        "chain fig4  (3 strategies x {} trials x {} iterations): {:8.3} s / {:8.3} s",
        fig4.learning.trials,
        fig4.iteration.iterations,
        min.as_secs_f64(),
        median.as_secs_f64()
    );
    if args.fig6 {
        super::bench_fig6::run(cores)?;
    }
    Ok(())
}
