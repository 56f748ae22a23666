//! Safety: callback panics stay Rust panics, and bad scene values never reach ODE (docs/choices.md §4).

use std::panic::{catch_unwind, AssertUnwindSafe};

use activepi::environments::batting::Batting;
use activepi::physics::scene::Scene;
use activepi::physics::scene_config::{SceneConfig, SceneError};
use activepi::physics::sim::{ContactPolicy, Geom, Shape, Sim, Surface};
use nalgebra::Vector3;

struct Exploding;

impl ContactPolicy for Exploding {
    fn surface(&mut self, _g1: Geom, _g2: Geom, _points: usize) -> Option<Surface> {
        panic!("boom in the contact callback");
    }
}

/// A sphere sunk into the ground plane, so the collision pass reports a touching pair.
fn sphere_on_ground() -> Sim {
    let mut sim = Sim::new(Vector3::new(0.0, 0.0, -9.8), 8);
    sim.create_plane(Vector3::new(0.0, 0.0, 1.0), 0.0);
    let shape = Shape::Sphere { radius: 0.1 };
    let body = sim.create_body(shape, 1.0);
    sim.set_position(body, Vector3::new(0.0, 0.0, 0.05));
    let geom = sim.create_geom(shape);
    sim.attach_geom(geom, body);
    sim
}

#[test]
fn a_panic_inside_the_contact_callback_surfaces_as_a_rust_panic() {
    let mut sim = sphere_on_ground();
    let result = catch_unwind(AssertUnwindSafe(|| sim.collide(&mut Exploding)));
    let payload = result.expect_err("the policy's panic is re-raised");
    let message = payload.downcast_ref::<&str>().copied().unwrap_or_default();
    assert_eq!(message, "boom in the contact callback");
    sim.step_world(0.0075);
    assert_eq!(sim.world_steps(), 1, "the world is still usable after the panic");
}

/// Sets `key` directly in the struct (bypassing `set`) so that `validate` alone must catch it.
fn with(key: &str, value: f64) -> SceneConfig {
    let mut c = SceneConfig::default();
    let slot: &mut f64 = match key {
        "link1.mass" => &mut c.link1.mass,
        "link2.mass" => &mut c.link2.mass,
        "ball.mass" => &mut c.ball.mass,
        "pin.mass" => &mut c.pin.mass,
        "ball.radius" => &mut c.ball.radius,
        "link1.radius" => &mut c.link1.radius,
        "joint1.hi_stop" => &mut c.joint1.hi_stop,
        "joint2.lo_stop" => &mut c.joint2.lo_stop,
        "step.dt" => &mut c.step.dt,
        "contact.arm_ball.mu" => &mut c.contact.arm_ball.mu,
        "contact.ground.bounce" => &mut c.contact.ground.bounce,
        "ball.distance" => &mut c.ball.distance,
        _ => panic!("no such test key {key}"),
    };
    *slot = value;
    c
}

const BAD: &[(&str, f64)] = &[
    ("link1.mass", -1.0),
    ("link2.mass", 0.0),
    ("ball.mass", f64::NAN),
    ("pin.mass", f64::INFINITY),
    ("ball.radius", 0.0),
    ("link1.radius", 0.0),
    ("link1.radius", 0.4),
    ("joint1.hi_stop", 3.5),
    ("joint2.lo_stop", -3.2),
    ("joint2.lo_stop", f64::NAN),
    ("step.dt", 0.0),
    ("step.dt", -0.0075),
    ("step.dt", f64::NAN),
    ("contact.arm_ball.mu", -0.1),
    ("contact.ground.bounce", 1.5),
    ("ball.distance", f64::NAN),
];

#[test]
fn every_invalid_scene_value_is_refused_with_its_name_before_ode_sees_it() {
    for &(key, value) in BAD {
        let config = with(key, value);
        let err = config.validate().expect_err(key);
        assert!(matches!(&err, SceneError::OutOfRange { key: k, .. } if k == key), "{key} = {value}: {err}");
        assert!(err.to_string().contains(key) && err.to_string().contains("allowed"), "{err}");
        // Reaching ODE with any of these would abort the test process.
        assert!(Scene::new(&config).is_err(), "{key} = {value}");
        assert!(Batting::new(config).is_err(), "{key} = {value}");
    }
}

#[test]
fn set_refuses_bad_values_and_counts_by_name() {
    let mut c = SceneConfig::default();
    for (key, value) in [("step.hold", "0"), ("step.hold", "2.5"), ("link1.mass", "NaN"), ("noise.std", "-1")] {
        let err = c.set(key, value).expect_err(key);
        assert!(err.to_string().contains(key), "{err}");
    }
    let err = c.set("link1.mass", "heavy").unwrap_err();
    assert!(matches!(err, SceneError::Unparsable { .. }), "{err}");
    assert_eq!(c, SceneConfig::default(), "refused values leave the configuration unchanged");
}

#[test]
fn an_unknown_key_is_refused_with_the_list_of_valid_keys() {
    let err = SceneConfig::default().set("ball.colour", "red").unwrap_err();
    let text = err.to_string();
    assert!(text.contains("ball.colour") && text.contains("ball.distance") && text.contains("contact.arm_ball.bounce"));
}

#[test]
fn every_table_value_is_a_key_and_set_reaches_it() {
    let keys = SceneConfig::keys();
    assert_eq!(keys.len(), 43);
    for key in [
        "ball.distance",
        "ball.angle",
        "noise.std",
        "noise.per_substep",
        "step.quick_iterations",
        "link1.mass",
        "link1.length",
        "contact.arm_ball.bounce",
        "contact.arm_ball.mu",
        "step.dt",
        "step.hold",
        "joint2.lo_stop",
        "actions.a1.torque2",
        "contact.max_points",
    ] {
        assert!(keys.iter().any(|k| k == key), "{key}");
    }
    let mut c = SceneConfig::default();
    c.set("ball.distance", "1.0").unwrap();
    c.set("step.hold", "5").unwrap();
    c.set("contact.arm_ball.bounce", "0.5").unwrap();
    assert_eq!((c.ball.distance, c.step.hold, c.contact.arm_ball.bounce), (1.0, 5, 0.5));
    let get = |key: &str| activepi::keys::get(&c, key);
    assert_eq!((get("ball.distance"), get("step.hold")), (Some(1.0), Some(5.0)));
}

#[test]
fn a_partial_toml_scene_keeps_the_spec_defaults_elsewhere() {
    let c: SceneConfig =
        toml::from_str("[ball]\ndistance = 1.1\n[contact.arm_ball]\nmu = 0.2\nbounce = 0.7\n").unwrap();
    assert_eq!(c.ball.distance, 1.1);
    assert_eq!(c.ball.angle, 0.05);
    assert_eq!(c.contact.arm_ball.mu, 0.2);
    assert_eq!(c.contact.ground.mu, 1.0);
    assert_eq!(c.link1.mass, 11.5);
    assert_eq!(c.step.dt, 0.0075);
    assert!(toml::from_str::<SceneConfig>("[ball]\ncolour = 1\n").is_err());
}
