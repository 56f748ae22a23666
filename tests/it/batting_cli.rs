//! `activepi batting simulate`: the documented replay and the bad-input contract (docs/choices.md §4: exit 2,
//! message naming parameter, value and range, nothing written).

use std::fs;
use std::process::{Command, Output};

fn activepi(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_activepi")).args(args).output().expect("the binary runs")
}

const BEST: &str = "2,2,2,2,1,1,1,1,1,1,1,1";

#[test]
fn the_documented_replay_hits_at_step_4_and_carries_about_6_68_m() {
    let out = activepi(&["batting", "simulate", "--actions", BEST, "--noise", "zero", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["hit_step"], 4);
    assert_eq!(v["hit_substep"], 50);
    let carry = v["carry"].as_f64().unwrap();
    assert!((carry - 6.68).abs() < 0.01, "carry {carry}");
    let steps = v["steps"].as_array().unwrap();
    assert_eq!(steps.len(), 12);
    assert_eq!(steps[4]["reward"].as_f64(), Some(carry));
    assert_eq!(steps[0]["action"], 2);
    assert_eq!(steps[0]["torques"][0].as_f64(), Some(-50.0));
    assert!(v["landing"].is_array());
}

#[test]
fn a_noise_file_and_an_svg_are_used_and_written_whole() {
    let dir = tempfile::tempdir().unwrap();
    let noise = dir.path().join("noise.txt");
    fs::write(&noise, "0 0\n".repeat(12)).unwrap();
    let svg = dir.path().join("swing.svg");
    let out = activepi(&[
        "batting",
        "simulate",
        "--actions",
        BEST,
        "--noise",
        noise.to_str().unwrap(),
        "--svg",
        svg.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("carry 6.680 m"));
    let text = fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg") && text.ends_with("</svg>\n"));
    assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 2, "no temporary file is left behind");
}

#[test]
fn bad_input_exits_2_names_the_parameter_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("swing.svg");
    let svg = svg.to_str().unwrap();
    let bad_noise = dir.path().join("noise.txt");
    fs::write(&bad_noise, "0 0\n".repeat(11) + "0 NaN\n").unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["--actions", "2,2,2"], "--actions"),
        (vec!["--actions", "2,2,2,2,1,1,1,1,1,1,1,3"], "--actions"),
        (vec!["--actions", BEST, "--set", "link1.mass=-2"], "link1.mass"),
        (vec!["--actions", BEST, "--set", "step.dt=NaN"], "step.dt"),
        (vec!["--actions", BEST, "--set", "ball.colour=1"], "ball.colour"),
        (vec!["--actions", BEST, "--noise", "/nonexistent/noise.txt"], "--noise"),
        (vec!["--actions", BEST, "--noise", bad_noise.to_str().unwrap()], "line 12"),
    ];
    for (args, named) in cases {
        let mut full = vec!["batting", "simulate", "--svg", svg];
        full.extend(&args);
        let out = activepi(&full);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(named), "{args:?}: {stderr}");
        assert!(out.stdout.is_empty(), "{args:?}");
    }
    assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 1, "only the noise file exists");
}

/// A tiny Figure 6 (or sweep) run into `out`; returns its `config.toml` parsed.
fn tiny(command: &str, args: &[&str], out: &std::path::Path) -> toml::Table {
    let mut full = vec!["batting", command, "--trials", "1", "--iterations", "1", "-M", "1", "-N", "2"];
    full.extend(["--strategies", "k=1", "--test-episodes", "1", "--quiet", "--out", out.to_str().unwrap()]);
    full.extend(args);
    let run = activepi(&full);
    assert!(run.status.success(), "{args:?}: {}", String::from_utf8_lossy(&run.stderr));
    fs::read_to_string(out.join("config.toml")).unwrap().parse().unwrap()
}

#[test]
fn the_default_is_the_literal_paper_and_presets_compose_with_config_flags_and_set() {
    let dir = tempfile::tempdir().unwrap();
    let default = tiny("fig6", &[], &dir.path().join("default"));
    assert_eq!((default["ridge"].as_float(), default["j_mode"].as_str()), (Some(0.0), Some("candidate")));
    assert_eq!(default["scene"]["arm"]["height"].as_float(), Some(0.35));
    // preset, then --config, then flags, then --set: each later one wins where it speaks.
    let file = dir.path().join("over.toml");
    fs::write(&file, "gamma = 0.8\ncriterion_repeats = 2\n").unwrap();
    let args =
        ["--preset", "ridge", "--config", file.to_str().unwrap(), "--criterion-repeats", "3", "--set", "gamma=0.9"];
    let cfg = tiny("fig6", &args, &dir.path().join("ridge"));
    assert_eq!(cfg["ridge"].as_float(), Some(1e-3), "the preset");
    assert_eq!(cfg["criterion_repeats"].as_integer(), Some(3), "the flag over the file");
    assert_eq!(cfg["gamma"].as_float(), Some(0.9), "--set over the file");
    let visited = tiny("fig6", &["--preset", "visited-basis", "--ridge", "1e-6"], &dir.path().join("visited"));
    assert_eq!(visited["ridge"].as_float(), Some(1e-6));
    assert_eq!(visited["basis"]["sigma"].as_array().map(Vec::len), Some(4), "the study's per-coordinate widths");
    let sweep = tiny("sweep", &["--preset", "arm-0.40", "--set", "gamma=0.9,0.95"], &dir.path().join("sweep"));
    assert_eq!(sweep["base"]["scene"]["arm"]["height"].as_float(), Some(0.4));
    assert_eq!(sweep["base"]["ridge"].as_float(), Some(0.0));
}

#[test]
fn preset_list_names_every_preset_and_an_unknown_one_exits_2() {
    let out = activepi(&["batting", "fig6", "--preset", "list"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    let names: Vec<&str> = text.lines().filter_map(|l| l.split_whitespace().next()).collect();
    assert_eq!(names, ["paper", "ridge", "visited-basis", "arm-0.40"]);
    let dir = tempfile::tempdir().unwrap();
    let out = activepi(&["batting", "sweep", "--preset", "papr", "--out", dir.path().to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("--preset") && stderr.contains("papr") && stderr.contains("allowed: paper, ridge"),
        "{stderr}"
    );
    assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 0, "nothing written");
}

#[test]
fn a_reader_that_stops_early_ends_the_listing_quietly() {
    use std::io::{BufRead, BufReader};
    use std::process::Stdio;
    // `activepi batting ceiling --top 4096 | head -1`: the pipe closes after one line, and the
    // 4,097 lines (about 200 kB) overflow the pipe's buffer, so a later write must fail.
    let mut child = Command::new(env!("CARGO_BIN_EXE_activepi"))
        .args(["batting", "ceiling", "--top", "4096", "-N", "12"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap()).read_line(&mut first).unwrap();
    assert!(!first.trim().is_empty());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

#[test]
fn set_list_follows_the_order_of_config_toml_not_the_alphabet() {
    let out = activepi(&["batting", "fig6", "--set", "list"]);
    assert!(out.status.success());
    let listed: Vec<String> = String::from_utf8(out.stdout).unwrap().lines().map(String::from).collect();
    // config.toml opens with the learning parameters, in LearningConfig's field order; the basis
    // grid and the scene come later.
    assert_eq!(&listed[..4], ["seed", "trials", "episodes", "steps"]);
    let position = |key: &str| listed.iter().position(|k| k == key).unwrap_or_else(|| panic!("{key} listed"));
    assert!(position("basis.grid.1.1") > position("gamma"));
    assert!(position("scene.ball.distance") > position("basis.grid.1.1"));
    // A seed a config.toml cannot hold is refused by name before any key is set.
    let out = activepi(&["batting", "fig6", "--seed", "9223372036854775808", "--set", "episodes=5"]);
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--seed"));
}
