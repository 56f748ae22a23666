//! `activepi bench`: wall time of the paper-scale experiments, measured side by side in one run
//! (docs/chain-walk.md §2, docs/batting-scene.md §3). Each experiment runs `--repeats` times on all cores; the minimum
//! and median are reported, since the machine is shared and noisy.

use activepi::experiments::config::checked::Checked;

use clap::Args;

use super::CliError;
use activepi::experiments::batting::bench::{bench_fig6, ridge_side_by_side, RIDGE_COMPARED};
use activepi::experiments::batting::fig6::Fig6Config;
use activepi::experiments::chain::fig23::{Fig23, Fig23Config};
use activepi::experiments::chain::fig4::Fig4;
use activepi::experiments::chain::fig4::Fig4Config;
use activepi::experiments::config::layers::Layers;
use activepi::experiments::results::rows::job_time;
use activepi::experiments::runs::protocol::Protocol;
use activepi::experiments::runs::timing::repeated_entry;
use activepi::experiments::standard;
use activepi::physics::phases::Phase;

/// `activepi bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Runs of each chain experiment (>= 1).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u64).range(1..=1000), allow_negative_numbers = true)]
    repeats: u64,
    /// Also run Figure 6 at paper scale on the old and the new path (a few minutes) and relate
    /// each wall time to its physics floor: Σ sub-steps × µs per sub-step by phase ÷ cores; then
    /// Figure 6 at λ = 0 and λ = 1e-3 side by side.
    #[arg(long)]
    fig6: bool,
}

/// Runs `activepi bench`.
pub fn run(args: BenchArgs) -> Result<(), CliError> {
    let cores = rayon::current_num_threads();
    let repeats = args.repeats as usize;
    println!("activepi bench: paper scale, {cores} worker threads, {repeats} repeats (min / median wall time)");
    let registry = standard::registry();
    let fig23 = Fig23Config::default();
    let t = repeated_entry(registry.named(Fig23::EXPERIMENT.name())?, &Layers::default(), repeats)?;
    println!(
        "chain fig23 (3 bases x 10 candidates x {} trials): {:8.3} s / {:8.3} s",
        fig23.learning.trials,
        t.min.as_secs_f64(),
        t.median.as_secs_f64()
    );
    let fig4 = Fig4Config::default();
    let t = repeated_entry(registry.named(Fig4::EXPERIMENT.name())?, &Layers::default(), repeats)?;
    println!(
        "chain fig4  (3 strategies x {} trials x {} iterations): {:8.3} s / {:8.3} s",
        fig4.learning.trials,
        fig4.iteration.iterations,
        t.min.as_secs_f64(),
        t.median.as_secs_f64()
    );
    if args.fig6 {
        fig6(cores)?;
    }
    Ok(())
}

/// Prints the Figure 6 part of `activepi bench` (paper scale).
fn fig6(cores: usize) -> Result<(), CliError> {
    let cfg = Checked::new(Fig6Config::default())?;
    let b = bench_fig6(&cfg)?;
    let (old_steps, new_steps) = (b.old.tally.phases, b.new.tally.phases);
    println!(
        "batting fig6 (4 strategies x {} trials x {} iterations), old path (pre-hit track) and new path (+ detachment), alternating quarters of the jobs:",
        cfg.learning.trials, cfg.iteration.iterations
    );
    println!(
        "phase                  us/sub-step  sub-steps old  sub-steps new  work old (s)  work new (s)  share of new"
    );
    for phase in Phase::ALL {
        let (o, n) = (old_steps.steps(phase), new_steps.steps(phase));
        let us = b.cost.us_per_step(phase).unwrap_or(0.0);
        let (work_old, work_new) = (b.old.phase_work(&b.cost, phase), b.new.phase_work(&b.cost, phase));
        println!(
            "{:<22} {us:>11.2}  {o:>13}  {n:>13}  {work_old:>12.2}  {work_new:>12.2}  {:>10.1} %",
            phase.name(),
            100.0 * work_new / b.new.work
        );
    }
    println!(
        "total                               {:>13}  {:>13}  {:>12.2}  {:>12.2}",
        old_steps.total_steps(),
        new_steps.total_steps(),
        b.old.work,
        b.new.work
    );
    println!(
        "  (us per sub-step: batting bench just before, serial, tabulated and detached runs pooled; \
         episodes simulated again on the new path: {})",
        b.new.tally.simulated_again
    );
    println!("{:<66}{:>12.2}  {:>12.2}", "outside the physics", b.old.outside_physics(), b.new.outside_physics());
    println!("  (the learning core, policies and bookkeeping: the jobs' time minus the physics work above)");
    println!("  physics work new / old = {:.3}", b.new.work / b.old.work);
    for (name, run) in [("old", &b.old), ("new", &b.new)] {
        let (wall, floor) = (run.wall.as_secs_f64(), run.floor(cores));
        println!(
            "  {name}: {wall:.3} s wall; floor = work / {cores} cores = {floor:.3} s; wall / floor = {:.3}",
            wall / floor
        );
    }
    println!("  wall new / old = {:.3}", b.new.wall.as_secs_f64() / b.old.wall.as_secs_f64());
    println!("  rows bit-identical on both paths: {}", if b.identical { "yes" } else { "NO" });
    let [literal, ridged] = ridge_side_by_side(&cfg)?;
    println!(
        "batting fig6 at lambda = 0 (the paper, the default) and lambda = {RIDGE_COMPARED:e}, new path, alternating quarters of the jobs:"
    );
    let (l, r) = (literal.wall.as_secs_f64(), ridged.wall.as_secs_f64());
    println!("  lambda = 0: {l:.3} s wall; lambda = {RIDGE_COMPARED:e}: {r:.3} s wall; ratio {:.3}", l / r);
    let (jl, jr) = (job_time(&literal.rows).as_secs_f64(), job_time(&ridged.rows).as_secs_f64());
    println!(
        "  time in jobs: {jl:.2} s at lambda = 0, {jr:.2} s at lambda = {RIDGE_COMPARED:e} (difference {:.2} s)",
        jl - jr
    );
    Ok(())
}
