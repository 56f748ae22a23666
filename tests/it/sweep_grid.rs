//! Sweep grids: parsing any numeric key of Figure 6's configuration (scene, learning, basis),
//! cartesian order (first axis slowest) and validation before anything runs.

use activepi::experiments::batting::fig6::Fig6Config;
use activepi::experiments::batting::sweep::{Axis, SweepConfig};
use activepi::experiments::config::checked::ConfigError;
use activepi::experiments::config::checked::SweepError;
use activepi::keys::KeyError;
use activepi::physics::scene_config::{SceneConfig, SceneError};

fn axis(text: &str) -> Result<Axis, SweepError> {
    Axis::parse(&Fig6Config::default(), text)
}

#[test]
fn an_axis_parses_its_key_and_values_in_order() {
    let a = axis("ball.distance=0.85, 0.95,1.05").unwrap();
    assert_eq!(a.key, "ball.distance");
    assert_eq!(a.values, vec![0.85, 0.95, 1.05]);
    assert_eq!(axis("scene.ball.distance=0.9").unwrap().values, vec![0.9], "the config.toml spelling works too");
}

#[test]
fn a_given_axis_replaces_the_files_axis_of_its_key_and_others_follow_in_order() {
    let file = SweepConfig {
        base: Fig6Config::default(),
        axes: vec![axis("ball.distance=0.9,1.0").unwrap(), axis("noise.std=0.5,1").unwrap()],
    };
    let merged = file.with_axes(vec![axis("noise.std=2").unwrap(), axis("gamma=0.9").unwrap()]);
    let keys: Vec<(&str, &[f64])> = merged.axes.iter().map(|a| (a.key.as_str(), a.values.as_slice())).collect();
    assert_eq!(keys, [("ball.distance", &[0.9, 1.0][..]), ("noise.std", &[2.0][..]), ("gamma", &[0.9][..])]);
}

#[test]
fn the_grid_is_cartesian_with_the_first_axis_slowest() {
    let cfg = SweepConfig {
        base: Fig6Config::default(),
        axes: vec![axis("ball.distance=0.9,1.0").unwrap(), axis("noise.std=0.5,1,2").unwrap()],
    };
    let grid = cfg.grid();
    assert_eq!(grid.len(), 6);
    assert_eq!(grid[0], vec![0.9, 0.5]);
    assert_eq!(grid[1], vec![0.9, 1.0]);
    assert_eq!(grid[3], vec![1.0, 0.5]);
    assert_eq!(grid[5], vec![1.0, 2.0]);
    let points = cfg.configs().unwrap();
    assert_eq!(points[4].scene.ball.distance, 1.0);
    assert_eq!(points[4].scene.noise.std, 1.0);
    assert_eq!(points[4].scene.ball.mass, Fig6Config::default().scene.ball.mass, "unswept keys keep the base value");
    assert_eq!(cfg.jobs(), 6 * 100 * 4);
}

#[test]
fn learning_and_basis_keys_are_axes_too() {
    let cfg = SweepConfig {
        base: Fig6Config::default(),
        axes: vec![
            axis("episodes=20,50").unwrap(),
            axis("basis.sigma=1,4.7").unwrap(),
            axis("candidates.2.epsilon=0.2").unwrap(),
            axis("gamma=0.9").unwrap(),
        ],
    };
    let points = cfg.configs().unwrap();
    assert_eq!(points.len(), 4);
    assert_eq!(points[2].learning.episodes, 50);
    assert_eq!(points[2].basis.sigma, activepi::experiments::batting::basis::Width::Common(1.0));
    assert_eq!(points[3].candidates[1].epsilon, 0.2);
    assert_eq!(points[3].candidates[0].epsilon, 0.1, "other candidates keep their values");
    assert_eq!(points[0].learning.gamma, 0.9);
}

#[test]
fn unknown_keys_and_out_of_range_values_are_refused_with_their_name() {
    assert!(matches!(axis("ball.size=1,2"), Err(SweepError::Key(KeyError::Unknown { key, .. })) if key == "ball.size"));
    assert!(matches!(
        axis("ball.mass=0.1,-1"),
        Err(SweepError::Invalid(ConfigError::Scene(SceneError::OutOfRange { key, .. }))) if key == "ball.mass"
    ));
    assert!(matches!(axis("noise.std=nan"), Err(SweepError::Key(KeyError::Unparsable { .. }))));
    assert!(matches!(axis("scene.step.hold=1.5"), Err(SweepError::Key(KeyError::Unparsable { .. }))));
    assert!(matches!(axis("episodes=0"), Err(SweepError::Invalid(ConfigError::Parameter(p))) if p.param == "episodes"));
    assert!(
        matches!(axis("basis.sigma=0"), Err(SweepError::Invalid(ConfigError::Parameter(p))) if p.param == "basis.sigma")
    );
    assert!(matches!(axis("seed=1,2"), Err(SweepError::NotSweepable(k)) if k == "seed"));
    assert!(matches!(axis("ball.distance"), Err(SweepError::Malformed(_))), "an axis needs KEY=VALUES");
}

#[test]
fn a_grid_point_that_breaks_a_relation_between_parameters_is_refused_before_running() {
    // Each value fits the base scene on its own, but a 0.15 m radius does not fit a 0.25 m link 2.
    let cfg = SweepConfig {
        base: Fig6Config::default(),
        axes: vec![axis("link2.radius=0.05,0.15").unwrap(), axis("link2.length=0.35,0.25").unwrap()],
    };
    assert!(
        matches!(cfg.configs(), Err(SweepError::Invalid(ConfigError::Scene(SceneError::OutOfRange { key, .. }))) if key == "link2.radius")
    );
    let twice = SweepConfig {
        base: Fig6Config::default(),
        axes: vec![axis("ball.distance=0.9").unwrap(), axis("scene.ball.distance=1.0").unwrap()],
    };
    assert!(matches!(twice.configs(), Err(SweepError::Twice(k)) if k == "scene.ball.distance"));
}

#[test]
fn every_serialised_scene_field_is_a_key_with_a_range_that_refuses_nan() {
    use activepi::keys::numeric_keys;
    use activepi::physics::scene_config::SceneError;
    // The keys are derived from the serialised scene; each must also have a range, or a new field
    // would reach ODE unchecked.
    let keys = SceneConfig::keys();
    // In the scene's own order (world, step, arm, ... as config.toml writes them), each once, and
    // every key the docs name among them.
    assert_eq!(&keys[..4], ["world.gravity", "step.dt", "step.hold", "step.flight_cap"]);
    let mut unique = keys.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(unique.len(), keys.len(), "no key twice");
    for documented in ["arm.height", "ball.distance", "ball.angle", "pin.height", "noise.std"] {
        assert!(keys.iter().any(|k| k == documented), "{documented} is a key");
    }
    assert!(numeric_keys(&SceneConfig::default()).len() == keys.len());
    SceneConfig::default().validate().expect("every field of the default scene has a range");
    for key in &keys {
        let err = SceneConfig::default().set(key, "NaN").unwrap_err();
        assert!(matches!(&err, SceneError::OutOfRange { key: k, .. } if k == key), "{key}: {err}");
    }
}

#[test]
fn a_sweep_over_iterations_totals_every_job_at_its_own_last_iteration() {
    // Points with L = 1 and L = 2: the summary's reward samples must count both, as trials.csv does.
    let dir = tempfile::tempdir().unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_activepi"))
        .args(["batting", "sweep", "--set", "iterations=1,2", "--trials", "2", "-M", "2", "-N", "3"])
        .args(["--test-episodes", "1", "--criterion-repeats", "1", "--quiet", "--out", dir.path().to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap()).unwrap();
    let mut reader = csv::Reader::from_path(dir.path().join("trials.csv")).unwrap();
    let header = reader.headers().unwrap().clone();
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let mut last = std::collections::BTreeMap::new();
    for rec in reader.records() {
        let rec = rec.unwrap();
        let job = (rec[col("point")].to_string(), rec[col("trial")].to_string(), rec[col("strategy")].to_string());
        let (iteration, samples): (usize, u64) =
            (rec[col("iteration")].parse().unwrap(), rec[col("reward_samples")].parse().unwrap());
        let entry = last.entry(job).or_insert((iteration, samples));
        if iteration >= entry.0 {
            *entry = (iteration, samples);
        }
    }
    let expected: u64 = last.values().map(|(_, s)| s).sum();
    // 2 points × 2 trials × 4 strategies; L = 1 spends 6 reward samples per job, L = 2 spends 12.
    assert_eq!(expected, 2 * 4 * 6 + 2 * 4 * 12);
    assert_eq!(summary["reward_samples"].as_u64(), Some(expected));
}
