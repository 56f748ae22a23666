//! Regression against the stored CI-scale curves under `results/ci/`: every CSV value
//! of every experiment must match to 1e-9 relative; a perturbed stored value must be reported.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use activepi::experiments::runs::regression::{check, CiRun};
use activepi::experiments::standard;
use activepi::report::diff::render;

fn suite() -> &'static [CiRun] {
    static SUITE: OnceLock<Vec<CiRun>> = OnceLock::new();
    SUITE.get_or_init(|| standard::registry().ci_runs().expect("the CI-scale suite runs"))
}

fn stored() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("results/ci")
}

#[test]
fn every_ci_scale_experiment_matches_its_stored_files() {
    let differences = check(&stored(), suite()).expect("stored files are readable");
    assert!(
        differences.is_empty(),
        "{} values moved:\n{}regenerate with `activepi regress --update` (or `make results`) if intended",
        differences.len(),
        render(&differences, 40)
    );
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), target).unwrap();
        }
    }
}

#[test]
fn a_perturbed_stored_value_is_reported_with_its_place_and_size() {
    let tmp = tempfile::tempdir().unwrap();
    copy_dir(&stored(), tmp.path());
    let path = tmp.path().join("batting-fig6/curves.csv");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut cells: Vec<String> = lines[3].split(',').map(String::from).collect();
    let mean: f64 = cells[3].parse().unwrap();
    cells[3] = (mean * (1.0 + 1e-6)).to_string();
    lines[3] = cells.join(",");
    std::fs::write(&path, lines.join("\n") + "\n").unwrap();

    let differences = check(tmp.path(), suite()).unwrap();
    assert_eq!(differences.len(), 1, "{}", render(&differences, 10));
    let d = &differences[0];
    assert_eq!((d.file.as_str(), d.row, d.column.as_str()), ("batting-fig6/curves.csv", 3, "mean"));
    let rel = d.relative().unwrap();
    assert!((rel - 1e-6).abs() < 1e-8, "relative difference {rel}");
    assert!(render(&differences, 10).contains("batting-fig6/curves.csv"));
}

#[test]
fn a_summary_number_that_moved_is_reported_by_its_dotted_path() {
    // The sweep once wrote the wrong reward_samples to summary.json while every CSV was right.
    let tmp = tempfile::tempdir().unwrap();
    copy_dir(&stored(), tmp.path());
    let path = tmp.path().join("batting-sweep/summary.json");
    let mut summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let samples = summary["reward_samples"].as_u64().unwrap();
    summary["reward_samples"] = serde_json::json!(samples * 2 / 3);
    std::fs::write(&path, serde_json::to_string_pretty(&summary).unwrap()).unwrap();
    let differences = check(tmp.path(), suite()).unwrap();
    assert_eq!(differences.len(), 1, "{}", render(&differences, 10));
    let d = &differences[0];
    assert_eq!((d.file.as_str(), d.column.as_str()), ("batting-sweep/summary.json", "reward_samples"));
    assert_eq!(d.fresh, samples.to_string());
}
