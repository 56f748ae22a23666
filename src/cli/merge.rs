//! `activepi merge DIR... --out DIR`: combines the shards of a run (`--shard I/N`) into
//! the files of the whole run, through the library's registry of experiments
//! ([`activepi::experiments::runs::registry::Registry::merge`]).

use std::path::PathBuf;

use clap::Args;

use super::CliError;
use activepi::experiments::standard;

/// `activepi merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The shard directories (each written by `--shard I/N --out DIR`), all N of them.
    #[arg(required = true, value_name = "DIR")]
    shards: Vec<PathBuf>,
    /// Output directory of the merged run (neither a shard nor one of the inputs).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Replace the results in an existing, non-empty `--out`.
    #[arg(long)]
    force: bool,
    /// No progress output.
    #[arg(long)]
    quiet: bool,
}

/// Runs `activepi merge`.
pub fn run(args: MergeArgs) -> Result<(), CliError> {
    let merged = standard::registry().merge(&args.shards, &args.out, args.force)?;
    if !args.quiet {
        eprintln!("{}: wrote {} in {:.2} s", merged.experiment, args.out.display(), merged.manifest.timing.wall_time_s);
    }
    Ok(())
}
