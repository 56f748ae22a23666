//! A generated battery of bad invocations over every subcommand, flag, configuration key and
//! scene key: zero, negative, huge, NaN and non-numeric values, broken and unknown TOML,
//! unreadable, empty and truncated files, and damaged or mismatched merge inputs. Every one exits
//! with code 2 (so no signal ended it), names the parameter, and writes nothing: neither its
//! `--out` nor any file in the working directory, and no input changes.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_activepi"))
}

/// Runs the binary in `cwd`; a case that is still running after a minute has accepted its input
/// and is killed (and fails the battery).
fn run_in(cwd: &Path, args: &[String]) -> Output {
    let mut child = bin()
        .args(args)
        .current_dir(cwd)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    let start = Instant::now();
    while child.try_wait().expect("waiting for the binary").is_none() {
        if start.elapsed() > Duration::from_secs(60) {
            child.kill().expect("killing a run that accepted bad input");
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    child.wait_with_output().expect("the binary's output")
}

fn ok(args: &[&str]) -> Output {
    let out = bin().args(args).output().expect("the binary runs");
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    out
}

/// Every file under `dir` with its contents.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut files = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in fs::read_dir(&d).unwrap().map(Result::unwrap) {
            let path = entry.path();
            if path.is_dir() {
                files.insert(path.clone(), Vec::new());
                stack.push(path);
            } else {
                files.insert(path.clone(), fs::read(&path).unwrap());
            }
        }
    }
    files
}

fn keys_of(args: &[&str]) -> Vec<String> {
    String::from_utf8(ok(args).stdout).unwrap().lines().map(String::from).collect()
}

/// One bad invocation and the parameter its message must name.
struct Case {
    args: Vec<String>,
    names: String,
}

fn case(args: &[&str], names: &str) -> Case {
    Case { args: args.iter().map(|s| s.to_string()).collect(), names: names.to_string() }
}

/// The commands that run an experiment, with arguments that make them valid (a sweep needs an
/// axis) and whether they take the iteration flags and the batting flags.
const RUNS: [(&[&str], bool, bool); 4] = [
    (&["chain", "fig23"], false, false),
    (&["chain", "fig4"], true, false),
    (&["batting", "fig6"], true, true),
    (&["batting", "sweep", "--set", "ball.angle=0.05,0.1"], true, true),
];

/// Bad values of the count flags: zero, negative, huge (beyond the largest count, and beyond
/// u64), NaN, non-numeric, fractional, empty.
const BAD_COUNTS: [&str; 8] = ["0", "-2", "1000000000000", "99999999999999999999999", "NaN", "many", "1.5", ""];

fn flag_cases(inputs: &Path) -> Vec<Case> {
    let mut cases = Vec::new();
    for (command, iterations, batting) in RUNS {
        let mut counts = vec!["--trials", "--episodes", "--steps", "--criterion-repeats", "--threads"];
        let mut reals = vec![
            ("--gamma", vec!["0", "1", "-0.5", "NaN", "1e400", "x"]),
            ("--ridge", vec!["-0.1", "NaN", "inf", "1e400", "x"]),
            ("--nu", vec!["-0.1", "1.5", "NaN", "x"]),
        ];
        if iterations {
            counts.push("--iterations");
            cases.push(case(&[command, &["--j-mode", "sideways"]].concat(), "--j-mode"));
        }
        if batting {
            counts.push("--test-episodes");
            cases.push(case(&[command, &["--test-policy", "lucky"]].concat(), "--test-policy"));
            cases.push(case(&[command, &["--strategies", "AL,k=9"]].concat(), "strategies"));
            cases.push(case(&[command, &["--strategies", "AL,AL"]].concat(), "strategies"));
            cases.push(case(&[command, &["--strategies", "best"]].concat(), "--strategies"));
            for shard in ["0/2", "3/2", "1/0", "-1/2", "a/b", "2", ""] {
                cases.push(case(&[command, &["--shard", shard]].concat(), "--shard"));
            }
            reals.push(("--seed", vec!["-1", "NaN", "x", "9223372036854775808"]));
        }
        for flag in counts {
            for v in BAD_COUNTS {
                // Refused by the parser: the flag; refused by the checks: the configuration key.
                let key = flag[2..].replace('-', "_");
                let name =
                    if flag == "--threads" || v.is_empty() || v.parse::<u64>().is_err() { flag } else { key.as_str() };
                cases.push(case(&[command, &[flag, v]].concat(), name));
            }
        }
        for (flag, values) in reals {
            for v in values {
                cases.push(case(&[command, &[flag, v]].concat(), &flag[2..]));
            }
        }
        cases.push(case(&[command, &["--estimator", "lasso"]].concat(), "--estimator"));
        for rule in ["truncated:0.5", "truncated:NaN", "truncated:", "clipped"] {
            cases.push(case(&[command, &["--weights", rule]].concat(), "weights"));
        }
        cases.push(case(&[command, &["--nu", "iwcv", "--estimator", "lstd-q"]].concat(), "nu"));
        cases.push(case(&[command, &["--no-such-flag"]].concat(), "--no-such-flag"));
        cases.push(case(&[command, &["--trials"]].concat(), "--trials"));
        for (file, names) in config_files(inputs) {
            cases.push(case(&[command, &["--config", file.to_str().unwrap()]].concat(), &names));
        }
        if iterations && !command.contains(&"sweep") {
            // An improvement table (a sweep's file nests it under `base`) whose ε schedule leaves [0, 1] used to run and exit 0.
            let file = inputs.join("offset.toml");
            fs::write(&file, "[improvement]\nkind = \"epsilon-greedy\"\noffset = -4\n").unwrap();
            cases.push(case(&[command, &["--config", file.to_str().unwrap()]].concat(), "improvement.offset"));
        }
    }
    cases
}

/// Configuration files that no run accepts, with what the message names.
fn config_files(inputs: &Path) -> Vec<(PathBuf, String)> {
    let write = |name: &str, text: &[u8]| {
        let path = inputs.join(name);
        fs::write(&path, text).unwrap();
        path
    };
    vec![
        (write("unknown.toml", b"bogus_key = 1\n"), "bogus_key".into()),
        (write("broken.toml", b"trials = = 3\n"), "--config".into()),
        (write("truncated.toml", b"trials = 3\n[scene.ball\n"), "--config".into()),
        (write("cut-value.toml", b"trials =\n"), "--config".into()),
        (write("wrong-type.toml", b"trials = \"many\"\n"), "--config".into()),
        (write("negative.toml", b"trials = -4\n"), "--config".into()),
        (write("zero.toml", b"trials = 0\n"), "trials".into()),
        (write("nan.toml", b"gamma = nan\n"), "gamma".into()),
        (write("binary.toml", b"\xff\xfe\x00trials"), "--config".into()),
        (inputs.join("no-such-file.toml"), "--config".into()),
        (inputs.to_path_buf(), "--config".into()),
    ]
}

/// `--set KEY=bad` for every numeric key of Figure 6's configuration (scene keys included), and
/// `--set KEY=bad` for every scene key of `simulate`, `ceiling` and `bench`.
fn key_cases() -> Vec<Case> {
    let mut cases = Vec::new();
    for key in keys_of(&["batting", "fig6", "--set", "list"]) {
        cases.push(case(&["batting", "fig6", "--set", &format!("{key}=NaN")], &key));
        cases.push(case(&["batting", "sweep", "--set", &format!("{key}=1,fast")], &key));
    }
    let scene_keys = keys_of(&["batting", "simulate", "--set", "list"]);
    for (i, key) in scene_keys.iter().enumerate() {
        let value = ["-1e400", "1e400", "nan", "x"][i % 4];
        cases.push(case(
            &["batting", "simulate", "--actions", "2,2,2,2,1,1,1,1,1,1,1,1", "--set", &format!("{key}={value}")],
            key,
        ));
        cases.push(case(&["batting", "ceiling", "-N", "2", "--set", &format!("{key}=-1e400")], key));
    }
    for key in ["no.such", "ball", "scene.ball.nope"] {
        cases.push(case(&["batting", "fig6", "--set", &format!("{key}=1")], key));
        cases.push(case(
            &["batting", "simulate", "--actions", "2,2,2,2,1,1,1,1,1,1,1,1", "--set", &format!("{key}=1")],
            key,
        ));
    }
    // Beyond each scene key's physical range (each of these once reached ODE and aborted it).
    for key in &scene_keys {
        let (lo, hi) = activepi::physics::scene_config::SceneConfig::range(key).expect("a scene key");
        for value in [hi + hi.abs() + 1.0, lo - lo.abs() - 1.0] {
            let set = format!("{key}={value:?}");
            cases.push(case(&["batting", "simulate", "--actions", "2,2,2,2,1,1,1,1,1,1,1,1", "--set", &set], key));
        }
        cases.push(case(&["batting", "fig6", "--trials", "1", "--set", &format!("{key}=1e300")], key));
    }
    // A ridge whose n·λ overflows used to spin in the SVD for ever.
    cases.push(case(&["batting", "fig6", "--trials", "1", "--set", "ridge=1e308"], "ridge"));
    cases.push(case(&["chain", "fig4", "--trials", "1", "--ridge", "1e308"], "ridge"));
    cases.push(case(&["batting", "fig6", "--trials", "1", "--set", "improvement.offset=-3"], "improvement.offset"));
    cases.push(case(&["batting", "fig6", "--set", "episodes"], "--set"));
    cases.push(case(&["batting", "sweep", "--set", "ball.distance="], "ball.distance"));
    cases.push(case(&["batting", "sweep"], "--set"));
    cases.push(case(&["batting", "bench", "--set", "link1.radius=0"], "link1.radius"));
    cases
}

/// Scenes whose bodies overlap at rest, and the key each message must name.
fn overlap_cases() -> Vec<Case> {
    let simulate = |sets: &[&str], names: &str| {
        let mut args = vec!["batting", "simulate", "--actions", "2,2,2,2,1,1,1,1,1,1,1,1"];
        for s in sets {
            args.extend(["--set", s]);
        }
        case(&args, names)
    };
    vec![
        simulate(&["ball.distance=0"], "ball.distance"),
        simulate(&["ball.distance=0.3", "ball.angle=0.785"], "ball.angle"),
        simulate(&["ball.angle=0.7"], "ball.angle"),
        simulate(&["ball.distance=0.5", "ball.angle=0.785", "pin.height=0.5", "ball.radius=0.01"], "pin.height"),
        simulate(&["arm.phi1=0.05"], "arm.phi1"),
        case(&["batting", "fig6", "--set", "ball.distance=0"], "ball.distance"),
        case(&["batting", "sweep", "--set", "ball.distance=0.95,0.1"], "ball.distance"),
    ]
}

fn other_cases(inputs: &Path) -> Vec<Case> {
    let noise = |name: &str, text: &str| {
        let path = inputs.join(name);
        fs::write(&path, text).unwrap();
        path.to_str().unwrap().to_string()
    };
    let twelve = "0 0\n".repeat(12);
    let simulate = |extra: &[&str], names: &str| case(&[&["batting", "simulate"], extra].concat(), names);
    let mut cases = vec![
        simulate(&[], "--actions"),
        simulate(&["--actions", "1,2"], "--actions"),
        simulate(&["--actions", "1,2,3,1,1,1,1,1,1,1,1,1"], "--actions"),
        simulate(&["--actions", ""], "--actions"),
        simulate(&["--actions", "2,2,2,2,1,1,1,1,1,1,1,1", "--noise", &noise("empty.txt", "")], "--noise"),
        simulate(&["--actions", "2,2,2,2,1,1,1,1,1,1,1,1", "--noise", &noise("cut.txt", &twelve[..20])], "--noise"),
        simulate(
            &[
                "--actions",
                "2,2,2,2,1,1,1,1,1,1,1,1",
                "--noise",
                &noise("nan.txt", &twelve.replacen("0 0", "NaN 0", 1)),
            ],
            "--noise",
        ),
        simulate(
            &[
                "--actions",
                "2,2,2,2,1,1,1,1,1,1,1,1",
                "--noise",
                &noise("words.txt", &twelve.replacen("0 0", "a b", 1)),
            ],
            "--noise",
        ),
        simulate(&["--actions", "2,2,2,2,1,1,1,1,1,1,1,1", "--noise", "-1"], "--noise"),
        simulate(&["--actions", "2,2,2,2,1,1,1,1,1,1,1,1", "--noise", inputs.to_str().unwrap()], "--noise"),
        simulate(&["--actions", "2,2,2,2,1,1,1,1,1,1,1,1", "--svg", "/no/such/dir/swing.svg"], "--svg"),
        case(&["batting", "ceiling", "-N", "0"], "--steps"),
        case(&["batting", "ceiling", "-N", "21"], "--steps"),
        case(&["batting", "ceiling", "-N", "-3"], "--steps"),
        case(&["batting", "ceiling", "--top", "0"], "--top"),
        case(&["batting", "ceiling", "--top", "x"], "--top"),
        case(&["batting", "ceiling", "--threads", "0"], "--threads"),
        case(&["batting", "ceiling", "--threads", "-2"], "--threads"),
        case(&["batting", "bench", "--episodes", "0"], "--episodes"),
        case(&["batting", "bench", "--episodes", "-5"], "--episodes"),
        case(&["batting", "bench", "--episodes", "100000000000"], "--episodes"),
        case(&["bench", "--repeats", "0"], "--repeats"),
        case(&["bench", "--repeats", "-1"], "--repeats"),
        case(&["bench", "--repeats", "NaN"], "--repeats"),
        case(&["regress", "--results", "/no/such/results"], "--results"),
        case(&["regress", "--results", inputs.join("empty.txt").to_str().unwrap()], "--results"),
        case(&["batting", "juggle"], "juggle"),
        case(&["chain", "fig5"], "fig5"),
        case(&["teleport"], "teleport"),
    ];
    for (command, _, _) in RUNS {
        cases.push(case(&[command, &["--out", inputs.join("empty.txt").to_str().unwrap()]].concat(), "--out"));
    }
    cases
}

/// Shards of a tiny sweep, damaged in every way `merge` must catch, and runs into directories
/// that already hold results.
fn merge_cases(inputs: &Path) -> Vec<Case> {
    let tiny = ["--trials", "2", "--iterations", "1", "--criterion-repeats", "1", "--test-episodes", "2", "--quiet"];
    let sweep = |extra: &[&str], out: &Path| {
        let mut args = vec!["batting", "sweep", "--set", "ball.angle=0.05,0.1"];
        args.extend(tiny);
        args.extend(extra);
        args.extend(["--out", out.to_str().unwrap()]);
        ok(&args);
    };
    let dir = |name: &str| inputs.join(name).to_str().unwrap().to_string();
    sweep(&["--shard", "1/2"], &inputs.join("s1"));
    sweep(&["--shard", "2/2"], &inputs.join("s2"));
    sweep(&["--shard", "1/2", "--seed", "5"], &inputs.join("seed5"));
    sweep(&["--shard", "1/3"], &inputs.join("third"));
    sweep(&[], &inputs.join("whole"));
    let copy = |name: &str, edit: &dyn Fn(&Path)| {
        let to = inputs.join(name);
        fs::create_dir_all(&to).unwrap();
        for f in ["manifest.json", "trials.csv", "config.toml"] {
            fs::copy(inputs.join("s1").join(f), to.join(f)).unwrap();
        }
        edit(&to);
        dir(name)
    };
    let trials = fs::read_to_string(inputs.join("s1/trials.csv")).unwrap();
    let lines: Vec<&str> = trials.lines().collect();
    let cut = copy("cut", &|d| {
        fs::write(d.join("trials.csv"), format!("{}\n", lines[..lines.len() - 1].join("\n"))).unwrap()
    });
    let header = copy("header", &|d| fs::write(d.join("trials.csv"), format!("{}\n", lines[0])).unwrap());
    let empty = copy("empty-trials", &|d| fs::write(d.join("trials.csv"), "").unwrap());
    let altered = copy("altered", &|d| fs::write(d.join("trials.csv"), trials.replacen(",0,", ",1,", 1)).unwrap());
    let no_trials = copy("no-trials", &|d| fs::remove_file(d.join("trials.csv")).unwrap());
    let no_manifest = copy("no-manifest", &|d| fs::remove_file(d.join("manifest.json")).unwrap());
    let manifest = fs::read_to_string(inputs.join("s1/manifest.json")).unwrap();
    let half = copy("half-manifest", &|d| fs::write(d.join("manifest.json"), &manifest[..manifest.len() / 2]).unwrap());
    let empty_manifest = copy("empty-manifest", &|d| fs::write(d.join("manifest.json"), "").unwrap());
    let incomplete = copy("incomplete", &|d| {
        fs::write(d.join("manifest.json"), manifest.replace("\"complete\": true", "\"complete\": false")).unwrap()
    });
    let extra_job = copy("extra-job", &|d| {
        fs::write(d.join("manifest.json"), manifest.replacen("\"jobs\": [", "\"jobs\": [99, ", 1)).unwrap()
    });
    let config = fs::read_to_string(inputs.join("s1/config.toml")).unwrap();
    let edited = copy("edited-config", &|d| {
        fs::write(d.join("config.toml"), config.replacen("trials = 2", "trials = 3", 1)).unwrap()
    });
    let (s1, s2) = (dir("s1"), dir("s2"));
    let out = dir("merged");
    let merge = |shards: &[&str], out: &str, names: &str| {
        let mut args = vec!["merge"];
        args.extend_from_slice(shards);
        args.extend(["--out", out]);
        case(&args, names)
    };
    let mut cases = vec![
        merge(&[&s1], &out, "DIR"),
        merge(&[&s1, &s1], &out, "DIR"),
        merge(&[&s1, &s2, &s2], &out, "DIR"),
        merge(&[&dir("seed5"), &s2], &out, "seed"),
        merge(&[&s2, &dir("seed5")], &out, "seed"),
        merge(&[&dir("third"), &s2], &out, "shard count"),
        // One whole run alone is merged (its files recomputed); beside a shard it is refused.
        merge(&[&dir("whole"), &s2], &out, "shard count"),
        merge(&[&s1, &s2], &s1, "--out"),
        merge(&[&s1, &s2], &dir("third"), "--out"),
        merge(&[&s1, &s2], &dir("whole"), "--out"),
        merge(&[&s1, &s2], &dir("empty.txt"), "--out"),
        merge(&[&dir("no-such-shard"), &s2], &out, "DIR"),
        merge(&[&dir("empty.txt"), &s2], &out, "DIR"),
        case(&["merge", "--out", &out], "DIR"),
        case(&["merge", &s1, &s2], "--out"),
    ];
    for damaged in [
        &cut,
        &header,
        &empty,
        &altered,
        &no_trials,
        &no_manifest,
        &half,
        &empty_manifest,
        &incomplete,
        &extra_job,
        &edited,
    ] {
        cases.push(merge(&[damaged, &s2], &out, "DIR"));
    }
    let whole = dir("whole");
    let run = |extra: &[&str], names: &str| {
        let mut args = vec!["batting", "sweep", "--set", "ball.angle=0.05,0.1"];
        args.extend(tiny);
        args.extend(extra);
        case(&args, names)
    };
    cases.extend([
        run(&["--out", &whole], "--out"),
        run(&["--out", &whole, "--trials", "3", "--resume"], "trials"),
        run(&["--out", &s1, "--resume"], "shard"),
        run(&["--out", &s1, "--shard", "1/2", "--seed", "9", "--resume"], "seed"),
        run(&["--out", &dir("no-manifest"), "--resume"], "--out"),
        case(&["chain", "fig4", "--trials", "2", "--out", &whole], "--out"),
        case(&["batting", "fig6", "--out", &whole, "--resume", "--trials", "2"], "experiment"),
    ]);
    cases
}

#[test]
fn every_bad_invocation_exits_2_names_the_parameter_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let inputs = tmp.path().join("inputs");
    let cwd = tmp.path().join("cwd");
    fs::create_dir_all(&inputs).unwrap();
    fs::create_dir_all(&cwd).unwrap();
    fs::write(inputs.join("empty.txt"), "").unwrap();
    let mut cases = merge_cases(&inputs);
    cases.extend(flag_cases(&inputs));
    cases.extend(key_cases());
    cases.extend(overlap_cases());
    cases.extend(other_cases(&inputs));
    assert!(cases.len() >= 200, "only {} cases", cases.len());
    let before = snapshot(&inputs);
    let out = cwd.join("out");
    let mut failures = Vec::new();
    for c in &cases {
        let mut args = c.args.clone();
        let runs_experiment =
            RUNS.iter().any(|(cmd, _, _)| args.starts_with(&cmd.iter().map(|s| s.to_string()).collect::<Vec<_>>()));
        if runs_experiment && !args.iter().any(|a| a == "--out") {
            args.extend(["--out".to_string(), out.to_str().unwrap().to_string()]);
        }
        let result = run_in(&cwd, &args);
        let stderr = String::from_utf8_lossy(&result.stderr);
        let mut why = Vec::new();
        if result.status.code() != Some(2) {
            why.push(format!("exit {:?}", result.status));
        }
        if !stderr.contains(&c.names) {
            why.push(format!("does not name {:?}", c.names));
        }
        if fs::read_dir(&cwd).unwrap().next().is_some() {
            why.push("wrote into the working directory".to_string());
            fs::remove_dir_all(&cwd).unwrap();
            fs::create_dir_all(&cwd).unwrap();
        }
        if snapshot(&inputs) != before {
            why.push("changed its inputs".to_string());
        }
        if !why.is_empty() {
            failures.push(format!("{args:?}: {}: {}", why.join(", "), stderr.trim()));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} bad invocations misbehaved:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}

#[test]
fn the_canonical_scene_and_the_study_placements_are_not_refused_as_overlapping() {
    use activepi::physics::scene_config::SceneConfig;
    let scene = |sets: &[(&str, f64)]| {
        let mut config = SceneConfig::default();
        for (key, value) in sets {
            config.set(key, &value.to_string()).unwrap();
        }
        config.validate()
    };
    assert_eq!(scene(&[]), Ok(()), "the canonical scene (r = 0.95, beta = 0.05, phi1 = pi/4)");
    for distance in [0.7, 0.85, 0.95, 1.05] {
        for angle in [0.05, 0.25, 0.45] {
            assert_eq!(
                scene(&[("ball.distance", distance), ("ball.angle", angle)]),
                Ok(()),
                "r = {distance}, beta = {angle}"
            );
        }
    }
    for (pin, arm) in [(0.3, 0.4), (0.6, 0.7), (0.9, 1.0)] {
        for angle in [0.05, 0.25] {
            assert_eq!(
                scene(&[("pin.height", pin), ("arm.height", arm), ("ball.angle", angle)]),
                Ok(()),
                "pin {pin}, arm {arm}"
            );
        }
    }
    let refused = scene(&[("ball.distance", 0.0)]).unwrap_err().to_string();
    assert!(refused.contains("ball and link1") && refused.contains("ball.distance = 0"), "{refused}");
    let pin = scene(&[("ball.distance", 0.5), ("ball.angle", 0.785), ("pin.height", 0.5), ("ball.radius", 0.01)])
        .unwrap_err()
        .to_string();
    assert!(pin.contains("pin and link1") && pin.contains("pin.height = 0.5"), "{pin}");
}
