//! The accuracy of the criterion J's f64 forms against double-double precision (issue 32, step 2;
//! docs/j-accuracy.md). Rebuilds the candidate designs of real Figure 6 (batting, `paper` preset)
//! and Figure 4 (chain walk) trials, checks that the library reproduces each trial's recorded J̄
//! bit for bit, computes J in double-double at cut-off multipliers ×1, ×100 and ×10⁴, and writes
//! the tables.
//!
//! ```text
//! cargo run --release -p j-accuracy -- --out results/studies/j-accuracy
//! ```
//!
//! Flags: `--out DIR` (the committed tables), `--detail DIR` (the per-design table and, with
//! `--dump`, every draw's blocks; default /tmp/j-accuracy), `--batting-trials N` (40),
//! `--batting-seed S` (1, the preset's), `--chain-trials N` (200), `--chain-seed S` (1),
//! `--threads N` (2), `--checks-only`, `--inspect DUMP_STEM` (one dumped draw in detail).

mod designs;
mod extended;
mod inspect;
mod report;
mod sanity;

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Instant;

use activepi::environments::chain_walk::{ChainBasis, ChainModel, ChainWalk, NUM_ACTIONS};
use activepi::experiments::batting::presets::Preset;
use activepi::experiments::chain::fig4::Fig4Config;
use activepi::experiments::config::checked::Checked;
use activepi::learning::environment::{Environment, State};
use activepi::learning::iteration::Learner;
use activepi::learning::policy::Policy;
use activepi::learning::rng::TrialSeed;
use rayon::prelude::*;

use designs::{Design, TrialDesigns};

struct Args {
    out: PathBuf,
    detail: PathBuf,
    dump: bool,
    batting: (u64, u64),
    chain: (u64, u64),
    threads: usize,
    checks_only: bool,
    inspect: Option<String>,
}

fn parse() -> Args {
    let mut a = Args {
        out: PathBuf::from("results/studies/j-accuracy"),
        detail: PathBuf::from("/tmp/j-accuracy"),
        dump: false,
        batting: (1, 40),
        chain: (1, 200),
        threads: 2,
        checks_only: false,
        inspect: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().unwrap_or_else(|| die(&format!("{flag} needs a value")));
        let number = |s: String| s.parse::<u64>().unwrap_or_else(|_| die(&format!("{flag}: not a count: {s}")));
        match flag.as_str() {
            "--out" => a.out = value().into(),
            "--detail" => a.detail = value().into(),
            "--dump" => a.dump = true,
            "--batting-trials" => a.batting.1 = number(value()),
            "--batting-seed" => a.batting.0 = number(value()),
            "--chain-trials" => a.chain.1 = number(value()),
            "--chain-seed" => a.chain.0 = number(value()),
            "--threads" => a.threads = number(value()).max(1) as usize,
            "--checks-only" => a.checks_only = true,
            "--inspect" => a.inspect = Some(value()),
            "-h" | "--help" => {
                println!(
                    "j-accuracy [--out DIR] [--detail DIR] [--dump] [--batting-trials N] [--batting-seed S] \
                     [--chain-trials N] [--chain-seed S] [--threads N] [--checks-only] [--inspect DUMP_STEM]"
                );
                std::process::exit(0);
            }
            other => die(&format!("unknown flag {other}")),
        }
    }
    a
}

fn die(msg: &str) -> ! {
    eprintln!("j-accuracy: {msg}");
    std::process::exit(2);
}

/// Every trial `0..trials` of `master`, on `threads` threads, in trial order.
fn run_task<E: Environment>(
    task: &'static str,
    make_env: &(dyn Fn() -> E + Sync),
    learner: &Learner<E::State>,
    (master, trials): (u64, u64),
    dump: Option<&std::path::Path>,
) -> (Vec<Design>, f64)
where
    E::State: State + 'static,
{
    let done = AtomicUsize::new(0);
    let start = Instant::now();
    let mut results: Vec<(u64, TrialDesigns)> = (0..trials)
        .into_par_iter()
        .map(|trial| {
            let mut env = make_env();
            let t = designs::trial(task, &mut env, learner, TrialSeed { master, trial }, dump);
            let n = done.fetch_add(1, Ordering::SeqCst) + 1;
            eprintln!(
                "[{:7.1} s] {task} trial {trial}: {} designs, self-check passed; learner {:.1} s, designs {:.1} s ({n}/{trials})",
                start.elapsed().as_secs_f64(),
                t.designs.len(),
                t.seconds.0,
                t.seconds.1
            );
            (trial, t)
        })
        .collect();
    results.sort_by_key(|(t, _)| *t);
    (results.into_iter().flat_map(|(_, t)| t.designs).collect(), start.elapsed().as_secs_f64())
}

fn write(dir: &std::path::Path, table: &report::Table) {
    std::fs::create_dir_all(dir).unwrap_or_else(|e| die(&format!("{}: {e}", dir.display())));
    let path = dir.join(table.file);
    std::fs::write(&path, table.csv()).unwrap_or_else(|e| die(&format!("{}: {e}", path.display())));
    eprintln!("wrote {}", path.display());
}

fn main() {
    let args = parse();
    if let Some(stem) = &args.inspect {
        inspect::inspect(stem);
        return;
    }
    let start = Instant::now();
    rayon::ThreadPoolBuilder::new().num_threads(args.threads).build_global().expect("the thread pool");

    // 1. The double-double path against textbook f64 on designs where both must agree.
    let checks = sanity::checks();
    let mut check_rows = Vec::new();
    for c in &checks {
        eprintln!(
            "check {}: {:.3e} (bound {:.0e}) {}",
            c.name,
            c.value,
            c.bound,
            if c.passed() { "ok" } else { "FAILED" }
        );
        check_rows.push(vec![
            format!("\"{}\"", c.name),
            report::sci(c.value),
            report::sci(c.bound),
            c.passed().to_string(),
        ]);
    }
    if checks.iter().any(|c| !c.passed()) {
        die("a sanity check of the double-double path failed");
    }
    let checks_table =
        report::Table { file: "checks.csv", header: vec!["check", "value", "bound", "passed"], rows: check_rows };
    if args.checks_only {
        write(&args.out, &checks_table);
        return;
    }

    // 2. The real designs.
    let dump = args.dump.then(|| args.detail.join("dump"));
    let batting_cfg = Checked::new(Preset::Paper.fig6()).unwrap_or_else(|e| die(&format!("the paper preset: {e}")));
    let point = batting_cfg.point().unwrap_or_else(|e| die(&format!("the batting point: {e}")));
    let params = point.learner.params();
    eprintln!(
        "batting (preset paper): B = {}, M = {}, N = {}, R_J = {}, {} candidates, L = {}, master seed {}, trials 0..{}",
        point.learner.basis().len(),
        params.episodes,
        params.steps,
        params.criterion_repeats,
        params.candidates.len(),
        params.iterations,
        args.batting.0,
        args.batting.1
    );
    let make_batting = Arc::clone(&point.make_env);
    let (mut all, batting_secs) =
        run_task("batting", &|| make_batting(), &point.learner, args.batting, dump.as_deref());

    let chain_cfg = Checked::new(Fig4Config::default()).unwrap_or_else(|e| die(&format!("the chain defaults: {e}")));
    let chain_learner = Learner::new(
        Arc::new(ChainBasis::paper()),
        Policy::Uniform { num_actions: NUM_ACTIONS },
        chain_cfg.learning.api_params(&chain_cfg.iteration, &chain_cfg.candidates, chain_cfg.improvement),
    )
    .unwrap_or_else(|e| die(&format!("the chain learner: {e}")));
    let params = chain_learner.params();
    eprintln!(
        "chain (fig4 defaults): B = {}, M = {}, N = {}, R_J = {}, {} candidates, L = {}, master seed {}, trials 0..{}",
        chain_learner.basis().len(),
        params.episodes,
        params.steps,
        params.criterion_repeats,
        params.candidates.len(),
        params.iterations,
        args.chain.0,
        args.chain.1
    );
    let model = Arc::new(ChainModel::new(chain_cfg.success, chain_cfg.failed_move));
    let (chain, chain_secs) =
        run_task("chain", &|| ChainWalk::new(Arc::clone(&model)), &chain_learner, args.chain, dump.as_deref());
    all.extend(chain);

    // 3. The tables.
    let tasks = ["batting", "chain"];
    let decisions = report::decisions(&all);
    let acc = report::accuracy(&all, &decisions, &tasks);
    let trunc = report::truncation(&all, &decisions, &tasks);
    for t in [&acc, &trunc, &report::decision_table(&decisions), &report::worst(&all, &tasks), &checks_table] {
        write(&args.out, t);
    }
    write(&args.detail, &report::design_table(&all));
    let svd_res = all.iter().map(|d| d.svd_residual).fold(0.0, f64::max);
    let orth = all.iter().map(|d| d.orthogonality).fold(0.0, f64::max);
    println!(
        "j-accuracy: batting seed {} trials 0..{} ({} designs, {:.0} s), chain seed {} trials 0..{} ({} designs, {:.0} s), \
         {} threads, {:.0} s in all",
        args.batting.0,
        args.batting.1,
        all.iter().filter(|d| d.task == "batting").count(),
        batting_secs,
        args.chain.0,
        args.chain.1,
        all.iter().filter(|d| d.task == "chain").count(),
        chain_secs,
        args.threads,
        start.elapsed().as_secs_f64()
    );
    println!("double-double SVD over every real design: max backward error {svd_res:.1e}, max orthogonality error {orth:.1e}");
    println!();
    print!("{}", report::markdown(&acc, &trunc));
}
