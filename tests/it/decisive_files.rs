//! The decisive batting runs (docs/batting-study.md §5) under `results/studies/batting/decisive/`
//! (the stable J) and `results/studies/batting/decisive-trace/` (the old, trace form of J, kept as
//! they were written) keep their trials gzip-compressed; `activepi merge DIR` on a stable-J run
//! recomputes, from its trials and configuration alone, exactly the claims and curves stored
//! beside it (the archived runs' claims follow the claim rules of their day).

use std::path::{Path, PathBuf};
use std::process::Command;

/// The run directories under `results/studies/batting/<folder>`.
fn runs_in(folder: &str) -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("results/studies/batting").join(folder);
    let mut runs: Vec<PathBuf> = std::fs::read_dir(&root)
        .expect("the decisive runs are committed")
        .map(|e| e.unwrap().path())
        .filter(|p| p.join("claims.csv").exists() || p.join("finals.csv").exists())
        .collect();
    runs.sort();
    runs
}

#[test]
fn every_decisive_run_keeps_compressed_trials_within_10_mb() {
    let (stable, trace) = (runs_in("decisive"), runs_in("decisive-trace"));
    assert!(!stable.is_empty() && trace.len() >= 8, "{stable:?} {trace:?}");
    for run in stable.iter().chain(&trace) {
        assert!(run.join("trials.csv.gz").exists() && !run.join("trials.csv").exists(), "{}", run.display());
        let bytes: u64 = std::fs::read_dir(run).unwrap().map(|e| e.unwrap().metadata().unwrap().len()).sum();
        assert!(bytes <= 10_000_000, "{} holds {bytes} bytes", run.display());
    }
}

#[test]
fn merging_a_decisive_run_recomputes_its_stored_claims_and_curves_from_its_compressed_trials() {
    let tmp = std::env::temp_dir().join(format!("activepi-decisive-{}", std::process::id()));
    for run in runs_in("decisive") {
        let out = tmp.join(run.file_name().unwrap());
        let status = Command::new(env!("CARGO_BIN_EXE_activepi"))
            .args(["merge", run.to_str().unwrap(), "--out", out.to_str().unwrap(), "--force"])
            .output()
            .expect("the binary runs");
        assert!(status.status.success(), "{}: {}", run.display(), String::from_utf8_lossy(&status.stderr));
        for name in ["claims.csv", "claims-discounted.csv", "curves.csv", "finals.csv", "grid.csv", "sweep.csv"] {
            if run.join(name).exists() {
                let stored = std::fs::read(run.join(name)).unwrap();
                let fresh = std::fs::read(out.join(name)).unwrap();
                assert!(stored == fresh, "{}/{name} does not recompute from its trials", run.display());
            }
        }
    }
    let _ = std::fs::remove_dir_all(&tmp);
}
