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
        (
            vec!["chain", "fig4", "--trials", "8"],
            vec!["curves.csv", "trials.csv", "config.toml", "figure4.svg", "figure4.png"],
        ),
        (vec!["chain", "fig23", "--trials", "6"], vec!["curves.csv", "trials.csv", "config.toml"]),
        (
            vec!["batting", "fig6", "--trials", "2", "--iterations", "1", "--criterion-repeats", "2"],
            vec!["curves.csv", "trials.csv"],
        ),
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
        let figure = std::fs::read_dir(&dirs[0])
            .unwrap()
            .filter_map(Result::ok)
            .find(|e| e.file_name().to_string_lossy().ends_with(".png"));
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
        (
            &["batting", "sweep", "--set", "ball.angle=0.0,0.05"],
            &["sweep.csv", "grid.csv", "trials.csv", "config.toml", "sweep.svg"],
        ),
        (&["batting", "fig6"], &["curves.csv", "trials.csv", "config.toml", "figure6.svg"]),
    ];
    for (command, files) in experiments {
        let run = |extra: &[&str], dir: &str| {
            let dir = tmp.path().join(format!("{}-{dir}", command[1]));
            let mut args = command.to_vec();
            args.extend([
                "--trials",
                "2",
                "--iterations",
                "1",
                "--criterion-repeats",
                "1",
                "--quiet",
                "--out",
                dir.to_str().unwrap(),
            ]);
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
        let missing =
            activepi(&["merge", shards[0].to_str().unwrap(), "--out", tmp.path().join("m2").to_str().unwrap()]);
        assert_eq!(missing.status.code(), Some(2), "merging 1 of 3 shards must be refused");
    }
}

#[test]
fn figure4_claim_active_learning_ends_above_both_fixed_strategies() {
    let tmp = tempfile::tempdir().unwrap();
    let out =
        activepi(&["chain", "fig4", "--trials", "40", "--seed", "7", "--quiet", "--out", tmp.path().to_str().unwrap()]);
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
    // Paper scale (100 trials, well under a second): at 30 trials the median ranks are still noisy.
    let out = activepi(&[
        "chain",
        "fig23",
        "--trials",
        "100",
        "--seed",
        "7",
        "--quiet",
        "--out",
        tmp.path().to_str().unwrap(),
    ]);
    assert!(out.status.success());
    // At the default λ = 0 a few near-singular one-step fits dominate the means; the medians
    // carry the claim (docs/chain-walk.md §2.1).
    let s = summary(tmp.path());
    for base in ["RRRRRLLLLL", "RRRLLLRRRR", "LLLLLRRRRR"] {
        let rho = s["claims"][base]["spearman_median_J_G"].as_f64().unwrap();
        assert!(rho >= 0.8, "{base}: rank correlation of median J and median G at λ = 0 is {rho}");
    }
}

#[test]
fn figures23_claim_holds_on_the_means_with_a_ridge() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().to_str().unwrap();
    let out =
        activepi(&["chain", "fig23", "--trials", "30", "--seed", "7", "--ridge", "1e-3", "--quiet", "--out", dir]);
    assert!(out.status.success());
    let s = summary(tmp.path());
    for base in ["RRRRRLLLLL", "RRRLLLRRRR", "LLLLLRRRRR"] {
        let rho = s["claims"][base]["spearman_J_G"].as_f64().unwrap();
        assert!(rho >= 0.6, "{base}: rank correlation of mean J and mean G at λ = 1e-3 is {rho}");
    }
}

#[test]
fn figure6_at_reduced_scale_is_finite_non_negative_and_learning_does_not_lower_it() {
    let tmp = tempfile::tempdir().unwrap();
    let out = activepi(&[
        "batting",
        "fig6",
        "--trials",
        "4",
        "--iterations",
        "2",
        "--seed",
        "3",
        "--quiet",
        "--out",
        tmp.path().to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let curves = activepi::report::files::Table::read(&tmp.path().join("curves.csv")).unwrap();
    let mean = |strategy: &str, iteration: &str| -> f64 {
        curves.rows.iter().find(|r| r[0] == strategy && r[1] == iteration && r[2] == "performance").unwrap()[3]
            .parse()
            .unwrap()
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
    let out = activepi(&[
        "chain",
        "fig4",
        "--trials",
        "4",
        "--seed",
        "9",
        "--ridge",
        "0.01",
        "--quiet",
        "--out",
        first.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    let again = tmp.path().join("again");
    let config = first.join("config.toml");
    let out =
        activepi(&["chain", "fig4", "--config", config.to_str().unwrap(), "--quiet", "--out", again.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(read(&first, "trials.csv") == read(&again, "trials.csv"), "fig4 rerun from its config.toml differs");

    let stored = Path::new(env!("CARGO_MANIFEST_DIR")).join("results/ci/batting-sweep");
    let sweep = tmp.path().join("sweep");
    let config = stored.join("config.toml");
    let out = activepi(&[
        "batting",
        "sweep",
        "--config",
        config.to_str().unwrap(),
        "--quiet",
        "--out",
        sweep.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(read(&stored, "sweep.csv") == read(&sweep, "sweep.csv"), "the sweep rerun from its config.toml differs");
}

/// A tiny batting run's arguments.
const TINY: [&str; 9] =
    ["--trials", "4", "--iterations", "2", "--criterion-repeats", "1", "--test-episodes", "2", "--quiet"];

#[test]
fn a_run_killed_by_sigkill_and_resumed_writes_the_files_of_an_uninterrupted_run() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = |name: &str| tmp.path().join(name);
    let args = |out: &Path, extra: &[&str]| {
        let mut a = vec!["batting", "sweep", "--set", "ball.angle=0.05,0.1", "--threads", "1"];
        a.extend(TINY);
        a.extend(extra);
        a.extend(["--out", out.to_str().unwrap()]);
        a.into_iter().map(String::from).collect::<Vec<_>>()
    };
    let whole = dir("whole");
    assert!(activepi(&args(&whole, &[]).iter().map(String::as_str).collect::<Vec<_>>()).status.success());
    let killed = dir("killed");
    let mut child = Command::new(env!("CARGO_BIN_EXE_activepi")).args(args(&killed, &[])).spawn().unwrap();
    let jobs = killed.join("jobs");
    while std::fs::read_dir(&jobs)
        .map_or(0, |d| d.filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().ends_with(".csv")).count())
        < 3
    {
        assert!(child.try_wait().unwrap().is_none(), "the run ended before it could be killed");
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let manifest: serde_json::Value = serde_json::from_slice(&read(&killed, "manifest.json")).unwrap();
    assert_eq!(manifest["complete"], false, "a killed run's manifest says it is incomplete");
    let kept: Vec<std::path::PathBuf> = std::fs::read_dir(&jobs)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "csv"))
        .collect();
    assert!((3..32).contains(&kept.len()), "{} of 32 jobs were kept", kept.len());
    let refused = activepi(&args(&killed, &[]).iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(refused.status.code(), Some(2), "a run into a non-empty --out without --resume or --force is refused");
    // Two kept job files damaged: one cut at a line end, one given a NaN performance.
    let text = String::from_utf8(std::fs::read(&kept[0]).unwrap()).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    std::fs::write(&kept[0], lines[..lines.len() - 1].iter().map(|l| format!("{l}\n")).collect::<String>()).unwrap();
    let text = String::from_utf8(std::fs::read(&kept[1]).unwrap()).unwrap();
    let mut cells: Vec<String> = text.lines().nth(1).unwrap().split(',').map(str::to_string).collect();
    cells[4] = "NaN".into();
    std::fs::write(&kept[1], text.replacen(text.lines().nth(1).unwrap(), &cells.join(","), 1)).unwrap();
    let resumed = activepi(&args(&killed, &["--resume"]).iter().map(String::as_str).collect::<Vec<_>>());
    let stderr = String::from_utf8_lossy(&resumed.stderr);
    assert!(resumed.status.success(), "{stderr}");
    assert!(stderr.contains("--resume reran 2 job(s) whose files"), "{stderr}");
    for file in &kept[..2] {
        let name = format!("jobs/{}", file.file_name().unwrap().to_string_lossy());
        assert!(stderr.contains(&format!("{name}: altered or truncated since its job wrote it")), "{name}: {stderr}");
    }
    for f in ["sweep.csv", "grid.csv", "finals.csv", "trials.csv", "policies.csv", "config.toml", "sweep.svg"] {
        assert!(read(&whole, f) == read(&killed, f), "{f} differs after kill and resume");
    }
    let manifest: serde_json::Value = serde_json::from_slice(&read(&killed, "manifest.json")).unwrap();
    assert_eq!(manifest["complete"], true);
    assert_eq!(manifest["jobs"].as_array().unwrap().len(), 32, "the manifest lists the run's 2 x 4 x 4 jobs");
    assert_eq!(
        manifest["timing"]["job_seconds"].as_object().unwrap().len(),
        32,
        "every job's time is kept across the kill"
    );
    assert!(!jobs.exists(), "a complete run removes its jobs/ folder");
    let again = activepi(&args(&killed, &["--resume"]).iter().map(String::as_str).collect::<Vec<_>>());
    assert!(
        again.status.success() && read(&whole, "trials.csv") == read(&killed, "trials.csv"),
        "resuming a complete run changes nothing"
    );
}

#[test]
fn shards_hold_whole_trials_so_each_gets_the_same_mix_of_strategies() {
    use activepi::experiments::runs::job::{shard_jobs, Shard};
    use activepi::learning::iteration::Strategy;
    let paper: Vec<Strategy> = ["k=1", "k=2", "k=3", "AL"].iter().map(|s| s.parse().unwrap()).collect();
    let strategies = vec![paper.clone(); 12];
    let all = shard_jobs(&strategies, 20, Shard::ALL);
    for count in [4, 16] {
        let mut seen = Vec::new();
        for index in 1..=count {
            let jobs = shard_jobs(&strategies, 20, Shard::new(index, count).unwrap());
            let al = jobs.iter().filter(|j| j.strategy == Strategy::Active).count();
            assert_eq!(jobs.len(), 4 * al, "shard {index}/{count} holds AL in one job of four");
            assert!((12 * 20 / count..=12 * 20 / count + 1).contains(&al), "shard {index}/{count} holds {al} AL jobs");
            seen.extend(jobs.iter().map(|j| j.id));
        }
        seen.sort_unstable();
        assert_eq!(seen, all.iter().map(|j| j.id).collect::<Vec<_>>(), "the {count} shards hold every job once");
    }
}

#[test]
fn merge_refuses_a_damaged_shard_and_an_out_that_is_an_input() {
    let tmp = tempfile::tempdir().unwrap();
    let shard = |i: usize| {
        let dir = tmp.path().join(format!("s{i}"));
        let mut args = vec!["batting", "fig6", "--shard"];
        let spec = format!("{i}/2");
        args.push(&spec);
        args.extend(TINY);
        args.extend(["--out", dir.to_str().unwrap()]);
        assert!(activepi(&args).status.success());
        dir
    };
    let (s1, s2) = (shard(1), shard(2));
    let merged = tmp.path().join("merged");
    let merge = |out: &Path| {
        activepi(&["merge", s1.to_str().unwrap(), s2.to_str().unwrap(), "--out", out.to_str().unwrap(), "--quiet"])
    };
    let into_input = merge(&s2);
    assert_eq!(into_input.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&into_input.stderr).contains("one of the shards"));
    let trials = String::from_utf8(read(&s1, "trials.csv")).unwrap();
    let cut: Vec<&str> = trials.lines().collect();
    std::fs::write(s1.join("trials.csv"), format!("{}\n", cut[..cut.len() - 3].join("\n"))).unwrap();
    let truncated = merge(&merged);
    assert_eq!(truncated.status.code(), Some(2), "a trials.csv cut at a line boundary is refused");
    assert!(
        String::from_utf8_lossy(&truncated.stderr).contains("truncated"),
        "{}",
        String::from_utf8_lossy(&truncated.stderr)
    );
    assert!(!merged.exists());
    std::fs::write(s1.join("trials.csv"), &trials).unwrap();
    assert!(merge(&merged).status.success());
    let s = summary(&merged);
    let compute = s["timing"]["shard_compute_time_s"].as_array().unwrap();
    assert_eq!(compute.len(), 2);
    let total: f64 = compute.iter().map(|c| c.as_f64().unwrap()).sum();
    assert!(
        (s["timing"]["compute_time_s"].as_f64().unwrap() - total).abs() < 1e-9,
        "the merged summary reports the shards' compute time"
    );
}

#[test]
fn figure_titles_name_the_test_episodes_the_run_used() {
    let tmp = tempfile::tempdir().unwrap();
    let config = tmp.path().join("fig4.toml");
    std::fs::write(&config, "test_episodes = 7\ntrials = 2\niterations = 1\n").unwrap();
    let out4 = tmp.path().join("fig4");
    let run =
        activepi(&["chain", "fig4", "--config", config.to_str().unwrap(), "--quiet", "--out", out4.to_str().unwrap()]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let svg = std::fs::read_to_string(out4.join("figure4.svg")).unwrap();
    assert!(svg.contains("Performance (7 test episodes)") && !svg.contains("50 test episodes"));
    let out6 = tmp.path().join("fig6");
    let run = activepi(&[
        "batting",
        "fig6",
        "--trials",
        "1",
        "--iterations",
        "1",
        "-M",
        "1",
        "-N",
        "2",
        "--strategies",
        "k=1",
        "--test-episodes",
        "3",
        "--quiet",
        "--out",
        out6.to_str().unwrap(),
    ]);
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let svg = std::fs::read_to_string(out6.join("figure6.svg")).unwrap();
    assert!(svg.contains("Total carry of 3 test episodes") && !svg.contains("20 test episodes"));
}

#[test]
fn a_second_run_into_a_locked_directory_is_refused_naming_the_pid_and_a_stale_lock_is_taken_over() {
    use activepi::experiments::runs::lock::{DirLock, LOCK_FILE};
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("run");
    std::fs::create_dir_all(&out).unwrap();
    let args = |out: &Path| {
        let mut a = vec!["chain", "fig4", "--trials", "2", "--iterations", "1", "--quiet", "--out"];
        a.push(Box::leak(out.to_str().unwrap().to_string().into_boxed_str()));
        a
    };
    // This test's process holds the lock, as a run under way would.
    let held = DirLock::acquire(&out).unwrap();
    let refused = activepi(&args(&out));
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert_eq!(refused.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains(&format!("another run (PID {}) is writing into it", std::process::id())), "{stderr}");
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), 1, "the refused run wrote nothing beside the lock");
    drop(held);
    // A lock file whose process is gone (a killed run's) is taken over, and removed at the end.
    std::fs::write(out.join(LOCK_FILE), "999999999\n").unwrap();
    let ran = activepi(&args(&out));
    assert!(ran.status.success(), "{}", String::from_utf8_lossy(&ran.stderr));
    assert!(out.join("trials.csv").exists() && !out.join(LOCK_FILE).exists());
}

#[test]
fn a_run_that_cannot_make_its_directory_leaves_no_empty_parent() {
    let tmp = tempfile::tempdir().unwrap();
    let parent = tmp.path().join("new-parent");
    let out = parent.join("x".repeat(300));
    let run =
        activepi(&["chain", "fig4", "--trials", "2", "--iterations", "1", "--quiet", "--out", out.to_str().unwrap()]);
    assert_eq!(run.status.code(), Some(1), "{}", String::from_utf8_lossy(&run.stderr));
    assert!(
        String::from_utf8_lossy(&run.stderr).contains("File name too long"),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(!parent.exists(), "the failed run left {}", parent.display());
}

#[test]
fn a_weight_rule_given_as_a_flag_is_recorded_in_config_toml_and_moves_the_fits_weights() {
    let tmp = tempfile::tempdir().unwrap();
    let run = |name: &str, extra: &[&str]| {
        let dir = tmp.path().join(name);
        let args = [&["chain", "fig4", "--trials", "3", "--quiet", "--out", dir.to_str().unwrap()], extra].concat();
        let out = activepi(&args);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        dir
    };
    let paper = run("paper", &[]);
    let capped = run("capped", &["--weights", "truncated:1.5"]);
    let config = String::from_utf8(read(&capped, "config.toml")).unwrap();
    assert!(config.contains("weights = \"truncated:1.5\""), "{config}");
    // The paper's rule is the default, and recorded too (a config.toml written before the key
    // existed reads with it).
    assert!(String::from_utf8(read(&paper, "config.toml")).unwrap().contains("weights = \"per-decision\""));
    let ess = |dir: &Path| {
        let text = String::from_utf8(read(dir, "trials.csv")).unwrap();
        let rows = activepi::experiments::results::trial_files::TrialColumns::read(
            &activepi::experiments::chain::fig4::METRICS,
            2,
            &text,
        )
        .unwrap();
        rows.iter().filter_map(|r| r.log.ess).sum::<f64>()
    };
    // Capping the weights at 1.5 makes them more equal: the fits' effective sample sizes grow.
    assert!(ess(&capped) > ess(&paper), "{} vs {}", ess(&capped), ess(&paper));
}

#[test]
fn activepi_experiments_lists_every_registered_experiment_by_a_command_that_runs_it() {
    let out = activepi(&["experiments"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let registry = activepi::experiments::standard::registry();
    assert_eq!(text.lines().count(), registry.entries().count());
    for entry in registry.entries() {
        let line = text.lines().find(|l| l.starts_with(&format!("activepi {} ", entry.command()))).unwrap();
        assert!(line.contains(entry.about()), "{line}");
        // The command it names exists: its help lists the run options.
        let words: Vec<&str> = entry.command().split(' ').chain(["--help"]).collect();
        let help = activepi(&words);
        assert!(help.status.success() && String::from_utf8_lossy(&help.stdout).contains("--out"), "{words:?}");
    }
    assert!(text.contains("(presets: paper, ridge, visited-basis, arm-0.40)"));
}
