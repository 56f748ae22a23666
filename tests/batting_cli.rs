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
