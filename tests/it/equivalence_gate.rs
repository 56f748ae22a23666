//! The equivalence gate (`activepi equivalence OLD NEW`, docs/choices.md §4) on the stored
//! 2,400-trial `paper` run of the old J (`decisive-trace/paper`): a run of another build with the
//! same numbers passes bit for bit; a shift of one strategy's final level beyond the margin, or one
//! moved verdict, fails the gate; one run given twice, a file edited after its run, and runs of two
//! configurations or two experiments are refused.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use flate2::read::GzDecoder;
use flate2::write::GzEncoder;
use std::io::{Read, Write};

fn paper() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("results/studies/batting/decisive-trace/paper")
}

fn gate(old: &Path, new: &Path) -> (Option<i32>, String) {
    gate_with(old, new, &[])
}

fn gate_with(old: &Path, new: &Path, flags: &[&str]) -> (Option<i32>, String) {
    let out: Output = Command::new(env!("CARGO_BIN_EXE_activepi"))
        .arg("equivalence")
        .args([old, new])
        .args(flags)
        .output()
        .expect("the binary runs");
    (out.status.code(), String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr))
}

/// A copy of the paper run in a fresh directory, with `edit` applied to its trials and claims,
/// written by another build: its manifest records the edited files and a build of its own, as a
/// run of that build would.
fn copy(name: &str, edit: impl Fn(String, String) -> (String, String)) -> PathBuf {
    let dir = copy_unsealed(name, edit);
    let path = dir.join("manifest.json");
    let mut manifest: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    manifest["provenance"] = serde_json::json!({
        "commit": "f".repeat(40), "dirty": false,
        "numerical_path": {"solver": "another build", "linear_algebra": "another build"}
    });
    let mut trials = String::new();
    GzDecoder::new(std::fs::File::open(dir.join("trials.csv.gz")).unwrap()).read_to_string(&mut trials).unwrap();
    for (file, text) in
        [("trials.csv", trials), ("claims.csv", std::fs::read_to_string(dir.join("claims.csv")).unwrap())]
    {
        let entry = activepi::experiments::runs::store::FileEntry::of(file, text.as_bytes());
        manifest["files"][file] = serde_json::to_value(entry).unwrap();
    }
    std::fs::write(&path, serde_json::to_string_pretty(&manifest).unwrap()).unwrap();
    dir
}

/// Records `config.toml` of `dir` in its manifest, as a run that wrote it would.
fn reseal_config(dir: &Path) {
    let path = dir.join("manifest.json");
    let mut manifest: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let text = std::fs::read(dir.join("config.toml")).unwrap();
    let entry = activepi::experiments::runs::store::FileEntry::of("config.toml", &text);
    manifest["config_digest"] = serde_json::Value::String(entry.digest.clone());
    manifest["files"]["config.toml"] = serde_json::to_value(entry).unwrap();
    std::fs::write(&path, serde_json::to_string_pretty(&manifest).unwrap()).unwrap();
}

/// A copy of the paper run with `edit` applied to its trials and claims, its manifest as it was.
fn copy_unsealed(name: &str, edit: impl Fn(String, String) -> (String, String)) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("activepi-gate-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for f in ["manifest.json", "config.toml", "summary.json"] {
        std::fs::copy(paper().join(f), dir.join(f)).unwrap();
    }
    let mut trials = String::new();
    GzDecoder::new(std::fs::File::open(paper().join("trials.csv.gz")).unwrap()).read_to_string(&mut trials).unwrap();
    let claims = std::fs::read_to_string(paper().join("claims.csv")).unwrap();
    let (trials, claims) = edit(trials, claims);
    let mut gz = GzEncoder::new(Vec::new(), flate2::Compression::fast());
    gz.write_all(trials.as_bytes()).unwrap();
    std::fs::write(dir.join("trials.csv.gz"), gz.finish().unwrap()).unwrap();
    std::fs::write(dir.join("claims.csv"), claims).unwrap();
    dir
}

#[test]
fn a_run_of_another_build_with_the_same_numbers_passes_bit_for_bit() {
    let same = copy("same", |trials, claims| (trials, claims));
    let (code, text) = gate(&paper(), &same);
    assert_eq!(code, Some(0), "{text}");
    assert!(text.contains("gate: passes") && text.contains("claims: 16 verdicts, 0 moved"), "{text}");
    assert_eq!(text.matches("equivalent (bit-identical)").count(), 30, "6 strategies × 5 iterations: {text}");
    let _ = std::fs::remove_dir_all(same);
}

#[test]
fn one_run_given_twice_or_copied_is_refused() {
    let (code, text) = gate(&paper(), &paper());
    assert_eq!(code, Some(2), "{text}");
    assert!(text.contains("is given as both OLD and NEW"), "{text}");
    // A copy keeps its build and its digests: still one run.
    let copied = copy_unsealed("copied", |trials, claims| (trials, claims));
    let (code, text) = gate(&paper(), &copied);
    assert_eq!(code, Some(2), "{text}");
    assert!(text.contains("hold one run: the same build wrote both"), "{text}");
    let _ = std::fs::remove_dir_all(copied);
}

#[test]
fn a_file_edited_after_its_run_is_refused_naming_it() {
    // One trial's performance changed in the copy; its manifest still records the original.
    let edited =
        copy_unsealed("edited", |trials, claims| (trials.replacen("\n0,0,k=1,0,", "\n0,0,k=1,0,1", 1), claims));
    let (code, text) = gate(&paper(), &edited);
    assert_eq!(code, Some(2), "{text}");
    assert!(text.contains("trials.csv was altered or truncated since it was written"), "{text}");
    let claims = copy("claims", |trials, claims| (trials, claims));
    std::fs::write(claims.join("claims.csv"), "claim,comparison,verdict\n").unwrap();
    let (code, text) = gate(&paper(), &claims);
    assert_eq!(code, Some(2), "{text}");
    assert!(text.contains("claims.csv was altered or truncated"), "{text}");
    for dir in [edited, claims] {
        let _ = std::fs::remove_dir_all(dir);
    }
}

#[test]
fn runs_of_two_experiments_are_refused_naming_both() {
    let results = Path::new(env!("CARGO_MANIFEST_DIR")).join("results");
    let (code, text) = gate(&results.join("chain-fig4"), &results.join("chain-fig23"));
    assert_eq!(code, Some(2), "{text}");
    assert!(
        text.contains("the runs are of two experiments: chain-fig4 in") && text.contains("chain-fig23 in"),
        "{text}"
    );
}

#[test]
fn a_shift_beyond_the_margin_or_a_moved_verdict_fails_the_gate() {
    // AL's final level (iteration 4, mean 93.4, margin 1.40) raised by 2 in every trial.
    let shifted = copy("shifted", |trials, claims| {
        let mut lines: Vec<String> = trials.lines().map(str::to_string).collect();
        for line in lines.iter_mut().skip(1) {
            let mut cells: Vec<String> = line.split(',').map(str::to_string).collect();
            if cells[2] == "AL" && cells[3] == "4" {
                cells[4] = (cells[4].parse::<f64>().unwrap() + 2.0).to_string();
            }
            *line = cells.join(",");
        }
        (lines.join("\n") + "\n", claims)
    });
    let (code, text) = gate(&paper(), &shifted);
    assert_eq!(code, Some(1), "{text}");
    let al4 = text.lines().find(|l| l.starts_with("AL") && l.split_whitespace().nth(1) == Some("4")).unwrap();
    assert!(al4.contains("NOT equivalent") && al4.contains("+2.000"), "{al4}");
    assert_eq!(text.matches("NOT equivalent").count(), 1, "{text}");
    assert!(text.contains("gate: FAILS"), "{text}");

    let moved = copy("moved", |trials, claims| (trials, claims.replacen(",undecided,", ",holds,", 1)));
    let (code, text) = gate(&paper(), &moved);
    assert_eq!(code, Some(1), "{text}");
    assert!(text.contains("1 moved") && text.contains("undecided -> holds"), "{text}");
    for dir in [shifted, moved] {
        let _ = std::fs::remove_dir_all(dir);
    }
}

#[test]
fn runs_of_two_configurations_are_refused_with_the_key_that_differs() {
    let other = paper().with_file_name("height-0.33");
    let (code, text) = gate(&paper(), &other);
    assert_eq!(code, Some(2), "{text}");
    assert!(text.contains("config key `scene.arm.height` is 0.35"), "{text}");
}

#[test]
fn a_key_added_after_the_old_run_counts_at_its_default_and_is_named() {
    // The stored run's config.toml predates keys that today's build writes; a run of today's
    // build writes them all. The gate compares both over today's defaults.
    let completed = copy("completed", |trials, claims| (trials, claims));
    let text = std::fs::read_to_string(paper().join("config.toml")).unwrap();
    let registry = activepi::experiments::standard::registry();
    let resolved = registry.named("batting-fig6").unwrap().resolve(&text).unwrap();
    assert_ne!(resolved, text, "the stored configuration lacks keys of today's build");
    std::fs::write(completed.join("config.toml"), &resolved).unwrap();
    reseal_config(&completed);
    let (code, out) = gate(&paper(), &completed);
    assert_eq!(code, Some(0), "{out}");
    let old = out.lines().find(|l| l.starts_with("old: its config.toml lacks")).expect("the old run's keys named");
    assert!(old.contains("scene.") && old.ends_with("compared at today's defaults"), "{old}");
    assert!(!out.contains("new: its config.toml lacks"), "{out}");
    // A value that differs is still refused, the key named.
    std::fs::write(completed.join("config.toml"), resolved.replacen("gamma = 0.95", "gamma = 0.9", 1)).unwrap();
    reseal_config(&completed);
    let (code, out) = gate(&paper(), &completed);
    assert_eq!(code, Some(2), "{out}");
    assert!(out.contains("config key `gamma`"), "{out}");
    let _ = std::fs::remove_dir_all(completed);
}

#[test]
fn with_common_the_gate_compares_the_strategies_and_claims_both_runs_hold_and_names_the_rest() {
    // The new run lacks `random` (its rows and its claim): refused as a whole, compared with --common.
    let fewer = copy("fewer", |trials, claims| {
        let trials: Vec<&str> = trials.lines().filter(|l| l.split(',').nth(2) != Some("random")).collect();
        let claims: Vec<&str> = claims.lines().filter(|l| !l.contains("AL - random @")).collect();
        (trials.join("\n") + "\n", claims.join("\n") + "\n")
    });
    let (code, text) = gate(&paper(), &fewer);
    assert_eq!(code, Some(2), "{text}");
    assert!(text.contains("different strategies or iterations"), "{text}");
    let (code, text) = gate_with(&paper(), &fewer, &["--common"]);
    assert_eq!(code, Some(0), "{text}");
    let left = text.lines().find(|l| l.starts_with("left out, only in the old run:")).expect("the rest named");
    assert!(left.contains("random;") && left.contains("AL beats a passive baseline / AL - random @4"), "{left}");
    assert_eq!(text.matches("equivalent (bit-identical)").count(), 25, "5 strategies × 5 iterations: {text}");
    assert!(!text.lines().any(|l| l.starts_with("random ")), "{text}");
    let _ = std::fs::remove_dir_all(fewer);
}
