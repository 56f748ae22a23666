//! An experiment of this test's own, registered as docs/adding-an-experiment.md says, and run,
//! sharded, resumed, merged and regressed through the registry as the front ends do.

use std::path::Path;
use std::sync::Arc;

use activepi::environments::chain_walk::{ChainBasis, ChainModel, ChainWalk, NUM_ACTIONS};
use activepi::experiments::config::checked::{count, Check, Checked, ConfigError};
use activepi::experiments::config::file::Layered;
use activepi::experiments::config::layers::Layers;
use activepi::experiments::error::ExperimentError;
use activepi::experiments::results::file::ResultFile;
use activepi::experiments::results::metric::{Metric, Metrics};
use activepi::experiments::results::rows::TrialRow;
use activepi::experiments::results::summary::{single_point_output, FigureSpec};
use activepi::experiments::runs::job::{Job, Shard};
use activepi::experiments::runs::protocol::{Outcome, Plan, Protocol, Target};
use activepi::experiments::runs::registry::Registry;
use activepi::experiments::runs::regression::{check, update};
use activepi::experiments::runs::runner::{run_jobs, Measurement, Point};
use activepi::experiments::runs::store::{Existing, JobStore, NoStore, StoreError};
use activepi::experiments::standard;
use activepi::experiments::{Experiment, RunOutput};
use activepi::learning::iteration::{ApiParams, Learner, Strategy};
use activepi::learning::policy::{CandidateSpec, Policy};
use activepi::report::columns::Kind;
use activepi::report::progress::Cancel;
use activepi::report::progress::Progress;

/// The chain walk with two candidate sampling policies and a few short iterations.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
struct TinyConfig {
    seed: u64,
    trials: usize,
    iterations: usize,
}

impl Default for TinyConfig {
    fn default() -> Self {
        TinyConfig { seed: 3, trials: 4, iterations: 2 }
    }
}

impl Layered for TinyConfig {}

impl Check for TinyConfig {
    type Derived = ();
    fn check(&self) -> Result<(), ConfigError> {
        count("trials", self.trials)?;
        Ok(count("iterations", self.iterations)?)
    }
}

const PERFORMANCE: Metric = Metric::named("performance");
const METRICS: [Metric; 1] = [PERFORMANCE];

fn candidates() -> Vec<CandidateSpec> {
    vec![
        CandidateSpec { epsilon: 0.2, alpha: Some(0), mu: 0.9 },
        CandidateSpec { epsilon: 0.2, alpha: Some(1), mu: 0.9 },
    ]
}

struct Tiny;

thread_local! {
    /// While set on the thread that runs it, a tiny run stops as a kill would: it keeps the jobs
    /// before this id and fails.
    static STOP_AT: std::cell::Cell<Option<usize>> = const { std::cell::Cell::new(None) };
}

/// A store that refuses the jobs from `at` on, so the run stops with the others kept.
struct StopAt<'a> {
    inner: &'a dyn JobStore,
    at: usize,
}

impl JobStore for StopAt<'_> {
    fn finished(&self, job: &Job) -> Option<Vec<TrialRow>> {
        self.inner.finished(job)
    }
    fn record(&self, job: &Job, rows: &[TrialRow], seconds: f64) -> Result<(), StoreError> {
        match job.id >= self.at {
            true => Err(StoreError::Interrupted),
            false => self.inner.record(job, rows, seconds),
        }
    }
}

impl Protocol for Tiny {
    type Config = TinyConfig;
    const EXPERIMENT: Experiment = Experiment::named("chain-tiny");
    const ABOUT: &'static str = "a test's own chain-walk experiment";
    const COMMAND: &'static str = "chain tiny";
    fn ci_config() -> TinyConfig {
        TinyConfig { seed: 5, trials: 3, iterations: 1 }
    }
    fn plan(cfg: &Checked<TinyConfig>) -> Result<Plan, ExperimentError> {
        Ok(Plan {
            seed: cfg.seed,
            strategies: vec![Strategy::paper(2)],
            trials: cfg.trials,
            iterations: vec![cfg.iterations],
            metrics: METRICS.to_vec(),
            candidates: 2,
        })
    }
    fn rows(
        cfg: &Checked<TinyConfig>,
        shard: Shard,
        store: &dyn JobStore,
        progress: &Progress,
    ) -> Result<Vec<TrialRow>, ExperimentError> {
        let model = Arc::new(ChainModel::paper());
        let params = ApiParams { iterations: cfg.iterations, ..ApiParams::paper(candidates()) };
        let point = Point {
            make_env: Arc::new(move || ChainWalk::new(Arc::clone(&model))),
            learner: Learner::new(Arc::new(ChainBasis::paper()), Policy::Uniform { num_actions: NUM_ACTIONS }, params)?,
            strategies: Strategy::paper(2),
            measurement: Measurement {
                episodes: 5,
                steps: 10,
                gamma: None,
                metrics: Arc::new(|perf, _| Metrics::of([(PERFORMANCE, perf.mean_discounted)])),
                test_policy: None,
                rollout: None,
                held_out: 0,
                keep_theta: false,
            },
        };
        match STOP_AT.with(std::cell::Cell::get) {
            Some(at) => run_jobs(&[point], cfg.seed, cfg.trials, shard, &StopAt { inner: store, at }, progress),
            None => run_jobs(&[point], cfg.seed, cfg.trials, shard, store, progress),
        }
    }
    fn output(_: &Checked<TinyConfig>, rows: &[TrialRow]) -> Result<RunOutput, ExperimentError> {
        let figure = FigureSpec {
            file: "tiny",
            title: "A tiny experiment",
            panels: vec![(PERFORMANCE, "Performance".to_string(), "performance")],
            references: Vec::new(),
        };
        Ok(single_point_output(rows, &METRICS, 2, &Strategy::paper(2), &figure))
    }
}

fn target(dir: &Path, shard: Option<Shard>, existing: Existing) -> Target {
    Target { dir: dir.to_path_buf(), shard, existing, threads: 2 }
}

fn read(dir: &Path, name: &str) -> String {
    std::fs::read_to_string(dir.join(name)).unwrap_or_else(|e| panic!("{}/{name}: {e}", dir.display()))
}

#[test]
fn a_registered_experiment_runs_shards_resumes_merges_and_regresses_through_the_registry() {
    let registry = standard::registry().with::<Tiny>();
    let tiny = Experiment::named("chain-tiny");
    assert!(registry.names().ends_with("chain-tiny"), "{}", registry.names());
    let entry = registry.get(&tiny).expect("registered");
    assert_eq!(entry.about(), Tiny::ABOUT);
    let tmp = tempfile::tempdir().unwrap();
    let hidden = |_: &Experiment, _: usize| Progress::hidden();
    let config = "trials = 5\n";

    // The whole run, from a configuration text over the experiment's defaults.
    let whole = tmp.path().join("whole");
    let outcome = entry.run(config, &target(&whole, None, Existing::Refuse), &hidden).unwrap();
    assert!(matches!(outcome, Outcome::Finished { manifest: m, .. } if m.experiment == tiny && m.complete));
    assert!(read(&whole, "config.toml").contains("trials = 5"));
    let trials = read(&whole, "trials.csv");
    assert_eq!(trials.lines().count() - 1, 5 * 3 * 3, "5 trials x 3 strategies x iterations 0..=2");

    // Two shards; the second is stopped (its manifest marked incomplete) and resumed.
    let shards = [tmp.path().join("s1"), tmp.path().join("s2")];
    for (i, dir) in shards.iter().enumerate() {
        let shard = Some(Shard::new(i + 1, 2).unwrap());
        entry.run(config, &target(dir, shard, Existing::Refuse), &hidden).unwrap();
    }
    let second = Some(Shard::new(2, 2).unwrap());
    let again = entry.run(config, &target(&shards[1], second, Existing::Resume), &hidden).unwrap();
    assert!(matches!(again, Outcome::AlreadyComplete));
    let before = read(&shards[1], "trials.csv");
    let manifest = read(&shards[1], "manifest.json").replace("\"complete\": true", "\"complete\": false");
    std::fs::write(shards[1].join("manifest.json"), manifest).unwrap();
    let resumed = entry.run(config, &target(&shards[1], second, Existing::Resume), &hidden).unwrap();
    assert!(matches!(resumed, Outcome::Finished { manifest: m, .. } if m.complete));
    assert_eq!(read(&shards[1], "trials.csv"), before, "the resumed shard has the same rows");
    // A resumed run with another configuration is refused, naming the key.
    let other = entry.run("trials = 6\n", &target(&shards[1], second, Existing::Resume), &hidden);
    assert!(other.is_err_and(|e| e.to_string().contains("`trials`")), "refused by its config");

    // The merge of the shards gives the whole run's files.
    let merged_dir = tmp.path().join("merged");
    let merged = registry.merge(&shards, &merged_dir, false).unwrap();
    assert_eq!(merged.experiment, tiny);
    for name in ["trials.csv", "curves.csv", "config.toml"] {
        assert_eq!(read(&merged_dir, name), read(&whole, name), "{name}");
    }
    // A registry without the experiment refuses its shards, naming it and the ones it has.
    let refused = standard::registry().merge(&shards, &tmp.path().join("nowhere"), false).err().unwrap().to_string();
    assert!(refused.contains("experiment chain-tiny") && refused.contains("chain-fig4"), "{refused}");

    // Regression: the experiment's CI-scale run is stored, matches itself, and a moved value is
    // reported in its own directory.
    let runs = Registry::new().with::<Tiny>().ci_runs().unwrap();
    assert_eq!(runs.len(), 1);
    let ci = tmp.path().join("ci");
    update(&ci, &runs).unwrap();
    assert!(check(&ci, &runs).unwrap().is_empty());
    let curves = read(&ci.join("chain-tiny"), "curves.csv");
    let mut lines: Vec<String> = curves.lines().map(str::to_string).collect();
    let cells: Vec<&str> = lines[1].split(',').collect();
    let header: Vec<&str> = lines[0].split(',').collect();
    let mean = header.iter().position(|&h| h == "mean").expect("a mean column");
    let moved: Vec<String> = cells
        .iter()
        .enumerate()
        .map(|(i, c)| if i == mean { format!("{}", c.parse::<f64>().unwrap() + 1.0) } else { c.to_string() })
        .collect();
    lines[1] = moved.join(",");
    std::fs::write(ci.join("chain-tiny/curves.csv"), lines.join("\n") + "\n").unwrap();
    let differences = check(&ci, &runs).unwrap();
    assert_eq!(differences.len(), 1, "exactly the moved value");
}

#[test]
fn the_standard_registry_holds_the_papers_experiments_once_each() {
    let registry = standard::registry();
    let names: Vec<String> = registry.entries().map(|e| e.experiment().to_string()).collect();
    assert_eq!(names, ["chain-fig23", "chain-fig4", "batting-fig6", "batting-sweep"]);
    // Their CI-scale runs are the directories under results/ci/.
    let stored = Path::new(env!("CARGO_MANIFEST_DIR")).join("results/ci");
    for name in &names {
        assert!(stored.join(name).join("summary.json").is_file(), "results/ci/{name}");
    }
}

#[test]
fn a_run_in_memory_layers_its_configuration_writes_nothing_and_equals_the_directory_run() {
    let registry = standard::registry().with::<Tiny>();
    let entry = registry.named(" chain-tiny").unwrap();
    let hidden = |_: &Experiment, _: usize| Progress::hidden();
    let keys: toml::Table = toml::from_str("trials = 4").unwrap();
    let sets = [("iterations".to_string(), "1".to_string())];
    let layers = Layers { file: Some("trials = 9\nseed = 3\n"), keys, sets: &sets };
    let run = entry.run_layered(None, &layers, &NoStore, &hidden).unwrap();
    // The keys beat the file; the file beats the defaults; `--set` comes last.
    for line in ["trials = 4", "seed = 3", "iterations = 1"] {
        assert!(run.config_toml.contains(line), "{line} in {}", run.config_toml);
    }
    let tmp = tempfile::tempdir().unwrap();
    entry.run(&run.config_toml, &target(tmp.path(), None, Existing::Refuse), &hidden).unwrap();
    let trials = run.output.csv_texts().into_iter().find(|(n, _)| n == "trials.csv").unwrap().1;
    assert_eq!(trials, read(tmp.path(), "trials.csv"), "the same rows as the run into a directory");
    // Loaded back through the registry, the directory gives the same typed tables and config.
    let loaded = registry.load(&[tmp.path().to_path_buf()]).unwrap();
    assert_eq!(loaded.config_toml, run.config_toml);
    assert_eq!(loaded.output.tables(), run.output.tables());
    let trials = run.output.table(ResultFile::Trials).unwrap();
    let kind = |name: &str| trials.columns().iter().find(|c| c.name == name).map(|c| c.values.kind());
    assert_eq!(
        (kind("trial"), kind("chosen_k"), kind("strategy")),
        (Some(Kind::Int), Some(Kind::OptInt), Some(Kind::Text))
    );
    assert_eq!(trials.rows(), trials.to_csv().lines().count() - 1);
    let e = standard::registry().load(&[tmp.path().to_path_buf()]).err().unwrap().to_string();
    assert!(e.contains("experiment chain-tiny") && e.contains("chain-fig4"), "{e}");
    let e = registry.load(&[tmp.path().join("absent")]).err().unwrap().to_string();
    assert!(e.contains("absent") && e.contains("manifest.json"), "{e}");

    // Refusals name what they refuse: the experiment, a preset it does not have, a layer's key.
    let e = registry.named("chain-fig5").err().unwrap().to_string();
    assert!(e.contains("chain-fig5") && e.contains("chain-fig4"), "{e}");
    let e = entry.run_layered(Some("paper"), &Layers::default(), &NoStore, &hidden).err().unwrap().to_string();
    assert!(e.contains("preset") && e.contains("no presets"), "{e}");
    let keys: toml::Table = toml::from_str("gama = 0.8").unwrap();
    let e = entry.run_layered(None, &Layers { keys, ..Layers::default() }, &NoStore, &hidden).err().unwrap();
    assert!(e.to_string().contains("gama") && e.to_string().contains("trials"), "{e}");
    let sets = [("trials".to_string(), "-1".to_string())];
    let e = entry.run_layered(None, &Layers { sets: &sets, ..Layers::default() }, &NoStore, &hidden).err().unwrap();
    assert!(e.to_string().starts_with("set trials=-1"), "{e}");
}

/// A store that keeps nothing and counts the jobs recorded, cancelling the run after `after`.
struct Counted {
    cancel: std::sync::Arc<Cancel>,
    after: usize,
    records: std::sync::atomic::AtomicUsize,
}

impl JobStore for Counted {
    fn finished(&self, _: &activepi::experiments::runs::job::Job) -> Option<Vec<TrialRow>> {
        None
    }
    fn record(&self, _: &activepi::experiments::runs::job::Job, _: &[TrialRow], _: f64) -> Result<(), StoreError> {
        if self.records.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1 >= self.after {
            self.cancel.cancel();
        }
        Ok(())
    }
}

#[test]
fn a_cancelled_run_starts_no_further_job_and_fails_as_interrupted() {
    let registry = standard::registry().with::<Tiny>();
    let entry = registry.named("chain-tiny").unwrap();
    let run = |after: usize| {
        let cancel = std::sync::Arc::new(Cancel::default());
        let store = Counted { cancel: std::sync::Arc::clone(&cancel), after, records: Default::default() };
        let progress = |_: &Experiment, _: usize| Progress::hidden().with_cancel(std::sync::Arc::clone(&cancel));
        let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        let result = pool.install(|| entry.run_layered(None, &Layers::default(), &store, &progress));
        (result, store.records.load(std::sync::atomic::Ordering::Relaxed))
    };
    let (whole, all) = run(usize::MAX);
    assert!(whole.is_ok() && all > 2, "{all} jobs");
    // Cancelled as the second job is recorded: that job is kept, none after it starts.
    let (cut, recorded) = run(2);
    let e = cut.err().unwrap();
    assert!(matches!(e, ExperimentError::Store(StoreError::Interrupted)), "{e}");
    assert_eq!(e.to_string(), "interrupted");
    assert_eq!(recorded, 2);
}

#[test]
fn the_batting_experiment_starts_from_its_presets() {
    let registry = standard::registry();
    let fig6 = registry.named("batting-fig6").unwrap();
    let hidden = |_: &Experiment, _: usize| Progress::hidden();
    let e = fig6.run_layered(Some("nope"), &Layers::default(), &NoStore, &hidden).err().unwrap().to_string();
    assert!(e.contains("nope") && e.contains("paper"), "{e}");
    // A scene key may drop `scene.`; a bad one is refused before anything runs.
    let sets = [("ball.distance".to_string(), "-1".to_string())];
    let e = fig6.run_layered(Some("ridge"), &Layers { sets: &sets, ..Layers::default() }, &NoStore, &hidden);
    let e = e.err().unwrap().to_string();
    assert!(e.contains("ball.distance") && e.contains("-1"), "{e}");
}

#[test]
fn figures_2_3_shard_resume_and_merge_into_the_files_of_the_whole_run() {
    let registry = standard::registry();
    let fig23 = registry.named("chain-fig23").unwrap();
    let hidden = |_: &Experiment, _: usize| Progress::hidden();
    let config = "trials = 5\nseed = 4\n";
    let tmp = tempfile::tempdir().unwrap();
    let whole = tmp.path().join("whole");
    fig23.run(config, &target(&whole, None, Existing::Refuse), &hidden).unwrap();
    let shards = [tmp.path().join("s1"), tmp.path().join("s2"), tmp.path().join("s3")];
    for (i, dir) in shards.iter().enumerate() {
        let shard = Some(Shard::new(i + 1, 3).unwrap());
        fig23.run(config, &target(dir, shard, Existing::Refuse), &hidden).unwrap();
    }
    let again = fig23.run(config, &target(&shards[2], Some(Shard::new(3, 3).unwrap()), Existing::Resume), &hidden);
    assert!(matches!(again.unwrap(), Outcome::AlreadyComplete));
    let merged = tmp.path().join("merged");
    registry.merge(&shards, &merged, false).unwrap();
    for name in ["trials.csv", "curves.csv", "config.toml"] {
        assert_eq!(read(&merged, name), read(&whole, name), "{name}");
    }
    // The whole run's trials.csv is Figures 2-3's own: one row per base policy, trial and k.
    let trials = read(&whole, "trials.csv");
    assert!(trials.starts_with("trial,base_policy,k,G,J,solver\n"), "{}", &trials[..60]);
    assert_eq!(trials.lines().count() - 1, 3 * 5 * 10);
    let summary = |dir: &Path| -> serde_json::Value { serde_json::from_str(&read(dir, "summary.json")).unwrap() };
    assert_eq!(summary(&merged)["claims"], summary(&whole)["claims"]);
}

/// Copies the directory `from` (and its `jobs/`) to `to`.
fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        if entry.file_type().unwrap().is_dir() {
            copy_dir(&entry.path(), &to.join(entry.file_name()));
        } else {
            std::fs::copy(entry.path(), to.join(entry.file_name())).unwrap();
        }
    }
}

/// The files a tiny run writes whose bytes are deterministic.
const TINY_FILES: [&str; 3] = ["trials.csv", "curves.csv", "config.toml"];

/// A whole tiny run of `config` into `dir/whole`, and the same run stopped before job `at` into
/// `dir/killed` (jobs `0..at` kept under `jobs/`, the manifest incomplete).
fn whole_and_killed(
    registry: &Registry,
    config: &str,
    dir: &Path,
    at: usize,
) -> (std::path::PathBuf, std::path::PathBuf) {
    let entry = registry.get(&Tiny::EXPERIMENT).unwrap();
    let hidden = |_: &Experiment, _: usize| Progress::hidden();
    let (whole, killed) = (dir.join("whole"), dir.join("killed"));
    entry.run(config, &target(&whole, None, Existing::Refuse), &hidden).unwrap();
    STOP_AT.with(|s| s.set(Some(at)));
    let stopped = entry.run(config, &target(&killed, None, Existing::Refuse), &hidden);
    STOP_AT.with(|s| s.set(None));
    assert!(matches!(stopped, Err(ExperimentError::Store(StoreError::Interrupted))), "{:?}", stopped.err());
    let kept = std::fs::read_dir(killed.join("jobs")).unwrap().count();
    assert_eq!(kept, at, "the stopped run kept jobs 0..{at}");
    (whole, killed)
}

/// Records `contents` as what job `id` wrote: its file and its digest in the manifest (a job
/// that itself wrote bad rows, which only the row checks can catch).
fn forge_job(dir: &Path, id: usize, contents: &str) {
    std::fs::write(dir.join(format!("jobs/{id}.csv")), contents).unwrap();
    let mut manifest: serde_json::Value = serde_json::from_str(&read(dir, "manifest.json")).unwrap();
    manifest["job_digests"][id.to_string()] = activepi::report::files::digest(contents.as_bytes()).into();
    std::fs::write(dir.join("manifest.json"), manifest.to_string()).unwrap();
}

/// The lines of a CSV text, and the text of some lines back.
fn lines(text: &str) -> Vec<String> {
    text.lines().map(str::to_string).collect()
}
fn text(lines: &[String]) -> String {
    lines.iter().map(|l| format!("{l}\n")).collect()
}

/// A NaN in place of the `performance` (5th) cell of line `i`.
fn with_nan(text: &str, i: usize) -> String {
    let mut l = lines(text);
    let mut cells: Vec<&str> = l[i].split(',').collect();
    cells[4] = "NaN";
    l[i] = cells.join(",");
    self::text(&l)
}

#[test]
fn a_resume_reruns_every_job_file_that_is_damaged_unrecorded_or_not_the_jobs_own() {
    let registry = standard::registry().with::<Tiny>();
    let entry = registry.get(&Tiny::EXPERIMENT).unwrap();
    let hidden = |_: &Experiment, _: usize| Progress::hidden();
    let config = "trials = 5\n";
    let tmp = tempfile::tempdir().unwrap();
    let (whole, killed) = whole_and_killed(&registry, config, tmp.path(), 9);
    let job = |id: usize| read(&killed, &format!("jobs/{id}.csv"));
    type Damage<'a> = Box<dyn Fn(&Path) + 'a>;
    let cases: Vec<(&str, usize, Damage<'_>, &str)> = vec![
        (
            "cut at a line end",
            3,
            Box::new(|d| {
                let l = lines(&job(3));
                std::fs::write(d.join("jobs/3.csv"), text(&l[..l.len() - 1])).unwrap()
            }),
            "altered or truncated since its job wrote it",
        ),
        (
            "a NaN",
            4,
            Box::new(|d| std::fs::write(d.join("jobs/4.csv"), with_nan(&job(4), 2)).unwrap()),
            "altered or truncated",
        ),
        (
            "unrecorded",
            5,
            Box::new(|d| {
                let mut m: serde_json::Value = serde_json::from_str(&read(d, "manifest.json")).unwrap();
                m["job_digests"].as_object_mut().unwrap().remove("5");
                std::fs::write(d.join("manifest.json"), m.to_string()).unwrap();
            }),
            "has no record that its job finished",
        ),
        (
            "written cut",
            6,
            Box::new(|d| {
                let l = lines(&job(6));
                forge_job(d, 6, &text(&l[..l.len() - 1]))
            }),
            "1 of its 3 rows missing, the first for point 0 trial 2 strategy k=1 iteration 2",
        ),
        (
            "written with a NaN",
            7,
            Box::new(|d| forge_job(d, 7, &with_nan(&job(7), 1))),
            "performance is NaN (not finite)",
        ),
        (
            "written swapped",
            8,
            Box::new(|d| {
                let mut l = lines(&job(8));
                l.swap(2, 3);
                forge_job(d, 8, &text(&l))
            }),
            "out of order: iteration 1 after 2",
        ),
        (
            "written twice",
            1,
            Box::new(|d| {
                let mut l = lines(&job(1));
                l.insert(2, l[1].clone());
                forge_job(d, 1, &text(&l))
            }),
            "an extra or repeated row",
        ),
        (
            "another job's rows",
            2,
            Box::new(|d| forge_job(d, 2, &job(0))),
            "an extra or repeated row for point 0 trial 0 strategy k=1",
        ),
        ("not a table", 0, Box::new(|d| forge_job(d, 0, "point,trial\n0,0\n")), "unexpected columns"),
    ];
    for (what, id, damage, fault) in cases {
        let dir = tmp.path().join(what.replace(' ', "-"));
        copy_dir(&killed, &dir);
        damage(&dir);
        let outcome = entry.run(config, &target(&dir, None, Existing::Resume), &hidden).unwrap();
        let Outcome::Finished { reran, .. } = outcome else { panic!("{what}: the run was complete") };
        assert_eq!(reran.len(), 1, "{what}: {reran:?}");
        assert_eq!(reran[0].file, Path::new(&format!("jobs/{id}.csv")), "{what}");
        assert!(reran[0].to_string().contains(fault), "{what}: {}", reran[0]);
        for name in TINY_FILES {
            assert_eq!(read(&dir, name), read(&whole, name), "{what}: {name} differs from the uninterrupted run's");
        }
    }
    // Undamaged, nothing is rerun.
    let clean = tmp.path().join("clean");
    copy_dir(&killed, &clean);
    let outcome = entry.run(config, &target(&clean, None, Existing::Resume), &hidden).unwrap();
    assert!(matches!(outcome, Outcome::Finished { reran, .. } if reran.is_empty()));
}

/// One way of damaging a file: what the property suite does to job files and shards.
#[derive(Clone, Debug)]
enum Harm {
    /// Cut at byte `at` (as a share of the length).
    Truncate(f64),
    /// A NaN in a row's performance (row as a share of the rows).
    Nan(f64),
    /// Two rows swapped.
    Swap(f64, f64),
    /// A row written twice.
    Duplicate(f64),
    /// Another file's contents.
    Other,
}

fn harm(text: &str, harm: &Harm, other: &str) -> String {
    let l = lines(text);
    let row = |f: f64| 1 + ((l.len() - 1) as f64 * f) as usize % (l.len() - 1);
    match *harm {
        Harm::Truncate(f) => text[..(text.len() as f64 * f) as usize].to_string(),
        Harm::Nan(f) => with_nan(text, row(f)),
        Harm::Swap(a, b) => {
            let mut l = l.clone();
            l.swap(row(a), row(b));
            self::text(&l)
        }
        Harm::Duplicate(f) => {
            let mut l = l.clone();
            l.insert(row(f), l[row(f)].clone());
            self::text(&l)
        }
        Harm::Other => other.to_string(),
    }
}

/// A small Figure 4 run (it has claims, which the gate compares), made once for every case.
fn fig4_run() -> &'static Path {
    static RUN: std::sync::OnceLock<std::path::PathBuf> = std::sync::OnceLock::new();
    RUN.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap().keep().join("fig4");
        let hidden = |_: &Experiment, _: usize| Progress::hidden();
        let fig4 = standard::registry();
        let fig4 = fig4.named("chain-fig4").unwrap();
        fig4.run("trials = 6\niterations = 2\n", &target(&dir, None, Existing::Refuse), &hidden).unwrap();
        dir
    })
}

fn harms() -> impl proptest::strategy::Strategy<Value = Harm> {
    use proptest::prelude::*;
    prop_oneof![
        (0.0..1.0f64).prop_map(Harm::Truncate),
        (0.0..1.0f64).prop_map(Harm::Nan),
        (0.0..1.0f64, 0.0..1.0f64).prop_map(|(a, b)| Harm::Swap(a, b)),
        (0.0..1.0f64).prop_map(Harm::Duplicate),
        Just(Harm::Other),
    ]
}

proptest::proptest! {
    #![proptest_config(proptest::test_runner::Config { cases: 24, failure_persistence: None, ..Default::default() })]

    /// Damage at random, to job files a resume finds (with or without the job's own record of
    /// them), to a shard a merge reads and to a run the gate reads: each gives the uninterrupted
    /// run's bytes or a refusal, never a different result.
    #[test]
    fn damage_gives_the_uninterrupted_bytes_or_a_refusal(
        job in 0usize..9, other in 0usize..9, hurt in harms(), forged in proptest::bool::ANY, shard in 0usize..2,
    ) {
        let registry = standard::registry().with::<Tiny>();
        let entry = registry.get(&Tiny::EXPERIMENT).unwrap();
        let hidden = |_: &Experiment, _: usize| Progress::hidden();
        let config = "trials = 5\n";
        let tmp = tempfile::tempdir().unwrap();
        let (whole, killed) = whole_and_killed(&registry, config, tmp.path(), 9);

        // A resume over a damaged job file.
        let name = format!("jobs/{job}.csv");
        let damaged = harm(&read(&killed, &name), &hurt, &read(&killed, &format!("jobs/{other}.csv")));
        match forged {
            true => forge_job(&killed, job, &damaged),
            false => std::fs::write(killed.join(&name), &damaged).unwrap(),
        }
        let resumed = entry.run(config, &target(&killed, None, Existing::Resume), &hidden);
        proptest::prop_assert!(resumed.is_ok(), "a damaged job file stopped the resume: {:?}", resumed.err());
        for f in TINY_FILES {
            proptest::prop_assert_eq!(read(&killed, f), read(&whole, f), "{} after {:?}", f, hurt);
        }

        // A merge of two shards, one of them damaged.
        let shards = [tmp.path().join("s1"), tmp.path().join("s2")];
        for (i, dir) in shards.iter().enumerate() {
            entry.run(config, &target(dir, Some(Shard::new(i + 1, 2).unwrap()), Existing::Refuse), &hidden).unwrap();
        }
        let trials = read(&shards[shard], "trials.csv");
        std::fs::write(shards[shard].join("trials.csv"), harm(&trials, &hurt, &read(&shards[1 - shard], "trials.csv"))).unwrap();
        let merged = tmp.path().join("merged");
        match registry.merge(&shards, &merged, false) {
            Ok(_) => for f in TINY_FILES {
                proptest::prop_assert_eq!(read(&merged, f), read(&whole, f), "merged {} after {:?}", f, hurt);
            },
            Err(e) => proptest::prop_assert!(e.to_string().contains(&shards[shard].display().to_string()), "{}", e),
        }

        // The gate over a damaged copy of a Figure 4 run: refused (altered, or one run given twice).
        let fig4 = fig4_run();
        let copy = tmp.path().join("copy");
        copy_dir(fig4, &copy);
        std::fs::write(copy.join("trials.csv"), harm(&read(fig4, "trials.csv"), &hurt, &trials)).unwrap();
        let gated = activepi::experiments::runs::equivalence::gate(&registry, fig4, &copy, activepi::experiments::runs::equivalence::Scope::Whole);
        let refused = gated.err().map(|e| e.to_string()).unwrap_or_default();
        proptest::prop_assert!(
            refused.contains("trials.csv was altered or truncated") || refused.contains("hold one run"),
            "the gate after {:?}: {}", hurt, refused
        );
    }
}
