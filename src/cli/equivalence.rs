//! `activepi equivalence OLD NEW [--out DIR]`: the equivalence gate of two runs of one
//! configuration made by two builds, through the library's
//! [`activepi::experiments::runs::equivalence`]. Prints one line per strategy and iteration and the
//! claims whose verdict moved; writes `equivalence.csv` and `equivalence.json` into `--out`.
//! Exit 0 when the gate passes, 1 when it does not, 2 when the runs cannot be compared.

use std::path::PathBuf;

use clap::Args;

use super::CliError;
use activepi::experiments::runs::equivalence::{gate, EquivalenceError, Report, Scope, MIN_TRIALS};
use activepi::experiments::standard;
use activepi::report::files::OutputDir;

/// `activepi equivalence`.
#[derive(Debug, Args)]
pub struct EquivalenceArgs {
    /// The run made by the old build (a complete run directory, e.g. a decisive run).
    #[arg(value_name = "OLD")]
    old: PathBuf,
    /// The run of the same configuration and seed made by the new build.
    #[arg(value_name = "NEW")]
    new: PathBuf,
    /// Directory to write the report into (`equivalence.csv`, `equivalence.json`).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Compare the strategies and claims both runs hold, when their strategy lists differ (the
    /// rest is named as left out).
    #[arg(long)]
    common: bool,
}

impl From<EquivalenceError> for CliError {
    fn from(e: EquivalenceError) -> Self {
        CliError::Invalid(e.to_string())
    }
}

fn print(report: &Report) {
    let build = |b: &Option<activepi::experiments::runs::provenance::Provenance>| {
        b.as_ref().map_or("not recorded".to_string(), |p| p.short())
    };
    println!("old: {} (build {})", report.old.display(), build(&report.old_build));
    println!("new: {} (build {})", report.new.display(), build(&report.new_build));
    for (run, keys) in ["old", "new"].iter().zip(&report.defaulted) {
        if !keys.is_empty() {
            println!("{run}: its config.toml lacks {}, compared at today's defaults", keys.join(", "));
        }
    }
    println!(
        "{:<10} {:>4} {:>6} {:>9} {:>9} {:>9} {:>21} {:>7}  verdict",
        "strategy", "iter", "n", "old", "new", "new-old", "90% interval", "margin"
    );
    for c in &report.cells {
        println!(
            "{:<10} {:>4} {:>6} {:>9.3} {:>9.3} {:>+9.3} [{:>+8.3}, {:>+8.3}] {:>7.3}  {}{}",
            c.strategy,
            c.iteration,
            c.n,
            c.old_mean.0,
            c.new_mean.0,
            c.difference.0,
            c.ci_low.0,
            c.ci_high.0,
            c.margin.0,
            if c.equivalent { "equivalent" } else { "NOT equivalent" },
            if c.identical == c.n { " (bit-identical)" } else { "" }
        );
    }
    for (run, items) in ["old", "new"].iter().zip(&report.left_out) {
        if !items.is_empty() {
            println!("left out, only in the {run} run: {}", items.join("; "));
        }
    }
    let moved: Vec<_> = report.claims.iter().filter(|c| c.old != c.new).collect();
    println!("claims: {} verdicts, {} moved", report.claims.len(), moved.len());
    for c in moved {
        println!("  {} / {}: {} -> {}", c.claim, c.comparison, c.old, c.new);
    }
    if report.trials < MIN_TRIALS {
        println!("only {} paired trials: the gate needs at least {MIN_TRIALS}", report.trials);
    }
    println!("gate: {}", if report.passes() { "passes" } else { "FAILS" });
}

/// Runs `activepi equivalence`.
pub fn run(args: EquivalenceArgs) -> Result<(), CliError> {
    let scope = if args.common { Scope::Common } else { Scope::Whole };
    let report = gate(&standard::registry(), &args.old, &args.new, scope)?;
    if let Some(out) = &args.out {
        let failed = |e: std::io::Error| CliError::Failed(format!("cannot write {}: {e}", out.display()));
        let dir = OutputDir::create(out).map_err(failed)?;
        dir.write("equivalence.csv", report.cells_csv().as_bytes()).map_err(failed)?;
        let json = serde_json::json!({ "passes": report.passes(), "report": report });
        let text = serde_json::to_string_pretty(&json).expect("JSON of plain values") + "\n";
        dir.write("equivalence.json", text.as_bytes()).map_err(failed)?;
    }
    print(&report);
    if report.passes() {
        Ok(())
    } else {
        Err(CliError::Failed("the equivalence gate fails".into()))
    }
}
