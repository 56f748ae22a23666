//! The pre-hit track changes no bit: episodes with ball and pin tabulated until the arm
//! first touches them are identical to episodes that simulate them from the first sub-step.

use activepi::environments::batting::{replay_with_pre_hit, Batting, BattingState, Noise, PreHit, Replay};
use activepi::learning::environment::Environment;
use activepi::learning::rng::stream;
use activepi::physics::scene::PreHitTrack;
use activepi::physics::scene_config::SceneConfig;
use rand::Rng;

const STEPS: usize = 12;

/// Everything an episode run through the `Environment` interface exposes, as bits.
#[derive(Debug, PartialEq)]
struct EpisodeBits {
    states: Vec<[u64; 4]>,
    rewards: Vec<u64>,
    hit: Option<(u32, usize)>,
    physics_steps: u64,
}

fn state_bits(s: &BattingState) -> [u64; 4] {
    s.0.map(f64::to_bits)
}

/// One episode of random actions (stream of `seed`) through reset/step/settle_rewards.
fn episode(env: &mut Batting, seed: u64, observe_rewards: bool) -> EpisodeBits {
    let mut actions = stream(0xFA57, &[seed]);
    let mut states = vec![state_bits(&env.reset(seed, observe_rewards))];
    let mut rewards = vec![0.0; STEPS];
    for _ in 0..STEPS {
        states.push(state_bits(&env.step(actions.random_range(0..2)).state));
    }
    if observe_rewards {
        env.settle_rewards(&mut rewards);
    }
    EpisodeBits {
        states,
        rewards: rewards.iter().map(|r| r.to_bits()).collect(),
        hit: env.first_hit().map(|h| (h.substep, h.decision_step)),
        physics_steps: env.physics_steps(),
    }
}

/// A replay's numbers as bits: every decision step, hit, landing, carry, and every sub-step's arm
/// pose and ball centre (flight included).
fn replay_bits(r: &Replay) -> Vec<u64> {
    let mut bits = Vec::new();
    for s in &r.steps {
        bits.extend(state_bits(&s.state));
        bits.extend(s.torques.map(f64::to_bits));
        bits.push(s.reward.to_bits());
        bits.extend(state_bits(&s.next_state));
    }
    bits.extend(r.hit.map_or([u64::MAX; 2], |h| [u64::from(h.substep), h.decision_step as u64]));
    bits.extend(r.landing.map_or([u64::MAX; 3], |p| [p.x, p.y, p.z].map(f64::to_bits)));
    bits.push(r.carry.to_bits());
    bits.push(r.physics_steps);
    for (arm, ball) in r.trace.arm.iter().zip(&r.trace.ball) {
        bits.extend(arm.iter().flat_map(|p| [p.x, p.y]).map(f64::to_bits));
        bits.extend([ball.x, ball.y, ball.z].map(f64::to_bits));
    }
    bits
}

fn replay_on(config: &SceneConfig, pre_hit: PreHit, actions: &[usize], noise: &Noise) -> Replay {
    replay_with_pre_hit(config, pre_hit, actions, noise).unwrap()
}

/// Runs `episodes` seeded random-action episodes on both paths, rewarded and reward-free, plus
/// `replays` traced replays, and asserts they agree bit for bit. Returns the hits seen.
fn assert_paths_agree(config: &SceneConfig, episodes: u64, replays: u64) -> usize {
    let mut plain = Batting::with_pre_hit(config.clone(), PreHit::Simulated).unwrap();
    let mut fast = Batting::with_pre_hit(config.clone(), PreHit::Tabulated).unwrap();
    assert_eq!(fast.pre_hit(), PreHit::Tabulated, "the track is exact for {config:?}");
    let mut hits = 0;
    for seed in 0..episodes {
        let observe = seed % 3 != 2;
        let a = episode(&mut plain, seed, observe);
        let b = episode(&mut fast, seed, observe);
        assert_eq!(a, b, "seed {seed} (rewarded: {observe})");
        hits += usize::from(a.hit.is_some());
    }
    for seed in 0..replays {
        let mut actions = stream(0xFA58, &[seed]);
        let actions: Vec<usize> = (0..STEPS).map(|_| actions.random_range(0..2)).collect();
        let noise = Noise::Seed(seed);
        let a = replay_on(config, PreHit::Simulated, &actions, &noise);
        let b = replay_on(config, PreHit::Tabulated, &actions, &noise);
        assert_eq!(replay_bits(&a), replay_bits(&b), "replay seed {seed}, actions {actions:?}");
    }
    hits
}

#[test]
fn three_hundred_random_episodes_are_bit_identical_with_the_pre_hit_track() {
    let hits = assert_paths_agree(&SceneConfig::default(), 300, 60);
    assert!(hits > 200, "the episodes exercise the hit: {hits} of 300");
}

#[test]
fn the_spec_fact_episodes_are_bit_identical_with_the_pre_hit_track() {
    let config = SceneConfig::default();
    let facts: [[usize; 12]; 4] =
        [[1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0, 0], [1; 12], [0; 12], [0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1]];
    for actions in facts {
        for noise in [Noise::Zero, Noise::Seed(3)] {
            let a = replay_on(&config, PreHit::Simulated, &actions, &noise);
            let b = replay_on(&config, PreHit::Tabulated, &actions, &noise);
            assert_eq!(replay_bits(&a), replay_bits(&b), "actions {actions:?}, noise {noise:?}");
        }
    }
}

#[test]
fn other_scenes_are_bit_identical_with_the_pre_hit_track() {
    let variants: &[&[(&str, &str)]] = &[
        &[("ball.distance", "0.85")],
        &[("ball.distance", "1.0"), ("ball.angle", "-0.1")],
        &[("ball.angle", "0.3")],
        &[("ball.mass", "0.4"), ("pin.mass", "2.0")],
        &[("link1.mass", "8"), ("link2.mass", "9")],
        &[("contact.ball_pin.mu", "0.1"), ("contact.ground.bounce", "0.5"), ("contact.arm_ball.bounce", "0.3")],
        &[("step.dt", "0.005"), ("step.hold", "7")],
        &[("noise.std", "4"), ("pin.width", "0.08"), ("pin.height", "0.25")],
        // The arm sweeps into the pin below the ball (an arm–pin touch ends the track without a
        // hit), and lower still it drags on the ground (arm–ground contacts during probe passes).
        &[("arm.height", "0.2")],
        &[("arm.height", "0.06"), ("link1.radius", "0.07"), ("link2.radius", "0.07")],
        // Torque noise per sub-step, an open choice (docs/batting-study-archive.md §8).
        &[("noise.per_substep", "1")],
    ];
    for sets in variants {
        let mut config = SceneConfig::default();
        for (k, v) in *sets {
            config.set(k, v).unwrap();
        }
        config.validate().unwrap();
        assert_paths_agree(&config, 40, 8);
    }
}

#[test]
fn the_track_covers_twelve_decision_steps_and_is_shared() {
    let config = SceneConfig::default();
    let a = PreHitTrack::shared(&config).unwrap();
    let b = PreHitTrack::shared(&config).unwrap();
    assert!(std::sync::Arc::ptr_eq(&a, &b));
    assert_eq!(a.len(), 120);
    assert_eq!(a.world_steps(), 120);
}

#[test]
fn an_episode_leaves_the_track_at_the_first_touch_and_never_before() {
    let mut env = Batting::new(SceneConfig::default()).unwrap();
    env.reset(0, true);
    for _ in 0..4 {
        env.step(1);
        assert!(env.scene().unwrap().on_track_now(), "no touch in the first steps of a2");
    }
    for _ in 4..STEPS {
        env.step(1);
    }
    assert!(env.first_hit().is_some());
    assert!(!env.scene().unwrap().on_track_now());
}
