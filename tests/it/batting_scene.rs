//! Facts about the canonical batting scene (docs/batting-scene.md §3.1 "What this scene does").

use std::f64::consts::FRAC_PI_4;

use activepi::environments::batting::{replay, Batting, Noise, Replay};
use activepi::learning::environment::Environment;
use activepi::physics::scene_config::SceneConfig;

/// Replays paper actions (1 = a1, 2 = a2) with zero noise on the default scene.
fn zero_noise(paper_actions: &[usize]) -> Replay {
    let actions: Vec<usize> = paper_actions.iter().map(|a| a - 1).collect();
    replay(&SceneConfig::default(), &actions, &Noise::Zero).unwrap()
}

#[test]
fn initial_state_reads_back_as_pi_over_4_and_rest() {
    let mut env = Batting::new(SceneConfig::default()).unwrap();
    let s = env.reset(7, true);
    assert!((s.0[0] - FRAC_PI_4).abs() < 1e-12, "phi1 = {}", s.0[0]);
    assert!(s.0[1].abs() < 1e-12 && s.0[2].abs() < 1e-12 && s.0[3].abs() < 1e-12, "{:?}", s.0);
}

#[test]
fn a2_four_times_then_a1_hits_at_step_4_and_carries_6_7_m() {
    let r = zero_noise(&[2, 2, 2, 2, 1, 1, 1, 1, 1, 1, 1, 1]);
    eprintln!("hit {:?} carry {} landing {:?}", r.hit, r.carry, r.landing);
    assert_eq!(r.hit.expect("a hit").decision_step, 4);
    assert!((r.carry - 6.7).abs() < 0.1, "carry {}", r.carry);
}

#[test]
fn a2_twelve_times_hits_at_step_5_and_carries_about_1_8_m() {
    let r = zero_noise(&[2; 12]);
    eprintln!("hit {:?} carry {} landing {:?}", r.hit, r.carry, r.landing);
    assert_eq!(r.hit.expect("a hit").decision_step, 5);
    assert!((r.carry - 1.8).abs() < 0.1, "carry {}", r.carry);
}

#[test]
fn on_the_earlier_scene_the_same_swing_carries_2_7_m() {
    // The arm plane through the ball's centre (preset `arm-0.40`) launches it flat.
    let mut scene = SceneConfig::default();
    scene.arm.height = activepi::physics::scene_config::EARLIER_ARM_HEIGHT;
    let r = replay(&scene, &[1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0, 0], &Noise::Zero).unwrap();
    assert_eq!(r.hit.expect("a hit").decision_step, 4);
    assert!((r.carry - 2.7031).abs() < 5e-5, "carry {}", r.carry);
}

#[test]
fn always_a1_never_touches_the_ball() {
    let r = zero_noise(&[1; 12]);
    assert_eq!(r.hit, None);
    assert_eq!(r.carry, 0.0);
    assert!(r.steps.iter().all(|s| s.reward == 0.0));
    let min_phi1 = r.steps.iter().map(|s| s.next_state.0[0]).fold(f64::INFINITY, f64::min);
    eprintln!("min phi1 {min_phi1}");
}

#[test]
fn a_hit_episode_has_exactly_one_nonzero_reward_on_the_hit_step_and_a_miss_none() {
    let mut env = Batting::new(SceneConfig::default()).unwrap();
    let (mut hits, mut misses) = (0, 0);
    for seed in 0..40u64 {
        env.reset(seed, true);
        // Open-loop sequences from the seed's bits, so both hits and misses occur.
        let mut rewards = Vec::new();
        for n in 0..12 {
            let action = ((seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> (n + 7)) & 1) as usize;
            rewards.push(env.step(action).reward);
        }
        assert!(rewards.iter().all(|&r| r == 0.0), "step() reports 0 before settling");
        env.settle_rewards(&mut rewards);
        let nonzero: Vec<usize> = (0..12).filter(|&n| rewards[n] != 0.0).collect();
        match env.first_hit() {
            Some(hit) => {
                hits += 1;
                assert_eq!(nonzero, vec![hit.decision_step], "seed {seed}: rewards {rewards:?}");
                assert!(rewards[hit.decision_step] > 0.0);
            }
            None => {
                misses += 1;
                assert!(nonzero.is_empty(), "seed {seed}: rewards {rewards:?}");
            }
        }
    }
    assert!(hits > 0 && misses > 0, "hits {hits}, misses {misses}");
}

#[test]
fn a_hit_on_the_last_step_is_carried_through_the_flight_past_step_12() {
    let r = zero_noise(&[1, 1, 1, 1, 1, 1, 2, 2, 2, 2, 2, 2]);
    let hit = r.hit.expect("a hit");
    assert_eq!((hit.substep, hit.decision_step), (120, 11));
    assert!(r.landing.is_some(), "the flight ends in a landing");
    assert!(r.physics_steps > 120, "flight sub-steps after step 12: {}", r.physics_steps);
    assert_eq!(r.steps[11].reward, r.carry);
    assert!((r.carry - 1.26).abs() < 0.05, "carry {}", r.carry);
}

#[test]
fn a_reward_free_episode_never_simulates_the_flight() {
    let mut env = Batting::new(SceneConfig::default()).unwrap();
    env.reset(0, false);
    for a in [0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1] {
        env.step(a);
    }
    assert!(env.first_hit().is_some());
    assert_eq!(env.physics_steps(), 120);
}
