//! LSPI on Lagoudakis & Parr's inverted pendulum (docs/pendulum.md): the paper's claim at a
//! reduced scale (more random episodes, more runs that balance), exact values against a stored
//! file, the stored experiment's own claim, and bad input.

use std::path::Path;
use std::process::Command;

use activepi::experiments::config::checked::Checked;
use activepi::experiments::pendulum::{files, run_rows, PendulumConfig};
use activepi::report::progress::Progress;

fn config(runs: usize, episodes: &[usize]) -> Checked<PendulumConfig> {
    Checked::new(PendulumConfig { runs, episodes: episodes.to_vec(), ..PendulumConfig::default() }).unwrap()
}

/// The share of runs at `episodes` that balanced every test step, from a `curve.csv` text.
fn share(curve: &str, episodes: usize) -> f64 {
    let line = curve.lines().find(|l| l.starts_with(&format!("{episodes},"))).unwrap();
    line.split(',').nth(4).unwrap().parse().unwrap()
}

fn file(files: &[(String, Vec<u8>)], name: &str) -> String {
    String::from_utf8(files.iter().find(|(n, _)| n == name).unwrap().1.clone()).unwrap()
}

#[test]
fn more_random_episodes_make_lspi_balance_in_more_runs() {
    let cfg = config(40, &[50, 1000]);
    let rows = run_rows(&cfg, &Progress::hidden()).unwrap();
    let curve = file(&files(&cfg, &rows).unwrap(), "curve.csv");
    let (few, many) = (share(&curve, 50), share(&curve, 1000));
    assert!(many >= 0.75 && many - few >= 0.4, "balanced in {few} of the runs at 50 episodes, {many} at 1000");
    // Every test is capped at 3,000 steps, and a run that balanced them all says so.
    assert!(rows.iter().all(|r| r.balanced <= 3000) && rows.iter().any(|r| r.balanced == 3000));
    // Rows that leave a count without runs have no curve.
    let e = files(&cfg, &rows[..40]).unwrap_err().to_string();
    assert!(e.contains("1000 training episodes"), "{e}");
}

#[test]
fn a_small_run_gives_the_stored_rows_on_any_thread_count() {
    let cfg = config(8, &[50, 1000]);
    let stored =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/pendulum-lspi-runs.csv"))
            .unwrap();
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let rows = pool.install(|| run_rows(&cfg, &Progress::hidden())).unwrap();
        assert_eq!(file(&files(&cfg, &rows).unwrap(), "runs.csv"), stored, "{threads} thread(s)");
    }
}

#[test]
fn the_stored_experiment_balances_every_step_in_most_runs_at_1000_episodes() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("results/pendulum-lspi");
    let curve = std::fs::read_to_string(dir.join("curve.csv")).unwrap();
    assert!(curve.lines().skip(1).all(|l| l.ends_with(",100")), "100 runs per count: {curve}");
    assert!(share(&curve, 1000) >= 0.85, "{curve}");
    assert!(share(&curve, 1000) - share(&curve, 50) >= 0.5, "{curve}");
    // The stored files are the run of the stored configuration.
    let text = std::fs::read_to_string(dir.join("config.toml")).unwrap();
    let cfg: PendulumConfig = activepi::experiments::config::file::Layered::from_toml(&text).unwrap();
    assert_eq!(cfg, PendulumConfig::default());
}

#[test]
fn bad_values_are_refused_with_exit_code_2_and_nothing_written() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    for (args, words) in [
        (vec!["--runs", "0"], vec!["`runs`", "0"]),
        (vec!["--episodes", "100,50"], vec!["`episodes.2`", "ascending"]),
        (vec!["--test-steps", "0"], vec!["`test_steps`"]),
        (vec!["--episodes", "0"], vec!["`episodes.1`"]),
    ] {
        let run = Command::new(env!("CARGO_BIN_EXE_activepi"))
            .args(["pendulum", "lspi", "--quiet", "--out", out.to_str().unwrap()])
            .args(&args)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(words.iter().all(|w| stderr.contains(w)), "{args:?}: {stderr}");
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
    let toml = tmp.path().join("bad.toml");
    std::fs::write(&toml, "[lspi]\ngamma = 1.5\n").unwrap();
    let run = Command::new(env!("CARGO_BIN_EXE_activepi"))
        .args(["pendulum", "lspi", "--quiet", "--out", out.to_str().unwrap(), "--config", toml.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&run.stderr).contains("`gamma`: 1.5"), "{}", String::from_utf8_lossy(&run.stderr));
}
