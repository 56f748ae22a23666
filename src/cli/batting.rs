//! `activepi batting …`: replay one batting episode (`simulate`) and benchmark the ODE scene
//! (`bench`) (docs/batting-scene.md §3, §3.1).

use std::path::{Path, PathBuf};

use clap::{Args, Subcommand};
use serde_json::json;

use super::flags::lists_keys;
use super::CliError;
use activepi::environments::batting::{
    bench, ceiling, parse_paper_actions, replay, BenchReport, BenchRun, Noise, Replay, EPISODE_STEPS, MAX_CEILING_STEPS,
};
use activepi::experiments::runs::pool::in_pool;
use activepi::physics::phases::Phase;
use activepi::physics::scene_config::SceneConfig;
use activepi::report::files::write_atomic;
use activepi::report::swing::swing_svg;

/// The most episodes `batting bench` runs.
const MAX_BENCH_EPISODES: usize = 10_000_000;

/// The batting subcommands.
#[derive(Debug, Subcommand)]
pub enum BattingCommand {
    /// Replay one episode of 12 actions on the canonical scene (docs/batting-scene.md §3.1).
    Simulate(SimulateArgs),
    /// ODE sub-steps per second, µs per sub-step and per episode, and the share of time inside
    /// dWorldStep, on one thread and on all cores, with ball and pin simulated and tabulated
    /// before the first touch, side by side.
    Bench(BenchArgs),
    /// Figure 6: active policy iteration against the fixed sampling policies k = 1, 2, 3.
    Fig6(super::batting_runs::Fig6Args),
    /// A parameter sweep: Figure 6's strategies on the cartesian grid of `--set
    /// KEY=V1,V2,...` over any numeric key of its configuration.
    Sweep(super::batting_runs::SweepArgs),
    /// The ceiling: searches all 2^N open-loop action sequences with no noise and prints the best
    /// ones with their hit step and carry.
    Ceiling(CeilingArgs),
}

/// `activepi batting ceiling`.
#[derive(Debug, Args)]
pub struct CeilingArgs {
    /// N, decision steps per sequence (1 to 20; 2^N sequences are simulated).
    #[arg(long, short = 'N', default_value_t = EPISODE_STEPS, allow_negative_numbers = true)]
    steps: usize,
    /// How many of the best sequences to print (>= 1).
    #[arg(long, default_value_t = 10, allow_negative_numbers = true)]
    top: usize,
    /// Sets a scene parameter (repeatable), as for `simulate`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Print the best sequences as JSON.
    #[arg(long)]
    json: bool,
    /// Worker threads, 1 to 1024 (default: all cores).
    #[arg(long, value_parser = super::output::parse_threads, allow_negative_numbers = true)]
    threads: Option<u64>,
}

/// `activepi batting simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// 12 comma-separated actions, each 1 (a1 = (50, −35) N·m) or 2 (a2 = (−50, 10) N·m);
    /// required unless `--set list` asks for the keys.
    #[arg(long)]
    actions: Option<String>,
    /// Torque noise δ: `zero`, a seed (u64, the episode stream of that seed), or a file of
    /// 12 lines `δ1 δ2`.
    #[arg(long, default_value = "zero", allow_hyphen_values = true)]
    noise: String,
    /// Sets a scene parameter (repeatable); `--set list` prints the keys.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Print every decision step, the hit, the landing and the carry as JSON.
    #[arg(long)]
    json: bool,
    /// Write a top view of the swing to this SVG file.
    #[arg(long, value_name = "FILE")]
    svg: Option<PathBuf>,
}

/// `activepi batting bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Episodes per run (each run: serial, then all cores), 1 to 10^7.
    #[arg(long, default_value_t = 2000, allow_negative_numbers = true)]
    episodes: usize,
    /// Sets a scene parameter (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
}

/// Runs one batting subcommand.
pub fn run(command: BattingCommand) -> Result<(), CliError> {
    match command {
        BattingCommand::Simulate(args) => simulate(&args),
        BattingCommand::Bench(args) => run_bench(&args),
        BattingCommand::Fig6(args) => super::batting_runs::fig6(args),
        BattingCommand::Sweep(args) => super::batting_runs::sweep(args),
        BattingCommand::Ceiling(args) => run_ceiling(&args),
    }
}

/// The default scene with every `KEY=VALUE` of `--set` applied, validated (docs/batting-scene.md §3.1).
pub fn scene_config(sets: &[String]) -> Result<SceneConfig, CliError> {
    apply_sets(SceneConfig::default(), sets)
}

/// `config` with every `KEY=VALUE` of `--set` applied, validated (docs/batting-scene.md §3.1); keys may carry
/// the `scene.` prefix that a run's `config.toml` gives them.
pub fn apply_sets(mut config: SceneConfig, sets: &[String]) -> Result<SceneConfig, CliError> {
    for kv in sets {
        let (key, value) = activepi::keys::split_assignment(kv).ok_or_else(|| {
            CliError::Invalid(format!(
                "--set {kv:?}: expected KEY=VALUE with KEY one of {}",
                SceneConfig::keys().join(", ")
            ))
        })?;
        config.set_given(key, value).map_err(|e| CliError::Invalid(format!("--set {kv}: {e}")))?;
    }
    config.validate().map_err(|e| CliError::Invalid(format!("--set: {e}")))?;
    Ok(config)
}

/// Parses `--actions`: 12 paper action numbers (1 or 2) into action indices (0 or 1).
fn parse_actions(text: &str) -> Result<Vec<usize>, CliError> {
    parse_paper_actions(text).map_err(|e| CliError::Invalid(format!("--actions: {e}")))
}

/// Parses `--noise`: `zero`, a seed, or a file of 12 lines `δ1 δ2`.
fn parse_noise(text: &str) -> Result<Noise, CliError> {
    Noise::parse(text).map_err(|e| CliError::Invalid(format!("--noise {e}")))
}

fn simulate(args: &SimulateArgs) -> Result<(), CliError> {
    if lists_keys(&args.set, SceneConfig::keys) {
        return Ok(());
    }
    let text = args.actions.as_deref().ok_or_else(|| {
        CliError::Invalid(format!(
            "--actions: required: {EPISODE_STEPS} comma-separated actions, each 1 or 2 (e.g. 2,2,2,2,1,1,1,1,1,1,1,1)"
        ))
    })?;
    let actions = parse_actions(text)?;
    let noise = parse_noise(&args.noise)?;
    let config = scene_config(&args.set)?;
    if let Some(svg) = &args.svg {
        let dir = parent_dir(svg);
        if !dir.is_dir() {
            return Err(CliError::Invalid(format!(
                "--svg {}: the directory {} does not exist",
                svg.display(),
                dir.display()
            )));
        }
    }
    let r = replay(&config, &actions, &noise).map_err(|e| CliError::Invalid(e.to_string()))?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&r.json()).expect("JSON of numbers"));
    } else {
        print_summary(&r);
    }
    if let Some(svg) = &args.svg {
        let picture = swing_svg(&r, &config, text);
        write_atomic(svg, picture.as_bytes())
            .map_err(|e| CliError::Failed(format!("cannot write {} ({e})", svg.display())))?;
    }
    Ok(())
}

fn print_summary(r: &Replay) {
    match r.hit {
        None => println!("no hit: the arm never touched the ball (carry 0)"),
        Some(hit) => {
            println!("first hit at decision step {} (sub-step {})", hit.decision_step, hit.substep);
            match r.landing {
                Some(p) => println!("landed at ({:.3}, {:.3}) m", p.x, p.y),
                None => println!("no landing within the flight cap"),
            }
            println!("carry {:.3} m", r.carry);
        }
    }
    println!("{} ODE steps", r.physics_steps);
}

fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

fn run_bench(args: &BenchArgs) -> Result<(), CliError> {
    if lists_keys(&args.set, SceneConfig::keys) {
        return Ok(());
    }
    if !(1..=MAX_BENCH_EPISODES).contains(&args.episodes) {
        return Err(CliError::Invalid(format!("--episodes {}: allowed 1 to {MAX_BENCH_EPISODES}", args.episodes)));
    }
    let config = scene_config(&args.set)?;
    let report = bench(&config, args.episodes, EPISODE_STEPS).map_err(|e| CliError::Invalid(e.to_string()))?;
    println!(
        "batting bench: {} episodes (5 of every 8 reward-free) x {EPISODE_STEPS} random actions per run and path \
         (alternating blocks), dWorldStep dt = {} s",
        args.episodes, config.step.dt
    );
    match report.track_build {
        Some((steps, time)) => println!(
            "pre-hit track: {steps} dWorldStep, {:.0} us to build (once per configuration and process)",
            time.as_secs_f64() * 1e6
        ),
        None => println!("pre-hit track: not exact for this configuration, both runs simulate"),
    }
    println!("path        threads  sub-steps/s  us/sub-step  us/episode  episodes/s  in dWorldStep  wall/dWorldStep");
    for paths in &report.paths {
        for run in [&paths.serial, &paths.parallel] {
            print_run(paths.path.name(), run);
        }
    }
    let [sim, tab, det] = &report.paths;
    println!(
        "speed-up on {} threads: simulated {:.2}x, tabulated {:.2}x, detached {:.2}x",
        sim.parallel.threads,
        sim.parallel.substeps_per_second() / sim.serial.substeps_per_second(),
        tab.parallel.substeps_per_second() / tab.serial.substeps_per_second(),
        det.parallel.substeps_per_second() / det.serial.substeps_per_second()
    );
    println!(
        "time per sub-step, serial: tabulated {:.2}x and detached {:.2}x faster than simulated; detached {:.2}x faster than tabulated",
        sim.serial.us_per_substep() / tab.serial.us_per_substep(),
        sim.serial.us_per_substep() / det.serial.us_per_substep(),
        tab.serial.us_per_substep() / det.serial.us_per_substep()
    );
    print_phases(&report);
    println!("results bit-identical on all paths: {}", if report.identical { "yes" } else { "NO" });
    Ok(())
}

/// The serial runs' µs per sub-step and sub-steps of every phase, per path.
fn print_phases(report: &BenchReport) {
    println!("serial, by phase: us per sub-step (share of the path's sub-steps)");
    print!("{:<22}", "phase");
    for paths in &report.paths {
        print!("  {:>20}", paths.path.name());
    }
    println!();
    for phase in Phase::ALL {
        print!("{:<22}", phase.name());
        for paths in &report.paths {
            let log = &paths.serial.phases;
            let cell = match log.us_per_step(phase) {
                Some(us) => format!("{us:.2} ({:.1} %)", 100.0 * log.steps(phase) as f64 / log.total_steps() as f64),
                None => "-".to_string(),
            };
            print!("  {cell:>20}");
        }
        println!();
    }
}

fn print_run(name: &str, run: &BenchRun) {
    println!(
        "{name:<10}  {:>7}  {:>11.0}  {:>11.2}  {:>10.1}  {:>10.0}  {:>12.1}%  {:>15.3}",
        run.threads,
        run.substeps_per_second(),
        run.us_per_substep(),
        run.us_per_episode(),
        run.episodes_per_second(),
        100.0 * run.world_step_share(),
        1.0 / run.world_step_share()
    );
}

fn run_ceiling(args: &CeilingArgs) -> Result<(), CliError> {
    if lists_keys(&args.set, SceneConfig::keys) {
        return Ok(());
    }
    if !(1..=MAX_CEILING_STEPS).contains(&args.steps) {
        return Err(CliError::Invalid(format!(
            "invalid value for `--steps`: {} (allowed: an integer in 1..={MAX_CEILING_STEPS})",
            args.steps
        )));
    }
    if args.top == 0 {
        return Err(CliError::Invalid("invalid value for `--top`: 0 (allowed: an integer >= 1)".to_string()));
    }
    let config = scene_config(&args.set)?;
    let all = in_pool(args.threads.map(|n| n as usize), || ceiling(&config, args.steps))?
        .map_err(|e| CliError::Invalid(e.to_string()))?;
    let best = &all[..args.top.min(all.len())];
    if args.json {
        let rows: Vec<_> = best
            .iter()
            .map(|r| json!({"actions": r.action_string(), "hit_step": r.hit_step, "carry": r.carry}))
            .collect();
        let hits = all.iter().filter(|r| r.hit_step.is_some()).count();
        let doc = json!({"steps": args.steps, "sequences": all.len(), "hitting_sequences": hits, "best": rows});
        println!("{}", serde_json::to_string_pretty(&doc).expect("JSON of numbers"));
    } else {
        println!("best of {} open-loop sequences of {} actions (zero noise):", all.len(), args.steps);
        println!("rank  actions               hit step  carry (m)");
        for (i, r) in best.iter().enumerate() {
            let hit = r.hit_step.map_or_else(|| "-".to_string(), |h| h.to_string());
            println!("{:>4}  {:<20}  {:>8}  {:>9.4}", i + 1, r.action_string(), hit, r.carry);
        }
    }
    Ok(())
}
