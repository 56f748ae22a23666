//! The run store (docs/choices.md §4): a run's result directory. `curves.csv`, `trials.csv`, the
//! resolved `config.toml`, `summary.json` and the figures are each written atomically, with a
//! `manifest.json` that names the run (experiment, config digest, shard, jobs), says whether the
//! directory is complete and gives each file's size, rows and digest. While a run goes, every
//! finished job is kept under `jobs/` (the run's [`JobStore`]), so a resumed run reruns only the
//! jobs that are missing. [`Existing`] says what a run does with a directory that holds results.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::experiments::results::file::ResultFile;
use crate::experiments::results::rows::TrialRow;
use crate::experiments::results::summary::Summary;
use crate::experiments::results::trial_files::TrialColumns;
use crate::experiments::runs::job::{Job, Shard};
use crate::experiments::runs::lock::{DirLock, LockError, LOCK_FILE};
use crate::experiments::runs::provenance::Provenance;
use crate::experiments::runs::verify::check_rows;
use crate::experiments::Experiment;
use crate::report::files::{digest, OutputDir};

/// Where the jobs of a run are kept as they finish, so an interrupted run can resume.
pub trait JobStore: Sync {
    /// The rows of `job` if an earlier attempt finished it.
    fn finished(&self, job: &Job) -> Option<Vec<TrialRow>>;
    /// Keeps the rows of `job`, which took `seconds` of wall time.
    fn record(&self, job: &Job, rows: &[TrialRow], seconds: f64) -> Result<(), StoreError>;
}

/// A store that keeps nothing: every job runs.
pub struct NoStore;

impl JobStore for NoStore {
    fn finished(&self, _: &Job) -> Option<Vec<TrialRow>> {
        None
    }
    fn record(&self, _: &Job, _: &[TrialRow], _: f64) -> Result<(), StoreError> {
        Ok(())
    }
}

/// Which directory a [`StoreError`] is about, as the command line names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// The output directory of a run or a merge (`--out`).
    Out,
    /// A shard directory given to a merge (`DIR`).
    Shard,
    /// A run directory a command reads (`activepi equivalence OLD NEW`).
    Input,
}

/// Why the run store refused a directory or failed to write one.
#[derive(Clone, Debug, Error)]
pub enum StoreError {
    /// A directory that cannot be used as asked (bad input: it holds another run, it is
    /// incomplete, altered, ...).
    #[error("{} ({reason})", dir.display())]
    Refused {
        /// Which directory.
        role: Role,
        /// The directory.
        dir: PathBuf,
        /// Why.
        reason: String,
    },
    /// Reading, writing or removing a file failed.
    #[error("cannot {action} {}: {source}", path.display())]
    Io {
        /// What was being done (`write`, `remove`, ...).
        action: &'static str,
        /// The file or directory.
        path: PathBuf,
        /// The operating system's error.
        source: Arc<std::io::Error>,
    },
    /// The configuration could not be written as TOML.
    #[error("cannot serialise the configuration: {0}")]
    Serialise(String),
    /// The run was stopped by [`Cancel::cancel`](crate::report::progress::Cancel::cancel).
    #[error("interrupted")]
    Interrupted,
}

impl StoreError {
    fn refused(role: Role, dir: &Path, reason: impl Into<String>) -> Self {
        StoreError::Refused { role, dir: dir.to_path_buf(), reason: reason.into() }
    }

    fn io<'a>(action: &'static str, path: &'a Path) -> impl FnOnce(std::io::Error) -> StoreError + 'a {
        move |e| StoreError::Io { action, path: path.to_path_buf(), source: Arc::new(e) }
    }
}

/// What every result directory records about the run that wrote it.
pub struct RunInfo {
    /// The experiment.
    pub experiment: Experiment,
    /// The master seed.
    pub seed: u64,
    /// Worker threads (timing only: results do not depend on it).
    pub threads: usize,
    /// When the run started.
    pub started: Instant,
    /// The build whose numbers the directory holds: this binary's for a run, the shards' for a
    /// merge (`None`: shards written before builds were recorded).
    pub provenance: Option<Provenance>,
}

impl RunInfo {
    /// A run of this binary.
    pub fn new(experiment: Experiment, seed: u64, threads: usize, started: Instant) -> Self {
        RunInfo { experiment, seed, threads, started, provenance: Some(Provenance::of_this_build()) }
    }

    /// `summary.json` of this run with the experiment's `summary` (a merge's timing replaces
    /// the run's).
    fn summary_file<'a>(&'a self, summary: &'a Summary) -> SummaryFile<'a> {
        let timing = RunTiming { threads: self.threads, wall_time_s: self.started.elapsed().as_secs_f64() };
        SummaryFile {
            experiment: &self.experiment,
            version: env!("CARGO_PKG_VERSION"),
            provenance: &self.provenance,
            seed: self.seed,
            timing: summary.timing.is_none().then_some(timing),
            summary,
        }
    }
}

/// The timing of a run in its header.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunTiming {
    /// Worker threads.
    pub threads: usize,
    /// Wall time.
    pub wall_time_s: f64,
}

/// `summary.json` as written: the run's header and the experiment's [`Summary`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SummaryFile<'a> {
    /// The experiment.
    pub experiment: &'a Experiment,
    /// The crate version of the build.
    pub version: &'a str,
    /// The build.
    pub provenance: &'a Option<Provenance>,
    /// The master seed.
    pub seed: u64,
    /// The run's timing (a merge gives its own in `summary`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub timing: Option<RunTiming>,
    /// The experiment's part.
    #[serde(flatten)]
    pub summary: &'a Summary,
}

impl SummaryFile<'_> {
    /// The file's text: its keys sorted, pretty, with a final newline.
    pub fn text(&self) -> String {
        let value = serde_json::to_value(self).expect("a summary is JSON");
        format!("{}\n", serde_json::to_string_pretty(&value).expect("JSON of plain values"))
    }
}

/// The resolved configuration as `config.toml` text.
pub fn config_toml<C: Serialize>(config: &C) -> Result<String, StoreError> {
    toml::to_string(config).map_err(|e| StoreError::Serialise(e.to_string()))
}

/// The file that names the run a directory holds and says whether it is complete.
pub const MANIFEST_FILE: &str = "manifest.json";

/// The folder of a directory's finished jobs while its run is under way (one `ID.csv` each).
pub const JOBS_DIR: &str = "jobs";

/// One file of a directory as its manifest records it.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct FileEntry {
    /// Size in bytes.
    pub bytes: u64,
    /// Lines after the header (CSV files only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rows: Option<u64>,
    /// [`digest`] of the contents.
    pub digest: String,
}

impl FileEntry {
    /// The entry of a file with these contents.
    pub fn of(name: &str, contents: &[u8]) -> Self {
        let rows =
            name.ends_with(".csv").then(|| contents.iter().filter(|&&b| b == b'\n').count().saturating_sub(1) as u64);
        Self { bytes: contents.len() as u64, rows, digest: digest(contents) }
    }
}

/// `manifest.json`: the identity of the run a directory holds, the jobs it holds, whether it is
/// complete, and every file of a complete directory with its size, rows and digest.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Manifest {
    /// The experiment.
    pub experiment: Experiment,
    /// The version of activepi that wrote it.
    pub version: String,
    /// The build that wrote it (`None` in directories written before it was recorded).
    #[serde(default)]
    pub provenance: Option<Provenance>,
    /// [`digest`] of `config.toml`.
    pub config_digest: String,
    /// What the directory holds: a run's own files, or a shard's rows for `merge`.
    pub kind: DirKind,
    /// Which shard of the run the directory holds (1/1: the whole run).
    pub shard: Shard,
    /// The ids of the jobs (positions in the whole run's job order) the directory holds.
    pub jobs: Vec<usize>,
    /// True once every file is written; false while the run is under way or after it stopped.
    pub complete: bool,
    /// While the run goes: the [`digest`] of every job file under `jobs/`, recorded just before
    /// the file is written, so that a resumed run keeps only the files its jobs wrote (empty once
    /// the run is complete and `jobs/` is gone).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub job_digests: BTreeMap<usize, String>,
    /// The files of a complete directory (the manifest excluded).
    pub files: BTreeMap<String, FileEntry>,
    /// Wall time of the last attempt, worker threads, and the wall time of every finished job
    /// (timing only: it differs from run to run).
    pub timing: Timing,
}

/// What a result directory holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DirKind {
    /// The files of a whole run (or of a merge).
    Run,
    /// One shard's `trials.csv`, to be merged.
    Shard,
}

/// The timing a manifest records.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Timing {
    /// Worker threads of the last attempt.
    pub threads: usize,
    /// Wall time of the last attempt, seconds.
    pub wall_time_s: f64,
    /// Wall time of every finished job by id, seconds, whichever attempt ran it.
    pub job_seconds: BTreeMap<usize, f64>,
}

impl Manifest {
    /// Reads `dir/manifest.json`; `None` when there is none.
    pub fn read(dir: &Path, role: Role) -> Result<Option<Manifest>, StoreError> {
        let path = dir.join(MANIFEST_FILE);
        match std::fs::read_to_string(&path) {
            Ok(text) => serde_json::from_str(&text)
                .map(Some)
                .map_err(|e| StoreError::refused(role, dir, format!("its {MANIFEST_FILE} is unreadable: {e}"))),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(StoreError::refused(role, dir, format!("cannot read its {MANIFEST_FILE}: {e}"))),
        }
    }

    /// The texts of the files `names` of the complete directory `dir` (each may be stored
    /// gzip-compressed beside its name), each checked against the size, rows and digest this
    /// manifest records, and `config.toml` also against `config_digest`: what `merge`, `load` and
    /// the equivalence gate read. Refuses an incomplete directory, a name the manifest does not
    /// list, and a file that was altered, naming the file and what differs.
    pub fn read_files(&self, dir: &Path, role: Role, names: &[&str]) -> Result<Vec<String>, StoreError> {
        let bad = |what: String| StoreError::refused(role, dir, what);
        if !self.complete {
            return Err(bad(match self.kind {
                DirKind::Shard => format!(
                    "shard {}/{} is incomplete; finish it by rerunning its command with --resume",
                    self.shard.index(),
                    self.shard.count()
                ),
                DirKind::Run => "it holds an incomplete run; finish it by rerunning its command with --resume".into(),
            }));
        }
        names
            .iter()
            .map(|&name| {
                let entry = self.files.get(name).ok_or_else(|| {
                    bad(format!("its {MANIFEST_FILE} lists no {name}: not a run or shard directory"))
                })?;
                let bytes = crate::report::files::read_result(&dir.join(name))
                    .map_err(|e| bad(format!("cannot read {name}: {e}")))?;
                let now = FileEntry::of(name, &bytes);
                if now != *entry {
                    return Err(bad(format!(
                        "{name} was altered or truncated since it was written: {} bytes, {} rows, {} instead of the {MANIFEST_FILE}'s {} bytes, {} rows, {}",
                        now.bytes,
                        now.rows.unwrap_or(0),
                        now.digest,
                        entry.bytes,
                        entry.rows.unwrap_or(0),
                        entry.digest
                    )));
                }
                if name == ResultFile::Config.name() && now.digest != self.config_digest {
                    return Err(bad(format!("{name} does not match the config_digest of its {MANIFEST_FILE}")));
                }
                String::from_utf8(bytes).map_err(|e| bad(format!("{name}: {e}")))
            })
            .collect()
    }

    /// The summed wall time of its jobs, seconds.
    pub fn compute_time_s(&self) -> f64 {
        self.timing.job_seconds.values().sum()
    }

    fn json(&self) -> Vec<u8> {
        let json = serde_json::to_string_pretty(self).unwrap_or_default();
        format!("{json}\n").into_bytes()
    }
}

/// The first dotted key whose value differs between two configurations, with both values
/// (`None` when they are equal).
pub fn first_difference(a: &toml::Value, b: &toml::Value) -> Option<(String, String, String)> {
    fn walk(key: &str, a: Option<&toml::Value>, b: Option<&toml::Value>) -> Option<(String, String, String)> {
        let show = |v: Option<&toml::Value>| v.map_or_else(|| "(absent)".to_string(), |v| v.to_string());
        let child = |k: &str| if key.is_empty() { k.to_string() } else { format!("{key}.{k}") };
        match (a, b) {
            (Some(toml::Value::Table(x)), Some(toml::Value::Table(y))) => {
                let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
                keys.sort();
                keys.dedup();
                keys.into_iter().find_map(|k| walk(&child(k), x.get(k), y.get(k)))
            }
            (Some(toml::Value::Array(x)), Some(toml::Value::Array(y))) => {
                (0..x.len().max(y.len())).find_map(|i| walk(&child(&(i + 1).to_string()), x.get(i), y.get(i)))
            }
            (x, y) if x == y => None,
            (x, y) => Some((key.to_string(), show(x), show(y))),
        }
    }
    walk("", Some(a), Some(b))
}

/// Where `config.toml` texts `a` (`what_a`) and `b` (`what_b`) first differ, as a sentence.
pub fn config_difference(a: &str, what_a: &str, b: &str, what_b: &str) -> Option<String> {
    let parse = |t: &str| t.parse::<toml::Value>().unwrap_or_else(|_| toml::Value::String(t.to_string()));
    first_difference(&parse(a), &parse(b))
        .map(|(key, x, y)| format!("config key `{key}` is {x} in {what_a} but {y} in {what_b}"))
}

/// What a run finds in its `--out` directory.
enum Found {
    /// Nothing, or an empty directory: a fresh start.
    Nothing,
    /// The same run, stopped before it finished (its manifest).
    Unfinished(Box<Manifest>),
    /// The same run, complete.
    Complete,
}

/// Checks the directory `dir` (locked, and made if it was missing) before a run writes anything:
/// it must be empty but for the lock, or (resumed) hold the same run (experiment, shard,
/// configuration), or (replaced) its old results are removed (the files its manifest lists, its
/// jobs and the manifest).
fn inspect(dir: &Path, manifest: &Manifest, config: &str, existing: Existing) -> Result<Found, StoreError> {
    let invalid = |what: String| StoreError::refused(Role::Out, dir, what);
    let empty = match std::fs::read_dir(dir) {
        Ok(entries) => entries.filter_map(Result::ok).all(|e| e.file_name() == LOCK_FILE),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => true,
        Err(e) => return Err(invalid(format!("cannot read it: {e}"))),
    };
    if empty {
        return Ok(Found::Nothing);
    }
    let old = Manifest::read(dir, Role::Out)?;
    if existing == Existing::Resume {
        let old = old.ok_or_else(|| {
            invalid(format!("it is not empty and has no {MANIFEST_FILE}, so it holds no run to resume"))
        })?;
        let mismatch = |what: &str, was: String, now: String| {
            invalid(format!("it holds another run: its {what} is {was}, this run's is {now}; give another --out, or --force to replace it"))
        };
        if old.experiment != manifest.experiment {
            return Err(mismatch("experiment", old.experiment.to_string(), manifest.experiment.to_string()));
        }
        if (old.kind, old.shard) != (manifest.kind, manifest.shard) {
            let show = |m: &Manifest| match m.kind {
                DirKind::Shard => format!("shard {}/{}", m.shard.index(), m.shard.count()),
                DirKind::Run => "the whole run (no --shard)".to_string(),
            };
            return Err(mismatch("shard", show(&old), show(manifest)));
        }
        if let (Some(was), Some(now)) = (&old.provenance, &manifest.provenance) {
            if was != now {
                return Err(mismatch("build", was.short(), now.short()));
            }
        }
        if old.config_digest != manifest.config_digest {
            let stored = std::fs::read_to_string(dir.join(ResultFile::Config.name())).unwrap_or_default();
            let why = config_difference(&stored, "the directory", config, "this run")
                .unwrap_or_else(|| "its config.toml differs from its manifest".to_string());
            return Err(invalid(format!("it holds another run: {why}; give another --out, or --force to replace it")));
        }
        return Ok(if old.complete { Found::Complete } else { Found::Unfinished(Box::new(old)) });
    }
    if existing == Existing::Refuse {
        return Err(invalid(
            "it exists and is not empty; give --force to replace its results, or --resume to continue the run it holds"
                .into(),
        ));
    }
    if let Some(old) = old {
        let remove = |p: PathBuf| match std::fs::remove_file(&p) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(StoreError::io("remove", &p)(e)),
            _ => Ok(()),
        };
        for name in old.files.keys().filter(|n| !n.contains('/') && !n.starts_with('.')) {
            remove(dir.join(name))?;
        }
        remove_jobs(dir)?;
        remove(dir.join(MANIFEST_FILE))?;
    }
    Ok(Found::Nothing)
}

fn remove_jobs(dir: &Path) -> Result<(), StoreError> {
    let jobs = dir.join(JOBS_DIR);
    match std::fs::remove_dir_all(&jobs) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(StoreError::io("remove", &jobs)(e)),
        _ => Ok(()),
    }
}

/// How the rows of one job are kept under `jobs/`: `trials.csv` columns of the experiment.
pub struct JobFormat {
    /// The measurement's metrics.
    pub names: Vec<crate::experiments::results::metric::Metric>,
    /// The number of candidates (J columns).
    pub candidates: usize,
    /// L of every grid point: a job's file holds iterations 0..=L.
    pub iterations: Vec<usize>,
}

/// A run's output directory while the run goes: its manifest, and the finished jobs under
/// `jobs/` (the run's [`JobStore`]).
pub struct RunDir {
    out: OutputDir,
    manifest: Mutex<Manifest>,
    format: Option<JobFormat>,
    config: String,
    reran: Mutex<Vec<Rerun>>,
    /// Held until the run ends (dropped last).
    _lock: DirLock,
}

/// Why a resumed run reran a job whose file it found under `jobs/`.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum JobFileFault {
    /// The file cannot be read.
    #[error("cannot read it: {0}")]
    Unreadable(String),
    /// The manifest holds no record that the job finished writing it.
    #[error("{MANIFEST_FILE} has no record that its job finished")]
    Unrecorded,
    /// Its contents are not what the job wrote.
    #[error("altered or truncated since its job wrote it ({found} instead of the recorded {recorded})")]
    Altered {
        /// The file's digest now.
        found: String,
        /// The digest recorded when the job finished.
        recorded: String,
    },
    /// It is not a `trials.csv` table of this run's columns.
    #[error("{0}")]
    Table(String),
    /// Its rows are not exactly the job's.
    #[error(transparent)]
    Rows(#[from] crate::experiments::runs::verify::RowFault),
}

/// A job file a resumed run did not keep, and why: the job ran again.
#[derive(Clone, Debug, PartialEq)]
pub struct Rerun {
    /// The job's id.
    pub job: usize,
    /// The file.
    pub file: PathBuf,
    /// What was wrong with it.
    pub fault: JobFileFault,
}

impl std::fmt::Display for Rerun {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.file.display(), self.fault)
    }
}

/// What opening a directory for a run found.
pub enum Opened {
    /// The directory is the run's, and the run goes on in it.
    Run(Box<RunDir>),
    /// A resumed run that was already complete: nothing to do.
    Complete,
}

/// What a run does with a non-empty `--out`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Existing {
    /// Refuse it.
    Refuse,
    /// Replace its results (`--force`).
    Replace,
    /// Continue the run it holds (`--resume`).
    Resume,
}

impl Existing {
    /// From the `--force` and `--resume` flags (`--resume` wins).
    pub fn from_flags(force: bool, resume: bool) -> Self {
        match (force, resume) {
            (_, true) => Existing::Resume,
            (true, false) => Existing::Replace,
            (false, false) => Existing::Refuse,
        }
    }
}

impl RunDir {
    /// Claims `dir` for the run `info` of `config` that holds `jobs` of `shard` (`None`: the whole
    /// run), after every input was validated: refuses a non-empty directory unless `existing`
    /// replaces its old results or resumes it (it must hold the same run; its finished jobs are
    /// kept), then writes `config.toml` and an incomplete manifest. `format` says how jobs are
    /// kept (`None`: the run has no jobs to keep). [`Opened::Complete`] when a resumed run is
    /// complete already.
    pub fn open<C: Serialize>(
        dir: &Path,
        info: &RunInfo,
        config: &C,
        shard: Option<Shard>,
        jobs: Vec<usize>,
        format: Option<JobFormat>,
        existing: Existing,
    ) -> Result<Opened, StoreError> {
        let config = config_toml(config)?;
        let mut manifest = Manifest {
            experiment: info.experiment.clone(),
            version: env!("CARGO_PKG_VERSION").to_string(),
            provenance: info.provenance.clone(),
            config_digest: digest(config.as_bytes()),
            kind: if shard.is_some() { DirKind::Shard } else { DirKind::Run },
            shard: shard.unwrap_or(Shard::ALL),
            jobs,
            complete: false,
            job_digests: BTreeMap::new(),
            files: BTreeMap::new(),
            timing: Timing { threads: info.threads, ..Timing::default() },
        };
        if dir.exists() && !dir.is_dir() {
            return Err(StoreError::refused(Role::Out, dir, "it is not a directory"));
        }
        // Locked before anything is looked at or removed. A refusal removes the lock and the
        // directories the run made, which are then empty.
        let out = OutputDir::create(dir).map_err(StoreError::io("create", dir))?;
        let opened = DirLock::acquire(dir)
            .map_err(|e| match e {
                LockError::Held { .. } => StoreError::refused(Role::Out, dir, e.to_string()),
                LockError::Io { path, source } => StoreError::Io { action: "lock", path, source: Arc::new(source) },
            })
            .and_then(|lock| {
                let found = inspect(dir, &manifest, &config, existing)?;
                Ok((lock, found))
            });
        let (lock, found) = match opened {
            Ok(opened) => opened,
            Err(e) => {
                out.remove_if_empty();
                return Err(e);
            }
        };
        match found {
            Found::Complete => return Ok(Opened::Complete),
            Found::Unfinished(old) => {
                manifest.timing.job_seconds = old.timing.job_seconds;
                manifest.job_digests = old.job_digests;
            }
            Found::Nothing => {}
        }
        let written = (|| {
            if format.is_some() {
                std::fs::create_dir_all(dir.join(JOBS_DIR)).map_err(StoreError::io("create", &dir.join(JOBS_DIR)))?;
            }
            remove_temporaries(dir);
            remove_temporaries(&dir.join(JOBS_DIR));
            let kept = |id: &usize| dir.join(JOBS_DIR).join(format!("{id}.csv")).exists();
            manifest.timing.job_seconds.retain(|id, _| kept(id));
            manifest.job_digests.retain(|id, _| kept(id));
            out.write(ResultFile::Config.name(), config.as_bytes())
                .map_err(StoreError::io("write", &dir.join(ResultFile::Config.name())))?;
            out.write(MANIFEST_FILE, &manifest.json()).map_err(StoreError::io("write", &dir.join(MANIFEST_FILE)))
        })();
        if let Err(e) = written {
            drop(lock);
            out.remove_if_empty();
            return Err(e);
        }
        Ok(Opened::Run(Box::new(RunDir {
            out,
            manifest: Mutex::new(manifest),
            format,
            config,
            reran: Mutex::new(Vec::new()),
            _lock: lock,
        })))
    }

    /// The directory.
    pub fn path(&self) -> &Path {
        self.out.path()
    }

    fn job_path(&self, job: &Job) -> PathBuf {
        self.out.path().join(JOBS_DIR).join(format!("{}.csv", job.id))
    }

    /// Writes `files` and `summary.json` (the summary extends `info`'s header), then the complete
    /// manifest, then removes `jobs/`. Returns the complete manifest.
    pub fn finish(
        self,
        info: &RunInfo,
        files: &[(String, Vec<u8>)],
        summary: Option<&Summary>,
    ) -> Result<Manifest, StoreError> {
        let dir = self.out.path().to_path_buf();
        let mut manifest = self.manifest.into_inner().unwrap_or_else(std::sync::PoisonError::into_inner);
        let mut written: Vec<(String, Vec<u8>)> = files.to_vec();
        if let Some(summary) = summary {
            written.push((ResultFile::Summary.name().to_string(), info.summary_file(summary).text().into_bytes()));
        }
        for (name, contents) in &written {
            self.out.write(name, contents).map_err(StoreError::io("write", &dir.join(name)))?;
        }
        written.push((ResultFile::Config.name().to_string(), self.config.into_bytes()));
        manifest.files = written.iter().map(|(n, c)| (n.clone(), FileEntry::of(n, c))).collect();
        manifest.complete = true;
        manifest.job_digests.clear();
        manifest.timing.wall_time_s = info.started.elapsed().as_secs_f64();
        self.out.write(MANIFEST_FILE, &manifest.json()).map_err(StoreError::io("write", &dir.join(MANIFEST_FILE)))?;
        remove_jobs(&dir)?;
        Ok(manifest)
    }
}

/// Removes the temporary files an interrupted atomic write left in `dir`.
fn remove_temporaries(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for entry in entries.filter_map(Result::ok) {
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.starts_with('.') && name.contains(".tmp-") {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

impl RunDir {
    /// The job files this run found under `jobs/` and did not keep (their jobs ran again), in job
    /// order.
    pub fn reran(&self) -> Vec<Rerun> {
        let mut reran = self.reran.lock().unwrap_or_else(std::sync::PoisonError::into_inner).clone();
        reran.sort_by_key(|r| r.job);
        reran
    }

    /// The rows of `job`'s file if the file is exactly what the job wrote: recorded as finished
    /// with this digest, a table of this run's columns, and the job's every iteration once, in
    /// order, with finite numbers ([`check_rows`]). `Ok(None)`: no file.
    fn kept(&self, job: &Job, format: &JobFormat) -> Result<Option<Vec<TrialRow>>, JobFileFault> {
        let text = match std::fs::read_to_string(self.job_path(job)) {
            Ok(text) => text,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(JobFileFault::Unreadable(e.to_string())),
        };
        let recorded =
            self.manifest.lock().unwrap_or_else(std::sync::PoisonError::into_inner).job_digests.get(&job.id).cloned();
        let found = digest(text.as_bytes());
        match recorded {
            None => return Err(JobFileFault::Unrecorded),
            Some(recorded) if recorded != found => return Err(JobFileFault::Altered { found, recorded }),
            Some(_) => {}
        }
        let rows = TrialColumns::read(&format.names, format.candidates, &text)
            .map_err(|e| JobFileFault::Table(e.to_string()))?;
        check_rows(std::slice::from_ref(job), &format.iterations, &rows)?;
        Ok(Some(rows))
    }
}

impl JobStore for RunDir {
    fn finished(&self, job: &Job) -> Option<Vec<TrialRow>> {
        let format = self.format.as_ref()?;
        match self.kept(job, format) {
            Ok(rows) => rows,
            Err(fault) => {
                let file = Path::new(JOBS_DIR).join(format!("{}.csv", job.id));
                self.reran.lock().unwrap_or_else(std::sync::PoisonError::into_inner).push(Rerun {
                    job: job.id,
                    file,
                    fault,
                });
                None
            }
        }
    }

    fn record(&self, job: &Job, rows: &[TrialRow], seconds: f64) -> Result<(), StoreError> {
        let Some(format) = &self.format else { return Ok(()) };
        let csv =
            TrialColumns { names: &format.names, candidates: format.candidates, rollouts: true }.table(rows).to_csv();
        {
            // The time and the digest go first: a kill between the two writes leaves a record
            // without a job file, which the next attempt drops, never a job file without its
            // record (which the next attempt would rerun).
            let mut manifest = self.manifest.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
            manifest.timing.job_seconds.insert(job.id, seconds);
            manifest.job_digests.insert(job.id, digest(csv.as_bytes()));
            self.out
                .write(MANIFEST_FILE, &manifest.json())
                .map_err(StoreError::io("write", &self.out.path().join(MANIFEST_FILE)))?;
        }
        let path = self.job_path(job);
        crate::report::files::write_atomic(&path, csv.as_bytes()).map_err(StoreError::io("write", &path))
    }
}

impl RunDir {
    /// Claims `dir` for a run that keeps no jobs and cannot resume (the chain walk, a merge): as
    /// [`RunDir::open`] without `resume`.
    pub fn fresh<C: Serialize>(
        dir: &Path,
        info: &RunInfo,
        config: &C,
        jobs: Vec<usize>,
        force: bool,
    ) -> Result<RunDir, StoreError> {
        let existing = Existing::from_flags(force, false);
        match RunDir::open(dir, info, config, None, jobs, None, existing)? {
            Opened::Run(dir) => Ok(*dir),
            // Only a resumed run can find its directory complete.
            Opened::Complete => Err(StoreError::refused(Role::Out, dir, "it holds a complete run")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_difference_names_the_dotted_key_and_both_values() {
        let a = "seed = 1\n[base]\ntrials = 4\n[[base.candidates]]\nmu = 0.5\n";
        let b = "seed = 1\n[base]\ntrials = 4\n[[base.candidates]]\nmu = 0.75\n";
        assert_eq!(
            config_difference(a, "one", b, "two").as_deref(),
            Some("config key `base.candidates.1.mu` is 0.5 in one but 0.75 in two")
        );
        assert_eq!(config_difference(a, "one", a, "two"), None);
        let c = "seed = 1\n[base]\ntrials = 4\nextra = true\n[[base.candidates]]\nmu = 0.5\n";
        assert_eq!(
            config_difference(a, "one", c, "two").as_deref(),
            Some("config key `base.extra` is (absent) in one but true in two")
        );
    }
}
