//! Configuration layering on Figure 6's configurations (docs/choices.md §4.1): a partial file keeps
//! its own experiment's defaults, unknown and mistyped keys are named, and every layer (preset,
//! file, keys, `--set`, a sweep's `[base]`) replaces only the leaf keys it names; a tagged table
//! whose kind changes is replaced whole.

use activepi::experiments::batting::config::Fig6Config;
use activepi::experiments::batting::presets::Preset;
use activepi::experiments::batting::sweep::SweepConfig;
use activepi::experiments::chain::fig4::Fig4Config;
use activepi::experiments::config::file::{ConfigFileError, Layered};
use activepi::experiments::config::layers::{layered, Layers};
use activepi::learning::iteration::Improvement;
use activepi::learning::policy::Ties;

#[test]
fn a_partial_file_keeps_the_defaults_of_its_own_experiment() {
    // Figure 4 and Figure 6 share LearningConfig but not its values: γ alone must leave
    // each experiment's own M, N and L in place.
    let fig6 = Fig6Config::from_toml("gamma = 0.8\n[scene.ball]\ndistance = 0.9\n").unwrap();
    let fig4 = Fig4Config::from_toml("gamma = 0.8\n").unwrap();
    assert_eq!((fig6.learning.gamma, fig6.learning.episodes, fig6.iteration.iterations), (0.8, 20, 4));
    assert_eq!((fig4.learning.gamma, fig4.learning.episodes, fig4.iteration.iterations), (0.8, 5, 5));
    assert_eq!(fig6.scene.ball.distance, 0.9);
    let sweep = SweepConfig::from_toml("[base]\ntrials = 3\n[[axes]]\nkey = \"gamma\"\nvalues = [0.9]\n").unwrap();
    assert_eq!((sweep.base.learning.trials, sweep.base.learning.episodes, sweep.axes.len()), (3, 20, 1));
}

#[test]
fn unknown_and_mistyped_keys_are_named() {
    let unknown = Fig6Config::from_toml("gama = 0.9\n").unwrap_err();
    assert!(matches!(&unknown, ConfigFileError::UnknownKey { key, known } if key == "gama" && known.contains("gamma")));
    assert!(unknown.to_string().starts_with("unknown field `gama`, expected one of "), "{unknown}");
    let nested = SweepConfig::from_toml("[base]\ngama = 0.9\n").unwrap_err().to_string();
    assert!(nested.contains("unknown field `gama`"), "{nested}");
    let typed = Fig4Config::from_toml("seed = 3\ntrials = \"many\"\n").unwrap_err();
    assert!(matches!(&typed, ConfigFileError::Value { key: Some(k), .. } if k == "trials"));
    assert!(typed.to_string().starts_with("`trials`: invalid type: string \"many\""), "{typed}");
}

const MASS: &str = "[scene.ball]\nmass = 0.15\n";

#[test]
fn a_layer_replaces_only_the_leaf_keys_it_names_in_nested_tables() {
    let preset = Preset::Arm040.fig6();
    assert_eq!(preset.scene.arm.height, 0.40);
    // Preset + file.
    let cfg = layered(preset.clone(), &Layers { file: Some(MASS), ..Layers::default() }, &[]).unwrap();
    assert_eq!((cfg.scene.arm.height, cfg.scene.ball.mass), (0.40, 0.15));
    assert_eq!(cfg.scene.ball.distance, preset.scene.ball.distance);
    // File + keys (the flags, Python's keyword tables): the keys' table keeps the file's leaves.
    let mut keys = toml::Table::new();
    keys.insert("scene".into(), toml::Value::Table("[ball]\nradius = 0.05\n".parse().unwrap()));
    let cfg = layered(preset.clone(), &Layers { file: Some(MASS), keys, sets: &[] }, &[]).unwrap();
    assert_eq!((cfg.scene.arm.height, cfg.scene.ball.mass, cfg.scene.ball.radius), (0.40, 0.15, 0.05));
    // File + --set.
    let sets = [("ball.distance".to_string(), "0.9".to_string())];
    let cfg = layered(preset.clone(), &Layers { file: Some(MASS), sets: &sets, ..Layers::default() }, &["scene"]);
    let cfg = cfg.unwrap();
    assert_eq!((cfg.scene.arm.height, cfg.scene.ball.mass, cfg.scene.ball.distance), (0.40, 0.15, 0.9));
    // A sweep's [base] over Figure 6's defaults.
    let sweep =
        SweepConfig::from_toml("[base.scene.ball]\nmass = 0.15\n[[axes]]\nkey = \"gamma\"\nvalues = [0.9]\n").unwrap();
    let mut expected = Fig6Config::default();
    expected.scene.ball.mass = 0.15;
    assert_eq!(sweep.base, expected);
}

#[test]
fn a_tagged_table_whose_kind_changes_is_replaced_whole_and_otherwise_merged() {
    let base = Fig6Config {
        improvement: Improvement::EpsilonGreedy { offset: 3, ties: Ties::Split },
        ..Fig6Config::default()
    };
    let same_kind = "[improvement]\noffset = 2\n";
    let cfg = layered(base.clone(), &Layers { file: Some(same_kind), ..Layers::default() }, &[]).unwrap();
    assert_eq!(cfg.improvement, Improvement::EpsilonGreedy { offset: 2, ties: Ties::Split });
    let other_kind = "[improvement]\nkind = \"softmax\"\ntau = 0.5\n";
    let cfg = layered(base, &Layers { file: Some(other_kind), ..Layers::default() }, &[]).unwrap();
    assert_eq!(cfg.improvement, Improvement::Softmax { tau: 0.5 });
}
