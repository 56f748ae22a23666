//! Batting episodes are bit-reproducible, whatever the thread count (docs/choices.md §4).

use activepi::environments::batting::{replay, Batting, Noise};
use activepi::learning::environment::Environment;
use activepi::learning::rng::stream;
use activepi::physics::scene_config::SceneConfig;
use rand::Rng;
use rayon::prelude::*;

/// One rewarded episode of seeded random actions: the bit patterns of every state and reward.
fn episode_bits(seed: u64) -> Vec<u64> {
    let mut env = Batting::new(SceneConfig::default()).unwrap();
    let mut actions = stream(99, &[seed]);
    let mut bits: Vec<u64> = env.reset(seed, true).0.map(f64::to_bits).to_vec();
    let mut rewards = Vec::new();
    for _ in 0..12 {
        let step = env.step(actions.random_range(0..2));
        bits.extend(step.state.0.map(f64::to_bits));
        rewards.push(step.reward);
    }
    env.settle_rewards(&mut rewards);
    bits.extend(rewards.iter().map(|r| r.to_bits()));
    bits
}

#[test]
fn the_same_actions_and_noise_give_bit_identical_trajectories() {
    let actions = [1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0, 0];
    let a = replay(&SceneConfig::default(), &actions, &Noise::Seed(11)).unwrap();
    let b = replay(&SceneConfig::default(), &actions, &Noise::Seed(11)).unwrap();
    let bits = |r: &activepi::environments::batting::Replay| -> Vec<u64> {
        let mut v: Vec<u64> =
            r.trace.ball.iter().flat_map(|p| p.iter().map(|x| x.to_bits()).collect::<Vec<_>>()).collect();
        v.extend(r.steps.iter().flat_map(|s| s.next_state.0.map(f64::to_bits)));
        v.push(r.carry.to_bits());
        v
    };
    assert!(a.trace.ball.len() > 120);
    assert_eq!(bits(&a), bits(&b));
}

#[test]
fn a_seeded_replay_equals_the_environment_episode_of_that_seed() {
    let actions = [1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0, 0];
    let r = replay(&SceneConfig::default(), &actions, &Noise::Seed(5)).unwrap();
    let mut env = Batting::new(SceneConfig::default()).unwrap();
    env.reset(5, true);
    let mut rewards = Vec::new();
    for (n, &a) in actions.iter().enumerate() {
        let step = env.step(a);
        assert_eq!(step.state.0.map(f64::to_bits), r.steps[n].next_state.0.map(f64::to_bits));
        rewards.push(step.reward);
    }
    env.settle_rewards(&mut rewards);
    let replayed: Vec<f64> = r.steps.iter().map(|s| s.reward).collect();
    assert_eq!(rewards, replayed);
}

#[test]
fn noise_changes_the_trajectory() {
    let actions = [1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0, 0];
    let a = replay(&SceneConfig::default(), &actions, &Noise::Seed(1)).unwrap();
    let b = replay(&SceneConfig::default(), &actions, &Noise::Seed(2)).unwrap();
    assert_ne!(a.steps[0].torques, b.steps[0].torques);
    assert_ne!(a.steps[11].next_state, b.steps[11].next_state);
}

#[test]
fn two_hundred_episodes_on_two_rayon_threads_equal_the_serial_run_bit_for_bit() {
    let serial: Vec<Vec<u64>> = (0..200).map(episode_bits).collect();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let parallel: Vec<Vec<u64>> = pool.install(|| (0..200).into_par_iter().map(episode_bits).collect());
    assert_eq!(serial, parallel);
    let hits = serial.iter().filter(|b| b[52..].iter().any(|&r| r != 0)).count();
    assert!(hits > 50, "random episodes hit often ({hits} of 200)");
}
