//! Merging the shards of a run (`--shard I/N`) of any [`Protocol`] experiment into exactly the
//! files the unsharded run writes (only the timing in `summary.json` differs), after checking every shard against its
//! manifest: complete, each file of the size and digest it records, the jobs its run deals it and
//! no others, and one run's configuration throughout (docs/choices.md §4).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::experiments::config::checked::Checked;
use crate::experiments::config::file::Layered;
use crate::experiments::error::ExperimentError;
use crate::experiments::results::file::ResultFile;
use crate::experiments::results::rows::TrialRow;
use crate::experiments::results::summary::{InMemory, MergedTiming};
use crate::experiments::results::trial_files::TrialColumns;
use crate::experiments::runs::job::{Job, Shard};
use crate::experiments::runs::protocol::{Plan, Protocol};
use crate::experiments::runs::store::{
    config_difference, config_toml, DirKind, Manifest, Role, RunDir, RunInfo, StoreError, MANIFEST_FILE,
};
use crate::experiments::runs::verify::check_rows;
use crate::experiments::Experiment;
use crate::learning::iteration::Strategy;

struct ShardDir {
    dir: PathBuf,
    manifest: Manifest,
    config: String,
    trials: String,
}

fn invalid(dir: &Path, what: String) -> StoreError {
    StoreError::Refused { role: Role::Shard, dir: dir.to_path_buf(), reason: what }
}

/// The files a merge reads from each input directory.
const INPUTS: [&str; 2] = [ResultFile::Trials.name(), ResultFile::Config.name()];

/// Reads one input and checks it against its manifest: a complete shard whose files have the
/// sizes and digests it records, or a complete whole run (its own shard 1/1: merging it alone
/// recomputes its curves, claims and figures from its trials) whose trials and configuration
/// do. A file may be stored gzip-compressed beside its name (`trials.csv.gz`).
fn read_shard(dir: &Path) -> Result<ShardDir, StoreError> {
    let bad = |what: String| invalid(dir, what);
    let manifest = Manifest::read(dir, Role::Shard)?.ok_or_else(|| {
        bad(format!("no {MANIFEST_FILE}: not a directory written by `--shard I/N --out DIR` or a whole run"))
    })?;
    // A shard's every file is checked; of a whole run, the inputs (its other files are what the
    // merge recomputes).
    let mut names: Vec<&str> = INPUTS.to_vec();
    if manifest.kind == DirKind::Shard {
        names.extend(manifest.files.keys().map(String::as_str).filter(|n| !INPUTS.contains(n)));
    }
    let texts = manifest.read_files(dir, Role::Shard, &names)?;
    let text = |name: &str| names.iter().position(|&n| n == name).map(|i| texts[i].clone()).unwrap_or_default();
    let (config, trials) = (text(ResultFile::Config.name()), text(ResultFile::Trials.name()));
    Ok(ShardDir { dir: dir.to_path_buf(), manifest, config, trials })
}

/// Puts rows back into the order of the unsharded run: point, trial, strategy, iteration.
fn canonical_order(rows: &mut [TrialRow], strategies: &[Strategy]) {
    let index = |s: Strategy| strategies.iter().position(|&l| l == s).unwrap_or(usize::MAX);
    rows.sort_by_key(|r| (r.point, r.trial, index(r.strategy), r.iteration));
}

/// Checks that every shard holds the same run, and each of shards 1..=N once.
fn check_one_run(shards: &[ShardDir]) -> Result<(), StoreError> {
    let first = &shards[0];
    let count = first.manifest.shard.count();
    for s in &shards[1..] {
        let (a, b) = (&first.manifest, &s.manifest);
        let differs = |what: &str, x: String, y: String| {
            invalid(
                &s.dir,
                format!(
                    "shards disagree: {what} is {y} here but {x} in {}; all must come from one run",
                    first.dir.display()
                ),
            )
        };
        if a.experiment != b.experiment {
            return Err(differs("the experiment", a.experiment.to_string(), b.experiment.to_string()));
        }
        if a.shard.count() != b.shard.count() {
            return Err(differs("the shard count N", a.shard.count().to_string(), b.shard.count().to_string()));
        }
        if a.version != b.version {
            return Err(differs("the activepi version", a.version.clone(), b.version.clone()));
        }
        if a.provenance != b.provenance {
            let show = |p: &Option<crate::experiments::runs::provenance::Provenance>| {
                p.as_ref().map_or("not recorded".to_string(), |p| format!("build {}", p.short()))
            };
            return Err(differs("the build", show(&a.provenance), show(&b.provenance)));
        }
        if let Some(why) =
            config_difference(&first.config, &first.dir.display().to_string(), &s.config, &s.dir.display().to_string())
        {
            return Err(invalid(&s.dir, format!("shards disagree: {why}; all must come from one run")));
        }
    }
    let mut seen: Vec<usize> = shards.iter().map(|s| s.manifest.shard.index()).collect();
    seen.sort_unstable();
    if seen != (1..=count).collect::<Vec<_>>() {
        return Err(invalid(
            &first.dir,
            format!("got shards {seen:?} of {count}, need each of 1..={count} exactly once"),
        ));
    }
    Ok(())
}

/// Checks that each shard holds exactly the jobs its run deals it, each with every iteration
/// `0..=iterations[point]` once and finite numbers (the run's own [`check_rows`]), and returns the rows of all shards in the unsharded order.
fn checked_rows(shards: &[ShardDir], plan: &Plan) -> Result<Vec<TrialRow>, StoreError> {
    let mut all = Vec::new();
    for s in shards {
        let dealt: Vec<Job> = plan.jobs(s.manifest.shard);
        let ids: Vec<usize> = dealt.iter().map(|j| j.id).collect();
        let label = format!("shard {}/{}", s.manifest.shard.index(), s.manifest.shard.count());
        if ids != s.manifest.jobs {
            let listed: BTreeSet<usize> = s.manifest.jobs.iter().copied().collect();
            let missing: Vec<usize> = ids.iter().filter(|j| !listed.contains(j)).copied().collect();
            let extra: Vec<usize> = listed.iter().filter(|j| !ids.contains(j)).copied().collect();
            return Err(invalid(&s.dir, format!("{label} lists the wrong jobs: missing {missing:?}, extra {extra:?}")));
        }
        let rows = TrialColumns::read(&plan.metrics, plan.candidates, &s.trials)
            .map_err(|e| invalid(&s.dir, e.to_string()))?;
        check_rows(&dealt, &plan.iterations, &rows)
            .map_err(|e| invalid(&s.dir, format!("{label}: {}: {e}", ResultFile::Trials)))?;
        all.extend(rows);
    }
    Ok(all)
}

/// Refuses an `--out` that is one of the inputs or another shard's directory.
fn check_out(out: &Path, inputs: &[PathBuf]) -> Result<(), StoreError> {
    let bad = |what: String| StoreError::Refused { role: Role::Out, dir: out.to_path_buf(), reason: what };
    if let Ok(out_real) = out.canonicalize() {
        for input in inputs {
            if input.canonicalize().is_ok_and(|i| i == out_real) {
                return Err(bad("it is one of the shards being merged; give a new directory".into()));
            }
        }
    }
    if let Ok(Some(m)) = Manifest::read(out, Role::Out) {
        if m.kind == DirKind::Shard {
            return Err(bad(format!(
                "it holds shard {}/{} of a run; give a new directory",
                m.shard.index(),
                m.shard.count()
            )));
        }
    }
    Ok(())
}

/// The merged summary's timing: the merge's own wall time, and the shards' wall and compute
/// (summed job) times.
fn merged_timing(shards: &[ShardDir], started: Instant) -> MergedTiming {
    let mut ordered: Vec<&ShardDir> = shards.iter().collect();
    ordered.sort_by_key(|s| s.manifest.shard.index());
    let wall: Vec<f64> = ordered.iter().map(|s| s.manifest.timing.wall_time_s).collect();
    let compute: Vec<f64> = ordered.iter().map(|s| s.manifest.compute_time_s()).collect();
    let total: f64 = compute.iter().sum();
    let max = compute.iter().copied().fold(0.0, f64::max);
    let max_over_mean = if total > 0.0 { max / (total / compute.len() as f64) } else { 1.0 };
    MergedTiming {
        merge_wall_time_s: started.elapsed().as_secs_f64(),
        shards: ordered.len(),
        shard_wall_time_s: wall,
        shard_compute_time_s: compute,
        compute_time_s: total,
        max_over_mean_shard_compute: max_over_mean,
    }
}

/// The checked inputs of a merge: every shard (or one whole run) of one run, read and checked
/// against its manifest, and an `--out` that is none of them.
pub struct Inputs {
    shards: Vec<ShardDir>,
    started: Instant,
}

impl Inputs {
    /// Reads the shard directories `shards` (all N of one run) for a merge into `out`.
    pub fn read(shards: &[PathBuf], out: &Path) -> Result<Inputs, StoreError> {
        check_out(out, shards)?;
        Self::of(shards)
    }

    /// Reads the directories `shards`: one whole run, or all N shards of one.
    pub fn of(shards: &[PathBuf]) -> Result<Inputs, StoreError> {
        let started = Instant::now();
        let shards = shards.iter().map(|d| read_shard(d)).collect::<Result<Vec<_>, _>>()?;
        if shards.is_empty() {
            return Err(invalid(Path::new(""), "no shard directory given".into()));
        }
        check_one_run(&shards)?;
        Ok(Inputs { shards, started })
    }

    /// The experiment of the shards.
    pub fn experiment(&self) -> &Experiment {
        &self.shards[0].manifest.experiment
    }

    /// The first shard's directory (where a refusal of the whole run is reported).
    pub fn first_dir(&self) -> &Path {
        &self.shards[0].dir
    }
}

/// Merges `inputs`, shards of a run of experiment `P`, into `out`, which must be new, empty, or
/// (with `force`) a run directory whose results are replaced: the shards' configuration,
/// checked; their rows, checked against the jobs `P` deals each shard and put back into the
/// unsharded order; the files of the whole run. Computes the reference levels on the current
/// rayon pool.
pub fn merge_as<P: Protocol>(inputs: &Inputs, out: &Path, force: bool) -> Result<Manifest, ExperimentError> {
    let (shards, started) = (&inputs.shards, inputs.started);
    let (cfg, plan, rows) = whole::<P>(inputs)?;
    let info = RunInfo {
        provenance: shards[0].manifest.provenance.clone(),
        ..RunInfo::new(P::EXPERIMENT, plan.seed, rayon::current_num_threads(), started)
    };
    let jobs = plan.jobs(Shard::ALL).iter().map(|j| j.id).collect();
    let dir = RunDir::fresh(out, &info, &cfg, jobs, force)?;
    let mut output = P::output(&cfg, &rows)?;
    output.summary.timing = Some(merged_timing(shards, started));
    Ok(dir.finish(&info, output.files(), Some(&output.summary))?)
}

/// The run of `inputs` (a whole run of experiment `P`, or all its shards) as a front end gets it
/// from a run in memory (docs/python.md §7.4): its configuration, checked, and the output its
/// rows give, with the typed tables. Writes nothing; computes the reference levels on the current
/// rayon pool.
pub fn load_as<P: Protocol>(inputs: &Inputs) -> Result<InMemory, ExperimentError> {
    let (cfg, _, rows) = whole::<P>(inputs)?;
    Ok(InMemory { config_toml: config_toml(&cfg)?, output: P::output(&cfg, &rows)? })
}

/// The checked configuration, plan and rows (in the unsharded order) of a whole run.
type Whole<C> = (Checked<C>, Plan, Vec<TrialRow>);

/// The run of `inputs`, whole.
fn whole<P: Protocol>(inputs: &Inputs) -> Result<Whole<P::Config>, ExperimentError> {
    let first = &inputs.shards[0];
    let config_error = |e: String| invalid(&first.dir, format!("its config.toml is not a valid configuration: {e}"));
    let cfg = P::Config::from_toml(&first.config).map_err(|e| config_error(e.to_string()))?;
    let cfg = Checked::new(cfg).map_err(|e| config_error(e.to_string()))?;
    let plan = P::plan(&cfg)?;
    let mut rows = checked_rows(&inputs.shards, &plan)?;
    let order: Vec<Strategy> = plan.strategies.first().cloned().unwrap_or_default();
    canonical_order(&mut rows, &order);
    Ok((cfg, plan, rows))
}
