//! The command line as a user meets it: determinism across thread counts, validation with exit
//! code 2 and no output, and the paper's claims at reduced scale with fixed seeds.

use std::path::Path;
use std::process::{Command, Output};

fn activepi(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_activepi")).args(args).output().expect("the binary runs")
}

fn read(dir: &Path, name: &str) -> Vec<u8> {
    std::fs::read(dir.join(name)).unwrap_or_else(|e| panic!("{}: {e}", dir.join(name).display()))
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_slice(&read(dir, "summary.json")).unwrap()
}

#[test]
fn serial_and_two_thread_runs_write_byte_identical_csv_files() {
    let tmp = tempfile::tempdir().unwrap();
    for (cmd, files) in [
        (vec!["chain", "fig4", "--trials", "8"], vec!["curves.csv", "trials.csv", "config.toml", "figure4.svg", "figure4.png"]),
        (vec!["chain", "fig23", "--trials", "6"], vec!["curves.csv", "trials.csv", "config.toml"]),
        (vec!["batting", "fig6", "--trials", "2", "--iterations", "1", "--criterion-repeats", "2"], vec!["curves.csv", "trials.csv"]),
    ] {
        let mut dirs = Vec::new();
        for threads in ["1", "2"] {
            let dir = tmp.path().join(format!("{}-{threads}", cmd[1]));
            let mut args = cmd.clone();
            args.extend(["--threads", threads, "--quiet", "--out", dir.to_str().unwrap()]);
            let out = activepi(&args);
            assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
            dirs.push(dir);
        }
        for f in &files {
            assert!(read(&dirs[0], f) == read(&dirs[1], f), "{} {f} differs between 1 and 2 threads", cmd[1]);
        }
        let figure = std::fs::read_dir(&dirs[0]).unwrap().filter_map(Result::ok).find(|e| e.file_name().to_string_lossy().ends_with(".png"));
        let png = read(&dirs[0], &figure.expect("a PNG figure is written").file_name().to_string_lossy());
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "the PNG figure has the PNG signature");
        let (a, b) = (summary(&dirs[0]), summary(&dirs[1]));
        let strip = |mut v: serde_json::Value| {
            v.as_object_mut().unwrap().remove("timing");
            v
        };
        assert_eq!(strip(a), strip(b), "summaries differ beyond timing");
    }
}

#[test]
fn bad_input_exits_2_names_the_parameter_and_creates_no_output() {
    let tmp = tempfile::tempdir().unwrap();
    let bad_config = tmp.path().join("bad.toml");
    std::fs::write(&bad_config, "trials = 3\nbogus_key = 1\n").unwrap();
    let tau_config = tmp.path().join("tau.toml");
    std::fs::write(&tau_config, "improvement = { kind = \"softmax\", tau = -1.0 }\n").unwrap();
    let eps_config = tmp.path().join("eps.toml");
    std::fs::write(&eps_config, "[[candidates]]\nepsilon = 1.5\nalpha = 1\nmu = 0.8\n").unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["chain", "fig4", "--trials", "0"], "trials"),
        (vec!["chain", "fig4", "--trials", "-3"], "--trials"),
        (vec!["chain", "fig23", "--episodes", "0"], "episodes"),
        (vec!["chain", "fig4", "--ridge", "-0.1"], "ridge"),
        (vec!["chain", "fig4", "--ridge", "NaN"], "ridge"),
        (vec!["chain", "fig4", "--nu", "1.5"], "nu"),
        (vec!["chain", "fig4", "--gamma", "nan"], "gamma"),
        (vec!["chain", "fig4", "--config", bad_config.to_str().unwrap()], "bogus_key"),
        (vec!["chain", "fig4", "--config", eps_config.to_str().unwrap()], "epsilon"),
        (vec!["chain", "fig4", "--config", tau_config.to_str().unwrap()], "improvement.tau"),
        (vec!["chain", "fig4", "--config", "/nonexistent/file.toml"], "--config"),
        (vec!["chain", "fig4", "--no-such-flag"], "--no-such-flag"),
        (vec!["batting", "fig6", "--set", "ball.mass=-1"], "ball.mass"),
        (vec!["batting", "fig6", "--set", "step.dt=0"], "step.dt"),
        (vec!["batting", "sweep", "--set", "link1.radius=0,0.05"], "link1.radius"),
        (vec!["batting", "sweep", "--set", "no.such=1,2"], "no.such"),
        (vec!["batting", "fig6", "--shard", "3/2"], "--shard"),
    ];
    for (mut args, param) in cases {
        let out_dir = tmp.path().join("out");
        args.extend(["--out", out_dir.to_str().unwrap()]);
        let out = activepi(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(param), "{args:?} does not name {param}: {stderr}");
        assert!(!out_dir.exists(), "{args:?} created its output directory");
    }
}

#[test]
fn merged_shards_equal_the_unsharded_run() {
    let tmp = tempfile::tempdir().unwrap();
    let experiments: [(&[&str], &[&str]); 2] = [
        (&["batting", "sweep", "--set", "ball.angle=0.0,0.05"], &["sweep.csv", "grid.csv", "trials.csv", "config.toml", "sweep.svg"]),
        (&["batting", "fig6"], &["curves.csv", "trials.csv", "config.toml", "figure6.svg"]),
    ];
    for (command, files) in experiments {
        let run = |extra: &[&str], dir: &str| {
            let dir = tmp.path().join(format!("{}-{dir}", command[1]));
            let mut args = command.to_vec();
            args.extend(["--trials", "2", "--iterations", "1", "--criterion-repeats", "1", "--quiet", "--out", dir.to_str().unwrap()]);
            args.extend_from_slice(extra);
            let out = activepi(&args);
            assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
            dir
        };
        let whole = run(&[], "whole");
        let shards: Vec<_> = (1..=3).map(|i| run(&["--shard", &format!("{i}/3")], &format!("s{i}"))).collect();
        let merged = tmp.path().join(format!("{}-merged", command[1]));
        let mut args = vec!["merge"];
        args.extend(shards.iter().rev().map(|d| d.to_str().unwrap()));
        args.extend(["--out", merged.to_str().unwrap(), "--quiet"]);
        let out = activepi(&args);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        for f in files {
            assert!(read(&whole, f) == read(&merged, f), "{} {f} differs after merging", command[1]);
        }
        let missing = activepi(&["merge", shards[0].to_str().unwrap(), "--out", tmp.path().join("m2").to_str().unwrap()]);
        assert_eq!(missing.status.code(), Some(2), "merging 1 of 3 shards must be refused");
    }
}

#[test]
fn figure4_claim_active_learning_ends_above_both_fixed_strategies() {
    let tmp = tempfile::tempdir().unwrap();
    let out = activepi(&["chain", "fig4", "--trials", "40", "--seed", "7", "--quiet", "--out", tmp.path().to_str().unwrap()]);
    assert!(out.status.success());
    let s = summary(tmp.path());
    let paired = &s["paired_final_AL_minus_fixed"];
    for k in ["AL-k=1", "AL-k=2"] {
        let mean = paired[k]["mean"].as_f64().unwrap();
        let se = paired[k]["se"].as_f64().unwrap();
        assert!(mean > 0.0, "{k}: AL does not end above the fixed strategy: {mean} ± {se}");
    }
    for strategy in ["AL", "k=1", "k=2"] {
        let m = s["final"][strategy]["mean"].as_f64().unwrap();
        assert!((12.8..=18.1).contains(&m), "{strategy} ends at {m}, outside uniform..optimal");
    }
}

#[test]
fn figures23_claim_j_follows_g_across_the_candidates() {
    let tmp = tempfile::tempdir().unwrap();
    let out = activepi(&["chain", "fig23", "--trials", "30", "--seed", "7", "--quiet", "--out", tmp.path().to_str().unwrap()]);
    assert!(out.status.success());
    let s = summary(tmp.path());
    for base in ["RRRRRLLLLL", "RRRLLLRRRR", "LLLLLRRRRR"] {
        let rho = s["claims"][base]["spearman_J_G"].as_f64().unwrap();
        assert!(rho >= 0.6, "{base}: rank correlation of mean J and mean G is {rho}");
    }
}

#[test]
fn figure6_at_reduced_scale_is_finite_non_negative_and_learning_does_not_lower_it() {
    let tmp = tempfile::tempdir().unwrap();
    let out = activepi(&["batting", "fig6", "--trials", "4", "--iterations", "2", "--seed", "3", "--quiet", "--out", tmp.path().to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let curves = activepi::report::files::Table::read(&tmp.path().join("curves.csv")).unwrap();
    let mean = |strategy: &str, iteration: &str| -> f64 {
        curves.rows.iter().find(|r| r[0] == strategy && r[1] == iteration && r[2] == "performance").unwrap()[3].parse().unwrap()
    };
    for strategy in ["k=1", "k=2", "k=3", "AL"] {
        for it in ["0", "1", "2"] {
            let m = mean(strategy, it);
            assert!(m.is_finite() && m >= 0.0, "{strategy} iteration {it}: {m}");
        }
    }
    let start = mean("AL", "0");
    let learned: f64 = ["k=1", "k=2", "k=3", "AL"].iter().map(|s| mean(s, "2")).sum::<f64>() / 4.0;
    assert!(learned >= start, "learning lowered the mean performance: {start} -> {learned}");
    let s = summary(tmp.path());
    assert!(s["physics_steps"].as_u64().unwrap() > 0 && s["reward_samples"].as_u64().unwrap() == 4 * 4 * 2 * 20 * 12);
}

#[test]
fn a_runs_resolved_config_toml_reproduces_it_through_config() {
    let tmp = tempfile::tempdir().unwrap();
    let first = tmp.path().join("first");
    let out = activepi(&["chain", "fig4", "--trials", "4", "--seed", "9", "--ridge", "0.01", "--quiet", "--out", first.to_str().unwrap()]);
    assert!(out.status.success());
    let again = tmp.path().join("again");
    let config = first.join("config.toml");
    let out = activepi(&["chain", "fig4", "--config", config.to_str().unwrap(), "--quiet", "--out", again.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(read(&first, "trials.csv") == read(&again, "trials.csv"), "fig4 rerun from its config.toml differs");

    let stored = Path::new(env!("CARGO_MANIFEST_DIR")).join("results/ci/batting-sweep");
    let sweep = tmp.path().join("sweep");
    let config = stored.join("config.toml");
    let out = activepi(&["batting", "sweep", "--config", config.to_str().unwrap(), "--quiet", "--out", sweep.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(read(&stored, "sweep.csv") == read(&sweep, "sweep.csv"), "the sweep rerun from its config.toml differs");
}
