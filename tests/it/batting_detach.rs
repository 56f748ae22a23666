//! Exact detachment changes no bit: episodes that take ball and pin out of the dynamics
//! once they provably cannot reach the arm, and fly the ball without the arm after the last
//! decision step, are identical to the full simulation in every (s, a, s', r), hit, landing,
//! carry and `dWorldStep` count; and the bound they rest on holds on simulated episodes.

use activepi::environments::batting::{Batting, PostHit, PreHit};
use activepi::learning::environment::Environment;
use activepi::learning::rng::stream;
use activepi::physics::phases::{Phase, PhaseLog};
use activepi::physics::reach::{ArmReach, BallMotion, BodyReach};
use activepi::physics::scene_config::SceneConfig;
use activepi::physics::sim::BodyState;
use nalgebra::{Matrix3, Vector3};
use rand::Rng;

const STEPS: usize = 12;

/// The scene these tests exercise detachment on: the arm plane at 0.40 m (preset `arm-0.40`). On
/// the canonical 0.35 m scene the arm's reach cylinder reaches down to the pin's top, so ball and
/// pin can never be proved out of reach and nothing detaches (tested below).
fn earlier_scene() -> SceneConfig {
    let mut config = SceneConfig::default();
    config.arm.height = activepi::physics::scene_config::EARLIER_ARM_HEIGHT;
    config
}

/// How an episode's torque noise is drawn.
#[derive(Clone, Copy, Debug)]
enum Noise {
    /// From the episode stream (`Environment::step`).
    Seeded,
    /// δ = 0.
    Zero,
}

/// Everything an episode exposes, as bits.
#[derive(Debug, PartialEq)]
struct EpisodeBits {
    states: Vec<[u64; 4]>,
    actions: Vec<usize>,
    rewards: Vec<u64>,
    hit: Option<(u32, usize)>,
    landing: Option<[u64; 3]>,
    physics_steps: u64,
}

/// One episode of `actions` from the episode stream of `seed`, through reset/step/settle_rewards.
fn episode(env: &mut Batting, seed: u64, actions: &[usize], noise: Noise, rewarded: bool) -> EpisodeBits {
    let before = env.physics_steps();
    let mut states = vec![env.reset(seed, rewarded).0.map(f64::to_bits)];
    for &a in actions {
        let s = match noise {
            Noise::Seeded => env.step(a).state,
            Noise::Zero => env.step_with_noise(a, [0.0, 0.0]).unwrap().1,
        };
        states.push(s.0.map(f64::to_bits));
    }
    let mut rewards = vec![0.0; actions.len()];
    if rewarded {
        env.settle_rewards(&mut rewards);
    }
    let scene = env.scene().unwrap();
    EpisodeBits {
        states,
        actions: actions.to_vec(),
        rewards: rewards.iter().map(|r| r.to_bits()).collect(),
        hit: scene.first_hit().map(|h| (h.substep, h.decision_step)),
        landing: rewarded.then(|| scene.landing().map(|p| [p.x, p.y, p.z].map(f64::to_bits))).flatten(),
        physics_steps: env.physics_steps() - before,
    }
}

fn random_actions(seed: u64) -> Vec<usize> {
    let mut rng = stream(0xDE7A, &[seed]);
    (0..STEPS).map(|_| rng.random_range(0..2)).collect()
}

/// The full simulation and every faster path.
fn environments(config: &SceneConfig) -> (Batting, Vec<Batting>) {
    let full = Batting::with_paths(config.clone(), PreHit::Simulated, PostHit::Attached).unwrap();
    let fast = vec![
        Batting::with_paths(config.clone(), PreHit::Simulated, PostHit::Detached).unwrap(),
        Batting::with_paths(config.clone(), PreHit::Tabulated, PostHit::Detached).unwrap(),
        Batting::new(config.clone()).unwrap(),
    ];
    (full, fast)
}

/// Runs `episodes` seeded random-action episodes (every third reward-free) on the full simulation
/// and on every detaching path and asserts they agree bit for bit. Returns the detaching default
/// path's phases.
fn assert_paths_agree(config: &SceneConfig, episodes: u64) -> PhaseLog {
    let (mut full, mut fast) = environments(config);
    for seed in 0..episodes {
        let rewarded = seed % 3 != 2;
        let actions = random_actions(seed);
        let a = episode(&mut full, seed, &actions, Noise::Seeded, rewarded);
        for env in &mut fast {
            let b = episode(env, seed, &actions, Noise::Seeded, rewarded);
            assert_eq!(a, b, "seed {seed} (rewarded: {rewarded}), {:?}", env.pre_hit());
        }
    }
    assert_eq!(full.phases().steps(Phase::Detached) + full.phases().steps(Phase::BallAlone), 0);
    assert_eq!(full.phases().total_steps(), full.physics_steps());
    fast[2].phases()
}

#[test]
fn a_thousand_random_episodes_are_bit_identical_with_detachment() {
    let phases = assert_paths_agree(&earlier_scene(), 1000);
    let detached = phases.steps(Phase::Detached);
    eprintln!("{phases:?}");
    assert!(detached > 10_000, "detachment is exercised: {detached} detached sub-steps");
    assert!(phases.steps(Phase::Attached) > 0 && phases.steps(Phase::Hit) > 0);
}

#[test]
fn on_the_canonical_scene_the_paths_agree_and_nothing_detaches() {
    let config = SceneConfig::default();
    let arm = ArmReach::new(&config);
    assert!(arm.bottom < config.pin.height, "the reach cylinder ({}) dips below the pin's top", arm.bottom);
    let phases = assert_paths_agree(&config, 200);
    assert_eq!(phases.steps(Phase::Detached) + phases.steps(Phase::BallAlone), 0, "{phases:?}");
}

#[test]
fn the_spec_fact_episodes_are_bit_identical_with_detachment() {
    let config = earlier_scene();
    let facts: [[usize; 12]; 4] =
        [[1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0, 0], [1; 12], [0; 12], [0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1]];
    let (mut full, mut fast) = environments(&config);
    for actions in facts {
        for noise in [Noise::Zero, Noise::Seeded] {
            for rewarded in [true, false] {
                let a = episode(&mut full, 3, &actions, noise, rewarded);
                for env in &mut fast {
                    let b = episode(env, 3, &actions, noise, rewarded);
                    assert_eq!(a, b, "actions {actions:?}, noise {noise:?}, rewarded {rewarded}");
                }
            }
        }
    }
    assert!(fast[2].phases().steps(Phase::Detached) > 0);
}

#[test]
fn other_scenes_are_bit_identical_with_detachment() {
    let variants: &[&[(&str, &str)]] = &[
        // A near ball and a far ball.
        &[("ball.distance", "0.85")],
        &[("ball.distance", "1.0"), ("ball.angle", "-0.1")],
        &[("ball.angle", "0.3")],
        // A high bounce, off the ground and off the arm.
        &[("contact.ground.bounce", "0.9"), ("contact.arm_ball.bounce", "1.0")],
        // A heavy pin, and a light one the ball knocks about.
        &[("pin.mass", "40")],
        &[("ball.mass", "0.4"), ("pin.mass", "0.3")],
        &[("link1.mass", "8"), ("link2.mass", "9")],
        &[("contact.ball_pin.mu", "0.1"), ("contact.ground.bounce", "0.5"), ("contact.arm_ball.bounce", "0.3")],
        &[("step.dt", "0.005"), ("step.hold", "7")],
        &[("noise.std", "4"), ("pin.width", "0.08"), ("pin.height", "0.25")],
        // Pins the arm can hit: below the ball, and an arm dragging on the ground.
        &[("arm.height", "0.2")],
        &[("arm.height", "0.06"), ("link1.radius", "0.07"), ("link2.radius", "0.07")],
        // Long flights that reach the cap: weak gravity, and a short cap.
        &[("world.gravity", "-1.5")],
        &[("step.flight_cap", "12")],
    ];
    for sets in variants {
        let mut config = earlier_scene();
        for (k, v) in *sets {
            config.set(k, v).unwrap();
        }
        config.validate().unwrap();
        let phases = assert_paths_agree(&config, 90);
        eprintln!("{sets:?}: {phases:?}");
    }
}

#[test]
fn flights_to_the_cap_fly_the_ball_alone() {
    let mut config = earlier_scene();
    config.set("world.gravity", "-1.5").unwrap();
    let phases = assert_paths_agree(&config, 60);
    assert!(phases.steps(Phase::BallAlone) > 100, "{phases:?}");
}

#[test]
fn a_reward_asked_for_after_detaching_before_the_landing_is_simulated_again_exactly() {
    let config = earlier_scene();
    let (mut full, mut fast) = environments(&config);
    let env = &mut fast[2];
    let mut tried = 0;
    for seed in 0..200u64 {
        let actions = random_actions(seed);
        full.reset(seed, true);
        env.reset(seed, false);
        for &a in &actions {
            assert_eq!(full.step(a).state.0.map(f64::to_bits), env.step(a).state.0.map(f64::to_bits));
        }
        let scene = env.scene().unwrap();
        if !(scene.detached_now() && scene.landing().is_none()) {
            continue;
        }
        let (mut r1, mut r2) = (vec![0.0; STEPS], vec![0.0; STEPS]);
        full.settle_rewards(&mut r1);
        env.settle_rewards(&mut r2);
        assert_eq!(
            r1.iter().map(|r| r.to_bits()).collect::<Vec<_>>(),
            r2.iter().map(|r| r.to_bits()).collect::<Vec<_>>()
        );
        assert!(r1.iter().any(|&r| r > 0.0), "seed {seed} hit: {r1:?}");
        tried += 1;
        assert_eq!(env.simulated_again(), tried);
        assert_eq!(full.physics_steps(), env.physics_steps());
    }
    assert!(tried >= 5, "{tried} episodes detached before the landing");
}

/// A body state at `position` with linear velocity `v`, at rest otherwise.
fn state(position: Vector3<f64>, v: Vector3<f64>) -> BodyState {
    BodyState {
        position,
        quaternion: [1.0, 0.0, 0.0, 0.0],
        rotation: [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0],
        linear_velocity: v,
        angular_velocity: Vector3::zeros(),
    }
}

#[test]
fn the_reach_cylinder_and_the_energy_bound_are_as_stated() {
    let config = earlier_scene();
    let arm = ArmReach::new(&config);
    assert!((arm.radius - 1.02).abs() < 1e-12 && (arm.bottom - 0.33).abs() < 1e-12 && (arm.top - 0.47).abs() < 1e-12);
    // The straight arm at φ = 0 fits; moved up by 3 cm it does not.
    let (a, b) = (Vector3::new(0.05, 0.0, 0.4), Vector3::new(0.6, 0.0, 0.4));
    assert!(arm.holds_capsule(a, b, 0.05));
    assert!(!arm.holds_capsule(a + Vector3::new(0.0, 0.0, 0.03), b, 0.05));
    // A ball rolling under the arm is clear of it; 5 cm higher it is not.
    assert!(arm.clear_of_sphere(Vector3::new(0.5, 0.0, 0.2), 0.1));
    assert!(!arm.clear_of_sphere(Vector3::new(0.5, 0.0, 0.25), 0.1));
    assert!(arm.clear_of_sphere(Vector3::new(1.2, 0.0, 0.4), 0.1));
    let inertia = Matrix3::identity() * 4e-4;
    // A ball at rest on the ground: speed bound √(2·g·(0.1 + SINK)), never above 0.11 + 0.1.
    let ball =
        BodyReach::new(&state(Vector3::new(2.0, 0.0, 0.1), Vector3::zeros()), 0.1, &inertia, 0.1, 0.1, -9.8).unwrap();
    assert!((ball.speed() - (2.0 * 9.8 * 0.11f64).sqrt()).abs() < 1e-12);
    assert!((ball.highest() - 0.21).abs() < 1e-12);
    assert!(ball.clear_of_arm(&arm, 10.0), "below the arm's bottom whatever the time");
    // Flying at 5 m/s 1.5 m out: clear for 0.05 s, not for 0.2 s.
    let flying =
        BodyReach::new(&state(Vector3::new(1.5, 0.0, 0.4), Vector3::new(5.0, 0.0, 0.0)), 0.1, &inertia, 0.1, 0.1, -9.8)
            .unwrap();
    assert!(flying.clear_of_arm(&arm, 0.05));
    assert!(!flying.clear_of_arm(&arm, 0.2));
    assert!(
        BodyReach::new(&state(Vector3::new(2.0, 0.0, 0.1), Vector3::zeros()), 0.1, &inertia, 0.1, 0.1, 0.0).is_none()
    );
}

#[test]
fn free_bodies_gain_less_energy_and_balls_turn_less_than_the_bounds_allow_in_simulated_episodes() {
    use activepi::physics::reach::{ENERGY_MARGIN, SINK};
    use activepi::physics::scene::Scene;
    let config = earlier_scene();
    let (a1, a2) = (&config.actions.a1, &config.actions.a2);
    let g = -config.world.gravity;
    // The energy a body has now, without the bound's allowances, and the allowance on top of an
    // energy `e` of which `potential` is potential.
    let potential = |b: &BodyReach| b.mass * g * b.centre.z.max(b.rest);
    let raw = |b: &BodyReach| (b.energy - b.mass * g * SINK - potential(b)) / (1.0 + ENERGY_MARGIN) + potential(b);
    let allowance = |b: &BodyReach, kinetic: f64| ENERGY_MARGIN * kinetic + b.mass * g * SINK;
    let mut worst: f64 = 0.0;
    let mut worst_velocity: f64 = 0.0;
    let mut worst_height: f64 = 0.0;
    // How far outside the box of `m`'s velocity components `v` lies, as a share of `m`'s slack.
    let outside_box = |m: &BallMotion, v: nalgebra::Vector2<f64>| {
        let out = |x: f64, a: f64, b: f64| (a.min(b) - x).max(x - a.max(b)).max(0.0);
        out(v.x, m.velocity.x, m.rolling.x).max(out(v.y, m.velocity.y, m.rolling.y)) / m.slack()
    };
    for seed in 0..300u64 {
        let mut scene = Scene::new(&config).unwrap();
        let mut rng = stream(0xE4E6, &[seed]);
        // The lowest energies (pooled; the ball's own) since the arm last touched ball or pin,
        // and, for the ball's own, since ball and pin were last within touching distance.
        let (mut pool_min, mut ball_min) = (f64::INFINITY, f64::INFINITY);
        let (mut pool_kinetic, mut ball_kinetic) = (0.0, 0.0);
        // The ball's motions since it last touched the arm or came within reach of the pin.
        let mut motions: Vec<BallMotion> = Vec::new();
        for _ in 0..STEPS {
            let a = if rng.random_range(0..2) == 0 { a1 } else { a2 };
            let d: [f64; 2] = [rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0)];
            for _ in 0..config.step.hold {
                let hits = scene.phases().steps(Phase::Hit);
                scene.substep([a.torque1 + d[0], a.torque2 + d[1]]);
                if scene.first_hit().is_none() {
                    continue;
                }
                let [ball, pin] = scene.ball_and_pin_reach().unwrap();
                let pool = raw(&ball) + raw(&pin);
                let kinetic = |b: &BodyReach| raw(b) - potential(b);
                let motion = scene.ball_motion().unwrap();
                let apart = (ball.centre - pin.centre).norm() > ball.extent + pin.extent;
                if scene.phases().steps(Phase::Hit) > hits || !apart {
                    motions.clear();
                } else {
                    for m in &motions {
                        worst_velocity = worst_velocity.max(outside_box(m, motion.velocity));
                        // The apex of its vertical energy then, and the bound's allowance above it.
                        let apex = m.centre.z.max(m.radius) + 0.5 * m.vertical_velocity.powi(2) / g;
                        let over = (motion.centre.z - apex).max(0.0);
                        worst_height = worst_height.max(over / (m.highest - m.radius - apex));
                    }
                }
                motions.push(motion);
                if scene.phases().steps(Phase::Hit) > hits {
                    (pool_min, ball_min) = (pool, raw(&ball));
                    (pool_kinetic, ball_kinetic) = (kinetic(&ball) + kinetic(&pin), kinetic(&ball));
                    continue;
                }
                let pool_allowance = allowance(&ball, pool_kinetic) + pin.mass * g * SINK;
                worst = worst.max((pool - pool_min) / pool_allowance);
                if pool < pool_min {
                    (pool_min, pool_kinetic) = (pool, kinetic(&ball) + kinetic(&pin));
                }
                if apart {
                    if ball_min.is_finite() {
                        worst = worst.max((raw(&ball) - ball_min) / allowance(&ball, ball_kinetic));
                    }
                    if raw(&ball) < ball_min {
                        (ball_min, ball_kinetic) = (raw(&ball), kinetic(&ball));
                    }
                } else {
                    ball_min = f64::INFINITY;
                }
            }
        }
    }
    eprintln!("largest energy gain of free bodies, as a share of the bound's allowance: {worst}");
    eprintln!("largest rise of the ball above its vertical energy's apex, as a share of the allowance: {worst_height}");
    eprintln!("largest excursion of the ball's velocity outside its box, as a share of the slack: {worst_velocity}");
    assert!(worst > 0.0 && worst < 0.5, "free bodies used {worst} of the allowance");
    assert!(worst_height < 0.5, "the ball rose by {worst_height} of the allowance");
    assert!(worst_velocity < 0.5, "the ball's velocity used {worst_velocity} of the slack");
}
