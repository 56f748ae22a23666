//! Sweep grids (issue 4): parsing, cartesian order (first axis slowest) and validation before
//! anything runs.

use activepi::experiments::batting_fig6::Fig6Config;
use activepi::experiments::batting_sweep::{parse_axis, SweepConfig};
use activepi::physics::scene_config::SceneError;

#[test]
fn an_axis_parses_its_key_and_values_in_order() {
    let axis = parse_axis("ball.distance=0.85, 0.95,1.05").unwrap();
    assert_eq!(axis.key, "ball.distance");
    assert_eq!(axis.values, vec![0.85, 0.95, 1.05]);
}

#[test]
fn the_grid_is_cartesian_with_the_first_axis_slowest() {
    let cfg = SweepConfig {
        base: Fig6Config::default(),
        axes: vec![parse_axis("ball.distance=0.9,1.0").unwrap(), parse_axis("noise.std=0.5,1,2").unwrap()],
    };
    let grid = cfg.grid();
    assert_eq!(grid.len(), 6);
    assert_eq!(grid[0], vec![0.9, 0.5]);
    assert_eq!(grid[1], vec![0.9, 1.0]);
    assert_eq!(grid[3], vec![1.0, 0.5]);
    assert_eq!(grid[5], vec![1.0, 2.0]);
    let scenes = cfg.scenes().unwrap();
    assert_eq!(scenes[4].ball.distance, 1.0);
    assert_eq!(scenes[4].noise.std, 1.0);
    assert_eq!(scenes[4].ball.mass, Fig6Config::default().scene.ball.mass, "unswept keys keep the base value");
    assert_eq!(cfg.jobs(), 6 * 100 * 4);
}

#[test]
fn unknown_keys_and_out_of_range_values_are_refused_with_their_name() {
    assert!(matches!(parse_axis("ball.size=1,2"), Err(SceneError::UnknownKey { key, .. }) if key == "ball.size"));
    assert!(matches!(parse_axis("ball.mass=0.1,-1"), Err(SceneError::OutOfRange { key, .. }) if key == "ball.mass"));
    assert!(matches!(parse_axis("noise.std=nan"), Err(SceneError::OutOfRange { .. }) | Err(SceneError::Unparsable { .. })));
    assert!(matches!(parse_axis("step.hold=1.5"), Err(_)));
    assert!(parse_axis("ball.distance").is_err(), "an axis needs KEY=VALUES");
}

#[test]
fn a_grid_point_that_breaks_a_relation_between_parameters_is_refused_before_running() {
    // Each value is in range on its own, but a 0.2 m radius does not fit a 0.35 m link 2.
    let cfg = SweepConfig { base: Fig6Config::default(), axes: vec![parse_axis("link2.radius=0.05,0.2").unwrap()] };
    assert!(matches!(cfg.scenes(), Err(SceneError::OutOfRange { key, .. }) if key == "link2.radius"));
}
