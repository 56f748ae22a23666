//! An experiment of this test's own, registered as docs/adding-an-experiment.md says, and run,
//! sharded, resumed, merged and regressed through the registry as the front ends do.

use std::path::Path;
use std::sync::Arc;

use activepi::environments::chain_walk::{ChainBasis, ChainModel, ChainWalk, NUM_ACTIONS};
use activepi::experiments::config::checked::{count, Check, Checked, ConfigError};
use activepi::experiments::config::file::Layered;
use activepi::experiments::error::ExperimentError;
use activepi::experiments::results::rows::TrialRow;
use activepi::experiments::results::summary::{single_point_output, FigureSpec};
use activepi::experiments::runs::job::Shard;
use activepi::experiments::runs::protocol::{Outcome, Plan, Protocol, Target};
use activepi::experiments::runs::registry::Registry;
use activepi::experiments::runs::regression::{check, update};
use activepi::experiments::runs::runner::{run_jobs, Measurement, Point};
use activepi::experiments::runs::store::{Existing, JobStore};
use activepi::experiments::standard;
use activepi::experiments::{Experiment, RunOutput};
use activepi::learning::iteration::{ApiParams, Learner, Strategy};
use activepi::learning::policy::{CandidateSpec, Policy};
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

const METRICS: [&str; 1] = ["performance"];

fn candidates() -> Vec<CandidateSpec> {
    vec![
        CandidateSpec { epsilon: 0.2, alpha: Some(0), mu: 0.9 },
        CandidateSpec { epsilon: 0.2, alpha: Some(1), mu: 0.9 },
    ]
}

struct Tiny;

impl Protocol for Tiny {
    type Config = TinyConfig;
    const EXPERIMENT: Experiment = Experiment::named("chain-tiny");
    const ABOUT: &'static str = "a test's own chain-walk experiment";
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
                names: METRICS.to_vec(),
                metrics: Arc::new(|perf, _| vec![perf.mean_discounted]),
                test_policy: None,
                rollout: None,
            },
        };
        run_jobs(&[point], cfg.seed, cfg.trials, shard, store, progress)
    }
    fn output(_: &Checked<TinyConfig>, rows: &[TrialRow]) -> Result<RunOutput, ExperimentError> {
        let figure = FigureSpec {
            file: "tiny",
            title: "A tiny experiment",
            panels: vec![("performance", "Performance".to_string(), "performance")],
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
    assert!(matches!(outcome, Outcome::Finished(m) if m.experiment == tiny && m.complete));
    assert!(read(&whole, "config.toml").contains("trials = 5"));
    let trials = read(&whole, "trials.csv");
    assert_eq!(trials.lines().count() - 1, 5 * 3 * 3, "5 trials x 3 strategies x iterations 0..=2");

    // Two shards; the second is stopped (its manifest marked incomplete) and resumed.
    let shards = [tmp.path().join("s1"), tmp.path().join("s2")];
    for (i, dir) in shards.iter().enumerate() {
        let shard = Some(Shard { index: i + 1, count: 2 });
        entry.run(config, &target(dir, shard, Existing::Refuse), &hidden).unwrap();
    }
    let second = Some(Shard { index: 2, count: 2 });
    let again = entry.run(config, &target(&shards[1], second, Existing::Resume), &hidden).unwrap();
    assert!(matches!(again, Outcome::AlreadyComplete));
    let before = read(&shards[1], "trials.csv");
    let manifest = read(&shards[1], "manifest.json").replace("\"complete\": true", "\"complete\": false");
    std::fs::write(shards[1].join("manifest.json"), manifest).unwrap();
    let resumed = entry.run(config, &target(&shards[1], second, Existing::Resume), &hidden).unwrap();
    assert!(matches!(resumed, Outcome::Finished(m) if m.complete));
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
