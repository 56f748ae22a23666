//! One protocol for the experiments that run jobs (docs/choices.md §4,
//! docs/adding-an-experiment.md): Figures 2–3, Figure 4, Figure 6 and physics sweeps. Each says how its
//! checked configuration deals its jobs ([`Protocol::plan`]), runs the jobs of a shard
//! ([`Protocol::rows`]), turns all rows into its result files ([`Protocol::output`]) and gives
//! the small configuration of the CI regression suite ([`Protocol::ci_config`]). Running into a
//! result directory, resuming, progress, merging shards and the regression suite are written once
//! against it ([`run`], [`crate::experiments::runs::merge`],
//! [`crate::experiments::runs::regression`]) and reached through the
//! [`crate::experiments::runs::registry::Registry`], so adding such an experiment is one module
//! with one `impl` and one registry entry.
//!
//! Figures 2 and 3 are a one-step design, not policy iteration: a job is one base policy's trial,
//! and its rows are one per candidate (`chain::fig23`'s `Protocol::rows` says how they sit in the rows of
//! the runner); their own `trials.csv` is written from these rows by their `output`.

use std::path::PathBuf;
use std::time::Instant;

use serde::Serialize;

use crate::experiments::config::checked::{Check, Checked};
use crate::experiments::config::file::Layered;
use crate::experiments::error::ExperimentError;
use crate::experiments::results::file::ResultFile;
use crate::experiments::results::metric::Metric;
use crate::experiments::results::rows::TrialRow;
use crate::experiments::results::summary::InMemory;
use crate::experiments::results::trial_files::TrialColumns;
use crate::experiments::runs::job::{shard_jobs, Job, Shard};
use crate::experiments::runs::store::{config_toml, JobStore};
use crate::experiments::runs::store::{Existing, JobFormat, Manifest, Opened, Rerun, RunDir, RunInfo};
use crate::experiments::runs::verify::check_rows;
use crate::experiments::{Experiment, RunOutput};
use crate::learning::iteration::Strategy;
use crate::report::progress::Progress;

/// How a run deals its jobs, and how its rows are kept.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// The master seed.
    pub seed: u64,
    /// The strategies of every grid point, in job order.
    pub strategies: Vec<Vec<Strategy>>,
    /// Trials per point.
    pub trials: usize,
    /// L of every grid point (each job has rows for iterations 0..=L).
    pub iterations: Vec<usize>,
    /// The metrics of `trials.csv`.
    pub metrics: Vec<Metric>,
    /// The number of candidates (J columns of `trials.csv`).
    pub candidates: usize,
}

impl Plan {
    /// The jobs of `shard`, in job order.
    pub fn jobs(&self, shard: Shard) -> Vec<Job> {
        shard_jobs(&self.strategies, self.trials, shard)
    }

    /// How a shard's rows are written and read.
    pub fn columns(&self) -> TrialColumns<'_> {
        TrialColumns { names: &self.metrics, candidates: self.candidates, rollouts: true }
    }
}

/// An experiment of policy-iteration jobs.
pub trait Protocol {
    /// Its configuration: read over its defaults, checked once before anything runs.
    type Config: Check + Layered + Serialize + Sync;
    /// Its name in manifests and result directories.
    const EXPERIMENT: Experiment;
    /// One line on what it is (the registry's list of experiments, `activepi experiments`).
    const ABOUT: &'static str;
    /// The command line that runs it (`batting fig6`).
    const COMMAND: &'static str;
    /// Dotted keys a `--set` may give without their leading table (`ball.distance` for
    /// `scene.ball.distance`).
    const SHORT_FORMS: &'static [&'static str] = &[];
    /// The small, fixed-seed configuration of the CI regression suite (`results/ci/NAME/`).
    fn ci_config() -> Self::Config;
    /// The names [`Protocol::base`] takes, in the order a listing gives them (none by default).
    fn preset_names() -> Vec<&'static str> {
        Vec::new()
    }
    /// The configuration a run layers its own over: the named preset (docs/choices.md §4.2), or
    /// the defaults. An experiment without presets refuses every name.
    fn base(preset: Option<&str>) -> Result<Self::Config, ExperimentError> {
        match preset {
            None => Ok(Self::Config::default()),
            Some(name) => Err(crate::learning::params::invalid(
                "preset",
                name,
                &format!("none: {} has no presets", Self::EXPERIMENT),
            )
            .into()),
        }
    }
    /// How the checked configuration deals its jobs.
    fn plan(cfg: &Checked<Self::Config>) -> Result<Plan, ExperimentError>;
    /// Runs the jobs of `shard` that `store` has not finished, on the current rayon pool,
    /// ticking `progress` once per job; the rows come back in job order.
    fn rows(
        cfg: &Checked<Self::Config>,
        shard: Shard,
        store: &dyn JobStore,
        progress: &Progress,
    ) -> Result<Vec<TrialRow>, ExperimentError>;
    /// The result files of the whole run from all its rows (in the unsharded order).
    fn output(cfg: &Checked<Self::Config>, rows: &[TrialRow]) -> Result<RunOutput, ExperimentError>;
}

/// What [`run`] did.
pub enum Outcome {
    /// The run (or its shard) finished: its complete manifest, and the job files a resumed run
    /// found damaged or unrecorded and ran again.
    Finished {
        /// The complete manifest.
        manifest: Box<Manifest>,
        /// The job files not kept.
        reran: Vec<Rerun>,
    },
    /// A resumed run whose directory was complete already: nothing ran.
    AlreadyComplete,
}

/// Where and how a run writes: its result directory, its shard (`None`: the whole run), what it
/// does with results already there, and the worker threads it records (it runs on the current
/// rayon pool).
#[derive(Clone, Debug)]
pub struct Target {
    /// The result directory (`--out`).
    pub dir: PathBuf,
    /// `--shard I/N`, or the whole run.
    pub shard: Option<Shard>,
    /// `--force` / `--resume`.
    pub existing: Existing,
    /// Worker threads, for the record (timing only).
    pub threads: usize,
}

/// Runs `cfg` whole in memory, writing nothing: every job on the current rayon pool that `store`
/// has not finished (recording each), then the result files. The one in-memory path, that the
/// registry's front ends and the CI-scale suite take.
pub fn in_memory<P: Protocol>(
    cfg: &Checked<P::Config>,
    store: &dyn JobStore,
    progress: impl FnOnce(usize) -> Progress,
) -> Result<InMemory, ExperimentError> {
    let progress = progress(P::plan(cfg)?.jobs(Shard::ALL).len());
    let rows = P::rows(cfg, Shard::ALL, store, &progress)?;
    progress.finish();
    Ok(InMemory { config_toml: config_toml(cfg)?, output: P::output(cfg, &rows)? })
}

/// Runs experiment `P` of `cfg` (or its shard) into `target` on the current rayon pool: claims
/// the directory as `target.existing` says (a resumed run keeps its finished jobs and runs the
/// missing ones, and reruns every kept job file that fails [`RunDir`]'s checks), records every job
/// as it finishes, checks all rows as a merge will, then writes the run's files, or a shard's
/// `trials.csv` for [`crate::experiments::runs::merge`]. `progress` is made for the number of
/// jobs the shard runs.
pub fn run<P: Protocol>(
    cfg: &Checked<P::Config>,
    target: &Target,
    progress: impl FnOnce(usize) -> Progress,
) -> Result<Outcome, ExperimentError> {
    let Target { dir, shard, existing, threads } = target;
    let (shard, existing, threads) = (*shard, *existing, *threads);
    let started = Instant::now();
    let plan = P::plan(cfg)?;
    let jobs = plan.jobs(shard.unwrap_or(Shard::ALL));
    let info = RunInfo::new(P::EXPERIMENT.clone(), plan.seed, threads, started);
    let format =
        JobFormat { names: plan.metrics.clone(), candidates: plan.candidates, iterations: plan.iterations.clone() };
    let ids = jobs.iter().map(|j| j.id).collect();
    let run = match RunDir::open(dir, &info, cfg, shard, ids, Some(format), existing)? {
        Opened::Run(run) => *run,
        Opened::Complete => return Ok(Outcome::AlreadyComplete),
    };
    let progress = progress(jobs.len());
    let rows = P::rows(cfg, shard.unwrap_or(Shard::ALL), &run, &progress)?;
    progress.finish();
    // What a merge of this directory will check (a resumed run's rows come partly from files).
    check_rows(&jobs, &plan.iterations, &rows)?;
    let reran = run.reran();
    let manifest = match shard {
        Some(_) => {
            let csv = plan.columns().table(&rows).to_csv().into_bytes();
            run.finish(&info, &[(ResultFile::Trials.name().to_string(), csv)], None)?
        }
        None => {
            let output = P::output(cfg, &rows)?;
            run.finish(&info, output.files(), Some(&output.summary))?
        }
    };
    Ok(Outcome::Finished { manifest: Box::new(manifest), reran })
}
